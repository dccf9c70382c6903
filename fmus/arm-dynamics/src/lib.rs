//! ArmDynamics FMU: the exoskeleton's links as rigid bodies, from `arm_dynamics`.
//!
//! # Interface
//!
//! | variable | causality | unit | meaning |
//! |---|---|---|---|
//! | `spring_torque_1..3` | input | N·m | `Spring.torque` of each joint (drives the link forward) |
//! | `interaction_torque_1..3` | input | N·m | the patient's torque on each joint, positive forward |
//! | `q1..q3` | output (state) | rad | joint angles → `Spring.load_angle` |
//! | `qd1..qd3` | output (state) | rad/s | joint speeds → `Spring.load_speed` |
//! | `gravity_torque_1..3` | output | N·m | g(q): torque the joints carry to hold the arm |
//! | `stop_torque_1..3` | output | N·m | torque of the mechanical stops |
//! | `x`, `y`, `z` | output | m | end-effector position (base frame) |
//! | `kinetic_energy`, `potential_energy`, `stop_energy` | output | J | stored energies |
//! | `input_work`, `friction_loss`, `stop_loss` | output | J | ∫τ·q̇ of the inputs; dissipated |
//! | `energy_balance` | output | J | stored + dissipated − input work (constant if exact) |
//!
//! Parameters: `chain` (case_study / test_bench / spherical; default spherical, 3-dof),
//! `initial_q1..3` \[rad\] (default: mid-range), `initial_qd1..3` [rad/s],
//! per body `mass_i` \[kg\], `com_x_i`, `com_y_i`, `com_z_i` \[m\] (body frame),
//! `ixx_i`, `iyy_i`, `izz_i`, `ixy_i`, `ixz_i`, `iyz_i` [kg·m²] (about the centre of mass),
//! `friction_i` [N·m·s/rad], `gravity_x/y/z` [m/s²] (base frame, default (0, 0, −9.80665)),
//! `stop_stiffness` [N·m/rad], `stop_damping` [N·m·s/rad]; the integrator's `free_step` \[s\]
//! (RK4 step while the joints are clear of the stops, default 1 ms), `internal_step` \[s\]
//! (the step near and in stop contact, default 0.25 ms) and `max_step_angle` \[rad\] (a
//! joint turning faster gets more substeps, default 0.01 rad; see `arm_dynamics::Arm::step`).
//! On a 2-dof chain the third joint's inputs are ignored and its outputs are 0.

use arm_dynamics::{Arm, ArmInputs, ArmModel, ArmParams};
use fmu_export::{Context, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable};
use kinematics::{Builtin, CHAIN_ITEMS, Chain};
use serde::{Deserialize, Serialize};

/// Value references.
pub mod vr {
    /// `spring_torque_{i+1}` = SPRING_TORQUE + i.
    pub const SPRING_TORQUE: u32 = 1;
    /// `interaction_torque_{i+1}` = INTERACTION_TORQUE + i.
    pub const INTERACTION_TORQUE: u32 = 4;
    pub const Q: u32 = 10;
    pub const QD: u32 = 13;
    pub const GRAVITY_TORQUE: u32 = 16;
    pub const STOP_TORQUE: u32 = 19;
    pub const X: u32 = 22;
    pub const Y: u32 = 23;
    pub const Z: u32 = 24;
    pub const KINETIC_ENERGY: u32 = 30;
    pub const POTENTIAL_ENERGY: u32 = 31;
    pub const STOP_ENERGY: u32 = 32;
    pub const INPUT_WORK: u32 = 33;
    pub const FRICTION_LOSS: u32 = 34;
    pub const STOP_LOSS: u32 = 35;
    pub const ENERGY_BALANCE: u32 = 36;
    pub const CHAIN: u32 = 100;
    pub const INITIAL_Q: u32 = 101;
    pub const INITIAL_QD: u32 = 104;
    pub const GRAVITY: u32 = 107;
    pub const STOP_STIFFNESS: u32 = 110;
    pub const STOP_DAMPING: u32 = 111;
    pub const INTERNAL_STEP: u32 = 112;
    pub const FRICTION: u32 = 113;
    pub const FREE_STEP: u32 = 116;
    pub const MAX_STEP_ANGLE: u32 = 117;
    /// Body parameters: BODY + 10·i + field (mass, com x/y/z, ixx, iyy, izz, ixy, ixz, iyz).
    pub const BODY: u32 = 200;
}

