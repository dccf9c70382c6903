//! # arm-dynamics — rigid-body dynamics of the exoskeleton chains
//!
//! The links of the 2-dof scapular and 3-dof glenohumeral chains of `kinematics` (the same
//! DH / modified-DH tables, thesis Tables 2.8–2.14) as rigid bodies:
//!
//! ```text
//! M(q)·q̈ + C(q, q̇)·q̇ + g(q) = τ_spring + τ_interaction + τ_stop(q, q̇) − b·q̇
//! ```
//!
//! * [`ArmModel`]: geometry and inertia; recursive Newton–Euler ([`ArmModel::rnea`]) gives
//!   the mass matrix, the Coriolis/centrifugal and the gravity torques;
//! * [`ArmParams`]: link masses, centres of mass and inertias, gravity, viscous friction and
//!   the mechanical stops (Table 2.14 / 2.10 / 2.12 via the chain's joint limits) as stiff
//!   damped contacts;
//! * [`Arm`]: the integrated state (fixed-step RK4, default 0.25 ms) with energy bookkeeping,
//!   so that a test can check that stored energy plus dissipated energy minus input work is
//!   constant.
//!
//! ## Frames
//!
//! Body `i` is attached to DH frame `i` of the chain (the frame `kinematics::Chain` reaches
//! after the joint's row); fixed rows (θ constant) are merged into the body before them.
//! Centres of mass and inertias are given in that body frame, inertias about the centre of
//! mass. Gravity is a vector in the chain's base frame (default `(0, 0, −9.81)` m/s²: the
//! base z axis points up, as `z = a2·s2 + d1` of the 2-dof chain implies).
//!
//! ## Sign convention
//!
//! The generalised torques act on the links in the direction of positive joint angle, so a
//! positive spring torque (README: `Spring.torque` drives the load forward) accelerates the
//! joint positively. `g(q)` is the torque the joints must supply to hold the arm
//! (`rnea(q, 0, 0)`), as pinocchio defines it.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use kinematics::{Chain, Convention, Limits};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Largest chain this crate integrates (arrays are fixed-size to keep the step allocation
/// free).
pub const MAX_DOF: usize = 6;

/// Standard gravity [m/s²].
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// A parameter outside its allowed range; `name` is the field (and FMU variable) name.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// Field name, e.g. `mass_2`.
    pub name: String,
    /// The rejected value.
    pub value: f64,
    /// What is allowed.
    pub allowed: String,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "invalid parameter {} = {}: {}",
            self.name, self.value, self.allowed
        )
    }
}

impl std::error::Error for ParamError {}

fn bad(name: impl Into<String>, value: f64, allowed: impl Into<String>) -> ParamError {
    ParamError {
        name: name.into(),
        value,
        allowed: allowed.into(),
    }
}

/// Mass properties of one link.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Mass \[kg\].
    pub mass: f64,
    /// Centre of mass in the body frame \[m\].
    pub com: [f64; 3],
    /// Inertia about the centre of mass in body-frame axes [kg·m²]:
    /// `(ixx, iyy, izz, ixy, ixz, iyz)`.
    pub inertia: [f64; 6],
}

impl Body {
    /// A point mass with the inertia of a solid sphere of radius `radius` about its centre.
    pub fn sphere(mass: f64, com: [f64; 3], radius: f64) -> Self {
        let i = 0.4 * mass * radius * radius;
        Self {
            mass,
            com,
            inertia: [i, i, i, 0.0, 0.0, 0.0],
        }
    }

    /// Inertia tensor about the centre of mass, body axes.
    pub fn inertia_matrix(&self) -> Matrix3<f64> {
        let [xx, yy, zz, xy, xz, yz] = self.inertia;
        Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }

