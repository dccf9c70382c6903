//! The AnfisIK model driven through `FmuModel` (variable table, validate, update_outputs) and
//! its public `load`/`advance` (the bodies of `initialize`/`do_step`, which need an FMI
//! context): IK round trips, agreement with the kinematics crate, clamping, mode errors,
//! the moving average across state save/restore, and resource loading.

use std::path::{Path, PathBuf};

use anfis_ik_fmu::AnfisIkFmu;
use fmu_export::{FmuModel, by_name};
use kinematics::ik::moving_average;
use kinematics::{AnfisIk, Branch, Builtin, Chain, Differential, IkNetworks, JointTrajectory};
use nalgebra::Isometry3;

fn resources() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")
}

fn set(m: &mut AnfisIkFmu, name: &str, x: f64) {
    by_name::set_f64(m, name, x)
}
fn get(m: &AnfisIkFmu, name: &str) -> f64 {
    by_name::get_f64(m, name)
}
fn clamped(m: &AnfisIkFmu) -> bool {
    by_name::get_bool(m, "clamped")
}
fn reachable(m: &AnfisIkFmu) -> bool {
    by_name::get_bool(m, "reachable")
}

/// Sets all nine pose inputs from an end-effector transform, as the Kinematics FMU would.
fn set_pose(m: &mut AnfisIkFmu, t: &Isometry3<f64>) {
    let pose = kinematics::Pose::from_isometry(t);
    let r = t.rotation.to_rotation_matrix();
    let r = r.matrix();
    for (name, v) in [
        ("x", pose.x),
        ("y", pose.y),
        ("z", pose.z),
        ("roll", pose.roll),
        ("pitch", pose.pitch),
        ("yaw", pose.yaw),
        ("r12", r[(0, 1)]),
        ("r22", r[(1, 1)]),
        ("r32", r[(2, 1)]),
    ] {
        set(m, name, v);
    }
}

fn outputs(m: &AnfisIkFmu) -> [f64; 3] {
    [get(m, "q1"), get(m, "q2"), get(m, "q3")]
}

/// Model with `chain`, `mode`, `window`, loaded from the shipped resources.
fn model(chain: i32, mode: i32, window: i32) -> AnfisIkFmu {
    let mut m = AnfisIkFmu::new();
    by_name::set_i32(&mut m, "chain", chain);
    by_name::set_i32(&mut m, "mode", mode);
    by_name::set_i32(&mut m, "moving_average_window", window);
    m.validate().unwrap();
    m.load(Some(&resources())).unwrap();
    m
}

/// Runs the model over a path as a host does at every communication point (set inputs,
/// read outputs, step) and returns the outputs.
fn run(m: &mut AnfisIkFmu, chain: &Chain, path: &[Vec<f64>], h: f64) -> Vec<[f64; 3]> {
    path.iter()
        .map(|q| {
            set_pose(m, &chain.fk(q));
            m.update_outputs();
            let out = outputs(m);
            m.advance(h);
            out
        })
        .collect()
}

fn max_position_error(chain: &Chain, path: &[Vec<f64>], out: &[[f64; 3]]) -> f64 {
    let n = chain.dof();
    path.iter()
        .zip(out)
        .map(|(q, o)| (chain.position(q) - chain.position(&o[..n])).norm())
        .fold(0.0, f64::max)
}

#[test]
fn anfis_round_trip_on_the_3dof_abduction_and_flexion_paths() {
    let chain = Builtin::ThreeDof.chain();
    let nets = IkNetworks::load(&resources().join("anfis-3dof.json")).unwrap();
    for traj in [JointTrajectory::abduction(), JointTrajectory::flexion()] {
        // Every 5th sample of the 10 s path (2 001 poses) keeps the debug-build test short.
        let path: Vec<Vec<f64>> = traj.q.iter().step_by(5).cloned().collect();
        let mut m = model(3, 1, 0);
        let out = run(&mut m, &chain, &path, 5e-3);
        // Same numbers as the kinematics crate's evaluator on the same poses.
        let mut ik = AnfisIk::new(nets.clone());
        for (q, o) in path.iter().zip(&out) {
            let want = ik.solve(&chain.fk(q));
            for j in 0..3 {
                assert!((o[j] - want[j]).abs() < 1e-12, "{} {q:?}", traj.name);
            }
        }
        // FK(IK(pose)) within 0.5 mm everywhere (docs: 0.26 mm max on these paths).
        let err = max_position_error(&chain, &path, &out);
        assert!(err < 5e-4, "{}: max |dp| = {err} m", traj.name);
        assert!(!m.networks().unwrap().joints.is_empty());
    }
}

