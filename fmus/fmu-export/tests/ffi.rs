//! The export layer driven through its C entry points, as a host would: state machine,
//! misuse, logging, FMU state, both standards.

mod lag_model;

use fmu_export::{fmi2, fmi3};
use lag_model::*;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::ptr::{null, null_mut};

/// Messages the host received: (status, category, message).
type Log = Vec<(c_int, String, String)>;

unsafe extern "C" fn log2(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let log = unsafe { &mut *(env as *mut Log) };
    let c = unsafe { CStr::from_ptr(category) }
        .to_string_lossy()
        .into_owned();
    let m = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    log.push((status, c, m));
}

unsafe extern "C" fn log3(
    env: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    unsafe { log2(env, null(), status, category, message) }
}

fn callbacks(log: &mut Log) -> Box<fmi2::Fmi2CallbackFunctions> {
    // The FMI 2.0 logger is variadic; on the x86-64 and AArch64 Linux ABIs a non-variadic
    // function taking the fixed arguments receives them identically (we never pass varargs).
    let logger: fmu_export::instance::Fmi2Logger = unsafe {
        std::mem::transmute::<
            unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char),
            fmu_export::instance::Fmi2Logger,
        >(log2)
    };
    Box::new(fmi2::Fmi2CallbackFunctions {
        logger: Some(logger),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: log as *mut Log as *mut c_void,
    })
}

const OK: c_int = 0;
const WARNING: c_int = 1;
const DISCARD: c_int = 2;
const ERROR: c_int = 3;

struct Fmu2 {
    c: *mut c_void,
    _cb: Box<fmi2::Fmi2CallbackFunctions>,
    log: Box<Log>,
}

impl Fmu2 {
    fn new() -> Fmu2 {
        let mut log = Box::new(Log::new());
        let cb = callbacks(&mut log);
        let name = CString::new("lag1").unwrap();
        let guid = CString::new("{lag-test-1}").unwrap();
        let c = unsafe {
            fmi2::instantiate::<Lag>(name.as_ptr(), 1, guid.as_ptr(), null(), &*cb, 0, 0)
        };
        assert!(!c.is_null());
        Fmu2 { c, _cb: cb, log }
    }
    fn init(&self) {
        unsafe {
            assert_eq!(
                fmi2::setup_experiment::<Lag>(self.c, 0, 0.0, 0.0, 0, 0.0),
                OK
            );
            assert_eq!(fmi2::enter_initialization_mode::<Lag>(self.c), OK);
            assert_eq!(fmi2::exit_initialization_mode::<Lag>(self.c), OK);
        }
    }
    fn set(&self, vr: u32, v: f64) -> c_int {
        unsafe { fmi2::set_real::<Lag>(self.c, &vr, 1, &v) }
    }
    fn get(&self, vr: u32) -> f64 {
        let mut v = f64::NAN;
        assert_eq!(unsafe { fmi2::get_real::<Lag>(self.c, &vr, 1, &mut v) }, OK);
        v
    }
    fn step(&self, t: f64, h: f64) -> c_int {
        unsafe { fmi2::do_step::<Lag>(self.c, t, h, 1) }
    }
    fn last_message(&self) -> String {
        self.log.last().map(|l| l.2.clone()).unwrap_or_default()
    }
}

impl Drop for Fmu2 {
    fn drop(&mut self) {
        unsafe { fmi2::free_instance::<Lag>(self.c) }
    }
}

#[test]
fn fmi2_lag_follows_the_analytic_solution() {
    let f = Fmu2::new();
    f.init();
    assert_eq!(f.set(U, 1.0), OK);
    let h = 0.01;
    for k in 0..100 {
        assert_eq!(f.step(k as f64 * h, h), OK);
    }
    let exact = 1.0 - (-1.0f64 / 0.1).exp();
    assert!(
        (f.get(Y) - exact).abs() < 1e-9,
        "y = {}, exact {exact}",
        f.get(Y)
    );
    assert!((f.get(fmu_export::TIME_VR) - 1.0).abs() < 1e-12);
}

#[test]
fn communication_step_does_not_change_the_trajectory() {
    let run = |h: f64| {
        let f = Fmu2::new();
        f.init();
        f.set(U, 1.0);
        let n = (0.5 / h).round() as usize;
        for k in 0..n {
            assert_eq!(f.step(k as f64 * h, h), OK);
        }
        f.get(Y)
    };
    let (a, b) = (run(1e-3), run(1e-2));
    assert!((a - b).abs() < 1e-12, "{a} vs {b}");
}

