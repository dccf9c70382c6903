//! HarmonicDrive FMU: the `sea_physics::harmonic_drive` model behind the shared export
//! layer. Stateless: every output is a function of the current inputs (direct
//! feedthrough, declared in ModelStructure), so a Gauss–Seidel master evaluates it between
//! the motor and the spring without an algebraic loop.

use fmu_export::{Context, FmuModel, ModelError, ParamError, StepResult, Variable};
use sea_physics::{HarmonicDrive, HarmonicDriveInputs, HarmonicDriveOutputs, HarmonicDriveParams};
use serde::{Deserialize, Serialize};

/// Value references, named (as the Reference FMUs' `config.h`). 0 is `time`; the
/// overridable constants keep their numbers in the `overridable_parameters!` table.
pub mod vr {
    pub const MOTOR_ANGLE: u32 = 1;
    pub const MOTOR_SPEED: u32 = 2;
    pub const OUTPUT_TORQUE: u32 = 3;
    pub const OUTPUT_ANGLE: u32 = 10;
    pub const OUTPUT_SPEED: u32 = 11;
    pub const SHAFT_TORQUE: u32 = 12;
    pub const POWER_LOSS: u32 = 13;
    pub const EFFICIENCY: u32 = 14;
}

fmu_export::overridable_parameters! {
    model: HarmonicDriveFmu, params: HarmonicDriveParams;
    0 => ratio, 101, "", "Reduction ratio N (Table 2.5: 100)";
    1 => nominal_output_torque, 102, "N.m", "Output torque at which the nominal efficiency holds (Table 2.5: 15.997 N.m)";
    2 => nominal_efficiency, 103, "", "Efficiency at the nominal output torque (Table 2.5: 0.77)";
    3 => efficiency_correction, 104, "", "Speed/temperature correction factor on the efficiency (1 = 25 degC curve)";
    4 => no_load_input_torque, 105, "N.m", "Input shaft torque at no load (Table 2.5: 0.014 N.m)";
    5 => regularisation_speed, 106, "rad/s", "Motor-side speed over which loss direction and no-load friction blend through zero";
}

#[derive(Clone, Serialize, Deserialize)]
pub struct HarmonicDriveFmu {
    overrides: Vec<Option<f64>>,
    params: HarmonicDriveParams,
    inputs: HarmonicDriveInputs,
    gear: HarmonicDrive,
    out: HarmonicDriveOutputs,
}

impl HarmonicDriveFmu {
    fn set_override(&mut self, index: usize, value: f64) {
        self.overrides[index] = Some(value);
        let mut p = HarmonicDriveParams::csd_17_2a_100();
        fmu_export::apply_overrides(&mut p, OVERRIDABLE_FIELDS, &self.overrides);
        self.params = p;
        // Keep outputs computable in initialization mode; an invalid set is reported
        // by `validate` at ExitInitializationMode.
        if let Ok(g) = HarmonicDrive::new(self.params.clone()) {
            self.gear = g;
        }
    }
}

pub const MOTOR_ANGLE: u32 = vr::MOTOR_ANGLE;
pub const MOTOR_SPEED: u32 = vr::MOTOR_SPEED;
pub const OUTPUT_TORQUE: u32 = vr::OUTPUT_TORQUE;

