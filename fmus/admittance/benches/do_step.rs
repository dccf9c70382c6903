//! Cost of the Admittance FMU's `fmi2DoStep` (three joints) for one 1 ms step, through the C
//! entry points: with the constant structure offset and with the gravity model, the joint
//! angles `q_i` changing every step as in the closed loop (so g(q) is recomputed each step).
//! Run: `cargo bench -p admittance-fmu --bench do_step`.

use admittance_fmu::{AdmittanceFmu, vr};
use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmu_export::{FmuModel, fmi2};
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
    let token = CString::new(<AdmittanceFmu as FmuModel>::INSTANTIATION_TOKEN).unwrap();
    // SAFETY: valid strings and callbacks that outlive the instance.
    let inst = unsafe {
        fmi2::instantiate::<AdmittanceFmu>(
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
            fmi2::setup_experiment::<AdmittanceFmu>(inst, 0, 0.0, 0.0, 0, 0.0),
            0
        );
        assert_eq!(fmi2::enter_initialization_mode::<AdmittanceFmu>(inst), 0);
    }
    setup(inst);
    // SAFETY: a live instance in Initialization Mode.
    unsafe { assert_eq!(fmi2::exit_initialization_mode::<AdmittanceFmu>(inst), 0) };
    inst
}

fn set_real(inst: *mut c_void, vr: u32, value: f64) {
    // SAFETY: a live instance; one value reference and one value.
    assert_eq!(
        unsafe { fmi2::set_real::<AdmittanceFmu>(inst, &vr, 1, &value) },
        0
    );
}

fn set_integer(inst: *mut c_void, vr: u32, value: i32) {
    // SAFETY: a live instance; one value reference and one value.
    assert_eq!(
        unsafe { fmi2::set_integer::<AdmittanceFmu>(inst, &vr, 1, &value) },
        0
    );
}

fn do_step(inst: *mut c_void, t: f64, h: f64) -> i32 {
    // SAFETY: a live instance in Step Mode.
    unsafe { fmi2::do_step::<AdmittanceFmu>(inst, t, h, 1) }
}

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    for (name, compensation) in [("offset", 1), ("gravity_model", 2)] {
        let inst = instance(|i| set_integer(i, vr::STRUCTURE_COMPENSATION, compensation));
        let mut t = 0.0;
        let mut k = 0u64;
        c.bench_function(&format!("admittance_fmu_do_step_1ms/{name}"), |b| {
            b.iter(|| {
                let s = (k as f64 * 1e-3).sin();
                for j in 0..3 {
                    set_real(inst, vr::Q + j, 0.3 * s + 0.1 * f64::from(j));
                    set_real(inst, vr::SENSED_DEFLECTION + j, 1e-3 * s);
                }
                let r = do_step(inst, black_box(t), h);
                t += h;
                k += 1;
                r
            })
        });
        // SAFETY: the instance made above, freed once.
        unsafe { fmi2::free_instance::<AdmittanceFmu>(inst) };
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