#[test]
fn feedthrough_output_follows_the_input_without_a_step() {
    let f = Fmu2::new();
    f.init();
    f.set(U, 3.0);
    assert_eq!(f.get(GAIN_OUT), 6.0);
    // k is tunable: allowed in step mode, takes effect at once.
    assert_eq!(f.set(K, 5.0), OK);
    assert_eq!(f.get(GAIN_OUT), 15.0);
}

#[test]
fn wrong_state_calls_return_error_and_say_why() {
    let f = Fmu2::new();
    assert_eq!(f.step(0.0, 0.1), ERROR);
    assert!(
        f.last_message()
            .contains("fmi2DoStep is not allowed in state Instantiated"),
        "{}",
        f.last_message()
    );
    // After an Error the instance is in the Error state until reset.
    assert_eq!(
        unsafe { fmi2::enter_initialization_mode::<Lag>(f.c) },
        ERROR
    );
    assert_eq!(unsafe { fmi2::reset::<Lag>(f.c) }, OK);
    f.init();
    assert_eq!(f.step(0.0, 0.1), OK);
    // A fixed parameter cannot change during the run.
    assert_eq!(f.set(TAU, 1.0), ERROR);
    assert!(
        f.last_message()
            .contains("`tau` (parameter fixed) cannot be set in state StepMode"),
        "{}",
        f.last_message()
    );
}

#[test]
fn null_and_freed_instances_are_refused_without_crashing() {
    unsafe {
        assert_eq!(fmi2::do_step::<Lag>(null_mut(), 0.0, 0.1, 1), ERROR);
        assert_eq!(fmi2::reset::<Lag>(null_mut()), ERROR);
        fmi2::free_instance::<Lag>(null_mut());
        let mut log = Log::new();
        let cb = callbacks(&mut log);
        let c = fmi2::instantiate::<Lag>(
            c"x".as_ptr(),
            1,
            c"{lag-test-1}".as_ptr(),
            null(),
            &*cb,
            0,
            0,
        );
        fmi2::free_instance::<Lag>(c);
        fmi2::free_instance::<Lag>(c); // repeated free
        assert_eq!(fmi2::do_step::<Lag>(c, 0.0, 0.1, 1), ERROR);
        let mut v = 0.0;
        assert_eq!(fmi2::get_real::<Lag>(c, &Y, 1, &mut v), ERROR);
        // An FMI 2.0 handle is not an FMI 3.0 instance.
        let c2 = fmi2::instantiate::<Lag>(
            c"x".as_ptr(),
            1,
            c"{lag-test-1}".as_ptr(),
            null(),
            &*cb,
            0,
            0,
        );
        assert_eq!(fmi3::reset::<Lag>(c2), ERROR);
        fmi2::free_instance::<Lag>(c2);
    }
}

#[test]
fn instantiate_rejects_wrong_guid_type_and_null_callbacks() {
    let mut log = Log::new();
    let cb = callbacks(&mut log);
    unsafe {
        let c = fmi2::instantiate::<Lag>(c"x".as_ptr(), 1, c"{other}".as_ptr(), null(), &*cb, 0, 0);
        assert!(c.is_null());
        let c = fmi2::instantiate::<Lag>(
            c"x".as_ptr(),
            0,
            c"{lag-test-1}".as_ptr(),
            null(),
            &*cb,
            0,
            0,
        );
        assert!(c.is_null());
        let c = fmi2::instantiate::<Lag>(
            c"x".as_ptr(),
            1,
            c"{lag-test-1}".as_ptr(),
            null(),
            null(),
            0,
            0,
        );
        assert!(c.is_null());
    }
    assert!(log[0].2.contains("GUID"), "{log:?}");
    assert!(log[1].2.contains("Model Exchange"), "{log:?}");
}

