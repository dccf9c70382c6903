//! The execution layer: instantiates a [`System`], initializes it and steps it.
//!
//! # Data layout (why the hot loop is cheap)
//!
//! Every exchanged or logged value lives in one flat `Vec<f64>` (the *store*). Each
//! component owns contiguous slot ranges — Real outputs, Integer outputs, Boolean outputs,
//! then the same for inputs — so `get_real` writes straight into the store and `set_real`
//! reads straight from it. Connections are precomputed into per-component lists of
//! `(dst slot, src slot, factor, offset)`. A macro step therefore does, per component:
//! evaluate its links, one `set_real`, one `doStep`, one `get_real` — no allocation, no
//! hashing, no string work. Integers and Booleans are carried as `f64` (exact for
//! integers up to 2^53) and converted in small preallocated buffers.
//!
//! # Semantics
//!
//! * Macro step `n` covers `[t_n, t_{n+1}]`, `t_n = start + n·h` (the last step is
//!   clipped to the stop time).
//! * Gauss–Seidel: in [`crate::algorithm::gauss_seidel_order`], each component sets its
//!   inputs from the current store (already-stepped components show `t_{n+1}` values),
//!   steps, and publishes its outputs. Jacobi: all components set inputs from the `t_n`
//!   values, then all step, then all publish.
//! * A component with step multiple `k` steps at macro steps `n ≡ 0 (mod k)` with step
//!   `k·h`; in between its outputs hold.
//! * Initialization: all FMUs enter initialization mode, then the master iterates
//!   "set inputs, get outputs" in Gauss–Seidel order until the store stops changing, then
//!   all exit.
//! * Step rejection (opt-in, [`ExecutionConfig::step_rejection`]): with every FMU able
//!   to save its state, a macro step in which any
//!   `doStep` returns Discarded is undone (all states and the store restored) and redone
//!   as 2, 4, 8, … equal sub-steps per component, up to `max_retries` halvings. Input
//!   signals and events are held at their `t_n` values within the sub-steps.

use std::collections::HashMap;
use std::fmt;
use std::ops::Range;
use std::time::{Duration, Instant};

use crate::algorithm::{self, Algorithm};
use crate::instance::{CoSimInstance, FmuError, SavedState, StepOutcome};
use crate::model_description::{Causality, StartValue, ValueKind};
use crate::observer::{Layout, LoggedVariable, Observer, ObserverError};
use crate::realtime::{Pacer, RealTimeStats};
use crate::scenario::{ActionKind, InputTable, Interpolation, Scenario};
use crate::system::{System, VarRef};

#[derive(Debug, Clone)]
pub struct ExecutionConfig {
    /// Defaults: the SSD's or FMU's default experiment, else 0.
    pub start_time: Option<f64>,
    /// Defaults: the SSD's or FMU's default experiment, else 1.
    pub stop_time: Option<f64>,
    /// Defaults: the smallest FMU default step size, else (stop − start)/1000.
    pub step_size: Option<f64>,
    pub algorithm: Algorithm,
    /// Defaults to the step size (one row per macro step).
    pub output_interval: Option<f64>,
    /// Pace at this real-time factor (simulated s per wall s).
    pub real_time: Option<f64>,
    /// Retry Discarded steps (needs every FMU to save/restore state). Off by default:
    /// it saves and frees every FMU's state at every macro step, an allocation and a copy
    /// per FMU per step that dominates the cost of cheap FMUs.
    pub step_rejection: bool,
    pub max_retries: u32,
    pub init_tolerance: f64,
    pub init_max_iterations: u32,
    /// Also record connected/driven inputs.
    pub log_inputs: bool,
    pub fmu_logging: bool,
    /// Measure time spent in each component's `doStep`.
    pub profile: bool,
    pub interpolation: Interpolation,
    /// Show a progress bar (the CLI sets this for tty runs).
    pub progress: bool,
}

