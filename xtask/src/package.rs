//! FMU packaging: build the cdylibs, read each binary's own modelDescription, check it
//! against `modelDescriptions/`, and zip the `.fmu` archives.

use crate::{Workspace, cargo, run_cmd};
use anyhow::{Context, Result, bail};
use std::ffi::{CStr, c_char, c_int};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// An FMU crate found in the workspace.
struct FmuCrate {
    package: String,
    /// The lib target's name (file stem of the built library, without `lib`).
    lib_name: String,
    dir: PathBuf,
}

fn fmu_crates(ws: &Workspace) -> Result<Vec<FmuCrate>> {
    let fmus_dir = ws.root.join("fmus");
    let mut found = Vec::new();
    for p in ws.metadata["packages"].as_array().context("packages")? {
        let manifest = PathBuf::from(p["manifest_path"].as_str().unwrap_or_default());
        let dir = manifest.parent().unwrap_or(Path::new("")).to_path_buf();
        if !dir.starts_with(&fmus_dir) {
            continue;
        }
        for t in p["targets"].as_array().into_iter().flatten() {
            let kinds: Vec<&str> = t["kind"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|k| k.as_str())
                .collect();
            if kinds.contains(&"cdylib") {
                found.push(FmuCrate {
                    package: p["name"].as_str().unwrap_or_default().to_owned(),
                    lib_name: t["name"].as_str().unwrap_or_default().replace('-', "_"),
                    dir: dir.clone(),
                });
            }
        }
    }
    found.sort_by(|a, b| a.package.cmp(&b.package));
    Ok(found)
}

/// Platform folder names inside `binaries/` and the shared-library suffix, for the host
/// this runs on. Windows and macOS are just other arms: building on those hosts packages
/// for them.
fn platform() -> Result<(&'static str, &'static str, &'static str)> {
    use std::env::consts::{ARCH, OS};
    Ok(match (OS, ARCH) {
        ("linux", "x86_64") => ("linux64", "x86_64-linux", "so"),
        ("linux", "x86") => ("linux32", "x86-linux", "so"),
        ("linux", "aarch64") => ("linux-aarch64", "aarch64-linux", "so"),
        ("windows", "x86_64") => ("win64", "x86_64-windows", "dll"),
        ("windows", "x86") => ("win32", "x86-windows", "dll"),
        ("macos", "x86_64") => ("darwin64", "x86_64-darwin", "dylib"),
        ("macos", "aarch64") => ("darwin64", "aarch64-darwin", "dylib"),
        _ => bail!("no FMI platform name for {OS}/{ARCH}"),
    })
}

fn built_library(ws: &Workspace, lib_name: &str) -> PathBuf {
    let (prefix, ext) = if cfg!(windows) {
        ("", "dll")
    } else if cfg!(target_os = "macos") {
        ("lib", "dylib")
    } else {
        ("lib", "so")
    };
    ws.target
        .join("release")
        .join(format!("{prefix}{lib_name}.{ext}"))
}

/// modelDescription.xml for FMI 2 and 3 and documentation/index.html, from the binary.
fn texts_from_binary(lib: &Path) -> Result<[String; 3]> {
    // SAFETY: the library is one of ours, built a moment ago; loading it runs no code
    // beyond Rust's own initialisers, and the symbol's signature is fixed by export_fmu!.
    unsafe {
        let library =
            libloading::Library::new(lib).with_context(|| format!("loading {}", lib.display()))?;
        let f: libloading::Symbol<unsafe extern "C" fn(c_int) -> *const c_char> = library
            .get(b"exocosim_model_description\0")
            .with_context(|| {
                format!(
                    "{} does not export exocosim_model_description",
                    lib.display()
                )
            })?;
        let mut out = [String::new(), String::new(), String::new()];
        for (slot, v) in out.iter_mut().zip([2, 3, 0]) {
            let p = f(v);
            if p.is_null() {
                bail!(
                    "{}: the variable table is inconsistent (see the message above)",
                    lib.display()
                );
            }
            *slot = CStr::from_ptr(p).to_string_lossy().into_owned();
        }
        Ok(out)
    }
}

fn model_identifier(xml: &str) -> Result<String> {
    let doc = roxmltree::Document::parse(xml)?;
    doc.descendants()
        .find(|n| n.has_tag_name("CoSimulation"))
        .and_then(|n| n.attribute("modelIdentifier"))
        .map(str::to_owned)
        .context("no CoSimulation/@modelIdentifier")
}

