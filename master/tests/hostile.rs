//! The hostile-input corpus (issue 12): files and FMUs built to crash, hang, mislead or
//! escape the master. Each case must end in a clear error naming what is wrong (or in a
//! correct result): no abort, no hang, no silently wrong number, nothing loaded or read
//! from outside the archive. Big and deep inputs are generated here at test time; the
//! crashing FMU is compiled from `tests/hostile/c-fmus/Crasher.c`.
//!
//! The command-line side of the corpus (FIFOs and `/dev/zero` given to `exocosim info`,
//! temporary directories left behind, the zip bomb through `info`) is in
//! `tests/python/test_hostile.py`.

mod import_support;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use exocosim::execution::{Execution, ExecutionConfig};
use exocosim::import::{Fmu, ImportError, parse_model_description};
use exocosim::instance::CoSimInstance;
use exocosim::observer::{MemoryObserver, Observer};
use exocosim::proxy::{HostCommand, IsolationPolicy, ProxyInstance};
use exocosim::ssp::{self, xml_text::MAX_DEPTH};
use exocosim::system::{FmuLoader, ModelLoader};
use import_support::{FMI2, FMI3, c_fmu_sources, fmu_path, test_fmus, write_fmu};

// ---- helpers -------------------------------------------------------------------------

fn tmp() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("hostile-")
        .tempdir_in(env!("CARGO_TARGET_TMPDIR"))
        .unwrap()
}

fn counter_xml(version: &str) -> String {
    std::fs::read_to_string(c_fmu_sources().join(version).join("Counter.xml")).unwrap()
}

/// The built Counter binary of the C test FMUs, to put into hand-made archives.
fn counter_binary(version: &str) -> (String, Vec<u8>) {
    let fmu = fmu_path(test_fmus(), version, "Counter");
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let name = (0..zip.len())
        .map(|i| zip.by_index(i).unwrap().name().to_string())
        .find(|n| n.starts_with("binaries/") && !n.ends_with('/'))
        .unwrap();
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut zip.by_name(&name).unwrap(), &mut bytes).unwrap();
    (name, bytes)
}

/// Writes an archive from (name, bytes) entries.
fn write_zip(path: &Path, entries: &[(&str, &[u8])]) {
    let mut zip = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .large_file(true);
    for (name, bytes) in entries {
        zip.start_file(*name, opts).unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
}

fn md_fmi2(variables: &str, extra: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="H" guid="g">
  <CoSimulation modelIdentifier="H"/>
  <UnitDefinitions><Unit name="s"><BaseUnit s="1"/></Unit></UnitDefinitions>
  {extra}
  <ModelVariables>
{variables}
  </ModelVariables>
</fmiModelDescription>
"#
    )
}

fn md_error(xml: &str) -> String {
    match parse_model_description(xml) {
        Ok(_) => panic!("accepted:\n{xml}"),
        Err(e) => e.to_string(),
    }
}

fn ssd_doc(body: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="{}" xmlns:ssc="{}" xmlns:ssv="{}" version="1.0" name="h">
{body}
</ssd:SystemStructureDescription>
"#,
        ssp::NS_SSD,
        ssp::NS_SSC,
        ssp::NS_SSV
    )
}

// ---- crashes and hangs in parsing ------------------------------------------------------

#[test]
fn deeply_nested_model_description_is_refused_with_file_and_line() {
    let dir = tmp();
    let n = 30_000;
    let xml = md_fmi2(
        "",
        &format!(
            "<VendorAnnotations>\n{}{}</VendorAnnotations>",
            "<a>".repeat(n),
            "</a>".repeat(n)
        ),
    );
    let path = dir.path().join("Deep.fmu");
    write_zip(&path, &[("modelDescription.xml", xml.as_bytes())]);
    let err = Fmu::load(&path).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ImportError::Xml { line: 6, .. }), "{err:?}");
    assert!(msg.contains("Deep.fmu/modelDescription.xml:6"), "{msg}");
    assert!(msg.contains(&format!("deeper than {MAX_DEPTH}")), "{msg}");
    // Through the system layer (what `info`, `check` and `run` use) too.
    let e = exocosim::system::load(&path, &mut FmuLoader).unwrap_err();
    assert!(format!("{e}").contains("deeper than"), "{e}");
    // Just inside the limit still parses.
    let ok = md_fmi2(
        "",
        &format!(
            "<VendorAnnotations>{}{}</VendorAnnotations>",
            "<a>".repeat(MAX_DEPTH - 2),
            "</a>".repeat(MAX_DEPTH - 2)
        ),
    );
    parse_model_description(&ok).unwrap();
}