impl Default for ExecutionConfig {
    fn default() -> Self {
        ExecutionConfig {
            start_time: None,
            stop_time: None,
            step_size: None,
            algorithm: Algorithm::GaussSeidel,
            output_interval: None,
            real_time: None,
            step_rejection: false,
            max_retries: 8,
            init_tolerance: 1e-10,
            init_max_iterations: 100,
            log_inputs: false,
            fmu_logging: false,
            profile: true,
            interpolation: Interpolation::Linear,
            progress: false,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ExecError {
    #[error("{0}")]
    Config(String),
    #[error("{0}")]
    AlgebraicLoop(algorithm::AlgebraicLoop),
    #[error("{context}: {source}")]
    Fmu {
        context: String,
        #[source]
        source: FmuError,
    },
    #[error(
        "initialization did not converge after {iterations} iterations; still changing: {changing} (components: {components})"
    )]
    InitNotConverged {
        iterations: u32,
        changing: String,
        components: String,
    },
    #[error("t = {time}: component '{component}' discarded the step{hint}")]
    Discarded {
        time: f64,
        component: String,
        hint: String,
    },
    #[error(transparent)]
    Observer(#[from] ObserverError),
}

fn fmu_err(context: impl Into<String>) -> impl FnOnce(FmuError) -> ExecError {
    let context = context.into();
    move |source| ExecError::Fmu { context, source }
}

#[derive(Debug, Clone, Copy)]
struct Link {
    dst: usize,
    src: usize,
    factor: f64,
    offset: f64,
}

#[derive(Debug, Clone, Copy)]
struct Modifier {
    slot: usize,
    override_value: Option<f64>,
    bias: f64,
}

fn apply_mods(store: &mut [f64], mods: &[Modifier]) {
    for m in mods {
        let base = m.override_value.unwrap_or(store[m.slot]);
        store[m.slot] = base + m.bias;
    }
}

/// Runtime state of one component.
struct Comp {
    name: String,
    inst: Box<dyn CoSimInstance>,
    step_multiple: u64,
    real_out_vrs: Vec<u32>,
    real_out: Range<usize>,
    int_out_vrs: Vec<u32>,
    int_out: Range<usize>,
    bool_out_vrs: Vec<u32>,
    bool_out: Range<usize>,
    real_in_vrs: Vec<u32>,
    real_in: Range<usize>,
    int_in_vrs: Vec<u32>,
    int_in: Range<usize>,
    bool_in_vrs: Vec<u32>,
    bool_in: Range<usize>,
    int_buf: Vec<i64>,
    bool_buf: Vec<bool>,
    real_links: Vec<Link>,
    /// Integer and Boolean links (rounded after the affine map).
    int_links: Vec<Link>,
    /// `(slot, index into Execution::ext)` for inputs not fed by a connection.
    externals: Vec<(usize, usize)>,
    in_mods: Vec<Modifier>,
    out_mods: Vec<Modifier>,
    /// Time inside doStep, in [`ticks`] (converted to seconds at the end of a run).
    busy_ticks: u64,
    steps: u64,
    saved: Option<SavedState>,
}

impl Comp {
    #[inline]
    fn set_inputs(&mut self, store: &mut [f64], ext: &[f64]) -> Result<(), FmuError> {
        for l in &self.real_links {
            store[l.dst] = l.factor * store[l.src] + l.offset;
        }
        for l in &self.int_links {
            store[l.dst] = (l.factor * store[l.src] + l.offset).round();
        }
        for &(slot, e) in &self.externals {
            store[slot] = ext[e];
        }
        if !self.in_mods.is_empty() {
            apply_mods(store, &self.in_mods);
        }
        if !self.real_in_vrs.is_empty() {
            self.inst
                .set_real(&self.real_in_vrs, &store[self.real_in.clone()])?;
        }
        if !self.int_in_vrs.is_empty() {
            let n = self.int_in_vrs.len();
            for (b, v) in self.int_buf[..n]
                .iter_mut()
                .zip(&store[self.int_in.clone()])
            {
                *b = *v as i64;
            }
            self.inst
                .set_integer(&self.int_in_vrs, &self.int_buf[..n])?;
        }
        if !self.bool_in_vrs.is_empty() {
            let n = self.bool_in_vrs.len();
            for (b, v) in self.bool_buf[..n]
                .iter_mut()
                .zip(&store[self.bool_in.clone()])
            {
                *b = *v != 0.0;
            }
            self.inst
                .set_boolean(&self.bool_in_vrs, &self.bool_buf[..n])?;
        }
        Ok(())
    }

    #[inline]
    fn get_outputs(&mut self, store: &mut [f64]) -> Result<(), FmuError> {
        if !self.real_out_vrs.is_empty() {
            self.inst
                .get_real(&self.real_out_vrs, &mut store[self.real_out.clone()])?;
        }
        if !self.int_out_vrs.is_empty() {
            let n = self.int_out_vrs.len();
            self.inst
                .get_integer(&self.int_out_vrs, &mut self.int_buf[..n])?;
            for (s, v) in store[self.int_out.clone()]
                .iter_mut()
                .zip(&self.int_buf[..n])
            {
                *s = *v as f64;
            }
        }
        if !self.bool_out_vrs.is_empty() {
            let n = self.bool_out_vrs.len();
            self.inst
                .get_boolean(&self.bool_out_vrs, &mut self.bool_buf[..n])?;
            for (s, v) in store[self.bool_out.clone()]
                .iter_mut()
                .zip(&self.bool_buf[..n])
            {
                *s = if *v { 1.0 } else { 0.0 };
            }
        }
        if !self.out_mods.is_empty() {
            apply_mods(store, &self.out_mods);
        }
        Ok(())
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64, profile: bool) -> Result<StepOutcome, FmuError> {
        self.steps += 1;
        if profile {
            let start = ticks::now();
            let r = self.inst.do_step(t, h);
            self.busy_ticks += ticks::now().wrapping_sub(start);
            r
        } else {
            self.inst.do_step(t, h)
        }
    }
}

/// A CSV column driving an input.
struct Signal {
    table: usize,
    column: usize,
    ext: usize,
    hold: bool,
    hint: usize,
}

#[derive(Debug, Clone, Copy)]
enum Target {
    InputSlot(usize),
    OutputSlot(usize),
    /// An external (unconnected) input's base value.
    ExternalBase(usize),
    Direct(u32, ValueKind),
}

struct ResolvedEvent {
    time: f64,
    component: usize,
    target: Target,
    action: ActionKind,
    value: f64,
    label: String,
}

/// Per-component run statistics.
#[derive(Debug, Clone)]
pub struct ComponentStats {
    pub name: String,
    pub do_step_time: Duration,
    pub steps: u64,
}

#[derive(Debug, Clone)]
pub struct RunSummary {
    pub algorithm: Algorithm,
    pub macro_steps: u64,
    pub step_size: f64,
    pub start_time: f64,
    pub end_time: f64,
    pub wall_time: Duration,
    pub init_time: Duration,
    pub components: Vec<ComponentStats>,
    /// Wall time of the stepping loop not spent in `doStep` (set/get included).
    pub master_time: Duration,
    pub rejected_steps: u64,
    pub output_rows: u64,
    pub realtime: Option<RealTimeStats>,
    /// Set when an FMU asked to terminate early.
    pub terminated_by: Option<String>,
}

impl RunSummary {
    pub fn real_time_factor(&self) -> f64 {
        (self.end_time - self.start_time) / self.wall_time.as_secs_f64().max(1e-12)
    }
}

fn per(total: Duration, count: u64) -> Duration {
    Duration::from_secs_f64(total.as_secs_f64() / count.max(1) as f64)
}

fn fmt_dur(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s >= 1.0 {
        format!("{s:.3} s")
    } else if s >= 1e-3 {
        format!("{:.3} ms", s * 1e3)
    } else if s >= 1e-6 {
        format!("{:.1} µs", s * 1e6)
    } else {
        format!("{} ns", d.as_nanos())
    }
}

impl fmt::Display for RunSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "simulated {} s .. {} s in {} macro steps of {} s ({})",
            self.start_time, self.end_time, self.macro_steps, self.step_size, self.algorithm
        )?;
        writeln!(
            f,
            "wall time {} (initialization {}), real-time factor {:.1}",
            fmt_dur(self.wall_time),
            fmt_dur(self.init_time),
            self.real_time_factor()
        )?;
        let steps = self.macro_steps.max(1);
        for c in &self.components {
            writeln!(
                f,
                "  {:<24} doStep {:>12}  {:>8} steps  {:>10}/step",
                c.name,
                fmt_dur(c.do_step_time),
                c.steps,
                fmt_dur(per(c.do_step_time, c.steps))
            )?;
        }
        writeln!(
            f,
            "  {:<24} {:>19}  {:>8}        {:>10}/macro step",
            "master (exchange, I/O)",
            fmt_dur(self.master_time),
            "",
            fmt_dur(per(self.master_time, steps))
        )?;
        if self.rejected_steps > 0 {
            writeln!(
                f,
                "rejected and retried macro steps: {}",
                self.rejected_steps
            )?;
        }
        if let Some(rt) = &self.realtime {
            writeln!(
                f,
                "real time x{}: lateness p50 {} p99 {} max {}, {} deadline misses (worst overrun {})",
                rt.factor,
                fmt_dur(rt.p50),
                fmt_dur(rt.p99),
                fmt_dur(rt.max),
                rt.deadline_misses,
                fmt_dur(rt.worst_overrun)
            )?;
        }
        if let Some(c) = &self.terminated_by {
            writeln!(f, "terminated early at t = {} by {c}", self.end_time)?;
        }
        write!(f, "{} output rows", self.output_rows)
    }
}

