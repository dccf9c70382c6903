//! Import layer error handling and parser leniency: buffer lengths, missing functions,
//! malformed or illegal model descriptions (errors name the line and variable), missing
//! binaries; plus the `Send`/not-`Sync` guarantees of instances.

mod import_support;

use std::sync::Arc;

use exocosim::import::{Fmi2Instance, Fmi3Instance, Fmu, ImportError, parse_model_description};
use exocosim::instance::{CoSimInstance, FmuError};
use exocosim::model_description::{Causality, DeclaredType, FmiVersion, Variability};
use import_support::{FMI2, FMI3, fmu_path, test_fmus, write_fmu};

// ---- static guarantees -------------------------------------------------------------

const fn assert_send<T: Send + ?Sized>() {}
const _: () = assert_send::<Fmi2Instance>();
const _: () = assert_send::<Fmi3Instance>();
const _: () = assert_send::<Box<dyn CoSimInstance>>();
const fn assert_send_sync<T: Send + Sync>() {}
const _: () = assert_send_sync::<Fmu>(); // one Arc<Fmu> may serve instances on many threads

/// Compile-time "is not Sync": if `T: Sync`, `<T as NotSync<_>>::CHECK` is ambiguous
/// (two impls apply) and this file does not compile.
trait NotSync<A> {
    const CHECK: () = ();
}
impl<T: ?Sized> NotSync<()> for T {}
#[allow(dead_code)]
struct IfSync;
impl<T: ?Sized + Sync> NotSync<IfSync> for T {}
const _: () = <Fmi2Instance as NotSync<_>>::CHECK;
const _: () = <Fmi3Instance as NotSync<_>>::CHECK;

// ---- runtime errors ----------------------------------------------------------------

fn load(version: &str, name: &str) -> Arc<Fmu> {
    Arc::new(Fmu::load(&fmu_path(test_fmus(), version, name)).unwrap_or_else(|e| panic!("{e}")))
}

#[test]
fn wrong_buffer_length_is_an_error_not_ub() {
    for version in [FMI2, FMI3] {
        let fmu = load(version, "TypesAll");
        let mut inst = fmu.instantiate("buffers", false).unwrap();
        let md = inst.model_description().clone();
        let v = |n: &str| md.variable(n).unwrap().value_reference;
        let (r, i, b, s) = if version == FMI2 {
            (v("r_out"), v("i_out"), v("b_out"), v("s_out"))
        } else {
            (v("f64_out"), v("i32_out"), v("b_out"), v("s_out"))
        };
        let e = inst.get_real(&[r, r], &mut [0.0]).unwrap_err().to_string();
        assert!(
            e.contains("buffers:") && e.contains("2 value references but a buffer of 1"),
            "{e}"
        );
        assert!(inst.set_real(&[r], &[1.0, 2.0]).is_err());
        assert!(inst.get_integer(&[i], &mut []).is_err());
        assert!(inst.set_integer(&[], &[1]).is_err());
        assert!(inst.get_boolean(&[b, b, b], &mut [false; 2]).is_err());
        assert!(inst.set_boolean(&[b], &[]).is_err());
        assert!(inst.get_string(&[s], &mut []).is_err());
        assert!(inst.set_string(&[s, s], &["x".into()]).is_err());
        // nothing reached the FMU: a correct call still works
        let mut one = [0.0];
        inst.get_real(&[r], &mut one).unwrap();
    }
}

#[test]
fn missing_state_function_is_named() {
    // Declares canGetAndSetFMUstate but exports no fmi2GetFMUstate.
    let fmu = load(FMI2, "TypesAllNoState");
    let mut inst = fmu.instantiate("nostate", false).unwrap();
    assert!(!inst.can_save_state());
    match inst.save_state() {
        Err(FmuError::MissingFunction { instance, function }) => {
            assert_eq!(instance, "nostate");
            assert_eq!(function, "fmi2GetFMUstate");
        }
        other => panic!("expected MissingFunction, got {other:?}"),
    }
    let e = inst.deserialize_state(&[0; 8]).unwrap_err().to_string();
    assert_eq!(
        e,
        "nostate: the FMU does not export fmi2DeSerializeFMUstate, which this run needs"
    );
    // the rest of the FMU works
    inst.enter_initialization_mode(0.0, None, None).unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.do_step(0.0, 0.1).unwrap();
}

