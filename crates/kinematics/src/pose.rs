//! Poses as position plus ZYX roll–pitch–yaw angles (thesis §2.1.1), and the feature vectors the
//! ANFIS networks take as inputs.

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Below this |cos(pitch)| the ZYX decomposition is treated as degenerate (gimbal lock).
///
/// At `cos θ = 0` only `φ − ψ` (θ = +90°) or `φ + ψ` (θ = −90°) is defined; close to it the
/// separate angles come from ratios of two tiny numbers and are dominated by rounding.
pub const GIMBAL_EPS: f64 = 1e-9;

/// End-effector pose: position \[m\] and ZYX angles \[rad\], `R = Rz(roll) · Ry(pitch) · Rx(yaw)`.
///
/// The naming follows §2.1.1 of the thesis, where *roll* φ is about z and *yaw* ψ is about x.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position x \[m\].
    pub x: f64,
    /// Position y \[m\].
    pub y: f64,
    /// Position z \[m\].
    pub z: f64,
    /// φ, rotation about z \[rad\], in (−π, π].
    pub roll: f64,
    /// θ, rotation about y \[rad\], in [−π/2, π/2].
    pub pitch: f64,
    /// ψ, rotation about x \[rad\], in (−π, π].
    pub yaw: f64,
}

/// ZYX angles `(roll φ, pitch θ, yaw ψ)` of a rotation matrix.
///
/// Regular case: `φ = atan2(r21, r11)`, `θ = atan2(−r31, √(r32² + r33²))`,
/// `ψ = atan2(r32, r33)`. When `|cos θ| < GIMBAL_EPS` the split between φ and ψ is arbitrary;
/// we set ψ = 0 and put the whole rotation about the vertical into φ = atan2(−r12, r22), which
/// holds for both θ = +90° and θ = −90° (then `r12 = ∓sin(φ ∓ ψ)`, `r22 = cos(φ ∓ ψ)`).
pub fn rpy_from_rotation(r: &Rotation3<f64>) -> (f64, f64, f64) {
    let m = r.matrix();
    let cp = m[(2, 1)].hypot(m[(2, 2)]);
    let pitch = (-m[(2, 0)]).atan2(cp);
    if cp < GIMBAL_EPS {
        let roll = (-m[(0, 1)]).atan2(m[(1, 1)]);
        (roll, pitch, 0.0)
    } else {
        (
            m[(1, 0)].atan2(m[(0, 0)]),
            pitch,
            m[(2, 1)].atan2(m[(2, 2)]),
        )
    }
}

/// Rotation `Rz(roll) · Ry(pitch) · Rx(yaw)`.
pub fn rotation_from_rpy(roll: f64, pitch: f64, yaw: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), roll)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), yaw)
}

impl Pose {
    /// Decomposes a rigid transform.
    pub fn from_isometry(t: &Isometry3<f64>) -> Self {
        let (roll, pitch, yaw) = rpy_from_rotation(&t.rotation.to_rotation_matrix());
        let p = t.translation.vector;
        Self {
            x: p.x,
            y: p.y,
            z: p.z,
            roll,
            pitch,
            yaw,
        }
    }

    /// Rebuilds the rigid transform.
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let r = rotation_from_rpy(self.roll, self.pitch, self.yaw);
        Isometry3::from_parts(
            Translation3::new(self.x, self.y, self.z),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    }

    /// Position vector \[m\].
    pub fn position(&self) -> Vector3<f64> {
        Vector3::new(self.x, self.y, self.z)
    }
}

