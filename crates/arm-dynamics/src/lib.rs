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
//! * [`Arm`]: the integrated state with energy bookkeeping, so that a test can check that
//!   stored energy plus dissipated energy minus input work is constant.
//!
//! ## Cost and integration
//!
//! The algorithms work in the joints' own frames (module `recursive`): per evaluation one
//! sine/cosine pair per joint (the RK4 stages shift the substep's by angle addition),
//! Newton–Euler for C(q, q̇)q̇ + g(q), the composite-rigid-body algorithm for M(q) and a
//! solve (by the adjugate for 2 and 3 joints: one division on the stage's critical path
//! instead of one per LDLᵀ pivot), all in fixed-size arrays on the stack — 0.1–0.15 µs for
//! the 3-dof chain. M(q) and C(q, q̇)q̇ + g(q) do not depend on the applied torques, so the
//! evaluation at the state a step reaches serves twice: for the outputs ([`Arm::observe`]:
//! kinetic energy from M, g(q) from the composites' masses and first moments alone) and as
//! the next step's first RK4 stage, which then costs one solve. A 1 ms step is thus three
//! stage evaluations and one at its end, outputs included.
//!
//! The inputs (spring and patient torques) are held over a communication step, so inside
//! it the arm is a slow multibody pendulum with friction: RK4 advances it in base steps of
//! `free_step` (1 ms), each split into substeps only when a joint is in or near stop
//! contact (then at `internal_step`, 0.25 ms, for the stiff contact) or turns fast (more
//! than `max_step_angle` = 0.01 rad per substep); [`Arm::step`] states the rule. In the
//! shipped exercises that is one RK4 step — four evaluations — per 1 ms, against sixteen
//! for the former fixed 0.25 ms RK4: in an exercise-like 10 s run the joint angles stay
//! within 7e-8 rad of a 10 µs reference (the former 2e-10 rad; the encoders resolve
//! 6e-6 rad), and through a violent stop impact the error is no larger than the former's
//! (tests).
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

mod recursive;

