//! AnfisIK FMU: inverse kinematics of the exoskeleton chains. By default (`mode` =
//! `anfis_refined`) the trained per-joint ANFIS networks of `kinematics::anfis` (thesis
//! §2.1.3, §2.7.3) seed a few Levenberg–Marquardt iterations on the forward kinematics
//! (`kinematics::refine`), so the output reaches the pose to rounding wherever it is
//! reachable and stays continuous in the near-singular band; pure ANFIS (the thesis's method,
//! optionally smoothed by its moving average) and, on the 2-dof chains, the analytic
//! semi-recursive and the differential (damped pseudo-inverse) methods of §2.6.5 remain
//! selectable for comparison.
//!
//! Timing: the joint angles at a communication point are a direct-feedthrough function of the
//! pose inputs at that point and of the history up to the previous point (computed in
//! `update_outputs`); the history — the moving-average window, the previous output the
//! refinement stays continuous with, the previous solutions of the analytic branch choice, the
//! differential integrator — is advanced only in `do_step`. So a host reading the outputs
//! several times, or setting the inputs several times, between two steps gets the same answer,
//! and `q(t)` is the IK of `pose(t)` without a one-step delay, as in the thesis's (algebraic)
//! Simulink blocks.

use std::path::Path;

use fmu_export::{Context, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable};
use kinematics::anfis::Scratch;
use kinematics::pose::rotation_from_rpy;
use kinematics::{
    Branch, Builtin, Chain, CompiledChain, Differential, FrameMemo, IkNetworks, InputRepr, Limits,
    Refinement, Target, TwoDof,
};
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

/// `moving_average_window` value meaning "as the method and network need" (the default):
/// the thesis's 900 samples for pure ANFIS with RPY-input networks, whose outputs jump, and no
/// filter otherwise (continuous-input networks, the refinement, analytic, differential).
pub const AUTO_WINDOW: i32 = -1;

/// Value references, named (as the Reference FMUs' `config.h` does).
pub mod vr {
    /// Input: end-effector position x \[m\].
    pub const X: u32 = 1;
    /// Input: end-effector position y \[m\].
    pub const Y: u32 = 2;
    /// Input: end-effector position z \[m\].
    pub const Z: u32 = 3;
    /// Input: ZYX roll (about z) \[rad\].
    pub const ROLL: u32 = 4;
    /// Input: ZYX pitch (about y) \[rad\].
    pub const PITCH: u32 = 5;
    /// Input: ZYX yaw (about x) \[rad\].
    pub const YAW: u32 = 6;
    /// Input: end-effector y axis, x component.
    pub const R12: u32 = 7;
    /// Input: end-effector y axis, y component.
    pub const R22: u32 = 8;
    /// Input: end-effector y axis, z component.
    pub const R32: u32 = 9;
    /// Output: joint angle 1 \[rad\].
    pub const Q1: u32 = 20;
    /// Output: joint angle 2 \[rad\].
    pub const Q2: u32 = 21;
    /// Output: joint angle 3 \[rad\].
    pub const Q3: u32 = 22;
    /// Output: the limits stopped the IK result.
    pub const CLAMPED: u32 = 23;
    /// Output: the output reaches the pose within `reach_tolerance`.
    pub const REACHABLE: u32 = 24;
    /// Output: |p* − p(q)| \[m\].
    pub const POSITION_RESIDUAL: u32 = 25;
    /// Output: angle between the target and the reached end-effector y axis \[rad\].
    pub const AXIS_RESIDUAL: u32 = 26;
    /// Parameter: IK method ([`crate::Mode`]).
    pub const MODE: u32 = 100;
    /// Parameter: built-in chain ([`crate::ChainSelect`]).
    pub const CHAIN: u32 = 101;
    /// Parameter: network JSON.
    pub const NETWORK_FILE: u32 = 102;
    /// Parameter: moving-average window \[samples\].
    pub const MOVING_AVERAGE_WINDOW: u32 = 103;
    /// Parameter: differential mode's start from the pose.
    pub const INITIAL_FROM_POSE: u32 = 104;
    /// Parameter: differential mode's start angle 1 \[rad\].
    pub const INITIAL_Q1: u32 = 105;
    /// Parameter: differential mode's start angle 2 \[rad\].
    pub const INITIAL_Q2: u32 = 106;
    /// Parameter: differential mode's feedback gain \[1/s\].
    pub const FEEDBACK_GAIN: u32 = 107;
    /// Parameter: largest residual reported as reachable \[m\].
    pub const REACH_TOLERANCE: u32 = 108;
    /// Every input: all outputs depend on them directly.
    pub const INPUTS: &[u32] = &[X, Y, Z, ROLL, PITCH, YAW, R12, R22, R32];
}

