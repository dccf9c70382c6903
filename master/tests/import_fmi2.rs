//! Import layer, FMI 2.0: the C test FMUs of tests/c-fmus loaded through `Fmu::load` and
//! run alone with fixed steps through `CoSimInstance`, checked against hand-computed values.

mod import_support;

use std::sync::Arc;

use exocosim::import::Fmu;
use exocosim::instance::{CoSimInstance, StepOutcome};
use exocosim::model_description::{DeclaredType, FmiVersion};
use import_support::error_state::Captured;
use import_support::{FMI2, fmu_path, test_fmus};

fn load(name: &str) -> Arc<Fmu> {
    let path = fmu_path(test_fmus(), FMI2, name);
    Arc::new(Fmu::load(&path).unwrap_or_else(|e| panic!("{e}")))
}

fn vr(inst: &dyn CoSimInstance, name: &str) -> u32 {
    inst.model_description()
        .variable(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

fn start(inst: &mut dyn CoSimInstance) {
    inst.enter_initialization_mode(0.0, Some(1.0), None)
        .unwrap();
    inst.exit_initialization_mode().unwrap();
}

#[test]
fn types_all_model_description() {
    let fmu = load("TypesAll");
    let md = fmu.model_description();
    assert_eq!(md.fmi_version, FmiVersion::Fmi2);
    assert_eq!(md.model_name, "TypesAll");
    assert_eq!(md.instantiation_token, "{exocosim-TypesAll-fmi2-0001}");
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "TypesAll");
    assert!(!cs.can_get_and_set_fmu_state);
    assert_eq!(md.variables.len(), 10);
    // declaredType "Speed" carries the unit m/s
    assert_eq!(md.variable("r_in").unwrap().unit.as_deref(), Some("m/s"));
    assert_eq!(md.variable("r_out").unwrap().unit.as_deref(), Some("m/s"));
    assert_eq!(
        md.variable("e_in").unwrap().declared_type,
        DeclaredType::Enumeration
    );
    assert_eq!(md.unit_definitions[0].name, "m/s");
    assert_eq!(md.unit_definitions[0].exponents, [0, 1, -1, 0, 0, 0, 0, 0]);
    assert_eq!(md.unit_definitions[0].display_units[0].name, "km/h");
    assert_eq!(md.log_categories, ["logAll", "logStatusError"]);
    // Outputs: index 2 (r_out, vr 1) depends on index 1 (r_in, vr 0), …
    let deps: Vec<(u32, Vec<u32>)> = md
        .outputs
        .iter()
        .map(|u| (u.value_reference, u.dependencies.clone().unwrap()))
        .collect();
    assert_eq!(
        deps,
        [
            (1, vec![0]),
            (3, vec![2]),
            (5, vec![4]),
            (7, vec![6]),
            (9, vec![8])
        ]
    );
    assert_eq!(md.default_experiment.as_ref().unwrap().step_size, Some(0.1));
}

#[test]
fn types_all_feedthrough_every_type() {
    let fmu = load("TypesAll");
    let mut inst = fmu.instantiate("types", false).unwrap();
    let i = inst.as_mut();
    let (r_in, r_out) = (vr(i, "r_in"), vr(i, "r_out"));
    let (i_in, i_out) = (vr(i, "i_in"), vr(i, "i_out"));
    let (b_in, b_out) = (vr(i, "b_in"), vr(i, "b_out"));
    let (s_in, s_out) = (vr(i, "s_in"), vr(i, "s_out"));
    let (e_in, e_out) = (vr(i, "e_in"), vr(i, "e_out"));
    start(i);

    // start values: r_in 0.5, i_in 7, b_in false, s_in "abc", e_in red (1)
    let mut r = [0.0];
    i.get_real(&[r_out], &mut r).unwrap();
    assert_eq!(r, [2.0]);
    let mut ints = [0i64; 2];
    i.get_integer(&[i_out, e_out], &mut ints).unwrap();
    assert_eq!(ints, [20, 2]);
    let mut b = [false];
    i.get_boolean(&[b_out], &mut b).unwrap();
    assert_eq!(b, [true]);
    let mut s = [String::new()];
    i.get_string(&[s_out], &mut s).unwrap();
    assert_eq!(s[0], "abc-out");

    let mut t = 0.0;
    for k in 0..10 {
        let x = k as f64 * 0.75 - 2.0;
        let n = k as i64 * 5 - 20;
        let color = k as i64 % 3 + 1;
        let text = format!("step {k} ünïcode");
        i.set_real(&[r_in], &[x]).unwrap();
        i.set_integer(&[i_in, e_in], &[n, color]).unwrap();
        i.set_boolean(&[b_in], &[k % 2 == 0]).unwrap();
        i.set_string(&[s_in], std::slice::from_ref(&text)).unwrap();
        assert_eq!(i.do_step(t, 0.1).unwrap(), StepOutcome::Completed);
        t += 0.1;
        let mut rr = [0.0; 2];
        i.get_real(&[r_out, r_in], &mut rr).unwrap();
        assert_eq!(rr, [2.0 * x + 1.0, x]);
        i.get_integer(&[i_out, e_out], &mut ints).unwrap();
        assert_eq!(ints, [3 * n - 1, color % 3 + 1]);
        i.get_boolean(&[b_out], &mut b).unwrap();
        assert_eq!(b, [k % 2 != 0]);
        let mut ss = [String::new(), String::new()];
        i.get_string(&[s_out, s_in], &mut ss).unwrap();
        assert_eq!(ss, [format!("{text}-out"), text]);
    }
    inst.terminate().unwrap();
}

#[test]
fn set_integer_out_of_fmi2_range_is_an_error() {
    let fmu = load("TypesAll");
    let mut inst = fmu.instantiate("range", false).unwrap();
    let i_in = vr(inst.as_ref(), "i_in");
    let err = inst
        .set_integer(&[i_in], &[1 << 40])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("range") && err.contains("does not fit fmi2Integer"),
        "{err}"
    );
}

