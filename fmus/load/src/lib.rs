//! Load FMU: the far side of the SEA spring on the single-actuator bench (thesis §2.4.1,
//! §3.1, Table 3.1, Table 2.7), from `sea_physics::load`.
//!
//! `mode` picks the load: the wall (infinite inertia; rigid, or through a compliant
//! fixture when `fixture_stiffness` > 0), the finite inertial load (`finite_load`: the
//! 3 kg mass on the 0.6 m steel rod, or the Table 2.7 load body) under gravity, the free
//! load (attached parts only) and a constant resistive torque (Table 3.1). Every constant
//! is a parameter; a value the user sets replaces the mode's preset.
//!
//! Input: the spring torque (positive drives the load forward). Outputs: load angle,
//! speed, acceleration and the reaction torque (on the wall: what the wall/torsiometer
//! supplies; otherwise gravity + resistive torque).

use fmu_export::{
    Context, EnumItems, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable,
};
use sea_physics::{Load, LoadInputs, LoadMode, LoadOutputs, LoadParams, LoadState};
use serde::{Deserialize, Serialize};

/// Value references, named (as the Reference FMUs' `config.h`). 0 is `time`; the
/// overridable constants keep their numbers in the `overridable_parameters!` table.
pub mod vr {
    pub const TORQUE: u32 = 1;
    pub const ANGLE: u32 = 10;
    pub const SPEED: u32 = 11;
    pub const ACCELERATION: u32 = 12;
    pub const REACTION_TORQUE: u32 = 13;
    pub const GRAVITY_TORQUE: u32 = 14;
    pub const KINETIC_ENERGY: u32 = 15;
    pub const POTENTIAL_ENERGY: u32 = 16;
    pub const INERTIA: u32 = 17;
    pub const MODE: u32 = 100;
    pub const FINITE_LOAD: u32 = 120;
    pub const GRAVITY: u32 = 121;
    pub const INITIAL_ANGLE: u32 = 122;
    pub const INITIAL_SPEED: u32 = 123;
}

pub static LOAD_MODE: EnumItems<LoadMode> = EnumItems {
    variants: &[
        LoadMode::Wall,
        LoadMode::FiniteInertia,
        LoadMode::Free,
        LoadMode::ConstantTorque,
    ],
    ty: EnumType {
        name: "LoadMode",
        description: "Load attached to the spring's far side",
        items: &[
            (
                "wall",
                1,
                "infinite inertia: far side held at zero (or on the fixture stiffness)",
            ),
            (
                "finite_inertia",
                2,
                "mass on a rod under gravity (see finite_load)",
            ),
            ("free", 3, "only the attached parts' inertia"),
            (
                "constant_torque",
                4,
                "constant resistive torque plus the attached inertia (Table 3.1)",
            ),
        ],
    },
};

/// The body of the finite inertial load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FiniteLoad {
    /// 3 kg at the end of the 0.6 m steel rod (thesis 3.1.2).
    RodAndMass,
    /// The 6.5 kg load body of the multibody model (Table 2.7).
    Table27LoadBody,
}

pub static FINITE_LOAD: EnumItems<FiniteLoad> = EnumItems {
    variants: &[FiniteLoad::RodAndMass, FiniteLoad::Table27LoadBody],
    ty: EnumType {
        name: "FiniteLoad",
        description: "Body of the finite inertial load",
        items: &[
            (
                "rod_and_mass",
                1,
                "3 kg at the end of a 0.6 m steel rod (thesis 3.1.2)",
            ),
            (
                "table_2_7_load_body",
                2,
                "6.5 kg load body of the multibody model (Table 2.7)",
            ),
        ],
    },
};

