//! Serial revolute chains described with the standard or the modified Denavit–Hartenberg
//! convention (thesis §2.1.1), forward kinematics and the geometric Jacobian (§2.1.2).
//!
//! Everything in this module is SI: metres and radians. Degrees and millimetres only appear in
//! the chain files (see [`crate::spec`]), which convert on load.

use nalgebra::{
    DMatrix, Isometry3, Matrix3, Matrix3xX, Matrix6xX, Point3, Translation3, UnitQuaternion,
    Vector3,
};
use serde::{Deserialize, Serialize};

use crate::pose::Pose;

/// Which Denavit–Hartenberg convention a chain's link rows follow.
///
/// The two conventions place the joint rotation at different ends of the link transform, so the
/// same mechanism has different rows (thesis Tables 2.8 and 2.9) and, unless a tool transform
/// compensates, a differently oriented end-effector frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Convention {
    /// `A_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)`; joint `i` turns about `z_{i-1}`.
    Standard,
    /// `A_i = Rx(α_{i-1}) · Tx(a_{i-1}) · Rz(θ_i) · Tz(d_i)` (Craig); joint `i` turns about `z_i`.
    /// A row's `a` and `alpha` are the `a_{i-1}`, `α_{i-1}` of that row, as in Tables 2.9/2.13.
    Modified,
}

/// Closed interval of admissible joint angles (mechanical stops), radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// Lower stop \[rad\].
    pub lower: f64,
    /// Upper stop \[rad\].
    pub upper: f64,
}

impl Limits {
    /// Builds limits from degrees (the thesis tables are in degrees).
    pub fn from_degrees(lower: f64, upper: f64) -> Self {
        Self {
            lower: lower.to_radians(),
            upper: upper.to_radians(),
        }
    }

    /// Width of the interval \[rad\].
    pub fn span(&self) -> f64 {
        self.upper - self.lower
    }

    /// Centre of the interval \[rad\].
    pub fn mid(&self) -> f64 {
        0.5 * (self.lower + self.upper)
    }

    /// Saturates `q` into the interval, as the real-time model's saturation blocks do.
    // Inline: called per joint and trial step of the refinement, and from other crates.
    #[inline]
    pub fn clamp(&self, q: f64) -> f64 {
        q.clamp(self.lower, self.upper)
    }

    /// True when `q` lies inside the interval widened by `tol` on both sides.
    pub fn contains(&self, q: f64, tol: f64) -> bool {
        q >= self.lower - tol && q <= self.upper + tol
    }

    /// Moves an angle by multiples of 2π so that it lands inside the limits if any
    /// representative does. `atan2` returns (−π, π], but ranges such as 85°…210° straddle ±π.
    /// When no representative is inside, the one nearest to the interval is returned.
    pub fn wrap(&self, q: f64) -> f64 {
        use std::f64::consts::TAU;
        let base = self.lower + (q - self.lower).rem_euclid(TAU);
        if base <= self.upper {
            return base;
        }
        // `base` overshoots the upper stop; the representative below the lower stop may be closer.
        let below = base - TAU;
        if (base - self.upper) <= (self.lower - below) {
            base
        } else {
            below
        }
    }
}

/// One row of a DH table. A row whose `joint` is `None` is a constant transform (θ fixed to
/// `theta`), which the modified convention needs for the last offset of the 2-dof chain
/// (Table 2.9, link 3) and of the 3-dof chain (Table 2.13, link 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// Link length `a` \[m\].
    pub a: f64,
    /// Link twist `α` \[rad\].
    pub alpha: f64,
    /// Link offset `d` \[m\].
    pub d: f64,
    /// Constant joint angle for fixed rows, or the offset added to the joint variable \[rad\].
    pub theta: f64,
    /// Revolute joint limits; `None` for a fixed row.
    pub joint: Option<Limits>,
}

/// A serial revolute chain: `T_e^b(q) = T_base · A_1(q_1) ⋯ A_n(q_n) · T_tool` (§2.1.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    /// Human-readable name (used in file names and reports).
    pub name: String,
    /// Convention of the link rows.
    pub convention: Convention,
    /// Constant transform from the base frame to frame 0.
    pub base: Isometry3<f64>,
    /// Constant transform from the last link frame to the end-effector frame.
    pub tool: Isometry3<f64>,
    /// DH rows, base to tip.
    pub links: Vec<Link>,
}