/// Build and package every FMU crate, or only the packages named in `only` (for working on
/// one FMU while another crate under `fmus/` does not build).
pub fn package_all(ws: &Workspace, bless: bool, only: &[String]) -> Result<Vec<PathBuf>> {
    let mut crates = fmu_crates(ws)?;
    if !only.is_empty() {
        if let Some(unknown) = only
            .iter()
            .find(|o| !crates.iter().any(|c| &c.package == *o))
        {
            bail!("--only {unknown}: no FMU crate (cdylib under fmus/) has that package name");
        }
        crates.retain(|c| only.contains(&c.package));
    }
    if crates.is_empty() {
        bail!("no FMU crates (cdylib targets) under fmus/");
    }
    let mut cmd = Command::new(cargo());
    cmd.args(["build", "--release", "--lib"]);
    for c in &crates {
        cmd.args(["-p", &c.package]);
    }
    run_cmd(ws, &mut cmd)?;
    let (plat2, plat3, ext) = platform()?;
    let mut written = Vec::new();
    let mut stale = Vec::new();
    for c in &crates {
        let lib = built_library(ws, &c.lib_name);
        let [md2, md3, doc] = texts_from_binary(&lib)?;
        let id = model_identifier(&md2)?;
        for (dir, md) in [("fmi2", &md2), ("fmi3", &md3)] {
            let checked_in = ws
                .root
                .join("modelDescriptions")
                .join(dir)
                .join(format!("{id}.xml"));
            let current = std::fs::read_to_string(&checked_in).unwrap_or_default();
            if current != *md {
                if bless {
                    std::fs::create_dir_all(checked_in.parent().expect("has parent"))?;
                    std::fs::write(&checked_in, md)?;
                    eprintln!("xtask: wrote {}", checked_in.display());
                } else {
                    stale.push(checked_in.display().to_string());
                }
            }
        }
        let binary = std::fs::read(&lib)?;
        let resources = c.dir.join("resources");
        for (dir, plat, md) in [("fmi2", plat2, &md2), ("fmi3", plat3, &md3)] {
            let out_dir = ws.fmu_dir().join(dir);
            std::fs::create_dir_all(&out_dir)?;
            let path = out_dir.join(format!("{id}.fmu"));
            write_fmu(
                &path,
                md,
                &doc,
                &format!("binaries/{plat}/{id}.{ext}"),
                &binary,
                &resources,
            )
            .with_context(|| format!("writing {}", path.display()))?;
            written.push(path);
        }
    }
    if !stale.is_empty() {
        bail!(
            "checked-in modelDescriptions differ from the binaries' (run `cargo xtask fmus --bless` \
             after reviewing the change):\n  {}",
            stale.join("\n  ")
        );
    }
    eprintln!(
        "xtask: packaged {} FMUs into {}",
        written.len(),
        ws.fmu_dir().display()
    );
    Ok(written)
}

fn write_fmu(
    path: &Path,
    model_description: &str,
    documentation: &str,
    binary_path: &str,
    binary: &[u8],
    resources: &Path,
) -> Result<()> {
    use zip::write::SimpleFileOptions;
    let tmp = path.with_extension("fmu.partial");
    let file = std::fs::File::create(&tmp)?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("modelDescription.xml", opts)?;
    zip.write_all(model_description.as_bytes())?;
    zip.start_file(binary_path, opts.unix_permissions(0o755))?;
    zip.write_all(binary)?;
    zip.start_file("documentation/index.html", opts)?;
    zip.write_all(documentation.as_bytes())?;
    if resources.is_dir() {
        let mut files = Vec::new();
        collect_files(resources, &mut files)?;
        files.sort();
        for f in files {
            let rel = f.strip_prefix(resources)?;
            let name = format!(
                "resources/{}",
                rel.components()
                    .map(|c| c.as_os_str().to_string_lossy())
                    .collect::<Vec<_>>()
                    .join("/")
            );
            zip.start_file(name, opts)?;
            zip.write_all(&std::fs::read(&f)?)?;
        }
    }
    zip.finish()?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}

fn collect_files(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    for e in std::fs::read_dir(dir)? {
        let p = e?.path();
        if p.is_dir() {
            collect_files(&p, out)?;
        } else {
            out.push(p);
        }
    }
    Ok(())
}
