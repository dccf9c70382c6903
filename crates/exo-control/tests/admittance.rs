//! The admittance filter against the mass–damper–spring it stands for, and its clamps
//! under random interaction-torque profiles.

use exo_control::{
    Admittance, AdmittanceGains, AdmittanceInputs, AdmittancePreset, PushRelease, THETA_DYN_LIMIT,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const STOPS: (f64, f64) = (-64f64.to_radians(), 46f64.to_radians());

fn run(
    adm: &mut Admittance,
    torque: impl Fn(f64) -> f64,
    theta_ik: f64,
    seconds: f64,
    h: f64,
) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let n = (seconds / h).round() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        adm.step(
            &AdmittanceInputs {
                theta_ik,
                user_torque: torque(t),
            },
            h,
        );
        out.push((t + h, adm.theta_dyn()));
    }
    out
}

#[test]
fn step_response_is_exact_at_any_communication_step() {
    // J θ'' + β θ' + K θ = τ0 from rest: underdamped closed form, J = 0.2, β = 1, K = 10.
    let g = AdmittanceGains {
        inertia: 0.2,
        damping: 1.0,
        stiffness: 10.0,
    };
    let (tau0, t_end) = (2.0, 1.0);
    let wn = (g.stiffness / g.inertia).sqrt();
    let zeta = g.damping / (2.0 * (g.stiffness * g.inertia).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let exact = tau0 / g.stiffness
        * (1.0
            - (-zeta * wn * t_end).exp()
                * ((wd * t_end).cos() + zeta * wn / wd * (wd * t_end).sin()));
    for h in [1e-3, 1e-2, 0.1] {
        let mut a = Admittance::new(g, (-10.0, 10.0), 10.0).unwrap();
        let x = run(&mut a, |_| tau0, 0.0, t_end, h).last().unwrap().1;
        assert!((x - exact).abs() < 1e-12, "h = {h}: {x} vs {exact}");
    }
    // First order (J = 0): β θ' + K θ = τ0.
    let g1 = AdmittanceGains {
        inertia: 0.0,
        damping: 15.0,
        stiffness: 10.0,
    };
    let mut a = Admittance::new(g1, (-10.0, 10.0), 10.0).unwrap();
    let x = run(&mut a, |_| tau0, 0.0, 2.0, 0.05).last().unwrap().1;
    let exact1 = tau0 / 10.0 * (1.0 - (-2.0 * 10.0 / 15.0f64).exp());
    assert!((x - exact1).abs() < 1e-13, "{x} vs {exact1}");
}

#[test]
fn viscous_displacement_is_the_impulse_over_beta() {
    let push = PushRelease {
        start: 0.5,
        duration: 1.0,
        torque: 4.0,
        ramp: 0.2,
    };
    let g = AdmittancePreset::Viscous.gains(0);
    let mut a = Admittance::new(g, STOPS, THETA_DYN_LIMIT).unwrap();
    let x = run(&mut a, |t| push.torque_at(t), 0.0, 4.0, 1e-3)
        .last()
        .unwrap()
        .1;
    let expected = push.impulse() / g.damping;
    // The only error is the zero-order hold of the smooth torque: O(h²) of the impulse.
    assert!(
        (x - expected).abs() < 1e-6 * expected,
        "{x} vs impulse/β = {expected}"
    );
}

#[test]
fn viscous_elastic_returns_with_the_predicted_time_constant() {
    for joint in 0..3 {
        let g = AdmittancePreset::ViscousElastic.gains(joint);
        let mut a = Admittance::new(g, STOPS, THETA_DYN_LIMIT).unwrap();
        let push = PushRelease {
            start: 0.0,
            duration: 3.0,
            torque: 2.0,
            ramp: 0.1,
        };
        let r = run(&mut a, |t| push.torque_at(t), 0.0, 12.0, 1e-3);
        // Decay after the release: fit ln θ between 60 % and 10 % of the release value.
        let x0 = r.iter().find(|p| p.0 >= push.end()).unwrap().1;
        let pts: Vec<(f64, f64)> = r
            .iter()
            .filter(|p| p.0 > push.end() && p.1 < 0.6 * x0 && p.1 > 0.1 * x0)
            .map(|p| (p.0, p.1.ln()))
            .collect();
        let n = pts.len() as f64;
        let (mt, my) = (
            pts.iter().map(|p| p.0).sum::<f64>() / n,
            pts.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let slope = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum::<f64>()
            / pts.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
        let tau = -1.0 / slope;
        let predicted = g.return_time_constant();
        // With the virtual inertia the slow root of J s² + β s + K is the exact prediction;
        // β/K (J neglected, the thesis's filter) is within 4 % of it for the presets.
        let slow = (-g.damping + (g.damping * g.damping - 4.0 * g.inertia * g.stiffness).sqrt())
            / (2.0 * g.inertia);
        let exact = -1.0 / slow;
        let rel = (tau - predicted).abs() / predicted;
        let rel_exact = (tau - exact).abs() / exact;
        println!(
            "joint {}: return time constant {tau:.4} s; slow root {exact:.4} s ({:.3} %); beta/K = {predicted:.4} s ({:.2} %)",
            joint + 1,
            100.0 * rel_exact,
            100.0 * rel
        );
        assert!(
            rel_exact < 0.005,
            "joint {joint}: {tau} vs slow root {exact}"
        );
        assert!(rel < 0.04, "joint {joint}: {tau} vs beta/K {predicted}");
    }
}

#[test]
fn theta_dyn_and_theta_ctrl_stay_bounded_for_random_profiles() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let stops: [(f64, f64); 3] = [(-64.0, 46.0), (3.0, 173.0), (-50.0, 130.0)];
    let mut max_dyn: f64 = 0.0;
    let mut clamped_cases = 0;
    for case in 0..300 {
        let joint = case % 3;
        let (lo, hi) = (stops[joint].0.to_radians(), stops[joint].1.to_radians());
        let preset = if rng.random_bool(0.5) {
            AdmittancePreset::Viscous
        } else {
            AdmittancePreset::ViscousElastic
        };
        let mut g = preset.gains(joint);
        g.inertia = rng.random_range(0.0..0.5);
        g.damping = rng.random_range(0.5..30.0);
        let mut a = Admittance::new(g, (lo, hi), THETA_DYN_LIMIT).unwrap();
        let pushes: Vec<PushRelease> = (0..rng.random_range(1..6))
            .map(|_| {
                let ramp = rng.random_range(0.0..0.3);
                PushRelease {
                    start: rng.random_range(0.0..4.0),
                    duration: 2.0 * ramp + rng.random_range(0.0..2.0),
                    torque: rng.random_range(-60.0..60.0),
                    ramp,
                }
            })
            .collect();
        // θ_ik sweeps the range and beyond (an IK glitch), so both clamps are exercised.
        let (a0, a1, w) = (
            rng.random_range(lo - 0.3..hi + 0.3),
            rng.random_range(0.0..1.0),
            rng.random_range(0.1..3.0),
        );
        let h = [1e-3, 5e-3, 2e-2][case % 3];
        let mut was_clamped = false;
        for k in 0..(5.0 / h) as usize {
            let t = k as f64 * h;
            let theta_ik = a0 + a1 * (w * t).sin();
            let tau: f64 = pushes.iter().map(|p| p.torque_at(t)).sum();
            a.step(
                &AdmittanceInputs {
                    theta_ik,
                    user_torque: tau,
                },
                h,
            );
            let o = a.outputs(theta_ik);
            assert!(
                o.theta_dyn.abs() <= THETA_DYN_LIMIT + 1e-12,
                "case {case}: theta_dyn {}",
                o.theta_dyn
            );
            assert!(
                a.theta_dyn().abs() <= THETA_DYN_LIMIT + 1e-12,
                "case {case}: state {}",
                a.theta_dyn()
            );
            assert!(
                o.theta_ctrl >= lo && o.theta_ctrl <= hi,
                "case {case}: theta_ctrl {} outside [{lo}, {hi}]",
                o.theta_ctrl
            );
            max_dyn = max_dyn.max(o.theta_dyn.abs());
            was_clamped |= o.clamped;
        }
        clamped_cases += usize::from(was_clamped);
    }
    // The profiles were strong enough to reach the limits in many cases (so the clamps were
    // tested, not just never approached).
    assert!(
        clamped_cases > 100,
        "only {clamped_cases} cases reached a clamp"
    );
    assert!((max_dyn - THETA_DYN_LIMIT).abs() < 1e-12);
}

#[test]
fn anti_windup_releases_as_soon_as_the_torque_reverses() {
    // Viscous: a long strong push winds θ_dyn to +20°; a reverse push of the same size must
    // start moving it back at once (no stored excess to unwind).
    let g = AdmittancePreset::Viscous.gains(0);
    let mut a = Admittance::new(g, (-1.5, 1.5), THETA_DYN_LIMIT).unwrap();
    run(&mut a, |_| 20.0, 0.0, 5.0, 1e-3);
    assert!((a.theta_dyn() - THETA_DYN_LIMIT).abs() < 1e-15);
    run(&mut a, |_| -20.0, 0.0, 0.1, 1e-3);
    assert!(
        a.theta_dyn() < THETA_DYN_LIMIT - 0.05,
        "still {} after 0.1 s",
        a.theta_dyn()
    );
}

#[test]
fn gains_are_validated_and_retunable() {
    let bad = AdmittanceGains {
        inertia: 0.0,
        damping: 0.0,
        stiffness: 1.0,
    };
    assert_eq!(
        Admittance::new(bad, STOPS, THETA_DYN_LIMIT)
            .unwrap_err()
            .name,
        "damping_1"
    );
    let mut a =
        Admittance::new(AdmittancePreset::Viscous.gains(0), STOPS, THETA_DYN_LIMIT).unwrap();
    run(&mut a, |_| 1.0, 0.0, 1.0, 1e-3);
    let before = a.theta_dyn();
    a.set_gains(AdmittancePreset::ViscousElastic.gains(0))
        .unwrap();
    assert_eq!(a.theta_dyn(), before, "retuning keeps the state");
    assert_eq!(a.gains().stiffness, 10.0);
}