#[test]
fn two_dof_bench_round_trip_in_all_three_modes() {
    let chain = Builtin::TwoDofBenchDh.chain();
    // The first 4 s of the bench path at 1 ms.
    let traj = JointTrajectory::bench();
    let path: Vec<Vec<f64>> = traj.q[..4001].to_vec();
    let h = traj.dt;
    let points: Vec<_> = path.iter().map(|q| chain.position(q)).collect();

    let anfis = run(&mut model(2, 1, 0), &chain, &path, h);
    let e = max_position_error(&chain, &path, &anfis);
    assert!(e < 1e-5, "anfis: {e} m");

    let analytic = run(&mut model(2, 2, 0), &chain, &path, h);
    let want = kinematics::TwoDof::from_chain(&chain)
        .unwrap()
        .solve_path(&points, Branch::Nearest);
    for (o, w) in analytic.iter().zip(&want) {
        assert_eq!([o[0], o[1]], *w, "analytic = TwoDof::solve_path");
        assert_eq!(o[2], 0.0);
    }
    assert!(max_position_error(&chain, &path, &analytic) < 1e-12);

    let differential = run(&mut model(2, 3, 0), &chain, &path, h);
    let q0 = [differential[0][0], differential[0][1]];
    assert!((q0[0] - path[0][0]).abs() < 1e-12 && (q0[1] - path[0][1]).abs() < 1e-12);
    let tracked = Differential::default().track(&chain, &q0, &points, h);
    for (o, w) in differential.iter().zip(&tracked) {
        assert!((o[0] - w[0]).abs() < 1e-12 && (o[1] - w[1]).abs() < 1e-12);
    }
    let e = max_position_error(&chain, &path, &differential);
    assert!(e < 1e-4, "differential open loop: {e} m");

    // Closed loop with K = 100 1/s drifts less, and matches Differential::track with it.
    let mut m = model(2, 3, 0);
    set(&mut m, "feedback_gain", 100.0);
    m.validate().unwrap();
    let clik = run(&mut m, &chain, &path, h);
    let tracked = Differential {
        feedback_gain: 100.0,
        ..Default::default()
    }
    .track(&chain, &q0, &points, h);
    for (o, w) in clik.iter().zip(&tracked) {
        assert!((o[0] - w[0]).abs() < 1e-12 && (o[1] - w[1]).abs() < 1e-12);
    }
    assert!(max_position_error(&chain, &path, &clik) < e);
}

#[test]
fn differential_start_from_parameters() {
    let chain = Builtin::TwoDofBenchDh.chain();
    let mut m = AnfisIkFmu::new();
    by_name::set_i32(&mut m, "chain", 2);
    by_name::set_i32(&mut m, "mode", 3);
    by_name::set_bool(&mut m, "initial_from_pose", false);
    set(&mut m, "initial_q1", 0.1);
    set(&mut m, "initial_q2", -0.2);
    m.load(None).unwrap();
    set_pose(&mut m, &chain.fk(&[0.05, -0.1]));
    m.update_outputs();
    assert_eq!(outputs(&m), [0.1, -0.2, 0.0]);
}

