//! Builds the C test FMUs of `tests/c-fmus` (FMI 2.0 and FMI 3.0 `TypesAll`, `Counter`,
//! `Discarder`) into `.fmu` archives: compiled with the system C compiler found by the `cc`
//! crate (`-shared -fPIC`), zipped with the `zip` crate. Nothing prebuilt is committed.
//!
//! Used by the `import_*` integration tests and by `examples/run_single.rs`
//! (`--build-test-fmus DIR`), which the Python comparison test calls.

#![allow(dead_code)] // each test binary uses a different part

pub mod error_state;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// FMI version folder names used under the output directory.
pub const FMI2: &str = "fmi2";
pub const FMI3: &str = "fmi3";

/// The models built for both versions.
pub const MODELS: [&str; 3] = ["TypesAll", "Counter", "Discarder"];

/// One FMU to build: source model, archive name, extra C defines, XML edits.
struct Spec {
    version: &'static str,
    model: &'static str,
    fmu_name: &'static str,
    defines: &'static [&'static str],
    xml_replace: Option<(&'static str, &'static str)>,
}

fn specs() -> Vec<Spec> {
    let mut out = Vec::new();
    for version in [FMI2, FMI3] {
        for model in MODELS {
            out.push(Spec {
                version,
                model,
                fmu_name: model,
                defines: &[],
                xml_replace: None,
            });
        }
    }
    // FMI 2.0 TypesAll built without the FMU-state functions but *declaring*
    // canGetAndSetFMUstate: the importer must report the missing function by name.
    out.push(Spec {
        version: FMI2,
        model: "TypesAll",
        fmu_name: "TypesAllNoState",
        defines: &["EXO_OMIT_STATE_FUNCTIONS"],
        xml_replace: Some((
            "canGetAndSetFMUstate=\"false\"",
            "canGetAndSetFMUstate=\"true\"",
        )),
    });
    // Counter whose ExitInitializationMode returns Error (and whose Terminate logs an error
    // if it is called in that Error state): the master must not terminate it.
    for version in [FMI2, FMI3] {
        out.push(Spec {
            version,
            model: "Counter",
            fmu_name: "CounterFailsInit",
            defines: &["EXO_FAIL_EXIT_INIT"],
            xml_replace: None,
        });
    }
    // FMI 3.0 Counter declaring canBeInstantiatedOnlyOncePerProcess.
    out.push(Spec {
        version: FMI3,
        model: "Counter",
        fmu_name: "CounterOnce",
        defines: &[],
        xml_replace: Some((
            "<CoSimulation modelIdentifier=\"Counter\"",
            "<CoSimulation canBeInstantiatedOnlyOncePerProcess=\"true\" modelIdentifier=\"Counter\"",
        )),
    });
    out
}

/// `tests/c-fmus` in the repository.
pub fn c_fmu_sources() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("tests")
        .join("c-fmus")
}

/// Path of a built FMU: `<out>/<fmi2|fmi3>/<name>.fmu`.
pub fn fmu_path(out: &Path, version: &str, name: &str) -> PathBuf {
    out.join(version).join(format!("{name}.fmu"))
}

fn platform_folder(version: &str) -> &'static str {
    let v = if version == FMI2 {
        exocosim::model_description::FmiVersion::Fmi2
    } else {
        exocosim::model_description::FmiVersion::Fmi3
    };
    exocosim::import::platform::folder(v)
}

/// Build every test FMU into `out`. Returns the archive paths.
pub fn build_all(out: &Path) -> Result<Vec<PathBuf>, String> {
    let src = c_fmu_sources();
    let work = out.join("build");
    std::fs::create_dir_all(&work).map_err(|e| format!("{}: {e}", work.display()))?;
    let compiler = cc::Build::new()
        .target(env!("EXOCOSIM_TARGET"))
        .host(env!("EXOCOSIM_HOST"))
        .opt_level(1)
        .debug(false)
        .cargo_metadata(false)
        .cargo_warnings(false)
        .warnings(true)
        .try_get_compiler()
        .map_err(|e| format!("no C compiler: {e}"))?;
    let mut built = Vec::new();
    for spec in specs() {
        let lib_name = format!(
            "{}{}",
            spec.model,
            exocosim::import::platform::LIBRARY_SUFFIX
        );
        let lib = work.join(format!("{}-{}-{lib_name}", spec.version, spec.fmu_name));
        let mut cmd: Command = compiler.to_command();
        if cfg!(target_os = "macos") {
            cmd.arg("-dynamiclib");
        } else {
            cmd.arg("-shared");
        }
        cmd.arg("-fPIC")
            .arg("-std=c99")
            .arg("-Werror")
            .arg("-I")
            .arg(src.join("include"))
            .arg("-I")
            .arg(src.join(spec.version));
        for d in spec.defines {
            cmd.arg(format!("-D{d}"));
        }
        cmd.arg(src.join(spec.version).join(format!("{}.c", spec.model)))
            .arg("-o")
            .arg(&lib)
            .arg("-lm");
        let output = cmd
            .output()
            .map_err(|e| format!("cannot run the C compiler {cmd:?}: {e}"))?;
        if !output.status.success() {
            return Err(format!(
                "compiling {} {} failed: {cmd:?}\n{}",
                spec.version,
                spec.model,
                String::from_utf8_lossy(&output.stderr)
            ));
        }
        let xml_path = src.join(spec.version).join(format!("{}.xml", spec.model));
        let mut xml = std::fs::read_to_string(&xml_path)
            .map_err(|e| format!("{}: {e}", xml_path.display()))?;
        if let Some((from, to)) = spec.xml_replace {
            assert!(xml.contains(from), "{} has no {from}", xml_path.display());
            xml = xml.replace(from, to);
        }
        let binary = std::fs::read(&lib).map_err(|e| format!("{}: {e}", lib.display()))?;
        let fmu = fmu_path(out, spec.version, spec.fmu_name);
        write_fmu(
            &fmu,
            &xml,
            &format!("binaries/{}/{lib_name}", platform_folder(spec.version)),
            &binary,
        )?;
        built.push(fmu);
    }
    Ok(built)
}

/// Write an FMU archive (written to a temporary name, then renamed into place).
pub fn write_fmu(path: &Path, xml: &str, binary_entry: &str, binary: &[u8]) -> Result<(), String> {
    let dir = path.parent().expect("fmu path has a parent");
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let tmp = path.with_extension(format!("fmu.tmp{}", std::process::id()));
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", tmp.display());
    let file = std::fs::File::create(&tmp).map_err(|e| err(&e))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("modelDescription.xml", opts)
        .map_err(|e| err(&e))?;
    zip.write_all(xml.as_bytes()).map_err(|e| err(&e))?;
    zip.add_directory("resources/", opts).map_err(|e| err(&e))?;
    zip.start_file(binary_entry, opts).map_err(|e| err(&e))?;
    zip.write_all(binary).map_err(|e| err(&e))?;
    zip.finish().map_err(|e| err(&e))?;
    std::fs::rename(&tmp, path).map_err(|e| err(&e))?;
    Ok(())
}

/// Build once per test binary into `target/tmp/c-fmus/<test binary>` and return that dir.
#[cfg(test)]
pub fn test_fmus() -> &'static Path {
    use std::sync::OnceLock;
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let exe = std::env::current_exe().expect("current exe");
        let name = exe
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "tests".into());
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join("c-fmus")
            .join(name);
        if let Err(e) = build_all(&dir) {
            panic!("building the C test FMUs failed: {e}");
        }
        dir
    })
}