pub struct Execution {
    system: System,
    config: ExecutionConfig,
    comps: Vec<Comp>,
    order: Vec<usize>,
    store: Vec<f64>,
    snapshot: Vec<f64>,
    ext: Vec<f64>,
    slot_of: HashMap<VarRef, usize>,
    layout: Layout,
    tables: Vec<InputTable>,
    signals: Vec<Signal>,
    events: Vec<ResolvedEvent>,
    next_event: usize,
    start: f64,
    stop: f64,
    h: f64,
    total_steps: u64,
    /// The last step is shorter than `h` (stop time not a multiple of `h`).
    short_last: bool,
    output_every: u64,
    n: u64,
    rejection: bool,
    rejected: u64,
    initialized: bool,
    terminated_by: Option<String>,
    /// Warnings found while setting up (also printed by the CLI).
    pub warnings: Vec<String>,
}

impl Execution {
    pub fn new(
        system: System,
        config: ExecutionConfig,
        scenario: Option<&Scenario>,
        inputs: Vec<InputTable>,
    ) -> Result<Execution, ExecError> {
        let mut warnings = system.warnings.clone();
        let cfg_err = |m: String| ExecError::Config(m);

        // Times.
        let defaults: Vec<_> = system
            .components
            .iter()
            .filter_map(|c| c.model_description().default_experiment.clone())
            .collect();
        let start = config
            .start_time
            .or(system.start_time)
            .or_else(|| defaults.iter().find_map(|d| d.start_time))
            .unwrap_or(0.0);
        let stop = config
            .stop_time
            .or(system.stop_time)
            .or_else(|| defaults.iter().find_map(|d| d.stop_time))
            .unwrap_or(start + 1.0);
        if stop.partial_cmp(&start) != Some(std::cmp::Ordering::Greater) {
            return Err(cfg_err(format!(
                "stop time {stop} is not after start time {start}"
            )));
        }
        let h = config
            .step_size
            .or_else(|| {
                defaults
                    .iter()
                    .filter_map(|d| d.step_size)
                    .filter(|h| *h > 0.0)
                    .min_by(f64::total_cmp)
            })
            .unwrap_or((stop - start) / 1000.0);
        if h.is_nan() || h <= 0.0 || h.is_infinite() {
            return Err(cfg_err(format!("step size {h} is not positive")));
        }
        let ratio = (stop - start) / h;
        // Tolerate rounding in stop/h (1/0.1 may come out as 10.000000000000002).
        let total_steps = (ratio - 1e-9 * ratio.max(1.0)).ceil().max(1.0) as u64;
        let short_last = start + total_steps as f64 * h > stop + 1e-9 * h;
        let output_every = match config.output_interval {
            None => 1,
            Some(i) if i > 0.0 => {
                let k = (i / h).round().max(1.0);
                if ((k * h - i) / i).abs() > 1e-6 {
                    warnings.push(format!(
                        "output interval {i} is not a multiple of the step size {h}; using {}",
                        k * h
                    ));
                }
                k as u64
            }
            Some(i) => return Err(cfg_err(format!("output interval {i} is not positive"))),
        };

        // Order and loops.
        let loops = algorithm::algebraic_loops(&system);
        if let Some(l) = loops.first() {
            if config.algorithm == Algorithm::GaussSeidel {
                return Err(ExecError::AlgebraicLoop(l.clone()));
            }
            for l in &loops {
                warnings.push(format!("{l}; Jacobi breaks it with a one-step delay"));
            }
        }
        let order = algorithm::gauss_seidel_order(&system);

        // Which inputs get slots: connected ones, CSV-driven ones, scenario targets.
        let mut driven: HashMap<VarRef, String> = HashMap::new();
        for c in &system.connections {
            driven.insert(c.to, format!("connection {}", c.origin));
        }
        let mut signal_refs = Vec::new();
        for (ti, t) in inputs.iter().enumerate() {
            for (ci, col) in t.columns.iter().enumerate() {
                let r = system
                    .resolve(col)
                    .map_err(|e| cfg_err(format!("input column '{col}': {e}")))?;
                let v = system.variable(r);
                if v.causality != Causality::Input {
                    return Err(cfg_err(format!(
                        "input column '{col}': the variable is not an input"
                    )));
                }
                if !matches!(
                    v.declared_type.kind(),
                    ValueKind::Real | ValueKind::Integer | ValueKind::Boolean
                ) {
                    return Err(cfg_err(format!(
                        "input column '{col}': only Real, Integer and Boolean inputs can be driven"
                    )));
                }
                if let Some(other) = driven.get(&r) {
                    return Err(cfg_err(format!(
                        "input '{col}' has two sources: the input file column and {other}"
                    )));
                }
                driven.insert(r, format!("input file column '{col}'"));
                signal_refs.push((ti, ci, r));
            }
        }
        let mut scenario_refs = Vec::new();
        if let Some(s) = scenario {
            for e in &s.events {
                let r = system
                    .resolve(&e.variable)
                    .map_err(|m| cfg_err(format!("scenario event at t = {}: {m}", e.time)))?;
                scenario_refs.push(r);
            }
        }

        // Slot allocation.
        let sources: std::collections::HashSet<VarRef> =
            system.connections.iter().map(|c| c.from).collect();
        let mut comps = Vec::new();
        let mut slot_of = HashMap::new();
        let mut next = 0usize;
        let mut store = Vec::new();
        let mut layout = Layout {
            components: system.components.iter().map(|c| c.name.clone()).collect(),
            variables: Vec::new(),
        };
        for (ci, c) in system.components.iter().enumerate() {
            let md = c.model_description();
            let mut alloc = |want: &dyn Fn(usize) -> bool,
                             store: &mut Vec<f64>,
                             slot_of: &mut HashMap<VarRef, usize>|
             -> (Vec<u32>, Range<usize>) {
                let begin = next;
                let mut vrs = Vec::new();
                for (vi, v) in md.variables.iter().enumerate() {
                    if want(vi) {
                        vrs.push(v.value_reference);
                        slot_of.insert(
                            VarRef {
                                component: ci,
                                variable: vi,
                            },
                            next,
                        );
                        let binding = c.bindings.iter().rev().find(|b| b.variable == vi);
                        let start = binding.map(|b| &b.value).or(v.start.as_ref());
                        store.push(match start {
                            Some(StartValue::Real(x)) => *x,
                            Some(StartValue::Integer(i)) => *i as f64,
                            Some(StartValue::Boolean(b)) => f64::from(u8::from(*b)),
                            _ => 0.0,
                        });
                        next += 1;
                    }
                }
                (vrs, begin..next)
            };
            // Outputs, and locals that feed a connection (SSP: a connected local acts as an
            // output).
            let is_out = |vi: usize, k: ValueKind| {
                let v = &md.variables[vi];
                let r = VarRef {
                    component: ci,
                    variable: vi,
                };
                v.declared_type.kind() == k
                    && (v.causality == Causality::Output
                        || (v.causality == Causality::Local && sources.contains(&r)))
            };
            let r = |vi: usize| VarRef {
                component: ci,
                variable: vi,
            };
            let is_in = |vi: usize, k: ValueKind| {
                let v = &md.variables[vi];
                v.causality == Causality::Input
                    && v.declared_type.kind() == k
                    && (driven.contains_key(&r(vi)) || scenario_refs.contains(&r(vi)))
            };
            let (real_out_vrs, real_out) =
                alloc(&|vi| is_out(vi, ValueKind::Real), &mut store, &mut slot_of);
            let (int_out_vrs, int_out) = alloc(
                &|vi| is_out(vi, ValueKind::Integer),
                &mut store,
                &mut slot_of,
            );
            let (bool_out_vrs, bool_out) = alloc(
                &|vi| is_out(vi, ValueKind::Boolean),
                &mut store,
                &mut slot_of,
            );
            let (real_in_vrs, real_in) =
                alloc(&|vi| is_in(vi, ValueKind::Real), &mut store, &mut slot_of);
            let (int_in_vrs, int_in) = alloc(
                &|vi| is_in(vi, ValueKind::Integer),
                &mut store,
                &mut slot_of,
            );
            let (bool_in_vrs, bool_in) = alloc(
                &|vi| is_in(vi, ValueKind::Boolean),
                &mut store,
                &mut slot_of,
            );
            for range in [&real_out, &int_out, &bool_out] {
                for s in range.clone() {
                    layout.variables.push(logged(&system, &slot_of, ci, s));
                }
            }
            if config.log_inputs {
                for range in [&real_in, &int_in, &bool_in] {
                    for s in range.clone() {
                        layout.variables.push(logged(&system, &slot_of, ci, s));
                    }
                }
            }
            let inst = c
                .model
                .instantiate(&c.name, config.fmu_logging)
                .map_err(fmu_err(format!("instantiating component '{}'", c.name)))?;
            let nint = int_in_vrs.len().max(int_out_vrs.len());
            let nbool = bool_in_vrs.len().max(bool_out_vrs.len());
            comps.push(Comp {
                name: c.name.clone(),
                inst,
                step_multiple: u64::from(c.step_multiple.max(1)),
                real_out_vrs,
                real_out,
                int_out_vrs,
                int_out,
                bool_out_vrs,
                bool_out,
                real_in_vrs,
                real_in,
                int_in_vrs,
                int_in,
                bool_in_vrs,
                bool_in,
                int_buf: vec![0; nint],
                bool_buf: vec![false; nbool],
                real_links: Vec::new(),
                int_links: Vec::new(),
                externals: Vec::new(),
                in_mods: Vec::new(),
                out_mods: Vec::new(),
                busy_ticks: 0,
                steps: 0,
                saved: None,
            });
        }

        for c in &system.connections {
            let link = Link {
                dst: slot_of[&c.to],
                src: slot_of[&c.from],
                factor: c.transform.factor,
                offset: c.transform.offset,
            };
            let comp = &mut comps[c.to.component];
            match c.kind {
                ValueKind::Real => comp.real_links.push(link),
                _ => comp.int_links.push(link),
            }
        }

        // Unconnected slotted inputs get an external base value.
        let mut ext = Vec::new();
        let mut ext_of: HashMap<VarRef, usize> = HashMap::new();
        let connected: std::collections::HashSet<VarRef> =
            system.connections.iter().map(|c| c.to).collect();
        let mut slotted: Vec<(VarRef, usize)> = slot_of.iter().map(|(r, s)| (*r, *s)).collect();
        slotted.sort_by_key(|(_, s)| *s);
        for (r, s) in slotted {
            let v = system.variable(r);
            if v.causality == Causality::Input && !connected.contains(&r) {
                ext_of.insert(r, ext.len());
                comps[r.component].externals.push((s, ext.len()));
                ext.push(store[s]);
            }
        }
        let signals = signal_refs
            .into_iter()
            .map(|(table, column, r)| Signal {
                table,
                column,
                ext: ext_of[&r],
                hold: config.interpolation == Interpolation::Hold
                    || system.variable(r).declared_type.kind() != ValueKind::Real,
                hint: 0,
            })
            .collect();

        // Events.
        let mut events = Vec::new();
        if let Some(s) = scenario {
            for (e, r) in s.events.iter().zip(&scenario_refs) {
                let v = system.variable(*r);
                let kind = v.declared_type.kind();
                let label = format!(
                    "scenario event {:?} {} at t = {}",
                    e.action, e.variable, e.time
                );
                let slot = slot_of.get(r).copied();
                let target = match (e.action, slot) {
                    (ActionKind::Set, Some(s)) if v.causality == Causality::Input => {
                        match ext_of.get(r) {
                            Some(&x) => Target::ExternalBase(x),
                            None => {
                                let _ = s;
                                return Err(cfg_err(format!(
                                    "{label}: the input is connected; use override"
                                )));
                            }
                        }
                    }
                    (ActionKind::Set, _) => {
                        if !matches!(
                            kind,
                            ValueKind::Real | ValueKind::Integer | ValueKind::Boolean
                        ) || matches!(
                            v.causality,
                            Causality::Output
                                | Causality::CalculatedParameter
                                | Causality::Independent
                        ) || v.variability == crate::model_description::Variability::Constant
                        {
                            return Err(cfg_err(format!(
                                "{label}: only parameters and inputs of type Real, Integer or Boolean can be set"
                            )));
                        }
                        Target::Direct(v.value_reference, kind)
                    }
                    (_, Some(s)) if v.causality == Causality::Input => Target::InputSlot(s),
                    (_, Some(s)) => Target::OutputSlot(s),
                    (_, None) => {
                        return Err(cfg_err(format!(
                            "{label}: override, bias and reset apply to inputs and outputs only"
                        )));
                    }
                };
                events.push(ResolvedEvent {
                    time: e.time,
                    component: r.component,
                    target,
                    action: e.action,
                    value: e.value.unwrap_or(0.0),
                    label,
                });
            }
            events.sort_by(|a, b| a.time.total_cmp(&b.time));
        }

        let cannot_save: Vec<&str> = comps
            .iter()
            .filter(|c| !c.inst.can_save_state())
            .map(|c| c.name.as_str())
            .collect();
        if config.step_rejection && !cannot_save.is_empty() {
            warnings.push(format!(
                "step rejection is off: {} cannot save and restore its state (canGetAndSetFMUstate)",
                cannot_save.join(", ")
            ));
        }
        let rejection = config.step_rejection && cannot_save.is_empty();
        let snapshot = store.clone();
        Ok(Execution {
            system,
            comps,
            order,
            store,
            snapshot,
            ext,
            slot_of,
            layout,
            tables: inputs,
            signals,
            events,
            next_event: 0,
            start,
            stop,
            h,
            total_steps,
            short_last,
            output_every,
            n: 0,
            rejection,
            rejected: 0,
            initialized: false,
            terminated_by: None,
            warnings,
            config,
        })
    }