#[test]
fn outputs_are_clamped_and_flagged() {
    let chain = Builtin::ThreeDof.chain();
    let lim = chain.limits();
    let mut m = model(3, 1, 0);
    set_pose(&mut m, &chain.fk(&[0.0, 1.5, 0.5]));
    m.update_outputs();
    assert!(!clamped(&m));
    // theta1 = 70 deg is 24 deg beyond its upper stop (46 deg).
    set_pose(&mut m, &chain.fk(&[70f64.to_radians(), 1.5, 0.5]));
    m.update_outputs();
    assert!(clamped(&m));
    let q = outputs(&m);
    assert_eq!(q[0], lim[0].upper);
    for j in 0..3 {
        assert!(lim[j].contains(q[j], 0.0));
    }
    // Analytic on the bench: an unreachable point holds the previous (in-range) solution.
    let bench = Builtin::TwoDofBenchDh.chain();
    let mut m = model(2, 2, 0);
    set_pose(&mut m, &bench.fk(&[0.1, -0.1]));
    m.update_outputs();
    let before = outputs(&m);
    assert!(m.advance(1e-3).is_none());
    set(&mut m, "z", 5.0);
    m.update_outputs();
    assert_eq!(outputs(&m), before);
    assert!(!reachable(&m));
    let msg = m.advance(1e-3).expect("unreachable is reported");
    assert!(
        msg.contains("not reachable") && msg.contains("holding the previous solution"),
        "{msg}"
    );

    // Refined (the default mode): beyond the stop, θ1 rests on it, flagged clamped and not
    // reachable, the other joints still inside their ranges.
    let mut m = model(3, 4, 0);
    set_pose(&mut m, &chain.fk(&[70f64.to_radians(), 1.5, 0.5]));
    m.update_outputs();
    let q = outputs(&m);
    assert!(clamped(&m) && !reachable(&m));
    assert!((q[0] - lim[0].upper).abs() < 1e-12, "{q:?}");
    for j in 0..3 {
        assert!(lim[j].contains(q[j], 0.0));
    }
}

#[test]
fn mode_and_window_errors_name_the_parameter() {
    let mut m = AnfisIkFmu::new();
    by_name::set_i32(&mut m, "chain", 3);
    for mode in [2, 3] {
        by_name::set_i32(&mut m, "mode", mode);
        let e = m.validate().unwrap_err();
        assert_eq!(e.name, "mode");
        assert!(e.allowed.contains("2-dof"), "{}", e.allowed);
    }
    by_name::set_i32(&mut m, "chain", 1);
    assert!(
        m.validate().is_ok(),
        "differential on the case study is fine"
    );
    // Undeclared enumeration values never reach the model: the export layer refuses them
    // (tests/fmi3.rs), and the typed values have no such member.
    assert_eq!(anfis_ik_fmu::Mode::from_value(9), None);
    assert_eq!(anfis_ik_fmu::ChainSelect::from_value(4), None);
    by_name::set_i32(&mut m, "mode", 1);
    by_name::set_i32(&mut m, "moving_average_window", -2);
    assert_eq!(m.validate().unwrap_err().name, "moving_average_window");
    by_name::set_i32(
        &mut m,
        "moving_average_window",
        anfis_ik_fmu::MAX_WINDOW + 1,
    );
    assert_eq!(m.validate().unwrap_err().name, "moving_average_window");
    by_name::set_i32(&mut m, "moving_average_window", 900);
    assert!(m.validate().is_ok());
    by_name::set_i32(&mut m, "moving_average_window", anfis_ik_fmu::AUTO_WINDOW);
    assert!(m.validate().is_ok());
    set(&mut m, "reach_tolerance", 0.0);
    assert_eq!(m.validate().unwrap_err().name, "reach_tolerance");
}

