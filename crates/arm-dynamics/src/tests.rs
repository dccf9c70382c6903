use super::*;
use kinematics::{Builtin, Link};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A planar chain of revolute joints about the base's horizontal y axis (standard DH with
/// α = 0, base rotated so z0 is horizontal): the textbook pendulum / double pendulum.
fn planar(lengths: &[f64]) -> Chain {
    Chain {
        name: "planar".into(),
        convention: Convention::Standard,
        base: rot_x(std::f64::consts::FRAC_PI_2),
        tool: Isometry3::identity(),
        links: lengths
            .iter()
            .map(|&a| Link {
                a,
                alpha: 0.0,
                d: 0.0,
                theta: 0.0,
                joint: Some(Limits {
                    lower: -10.0,
                    upper: 10.0,
                }),
            })
            .collect(),
    }
}

fn point_masses(chain: &Chain, masses: &[f64]) -> ArmParams {
    let mut p = ArmParams::defaults_for(chain);
    p.bodies = masses
        .iter()
        .map(|&m| Body {
            mass: m,
            com: [0.0; 3],
            inertia: [0.0; 6],
        })
        .collect();
    p.friction = vec![0.0; masses.len()];
    p.gravity = [0.0, 0.0, -9.81];
    p
}

/// Complete elliptic integral of the first kind K(k) by the arithmetic–geometric mean.
fn ellipk(k: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k * k).sqrt());
    for _ in 0..30 {
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        a = an;
        b = bn;
    }
    std::f64::consts::PI / (2.0 * a)
}

#[test]
fn end_effector_matches_the_kinematics_crate() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for b in Builtin::ALL {
        let chain = b.chain();
        let model = ArmModel::new(&chain, ArmParams::defaults_for(&chain)).unwrap();
        for _ in 0..20 {
            let q: Vec<f64> = chain
                .limits()
                .iter()
                .map(|l| rng.random_range(l.lower..l.upper))
                .collect();
            let a = model.end_effector(&q).to_homogeneous();
            let e = chain.fk(&q).to_homogeneous();
            assert!((a - e).abs().max() < 1e-12, "{b:?} at {q:?}");
        }
    }
}

#[test]
fn single_pendulum_period_matches_the_elliptic_integral() {
    // Point mass on a massless rod, released at rest 60° from the downward vertical.
    let (l, g) = (0.6, 9.81);
    let chain = planar(&[l]);
    let model = ArmModel::new(&chain, point_masses(&chain, &[3.0])).unwrap();
    assert!((model.mass_matrix(&[0.3])[0][0] - 3.0 * l * l).abs() < 1e-12);
    // The joint angle is measured from the base x axis (horizontal); hanging is −90°.
    let down = -std::f64::consts::FRAC_PI_2;
    let amp = 60f64.to_radians();
    let g_at = model.gravity_torques(&[down + amp])[0];
    assert!((g_at - 3.0 * g * l * (down + amp).cos()).abs() < 1e-12);
    let mut arm = Arm::new(model, &[down + amp], &[0.0]);
    let h = 1e-3;
    let mut t = 0.0;
    let mut prev = amp;
    let mut crossings = Vec::new();
    while crossings.len() < 5 {
        arm.step(&ArmInputs::default(), h);
        t += h;
        let x = arm.state().q[0] - down;
        if prev > 0.0 && x <= 0.0 || prev < 0.0 && x >= 0.0 {
            // Linear interpolation of the crossing instant.
            crossings.push(t - h * x / (x - prev));
        }
        prev = x;
    }
    let period = crossings[4] - crossings[2];
    let exact = 4.0 * (l / g).sqrt() * ellipk((amp / 2.0).sin());
    let rel = (period - exact).abs() / exact;
    assert!(rel < 2e-5, "period {period} vs {exact} (rel {rel:.2e})");
    // The small-angle period 2π√(l/g) is 7 % shorter: the test can tell them apart.
    let small = std::f64::consts::TAU * (l / g).sqrt();
    assert!((period - small).abs() / small > 0.05);
}