pub static CHAIN_SELECT: EnumType = EnumType {
    name: "ChainSelect",
    description: "Built-in exoskeleton chain (thesis Tables 2.8-2.14)",
    items: CHAIN_ITEMS,
};

const SPHERICAL: i32 = 3;

/// Which body field an override index addresses.
const BODY_FIELDS: usize = 10;

#[derive(Clone, Serialize, Deserialize)]
pub struct ArmDynamicsFmu {
    chain: i32,
    /// Per body: mass, com x/y/z, ixx, iyy, izz, ixy, ixz, iyz overrides.
    body_overrides: [[Option<f64>; BODY_FIELDS]; 3],
    friction: [Option<f64>; 3],
    gravity: [Option<f64>; 3],
    stop_stiffness: Option<f64>,
    stop_damping: Option<f64>,
    internal_step: Option<f64>,
    free_step: Option<f64>,
    max_step_angle: Option<f64>,
    initial_q: [Option<f64>; 3],
    initial_qd: [f64; 3],
    /// The defaults of the chain with the overrides applied.
    params: ArmParams,
    /// Mid-range start of the chain (default initial angles).
    mid: Vec<f64>,
    inputs: ArmInputs,
    arm: Arm,
    /// Valid after `update_outputs`.
    #[serde(skip)]
    cache: Outputs,
}

#[derive(Clone, Copy, Default)]
struct Outputs {
    gravity: [f64; 3],
    stop: [f64; 3],
    ee: [f64; 3],
    kinetic: f64,
    potential: f64,
    stop_energy: f64,
    balance: f64,
}

fn chain_of(item: i32) -> Chain {
    Builtin::from_item(item)
        .unwrap_or(Builtin::ThreeDof)
        .chain()
}

impl ArmDynamicsFmu {
    fn dof(&self) -> usize {
        self.params.bodies.len()
    }

    fn resolve(&mut self) {
        let chain = chain_of(self.chain);
        let mut p = ArmParams::defaults_for(&chain);
        let n = chain.dof();
        for (i, body) in p.bodies.iter_mut().enumerate().take(n) {
            let o = &self.body_overrides[i];
            let set = |k: usize, v: &mut f64| {
                if let Some(x) = o[k] {
                    *v = x;
                }
            };
            set(0, &mut body.mass);
            for a in 0..3 {
                set(1 + a, &mut body.com[a]);
            }
            for a in 0..6 {
                set(4 + a, &mut body.inertia[a]);
            }
        }
        for i in 0..n {
            if let Some(f) = self.friction[i] {
                p.friction[i] = f;
            }
        }
        for a in 0..3 {
            if let Some(g) = self.gravity[a] {
                p.gravity[a] = g;
            }
        }
        if let Some(v) = self.stop_stiffness {
            p.stop_stiffness = v;
        }
        if let Some(v) = self.stop_damping {
            p.stop_damping = v;
        }
        if let Some(v) = self.internal_step {
            p.internal_step = v;
        }
        if let Some(v) = self.free_step {
            p.free_step = v;
        }
        if let Some(v) = self.max_step_angle {
            p.max_step_angle = v;
        }
        self.mid = chain.mid_configuration();
        self.params = p;
        self.rebuild_quietly();
    }

    fn start(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.dof();
        let q = (0..n)
            .map(|i| self.initial_q[i].unwrap_or(self.mid[i]))
            .collect();
        let qd = self.initial_qd[..n].to_vec();
        (q, qd)
    }

    fn rebuild(&mut self) -> Result<(), arm_dynamics::ParamError> {
        let model = ArmModel::new(&chain_of(self.chain), self.params.clone())?;
        let (q, qd) = self.start();
        self.arm = Arm::new(model, &q, &qd);
        Ok(())
    }