#[test]
fn state_functions_without_the_capability_flag_are_refused() {
    // TypesAll (FMI 2.0) exports the functions but declares canGetAndSetFMUstate="false".
    let fmu = load(FMI2, "TypesAll");
    let mut inst = fmu.instantiate("undeclared", false).unwrap();
    assert!(!inst.can_save_state());
    let e = inst.save_state().unwrap_err().to_string();
    assert!(e.contains("does not declare canGetAndSetFMUstate"), "{e}");
}

#[test]
fn instantiated_only_once_per_process() {
    let fmu = load(FMI3, "CounterOnce");
    let first = fmu.instantiate("first", false).unwrap();
    assert_eq!(fmu.instance_count(), 1);
    let err = fmu
        .instantiate("second", false)
        .err()
        .expect("second instance refused");
    assert!(
        err.to_string()
            .contains("canBeInstantiatedOnlyOncePerProcess"),
        "{err}"
    );
    assert_eq!(fmu.instance_count(), 1);
    drop(first);
    assert_eq!(fmu.instance_count(), 0);
    fmu.instantiate("third", false).unwrap();
    // without the flag, several instances coexist
    let counter = load(FMI3, "Counter");
    let _a = counter.instantiate("a", false).unwrap();
    let _b = counter.instantiate("b", false).unwrap();
    assert_eq!(counter.instance_count(), 2);
}

#[test]
fn missing_binary_names_the_expected_path() {
    let xml = std::fs::read_to_string(
        import_support::c_fmu_sources()
            .join("fmi2")
            .join("Counter.xml"),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("NoLinux.fmu");
    write_fmu(&path, &xml, "binaries/win64/Counter.dll", b"MZ").unwrap();
    let err = Fmu::load(&path).unwrap_err();
    assert!(matches!(err, ImportError::MissingBinary { .. }), "{err:?}");
    let msg = err.to_string();
    let expected = std::path::Path::new("binaries")
        .join(exocosim::import::platform::FMI2)
        .join(format!(
            "Counter{}",
            exocosim::import::platform::LIBRARY_SUFFIX
        ));
    assert!(msg.contains(&expected.display().to_string()), "{msg}");
    assert!(msg.contains("NoLinux.fmu"), "{msg}");

    let xml3 = std::fs::read_to_string(
        import_support::c_fmu_sources()
            .join("fmi3")
            .join("Counter.xml"),
    )
    .unwrap();
    let path3 = dir.path().join("NoLinux3.fmu");
    write_fmu(&path3, &xml3, "binaries/x86_64-windows/Counter.dll", b"MZ").unwrap();
    let msg = Fmu::load(&path3).unwrap_err().to_string();
    let expected = std::path::Path::new("binaries")
        .join(exocosim::import::platform::FMI3)
        .join(format!(
            "Counter{}",
            exocosim::import::platform::LIBRARY_SUFFIX
        ));
    assert!(msg.contains(&expected.display().to_string()), "{msg}");
}

#[test]
fn not_a_zip_and_not_found_are_reported_with_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let bogus = dir.path().join("bogus.fmu");
    std::fs::write(&bogus, b"this is not a zip archive").unwrap();
    let err = Fmu::load(&bogus).unwrap_err();
    assert!(matches!(err, ImportError::Archive { .. }), "{err:?}");
    assert!(err.to_string().contains("bogus.fmu"), "{err}");
    let err = Fmu::load(&dir.path().join("absent.fmu")).unwrap_err();
    assert!(err.to_string().contains("absent.fmu"), "{err}");
}

#[test]
fn malformed_xml_in_an_fmu_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Broken.fmu");
    let xml = "<?xml version=\"1.0\"?>\n<fmiModelDescription fmiVersion=\"2.0\" modelName=\"B\" guid=\"g\">\n  <ModelVariables>\n    <ScalarVariable name=\"a\" valueReference=\"0\">\n      <Real start=\"1\">\n    </ScalarVariable>\n  </ModelVariables>\n</fmiModelDescription>\n";
    write_fmu(&path, xml, "binaries/linux64/B.so", b"").unwrap();
    let err = Fmu::load(&path).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ImportError::Xml { line: 6, .. }), "{err:?}");
    assert!(
        msg.contains("Broken.fmu/modelDescription.xml:6: malformed XML"),
        "{msg}"
    );
}