#[test]
fn nan_inputs_and_bad_parameters_name_the_variable() {
    let f = Fmu2::new();
    f.init();
    assert_eq!(f.set(U, f64::NAN), ERROR);
    assert!(
        f.last_message().contains("`u` set to NaN"),
        "{}",
        f.last_message()
    );

    let f = Fmu2::new();
    f.init();
    assert_eq!(f.set(U, 5000.0), ERROR);
    assert!(
        f.last_message()
            .contains("`u` = 5000 A is outside its allowed range [-1000, 1000] A"),
        "{}",
        f.last_message()
    );

    let f = Fmu2::new();
    unsafe {
        assert_eq!(fmi2::enter_initialization_mode::<Lag>(f.c), OK);
        assert_eq!(f.set(TAU, -0.5), OK, "checked at exit, not at set");
        assert_eq!(fmi2::exit_initialization_mode::<Lag>(f.c), ERROR);
    }
    assert!(
        f.last_message()
            .contains("parameter `tau` = -0.5 is invalid: must be > 0 s"),
        "{}",
        f.last_message()
    );

    let f = Fmu2::new();
    let bad: c_int = 7;
    assert_eq!(
        unsafe { fmi2::set_integer::<Lag>(f.c, &SHAPE_VR, 1, &bad) },
        ERROR
    );
    assert!(
        f.last_message()
            .contains("`shape` = 7 is not a Shape (allowed: 1 = linear, 2 = square)"),
        "{}",
        f.last_message()
    );
}

#[test]
fn a_panic_in_the_model_becomes_an_error() {
    let f = Fmu2::new();
    f.init();
    f.set(U, 666.0);
    assert_eq!(f.step(0.0, 0.1), ERROR);
    assert!(
        f.last_message()
            .contains("panic: the test model was asked to panic"),
        "{}",
        f.last_message()
    );
    assert_eq!(f.step(0.0, 0.1), ERROR, "the instance stays in Error");
}

#[test]
fn model_warnings_and_discards_reach_the_host() {
    let f = Fmu2::new();
    unsafe { fmi2::set_debug_logging::<Lag>(f.c, 1, 0, null()) };
    f.init();
    f.set(U, 777.0);
    assert_eq!(f.step(0.0, 0.1), WARNING);
    assert!(
        f.log
            .iter()
            .any(|l| l.0 == WARNING && l.1 == "logStatusWarning" && l.2 == "u is suspicious")
    );
    f.set(U, -999.0);
    assert_eq!(f.step(0.1, 0.1), DISCARD);
    assert_eq!(
        f.step(0.1, 0.1),
        ERROR,
        "after Discard FMI 2.0 is in stepFailed: no doStep"
    );
}

#[test]
fn debug_logging_categories_filter_messages() {
    let f = Fmu2::new();
    let cat = c"logStatusWarning".as_ptr();
    unsafe { assert_eq!(fmi2::set_debug_logging::<Lag>(f.c, 1, 1, &cat), OK) };
    f.init();
    f.set(U, 777.0);
    f.step(0.0, 0.1);
    assert_eq!(f.log.len(), 1);
    let unknown = c"logNothing".as_ptr();
    unsafe { assert_eq!(fmi2::set_debug_logging::<Lag>(f.c, 1, 1, &unknown), ERROR) };
    assert!(
        f.last_message()
            .contains("unknown log category `logNothing`")
    );
}

#[test]
fn messages_with_percent_signs_survive_a_formatting_host() {
    let f = Fmu2::new();
    let cat = c"log%d".as_ptr();
    unsafe { assert_eq!(fmi2::set_debug_logging::<Lag>(f.c, 1, 1, &cat), ERROR) };
    // The FMI 2.0 message is a printf format: the % is doubled so a formatting host prints
    // `log%d` and never reads a vararg that is not there.
    assert!(
        f.last_message().contains("unknown log category `log%%d`"),
        "{}",
        f.last_message()
    );
    // FMI 3.0 messages are plain text.
    let g = Fmu3::new(null());
    unsafe { assert_eq!(fmi3::set_debug_logging::<Lag>(g.i, true, 1, &cat), ERROR) };
    assert!(
        g.last_message().contains("unknown log category `log%d`"),
        "{}",
        g.last_message()
    );
}