use kinematics::{Chain, Convention, Limits};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use recursive::{JointSpace, LocalJoint, RotatingBody};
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
    /// RK4 step in and near stop contact \[s\] (the substep rule of [`Arm::step`]).
    pub internal_step: f64,
    /// Longest RK4 step: the base step while every joint is clear of its stops \[s\].
    pub free_step: f64,
    /// Largest joint rotation per RK4 substep \[rad\]: a faster-turning joint gets more
    /// substeps.
    pub max_step_angle: f64,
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
    /// springs, so the stop dominates); RK4 at 1 ms while the joints are clear of the stops
    /// and turn less than 0.01 rad per step, at 0.25 ms near and in stop contact.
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
            free_step: 1e-3,
            max_step_angle: 0.01,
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
        if !(self.free_step.is_finite() && self.free_step > 0.0 && self.free_step <= 1e-2) {
            return Err(bad(
                "free_step",
                self.free_step,
                "free_step must be in (0, 1e-2] s",
            ));
        }
        if !(self.max_step_angle.is_finite()
            && self.max_step_angle >= 1e-6
            && self.max_step_angle <= 1.0)
        {
            return Err(bad(
                "max_step_angle",
                self.max_step_angle,
                "max_step_angle must be in [1e-6, 1] rad",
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

/// Geometry, inertia and gravity of an arm: the rigid-body algorithms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmModel {
    geometry: Geometry,
    params: ArmParams,
    gravity: Vector3<f64>,
    /// The chain in the joints' own frames (see [`recursive`]).
    local: Vec<LocalJoint>,
    /// End-effector point in the last joint's frame.
    tool_point: Vector3<f64>,
    /// −g in joint 1's frame before its rotation (r₁ᵀ·(−g)).
    neg_g1: Vector3<f64>,
    lower: Vec6,
    upper: Vec6,
}

type Vec6 = [f64; MAX_DOF];

/// Calls `$f::<N>` with the chain's number of joints as the const parameter (validated to
/// be `1..=MAX_DOF` when the model is built).
macro_rules! with_dof {
    ($n:expr, $f:ident::<N>($($arg:expr),* $(,)?)) => {
        match $n {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            _ => $f::<6>($($arg),*),
        }
    };
}

impl ArmModel {
    /// Builds the model of `chain` with `params`; the error names the offending parameter.
    pub fn new(chain: &Chain, params: ArmParams) -> Result<Self, ParamError> {
        params.validate(chain.dof())?;
        let gravity = Vector3::from(params.gravity);
        let geometry = Geometry::of(chain);
        let n = geometry.joints.len();
        let mut local = Vec::with_capacity(n);
        // T_1 = pre_1; T_i = post_{i−1}·pre_i: the joint frames after their rotations are
        // linked by one constant transform and the rotation about the new z.
        let mut carry = Isometry3::identity();
        for (j, b) in geometry.joints.iter().zip(&params.bodies) {
            let t = carry * j.pre;
            let post_r = *j.post.rotation.to_rotation_matrix().matrix();
            let com = post_r * Vector3::from(b.com) + j.post.translation.vector;
            let inertia_c = post_r * b.inertia_matrix() * post_r.transpose();
            let inertia_o = inertia_c
                + (Matrix3::from_diagonal_element(com.norm_squared()) - com * com.transpose())
                    * b.mass;
            let (r, p) = (
                *t.rotation.to_rotation_matrix().matrix(),
                t.translation.vector,
            );
            let h = com * b.mass;
            local.push(LocalJoint {
                r,
                p,
                theta0: j.theta0,
                mass: b.mass,
                h,
                inertia_o,
                in_parent: RotatingBody::new(&r, &p, b.mass, &h, &inertia_o),
            });
            carry = j.post;
        }
        let tool_point = (carry * geometry.tool).translation.vector;
        let neg_g1 = local[0].r.tr_mul(&-gravity);
        let (mut lower, mut upper) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        for (i, j) in geometry.joints.iter().enumerate() {
            lower[i] = j.limits.lower;
            upper[i] = j.limits.upper;
        }
        let model = Self {
            geometry,
            params,
            gravity,
            local,
            tool_point,
            neg_g1,
            lower,
            upper,
        };
        model.check_mass_matrix()?;
        Ok(model)
    }

    /// Refuses mass properties whose mass matrix is singular, so a joint that moves no
    /// inertia (e.g. a massless, inertia-free last body) is named at initialization instead
    /// of surfacing later as a non-finite state. Checked by the pivots of an LDLᵀ
    /// factorisation at the stops, their midpoints and the zero configuration: the outboard
    /// inertia about a joint axis that vanishes somewhere in that range vanishes at one of
    /// these for the chains here, whose axes make the pivots depend on q only smoothly.
    fn check_mass_matrix(&self) -> Result<(), ParamError> {
        let n = self.dof();
        let configurations = [
            vec![0.0; n],
            self.lower[..n].to_vec(),
            self.upper[..n].to_vec(),
            (0..n)
                .map(|i| 0.5 * (self.lower[i] + self.upper[i]))
                .collect(),
        ];
        for q in &configurations {
            let m = self.mass_matrix(q);
            let scale: f64 = (0..n)
                .map(|i| m[i][i].abs())
                .sum::<f64>()
                .max(f64::MIN_POSITIVE);
            // LDLᵀ without pivoting; `l` holds the unit lower factor, `d` the pivots.
            let mut l = vec![vec![0.0; n]; n];
            let mut d = vec![0.0; n];
            for j in 0..n {
                d[j] = m[j][j] - (0..j).map(|k| l[j][k] * l[j][k] * d[k]).sum::<f64>();
                if d[j].is_nan() || d[j] <= 1e-12 * scale {
                    return Err(bad(
                        format!("mass_{}", j + 1),
                        self.params.bodies[j].mass,
                        format!(
                            "joint {} moves no inertia at q = {q:.3?} rad (mass matrix pivot {:.3e}): body {} or one outboard of it needs a mass or an inertia that turns about the joint axis",
                            j + 1,
                            d[j],
                            j + 1
                        ),
                    ));
                }
                for i in j + 1..n {
                    l[i][j] =
                        (m[i][j] - (0..j).map(|k| l[i][k] * l[j][k] * d[k]).sum::<f64>()) / d[j];
                }
            }
        }
        Ok(())
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.local.len()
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

    /// End-effector position in the base frame, without building the frames.
    pub fn end_effector_position(&self, q: &[f64]) -> [f64; 3] {
        fn run<const N: usize>(m: &ArmModel, q: &[f64]) -> [f64; 3] {
            let rot = m.rotations::<N>(q);
            recursive::point_to_base::<N>(&m.local, &rot, &m.tool_point).into()
        }
        with_dof!(self.dof(), run::<N>(self, q))
    }

    /// Inverse dynamics τ = M(q)q̈ + C(q, q̇)q̇ + g(q) (recursive Newton–Euler).
    pub fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        self.rnea_gravity(q, qd, qdd, self.gravity)
    }

    fn rnea_gravity(&self, q: &[f64], qd: &[f64], qdd: &[f64], g: Vector3<f64>) -> Vec<f64> {
        fn run<const N: usize>(
            m: &ArmModel,
            q: &[f64],
            qd: &[f64],
            qdd: &[f64],
            g: &Vector3<f64>,
        ) -> Vec<f64> {
            let rot = m.rotations::<N>(q);
            recursive::rnea::<N>(&m.local, &rot, qd, qdd, g).to_vec()
        }
        with_dof!(self.dof(), run::<N>(self, q, qd, qdd, &g))
    }

    /// Gravity torques g(q) = rnea(q, 0, 0).
    pub fn gravity_torques(&self, q: &[f64]) -> Vec<f64> {
        let z = [0.0; MAX_DOF];
        self.rnea(q, &z, &z)
    }

    /// g(q) written to `out[..dof]` without allocating: from the composite bodies' masses
    /// and first moments alone (no velocities, no inertias), for a controller that needs the
    /// gravity model every step (the Admittance FMU's structure compensation). Equals
    /// [`ArmModel::gravity_torques`] to rounding (tested).
    pub fn gravity_torques_into(&self, q: &[f64], out: &mut [f64]) {
        fn run<const N: usize>(m: &ArmModel, q: &[f64], out: &mut [f64]) {
            let cs = recursive::joint_trig::<N>(&m.local, q);
            let rot = recursive::rotations::<N>(&m.local, &cs);
            let moments = recursive::mass_moments::<N>(&m.local, &cs, &rot);
            let (g, _) =
                recursive::gravity_and_potential::<N>(&m.local, &rot, &moments, &m.gravity);
            out[..N].copy_from_slice(&g);
        }
        with_dof!(self.dof(), run::<N>(self, q, out))
    }

    /// Coriolis and centrifugal torques C(q, q̇)·q̇.
    pub fn coriolis_torques(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        self.rnea_gravity(q, qd, &[0.0; MAX_DOF], Vector3::zeros())
    }

    /// Joint-space mass matrix M(q) (row-major, n×n), by the composite-rigid-body
    /// algorithm.
    pub fn mass_matrix(&self, q: &[f64]) -> Vec<Vec<f64>> {
        fn run<const N: usize>(m: &ArmModel, q: &[f64]) -> Vec<Vec<f64>> {
            let rot = m.rotations::<N>(q);
            let comp = recursive::composites::<N>(&m.local, &rot);
            let mm = recursive::mass_matrix::<N>(&m.local, &rot, &comp);
            mm.iter().map(|r| r.to_vec()).collect()
        }
        with_dof!(self.dof(), run::<N>(self, q))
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
        self.observe(q, &[0.0; MAX_DOF]).potential
    }

    /// Everything an observer of the arm reads at `(q, q̇)`: g(q), the stop torques, the
    /// end-effector position and the energies (what [`Arm::observe`] returns for its state).
    pub fn observe(&self, q: &[f64], qd: &[f64]) -> ArmObservation {
        fn run<const N: usize>(m: &ArmModel, q: &[f64], qd: &[f64]) -> ArmObservation {
            let x = Stage::<N>::at(q, qd);
            let (cs, js) = m.joint_space_at(&x);
            m.observe_from(&x, &cs, &js)
        }
        with_dof!(self.dof(), run::<N>(self, q, qd))
    }

    /// The joints' cosines and sines and the joint-space dynamics at `x`.
    #[inline(always)]
    fn joint_space_at<const N: usize>(&self, x: &Stage<N>) -> ([(f64, f64); N], JointSpace<N>) {
        let cs = recursive::joint_trig::<N>(&self.local, &x.q);
        let js = recursive::joint_space::<N>(&self.local, &self.neg_g1, &cs, &x.qd);
        (cs, js)
    }

    /// The observation at `x` from its trigonometry and joint-space dynamics (computed by
    /// the integrator at the end of a step): the kinetic energy from M(q), g(q) and the
    /// potential from the composites' masses and first moments, the end effector from the
    /// joint rotations.
    // The joint index addresses several parallel per-joint arrays.
    #[allow(clippy::needless_range_loop)]
    fn observe_from<const N: usize>(
        &self,
        x: &Stage<N>,
        cs: &[(f64, f64); N],
        js: &JointSpace<N>,
    ) -> ArmObservation {
        let rot = recursive::rotations::<N>(&self.local, cs);
        let moments = recursive::mass_moments::<N>(&self.local, cs, &rot);
        self.observe_with(x, js, &rot, &moments)
    }

    /// [`ArmModel::observe_from`] with the joint rotations and composite mass moments given
    /// (the end of a step has them from its joint-space pass).
    // The joint index addresses several parallel per-joint arrays.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn observe_with<const N: usize>(
        &self,
        x: &Stage<N>,
        js: &JointSpace<N>,
        rot: &[Matrix3<f64>; N],
        moments: &[recursive::MassMoment; N],
    ) -> ArmObservation {
        let (g, potential) =
            recursive::gravity_and_potential::<N>(&self.local, rot, moments, &self.gravity);
        let ee = recursive::point_to_base::<N>(&self.local, rot, &self.tool_point);
        let mut o = ArmObservation {
            potential,
            end_effector: ee.into(),
            ..ArmObservation::default()
        };
        let mut ke = 0.0;
        for i in 0..N {
            let mut row = 0.0;
            for k in 0..N {
                row += js.mass[i][k] * x.qd[k];
            }
            ke += x.qd[i] * row;
            o.gravity_torque[i] = g[i];
            let (t, e) = self.stop_torque(i, x.q[i], x.qd[i]);
            o.stop_torque[i] = t;
            o.stop_elastic += e;
        }
        o.kinetic = 0.5 * ke;
        o
    }

    /// Torque of the mechanical stops on joint `i` (positive pushes towards positive angles)
    /// and the elastic energy stored in the contact: a spring-damper that acts only while
    /// the joint is past a stop and never pulls the joint into it.
    pub fn stop_torque(&self, i: usize, q: f64, qd: f64) -> (f64, f64) {
        let (t, _, e) = self.stop_contact(i, q, qd);
        (t, e)
    }

    /// The joints' rotations at `q`.
    fn rotations<const N: usize>(&self, q: &[f64]) -> [Matrix3<f64>; N] {
        let cs = recursive::joint_trig::<N>(&self.local, q);
        recursive::rotations::<N>(&self.local, &cs)
    }

    /// Stop torque, its elastic part and the stored elastic energy of joint `i`.
    #[inline(always)]
    fn stop_contact(&self, i: usize, q: f64, qd: f64) -> (f64, f64, f64) {
        let (k, c) = (self.params.stop_stiffness, self.params.stop_damping);
        if q < self.lower[i] {
            let pen = self.lower[i] - q;
            ((k * pen - c * qd).max(0.0), k * pen, 0.5 * k * pen * pen)
        } else if q > self.upper[i] {
            let pen = q - self.upper[i];
            ((-k * pen - c * qd).min(0.0), -k * pen, 0.5 * k * pen * pen)
        } else {
            (0.0, 0.0, 0.0)
        }
    }

    /// Time derivative of the integrated state: q̈ = M⁻¹(τ − C q̇ − g − b q̇ + τ_stop) and the
    /// powers of the inputs, the friction and the stops' dampers (for the energy
    /// bookkeeping).
    /// `cs` holds cos and sin of θ0 + q for each joint.
    #[inline(always)]
    fn derivative<const N: usize>(
        &self,
        x: &Stage<N>,
        cs: &[(f64, f64); N],
        tau_in: &[f64; N],
    ) -> Stage<N> {
        let js = recursive::joint_space::<N>(&self.local, &self.neg_g1, cs, &x.qd);
        self.derivative_from(x, &js, tau_in)
    }

    /// [`ArmModel::derivative`] from the joint-space dynamics at `x`, computed before.
    #[inline(always)]
    fn derivative_from<const N: usize>(
        &self,
        x: &Stage<N>,
        js: &JointSpace<N>,
        tau_in: &[f64; N],
    ) -> Stage<N> {
        let mut tau = [0.0; N];
        let mut d = Stage {
            q: x.qd,
            qd: [0.0; N],
            input_work: 0.0,
            friction_loss: 0.0,
            stop_loss: 0.0,
        };
        for i in 0..N {
            let v = x.qd[i];
            let fr = self.params.friction[i] * v;
            let (ts, elastic, _) = self.stop_contact(i, x.q[i], v);
            d.input_work += tau_in[i] * v;
            d.friction_loss += fr * v;
            // The contact torque's power minus its elastic part is what its damper takes.
            d.stop_loss += (elastic - ts) * v;
            tau[i] = tau_in[i] - fr + ts;
        }
        d.qd = js.accelerations(&tau);
        d
    }

    /// How many RK4 substeps a base step of `hb` from `x` (with derivative `dx`) takes:
    /// the substep rule documented at [`Arm::step`].
    fn substeps<const N: usize>(&self, x: &Stage<N>, dx: &Stage<N>, hb: f64) -> u32 {
        let p = &self.params;
        let stops = p.stop_stiffness > 0.0 || p.stop_damping > 0.0;
        let mut travel: f64 = 0.0;
        let mut near = false;
        for i in 0..N {
            let t = x.qd[i].abs() * hb + 0.5 * dx.qd[i].abs() * hb * hb;
            travel = travel.max(t);
            let clearance = (x.q[i] - self.lower[i]).min(self.upper[i] - x.q[i]);
            near |= stops && clearance <= 2.0 * t;
        }
        let mut n = (travel / p.max_step_angle).ceil().max(1.0);
        if near {
            n = n.max((hb / p.internal_step * (1.0 - 1e-9)).ceil());
        }
        n.min(f64::from(MAX_SUBSTEPS)) as u32
    }
}

/// Joint speeds below this \[rad/s\] are zero (see [`Arm::step`]).
pub const TINY_SPEED: f64 = 1e-100;

/// Most RK4 substeps in one base step (a guard for states far outside the model's range;
/// the FMU reports a non-finite state as an error).
pub const MAX_SUBSTEPS: u32 = 10_000;

/// What [`ArmModel::observe`] returns: the outputs of the ArmDynamics FMU.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmObservation {
    /// g(q) [N·m].
    pub gravity_torque: Vec6,
    /// Stop torque per joint [N·m].
    pub stop_torque: Vec6,
    /// End-effector position, base frame \[m\].
    pub end_effector: [f64; 3],
    /// ½ q̇ᵀ M q̇ \[J\].
    pub kinetic: f64,
    /// Gravitational potential \[J\].
    pub potential: f64,
    /// Elastic energy in the stops \[J\].
    pub stop_elastic: f64,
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

/// The integrated state of an `N`-joint arm (or its time derivative) on the stack.
#[derive(Clone, Copy)]
struct Stage<const N: usize> {
    q: [f64; N],
    qd: [f64; N],
    input_work: f64,
    friction_loss: f64,
    stop_loss: f64,
}

impl<const N: usize> Stage<N> {
    /// The joint state `(q, q̇)` with zero accumulators.
    fn at(q: &[f64], qd: &[f64]) -> Self {
        let mut x = Self {
            q: [0.0; N],
            qd: [0.0; N],
            input_work: 0.0,
            friction_loss: 0.0,
            stop_loss: 0.0,
        };
        x.q.copy_from_slice(&q[..N]);
        x.qd.copy_from_slice(&qd[..N]);
        x
    }

    fn of(s: &ArmState) -> Self {
        let mut x = Self {
            q: [0.0; N],
            qd: [0.0; N],
            input_work: s.input_work,
            friction_loss: s.friction_loss,
            stop_loss: s.stop_loss,
        };
        x.q.copy_from_slice(&s.q[..N]);
        x.qd.copy_from_slice(&s.qd[..N]);
        x
    }

    fn store(&self, s: &mut ArmState) {
        s.q[..N].copy_from_slice(&self.q);
        s.qd[..N].copy_from_slice(&self.qd);
        s.input_work = self.input_work;
        s.friction_loss = self.friction_loss;
        s.stop_loss = self.stop_loss;
    }

    /// `self + s·d` in the joint state (the accumulators are not needed by the stages).
    #[inline(always)]
    fn advanced(&self, d: &Self, s: f64) -> Self {
        let mut r = *self;
        for i in 0..N {
            r.q[i] += s * d.q[i];
            r.qd[i] += s * d.qd[i];
        }
        r
    }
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
    /// What the state reached by the last step gave; not part of the state (rebuilt when
    /// missing: not serialized, ignored by `==`).
    #[serde(skip)]
    end: EndOfStep,
}

/// The joints' cosines and sines, M(q) and the bias torques at the state the last
/// [`Arm::step`] reached, computed once there: [`Arm::observe`] reads the outputs from them
/// and the next step's first RK4 stage needs only its torques and one LDLᵀ solve (M and the
/// bias do not depend on the inputs). Valid only while the arm's `(q, q̇)` are bit for bit
/// the ones it was computed at, so a result never depends on whether it was used.
#[derive(Debug, Clone, Copy, Default)]
struct EndOfStep {
    valid: bool,
    q: Vec6,
    qd: Vec6,
    cs: [(f64, f64); MAX_DOF],
    mass: [[f64; MAX_DOF]; MAX_DOF],
    bias: Vec6,
    /// The outputs at that state, from the same pass (its frames and composites).
    observation: ArmObservation,
}

/// A cache of what the state determines: equal whenever the states are.
impl PartialEq for EndOfStep {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl EndOfStep {
    fn same(a: &[f64], b: &[f64]) -> bool {
        a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    /// The cached values for `x`, if they were computed at `x`.
    #[inline(always)]
    fn get<const N: usize>(&self, x: &Stage<N>) -> Option<([(f64, f64); N], JointSpace<N>)> {
        if !(self.valid && Self::same(&self.q[..N], &x.q) && Self::same(&self.qd[..N], &x.qd)) {
            return None;
        }
        let cs = std::array::from_fn(|i| self.cs[i]);
        let js = JointSpace {
            mass: std::array::from_fn(|i| std::array::from_fn(|k| self.mass[i][k])),
            bias: std::array::from_fn(|i| self.bias[i]),
        };
        Some((cs, js))
    }

    /// The cached observation, if it was computed at `x`.
    #[inline(always)]
    fn observation<const N: usize>(&self, x: &Stage<N>) -> Option<ArmObservation> {
        (self.valid && Self::same(&self.q[..N], &x.q) && Self::same(&self.qd[..N], &x.qd))
            .then_some(self.observation)
    }

    /// Keeps what the step computed at `x`, written in place (only the chain's `N` joints;
    /// entries beyond them are never read).
    #[inline(always)]
    fn set<const N: usize>(
        &mut self,
        x: &Stage<N>,
        cs: &[(f64, f64); N],
        js: &JointSpace<N>,
        observation: ArmObservation,
    ) {
        self.valid = true;
        self.observation = observation;
        self.q[..N].copy_from_slice(&x.q);
        self.qd[..N].copy_from_slice(&x.qd);
        self.cs[..N].copy_from_slice(cs);
        for i in 0..N {
            self.mass[i][..N].copy_from_slice(&js.mass[i]);
        }
        self.bias[..N].copy_from_slice(&js.bias);
    }
}

impl Arm {
    /// Starts at `q0` with speeds `qd0`.
    pub fn new(model: ArmModel, q0: &[f64], qd0: &[f64]) -> Self {
        let mut state = ArmState::default();
        let n = model.dof();
        state.q[..n].copy_from_slice(&q0[..n]);
        state.qd[..n].copy_from_slice(&qd0[..n]);
        Self {
            model,
            state,
            end: EndOfStep::default(),
        }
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

    /// Advances by `h`, inputs held: base steps of `free_step` (and one shorter remainder),
    /// each integrated by RK4 in `n` equal substeps, where `n` is the largest of
    ///
    /// * 1;
    /// * `ceil(travel / max_step_angle)`, with `travel` = max over the joints of
    ///   |q̇|·hb + ½|q̈|·hb², how far a joint turns in the base step `hb` (the shipped
    ///   exercises' joints turn by less than 0.002 rad per ms, so this is 1 there; a fast
    ///   free swing gets more);
    /// * `ceil(hb / internal_step)` when a joint is in stop contact or its clearance to a
    ///   stop is at most twice its `travel` (it may reach the stop within the step): the
    ///   stiff damped contact is integrated at `internal_step`, as by the former integrator;
    ///
    /// and at most [`MAX_SUBSTEPS`]. The rule looks only at the state at the start of each
    /// base step, so ten 1 ms steps equal one 10 ms step. Speeds below [`TINY_SPEED`] are
    /// zero after the step.
    pub fn step(&mut self, inputs: &ArmInputs, h: f64) {
        if h.is_nan() || h <= 0.0 {
            return;
        }
        with_dof!(self.dof(), step_n::<N>(self, inputs, h));
    }

    /// Energies at the current state.
    pub fn energies(&self) -> ArmEnergies {
        let o = self.observe();
        self.energies_of(&o)
    }

    /// The observation ([`ArmModel::observe`]) at the current state; after a step from the
    /// dynamics the step computed at its end.
    pub fn observe(&self) -> ArmObservation {
        fn run<const N: usize>(arm: &Arm) -> ArmObservation {
            let x = Stage::<N>::of(&arm.state);
            arm.end.observation(&x).unwrap_or_else(|| {
                let (cs, js) = arm.model.joint_space_at(&x);
                arm.model.observe_from(&x, &cs, &js)
            })
        }
        with_dof!(self.dof(), run::<N>(self))
    }

    /// The energies of an observation of the current state.
    pub fn energies_of(&self, o: &ArmObservation) -> ArmEnergies {
        let s = &self.state;
        ArmEnergies {
            kinetic: o.kinetic,
            potential: o.potential,
            stop_elastic: o.stop_elastic,
            balance: o.kinetic + o.potential + o.stop_elastic + s.friction_loss + s.stop_loss
                - s.input_work,
        }
    }
}

fn step_n<const N: usize>(arm: &mut Arm, inputs: &ArmInputs, h: f64) {
    let mut tau = [0.0; N];
    for (i, t) in tau.iter_mut().enumerate() {
        *t = inputs.spring_torque[i] + inputs.interaction_torque[i];
    }
    let base = arm.model.params.free_step;
    let full = (h / base + 1e-9).floor();
    let rest = h - full * base;
    let mut x = Stage::<N>::of(&arm.state);
    let mut start = arm.end.get(&x);
    for _ in 0..full as u64 {
        base_step(&arm.model, &mut x, &tau, base, start.take());
    }
    if rest > 1e-9 * base {
        base_step(&arm.model, &mut x, &tau, rest, start.take());
    }
    // A joint coming to rest under friction approaches zero speed exponentially; below
    // 1e-100 rad/s (physically zero) the speed is set to zero before its products reach the
    // subnormal range, where the arithmetic is some hundred times slower.
    for v in &mut x.qd {
        if v.abs() < TINY_SPEED {
            *v = 0.0;
        }
    }
    x.store(&mut arm.state);
    // The next step's first stage and the outputs at the state reached, from one pass.
    let m = &arm.model;
    let cs = recursive::joint_trig::<N>(&m.local, &x.q);
    let (js, frames) = recursive::joint_space_with_frames::<N>(&m.local, &m.neg_g1, &cs, &x.qd);
    let (rot, moments) = frames.completed(&m.local, &cs);
    let observation = m.observe_with(&x, &js, &rot, &moments);
    arm.end.set(&x, &cs, &js, observation);
}

/// One base step: the derivative at its start decides the substeps and is the first RK4
/// stage of the first substep. Each substep takes one `sin_cos` per joint; its stages'
/// angles are offsets from the substep's start ([`recursive::shifted_trig`]). `start`: the
/// trigonometry and joint-space dynamics at `x` when the previous step left them.
fn base_step<const N: usize>(
    model: &ArmModel,
    x: &mut Stage<N>,
    tau: &[f64; N],
    hb: f64,
    start: Option<([(f64, f64); N], JointSpace<N>)>,
) {
    let (mut cs, js) = start.unwrap_or_else(|| model.joint_space_at(x));
    let mut k1 = model.derivative_from(x, &js, tau);
    let n = model.substeps(x, &k1, hb);
    let dt = hb / f64::from(n);
    let stage = |x: &Stage<N>, cs: &[(f64, f64); N], k: &Stage<N>, s: f64| {
        let y = x.advanced(k, s);
        let delta: [f64; N] = std::array::from_fn(|i| s * k.q[i]);
        model.derivative(&y, &recursive::shifted_trig::<N>(cs, &delta), tau)
    };
    for s in 0..n {
        if s > 0 {
            cs = recursive::joint_trig::<N>(&model.local, &x.q);
            k1 = model.derivative(x, &cs, tau);
        }
        let k2 = stage(x, &cs, &k1, 0.5 * dt);
        let k3 = stage(x, &cs, &k2, 0.5 * dt);
        let k4 = stage(x, &cs, &k3, dt);
        let w = dt / 6.0;
        for i in 0..N {
            x.q[i] += w * (k1.q[i] + 2.0 * k2.q[i] + 2.0 * k3.q[i] + k4.q[i]);
            x.qd[i] += w * (k1.qd[i] + 2.0 * k2.qd[i] + 2.0 * k3.qd[i] + k4.qd[i]);
        }
        x.input_work +=
            w * (k1.input_work + 2.0 * k2.input_work + 2.0 * k3.input_work + k4.input_work);
        x.friction_loss += w
            * (k1.friction_loss
                + 2.0 * k2.friction_loss
                + 2.0 * k3.friction_loss
                + k4.friction_loss);
        x.stop_loss += w * (k1.stop_loss + 2.0 * k2.stop_loss + 2.0 * k3.stop_loss + k4.stop_loss);
    }
}

#[cfg(test)]
mod tests;
