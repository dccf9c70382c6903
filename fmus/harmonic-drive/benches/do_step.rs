//! Cost of the HarmonicDrive FMU's `fmi2DoStep` for one 1 ms step through the C entry
//! points, with its inputs changing every step.
//! Run: `cargo bench -p harmonic-drive-fmu --bench do_step`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmu_export::{FmuModel, fmi2};
use harmonic_drive_fmu::{HarmonicDriveFmu, vr};
use std::ffi::{CString, c_void};
use std::ptr::null_mut;

/// An initialised fmi2 instance in Step Mode; `setup` runs before initialisation
/// (parameters), through the C entry points as a host calls them.
fn instance(setup: impl FnOnce(*mut c_void)) -> *mut c_void {
    let callbacks = Box::leak(Box::new(fmi2::Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: null_mut(),
    }));
    let token = CString::new(<HarmonicDriveFmu as FmuModel>::INSTANTIATION_TOKEN).unwrap();
    // SAFETY: valid strings and callbacks that outlive the instance.
    let inst = unsafe {
        fmi2::instantiate::<HarmonicDriveFmu>(
            c"bench".as_ptr(),
            1,
            token.as_ptr(),
            std::ptr::null(),
            callbacks,
            0,
            0,
        )
    };
    assert!(!inst.is_null());
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(
            fmi2::setup_experiment::<HarmonicDriveFmu>(inst, 0, 0.0, 0.0, 0, 0.0),
            0
        );
        assert_eq!(fmi2::enter_initialization_mode::<HarmonicDriveFmu>(inst), 0);
    }
    setup(inst);
    // SAFETY: a live instance in Initialization Mode.
    unsafe { assert_eq!(fmi2::exit_initialization_mode::<HarmonicDriveFmu>(inst), 0) };
    inst
}

fn set_real(inst: *mut c_void, vr: u32, value: f64) {
    // SAFETY: a live instance; one value reference and one value.
    assert_eq!(
        unsafe { fmi2::set_real::<HarmonicDriveFmu>(inst, &vr, 1, &value) },
        0
    );
}

fn do_step(inst: *mut c_void, t: f64, h: f64) -> i32 {
    // SAFETY: a live instance in Step Mode.
    unsafe { fmi2::do_step::<HarmonicDriveFmu>(inst, t, h, 1) }
}

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    let inst = instance(|_| {});
    let mut t = 0.0;
    let mut k = 0u64;
    c.bench_function("harmonic_drive_fmu_do_step_1ms", |b| {
        b.iter(|| {
            let s = (k as f64 * 1e-3).sin();
            set_real(inst, vr::MOTOR_SPEED, 30.0 * s);
            set_real(inst, vr::OUTPUT_TORQUE, 5.0 * s);
            let r = do_step(inst, black_box(t), h);
            t += h;
            k += 1;
            r
        })
    });
    // SAFETY: the instance made above, freed once.
    unsafe { fmi2::free_instance::<HarmonicDriveFmu>(inst) };
}

criterion_group!(benches, bench);
criterion_main!(benches);
