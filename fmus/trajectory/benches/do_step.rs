//! Cost of the Trajectory FMU's `fmi2DoStep` for one 1 ms step through the C entry points,
//! playing the shipped abduction path (monotone cubic) and reading its twelve channels back
//! as a master does.
//! Run: `cargo bench -p trajectory-fmu --bench do_step`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmu_export::{FmuModel, fmi2};
use std::ffi::{CString, c_void};
use std::ptr::null_mut;
use std::time::{Duration, Instant};
use trajectory_fmu::{TrajectoryFmu, vr};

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
    let token = CString::new(<TrajectoryFmu as FmuModel>::INSTANTIATION_TOKEN).unwrap();
    // SAFETY: valid strings and callbacks that outlive the instance.
    let inst = unsafe {
        fmi2::instantiate::<TrajectoryFmu>(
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
            fmi2::setup_experiment::<TrajectoryFmu>(inst, 0, 0.0, 0.0, 0, 0.0),
            0
        );
        assert_eq!(fmi2::enter_initialization_mode::<TrajectoryFmu>(inst), 0);
    }
    setup(inst);
    // SAFETY: a live instance in Initialization Mode.
    unsafe { assert_eq!(fmi2::exit_initialization_mode::<TrajectoryFmu>(inst), 0) };
    inst
}

fn do_step(inst: *mut c_void, t: f64, h: f64) -> i32 {
    // SAFETY: a live instance in Step Mode.
    unsafe { fmi2::do_step::<TrajectoryFmu>(inst, t, h, 1) }
}

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    let refs: Vec<u32> = (0..12).map(|k| vr::CHANNEL + k).collect();
    let mut values = [0.0; 12];
    // Fresh instances every 9 s of simulated time, so every step is inside the profile
    // (past its end the outputs hold, which is cheaper).
    c.bench_function("trajectory_fmu_do_step_1ms_and_read", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut left = iters;
            while left > 0 {
                let inst = instance(|_| {});
                let n = left.min(9000);
                let mut t = 0.0;
                let start = Instant::now();
                for _ in 0..n {
                    black_box(do_step(inst, black_box(t), h));
                    // SAFETY: a live instance; twelve references and room for twelve values.
                    let g = unsafe {
                        fmi2::get_real::<TrajectoryFmu>(
                            inst,
                            refs.as_ptr(),
                            12,
                            values.as_mut_ptr(),
                        )
                    };
                    black_box((g, values[0]));
                    t += h;
                }
                total += start.elapsed();
                // SAFETY: the instance made above, freed once.
                unsafe { fmi2::free_instance::<TrajectoryFmu>(inst) };
                left -= n;
            }
            total
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