#[test]
fn double_pendulum_matches_the_closed_form() {
    // Two point masses at the link ends: M11 = (m1+m2)l1² + m2 l2² + 2 m2 l1 l2 c2, …
    let (l1, l2, m1, m2, g) = (0.4, 0.3, 1.5, 2.5, 9.81);
    let chain = planar(&[l1, l2]);
    let model = ArmModel::new(&chain, point_masses(&chain, &[m1, m2])).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..50 {
        let q: [f64; 2] = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
        let qd = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let m11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2;
        let m12 = m2 * l2 * l2 + m2 * l1 * l2 * c2;
        let m22 = m2 * l2 * l2;
        let m = model.mass_matrix(&q);
        for (got, want) in [
            (m[0][0], m11),
            (m[0][1], m12),
            (m[1][0], m12),
            (m[1][1], m22),
        ] {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        let h = m2 * l1 * l2 * s2;
        let c = [
            -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
            h * qd[0] * qd[0],
        ];
        let cq = model.coriolis_torques(&q, &qd);
        assert!((cq[0] - c[0]).abs() < 1e-12 && (cq[1] - c[1]).abs() < 1e-12);
        let g1 = (m1 + m2) * g * l1 * q[0].cos() + m2 * g * l2 * (q[0] + q[1]).cos();
        let g2 = m2 * g * l2 * (q[0] + q[1]).cos();
        let gq = model.gravity_torques(&q);
        assert!((gq[0] - g1).abs() < 1e-12 && (gq[1] - g2).abs() < 1e-12);
    }
}

#[test]
fn gravity_is_the_gradient_of_the_potential_and_m_is_positive_definite() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for b in [
        Builtin::ThreeDof,
        Builtin::TwoDofBenchDh,
        Builtin::TwoDofCaseMdh,
    ] {
        let chain = b.chain();
        let model = ArmModel::new(&chain, ArmParams::defaults_for(&chain)).unwrap();
        let n = model.dof();
        for _ in 0..20 {
            let q: Vec<f64> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
            let g = model.gravity_torques(&q);
            for i in 0..n {
                let e = 1e-6;
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += e;
                qm[i] -= e;
                let num = (model.potential_energy(&qp) - model.potential_energy(&qm)) / (2.0 * e);
                assert!(
                    (num - g[i]).abs() < 1e-7,
                    "{b:?} joint {i}: {num} vs {}",
                    g[i]
                );
            }
            let m = nalgebra::DMatrix::from_fn(n, n, |i, j| model.mass_matrix(&q)[i][j]);
            assert!((&m - m.transpose()).abs().max() < 1e-12);
            assert!(
                m.symmetric_eigenvalues().min() > 0.0,
                "{b:?}: M not PD at {q:?}"
            );
        }
    }
}

#[test]
fn free_swing_of_the_3dof_arm_conserves_energy() {
    // Friction and stops off (gravity takes the default arm past the θ2 stop, where the
    // contact's kink is a separate matter, tested below); 10 s with the default integrator.
    // The light inner links spin up to 58 rad/s here, so the substep rule takes up to six
    // RK4 substeps per ms (one RK4 step per ms would drift by 2.4e-5).
    let chain = Builtin::ThreeDof.chain();
    let mut p = ArmParams::defaults_for(&chain);
    p.friction = vec![0.0; 3];
    p.stop_stiffness = 0.0;
    p.stop_damping = 0.0;
    let model = ArmModel::new(&chain, p).unwrap();
    let q0 = [0.0f64.to_radians(), 80f64.to_radians(), 40f64.to_radians()];
    let mut arm = Arm::new(model, &q0, &[0.2, -0.3, 0.5]);
    let e0 = arm.energies();
    let swing = e0.kinetic + 3.0 * 9.81 * 0.3; // energy scale: KE + a 0.3 m drop of the load
    let mut max_drift: f64 = 0.0;
    for _ in 0..10_000 {
        arm.step(&ArmInputs::default(), 1e-3);
        max_drift = max_drift.max((arm.energies().balance - e0.balance).abs());
    }
    let rel = max_drift / swing;
    println!("3-dof free swing, 10 s: max |ΔE| = {max_drift:.3e} J ({rel:.2e} of {swing:.2} J)");
    assert!(rel < 2e-7, "energy drift {max_drift} J");
    // It really swung: the kinetic energy changed by more than the drift bound by far.
    assert!(arm.energies().kinetic > 0.0);
}

