//! Joint-space admittance control (thesis §2.1.4, §2.7.5, §3.4).
//!
//! Per joint, the user torque τ moves a virtual mass–damper–spring,
//!
//! ```text
//! X(s)/F(s) = 1 / (J s² + β s + K)          θ_dyn = X,   θ_ctrl = θ_ik + θ_dyn
//! ```
//!
//! discretised **exactly** for a torque held over the communication step (zero-order hold:
//! the matrix exponential of the state-space form, so the filter is stable for any step
//! and any β, K, J ≥ 0). With J = 0 it is the first-order β θ̇ + K θ = τ, also exact.
//!
//! θ_dyn is clamped to ±20° (the thesis's limit) and, further, so that θ_ctrl stays inside
//! the joint's mechanical stops; while clamped the filter's rate is zeroed when it points
//! outward (anti-windup), so θ_dyn leaves the clamp as soon as the torque reverses.
//!
//! The user torque is estimated from the spring: τ_user = τ_structure − K_spring·Δθ with
//! Δθ = θ_gear − θ_link (the Spring FMU's `sensed_deflection`) and τ_structure the torque
//! the spring carries to hold the structure (a constant offset as in the thesis, or the
//! gravity model g(q)). With the README's sign convention a push of the patient in the
//! positive direction makes Δθ negative, so τ_user > 0 for that push.

use serde::{Deserialize, Serialize};

use crate::ParamError;

/// The thesis's ±20° limit of the dynamic contribution (§2.7.5).
pub const THETA_DYN_LIMIT: f64 = 20.0 * std::f64::consts::PI / 180.0;

/// The admittance presets of §3.4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AdmittancePreset {
    /// K = 0, β = 20, 20, 20 N·m·s/rad: the arm stays where the patient leaves it.
    Viscous,
    /// β = 15, 15, 10 N·m·s/rad, K = 10, 15, 16 N·m/rad: it returns to the target.
    ViscousElastic,
}

/// Default virtual inertia [kg·m²]: the thesis gives none (its filters are β and K); a
/// small J keeps the response close to the first-order one (J/β = 10 ms at β = 20).
pub const DEFAULT_INERTIA: f64 = 0.2;

/// Gains of one joint's admittance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdmittanceGains {
    /// Virtual inertia J [kg·m²] (0: first-order filter).
    pub inertia: f64,
    /// Damping β [N·m·s/rad].
    pub damping: f64,
    /// Stiffness K [N·m/rad] (0: viscous).
    pub stiffness: f64,
}

impl AdmittancePreset {
    /// The preset's gains for joint `joint` (0-based; joints past the third reuse the third).
    pub fn gains(self, joint: usize) -> AdmittanceGains {
        let j = joint.min(2);
        let (damping, stiffness) = match self {
            Self::Viscous => (20.0, 0.0),
            Self::ViscousElastic => ([15.0, 15.0, 10.0][j], [10.0, 15.0, 16.0][j]),
        };
        AdmittanceGains {
            inertia: DEFAULT_INERTIA,
            damping,
            stiffness,
        }
    }
}

impl AdmittanceGains {
    /// Checks the gains: finite, ≥ 0, and not all of J, β zero (then X/F = 1/K, a static
    /// map, is allowed only with K > 0).
    pub fn validate(&self, joint: usize) -> Result<(), ParamError> {
        let j = joint + 1;
        for (name, v) in [
            ("inertia", self.inertia),
            ("damping", self.damping),
            ("stiffness", self.stiffness),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ParamError::new(
                    format!("{name}_{j}"),
                    v,
                    "must be finite and >= 0",
                ));
            }
        }
        if self.inertia == 0.0 && self.damping == 0.0 {
            return Err(ParamError::new(
                format!("damping_{j}"),
                self.damping,
                "damping and inertia cannot both be 0 (the filter would have no dynamics)",
            ));
        }
        Ok(())
    }

    /// Time constant with which a viscous-elastic joint returns, β/K \[s\] (J neglected);
    /// infinite for the viscous filter.
    pub fn return_time_constant(&self) -> f64 {
        if self.stiffness > 0.0 {
            self.damping / self.stiffness
        } else {
            f64::INFINITY
        }
    }
}

