//! The coupled bench: motor → harmonic drive → spring → load, stepped exactly as a
//! Gauss–Seidel co-simulation master steps the four FMUs at communication step `h`.
//!
//! ## Exchange order per communication step `[t_k, t_k + h]`
//!
//! 1. `Motor::step` with the current command and the shaft torque computed at the end
//!    of the previous exchange (held over the step);
//! 2. `HarmonicDrive::outputs` maps the new motor angle/speed to the output side;
//! 3. `Spring` gets the new gear-side and the previous load-side angle/speed, steps its
//!    hysteresis state and outputs the torque;
//! 4. `Load::step` with that spring torque;
//! 5. `HarmonicDrive::outputs` with the new spring torque gives the shaft torque for the
//!    next step.
//!
//! No algebraic loop: the motor and load outputs are states, the gear and spring are
//! feedthrough maps between them.
//!
//! ## Stability at h = 1 ms
//!
//! A torque that depends on a state but is held constant over the step is, to first
//! order, the true torque delayed by h/2. Across a spring of stiffness K this is a
//! negative damper `c_neg ≈ h·K/2` (0.54 N·m·s/rad for K = 1073 at 1 ms), independent
//! of the inertias. The defaults beat it with (a) the spring's physical damping
//! (1 N·m·s/rad, [`crate::spring::SpringParams::damping`]) and (b) the harmonic drive's
//! load-dependent losses, whose regularisation speed (20 rad/s at the motor) is large
//! enough that its smoothed friction is not itself a stiff, delayed feedback (see
//! [`crate::harmonic_drive`]). The motor's own Coulomb friction is integrated inside
//! the motor within each step (its friction zone on sub-steps of at most 0.33 ms at
//! standstill) and is not part of the exchange, so it may use a much smaller
//! regularisation speed (1 rad/s).

use crate::ParamError;
use crate::harmonic_drive::{
    HarmonicDrive, HarmonicDriveInputs, HarmonicDriveOutputs, HarmonicDriveParams,
};
use crate::load::{Load, LoadInputs, LoadMode, LoadOutputs, LoadParams};
use crate::motor::{Motor, MotorInputs, MotorOutputs, MotorParams};
use crate::spring::{Spring, SpringInputs, SpringOutputs, SpringParams};
use serde::{Deserialize, Serialize};

/// Parameters of the whole chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrivetrainParams {
    /// Motor and drive.
    pub motor: MotorParams,
    /// Harmonic drive.
    pub gear: HarmonicDriveParams,
    /// Compliant element and sensing.
    pub spring: SpringParams,
    /// Load.
    pub load: LoadParams,
}

impl DrivetrainParams {
    /// EC45 flat + CSD-17-2A-100 + SPT1P (20-bit specular encoders).
    pub fn ec45_spt1p(load: LoadParams) -> Self {
        Self {
            motor: MotorParams::ec45_flat(),
            gear: HarmonicDriveParams::default(),
            spring: SpringParams::spt1p(),
            load,
        }
    }

    /// EC90 flat + CSD-17-2A-100 + STA (18-bit parallel encoders).
    pub fn ec90_sta(load: LoadParams) -> Self {
        Self {
            motor: MotorParams::ec90_flat(),
            gear: HarmonicDriveParams::default(),
            spring: SpringParams::sta(),
            load,
        }
    }

    /// EC90 flat + CSD-17-2A-100 + SPT2P (18-bit parallel encoders).
    pub fn ec90_spt2p(load: LoadParams) -> Self {
        Self {
            motor: MotorParams::ec90_flat(),
            gear: HarmonicDriveParams::default(),
            spring: SpringParams::spt2p(),
            load,
        }
    }

    /// Lumps the gear's wave-generator inertia into the motor's `extra_inertia`.
    pub fn with_wave_generator_inertia(mut self) -> Self {
        self.motor.extra_inertia += self.gear.wave_generator_inertia;
        self
    }