    /// Keeps the outputs in initialization mode consistent with the parameters set so far;
    /// invalid values are reported by `validate` at ExitInitializationMode.
    fn rebuild_quietly(&mut self) {
        let _ = self.rebuild();
    }

    fn body(&self, i: usize) -> arm_dynamics::Body {
        self.params
            .bodies
            .get(i)
            .copied()
            .unwrap_or(arm_dynamics::Body {
                mass: 0.0,
                com: [0.0; 3],
                inertia: [0.0; 6],
            })
    }

    fn body_field(&self, i: usize, k: usize) -> f64 {
        let b = self.body(i);
        match k {
            0 => b.mass,
            1..=3 => b.com[k - 1],
            _ => b.inertia[k - 4],
        }
    }

    fn set_body_field(&mut self, i: usize, k: usize, v: f64) {
        self.body_overrides[i][k] = Some(v);
        self.resolve();
    }

    fn q(&self, i: usize) -> f64 {
        if i < self.dof() {
            self.arm.state().q[i]
        } else {
            0.0
        }
    }

    fn qd(&self, i: usize) -> f64 {
        if i < self.dof() {
            self.arm.state().qd[i]
        } else {
            0.0
        }
    }
}

fn param_error(e: arm_dynamics::ParamError) -> ParamError {
    let name = ArmDynamicsFmu::variables()
        .iter()
        .find(|v| v.name == e.name)
        .map_or("chain", |v| v.name);
    ParamError {
        name,
        value: e.value,
        allowed: format!("{}: {}", e.name, e.allowed),
    }
}

