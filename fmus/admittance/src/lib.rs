//! Admittance FMU: joint-space admittance control, from `exo_control::admittance`.
//!
//! # Interface (per joint i = 1..3; a 2-dof chain uses joints 1 and 2)
//!
//! | variable | causality | unit | meaning |
//! |---|---|---|---|
//! | `theta_ik_i` | input | rad | target from the inverse kinematics (AnfisIK.q_i / Trajectory.q_i) |
//! | `sensed_deflection_i` | input | rad | `Spring.sensed_deflection` (gear − link) |
//! | `q_i` | input | rad | joint angle for the gravity model (ArmDynamics.q_i); unused with offsets |
//! | `theta_ctrl_i` | output | rad | θ_ik + θ_dyn inside the stops → `Drive.target_position` |
//! | `theta_ctrl_increments_i` | output (Int32) | incr | the same from the lower stop → `Drive.target_increments` |
//! | `theta_dyn_i` | output (state) | rad | admittance displacement, within ±theta_dyn_limit |
//! | `user_torque_i` | output | N·m | τ_structure − K_spring·Δθ |
//! | `structure_torque_i` | output | N·m | the offset or g(q) subtracted |
//! | `clamped_i` | output (Boolean) | — | θ_dyn or θ_ctrl at a limit |
//!
//! Parameters: `preset` (viscous / viscous_elastic, default viscous_elastic), tunable
//! `damping_i` [N·m·s/rad], `stiffness_i` [N·m/rad], `inertia_i` [kg·m²] (preset values unless
//! set), `spring_stiffness_i` [N·m/rad] (default 988, the Spring FMU's SPT1P; set it to the
//! Spring's `configured_stiffness`), `structure_compensation` (offset / gravity_model),
//! tunable `structure_torque_offset_i` [N·m] (default 0), `chain` (stops and gravity model;
//! default spherical), `tip_mass` \[kg\] (gravity model, default 3), `theta_dyn_limit` \[rad\]
//! (default 20°), `increments_per_revolution` (default 819200, EC45).

use arm_dynamics::{ArmModel, ArmParams};
use exo_control::{
    Admittance, AdmittanceGains, AdmittanceInputs, AdmittancePreset, EC45_INCREMENTS_PER_REV,
    THETA_DYN_LIMIT, user_torque,
};
use fmu_export::{Context, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable};
use kinematics::{Builtin, CHAIN_ITEMS, Chain};
use serde::{Deserialize, Serialize};

/// Value references (per-joint ones: base + joint index 0..2).
pub mod vr {
    pub const THETA_IK: u32 = 1;
    pub const SENSED_DEFLECTION: u32 = 4;
    pub const Q: u32 = 7;
    pub const THETA_CTRL: u32 = 10;
    pub const THETA_CTRL_INCREMENTS: u32 = 13;
    pub const THETA_DYN: u32 = 16;
    pub const USER_TORQUE: u32 = 19;
    pub const CLAMPED: u32 = 22;
    pub const STRUCTURE_TORQUE: u32 = 25;
    pub const PRESET: u32 = 100;
    pub const STRUCTURE_COMPENSATION: u32 = 101;
    pub const CHAIN: u32 = 102;
    pub const THETA_DYN_LIMIT: u32 = 103;
    pub const INCREMENTS_PER_REVOLUTION: u32 = 104;
    pub const TIP_MASS: u32 = 105;
    pub const DAMPING: u32 = 110;
    pub const STIFFNESS: u32 = 113;
    pub const INERTIA: u32 = 116;
    pub const SPRING_STIFFNESS: u32 = 120;
    pub const STRUCTURE_TORQUE_OFFSET: u32 = 123;
}

pub static PRESET: EnumType = EnumType {
    name: "AdmittancePreset",
    description: "Admittance presets of thesis section 3.4",
    items: &[
        ("viscous", 1, "K = 0, beta = 20, 20, 20 N.m.s/rad"),
        (
            "viscous_elastic",
            2,
            "beta = 15, 15, 10 N.m.s/rad, K = 10, 15, 16 N.m/rad",
        ),
    ],
};

