//! AnfisIK FMU: inverse kinematics of the exoskeleton chains, by the trained per-joint ANFIS
//! networks of `kinematics::anfis` (thesis §2.1.3, §2.7.3) or, on the 2-dof chains, by the
//! analytic semi-recursive and the differential (damped pseudo-inverse) methods of §2.6.5;
//! optionally smoothed by the thesis's moving average.
//!
//! Timing: the joint angles at a communication point are a direct-feedthrough function of the
//! pose inputs at that point and of the history up to the previous point (computed in
//! `update_outputs`); the history — the moving-average window, the previous solutions of the
//! analytic branch choice, the differential integrator — is advanced only in `do_step`. So a
//! host reading the outputs several times, or setting the inputs several times, between two
//! steps gets the same answer, and `q(t)` is the IK of `pose(t)` without a one-step delay,
//! as in the thesis's (algebraic) Simulink blocks.

use std::path::Path;

use fmu_export::{Context, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable};
use kinematics::anfis::Scratch;
use kinematics::{Branch, Builtin, Chain, Differential, IkNetworks, InputRepr, Limits, TwoDof};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Chains whose networks ship in `resources/` (the `kinematics` crate's chain names).
pub const SHIPPED_CHAINS: [&str; 3] = ["2dof-case", "2dof-bench", "3dof"];

/// File name of the shipped network of a chain (`anfis-<chain>.json`).
pub fn network_file_name(chain: &str) -> String {
    format!("anfis-{chain}.json")
}

/// Largest accepted `moving_average_window` (100 s at 1 kHz; the window costs 24 bytes per
/// sample of FMU state).
pub const MAX_WINDOW: i32 = 100_000;

/// IK method.
pub static MODE: EnumType = EnumType {
    name: "IkMode",
    description: "Inverse-kinematics method",
    items: &[
        (
            "anfis",
            1,
            "per-joint ANFIS networks from network_file (any chain)",
        ),
        (
            "analytic",
            2,
            "analytic semi-recursive solution, branch nearest to the extrapolation (2-dof chains)",
        ),
        (
            "differential",
            3,
            "q(k) = q(k-1) + pinv(J) (p(k) - p(k-1)) [+ K dt (p(k-1) - p(q(k-1)))] (2-dof chains)",
        ),
    ],
};

/// Built-in chain (the same items as the Kinematics FMU's `chain`).
pub static CHAIN_SELECT: EnumType = EnumType {
    name: "ChainSelect",
    description: "Built-in chain of the thesis",
    items: kinematics::CHAIN_ITEMS,
};

const ANFIS: i32 = 1;
const ANALYTIC: i32 = 2;
const DIFFERENTIAL: i32 = 3;

/// Built-in chain and its `kinematics` name for a `chain` value.
pub fn builtin_of(v: i32) -> Option<(Builtin, &'static str)> {
    let builtin = Builtin::from_item(v)?;
    let name = match builtin {
        Builtin::TwoDofCaseDh => "2dof-case",
        Builtin::TwoDofBenchDh => "2dof-bench",
        _ => "3dof",
    };
    Some((builtin, name))
}

/// What a step remembers from the previous ones (the FMU state besides the parameters).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct History {
    /// Committed samples (communication points already stepped over).
    k: u64,
    /// Last two analytic solutions, newest first (branch choice by extrapolation).
    prev_q: [[f64; 2]; 2],
    /// Differential integrator state (not clamped) and the position it tracked.
    diff_q: [f64; 2],
    prev_p: [f64; 3],
    /// Step size of the last doStep (the dt of the feedback term).
    last_h: f64,
    /// Moving-average ring of the last `window` IK results, oldest at `head` once full.
    ring: Vec<[f64; 3]>,
    head: usize,
    acc: [f64; 3],
    /// The analytic solution currently finds no configuration in range (logged on change).
    unreachable: bool,
}