/// Builds the per-joint and per-body variables (accessors must be plain `fn`s, so the joint
/// index is a literal in each closure).
macro_rules! joint_vars {
    ($v:ident, $i:literal, $n:literal) => {
        $v.push(
            Variable::float64(
                concat!("spring_torque_", $n),
                vr::SPRING_TORQUE + $i,
                |m: &ArmDynamicsFmu| m.inputs.spring_torque[$i],
            )
            .set_f64(|m, x| m.inputs.spring_torque[$i] = x)
            .input()
            .unit("N.m")
            .describe(concat!(
                "Spring.torque of joint ",
                $n,
                ": drives the link forward"
            )),
        );
        $v.push(
            Variable::float64(
                concat!("interaction_torque_", $n),
                vr::INTERACTION_TORQUE + $i,
                |m: &ArmDynamicsFmu| m.inputs.interaction_torque[$i],
            )
            .set_f64(|m, x| m.inputs.interaction_torque[$i] = x)
            .input()
            .unit("N.m")
            .describe(concat!(
                "Patient's torque on joint ",
                $n,
                ", positive forward"
            )),
        );
        $v.push(
            Variable::float64(concat!("q", $n), vr::Q + $i, |m: &ArmDynamicsFmu| m.q($i))
                .output()
                .unit("rad")
                .describe(concat!("Joint ", $n, " angle (to Spring.load_angle)")),
        );
        $v.push(
            Variable::float64(concat!("qd", $n), vr::QD + $i, |m: &ArmDynamicsFmu| {
                m.qd($i)
            })
            .output()
            .unit("rad/s")
            .describe(concat!("Joint ", $n, " speed (to Spring.load_speed)")),
        );
        $v.push(
            Variable::float64(
                concat!("gravity_torque_", $n),
                vr::GRAVITY_TORQUE + $i,
                |m: &ArmDynamicsFmu| m.cache.gravity[$i],
            )
            .output()
            .unit("N.m")
            .describe(concat!(
                "g(q) of joint ",
                $n,
                ": torque needed to hold the arm"
            )),
        );
        $v.push(
            Variable::float64(
                concat!("stop_torque_", $n),
                vr::STOP_TORQUE + $i,
                |m: &ArmDynamicsFmu| m.cache.stop[$i],
            )
            .output()
            .unit("N.m")
            .describe(concat!("Mechanical stop torque on joint ", $n)),
        );
        $v.push(
            Variable::float64(
                concat!("initial_q", $n),
                vr::INITIAL_Q + $i,
                |m: &ArmDynamicsFmu| m.start().0.get($i).copied().unwrap_or(0.0),
            )
            .set_f64(|m, x| {
                m.initial_q[$i] = Some(x);
                m.rebuild_quietly();
            })
            .parameter()
            .unit("rad")
            .describe(concat!(
                "Joint ",
                $n,
                " angle at the start (default: middle of its range)"
            )),
        );
        $v.push(
            Variable::float64(
                concat!("initial_qd", $n),
                vr::INITIAL_QD + $i,
                |m: &ArmDynamicsFmu| m.initial_qd[$i],
            )
            .set_f64(|m, x| {
                m.initial_qd[$i] = x;
                m.rebuild_quietly();
            })
            .parameter()
            .unit("rad/s")
            .describe(concat!("Joint ", $n, " speed at the start")),
        );
        $v.push(
            Variable::float64(
                concat!("friction_", $n),
                vr::FRICTION + $i,
                |m: &ArmDynamicsFmu| m.params.friction.get($i).copied().unwrap_or(0.0),
            )
            .set_f64(|m, x| {
                m.friction[$i] = Some(x);
                m.resolve();
            })
            .parameter()
            .unit("N.m.s/rad")
            .describe(concat!(
                "Viscous friction of joint ",
                $n,
                " (default 0.5, assumed)"
            )),
        );
        body_var!($v, $i, $n, 0, "mass_", "kg", "Mass of body ");
        body_var!(
            $v,
            $i,
            $n,
            1,
            "com_x_",
            "m",
            "Centre of mass x (body frame) of body "
        );
        body_var!(
            $v,
            $i,
            $n,
            2,
            "com_y_",
            "m",
            "Centre of mass y (body frame) of body "
        );
        body_var!(
            $v,
            $i,
            $n,
            3,
            "com_z_",
            "m",
            "Centre of mass z (body frame) of body "
        );
        body_var!(
            $v,
            $i,
            $n,
            4,
            "ixx_",
            "kg.m2",
            "Inertia xx about the centre of mass of body "
        );
        body_var!(
            $v,
            $i,
            $n,
            5,
            "iyy_",
            "kg.m2",
            "Inertia yy about the centre of mass of body "
        );
        body_var!(
            $v,
            $i,
            $n,
            6,
            "izz_",
            "kg.m2",
            "Inertia zz about the centre of mass of body "
        );
        body_var!(
            $v,
            $i,
            $n,
            7,
            "ixy_",
            "kg.m2",
            "Inertia xy about the centre of mass of body "
        );
        body_var!(
            $v,
            $i,
            $n,
            8,
            "ixz_",
            "kg.m2",
            "Inertia xz about the centre of mass of body "
        );
        body_var!(
            $v,
            $i,
            $n,
            9,
            "iyz_",
            "kg.m2",
            "Inertia yz about the centre of mass of body "
        );
    };
}

macro_rules! body_var {
    ($v:ident, $i:literal, $n:literal, $k:literal, $name:literal, $unit:literal, $desc:literal) => {
        $v.push(
            Variable::float64(
                concat!($name, $n),
                vr::BODY + 10 * $i + $k,
                |m: &ArmDynamicsFmu| m.body_field($i, $k),
            )
            .set_f64(|m, x| m.set_body_field($i, $k, x))
            .parameter()
            .unit($unit)
            .describe(concat!($desc, $n)),
        );
    };
}

macro_rules! gravity_var {
    ($v:ident, $a:literal, $name:literal) => {
        $v.push(
            Variable::float64($name, vr::GRAVITY + $a, |m: &ArmDynamicsFmu| {
                m.params.gravity[$a]
            })
            .set_f64(|m, x| {
                m.gravity[$a] = Some(x);
                m.resolve();
            })
            .parameter()
            .unit("m/s2")
            .describe("Gravity in the chain's base frame (default (0, 0, -9.80665): base z up)"),
        );
    };
}