pub static COMPENSATION: EnumType = EnumType {
    name: "StructureCompensation",
    description: "What is subtracted from K_spring * delta to get the user torque",
    items: &[
        ("offset", 1, "constant structure_torque_offset_i (thesis)"),
        (
            "gravity_model",
            2,
            "g(q) of the chain with the ArmDynamics defaults and tip_mass",
        ),
    ],
};

pub static CHAIN_SELECT: EnumType = EnumType {
    name: "ChainSelect",
    description: "Built-in exoskeleton chain (thesis Tables 2.8-2.14)",
    items: CHAIN_ITEMS,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
enum PresetItem {
    Viscous = 1,
    ViscousElastic = 2,
}

impl PresetItem {
    fn from_i32(v: i32) -> Option<Self> {
        match v {
            1 => Some(Self::Viscous),
            2 => Some(Self::ViscousElastic),
            _ => None,
        }
    }
    fn preset(self) -> AdmittancePreset {
        match self {
            Self::Viscous => AdmittancePreset::Viscous,
            Self::ViscousElastic => AdmittancePreset::ViscousElastic,
        }
    }
}

const OFFSET: i32 = 1;
const GRAVITY_MODEL: i32 = 2;
const SPHERICAL: i32 = 3;

#[derive(Clone, Serialize, Deserialize)]
pub struct AdmittanceFmu {
    preset: i32,
    compensation: i32,
    chain: i32,
    theta_dyn_limit: f64,
    increments_per_revolution: f64,
    tip_mass: f64,
    /// Overrides of (inertia, damping, stiffness) per joint.
    gain_overrides: [[Option<f64>; 3]; 3],
    spring_stiffness: [f64; 3],
    structure_offset: [f64; 3],
    theta_ik: [f64; 3],
    sensed_deflection: [f64; 3],
    q: [f64; 3],
    stops: Vec<(f64, f64)>,
    filters: Vec<Admittance>,
    gravity_model: Option<ArmModel>,
    /// g(q) of the last `q` it was computed for: `do_step` and the following
    /// `update_outputs` see the same `q`, so the gravity model runs once per step.
    #[serde(skip)]
    gravity_cache: Option<([f64; 3], [f64; 3])>,
    #[serde(skip)]
    out: Outputs,
}

#[derive(Clone, Copy, Default)]
struct Outputs {
    theta_ctrl: [f64; 3],
    increments: [i32; 3],
    theta_dyn: [f64; 3],
    user_torque: [f64; 3],
    structure: [f64; 3],
    clamped: [bool; 3],
}

fn chain_of(item: i32) -> Chain {
    Builtin::from_item(item)
        .unwrap_or(Builtin::ThreeDof)
        .chain()
}

impl AdmittanceFmu {
    fn dof(&self) -> usize {
        self.stops.len()
    }

    fn gains(&self, i: usize) -> AdmittanceGains {
        let preset = PresetItem::from_i32(self.preset).unwrap_or(PresetItem::ViscousElastic);
        let mut g = preset.preset().gains(i);
        let o = self.gain_overrides[i];
        g.inertia = o[0].unwrap_or(g.inertia);
        g.damping = o[1].unwrap_or(g.damping);
        g.stiffness = o[2].unwrap_or(g.stiffness);
        g
    }

    /// Rebuilds stops, filters and gravity model from the parameters (state reset).
    fn rebuild(&mut self) -> Result<(), exo_control::ParamError> {
        let chain = chain_of(self.chain);
        self.stops = chain.limits().iter().map(|l| (l.lower, l.upper)).collect();
        let mut filters = Vec::with_capacity(self.stops.len());
        for i in 0..self.stops.len() {
            let g = self.gains(i);
            g.validate(i)?;
            filters.push(Admittance::new(g, self.stops[i], self.theta_dyn_limit)?);
        }
        self.filters = filters;
        let mut p = ArmParams::defaults_for(&chain);
        if let Some(last) = p.bodies.last_mut() {
            last.mass = self.tip_mass;
        }
        self.gravity_model = ArmModel::new(&chain, p).ok();
        self.gravity_cache = None;
        Ok(())
    }

    fn rebuild_quietly(&mut self) {
        let _ = self.rebuild();
    }

    /// A tunable gain changed: hand the new gains to the running filters (state kept).
    fn retune(&mut self) {
        for i in 0..self.filters.len() {
            let g = self.gains(i);
            if g.validate(i).is_ok() {
                let _ = self.filters[i].set_gains(g);
            }
        }
    }

    fn structure_torques(&mut self) -> [f64; 3] {
        let n = self.dof();
        let mut s = [0.0; 3];
        if self.compensation == GRAVITY_MODEL {
            if let Some((q, g)) = self.gravity_cache
                && q == self.q
            {
                return g;
            }
            if let Some(m) = &self.gravity_model {
                // Composite masses and first moments only, no allocation: once per step.
                m.gravity_torques_into(&self.q[..n], &mut s[..n]);
            }
            self.gravity_cache = Some((self.q, s));
        } else {
            s[..n].copy_from_slice(&self.structure_offset[..n]);
        }
        s
    }
}

fn param_error(e: exo_control::ParamError) -> ParamError {
    let name = AdmittanceFmu::variables()
        .iter()
        .find(|v| v.name == e.name)
        .map_or("preset", |v| v.name);
    ParamError {
        name,
        value: e.value,
        allowed: format!("{} {}", e.name, e.allowed),
    }
}

const fn deps_of(i: u32) -> [u32; 2] {
    [vr::SENSED_DEFLECTION + i, vr::Q + i]
}
static USER_DEPS: [[u32; 2]; 3] = [deps_of(0), deps_of(1), deps_of(2)];
static CTRL_DEPS: [[u32; 1]; 3] = [[vr::THETA_IK], [vr::THETA_IK + 1], [vr::THETA_IK + 2]];
static Q_DEPS: [[u32; 1]; 3] = [[vr::Q], [vr::Q + 1], [vr::Q + 2]];

macro_rules! joint_vars {
    ($v:ident, $i:literal, $n:literal) => {
        $v.extend([
            Variable::float64(
                concat!("theta_ik_", $n),
                vr::THETA_IK + $i,
                |m: &AdmittanceFmu| m.theta_ik[$i],
            )
            .set_f64(|m, x| m.theta_ik[$i] = x)
            .input()
            .unit("rad")
            .describe(concat!("Inverse-kinematics target of joint ", $n)),
            Variable::float64(
                concat!("sensed_deflection_", $n),
                vr::SENSED_DEFLECTION + $i,
                |m: &AdmittanceFmu| m.sensed_deflection[$i],
            )
            .set_f64(|m, x| m.sensed_deflection[$i] = x)
            .input()
            .unit("rad")
            .describe(concat!(
                "Spring.sensed_deflection of joint ",
                $n,
                " (gear - link)"
            )),
            Variable::float64(concat!("q_", $n), vr::Q + $i, |m: &AdmittanceFmu| m.q[$i])
                .set_f64(|m, x| m.q[$i] = x)
                .input()
                .unit("rad")
                .describe(concat!(
                    "Joint ",
                    $n,
                    " angle for the gravity model (unused with offsets)"
                )),
            Variable::float64(
                concat!("theta_ctrl_", $n),
                vr::THETA_CTRL + $i,
                |m: &AdmittanceFmu| m.out.theta_ctrl[$i],
            )
            .output()
            .unit("rad")
            .depends_on(&CTRL_DEPS[$i])
            .describe(concat!(
                "Control target theta_ik + theta_dyn of joint ",
                $n,
                ", inside the stops"
            )),
            Variable::int32(
                concat!("theta_ctrl_increments_", $n),
                vr::THETA_CTRL_INCREMENTS + $i,
                |m: &AdmittanceFmu| m.out.increments[$i],
            )
            .output()
            .discrete()
            .depends_on(&CTRL_DEPS[$i])
            .describe(concat!(
                "theta_ctrl_",
                $n,
                " in drive increments from the lower stop"
            )),
            Variable::float64(
                concat!("theta_dyn_", $n),
                vr::THETA_DYN + $i,
                |m: &AdmittanceFmu| m.out.theta_dyn[$i],
            )
            .output()
            .unit("rad")
            .depends_on(&CTRL_DEPS[$i])
            .describe(concat!(
                "Admittance displacement of joint ",
                $n,
                " (clamped)"
            )),
            Variable::float64(
                concat!("user_torque_", $n),
                vr::USER_TORQUE + $i,
                |m: &AdmittanceFmu| m.out.user_torque[$i],
            )
            .output()
            .unit("N.m")
            .depends_on(&USER_DEPS[$i])
            .describe(concat!(
                "User torque estimate of joint ",
                $n,
                ": structure torque - K_spring * delta"
            )),
            Variable::float64(
                concat!("structure_torque_", $n),
                vr::STRUCTURE_TORQUE + $i,
                |m: &AdmittanceFmu| m.out.structure[$i],
            )
            .output()
            .unit("N.m")
            .depends_on(&Q_DEPS[$i])
            .describe(concat!(
                "Structure torque subtracted on joint ",
                $n,
                " (offset or g(q))"
            )),
            Variable::boolean(
                concat!("clamped_", $n),
                vr::CLAMPED + $i,
                |m: &AdmittanceFmu| m.out.clamped[$i],
            )
            .output()
            .discrete()
            .depends_on(&CTRL_DEPS[$i])
            .describe(concat!(
                "theta_dyn or theta_ctrl of joint ",
                $n,
                " is at a limit"
            )),
            Variable::float64(
                concat!("inertia_", $n),
                vr::INERTIA + $i,
                |m: &AdmittanceFmu| m.gains($i).inertia,
            )
            .set_f64(|m, x| {
                m.gain_overrides[$i][0] = Some(x);
                m.retune();
            })
            .tunable()
            .unit("kg.m2")
            .describe(concat!(
                "Virtual inertia J of joint ",
                $n,
                " (default 0.2; 0 = first order)"
            )),
            Variable::float64(
                concat!("damping_", $n),
                vr::DAMPING + $i,
                |m: &AdmittanceFmu| m.gains($i).damping,
            )
            .set_f64(|m, x| {
                m.gain_overrides[$i][1] = Some(x);
                m.retune();
            })
            .tunable()
            .unit("N.m.s/rad")
            .describe(concat!(
                "Damping beta of joint ",
                $n,
                " (preset unless set)"
            )),
            Variable::float64(
                concat!("stiffness_", $n),
                vr::STIFFNESS + $i,
                |m: &AdmittanceFmu| m.gains($i).stiffness,
            )
            .set_f64(|m, x| {
                m.gain_overrides[$i][2] = Some(x);
                m.retune();
            })
            .tunable()
            .unit("N.m/rad")
            .describe(concat!(
                "Stiffness K of joint ",
                $n,
                " (preset unless set; 0 = viscous)"
            )),
            Variable::float64(
                concat!("spring_stiffness_", $n),
                vr::SPRING_STIFFNESS + $i,
                |m: &AdmittanceFmu| m.spring_stiffness[$i],
            )
            .set_f64(|m, x| m.spring_stiffness[$i] = x)
            .parameter()
            .unit("N.m/rad")
            .describe(concat!(
                "K_spring of joint ",
                $n,
                " for tau = K * delta (the Spring's configured_stiffness)"
            )),
            Variable::float64(
                concat!("structure_torque_offset_", $n),
                vr::STRUCTURE_TORQUE_OFFSET + $i,
                |m: &AdmittanceFmu| m.structure_offset[$i],
            )
            .set_f64(|m, x| m.structure_offset[$i] = x)
            .tunable()
            .unit("N.m")
            .describe(concat!(
                "Constant structure torque of joint ",
                $n,
                " (structure_compensation = offset)"
            )),
        ]);
    };
}

static VARIABLES: std::sync::LazyLock<Vec<Variable<AdmittanceFmu>>> =
    std::sync::LazyLock::new(|| {
        let mut v = Vec::new();
        joint_vars!(v, 0, 1);
        joint_vars!(v, 1, 2);
        joint_vars!(v, 2, 3);
        v.extend([
            Variable::enumeration("preset", vr::PRESET, &PRESET, |m: &AdmittanceFmu| m.preset)
                .set_i32(|m, x| {
                    m.preset = x;
                    m.rebuild_quietly();
                })
                .parameter()
                .describe(
                    "Admittance preset; damping/stiffness/inertia not set explicitly come from it",
                ),
            Variable::enumeration(
                "structure_compensation",
                vr::STRUCTURE_COMPENSATION,
                &COMPENSATION,
                |m: &AdmittanceFmu| m.compensation,
            )
            .set_i32(|m, x| m.compensation = x)
            .parameter()
            .describe("Subtract a constant offset or the gravity model g(q)"),
            Variable::enumeration("chain", vr::CHAIN, &CHAIN_SELECT, |m: &AdmittanceFmu| {
                m.chain
            })
            .set_i32(|m, x| {
                m.chain = x;
                m.rebuild_quietly();
            })
            .parameter()
            .describe("Chain: mechanical stops and gravity model"),
            Variable::float64(
                "theta_dyn_limit",
                vr::THETA_DYN_LIMIT,
                |m: &AdmittanceFmu| m.theta_dyn_limit,
            )
            .set_f64(|m, x| {
                m.theta_dyn_limit = x;
                m.rebuild_quietly();
            })
            .parameter()
            .unit("rad")
            .describe("Limit of |theta_dyn| (thesis: 20 deg)"),
            Variable::float64(
                "increments_per_revolution",
                vr::INCREMENTS_PER_REVOLUTION,
                |m: &AdmittanceFmu| m.increments_per_revolution,
            )
            .set_f64(|m, x| m.increments_per_revolution = x)
            .parameter()
            .describe("Drive increments per output revolution (EC45 819200, EC90 2560000)"),
            Variable::float64("tip_mass", vr::TIP_MASS, |m: &AdmittanceFmu| m.tip_mass)
                .set_f64(|m, x| {
                    m.tip_mass = x;
                    m.rebuild_quietly();
                })
                .parameter()
                .unit("kg")
                .describe("Load at the end-effector in the gravity model (thesis: 3 kg)"),
        ]);
        v
    });

impl FmuModel for AdmittanceFmu {
    const MODEL_IDENTIFIER: &'static str = "Admittance";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-Admittance-0.1.0-1}";
    const DESCRIPTION: &'static str = "Joint-space admittance control: user torque from the spring, exact 1/(J s^2 + beta s + K) filter, +-20 deg and stop clamps";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");

    fn new() -> Self {
        let mut m = AdmittanceFmu {
            preset: PresetItem::ViscousElastic as i32,
            compensation: OFFSET,
            chain: SPHERICAL,
            theta_dyn_limit: THETA_DYN_LIMIT,
            increments_per_revolution: EC45_INCREMENTS_PER_REV,
            tip_mass: arm_dynamics::DEFAULT_TIP_LOAD,
            gain_overrides: [[None; 3]; 3],
            spring_stiffness: [988.0; 3],
            structure_offset: [0.0; 3],
            theta_ik: [0.0; 3],
            sensed_deflection: [0.0; 3],
            q: [0.0; 3],
            stops: Vec::new(),
            filters: Vec::new(),
            gravity_model: None,
            gravity_cache: None,
            out: Outputs::default(),
        };
        m.rebuild()
            .expect("default admittance parameters are valid");
        m
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        let enum_err = |name: &'static str, v: i32, allowed: &str| ParamError {
            name,
            value: f64::from(v),
            allowed: allowed.into(),
        };
        if PresetItem::from_i32(self.preset).is_none() {
            return Err(enum_err(
                "preset",
                self.preset,
                "preset must be 1 (viscous) or 2 (viscous_elastic)",
            ));
        }
        if !matches!(self.compensation, OFFSET | GRAVITY_MODEL) {
            return Err(enum_err(
                "structure_compensation",
                self.compensation,
                "must be 1 (offset) or 2 (gravity_model)",
            ));
        }
        if Builtin::from_item(self.chain).is_none() {
            return Err(enum_err("chain", self.chain, "chain must be 1, 2 or 3"));
        }
        if self.theta_dyn_limit.is_nan() || self.theta_dyn_limit <= 0.0 {
            return Err(ParamError {
                name: "theta_dyn_limit",
                value: self.theta_dyn_limit,
                allowed: "theta_dyn_limit must be > 0".into(),
            });
        }
        if self.increments_per_revolution.is_nan() || self.increments_per_revolution <= 0.0 {
            return Err(ParamError {
                name: "increments_per_revolution",
                value: self.increments_per_revolution,
                allowed: "must be > 0".into(),
            });
        }
        if self.tip_mass.is_nan() || self.tip_mass < 0.0 {
            return Err(ParamError {
                name: "tip_mass",
                value: self.tip_mass,
                allowed: "tip_mass must be >= 0".into(),
            });
        }
        for i in 0..3 {
            self.gains(i).validate(i).map_err(param_error)?;
            if self.spring_stiffness[i].is_nan() || self.spring_stiffness[i] <= 0.0 {
                let name = [
                    "spring_stiffness_1",
                    "spring_stiffness_2",
                    "spring_stiffness_3",
                ][i];
                return Err(ParamError {
                    name,
                    value: self.spring_stiffness[i],
                    allowed: format!("{name} must be > 0"),
                });
            }
        }
        Ok(())
    }

    fn initialize(&mut self, _ctx: &mut Context) -> Result<(), ModelError> {
        self.rebuild().map_err(param_error)?;
        Ok(())
    }

    // The joint index addresses several parallel per-joint arrays.
    #[allow(clippy::needless_range_loop)]
    fn update_outputs(&mut self) {
        let n = self.dof();
        let structure = self.structure_torques();
        let mut out = Outputs::default();
        for i in 0..n {
            let o = self.filters[i].outputs(self.theta_ik[i]);
            out.theta_ctrl[i] = o.theta_ctrl;
            out.theta_dyn[i] = o.theta_dyn;
            out.clamped[i] = o.clamped;
            let incr = (o.theta_ctrl - self.stops[i].0) * self.increments_per_revolution
                / std::f64::consts::TAU;
            out.increments[i] = incr.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32;
            out.structure[i] = structure[i];
            out.user_torque[i] = user_torque(
                self.spring_stiffness[i],
                self.sensed_deflection[i],
                structure[i],
            );
        }
        self.out = out;
    }

    #[allow(clippy::needless_range_loop)]
    fn do_step(&mut self, _ctx: &mut Context, _t: f64, h: f64) -> Result<StepResult, ModelError> {
        let structure = self.structure_torques();
        for i in 0..self.dof() {
            let tau = user_torque(
                self.spring_stiffness[i],
                self.sensed_deflection[i],
                structure[i],
            );
            self.filters[i].step(
                &AdmittanceInputs {
                    theta_ik: self.theta_ik[i],
                    user_torque: tau,
                },
                h,
            );
        }
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(AdmittanceFmu);
fmu_export::model_description_tests!(AdmittanceFmu);