/// Result for the current inputs, not yet committed.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct Current {
    /// IK result after clamping, before the filter.
    raw: [f64; 3],
    /// Unclamped analytic / differential solution (what the history keeps).
    state_q: [f64; 2],
    /// Filtered output and the filter sum including `raw`.
    q: [f64; 3],
    acc: [f64; 3],
    clamped: bool,
    unreachable: bool,
    /// `false` after any input, parameter or history change.
    fresh: bool,
}

/// Rebuilt after a state restore (not serialised).
#[derive(Debug, Clone, Default)]
struct Cache {
    scratch: Vec<Scratch>,
    two: Option<TwoDof>,
}

/// The AnfisIK model.
#[derive(Clone, Serialize, Deserialize)]
pub struct AnfisIkFmu {
    mode: i32,
    chain_select: i32,
    network_file: String,
    window: i32,
    initial_from_pose: bool,
    initial_q: [f64; 2],
    feedback_gain: f64,
    /// x, y, z, roll, pitch, yaw.
    pose: [f64; 6],
    /// r12, r22, r32.
    y_axis: [f64; 3],
    chain: Chain,
    limits: Vec<Limits>,
    nets: Option<IkNetworks>,
    initialized: bool,
    hist: History,
    cur: Current,
    #[serde(skip)]
    cache: Cache,
}

impl AnfisIkFmu {
    /// The chain being inverted (the network file's own chain in anfis mode).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The loaded networks (anfis mode, after [`AnfisIkFmu::load`]).
    pub fn networks(&self) -> Option<&IkNetworks> {
        self.nets.as_ref()
    }

    /// Resolves the chain and, in anfis mode, loads the networks (`network_file`, or the one
    /// shipped in `resources/` for the selected chain); resets the history. Called by
    /// `initialize`; public so that tests can give their own resources directory. Returns a
    /// line for the log.
    pub fn load(&mut self, resources: Option<&Path>) -> Result<String, ModelError> {
        let (builtin, name) = builtin_of(self.chain_select)
            .ok_or_else(|| ModelError::Failed(format!("chain = {}", self.chain_select)))?;
        self.chain = builtin.chain();
        self.nets = None;
        let note = if self.mode == ANFIS {
            let (file, param) = if self.network_file.is_empty() {
                (
                    network_file_name(name),
                    "network_file (empty: shipped network)",
                )
            } else {
                (self.network_file.clone(), "network_file")
            };
            let path = fmu_export::resource_file("network_file", &file, resources)
                .map_err(|e| ModelError::Failed(format!("{e} (chain {name})")))?;
            if !path.is_file() {
                return Err(ModelError::Failed(format!(
                    "{param}: network file {} does not exist",
                    path.display()
                )));
            }
            let nets = IkNetworks::load(&path)
                .map_err(|e| ModelError::Failed(format!("{param}: {e:#}")))?;
            let dof = nets.chain.dof();
            if !(2..=3).contains(&dof) {
                return Err(ModelError::Failed(format!(
                    "{param}: {} is for chain {} with {dof} joints; this FMU takes 2 or 3",
                    path.display(),
                    nets.chain.name
                )));
            }
            for j in 0..dof {
                match nets.joint(j) {
                    Some(n) if n.inputs() == InputRepr::INPUTS => {}
                    Some(n) => {
                        return Err(ModelError::Failed(format!(
                            "{param}: {}: the network of joint {} has {} inputs, expected {}",
                            path.display(),
                            j + 1,
                            n.inputs(),
                            InputRepr::INPUTS
                        )));
                    }
                    None => {
                        return Err(ModelError::Failed(format!(
                            "{param}: {} has no network for joint {} of chain {}",
                            path.display(),
                            j + 1,
                            nets.chain.name
                        )));
                    }
                }
            }
            let note = format!(
                "networks for chain {} ({dof} dof, {:?} inputs, {} rules) from {}",
                nets.chain.name,
                nets.repr,
                nets.joints[0].1.rules(),
                path.display()
            );
            self.chain = nets.chain.clone();
            self.nets = Some(nets);
            note
        } else {
            let method = if self.mode == ANALYTIC {
                "analytic"
            } else {
                "differential"
            };
            format!("{method} IK of chain {name}")
        };
        self.limits = self.chain.limits();
        self.cache = Cache::default();
        self.ensure_cache()?;
        self.hist = History::default();
        self.initialized = true;
        self.cur.fresh = false;
        Ok(note)
    }

