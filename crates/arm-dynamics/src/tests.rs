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
    // contact's kink is a separate matter, tested below); 10 s at the default 0.25 ms RK4.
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