#[test]
fn deeply_nested_systems_and_annotations_in_an_ssd_are_refused() {
    let dir = tmp();
    let systems = 20_000;
    let mut body = String::from("<ssd:System name=\"root\"><ssd:Elements>\n");
    for i in 0..systems {
        body.push_str(&format!("<ssd:System name=\"s{i}\"><ssd:Elements>"));
    }
    for _ in 0..systems {
        body.push_str("</ssd:Elements></ssd:System>");
    }
    body.push_str("</ssd:Elements></ssd:System>");
    let path = dir.path().join("systems.ssd");
    std::fs::write(&path, ssd_doc(&body)).unwrap();
    let msg = ssp::load(&path).unwrap_err().to_string();
    assert!(msg.contains("systems.ssd"), "{msg}");
    assert!(
        msg.contains("line 4") && msg.contains("deeper than"),
        "{msg}"
    );

    let depth = 50_000;
    let body = format!(
        "<ssd:System name=\"root\"><ssc:Annotations><ssc:Annotation type=\"x\">\n{}{}</ssc:Annotation></ssc:Annotations></ssd:System>",
        "<x>".repeat(depth),
        "</x>".repeat(depth)
    );
    let path = dir.path().join("annotations.ssd");
    std::fs::write(&path, ssd_doc(&body)).unwrap();
    let msg = ssp::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains("annotations.ssd") && msg.contains("line 4"),
        "{msg}"
    );

    // A deep parameter file is refused the same way, naming the .ssv.
    let ssv = format!(
        "<ssv:ParameterSet xmlns:ssv=\"{}\" version=\"1.0\" name=\"p\">{}{}</ssv:ParameterSet>",
        ssp::NS_SSV,
        "<x>".repeat(depth),
        "</x>".repeat(depth)
    );
    std::fs::write(dir.path().join("deep.ssv"), ssv).unwrap();
    let body = r#"<ssd:System name="root"><ssd:Elements>
  <ssd:Component name="c" source="c.fmu"><ssd:ParameterBindings><ssd:ParameterBinding source="deep.ssv"/></ssd:ParameterBindings></ssd:Component>
</ssd:Elements></ssd:System>"#;
    let path = dir.path().join("binds.ssd");
    std::fs::write(&path, ssd_doc(body)).unwrap();
    let msg = ssp::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains("deep.ssv") && msg.contains("deeper than"),
        "{msg}"
    );
}

/// 200 000 variables: parsed completely, with the right line for the last one (the
/// timing is in `benches/hostile_parse.rs`; this checks the linear line lookup is right).
#[test]
fn a_model_description_with_200000_variables_parses_with_correct_lines() {
    let n = 200_000;
    let mut vars = String::with_capacity(n * 120);
    for i in 0..n {
        vars.push_str(&format!(
            "    <ScalarVariable name=\"v{i}\" valueReference=\"{i}\" causality=\"output\"><Real/></ScalarVariable>\n"
        ));
    }
    let xml = md_fmi2(&vars, "");
    let md = parse_model_description(&xml).unwrap();
    assert_eq!(md.variables.len(), n);
    let last = md.variables.last().unwrap();
    let expected = xml
        .lines()
        .position(|l| l.contains(&format!("name=\"v{}\"", n - 1)))
        .unwrap() as u32
        + 1;
    assert_eq!(last.line, expected);
}