    fn ensure_cache(&mut self) -> Result<(), ModelError> {
        if let Some(nets) = &self.nets
            && self.cache.scratch.len() != nets.joints.len()
        {
            self.cache.scratch = nets.joints.iter().map(|(_, n)| n.scratch()).collect();
        }
        if self.mode != ANFIS && self.cache.two.is_none() {
            self.cache.two = Some(
                TwoDof::from_chain(&self.chain)
                    .map_err(|e| ModelError::Failed(format!("mode: {e}")))?,
            );
        }
        Ok(())
    }

    fn dof(&self) -> usize {
        self.limits.len()
    }

    fn position(&self) -> Vector3<f64> {
        Vector3::new(self.pose[0], self.pose[1], self.pose[2])
    }

    fn mid(&self) -> [f64; 2] {
        [self.limits[0].mid(), self.limits[1].mid()]
    }

    /// Network inputs for the current pose inputs, in the network's representation.
    pub fn features(&self, repr: InputRepr) -> [f64; 6] {
        let [x, y, z, roll, pitch, yaw] = self.pose;
        match repr {
            InputRepr::Rpy => [x, y, z, roll, pitch, yaw],
            InputRepr::Continuous => [x, y, z, self.y_axis[0], self.y_axis[1], self.y_axis[2]],
        }
    }

    /// IK of the current inputs given the committed history (not committed itself).
    fn compute(&mut self) {
        if !self.initialized {
            self.cur = Current {
                fresh: true,
                ..Current::default()
            };
            return;
        }
        if self.ensure_cache().is_err() {
            return;
        }
        let dof = self.dof();
        let mut unclamped = [0.0; 3];
        let mut state_q = [0.0; 2];
        let mut unreachable = false;
        match self.mode {
            ANFIS => {
                let nets = self.nets.as_ref().expect("anfis mode loads networks");
                let x = self.features(nets.repr);
                for ((j, net), s) in nets.joints.iter().zip(self.cache.scratch.iter_mut()) {
                    unclamped[*j] = net.eval_with(&x, s);
                }
            }
            ANALYTIC => {
                let two = self
                    .cache
                    .two
                    .expect("analytic mode has the 2-dof geometry");
                let h = &self.hist;
                let reference = match h.k {
                    0 => None,
                    1 => Some(h.prev_q[0]),
                    _ => Some([
                        2.0 * h.prev_q[0][0] - h.prev_q[1][0],
                        2.0 * h.prev_q[0][1] - h.prev_q[1][1],
                    ]),
                };
                let sol = two.solve(&self.position(), reference, Branch::Nearest);
                unreachable = sol.is_none();
                let q = sol
                    .or((h.k > 0).then_some(h.prev_q[0]))
                    .unwrap_or_else(|| self.mid());
                state_q = q;
                unclamped[..2].copy_from_slice(&q);
            }
            _ => {
                let q = if self.hist.k == 0 {
                    if self.initial_from_pose {
                        let two = self.cache.two.expect("differential mode has the geometry");
                        match two.solve(&self.position(), None, Branch::Nearest) {
                            Some(q) => q,
                            None => {
                                unreachable = true;
                                self.mid()
                            }
                        }
                    } else {
                        self.initial_q
                    }
                } else {
                    let h = &self.hist;
                    let dt = h.last_h;
                    let p = self.position();
                    let prev = Vector3::from(h.prev_p);
                    let v = (p - prev) / dt;
                    let d = Differential {
                        feedback_gain: self.feedback_gain,
                        ..Differential::default()
                    };
                    let next = d.step(&self.chain, &h.diff_q, &v, &prev, dt);
                    [next[0], next[1]]
                };
                state_q = q;
                unclamped[..2].copy_from_slice(&q);
            }
        }
        let mut raw = [0.0; 3];
        let mut clamped = false;
        for j in 0..dof {
            raw[j] = self.limits[j].clamp(unclamped[j]);
            clamped |= raw[j] != unclamped[j];
        }
        // Causal moving average with the arithmetic of `kinematics::ik::moving_average`.
        let mut q = raw;
        let mut acc = [0.0; 3];
        let w = self.window.max(1) as usize;
        if w > 1 {
            let h = &self.hist;
            let full = h.ring.len() == w;
            let count = (h.k as usize + 1).min(w) as f64;
            for j in 0..dof {
                acc[j] = h.acc[j] + raw[j];
                if full {
                    acc[j] -= h.ring[h.head][j];
                }
                q[j] = acc[j] / count;
            }
        }
        self.cur = Current {
            raw,
            state_q,
            q,
            acc,
            clamped,
            unreachable,
            fresh: true,
        };
    }