/// Position and axis of one joint in the base frame, the ingredients of the geometric Jacobian.
#[derive(Debug, Clone, Copy)]
struct JointAxis {
    origin: Point3<f64>,
    z: Vector3<f64>,
}

fn rot_x(angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), angle),
    )
}

fn rot_z(angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle),
    )
}

fn trans(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::translation(x, y, z)
}

impl Chain {
    /// Number of revolute joints (fixed rows excluded).
    pub fn dof(&self) -> usize {
        self.links.iter().filter(|l| l.joint.is_some()).count()
    }

    /// Limits of the revolute joints, in joint order.
    pub fn limits(&self) -> Vec<Limits> {
        self.links.iter().filter_map(|l| l.joint).collect()
    }

    /// Centre of the joint ranges, a safe start configuration for iterative methods.
    pub fn mid_configuration(&self) -> Vec<f64> {
        self.limits().iter().map(Limits::mid).collect()
    }

    /// Splits a link into the constant part before the joint rotation and the part after it.
    fn split(&self, link: &Link) -> (Isometry3<f64>, Isometry3<f64>) {
        match self.convention {
            Convention::Standard => (
                Isometry3::identity(),
                trans(0.0, 0.0, link.d) * trans(link.a, 0.0, 0.0) * rot_x(link.alpha),
            ),
            Convention::Modified => (
                rot_x(link.alpha) * trans(link.a, 0.0, 0.0),
                trans(0.0, 0.0, link.d),
            ),
        }
    }

    /// Walks the chain once, returning the end-effector transform and calling `on_joint` with
    /// the index, origin and axis (base frame) of every revolute joint, so that forward
    /// kinematics and Jacobian cannot disagree.
    fn walk(
        &self,
        q: &[f64],
        mut on_joint: impl FnMut(usize, Point3<f64>, Vector3<f64>),
    ) -> Isometry3<f64> {
        assert_eq!(
            q.len(),
            self.dof(),
            "chain {} has {} joints, got {} values",
            self.name,
            self.dof(),
            q.len()
        );
        let mut t = self.base;
        let mut qi = q.iter().enumerate();
        for link in &self.links {
            let (pre, post) = self.split(link);
            t *= pre;
            let angle = match link.joint {
                Some(_) => {
                    let (i, v) = qi.next().map_or((0, 0.0), |(i, v)| (i, *v));
                    on_joint(
                        i,
                        Point3::from(t.translation.vector),
                        t.rotation * Vector3::z(),
                    );
                    link.theta + v
                }
                None => link.theta,
            };
            t = t * rot_z(angle) * post;
        }
        t * self.tool
    }

    /// Forward kinematics that also writes every joint's origin and axis (base frame) into
    /// `origins` and `axes` (length ≥ [`Chain::dof`]), without allocating: the ingredients of
    /// the geometric Jacobian for iterative solvers that run once per control step.
    pub fn fk_with_axes(
        &self,
        q: &[f64],
        origins: &mut [Vector3<f64>],
        axes: &mut [Vector3<f64>],
    ) -> Isometry3<f64> {
        self.walk(q, |i, o, z| {
            origins[i] = o.coords;
            axes[i] = z;
        })
    }

    /// Forward kinematics: end-effector pose in the base frame as a rigid transform.
    pub fn fk(&self, q: &[f64]) -> Isometry3<f64> {
        self.walk(q, |_, _, _| {})
    }

    /// Forward kinematics as a 4×4 homogeneous matrix.
    pub fn fk_matrix(&self, q: &[f64]) -> nalgebra::Matrix4<f64> {
        self.fk(q).to_homogeneous()
    }

    /// Forward kinematics to position and ZYX roll–pitch–yaw angles.
    pub fn fk_pose(&self, q: &[f64]) -> Pose {
        Pose::from_isometry(&self.fk(q))
    }

    /// End-effector position only.
    pub fn position(&self, q: &[f64]) -> Vector3<f64> {
        self.fk(q).translation.vector
    }