/// Zero-order-hold discretisation x[k+1] = Φ x[k] + Γ τ[k] of the filter at step h.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Discrete {
    gains: AdmittanceGains,
    h: f64,
    phi: [[f64; 2]; 2],
    gamma: [f64; 2],
}

impl Discrete {
    fn new(g: AdmittanceGains, h: f64) -> Self {
        let (phi, gamma) = if g.inertia > 0.0 {
            // State (θ, ω): θ' = ω, ω' = (τ − βω − Kθ)/J. Augmented exponential
            // exp([[A, B], [0, 0]]·h) = [[Φ, Γ], [0, 1]].
            let a = [
                [0.0, 1.0, 0.0],
                [
                    -g.stiffness / g.inertia,
                    -g.damping / g.inertia,
                    1.0 / g.inertia,
                ],
                [0.0, 0.0, 0.0],
            ];
            let e = expm3(a, h);
            ([[e[0][0], e[0][1]], [e[1][0], e[1][1]]], [e[0][2], e[1][2]])
        } else {
            // First order: β θ' + K θ = τ (ω is reported as θ's rate over the step).
            let rate = g.stiffness / g.damping;
            let decay = (-rate * h).exp();
            // (1 − e^{−rh})/K, written to stay exact as K → 0 (then h/β).
            let gain = if rate * h > 1e-8 {
                (1.0 - decay) / g.stiffness
            } else {
                h / g.damping * (1.0 - 0.5 * rate * h)
            };
            ([[decay, 0.0], [0.0, 0.0]], [gain, 0.0])
        };
        Self {
            gains: g,
            h,
            phi,
            gamma,
        }
    }
}

