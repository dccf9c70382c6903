//! Motor FMU: the `sea_physics::motor` model behind the shared FMI export layer.
//!
//! Parameters follow "preset, then overrides": `preset` selects the EC 45 flat or EC 90
//! flat datasheet constants (thesis Tables 2.1, 2.3, 2.4); every constant is also a
//! parameter, and a value the user sets replaces the preset's. The start values in the
//! modelDescription are the EC 45 flat preset's.

use fmu_export::{
    Context, EnumItems, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable,
};
use sea_physics::{Motor, MotorInputs, MotorOutputs, MotorParams, MotorPreset};
use serde::{Deserialize, Serialize};

/// Value references, named (as the Reference FMUs' `config.h`). 0 is `time`.
pub mod vr {
    pub const CURRENT_COMMAND: u32 = 1;
    pub const LOAD_TORQUE: u32 = 2;
    pub const ANGLE: u32 = 10;
    pub const SPEED: u32 = 11;
    pub const TORQUE: u32 = 12;
    pub const CURRENT: u32 = 13;
    pub const TERMINAL_VOLTAGE: u32 = 14;
    pub const ACCELERATION: u32 = 15;
    pub const FRICTION_TORQUE: u32 = 16;
    pub const ELECTRICAL_POWER: u32 = 17;
    pub const ELECTRICAL_ENERGY: u32 = 18;
    pub const COPPER_LOSS: u32 = 19;
    pub const FRICTION_LOSS: u32 = 20;
    pub const LOAD_WORK: u32 = 21;
    pub const KINETIC_ENERGY: u32 = 22;
    pub const THERMAL_WARNING: u32 = 23;
    pub const CURRENT_LIMITED: u32 = 24;
    pub const PRESET: u32 = 100;
    /// 101…116: the overridable motor constants (see `overridable_parameters!` below).
    pub const FIRST_CONSTANT: u32 = 101;
    pub const INITIAL_ANGLE: u32 = 120;
    pub const INITIAL_SPEED: u32 = 121;
}

/// Inputs beyond these are not a motor on this bench but a unit or wiring error (the
/// drive clamps its current at 30 A; the EC 90's stall torque is 4.9 N·m): refused when
/// set, with the range named, before they can overflow the energies.
const MAX_CURRENT_COMMAND: f64 = 1000.0;
const MAX_LOAD_TORQUE: f64 = 1000.0;

pub static MOTOR_PRESET: EnumItems<MotorPreset> = EnumItems {
    variants: &[MotorPreset::Ec45Flat, MotorPreset::Ec90Flat],
    ty: EnumType {
        name: "MotorPreset",
        description: "Maxon flat BLDC datasheet preset",
        items: &[
            (
                "EC45flat",
                1,
                "Maxon EC 45 flat, 24 V (thesis Table 2.1, 2.4)",
            ),
            (
                "EC90flat",
                2,
                "Maxon EC 90 flat, 24 V (thesis Table 2.1, 2.3)",
            ),
        ],
    },
};

fmu_export::overridable_parameters! {
    model: MotorFmu, params: MotorParams;
    0 => supply_voltage, 101, "V", "Drive supply voltage (Table 2.1: 24 V)";
    1 => terminal_resistance, 102, "Ohm", "Terminal resistance phase-phase (Table 2.1)";
    2 => terminal_inductance, 103, "H", "Terminal inductance phase-phase (Table 2.1)";
    3 => torque_constant, 104, "N.m/A", "Torque constant k_t (Table 2.1)";
    4 => back_emf_constant, 105, "V.s/rad", "Back-EMF constant k_e = 1/speed constant (Table 2.1)";
    5 => rotor_inertia, 106, "kg.m2", "Rotor inertia (Table 2.1)";
    6 => extra_inertia, 107, "kg.m2", "Inertia lumped onto the shaft, e.g. the harmonic drive wave generator";
    7 => current_time_constant, 108, "s", "Current (torque) loop time constant (thesis: the mechanical time constant)";
    8 => drive_current_limit, 109, "A", "Peak output current of the ESCON 70/10 drive";
    9 => no_load_current, 110, "A", "No-load current I0 (Table 2.1)";
    10 => coulomb_friction_torque, 111, "N.m", "Coulomb friction torque (preset k_t*I0)";
    11 => viscous_friction, 112, "N.m.s/rad", "Viscous friction";
    12 => friction_regularisation_speed, 113, "rad/s", "Speed below which the Coulomb friction is smoothed";
    13 => nominal_current, 114, "A", "Nominal (max continuous) current: thermal warning threshold (Table 2.1)";
    14 => thermal_time_constant, 115, "s", "Time constant of the filtered i^2 for the thermal warning (assumed)";
    15 => internal_step, 116, "s", "RK4 step where the exact step does not apply (supply switching within a step)";
}

