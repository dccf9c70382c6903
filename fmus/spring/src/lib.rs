//! Spring FMU: the compliant element of the SEA and its torque sensing, from
//! `sea_physics::spring` and `sea_physics::encoder`.
//!
//! `torque` is the physical spring torque; `sensed_torque` is what the bench computes: two
//! AksIM-2 readings (18 bit parallel on EC90 actuators, 20 bit specular on EC45), converted
//! to rad, wrapped to [−π, π], combined into Δθ and multiplied by `configured_stiffness`.

use fmu_export::{
    Context, EnumItems, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable,
};
use sea_physics::{
    EncoderMounting, Spring, SpringInputs, SpringOutputs, SpringParams, SpringPreset,
};
use serde::{Deserialize, Serialize};

/// Value references, named (as the Reference FMUs' `config.h`). 0 is `time`; the
/// overridable constants keep their numbers in the `overridable_parameters!` table.
pub mod vr {
    pub const GEAR_ANGLE: u32 = 1;
    pub const GEAR_SPEED: u32 = 2;
    pub const LOAD_ANGLE: u32 = 3;
    pub const LOAD_SPEED: u32 = 4;
    pub const TORQUE: u32 = 10;
    pub const DEFLECTION: u32 = 11;
    pub const DEFLECTION_RATE: u32 = 12;
    pub const SENSED_DEFLECTION: u32 = 13;
    pub const SENSED_TORQUE: u32 = 14;
    pub const GEAR_ENCODER_TICKS: u32 = 15;
    pub const LOAD_ENCODER_TICKS: u32 = 16;
    pub const POTENTIAL_ENERGY: u32 = 17;
    pub const DISSIPATED_ENERGY: u32 = 18;
    pub const PRESET: u32 = 100;
    pub const ENCODER_BITS: u32 = 120;
    pub const LOAD_ENCODER_MOUNTING: u32 = 121;
}

pub static SPRING_PRESET: EnumItems<SpringPreset> = EnumItems {
    variants: &[
        SpringPreset::Sta,
        SpringPreset::Spt2p,
        SpringPreset::Spt1p,
        SpringPreset::Fsj45a01,
        SpringPreset::Fsj45a02,
        SpringPreset::Fsj45a03,
        SpringPreset::Fsj45a04,
    ],
    ty: EnumType {
        name: "SpringPreset",
        description: "Compliant element (thesis Table 2.6 and Tables 3.5-3.8)",
        items: &[
            ("STA", 1, "steel star, EC90, 1073 N.m/rad"),
            ("SPT2P", 2, "titanium spiral two pins, EC90, 385 N.m/rad"),
            ("SPT1P", 3, "titanium spiral single pin, EC45, 988 N.m/rad"),
            ("FSJ45A01", 4, "3-dof bench joint 1, 901.52 N.m/rad"),
            ("FSJ45A02", 5, "3-dof bench joint 2, 838.02 N.m/rad"),
            ("FSJ45A03", 6, "3-dof bench joint 3, 950.05 N.m/rad"),
            ("FSJ45A04", 7, "3-dof bench joint 4, 987.14 N.m/rad"),
        ],
    },
};

pub static ENCODER_MOUNTING: EnumItems<EncoderMounting> = EnumItems {
    variants: &[EncoderMounting::Parallel, EncoderMounting::Specular],
    ty: EnumType {
        name: "EncoderMounting",
        description: "How the load-side encoder faces the gear-side one",
        items: &[
            (
                "parallel",
                1,
                "reads +theta: delta = reading1 - reading2 (EC90 actuators)",
            ),
            (
                "specular",
                2,
                "reads -theta: delta = reading1 + reading2 (EC45 actuators)",
            ),
        ],
    },
};

fmu_export::overridable_parameters! {
    model: SpringFmu, params: SpringParams;
    0 => stiffness, 101, "N.m/rad", "Torsional stiffness K (preset: Table 2.6 / Tables 3.5-3.8)";
    1 => damping, 102, "N.m.s/rad", "Viscous damping across the spring";
    2 => hysteresis_torque, 103, "N.m", "Dahl hysteresis half-width (0 = no hysteresis)";
    3 => hysteresis_stiffness, 104, "N.m/rad", "Dahl initial slope (default: the stiffness)";
    4 => configured_stiffness, 105, "N.m/rad", "Stiffness the bench uses for tau = K*delta (default: the stiffness)";
    5 => gear_encoder_offset, 106, "rad", "Zero offset of the gear-side encoder";
    6 => load_encoder_offset, 107, "rad", "Zero offset of the load-side encoder";
}

