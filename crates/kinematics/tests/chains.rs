//! Cross-checks of the chain machinery against the thesis's closed forms.

use kinematics::{Builtin, Chain, Pose};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};

fn random_q(chain: &Chain, rng: &mut impl Rng) -> Vec<f64> {
    chain
        .limits()
        .iter()
        .map(|l| rng.random_range(l.lower..=l.upper))
        .collect()
}

#[test]
fn dh_and_mdh_give_the_same_full_transform() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for (dh, mdh) in [
        (Builtin::TwoDofCaseDh, Builtin::TwoDofCaseMdh),
        (Builtin::TwoDofBenchDh, Builtin::TwoDofBenchMdh),
    ] {
        let (a, b) = (dh.chain(), mdh.chain());
        for _ in 0..500 {
            let q = random_q(&a, &mut rng);
            let diff = a.fk_matrix(&q) - b.fk_matrix(&q);
            assert!(diff.norm() < 1e-12, "{dh:?} vs {mdh:?} at {q:?}: {diff}");
        }
    }
}

#[test]
fn forward_kinematics_matches_the_closed_form() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    for (b, a2, d1, d2) in [
        (Builtin::TwoDofCaseDh, 0.326, 0.21074, 0.10624),
        (Builtin::TwoDofBenchMdh, 0.270, 0.21074, 0.04864),
    ] {
        let chain = b.chain();
        for _ in 0..500 {
            let q = random_q(&chain, &mut rng);
            let (s1, c1) = q[0].sin_cos();
            let (s2, c2) = q[1].sin_cos();
            let expect = Vector3::new(a2 * c2 * c1 - d2 * s1, a2 * c2 * s1 + d2 * c1, a2 * s2 + d1);
            assert!((chain.position(&q) - expect).norm() < 1e-12);
        }
    }
}

#[test]
fn three_dof_reproduces_the_thesis_product_of_transforms() {
    // T = T_y(t_y1) R_z(β1) R_x(β2) T1 T2 T3 T4 T_y(t_y2), written out independently.
    use nalgebra::{Matrix4, Rotation3};
    let rx = |a: f64| Rotation3::from_axis_angle(&Vector3::x_axis(), a).to_homogeneous();
    let rz = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), a).to_homogeneous();
    let tr = |x: f64, y: f64, z: f64| Matrix4::new_translation(&Vector3::new(x, y, z));
    let chain = Builtin::ThreeDof.chain();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let q = random_q(&chain, &mut rng);
        let t = tr(0.0, -0.950186, 0.0)
            * rz(20f64.to_radians())
            * rx(90f64.to_radians())
            * rz(q[0])
            * tr(0.0, 0.0, -0.72102)
            * rx((-120f64).to_radians())
            * rz(q[1])
            * rx((-60f64).to_radians())
            * rz(q[2])
            * rx((-90f64).to_radians())
            * tr(0.0, 0.0, 0.22993)
            * tr(0.0, -0.1078, 0.0);
        assert!((chain.fk_matrix(&q) - t).norm() < 1e-12);
    }
}

#[test]
fn jacobian_matches_finite_differences_of_fk() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    for b in Builtin::ALL {
        let chain = b.chain();
        for _ in 0..50 {
            let q = random_q(&chain, &mut rng);
            let j = chain.jacobian(&q);
            let t0 = chain.fk(&q);
            for i in 0..q.len() {
                let h = 1e-6;
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[i] += h;
                qm[i] -= h;
                let (tp, tm) = (chain.fk(&qp), chain.fk(&qm));
                let lin = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
                // Angular velocity from the rotation difference: (R+ R−ᵀ) ≈ exp([ω]× 2h).
                let w = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
                assert!(
                    (lin - j.fixed_view::<3, 1>(0, i)).norm() < 1e-7,
                    "{b:?} linear col {i}"
                );
                assert!(
                    (w - j.fixed_view::<3, 1>(3, i)).norm() < 1e-7,
                    "{b:?} angular col {i}"
                );
            }
            let _ = t0;
        }
    }
}

#[test]
fn pose_of_fk_round_trips_through_rpy() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let chain = Builtin::ThreeDof.chain();
    for _ in 0..500 {
        let q = random_q(&chain, &mut rng);
        let t = chain.fk(&q);
        let back = Pose::from_isometry(&t).to_isometry();
        assert!((back.to_homogeneous() - t.to_homogeneous()).norm() < 1e-9);
    }
}

#[test]
fn three_dof_workspace_is_a_sphere_portion() {
    use kinematics::workspace::{Sampling, fit_sphere, sample};
    let chain = Builtin::ThreeDof.chain();
    let pts: Vec<_> = sample(
        &chain,
        Sampling::Grid {
            step: 15f64.to_radians(),
        },
    )
    .iter()
    .map(|s| s.pose.translation.vector)
    .collect();
    let fit = fit_sphere(&pts).unwrap();
    // Radius = |(0, t_y2, d4)| = √(0.1078² + 0.22993²).
    assert!(
        (fit.radius - 0.1078f64.hypot(0.22993)).abs() < 1e-9,
        "radius {}",
        fit.radius
    );
    assert!(fit.max_residual < 1e-9);
    // The centre is where the three joint axes meet: base translation plus d1 along z0.
    let centre = chain.base * nalgebra::Point3::new(0.0, 0.0, -0.72102);
    assert!((Vector3::from(fit.centre) - centre.coords).norm() < 1e-9);
}