    fn validate(&self, i: usize) -> Result<(), ParamError> {
        if !(self.mass.is_finite() && self.mass >= 0.0) {
            return Err(bad(
                format!("mass_{i}"),
                self.mass,
                "mass must be finite and >= 0",
            ));
        }
        for (k, c) in self.com.iter().enumerate() {
            if !c.is_finite() {
                let axis = ["x", "y", "z"][k];
                return Err(bad(format!("com_{axis}_{i}"), *c, "must be finite"));
            }
        }
        let names = ["ixx", "iyy", "izz", "ixy", "ixz", "iyz"];
        for (k, v) in self.inertia.iter().enumerate() {
            if !v.is_finite() {
                return Err(bad(format!("{}_{i}", names[k]), *v, "must be finite"));
            }
        }
        // Physical inertia: positive semi-definite, which for principal moments means the
        // triangle inequalities; check through the eigenvalues of the full tensor.
        let eig = self.inertia_matrix().symmetric_eigenvalues();
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        let tol = 1e-12 * (a.abs() + b.abs() + c.abs() + 1e-300);
        if eig.iter().any(|e| *e < -tol) || a + b < c - tol || a + c < b - tol || b + c < a - tol {
            return Err(bad(
                format!("ixx_{i}"),
                self.inertia[0],
                format!(
                    "inertia of body {i} is not physical (principal moments {a:.3e}, {b:.3e}, {c:.3e} must be >= 0 and obey the triangle inequality)"
                ),
            ));
        }
        Ok(())
    }
}

/// Everything about the arm that is not the chain geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmParams {
    /// One body per joint, base to tip.
    pub bodies: Vec<Body>,
    /// Gravity in the base frame [m/s²].
    pub gravity: [f64; 3],
    /// Viscous joint friction per joint [N·m·s/rad].
    pub friction: Vec<f64>,
    /// Stiffness of the mechanical stops [N·m/rad].
    pub stop_stiffness: f64,
    /// Damping of the mechanical stops while in contact [N·m·s/rad].
    pub stop_damping: f64,
    /// Fixed internal RK4 step \[s\].
    pub internal_step: f64,
}

/// Default load at the tip: the thesis's 3 kg mass standing in for the patient's arm
/// (§3.4).
pub const DEFAULT_TIP_LOAD: f64 = 3.0;
/// Default mass of the structure links before the last one \[kg\] (assumed: the thesis
/// gives no link masses for the exoskeleton chains; Table 2.7 is the single-SEA bench).
pub const DEFAULT_LINK_MASS: f64 = 0.5;

impl ArmParams {
    /// Documented defaults for `chain`: every link but the last is a 0.5 kg body with its
    /// centre of mass 50 mm along its frame's x axis and 1e-3 kg·m² principal inertias
    /// (assumed); the last link carries the thesis's 3 kg load at the end-effector point as a
    /// solid sphere of radius 50 mm. Friction 0.5 N·m·s/rad per joint (assumed), stops
    /// 2e4 N·m/rad with 20 N·m·s/rad damping (stiff compared with the 385–1073 N·m/rad
    /// springs, so the stop dominates), RK4 at 0.25 ms.
    pub fn defaults_for(chain: &Chain) -> Self {
        let n = chain.dof();
        let geometry = Geometry::of(chain);
        let mut bodies = Vec::with_capacity(n);
        for i in 0..n {
            if i + 1 == n {
                let tip = geometry.tool.translation.vector;
                bodies.push(Body::sphere(DEFAULT_TIP_LOAD, [tip.x, tip.y, tip.z], 0.05));
            } else {
                bodies.push(Body {
                    mass: DEFAULT_LINK_MASS,
                    com: [0.05, 0.0, 0.0],
                    inertia: [1e-3, 1e-3, 1e-3, 0.0, 0.0, 0.0],
                });
            }
        }
        Self {
            bodies,
            gravity: [0.0, 0.0, -STANDARD_GRAVITY],
            friction: vec![0.5; n],
            stop_stiffness: 2e4,
            stop_damping: 20.0,
            internal_step: 2.5e-4,
        }
    }

    /// Checks every value; the error names the FMU-style variable (`mass_2`, `friction_1`…).
    pub fn validate(&self, dof: usize) -> Result<(), ParamError> {
        if self.bodies.len() != dof || self.friction.len() != dof {
            return Err(bad(
                "bodies",
                self.bodies.len() as f64,
                format!("the chain has {dof} joints: give {dof} bodies and {dof} friction values"),
            ));
        }
        if dof == 0 || dof > MAX_DOF {
            return Err(bad("dof", dof as f64, format!("1 ..= {MAX_DOF} joints")));
        }
        for (i, b) in self.bodies.iter().enumerate() {
            b.validate(i + 1)?;
        }
        for (i, f) in self.friction.iter().enumerate() {
            if !(f.is_finite() && *f >= 0.0) {
                return Err(bad(
                    format!("friction_{}", i + 1),
                    *f,
                    "must be finite and >= 0",
                ));
            }
        }
        for (k, g) in self.gravity.iter().enumerate() {
            if !g.is_finite() {
                return Err(bad(
                    format!("gravity_{}", ["x", "y", "z"][k]),
                    *g,
                    "must be finite",
                ));
            }
        }
        if !(self.stop_stiffness.is_finite() && self.stop_stiffness >= 0.0) {
            return Err(bad(
                "stop_stiffness",
                self.stop_stiffness,
                "must be finite and >= 0",
            ));
        }
        if !(self.stop_damping.is_finite() && self.stop_damping >= 0.0) {
            return Err(bad(
                "stop_damping",
                self.stop_damping,
                "must be finite and >= 0",
            ));
        }
        if !(self.internal_step.is_finite()
            && self.internal_step > 0.0
            && self.internal_step <= 1e-3)
        {
            return Err(bad(
                "internal_step",
                self.internal_step,
                "internal_step must be in (0, 1e-3] s",
            ));
        }
        Ok(())
    }
}

