//! Record and replay (thesis §4.4): a transparency run records the joint path the patient
//! drives; a replay run plays it back through the position loop, compliant.
//!
//! * `exo-3dof-transparency.ssd` holds the abduction start pose (the Trajectory's path starts
//!   after the run) under the viscous admittance with K = 0, a low damping
//!   [`TRANSPARENCY_DAMPING`] and a raised virtual inertia [`TRANSPARENCY_INERTIA`]; the patient
//!   (InteractionTorque) pushes each joint in turn ([`recording_pushes`]) and the arm goes
//!   where it is pushed: θ_dyn = impulse/β after each push. The recording is the link-side
//!   joint angles `arm.q1..q3` of that run.
//! * `exo-3dof-replay.ssd` plays such a recording (Trajectory `path = file`, linear
//!   interpolation; the run sets `trajectory.path_file`) as θ_ik through the viscous-elastic
//!   admittance, so the replay stays compliant: a push ([`replay_push`], on joint 2 after the
//!   recording has ended) deflects the arm and the admittance's K brings it back.
//!
//! The Trajectory FMU reads a CSV with a `time` column \[s\] and channel columns named after
//! its outputs (`q1`, `q2`, `q3` \[rad\]); an exocosim CSV becomes one by keeping `time` and
//! renaming `arm.q1..q3` to `q1..q3` ([`recording_to_path_csv`]).
//!
//! # Why β = 5 and J = 1 kg·m² for transparency
//!
//! The user-torque estimate K_s·Δθ also carries the arm's own inertial torque. Near the
//! spring–arm resonance ω_r = √(K_s/M_arm) (≈ 62 rad/s, 10 Hz, on these springs and the 3 kg
//! arm) the drive, the one-step exchange delay and the lightly damped spring give that torque
//! a phase lag, and the admittance 1/(J s² + β s) closes a positive loop whose gain at ω_r
//! falls as |J ω_r² + j β ω_r| grows. With the FMU's default J = 0.2 kg·m² the thesis's
//! β = 20 is enough (β ω_r ≈ 1240 > J ω_r² ≈ 770), but β = 2 is not: measured, a 10 Hz
//! oscillation grows from the start-up transient (the springs start relaxed while the
//! gravity model already subtracts g(q₀), a spurious 5.4 N·m on joint 1) and the
//! following-error window (5°) latches every drive at 0.56 s. J = 0.5 still rings
//! (±11 N·m of user torque without a patient); J = 1 kg·m², above the arm's own inertia about
//! every joint, is quiet with β = 2 or 5 (only the 5.4 N·m start-up transient; largest
//! following error 1.6° at β = 5). β = 5 (a quarter of the viscous preset) keeps the arm's
//! lag behind the patient at J/β = 0.2 s and the start-up drift of θ_dyn below 0.4°.

use super::{Chain, Control, Exercise, Push, Reference};

/// β of the transparency run [N·m·s/rad] (K = 0); see the module documentation.
pub const TRANSPARENCY_DAMPING: f64 = 5.0;

/// The virtual inertia J of the transparency run [kg·m²]; see the module documentation.
pub const TRANSPARENCY_INERTIA: f64 = 1.0;

/// The patient of the recording: each joint in turn, 1 N·m for 1 s (0.2 s rise and release,
/// impulse 0.8 N·m·s, so θ_dyn = 0.8/β = 9.2° per joint), joint 1 at 1 s, joint 2 at 3 s,
/// joint 3 at 5 s.
pub fn recording_pushes() -> Vec<Push> {
    (0..3)
        .map(|j| Push {
            start: 1.0 + 2.0 * j as f64,
            torque: 1.0,
            duration: 1.0,
            ramp: 0.2,
        })
        .collect()
}

/// Stop time of the recording \[s\]: the last push ends at 6 s, the arm settles by 8 s.
pub const RECORDING_STOP_TIME: f64 = 8.0;