#[test]
fn moving_average_matches_the_kinematics_filter_and_survives_save_restore() {
    let chain = Builtin::ThreeDof.chain();
    let traj = JointTrajectory::abduction();
    let path: Vec<Vec<f64>> = traj.q.iter().step_by(20).take(120).cloned().collect();
    let w = 25;
    let raw = run(&mut model(3, 1, 0), &chain, &path, 0.02);
    let mut m = model(3, 1, w);
    let filtered = run(&mut m, &chain, &path, 0.02);
    for j in 0..3 {
        let col: Vec<f64> = raw.iter().map(|r| r[j]).collect();
        let want = moving_average(&col, w as usize);
        for (k, (f, w)) in filtered.iter().zip(&want).enumerate() {
            assert!((f[j] - w).abs() < 1e-12, "joint {j} sample {k}");
        }
    }
    // The filter lags: at the turning point (5 s) the filtered angle trails the raw one.
    assert!((filtered[60][1] - raw[60][1]).abs() > 1e-3);

    // Save after 40 samples, continue, restore (clone = GetFMUstate, postcard = the layer's
    // serialization) and re-run: identical outputs.
    let mut m = model(3, 1, w);
    run(&mut m, &chain, &path[..40], 0.02);
    let saved = m.clone();
    let bytes = postcard::to_allocvec(&m).unwrap();
    let first = run(&mut m, &chain, &path[40..], 0.02);
    let mut restored = saved;
    let second = run(&mut restored, &chain, &path[40..], 0.02);
    let mut deserialized: AnfisIkFmu = postcard::from_bytes(&bytes).unwrap();
    let third = run(&mut deserialized, &chain, &path[40..], 0.02);
    assert_eq!(first, second);
    assert_eq!(first, third);
    assert_eq!(first.as_slice(), &filtered[40..]);
    // A fresh model (empty window) does not give the same outputs: the window is state.
    let fresh = run(&mut model(3, 1, w), &chain, &path[40..], 0.02);
    assert_ne!(fresh[0], first[0]);
}

#[test]
fn repeated_reads_and_input_changes_between_steps_do_not_advance_the_filter() {
    let chain = Builtin::ThreeDof.chain();
    let mut m = model(3, 1, 10);
    let a = chain.fk(&[0.1, 1.0, 0.2]);
    let b = chain.fk(&[0.3, 1.4, -0.2]);
    set_pose(&mut m, &a);
    m.update_outputs();
    m.advance(1e-3);
    set_pose(&mut m, &b);
    m.update_outputs();
    let once = outputs(&m);
    set_pose(&mut m, &a);
    m.update_outputs();
    set_pose(&mut m, &b);
    m.update_outputs();
    m.update_outputs();
    assert_eq!(outputs(&m), once);
}

#[test]
fn network_files_from_a_temp_dir_and_errors_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        resources().join("anfis-2dof-bench.json"),
        dir.path().join("custom.json"),
    )
    .unwrap();
    // Relative to the resources directory; the file's own chain (the bench) wins over `chain`.
    let mut m = AnfisIkFmu::new();
    by_name::set_str(&mut m, "network_file", "custom.json");
    let note = m.load(Some(dir.path())).unwrap();
    assert!(
        note.contains("custom.json") && note.contains("2dof-bench"),
        "{note}"
    );
    assert_eq!(m.chain().dof(), 2);
    // Absolute, without a resources directory.
    let abs = dir.path().join("custom.json");
    by_name::set_str(&mut m, "network_file", abs.to_str().unwrap());
    m.load(None).unwrap();

    // Missing file.
    by_name::set_str(&mut m, "network_file", "nope.json");
    let e = m.load(Some(dir.path())).unwrap_err().to_string();
    let missing = dir.path().join("nope.json");
    assert!(
        e.contains("network_file") && e.contains(&missing.display().to_string()),
        "{e}"
    );
    // Empty network_file: the shipped network, which this temp dir does not have.
    by_name::set_str(&mut m, "network_file", "");
    let e = m.load(Some(dir.path())).unwrap_err().to_string();
    assert!(
        e.contains(&dir.path().join("anfis-3dof.json").display().to_string()),
        "{e}"
    );
    // No resources directory at all.
    let e = m.load(None).unwrap_err().to_string();
    assert!(e.contains("no resources directory"), "{e}");
    // A file of another format version.
    let text = std::fs::read_to_string(&abs).unwrap().replacen(
        "\"format_version\":1",
        "\"format_version\":7",
        1,
    );
    std::fs::write(dir.path().join("v7.json"), text).unwrap();
    by_name::set_str(&mut m, "network_file", "v7.json");
    let e = m.load(Some(dir.path())).unwrap_err().to_string();
    assert!(
        e.contains("format version 7") && e.contains("v7.json"),
        "{e}"
    );
    // Analytic mode needs no network file at all.
    let mut m = AnfisIkFmu::new();
    by_name::set_i32(&mut m, "chain", 1);
    by_name::set_i32(&mut m, "mode", 2);
    m.load(None).unwrap();
}