#[derive(Clone, Serialize, Deserialize)]
pub struct MotorFmu {
    preset: MotorPreset,
    overrides: Vec<Option<f64>>,
    /// Preset with the overrides applied: what the model runs with.
    params: MotorParams,
    initial_angle: f64,
    initial_speed: f64,
    inputs: MotorInputs,
    motor: Motor,
    out: MotorOutputs,
    /// The thermal warning has been reported and not cleared since.
    thermal_reported: bool,
}

impl MotorFmu {
    fn resolve(&mut self) {
        let mut p = MotorParams::preset(self.preset);
        fmu_export::apply_overrides(&mut p, OVERRIDABLE_FIELDS, &self.overrides);
        self.params = p;
    }
    fn set_override(&mut self, index: usize, value: f64) {
        self.overrides[index] = Some(value);
        self.resolve();
    }
    fn set_preset(&mut self, preset: MotorPreset) {
        self.preset = preset;
        self.resolve();
    }
    fn rebuild(&mut self) -> Result<(), ParamError> {
        self.motor = Motor::new(self.params.clone()).map_err(|e| fmu_export::param_error!(e))?;
        let mut state = *self.motor.state();
        state.angle = self.initial_angle;
        state.speed = self.initial_speed;
        self.motor.set_state(state);
        Ok(())
    }
}

/// Kept for code that names the inputs without the `vr` module.
pub const CURRENT_COMMAND: u32 = vr::CURRENT_COMMAND;
pub const LOAD_TORQUE: u32 = vr::LOAD_TORQUE;

static VARIABLES: std::sync::LazyLock<Vec<Variable<MotorFmu>>> = std::sync::LazyLock::new(|| {
    let mut v = vec![
        Variable::float64("current_command", vr::CURRENT_COMMAND, |m: &MotorFmu| {
            m.inputs.current_command
        })
        .set_f64(|m, x| m.inputs.current_command = x)
        .input()
        .unit("A")
        .range(-MAX_CURRENT_COMMAND, MAX_CURRENT_COMMAND)
        .describe("Current command to the drive (ESCON in current mode)"),
        Variable::float64("load_torque", vr::LOAD_TORQUE, |m: &MotorFmu| {
            m.inputs.load_torque
        })
        .set_f64(|m, x| m.inputs.load_torque = x)
        .input()
        .unit("N.m")
        .range(-MAX_LOAD_TORQUE, MAX_LOAD_TORQUE)
        .describe("Torque the gear exerts on the shaft; positive opposes positive rotation"),
        Variable::float64("angle", vr::ANGLE, |m: &MotorFmu| m.out.angle)
            .output()
            .unit("rad")
            .describe("Shaft angle (unwrapped)"),
        Variable::float64("speed", vr::SPEED, |m: &MotorFmu| m.out.speed)
            .output()
            .unit("rad/s")
            .describe("Shaft speed"),
        Variable::float64("torque", vr::TORQUE, |m: &MotorFmu| {
            m.out.electromagnetic_torque
        })
        .output()
        .unit("N.m")
        .describe("Electromagnetic torque k_t*i"),
        Variable::float64("current", vr::CURRENT, |m: &MotorFmu| m.out.current)
            .output()
            .unit("A")
            .describe("Actual winding current"),
        Variable::float64("terminal_voltage", vr::TERMINAL_VOLTAGE, |m: &MotorFmu| {
            m.out.terminal_voltage
        })
        .output()
        .unit("V")
        .depends_on(&[vr::CURRENT_COMMAND])
        .describe("Terminal voltage R*i + L*di/dt + k_e*w"),
        Variable::float64("acceleration", vr::ACCELERATION, |m: &MotorFmu| {
            m.out.acceleration
        })
        .output()
        .unit("rad/s2")
        .depends_on(&[vr::LOAD_TORQUE])
        .describe("Shaft angular acceleration"),
        Variable::float64("friction_torque", vr::FRICTION_TORQUE, |m: &MotorFmu| {
            m.out.friction_torque
        })
        .output()
        .unit("N.m")
        .describe("Friction torque opposing positive rotation"),
        Variable::float64("electrical_power", vr::ELECTRICAL_POWER, |m: &MotorFmu| {
            m.out.electrical_power
        })
        .output()
        .unit("W")
        .depends_on(&[vr::CURRENT_COMMAND])
        .describe("Electrical power V*i drawn from the drive"),
        Variable::float64(
            "electrical_energy",
            vr::ELECTRICAL_ENERGY,
            |m: &MotorFmu| m.out.electrical_energy,
        )
        .output()
        .unit("J")
        .describe("Integral of V*i"),
        Variable::float64("copper_loss", vr::COPPER_LOSS, |m: &MotorFmu| {
            m.out.copper_loss
        })
        .output()
        .unit("J")
        .describe("Integral of R*i^2"),
        Variable::float64("friction_loss", vr::FRICTION_LOSS, |m: &MotorFmu| {
            m.out.friction_loss
        })
        .output()
        .unit("J")
        .describe("Integral of friction torque * speed"),
        Variable::float64("load_work", vr::LOAD_WORK, |m: &MotorFmu| m.out.load_work)
            .output()
            .unit("J")
            .describe("Mechanical work delivered to the load through the shaft"),
        Variable::float64("kinetic_energy", vr::KINETIC_ENERGY, |m: &MotorFmu| {
            m.out.kinetic_energy
        })
        .output()
        .unit("J")
        .describe("Kinetic energy of the rotor and lumped inertia"),
        Variable::boolean("thermal_warning", vr::THERMAL_WARNING, |m: &MotorFmu| {
            m.out.thermal_warning
        })
        .output()
        .discrete()
        .describe("Filtered current above the nominal (max continuous) current"),
        Variable::boolean("current_limited", vr::CURRENT_LIMITED, |m: &MotorFmu| {
            m.out.current_limited
        })
        .output()
        .discrete()
        .depends_on(&[vr::CURRENT_COMMAND])
        .describe("The supply voltage or drive limit is clamping the current command"),
        Variable::enumeration("preset", vr::PRESET, &MOTOR_PRESET.ty, |m: &MotorFmu| {
            MOTOR_PRESET.value_of(m.preset)
        })
        .set_i32(|m, v| {
            if let Some(preset) = MOTOR_PRESET.from_value(v) {
                m.set_preset(preset)
            }
        })
        .parameter()
        .describe("Datasheet preset; constants not set explicitly come from it"),
        Variable::float64("initial_angle", vr::INITIAL_ANGLE, |m: &MotorFmu| {
            m.initial_angle
        })
        .set_f64(|m, v| m.initial_angle = v)
        .parameter()
        .unit("rad")
        .describe("Shaft angle at the start"),
        Variable::float64("initial_speed", vr::INITIAL_SPEED, |m: &MotorFmu| {
            m.initial_speed
        })
        .set_f64(|m, v| m.initial_speed = v)
        .parameter()
        .unit("rad/s")
        .describe("Shaft speed at the start"),
    ];
    v.extend_from_slice(OVERRIDABLE_VARIABLES);
    v
});

