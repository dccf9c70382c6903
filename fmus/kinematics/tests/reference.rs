//! Forward kinematics of the 3-dof chain (the FMU's default) run directly with the
//! kinematics crate on the abduction test path; the Python suite replays the inputs through
//! the packaged Kinematics FMU with fmpy and compares.

use kinematics::{Builtin, InputRepr, JointTrajectory, Pose};

#[test]
fn direct_run_reference_for_fmpy() {
    let chain = Builtin::ThreeDof.chain();
    // Every 10th sample of the 10 s abduction path: 1 001 configurations, replayed one per
    // 1 ms communication step (the FMU is stateless, and fmpy's Co-Simulation loop uses the
    // default experiment's 1 ms step with at most 1 000 steps).
    let traj = JointTrajectory::abduction();
    let h = traj.dt;
    let path: Vec<Vec<f64>> = traj.q.iter().step_by(10).cloned().collect();
    assert_eq!(path.len(), 1001);
    let row = |q: &[f64]| {
        let t = chain.fk(q);
        let p = Pose::from_isometry(&t);
        let f = InputRepr::Continuous.features(&t);
        // The 3-dof chain has no Jacobian outputs (they stay 0); J11 is recorded to check it.
        vec![p.x, p.y, p.z, p.roll, p.pitch, p.yaw, f[3], f[4], f[5], 0.0]
    };
    let inputs: Vec<(f64, Vec<f64>)> = path
        .iter()
        .enumerate()
        .map(|(k, q)| (k as f64 * h, q.clone()))
        .collect();
    // fmpy records after initialization (inputs of t = 0) and after each step, where the
    // inputs are still those applied at the step's start.
    let mut outputs = vec![(0.0, row(&path[0]))];
    for (k, q) in path.iter().enumerate().take(path.len() - 1) {
        outputs.push(((k + 1) as f64 * h, row(q)));
    }
    // The y axis is a unit vector and roll/pitch/yaw rebuild the same rotation.
    for (_, r) in &outputs {
        assert!(((r[6] * r[6] + r[7] * r[7] + r[8] * r[8]).sqrt() - 1.0).abs() < 1e-12);
        let rot = kinematics::pose::rotation_from_rpy(r[3], r[4], r[5]);
        assert!((rot.matrix()[(1, 1)] - r[7]).abs() < 1e-9);
    }
    fmu_export::reference::write_reference(
        "Kinematics",
        &["q1", "q2", "q3"],
        &inputs,
        &[
            "x", "y", "z", "roll", "pitch", "yaw", "r12", "r22", "r32", "J11",
        ],
        &outputs,
    )
    .unwrap();
}