/// One revolute joint: body frame `i` = body frame `i−1` · `pre` · Rz(`theta0` + q) · `post`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct JointGeometry {
    pre: Isometry3<f64>,
    post: Isometry3<f64>,
    theta0: f64,
    limits: Limits,
}

/// The chain reduced to joints: constant parts merged, tool relative to the last body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Geometry {
    joints: Vec<JointGeometry>,
    /// End-effector frame in the last body frame (trailing fixed rows and the chain's tool).
    tool: Isometry3<f64>,
}

fn rot_x(a: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a),
    )
}

fn rot_z(a: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a),
    )
}

impl Geometry {
    fn of(chain: &Chain) -> Self {
        let mut joints = Vec::new();
        let mut pending = chain.base;
        for link in &chain.links {
            // The two conventions put the joint rotation at opposite ends of the row.
            let (pre, post) = match chain.convention {
                Convention::Standard => (
                    Isometry3::identity(),
                    Isometry3::translation(link.a, 0.0, link.d) * rot_x(link.alpha),
                ),
                Convention::Modified => (
                    rot_x(link.alpha) * Isometry3::translation(link.a, 0.0, 0.0),
                    Isometry3::translation(0.0, 0.0, link.d),
                ),
            };
            match link.joint {
                Some(limits) => {
                    joints.push(JointGeometry {
                        pre: pending * pre,
                        post,
                        theta0: link.theta,
                        limits,
                    });
                    pending = Isometry3::identity();
                }
                None => pending = pending * pre * rot_z(link.theta) * post,
            }
        }
        Self {
            joints,
            tool: pending * chain.tool,
        }
    }
}

/// Kinematic quantities of one body at a configuration, base-frame coordinates.
#[derive(Debug, Clone, Copy)]
struct BodyKinematics {
    /// Joint axis (unit).
    axis: Vector3<f64>,
    /// A point on the joint axis: the origin of the frame the joint rotates.
    origin: Vector3<f64>,
    /// Centre of mass.
    com: Vector3<f64>,
    /// Inertia about the centre of mass, base axes.
    inertia: Matrix3<f64>,
}

/// A rigid transform as rotation matrix and translation (`x_parent = r·x_child + p`): the
/// hot loop composes these instead of quaternion isometries.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Frame {
    r: Matrix3<f64>,
    p: Vector3<f64>,
}

impl Frame {
    fn of(iso: &Isometry3<f64>) -> Self {
        Self {
            r: *iso.rotation.to_rotation_matrix().matrix(),
            p: iso.translation.vector,
        }
    }
}

/// Per joint: `pre`, `post` as [`Frame`]s, joint offset θ0, and the body's inertia tensor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct FastJoint {
    pre: Frame,
    post: Frame,
    theta0: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

/// Geometry, inertia and gravity of an arm: the rigid-body algorithms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmModel {
    geometry: Geometry,
    params: ArmParams,
    gravity: Vector3<f64>,
    fast: Vec<FastJoint>,
}

type Vec6 = [f64; MAX_DOF];