#[test]
fn save_run_restore_rerun_is_identical() {
    let f = Fmu2::new();
    f.init();
    f.set(U, 1.0);
    for k in 0..10 {
        f.step(k as f64 * 0.01, 0.01);
    }
    let mut state: *mut c_void = null_mut();
    unsafe { assert_eq!(fmi2::get_fmu_state::<Lag>(f.c, &mut state), OK) };
    let mut first = Vec::new();
    for k in 10..30 {
        f.step(k as f64 * 0.01, 0.01);
        first.push(f.get(Y));
    }
    unsafe { assert_eq!(fmi2::set_fmu_state::<Lag>(f.c, state), OK) };
    assert!((f.get(fmu_export::TIME_VR) - 0.1).abs() < 1e-12);
    let mut second = Vec::new();
    for k in 10..30 {
        f.step(k as f64 * 0.01, 0.01);
        second.push(f.get(Y));
    }
    assert_eq!(first, second);

    // Serialize, deserialize into a fresh state, restore: same again.
    let mut size = 0usize;
    unsafe {
        assert_eq!(
            fmi2::serialized_fmu_state_size::<Lag>(f.c, state, &mut size),
            OK
        );
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2::serialize_fmu_state::<Lag>(f.c, state, bytes.as_mut_ptr().cast(), size),
            OK
        );
        let mut restored: *mut c_void = null_mut();
        assert_eq!(
            fmi2::deserialize_fmu_state::<Lag>(f.c, bytes.as_ptr().cast(), size, &mut restored),
            OK
        );
        assert_eq!(fmi2::set_fmu_state::<Lag>(f.c, restored), OK);
        let mut third = Vec::new();
        for k in 10..30 {
            f.step(k as f64 * 0.01, 0.01);
            third.push(f.get(Y));
        }
        assert_eq!(first, third);
        // A state whose build tag differs is rejected, not misread.
        bytes[12] ^= 0xff;
        let mut other: *mut c_void = null_mut();
        assert_eq!(
            fmi2::deserialize_fmu_state::<Lag>(f.c, bytes.as_ptr().cast(), size, &mut other),
            ERROR
        );
        assert!(
            f.last_message().contains("incompatible build"),
            "{}",
            f.last_message()
        );
        assert!(other.is_null());
        assert_eq!(fmi2::reset::<Lag>(f.c), OK);
        assert_eq!(fmi2::free_fmu_state::<Lag>(f.c, &mut restored), OK);
        assert!(restored.is_null());
        assert_eq!(fmi2::free_fmu_state::<Lag>(f.c, &mut state), OK);
        // Freeing NULL is allowed.
        assert_eq!(fmi2::free_fmu_state::<Lag>(f.c, &mut state), OK);
    }
}

#[test]
fn instances_are_independent() {
    let a = Fmu2::new();
    let b = Fmu2::new();
    a.init();
    b.init();
    a.set(U, 1.0);
    b.set(U, -1.0);
    a.step(0.0, 0.1);
    b.step(0.0, 0.1);
    assert!((a.get(Y) + b.get(Y)).abs() < 1e-15);
    assert!(a.get(Y) > 0.5);
}

#[test]
fn strings_booleans_and_enumerations_round_trip() {
    let f = Fmu2::new();
    unsafe {
        let s = c"renamed".as_ptr();
        assert_eq!(fmi2::set_string::<Lag>(f.c, &LABEL, 1, &s), OK);
        let two: c_int = 2;
        assert_eq!(fmi2::set_integer::<Lag>(f.c, &SHAPE_VR, 1, &two), OK);
    }
    f.init();
    unsafe {
        let mut p: *const c_char = null();
        assert_eq!(fmi2::get_string::<Lag>(f.c, &LABEL, 1, &mut p), OK);
        assert_eq!(CStr::from_ptr(p).to_str().unwrap(), "renamed");
        let mut e: c_int = 0;
        assert_eq!(fmi2::get_integer::<Lag>(f.c, &SHAPE_VR, 1, &mut e), OK);
        assert_eq!(e, 2);
        let mut b: c_int = 0;
        assert_eq!(fmi2::get_boolean::<Lag>(f.c, &ENABLED, 1, &mut b), OK);
        assert_eq!(b, 1);
        // Reading a Real through GetInteger names the variable.
        assert_eq!(fmi2::get_integer::<Lag>(f.c, &Y, 1, &mut e), ERROR);
    }
    assert!(
        f.last_message()
            .contains("value reference 3 is `y`, a Float64 variable"),
        "{}",
        f.last_message()
    );
}

// ------------------------------------------------------------------------------ FMI 3.0

struct Fmu3 {
    i: *mut c_void,
    log: Box<Log>,
}

impl Fmu3 {
    fn new(resource_path: *const c_char) -> Fmu3 {
        let mut log = Box::new(Log::new());
        let env = &mut *log as *mut Log as *mut c_void;
        let i = unsafe {
            fmi3::instantiate_co_simulation::<Lag>(
                c"lag3".as_ptr(),
                c"{lag-test-1}".as_ptr(),
                resource_path,
                false,
                false,
                false,
                false,
                null(),
                0,
                env,
                Some(log3),
                null_mut(),
            )
        };
        assert!(!i.is_null());
        Fmu3 { i, log }
    }
    fn init(&self) {
        unsafe {
            assert_eq!(
                fmi3::enter_initialization_mode::<Lag>(self.i, false, 0.0, 0.0, false, 0.0),
                OK
            );
            assert_eq!(fmi3::exit_initialization_mode::<Lag>(self.i), OK);
        }
    }
    fn step(&self, t: f64, h: f64) -> (c_int, bool, f64) {
        let (mut ev, mut term, mut early, mut last) = (true, true, true, f64::NAN);
        let s = unsafe {
            fmi3::do_step::<Lag>(
                self.i, t, h, true, &mut ev, &mut term, &mut early, &mut last,
            )
        };
        assert!(!ev && !early);
        (s, term, last)
    }
    fn last_message(&self) -> String {
        self.log.last().map(|l| l.2.clone()).unwrap_or_default()
    }
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        unsafe { fmi3::free_instance::<Lag>(self.i) }
    }
}

