//! Prints, as JSON, what an independent rigid-body library needs to rebuild each arm and the
//! values this crate computes for it: the chain's DH rows, base and tool transforms, the body
//! parameters and gravity, and M(q), g(q), C(q, q̇)·q̇ at seeded random configurations.
//! `tests/python/test_arm_dynamics_pinocchio.py` compares them with pinocchio.
//!
//! `cargo run --release -p arm-dynamics --example dynamics_json`

use arm_dynamics::{ArmModel, ArmParams, Body};
use kinematics::{Builtin, Chain, Convention};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

fn matrix4(iso: &nalgebra::Isometry3<f64>) -> Value {
    let m = iso.to_homogeneous();
    json!(
        (0..4)
            .map(|r| (0..4).map(|c| m[(r, c)]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    )
}

fn case(name: &str, chain: &Chain, params: ArmParams, rng: &mut ChaCha8Rng) -> Value {
    let model = ArmModel::new(chain, params.clone()).expect("valid parameters");
    let n = model.dof();
    let samples: Vec<Value> = (0..20)
        .map(|_| {
            let q: Vec<f64> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
            let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            json!({
                "q": q,
                "qd": qd,
                "mass_matrix": model.mass_matrix(&q),
                "gravity": model.gravity_torques(&q),
                "coriolis": model.coriolis_torques(&q, &qd),
            })
        })
        .collect();
    json!({
        "name": name,
        "convention": match chain.convention { Convention::Standard => "standard", Convention::Modified => "modified" },
        "base": matrix4(&chain.base),
        "tool": matrix4(&chain.tool),
        "links": chain.links.iter().map(|l| json!({
            "a": l.a, "alpha": l.alpha, "d": l.d, "theta": l.theta, "joint": l.joint.is_some()
        })).collect::<Vec<_>>(),
        "bodies": params.bodies.iter().map(|b| json!({
            "mass": b.mass, "com": b.com, "inertia": b.inertia
        })).collect::<Vec<_>>(),
        "gravity": params.gravity,
        "samples": samples,
    })
}

fn main() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut cases = Vec::new();
    for (name, b) in [
        ("3dof", Builtin::ThreeDof),
        ("2dof-bench-dh", Builtin::TwoDofBenchDh),
        ("2dof-case-mdh", Builtin::TwoDofCaseMdh),
    ] {
        let chain = b.chain();
        cases.push(case(
            &format!("{name} defaults"),
            &chain,
            ArmParams::defaults_for(&chain),
            &mut rng,
        ));
        // Random bodies with products of inertia and a tilted gravity, so nothing cancels.
        let mut p = ArmParams::defaults_for(&chain);
        for body in &mut p.bodies {
            let (a, b2, c) = (
                rng.random_range(0.01..0.1),
                rng.random_range(0.01..0.1),
                rng.random_range(0.01..0.1),
            );
            let (xy, xz, yz) = (
                rng.random_range(-0.004..0.004),
                rng.random_range(-0.004..0.004),
                rng.random_range(-0.004..0.004),
            );
            *body = Body {
                mass: rng.random_range(0.2..4.0),
                com: [
                    rng.random_range(-0.2..0.2),
                    rng.random_range(-0.2..0.2),
                    rng.random_range(-0.2..0.2),
                ],
                // Diagonally dominant with a+b, a+c, b+c ≥ the third: a physical tensor.
                inertia: [a + b2 + c, a + b2 + c + 0.01, a + b2 + c + 0.02, xy, xz, yz],
            };
        }
        p.gravity = [1.3, -2.1, -9.5];
        cases.push(case(&format!("{name} random"), &chain, p, &mut rng));
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&json!({ "cases": cases })).expect("JSON")
    );
}
