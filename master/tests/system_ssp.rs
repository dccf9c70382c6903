//! SSP reading, flattening, units and the validation errors of bad systems.

use std::f64::consts::PI;
use std::io::Write;
use std::path::{Path, PathBuf};

use exocosim::algorithm::Algorithm;
use exocosim::execution::{Execution, ExecutionConfig};
use exocosim::inspect;
use exocosim::model_description::UnitDefinition;
use exocosim::system::mock::{MockKind, MockLoader, MockModel, ssd_document, write_temp_ssd};
use exocosim::system::{self, FmuLoader, SystemError};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn errors_of(name: &str) -> Vec<String> {
    match system::load(&data(name), &mut MockLoader::standard()) {
        Ok(_) => panic!("{name} should be invalid"),
        Err(e) => e.messages(),
    }
}

fn assert_error(name: &str, needles: &[&str]) {
    let errors = errors_of(name);
    let joined = errors.join("\n");
    let hit = errors.iter().any(|e| needles.iter().all(|n| e.contains(n)));
    assert!(
        hit,
        "{name}: no error containing all of {needles:?}:\n{joined}"
    );
}

#[test]
fn missing_fmu_file_names_the_path_component_and_line() {
    let err = system::load(&data("missing_fmu.ssd"), &mut FmuLoader).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("missing_fmu.ssd:5"), "{msg}");
    assert!(msg.contains("component 'motor'"), "{msg}");
    assert!(msg.contains("FMU file not found"), "{msg}");
    assert!(msg.contains("does_not_exist.fmu"), "{msg}");
}

#[test]
fn unknown_component_in_connection() {
    assert_error(
        "unknown_component.ssd",
        &["unknown_component.ssd:8", "unknown component 'nosuch'"],
    );
}

#[test]
fn a_connector_that_is_neither_declared_nor_a_variable_is_an_error() {
    assert_error(
        "unknown_connector.ssd",
        &[
            "unknown_connector.ssd:14",
            "a.yy -> b.u",
            "has no variable 'yy'",
        ],
    );
}

#[test]
fn an_undeclared_connector_of_a_real_variable_is_accepted_with_a_warning() {
    // `a` declares u and y; the connection uses its (real) variable y under a declared name
    // on one side and an undeclared one on the other.
    let text = std::fs::read_to_string(data("unknown_connector.ssd"))
        .unwrap()
        .replace("startConnector=\"yy\"", "startConnector=\"y\"")
        .replace(
            "<ssd:Connector name=\"y\" kind=\"output\"><ssc:Real/></ssd:Connector>",
            "",
        );
    let (_dir, path) = write_temp_ssd(&text);
    let result = system::load(&path, &mut MockLoader::standard());
    let sys = result.expect("an undeclared connector is a warning, not an error");
    let joined = sys.warnings.join("\n");
    assert!(
        joined.contains("component 'a' declares only the ssd:Connectors u")
            && joined.contains("undeclared connectors 'y'"),
        "{joined}"
    );
}

#[test]
fn connection_from_an_input_is_a_causality_error() {
    assert_error(
        "causality_mismatch.ssd",
        &[
            "causality_mismatch.ssd:9",
            "a.u -> b.u",
            "causality input, expected output",
        ],
    );
    assert_error(
        "output_to_output.ssd",
        &["a.y -> b.y", "causality output, expected input"],
    );
}

#[test]
fn connection_between_integer_and_real_is_a_type_error() {
    assert_error(
        "type_mismatch.ssd",
        &[
            "type_mismatch.ssd:9",
            "c.count -> f.u",
            "type mismatch, Integer -> Real",
        ],
    );
}

#[test]
fn input_with_two_sources() {
    assert_error(
        "two_sources.ssd",
        &[
            "two_sources.ssd:11",
            "f.u has two sources",
            "a.y (line 10)",
            "b.y (line 11)",
        ],
    );
}