    /// Commits the current sample to the history (the body of `do_step`). Returns a message
    /// when the analytic solution becomes unreachable or reachable again.
    pub fn advance(&mut self, h: f64) -> Option<String> {
        if !self.initialized {
            return None;
        }
        if !self.cur.fresh {
            self.compute();
        }
        let c = self.cur;
        let w = self.window.max(1) as usize;
        let p = [self.pose[0], self.pose[1], self.pose[2]];
        let hist = &mut self.hist;
        if w > 1 {
            if hist.ring.len() < w {
                hist.ring.push(c.raw);
            } else {
                hist.ring[hist.head] = c.raw;
                hist.head = (hist.head + 1) % w;
            }
            hist.acc = c.acc;
        }
        hist.prev_q = [c.state_q, hist.prev_q[0]];
        hist.diff_q = c.state_q;
        hist.prev_p = p;
        hist.last_h = h;
        hist.k += 1;
        self.cur.fresh = false;
        if c.unreachable != hist.unreachable {
            hist.unreachable = c.unreachable;
            return Some(if c.unreachable {
                format!(
                    "position ({:.6}, {:.6}, {:.6}) m is outside the reachable range of chain {}; holding the previous solution",
                    p[0], p[1], p[2], self.chain.name
                )
            } else {
                "position reachable again".to_owned()
            });
        }
        None
    }

    fn touch(&mut self) {
        self.cur.fresh = false;
    }
}

pub const X: u32 = 1;
pub const Y: u32 = 2;
pub const Z: u32 = 3;
pub const ROLL: u32 = 4;
pub const PITCH: u32 = 5;
pub const YAW: u32 = 6;
pub const R12: u32 = 7;
pub const R22: u32 = 8;
pub const R32: u32 = 9;
const ALL_INPUTS: &[u32] = &[X, Y, Z, ROLL, PITCH, YAW, R12, R22, R32];