fmu_export::overridable_parameters! {
    model: LoadFmu, params: LoadParams;
    0 => mass, 101, "kg", "Point mass at the rod end (3.1.2: 3 kg)";
    1 => mass_distance, 102, "m", "Distance of the mass's centre from the joint axis (3.1.2: 0.6 m)";
    2 => mass_inertia, 103, "kg.m2", "The mass's own inertia about its centre";
    3 => rod_length, 104, "m", "Rod length (3.1.2: 0.6 m)";
    4 => rod_mass, 105, "kg", "Rod mass (assumed solid steel, 12 mm diameter: 0.533 kg)";
    5 => gravity_acceleration, 106, "m/s2", "Gravitational acceleration";
    6 => axis_tilt, 107, "rad", "Tilt of the joint axis from horizontal (0: full pendulum)";
    7 => attached_inertia, 108, "kg.m2", "Inertia of the parts turning with the load side (assumed 0.01)";
    8 => resistive_torque, 109, "N.m", "Resistive torque in constant_torque mode (Table 3.1: 0, 25, 15, 35)";
    9 => fixture_stiffness, 110, "N.m/rad", "Wall mode: stiffness of the fixture to ground (0: rigid wall)";
    10 => fixture_damping, 111, "N.m.s/rad", "Wall mode: damping of the fixture";
    11 => internal_step, 112, "s", "Fixed internal RK4 step";
}

#[derive(Clone, Serialize, Deserialize)]
pub struct LoadFmu {
    mode: LoadMode,
    finite_load: FiniteLoad,
    overrides: Vec<Option<f64>>,
    gravity: Option<bool>,
    initial_angle: f64,
    initial_speed: f64,
    params: LoadParams,
    inputs: LoadInputs,
    load: Load,
    out: LoadOutputs,
}

impl LoadFmu {
    fn resolve(&mut self) {
        let mut p = match self.finite_load {
            FiniteLoad::Table27LoadBody => LoadParams::table_2_7_load_body(),
            FiniteLoad::RodAndMass => LoadParams::bench_pendulum(),
        };
        p.mode = self.mode;
        fmu_export::apply_overrides(&mut p, OVERRIDABLE_FIELDS, &self.overrides);
        if let Some(g) = self.gravity {
            p.gravity = g;
        }
        self.params = p;
    }
    fn set_override(&mut self, index: usize, value: f64) {
        self.overrides[index] = Some(value);
        self.resolve();
    }
    fn rebuild(&mut self) -> Result<(), ParamError> {
        self.load = Load::new(self.params.clone()).map_err(|e| fmu_export::param_error!(e))?;
        self.load.set_state(LoadState {
            angle: self.initial_angle,
            speed: self.initial_speed,
        });
        Ok(())
    }
}

pub const TORQUE: u32 = vr::TORQUE;