impl ArmModel {
    /// Builds the model of `chain` with `params`; the error names the offending parameter.
    pub fn new(chain: &Chain, params: ArmParams) -> Result<Self, ParamError> {
        params.validate(chain.dof())?;
        let gravity = Vector3::from(params.gravity);
        let geometry = Geometry::of(chain);
        let fast = geometry
            .joints
            .iter()
            .zip(&params.bodies)
            .map(|(j, b)| FastJoint {
                pre: Frame::of(&j.pre),
                post: Frame::of(&j.post),
                theta0: j.theta0,
                com: Vector3::from(b.com),
                inertia: b.inertia_matrix(),
            })
            .collect();
        Ok(Self {
            geometry,
            params,
            gravity,
            fast,
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.geometry.joints.len()
    }

    /// Parameters in use.
    pub fn params(&self) -> &ArmParams {
        &self.params
    }

    /// Mechanical stops (joint limits) in joint order.
    pub fn limits(&self) -> Vec<Limits> {
        self.geometry.joints.iter().map(|j| j.limits).collect()
    }

    /// Base-frame pose of every body frame at `q`.
    pub fn body_frames(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let mut t = Isometry3::identity();
        self.geometry
            .joints
            .iter()
            .zip(q)
            .map(|(j, qi)| {
                t = t * j.pre * rot_z(j.theta0 + qi) * j.post;
                t
            })
            .collect()
    }

    /// End-effector pose (must equal `Chain::fk`; tested).
    pub fn end_effector(&self, q: &[f64]) -> Isometry3<f64> {
        let frames = self.body_frames(q);
        frames.last().copied().unwrap_or_else(Isometry3::identity) * self.geometry.tool
    }

    fn kinematics(&self, q: &[f64], out: &mut [BodyKinematics; MAX_DOF]) {
        let (mut r, mut p) = (Matrix3::identity(), Vector3::zeros());
        for (i, (j, qi)) in self.fast.iter().zip(q).enumerate() {
            // Joint frame (before the rotation): its z axis is the joint axis.
            let jr = r * j.pre.r;
            let jp = r * j.pre.p + p;
            let (s, c) = (j.theta0 + qi).sin_cos();
            let (c0, c1) = (jr.column(0).into_owned(), jr.column(1).into_owned());
            let rotated = Matrix3::from_columns(&[
                c0 * c + c1 * s,
                c1 * c - c0 * s,
                jr.column(2).into_owned(),
            ]);
            r = rotated * j.post.r;
            p = rotated * j.post.p + jp;
            out[i] = BodyKinematics {
                axis: jr.column(2).into_owned(),
                origin: jp,
                com: r * j.com + p,
                inertia: r * j.inertia * r.transpose(),
            };
        }
    }

    fn rnea_with(
        &self,
        bk: &[BodyKinematics; MAX_DOF],
        qd: &[f64],
        qdd: &[f64],
        gravity: Vector3<f64>,
        tau: &mut Vec6,
    ) {
        let n = self.dof();
        let zero = Vector3::zeros();
        let mut omega = [zero; MAX_DOF];
        let mut alpha = [zero; MAX_DOF];
        let mut acc_o = [zero; MAX_DOF];
        // Forward: velocities and accelerations; gravity enters as a base acceleration −g.
        let (mut w_prev, mut a_prev, mut ao_prev, mut o_prev) = (zero, zero, -gravity, zero);
        for i in 0..n {
            let b = &bk[i];
            let r = b.origin - o_prev;
            acc_o[i] = ao_prev + a_prev.cross(&r) + w_prev.cross(&w_prev.cross(&r));
            let wz = b.axis * qd[i];
            omega[i] = w_prev + wz;
            alpha[i] = a_prev + b.axis * qdd[i] + w_prev.cross(&wz);
            w_prev = omega[i];
            a_prev = alpha[i];
            ao_prev = acc_o[i];
            o_prev = b.origin;
        }
        // Backward: force and moment (about the joint origin) each body transmits inward.
        let mut f_next = zero;
        let mut n_next = zero;
        let mut o_next = zero;
        for i in (0..n).rev() {
            let b = &bk[i];
            let m = self.params.bodies[i].mass;
            let rc = b.com - b.origin;
            let a_c = acc_o[i] + alpha[i].cross(&rc) + omega[i].cross(&omega[i].cross(&rc));
            let f_body = a_c * m;
            let n_body = b.inertia * alpha[i] + omega[i].cross(&(b.inertia * omega[i]));
            let f = f_body + f_next;
            let moment = n_body + rc.cross(&f_body) + n_next + (o_next - b.origin).cross(&f_next);
            tau[i] = b.axis.dot(&moment);
            f_next = f;
            n_next = moment;
            o_next = b.origin;
        }
    }

    /// Inverse dynamics τ = M(q)q̈ + C(q, q̇)q̇ + g(q) (recursive Newton–Euler).
    pub fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        let mut bk = [BODY_ZERO; MAX_DOF];
        self.kinematics(q, &mut bk);
        let mut tau = [0.0; MAX_DOF];
        self.rnea_with(&bk, qd, qdd, self.gravity, &mut tau);
        tau[..self.dof()].to_vec()
    }

    /// Gravity torques g(q) = rnea(q, 0, 0).
    pub fn gravity_torques(&self, q: &[f64]) -> Vec<f64> {
        let z = [0.0; MAX_DOF];
        self.rnea(q, &z, &z)
    }

    /// Coriolis and centrifugal torques C(q, q̇)·q̇.
    pub fn coriolis_torques(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        let mut bk = [BODY_ZERO; MAX_DOF];
        self.kinematics(q, &mut bk);
        let mut tau = [0.0; MAX_DOF];
        self.rnea_with(&bk, qd, &[0.0; MAX_DOF], Vector3::zeros(), &mut tau);
        tau[..self.dof()].to_vec()
    }

    /// M(q) = Σ_k m_k J_v,kᵀ J_v,k + J_ω,kᵀ I_k J_ω,k with the base-frame Jacobians of each
    /// body's centre of mass (column i of body k ≥ i: z_i × (c_k − o_i) and z_i).
    fn mass_matrix_with(&self, bk: &[BodyKinematics; MAX_DOF], m: &mut [[f64; MAX_DOF]; MAX_DOF]) {
        let n = self.dof();
        for row in m.iter_mut().take(n) {
            row[..n].fill(0.0);
        }
        let mut jv = [Vector3::zeros(); MAX_DOF];
        let mut iz = [Vector3::zeros(); MAX_DOF];
        for k in 0..n {
            let body = &bk[k];
            let mass = self.params.bodies[k].mass;
            for i in 0..=k {
                jv[i] = bk[i].axis.cross(&(body.com - bk[i].origin));
                iz[i] = body.inertia * bk[i].axis;
            }
            for i in 0..=k {
                for j in 0..=i {
                    m[i][j] += mass * jv[i].dot(&jv[j]) + bk[j].axis.dot(&iz[i]);
                }
            }
        }
        for i in 1..n {
            let (upper, lower) = m.split_at_mut(i);
            for (row, v) in upper.iter_mut().zip(&lower[0][..i]) {
                row[i] = *v;
            }
        }
    }

    /// Joint-space mass matrix M(q) (row-major, n×n), column j = rnea(q, 0, e_j) without
    /// gravity.
    pub fn mass_matrix(&self, q: &[f64]) -> Vec<Vec<f64>> {
        let mut bk = [BODY_ZERO; MAX_DOF];
        self.kinematics(q, &mut bk);
        let mut m = [[0.0; MAX_DOF]; MAX_DOF];
        self.mass_matrix_with(&bk, &mut m);
        let n = self.dof();
        m[..n].iter().map(|r| r[..n].to_vec()).collect()
    }

    /// Kinetic energy ½·q̇ᵀM(q)q̇ \[J\].
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let m = self.mass_matrix(q);
        let n = self.dof();
        let mut e = 0.0;
        for i in 0..n {
            for j in 0..n {
                e += qd[i] * m[i][j] * qd[j];
            }
        }
        0.5 * e
    }