/// exp(A·h) for a 3×3 matrix: scaling and squaring with an 18-term Taylor series (error at
/// the rounding level for ‖A h‖/2^s ≤ 0.5).
fn expm3(a: [[f64; 3]; 3], h: f64) -> [[f64; 3]; 3] {
    let norm = a
        .iter()
        .map(|r| r.iter().map(|v| (v * h).abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut s = 0;
    while norm / f64::from(1u32 << s.min(30)) > 0.5 && s < 60 {
        s += 1;
    }
    let scale = h / 2f64.powi(s);
    let m = a.map(|r| r.map(|v| v * scale));
    let mul = |x: &[[f64; 3]; 3], y: &[[f64; 3]; 3]| {
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = (0..3).map(|k| x[i][k] * y[k][j]).sum();
            }
        }
        r
    };
    let mut result = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut term = result;
    for k in 1..=18 {
        term = mul(&term, &m).map(|r| r.map(|v| v / k as f64));
        for i in 0..3 {
            for j in 0..3 {
                result[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..s {
        result = mul(&result, &result);
    }
    result
}

/// What one joint's admittance reads each step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AdmittanceInputs {
    /// Target from the inverse kinematics θ_ik \[rad\].
    pub theta_ik: f64,
    /// User torque τ_user [N·m] (see [`user_torque`]).
    pub user_torque: f64,
}

/// One joint's admittance filter with its clamps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Admittance {
    discrete: Discrete,
    /// Lower and upper mechanical stop of the joint [rad].
    stops: (f64, f64),
    /// |θ_dyn| limit [rad].
    dyn_limit: f64,
    theta_dyn: f64,
    rate: f64,
    clamped: bool,
}

/// Outputs of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AdmittanceOutputs {
    /// θ_dyn \[rad\], within ±dyn_limit.
    pub theta_dyn: f64,
    /// θ_ctrl = θ_ik + θ_dyn saturated into the stops \[rad\].
    pub theta_ctrl: f64,
    /// True while θ_dyn or θ_ctrl is held at a limit.
    pub clamped: bool,
}

impl Admittance {
    /// A filter at rest with `gains`, the joint's stops (`lower < upper`) and the θ_dyn
    /// limit (the thesis: [`THETA_DYN_LIMIT`]).
    pub fn new(
        gains: AdmittanceGains,
        stops: (f64, f64),
        dyn_limit: f64,
    ) -> Result<Self, ParamError> {
        gains.validate(0)?;
        if !(stops.0.is_finite() && stops.1.is_finite() && stops.0 < stops.1) {
            return Err(ParamError::new(
                "upper_stop",
                stops.1,
                format!("stops must be finite with lower {} < upper", stops.0),
            ));
        }
        if !(dyn_limit.is_finite() && dyn_limit > 0.0) {
            return Err(ParamError::new(
                "theta_dyn_limit",
                dyn_limit,
                "must be finite and > 0",
            ));
        }
        Ok(Self {
            discrete: Discrete::new(gains, 1e-3),
            stops,
            dyn_limit,
            theta_dyn: 0.0,
            rate: 0.0,
            clamped: false,
        })
    }

    /// Gains in use.
    pub fn gains(&self) -> AdmittanceGains {
        self.discrete.gains
    }

    /// Changes the gains during a run (variable admittance); the state is kept. The
    /// discretisation (a matrix exponential) is recomputed only when a gain differs.
    pub fn set_gains(&mut self, gains: AdmittanceGains) -> Result<(), ParamError> {
        gains.validate(0)?;
        if gains != self.discrete.gains {
            self.discrete = Discrete::new(gains, self.discrete.h);
        }
        Ok(())
    }

    /// θ_dyn \[rad\].
    pub fn theta_dyn(&self) -> f64 {
        self.theta_dyn
    }

    /// Rate of θ_dyn [rad/s].
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// The θ_dyn interval that keeps θ_ctrl inside the stops and |θ_dyn| ≤ limit for this
    /// θ_ik (when θ_ik itself is outside the stops only the ±limit applies; θ_ctrl is then
    /// saturated).
    fn dyn_bounds(&self, theta_ik: f64) -> (f64, f64) {
        let lo = (self.stops.0 - theta_ik).max(-self.dyn_limit);
        let hi = (self.stops.1 - theta_ik).min(self.dyn_limit);
        if lo <= hi {
            (lo, hi)
        } else {
            (-self.dyn_limit, self.dyn_limit)
        }
    }

    /// Outputs for this step's θ_ik (θ_dyn is a state: it does not depend on the torque now).
    pub fn outputs(&self, theta_ik: f64) -> AdmittanceOutputs {
        let (lo, hi) = self.dyn_bounds(theta_ik);
        let theta_dyn = self.theta_dyn.clamp(lo, hi);
        let raw = theta_ik + theta_dyn;
        let theta_ctrl = raw.clamp(self.stops.0, self.stops.1);
        AdmittanceOutputs {
            theta_dyn,
            theta_ctrl,
            clamped: self.clamped || theta_dyn != self.theta_dyn || theta_ctrl != raw,
        }
    }

    /// Advances by `h` with the inputs held (exact ZOH), then clamps with anti-windup.
    pub fn step(&mut self, inputs: &AdmittanceInputs, h: f64) {
        if h.is_nan() || h <= 0.0 {
            return;
        }
        if self.discrete.h != h {
            self.discrete = Discrete::new(self.discrete.gains, h);
        }
        let d = &self.discrete;
        let (x, v) = (self.theta_dyn, self.rate);
        let mut x1 = d.phi[0][0] * x + d.phi[0][1] * v + d.gamma[0] * inputs.user_torque;
        let mut v1 = if d.gains.inertia > 0.0 {
            d.phi[1][0] * x + d.phi[1][1] * v + d.gamma[1] * inputs.user_torque
        } else {
            (x1 - x) / h
        };
        let (lo, hi) = self.dyn_bounds(inputs.theta_ik);
        self.clamped = false;
        if x1 <= lo {
            x1 = lo;
            v1 = v1.max(0.0);
            self.clamped = true;
        } else if x1 >= hi {
            x1 = hi;
            v1 = v1.min(0.0);
            self.clamped = true;
        }
        self.theta_dyn = x1;
        self.rate = v1;
    }
}

/// User-torque estimate τ_user = τ_structure − K_spring·Δθ [N·m] (see the module doc for
/// the sign); `structure_torque` is the constant offset or g(q).
pub fn user_torque(spring_stiffness: f64, sensed_deflection: f64, structure_torque: f64) -> f64 {
    structure_torque - spring_stiffness * sensed_deflection
}
