//! # sea-physics — drivetrain physics of the SEA exoskeleton bench
//!
//! Plain-Rust models of the series-elastic actuator (SEA) described in the thesis
//! (§2.3, §2.5, §3.1): a Maxon flat BLDC driven in current mode by an ESCON 70/10
//! ([`motor`]), the CSD-17-2A-100 harmonic drive ([`harmonic_drive`]), the torsional
//! compliant element with its AksIM-2 torque sensing ([`spring`], [`encoder`]), the
//! loads used on the bench ([`load`]), the stimuli ([`signals`]) and the coupled bench
//! as a co-simulation master would run it ([`drivetrain`]).
//!
//! Everything inside is SI: rad, rad/s, N·m, A, V, kg·m², J, W, s.
//!
//! ## Component shape
//!
//! Every component has a `XxxParams` struct (public fields, `Default` = the thesis's
//! default preset, serde), `validate()` returning a [`ParamError`] that names the
//! offending field by its snake_case name, a state struct, typed inputs and outputs,
//! and a component with `new(params)`, `step(&mut self, &inputs, h)` and
//! `outputs(&self, &inputs)`. `step` advances by the communication step `h` with the
//! inputs held constant over `h` (zero-order hold, as an FMI master does): the load with a
//! fixed internal RK4 step (`params.internal_step`), so ten steps of 1 ms and one step of
//! 10 ms give the same state up to floating-point rounding; the motor exactly where it is
//! linear over the step and with RK4 only where it is not (see [`motor::Motor::step`]), so
//! step sizes agree to rounding where it is linear and to the RK4's error elsewhere; the
//! spring's hysteresis in closed form.
//!
//! ## Coupling convention (the README copies this)
//!
//! Sign convention: a positive angle/speed is the direction the motor drives with a
//! positive current. A torque passed *into* a component as a "load" input is the torque
//! its neighbour exerts back on it, positive when it acts **against** positive rotation.
//!
//! | component | inputs | outputs | feedthrough |
//! |---|---|---|---|
//! | `Motor` | current command \[A\], shaft load torque \[N·m\] | shaft angle/speed, currents, torque, voltage, energies | voltage & acceleration depend on the current inputs |
//! | `HarmonicDrive` | motor angle/speed, output torque (= spring torque) | output angle θ/N, speed ω/N, shaft torque, power loss | yes (pure function) |
//! | `Spring` | gear-side angle/speed, load-side angle/speed | torque K·Δθ + c·Δθ̇ + hysteresis, Δθ, sensed Δθ and torque | yes |
//! | `Load` | spring torque | load angle, speed, acceleration | acceleration only |
//!
//! The spring torque `τ_s = K(θ_gear − θ_load) + …` acts on the gear output as a load
//! (positive τ_s opposes positive gear rotation) and drives the load forward. The
//! harmonic drive turns it into the motor's shaft load torque. There is no algebraic
//! loop: the chain Motor → HarmonicDrive → Spring → Load is cut at the motor (state
//! angle/speed) and at the load (state angle/speed). [`drivetrain::Drivetrain`] steps it
//! exactly as a Gauss–Seidel master: motor first with the shaft torque of the previous
//! exchange, then gear and spring from the new motor angle, then the load with the new
//! spring torque, then the gear's shaft torque for the next step.
//!
//! The one-step exchange delay (zero-order hold of a torque that depends on a state)
//! acts as a *negative* damping of about `c_neg ≈ h·K/2` across the spring (see
//! [`drivetrain`]); the default spring damping and the friction regularisation speeds
//! are chosen so that the chain is stable at h = 1 ms for all three actuators.

pub mod drivetrain;
pub mod encoder;
pub mod harmonic_drive;
pub mod load;
pub mod motor;
pub mod signals;
pub mod spring;

mod integrate;
mod linear;

pub use drivetrain::{Drivetrain, DrivetrainOutputs, DrivetrainParams};
pub use encoder::{AksimEncoder, EncoderMounting, wrap_to_pi};
pub use harmonic_drive::{
    HarmonicDrive, HarmonicDriveInputs, HarmonicDriveOutputs, HarmonicDriveParams,
};
pub use load::{Load, LoadInputs, LoadMode, LoadOutputs, LoadParams, LoadState};
pub use motor::{Motor, MotorInputs, MotorOutputs, MotorParams, MotorPreset, MotorState, StepKind};
pub use signals::{Chirp, ChirpSweep, Constant, RampedSteps, Sine, Step, Stimulus};
pub use spring::{Spring, SpringInputs, SpringOutputs, SpringParams, SpringPreset, SpringState};