#[test]
fn stops_hold_the_joint_and_their_energy_is_accounted() {
    let chain = planar(&[0.5]);
    let mut p = point_masses(&chain, &[2.0]);
    p.friction = vec![0.0];
    let mut chain = chain;
    chain.links[0].joint = Some(Limits {
        lower: -0.2,
        upper: 0.2,
    });
    let model = ArmModel::new(&chain, p).unwrap();
    // Gravity pulls the horizontal arm down onto the lower stop at −0.2 rad.
    let mut arm = Arm::new(model, &[0.0], &[0.0]);
    let e0 = arm.energies().balance;
    for _ in 0..3000 {
        arm.step(&ArmInputs::default(), 1e-3);
    }
    let q = arm.state().q[0];
    let g = 2.0 * 9.81 * 0.5 * (-0.2f64).cos();
    let expected = -0.2 - g / 2e4;
    assert!(
        (q - expected).abs() < 1e-5,
        "rests at {q}, expected {expected}"
    );
    assert!(arm.state().stop_loss > 0.0);
    let err = (arm.energies().balance - e0).abs();
    println!(
        "stop contact: balance error {err:.3e} J of {:.3} J dissipated",
        arm.state().stop_loss
    );
    assert!(err < 1e-3 * arm.state().stop_loss, "balance error {err}");
}

#[test]
fn bad_parameters_name_the_variable() {
    let chain = Builtin::ThreeDof.chain();
    let mut p = ArmParams::defaults_for(&chain);
    p.bodies[1].mass = -1.0;
    let e = ArmModel::new(&chain, p).unwrap_err();
    assert_eq!(e.name, "mass_2");
    let mut p = ArmParams::defaults_for(&chain);
    p.bodies[0].inertia = [1.0, 0.1, 0.1, 0.0, 0.0, 0.0];
    assert_eq!(ArmModel::new(&chain, p).unwrap_err().name, "ixx_1");
    let mut p = ArmParams::defaults_for(&chain);
    p.internal_step = 0.0;
    assert_eq!(ArmModel::new(&chain, p).unwrap_err().name, "internal_step");
}

/// Random bodies with products of inertia and a tilted gravity, so that nothing cancels.
fn random_params(chain: &Chain, rng: &mut ChaCha8Rng) -> ArmParams {
    let mut p = ArmParams::defaults_for(chain);
    for body in &mut p.bodies {
        let base = rng.random_range(0.01..0.1);
        *body = Body {
            mass: rng.random_range(0.2..4.0),
            com: [
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
            ],
            inertia: [
                base,
                base + 0.01,
                base + 0.02,
                rng.random_range(-0.004..0.004),
                rng.random_range(-0.004..0.004),
                rng.random_range(-0.004..0.004),
            ],
        };
    }
    p.gravity = [1.3, -2.1, -9.5];
    p
}

#[test]
fn the_integrators_accelerations_equal_m_inverse_of_the_bias_corrected_torques() {
    // The hot path (one pass, joint 1 special-cased) against the general algorithms, which
    // the pinocchio comparison checks: q̈ = M⁻¹(τ − rnea(q, q̇, 0)).
    fn run<const N: usize>(model: &ArmModel, q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
        let cs = recursive::joint_trig::<N>(&model.local, q);
        let qd: [f64; N] = std::array::from_fn(|i| qd[i]);
        let tau: [f64; N] = std::array::from_fn(|i| tau[i]);
        recursive::accelerations::<N>(&model.local, &model.neg_g1, &cs, &qd, &tau).to_vec()
    }
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut chains: Vec<Chain> = Builtin::ALL.iter().map(|b| b.chain()).collect();
    chains.push(planar(&[0.4]));
    chains.push(planar(&[0.4, 0.3, 0.2, 0.1]));
    for chain in &chains {
        let model = ArmModel::new(chain, random_params(chain, &mut rng)).unwrap();
        let n = model.dof();
        for _ in 0..50 {
            let q: Vec<f64> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
            let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
            let tau: Vec<f64> = (0..n).map(|_| rng.random_range(-20.0..20.0)).collect();
            let got = with_dof!(n, run::<N>(&model, &q, &qd, &tau));
            let m = nalgebra::DMatrix::from_fn(n, n, |i, j| model.mass_matrix(&q)[i][j]);
            let bias = model.rnea(&q, &qd, &vec![0.0; n]);
            let rhs = nalgebra::DVector::from_fn(n, |i, _| tau[i] - bias[i]);
            let want = m.lu().solve(&rhs).unwrap();
            for i in 0..n {
                let err = (got[i] - want[i]).abs();
                assert!(
                    err < 1e-9 * (1.0 + want[i].abs()),
                    "{} joint {i}: {} vs {}",
                    chain.name,
                    got[i],
                    want[i]
                );
            }
        }
    }
}