static VARIABLES: std::sync::LazyLock<Vec<Variable<LoadFmu>>> = std::sync::LazyLock::new(|| {
    let mut v = vec![
        Variable::float64("torque", vr::TORQUE, |m: &LoadFmu| m.inputs.spring_torque)
            .set_f64(|m, x| m.inputs.spring_torque = x)
            .input()
            .unit("N.m")
            .range(-sea_physics::input_limits::TORQUE, sea_physics::input_limits::TORQUE)
            .describe("Spring torque on the load (positive drives it forward)"),
        Variable::float64("angle", vr::ANGLE, |m: &LoadFmu| m.out.angle)
            .output()
            .unit("rad")
            .describe("Load-side angle (0: rod hanging straight down)"),
        Variable::float64("speed", vr::SPEED, |m: &LoadFmu| m.out.speed)
            .output()
            .unit("rad/s")
            .describe("Load-side speed"),
        Variable::float64("acceleration", vr::ACCELERATION, |m: &LoadFmu| m.out.acceleration)
            .output()
            .unit("rad/s2")
            .depends_on(&[vr::TORQUE])
            .describe("Load-side acceleration"),
        Variable::float64("reaction_torque", vr::REACTION_TORQUE, |m: &LoadFmu| m.out.reaction_torque)
            .output()
            .unit("N.m")
            .depends_on(&[vr::TORQUE])
            .describe("Wall: torque the wall (fixture, torsiometer) supplies; otherwise gravity + resistive torque"),
        Variable::float64("gravity_torque", vr::GRAVITY_TORQUE, |m: &LoadFmu| m.out.gravity_torque)
            .output()
            .unit("N.m")
            .describe("Gravity torque m*g*l_cg*sin(angle)*cos(axis_tilt), opposing positive angle"),
        Variable::float64("kinetic_energy", vr::KINETIC_ENERGY, |m: &LoadFmu| m.out.kinetic_energy)
            .output()
            .unit("J")
            .describe("Kinetic energy of the moving load side"),
        Variable::float64("potential_energy", vr::POTENTIAL_ENERGY, |m: &LoadFmu| m.out.potential_energy)
            .output()
            .unit("J")
            .describe("Potential energy: gravity, resistive torque work, fixture spring"),
        Variable::float64("inertia", vr::INERTIA, |m: &LoadFmu| {
            if m.params.mode == LoadMode::Wall {
                m.params.attached_inertia
            } else {
                m.params.inertia()
            }
        })
        .output()
        .unit("kg.m2")
        .describe("Moving inertia about the joint axis (wall: the attached parts on the fixture)"),
        Variable::enumeration("mode", vr::MODE, &LOAD_MODE.ty, |m: &LoadFmu| {
            LOAD_MODE.value_of(m.mode)
        })
        .set_i32(|m, v| {
            if let Some(mode) = LOAD_MODE.from_value(v) {
                m.mode = mode;
                m.resolve();
            }
        })
            .parameter()
            .describe("Load mode"),
        Variable::enumeration("finite_load", vr::FINITE_LOAD, &FINITE_LOAD.ty, |m: &LoadFmu| {
            FINITE_LOAD.value_of(m.finite_load)
        })
        .set_i32(|m, v| {
            if let Some(body) = FINITE_LOAD.from_value(v) {
                m.finite_load = body;
                m.resolve();
            }
        })
            .parameter()
            .describe("Body of the finite inertial load; constants not set explicitly come from it"),
        Variable::boolean("gravity", vr::GRAVITY, |m: &LoadFmu| m.params.gravity)
            .set_bool(|m, v| {
                m.gravity = Some(v);
                m.resolve();
            })
            .parameter()
            .describe("Whether gravity acts (finite_inertia mode)"),
        Variable::float64("initial_angle", vr::INITIAL_ANGLE, |m: &LoadFmu| m.initial_angle)
            .set_f64(|m, v| m.initial_angle = v)
            .parameter()
            .unit("rad")
            .describe("Load angle at the start (ignored on a rigid wall)"),
        Variable::float64("initial_speed", vr::INITIAL_SPEED, |m: &LoadFmu| m.initial_speed)
            .set_f64(|m, v| m.initial_speed = v)
            .parameter()
            .unit("rad/s")
            .describe("Load speed at the start (ignored on a rigid wall)"),
    ];
    v.extend_from_slice(OVERRIDABLE_VARIABLES);
    v
});

impl FmuModel for LoadFmu {
    const MODEL_IDENTIFIER: &'static str = "Load";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-Load-0.1.0-2}";
    const DESCRIPTION: &'static str = "SEA bench load: wall (rigid or on a compliant fixture), 3 kg pendulum on a 0.6 m rod, free, constant resistive torque";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");

    fn new() -> Self {
        let mut m = LoadFmu {
            mode: LoadMode::Wall,
            finite_load: FiniteLoad::RodAndMass,
            overrides: vec![None; OVERRIDABLE_FIELDS.len()],
            gravity: None,
            initial_angle: 0.0,
            initial_speed: 0.0,
            params: LoadParams::wall(),
            inputs: LoadInputs::default(),
            load: Load::new(LoadParams::wall()).expect("the wall preset is valid"),
            out: LoadOutputs::default(),
        };
        m.resolve();
        m
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        self.params
            .validate()
            .map_err(|e| fmu_export::param_error!(e))?;
        // mode and finite_load are enums: the export layer refuses non-items when set.
        // initial_angle/initial_speed: any finite value (the export layer rejects NaN/inf).
        Ok(())
    }

    fn initialize(&mut self, _ctx: &mut Context) -> Result<(), ModelError> {
        self.rebuild()?;
        Ok(())
    }

    fn update_outputs(&mut self) {
        self.out = self.load.outputs(&self.inputs);
    }

    fn validate_state(&self) -> Result<(), ModelError> {
        // A restored state must run the load its declared parameters describe.
        if self.load.params() != &self.params {
            return Err(ModelError::Failed(
                "the load's constants differ from its declared parameters".into(),
            ));
        }
        Ok(())
    }

    fn do_step(&mut self, _ctx: &mut Context, _t: f64, h: f64) -> Result<StepResult, ModelError> {
        sea_physics::check_substeps(h, self.params.internal_step).map_err(ModelError::Failed)?;
        self.load.step(&self.inputs, h);
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(LoadFmu);
fmu_export::model_description_tests!(LoadFmu);