#[derive(Clone, Serialize, Deserialize)]
pub struct SpringFmu {
    preset: SpringPreset,
    overrides: Vec<Option<f64>>,
    /// `None`: the preset's (18 bit on EC90 springs, 20 bit on EC45 ones).
    encoder_bits: Option<i32>,
    mounting: Option<EncoderMounting>,
    params: SpringParams,
    inputs: SpringInputs,
    spring: Spring,
    out: SpringOutputs,
}

impl SpringFmu {
    fn resolve(&mut self) {
        let mut p = SpringParams::preset(self.preset);
        let preset_k = p.stiffness;
        fmu_export::apply_overrides(&mut p, OVERRIDABLE_FIELDS, &self.overrides);
        // Derived defaults follow an overridden stiffness unless set themselves.
        if self.overrides[3].is_none() && p.hysteresis_stiffness == preset_k {
            p.hysteresis_stiffness = p.stiffness;
        }
        if self.overrides[4].is_none() && p.configured_stiffness == preset_k {
            p.configured_stiffness = p.stiffness;
        }
        if let Some(bits) = self.encoder_bits {
            // Out-of-range values are kept so validate() can name them.
            p.encoder_bits = u32::try_from(bits).unwrap_or(0);
        }
        if let Some(m) = self.mounting {
            p.load_encoder_mounting = m;
        }
        self.params = p;
        if let Ok(s) = Spring::new(self.params.clone()) {
            self.spring = s;
        }
    }
    fn set_override(&mut self, index: usize, value: f64) {
        self.overrides[index] = Some(value);
        self.resolve();
    }
}

pub const GEAR_ANGLE: u32 = vr::GEAR_ANGLE;
pub const GEAR_SPEED: u32 = vr::GEAR_SPEED;
pub const LOAD_ANGLE: u32 = vr::LOAD_ANGLE;
pub const LOAD_SPEED: u32 = vr::LOAD_SPEED;

