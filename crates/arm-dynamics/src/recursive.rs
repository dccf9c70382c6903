//! The rigid-body algorithms in the joints' own frames, for a chain of `N` revolute joints
//! with a fixed DH/mDH geometry.
//!
//! Frame `F_i` is joint `i`'s frame *after* its rotation: its z axis is the joint axis and
//! body `i` is fixed in it. Between consecutive frames there is one constant transform and
//! one rotation about z,
//!
//! ```text
//! F_i = F_{i−1} · T_i · Rz(θ0_i + q_i)        (F_0 = the chain's base)
//! ```
//!
//! where `T_i` merges the previous row's trailing part, fixed rows and (for joint 1) the
//! base transform. Each body's centre of mass and inertia are constant in its `F_i`, so
//! unlike base-frame formulations nothing is re-rotated per call except through the one
//! `Rz` per joint: an evaluation costs one sine/cosine pair per joint, a forward and a
//! backward pass of 3-vectors (recursive Newton–Euler for the bias torques C(q, q̇)q̇ + g(q)),
//! the composite-rigid-body pass for M(q) and an LDLᵀ solve of the N×N system. Everything
//! lives on the stack in `[_; N]` arrays. The last joint's composite body is its own body,
//! whose contribution to its parent's composite is a fixed trigonometric polynomial of its
//! angle ([`RotatingBody`], coefficients built with the model), so the composite pass rotates
//! and shifts one inertia tensor fewer per evaluation.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// One joint of the chain with the body it moves, all in the joint's frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct LocalJoint {
    /// Rotation of `T_i`: axes of the joint's frame before its rotation, in `F_{i−1}`.
    pub r: Matrix3<f64>,
    /// Translation of `T_i`: origin of `F_i` (a point on the joint axis) in `F_{i−1}`.
    pub p: Vector3<f64>,
    /// Joint offset θ0 (the DH θ of the row).
    pub theta0: f64,
    /// Body mass \[kg\].
    pub mass: f64,
    /// First moment m·c of the body about the origin of `F_i` [kg·m].
    pub h: Vector3<f64>,
    /// Inertia about the origin of `F_i`, `F_i` axes [kg·m²].
    pub inertia_o: Matrix3<f64>,
    /// This body as a child composite of joint `i − 1` (see [`RotatingBody`]).
    pub in_parent: RotatingBody,
}

/// A body of constant mass properties in `F_i` seen from `F_{i−1}` as a function of its
/// joint's angle θ: its first moment about the parent's origin is affine in (cos θ, sin θ)
/// and its inertia about that origin in (cos θ, sin θ, cos 2θ, sin 2θ). The last joint's
/// composite body is its own body, so the composite-rigid-body pass takes its contribution
/// to joint N−1's composite from these constant coefficients instead of rotating and
/// shifting the tensor in every evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct RotatingBody {
    /// First moment about the parent's origin: `h0 + c·h_c + s·h_s` [kg·m].
    pub h0: Vector3<f64>,
    pub h_c: Vector3<f64>,
    pub h_s: Vector3<f64>,
    /// Inertia about the parent's origin, parent axes:
    /// `i0 + c·i_c + s·i_s + cos2θ·i_c2 + sin2θ·i_s2` [kg·m²].
    pub i0: Matrix3<f64>,
    pub i_c: Matrix3<f64>,
    pub i_s: Matrix3<f64>,
    pub i_c2: Matrix3<f64>,
    pub i_s2: Matrix3<f64>,
}

