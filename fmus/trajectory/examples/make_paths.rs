//! Writes `resources/abduction.csv` and `resources/flexion.csv`: the kinematics crate's 3-dof
//! abduction and flexion test paths, every 10th 1 kHz sample (10 ms), with the joint angles
//! and the end-effector pose (position, ZYX roll-pitch-yaw, y axis r12 r22 r32) of the
//! spherical chain. `tests/resources.rs` checks the shipped files against a fresh export.
//!
//! `cargo run --release -p trajectory-fmu --example make_paths`

use kinematics::{Builtin, JointTrajectory, Pose};

/// Samples kept: one in `DECIMATION` of the 1 kHz path.
pub const DECIMATION: usize = 10;

pub fn csv_of(path: &JointTrajectory) -> String {
    let chain = Builtin::ThreeDof.chain();
    let mut s = String::from("t,q1,q2,q3,x,y,z,roll,pitch,yaw,r12,r22,r32\n");
    for (k, q) in path.q.iter().enumerate().step_by(DECIMATION) {
        let t = k as f64 * path.dt;
        let iso = chain.fk(q);
        let p = Pose::from_isometry(&iso);
        let r = iso.rotation.to_rotation_matrix();
        let m = r.matrix();
        let vals = [
            t,
            q[0],
            q[1],
            q[2],
            p.x,
            p.y,
            p.z,
            p.roll,
            p.pitch,
            p.yaw,
            m[(0, 1)],
            m[(1, 1)],
            m[(2, 1)],
        ];
        let row: Vec<String> = vals.iter().map(|v| format!("{v:.12e}")).collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

#[allow(dead_code)]
fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    for path in [JointTrajectory::abduction(), JointTrajectory::flexion()] {
        let file = dir.join(format!("{}.csv", path.name));
        std::fs::write(&file, csv_of(&path)).expect("write the path CSV");
        println!("wrote {}", file.display());
    }
}