use std::fmt;

/// A parameter outside its physically meaningful range.
///
/// `name` is the snake_case field name of the parameter struct, which is also the
/// FMU variable name, so a master can point the user at the exact variable.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// snake_case field name (= FMU variable name).
    pub name: &'static str,
    /// The rejected value (for booleans/enums/tables: the offending number).
    pub value: f64,
    /// Human-readable allowed range, e.g. `"stiffness must be > 0"`.
    pub allowed: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid parameter {} = {}: {}",
            self.name, self.value, self.allowed
        )
    }
}

impl std::error::Error for ParamError {}

/// Checks `value > 0` and finite.
pub(crate) fn require_positive(name: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            allowed: format!("{name} must be finite and > 0"),
        })
    }
}

/// Checks `value >= 0` and finite.
pub(crate) fn require_non_negative(name: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            allowed: format!("{name} must be finite and >= 0"),
        })
    }
}

/// Checks `lo <= value <= hi`.
pub(crate) fn require_in_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
) -> Result<(), ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            allowed: format!("{name} must be in [{lo}, {hi}]"),
        })
    }
}

/// Checks the internal RK4 step: positive and not absurdly large for this bench
/// (the fastest time constant of interest is the EC45 current loop, ~6 ms; above
/// 1 ms RK4 would no longer resolve the friction regularisation).
pub(crate) fn require_internal_step(value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 && value <= 1e-3 {
        Ok(())
    } else {
        Err(ParamError {
            name: "internal_step",
            value,
            allowed: "internal_step must be in (0, 1e-3] s".to_string(),
        })
    }
}

/// The ranges outside which an input of a drivetrain component is not this bench but a unit
/// or wiring error. The FMUs declare them as `min`/`max` of their inputs and refuse values
/// beyond them when set, before they can overflow an energy or a power to infinity.
pub mod input_limits {
    /// Unwrapped angles \[rad\]: 1e9 rad is over four years of the EC 45 turning at its
    /// no-load speed.
    pub const ANGLE: f64 = 1e9;
    /// Speeds \[rad/s\]: 1e4 rad/s ≈ 95 000 rpm, 16× the EC 45's no-load speed.
    pub const SPEED: f64 = 1e4;
    /// Torques \[N·m\]: 1e4 N·m, two orders of magnitude above anything the harmonic drive,
    /// the springs or the loads of the bench can carry.
    pub const TORQUE: f64 = 1e4;
}

/// The most internal steps one communication step may take: 1e6 (100 s at the default
/// 0.1 ms step, ~0.6 s of CPU for the motor). A larger communication step is a mistake of
/// the caller (the drivetrain's dynamics are in milliseconds) or a corrupted parameter;
/// an FMU refuses it with [`check_substeps`]'s message instead of running for hours.
pub const MAX_SUBSTEPS_PER_STEP: f64 = 1e6;

/// Checks that advancing by `h` with `internal_step` stays within
/// [`MAX_SUBSTEPS_PER_STEP`]; the error says how many steps it would take and what to do.
pub fn check_substeps(h: f64, internal_step: f64) -> Result<(), String> {
    let n = h / internal_step;
    if n.is_finite() && n <= MAX_SUBSTEPS_PER_STEP {
        Ok(())
    } else {
        Err(format!(
            "a communication step of {h} s needs {n:.3e} internal steps of {internal_step} s, \
             more than the bound of {MAX_SUBSTEPS_PER_STEP:.0e}; use a communication step of at \
             most {} s",
            MAX_SUBSTEPS_PER_STEP * internal_step
        ))
    }
}

/// rpm → rad/s.
pub const RPM: f64 = std::f64::consts::PI / 30.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn substep_bound_refuses_absurd_steps_and_says_what_to_do() {
        assert!(check_substeps(1e-3, 1e-4).is_ok());
        assert!(check_substeps(100.0, 1e-4).is_ok());
        let e = check_substeps(1e6, 1e-4).unwrap_err();
        assert!(e.contains("1.000e10 internal steps"), "{e}");
        assert!(e.contains("at most 100 s"), "{e}");
        // A corrupted (tiny) internal step is caught the same way.
        assert!(check_substeps(1e-3, 1e-300).is_err());
        assert!(check_substeps(1e-3, 0.0).is_err());
        assert!(check_substeps(f64::NAN, 1e-4).is_err());
    }
}