impl RotatingBody {
    /// The coefficients for a body of `mass`, first moment `h` and inertia `io` about the
    /// origin of its joint frame, which sits at `p` in the parent frame, rotated by r·Rz(θ).
    pub(crate) fn new(
        r: &Matrix3<f64>,
        p: &Vector3<f64>,
        mass: f64,
        h: &Vector3<f64>,
        io: &Matrix3<f64>,
    ) -> Self {
        // Rz(θ)·I·Rz(θ)ᵀ: the xy block turns by 2θ, the xz/yz column by θ, zz stays.
        let (ixx, iyy, ixy) = (io[(0, 0)], io[(1, 1)], io[(0, 1)]);
        let (ixz, iyz, izz) = (io[(0, 2)], io[(1, 2)], io[(2, 2)]);
        let (mean, half_diff) = (0.5 * (ixx + iyy), 0.5 * (ixx - iyy));
        let sym = |xx: f64, yy: f64, zz: f64, xy: f64, xz: f64, yz: f64| {
            r * Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz) * r.transpose()
        };
        // Moving a first moment h' (about the child origin) to the parent origin adds
        // 2(p·h')1 − p h'ᵀ − h' pᵀ to the inertia (linear in h'), and m(|p|²1 − ppᵀ).
        let moved = |h: &Vector3<f64>| {
            Matrix3::from_diagonal_element(2.0 * p.dot(h)) - p * h.transpose() - h * p.transpose()
        };
        let h0 = r * Vector3::new(0.0, 0.0, h.z);
        let h_c = r * Vector3::new(h.x, h.y, 0.0);
        let h_s = r * Vector3::new(-h.y, h.x, 0.0);
        let point = (Matrix3::from_diagonal_element(p.norm_squared()) - p * p.transpose()) * mass;
        Self {
            h0: h0 + p * mass,
            h_c,
            h_s,
            i0: sym(mean, mean, izz, 0.0, 0.0, 0.0) + point + moved(&h0),
            i_c: sym(0.0, 0.0, 0.0, 0.0, ixz, iyz) + moved(&h_c),
            i_s: sym(0.0, 0.0, 0.0, 0.0, -iyz, ixz) + moved(&h_s),
            i_c2: sym(half_diff, -half_diff, 0.0, ixy, 0.0, 0.0),
            i_s2: sym(-ixy, ixy, 0.0, half_diff, 0.0, 0.0),
        }
    }

    /// First moment about the parent's origin at the joint's (cos θ, sin θ).
    #[inline(always)]
    fn first_moment(&self, c: f64, s: f64) -> Vector3<f64> {
        self.h0 + self.h_c * c + self.h_s * s
    }

    /// Inertia about the parent's origin at the joint's (cos θ, sin θ).
    #[inline(always)]
    fn inertia(&self, c: f64, s: f64) -> Matrix3<f64> {
        let (c2, s2) = (c * c - s * s, 2.0 * c * s);
        self.i0 + self.i_c * c + self.i_s * s + self.i_c2 * c2 + self.i_s2 * s2
    }
}

/// Rz(θ)ᵀ·u.
#[inline(always)]
fn rz_t(c: f64, s: f64, u: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(c * u.x + s * u.y, c * u.y - s * u.x, u.z)
}

/// Cosine and sine of each joint's θ0 + q.
#[inline(always)]
pub(crate) fn joint_trig<const N: usize>(joints: &[LocalJoint], q: &[f64]) -> [(f64, f64); N] {
    let mut cs = [(1.0, 0.0); N];
    for i in 0..N {
        let (s, c) = (joints[i].theta0 + q[i]).sin_cos();
        cs[i] = (c, s);
    }
    cs
}

/// Cosine and sine of θ + δ from those of θ (angle addition), for the RK4 stages, whose
/// angles differ from the substep's start by δ = a fraction of dt·q̇ (well under 0.05 rad):
/// sin δ and cos δ then come from their Taylor series to δ⁷ and δ⁸, exact to rounding
/// (the next terms are below 1e-17), and a larger δ falls back to `sin_cos`.
#[inline(always)]
pub(crate) fn shifted_trig<const N: usize>(
    cs: &[(f64, f64); N],
    delta: &[f64; N],
) -> [(f64, f64); N] {
    let mut out = *cs;
    for i in 0..N {
        let d = delta[i];
        let (sd, cd) = if d.abs() < 0.05 {
            let d2 = d * d;
            let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
            let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
            (sd, cd)
        } else {
            d.sin_cos()
        };
        let (c, s) = cs[i];
        out[i] = (c * cd - s * sd, s * cd + c * sd);
    }
    out
}