    /// Geometric Jacobian in the base frame: rows 0–2 linear velocity of the end-effector origin,
    /// rows 3–5 angular velocity; column `i` is `[z_i × (p_e − p_i); z_i]` (§2.1.2).
    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        let mut axes = Vec::with_capacity(self.dof());
        let pe = self
            .walk(q, |_, origin, z| axes.push(JointAxis { origin, z }))
            .translation
            .vector;
        let mut j = Matrix6xX::zeros(axes.len());
        for (i, ax) in axes.iter().enumerate() {
            let lin = ax.z.cross(&(pe - ax.origin.coords));
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&ax.z);
        }
        j
    }

    /// Upper 3×n block of the Jacobian, the one the differential inverse kinematics of §2.6.5
    /// pseudo-inverts.
    pub fn position_jacobian(&self, q: &[f64]) -> Matrix3xX<f64> {
        let j = self.jacobian(q);
        j.fixed_rows::<3>(0).into_owned()
    }

    /// Smallest singular value of the angular block `[z_1 … z_n]` of the Jacobian: 0 where two
    /// joint axes line up (the 3-dof chain at θ2 = 0, where only θ1 − θ3 is defined by the pose)
    /// and 1 for mutually orthogonal axes. It measures how well the pose determines the joints.
    pub fn orientation_conditioning(&self, q: &[f64]) -> f64 {
        let j = self.jacobian(q);
        let jo = DMatrix::from_fn(3, j.ncols(), |r, c| j[(r + 3, c)]);
        jo.singular_values()
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
    }
}

/// Forward kinematics with every joint's origin and axis, what an iterative IK solver needs
/// per trial step: end-effector position and rotation matrix in the base frame; `origins` and
/// `axes` (length ≥ the number of joints) receive the joints' origins and axes.
pub trait JointFrames {
    /// Number of revolute joints.
    fn joints(&self) -> usize;
    /// End-effector position and rotation for `q`, joint origins and axes written out.
    fn frames(
        &self,
        q: &[f64],
        origins: &mut [Vector3<f64>],
        axes: &mut [Vector3<f64>],
    ) -> (Vector3<f64>, Matrix3<f64>);
}

impl JointFrames for Chain {
    fn joints(&self) -> usize {
        self.dof()
    }

    fn frames(
        &self,
        q: &[f64],
        origins: &mut [Vector3<f64>],
        axes: &mut [Vector3<f64>],
    ) -> (Vector3<f64>, Matrix3<f64>) {
        let t = self.fk_with_axes(q, origins, axes);
        (
            t.translation.vector,
            *t.rotation.to_rotation_matrix().matrix(),
        )
    }
}

/// A rigid transform as rotation matrix and translation (cheaper to compose than the
/// quaternion form when a joint rotation follows: `Rz` only mixes two columns).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Frame {
    r: Matrix3<f64>,
    t: Vector3<f64>,
}

impl Frame {
    fn from_isometry(t: &Isometry3<f64>) -> Self {
        Self {
            r: *t.rotation.to_rotation_matrix().matrix(),
            t: t.translation.vector,
        }
    }

    fn then(&self, other: &Frame) -> Frame {
        Frame {
            r: self.r * other.r,
            t: self.t + self.r * other.t,
        }
    }
}

/// A [`Chain`] with its constant transforms multiplied out once: between two joints (and
/// before the first, after the last with the tool) one constant rigid transform, so forward
/// kinematics is one `Rz` and one 3×4 product per joint, without the per-link trigonometry of
/// the link twists. Same results as [`Chain::fk`] to rounding (tested); 3–4× faster, for the
/// refinement that evaluates FK a few times per 1 ms control step. Rebuild it when the chain
/// changes.
#[derive(Debug, Clone, PartialEq)]
pub struct CompiledChain {
    /// `segments[i]`: constant transform before joint `i`'s rotation (from the base, or from
    /// joint `i − 1`'s rotation); the last entry runs to the end effector.
    segments: Vec<Frame>,
    /// Joint angle offsets θ of the rows.
    offsets: Vec<f64>,
}

impl CompiledChain {
    /// Multiplies out the constant parts of `chain`.
    pub fn new(chain: &Chain) -> Self {
        let mut segments = Vec::with_capacity(chain.dof() + 1);
        let mut offsets = Vec::with_capacity(chain.dof());
        let mut acc = chain.base;
        for link in &chain.links {
            let (pre, post) = chain.split(link);
            acc *= pre;
            match link.joint {
                Some(_) => {
                    segments.push(Frame::from_isometry(&acc));
                    offsets.push(link.theta);
                    acc = post;
                }
                None => acc = acc * rot_z(link.theta) * post,
            }
        }
        segments.push(Frame::from_isometry(&(acc * chain.tool)));
        Self { segments, offsets }
    }