static VARIABLES: std::sync::LazyLock<Vec<Variable<SpringFmu>>> = std::sync::LazyLock::new(|| {
    let mut v = vec![
        Variable::float64("gear_angle", vr::GEAR_ANGLE, |m: &SpringFmu| m.inputs.gear_angle)
            .set_f64(|m, x| m.inputs.gear_angle = x)
            .input()
            .unit("rad")
            .range(-sea_physics::input_limits::ANGLE, sea_physics::input_limits::ANGLE)
            .describe("Gear output (spring input side) angle"),
        Variable::float64("gear_speed", vr::GEAR_SPEED, |m: &SpringFmu| m.inputs.gear_speed)
            .set_f64(|m, x| m.inputs.gear_speed = x)
            .input()
            .unit("rad/s")
            .range(-sea_physics::input_limits::SPEED, sea_physics::input_limits::SPEED)
            .describe("Gear output speed"),
        Variable::float64("load_angle", vr::LOAD_ANGLE, |m: &SpringFmu| m.inputs.load_angle)
            .set_f64(|m, x| m.inputs.load_angle = x)
            .input()
            .unit("rad")
            .range(-sea_physics::input_limits::ANGLE, sea_physics::input_limits::ANGLE)
            .describe("Load-side angle"),
        Variable::float64("load_speed", vr::LOAD_SPEED, |m: &SpringFmu| m.inputs.load_speed)
            .set_f64(|m, x| m.inputs.load_speed = x)
            .input()
            .unit("rad/s")
            .range(-sea_physics::input_limits::SPEED, sea_physics::input_limits::SPEED)
            .describe("Load-side speed"),
        Variable::float64("torque", vr::TORQUE, |m: &SpringFmu| m.out.torque)
            .output()
            .unit("N.m")
            .depends_on(&[vr::GEAR_ANGLE, vr::GEAR_SPEED, vr::LOAD_ANGLE, vr::LOAD_SPEED])
            .describe("Physical spring torque K*delta + c*delta_rate + hysteresis (acts against the gear, drives the load)"),
        Variable::float64("deflection", vr::DEFLECTION, |m: &SpringFmu| m.out.deflection)
            .output()
            .unit("rad")
            .depends_on(&[vr::GEAR_ANGLE, vr::LOAD_ANGLE])
            .describe("True deflection gear_angle - load_angle"),
        Variable::float64("deflection_rate", vr::DEFLECTION_RATE, |m: &SpringFmu| m.out.deflection_rate)
            .output()
            .unit("rad/s")
            .depends_on(&[vr::GEAR_SPEED, vr::LOAD_SPEED])
            .describe("Deflection rate"),
        Variable::float64("sensed_deflection", vr::SENSED_DEFLECTION, |m: &SpringFmu| m.out.sensed_deflection)
            .output()
            .unit("rad")
            .depends_on(&[vr::GEAR_ANGLE, vr::LOAD_ANGLE])
            .describe("Deflection from the two quantised, wrapped AksIM-2 readings"),
        Variable::float64("sensed_torque", vr::SENSED_TORQUE, |m: &SpringFmu| m.out.sensed_torque)
            .output()
            .unit("N.m")
            .depends_on(&[vr::GEAR_ANGLE, vr::LOAD_ANGLE])
            .describe("Torque as the bench senses it: configured_stiffness * sensed_deflection"),
        Variable::int32("gear_encoder_ticks", vr::GEAR_ENCODER_TICKS, |m: &SpringFmu| m.out.gear_encoder_ticks as i32)
            .output()
            .discrete()
            .depends_on(&[vr::GEAR_ANGLE])
            .describe("Raw gear-side encoder reading [ticks]"),
        Variable::int32("load_encoder_ticks", vr::LOAD_ENCODER_TICKS, |m: &SpringFmu| m.out.load_encoder_ticks as i32)
            .output()
            .discrete()
            .depends_on(&[vr::LOAD_ANGLE])
            .describe("Raw load-side encoder reading [ticks]"),
        Variable::float64("potential_energy", vr::POTENTIAL_ENERGY, |m: &SpringFmu| m.out.potential_energy)
            .output()
            .unit("J")
            .depends_on(&[vr::GEAR_ANGLE, vr::LOAD_ANGLE])
            .describe("Elastic energy K*delta^2/2"),
        Variable::float64("dissipated_energy", vr::DISSIPATED_ENERGY, |m: &SpringFmu| m.out.dissipated_energy)
            .output()
            .unit("J")
            .describe("Energy dissipated by hysteresis since the start"),
        Variable::enumeration("preset", vr::PRESET, &SPRING_PRESET.ty, |m: &SpringFmu| {
            SPRING_PRESET.value_of(m.preset)
        })
        .set_i32(|m, v| {
            if let Some(preset) = SPRING_PRESET.from_value(v) {
                m.preset = preset;
                m.resolve();
            }
        })
            .parameter()
            .describe("Compliant element preset; values not set explicitly come from it"),
        Variable::int32("encoder_bits", vr::ENCODER_BITS, |m: &SpringFmu| m.params.encoder_bits as i32)
            .set_i32(|m, v| {
                m.encoder_bits = Some(v);
                m.resolve();
            })
            .parameter()
            .int_range(8, 24)
            .describe("AksIM-2 resolution in bits (preset: 18 on EC90 springs, 20 on EC45 ones)"),
        Variable::enumeration("load_encoder_mounting", vr::LOAD_ENCODER_MOUNTING, &ENCODER_MOUNTING.ty, |m: &SpringFmu| {
            ENCODER_MOUNTING.value_of(m.params.load_encoder_mounting)
        })
        .set_i32(|m, v| {
            if let Some(mounting) = ENCODER_MOUNTING.from_value(v) {
                m.mounting = Some(mounting);
                m.resolve();
            }
        })
        .parameter()
        .describe("Mounting of the load-side encoder (preset: parallel on EC90, specular on EC45)"),
    ];
    v.extend_from_slice(OVERRIDABLE_VARIABLES);
    v
});

impl FmuModel for SpringFmu {
    const MODEL_IDENTIFIER: &'static str = "Spring";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-Spring-0.1.0-2}";
    const DESCRIPTION: &'static str = "SEA torsional compliant element (STA, SPT2P, SPT1P, FSJ45A01-04) with AksIM-2 encoder-pair torque sensing";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");

    fn new() -> Self {
        let params = SpringParams::preset(SpringPreset::Spt1p);
        SpringFmu {
            preset: SpringPreset::Spt1p,
            overrides: vec![None; OVERRIDABLE_FIELDS.len()],
            encoder_bits: None,
            mounting: None,
            spring: Spring::new(params.clone()).expect("the SPT1P preset is valid"),
            params,
            inputs: SpringInputs::default(),
            out: SpringOutputs::default(),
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
        self.spring = Spring::new(self.params.clone()).map_err(|e| fmu_export::param_error!(e))?;
        Ok(())
    }

    fn update_outputs(&mut self) {
        self.out = self.spring.outputs(&self.inputs);
    }

    fn validate_state(&self) -> Result<(), ModelError> {
        // A restored state must run the spring its declared parameters describe.
        if self.spring.params() != &self.params {
            return Err(ModelError::Failed(
                "the spring's constants differ from its declared parameters".into(),
            ));
        }
        Ok(())
    }

    fn do_step(&mut self, _ctx: &mut Context, _t: f64, h: f64) -> Result<StepResult, ModelError> {
        self.spring.step(&self.inputs, h);
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(SpringFmu);
fmu_export::model_description_tests!(SpringFmu);