#[test]
fn parameter_bindings_to_outputs_and_wrong_types_are_errors() {
    assert_error(
        "bad_parameter.ssd",
        &[
            "bad_parameter.ssd:11",
            "'f.y'",
            "causality output",
            "only parameters, inputs and variables with initial",
        ],
    );
    // The unknown name on line 12 is not an error (SSP: ignored), see below.
    assert_eq!(errors_of("bad_parameter.ssd").len(), 1);
    assert_error(
        "bad_parameter_type.ssd",
        &[
            "bad_parameter_type.ssd:13",
            "f.tau",
            "does not fit a Real variable",
        ],
    );
}

#[test]
fn parameter_names_that_match_nothing_are_ignored_with_a_warning() {
    // SSP 1.0: names in a parameter source without a matching variable are ignored.
    let sys = system::load(
        &data("unknown_parameter_component.ssd"),
        &mut MockLoader::standard(),
    )
    .unwrap();
    assert!(
        sys.warnings
            .iter()
            .any(|w| w.contains("unknown_parameter_component.ssd:14")
                && w.contains("unknown component 'ghost'")
                && w.ends_with("ignored")),
        "{:?}",
        sys.warnings
    );
    let f = sys.component_index("f").unwrap();
    assert_eq!(sys.components[f].bindings.len(), 1, "f.tau is still bound");
    let (_d, path) = write_temp_ssd(&ssd_document(&format!(
        r#"<ssd:Elements><ssd:Component name="f" source="first_order.fmu">{}</ssd:Component></ssd:Elements>"#,
        exocosim::system::mock::real_parameters(&[("nosuch", 1.0), ("tau", 2.0)])
    )));
    let sys = system::load(&path, &mut MockLoader::standard()).unwrap();
    assert_eq!(sys.warnings.len(), 1, "{:?}", sys.warnings);
    assert!(sys.warnings[0].contains("'nosuch': component 'f' has no such variable; ignored"));
}

#[test]
fn connection_direction_follows_causality_not_start_and_end() {
    // Written end → start, once between bare components (oriented by the FMU causalities)
    // and once into a subsystem whose connector kinds say which way data flows.
    let (_d, path) = write_temp_ssd(&ssd_document(
        r#"<ssd:Elements>
  <ssd:Component name="a" source="first_order.fmu"/>
  <ssd:Component name="b" source="gain.fmu"/>
  <ssd:System name="sub">
    <ssd:Connectors><ssd:Connector name="in" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors>
    <ssd:Elements><ssd:Component name="g" source="gain.fmu"/></ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="g" startConnector="u" endConnector="in"/>
    </ssd:Connections>
  </ssd:System>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="b" startConnector="u" endElement="a" endConnector="y"/>
  <ssd:Connection startElement="sub" startConnector="in" endElement="a" endConnector="y"/>
</ssd:Connections>"#,
    ));
    let sys = system::load(&path, &mut MockLoader::standard()).unwrap();
    let mut conns: Vec<String> = sys
        .connections
        .iter()
        .map(|c| format!("{} -> {}", sys.describe(c.from), sys.describe(c.to)))
        .collect();
    conns.sort();
    assert_eq!(conns, ["a.y -> b.u", "a.y -> sub.g.u"]);
}

#[test]
fn a_connected_local_acts_as_an_output() {
    let mut loader = MockLoader::standard();
    let mut md = MockKind::FirstOrder.model_description();
    let mut state = md.variables[1].clone();
    state.name = "state".into();
    state.causality = exocosim::model_description::Causality::Local;
    md.variables.push(state);
    loader.insert(
        "with_local.fmu",
        MockModel::with_description(MockKind::FirstOrder, md),
    );
    let (_d, path) = write_temp_ssd(&ssd_document(&format!(
        r#"<ssd:Elements>
  <ssd:Component name="a" source="with_local.fmu">{}</ssd:Component>
  <ssd:Component name="g" source="gain.fmu">{}</ssd:Component>
</ssd:Elements>
<ssd:Connections><ssd:Connection startElement="a" startConnector="state" endElement="g" endConnector="u"/></ssd:Connections>"#,
        exocosim::system::mock::real_parameters(&[("x0", 4.0)]),
        exocosim::system::mock::real_parameters(&[("g", 0.5)]),
    )));
    let sys = system::load(&path, &mut loader).unwrap();
    let mut exec = Execution::new(sys, ExecutionConfig::default(), None, Vec::new()).unwrap();
    exec.initialize().unwrap();
    assert_eq!(exec.value("g.y"), Some(2.0));
}