#[test]
fn no_cosimulation_interface_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Me.fmu");
    let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="Me" guid="g">
  <ModelExchange modelIdentifier="Me"/>
  <ModelVariables/>
</fmiModelDescription>"#;
    write_fmu(&path, xml, "binaries/linux64/Me.so", b"").unwrap();
    let err = Fmu::load(&path).unwrap_err();
    assert!(
        matches!(err, ImportError::NotCoSimulation { .. }),
        "{err:?}"
    );
}

// ---- model description checks -------------------------------------------------------

fn fmi2_doc(vars: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<fmiModelDescription fmiVersion=\"2.0\" modelName=\"M\" guid=\"g\">\n<CoSimulation modelIdentifier=\"M\"/>\n<ModelVariables>\n{vars}\n</ModelVariables>\n</fmiModelDescription>\n"
    )
}

fn fmi3_doc(vars: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<fmiModelDescription fmiVersion=\"3.0\" modelName=\"M\" instantiationToken=\"t\">\n<CoSimulation modelIdentifier=\"M\"/>\n<ModelVariables>\n{vars}\n</ModelVariables>\n</fmiModelDescription>\n"
    )
}

fn invalid(xml: &str) -> (u32, String) {
    match parse_model_description(xml) {
        Err(ImportError::Invalid { line, message, .. }) => (line, message),
        other => panic!("expected an Invalid error, got {other:?}"),
    }
}

#[test]
fn malformed_xml_names_the_line() {
    let xml = "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"M\" instantiationToken=\"t\">\n<ModelVariables>\n<Float64 name=\"a\" valueReference=\"0\"/>\n<Float64 name=\"b\" valueReference=\"1\" </ModelVariables>\n</fmiModelDescription>";
    match parse_model_description(xml) {
        Err(e @ ImportError::Xml { line: 4, .. }) => {
            assert!(
                e.to_string()
                    .starts_with("modelDescription.xml:4: malformed XML"),
                "{e}"
            )
        }
        other => panic!("expected an Xml error on line 4, got {other:?}"),
    }
}

#[test]
fn duplicate_value_reference_fmi3() {
    let xml = fmi3_doc(
        "<Float64 name=\"a\" valueReference=\"7\" causality=\"output\"/>\n<Int32 name=\"b\" valueReference=\"7\" causality=\"output\"/>",
    );
    let (line, msg) = invalid(&xml);
    assert_eq!(line, 6);
    assert!(
        msg.contains("\"b\"")
            && msg.contains("duplicate value reference 7")
            && msg.contains("\"a\" on line 5"),
        "{msg}"
    );
}

#[test]
fn duplicate_value_reference_fmi2_settable_aliases() {
    // Two inputs sharing a Real value reference cannot be aliases.
    let xml = fmi2_doc(
        "<ScalarVariable name=\"u1\" valueReference=\"3\" causality=\"input\"><Real start=\"0\"/></ScalarVariable>\n<ScalarVariable name=\"u2\" valueReference=\"3\" causality=\"input\"><Real start=\"0\"/></ScalarVariable>",
    );
    let (line, msg) = invalid(&xml);
    assert_eq!(line, 6);
    assert!(
        msg.contains("\"u2\"") && msg.contains("duplicate value reference 3"),
        "{msg}"
    );

    // An output and a local alias, and an Integer with the same number: all legal.
    let ok = fmi2_doc(
        "<ScalarVariable name=\"y\" valueReference=\"3\" causality=\"output\"><Real/></ScalarVariable>\n<ScalarVariable name=\"y_alias\" valueReference=\"3\"><Real/></ScalarVariable>\n<ScalarVariable name=\"n\" valueReference=\"3\" causality=\"output\" variability=\"discrete\"><Integer/></ScalarVariable>",
    );
    let md = parse_model_description(&ok).unwrap();
    assert_eq!(md.variables.len(), 3);
}