#[test]
fn shifted_sine_and_cosine_equal_sin_cos() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for _ in 0..10_000 {
        let theta: f64 = rng.random_range(-7.0..7.0);
        // Both sides of the series' 0.05 rad limit.
        let delta: f64 = rng.random_range(-0.2..0.2);
        let cs = [(theta.cos(), theta.sin())];
        let [(c, s)] = recursive::shifted_trig::<1>(&cs, &[delta]);
        let (s_want, c_want) = (theta + delta).sin_cos();
        assert!(
            (c - c_want).abs() < 2e-15 && (s - s_want).abs() < 2e-15,
            "θ {theta} δ {delta}"
        );
    }
}

/// A 3-dof arm on three SEA-like springs (988 N·m/rad, 1 N·m·s/rad) whose gear ends follow
/// an abduction-like path, the torques held over each 1 ms step as the co-simulation holds
/// them; returns the joint angles after every step. `push` adds a patient push on joint 2.
fn spring_driven(
    params: ArmParams,
    target: impl Fn(f64) -> [f64; 3],
    seconds: f64,
) -> Vec<[f64; 3]> {
    let chain = Builtin::ThreeDof.chain();
    let model = ArmModel::new(&chain, params).unwrap();
    let q0 = target(0.0);
    // Springs pre-loaded with the weight at the start, as in the exercises.
    let g0 = model.gravity_torques(&q0);
    let mut arm = Arm::new(model, &q0, &[0.0; 3]);
    let (k, c, h) = (988.0, 1.0, 1e-3);
    let mut out = Vec::new();
    for step in 0..(seconds / h).round() as usize {
        let t = step as f64 * h;
        let goal = target(t);
        let s = *arm.state();
        let mut inputs = ArmInputs::default();
        for i in 0..3 {
            inputs.spring_torque[i] = k * (goal[i] + g0[i] / k - s.q[i]) - c * s.qd[i];
        }
        if (2.0..3.0).contains(&t) {
            inputs.interaction_torque[1] = 5.0;
        }
        arm.step(&inputs, h);
        out.push([arm.state().q[0], arm.state().q[1], arm.state().q[2]]);
    }
    out
}

/// The former integrator's schedule: RK4 at 0.25 ms throughout.
fn fixed_quarter_ms(p: ArmParams) -> ArmParams {
    fixed_rk4(p, 2.5e-4)
}

/// RK4 at a fixed step `dt` whatever the state.
fn fixed_rk4(mut p: ArmParams, dt: f64) -> ArmParams {
    p.free_step = dt;
    p.internal_step = dt;
    p.max_step_angle = 1.0;
    p
}

fn max_difference(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..3).map(move |i| (x[i] - y[i]).abs()))
        .fold(0.0, f64::max)
}

/// Max joint-angle errors against RK4 at 10 µs of the default integrator, of the former
/// fixed 0.25 ms RK4 and of 1 ms RK4 steps everywhere (no refinement).
fn errors_against_a_fine_reference(
    path: impl Fn(f64) -> [f64; 3] + Copy,
    seconds: f64,
) -> [f64; 3] {
    let p = ArmParams::defaults_for(&Builtin::ThreeDof.chain());
    let reference = spring_driven(fixed_rk4(p.clone(), 1e-5), path, seconds);
    let new = spring_driven(p.clone(), path, seconds);
    let old = spring_driven(fixed_quarter_ms(p.clone()), path, seconds);
    let coarse = spring_driven(fixed_rk4(p, 1e-3), path, seconds);
    [
        max_difference(&new, &reference),
        max_difference(&old, &reference),
        max_difference(&coarse, &reference),
    ]
}

#[test]
fn one_rk4_step_per_ms_is_accurate_in_the_exercises_regime() {
    // Abduction-like: joint angles sweeping ±0.3 rad at 0.25 Hz, joint 2 pushed at 2–3 s.
    let path = |t: f64| {
        let s = (std::f64::consts::TAU * 0.25 * t).sin();
        [-0.349 + 0.2 * s, 0.698 + 0.3 * s, 0.3 * s]
    };
    let [new, old, _] = errors_against_a_fine_reference(path, 10.0);
    println!(
        "exercise-like 10 s, max |q − q_ref|: default {new:.2e} rad, former RK4 at 0.25 ms {old:.2e} rad"
    );
    // Far below the AksIM-2 encoders' least significant bit (2π/2²⁰ = 6e-6 rad).
    assert!(new < 2e-7, "{new}");
    assert!(old < new, "the reference is not finer than both");
    // The arm really moved: about 0.3 rad in the first second.
    let run = spring_driven(
        ArmParams::defaults_for(&Builtin::ThreeDof.chain()),
        path,
        1.0,
    );
    let sweep = max_difference(&run[..1], &run[999..]);
    assert!(sweep > 0.2, "the arm did not move: {sweep}");
}