/// How a pose is turned into ANFIS inputs.
///
/// The grid partition makes the rule count `Mf^inputs`, so every representation here has six
/// inputs at most.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputRepr {
    /// The thesis's inputs `(x, y, z, φ, θ, ψ)`. Over the 3-dof workspace φ and ψ cover ±180°,
    /// so the inputs jump by 2π between neighbouring poses and a smooth network cannot follow.
    Rpy,
    /// `(x, y, z, r12, r22, r32)`: position and the end-effector y axis in the base frame.
    ///
    /// Every entry is a smooth function of the joint angles, so nearby poses give nearby
    /// inputs. Why the y axis: in the 3-dof chain the end-effector y axis is −z₃, the third
    /// joint axis, so it does not depend on θ3 at all — θ1 and θ2 are functions of these three
    /// inputs only. The position adds the rest: the end-effector origin is
    /// `c + t_y2·y + d4·z`, which gives z, and x = y × z, so the six numbers fix the pose.
    /// For the 2-dof chains y is `(−s1, c1, 0)`, joint axis 2.
    Continuous,
}

crate::names::named_enum!(InputRepr, "input representation", { Rpy => "rpy", Continuous => "continuous" });

impl InputRepr {
    /// Number of inputs the representation produces.
    pub const INPUTS: usize = 6;

    /// Feature vector of an end-effector transform given in the base frame.
    pub fn features(self, t: &Isometry3<f64>) -> [f64; 6] {
        let p = t.translation.vector;
        match self {
            InputRepr::Rpy => {
                let pose = Pose::from_isometry(t);
                [p.x, p.y, p.z, pose.roll, pose.pitch, pose.yaw]
            }
            InputRepr::Continuous => {
                let r = t.rotation.to_rotation_matrix();
                let m = r.matrix();
                [p.x, p.y, p.z, m[(0, 1)], m[(1, 1)], m[(2, 1)]]
            }
        }
    }

    /// Moving-average window (samples at 1 kHz) that the raw outputs of networks with these
    /// inputs need: 900 for the thesis's RPY inputs, whose outputs jump where roll and yaw wrap
    /// (the thesis's filter, §3.3), 0 for the continuous inputs, whose outputs are smooth and
    /// which the filter's 0.45 s lag would only spoil (10–100 mm, docs/kinematics.md).
    pub fn default_moving_average(self) -> usize {
        match self {
            InputRepr::Rpy => 900,
            InputRepr::Continuous => 0,
        }
    }

    /// Input names for reports and CSV headers.
    pub fn names(self) -> [&'static str; 6] {
        match self {
            InputRepr::Rpy => ["x", "y", "z", "roll", "pitch", "yaw"],
            InputRepr::Continuous => ["x", "y", "z", "r12", "r22", "r32"],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn rpy_round_trip_regular_and_degenerate() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..1000 {
            let roll = rng.random_range(-3.1..3.1);
            let pitch = rng.random_range(-1.5..1.5);
            let yaw = rng.random_range(-3.1..3.1);
            let r = rotation_from_rpy(roll, pitch, yaw);
            let (a, b, c) = rpy_from_rotation(&r);
            assert!((a - roll).abs() < 1e-9 && (b - pitch).abs() < 1e-9 && (c - yaw).abs() < 1e-9);
        }
        for &pitch in &[std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2] {
            let r = rotation_from_rpy(0.7, pitch, -0.4);
            let (a, b, c) = rpy_from_rotation(&r);
            assert!((b - pitch).abs() < 1e-7, "pitch {b}");
            assert_eq!(c, 0.0);
            let back = rotation_from_rpy(a, b, c);
            assert!(
                (back.matrix() - r.matrix()).norm() < 1e-7,
                "degenerate case must rebuild the same rotation"
            );
        }
    }

    #[test]
    fn pose_isometry_round_trip() {
        let p = Pose {
            x: 0.1,
            y: -0.2,
            z: 0.3,
            roll: 2.0,
            pitch: -0.5,
            yaw: 1.0,
        };
        let q = Pose::from_isometry(&p.to_isometry());
        assert!((q.position() - p.position()).norm() < 1e-12);
        assert!(
            (q.roll - p.roll).abs() < 1e-12
                && (q.pitch - p.pitch).abs() < 1e-12
                && (q.yaw - p.yaw).abs() < 1e-12
        );
    }
}