#[cfg(unix)]
#[test]
fn fifos_and_devices_are_refused_without_blocking() {
    let dir = tmp();
    for name in ["pipe.fmu", "pipe.ssd", "pipe.ssp"] {
        let p = dir.path().join(name);
        let c = std::ffi::CString::new(p.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo on a fresh path in our own temporary directory.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let t = Instant::now();
        let msg = ssp::load(&p)
            .map(|_| ())
            .and_then(|()| {
                exocosim::system::load(&p, &mut FmuLoader)
                    .map(|_| ())
                    .map_err(|e| ssp::SspError::Xml {
                        path: p.clone(),
                        message: e.to_string(),
                    })
            })
            .unwrap_err()
            .to_string();
        assert!(msg.contains("FIFO"), "{name}: {msg}");
        assert!(t.elapsed() < Duration::from_secs(5), "blocked on {name}");
    }
    let err = Fmu::load(Path::new("/dev/zero")).unwrap_err().to_string();
    assert!(
        err.contains("/dev/zero") && err.contains("character device"),
        "{err}"
    );
    let err = FmuLoader
        .load(Path::new("/dev/zero"))
        .err()
        .expect("refused");
    assert!(err.contains("character device"), "{err}");
}

// ---- archives ----------------------------------------------------------------------------

#[test]
fn a_decompression_bomb_is_refused_from_the_directory_before_unpacking() {
    let dir = tmp();
    let path = dir.path().join("Bomb.fmu");
    let zeros = vec![0u8; 256 << 20]; // 256 MiB of zeros, ~250 kB compressed
    write_zip(
        &path,
        &[
            ("modelDescription.xml", counter_xml(FMI2).as_bytes()),
            ("resources/zeros.bin", &zeros),
        ],
    );
    drop(zeros);
    assert!(std::fs::metadata(&path).unwrap().len() < 2 << 20);
    let t = Instant::now();
    let msg = Fmu::load(&path).unwrap_err().to_string();
    assert!(msg.contains("resources/zeros.bin"), "{msg}");
    assert!(msg.contains("decompression bomb"), "{msg}");
    // Reading only the model description checks the directory too.
    let msg = Fmu::read_model_description(&path).unwrap_err().to_string();
    assert!(msg.contains("decompression bomb"), "{msg}");
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
}

#[test]
fn symlinks_escaping_names_and_too_many_entries_are_refused_by_name() {
    let dir = tmp();
    let xml = counter_xml(FMI2);
    // A modelDescription.xml that is a link to /etc/passwd.
    let path = dir.path().join("Link.fmu");
    {
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let opts = zip::write::SimpleFileOptions::default();
        zip.add_symlink("modelDescription.xml", "/etc/passwd", opts)
            .unwrap();
        zip.finish().unwrap();
    }
    let msg = Fmu::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains("entry 'modelDescription.xml'") && msg.contains("symbolic link"),
        "{msg}"
    );
    // A binary that is a link to a host library.
    let (bin_name, _) = counter_binary(FMI2);
    let path = dir.path().join("LinkedBinary.fmu");
    {
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let opts = zip::write::SimpleFileOptions::default();
        zip.start_file("modelDescription.xml", opts).unwrap();
        zip.write_all(xml.as_bytes()).unwrap();
        zip.add_symlink(bin_name.as_str(), "/lib/x86_64-linux-gnu/libc.so.6", opts)
            .unwrap();
        zip.finish().unwrap();
    }
    let msg = Fmu::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains(&bin_name) && msg.contains("symbolic link"),
        "{msg}"
    );

    // An entry that climbs out of the unpack directory.
    let path = dir.path().join("Escape.fmu");
    write_zip(
        &path,
        &[
            ("modelDescription.xml", xml.as_bytes()),
            ("../../escaped.txt", b"x"),
        ],
    );
    let msg = Fmu::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains("'../../escaped.txt'") && msg.contains("leaves"),
        "{msg}"
    );
    assert!(!dir.path().join("escaped.txt").exists());

    // More entries than the limit.
    let path = dir.path().join("Many.fmu");
    {
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        zip.start_file("modelDescription.xml", opts).unwrap();
        zip.write_all(xml.as_bytes()).unwrap();
        for i in 0..exocosim::import::archive::MAX_ENTRIES {
            zip.start_file(format!("resources/{i}"), opts).unwrap();
        }
        zip.finish().unwrap();
    }
    let msg = Fmu::load(&path).unwrap_err().to_string();
    assert!(msg.contains("entries, more than"), "{msg}");

    // The same limits guard .ssp archives.
    let path = dir.path().join("link.ssp");
    {
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let opts = zip::write::SimpleFileOptions::default();
        zip.add_symlink("SystemStructure.ssd", "/etc/passwd", opts)
            .unwrap();
        zip.finish().unwrap();
    }
    let msg = ssp::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains("link.ssp")
            && msg.contains("SystemStructure.ssd")
            && msg.contains("symbolic link"),
        "{msg}"
    );
}

// ---- untrusted FMUs ----------------------------------------------------------------------

#[test]
fn model_identifiers_must_be_plain_file_names() {
    for (version, bad) in [
        (FMI2, "/abs/path/evil"),
        (FMI2, "../../x"),
        (FMI3, "sub/dir"),
        (FMI3, ".."),
        (FMI2, ""),
    ] {
        let xml = counter_xml(version).replace(
            "modelIdentifier=\"Counter\"",
            &format!("modelIdentifier=\"{bad}\""),
        );
        let msg = md_error(&xml);
        assert!(
            msg.contains(&format!("modelIdentifier=\"{bad}\" is not allowed")),
            "{msg}"
        );
    }
}