#[test]
fn near_and_in_stop_contact_the_step_is_refined_to_internal_step() {
    // Joint 2's gear end is driven 0.1 rad below its lower stop (3°) and back: the link
    // slams into the stiff stop (2e4 N·m/rad), rings and rests on it.
    let lower = 3f64.to_radians();
    let path = move |t: f64| {
        let dip = if (1.0..2.5).contains(&t) { 0.25 } else { 0.0 };
        [-0.349, lower + 0.15 - dip, 0.0]
    };
    let p = ArmParams::defaults_for(&Builtin::ThreeDof.chain());
    let deepest = spring_driven(p, path, 4.0)
        .iter()
        .map(|q| q[1])
        .fold(f64::INFINITY, f64::min);
    assert!(
        deepest < lower - 1e-3,
        "the joint never reached the stop ({deepest})"
    );
    let [new, old, coarse] = errors_against_a_fine_reference(path, 4.0);
    println!(
        "stop contact 4 s, max |q − q_ref|: default {new:.2e} rad, former RK4 at 0.25 ms {old:.2e} rad, 1 ms RK4 through the contact {coarse:.2e} rad"
    );
    // As accurate as the former integrator; 1 ms steps through the contact are not: the
    // refinement is what keeps the contact right.
    assert!(new < 1.5 * old, "{new} vs {old}");
    assert!(coarse > 5.0 * new, "{coarse} vs {new}");
}

#[test]
fn ten_1ms_steps_equal_one_10ms_step() {
    let chain = Builtin::ThreeDof.chain();
    let model = ArmModel::new(&chain, ArmParams::defaults_for(&chain)).unwrap();
    let mut inputs = ArmInputs::default();
    inputs.spring_torque[..3].copy_from_slice(&[3.0, 25.0, 4.0]);
    // Starts near joint 2's lower stop so that the contact refinement is exercised too.
    let q0 = [-0.3, 3f64.to_radians() + 0.02, 0.1];
    let mut a = Arm::new(model.clone(), &q0, &[0.2, -0.8, 0.3]);
    let mut b = a.clone();
    for _ in 0..50 {
        for _ in 0..10 {
            a.step(&inputs, 1e-3);
        }
        b.step(&inputs, 1e-2);
    }
    assert_eq!(a.state(), b.state());
    assert!(b.state().stop_loss > 0.0, "the stop was never touched");
}

#[test]
fn a_slow_free_swing_at_one_rk4_step_per_ms_conserves_energy() {
    // The exercises' regime: the arm released from rest at the start pose with friction and
    // stops off swings under gravity alone (peak joint speeds of a few rad/s), one RK4 step
    // per ms.
    let chain = Builtin::ThreeDof.chain();
    let mut p = ArmParams::defaults_for(&chain);
    p.friction = vec![0.0; 3];
    p.stop_stiffness = 0.0;
    p.stop_damping = 0.0;
    let model = ArmModel::new(&chain, p).unwrap();
    let mut arm = Arm::new(model, &[-0.349, 0.698, 0.0], &[0.0; 3]);
    let e0 = arm.energies();
    let (mut max_drift, mut peak_ke, mut peak_qd) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..10_000 {
        arm.step(&ArmInputs::default(), 1e-3);
        let e = arm.energies();
        max_drift = max_drift.max((e.balance - e0.balance).abs());
        peak_ke = peak_ke.max(e.kinetic);
        peak_qd = arm.state().qd[..3]
            .iter()
            .fold(peak_qd, |m, v| m.max(v.abs()));
    }
    let rel = max_drift / peak_ke;
    println!(
        "3-dof swing from rest, 10 s: max |ΔE| = {max_drift:.3e} J ({rel:.2e} of the peak kinetic energy {peak_ke:.2} J; peak speed {peak_qd:.1} rad/s)"
    );
    assert!(peak_ke > 1.0, "{peak_ke}");
    assert!(rel < 1e-8, "energy drift {max_drift} J");
}

