//! The Maxon EPOS4 Compact 50/8 CAN in Cyclic Synchronous Position (CSP) mode, as the plant
//! sees it (thesis §2.3.5, §2.6.7, §2.7.4).
//!
//! Each cycle the host sends a position target; the drive closes a cascaded loop on the
//! motor encoder (EPOS4 firmware, "position control with cascaded velocity loop"):
//!
//! ```text
//! v_ff   = k_vff · (θ_t[k] − θ_t[k−1]) / h                       velocity feed-forward
//! e      = θ_t − θ_a                                              following error
//! v_d    = v_ff + Kp_p·e + Ki_p·∫e dt                             position PI
//! i_cmd  = Kp_v·(v_d − ω_a) + Ki_v·∫(v_d − ω_a) dt + k_aff·a_ff   velocity PI (+ accel. ff)
//! i_cmd  ← clamp(i_cmd, ±current_limit)   (integrators frozen while saturated: anti-windup)
//! ```
//!
//! or, with [`Structure::Pid`], the single-loop position PID of the firmware
//! (`i = Kp·e + Ki·∫e + Kd·(v_ff − ω_a) + k_aff·a_ff`).
//!
//! Everything is on the **output (joint) side** in SI: θ in rad, ω in rad/s, gains in
//! 1/s, 1/s² (position PI), A·s/rad, A/rad (velocity PI). The motor angle input is divided
//! by the gear ratio and quantised to the motor encoder's counts (quadrature: 2048 · 4 per
//! motor turn on the EC45, 6400 · 4 on the EC90, so 819 200 and 2 560 000 increments per
//! output revolution through the 1:100 gear). The increment zero is the joint's lower
//! mechanical stop (§2.6.7: "one mechanical stop for each actuator" is the zero reference).
//!
//! Safety: targets are saturated into the software position limits (the stops, as the
//! thesis's saturation blocks do); a following error beyond the window latches a fault
//! that disables the output current until a fault reset with the error back inside the
//! window (EPOS4 objects 0x6065 following error window, fault reset via controlword).

use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

use crate::ParamError;

/// Output-side increments per revolution of an EC45 joint: 2048 · 4 · 100 (§2.3.5).
pub const EC45_INCREMENTS_PER_REV: f64 = 819_200.0;
/// Output-side increments per revolution of an EC90 joint: 6400 · 4 · 100 (§2.3.5).
pub const EC90_INCREMENTS_PER_REV: f64 = 2_560_000.0;

/// Which motor the drive runs (selects increments and default gains).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DriveMotor {
    /// Maxon EC 45 flat + CSD-17-2A-100 (SPT1P / FSJ45 joints).
    Ec45,
    /// Maxon EC 90 flat + CSD-17-2A-100 (STA and SPT2P joints).
    Ec90,
}

/// Controller structure of the EPOS4 position mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Structure {
    /// Position PI feeding a velocity PI, velocity (and acceleration) feed-forward.
    Cascaded,
    /// Single position PID producing the current, with feed-forward.
    Pid,
}

/// Drive parameters (output side, SI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Epos4Params {
    /// Controller structure.
    pub structure: Structure,
    /// Output-side increments per revolution.
    pub increments_per_revolution: f64,
    /// Gear ratio between motor and joint (CSD-17-2A-100: 100).
    pub gear_ratio: f64,
    /// Joint angle of increment 0: the lower mechanical stop \[rad\].
    pub zero_offset: f64,
    /// Lower software position limit \[rad\] (targets are saturated into the limits).
    pub min_position: f64,
    /// Upper software position limit \[rad\].
    pub max_position: f64,
    /// Position P gain Kp_p [1/s] (cascaded) or PID Kp [A/rad].
    pub position_kp: f64,
    /// Position I gain Ki_p [1/s²] (cascaded) or PID Ki [A/(rad·s)].
    pub position_ki: f64,
    /// PID derivative gain Kd [A·s/rad] (PID structure only).
    pub position_kd: f64,
    /// Velocity P gain Kp_v [A·s/rad] (cascaded).
    pub velocity_kp: f64,
    /// Velocity I gain Ki_v [A/rad] (cascaded).
    pub velocity_ki: f64,
    /// Velocity feed-forward factor k_vff [-] (1 = the target's rate).
    pub velocity_feedforward: f64,
    /// Acceleration feed-forward k_aff [A·s²/rad] (current per output acceleration).
    pub acceleration_feedforward: f64,
    /// Output current limit \[A\].
    pub current_limit: f64,
    /// Following error window \[rad\]; beyond it the fault latches.
    pub following_error_window: f64,
}