/// A binary whose constructor writes a marker file: opening the FMU for `info`/`check`
/// (and the system layer's validation) must not run it; instantiating does.
#[test]
fn info_and_check_never_load_the_binary() {
    let dir = tmp();
    let marker = dir.path().join("constructor-ran");
    let src = dir.path().join("ctor.c");
    std::fs::write(
        &src,
        format!(
            "#include <stdio.h>\n__attribute__((constructor)) static void ran(void) {{ FILE *f = fopen(\"{}\", \"w\"); if (f) fclose(f); }}\n",
            marker.display()
        ),
    )
    .unwrap();
    let lib = dir.path().join("Counter.so");
    let compiler = cc::Build::new()
        .target(env!("EXOCOSIM_TARGET"))
        .host(env!("EXOCOSIM_HOST"))
        .opt_level(1)
        .cargo_metadata(false)
        .try_get_compiler()
        .unwrap();
    let status = compiler
        .to_command()
        .args(["-shared", "-fPIC"])
        .arg(&src)
        .arg("-o")
        .arg(&lib)
        .status()
        .unwrap();
    assert!(status.success());
    let path = dir.path().join("Ctor.fmu");
    let (bin_name, _) = counter_binary(FMI2);
    write_fmu(
        &path,
        &counter_xml(FMI2),
        &bin_name,
        &std::fs::read(&lib).unwrap(),
    )
    .unwrap();

    let ssd = dir.path().join("ctor.ssd");
    std::fs::write(
        &ssd,
        ssd_doc(
            r#"<ssd:System name="root"><ssd:Elements><ssd:Component name="c" source="Ctor.fmu"/></ssd:Elements></ssd:System>"#,
        ),
    )
    .unwrap();
    let info = exocosim::inspect::info(&path, &mut FmuLoader).unwrap();
    assert!(info.contains("component"), "{info}");
    let report = exocosim::inspect::check(
        &ssd,
        exocosim::algorithm::Algorithm::GaussSeidel,
        &mut FmuLoader,
    );
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    assert!(!marker.exists(), "info/check ran the FMU's code");
    // Running it does load the code (so the check above can fail); this library lacks
    // the FMI functions, which the error names.
    let fmu = Arc::new(Fmu::load(&path).unwrap());
    let err = fmu
        .instantiate("c", false)
        .err()
        .expect("not an FMI binary");
    assert!(err.to_string().contains("fmi2"), "{err}");
    assert!(marker.exists());
}

#[cfg(unix)]
#[test]
fn a_binary_linked_out_of_an_unpacked_directory_is_not_loaded() {
    let dir = tmp();
    let root = dir.path().join("Counter");
    let (bin_name, bytes) = counter_binary(FMI2);
    std::fs::create_dir_all(root.join(&bin_name).parent().unwrap()).unwrap();
    std::fs::write(root.join("modelDescription.xml"), counter_xml(FMI2)).unwrap();
    let outside = dir.path().join("outside.so");
    std::fs::write(&outside, bytes).unwrap();
    std::os::unix::fs::symlink(&outside, root.join(&bin_name)).unwrap();
    let msg = Fmu::load(&root).unwrap_err().to_string();
    assert!(msg.contains("outside the FMU's binaries"), "{msg}");
}

// ---- numbers that are silently wrong: modelDescription and SSD checks -------------------

#[test]
fn model_description_checks_refuse_nan_names_units_and_structure() {
    let cases: &[(&str, String, &str)] = &[
        (
            "NaN start",
            md_fmi2(
                r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="NaN"/></ScalarVariable>"#,
                "",
            ),
            "variable \"p\": start=\"NaN\" is not a valid Real value",
        ),
        (
            "empty name",
            md_fmi2(
                r#"<ScalarVariable name=" " valueReference="0" causality="output"><Real/></ScalarVariable>"#,
                "",
            ),
            "variable has an empty name",
        ),
        (
            "duplicate name",
            md_fmi2(
                "<ScalarVariable name=\"y\" valueReference=\"0\" causality=\"output\"><Real/></ScalarVariable>\n<ScalarVariable name=\"y\" valueReference=\"1\" causality=\"output\"><Real/></ScalarVariable>",
                "",
            ),
            "variable \"y\" (line 8): the name is already used by the variable on line 7",
        ),
        (
            "undefined unit",
            md_fmi2(
                r#"<ScalarVariable name="d" valueReference="0" causality="output"><Real unit="furlong"/></ScalarVariable>"#,
                "",
            ),
            "unit \"furlong\" is not defined in <UnitDefinitions>",
        ),
        (
            "zero unit factor",
            md_fmi2("", "").replace("<BaseUnit s=\"1\"/>", "<BaseUnit s=\"1\" factor=\"0\"/>"),
            "the factor must be finite and non-zero",
        ),
        (
            "infinite stop time",
            md_fmi2("", "<DefaultExperiment stopTime=\"inf\"/>"),
            "stopTime=\"inf\"",
        ),
        (
            "NaN min",
            md_fmi2(
                r#"<ScalarVariable name="u" valueReference="0" causality="input"><Real start="0" min="nan"/></ScalarVariable>"#,
                "",
            ),
            "min=\"nan\" is not a number",
        ),
    ];
    for (what, xml, expected) in cases {
        let msg = md_error(xml);
        assert!(msg.contains(expected), "{what}: {msg}");
    }
    // FMI 3.0: ModelStructure entries must name existing value references.
    let xml = counter_xml(FMI3);
    let md = parse_model_description(&xml).unwrap();
    let unknown = md
        .variables
        .iter()
        .map(|v| v.value_reference)
        .max()
        .unwrap()
        + 1000;
    let out = md.outputs[0].value_reference;
    let bad = xml.replacen(
        &format!("<Output valueReference=\"{out}\""),
        &format!("<Output valueReference=\"{unknown}\""),
        1,
    );
    assert_ne!(bad, xml, "the test must change the Output entry");
    let msg = md_error(&bad);
    assert!(
        msg.contains(&format!(
            "valueReference {unknown} is not the value reference of any variable"
        )),
        "{msg}"
    );
}

