//! The shipped 3-dof network evaluated directly with the kinematics crate, as the FMU's
//! defaults do (`anfis_refined`: the network output refined by `kinematics::refine` from the
//! seed and from the previous output; no moving average), on 1 s of the abduction path at 1 ms
//! (t = 2…3 s, its fastest part; fmpy's Co-Simulation loop takes the default experiment's 1 ms
//! step and at most 1 000 steps); the Python suite replays the poses through the packaged
//! AnfisIK FMU (default parameters, network loaded from the FMU's resources/) with fmpy and
//! compares.

use kinematics::refine::Target;
use kinematics::{AnfisIk, Builtin, IkNetworks, InputRepr, JointTrajectory, Pose, Refinement};
use nalgebra::Vector3;

#[test]
fn direct_run_reference_for_fmpy() {
    let chain = Builtin::ThreeDof.chain();
    let lim = chain.limits();
    let nets = IkNetworks::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/anfis-3dof.json"),
    )
    .unwrap();
    let mut ik = AnfisIk::new(nets);
    let refinement = Refinement::default();
    let traj = JointTrajectory::abduction();
    let h = traj.dt;
    let segment = &traj.q[2000..=3000];
    let names = ["x", "y", "z", "roll", "pitch", "yaw", "r12", "r22", "r32"];
    let mut inputs = Vec::new();
    let mut targets = Vec::new();
    let mut seeds = Vec::new();
    for (k, q) in segment.iter().enumerate() {
        let t = chain.fk(q);
        let p = Pose::from_isometry(&t);
        let f = InputRepr::Continuous.features(&t);
        inputs.push((
            k as f64 * h,
            vec![p.x, p.y, p.z, p.roll, p.pitch, p.yaw, f[3], f[4], f[5]],
        ));
        // What the FMU builds from its inputs.
        targets.push(Target::new(
            Vector3::new(p.x, p.y, p.z),
            Vector3::new(f[3], f[4], f[5]),
        ));
        seeds.push(ik.solve(&t));
    }
    let solve = |k: usize, previous: Option<&[f64]>| {
        let mut q = [0.0; 3];
        let o = refinement.solve(&chain, &lim, &targets[k], &seeds[k], previous, &mut q);
        (q, o)
    };
    let row = |q: [f64; 3], o: kinematics::Outcome| {
        vec![
            q[0],
            q[1],
            q[2],
            0.0, // `clamped`: the path keeps 10° from every stop
            f64::from(u8::from(o.reachable)),
            o.position_residual,
        ]
    };
    // The committed history: sample k's output given sample k−1's.
    let mut raw: Vec<[f64; 3]> = Vec::new();
    let mut worst = 0.0f64;
    for (k, q) in segment.iter().enumerate() {
        let (out, o) = solve(k, raw.last().map(|r| &r[..]));
        assert!(o.reachable, "sample {k}: {o:?}");
        worst = worst.max((chain.position(&out) - chain.position(q)).norm());
        raw.push(out);
    }
    assert!(worst < 1e-9, "refined max |dp| = {worst} m");
    // fmpy records after initialization (no history) and after each step k, when the history
    // ends with sample k and the inputs are still those of sample k.
    let (q0, o0) = solve(0, None);
    let mut outputs = vec![(0.0, row(q0, o0))];
    for (k, prev) in raw.iter().enumerate().take(raw.len() - 1) {
        let (q, o) = solve(k, Some(&prev[..]));
        outputs.push(((k + 1) as f64 * h, row(q, o)));
    }
    fmu_export::reference::write_reference(
        "AnfisIK",
        &names,
        &inputs,
        &[
            "q1",
            "q2",
            "q3",
            "clamped",
            "reachable",
            "position_residual",
        ],
        &outputs,
    )
    .unwrap();
}