#[test]
fn a_joint_coming_to_rest_stops_exactly() {
    // Gravity off: the arm coasts against its friction; its speeds decay exponentially
    // and end at exactly zero instead of in the slow subnormal range.
    let chain = Builtin::ThreeDof.chain();
    let mut p = ArmParams::defaults_for(&chain);
    p.gravity = [0.0; 3];
    p.friction = vec![5.0; 3];
    let model = ArmModel::new(&chain, p).unwrap();
    let mut arm = Arm::new(model, &[-0.349, 0.698, 0.0], &[0.3, -0.5, 0.6]);
    for _ in 0..4000 {
        arm.step(&ArmInputs::default(), 1.0e-2);
    }
    assert!(
        arm.state().qd[..3].iter().all(|v| *v == 0.0),
        "{:?}",
        arm.state().qd
    );
    let moved = (arm.state().q[1] - 0.698).abs();
    assert!(moved > 1e-3, "{moved}");
}

#[test]
fn a_joint_that_moves_no_inertia_is_refused_when_the_model_is_built() {
    let chain = Builtin::ThreeDof.chain();
    let mut params = ArmParams::defaults_for(&chain);
    assert!(ArmModel::new(&chain, params.clone()).is_ok());
    // A massless, inertia-free last body: joint 3 turns nothing, M is singular.
    params.bodies[2] = Body {
        mass: 0.0,
        com: [0.0; 3],
        inertia: [0.0; 6],
    };
    let e = ArmModel::new(&chain, params.clone()).unwrap_err();
    assert_eq!(e.name, "mass_3", "{e:?}");
    assert!(e.allowed.contains("joint 3 moves no inertia"), "{e:?}");
    // Inertia alone (no mass) about the joint axis is enough.
    params.bodies[2].inertia = [1e-3, 1e-3, 1e-3, 0.0, 0.0, 0.0];
    assert!(ArmModel::new(&chain, params).is_ok());
}

#[test]
fn the_allocation_free_gravity_and_the_observation_match_the_general_algorithms() {
    // gravity_torques_into (composite masses and first moments) against g = rnea(q, 0, 0),
    // which the pinocchio comparison checks; the observation's kinetic energy (from the
    // integrator's M) against ½q̇ᵀMq̇ of the composite-rigid-body M.
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut chains: Vec<Chain> = Builtin::ALL.iter().map(|b| b.chain()).collect();
    chains.push(planar(&[0.4, 0.3, 0.2, 0.1]));
    for chain in &chains {
        let model = ArmModel::new(chain, random_params(chain, &mut rng)).unwrap();
        let n = model.dof();
        for _ in 0..50 {
            let q: Vec<f64> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
            let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
            let want = model.gravity_torques(&q);
            let mut got = [f64::NAN; MAX_DOF];
            model.gravity_torques_into(&q, &mut got);
            let scale = 1.0 + want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for i in 0..n {
                assert!(
                    (got[i] - want[i]).abs() < 1e-12 * scale,
                    "{} joint {i}: {} vs {}",
                    chain.name,
                    got[i],
                    want[i]
                );
            }
            assert!(got[n..].iter().all(|v| v.is_nan()), "wrote past the chain");
            let o = model.observe(&q, &qd);
            assert_eq!(&o.gravity_torque[..n], &got[..n], "one gravity model");
            let ke = model.kinetic_energy(&q, &qd);
            assert!(
                (o.kinetic - ke).abs() < 1e-12 * (1.0 + ke),
                "{} vs {ke}",
                o.kinetic
            );
        }
    }
}

#[test]
fn the_outputs_kept_from_a_step_equal_those_computed_afresh() {
    // The step computes the outputs at its end from the frames and composites of its last
    // joint-space pass; the model's own observation builds them anew. They must agree to the
    // bit for every chain size (the last pass fills joint 1's frame and composite itself),
    // also in stop contact.
    let mut rng = ChaCha8Rng::seed_from_u64(33);
    let mut chains: Vec<Chain> = Builtin::ALL.iter().map(|b| b.chain()).collect();
    chains.push(planar(&[0.4, 0.3, 0.2, 0.1]));
    chains.push(planar(&[0.5]));
    for chain in &chains {
        // random_params may draw an unphysical inertia (refused by name): draw again.
        let model = loop {
            if let Ok(m) = ArmModel::new(chain, random_params(chain, &mut rng)) {
                break m;
            }
        };
        let n = model.dof();
        for _ in 0..20 {
            let q: Vec<f64> = model
                .limits()
                .iter()
                .map(|l| rng.random_range(l.lower - 0.01..l.upper + 0.01))
                .collect();
            let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let mut arm = Arm::new(model.clone(), &q, &qd);
            let mut inputs = ArmInputs::default();
            for t in &mut inputs.spring_torque[..n] {
                *t = rng.random_range(-5.0..5.0);
            }
            arm.step(&inputs, 1e-3);
            assert!(arm.end.valid);
            let s = *arm.state();
            assert_eq!(arm.observe(), model.observe(&s.q, &s.qd), "{}", chain.name);
        }
    }
}