    /// Undamped natural frequency of the linearised chain \[Hz\], losses and gravity
    /// ignored: motor inertia reflected to the output (N²·J) against the spring, and for
    /// a finite load the two-mass mode `ω² = K·(1/(N²J) + 1/J_load)`. On a compliant wall
    /// the spring and the fixture act in series, `K_eff = K·K_f/(K + K_f)`.
    pub fn natural_frequency(&self) -> f64 {
        let n = self.gear.ratio;
        let j_out = n * n * self.motor.total_inertia();
        let mut k = self.spring.stiffness;
        if self.load.mode == LoadMode::Wall && self.load.fixture_stiffness > 0.0 {
            // Massless series compliance: the attached parts' inertia is ignored.
            let kf = self.load.fixture_stiffness;
            k = k * kf / (k + kf);
        }
        let inv_j = match self.load.mode {
            LoadMode::Wall => 1.0 / j_out,
            _ => 1.0 / j_out + 1.0 / self.load.inertia(),
        };
        (k * inv_j).sqrt() / std::f64::consts::TAU
    }

    /// Checks all components; the error names the field of the offending component.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.motor.validate()?;
        self.gear.validate()?;
        self.spring.validate()?;
        self.load.validate()
    }
}

impl Default for DrivetrainParams {
    /// EC45-SPT1P on the wall.
    fn default() -> Self {
        Self::ec45_spt1p(LoadParams::wall())
    }
}

/// Everything the chain exposes after a step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DrivetrainOutputs {
    /// Simulation time \[s\].
    pub time: f64,
    /// Motor outputs.
    pub motor: MotorOutputs,
    /// Gear outputs.
    pub gear: HarmonicDriveOutputs,
    /// Spring outputs.
    pub spring: SpringOutputs,
    /// Load outputs.
    pub load: LoadOutputs,
    /// Stored mechanical energy: motor kinetic + spring elastic + load kinetic and
    /// potential \[J\], all from the current states.
    pub mechanical_energy: f64,
    /// Spring torque as exchanged in the last step (computed before the load moved)
    /// \[N·m\]; `spring.torque` is re-evaluated with the new load state and differs from
    /// it by K·Δθ_load over one step.
    pub exchanged_spring_torque: f64,
    /// Shaft torque the motor will see in the next step \[N·m\].
    pub exchanged_shaft_torque: f64,
}

/// The coupled bench.
///
/// Serde (de)serialises all components and the exchanged torques (a snapshot of the
/// whole co-simulation); deserialising does not re-run `validate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Drivetrain {
    /// Motor.
    pub motor: Motor,
    /// Harmonic drive.
    pub gear: HarmonicDrive,
    /// Spring.
    pub spring: Spring,
    /// Load.
    pub load: Load,
    time: f64,
    current_command: f64,
    spring_torque: f64,
    shaft_torque: f64,
}

impl Drivetrain {
    /// Builds and initialises the chain at rest.
    pub fn new(params: DrivetrainParams) -> Result<Self, ParamError> {
        let mut d = Self {
            motor: Motor::new(params.motor)?,
            gear: HarmonicDrive::new(params.gear)?,
            spring: Spring::new(params.spring)?,
            load: Load::new(params.load)?,
            time: 0.0,
            current_command: 0.0,
            spring_torque: 0.0,
            shaft_torque: 0.0,
        };
        d.initialize();
        Ok(d)
    }

    /// Recomputes the exchanged torques from the current states, as a master does in
    /// initialisation mode (call after changing a component's state).
    pub fn initialize(&mut self) {
        let kin = self.gear_outputs(0.0);
        let spring_inputs = self.spring_inputs(&kin);
        self.spring_torque = self.spring.outputs(&spring_inputs).torque;
        self.shaft_torque = self.gear_outputs(self.spring_torque).shaft_torque;
    }

    fn gear_outputs(&self, output_torque: f64) -> HarmonicDriveOutputs {
        let m = self.motor.state();
        self.gear.outputs(&HarmonicDriveInputs {
            motor_angle: m.angle,
            motor_speed: m.speed,
            output_torque,
        })
    }

    fn spring_inputs(&self, gear: &HarmonicDriveOutputs) -> SpringInputs {
        let l = self.load.state();
        SpringInputs {
            gear_angle: gear.output_angle,
            gear_speed: gear.output_speed,
            load_angle: l.angle,
            load_speed: l.speed,
        }
    }

    /// Simulation time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Shaft torque the motor will see in the next step \[N·m\].
    pub fn shaft_torque(&self) -> f64 {
        self.shaft_torque
    }