    pub fn system(&self) -> &System {
        &self.system
    }
    pub fn layout(&self) -> &Layout {
        &self.layout
    }
    pub fn step_size(&self) -> f64 {
        self.h
    }
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }
    /// Component indices in Gauss–Seidel order.
    pub fn order(&self) -> &[usize] {
        &self.order
    }
    /// Whether Discarded steps are retried (requested and supported by all FMUs).
    pub fn step_rejection_active(&self) -> bool {
        self.rejection
    }
    pub fn rejected_steps(&self) -> u64 {
        self.rejected
    }
    /// The current simulation time (`t_n` before macro step `n`).
    pub fn time(&self) -> f64 {
        self.time_at(self.n)
    }
    fn time_at(&self, n: u64) -> f64 {
        if n >= self.total_steps {
            self.stop
        } else {
            self.start + n as f64 * self.h
        }
    }
    pub fn is_finished(&self) -> bool {
        self.n >= self.total_steps || self.terminated_by.is_some()
    }
    /// The current value of a slotted variable (outputs, and driven inputs).
    pub fn value(&self, path: &str) -> Option<f64> {
        let r = self.system.resolve(path).ok()?;
        self.slot_of.get(&r).map(|&s| self.store[s])
    }

    fn apply_events(&mut self, t: f64) -> Result<(), ExecError> {
        let eps = 1e-9 * self.h;
        while self.next_event < self.events.len() && self.events[self.next_event].time <= t + eps {
            let e = &self.events[self.next_event];
            let comp = &mut self.comps[e.component];
            let (slot, outputs) = match e.target {
                Target::InputSlot(s) => (s, false),
                Target::OutputSlot(s) => (s, true),
                Target::ExternalBase(x) => {
                    self.ext[x] = e.value;
                    self.next_event += 1;
                    continue;
                }
                Target::Direct(vr, kind) => {
                    let r = match kind {
                        ValueKind::Real => comp.inst.set_real(&[vr], &[e.value]),
                        ValueKind::Integer => {
                            comp.inst.set_integer(&[vr], &[e.value.round() as i64])
                        }
                        _ => comp.inst.set_boolean(&[vr], &[e.value != 0.0]),
                    };
                    r.map_err(fmu_err(e.label.clone()))?;
                    self.next_event += 1;
                    continue;
                }
            };
            let mods = if outputs {
                &mut comp.out_mods
            } else {
                &mut comp.in_mods
            };
            let existing = mods.iter().position(|m| m.slot == slot);
            match e.action {
                ActionKind::Reset => {
                    if let Some(i) = existing {
                        mods.remove(i);
                    }
                }
                ActionKind::Override | ActionKind::Bias | ActionKind::Set => {
                    let i = existing.unwrap_or_else(|| {
                        mods.push(Modifier {
                            slot,
                            override_value: None,
                            bias: 0.0,
                        });
                        mods.len() - 1
                    });
                    if e.action == ActionKind::Bias {
                        mods[i].bias = e.value;
                    } else {
                        mods[i].override_value = Some(e.value);
                    }
                }
            }
            if outputs && self.initialized {
                // Outputs of a component that is not stepping now must show the change too.
                let label = e.label.clone();
                comp.get_outputs(&mut self.store).map_err(fmu_err(label))?;
            }
            self.next_event += 1;
        }
        Ok(())
    }

    fn update_signals(&mut self, t: f64) {
        for s in &mut self.signals {
            let table = &self.tables[s.table];
            let interp = if s.hold {
                Interpolation::Hold
            } else {
                Interpolation::Linear
            };
            self.ext[s.ext] = table.value(s.column, t, interp, &mut s.hint);
        }
    }

    /// Parameter bindings, initialization mode and the initial fixed point.
    pub fn initialize(&mut self) -> Result<(), ExecError> {
        for (c, sc) in self.comps.iter_mut().zip(&self.system.components) {
            let md = sc.model_description();
            for b in &sc.bindings {
                let vr = md.variables[b.variable].value_reference;
                let ctx = || {
                    format!(
                        "setting {}.{} ({})",
                        sc.name, md.variables[b.variable].name, b.origin
                    )
                };
                let r = match &b.value {
                    StartValue::Real(x) => c.inst.set_real(&[vr], &[*x]),
                    StartValue::Integer(i) => c.inst.set_integer(&[vr], &[*i]),
                    StartValue::Boolean(v) => c.inst.set_boolean(&[vr], &[*v]),
                    StartValue::String(s) => c.inst.set_string(&[vr], std::slice::from_ref(s)),
                };
                r.map_err(fmu_err(ctx()))?;
            }
        }
        for c in &mut self.comps {
            let name = c.name.clone();
            c.inst
                .enter_initialization_mode(self.start, Some(self.stop), None)
                .map_err(fmu_err(format!(
                    "component '{name}': entering initialization mode"
                )))?;
        }
        self.update_signals(self.start);
        self.apply_events(self.start)?;
        let mut prev = self.store.clone();
        let mut converged = false;
        let mut iterations = 0;
        while iterations < self.config.init_max_iterations {
            iterations += 1;
            for &ci in &self.order {
                let c = &mut self.comps[ci];
                let ctx = format!("component '{}': initialization", c.name);
                c.set_inputs(&mut self.store, &self.ext)
                    .map_err(fmu_err(ctx.clone()))?;
                c.get_outputs(&mut self.store).map_err(fmu_err(ctx))?;
            }
            let tol = self.config.init_tolerance;
            converged =
                self.store.iter().zip(&prev).all(|(a, b)| {
                    (a - b).abs() <= tol * (1.0 + b.abs()) || (a.is_nan() && b.is_nan())
                });
            if converged || iterations >= self.config.init_max_iterations {
                break;
            }
            prev.copy_from_slice(&self.store);
        }
        if !converged {
            return Err(self.not_converged(&prev, iterations));
        }
        for c in &mut self.comps {
            let name = c.name.clone();
            c.inst.exit_initialization_mode().map_err(fmu_err(format!(
                "component '{name}': exiting initialization mode"
            )))?;
            c.get_outputs(&mut self.store)
                .map_err(fmu_err(format!("component '{name}': after initialization")))?;
        }
        self.initialized = true;
        Ok(())
    }

    fn not_converged(&self, prev: &[f64], iterations: u32) -> ExecError {
        let tol = self.config.init_tolerance;
        let mut changing = Vec::new();
        let mut components = Vec::new();
        for (r, &s) in &self.slot_of {
            let (a, b) = (self.store[s], prev[s]);
            if (a - b).abs() > tol * (1.0 + b.abs()) {
                let name = match self.system.connections.iter().find(|c| c.to == *r) {
                    Some(c) => format!(
                        "{} -> {}",
                        self.system.describe(c.from),
                        self.system.describe(c.to)
                    ),
                    None => self.system.describe(*r),
                };
                changing.push(name);
                components.push(self.system.components[r.component].name.clone());
            }
        }
        changing.sort();
        components.sort();
        components.dedup();
        ExecError::InitNotConverged {
            iterations,
            changing: changing.join(", "),
            components: components.join(", "),
        }
    }

    /// Performs one macro step. Returns `false` once the run is over.
    pub fn step(&mut self) -> Result<bool, ExecError> {
        if !self.initialized {
            return Err(ExecError::Config("step() before initialize()".into()));
        }
        if self.is_finished() {
            return Ok(false);
        }
        let n = self.n;
        let t = self.time_at(n);
        self.apply_events(t)?;
        self.update_signals(t);
        if self.rejection {
            self.snapshot.copy_from_slice(&self.store);
            for c in &mut self.comps {
                if n.is_multiple_of(c.step_multiple) {
                    let name = c.name.clone();
                    c.saved = Some(
                        c.inst
                            .save_state()
                            .map_err(fmu_err(format!("component '{name}': saving state")))?,
                    );
                }
            }
        }
        let mut level = 0u32;
        loop {
            match self.try_interval(n, level)? {
                Attempt::Done => break,
                Attempt::Terminate(ci) => {
                    self.terminated_by = Some(self.comps[ci].name.clone());
                    break;
                }
                Attempt::Discarded(ci) => {
                    if !self.rejection || level >= self.config.max_retries {
                        let hint = if !self.config.step_rejection {
                            " (enable step rejection, --step-rejection, to retry it with smaller steps)"
                                .to_owned()
                        } else if !self.rejection {
                            " (step rejection needs every FMU to support canGetAndSetFMUstate)"
                                .to_owned()
                        } else {
                            format!(" even with the step divided by {}", 1u64 << level)
                        };
                        return Err(ExecError::Discarded {
                            time: t,
                            component: self.comps[ci].name.clone(),
                            hint,
                        });
                    }
                    self.rejected += 1;
                    level += 1;
                    self.store.copy_from_slice(&self.snapshot);
                    for c in &mut self.comps {
                        if let Some(s) = c.saved {
                            let name = c.name.clone();
                            c.inst
                                .restore_state(s)
                                .map_err(fmu_err(format!("component '{name}': restoring state")))?;
                        }
                    }
                }
            }
        }
        if self.rejection {
            for c in &mut self.comps {
                if let Some(s) = c.saved.take() {
                    let name = c.name.clone();
                    c.inst
                        .free_state(s)
                        .map_err(fmu_err(format!("component '{name}': freeing state")))?;
                }
            }
        }
        self.n += 1;
        Ok(!self.is_finished())
    }

    /// The step of a component active at macro step `n`.
    fn comp_step(&self, n: u64, k: u64) -> f64 {
        let m = (n + k).min(self.total_steps);
        if m == self.total_steps && self.short_last {
            self.stop - self.time_at(n)
        } else {
            (m - n) as f64 * self.h
        }
    }

    fn try_interval(&mut self, n: u64, level: u32) -> Result<Attempt, ExecError> {
        let parts = 1u64 << level;
        let t_n = self.time_at(n);
        let profile = self.config.profile;
        for j in 0..parts {
            match self.config.algorithm {
                Algorithm::GaussSeidel => {
                    for oi in 0..self.order.len() {
                        let ci = self.order[oi];
                        let k = self.comps[ci].step_multiple;
                        if !n.is_multiple_of(k) {
                            continue;
                        }
                        let dt = self.comp_step(n, k) / parts as f64;
                        let t = t_n + j as f64 * dt;
                        let c = &mut self.comps[ci];
                        c.set_inputs(&mut self.store, &self.ext)
                            .map_err(|e| step_err(t, e))?;
                        match c.do_step(t, dt, profile).map_err(|e| step_err(t, e))? {
                            StepOutcome::Completed => {}
                            StepOutcome::Discarded => return Ok(Attempt::Discarded(ci)),
                            StepOutcome::Terminate => {
                                c.get_outputs(&mut self.store).map_err(|e| step_err(t, e))?;
                                return Ok(Attempt::Terminate(ci));
                            }
                        }
                        c.get_outputs(&mut self.store).map_err(|e| step_err(t, e))?;
                    }
                }
                Algorithm::Jacobi => {
                    for c in &mut self.comps {
                        if n.is_multiple_of(c.step_multiple) {
                            c.set_inputs(&mut self.store, &self.ext)
                                .map_err(|e| step_err(t_n, e))?;
                        }
                    }
                    let mut outcome = Attempt::Done;
                    for ci in 0..self.comps.len() {
                        let k = self.comps[ci].step_multiple;
                        if !n.is_multiple_of(k) {
                            continue;
                        }
                        let dt = self.comp_step(n, k) / parts as f64;
                        let t = t_n + j as f64 * dt;
                        match self.comps[ci]
                            .do_step(t, dt, profile)
                            .map_err(|e| step_err(t, e))?
                        {
                            StepOutcome::Completed => {}
                            StepOutcome::Discarded => return Ok(Attempt::Discarded(ci)),
                            StepOutcome::Terminate => outcome = Attempt::Terminate(ci),
                        }
                    }
                    for c in &mut self.comps {
                        if n.is_multiple_of(c.step_multiple) {
                            c.get_outputs(&mut self.store)
                                .map_err(|e| step_err(t_n, e))?;
                        }
                    }
                    if let Attempt::Terminate(_) = outcome {
                        return Ok(outcome);
                    }
                }
            }
        }
        Ok(Attempt::Done)
    }

    fn record(&self, observers: &mut [&mut dyn Observer]) -> Result<(), ExecError> {
        let t = self.time();
        for o in observers.iter_mut() {
            o.record(t, &self.store)?;
        }
        Ok(())
    }

    /// Initializes, steps to the stop time and terminates, recording at output intervals.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer]) -> Result<RunSummary, ExecError> {
        let wall = Instant::now();
        self.initialize()?;
        let init_time = wall.elapsed();
        for o in observers.iter_mut() {
            o.start(&self.layout)?;
        }
        self.record(observers)?;
        let mut rows = 1u64;
        let mut pacer = self.config.real_time.map(|f| Pacer::new(f, self.start));
        if let Some(p) = &mut pacer {
            p.restart();
        }
        let loop_start = Instant::now();
        let loop_ticks_start = ticks::now();
        let mut bar: Option<indicatif::ProgressBar> = None;
        while !self.is_finished() {
            self.step()?;
            if self.n.is_multiple_of(self.output_every) || self.is_finished() {
                self.record(observers)?;
                rows += 1;
            }
            if let Some(p) = &mut pacer {
                p.wait_until(self.time());
            }
            if self.config.progress && self.n.is_multiple_of(256) {
                self.progress(&mut bar, loop_start);
            }
        }
        let loop_time = loop_start.elapsed();
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        for c in &mut self.comps {
            let name = c.name.clone();
            c.inst
                .terminate()
                .map_err(fmu_err(format!("component '{name}': terminate")))?;
        }
        for o in observers.iter_mut() {
            o.finish()?;
        }
        // Convert the components' tick counts with the tick rate seen over the loop.
        let loop_ticks = ticks::now().wrapping_sub(loop_ticks_start).max(1);
        let per_tick = loop_time.as_secs_f64() / loop_ticks as f64;
        let busy_of = |c: &Comp| Duration::from_secs_f64(c.busy_ticks as f64 * per_tick);
        let busy: Duration = self.comps.iter().map(busy_of).sum();
        Ok(RunSummary {
            algorithm: self.config.algorithm,
            macro_steps: self.n,
            step_size: self.h,
            start_time: self.start,
            end_time: self.time(),
            wall_time: wall.elapsed(),
            init_time,
            components: self
                .comps
                .iter()
                .map(|c| ComponentStats {
                    name: c.name.clone(),
                    do_step_time: busy_of(c),
                    steps: c.steps,
                })
                .collect(),
            master_time: loop_time
                .saturating_sub(busy)
                .saturating_sub(pacer.as_ref().map_or(Duration::ZERO, Pacer::waited)),
            rejected_steps: self.rejected,
            output_rows: rows,
            realtime: pacer.map(|p| p.stats()),
            terminated_by: self.terminated_by.clone(),
        })
    }

    fn progress(&self, bar: &mut Option<indicatif::ProgressBar>, loop_start: Instant) {
        if bar.is_none() {
            if loop_start.elapsed() < Duration::from_secs(2) {
                return;
            }
            let b = indicatif::ProgressBar::new(self.total_steps)
                .with_elapsed(loop_start.elapsed())
                .with_position(self.n);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {percent:>3}% t = {msg} s, ETA {eta}",
            ) {
                b.set_style(style.progress_chars("=> "));
            }
            *bar = Some(b);
        }
        if let Some(b) = bar {
            b.set_position(self.n);
            b.set_message(format!("{:.3}", self.time()));
        }
    }
}