    /// Gravitational potential energy −Σ mᵢ·g·cᵢ \[J\] (zero with every centre of mass at the
    /// base origin's height).
    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        let mut bk = [BODY_ZERO; MAX_DOF];
        self.kinematics(q, &mut bk);
        (0..self.dof())
            .map(|i| -self.params.bodies[i].mass * self.gravity.dot(&bk[i].com))
            .sum()
    }

    /// Torque of the mechanical stops on joint `i` (positive pushes towards positive angles)
    /// and the elastic energy stored in the contact: a spring-damper that acts only while
    /// the joint is past a stop and never pulls the joint into it.
    pub fn stop_torque(&self, i: usize, q: f64, qd: f64) -> (f64, f64) {
        let l = self.geometry.joints[i].limits;
        let (k, c) = (self.params.stop_stiffness, self.params.stop_damping);
        if q < l.lower {
            let pen = l.lower - q;
            ((k * pen - c * qd).max(0.0), 0.5 * k * pen * pen)
        } else if q > l.upper {
            let pen = q - l.upper;
            ((-k * pen - c * qd).min(0.0), 0.5 * k * pen * pen)
        } else {
            (0.0, 0.0)
        }
    }

    /// Joint accelerations from the applied torques (spring + interaction), friction and
    /// stops: q̈ = M⁻¹(τ − C q̇ − g − b q̇ + τ_stop). Also returns the friction and the stop
    /// damping power (for the energy bookkeeping).
    fn accelerations(&self, q: &[f64], qd: &[f64], tau_in: &[f64], qdd: &mut Vec6) -> (f64, f64) {
        let n = self.dof();
        let mut bk = [BODY_ZERO; MAX_DOF];
        self.kinematics(q, &mut bk);
        let mut bias = [0.0; MAX_DOF];
        self.rnea_with(&bk, qd, &[0.0; MAX_DOF], self.gravity, &mut bias);
        let mut m = [[0.0; MAX_DOF]; MAX_DOF];
        self.mass_matrix_with(&bk, &mut m);
        let mut rhs = [0.0; MAX_DOF];
        let (mut p_fric, mut p_stop) = (0.0, 0.0);
        for i in 0..n {
            let fr = self.params.friction[i] * qd[i];
            let (ts, _) = self.stop_torque(i, q[i], qd[i]);
            // Stop power dissipated: the contact torque's power minus its elastic part.
            let l = self.geometry.joints[i].limits;
            let k = self.params.stop_stiffness;
            let elastic = if q[i] < l.lower {
                k * (l.lower - q[i])
            } else if q[i] > l.upper {
                -k * (q[i] - l.upper)
            } else {
                0.0
            };
            p_fric += fr * qd[i];
            p_stop += (elastic - ts) * qd[i];
            rhs[i] = tau_in[i] - bias[i] - fr + ts;
        }
        cholesky_solve(&mut m, &mut rhs, n);
        qdd[..n].copy_from_slice(&rhs[..n]);
        (p_fric, p_stop)
    }
}