/// IK method (`mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// Per-joint ANFIS networks alone, clamped (the thesis's method).
    Anfis = 1,
    /// Analytic semi-recursive solution (2-dof chains).
    Analytic = 2,
    /// Differential (damped pseudo-inverse) tracking (2-dof chains).
    Differential = 3,
    /// ANFIS output refined by Levenberg–Marquardt on the forward kinematics (the default).
    AnfisRefined = 4,
}

impl Mode {
    /// Every mode, in value order.
    pub const ALL: [Mode; 4] = [
        Mode::Anfis,
        Mode::Analytic,
        Mode::Differential,
        Mode::AnfisRefined,
    ];

    /// The enumeration value.
    pub fn value(self) -> i32 {
        self as i32
    }

    /// The mode of an enumeration value.
    pub fn from_value(v: i32) -> Option<Mode> {
        Self::ALL.into_iter().find(|m| m.value() == v)
    }

    /// Whether the mode evaluates networks.
    pub fn uses_networks(self) -> bool {
        matches!(self, Mode::Anfis | Mode::AnfisRefined)
    }
}

/// The `mode` enumeration, item values from [`Mode`].
pub static MODE: EnumType = EnumType {
    name: "IkMode",
    description: "Inverse-kinematics method",
    items: &[
        (
            "anfis",
            Mode::Anfis as i32,
            "per-joint ANFIS networks from network_file alone, clamped (the thesis's method; any chain)",
        ),
        (
            "analytic",
            Mode::Analytic as i32,
            "analytic semi-recursive solution, branch nearest to the extrapolation (2-dof chains)",
        ),
        (
            "differential",
            Mode::Differential as i32,
            "q(k) = q(k-1) + pinv(J) (p(k) - p(k-1)) [+ K dt (p(k-1) - p(q(k-1)))] (2-dof chains)",
        ),
        (
            "anfis_refined",
            Mode::AnfisRefined as i32,
            "ANFIS output refined by damped Gauss-Newton (Levenberg-Marquardt) on the forward kinematics, within the joint limits, continuous with the previous output (default; any chain)",
        ),
    ],
};

/// Built-in chain (`chain`), the same items as the Kinematics FMU's (`kinematics::CHAIN_ITEMS`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ChainSelect {
    /// 2-dof scapular chain, case study (Tables 2.8, 2.10).
    CaseStudy = 1,
    /// 2-dof scapular chain, test bench (Tables 2.11, 2.12).
    TestBench = 2,
    /// 3-dof spherical shoulder chain (Tables 2.13, 2.14).
    Spherical = 3,
}

impl ChainSelect {
    /// Every chain, in value order.
    pub const ALL: [ChainSelect; 3] = [
        ChainSelect::CaseStudy,
        ChainSelect::TestBench,
        ChainSelect::Spherical,
    ];

    /// The enumeration value.
    pub fn value(self) -> i32 {
        self as i32
    }

    /// The chain of an enumeration value.
    pub fn from_value(v: i32) -> Option<ChainSelect> {
        Self::ALL.into_iter().find(|c| c.value() == v)
    }

    /// The built-in chain.
    pub fn builtin(self) -> Builtin {
        match self {
            ChainSelect::CaseStudy => Builtin::TwoDofCaseDh,
            ChainSelect::TestBench => Builtin::TwoDofBenchDh,
            ChainSelect::Spherical => Builtin::ThreeDof,
        }
    }