enum Attempt {
    Done,
    Discarded(usize),
    Terminate(usize),
}

fn step_err(t: f64, source: FmuError) -> ExecError {
    ExecError::Fmu {
        context: format!("t = {t}"),
        source,
    }
}

fn logged(
    system: &System,
    slot_of: &HashMap<VarRef, usize>,
    ci: usize,
    slot: usize,
) -> LoggedVariable {
    let (r, _) = slot_of
        .iter()
        .find(|(r, s)| r.component == ci && **s == slot)
        .expect("slot was allocated for this component");
    let v = system.variable(*r);
    LoggedVariable {
        component: ci,
        name: v.name.clone(),
        kind: v.declared_type.kind(),
        slot,
    }
}

/// A cheap monotonic counter for per-component doStep timing. Reading the OS clock twice
/// per FMU step costs tens of nanoseconds on virtual machines, as much as a trivial FMU's
/// whole step; the x86-64 time-stamp counter costs a few. Counts are converted to seconds
/// with the rate observed over the run, so only their ratio to wall time matters.
mod ticks {
    #[cfg(target_arch = "x86_64")]
    #[inline]
    pub fn now() -> u64 {
        // SAFETY: RDTSC has no preconditions on x86-64.
        #[allow(unused_unsafe)]
        unsafe {
            core::arch::x86_64::_rdtsc()
        }
    }

    #[cfg(not(target_arch = "x86_64"))]
    #[inline]
    pub fn now() -> u64 {
        use std::sync::OnceLock;
        use std::time::Instant;
        static EPOCH: OnceLock<Instant> = OnceLock::new();
        EPOCH.get_or_init(Instant::now).elapsed().as_nanos() as u64
    }
}