static VARIABLES: &[Variable<AnfisIkFmu>] = &[
    Variable::float64("x", X, |m: &AnfisIkFmu| m.pose[0])
        .set_f64(|m, v| {
            m.pose[0] = v;
            m.touch()
        })
        .input()
        .unit("m")
        .describe("End-effector position x (all modes)"),
    Variable::float64("y", Y, |m: &AnfisIkFmu| m.pose[1])
        .set_f64(|m, v| {
            m.pose[1] = v;
            m.touch()
        })
        .input()
        .unit("m")
        .describe("End-effector position y (all modes)"),
    Variable::float64("z", Z, |m: &AnfisIkFmu| m.pose[2])
        .set_f64(|m, v| {
            m.pose[2] = v;
            m.touch()
        })
        .input()
        .unit("m")
        .describe("End-effector position z (all modes)"),
    Variable::float64("roll", ROLL, |m: &AnfisIkFmu| m.pose[3])
        .set_f64(|m, v| {
            m.pose[3] = v;
            m.touch()
        })
        .input()
        .unit("rad")
        .describe("ZYX roll (about z); used only by networks trained on RPY inputs"),
    Variable::float64("pitch", PITCH, |m: &AnfisIkFmu| m.pose[4])
        .set_f64(|m, v| {
            m.pose[4] = v;
            m.touch()
        })
        .input()
        .unit("rad")
        .describe("ZYX pitch (about y); used only by networks trained on RPY inputs"),
    Variable::float64("yaw", YAW, |m: &AnfisIkFmu| m.pose[5])
        .set_f64(|m, v| {
            m.pose[5] = v;
            m.touch()
        })
        .input()
        .unit("rad")
        .describe("ZYX yaw (about x); used only by networks trained on RPY inputs"),
    Variable::float64("r12", R12, |m: &AnfisIkFmu| m.y_axis[0])
        .set_f64(|m, v| {
            m.y_axis[0] = v;
            m.touch()
        })
        .input()
        .describe("End-effector y axis, x component; used by networks with continuous inputs (the shipped ones)"),
    Variable::float64("r22", R22, |m: &AnfisIkFmu| m.y_axis[1])
        .set_f64(|m, v| {
            m.y_axis[1] = v;
            m.touch()
        })
        .input()
        .describe("End-effector y axis, y component; used by networks with continuous inputs (the shipped ones)"),
    Variable::float64("r32", R32, |m: &AnfisIkFmu| m.y_axis[2])
        .set_f64(|m, v| {
            m.y_axis[2] = v;
            m.touch()
        })
        .input()
        .describe("End-effector y axis, z component; used by networks with continuous inputs (the shipped ones)"),
    Variable::float64("q1", 20, |m: &AnfisIkFmu| m.cur.q[0])
        .output()
        .unit("rad")
        .depends_on(ALL_INPUTS)
        .describe("Joint angle 1, clamped to its limits, after the moving average"),
    Variable::float64("q2", 21, |m: &AnfisIkFmu| m.cur.q[1])
        .output()
        .unit("rad")
        .depends_on(ALL_INPUTS)
        .describe("Joint angle 2, clamped to its limits, after the moving average"),
    Variable::float64("q3", 22, |m: &AnfisIkFmu| m.cur.q[2])
        .output()
        .unit("rad")
        .depends_on(ALL_INPUTS)
        .describe("Joint angle 3, clamped, after the moving average; 0 on 2-dof chains"),
    Variable::boolean("clamped", 23, |m: &AnfisIkFmu| m.cur.clamped)
        .output()
        .discrete()
        .depends_on(ALL_INPUTS)
        .describe("True when an IK result of this sample lay outside the joint limits and was clamped"),
    Variable::enumeration("mode", 100, &MODE, |m: &AnfisIkFmu| m.mode)
        .set_i32(|m, v| {
            m.mode = v;
            m.touch()
        })
        .parameter()
        .describe("IK method; analytic and differential need a 2-dof chain"),
    Variable::enumeration("chain", 101, &CHAIN_SELECT, |m: &AnfisIkFmu| m.chain_select)
        .set_i32(|m, v| {
            m.chain_select = v;
            m.touch()
        })
        .parameter()
        .describe("Built-in chain; in anfis mode it selects the shipped network, and a network_file brings its own chain"),
    Variable::string("network_file", 102, |m: &AnfisIkFmu| m.network_file.as_str())
        .set_str(|m, s| {
            m.network_file = s.to_owned();
            m.touch()
        })
        .parameter()
        .describe("ANFIS network JSON (kinematics crate, format_version 1); absolute or relative to resources/; empty: resources/anfis-<chain>.json shipped in the FMU"),
    Variable::int32("moving_average_window", 103, |m: &AnfisIkFmu| m.window)
        .set_i32(|m, v| {
            m.window = v;
            m.touch()
        })
        .parameter()
        .describe("Causal moving average over this many samples (communication steps); 900 = 0.9 s at 1 ms as in the thesis; 0 or 1 = off"),
    Variable::boolean("initial_from_pose", 104, |m: &AnfisIkFmu| m.initial_from_pose)
        .set_bool(|m, v| {
            m.initial_from_pose = v;
            m.touch()
        })
        .parameter()
        .describe("Differential mode: start from the analytic solution of the initial pose (true) or from initial_q1/initial_q2 (false)"),
    Variable::float64("initial_q1", 105, |m: &AnfisIkFmu| m.initial_q[0])
        .set_f64(|m, v| {
            m.initial_q[0] = v;
            m.touch()
        })
        .parameter()
        .unit("rad")
        .describe("Differential mode, initial_from_pose = false: joint angle 1 at the start"),
    Variable::float64("initial_q2", 106, |m: &AnfisIkFmu| m.initial_q[1])
        .set_f64(|m, v| {
            m.initial_q[1] = v;
            m.touch()
        })
        .parameter()
        .unit("rad")
        .describe("Differential mode, initial_from_pose = false: joint angle 2 at the start"),
    Variable::float64("feedback_gain", 107, |m: &AnfisIkFmu| m.feedback_gain)
        .set_f64(|m, v| {
            m.feedback_gain = v;
            m.touch()
        })
        .parameter()
        .unit("Hz")
        .min(0.0)
        .describe("Differential mode: position feedback gain K [1/s] (closed-loop IK); 0 = the thesis's open-loop method"),
];