#[test]
fn fmi3_runs_with_a_null_resource_path() {
    let f = Fmu3::new(null());
    f.init();
    let u = 1.0;
    unsafe { assert_eq!(fmi3::set_float64::<Lag>(f.i, &U, 1, &u, 1), OK) };
    for k in 0..100 {
        let (s, term, last) = f.step(k as f64 * 0.01, 0.01);
        assert_eq!((s, term), (OK, false));
        assert!((last - (k + 1) as f64 * 0.01).abs() < 1e-12);
    }
    let mut y = 0.0;
    unsafe { assert_eq!(fmi3::get_float64::<Lag>(f.i, &Y, 1, &mut y, 1), OK) };
    assert!((y - (1.0 - (-10.0f64).exp())).abs() < 1e-9);
    // Enumerations go through Int64 in FMI 3.0; Int32 through Int32.
    let mut e = 0i64;
    let mut n = 0i32;
    unsafe {
        assert_eq!(fmi3::get_int64::<Lag>(f.i, &SHAPE_VR, 1, &mut e, 1), OK);
        assert_eq!(fmi3::get_int32::<Lag>(f.i, &STEPS, 1, &mut n, 1), OK);
    }
    assert_eq!((e, n), (1, 100));
}

#[test]
fn fmi3_checks_array_lengths_and_types() {
    let f = Fmu3::new(c"/nonexistent/resources/".as_ptr());
    f.init();
    let mut v = [0.0; 2];
    let vrs = [Y, GAIN_OUT];
    unsafe {
        assert_eq!(
            fmi3::get_float64::<Lag>(f.i, vrs.as_ptr(), 2, v.as_mut_ptr(), 1),
            ERROR
        )
    };
    assert!(
        f.last_message()
            .contains("nValues = 1 but nValueReferences = 2"),
        "{}",
        f.last_message()
    );
    let f = Fmu3::new(null());
    f.init();
    let mut n = 0i32;
    unsafe { assert_eq!(fmi3::get_int32::<Lag>(f.i, &SHAPE_VR, 1, &mut n, 1), ERROR) };
    assert!(
        f.last_message().contains("`shape`, a Enumeration variable"),
        "{}",
        f.last_message()
    );
}

#[test]
fn fmi3_unsupported_interfaces_say_why() {
    let f = Fmu3::new(null());
    unsafe {
        assert_eq!(
            fmi3::unsupported::<Lag>(f.i, "fmi3EnterEventMode", "this FMU has no Event Mode"),
            ERROR
        )
    };
    assert!(f.last_message().contains("no Event Mode"));
    let mut log = Log::new();
    let i = unsafe {
        fmi3::instantiate_unsupported::<Lag>(
            "fmi3InstantiateModelExchange",
            Some(log3),
            &mut log as *mut Log as *mut c_void,
        )
    };
    assert!(i.is_null());
    assert!(log[0].2.contains("only the Co-Simulation interface"));
    let f = Fmu3::new(null());
    f.init();
    unsafe { assert_eq!(fmi3::enter_step_mode::<Lag>(f.i), ERROR) };
}