/// Each joint's rotation Q_i = r_i·Rz(θ_i): the axes of `F_i` in `F_{i−1}`. Built once per
/// evaluation, so every transfer between neighbouring frames is one 3×3 product.
#[inline(always)]
pub(crate) fn rotations<const N: usize>(
    joints: &[LocalJoint],
    cs: &[(f64, f64); N],
) -> [Matrix3<f64>; N] {
    let mut out = [Matrix3::zeros(); N];
    for i in 0..N {
        let r = &joints[i].r;
        let (c, s) = cs[i];
        let (r0, r1) = (r.column(0), r.column(1));
        out[i] = Matrix3::from_columns(&[r0 * c + r1 * s, r1 * c - r0 * s, r.column(2).into()]);
    }
    out
}

/// Inverse dynamics τ = M(q)q̈ + C(q, q̇)q̇ + g(q) by recursive Newton–Euler; `gravity` in
/// the base frame enters as a base acceleration −g (zero gravity gives C(q, q̇)q̇ + M q̈).
#[inline(always)]
pub(crate) fn rnea<const N: usize>(
    joints: &[LocalJoint],
    rot: &[Matrix3<f64>; N],
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
) -> [f64; N] {
    let zero = Vector3::zeros();
    let mut w = [zero; N];
    let mut wd = [zero; N];
    let mut a = [zero; N];
    // The base does not turn: joint 1's body turns about its own z axis only, and its
    // origin accelerates by −g.
    w[0] = Vector3::new(0.0, 0.0, qd[0]);
    wd[0] = Vector3::new(0.0, 0.0, qdd[0]);
    a[0] = rot[0].tr_mul(&-gravity);
    for i in 1..N {
        let j = &joints[i];
        let (w_p, wd_p) = (w[i - 1], wd[i - 1]);
        // Acceleration of this joint's origin, then everything in this joint's frame.
        let a_at_origin = a[i - 1] + wd_p.cross(&j.p) + w_p.cross(&w_p.cross(&j.p));
        let wl = rot[i].tr_mul(&w_p);
        let wdl = rot[i].tr_mul(&wd_p);
        w[i] = Vector3::new(wl.x, wl.y, wl.z + qd[i]);
        // α_i = α_{i−1} + z·q̈ + ω_{i−1} × z·q̇  (ω × z = (ω_y, −ω_x, 0)).
        wd[i] = Vector3::new(wdl.x + wl.y * qd[i], wdl.y - wl.x * qd[i], wdl.z + qdd[i]);
        a[i] = rot[i].tr_mul(&a_at_origin);
    }
    // Backward: force and moment about each joint's origin that the joint transmits.
    let mut tau = [0.0; N];
    let (mut f_c, mut n_c) = (zero, zero);
    for i in (0..N).rev() {
        let j = &joints[i];
        let io_w = j.inertia_o * w[i];
        let mut f = a[i] * j.mass + wd[i].cross(&j.h) + w[i].cross(&w[i].cross(&j.h));
        let mut n = j.inertia_o * wd[i] + w[i].cross(&io_w) + j.h.cross(&a[i]);
        if i + 1 < N {
            let f_child = rot[i + 1] * f_c;
            f += f_child;
            n += rot[i + 1] * n_c + joints[i + 1].p.cross(&f_child);
        }
        tau[i] = n.z;
        f_c = f;
        n_c = n;
    }
    tau
}

/// Composite body of joints `i..N` in `F_i`: mass, first moment and inertia about the
/// origin.
#[derive(Clone, Copy)]
pub(crate) struct Composite {
    pub mass: f64,
    pub h: Vector3<f64>,
    pub inertia_o: Matrix3<f64>,
}

