//! The AnfisIK model with its **defaults** (only `chain` set) on seeded random smooth paths over
//! the whole joint ranges (`JointTrajectory::random_smooth`; stops and the 3-dof chain's
//! near-singular band σ < 0.2 included), driven as a host does (set inputs, read outputs,
//! step): the targets with the shipped networks, the window the defaults resolve to,
//! and what an unreachable pose gives.

use std::path::{Path, PathBuf};

use anfis_ik_fmu::{AnfisIkFmu, ChainSelect, Mode};
use fmu_export::{FmuModel, by_name};
use kinematics::anfis::{self, FORMAT_VERSION, TrainOptions};
use kinematics::trajectory::{DT, training_sets};
use kinematics::workspace::Sampling;
use kinematics::{AnfisIk, Builtin, Chain, IkErrors, IkNetworks, InputRepr, JointTrajectory};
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
fn flag(m: &AnfisIkFmu, name: &str) -> bool {
    by_name::get_bool(m, name)
}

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

/// Defaults, except the chain.
fn default_model(chain: ChainSelect) -> AnfisIkFmu {
    let mut m = AnfisIkFmu::new();
    m.set_chain(chain);
    m.validate().unwrap();
    m.load(Some(&resources())).unwrap();
    m
}

fn run(m: &mut AnfisIkFmu, chain: &Chain, path: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let dof = chain.dof();
    path.iter()
        .map(|q| {
            set_pose(m, &chain.fk(q));
            m.update_outputs();
            let out: Vec<f64> = ["q1", "q2", "q3"][..dof]
                .iter()
                .map(|n| get(m, n))
                .collect();
            assert!(flag(m, "reachable"), "{q:?}");
            assert!(get(m, "position_residual") < 1e-9);
            assert!(
                m.advance(DT).is_none(),
                "no reachability event on a reachable path"
            );
            out
        })
        .collect()
}

#[test]
fn defaults_meet_the_targets_on_random_paths_for_every_shipped_chain() {
    assert_eq!(AnfisIkFmu::new().mode(), Mode::AnfisRefined);
    for (select, seeds) in [
        (ChainSelect::Spherical, [21, 22, 23]),
        (ChainSelect::CaseStudy, [24, 25, 26]),
        (ChainSelect::TestBench, [27, 28, 29]),
    ] {
        let chain = select.builtin().chain();
        let nets =
            IkNetworks::load(&resources().join(anfis_ik_fmu::network_file_name(select.name())))
                .unwrap();
        let mut band = 0usize;
        let mut total = 0usize;
        for seed in seeds {
            let traj = JointTrajectory::random_smooth(&chain, seed, 20.0, DT);
            let mut m = default_model(select);
            assert_eq!(m.effective_window(), 0, "defaults: no moving average");
            let out = run(&mut m, &chain, &traj.q);
            let e = IkErrors::measure(&chain, &traj, &out);
            assert!(
                e.cartesian_rmse.iter().all(|&r| r <= 1e-5),
                "{} seed {seed}: RMSE {:?} m",
                select.name(),
                e.cartesian_rmse
            );
            assert!(
                e.cartesian_max <= 1e-4,
                "{}: max {} m",
                select.name(),
                e.cartesian_max
            );
            for (a, t) in e.max_step.iter().zip(&e.true_max_step) {
                assert!(
                    a / t <= 2.0,
                    "{} seed {seed}: step ratio {}",
                    select.name(),
                    a / t
                );
            }
            // The library's refined path solver gives the same angles.
            let lib = AnfisIk::new(nets.clone()).solve_path(&traj.poses(&chain), true);
            for (o, l) in out.iter().zip(&lib) {
                for j in 0..chain.dof() {
                    assert!((o[j] - l[j]).abs() < 1e-9, "{} seed {seed}", select.name());
                }
            }
            band += traj
                .q
                .iter()
                .filter(|q| chain.orientation_conditioning(q) < 0.2)
                .count();
            total += traj.q.len();
        }
        if select == ChainSelect::Spherical {
            let share = band as f64 / total as f64;
            assert!(share > 0.25, "near-singular band share {share}");
        }
    }
}

