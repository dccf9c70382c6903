//! The shipped path files are the kinematics crate's abduction and flexion paths: regenerate
//! them and compare, so a change of the paths cannot leave stale resources behind.

#[path = "../examples/make_paths.rs"]
mod make_paths;

use kinematics::JointTrajectory;

#[test]
fn shipped_paths_match_the_kinematics_paths() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    for path in [JointTrajectory::abduction(), JointTrajectory::flexion()] {
        let shipped = std::fs::read_to_string(dir.join(format!("{}.csv", path.name))).unwrap();
        assert!(
            shipped == make_paths::csv_of(&path),
            "resources/{}.csv is stale: run `cargo run --release -p trajectory-fmu --example make_paths`",
            path.name
        );
    }
}

#[test]
fn shipped_paths_stay_inside_the_stops_when_interpolated() {
    let chain = kinematics::Builtin::ThreeDof.chain();
    let limits = chain.limits();
    for name in ["abduction", "flexion"] {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
        let p = exo_control::Path::from_csv_file(&dir.join(format!("{name}.csv"))).unwrap();
        for (j, l) in limits.iter().enumerate() {
            let c = p.column(&format!("q{}", j + 1)).unwrap();
            for k in 0..=12_000 {
                let t = k as f64 * 1e-3;
                let q = p.sample(c, t, exo_control::Interpolation::Cubic);
                assert!(
                    l.contains(q, 0.0),
                    "{name} q{} = {q} outside the stops at {t} s",
                    j + 1
                );
            }
        }
    }
}