#[test]
fn ssd_transformations_and_units_must_be_finite() {
    let dir = tmp();
    for (attrs, expected) in [
        ("factor=\"inf\"", "both must be finite"),
        ("factor=\"NaN\"", "is not a number"),
        ("offset=\"-inf\"", "both must be finite"),
    ] {
        let body = format!(
            r#"<ssd:System name="root"><ssd:Elements>
  <ssd:Component name="a" source="a.fmu"/><ssd:Component name="b" source="b.fmu"/>
</ssd:Elements><ssd:Connections>
  <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u">
    <ssc:LinearTransformation {attrs}/>
  </ssd:Connection>
</ssd:Connections></ssd:System>"#
        );
        let path = dir.path().join("t.ssd");
        std::fs::write(&path, ssd_doc(&body)).unwrap();
        let msg = ssp::load(&path).unwrap_err().to_string();
        assert!(
            msg.contains("t.ssd:7") && msg.contains(expected),
            "{attrs}: {msg}"
        );
    }
    let body = r#"<ssd:System name="root"><ssd:Elements/></ssd:System>
<ssd:Units><ssc:Unit name="furlong"><ssc:BaseUnit m="1" factor="0"/></ssc:Unit></ssd:Units>"#;
    let path = dir.path().join("u.ssd");
    std::fs::write(&path, ssd_doc(body)).unwrap();
    let msg = ssp::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains("unit 'furlong'") && msg.contains("non-zero"),
        "{msg}"
    );
}

#[test]
fn a_connection_to_an_undeclared_connector_is_a_warning() {
    let dir = tmp();
    let body = r#"<ssd:System name="root"><ssd:Elements>
  <ssd:Component name="a" source="a.fmu"/>
  <ssd:Component name="b" source="b.fmu"><ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors></ssd:Component>
</ssd:Elements><ssd:Connections>
  <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
</ssd:Connections></ssd:System>"#;
    let path = dir.path().join("w.ssd");
    std::fs::write(&path, ssd_doc(body)).unwrap();
    let spec = ssp::load(&path).unwrap();
    assert_eq!(spec.connections.len(), 1, "accepted");
    let w: Vec<_> = spec
        .warnings
        .iter()
        .filter(|w| w.contains("component 'a' declares no ssd:Connectors"))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", spec.warnings);
    assert!(w[0].contains("w.ssd:7") && w[0].contains("'y'"), "{}", w[0]);
    assert!(
        !spec.warnings.iter().any(|w| w.contains("component 'b'")),
        "b declares u: {:?}",
        spec.warnings
    );
}

// ---- crashing and hanging FMUs (out-of-process hosting) ----------------------------------

/// Builds `Crasher.fmu` (FMI 2.0) from `tests/hostile/c-fmus`.
fn crasher() -> &'static Path {
    use std::sync::OnceLock;
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let src = c_fmu_sources();
        let hostile = src.join("..").join("hostile").join("c-fmus");
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("hostile-crasher");
        std::fs::create_dir_all(&out).unwrap();
        let lib = out.join(format!(
            "Crasher{}",
            exocosim::import::platform::LIBRARY_SUFFIX
        ));
        let compiler = cc::Build::new()
            .target(env!("EXOCOSIM_TARGET"))
            .host(env!("EXOCOSIM_HOST"))
            .opt_level(1)
            .cargo_metadata(false)
            .warnings(true)
            .try_get_compiler()
            .unwrap();
        let output = compiler
            .to_command()
            .args(["-shared", "-fPIC", "-std=c99", "-Werror"])
            .arg("-I")
            .arg(src.join("include"))
            .arg("-I")
            .arg(src.join("fmi2"))
            .arg(hostile.join("Crasher.c"))
            .arg("-o")
            .arg(&lib)
            .arg("-lm")
            .output()
            .unwrap();
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let fmu = out.join("Crasher.fmu");
        write_fmu(
            &fmu,
            &std::fs::read_to_string(hostile.join("Crasher.xml")).unwrap(),
            &format!(
                "binaries/{}/Crasher{}",
                exocosim::import::platform::FMI2,
                exocosim::import::platform::LIBRARY_SUFFIX
            ),
            &std::fs::read(&lib).unwrap(),
        )
        .unwrap();
        fmu
    })
}

fn host() -> HostCommand {
    HostCommand {
        program: PathBuf::from(env!("CARGO_BIN_EXE_exocosim-fmu-host")),
        args: Vec::new(),
    }
}