#[test]
fn connection_to_a_variable_the_fmu_does_not_have() {
    assert_error(
        "missing_variable.ssd",
        &[
            "missing_variable.ssd:14",
            "a.y -> b.torque",
            "has no variable 'torque'",
            "first_order.fmu",
        ],
    );
}

#[test]
fn unconnected_input_connector_without_variable_is_a_warning() {
    let sys = system::load(
        &data("unconnected_input_connector.ssd"),
        &mut MockLoader::standard(),
    )
    .unwrap();
    assert_eq!(sys.warnings.len(), 1, "{:?}", sys.warnings);
    assert!(
        sys.warnings[0].contains("connector 'torque'"),
        "{:?}",
        sys.warnings
    );
    assert!(sys.warnings[0].contains("unconnected and ignored"));
}

#[test]
fn incompatible_units_are_an_error() {
    assert_error(
        "incompatible_units.ssd",
        &["a.y -> b.u", "'rad' and 'm' have different base units"],
    );
}

#[test]
fn check_reports_the_algebraic_loop_with_its_components() {
    let report = inspect::check(
        &data("algebraic_loop.ssd"),
        Algorithm::GaussSeidel,
        &mut MockLoader::standard(),
    );
    assert_eq!(report.errors.len(), 1, "{:?}", report.errors);
    assert!(
        report.errors[0].contains("between components spring, damper"),
        "{}",
        report.errors[0]
    );
    let report = inspect::check(
        &data("algebraic_loop.ssd"),
        Algorithm::Jacobi,
        &mut MockLoader::standard(),
    );
    assert!(report.errors.is_empty());
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.contains("Jacobi breaks it")),
        "{:?}",
        report.warnings
    );
    let ok = inspect::check(
        &data("../data/unconnected_input_connector.ssd"),
        Algorithm::GaussSeidel,
        &mut MockLoader::standard(),
    );
    assert!(ok.errors.is_empty());
    assert!(ok.summary.contains("ok, 1 components"), "{}", ok.summary);
}

#[test]
fn malformed_xml_names_the_file() {
    let (_d, path) = write_temp_ssd("<ssd:SystemStructureDescription");
    let err = system::load(&path, &mut MockLoader::standard()).unwrap_err();
    assert!(matches!(err, SystemError::Ssp(_)));
    assert!(
        err.to_string().contains("system.ssd: not well-formed XML"),
        "{err}"
    );
}

fn unit(name: &str, rad: i32, factor: f64) -> UnitDefinition {
    let mut u = UnitDefinition {
        name: name.into(),
        factor,
        ..Default::default()
    };
    u.exponents[7] = rad;
    u
}

/// `angle.fmu`: first order with `y` in rad; `deg_gain.fmu`: gain with `u`, `y` in deg.
fn unit_loader() -> MockLoader {
    let mut l = MockLoader::standard();
    let mut md = MockKind::FirstOrder.model_description();
    md.variables[1].unit = Some("rad".into());
    md.unit_definitions.push(unit("rad", 1, 1.0));
    l.insert(
        "angle.fmu",
        MockModel::with_description(MockKind::FirstOrder, md),
    );
    let mut md = MockKind::Gain.model_description();
    md.variables[0].unit = Some("deg".into());
    md.variables[1].unit = Some("deg".into());
    md.unit_definitions.push(unit("deg", 1, PI / 180.0));
    l.insert(
        "deg_gain.fmu",
        MockModel::with_description(MockKind::Gain, md),
    );
    l
}

const NESTED: &str = r#"
<ssd:Elements>
  <ssd:Component name="src" source="angle.fmu">
    <ssd:ParameterBindings><ssd:ParameterBinding source="params.ssv"/></ssd:ParameterBindings>
  </ssd:Component>
  <ssd:System name="leg">
    <ssd:Connectors>
      <ssd:Connector name="angle_in" kind="input"><ssc:Real unit="rad"/></ssd:Connector>
      <ssd:Connector name="out" kind="output"><ssc:Real/></ssd:Connector>
    </ssd:Connectors>
    <ssd:Elements>
      <ssd:Component name="knee" source="deg_gain.fmu"/>
      <ssd:Component name="enc" source="gain.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real unit="inc"/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startConnector="angle_in" endElement="knee" endConnector="u"/>
      <ssd:Connection startConnector="angle_in" endElement="enc" endConnector="u"/>
      <ssd:Connection startElement="knee" startConnector="y" endConnector="out"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:Component name="scaled" source="gain.fmu"/>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="src" startConnector="y" endElement="leg" endConnector="angle_in"/>
  <ssd:Connection startElement="leg" startConnector="out" endElement="scaled" endConnector="u">
    <ssc:LinearTransformation factor="2" offset="1"/>
  </ssd:Connection>
