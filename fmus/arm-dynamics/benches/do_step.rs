//! Cost of the ArmDynamics FMU's `fmi2DoStep` for one 1 ms communication step, through the
//! C entry points as a host calls them (handle check, state machine, the arm's step, the
//! outputs and their finiteness check), with the default 3-dof arm at the viscous-elastic
//! exercise's start pose, its springs carrying its weight, turning at exercise speeds.
//! Run: `cargo bench -p arm-dynamics-fmu --bench do_step`.

use arm_dynamics_fmu::{ArmDynamicsFmu, vr};
use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmu_export::fmi2;
use std::ffi::c_void;
use std::ptr::null_mut;

/// The exercise's start pose and typical speeds.
const Q0: [f64; 3] = [-0.349, 0.698, 0.0];
const QD0: [f64; 3] = [0.3, -0.5, 0.6];

/// Value references `base + 0..3`.
fn refs(base: u32) -> [u32; 3] {
    [base, base + 1, base + 2]
}

/// An initialised instance at `Q0`, `QD0` with `(name, value)` parameter overrides.
fn instance(callbacks: &fmi2::Fmi2CallbackFunctions, params: &[(u32, f64)]) -> *mut c_void {
    // SAFETY: valid strings and callbacks that outlive the instance.
    let inst: *mut c_void = unsafe {
        fmi2::instantiate::<ArmDynamicsFmu>(
            c"bench".as_ptr(),
            1,
            c"{exocosim-ArmDynamics-0.1.0-2}".as_ptr(),
            std::ptr::null(),
            callbacks,
            0,
            0,
        )
    };
    assert!(!inst.is_null());
    // SAFETY: a live instance; each call passes as many value references as values.
    unsafe {
        assert_eq!(
            fmi2::setup_experiment::<ArmDynamicsFmu>(inst, 0, 0.0, 0.0, 0, 0.0),
            0
        );
        assert_eq!(fmi2::enter_initialization_mode::<ArmDynamicsFmu>(inst), 0);
        for (r, v) in params {
            assert_eq!(fmi2::set_real::<ArmDynamicsFmu>(inst, r, 1, v), 0);
        }
        let (q, qd) = (refs(vr::INITIAL_Q), refs(vr::INITIAL_QD));
        assert_eq!(
            fmi2::set_real::<ArmDynamicsFmu>(inst, q.as_ptr(), 3, Q0.as_ptr()),
            0
        );
        assert_eq!(
            fmi2::set_real::<ArmDynamicsFmu>(inst, qd.as_ptr(), 3, QD0.as_ptr()),
            0
        );
        assert_eq!(fmi2::exit_initialization_mode::<ArmDynamicsFmu>(inst), 0);
    }
    inst
}

/// Joint angles and speeds of `inst`.
fn state(inst: *mut c_void) -> ([f64; 3], [f64; 3]) {
    let (mut q, mut qd) = ([0.0; 3], [0.0; 3]);
    let (rq, rqd) = (refs(vr::Q), refs(vr::QD));
    // SAFETY: a live instance; three references, three values each.
    unsafe {
        fmi2::get_real::<ArmDynamicsFmu>(inst, rq.as_ptr(), 3, q.as_mut_ptr());
        fmi2::get_real::<ArmDynamicsFmu>(inst, rqd.as_ptr(), 3, qd.as_mut_ptr());
    }
    (q, qd)
}

/// Clear of the stops (the spherical chain's: −64…46°, 3…173°, −50…130°).
fn assert_free(q: &[f64; 3]) {
    let lim = [(-64.0f64, 46.0f64), (3.0, 173.0), (-50.0, 130.0)];
    for (qi, (lo, hi)) in q.iter().zip(lim) {
        assert!(
            *qi > lo.to_radians() + 0.05 && *qi < hi.to_radians() - 0.05,
            "{q:?}"
        );
    }
}

fn bench(c: &mut Criterion) {
    let callbacks = fmi2::Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: null_mut(),
    };
    let h = 1e-3;
    // 1. doStep alone: gravity off, no input torque, the arm coasts from exercise speeds
    //    against its friction and rests mid-range (the step's cost does not depend on the
    //    values while the joints are clear of the stops).
    let no_gravity = [(vr::GRAVITY + 2, 0.0)];
    let inst = instance(&callbacks, &no_gravity);
    let mut t = 0.0;
    c.bench_function("arm_dynamics_fmu_do_step_1ms/3dof_free", |b| {
        b.iter(|| {
            // SAFETY: a live instance in Step Mode.
            let s = unsafe { fmi2::do_step::<ArmDynamicsFmu>(inst, black_box(t), h, 1) };
            t += h;
            s
        })
    });
    assert_free(&state(inst).0);
    // SAFETY: the instance made above, freed once.
    unsafe { fmi2::free_instance::<ArmDynamicsFmu>(inst) };

    // 2. What a master does per step in the closed loop: the springs (here a PD about the
    //    start pose, 200 N·m/rad and 5 N·m·s/rad, on top of g(q0)) set from the last
    //    outputs, one doStep, the angles and speeds read back.
    let inst = instance(&callbacks, &[]);
    let mut g0 = [0.0; 3];
    let rg = refs(vr::GRAVITY_TORQUE);
    // SAFETY: a live instance; three references, three values.
    unsafe { fmi2::get_real::<ArmDynamicsFmu>(inst, rg.as_ptr(), 3, g0.as_mut_ptr()) };
    let spring = refs(vr::SPRING_TORQUE);
    let mut t = 0.0;
    c.bench_function(
        "arm_dynamics_fmu_do_step_1ms/3dof_held_by_springs_with_io",
        |b| {
            b.iter(|| {
                let (q, qd) = state(inst);
                let tau: [f64; 3] =
                    std::array::from_fn(|i| g0[i] + 200.0 * (Q0[i] - q[i]) - 5.0 * qd[i]);
                // SAFETY: a live instance in Step Mode; three references, three values.
                let s = unsafe {
                    fmi2::set_real::<ArmDynamicsFmu>(inst, spring.as_ptr(), 3, tau.as_ptr());
                    fmi2::do_step::<ArmDynamicsFmu>(inst, black_box(t), h, 1)
                };
                t += h;
                s
            })
        },
    );
    assert_free(&state(inst).0);
    // SAFETY: the instance made above, freed once.
    unsafe { fmi2::free_instance::<ArmDynamicsFmu>(inst) };
}

criterion_group!(benches, bench);
criterion_main!(benches);