    /// The `kinematics` name, which also names the shipped network.
    pub fn name(self) -> &'static str {
        match self {
            ChainSelect::CaseStudy => "2dof-case",
            ChainSelect::TestBench => "2dof-bench",
            ChainSelect::Spherical => "3dof",
        }
    }
}

/// The `chain` enumeration.
pub static CHAIN_SELECT: EnumType = EnumType {
    name: "ChainSelect",
    description: "Built-in chain of the thesis",
    items: kinematics::CHAIN_ITEMS,
};

/// What a step remembers from the previous ones (the FMU state besides the parameters).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct History {
    /// Committed samples (communication points already stepped over).
    k: u64,
    /// Last IK result before the filter (the refinement stays continuous with it).
    prev_raw: [f64; 3],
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
    /// The last committed sample was not reachable (logged on change).
    unreachable: bool,
}

/// Result for the current inputs, not yet committed.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct Current {
    /// IK result inside the limits, before the filter.
    raw: [f64; 3],
    /// Unclamped analytic / differential solution (what the history keeps).
    state_q: [f64; 2],
    /// Filtered output and the filter sum including `raw`.
    q: [f64; 3],
    acc: [f64; 3],
    clamped: bool,
    reachable: bool,
    position_residual: f64,
    axis_residual: f64,
    /// Committing this sample leaves it the answer for the same inputs (refined mode without
    /// a filter, `Outcome::fixed_point`), so it stays fresh across `do_step`.
    fixed_point: bool,
    /// `false` after any input, parameter or history change.
    fresh: bool,
}

/// Rebuilt after a state restore (not serialised).
#[derive(Debug, Clone, Default)]
struct Cache {
    scratch: Vec<Scratch>,
    two: Option<TwoDof>,
    /// `chain` multiplied out for the refinement's FK.
    fast: Option<CompiledChain>,
    /// The FK of the last refined output, for the next step's continuation (reset with
    /// `fast` whenever the chain is resolved).
    memo: FrameMemo,
}

/// The AnfisIK model.
#[derive(Clone, Serialize, Deserialize)]
pub struct AnfisIkFmu {
    mode: Mode,
    chain_select: ChainSelect,
    network_file: String,
    window: i32,
    initial_from_pose: bool,
    initial_q: [f64; 2],
    feedback_gain: f64,
    reach_tolerance: f64,
    /// x, y, z, roll, pitch, yaw.
    pose: [f64; 6],
    /// r12, r22, r32.
    y_axis: [f64; 3],
    chain: Chain,
    limits: Vec<Limits>,
    nets: Option<IkNetworks>,
    /// The moving-average window in force (`window`, or what [`AUTO_WINDOW`] resolves to).
    effective_window: usize,
    initialized: bool,
    hist: History,
    cur: Current,
    #[serde(skip)]
    cache: Cache,
}

impl AnfisIkFmu {
    /// The chain being inverted (the network file's own chain in the ANFIS modes).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The loaded networks (ANFIS modes, after [`AnfisIkFmu::load`]).
    pub fn networks(&self) -> Option<&IkNetworks> {
        self.nets.as_ref()
    }