impl FmuModel for AnfisIkFmu {
    const MODEL_IDENTIFIER: &'static str = "AnfisIK";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-AnfisIK-0.1.0-1}";
    const DESCRIPTION: &'static str = "Inverse kinematics of the exoskeleton chains: ANFIS networks (shipped for the 2-dof case study, 2-dof test bench and 3-dof chain), analytic and differential IK for the 2-dof chains, joint clamping and the thesis's moving average";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");

    fn new() -> Self {
        AnfisIkFmu {
            mode: ANFIS,
            chain_select: 3,
            network_file: String::new(),
            window: 900,
            initial_from_pose: true,
            initial_q: [0.0; 2],
            feedback_gain: 0.0,
            pose: [0.0; 6],
            y_axis: [0.0; 3],
            chain: Builtin::ThreeDof.chain(),
            limits: Builtin::ThreeDof.chain().limits(),
            nets: None,
            initialized: false,
            hist: History::default(),
            cur: Current::default(),
            cache: Cache::default(),
        }
    }

    fn variables() -> &'static [Variable<Self>] {
        VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        if builtin_of(self.chain_select).is_none() {
            return Err(ParamError {
                name: "chain",
                value: self.chain_select as f64,
                allowed: "1 (case_study), 2 (test_bench) or 3 (spherical)".into(),
            });
        }
        if !(ANFIS..=DIFFERENTIAL).contains(&self.mode) {
            return Err(ParamError {
                name: "mode",
                value: self.mode as f64,
                allowed: "1 (anfis), 2 (analytic) or 3 (differential)".into(),
            });
        }
        if self.mode != ANFIS && self.chain_select == 3 {
            return Err(ParamError {
                name: "mode",
                value: self.mode as f64,
                allowed: "analytic (2) and differential (3) need a 2-dof chain (chain = case_study or test_bench); with chain = spherical only anfis (1)".into(),
            });
        }
        if !(0..=MAX_WINDOW).contains(&self.window) {
            return Err(ParamError {
                name: "moving_average_window",
                value: self.window as f64,
                allowed: format!("0 ... {MAX_WINDOW} samples (0 or 1 = off)"),
            });
        }
        for (name, v) in [
            ("initial_q1", self.initial_q[0]),
            ("initial_q2", self.initial_q[1]),
            ("feedback_gain", self.feedback_gain),
        ] {
            if !v.is_finite() {
                return Err(ParamError {
                    name,
                    value: v,
                    allowed: "finite".into(),
                });
            }
        }
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut Context) -> Result<(), ModelError> {
        let note = self.load(ctx.resource_dir())?;
        ctx.event(note);
        Ok(())
    }

    fn update_outputs(&mut self) {
        self.compute();
    }

    fn do_step(&mut self, ctx: &mut Context, _t: f64, h: f64) -> Result<StepResult, ModelError> {
        if let Some(msg) = self.advance(h) {
            ctx.event(msg);
        }
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(AnfisIkFmu);
fmu_export::model_description_tests!(AnfisIkFmu);