/// The push during the replay: joint 2, 2 N·m for 1 s at 9 s (after the recording's 8 s);
/// joints 1 and 3 are not pushed.
pub fn replay_push() -> Vec<Push> {
    (0..3)
        .map(|j| Push {
            start: 9.0,
            torque: if j == 1 { 2.0 } else { 0.0 },
            duration: 1.0,
            ramp: 0.2,
        })
        .collect()
}

/// The two exercises: the transparency recording and the compliant replay.
pub fn exercises() -> Vec<Exercise> {
    vec![
        Exercise {
            file: "exo-3dof-transparency.ssd",
            description: "3-dof transparency run for recording (thesis 4.4): the abduction start pose held, viscous admittance with K = 0, beta = 5 N.m.s/rad, J = 1 kg.m2; the patient pushes each joint in turn and the arm follows",
            chain: Chain::Spherical,
            control: Control::Transparency,
            reference: Reference::Pose("abduction"),
            pushes: recording_pushes(),
            stop_time: RECORDING_STOP_TIME,
        },
        Exercise {
            file: "exo-3dof-replay.ssd",
            description: "3-dof replay of a recorded joint path (Trajectory path = file; set trajectory.path_file) through the viscous-elastic admittance (beta = 15, 15, 10; K = 10, 15, 16), compliant: the patient pushes joint 2 at 9 s",
            chain: Chain::Spherical,
            control: Control::ViscousElastic,
            reference: Reference::RecordedJoints("abduction"),
            pushes: replay_push(),
            stop_time: 13.0,
        },
    ]
}

/// Turns an exocosim CSV of a run into a Trajectory path CSV: `time,q1,q2,q3` [s, rad] from
/// the columns `time` and `<prefix>q1..q3` (the arm's link-side angles: `prefix = "arm."`).
pub fn recording_to_path_csv(run_csv: &str, prefix: &str) -> Result<String, String> {
    let mut lines = run_csv.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or("the run CSV is empty")?
        .split(',')
        .map(str::trim)
        .collect();
    let find = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("the run CSV has no column `{name}`"))
    };
    let cols = [
        find("time")?,
        find(&format!("{prefix}q1"))?,
        find(&format!("{prefix}q2"))?,
        find(&format!("{prefix}q3"))?,
    ];
    let mut out = String::from("time,q1,q2,q3\n");
    for (n, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        let row: Vec<&str> = cols
            .iter()
            .map(|&c| {
                fields
                    .get(c)
                    .map(|f| f.trim())
                    .ok_or_else(|| format!("run CSV row {} is short", n + 1))
            })
            .collect::<Result<_, _>>()?;
        out.push_str(&row.join(","));
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_csv_becomes_a_time_q1_q2_q3_path() {
        let run = "time,arm.q1,x,arm.q2,arm.q3\n0,0.1,9,0.2,0.3\n0.001,0.11,9,0.21,0.31\n";
        let text = recording_to_path_csv(run, "arm.").unwrap();
        // the header the Trajectory FMU's `path_file` needs: `time` and its channel names
        assert_eq!(text, "time,q1,q2,q3\n0,0.1,0.2,0.3\n0.001,0.11,0.21,0.31\n");
    }

    #[test]
    fn a_missing_column_is_named() {
        let e = recording_to_path_csv("time,arm.q1,arm.q3\n0,1,2\n", "arm.").unwrap_err();
        assert!(e.contains("`arm.q2`"), "{e}");
    }

    #[test]
    fn the_recording_stays_inside_the_theta_dyn_clamp() {
        // impulse/β per joint must stay below the admittance's ±20° clamp, else the
        // recording would show the clamp, not the patient.
        for p in recording_pushes() {
            let impulse = p.torque * (p.duration - p.ramp);
            assert!(impulse / TRANSPARENCY_DAMPING < 20f64.to_radians());
        }
    }
}