impl FmuModel for MotorFmu {
    const MODEL_IDENTIFIER: &'static str = "Motor";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-Motor-0.1.0-2}";
    const DESCRIPTION: &'static str =
        "Maxon flat BLDC (EC 45 / EC 90 flat) driven in current mode by an ESCON 70/10";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");
    const DEFAULT_EXPERIMENT: fmu_export::DefaultExperiment = fmu_export::DefaultExperiment {
        start_time: 0.0,
        stop_time: 1.0,
        step_size: 1e-3,
    };

    fn new() -> Self {
        let params = MotorParams::preset(MotorPreset::Ec45Flat);
        let motor = Motor::new(params.clone()).expect("the EC45 preset is valid");
        MotorFmu {
            preset: MotorPreset::Ec45Flat,
            overrides: vec![None; OVERRIDABLE_FIELDS.len()],
            params,
            initial_angle: 0.0,
            initial_speed: 0.0,
            inputs: MotorInputs::default(),
            motor,
            out: MotorOutputs::default(),
            thermal_reported: false,
        }
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        // initial_angle/initial_speed may be any finite value (the export layer rejects
        // NaN/inf), so only the motor constants need checking.
        self.params
            .validate()
            .map_err(|e| fmu_export::param_error!(e))
    }

    fn validate_state(&self) -> Result<(), ModelError> {
        // A restored state must run the motor the declared parameters describe.
        if self.motor.params() != &self.params {
            return Err(ModelError::Failed(
                "the motor's constants differ from its declared parameters".into(),
            ));
        }
        if self.overrides.len() != OVERRIDABLE_FIELDS.len() {
            return Err(ModelError::Failed(format!(
                "{} parameter overrides where the motor has {}",
                self.overrides.len(),
                OVERRIDABLE_FIELDS.len()
            )));
        }
        Ok(())
    }

    fn initialize(&mut self, _ctx: &mut Context) -> Result<(), ModelError> {
        self.rebuild()?;
        Ok(())
    }

    fn update_outputs(&mut self) {
        self.out = self.motor.outputs(&self.inputs);
    }

    fn do_step(&mut self, ctx: &mut Context, _t: f64, h: f64) -> Result<StepResult, ModelError> {
        sea_physics::check_substeps(h, self.params.internal_step).map_err(ModelError::Failed)?;
        self.motor.step(&self.inputs, h);
        // The outputs are brought up to date by `update_outputs` after the step (the export
        // layer does so before it checks them); the warning needs only the state.
        let warning = self.motor.thermal_warning();
        if warning && !self.thermal_reported {
            self.thermal_reported = true;
            ctx.warn(format!(
                "thermal envelope exceeded: filtered current {:.2} A is above the nominal {:.2} A",
                self.motor.state().filtered_current_squared.sqrt(),
                self.params.nominal_current
            ));
        } else if !warning && self.thermal_reported {
            self.thermal_reported = false;
            ctx.event("thermal envelope back below the nominal current");
        }
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(MotorFmu);
fmu_export::model_description_tests!(MotorFmu);
