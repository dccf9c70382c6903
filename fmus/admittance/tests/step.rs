//! The Admittance FMU evaluates the gravity model once per step (do_step and the outputs
//! share it): the structure torque it reports and subtracts must still be g(q) of the `q`
//! set for that step, step after step, and a tuned gain must still take effect.

use admittance_fmu::{AdmittanceFmu, vr};
use arm_dynamics::{ArmModel, ArmParams};
use fmu_export::host::Fmi2Host;

#[test]
fn the_gravity_model_follows_q_every_step() {
    // structure_compensation = gravity_model
    let mut fmu =
        Fmi2Host::<AdmittanceFmu>::initialized(|f| f.set_integer(vr::STRUCTURE_COMPENSATION, 2));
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
            fmu.set_real(vr::Q + j as u32, *v);
        }
        assert_eq!(fmu.do_step(k as f64 * h, h), 0);
        let g = model.gravity_torques(&q);
        for (j, gj) in g.iter().enumerate() {
            let s = fmu.get_real(vr::STRUCTURE_TORQUE + j as u32);
            assert!(
                (s - gj).abs() <= 1e-12 * gj.abs().max(1.0),
                "step {k} joint {}: {s} vs {}",
                j + 1,
                gj
            );
            // τ_user = g(q) − K_spring·Δθ with Δθ = 0.
            let u = fmu.get_real(vr::USER_TORQUE + j as u32);
            assert_eq!(u, s);
        }
    }
}

#[test]
fn a_tuned_damping_takes_effect_and_setting_the_same_value_changes_nothing() {
    // The same push on two instances; one has its damping doubled mid-run, the other has
    // its damping set to the value it already has (no change of the filter).
    let run = |tuned: Option<f64>| {
        let mut fmu = Fmi2Host::<AdmittanceFmu>::initialized(|_| {});
        let h = 1e-3;
        fmu.set_real(vr::SENSED_DEFLECTION, -2e-3); // τ_user ≈ 2 N·m on joint 1
        for k in 0..400 {
            if k == 200
                && let Some(beta) = tuned
            {
                fmu.set_real(vr::DAMPING, beta);
            }
            assert_eq!(fmu.do_step(k as f64 * h, h), 0);
        }
        fmu.get_real(vr::THETA_DYN)
    };
    let untouched = run(None);
    let same = run(Some(15.0)); // the viscous-elastic preset's β₁
    let stiffer = run(Some(30.0));
    assert_eq!(same, untouched);
    assert!(stiffer < untouched - 1e-4, "{stiffer} vs {untouched}");
}