#[test]
fn fmi3_reports_dependencies_and_state_round_trip() {
    let f = Fmu3::new(null());
    f.init();
    let mut n = 99usize;
    unsafe {
        assert_eq!(
            fmi3::get_number_of_variable_dependencies::<Lag>(f.i, GAIN_OUT, &mut n),
            OK
        );
        assert_eq!(n, 1);
        let (mut ed, mut ind, mut ei, mut kind) = (9usize, 0u32, 9usize, 0 as c_int);
        assert_eq!(
            fmi3::get_variable_dependencies::<Lag>(
                f.i, GAIN_OUT, &mut ed, &mut ind, &mut ei, &mut kind, 1
            ),
            OK
        );
        assert_eq!((ind, kind), (U, 5));
        assert_eq!(
            fmi3::get_number_of_variable_dependencies::<Lag>(f.i, Y, &mut n),
            OK
        );
        assert_eq!(n, 0);
    }
    let u = 2.0;
    unsafe { fmi3::set_float64::<Lag>(f.i, &U, 1, &u, 1) };
    f.step(0.0, 0.05);
    let mut s: *mut c_void = null_mut();
    unsafe { assert_eq!(fmi3::get_fmu_state::<Lag>(f.i, &mut s), OK) };
    f.step(0.05, 0.05);
    let mut y1 = 0.0;
    unsafe { fmi3::get_float64::<Lag>(f.i, &Y, 1, &mut y1, 1) };
    unsafe { assert_eq!(fmi3::set_fmu_state::<Lag>(f.i, s), OK) };
    f.step(0.05, 0.05);
    let mut y2 = 0.0;
    unsafe { fmi3::get_float64::<Lag>(f.i, &Y, 1, &mut y2, 1) };
    assert_eq!(y1, y2);
    unsafe {
        assert_eq!(fmi3::free_fmu_state::<Lag>(f.i, &mut s), OK);
        assert!(s.is_null());
    }
}

#[test]
fn fmi3_step_mismatched_time_is_an_error() {
    let f = Fmu3::new(null());
    f.init();
    let (s, _, _) = f.step(0.5, 0.1);
    assert_eq!(s, ERROR);
    assert!(
        f.last_message().contains("does not match the FMU's time 0"),
        "{}",
        f.last_message()
    );
}

#[test]
fn a_non_finite_output_after_a_step_is_an_error_naming_it() {
    // gain_out = k·u overflows: 1e308 · 10 = inf. Both standards refuse to hand it out.
    let f = Fmu2::new();
    f.init();
    assert_eq!(f.set(K, 1e308), OK);
    assert_eq!(f.set(U, 10.0), OK);
    assert_eq!(f.step(0.0, 0.01), ERROR);
    assert!(
        f.last_message()
            .contains("output `gain_out` = inf is not finite after the step to t = 0.01"),
        "{}",
        f.last_message()
    );
    // The instance is in the Error state: no further steps.
    assert_eq!(f.step(0.01, 0.01), ERROR);

    let f = Fmu3::new(null());
    f.init();
    let (k, u) = (1e308, -10.0);
    unsafe {
        assert_eq!(fmi3::set_float64::<Lag>(f.i, &K, 1, &k, 1), OK);
        assert_eq!(fmi3::set_float64::<Lag>(f.i, &U, 1, &u, 1), OK);
    }
    let (s, _, _) = f.step(0.0, 0.01);
    assert_eq!(s, ERROR);
    assert!(
        f.last_message().contains("output `gain_out` = -inf"),
        "{}",
        f.last_message()
    );
}

/// Serialize the instance's current state through the C API.
fn serialized_state(f: &Fmu2) -> Vec<u8> {
    let mut state: *mut c_void = null_mut();
    let mut size = 0usize;
    unsafe {
        assert_eq!(fmi2::get_fmu_state::<Lag>(f.c, &mut state), OK);
        assert_eq!(
            fmi2::serialized_fmu_state_size::<Lag>(f.c, state, &mut size),
            OK
        );
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2::serialize_fmu_state::<Lag>(f.c, state, bytes.as_mut_ptr().cast(), size),
            OK
        );
        assert_eq!(fmi2::free_fmu_state::<Lag>(f.c, &mut state), OK);
        bytes
    }
}

/// Deserialize through the C API: the status and, if accepted, the state freed again.
fn deserialize2(f: &Fmu2, bytes: &[u8]) -> c_int {
    let mut state: *mut c_void = null_mut();
    unsafe {
        let s =
            fmi2::deserialize_fmu_state::<Lag>(f.c, bytes.as_ptr().cast(), bytes.len(), &mut state);
        if s == OK {
            assert_eq!(fmi2::free_fmu_state::<Lag>(f.c, &mut state), OK);
        } else {
            assert!(state.is_null());
        }
        s
    }
}