    /// End-effector position and rotation matrix.
    pub fn fk(&self, q: &[f64]) -> (Vector3<f64>, Matrix3<f64>) {
        self.walk(q, |_, _, _| {})
    }

    fn walk(
        &self,
        q: &[f64],
        mut on_joint: impl FnMut(usize, &Vector3<f64>, Vector3<f64>),
    ) -> (Vector3<f64>, Matrix3<f64>) {
        assert_eq!(
            q.len(),
            self.offsets.len(),
            "compiled chain has {} joints, got {} values",
            self.offsets.len(),
            q.len()
        );
        let mut f = self.segments[0];
        for (i, (&v, &offset)) in q.iter().zip(&self.offsets).enumerate() {
            on_joint(i, &f.t, f.r.column(2).into_owned());
            let (s, c) = (offset + v).sin_cos();
            let (c0, c1) = (f.r.column(0).into_owned(), f.r.column(1).into_owned());
            f.r.set_column(0, &(c0 * c + c1 * s));
            f.r.set_column(1, &(c1 * c - c0 * s));
            f = f.then(&self.segments[i + 1]);
        }
        (f.t, f.r)
    }
}

impl JointFrames for CompiledChain {
    fn joints(&self) -> usize {
        self.offsets.len()
    }

    fn frames(
        &self,
        q: &[f64],
        origins: &mut [Vector3<f64>],
        axes: &mut [Vector3<f64>],
    ) -> (Vector3<f64>, Matrix3<f64>) {
        self.walk(q, |i, o, z| {
            origins[i] = *o;
            axes[i] = z;
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conditioning_vanishes_where_axes_align() {
        let c = crate::spec::Builtin::ThreeDof.chain();
        assert!(c.orientation_conditioning(&[0.3, 0.0, -0.2]) < 1e-9);
        let s30 = c.orientation_conditioning(&[0.3, 30f64.to_radians(), -0.2]);
        let s90 = c.orientation_conditioning(&[0.3, 90f64.to_radians(), -0.2]);
        assert!(s30 > 0.1 && s90 > s30, "{s30} {s90}");
        let two = crate::spec::Builtin::TwoDofCaseDh.chain();
        assert!(
            (two.orientation_conditioning(&[1.0, 0.5]) - 1.0).abs() < 1e-12,
            "orthogonal axes"
        );
    }

    #[test]
    fn the_compiled_chain_gives_the_forward_kinematics_of_the_chain() {
        use crate::spec::Builtin;
        for b in Builtin::ALL {
            let chain = b.chain();
            let fast = CompiledChain::new(&chain);
            assert_eq!(fast.joints(), chain.dof());
            let lim = chain.limits();
            for k in 0..200 {
                // A deterministic spread over (and a little beyond) the ranges.
                let q: Vec<f64> = lim
                    .iter()
                    .enumerate()
                    .map(|(i, l)| {
                        l.lower - 0.2 + (l.span() + 0.4) * ((k * (7 + 3 * i)) % 200) as f64 / 199.0
                    })
                    .collect();
                let t = chain.fk(&q);
                let (p, r) = fast.fk(&q);
                assert!((p - t.translation.vector).norm() < 1e-14, "{b:?} {q:?}");
                assert!((r - t.rotation.to_rotation_matrix().matrix()).norm() < 1e-14);
                let n = chain.dof();
                let (mut o1, mut a1) = (vec![Vector3::zeros(); n], vec![Vector3::zeros(); n]);
                let (mut o2, mut a2) = (o1.clone(), a1.clone());
                chain.frames(&q, &mut o1, &mut a1);
                fast.frames(&q, &mut o2, &mut a2);
                for i in 0..n {
                    assert!((o1[i] - o2[i]).norm() < 1e-14 && (a1[i] - a2[i]).norm() < 1e-14);
                }
            }
        }
    }

    #[test]
    fn wrap_moves_angles_into_ranges_that_straddle_pi() {
        let l = Limits::from_degrees(85.0, 210.0);
        let q = (-150.0f64).to_radians(); // atan2 output for 210°
        assert!((l.wrap(q) - 210f64.to_radians()).abs() < 1e-12);
        let inside = 100f64.to_radians();
        assert!((l.wrap(inside) - inside).abs() < 1e-12);
        // 0° is outside 85…210; the nearest representative is 0° itself (85° away) rather than 360°.
        assert!((l.wrap(0.0)).abs() < 1e-12);
    }
}
