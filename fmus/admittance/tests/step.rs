//! The Admittance FMU evaluates the gravity model once per step (do_step and the outputs
//! share it): the structure torque it reports and subtracts must still be g(q) of the `q`
//! set for that step, step after step, and a tuned gain must still take effect.

use admittance_fmu::{AdmittanceFmu, vr};
use arm_dynamics::{ArmModel, ArmParams};
use fmu_export::{FmuModel, fmi2};
use std::ffi::{CString, c_void};
use std::ptr::null_mut;

/// An initialised fmi2 instance in Step Mode; `setup` runs in Initialization Mode.
fn instance<M: FmuModel>(setup: impl FnOnce(*mut c_void)) -> *mut c_void {
    let callbacks = Box::leak(Box::new(fmi2::Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: null_mut(),
    }));
    let token = CString::new(M::INSTANTIATION_TOKEN).unwrap();
    // SAFETY: valid strings and callbacks that outlive the instance.
    let inst = unsafe {
        fmi2::instantiate::<M>(
            c"test".as_ptr(),
            1,
            token.as_ptr(),
            std::ptr::null(),
            callbacks,
            0,
            0,
        )
    };
    assert!(!inst.is_null());
    // SAFETY: a live instance, called in the order FMI 2.0 allows.
    unsafe {
        assert_eq!(fmi2::setup_experiment::<M>(inst, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2::enter_initialization_mode::<M>(inst), 0);
    }
    setup(inst);
    // SAFETY: a live instance in Initialization Mode.
    unsafe { assert_eq!(fmi2::exit_initialization_mode::<M>(inst), 0) };
    inst
}

fn get_real<M: FmuModel>(inst: *mut c_void, vr: u32) -> f64 {
    let mut v = f64::NAN;
    // SAFETY: a live instance; one reference, room for one value.
    assert_eq!(unsafe { fmi2::get_real::<M>(inst, &vr, 1, &mut v) }, 0);
    v
}

fn set_real(inst: *mut c_void, vr: u32, value: f64) {
    // SAFETY: a live instance; one reference and one value.
    assert_eq!(
        unsafe { fmi2::set_real::<AdmittanceFmu>(inst, &vr, 1, &value) },
        0
    );
}

fn step(inst: *mut c_void, t: f64, h: f64) {
    // SAFETY: a live instance in Step Mode.
    assert_eq!(unsafe { fmi2::do_step::<AdmittanceFmu>(inst, t, h, 1) }, 0);
}

#[test]
fn the_gravity_model_follows_q_every_step() {
    let inst = instance::<AdmittanceFmu>(|i| {
        // SAFETY: a live instance; structure_compensation = gravity_model.
        assert_eq!(
            unsafe { fmi2::set_integer::<AdmittanceFmu>(i, &vr::STRUCTURE_COMPENSATION, 1, &2) },
            0
        );
    });
    let chain = kinematics::Builtin::ThreeDof.chain();
    let mut params = ArmParams::defaults_for(&chain);
    params.bodies.last_mut().unwrap().mass = arm_dynamics::DEFAULT_TIP_LOAD;
    let model = ArmModel::new(&chain, params).unwrap();
    let h = 1e-3;
    for k in 0..50 {
        let q = [
            0.3 * (k as f64 * 0.1).sin() - 0.2,
            0.5 + 0.01 * k as f64,
            -0.1 * k as f64 * 0.02,
        ];
        for (j, v) in q.iter().enumerate() {
            set_real(inst, vr::Q + j as u32, *v);
        }
        step(inst, k as f64 * h, h);
        let g = model.gravity_torques(&q);
        for (j, gj) in g.iter().enumerate() {
            let s = get_real::<AdmittanceFmu>(inst, vr::STRUCTURE_TORQUE + j as u32);
            assert!(
                (s - gj).abs() <= 1e-12 * gj.abs().max(1.0),
                "step {k} joint {}: {s} vs {}",
                j + 1,
                gj
            );
            // τ_user = g(q) − K_spring·Δθ with Δθ = 0.
            let u = get_real::<AdmittanceFmu>(inst, vr::USER_TORQUE + j as u32);
            assert_eq!(u, s);
        }
    }
    // SAFETY: the instance made above, freed once.
    unsafe { fmi2::free_instance::<AdmittanceFmu>(inst) };
}

#[test]
fn a_tuned_damping_takes_effect_and_setting_the_same_value_changes_nothing() {
    // The same push on two instances; one has its damping doubled mid-run, the other has
    // its damping set to the value it already has (no change of the filter).
    let run = |tuned: Option<f64>| {
        let inst = instance::<AdmittanceFmu>(|_| {});
        let h = 1e-3;
        set_real(inst, vr::SENSED_DEFLECTION, -2e-3); // τ_user ≈ 2 N·m on joint 1
        for k in 0..400 {
            if k == 200
                && let Some(beta) = tuned
            {
                set_real(inst, vr::DAMPING, beta);
            }
            step(inst, k as f64 * h, h);
        }
        let theta = get_real::<AdmittanceFmu>(inst, vr::THETA_DYN);
        // SAFETY: the instance made above, freed once.
        unsafe { fmi2::free_instance::<AdmittanceFmu>(inst) };
        theta
    };
    let untouched = run(None);
    let same = run(Some(15.0)); // the viscous-elastic preset's β₁
    let stiffer = run(Some(30.0));
    assert_eq!(same, untouched);
    assert!(stiffer < untouched - 1e-4, "{stiffer} vs {untouched}");
}