#[test]
fn every_single_bit_flip_of_a_serialized_state_is_refused() {
    let f = Fmu2::new();
    f.init();
    f.set(U, 1.0);
    for k in 0..5 {
        f.step(k as f64 * 0.01, 0.01);
    }
    let good = serialized_state(&f);
    assert_eq!(deserialize2(&f, &good), OK);
    let mut refused = 0;
    for byte in 0..good.len() {
        for bit in 0..8 {
            let mut bad = good.clone();
            bad[byte] ^= 1 << bit;
            let status = deserialize2(&f, &bad);
            assert_eq!(status, ERROR, "flip of bit {bit} in byte {byte} accepted");
            refused += 1;
            // A refused deserialization puts the instance in Error; reset brings it back.
            unsafe { assert_eq!(fmi2::reset::<Lag>(f.c), OK) };
        }
    }
    assert_eq!(refused, 8 * good.len());
    // Truncated and extended states are refused too.
    assert_eq!(deserialize2(&f, &good[..good.len() - 1]), ERROR);
    let mut longer = good.clone();
    longer.push(0);
    assert_eq!(deserialize2(&f, &longer), ERROR);
    assert!(
        f.last_message().contains("checksum"),
        "{}",
        f.last_message()
    );
}

/// CRC-32 (IEEE), table-driven: an implementation independent of the export layer's
/// bitwise one, to forge states whose checksum is right but whose content is not.
fn crc32(bytes: &[u8]) -> u32 {
    let table: Vec<u32> = (0..256u32)
        .map(|n| {
            (0..8).fold(n, |c, _| {
                if c & 1 == 1 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                }
            })
        })
        .collect();
    !bytes.iter().fold(!0u32, |c, &b| {
        table[((c ^ u32::from(b)) & 0xff) as usize] ^ (c >> 8)
    })
}

/// Replace the first occurrence of `from` (8 bytes of an f64) and fix the checksum.
fn forge(good: &[u8], from: f64, to: f64) -> Vec<u8> {
    let mut bytes = good[..good.len() - 4].to_vec();
    let pattern = from.to_le_bytes();
    let at = bytes
        .windows(8)
        .position(|w| w == pattern)
        .expect("value in the state");
    bytes[at..at + 8].copy_from_slice(&to.to_le_bytes());
    let crc = crc32(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    bytes
}

#[test]
fn a_state_with_a_valid_checksum_but_invalid_content_is_refused_naming_the_variable() {
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926, "CRC-32 check value");
    let f = Fmu2::new();
    f.init();
    f.set(U, 0.75);
    f.step(0.0, 0.01);
    let good = serialized_state(&f);
    // The checksum the FMU wrote is the standard CRC-32 of everything before it.
    let stored = u32::from_le_bytes(good[good.len() - 4..].try_into().unwrap());
    assert_eq!(stored, crc32(&good[..good.len() - 4]));
    for (from, to, expected) in [
        (0.1, -1.0, "parameter `tau` = -1 is invalid: must be > 0 s"),
        (0.1, f64::NAN, "`tau` = NaN must be finite"),
        (
            0.75,
            5000.0,
            "`u` = 5000 A is outside its allowed range [-1000, 1000] A",
        ),
        (0.75, f64::INFINITY, "`u` = inf is not finite"),
    ] {
        let forged = forge(&good, from, to);
        assert_eq!(deserialize2(&f, &forged), ERROR, "{expected}");
        let msg = f.last_message();
        assert!(
            msg.contains("invalid FMU state") && msg.contains(expected),
            "{msg}"
        );
        unsafe { assert_eq!(fmi2::reset::<Lag>(f.c), OK) };
    }
    // An untouched forgery (same bytes, recomputed checksum) is accepted.
    assert_eq!(deserialize2(&f, &forge(&good, 0.1, 0.1)), OK);
}

// ------------------------------------------------------------- the Float64 fast path
// SetReal/SetFloat64 of an input and GetReal/GetFloat64 take a per-value-reference table
// resolved at instantiation; everything it does not accept must reach the full checks.