static VARIABLES: std::sync::LazyLock<Vec<Variable<ArmDynamicsFmu>>> =
    std::sync::LazyLock::new(|| {
        let mut v = Vec::new();
        joint_vars!(v, 0, 1);
        joint_vars!(v, 1, 2);
        joint_vars!(v, 2, 3);
        gravity_var!(v, 0, "gravity_x");
        gravity_var!(v, 1, "gravity_y");
        gravity_var!(v, 2, "gravity_z");
        v.extend([
            Variable::float64("x", vr::X, |m: &ArmDynamicsFmu| m.cache.ee[0])
                .output()
                .unit("m")
                .describe("End-effector x (base frame)"),
            Variable::float64("y", vr::Y, |m: &ArmDynamicsFmu| m.cache.ee[1])
                .output()
                .unit("m")
                .describe("End-effector y (base frame)"),
            Variable::float64("z", vr::Z, |m: &ArmDynamicsFmu| m.cache.ee[2])
                .output()
                .unit("m")
                .describe("End-effector z (base frame)"),
            Variable::float64(
                "kinetic_energy",
                vr::KINETIC_ENERGY,
                |m: &ArmDynamicsFmu| m.cache.kinetic,
            )
            .output()
            .unit("J")
            .describe("Kinetic energy qd' M qd / 2"),
            Variable::float64(
                "potential_energy",
                vr::POTENTIAL_ENERGY,
                |m: &ArmDynamicsFmu| m.cache.potential,
            )
            .output()
            .unit("J")
            .describe("Gravitational potential energy (zero at the base origin's height)"),
            Variable::float64("stop_energy", vr::STOP_ENERGY, |m: &ArmDynamicsFmu| {
                m.cache.stop_energy
            })
            .output()
            .unit("J")
            .describe("Elastic energy stored in the mechanical stops"),
            Variable::float64("input_work", vr::INPUT_WORK, |m: &ArmDynamicsFmu| {
                m.arm.state().input_work
            })
            .output()
            .unit("J")
            .describe("Work done on the arm by the spring and interaction torques"),
            Variable::float64("friction_loss", vr::FRICTION_LOSS, |m: &ArmDynamicsFmu| {
                m.arm.state().friction_loss
            })
            .output()
            .unit("J")
            .describe("Energy dissipated by joint friction"),
            Variable::float64("stop_loss", vr::STOP_LOSS, |m: &ArmDynamicsFmu| {
                m.arm.state().stop_loss
            })
            .output()
            .unit("J")
            .describe("Energy dissipated in the stops' dampers"),
            Variable::float64(
                "energy_balance",
                vr::ENERGY_BALANCE,
                |m: &ArmDynamicsFmu| m.cache.balance,
            )
            .output()
            .unit("J")
            .describe("Stored + dissipated - input work: constant up to the integration error"),
            Variable::enumeration("chain", vr::CHAIN, &CHAIN_SELECT, |m: &ArmDynamicsFmu| {
                m.chain
            })
            .set_i32(|m, x| {
                m.chain = x;
                m.resolve();
            })
            .parameter()
            .describe("Built-in chain; body defaults and stops come from it"),
            Variable::float64(
                "stop_stiffness",
                vr::STOP_STIFFNESS,
                |m: &ArmDynamicsFmu| m.params.stop_stiffness,
            )
            .set_f64(|m, x| {
                m.stop_stiffness = Some(x);
                m.resolve();
            })
            .parameter()
            .unit("N.m/rad")
            .describe("Stiffness of the mechanical stops (default 2e4)"),
            Variable::float64("stop_damping", vr::STOP_DAMPING, |m: &ArmDynamicsFmu| {
                m.params.stop_damping
            })
            .set_f64(|m, x| {
                m.stop_damping = Some(x);
                m.resolve();
            })
            .parameter()
            .unit("N.m.s/rad")
            .describe("Damping of the stops while in contact (default 20)"),
            Variable::float64("internal_step", vr::INTERNAL_STEP, |m: &ArmDynamicsFmu| {
                m.params.internal_step
            })
            .set_f64(|m, x| {
                m.internal_step = Some(x);
                m.resolve();
            })
            .parameter()
            .unit("s")
            .describe("RK4 step near and in stop contact (default 0.25 ms)"),
            Variable::float64("free_step", vr::FREE_STEP, |m: &ArmDynamicsFmu| {
                m.params.free_step
            })
            .set_f64(|m, x| {
                m.free_step = Some(x);
                m.resolve();
            })
            .parameter()
            .unit("s")
            .describe("RK4 step while every joint is clear of its stops (default 1 ms)"),
            Variable::float64(
                "max_step_angle",
                vr::MAX_STEP_ANGLE,
                |m: &ArmDynamicsFmu| m.params.max_step_angle,
            )
            .set_f64(|m, x| {
                m.max_step_angle = Some(x);
                m.resolve();
            })
            .parameter()
            .unit("rad")
            .describe("Largest joint rotation per RK4 substep (default 0.01 rad)"),
        ]);
        v
    });