impl Epos4Params {
    /// Defaults for a motor: position P 6 1/s on a stiff velocity PI (EC45: 32 A·s/rad,
    /// 192 A/rad; EC90: 64 A·s/rad, 384 A/rad, i.e. an integral corner at 6 rad/s), picked
    /// from a grid search for the smallest overshoot and settling of the gear-side angle
    /// with sea-physics' motor (current loop τ_c 6.35 / 21.1 ms), harmonic drive and spring,
    /// on the bench pendulum and on a free inertia. `tests/drive_loop.rs` states the
    /// figures for the three actuators. Current limit: twice the motor's nominal
    /// current (EPOS4 50/8: 30 A peak). Following error window 5° at the joint.
    pub fn for_motor(motor: DriveMotor) -> Self {
        let common = Self {
            structure: Structure::Cascaded,
            increments_per_revolution: EC45_INCREMENTS_PER_REV,
            gear_ratio: 100.0,
            zero_offset: 0.0,
            min_position: -TAU,
            max_position: TAU,
            position_kp: 0.0,
            position_ki: 0.0,
            position_kd: 0.0,
            velocity_kp: 0.0,
            velocity_ki: 0.0,
            velocity_feedforward: 1.0,
            acceleration_feedforward: 0.0,
            current_limit: 0.0,
            following_error_window: 5f64.to_radians(),
        };
        match motor {
            DriveMotor::Ec45 => Self {
                position_kp: 6.0,
                position_ki: 0.0,
                velocity_kp: 32.0,
                velocity_ki: 192.0,
                current_limit: 8.0,
                ..common
            },
            DriveMotor::Ec90 => Self {
                increments_per_revolution: EC90_INCREMENTS_PER_REV,
                position_kp: 6.0,
                position_ki: 0.0,
                velocity_kp: 64.0,
                velocity_ki: 384.0,
                current_limit: 12.0,
                ..common
            },
        }
    }

    /// Sets the zero (lower stop) and the software limits to a joint's stops \[rad\].
    pub fn with_stops(mut self, lower: f64, upper: f64) -> Self {
        self.zero_offset = lower;
        self.min_position = lower;
        self.max_position = upper;
        self
    }

    /// Checks the values; the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        let pos = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ParamError::new(name, v, "must be finite and > 0"))
            }
        };
        let nonneg = |name: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(ParamError::new(name, v, "must be finite and >= 0"))
            }
        };
        pos("increments_per_revolution", self.increments_per_revolution)?;
        pos("gear_ratio", self.gear_ratio)?;
        for (n, v) in [
            ("zero_offset", self.zero_offset),
            ("min_position", self.min_position),
            ("max_position", self.max_position),
        ] {
            if !v.is_finite() {
                return Err(ParamError::new(n, v, "must be finite"));
            }
        }
        if self.min_position > self.max_position {
            return Err(ParamError::new(
                "max_position",
                self.max_position,
                format!("must be >= min_position = {}", self.min_position),
            ));
        }
        pos("position_kp", self.position_kp)?;
        nonneg("position_ki", self.position_ki)?;
        nonneg("position_kd", self.position_kd)?;
        if self.structure == Structure::Cascaded {
            pos("velocity_kp", self.velocity_kp)?;
        }
        nonneg("velocity_ki", self.velocity_ki)?;
        if !(self.velocity_feedforward.is_finite()
            && (0.0..=1.5).contains(&self.velocity_feedforward))
        {
            return Err(ParamError::new(
                "velocity_feedforward",
                self.velocity_feedforward,
                "must be in [0, 1.5]",
            ));
        }
        nonneg("acceleration_feedforward", self.acceleration_feedforward)?;
        pos("current_limit", self.current_limit)?;
        pos("following_error_window", self.following_error_window)?;
        Ok(())
    }
}