/// Runs the Crasher alone for 1 s at h = 0.01 with the given mode, isolated; returns the
/// run's outcome and the recorded rows.
fn run_crasher(mode: i64, timeout: Option<Duration>) -> (Result<(), String>, MemoryObserver) {
    let dir = tmp();
    let ssd = dir.path().join("crash.ssd");
    std::fs::write(
        &ssd,
        ssd_doc(&format!(
            r#"<ssd:System name="root"><ssd:Elements>
  <ssd:Component name="crasher" source="{}">
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
        <ssv:Parameter name="mode"><ssv:Integer value="{mode}"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    <ssc:Annotations><ssc:Annotation type="org.exocosim"><exocosim isolate="true"/></ssc:Annotation></ssc:Annotations>
  </ssd:Component>
</ssd:Elements></ssd:System>"#,
            crasher().display()
        )),
    )
    .unwrap();
    let policy = IsolationPolicy {
        call_timeout: timeout,
        host: Some(host()),
        ..IsolationPolicy::default()
    };
    let system = exocosim::proxy::load_system(&ssd, policy).unwrap();
    let config = ExecutionConfig {
        step_size: Some(0.01),
        stop_time: Some(1.0),
        ..ExecutionConfig::default()
    };
    let mut mem = MemoryObserver::default();
    let result = Execution::new(system, config, None, Vec::new())
        .map_err(|e| e.to_string())
        .and_then(|mut exec| {
            exec.run(&mut [&mut mem as &mut dyn Observer])
                .map(|_| ())
                .map_err(|e| e.to_string())
        });
    (result, mem)
}

fn assert_rows_up_to_crash(mem: &MemoryObserver) {
    // crash_time = 0.5: the step from 0.5 fails, so rows through t = 0.5 are recorded,
    // each with y = t (u = 1).
    let last = *mem.times.last().expect("rows before the crash");
    assert!((last - 0.5).abs() < 1e-9, "last row at {last}");
    let y = mem.column("crasher.y").unwrap();
    for (t, y) in mem.times.iter().zip(&y) {
        assert!((t - y).abs() < 1e-9, "y({t}) = {y}");
    }
}

#[test]
fn isolated_segfault_abort_and_exit_become_errors_naming_component_call_and_signal() {
    for (mode, expected) in [
        (1, "killed by signal 11 (SIGSEGV)"),
        (2, "killed by signal 6 (SIGABRT)"),
        (3, "exited with status 3"),
    ] {
        let (result, mem) = run_crasher(mode, Some(Duration::from_secs(20)));
        let msg = result.expect_err("the crash is an error");
        assert!(msg.contains("crasher"), "{mode}: {msg}");
        assert!(msg.contains("fmi2DoStep at t = 0.5 s"), "{mode}: {msg}");
        assert!(msg.contains(expected), "{mode}: {msg}");
        assert_rows_up_to_crash(&mem);
    }
}

#[test]
fn an_endless_loop_in_an_isolated_fmu_hits_the_call_timeout() {
    let t = Instant::now();
    let (result, mem) = run_crasher(4, Some(Duration::from_millis(500)));
    let msg = result.expect_err("the hang is an error");
    assert!(
        msg.contains("crasher")
            && msg.contains("fmi2DoStep at t = 0.5 s did not return within 500ms"),
        "{msg}"
    );
    assert!(msg.contains("was killed"), "{msg}");
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
    assert_rows_up_to_crash(&mem);
}