#[test]
fn every_shipped_network_matches_its_chain_and_is_small() {
    for name in anfis_ik_fmu::SHIPPED_CHAINS {
        let path = resources().join(anfis_ik_fmu::network_file_name(name));
        let size = std::fs::metadata(&path).unwrap().len();
        assert!(size < 100_000, "{} is {size} bytes", path.display());
        let nets = IkNetworks::load(&path).unwrap();
        let builtin = Builtin::from_name(name).unwrap().chain();
        // serde_json's `float_roundtrip` reads every value back bit for bit.
        assert_eq!(nets.chain.name, builtin.name);
        assert_eq!(nets.chain.links.len(), builtin.links.len());
        for (a, b) in nets.chain.limits().iter().zip(builtin.limits()) {
            assert_eq!((a.lower, a.upper), (b.lower, b.upper));
        }
        let q = builtin.mid_configuration();
        assert!((nets.chain.fk_matrix(&q) - builtin.fk_matrix(&q)).norm() < 1e-12);
        assert_eq!(nets.repr, kinematics::InputRepr::Continuous);
        assert_eq!(nets.joints.len(), builtin.dof());
        assert!(nets.joints.iter().all(|(_, n)| n.mf_per_input == 2));
    }
}

/// The 3-dof closed loop's inputs: the shipped abduction path through the Trajectory FMU's
/// interpolation (each channel on its own, so position and axis agree with no configuration
/// exactly), driven as `exocosim` and the export layer do: set inputs, read, step, and the
/// export layer's update after the step with the inputs unchanged.
#[test]
fn interpolated_trajectory_inputs_track_at_the_least_squares_optimum_without_the_networks() {
    use exo_control::{Interpolation, Path as TrajectoryPath};
    use kinematics::Target;
    use nalgebra::Vector3;
    let csv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../trajectory/resources/abduction.csv");
    let path = TrajectoryPath::from_csv_file(&csv).unwrap();
    let names = ["x", "y", "z", "roll", "pitch", "yaw", "r12", "r22", "r32"];
    let cols = names.map(|n| path.column(n).unwrap());
    let mut m = model(3, 4, -1);
    let mut lib = AnfisIk::new(IkNetworks::load(&resources().join("anfis-3dof.json")).unwrap());
    let mut prev = [0.0; 3];
    let mut worst_residual = 0.0f64;
    for k in 0..3000 {
        let row = cols.map(|c| path.sample(c, k as f64 * 1e-3, Interpolation::Cubic));
        for (name, v) in names.iter().zip(row) {
            set(&mut m, name, v);
        }
        m.update_outputs();
        let before = (outputs(&m), get(&m, "position_residual"), reachable(&m));
        // The library on the same numbers: networks on (x, y, z, r12, r22, r32), target from
        // the same channels.
        let features = [row[0], row[1], row[2], row[6], row[7], row[8]];
        let target = Target::new(
            Vector3::new(row[0], row[1], row[2]),
            Vector3::new(row[6], row[7], row[8]),
        );
        let mut q = [0.0; 3];
        let o = lib.solve_refined_target(&features, &target, (k > 0).then_some(&prev[..]), &mut q);
        assert_eq!(before.0, q, "sample {k}");
        assert!(before.2 && o.reachable, "sample {k}: {o:?}");
        // After the first sample the networks are not needed, and two steps suffice.
        assert!(
            k == 0 || (!o.seeded && o.iterations <= 3),
            "sample {k}: {o:?}"
        );
        worst_residual = worst_residual.max(before.1);
        prev = q;
        assert!(m.advance(1e-3).is_none());
        m.update_outputs();
        assert_eq!(outputs(&m), before.0, "sample {k} after the step");
        // A forced recomputation (an input set to its own value) gives the same answer.
        set(&mut m, "x", row[0]);
        m.update_outputs();
        assert_eq!(outputs(&m), before.0, "sample {k} recomputed");
        assert_eq!(get(&m, "position_residual"), before.1);
    }
    // The channels' own inconsistency, which the least-squares optimum keeps (µm), far
    // above the residual of a consistent pose (1e-13 m).
    assert!(
        worst_residual > 1e-7 && worst_residual < 5e-6,
        "{worst_residual:e}"
    );
}