impl Composite {
    /// Adds the composite `child`, whose frame sits at `p` in this frame rotated by `qr`:
    /// its mass, first moment and its inertia about its origin, rotated, then moved to this
    /// origin: + m(|p|²1 − ppᵀ) + 2(p·h)1 − phᵀ − hpᵀ.
    #[inline(always)]
    fn add_child(&mut self, child: &Composite, qr: &Matrix3<f64>, p: &Vector3<f64>) {
        let h = qr * child.h;
        let m = child.mass;
        let d = m * p.norm_squared() + 2.0 * p.dot(&h);
        let s = |r: usize, k: usize| -(m * p[r] * p[k] + p[r] * h[k] + h[r] * p[k]);
        let (sxy, sxz, syz) = (s(0, 1), s(0, 2), s(1, 2));
        let shift = Matrix3::new(
            d + s(0, 0),
            sxy,
            sxz,
            sxy,
            d + s(1, 1),
            syz,
            sxz,
            syz,
            d + s(2, 2),
        );
        self.mass += m;
        self.h += h + p * m;
        self.inertia_o += sandwich(qr, &child.inertia_o) + shift;
    }
}

/// Q·I·Qᵀ of a symmetric tensor (six distinct entries).
#[inline(always)]
fn sandwich(q: &Matrix3<f64>, i: &Matrix3<f64>) -> Matrix3<f64> {
    let a = q * i;
    let e =
        |r: usize, c: usize| a[(r, 0)] * q[(c, 0)] + a[(r, 1)] * q[(c, 1)] + a[(r, 2)] * q[(c, 2)];
    let (xx, yy, zz, xy, xz, yz) = (e(0, 0), e(1, 1), e(2, 2), e(0, 1), e(0, 2), e(1, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// The composite bodies, tip to base (composite-rigid-body algorithm).
#[inline(always)]
pub(crate) fn composites<const N: usize>(
    joints: &[LocalJoint],
    rot: &[Matrix3<f64>; N],
) -> [Composite; N] {
    let mut out = [Composite {
        mass: 0.0,
        h: Vector3::zeros(),
        inertia_o: Matrix3::zeros(),
    }; N];
    for i in (0..N).rev() {
        let j = &joints[i];
        let mut c = Composite {
            mass: j.mass,
            h: j.h,
            inertia_o: j.inertia_o,
        };
        if i + 1 < N {
            c.add_child(&out[i + 1], &rot[i + 1], &joints[i + 1].p);
        }
        out[i] = c;
    }
    out
}

/// M(q) from the composites: column i is the joint-space image of the wrench that a unit
/// q̈_i needs on composite i (force z × h, moment I_o·z about its origin), carried inwards.
#[inline(always)]
pub(crate) fn mass_matrix<const N: usize>(
    joints: &[LocalJoint],
    rot: &[Matrix3<f64>; N],
    comp: &[Composite; N],
) -> [[f64; N]; N] {
    let mut m = [[0.0; N]; N];
    for i in 0..N {
        let c = &comp[i];
        let mut f = Vector3::new(-c.h.y, c.h.x, 0.0);
        let mut n: Vector3<f64> = c.inertia_o.column(2).into_owned();
        m[i][i] = n.z;
        for k in (0..i).rev() {
            f = rot[k + 1] * f;
            n = rot[k + 1] * n + joints[k + 1].p.cross(&f);
            m[i][k] = n.z;
            m[k][i] = n.z;
        }
    }
    m
}

/// Gravity torques g(q) and the gravitational potential −Σ m·g·c from the composites: the
/// joint must carry the moment of its composite's weight, τ_i = z·(h_i × (−g_i)).
#[inline(always)]
pub(crate) fn gravity_and_potential<const N: usize>(
    joints: &[LocalJoint],
    rot: &[Matrix3<f64>; N],
    comp: &[MassMoment; N],
    gravity: &Vector3<f64>,
) -> ([f64; N], f64) {
    let mut tau = [0.0; N];
    // Potential about the base origin: −g·(Σm·p_1 + Q_1 h_1) = −(g·p_1)·Σm − g_1·h_1.
    let mut potential = -comp[0].mass * gravity.dot(&joints[0].p);
    let mut g = *gravity;
    for i in 0..N {
        g = rot[i].tr_mul(&g);
        let c = &comp[i];
        tau[i] = -(c.h.x * g.y - c.h.y * g.x);
        if i == 0 {
            potential -= g.dot(&c.h);
        }
    }
    (tau, potential)
}

/// Mass and first moment of a composite body in its joint's frame: all that gravity sees.
#[derive(Clone, Copy)]
pub(crate) struct MassMoment {
    pub mass: f64,
    pub h: Vector3<f64>,
}

/// The composites' masses and first moments without their inertias, for g(q) alone: the
/// same sums as [`composites`] (so the same g(q) to the bit), at a fraction of the cost.
#[inline(always)]
pub(crate) fn mass_moments<const N: usize>(
    joints: &[LocalJoint],
    cs: &[(f64, f64); N],
    rot: &[Matrix3<f64>; N],
) -> [MassMoment; N] {
    let mut out = [MassMoment {
        mass: 0.0,
        h: Vector3::zeros(),
    }; N];
    for i in (0..N).rev() {
        let j = &joints[i];
        let mut c = MassMoment {
            mass: j.mass,
            h: j.h,
        };
        if i + 2 == N {
            // As in the integrator's pass (joint_space), to the bit.
            let (cc, sc) = cs[i + 1];
            c.mass += joints[i + 1].mass;
            c.h += joints[i + 1].in_parent.first_moment(cc, sc);
        } else if i + 1 < N {
            let child = &out[i + 1];
            let m = child.mass;
            c.mass += m;
            c.h += rot[i + 1] * child.h + joints[i + 1].p * m;
        }
        out[i] = c;
    }
    out
}

/// A point given in `F_N` expressed in the base frame.
#[inline(always)]
pub(crate) fn point_to_base<const N: usize>(
    joints: &[LocalJoint],
    rot: &[Matrix3<f64>; N],
    x: &Vector3<f64>,
) -> Vector3<f64> {
    let mut x = *x;
    for i in (0..N).rev() {
        x = rot[i] * x + joints[i].p;
    }
    x
}

/// Q·I·Qᵀ entry (2, 2) of a symmetric tensor: q₂·I·q₂ᵀ with q₂ the last row of Q.
#[inline(always)]
fn sandwich_zz(q: &Matrix3<f64>, i: &Matrix3<f64>) -> f64 {
    let v = Vector3::new(q[(2, 0)], q[(2, 1)], q[(2, 2)]);
    v.dot(&(i * v))
}

/// q̈ = M(q)⁻¹·(τ − C(q, q̇)q̇ − g(q)): [`joint_space`], then [`JointSpace::accelerations`]
/// (the integrator's evaluation, as the tests check it).
#[cfg(test)]
pub(crate) fn accelerations<const N: usize>(
    joints: &[LocalJoint],
    neg_g1: &Vector3<f64>,
    cs: &[(f64, f64); N],
    qd: &[f64; N],
    tau: &[f64; N],
) -> [f64; N] {
    joint_space::<N>(joints, neg_g1, cs, qd).accelerations(tau)
}

/// The joint-space dynamics at one state `(q, q̇)`: M(q) and the bias torques
/// C(q, q̇)q̇ + g(q). They do not depend on the applied torques, so the state at the end of
/// a communication step yields both the arm's outputs (kinetic energy) and, with the next
/// step's inputs, that step's first RK4 stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointSpace<const N: usize> {
    pub mass: [[f64; N]; N],
    pub bias: [f64; N],
}

impl<const N: usize> JointSpace<N> {
    /// q̈ = M⁻¹·(τ − bias).
    #[inline(always)]
    pub(crate) fn accelerations(&self, tau: &[f64; N]) -> [f64; N] {
        let mut rhs = *tau;
        for (r, b) in rhs.iter_mut().zip(&self.bias) {
            *r -= b;
        }
        if !adjugate_solve::<N>(&self.mass, &mut rhs) {
            ldlt_solve::<N>(&self.mass, &mut rhs);
        }
        rhs
    }
}

/// The integrator's hot path: M(q) and C(q, q̇)q̇ + g(q) in one pass.
///
/// The same algorithms as [`rnea`], [`composites`] and [`mass_matrix`] (and checked against
/// them), with what the first joint makes trivial left out: the base does not turn, so
/// joint 1's body turns about its own z only (no angular acceleration with q̈ = 0, and its
/// gyroscopic moment has no z part); only the z component of its moment is a torque, and
/// of its composite body only the inertia about z enters M. Joint 1's rotation is never
/// built: gravity enters in its pre-rotation frame, `neg_g1` = r₁ᵀ·(−g).
#[inline(always)]
pub(crate) fn joint_space<const N: usize>(
    joints: &[LocalJoint],
    neg_g1: &Vector3<f64>,
    cs: &[(f64, f64); N],
    qd: &[f64; N],
) -> JointSpace<N> {
    joint_space_with_frames::<N>(joints, neg_g1, cs, qd).0
}

/// What [`joint_space`] builds on the way and the outputs at the end of a step need again:
/// the rotations of joints 2..N (entry 0 is not built) and the masses and first moments of
/// the composites of joints 2..N (entry 0 is zero), the same sums as [`mass_moments`].
pub(crate) struct Frames<const N: usize> {
    pub rot: [Matrix3<f64>; N],
    pub moments: [MassMoment; N],
}

impl<const N: usize> Frames<N> {
    /// The joints' rotations and composite mass moments, completed by joint 1's: the same
    /// values, bit for bit, as [`rotations`] and [`mass_moments`] give at these angles.
    #[inline(always)]
    pub(crate) fn completed(
        mut self,
        joints: &[LocalJoint],
        cs: &[(f64, f64); N],
    ) -> ([Matrix3<f64>; N], [MassMoment; N]) {
        let r = &joints[0].r;
        let (c, s) = cs[0];
        let (r0, r1) = (r.column(0), r.column(1));
        self.rot[0] =
            Matrix3::from_columns(&[r0 * c + r1 * s, r1 * c - r0 * s, r.column(2).into()]);
        let j = &joints[0];
        let mut c0 = MassMoment {
            mass: j.mass,
            h: j.h,
        };
        if N == 2 {
            let (cc, sc) = cs[1];
            c0.mass += joints[1].mass;
            c0.h += joints[1].in_parent.first_moment(cc, sc);
        } else if N > 2 {
            let child = &self.moments[1];
            let m = child.mass;
            c0.mass += m;
            c0.h += self.rot[1] * child.h + joints[1].p * m;
        }
        self.moments[0] = c0;
        (self.rot, self.moments)
    }
}

/// [`joint_space`] and the [`Frames`] it built.
#[inline(always)]
pub(crate) fn joint_space_with_frames<const N: usize>(
    joints: &[LocalJoint],
    neg_g1: &Vector3<f64>,
    cs: &[(f64, f64); N],
    qd: &[f64; N],
) -> (JointSpace<N>, Frames<N>) {
    // One length check for the whole pass instead of one per joint access (the model holds
    // exactly N joints).
    let joints: &[LocalJoint; N] = joints
        .first_chunk::<N>()
        .expect("the model holds one LocalJoint per joint");
    let zero = Vector3::zeros();
    let mut rot = [Matrix3::zeros(); N];
    for i in 1..N {
        let r = &joints[i].r;
        let (c, s) = cs[i];
        let (r0, r1) = (r.column(0), r.column(1));
        rot[i] = Matrix3::from_columns(&[r0 * c + r1 * s, r1 * c - r0 * s, r.column(2).into()]);
    }
    // Forward: angular velocity, angular acceleration, origin acceleration (with −g).
    let mut w = [zero; N];
    let mut wd = [zero; N];
    let mut a = [zero; N];
    w[0] = Vector3::new(0.0, 0.0, qd[0]);
    a[0] = rz_t(cs[0].0, cs[0].1, neg_g1);
    if N > 1 {
        let (j, q1) = (&joints[1], &rot[1]);
        // ω₁ = q̇₁ z: the origin's centripetal acceleration is −q̇₁²·(p_x, p_y, 0).
        let a_at = a[0] - Vector3::new(j.p.x, j.p.y, 0.0) * (qd[0] * qd[0]);
        let wl = Vector3::new(q1[(2, 0)], q1[(2, 1)], q1[(2, 2)]) * qd[0];
        w[1] = Vector3::new(wl.x, wl.y, wl.z + qd[1]);
        wd[1] = Vector3::new(wl.y * qd[1], -wl.x * qd[1], 0.0);
        a[1] = q1.tr_mul(&a_at);
    }
    for i in 2..N {
        let j = &joints[i];
        let (w_p, wd_p) = (w[i - 1], wd[i - 1]);
        let a_at = a[i - 1] + wd_p.cross(&j.p) + w_p.cross(&w_p.cross(&j.p));
        let wl = rot[i].tr_mul(&w_p);
        let wdl = rot[i].tr_mul(&wd_p);
        w[i] = Vector3::new(wl.x, wl.y, wl.z + qd[i]);
        wd[i] = Vector3::new(wdl.x + wl.y * qd[i], wdl.y - wl.x * qd[i], wdl.z);
        a[i] = rot[i].tr_mul(&a_at);
    }
    // Backward: bias torques; the composites alongside.
    let mut bias = [0.0; N];
    let (mut f_c, mut n_c) = (zero, zero);
    let mut comp = [Composite {
        mass: 0.0,
        h: zero,
        inertia_o: Matrix3::zeros(),
    }; N];
    for i in (1..N).rev() {
        let j = &joints[i];
        let io_w = j.inertia_o * w[i];
        let mut f = a[i] * j.mass + wd[i].cross(&j.h) + w[i].cross(&w[i].cross(&j.h));
        let mut n = j.inertia_o * wd[i] + w[i].cross(&io_w) + j.h.cross(&a[i]);
        let mut c = Composite {
            mass: j.mass,
            h: j.h,
            inertia_o: j.inertia_o,
        };
        if i + 1 < N {
            let qr = &rot[i + 1];
            let p = joints[i + 1].p;
            let f_child = qr * f_c;
            f += f_child;
            n += qr * n_c + p.cross(&f_child);
            if i + 2 == N {
                // The last joint's composite is its constant body.
                let tip = &joints[i + 1].in_parent;
                let (cc, sc) = cs[i + 1];
                c.mass += joints[i + 1].mass;
                c.h += tip.first_moment(cc, sc);
                c.inertia_o += tip.inertia(cc, sc);
            } else {
                c.add_child(&comp[i + 1], qr, &p);
            }
        }
        bias[i] = n.z;
        f_c = f;
        n_c = n;
        comp[i] = c;
    }
    let j0 = &joints[0];
    let mut n0z = j0.h.x * a[0].y - j0.h.y * a[0].x;
    let mut m00 = j0.inertia_o[(2, 2)];
    if N > 1 {
        let (q1, p, child) = (&rot[1], joints[1].p, &comp[1]);
        let (fx, fy) = (
            q1.row(0).dot(&f_c.transpose()),
            q1.row(1).dot(&f_c.transpose()),
        );
        n0z += q1.row(2).dot(&n_c.transpose()) + p.x * fy - p.y * fx;
        let h = q1 * child.h;
        let m = child.mass;
        m00 += sandwich_zz(q1, &child.inertia_o)
            + m * (p.x * p.x + p.y * p.y)
            + 2.0 * (p.x * h.x + p.y * h.y);
    }
    bias[0] = n0z;
    // M from the composites (mass_matrix), the last hop to joint 1 for the z part only.
    let mut m = [[0.0; N]; N];
    m[0][0] = m00;
    for i in 1..N {
        let c = &comp[i];
        let mut f = Vector3::new(-c.h.y, c.h.x, 0.0);
        let mut n: Vector3<f64> = c.inertia_o.column(2).into_owned();
        m[i][i] = n.z;
        for k in (1..i).rev() {
            f = rot[k + 1] * f;
            n = rot[k + 1] * n + joints[k + 1].p.cross(&f);
            m[i][k] = n.z;
            m[k][i] = n.z;
        }
        let (q1, p) = (&rot[1], joints[1].p);
        let (fx, fy) = (q1.row(0).dot(&f.transpose()), q1.row(1).dot(&f.transpose()));
        let m0 = q1.row(2).dot(&n.transpose()) + p.x * fy - p.y * fx;
        m[i][0] = m0;
        m[0][i] = m0;
    }
    let moments = std::array::from_fn(|i| MassMoment {
        mass: comp[i].mass,
        h: comp[i].h,
    });
    (JointSpace { mass: m, bias }, Frames { rot, moments })
}

/// Solves `M x = b` for the symmetric positive-definite M of a 2- or 3-joint chain by its
/// adjugate, `x = adj(M)·b / det M`, and returns `true`; `false` (b untouched) for other
/// sizes and a determinant that is not positive, which [`ldlt_solve`] then handles.
///
/// Why: the solve ends every RK4 stage, and the next stage waits for it. LDLᵀ chains one
/// division per pivot, each waiting for the previous one; here the cofactors are
/// independent products and a single division remains, so the stage's critical path is
/// shorter. M of these chains is well conditioned (the link inertias about each axis are of
/// one order), and the result agrees with LDLᵀ to rounding (tested).
#[inline(always)]
pub(crate) fn adjugate_solve<const N: usize>(m: &[[f64; N]; N], b: &mut [f64; N]) -> bool {
    match N {
        2 => {
            let (a, c, d) = (m[0][0], m[0][1], m[1][1]);
            let det = a * d - c * c;
            if det.is_nan() || det <= 0.0 {
                return false;
            }
            let inv = 1.0 / det;
            let (b0, b1) = (b[0], b[1]);
            b[0] = (d * b0 - c * b1) * inv;
            b[1] = (a * b1 - c * b0) * inv;
            true
        }
        3 => {
            let (a, bb, c) = (m[0][0], m[0][1], m[0][2]);
            let (d, e, f) = (m[1][1], m[1][2], m[2][2]);
            // Cofactors of the symmetric matrix [[a, bb, c], [bb, d, e], [c, e, f]].
            let c00 = d * f - e * e;
            let c01 = c * e - bb * f;
            let c02 = bb * e - c * d;
            let c11 = a * f - c * c;
            let c12 = bb * c - a * e;
            let c22 = a * d - bb * bb;
            let det = a * c00 + bb * c01 + c * c02;
            if det.is_nan() || det <= 0.0 {
                return false;
            }
            let inv = 1.0 / det;
            let (b0, b1, b2) = (b[0], b[1], b[2]);
            b[0] = (c00 * b0 + c01 * b1 + c02 * b2) * inv;
            b[1] = (c01 * b0 + c11 * b1 + c12 * b2) * inv;
            b[2] = (c02 * b0 + c12 * b1 + c22 * b2) * inv;
            true
        }
        _ => false,
    }
}

/// Solves `M x = b` for a symmetric positive-definite `M` by LDLᵀ (no square roots);
/// `b` becomes `x`. A non-positive pivot (a massless chain) is clamped to the smallest
/// positive number so the result is large but never NaN from a division by zero.
#[inline(always)]
pub(crate) fn ldlt_solve<const N: usize>(m: &[[f64; N]; N], b: &mut [f64; N]) {
    let mut l = [[0.0; N]; N];
    let mut d_inv = [0.0; N];
    for j in 0..N {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k] * d_inv[k];
        }
        let d = d.max(f64::MIN_POSITIVE);
        d_inv[j] = 1.0 / d;
        for i in j + 1..N {
            let mut v = m[i][j];
            for k in 0..j {
                v -= l[i][k] * l[j][k] * d_inv[k];
            }
            // Stored unscaled (l·d) to save divisions; scaled on use.
            l[i][j] = v;
        }
    }
    // L y = b with L = l·D⁻¹ (unit lower), then D z = y, then Lᵀ x = z.
    for i in 0..N {
        for k in 0..i {
            b[i] -= l[i][k] * d_inv[k] * b[k];
        }
    }
    for i in 0..N {
        b[i] *= d_inv[i];
    }
    for i in (0..N).rev() {
        for k in i + 1..N {
            b[i] -= l[k][i] * d_inv[i] * b[k];
        }
    }
}