#[test]
fn an_isolated_fmu_gives_the_same_results_as_in_process_even_when_it_prints_to_stdout() {
    // mode 5 prints to stdout at every step from 0.5: the host must keep its pipe clean.
    let (result, mem) = run_crasher(5, Some(Duration::from_secs(20)));
    result.unwrap();
    let y = mem.column("crasher.y").unwrap();
    assert_eq!(mem.times.len(), 101);
    for (t, y) in mem.times.iter().zip(&y) {
        assert!((t - y).abs() < 1e-9, "y({t}) = {y}");
    }
    // Bit-identical to the in-process instance, call by call, for the Counter FMUs of
    // both FMI versions (integers, booleans, state save/restore and serialization too).
    for version in [FMI2, FMI3] {
        let fmu = Arc::new(Fmu::load(&fmu_path(test_fmus(), version, "Counter")).unwrap());
        let mut local = fmu.instantiate("local", false).unwrap();
        let mut remote: Box<dyn CoSimInstance> = Box::new(
            ProxyInstance::spawn(Arc::clone(&fmu), "remote", false, &host(), None).unwrap(),
        );
        let md = fmu.model_description().clone();
        for inst in [&mut local, &mut remote] {
            inst.enter_initialization_mode(0.0, Some(2.0), None)
                .unwrap();
            inst.exit_initialization_mode().unwrap();
        }
        let reals: Vec<u32> = md
            .variables
            .iter()
            .filter(|v| v.declared_type.kind() == exocosim::model_description::ValueKind::Real)
            .map(|v| v.value_reference)
            .collect();
        let ints: Vec<u32> = md
            .variables
            .iter()
            .filter(|v| v.declared_type.kind() == exocosim::model_description::ValueKind::Integer)
            .map(|v| v.value_reference)
            .collect();
        let mut saved = None;
        for k in 0..50 {
            let t = f64::from(k) * 0.03;
            let (a, b) = (
                local.do_step(t, 0.03).unwrap(),
                remote.do_step(t, 0.03).unwrap(),
            );
            assert_eq!(a, b);
            let (mut ra, mut rb) = (vec![0.0; reals.len()], vec![0.0; reals.len()]);
            local.get_real(&reals, &mut ra).unwrap();
            remote.get_real(&reals, &mut rb).unwrap();
            assert_eq!(
                ra.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                rb.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
            let (mut ia, mut ib) = (vec![0; ints.len()], vec![0; ints.len()]);
            local.get_integer(&ints, &mut ia).unwrap();
            remote.get_integer(&ints, &mut ib).unwrap();
            assert_eq!(ia, ib);
            if k == 20 && remote.can_save_state() {
                saved = Some(remote.save_state().unwrap());
            }
        }
        if let Some(s) = saved {
            let bytes = remote.serialize_state(s).unwrap();
            assert!(!bytes.is_empty());
            let s2 = remote.deserialize_state(&bytes).unwrap();
            remote.restore_state(s2).unwrap();
            remote.free_state(s).unwrap();
            remote.free_state(s2).unwrap();
        }
        // An FMU error in the child comes back as an error naming the call, and the host
        // stays usable.
        let err = remote.do_step(123.0, 0.03).unwrap_err().to_string();
        assert!(
            err.starts_with("remote: ") && err.contains("DoStep"),
            "{err}"
        );
    }
}

#[cfg(unix)]
#[test]
fn a_host_killed_from_outside_is_reported_and_later_calls_fail_cleanly() {
    let fmu = Arc::new(Fmu::load(&fmu_path(test_fmus(), FMI2, "Counter")).unwrap());
    let mut p = ProxyInstance::spawn(fmu, "victim", false, &host(), None).unwrap();
    p.enter_initialization_mode(0.0, None, None).unwrap();
    p.exit_initialization_mode().unwrap();
    // A Ctrl-C reaches the host too; it must keep serving so the master can finish.
    // SAFETY: SIGINT to the child we just started.
    unsafe { libc::kill(p.host_pid() as i32, libc::SIGINT) };
    std::thread::sleep(Duration::from_millis(50));
    p.do_step(0.0, 0.1).unwrap();
    // SAFETY: SIGKILL to the child we just started.
    unsafe { libc::kill(p.host_pid() as i32, libc::SIGKILL) };
    let err = p.do_step(0.1, 0.1).unwrap_err().to_string();
    assert!(
        err.contains("victim")
            && err.contains("fmi2DoStep at t = 0.1 s")
            && err.contains("SIGKILL"),
        "{err}"
    );
    let again = p.do_step(0.1, 0.1).unwrap_err().to_string();
    assert!(again.contains("the FMU host process is gone"), "{again}");
    // The master itself never loaded the binary of an isolated FMU.
    let fmu = Arc::new(Fmu::load(&fmu_path(test_fmus(), FMI3, "Counter")).unwrap());
    let _p = ProxyInstance::spawn(Arc::clone(&fmu), "x", false, &host(), None).unwrap();
    assert!(!fmu.binary_loaded());
}

// ---- pack --------------------------------------------------------------------------------

#[test]
fn a_packed_ssp_runs_with_results_identical_to_its_ssd() {
    let dir = tmp();
    let fmus = dir.path().join("fmus");
    std::fs::create_dir_all(&fmus).unwrap();
    std::fs::copy(
        fmu_path(test_fmus(), FMI2, "Discarder"),
        fmus.join("Discarder.fmu"),
    )
    .unwrap();
    // Two files with one name: must become two entries.
    std::fs::create_dir_all(fmus.join("v3")).unwrap();
    std::fs::copy(
        fmu_path(test_fmus(), FMI3, "Discarder"),
        fmus.join("v3").join("Discarder.fmu"),
    )
    .unwrap();
    std::fs::write(
        dir.path().join("gain.ssv"),
        format!(
            r#"<ssv:ParameterSet xmlns:ssv="{}" version="1.0" name="p"><ssv:Parameters>
  <ssv:Parameter name="u"><ssv:Real value="2.5"/></ssv:Parameter>
</ssv:Parameters></ssv:ParameterSet>"#,
            ssp::NS_SSV
        ),
    )
    .unwrap();
    let body = r#"<ssd:System name="root"><ssd:Elements>
  <ssd:Component name="a" source="fmus/Discarder.fmu">
    <ssd:ParameterBindings><ssd:ParameterBinding source="gain.ssv"/></ssd:ParameterBindings>
  </ssd:Component>
  <ssd:Component name="b" source="fmus/v3/Discarder.fmu"/>
  <ssd:Component name="c" source="fmus/Discarder.fmu"/>
</ssd:Elements><ssd:Connections>
  <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
</ssd:Connections></ssd:System>"#;
    let ssd = dir.path().join("sys.ssd");
    std::fs::write(&ssd, ssd_doc(body)).unwrap();
    let out = dir.path().join("out").join("sys.ssp");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let report = ssp::pack::pack(&ssd, &out, false).unwrap();
    let entries: Vec<&str> = report.entries.iter().map(|(e, _)| e.as_str()).collect();
    assert_eq!(
        entries,
        [
            "resources/Discarder.fmu",
            "resources/gain.ssv",
            "resources/Discarder-2.fmu"
        ]
    );
    // Refuses to overwrite without force.
    let msg = ssp::pack::pack(&ssd, &out, false).unwrap_err().to_string();
    assert!(msg.contains("--force"), "{msg}");
    ssp::pack::pack(&ssd, &out, true).unwrap();

    let run = |path: &Path| {
        let system = exocosim::system::load(path, &mut FmuLoader).unwrap();
        let mut exec = Execution::new(
            system,
            ExecutionConfig {
                step_size: Some(0.05),
                stop_time: Some(1.0),
                ..ExecutionConfig::default()
            },
            None,
            Vec::new(),
        )
        .unwrap();
        let mut mem = MemoryObserver::default();
        exec.run(&mut [&mut mem as &mut dyn Observer]).unwrap();
        mem
    };
    let from_ssd = run(&ssd);
    // Run the archive from elsewhere, with the original files gone.
    std::fs::remove_dir_all(&fmus).unwrap();
    std::fs::remove_file(dir.path().join("gain.ssv")).unwrap();
    let from_ssp = run(&out);
    assert_eq!(from_ssd.columns, from_ssp.columns);
    assert_eq!(from_ssd.rows, from_ssp.rows);
    // The binding from the .ssv took effect: a.y = 2.5 t.
    let y = from_ssp.column("a.y").unwrap();
    let last = from_ssp.times.len() - 1;
    assert!(
        (y[last] - 2.5 * from_ssp.times[last]).abs() < 1e-9,
        "{}",
        y[last]
    );
}

// ---- ssv:Enumeration -------------------------------------------------------------------

#[test]
fn enumeration_parameters_bind_by_item_name_in_both_fmi_versions() {
    let dir = tmp();
    for version in [FMI2, FMI3] {
        let ssd = dir.path().join(format!("enum-{version}.ssd"));
        let body = |item: &str| {
            format!(
                r#"<ssd:System name="root"><ssd:Elements>
  <ssd:Component name="t" source="{}">
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
        <ssv:Parameter name="e_in"><ssv:Enumeration value="{item}"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
  </ssd:Component>
</ssd:Elements></ssd:System>"#,
                fmu_path(test_fmus(), version, "TypesAll").display()
            )
        };
        std::fs::write(&ssd, ssd_doc(&body("green"))).unwrap();
        let spec = ssp::load(&ssd).unwrap();
        let p = &spec.components[0].parameters[0];
        assert_eq!(p.value, exocosim::model_description::StartValue::Integer(2));
        // The bound value reaches the FMU: e_out is the colour after e_in (green → blue).
        let system = exocosim::system::load(&ssd, &mut FmuLoader).unwrap();
        let mut exec = Execution::new(
            system,
            ExecutionConfig {
                step_size: Some(0.1),
                stop_time: Some(0.2),
                ..ExecutionConfig::default()
            },
            None,
            Vec::new(),
        )
        .unwrap();
        let mut mem = MemoryObserver::default();
        exec.run(&mut [&mut mem as &mut dyn Observer]).unwrap();
        let e_out = mem.column("t.e_out").unwrap();
        assert!(e_out.iter().all(|&v| v == 3.0), "{version}: {e_out:?}");

        std::fs::write(&ssd, ssd_doc(&body("purple"))).unwrap();
        let msg = ssp::load(&ssd).unwrap_err().to_string();
        assert!(
            msg.contains("enum-")
                && msg.contains("\"purple\" is not an item")
                && msg.contains("red = 1, green = 2, blue = 3"),
            "{msg}"
        );
    }
}

#[test]
fn an_undefined_connector_unit_fails_the_reader() {
    let dir = tmp();
    let body = |unit: &str| {
        format!(
            r#"<ssd:System name="root"><ssd:Elements>
  <ssd:Component name="d" source="{}">
    <ssd:Connectors><ssd:Connector name="max_step" kind="parameter"><ssc:Real unit="{unit}"/></ssd:Connector></ssd:Connectors>
  </ssd:Component>
</ssd:Elements></ssd:System>"#,
            fmu_path(test_fmus(), FMI2, "Discarder").display()
        )
    };
    let path = dir.path().join("furlong.ssd");
    std::fs::write(&path, ssd_doc(&body("furlong"))).unwrap();
    let msg = ssp::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains("furlong.ssd:5") && msg.contains("unit 'furlong' is defined neither"),
        "{msg}"
    );
    // The FMU's own unit is fine.
    std::fs::write(&path, ssd_doc(&body("s"))).unwrap();
    ssp::load(&path).unwrap();
}