#[test]
fn float64_inputs_are_accepted_up_to_their_bounds_and_refused_past_them() {
    let cases = [
        (1000.0, None),
        (-1000.0, None),
        (-0.0, None),
        (f64::MIN_POSITIVE, None),
        (
            1000f64.next_up(),
            Some("outside its allowed range [-1000, 1000] A"),
        ),
        (
            (-1000f64).next_down(),
            Some("outside its allowed range [-1000, 1000] A"),
        ),
        (f64::MAX, Some("outside its allowed range")),
        (f64::INFINITY, Some("`u` set to inf; values must be finite")),
        (
            f64::NEG_INFINITY,
            Some("`u` set to -inf; values must be finite"),
        ),
        (f64::NAN, Some("`u` set to NaN; values must be finite")),
    ];
    for (x, refusal) in cases {
        let f2 = Fmu2::new();
        f2.init();
        let f3 = Fmu3::new(null());
        f3.init();
        let s3 = unsafe { fmi3::set_float64::<Lag>(f3.i, &U, 1, &x, 1) };
        for (status, message) in [(f2.set(U, x), f2.last_message()), (s3, f3.last_message())] {
            match refusal {
                None => assert_eq!(status, OK, "u = {x}: {message}"),
                Some(why) => {
                    assert_eq!(status, ERROR, "u = {x} must be refused");
                    assert!(message.contains(why), "u = {x}: {message}");
                }
            }
        }
        if refusal.is_none() {
            assert_eq!(f2.get(U).to_bits(), x.to_bits());
            assert_eq!(f2.get(GAIN_OUT), 2.0 * x, "the set marks the outputs stale");
            // A refused value leaves the instance in Error: no more steps.
            assert_eq!(f2.step(0.0, 0.01), OK);
        } else {
            assert_eq!(f2.step(0.0, 0.01), ERROR, "u = {x}: Error state");
        }
    }
}

#[test]
fn float64_calls_that_are_not_in_range_inputs_get_the_full_checks() {
    let set2 = |f: &Fmu2, vrs: &[u32], xs: &[f64]| unsafe {
        fmi2::set_real::<Lag>(f.c, vrs.as_ptr(), vrs.len(), xs.as_ptr())
    };
    // Several values in one call: an input and a tunable parameter (full path, `validate`).
    let f = Fmu2::new();
    f.init();
    assert_eq!(set2(&f, &[U, K], &[2.0, 4.0]), OK);
    assert_eq!(f.get(GAIN_OUT), 8.0);
    // Time, outputs, fixed parameters in Step Mode, other types and unknown references.
    let refused: [(u32, &str); 5] = [
        (
            fmu_export::TIME_VR,
            "`time` (value reference 0) is the independent variable",
        ),
        (Y, "`y` (output continuous) cannot be set in state StepMode"),
        (
            TAU,
            "`tau` (parameter fixed) cannot be set in state StepMode",
        ),
        (
            SHAPE_VR,
            "value reference 8 is `shape`, a Enumeration variable",
        ),
        (999, "unknown value reference 999 for Lag"),
    ];
    for (vr, why) in refused {
        let f = Fmu2::new();
        f.init();
        assert_eq!(set2(&f, &[U, vr], &[1.0, 1.0]), ERROR, "{why}");
        assert!(f.last_message().contains(why), "{}", f.last_message());
        assert_eq!(
            f.get(U),
            1.0,
            "the values before the refused one are written"
        );
    }
    // An input set before initialization reaches the outputs computed at its end.
    let f = Fmu2::new();
    assert_eq!(f.set(U, 3.0), OK);
    f.init();
    assert_eq!(f.get(GAIN_OUT), 6.0);
    // After Terminate no variable may be set.
    assert_eq!(unsafe { fmi2::terminate::<Lag>(f.c) }, OK);
    assert_eq!(f.set(U, 1.0), ERROR);
    assert!(
        f.last_message()
            .contains("fmi2SetReal is not allowed in state Terminated"),
        "{}",
        f.last_message()
    );
}

#[test]
fn one_float64_get_reads_time_outputs_and_inputs_and_refuses_other_references() {
    let f = Fmu3::new(null());
    f.init();
    let u = 1.5;
    unsafe { assert_eq!(fmi3::set_float64::<Lag>(f.i, &U, 1, &u, 1), OK) };
    assert_eq!(f.step(0.0, 0.25).0, OK);
    let vrs = [Y, fmu_export::TIME_VR, GAIN_OUT, U, TAU];
    let mut v = [f64::NAN; 5];
    assert_eq!(
        unsafe { fmi3::get_float64::<Lag>(f.i, vrs.as_ptr(), 5, v.as_mut_ptr(), 5) },
        OK
    );
    assert!(v[0] > 0.0 && v[0] < u, "y lags u: {}", v[0]);
    assert_eq!(v[1..], [0.25, 3.0, 1.5, 0.1]);
    for (vr, why) in [
        (STEPS, "value reference 9 is `steps`, a Int32 variable"),
        (4096, "unknown value reference 4096 for Lag"),
    ] {
        let mut x = 0.0;
        assert_eq!(
            unsafe { fmi3::get_float64::<Lag>(f.i, &vr, 1, &mut x, 1) },
            ERROR
        );
        assert!(f.last_message().contains(why), "{}", f.last_message());
    }
}