</ssd:Connections>
<ssd:ParameterBindings>
  <ssd:ParameterBinding>
    <ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="sys">
        <ssv:Parameters>
          <ssv:Parameter name="leg.knee.g"><ssv:Real value="0.5"/></ssv:Parameter>
        </ssv:Parameters>
      </ssv:ParameterSet>
    </ssd:ParameterValues>
  </ssd:ParameterBinding>
</ssd:ParameterBindings>
<ssd:Units>
  <ssc:Unit name="inc"><ssc:BaseUnit rad="1" factor="0.0015339807878856412"/></ssc:Unit>
</ssd:Units>
"#;

const PARAMS_SSV: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="src">
  <ssv:Parameters>
    <ssv:Parameter name="x0"><ssv:Real value="1.25"/></ssv:Parameter>
    <ssv:Parameter name="tau"><ssv:Real value="0.5"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"#;

fn check_nested_values(path: &Path) {
    let sys = system::load(path, &mut unit_loader()).unwrap();
    let names: Vec<&str> = sys.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["src", "leg.knee", "leg.enc", "scaled"]);
    assert_eq!(sys.connections.len(), 3);
    let cfg = ExecutionConfig {
        step_size: Some(0.1),
        stop_time: Some(0.5),
        log_inputs: true,
        ..ExecutionConfig::default()
    };
    let mut exec = Execution::new(sys, cfg, None, Vec::new()).unwrap();
    exec.initialize().unwrap();
    let src = exec.value("src.y").unwrap();
    assert_eq!(src, 1.25, "x0 from the .ssv file");
    let knee_u = exec.value("leg.knee.u").unwrap();
    assert!(
        (knee_u - src * 180.0 / PI).abs() < 1e-12,
        "rad -> deg: {knee_u}"
    );
    let enc_u = exec.value("leg.enc.u").unwrap();
    assert!(
        (enc_u - src * 4096.0 / (2.0 * PI)).abs() < 1e-9,
        "rad -> increments: {enc_u}"
    );
    let knee_y = exec.value("leg.knee.y").unwrap();
    assert!(
        (knee_y - 0.5 * knee_u).abs() < 1e-12,
        "system-level binding leg.knee.g"
    );
    let scaled_u = exec.value("scaled.u").unwrap();
    assert!(
        (scaled_u - (2.0 * knee_y + 1.0)).abs() < 1e-12,
        "linear transformation"
    );
    while exec.step().unwrap() {}
    let src = exec.value("src.y").unwrap();
    assert!((src - 1.25 * (-0.5f64 / 0.5).exp()).abs() < 1e-12);
}

#[test]
fn nested_systems_units_transformations_and_ssv_files() {
    let (dir, path) = write_temp_ssd(&ssd_document(NESTED));
    std::fs::write(dir.path().join("params.ssv"), PARAMS_SSV).unwrap();
    check_nested_values(&path);
}

#[test]
fn ssp_archive_with_resources() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = dir.path().join("leg.ssp");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&ssp).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    let ssd = ssd_document(NESTED)
        .replace("source=\"angle.fmu\"", "source=\"resources/angle.fmu\"")
        .replace("source=\"params.ssv\"", "source=\"resources/params.ssv\"");
    zip.start_file("SystemStructure.ssd", opts).unwrap();
    zip.write_all(ssd.as_bytes()).unwrap();
    zip.start_file("resources/params.ssv", opts).unwrap();
    zip.write_all(PARAMS_SSV.as_bytes()).unwrap();
    zip.start_file("resources/angle.fmu", opts).unwrap();
    zip.write_all(b"placeholder: the mock loader does not open it")
        .unwrap();
    zip.finish().unwrap();
    check_nested_values(&ssp);

    let spec = exocosim::ssp::load(&ssp).unwrap();
    let src = &spec.components[0].source;
    assert!(
        src.ends_with("resources/angle.fmu") && src.exists(),
        "{}",
        src.display()
    );
}