impl FmuModel for ArmDynamicsFmu {
    const MODEL_IDENTIFIER: &'static str = "ArmDynamics";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-ArmDynamics-0.1.0-2}";
    const DESCRIPTION: &'static str = "Rigid-body dynamics of the 2-dof / 3-dof exoskeleton chains: mass matrix, Coriolis, gravity, friction, mechanical stops";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");

    fn new() -> Self {
        let chain = chain_of(SPHERICAL);
        let params = ArmParams::defaults_for(&chain);
        let mid = chain.mid_configuration();
        let model =
            ArmModel::new(&chain, params.clone()).expect("default arm parameters are valid");
        let arm = Arm::new(model, &mid, &[0.0; 3]);
        ArmDynamicsFmu {
            chain: SPHERICAL,
            body_overrides: [[None; BODY_FIELDS]; 3],
            friction: [None; 3],
            gravity: [None; 3],
            stop_stiffness: None,
            stop_damping: None,
            internal_step: None,
            free_step: None,
            max_step_angle: None,
            initial_q: [None; 3],
            initial_qd: [0.0; 3],
            params,
            mid,
            inputs: ArmInputs::default(),
            arm,
            cache: Outputs::default(),
        }
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        if Builtin::from_item(self.chain).is_none() {
            return Err(ParamError {
                name: "chain",
                value: f64::from(self.chain),
                allowed: "chain must be 1 (case_study), 2 (test_bench) or 3 (spherical)".into(),
            });
        }
        self.params.validate(self.dof()).map_err(param_error)
    }

    fn initialize(&mut self, _ctx: &mut Context) -> Result<(), ModelError> {
        self.rebuild().map_err(param_error)?;
        Ok(())
    }

    /// One composite-body pass gives every output (g(q), stop torques, end effector,
    /// energies): the outputs are refreshed after every step, so they must cost little
    /// beside the step itself.
    fn update_outputs(&mut self) {
        let o = self.arm.observe();
        let e = self.arm.energies_of(&o);
        let mut out = Outputs {
            ee: o.end_effector,
            kinetic: e.kinetic,
            potential: e.potential,
            stop_energy: e.stop_elastic,
            balance: e.balance,
            ..Outputs::default()
        };
        let n = self.dof().min(3);
        out.gravity[..n].copy_from_slice(&o.gravity_torque[..n]);
        out.stop[..n].copy_from_slice(&o.stop_torque[..n]);
        self.cache = out;
    }

    fn do_step(&mut self, _ctx: &mut Context, _t: f64, h: f64) -> Result<StepResult, ModelError> {
        self.arm.step(&self.inputs, h);
        let s = self.arm.state();
        if s.q.iter().chain(&s.qd).any(|v| !v.is_finite()) {
            return Err(ModelError::Failed(
                "arm state is no longer finite (reduce internal_step, free_step or the stop stiffness)".into(),
            ));
        }
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(ArmDynamicsFmu);
fmu_export::model_description_tests!(ArmDynamicsFmu);