    /// One Gauss–Seidel communication step of length `h` with the current command held.
    pub fn step(&mut self, current_command: f64, h: f64) {
        self.current_command = current_command;
        self.motor.step(
            &MotorInputs {
                current_command,
                load_torque: self.shaft_torque,
            },
            h,
        );
        let kin = self.gear_outputs(self.spring_torque);
        let spring_inputs = self.spring_inputs(&kin);
        self.spring.step(&spring_inputs, h);
        self.spring_torque = self.spring.outputs(&spring_inputs).torque;
        self.load.step(
            &LoadInputs {
                spring_torque: self.spring_torque,
            },
            h,
        );
        self.shaft_torque = self.gear_outputs(self.spring_torque).shaft_torque;
        self.time += h;
    }

    /// Outputs of all components at the current exchange point (spring torque as
    /// exchanged; spring sensing evaluated with the current load angle).
    pub fn outputs(&self) -> DrivetrainOutputs {
        let motor = self.motor.outputs(&MotorInputs {
            current_command: self.current_command,
            load_torque: self.shaft_torque,
        });
        let gear = self.gear_outputs(self.spring_torque);
        let spring = self.spring.outputs(&self.spring_inputs(&gear));
        let load = self.load.outputs(&LoadInputs {
            spring_torque: self.spring_torque,
        });
        DrivetrainOutputs {
            time: self.time,
            motor,
            gear,
            spring,
            load,
            mechanical_energy: motor.kinetic_energy
                + spring.potential_energy
                + load.kinetic_energy
                + load.potential_energy,
            exchanged_spring_torque: self.spring_torque,
            exchanged_shaft_torque: self.shaft_torque,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_round_trip_through_serde() {
        let p = DrivetrainParams::ec90_spt2p(LoadParams::bench_pendulum());
        let json = serde_json::to_string(&p).unwrap();
        let back: DrivetrainParams = serde_json::from_str(&json).unwrap();
        assert_eq!(p, back);
    }

    #[test]
    fn snapshot_round_trip_resumes_identically() {
        let mut d =
            Drivetrain::new(DrivetrainParams::ec45_spt1p(LoadParams::bench_pendulum())).unwrap();
        for _ in 0..100 {
            d.step(2.0, 1e-3);
        }
        // postcard (what the FMU state uses) stores f64 bit-exactly.
        let bytes = postcard::to_stdvec(&d).unwrap();
        let mut restored: Drivetrain = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(restored, d);
        for _ in 0..100 {
            d.step(-1.0, 1e-3);
            restored.step(-1.0, 1e-3);
        }
        assert_eq!(restored.outputs(), d.outputs());
    }

    #[test]
    fn invalid_component_is_reported_by_field_name() {
        let mut p = DrivetrainParams::default();
        p.spring.damping = -1.0;
        let e = Drivetrain::new(p).unwrap_err();
        assert_eq!(e.name, "damping");
        assert_eq!(
            e.to_string(),
            "invalid parameter damping = -1: damping must be finite and >= 0"
        );
    }

    #[test]
    fn initialisation_makes_exchange_consistent_with_states() {
        let mut d = Drivetrain::new(DrivetrainParams::ec90_sta(LoadParams::wall())).unwrap();
        d.motor.set_state(crate::motor::MotorState {
            angle: 1.0,
            ..Default::default()
        });
        d.initialize();
        // 1 rad at the motor = 0.01 rad at the output, K = 1073, η = 1 at standstill.
        assert!((d.outputs().exchanged_spring_torque - 10.73).abs() < 1e-9);
        assert!((d.shaft_torque() - 0.1073).abs() < 1e-9);
    }

    #[test]
    fn compliant_wall_lowers_the_natural_frequency_as_series_springs() {
        let rigid = DrivetrainParams::ec90_sta(LoadParams::wall());
        let soft = DrivetrainParams::ec90_sta(LoadParams::compliant_wall(2500.0));
        let k_eff = 1073.0 * 2500.0 / 3573.0;
        let ratio = soft.natural_frequency() / rigid.natural_frequency();
        assert!((ratio - (k_eff / 1073.0f64).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn wave_generator_inertia_lumps_into_motor() {
        let p = DrivetrainParams::ec45_spt1p(LoadParams::wall());
        let f0 = p.natural_frequency();
        let q = p.clone().with_wave_generator_inertia();
        assert!((q.motor.extra_inertia - p.gear.wave_generator_inertia).abs() < 1e-18);
        let ratio = f0 / q.natural_frequency();
        let expected = (q.motor.total_inertia() / p.motor.total_inertia()).sqrt();
        assert!((ratio - expected).abs() < 1e-12);
    }
}