    /// The IK method.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Selects the IK method (what setting `mode` does).
    pub fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
        self.touch();
    }

    /// Selects the built-in chain (what setting `chain` does).
    pub fn set_chain(&mut self, chain: ChainSelect) {
        self.chain_select = chain;
        self.touch();
    }

    /// The moving-average window in force after [`AnfisIkFmu::load`] [samples; 0 = off].
    pub fn effective_window(&self) -> usize {
        self.effective_window
    }

    /// The refinement settings in force (`reach_tolerance` from the parameter).
    pub fn refinement(&self) -> Refinement {
        Refinement {
            reach_tolerance: self.reach_tolerance,
            ..Refinement::default()
        }
    }

    /// Resolves the chain and, in the ANFIS modes, loads the networks (`network_file`, or the
    /// one shipped in `resources/` for the selected chain); resolves the moving-average window;
    /// resets the history. Called by `initialize`; public so that tests can give their own
    /// resources directory. Returns a line for the log.
    pub fn load(&mut self, resources: Option<&Path>) -> Result<String, ModelError> {
        let name = self.chain_select.name();
        self.chain = self.chain_select.builtin().chain();
        self.nets = None;
        let note = if self.mode.uses_networks() {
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
            let method = match self.mode {
                Mode::Analytic => "analytic",
                Mode::Differential => "differential",
                Mode::Anfis | Mode::AnfisRefined => unreachable!("handled above"),
            };
            format!("{method} IK of chain {name}")
        };
        self.effective_window = match (self.window, self.mode, &self.nets) {
            (AUTO_WINDOW, Mode::Anfis, Some(nets)) => nets.repr.default_moving_average(),
            (AUTO_WINDOW, ..) => 0,
            (w, ..) => w.max(0) as usize,
        };
        let method = match self.mode {
            Mode::AnfisRefined => ", refined on the forward kinematics",
            _ => "",
        };
        let note = format!(
            "{note}{method}; moving average {}",
            match self.effective_window {
                0 | 1 => "off".to_owned(),
                w => format!("over {w} samples"),
            }
        );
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
        if self.cache.fast.is_none() {
            self.cache.fast = Some(CompiledChain::new(&self.chain));
        }
        if !self.mode.uses_networks() && self.cache.two.is_none() {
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

    /// What the refinement and the residual outputs compare with: the position inputs and the
    /// end-effector y axis from the orientation inputs the network reads (roll, pitch, yaw for
    /// an RPY network; r12, r22, r32 otherwise). All-zero r inputs give a position-only target.
    pub fn target(&self) -> Target {
        let rpy = self.nets.as_ref().is_some_and(|n| n.repr == InputRepr::Rpy);
        let axis = if rpy {
            rotation_from_rpy(self.pose[3], self.pose[4], self.pose[5]) * Vector3::y()
        } else {
            Vector3::from(self.y_axis)
        };
        Target::new(self.position(), axis)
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
        let refinement = self.refinement();
        let target = self.target();
        let mut unclamped = [0.0; 3];
        let mut state_q = [0.0; 2];
        let mut unreachable = false;
        let mut refined = None;
        match self.mode {
            Mode::Anfis => {
                let nets = self.nets.as_ref().expect("ANFIS modes load networks");
                let x = self.features(nets.repr);
                for ((j, net), s) in nets.joints.iter().zip(self.cache.scratch.iter_mut()) {
                    unclamped[*j] = net.eval_with(&x, s);
                }
            }
            Mode::AnfisRefined => {
                let nets = self.nets.as_ref().expect("ANFIS modes load networks");
                let x = self.features(nets.repr);
                let fast = self
                    .cache
                    .fast
                    .as_ref()
                    .expect("ensure_cache compiles the chain");
                let scratch = &mut self.cache.scratch;
                // The networks are evaluated only when the continuation from the previous
                // output does not settle (first sample, jumps, unreachable poses).
                let seed = |s: &mut [f64]| {
                    for ((j, net), sc) in nets.joints.iter().zip(scratch.iter_mut()) {
                        s[*j] = net.eval_with(&x, sc);
                    }
                };
                let mut out = [0.0; 3];
                let previous = (self.hist.k > 0).then_some(&self.hist.prev_raw[..dof]);
                let outcome = refinement.solve_with_memo(
                    fast,
                    &self.limits,
                    &target,
                    seed,
                    previous,
                    &mut out[..dof],
                    &mut self.cache.memo,
                );
                refined = Some((out, outcome));
            }
            Mode::Analytic => {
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
            Mode::Differential => {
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
        match refined {
            // The refinement stays inside the limits; a stop "clamps" when it keeps the pose
            // out of reach.
            Some((out, outcome)) => {
                raw = out;
                clamped = !outcome.reachable
                    && (0..dof)
                        .any(|j| raw[j] <= self.limits[j].lower || raw[j] >= self.limits[j].upper);
            }
            None => {
                for j in 0..dof {
                    raw[j] = self.limits[j].clamp(unclamped[j]);
                    clamped |= raw[j] != unclamped[j];
                }
            }
        }
        // A non-finite network output (never seen; a hand-edited file could cause it) must not
        // reach the outputs: hold the previous sample, or the range centre at the start.
        for (j, v) in raw.iter_mut().enumerate().take(dof) {
            if !v.is_finite() {
                *v = if self.hist.k > 0 {
                    self.hist.prev_raw[j]
                } else {
                    self.limits[j].mid()
                };
            }
        }
        // Causal moving average with the arithmetic of `kinematics::ik::moving_average`.
        let mut q = raw;
        let mut acc = [0.0; 3];
        let w = self.effective_window.max(1);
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
        // Without a filter the refined output is `raw`, whose residuals the refinement has.
        let status = match refined {
            Some((out, outcome)) if q == out => outcome,
            _ => match &self.cache.fast {
                Some(fast) => refinement.status(fast, &target, &q[..dof]),
                None => refinement.status(&self.chain, &target, &q[..dof]),
            },
        };
        self.cur = Current {
            raw,
            state_q,
            q,
            acc,
            clamped,
            reachable: status.reachable && !unreachable,
            position_residual: status.position_residual,
            axis_residual: status.axis_residual,
            fixed_point: w <= 1 && refined.is_some_and(|(_, o)| o.fixed_point),
            fresh: true,
        };
    }

    /// Commits the current sample to the history (the body of `do_step`). Returns a message
    /// when the pose becomes unreachable or reachable again (analytic and refined modes, which
    /// solve exactly whenever the pose is reachable; the approximate methods would report
    /// their own error).
    pub fn advance(&mut self, h: f64) -> Option<String> {
        if !self.initialized {
            return None;
        }
        if !self.cur.fresh {
            self.compute();
        }
        let c = self.cur;
        let w = self.effective_window.max(1);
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
        hist.prev_raw = c.raw;
        hist.prev_q = [c.state_q, hist.prev_q[0]];
        hist.diff_q = c.state_q;
        hist.prev_p = p;
        hist.last_h = h;
        hist.k += 1;
        // The export layer brings the outputs up to date after every step, with the inputs
        // unchanged: a fixed point of the refinement would come out again, so skip the
        // recomputation (half the IK evaluations of a host that sets inputs once per step).
        self.cur.fresh = c.fixed_point;
        let exact = matches!(self.mode, Mode::Analytic | Mode::AnfisRefined);
        if exact && c.reachable == hist.unreachable {
            hist.unreachable = !c.reachable;
            return Some(if c.reachable {
                "pose reachable again".to_owned()
            } else {
                format!(
                    "pose at ({:.6}, {:.6}, {:.6}) m is not reachable by chain {} within reach_tolerance = {:e} m (position residual {:.3e} m, axis residual {:.3e} rad); {}",
                    p[0],
                    p[1],
                    p[2],
                    self.chain.name,
                    self.reach_tolerance,
                    c.position_residual,
                    c.axis_residual,
                    match self.mode {
                        Mode::Analytic => "holding the previous solution",
                        _ => "the output is the nearest configuration inside the joint limits",
                    }
                )
            });
        }
        None
    }

    fn touch(&mut self) {
        self.cur.fresh = false;
    }
}

static VARIABLES: &[Variable<AnfisIkFmu>] = &[
    Variable::float64("x", vr::X, |m: &AnfisIkFmu| m.pose[0])
        .set_f64(|m, v| {
            m.pose[0] = v;
            m.touch()
        })
        .input()
        .unit("m")
        .range(-100.0, 100.0)
        .describe("End-effector position x (all modes)"),
    Variable::float64("y", vr::Y, |m: &AnfisIkFmu| m.pose[1])
        .set_f64(|m, v| {
            m.pose[1] = v;
            m.touch()
        })
        .input()
        .unit("m")
        .range(-100.0, 100.0)
        .describe("End-effector position y (all modes)"),
    Variable::float64("z", vr::Z, |m: &AnfisIkFmu| m.pose[2])
        .set_f64(|m, v| {
            m.pose[2] = v;
            m.touch()
        })
        .input()
        .unit("m")
        .range(-100.0, 100.0)
        .describe("End-effector position z (all modes)"),
    Variable::float64("roll", vr::ROLL, |m: &AnfisIkFmu| m.pose[3])
        .set_f64(|m, v| {
            m.pose[3] = v;
            m.touch()
        })
        .input()
        .unit("rad")
        .describe("ZYX roll (about z); used only with networks trained on RPY inputs"),
    Variable::float64("pitch", vr::PITCH, |m: &AnfisIkFmu| m.pose[4])
        .set_f64(|m, v| {
            m.pose[4] = v;
            m.touch()
        })
        .input()
        .unit("rad")
        .describe("ZYX pitch (about y); used only with networks trained on RPY inputs"),
    Variable::float64("yaw", vr::YAW, |m: &AnfisIkFmu| m.pose[5])
        .set_f64(|m, v| {
            m.pose[5] = v;
            m.touch()
        })
        .input()
        .unit("rad")
        .describe("ZYX yaw (about x); used only with networks trained on RPY inputs"),
    Variable::float64("r12", vr::R12, |m: &AnfisIkFmu| m.y_axis[0])
        .set_f64(|m, v| {
            m.y_axis[0] = v;
            m.touch()
        })
        .input()
        .range(-2.0, 2.0)
        .describe("End-effector y axis, x component; read by continuous-input networks (the shipped ones), the refinement and the residuals"),
    Variable::float64("r22", vr::R22, |m: &AnfisIkFmu| m.y_axis[1])
        .set_f64(|m, v| {
            m.y_axis[1] = v;
            m.touch()
        })
        .input()
        .range(-2.0, 2.0)
        .describe("End-effector y axis, y component; read by continuous-input networks (the shipped ones), the refinement and the residuals"),
    Variable::float64("r32", vr::R32, |m: &AnfisIkFmu| m.y_axis[2])
        .set_f64(|m, v| {
            m.y_axis[2] = v;
            m.touch()
        })
        .input()
        .range(-2.0, 2.0)
        .describe("End-effector y axis, z component; read by continuous-input networks (the shipped ones), the refinement and the residuals"),
    Variable::float64("q1", vr::Q1, |m: &AnfisIkFmu| m.cur.q[0])
        .output()
        .unit("rad")
        .depends_on(vr::INPUTS)
        .describe("Joint angle 1, inside its limits, after the moving average (if any)"),
    Variable::float64("q2", vr::Q2, |m: &AnfisIkFmu| m.cur.q[1])
        .output()
        .unit("rad")
        .depends_on(vr::INPUTS)
        .describe("Joint angle 2, inside its limits, after the moving average (if any)"),
    Variable::float64("q3", vr::Q3, |m: &AnfisIkFmu| m.cur.q[2])
        .output()
        .unit("rad")
        .depends_on(vr::INPUTS)
        .describe("Joint angle 3, inside its limits, after the moving average (if any); 0 on 2-dof chains"),
    Variable::boolean("clamped", vr::CLAMPED, |m: &AnfisIkFmu| m.cur.clamped)
        .output()
        .discrete()
        .depends_on(vr::INPUTS)
        .describe("True when the joint limits stopped this sample's IK result: a result outside them was clamped (anfis, analytic, differential), or a joint rests on a stop short of an unreachable pose (anfis_refined)"),
    Variable::boolean("reachable", vr::REACHABLE, |m: &AnfisIkFmu| m.cur.reachable)
        .output()
        .discrete()
        .depends_on(vr::INPUTS)
        .describe("True when the output configuration reaches the pose inputs: position_residual <= reach_tolerance and axis_residual <= reach_tolerance / 0.25 m. In anfis_refined and analytic mode false means the pose is outside the chain's reach within its joint limits (the output is then the nearest configuration); in anfis and differential mode it also reflects the method's own error"),
    Variable::float64("position_residual", vr::POSITION_RESIDUAL, |m: &AnfisIkFmu| {
        m.cur.position_residual
    })
    .output()
    .unit("m")
    .depends_on(vr::INPUTS)
    .describe("|p - FK(q)|: distance between the position inputs and the forward kinematics of the output"),
    Variable::float64("axis_residual", vr::AXIS_RESIDUAL, |m: &AnfisIkFmu| m.cur.axis_residual)
        .output()
        .unit("rad")
        .depends_on(vr::INPUTS)
        .describe("Angle between the end-effector y axis of the inputs (r12..r32, or from roll/pitch/yaw for RPY networks) and that of FK(q); 0 when r12 = r22 = r32 = 0 (position-only target)"),
    Variable::enumeration("mode", vr::MODE, &MODE, |m: &AnfisIkFmu| m.mode.value())
        .set_i32(|m, v| {
            // The export layer admits only declared items (at set time and again at
            // ExitInitializationMode), so `from_value` cannot fail here.
            if let Some(mode) = Mode::from_value(v) {
                m.set_mode(mode);
            }
        })
        .parameter()
        .describe("IK method; anfis_refined (default) and anfis take any chain, analytic and differential need a 2-dof chain"),
    Variable::enumeration("chain", vr::CHAIN, &CHAIN_SELECT, |m: &AnfisIkFmu| {
        m.chain_select.value()
    })
    .set_i32(|m, v| {
        // Declared items only, as for `mode`.
        if let Some(chain) = ChainSelect::from_value(v) {
            m.set_chain(chain);
        }
    })
    .parameter()
    .describe("Built-in chain; in the ANFIS modes it selects the shipped network, and a network_file brings its own chain"),
    Variable::string("network_file", vr::NETWORK_FILE, |m: &AnfisIkFmu| m.network_file.as_str())
        .set_str(|m, s| {
            m.network_file = s.to_owned();
            m.touch()
        })
        .parameter()
        .describe("ANFIS network JSON (kinematics crate, format_version 1); absolute or relative to resources/; empty: resources/anfis-<chain>.json shipped in the FMU"),
    Variable::int32("moving_average_window", vr::MOVING_AVERAGE_WINDOW, |m: &AnfisIkFmu| m.window)
        .set_i32(|m, v| {
            m.window = v;
            m.touch()
        })
        .parameter()
        .describe("Causal moving average over this many samples (communication steps); -1 (default) = as the method needs: 900 (0.9 s at 1 ms, the thesis's) for pure anfis with RPY-input networks, off otherwise (the shipped continuous-input networks, anfis_refined, analytic, differential); 0 or 1 = off"),
    Variable::boolean("initial_from_pose", vr::INITIAL_FROM_POSE, |m: &AnfisIkFmu| m.initial_from_pose)
        .set_bool(|m, v| {
            m.initial_from_pose = v;
            m.touch()
        })
        .parameter()
        .describe("Differential mode: start from the analytic solution of the initial pose (true) or from initial_q1/initial_q2 (false)"),
    Variable::float64("initial_q1", vr::INITIAL_Q1, |m: &AnfisIkFmu| m.initial_q[0])
        .set_f64(|m, v| {
            m.initial_q[0] = v;
            m.touch()
        })
        .parameter()
        .unit("rad")
        .describe("Differential mode, initial_from_pose = false: joint angle 1 at the start"),
    Variable::float64("initial_q2", vr::INITIAL_Q2, |m: &AnfisIkFmu| m.initial_q[1])
        .set_f64(|m, v| {
            m.initial_q[1] = v;
            m.touch()
        })
        .parameter()
        .unit("rad")
        .describe("Differential mode, initial_from_pose = false: joint angle 2 at the start"),
    Variable::float64("feedback_gain", vr::FEEDBACK_GAIN, |m: &AnfisIkFmu| m.feedback_gain)
        .set_f64(|m, v| {
            m.feedback_gain = v;
            m.touch()
        })
        .parameter()
        .unit("Hz")
        .min(0.0)
        .describe("Differential mode: position feedback gain K [1/s] (closed-loop IK); 0 = the thesis's open-loop method"),
    Variable::float64("reach_tolerance", vr::REACH_TOLERANCE, |m: &AnfisIkFmu| m.reach_tolerance)
        .set_f64(|m, v| {
            m.reach_tolerance = v;
            m.touch()
        })
        .parameter()
        .unit("m")
        .range(1e-12, 1.0)
        .describe("Largest residual still reported as reachable: position_residual in m, axis_residual times 0.25 m"),
];

impl FmuModel for AnfisIkFmu {
    const MODEL_IDENTIFIER: &'static str = "AnfisIK";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-AnfisIK-0.1.0-2}";
    const DESCRIPTION: &'static str = "Inverse kinematics of the exoskeleton chains: ANFIS networks (shipped for the 2-dof case study, 2-dof test bench and 3-dof chain) refined on the forward kinematics by default, pure ANFIS with the thesis's moving average, analytic and differential IK for the 2-dof chains; joint limits, reachability and residual outputs";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");

    fn new() -> Self {
        AnfisIkFmu {
            mode: Mode::AnfisRefined,
            chain_select: ChainSelect::Spherical,
            network_file: String::new(),
            window: AUTO_WINDOW,
            initial_from_pose: true,
            initial_q: [0.0; 2],
            feedback_gain: 0.0,
            reach_tolerance: Refinement::default().reach_tolerance,
            pose: [0.0; 6],
            y_axis: [0.0; 3],
            chain: Builtin::ThreeDof.chain(),
            limits: Builtin::ThreeDof.chain().limits(),
            nets: None,
            effective_window: 0,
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
        if matches!(self.mode, Mode::Analytic | Mode::Differential)
            && self.chain_select == ChainSelect::Spherical
        {
            return Err(ParamError {
                name: "mode",
                value: self.mode.value() as f64,
                allowed: "analytic (2) and differential (3) need a 2-dof chain (chain = case_study or test_bench); with chain = spherical use anfis_refined (4) or anfis (1)".into(),
            });
        }
        if !(AUTO_WINDOW..=MAX_WINDOW).contains(&self.window) {
            return Err(ParamError {
                name: "moving_average_window",
                value: self.window as f64,
                allowed: format!(
                    "-1 (as the method needs) or 0 ... {MAX_WINDOW} samples (0 or 1 = off)"
                ),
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
        if self.reach_tolerance.is_nan() || self.reach_tolerance <= 0.0 {
            return Err(ParamError {
                name: "reach_tolerance",
                value: self.reach_tolerance,
                allowed: "> 0 m".into(),
            });
        }
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut Context) -> Result<(), ModelError> {
        let note = self.load(ctx.resource_dir())?;
        ctx.event(note);
        Ok(())
    }

    fn update_outputs(&mut self) {
        // Inputs, parameters and history changes clear `fresh`; otherwise the outputs are
        // already those of the current inputs.
        if !self.cur.fresh {
            self.compute();
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enum_types_match_the_rust_enums() {
        assert_eq!(MODE.items.len(), Mode::ALL.len());
        for (item, mode) in MODE.items.iter().zip(Mode::ALL) {
            assert_eq!(item.1, mode.value());
            assert_eq!(Mode::from_value(item.1), Some(mode));
        }
        assert_eq!(Mode::from_value(0), None);
        assert_eq!(CHAIN_SELECT.items.len(), ChainSelect::ALL.len());
        for (item, chain) in CHAIN_SELECT.items.iter().zip(ChainSelect::ALL) {
            assert_eq!(item.1, chain.value());
            assert_eq!(Builtin::from_item(item.1), Some(chain.builtin()));
            assert_eq!(Builtin::from_name(chain.name()), Some(chain.builtin()));
        }
        assert_eq!(ChainSelect::from_value(4), None);
    }

    #[test]
    fn value_references_are_unique_and_named_in_the_table() {
        let mut seen = std::collections::HashSet::new();
        for v in VARIABLES {
            assert!(seen.insert(v.vr), "vr {} used twice", v.vr);
        }
        for (name, vr) in [
            ("x", vr::X),
            ("r32", vr::R32),
            ("q3", vr::Q3),
            ("reachable", vr::REACHABLE),
            ("reach_tolerance", vr::REACH_TOLERANCE),
        ] {
            assert_eq!(VARIABLES.iter().find(|v| v.name == name).unwrap().vr, vr);
        }
    }
}