static VARIABLES: std::sync::LazyLock<Vec<Variable<HarmonicDriveFmu>>> =
    std::sync::LazyLock::new(|| {
        let mut v = vec![
            Variable::float64("motor_angle", vr::MOTOR_ANGLE, |m: &HarmonicDriveFmu| {
                m.inputs.motor_angle
            })
            .set_f64(|m, x| m.inputs.motor_angle = x)
            .input()
            .unit("rad")
            .range(
                -sea_physics::input_limits::ANGLE,
                sea_physics::input_limits::ANGLE,
            )
            .describe("Wave generator (motor shaft) angle"),
            Variable::float64("motor_speed", vr::MOTOR_SPEED, |m: &HarmonicDriveFmu| {
                m.inputs.motor_speed
            })
            .set_f64(|m, x| m.inputs.motor_speed = x)
            .input()
            .unit("rad/s")
            .range(
                -sea_physics::input_limits::SPEED,
                sea_physics::input_limits::SPEED,
            )
            .describe("Wave generator (motor shaft) speed"),
            Variable::float64(
                "output_torque",
                vr::OUTPUT_TORQUE,
                |m: &HarmonicDriveFmu| m.inputs.output_torque,
            )
            .set_f64(|m, x| m.inputs.output_torque = x)
            .input()
            .unit("N.m")
            .range(
                -sea_physics::input_limits::TORQUE,
                sea_physics::input_limits::TORQUE,
            )
            .describe(
                "Torque the spring exerts on the output flange; positive opposes positive rotation",
            ),
            Variable::float64("output_angle", vr::OUTPUT_ANGLE, |m: &HarmonicDriveFmu| {
                m.out.output_angle
            })
            .output()
            .unit("rad")
            .depends_on(&[vr::MOTOR_ANGLE])
            .describe("Output flange angle = motor angle / N"),
            Variable::float64("output_speed", vr::OUTPUT_SPEED, |m: &HarmonicDriveFmu| {
                m.out.output_speed
            })
            .output()
            .unit("rad/s")
            .depends_on(&[vr::MOTOR_SPEED])
            .describe("Output flange speed = motor speed / N"),
            Variable::float64("shaft_torque", vr::SHAFT_TORQUE, |m: &HarmonicDriveFmu| {
                m.out.shaft_torque
            })
            .output()
            .unit("N.m")
            .depends_on(&[vr::MOTOR_SPEED, vr::OUTPUT_TORQUE])
            .describe("Load torque reflected onto the motor shaft, losses included"),
            Variable::float64("power_loss", vr::POWER_LOSS, |m: &HarmonicDriveFmu| {
                m.out.power_loss
            })
            .output()
            .unit("W")
            .depends_on(&[vr::MOTOR_SPEED, vr::OUTPUT_TORQUE])
            .describe("Power dissipated in the gear"),
            Variable::float64("efficiency", vr::EFFICIENCY, |m: &HarmonicDriveFmu| {
                m.out.efficiency
            })
            .output()
            .depends_on(&[vr::OUTPUT_TORQUE])
            .describe(
                "Efficiency at the present output torque (K-V curve times the nominal efficiency)",
            ),
        ];
        v.extend_from_slice(OVERRIDABLE_VARIABLES);
        v
    });

impl FmuModel for HarmonicDriveFmu {
    const MODEL_IDENTIFIER: &'static str = "HarmonicDrive";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-HarmonicDrive-0.1.0-1}";
    const DESCRIPTION: &'static str = "Harmonic Drive CSD-17-2A-100: ratio 100, torque-dependent efficiency, losses against the power flow";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");

    fn new() -> Self {
        let params = HarmonicDriveParams::csd_17_2a_100();
        HarmonicDriveFmu {
            overrides: vec![None; OVERRIDABLE_FIELDS.len()],
            gear: HarmonicDrive::new(params.clone()).expect("the CSD-17 preset is valid"),
            params,
            inputs: HarmonicDriveInputs::default(),
            out: HarmonicDriveOutputs::default(),
        }
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        self.params
            .validate()
            .map_err(|e| fmu_export::param_error!(e))
    }

    fn initialize(&mut self, _ctx: &mut Context) -> Result<(), ModelError> {
        self.gear =
            HarmonicDrive::new(self.params.clone()).map_err(|e| fmu_export::param_error!(e))?;
        Ok(())
    }

    fn update_outputs(&mut self) {
        self.out = self.gear.outputs(&self.inputs);
    }

    fn do_step(&mut self, _ctx: &mut Context, _t: f64, _h: f64) -> Result<StepResult, ModelError> {
        // No state: the outputs follow the inputs (update_outputs).
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(HarmonicDriveFmu);
fmu_export::model_description_tests!(HarmonicDriveFmu);
