//! End-to-end checks of ANFIS inverse kinematics on small, quick training runs.

use kinematics::anfis::{self, FORMAT_VERSION, IkNetworks, TrainOptions};
use kinematics::trajectory::training_sets;
use kinematics::workspace::{Sampling, sample};
use kinematics::{AnfisIk, Builtin, Density, IkErrors, InputRepr, JointTrajectory};

fn train_all(
    chain_b: Builtin,
    repr: InputRepr,
    step: f64,
    epochs: usize,
    min_cond: f64,
) -> IkNetworks {
    let chain = chain_b.chain();
    let joints: Vec<usize> = (0..chain.dof()).collect();
    let sets = training_sets(&chain, Sampling::Grid { step }, repr, &joints, min_cond);
    let opts = TrainOptions {
        epochs,
        ..Default::default()
    };
    let nets = sets
        .iter()
        .zip(&joints)
        .map(|(s, &j)| (j, anfis::train(s, None, &opts, |_| {}).unwrap().0))
        .collect();
    IkNetworks {
        format_version: FORMAT_VERSION,
        chain,
        repr,
        joints: nets,
    }
}

fn evaluate(nets: IkNetworks, traj: &JointTrajectory) -> IkErrors {
    let chain = nets.chain.clone();
    let mut ik = AnfisIk::new(nets);
    let q: Vec<Vec<f64>> = traj.poses(&chain).iter().map(|p| ik.solve(p)).collect();
    IkErrors::measure(&chain, traj, &q)
}

#[test]
fn bench_networks_reach_the_thesis_accuracy_and_survive_a_save_load_cycle() {
    let chain = Builtin::TwoDofBenchDh.chain();
    let nets = train_all(
        Builtin::TwoDofBenchDh,
        InputRepr::Rpy,
        Density::Sds.step(&chain),
        3,
        0.0,
    );
    let dir = std::env::temp_dir().join(format!("kin-anfis-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bench.json");
    nets.save(&path).unwrap();
    let loaded = IkNetworks::load(&path).unwrap();
    let mut traj = JointTrajectory::bench();
    traj.q = traj.q.into_iter().step_by(50).collect();
    let e = evaluate(loaded, &traj);
    assert!(
        e.joint_rmse.iter().all(|&r| r <= 1e-5),
        "joint RMSE {:?}",
        e.joint_rmse
    );
}

#[test]
fn continuous_inputs_stay_continuous_where_rpy_inputs_jump() {
    let chain = Builtin::ThreeDof.chain();
    // Over the workspace, roll and yaw sweep (almost) the whole circle …
    let pts = sample(
        &chain,
        Sampling::Grid {
            step: 10f64.to_radians(),
        },
    );
    let rolls: Vec<f64> = pts
        .iter()
        .map(|s| InputRepr::Rpy.features(&s.pose)[3])
        .collect();
    let span = rolls.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - rolls.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(span > 1.8 * std::f64::consts::PI, "roll span {span}");
    // … while along a 1 kHz path every continuous input moves by less than 1e-3 per sample.
    for traj in [JointTrajectory::abduction(), JointTrajectory::flexion()] {
        let f: Vec<[f64; 6]> = traj
            .poses(&chain)
            .iter()
            .map(|p| InputRepr::Continuous.features(p))
            .collect();
        let worst = f
            .windows(2)
            .flat_map(|w| (0..6).map(move |i| (w[1][i] - w[0][i]).abs()))
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-3,
            "{} worst per-sample input change {worst}",
            traj.name
        );
    }
}

#[test]
fn small_three_dof_networks_track_abduction_within_a_few_millimetres() {
    // A 15° grid and 8 epochs keep this test quick; the documented run (10° grid,
    // 350 epochs) reaches ~0.1 mm.
    let nets = train_all(
        Builtin::ThreeDof,
        InputRepr::Continuous,
        15f64.to_radians(),
        8,
        0.2,
    );
    let mut traj = JointTrajectory::abduction();
    traj.q = traj.q.into_iter().step_by(20).collect();
    let e = evaluate(nets, &traj);
    assert!(
        e.cartesian_rmse.iter().all(|&r| r < 2e-3),
        "cartesian RMSE {:?}",
        e.cartesian_rmse
    );
    // Joint outputs never step more than the path itself (plus a small margin) between samples.
    for (a, b) in e.max_step.iter().zip(&e.true_max_step) {
        assert!(*a < 1.5 * b, "step {a} vs path {b}");
    }
}