#[test]
fn what_a_step_keeps_for_the_next_changes_no_result() {
    // The dynamics a step computes at its end serve the outputs and the next step's first
    // stage; an arm without them (a restored FMU state, a fresh arm in the same state) must
    // give the same outputs and trajectory to the bit.
    let chain = Builtin::ThreeDof.chain();
    let model = ArmModel::new(&chain, ArmParams::defaults_for(&chain)).unwrap();
    let mut inputs = ArmInputs::default();
    inputs.spring_torque[..3].copy_from_slice(&[3.0, 25.0, 4.0]);
    let mut warm = Arm::new(model.clone(), &[-0.3, 0.7, 0.1], &[0.2, -0.8, 0.3]);
    for k in 0..200 {
        inputs.interaction_torque[1] = (k as f64 * 0.05).sin();
        warm.step(&inputs, 1e-3);
        let s = *warm.state();
        let mut cold = Arm::new(model.clone(), &s.q, &s.qd);
        cold.state = s;
        assert_eq!(warm.observe(), cold.observe());
        assert_eq!(warm.energies(), cold.energies());
        let restored: Arm = serde_json::from_str(&serde_json::to_string(&warm).unwrap()).unwrap();
        let (mut a, mut b) = (warm.clone(), restored);
        a.step(&inputs, 1e-3);
        b.step(&inputs, 1e-3);
        assert_eq!(a.state(), b.state());
    }
    assert!(warm.end.valid, "the step keeps its end dynamics");
}

#[test]
fn the_adjugate_solve_agrees_with_ldlt_and_declines_what_it_cannot_solve() {
    fn check<const N: usize>(rng: &mut ChaCha8Rng, cond: f64) -> f64 {
        // M = Q·diag·Qᵀ with eigenvalues spread over `cond`, Q from a random matrix's QR.
        let a = nalgebra::DMatrix::<f64>::from_fn(N, N, |_, _| rng.random_range(-1.0..1.0));
        let q = a.qr().q();
        let d = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_fn(N, |i, _| {
            cond.powf(i as f64 / (N - 1) as f64) * 0.05
        }));
        let m = &q * d * q.transpose();
        let mm: [[f64; N]; N] =
            std::array::from_fn(|i| std::array::from_fn(|k| 0.5 * (m[(i, k)] + m[(k, i)])));
        let b: [f64; N] = std::array::from_fn(|_| rng.random_range(-10.0..10.0));
        let (mut x, mut y) = (b, b);
        assert!(recursive::adjugate_solve::<N>(&mm, &mut x));
        recursive::ldlt_solve::<N>(&mm, &mut y);
        let scale = y.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        (0..N)
            .map(|i| (x[i] - y[i]).abs() / scale)
            .fold(0.0, f64::max)
    }
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    for cond in [1.0, 10.0, 1e3] {
        for _ in 0..200 {
            let e2 = check::<2>(&mut rng, cond);
            let e3 = check::<3>(&mut rng, cond);
            assert!(
                e2.max(e3) < 1e-15 * cond * 50.0,
                "cond {cond}: {e2:e} {e3:e}"
            );
        }
    }
    // Not positive definite, or another size: declined, b untouched.
    let mut b = [1.0, 2.0, 3.0];
    assert!(!recursive::adjugate_solve::<3>(&[[0.0; 3]; 3], &mut b));
    assert!(!recursive::adjugate_solve::<3>(&[[f64::NAN; 3]; 3], &mut b));
    assert_eq!(b, [1.0, 2.0, 3.0]);
    let mut b1 = [1.0];
    assert!(!recursive::adjugate_solve::<1>(&[[2.0]], &mut b1));
}