impl Default for Epos4Params {
    /// EC45 joint.
    fn default() -> Self {
        Self::for_motor(DriveMotor::Ec45)
    }
}

/// What the drive reads each cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Epos4Inputs {
    /// Position target, joint side \[rad\] (before the software limits).
    pub target: f64,
    /// Motor shaft angle \[rad\].
    pub motor_angle: f64,
    /// Motor shaft speed [rad/s].
    pub motor_speed: f64,
}

/// What the drive outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Epos4Outputs {
    /// Current command to the motor \[A\] (0 while faulted).
    pub current_command: f64,
    /// Position actual value, joint side \[rad\] (quantised to encoder counts).
    pub position_actual: f64,
    /// Position actual value in increments from the lower stop.
    pub position_actual_increments: i64,
    /// Target after the software position limits \[rad\].
    pub limited_target: f64,
    /// Following error θ_t − θ_a \[rad\].
    pub following_error: f64,
    /// Velocity demand of the position loop [rad/s] (cascaded) or v_ff (PID).
    pub velocity_demand: f64,
    /// True while the current is at the limit.
    pub current_limited: bool,
    /// True while the target was outside the software limits.
    pub target_limited: bool,
    /// Latched following-error fault.
    pub fault: bool,
}

/// Controller state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Epos4State {
    /// Integral of the position error [rad·s].
    pub position_integral: f64,
    /// Integral of the velocity error \[rad\].
    pub velocity_integral: f64,
    /// Previous cycle's limited target \[rad\]; `None` before the first cycle.
    pub previous_target: Option<f64>,
    /// Previous cycle's feed-forward velocity [rad/s].
    pub previous_velocity_ff: f64,
    /// Cycle time seen in the last step \[s\] (initially 1 ms, the bench's CSP cycle).
    pub cycle_time: f64,
    /// Latched following-error fault.
    pub fault: bool,
}

/// The drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Epos4 {
    params: Epos4Params,
    state: Epos4State,
}

