//! Forged serialized Motor states (issue 12): a state whose checksum was recomputed after
//! its content was changed must still not run with invalid content or hang.

use fmu_export::fmi2;
use motor_fmu::{MotorFmu, vr};
use std::ffi::{CStr, c_char, c_int, c_void};
use std::ptr::null_mut;

type Log = Vec<String>;

unsafe extern "C" fn log(
    env: *mut c_void,
    _name: *const c_char,
    _status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: env is the Log below; message is NUL-terminated (FMI 2.0 logger contract).
    let (log, msg) = unsafe { (&mut *(env as *mut Log), CStr::from_ptr(message)) };
    log.push(msg.to_string_lossy().into_owned());
}

/// CRC-32 (IEEE), written here independently of the export layer.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Replace every occurrence of `from` (an f64) in the body, then fix the checksum.
fn forge_all(good: &[u8], from: f64, to: f64, only: Option<usize>) -> Vec<u8> {
    let mut bytes = good[..good.len() - 4].to_vec();
    let pattern = from.to_le_bytes();
    let hits: Vec<usize> = (0..bytes.len() - 8)
        .filter(|&i| bytes[i..i + 8] == pattern)
        .collect();
    assert!(!hits.is_empty(), "{from} not in the state");
    for (n, &at) in hits.iter().enumerate() {
        if only.is_none_or(|k| k == n) {
            bytes[at..at + 8].copy_from_slice(&to.to_le_bytes());
        }
    }
    let crc = crc32(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    bytes
}

#[test]
fn forged_motor_states_are_refused_or_fail_fast() {
    let mut messages = Box::new(Log::new());
    // The FMI 2.0 logger is variadic; on the x86-64 and AArch64 Linux ABIs a non-variadic
    // function taking the fixed arguments receives them identically (no varargs are passed).
    let logger: fmu_export::instance::Fmi2Logger = unsafe {
        std::mem::transmute::<
            unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char),
            fmu_export::instance::Fmi2Logger,
        >(log)
    };
    let callbacks = fmi2::Fmi2CallbackFunctions {
        logger: Some(logger),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: &mut *messages as *mut Log as *mut c_void,
    };
    // SAFETY (whole test): one live instance, valid pointers for every call.
    unsafe {
        let c = fmi2::instantiate::<MotorFmu>(
            c"forged".as_ptr(),
            1,
            c"{exocosim-Motor-0.1.0-2}".as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(
            fmi2::setup_experiment::<MotorFmu>(c, 0, 0.0, 0.0, 0, 0.0),
            0
        );
        assert_eq!(fmi2::enter_initialization_mode::<MotorFmu>(c), 0);
        assert_eq!(fmi2::exit_initialization_mode::<MotorFmu>(c), 0);
        let i = 2.0;
        assert_eq!(
            fmi2::set_real::<MotorFmu>(c, &vr::CURRENT_COMMAND, 1, &i),
            0
        );
        assert_eq!(fmi2::do_step::<MotorFmu>(c, 0.0, 1e-3, 1), 0);
        let mut state: *mut c_void = null_mut();
        assert_eq!(fmi2::get_fmu_state::<MotorFmu>(c, &mut state), 0);
        let mut size = 0;
        assert_eq!(
            fmi2::serialized_fmu_state_size::<MotorFmu>(c, state, &mut size),
            0
        );
        let mut good = vec![0u8; size];
        assert_eq!(
            fmi2::serialize_fmu_state::<MotorFmu>(c, state, good.as_mut_ptr().cast(), size),
            0
        );
        let deserialize = |bytes: &[u8], out: &mut *mut c_void| {
            fmi2::deserialize_fmu_state::<MotorFmu>(c, bytes.as_ptr().cast(), bytes.len(), out)
        };
        let last = |m: &Log| m.last().cloned().unwrap_or_default();

        // The declared internal_step and the motor's own copy disagree: refused.
        let one_copy = forge_all(&good, 1e-4, 2e-4, Some(1));
        let mut s: *mut c_void = null_mut();
        assert_eq!(deserialize(&one_copy, &mut s), 3);
        assert!(
            last(&messages).contains("differ from its declared parameters"),
            "{}",
            last(&messages)
        );
        assert_eq!(fmi2::reset::<MotorFmu>(c), 0);

        // A negative resistance in both copies: refused naming the parameter.
        let negative = forge_all(&good, 0.573, -0.573, None);
        assert_eq!(deserialize(&negative, &mut s), 3);
        assert!(
            last(&messages).contains("terminal_resistance"),
            "{}",
            last(&messages)
        );
        assert_eq!(fmi2::reset::<MotorFmu>(c), 0);

        // The hang: a tiny (but in-range) internal step everywhere. The state is
        // consistent, so it restores; the next step is refused at once by the substep bound
        // instead of running 1e296 internal steps.
        let tiny = forge_all(&good, 1e-4, 1e-300, None);
        assert_eq!(deserialize(&tiny, &mut s), 0);
        assert_eq!(fmi2::set_fmu_state::<MotorFmu>(c, s), 0);
        let started = std::time::Instant::now();
        assert_eq!(fmi2::do_step::<MotorFmu>(c, 1e-3, 1e-3, 1), 3);
        assert!(started.elapsed().as_secs_f64() < 1.0);
        assert!(
            last(&messages).contains("internal steps"),
            "{}",
            last(&messages)
        );

        assert_eq!(fmi2::free_fmu_state::<MotorFmu>(c, &mut s), 0);
        assert_eq!(fmi2::free_fmu_state::<MotorFmu>(c, &mut state), 0);
        fmi2::free_instance::<MotorFmu>(c);
    }
}
