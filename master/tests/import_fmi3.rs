//! Import layer, FMI 3.0: the C test FMUs of tests/c-fmus loaded through `Fmu::load` and
//! run alone with fixed steps through `CoSimInstance`, checked against hand-computed values.

mod import_support;

use std::sync::Arc;

use exocosim::import::Fmu;
use exocosim::instance::{CoSimInstance, FmuError, StepOutcome};
use exocosim::model_description::{DeclaredType, FmiVersion, ValueKind};
use import_support::error_state::Captured;
use import_support::{FMI3, fmu_path, test_fmus};

fn load(name: &str) -> Arc<Fmu> {
    let path = fmu_path(test_fmus(), FMI3, name);
    Arc::new(Fmu::load(&path).unwrap_or_else(|e| panic!("{e}")))
}

fn vr(inst: &dyn CoSimInstance, name: &str) -> u32 {
    inst.model_description()
        .variable(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

fn vrs(inst: &dyn CoSimInstance, names: &[&str]) -> Vec<u32> {
    names.iter().map(|n| vr(inst, n)).collect()
}

fn start(inst: &mut dyn CoSimInstance) {
    inst.enter_initialization_mode(0.0, Some(1.0), None)
        .unwrap();
    inst.exit_initialization_mode().unwrap();
}

const INT_OUTS: [&str; 9] = [
    "i8_out", "u8_out", "i16_out", "u16_out", "i32_out", "u32_out", "i64_out", "u64_out", "e_out",
];
const INT_INS: [&str; 9] = [
    "i8_in", "u8_in", "i16_in", "u16_in", "i32_in", "u32_in", "i64_in", "u64_in", "e_in",
];

#[test]
fn types_all_model_description() {
    let fmu = load("TypesAll");
    let md = fmu.model_description();
    assert_eq!(md.fmi_version, FmiVersion::Fmi3);
    assert_eq!(md.instantiation_token, "{exocosim-TypesAll-fmi3-0001}");
    assert_eq!(md.variables.len(), 29);
    assert_eq!(
        md.variables[0].causality,
        exocosim::model_description::Causality::Independent
    );
    let ty = |n: &str| md.variable(n).unwrap().declared_type;
    assert_eq!(ty("f32_in"), DeclaredType::Float32);
    assert_eq!(ty("u64_out"), DeclaredType::UInt64);
    assert_eq!(ty("bin_in"), DeclaredType::Binary);
    assert_eq!(ty("bin_in").kind(), ValueKind::Other);
    assert_eq!(ty("e_in"), DeclaredType::Enumeration);
    // unit from the Float64Type "Speed"
    assert_eq!(md.variable("f64_in").unwrap().unit.as_deref(), Some("m/s"));
    // <Start value="abc"/> child of a String variable
    assert_eq!(
        md.variable("s_in").unwrap().start,
        Some(exocosim::model_description::StartValue::String(
            "abc".into()
        ))
    );
    assert!(md.co_simulation.as_ref().unwrap().can_get_and_set_fmu_state);
    assert_eq!(md.outputs.len(), 14);
    assert_eq!(md.outputs[0].value_reference, 1);
    assert_eq!(md.outputs[0].dependencies, Some(vec![0]));
}

#[test]
fn types_all_feedthrough_every_type() {
    let fmu = load("TypesAll");
    let mut inst = fmu.instantiate("types3", false).unwrap();
    let i = inst.as_mut();
    start(i);

    // Float32 and Float64 mixed in one request: grouped by declared type internally.
    let reals = vrs(i, &["f32_out", "f64_out", "f32_in", "f64_in"]);
    let mut r = [0.0; 4];
    i.get_real(&reals, &mut r).unwrap();
    assert_eq!(r, [1.5, 2.0, 0.25, 0.5]);

    let int_outs = vrs(i, &INT_OUTS);
    let mut ints = [0i64; 9];
    i.get_integer(&int_outs, &mut ints).unwrap();
    assert_eq!(ints, [2, 3, 4, 5, 6, 7, 8, 9, 2]);

    // Set extremes through mixed-type requests.
    let int_ins = vrs(i, &INT_INS);
    let values = [
        126,
        254,
        32766,
        65534,
        i64::from(i32::MAX) - 1,
        i64::from(u32::MAX) - 1,
        i64::MAX - 1,
        -2, // UInt64 bit pattern: u64::MAX - 1
        3,  // blue
    ];
    i.set_integer(&int_ins, &values).unwrap();
    i.set_real(&vrs(i, &["f64_in", "f32_in"]), &[-4.0, 0.125])
        .unwrap();
    i.set_boolean(&[vr(i, "b_in")], &[true]).unwrap();
    i.set_string(&[vr(i, "s_in")], &["xyz".to_string()])
        .unwrap();
    i.set_binary(&[vr(i, "bin_in")], &[vec![1, 2, 3, 4]])
        .unwrap();
    assert_eq!(i.do_step(0.0, 0.1).unwrap(), StepOutcome::Completed);

    i.get_integer(&int_outs, &mut ints).unwrap();
    assert_eq!(
        ints,
        [
            127,
            255,
            32767,
            65535,
            i64::from(i32::MAX),
            i64::from(u32::MAX),
            i64::MAX,
            -1, // u64::MAX
            1,  // blue → red
        ]
    );
    i.get_real(&reals, &mut r).unwrap();
    assert_eq!(r, [1.25, -7.0, 0.125, -4.0]);
    let mut b = [true];
    i.get_boolean(&[vr(i, "b_out")], &mut b).unwrap();
    assert_eq!(b, [false]);
    let mut s = [String::new()];
    i.get_string(&[vr(i, "s_out")], &mut s).unwrap();
    assert_eq!(s[0], "xyz-out");
    let mut bin = [Vec::new()];
    i.get_binary(&[vr(i, "bin_out")], &mut bin).unwrap();
    assert_eq!(bin[0], [4, 3, 2, 1]);

    // wrapping in the declared type: 127 + 1 → -128
    i.set_integer(&[vr(i, "i8_in")], &[127]).unwrap();
    let mut one = [0i64];
    i.get_integer(&[vr(i, "i8_out")], &mut one).unwrap();
    assert_eq!(one, [-128]);
}

#[test]
fn integer_values_outside_the_declared_type_are_rejected() {
    let fmu = load("TypesAll");
    let mut inst = fmu.instantiate("narrow", false).unwrap();
    let (i8_in, u16_in) = (vr(inst.as_ref(), "i8_in"), vr(inst.as_ref(), "u16_in"));
    let err = inst.set_integer(&[i8_in], &[300]).unwrap_err().to_string();
    assert!(
        err.contains("fmi3SetInt8") && err.contains("300") && err.contains("i8"),
        "{err}"
    );
    let err = inst.set_integer(&[u16_in], &[-1]).unwrap_err().to_string();
    assert!(err.contains("fmi3SetUInt16"), "{err}");
}

#[test]
fn value_kind_mismatch_and_unknown_vr_are_errors() {
    let fmu = load("TypesAll");
    let mut inst = fmu.instantiate("kinds", false).unwrap();
    let i8_out = vr(inst.as_ref(), "i8_out");
    let err = inst.get_real(&[i8_out], &mut [0.0]).unwrap_err();
    assert!(matches!(err, FmuError::Other { .. }));
    assert!(
        err.to_string().contains("is a Int8 variable, not Real"),
        "{err}"
    );
    let err = inst
        .get_boolean(&[999], &mut [false])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("999") && err.contains("not a scalar variable"),
        "{err}"
    );
}

#[test]
fn types_all_state_round_trip() {
    let fmu = load("TypesAll");
    let mut inst = fmu.instantiate("state3", false).unwrap();
    let i = inst.as_mut();
    let (f64_in, f64_out) = (vr(i, "f64_in"), vr(i, "f64_out"));
    start(i);
    i.set_real(&[f64_in], &[10.0]).unwrap();
    let saved = i.save_state().unwrap();
    let bytes = i.serialize_state(saved).unwrap();
    i.set_real(&[f64_in], &[-1.0]).unwrap();
    i.restore_state(saved).unwrap();
    let mut v = [0.0];
    i.get_real(&[f64_out], &mut v).unwrap();
    assert_eq!(v, [21.0]);
    i.set_real(&[f64_in], &[-1.0]).unwrap();
    let restored = i.deserialize_state(&bytes).unwrap();
    i.restore_state(restored).unwrap();
    i.get_real(&[f64_out], &mut v).unwrap();
    assert_eq!(v, [21.0]);
    // garbage is rejected by the FMU, and reported with the function name
    let err = i.deserialize_state(&[1, 2, 3]).unwrap_err().to_string();
    assert_eq!(err, "state3: fmi3DeserializeFMUState returned fmi3Error");
}

#[test]
fn counter_discrete_state_and_state_event() {
    let fmu = load("Counter");
    let mut inst = fmu.instantiate("counter3", false).unwrap();
    let i = inst.as_mut();
    let (counter, x, below, event_time) = (
        vr(i, "counter"),
        vr(i, "x"),
        vr(i, "below"),
        vr(i, "event_time"),
    );
    let time = vr(i, "time"); // the independent variable
    start(i);
    let h = 0.1;
    for k in 1..=10 {
        let t = (k - 1) as f64 * h;
        assert_eq!(i.do_step(t, h).unwrap(), StepOutcome::Completed);
        let mut c = [0i64];
        i.get_integer(&[counter], &mut c).unwrap();
        assert_eq!(c, [k]);
        let mut r = [0.0; 3];
        i.get_real(&[x, event_time, time], &mut r).unwrap();
        assert!((r[2] - k as f64 * h).abs() < 1e-12, "time {}", r[2]);
        assert!(
            (r[0] - (-(k as f64) * h).exp()).abs() < 1e-12,
            "x at step {k}: {}",
            r[0]
        );
        let crossed = k as f64 * h > std::f64::consts::LN_2;
        let mut b = [false];
        i.get_boolean(&[below], &mut b).unwrap();
        assert_eq!(b[0], crossed, "below at step {k}");
        if crossed {
            assert!(
                (r[1] - std::f64::consts::LN_2).abs() < 1e-12,
                "event time {}",
                r[1]
            );
        } else {
            assert_eq!(r[1], -1.0);
        }
    }
}

#[test]
fn discarder_discard_restore_retry() {
    let fmu = load("Discarder");
    let mut inst = fmu.instantiate("discarder3", false).unwrap();
    let i = inst.as_mut();
    let (y, max_step) = (vr(i, "y"), vr(i, "max_step"));
    i.set_real(&[max_step], &[0.2]).unwrap();
    start(i);
    let before = i.save_state().unwrap();
    assert_eq!(i.do_step(0.0, 0.5).unwrap(), StepOutcome::Discarded);
    let mut v = [0.0];
    i.get_real(&[y], &mut v).unwrap();
    assert!((v[0] - 0.2).abs() < 1e-12, "{v:?}");
    i.restore_state(before).unwrap();
    for k in 0..5 {
        assert_eq!(
            i.do_step(k as f64 * 0.1, 0.1).unwrap(),
            StepOutcome::Completed
        );
    }
    i.get_real(&[y], &mut v).unwrap();
    assert!((v[0] - 0.5).abs() < 1e-12, "{v:?}");
    i.free_state(before).unwrap();
}

#[test]
fn discarder_requests_termination() {
    let fmu = load("Discarder");
    let mut inst = fmu.instantiate("terminating3", false).unwrap();
    let terminate_at = vr(inst.as_ref(), "terminate_at");
    inst.set_real(&[terminate_at], &[0.2]).unwrap();
    start(inst.as_mut());
    assert_eq!(inst.do_step(0.0, 0.1).unwrap(), StepOutcome::Completed);
    assert_eq!(inst.do_step(0.1, 0.1).unwrap(), StepOutcome::Terminate);
}

#[test]
fn log_message_callback_reaches_tracing_with_instance_environment() {
    let captured = Captured::default();
    let writer = captured.clone();
    let subscriber = tracing_subscriber::fmt()
        .with_writer(move || writer.clone())
        .with_ansi(false)
        .with_max_level(tracing::Level::TRACE)
        .finish();
    let fmu = load("Discarder");
    tracing::subscriber::with_default(subscriber, || {
        let mut inst = fmu.instantiate("logged3", true).unwrap();
        start(inst.as_mut());
        assert_eq!(inst.do_step(0.0, 0.3).unwrap(), StepOutcome::Discarded);
    });
    let text = String::from_utf8(captured.0.lock().unwrap().clone()).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("exceeds max_step"))
        .unwrap_or_else(|| panic!("no discard message in:\n{text}"));
    assert!(
        line.contains("step size 0.3 exceeds max_step 0.1: advanced to t=0.1 only"),
        "{line}"
    );
    assert!(line.contains("instance=\"logged3\""), "{line}");
    assert!(line.contains("model=\"Discarder\""), "{line}");
    assert!(line.contains("status=\"fmi3Warning\""), "{line}");
    assert!(line.contains("category=\"logStatusDiscard\""), "{line}");
    assert!(line.contains("WARN"), "{line}");
}

/// See [`import_support::error_state::no_terminate_in_the_error_state`].
#[test]
fn no_terminate_in_the_error_state_after_a_failed_exit_initialization() {
    import_support::error_state::no_terminate_in_the_error_state(&load("CounterFailsInit"), "fmi3");
}