#[test]
fn illegal_causality_variability_initial_combinations() {
    // FMI 2.0: a continuous parameter
    let (line, msg) = invalid(&fmi2_doc(
        "<ScalarVariable name=\"p\" valueReference=\"0\" causality=\"parameter\" variability=\"continuous\"><Real start=\"1\"/></ScalarVariable>",
    ));
    assert_eq!(line, 5);
    assert!(
        msg.contains("\"p\"")
            && msg.contains("(line 5)")
            && msg.contains("Parameter")
            && msg.contains("Continuous"),
        "{msg}"
    );
    // FMI 2.0: a constant input
    let (_, msg) = invalid(&fmi2_doc(
        "<ScalarVariable name=\"u\" valueReference=\"0\" causality=\"input\" variability=\"constant\"><Real start=\"1\"/></ScalarVariable>",
    ));
    assert!(
        msg.contains("\"u\"") && msg.contains("inputs must be discrete or continuous"),
        "{msg}"
    );
    // FMI 2.0: an input may not have `initial`
    let (_, msg) = invalid(&fmi2_doc(
        "<ScalarVariable name=\"u\" valueReference=\"0\" causality=\"input\" initial=\"exact\"><Real start=\"1\"/></ScalarVariable>",
    ));
    assert!(msg.contains("initial=Exact is illegal"), "{msg}");
    // FMI 2.0: a continuous Integer
    let (_, msg) = invalid(&fmi2_doc(
        "<ScalarVariable name=\"n\" valueReference=\"0\" causality=\"output\" variability=\"continuous\"><Integer/></ScalarVariable>",
    ));
    assert!(
        msg.contains("only real (float) variables can be continuous"),
        "{msg}"
    );
    // FMI 2.0: a parameter without start
    let (_, msg) = invalid(&fmi2_doc(
        "<ScalarVariable name=\"p\" valueReference=\"0\" causality=\"parameter\" variability=\"fixed\"><Real/></ScalarVariable>",
    ));
    assert!(msg.contains("a start value is required"), "{msg}");
    // FMI 3.0: a tunable output; a calculated parameter with initial="exact"
    let (line, msg) = invalid(&fmi3_doc(
        "<Float64 name=\"ok\" valueReference=\"0\" causality=\"output\"/>\n<Float64 name=\"y\" valueReference=\"1\" causality=\"output\" variability=\"tunable\"/>",
    ));
    assert_eq!(line, 6);
    assert!(
        msg.contains("\"y\"") && msg.contains("outputs cannot be fixed or tunable"),
        "{msg}"
    );
    let (_, msg) = invalid(&fmi3_doc(
        "<Float64 name=\"c\" valueReference=\"0\" causality=\"calculatedParameter\" variability=\"fixed\" initial=\"exact\" start=\"1\"/>",
    ));
    assert!(
        msg.contains("\"c\"") && msg.contains("initial=Exact is illegal"),
        "{msg}"
    );
    // FMI 3.0: structuralParameter only in FMI 3.0
    let (_, msg) = invalid(&fmi2_doc(
        "<ScalarVariable name=\"s\" valueReference=\"0\" causality=\"structuralParameter\" variability=\"fixed\"><Integer start=\"1\"/></ScalarVariable>",
    ));
    assert!(msg.contains("only in FMI 3.0"), "{msg}");
}

#[test]
fn unsupported_version_and_bad_attributes() {
    let e = parse_model_description(
        "<fmiModelDescription fmiVersion=\"1.0\" modelName=\"M\" guid=\"g\"/>",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("fmiVersion=\"1.0\" is not supported"), "{e}");
    let (line, msg) = invalid(&fmi3_doc("<Float64 name=\"a\" valueReference=\"-1\"/>"));
    assert_eq!(line, 5);
    assert!(
        msg.contains("\"a\"") && msg.contains("not an unsigned 32-bit integer"),
        "{msg}"
    );
    let (_, msg) = invalid(&fmi3_doc(
        "<Float64 name=\"a\" valueReference=\"0\" causality=\"input\" start=\"fast\"/>",
    ));
    assert!(
        msg.contains("start=\"fast\" is not a valid Float64 value"),
        "{msg}"
    );
}