#[test]
fn counter_discrete_state_and_state_event() {
    let fmu = load("Counter");
    let mut inst = fmu.instantiate("counter", false).unwrap();
    let i = inst.as_mut();
    let (counter, x, below, event_time) = (
        vr(i, "counter"),
        vr(i, "x"),
        vr(i, "below"),
        vr(i, "event_time"),
    );
    start(i);
    let h = 0.1;
    for k in 1..=10 {
        let t = (k - 1) as f64 * h;
        assert_eq!(i.do_step(t, h).unwrap(), StepOutcome::Completed);
        let mut c = [0i64];
        i.get_integer(&[counter], &mut c).unwrap();
        assert_eq!(c, [k]);
        let mut r = [0.0; 2];
        i.get_real(&[x, event_time], &mut r).unwrap();
        let expected_x = (-(k as f64) * h).exp();
        assert!((r[0] - expected_x).abs() < 1e-12, "x at step {k}: {}", r[0]);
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
fn reset_returns_to_start_values() {
    let fmu = load("Counter");
    let mut inst = fmu.instantiate("reset", false).unwrap();
    let counter = vr(inst.as_ref(), "counter");
    start(inst.as_mut());
    for k in 0..3 {
        inst.do_step(k as f64 * 0.5, 0.5).unwrap();
    }
    inst.reset().unwrap();
    start(inst.as_mut());
    let mut c = [9i64];
    inst.get_integer(&[counter], &mut c).unwrap();
    assert_eq!(c, [0]);
    assert_eq!(inst.do_step(0.0, 0.5).unwrap(), StepOutcome::Completed);
}

#[test]
fn discarder_discard_restore_retry_and_serialize() {
    let fmu = load("Discarder");
    let mut inst = fmu.instantiate("discarder", false).unwrap();
    let i = inst.as_mut();
    let (y, steps) = (vr(i, "y"), vr(i, "steps"));
    assert!(i.can_save_state());
    start(i);
    assert_eq!(i.do_step(0.0, 0.05).unwrap(), StepOutcome::Completed);
    let before = i.save_state().unwrap();
    // 0.25 > max_step 0.1: the FMU advances 0.1 only and discards.
    assert_eq!(i.do_step(0.05, 0.25).unwrap(), StepOutcome::Discarded);
    let mut v = [0.0];
    i.get_real(&[y], &mut v).unwrap();
    assert!((v[0] - 0.15).abs() < 1e-12, "{v:?}");
    i.restore_state(before).unwrap();
    i.get_real(&[y], &mut v).unwrap();
    assert!((v[0] - 0.05).abs() < 1e-12, "{v:?}");
    // retry with admissible steps
    let mut t = 0.05;
    for h in [0.1, 0.1, 0.05] {
        assert_eq!(i.do_step(t, h).unwrap(), StepOutcome::Completed);
        t += h;
    }
    i.get_real(&[y], &mut v).unwrap();
    assert!((v[0] - 0.3).abs() < 1e-12, "{v:?}");

    // serialize the state saved at t = 0.05, restore it through deserialization
    let bytes = i.serialize_state(before).unwrap();
    assert!(!bytes.is_empty());
    i.free_state(before).unwrap();
    assert!(
        i.restore_state(before).is_err(),
        "freed state must be unknown"
    );
    let again = i.deserialize_state(&bytes).unwrap();
    i.restore_state(again).unwrap();
    i.get_real(&[y], &mut v).unwrap();
    assert!((v[0] - 0.05).abs() < 1e-12, "{v:?}");
    let mut n = [0i64];
    i.get_integer(&[steps], &mut n).unwrap();
    assert_eq!(n, [1]);
    // step from the restored time
    assert_eq!(i.do_step(0.05, 0.1).unwrap(), StepOutcome::Completed);
}

#[test]
fn discarder_requests_termination() {
    let fmu = load("Discarder");
    let mut inst = fmu.instantiate("terminating", false).unwrap();
    let terminate_at = vr(inst.as_ref(), "terminate_at");
    inst.set_real(&[terminate_at], &[0.2]).unwrap();
    start(inst.as_mut());
    assert_eq!(inst.do_step(0.0, 0.1).unwrap(), StepOutcome::Completed);
    assert_eq!(inst.do_step(0.1, 0.1).unwrap(), StepOutcome::Terminate);
}

#[test]
fn do_step_error_status_names_instance_function_and_status() {
    let fmu = load("Counter");
    let mut inst = fmu.instantiate("late", false).unwrap();
    start(inst.as_mut());
    // The FMU is at t = 0; a step from t = 5 is an error (fmi2Error).
    let err = inst.do_step(5.0, 0.1).unwrap_err().to_string();
    assert_eq!(err, "late: fmi2DoStep returned fmi2Error");
}

#[test]
fn variadic_logger_messages_arrive_in_tracing() {
    let captured = Captured::default();
    let writer = captured.clone();
    let subscriber = tracing_subscriber::fmt()
        .with_writer(move || writer.clone())
        .with_ansi(false)
        .with_max_level(tracing::Level::TRACE)
        .finish();
    let fmu = load("TypesAll");
    tracing::subscriber::with_default(subscriber, || {
        let mut inst = fmu.instantiate("logged", true).unwrap();
        let (s_in, i_in) = (vr(inst.as_ref(), "s_in"), vr(inst.as_ref(), "i_in"));
        // The argument itself contains conversion specifiers: they must not be expanded
        // a second time on the way to tracing.
        inst.set_string(&[s_in], &["50%s done %d".to_string()])
            .unwrap();
        inst.set_integer(&[i_in], &[42]).unwrap();
        start(inst.as_mut());
        // An error reported by the FMU through the logger (with a %g argument).
        assert!(inst.do_step(3.0, 0.1).is_err());
    });
    let text = String::from_utf8(captured.0.lock().unwrap().clone()).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("exit init:"))
        .unwrap_or_else(|| panic!("no exit-init message in:\n{text}"));
    assert!(
        line.contains("exit init: s_in=50%s done %d i_in=42"),
        "{line}"
    );
    assert!(line.contains("instance=\"logged\""), "{line}");
    assert!(line.contains("status=\"fmi2OK\""), "{line}");
    assert!(line.contains("category=\"logAll\""), "{line}");
    assert!(line.contains("INFO"), "{line}");
    let err_line = text
        .lines()
        .find(|l| l.contains("currentCommunicationPoint"))
        .unwrap_or_else(|| panic!("no doStep error message in:\n{text}"));
    assert!(
        err_line.contains("currentCommunicationPoint 3 is not the FMU time 0"),
        "{err_line}"
    );
    assert!(
        err_line.contains("ERROR") && err_line.contains("fmi2Error"),
        "{err_line}"
    );
}

#[test]
fn long_logger_messages_are_not_truncated() {
    let captured = Captured::default();
    let writer = captured.clone();
    let subscriber = tracing_subscriber::fmt()
        .with_writer(move || writer.clone())
        .with_ansi(false)
        .finish();
    let fmu = load("TypesAll");
    let long = format!("long:{}", "x".repeat(240));
    tracing::subscriber::with_default(subscriber, || {
        let mut inst = fmu.instantiate("long", true).unwrap();
        let s_in = vr(inst.as_ref(), "s_in");
        inst.set_string(&[s_in], std::slice::from_ref(&long))
            .unwrap();
        start(inst.as_mut());
    });
    let expected = format!("{}|end", [long.as_str(); 6].join("|"));
    assert!(expected.len() > 1024);
    let text = String::from_utf8(captured.0.lock().unwrap().clone()).unwrap();
    assert!(
        text.contains(&expected),
        "no {}-byte message in:\n{text}",
        expected.len()
    );
}

#[test]
fn instance_keeps_library_and_files_alive() {
    let fmu = load("Counter");
    let root = fmu.root().to_path_buf();
    let mut inst = fmu.instantiate("survivor", false).unwrap();
    drop(fmu); // the instance holds the last Arc<Fmu>
    assert!(root.join("modelDescription.xml").is_file());
    start(inst.as_mut());
    assert_eq!(inst.do_step(0.0, 0.1).unwrap(), StepOutcome::Completed);
    drop(inst); // terminate + free, then the library is unloaded and the files removed
    assert!(!root.exists(), "{} was not removed", root.display());
}

#[test]
fn load_from_unpacked_directory_and_move_between_threads() {
    let archive = fmu_path(test_fmus(), FMI2, "Counter");
    let dir = tempfile::tempdir().unwrap();
    zip::ZipArchive::new(std::fs::File::open(&archive).unwrap())
        .unwrap()
        .extract(dir.path())
        .unwrap();
    let fmu = Arc::new(Fmu::load(dir.path()).unwrap());
    assert_eq!(fmu.root(), dir.path());
    let mut inst = fmu.instantiate("threads", false).unwrap();
    let counter = vr(inst.as_ref(), "counter");
    start(inst.as_mut());
    // Send: step on another thread, read back on this one.
    let mut inst = std::thread::spawn(move || {
        inst.do_step(0.0, 0.1).unwrap();
        inst
    })
    .join()
    .unwrap();
    let mut c = [0i64];
    inst.get_integer(&[counter], &mut c).unwrap();
    assert_eq!(c, [1]);
    drop(inst);
    drop(fmu);
    assert!(
        dir.path().join("modelDescription.xml").is_file(),
        "a user directory is not removed"
    );
}

/// See [`import_support::error_state::no_terminate_in_the_error_state`].
#[test]
fn no_terminate_in_the_error_state_after_a_failed_exit_initialization() {
    import_support::error_state::no_terminate_in_the_error_state(&load("CounterFailsInit"), "fmi2");
}
