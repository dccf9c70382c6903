//! Cost of the Motor FMU's `fmi2DoStep` for one 1 ms communication step, through the C
//! entry points as a host calls them (handle check, state machine, physics, output check),
//! in the current-tracking and the supply-saturated regime.
//! Run: `cargo bench -p motor-fmu --bench do_step`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmu_export::fmi2;
use motor_fmu::{MotorFmu, vr};
use std::ffi::c_void;
use std::ptr::null_mut;

fn bench(c: &mut Criterion) {
    let callbacks = fmi2::Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: null_mut(),
    };
    for (name, command) in [
        ("motor_fmu_do_step_1ms/tracking_2A", 2.0),
        ("motor_fmu_do_step_1ms/supply_saturated_30A", 30.0),
    ] {
        // SAFETY: valid strings and callbacks that outlive the instance.
        let inst: *mut c_void = unsafe {
            fmi2::instantiate::<MotorFmu>(
                c"bench".as_ptr(),
                1,
                c"{exocosim-Motor-0.1.0-2}".as_ptr(),
                std::ptr::null(),
                &callbacks,
                0,
                0,
            )
        };
        assert!(!inst.is_null());
        let h = 1e-3;
        let mut t = 0.0;
        // SAFETY: a live instance; one value reference and one value.
        unsafe {
            assert_eq!(
                fmi2::setup_experiment::<MotorFmu>(inst, 0, 0.0, 0.0, 0, 0.0),
                0
            );
            assert_eq!(fmi2::enter_initialization_mode::<MotorFmu>(inst), 0);
            assert_eq!(fmi2::exit_initialization_mode::<MotorFmu>(inst), 0);
            assert_eq!(
                fmi2::set_real::<MotorFmu>(inst, &vr::CURRENT_COMMAND, 1, &command),
                0
            );
            for _ in 0..200 {
                fmi2::do_step::<MotorFmu>(inst, t, h, 1);
                t += h;
            }
        }
        c.bench_function(name, |b| {
            b.iter(|| {
                // SAFETY: a live instance in Step Mode.
                let s = unsafe { fmi2::do_step::<MotorFmu>(inst, black_box(t), h, 1) };
                t += h;
                s
            })
        });
        // SAFETY: the instance made above, freed once.
        unsafe { fmi2::free_instance::<MotorFmu>(inst) };
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
