//! The shipped 3-dof network evaluated directly with the kinematics crate (`AnfisIk`, then
//! `moving_average` with the FMU's default window of 900 samples) on 1 s of the abduction
//! path at 1 ms (t = 2…3 s, its fastest part; fmpy's Co-Simulation loop takes the default
//! experiment's 1 ms step and at most 1 000 steps); the Python suite replays the poses through the packaged AnfisIK FMU (default
//! parameters, network loaded from the FMU's resources/) with fmpy and compares.

use kinematics::ik::moving_average;
use kinematics::{AnfisIk, Builtin, IkNetworks, InputRepr, JointTrajectory, Pose};

#[test]
fn direct_run_reference_for_fmpy() {
    let chain = Builtin::ThreeDof.chain();
    let nets = IkNetworks::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/anfis-3dof.json"),
    )
    .unwrap();
    let mut ik = AnfisIk::new(nets);
    let traj = JointTrajectory::abduction();
    let h = traj.dt;
    let segment = &traj.q[2000..=3000];
    let window = 900;
    let names = ["x", "y", "z", "roll", "pitch", "yaw", "r12", "r22", "r32"];
    let mut inputs = Vec::new();
    let mut raw: Vec<Vec<f64>> = Vec::new();
    let mut worst = 0.0f64;
    for (k, q) in segment.iter().enumerate() {
        let t = chain.fk(q);
        let p = Pose::from_isometry(&t);
        let f = InputRepr::Continuous.features(&t);
        inputs.push((
            k as f64 * h,
            vec![p.x, p.y, p.z, p.roll, p.pitch, p.yaw, f[3], f[4], f[5]],
        ));
        let qh = ik.solve(&t);
        worst = worst.max((chain.position(&qh) - chain.position(q)).norm());
        raw.push(qh);
    }
    assert!(worst < 5e-4, "unfiltered ANFIS max |dp| = {worst} m");
    // Filtered output of a sequence: the last value of the moving average.
    let filtered = |seq: &[&Vec<f64>]| -> Vec<f64> {
        let tail = &seq[seq.len().saturating_sub(window)..];
        let mut row: Vec<f64> = (0..3)
            .map(|j| {
                let col: Vec<f64> = tail.iter().map(|r| r[j]).collect();
                *moving_average(&col, window).last().unwrap()
            })
            .collect();
        row.push(0.0); // `clamped`: the path keeps 10 deg from every stop
        row
    };
    // fmpy records after initialization (the window holds the first pose) and after each
    // step k, where the window holds samples 0..=k and the inputs are still those of k.
    let mut outputs = vec![(0.0, filtered(&[&raw[0]]))];
    let mut window_seq: Vec<&Vec<f64>> = Vec::new();
    for (k, r) in raw.iter().enumerate().take(raw.len() - 1) {
        window_seq.push(r);
        let mut seq = window_seq[window_seq.len().saturating_sub(window)..].to_vec();
        seq.push(r);
        outputs.push(((k + 1) as f64 * h, filtered(&seq)));
    }
    fmu_export::reference::write_reference(
        "AnfisIK",
        &names,
        &inputs,
        &["q1", "q2", "q3", "clamped"],
        &outputs,
    )
    .unwrap();
}