const BODY_ZERO: BodyKinematics = BodyKinematics {
    axis: Vector3::new(0.0, 0.0, 0.0),
    origin: Vector3::new(0.0, 0.0, 0.0),
    com: Vector3::new(0.0, 0.0, 0.0),
    inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
};

/// Solves `M x = b` in place (`b` becomes `x`) for the symmetric positive-definite top-left
/// n×n block of `m` (overwritten by its Cholesky factor).
fn cholesky_solve(m: &mut [[f64; MAX_DOF]; MAX_DOF], b: &mut Vec6, n: usize) {
    for j in 0..n {
        let d = m[j][j] - m[j][..j].iter().map(|x| x * x).sum::<f64>();
        let d = d.max(f64::MIN_POSITIVE).sqrt();
        m[j][j] = d;
        for i in j + 1..n {
            let dot: f64 = m[i][..j].iter().zip(&m[j][..j]).map(|(a, b)| a * b).sum();
            m[i][j] = (m[i][j] - dot) / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= m[i][k] * b[k];
        }
        b[i] = s / m[i][i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= m[k][i] * b[k];
        }
        b[i] = s / m[i][i];
    }
}

/// Torques applied to the joints during a step (held constant over it).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ArmInputs {
    /// Spring torque on each link [N·m] (README: positive drives the joint forward).
    pub spring_torque: Vec6,
    /// Interaction torque of the patient on each joint [N·m], positive forward.
    pub interaction_torque: Vec6,
}

/// Integrated state and energy accumulators.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ArmState {
    /// Joint angles \[rad\].
    pub q: Vec6,
    /// Joint speeds [rad/s].
    pub qd: Vec6,
    /// ∫ (τ_spring + τ_interaction)·q̇ dt \[J\]: work done on the arm by the inputs.
    pub input_work: f64,
    /// ∫ b·q̇² dt \[J\]: energy lost to viscous friction.
    pub friction_loss: f64,
    /// Energy lost in the stops' dampers \[J\].
    pub stop_loss: f64,
}

/// Energies of the arm at its current state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ArmEnergies {
    /// ½ q̇ᵀ M q̇ \[J\].
    pub kinetic: f64,
    /// Gravitational potential \[J\].
    pub potential: f64,
    /// Elastic energy in the stops \[J\].
    pub stop_elastic: f64,
    /// kinetic + potential + stop_elastic + losses − input work \[J\]: constant for an exact
    /// integration, so its drift measures the integrator.
    pub balance: f64,
}