#[test]
fn lenient_fmi3_parsing_of_arrays_clocks_aliases_annotations_units() {
    let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Lenient" instantiationToken="tok"
    someVendorAttribute="ignored">
  <CoSimulation modelIdentifier="Lenient" canGetAndSetFMUState="true"
      providesIntermediateUpdate="false" hasEventMode="true" fixedInternalStepSize="0.001">
    <Annotations><Annotation type="x"><whatever/></Annotation></Annotations>
  </CoSimulation>
  <ModelExchange modelIdentifier="Lenient"/>
  <UnitDefinitions>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/>
      <DisplayUnit name="rpm" factor="9.549296585513721" inverse="false"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232" offset="0"/>
    </Unit>
    <Unit name="degC"><BaseUnit K="1" offset="273.15"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="AngularVelocity" quantity="AngularVelocity" unit="rad/s" min="-100" max="100"/>
    <ClockType name="Tick" intervalVariability="constant" intervalDecimal="0.1"/>
  </TypeDefinitions>
  <LogCategories><Category name="logEvents" description="events"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" tolerance="1e-6" stepSize="0.01"/>
  <Terminals><Terminal name="t"/></Terminals>
  <ModelVariables>
    <Float64 name="w" valueReference="1" causality="output" declaredType="AngularVelocity"
        displayUnit="rpm" nominal="10" newAttribute="x">
      <Alias name="w_alias" description="same value" displayUnit="deg/s"/>
      <Annotations><Annotation type="y"/></Annotations>
    </Float64>
    <Float64 name="matrix" valueReference="2" causality="parameter" variability="fixed" start="1 2 3 4">
      <Dimension start="2"/><Dimension start="2"/>
    </Float64>
    <Clock name="tick" valueReference="3" causality="input" declaredType="Tick"/>
    <Float64 name="T" valueReference="4" causality="input" unit="degC" start="INF"/>
    <UInt64 name="big" valueReference="5" causality="input" start="18446744073709551615"/>
    <Enumeration name="mode" valueReference="6" causality="input" declaredType="Modes" start="2"/>
    <FutureType name="z" valueReference="7"/>
    <Boolean name="flag" valueReference="8" causality="input" start="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="4 2" dependenciesKind="dependent dependent"/>
    <InitialUnknown valueReference="1"/>
    <EventIndicator valueReference="1"/>
  </ModelStructure>
</fmiModelDescription>
"#;
    let md = parse_model_description(xml).unwrap();
    assert_eq!(md.fmi_version, FmiVersion::Fmi3);
    let cs = md.co_simulation.as_ref().unwrap();
    assert!(cs.can_get_and_set_fmu_state && !cs.can_serialize_fmu_state);
    assert_eq!(md.unit_definitions.len(), 2);
    let rad_s = &md.unit_definitions[0];
    assert_eq!(rad_s.exponents, [0, 0, -1, 0, 0, 0, 0, 1]);
    assert_eq!(rad_s.display_units.len(), 2);
    assert_eq!(md.unit_definitions[1].offset, 273.15);
    // the array "matrix" and the unknown <FutureType> are not in the scalar list
    let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["w", "tick", "T", "big", "mode", "flag"]);
    let w = md.variable("w").unwrap();
    assert_eq!(w.unit.as_deref(), Some("rad/s"));
    assert_eq!((w.min, w.max), (Some(-100.0), Some(100.0)));
    assert_eq!(w.causality, Causality::Output);
    assert_eq!(w.variability, Variability::Continuous);
    assert_eq!(
        md.variable("tick").unwrap().declared_type,
        DeclaredType::Clock
    );
    assert_eq!(
        md.variable("tick").unwrap().variability,
        Variability::Discrete
    );
    use exocosim::model_description::StartValue;
    assert_eq!(
        md.variable("T").unwrap().start,
        Some(StartValue::Real(f64::INFINITY))
    );
    assert_eq!(
        md.variable("big").unwrap().start,
        Some(StartValue::Integer(-1))
    );
    assert_eq!(
        md.variable("flag").unwrap().start,
        Some(StartValue::Boolean(true))
    );
    // the dependency on the skipped array is dropped
    assert_eq!(md.outputs[0].dependencies, Some(vec![4]));
    assert_eq!(md.initial_unknowns[0].dependencies, None);
    assert_eq!(md.log_categories, ["logEvents"]);
    let de = md.default_experiment.as_ref().unwrap();
    assert_eq!((de.stop_time, de.tolerance), (Some(10.0), Some(1e-6)));
}

#[test]
fn fmi2_model_structure_index_out_of_range() {
    let xml = "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"M\" guid=\"g\">\n<ModelVariables>\n<ScalarVariable name=\"y\" valueReference=\"0\" causality=\"output\"><Real/></ScalarVariable>\n</ModelVariables>\n<ModelStructure><Outputs>\n<Unknown index=\"2\"/>\n</Outputs></ModelStructure>\n</fmiModelDescription>";
    let (line, msg) = invalid(xml);
    assert_eq!(line, 6);
    assert!(
        msg.contains("index 2 does not name a ScalarVariable (there are 1)"),
        "{msg}"
    );
}