#[test]
fn ssp_archive_without_ssd_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = dir.path().join("empty.ssp");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&ssp).unwrap());
    zip.start_file("readme.txt", zip::write::SimpleFileOptions::default())
        .unwrap();
    zip.finish().unwrap();
    let err = system::load(&ssp, &mut MockLoader::standard())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("empty.ssp") && err.contains("no SystemStructure.ssd"),
        "{err}"
    );
}

#[test]
fn a_single_fmu_is_a_system_of_one_component() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = dir.path().join("first_order.fmu");
    std::fs::write(&fmu, b"mock").unwrap();
    let mut sys = system::load(&fmu, &mut MockLoader::standard()).unwrap();
    assert_eq!(sys.components.len(), 1);
    assert_eq!(sys.components[0].name, "first_order");
    sys.bind("x0", "3", "test").unwrap(); // bare names work for one FMU
    sys.bind("first_order.tau", "0.5", "test").unwrap();
    let err = sys.bind("first_order.y", "1", "test").unwrap_err();
    assert!(err.contains("only parameters, inputs"), "{err}");
    let mut exec = Execution::new(sys, ExecutionConfig::default(), None, Vec::new()).unwrap();
    exec.initialize().unwrap();
    assert_eq!(exec.value("first_order.y"), Some(3.0));
}

#[test]
fn info_lists_variables_units_components_and_connections() {
    let (dir, path) = write_temp_ssd(&ssd_document(NESTED));
    std::fs::write(dir.path().join("params.ssv"), PARAMS_SSV).unwrap();
    let text = inspect::info(&path, &mut unit_loader()).unwrap();
    assert!(text.contains("component leg.knee = deg_gain.fmu"), "{text}");
    assert!(
        text.lines()
            .any(|l| l.trim_start().starts_with("y") && l.contains("output") && l.contains("rad")),
        "{text}"
    );
    assert!(
        text.contains("src.y -> leg.knee.u  (y = 57.29577951308232 x + 0)"),
        "{text}"
    );
    assert!(
        text.contains("leg.knee.y -> scaled.u  (y = 2 x + 1)"),
        "{text}"
    );
    assert!(text.contains("bound: x0 = 1.25"), "{text}");
}

#[test]
fn example_systems_parse() {
    let systems = Path::new(env!("CARGO_MANIFEST_DIR")).join("../systems");
    let spec = exocosim::ssp::load(&systems.join("sea_wall.ssd")).unwrap();
    let names: Vec<&str> = spec.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["motor", "gear", "spring"]);
    assert_eq!(spec.connections.len(), 6);
    assert_eq!(spec.components[2].parameters[0].variable, "damping");
    assert_eq!(spec.stop_time, Some(1.0));
    assert!(
        spec.components[0]
            .source
            .ends_with("target/fmus/fmi2/Motor.fmu")
    );
    let scenario = exocosim::scenario::Scenario::load(&systems.join("current_step.yaml")).unwrap();
    assert_eq!(scenario.events.len(), 2);
}

#[test]
fn an_fmu_instantiable_once_per_process_cannot_back_two_components() {
    let mut loader = MockLoader::standard();
    let mut md = MockKind::Gain.model_description();
    md.co_simulation
        .as_mut()
        .unwrap()
        .can_be_instantiated_only_once_per_process = true;
    loader.insert("once.fmu", MockModel::with_description(MockKind::Gain, md));
    let (_d, path) = write_temp_ssd(&ssd_document(
        r#"<ssd:Elements><ssd:Component name="a" source="once.fmu"/><ssd:Component name="b" source="once.fmu"/></ssd:Elements>"#,
    ));
    let err = system::load(&path, &mut loader).unwrap_err().to_string();
    assert!(err.contains("components 'a' and 'b' both use"), "{err}");
    assert!(err.contains("only once per process"), "{err}");
}