/// The arm integrated in time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Arm {
    model: ArmModel,
    state: ArmState,
}

impl Arm {
    /// Starts at `q0` with speeds `qd0`.
    pub fn new(model: ArmModel, q0: &[f64], qd0: &[f64]) -> Self {
        let mut state = ArmState::default();
        let n = model.dof();
        state.q[..n].copy_from_slice(&q0[..n]);
        state.qd[..n].copy_from_slice(&qd0[..n]);
        Self { model, state }
    }

    /// The model.
    pub fn model(&self) -> &ArmModel {
        &self.model
    }

    /// The state.
    pub fn state(&self) -> &ArmState {
        &self.state
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    fn derivative(&self, x: &ArmState, inputs: &ArmInputs) -> ArmState {
        let n = self.model.dof();
        let mut tau = [0.0; MAX_DOF];
        for (i, t) in tau.iter_mut().enumerate().take(n) {
            *t = inputs.spring_torque[i] + inputs.interaction_torque[i];
        }
        let mut qdd = [0.0; MAX_DOF];
        let (p_fric, p_stop) = self
            .model
            .accelerations(&x.q[..n], &x.qd[..n], &tau, &mut qdd);
        let mut d = ArmState {
            q: x.qd,
            qd: qdd,
            input_work: 0.0,
            friction_loss: p_fric,
            stop_loss: p_stop,
        };
        d.input_work = (0..n).map(|i| tau[i] * x.qd[i]).sum();
        d
    }

    /// Advances by `h` with fixed RK4 sub-steps of `internal_step` (and one shorter
    /// remainder), inputs held: ten 1 ms steps equal one 10 ms step.
    pub fn step(&mut self, inputs: &ArmInputs, h: f64) {
        if h.is_nan() || h <= 0.0 {
            return;
        }
        let dt = self.model.params.internal_step;
        let full = (h / dt + 1e-9).floor();
        let rest = h - full * dt;
        for _ in 0..full as u64 {
            self.rk4(inputs, dt);
        }
        if rest > 1e-9 * dt {
            self.rk4(inputs, rest);
        }
    }

    fn rk4(&mut self, inputs: &ArmInputs, dt: f64) {
        let x = self.state;
        let k1 = self.derivative(&x, inputs);
        let k2 = self.derivative(&axpy(&x, &k1, 0.5 * dt), inputs);
        let k3 = self.derivative(&axpy(&x, &k2, 0.5 * dt), inputs);
        let k4 = self.derivative(&axpy(&x, &k3, dt), inputs);
        let mut r = x;
        let w = dt / 6.0;
        for i in 0..MAX_DOF {
            r.q[i] += w * (k1.q[i] + 2.0 * k2.q[i] + 2.0 * k3.q[i] + k4.q[i]);
            r.qd[i] += w * (k1.qd[i] + 2.0 * k2.qd[i] + 2.0 * k3.qd[i] + k4.qd[i]);
        }
        r.input_work +=
            w * (k1.input_work + 2.0 * k2.input_work + 2.0 * k3.input_work + k4.input_work);
        r.friction_loss += w
            * (k1.friction_loss
                + 2.0 * k2.friction_loss
                + 2.0 * k3.friction_loss
                + k4.friction_loss);
        r.stop_loss += w * (k1.stop_loss + 2.0 * k2.stop_loss + 2.0 * k3.stop_loss + k4.stop_loss);
        self.state = r;
    }

    /// Energies at the current state.
    pub fn energies(&self) -> ArmEnergies {
        let n = self.dof();
        let q = &self.state.q[..n];
        let qd = &self.state.qd[..n];
        let kinetic = self.model.kinetic_energy(q, qd);
        let potential = self.model.potential_energy(q);
        let stop_elastic = (0..n)
            .map(|i| self.model.stop_torque(i, q[i], qd[i]).1)
            .sum();
        ArmEnergies {
            kinetic,
            potential,
            stop_elastic,
            balance: kinetic
                + potential
                + stop_elastic
                + self.state.friction_loss
                + self.state.stop_loss
                - self.state.input_work,
        }
    }
}

fn axpy(x: &ArmState, d: &ArmState, s: f64) -> ArmState {
    let mut r = *x;
    for i in 0..MAX_DOF {
        r.q[i] += s * d.q[i];
        r.qd[i] += s * d.qd[i];
    }
    r
}

#[cfg(test)]
mod tests;
