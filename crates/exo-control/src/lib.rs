//! # exo-control — the exoskeleton's controllers as plain Rust
//!
//! * [`epos4`]: the Maxon EPOS4 drive in Cyclic Synchronous Position mode — cascaded
//!   position/velocity loop with feed-forward, current limit, software position limits,
//!   following-error fault that latches, increments ↔ rad (thesis §2.3.5, §2.6.7);
//! * [`admittance`]: the joint-space admittance X/F = 1/(J s² + β s + K), exact at the
//!   communication step, with the ±20° and mechanical-stop clamps and the user-torque
//!   estimate from the spring (§2.1.4, §2.7.5, §3.4);
//! * [`trajectory`]: CSV exercise paths (linear / monotone cubic, hold at the end) and the
//!   patient's push-and-release torques.
//!
//! No FFI here: the `Drive`, `Admittance`, `Trajectory` and `InteractionTorque` FMUs wrap
//! these types, and the hardware gateway's bench twin uses them directly. SI units inside
//! (rad, rad/s, N·m, A); increments only at the drive's edge.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod admittance;
pub mod epos4;
pub mod trajectory;

pub use admittance::{
    Admittance, AdmittanceGains, AdmittanceInputs, AdmittanceOutputs, AdmittancePreset,
    THETA_DYN_LIMIT, user_torque,
};
pub use epos4::{
    DriveMotor, EC45_INCREMENTS_PER_REV, EC90_INCREMENTS_PER_REV, Epos4, Epos4Inputs, Epos4Outputs,
    Epos4Params, Epos4State, Structure,
};
pub use trajectory::{Interpolation, Path, PathPosition, PushRelease};

/// A parameter outside its allowed range; `name` is the field (and FMU variable) name.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// Field name, e.g. `position_kp` or `damping_2`.
    pub name: String,
    /// The rejected value.
    pub value: f64,
    /// What is allowed.
    pub allowed: String,
}

impl ParamError {
    /// A new error.
    pub fn new(name: impl Into<String>, value: f64, allowed: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            value,
            allowed: allowed.into(),
        }
    }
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