impl Epos4 {
    /// Validates and starts with empty integrators, no fault.
    pub fn new(params: Epos4Params) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            state: Epos4State {
                cycle_time: 1e-3,
                ..Default::default()
            },
        })
    }

    /// Parameters.
    pub fn params(&self) -> &Epos4Params {
        &self.params
    }

    /// State.
    pub fn state(&self) -> &Epos4State {
        &self.state
    }

    /// Joint angle of a position in increments \[rad\].
    pub fn increments_to_rad(&self, increments: f64) -> f64 {
        self.params.zero_offset + increments * TAU / self.params.increments_per_revolution
    }

    /// Increments of a joint angle (not rounded).
    pub fn rad_to_increments(&self, angle: f64) -> f64 {
        (angle - self.params.zero_offset) * self.params.increments_per_revolution / TAU
    }

    /// Position actual from the motor angle: the motor encoder's count (rounded) in
    /// increments from the zero, and the joint angle it stands for.
    pub fn position_actual(&self, motor_angle: f64) -> (i64, f64) {
        let joint = motor_angle / self.params.gear_ratio;
        let incr = self.rad_to_increments(joint).round();
        (incr as i64, self.increments_to_rad(incr))
    }

    fn feedforward(&self, target: f64) -> (f64, f64) {
        let h = self.state.cycle_time;
        match self.state.previous_target {
            Some(prev) => {
                let v = self.params.velocity_feedforward * (target - prev) / h;
                (v, (v - self.state.previous_velocity_ff) / h)
            }
            None => (0.0, 0.0),
        }
    }

    /// The outputs for this cycle's inputs (the current command depends on them directly).
    pub fn outputs(&self, inputs: &Epos4Inputs) -> Epos4Outputs {
        let p = &self.params;
        let limited_target = inputs.target.clamp(p.min_position, p.max_position);
        let (incr, actual) = self.position_actual(inputs.motor_angle);
        let speed = inputs.motor_speed / p.gear_ratio;
        let e = limited_target - actual;
        let (v_ff, a_ff) = self.feedforward(limited_target);
        let (raw, v_d) = match p.structure {
            Structure::Cascaded => {
                let v_d = v_ff + p.position_kp * e + p.position_ki * self.state.position_integral;
                let i = p.velocity_kp * (v_d - speed)
                    + p.velocity_ki * self.state.velocity_integral
                    + p.acceleration_feedforward * a_ff;
                (i, v_d)
            }
            Structure::Pid => {
                let i = p.position_kp * e
                    + p.position_ki * self.state.position_integral
                    + p.position_kd * (v_ff - speed)
                    + p.acceleration_feedforward * a_ff;
                (i, v_ff)
            }
        };
        let current = raw.clamp(-p.current_limit, p.current_limit);
        let fault = self.state.fault;
        Epos4Outputs {
            current_command: if fault { 0.0 } else { current },
            position_actual: actual,
            position_actual_increments: incr,
            limited_target,
            following_error: e,
            velocity_demand: v_d,
            current_limited: raw.abs() > p.current_limit,
            target_limited: limited_target != inputs.target,
            fault,
        }
    }

    /// Ends the cycle of length `h`: integrates the errors (frozen while the current is
    /// saturated in the direction of the error, and while faulted), remembers the target for
    /// the feed-forward, and latches the fault when the following error leaves the window.
    pub fn step(&mut self, inputs: &Epos4Inputs, h: f64) {
        if h.is_nan() || h <= 0.0 {
            return;
        }
        let out = self.outputs(inputs);
        let p = &self.params;
        if !out.fault {
            let speed = inputs.motor_speed / p.gear_ratio;
            let e = out.following_error;
            let pushing_further =
                out.current_limited && (out.current_command.signum() == e.signum());
            if !pushing_further {
                self.state.position_integral += e * h;
                if p.structure == Structure::Cascaded {
                    self.state.velocity_integral += (out.velocity_demand - speed) * h;
                }
            }
            if e.abs() > p.following_error_window {
                self.state.fault = true;
            }
        }
        let (v_ff, _) = self.feedforward(out.limited_target);
        self.state.previous_velocity_ff = v_ff;
        self.state.previous_target = Some(out.limited_target);
        self.state.cycle_time = h;
    }

    /// Clears the integrators and the feed-forward memory (drive disabled: no current, so
    /// nothing may wind up); the fault latch is kept.
    pub fn clear_integrators(&mut self) {
        self.state = Epos4State {
            cycle_time: self.state.cycle_time,
            fault: self.state.fault,
            ..Default::default()
        };
    }

    /// Fault reset (controlword bit 7): clears the fault and the integrators if the
    /// following error for `inputs` is back inside the window; returns whether it cleared.
    pub fn reset_fault(&mut self, inputs: &Epos4Inputs) -> bool {
        if !self.state.fault {
            return true;
        }
        let out = self.outputs(inputs);
        if out.following_error.abs() <= self.params.following_error_window {
            self.state = Epos4State {
                cycle_time: self.state.cycle_time,
                previous_target: Some(out.limited_target),
                ..Default::default()
            };
            true
        } else {
            false
        }
    }
}