#[test]
fn an_unreachable_pose_is_reported_with_the_nearest_configuration_and_no_nan() {
    let chain = Builtin::ThreeDof.chain();
    let lim = chain.limits();
    let mut m = default_model(ChainSelect::Spherical);
    let q0 = [0.1, 1.2, 0.4];
    set_pose(&mut m, &chain.fk(&q0));
    m.update_outputs();
    assert!(flag(&m, "reachable") && !flag(&m, "clamped"));
    assert!(m.advance(DT).is_none());
    let good = [get(&m, "q1"), get(&m, "q2"), get(&m, "q3")];
    for j in 0..3 {
        assert!((good[j] - q0[j]).abs() < 1e-9);
    }
    // 2 m away along x: no configuration reaches it.
    let p = chain.position(&q0);
    set(&mut m, "x", p.x + 2.0);
    m.update_outputs();
    let q = [get(&m, "q1"), get(&m, "q2"), get(&m, "q3")];
    assert!(!flag(&m, "reachable"));
    assert!(
        q.iter()
            .zip(&lim)
            .all(|(v, l)| v.is_finite() && l.contains(*v, 0.0)),
        "{q:?}"
    );
    let residual = get(&m, "position_residual");
    assert!(
        (residual - (chain.position(&q) - nalgebra::Vector3::new(p.x + 2.0, p.y, p.z)).norm())
            .abs()
            < 1e-12
    );
    // Nearest: the residual is at least the distance to the workspace sphere and not much
    // more (the orientation term pulls a little); the chain moved towards the target.
    let centre = nalgebra::Vector3::new(-0.24660, -0.27265, 0.0);
    let radius = 0.25395;
    let to_sphere = (nalgebra::Vector3::new(p.x + 2.0, p.y, p.z) - centre).norm() - radius;
    assert!(
        residual >= to_sphere - 1e-4 && residual < to_sphere + 0.05,
        "{residual} vs {to_sphere}"
    );
    assert!(get(&m, "axis_residual").is_finite());
    let msg = m.advance(DT).expect("unreachable is reported once");
    assert!(
        msg.contains("not reachable") && msg.contains("nearest configuration"),
        "{msg}"
    );
    m.update_outputs();
    assert!(m.advance(DT).is_none(), "reported on change only");
    // Back in reach: the output returns to the pose, and that is reported too.
    set_pose(&mut m, &chain.fk(&q0));
    m.update_outputs();
    assert!(flag(&m, "reachable"));
    assert_eq!(m.advance(DT).as_deref(), Some("pose reachable again"));
    // Position-only target (orientation inputs left at 0): still finite, reachable, in range.
    let mut m = default_model(ChainSelect::Spherical);
    let p = chain.position(&q0);
    for (n, v) in [("x", p.x), ("y", p.y), ("z", p.z)] {
        set(&mut m, n, v);
    }
    m.update_outputs();
    assert!(flag(&m, "reachable") && get(&m, "axis_residual") == 0.0);
}

#[test]
fn the_default_window_follows_the_mode_and_the_network_inputs() {
    // A tiny RPY network for the bench chain, saved where the model can find it.
    let chain = Builtin::TwoDofBenchDh.chain();
    let sets = training_sets(
        &chain,
        Sampling::Grid {
            step: 6f64.to_radians(),
        },
        InputRepr::Rpy,
        &[0, 1],
        0.0,
    );
    let opts = TrainOptions {
        epochs: 1,
        ..Default::default()
    };
    let nets = IkNetworks {
        format_version: FORMAT_VERSION,
        chain,
        repr: InputRepr::Rpy,
        joints: sets
            .iter()
            .enumerate()
            .map(|(j, s)| (j, anfis::train(s, None, &opts, |_| {}).unwrap().0))
            .collect(),
    };
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("rpy.json");
    nets.save(&file).unwrap();
    let window = |mode: Mode, network: Option<&Path>| {
        let mut m = AnfisIkFmu::new();
        m.set_chain(ChainSelect::TestBench);
        m.set_mode(mode);
        if let Some(p) = network {
            by_name::set_str(&mut m, "network_file", p.to_str().unwrap());
        }
        m.validate().unwrap();
        m.load(Some(&resources())).unwrap();
        m.effective_window()
    };
    assert_eq!(
        window(Mode::Anfis, Some(&file)),
        900,
        "thesis-style: RPY network, pure ANFIS"
    );
    assert_eq!(window(Mode::AnfisRefined, Some(&file)), 0);
    assert_eq!(window(Mode::Anfis, None), 0, "continuous shipped network");
    assert_eq!(window(Mode::AnfisRefined, None), 0);
    assert_eq!(window(Mode::Analytic, None), 0);
    assert_eq!(window(Mode::Differential, None), 0);

    // Refined with the RPY network: the axis target comes from roll, pitch, yaw (the r inputs
    // are left at 0 here), and a random bench path is reached all the same.
    let chain = Builtin::TwoDofBenchDh.chain();
    let mut m = AnfisIkFmu::new();
    m.set_chain(ChainSelect::TestBench);
    by_name::set_str(&mut m, "network_file", file.to_str().unwrap());
    m.load(None).unwrap();
    let traj = JointTrajectory::random_smooth(&chain, 31, 5.0, DT);
    for q in &traj.q {
        let pose = kinematics::Pose::from_isometry(&chain.fk(q));
        for (n, v) in [
            ("x", pose.x),
            ("y", pose.y),
            ("z", pose.z),
            ("roll", pose.roll),
            ("pitch", pose.pitch),
            ("yaw", pose.yaw),
        ] {
            set(&mut m, n, v);
        }
        m.update_outputs();
        assert!(flag(&m, "reachable"), "{q:?}");
        assert!(get(&m, "axis_residual") < 1e-9 && get(&m, "position_residual") < 1e-9);
        for (j, n) in ["q1", "q2"].iter().enumerate() {
            assert!((get(&m, n) - q[j]).abs() < 1e-8, "{q:?}");
        }
        m.advance(DT);
    }
}
