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
//! Within each output range the outputs the run needs every step (connection sources and
//! scenario targets) come first. A run with no observer reads only those after each step
//! (the rest would be fetched from the FMU just to be overwritten unread) and reads every
//! output once at the end, so [`Execution::value`] and the summary still see them all;
//! the non-finite check then covers the outputs that can spread through connections. Each
//! component's value-reference lists are checked by its instance once, when the execution
//! is built ([`crate::instance::CheckedVrs`]: a wrong reference fails the set-up naming
//! the component), so a step passes them to the FMU unexamined and costs a few C calls
//! per component and no allocation (`tests/no_alloc.rs`). Connections without a
//! transformation (all of the exoskeleton's) are plain slot copies.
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
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

mod algorithms;
mod component;
mod manipulators;
mod setup;
mod stage;
mod summary;

pub use algorithms::{CoSimAlgorithm, GaussSeidel, Jacobi, StepResult};
pub use manipulators::Manipulator;
pub use stage::Stage;
pub use summary::{ComponentStats, RunSummary};

use component::{Comp, ticks};
use manipulators::{InputSignals, ScenarioEvents, Signal};
use setup::{
    Drive, Slots, Timing, external_inputs, link_connections, resolve_events,
    step_rejection_possible,
};
use stage::Clock;

use crate::algorithm::{self, Algorithm};
use crate::instance::FmuError;
use crate::model_description::{StartValue, ValueKind};
use crate::observer::{Layout, Observer, ObserverError};
use crate::realtime::Pacer;
use crate::scenario::{InputTable, Interpolation, Scenario};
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
    /// Refuse runs of more macro steps than this (a mistyped step size or stop time would
    /// otherwise run for days without a word).
    pub max_steps: u64,
}

/// The default of [`ExecutionConfig::max_steps`]: a billion macro steps (11.6 days of
/// simulated time at 1 ms).
pub const DEFAULT_MAX_STEPS: u64 = 1_000_000_000;

/// Where a run is, passed to the callback set with [`Execution::on_progress`].
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Macro steps done.
    pub steps: u64,
    /// Macro steps the run takes.
    pub total_steps: u64,
    /// Simulation time reached.
    pub time: f64,
}

/// A progress callback (the CLI draws a progress bar with it).
pub type ProgressFn = Box<dyn FnMut(&Progress)>;

/// How many macro steps pass between two progress callbacks.
pub const PROGRESS_EVERY: u64 = 256;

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
            max_steps: DEFAULT_MAX_STEPS,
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
    #[error(
        "t = {time}: component '{component}' returned {variable} = {value}; stopping (a non-finite value would spread through the connections)"
    )]
    NonFinite {
        time: f64,
        component: String,
        variable: String,
        value: f64,
    },
    #[error(
        "interrupted at t = {time} after {steps} macro steps; the results up to then are written and closed"
    )]
    Interrupted { time: f64, steps: u64 },
    #[error(transparent)]
    Observer(#[from] ObserverError),
}

fn fmu_err(context: impl Into<String>) -> impl FnOnce(FmuError) -> ExecError {
    let context = context.into();
    move |source| ExecError::Fmu { context, source }
}

/// A prepared run of a [`System`]: its components instantiated, its value store laid out,
/// its algorithm and manipulators chosen. [`Execution::run`] runs it to the end;
/// [`Execution::initialize`] and [`Execution::step`] drive it step by step.
pub struct Execution {
    system: System,
    config: ExecutionConfig,
    comps: Vec<Comp>,
    algorithm: Box<dyn CoSimAlgorithm>,
    /// Applied in this order at the start of every macro step: events, then signals.
    manipulators: Vec<Box<dyn Manipulator>>,
    store: Vec<f64>,
    snapshot: Vec<f64>,
    ext: Vec<f64>,
    slot_of: HashMap<VarRef, usize>,
    layout: Layout,
    clock: Clock,
    output_every: u64,
    n: u64,
    rejection: bool,
    rejected: u64,
    initialized: bool,
    /// Set by [`Execution::run`] when no observer records: steps then read only the
    /// outputs the run needs (connection sources, scenario targets), and every output is
    /// read once more at the end, so [`Execution::value`] shows them all.
    exchanged_only: bool,
    terminated_by: Option<String>,
    /// Warnings found while setting up (also printed by the CLI).
    pub warnings: Vec<String>,
    progress: Option<ProgressFn>,
    stop_flag: Option<Arc<AtomicBool>>,
}

impl Execution {
    /// Prepares a run: resolves the times, orders the components, allocates the value
    /// store, instantiates every FMU, resolves the input signals and scenario events.
    pub fn new(
        system: System,
        config: ExecutionConfig,
        scenario: Option<&Scenario>,
        inputs: Vec<InputTable>,
    ) -> Result<Execution, ExecError> {
        let mut warnings = system.warnings.clone();
        let timing = Timing::resolve(&system, &config, &mut warnings)?;
        let mut algorithm = algorithms::for_kind(config.algorithm);
        algorithm.setup(&system, &mut warnings)?;
        let drive = Drive::resolve(&system, &inputs, scenario)?;
        let Slots {
            mut comps,
            slot_of,
            store,
            layout,
        } = Slots::allocate(&system, &config, &drive)?;
        link_connections(&system, &mut comps, &slot_of);
        let (ext, ext_of) = external_inputs(&system, &mut comps, &slot_of, &store);
        let signals: Vec<Signal> = drive
            .signals
            .iter()
            .map(|&(table, column, r)| Signal {
                table,
                column,
                ext: ext_of[&r],
                hold: config.interpolation == Interpolation::Hold
                    || system.variable(r).declared_type.kind() != ValueKind::Real,
                hint: 0,
            })
            .collect();
        let mut manipulators: Vec<Box<dyn Manipulator>> = Vec::new();
        if let Some(s) = scenario {
            manipulators.push(Box::new(ScenarioEvents {
                events: resolve_events(&system, s, &drive.scenario, &slot_of, &ext_of)?,
                next: 0,
                tolerance: 1e-9 * timing.h,
            }));
        }
        if !signals.is_empty() {
            manipulators.push(Box::new(InputSignals {
                tables: inputs,
                signals,
            }));
        }
        let rejection = step_rejection_possible(&comps, &config, &mut warnings);
        let snapshot = store.clone();
        Ok(Execution {
            system,
            comps,
            algorithm,
            manipulators,
            store,
            snapshot,
            ext,
            slot_of,
            layout,
            clock: Clock {
                start: timing.start,
                stop: timing.stop,
                h: timing.h,
                total_steps: timing.total_steps,
                short_last: timing.short_last,
            },
            output_every: timing.output_every,
            n: 0,
            rejection,
            rejected: 0,
            initialized: false,
            exchanged_only: false,
            terminated_by: None,
            warnings,
            config,
            progress: None,
            stop_flag: None,
        })
    }

    /// Calls `f` every [`PROGRESS_EVERY`] macro steps of [`Execution::run`].
    pub fn on_progress(&mut self, f: ProgressFn) {
        self.progress = Some(f);
    }

    /// [`Execution::run`] checks `flag` after every macro step; once it is set (by a
    /// signal handler, say) the run finishes that step, records it, terminates the FMUs,
    /// closes the observers and returns [`ExecError::Interrupted`].
    pub fn set_stop_flag(&mut self, flag: Arc<AtomicBool>) {
        self.stop_flag = Some(flag);
    }

    pub fn system(&self) -> &System {
        &self.system
    }
    pub fn layout(&self) -> &Layout {
        &self.layout
    }
    pub fn step_size(&self) -> f64 {
        self.clock.h
    }
    /// The time the run ends at.
    pub fn stop_time(&self) -> f64 {
        self.clock.stop
    }
    pub fn total_steps(&self) -> u64 {
        self.clock.total_steps
    }
    /// Component indices in Gauss–Seidel order.
    pub fn order(&self) -> &[usize] {
        self.algorithm.order()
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
        self.clock.time_at(self.n)
    }
    pub fn is_finished(&self) -> bool {
        self.n >= self.clock.total_steps || self.terminated_by.is_some()
    }
    /// The current value of a slotted variable (outputs, and driven inputs).
    pub fn value(&self, path: &str) -> Option<f64> {
        let r = self.system.resolve(path).ok()?;
        self.slot_of.get(&r).map(|&s| self.store[s])
    }

    /// Lends the components and values to an algorithm or manipulator.
    fn stage(
        &mut self,
    ) -> (
        Stage<'_>,
        &mut dyn CoSimAlgorithm,
        &mut [Box<dyn Manipulator>],
    ) {
        let stage = Stage {
            comps: &mut self.comps,
            store: &mut self.store,
            ext: &mut self.ext,
            clock: self.clock,
            profile: self.config.profile,
            initialized: self.initialized,
            exchanged_only: self.exchanged_only,
        };
        (stage, self.algorithm.as_mut(), &mut self.manipulators)
    }

    /// Runs the manipulators at time `t`.
    fn manipulate(&mut self, t: f64) -> Result<(), ExecError> {
        let (mut stage, _, manipulators) = self.stage();
        for m in manipulators.iter_mut() {
            m.step_commencing(t, &mut stage)?;
        }
        Ok(())
    }

    /// Parameter bindings, initialization mode and the initial fixed point.
    pub fn initialize(&mut self) -> Result<(), ExecError> {
        self.apply_bindings()?;
        let (start, stop) = (self.clock.start, self.clock.stop);
        for c in &mut self.comps {
            let name = c.name.clone();
            c.inst
                .enter_initialization_mode(start, Some(stop), None)
                .map_err(fmu_err(format!(
                    "component '{name}': entering initialization mode"
                )))?;
        }
        self.manipulate(start)?;
        self.initial_fixed_point()?;
        for c in &mut self.comps {
            let name = c.name.clone();
            c.inst.exit_initialization_mode().map_err(fmu_err(format!(
                "component '{name}': exiting initialization mode"
            )))?;
            c.get_outputs(&mut self.store)
                .map_err(fmu_err(format!("component '{name}': after initialization")))?;
        }
        // Initial states that an FMU applies at ExitInitializationMode (e.g. Motor's
        // `initial_angle`) change its outputs after the fixed point above: one more pass
        // carries them to the direct-feedthrough neighbours, so the first step starts from
        // consistent values (a spring between a motor started at 100·q0 and a link at q0
        // would otherwise start wound by q0).
        self.initial_fixed_point()?;
        if let Some(ci) =
            (0..self.comps.len()).find(|&ci| !self.comps[ci].outputs_finite(&self.store, false))
        {
            return Err(self.non_finite(ci, start));
        }
        self.initialized = true;
        Ok(())
    }

    /// Sets every component's parameter and start-value bindings.
    fn apply_bindings(&mut self) -> Result<(), ExecError> {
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
        Ok(())
    }

    /// Iterates the algorithm's initialization sweep until the store stops changing.
    fn initial_fixed_point(&mut self) -> Result<(), ExecError> {
        let mut prev = self.store.clone();
        let tol = self.config.init_tolerance;
        let max = self.config.init_max_iterations;
        let mut iterations = 0;
        loop {
            iterations += 1;
            let (mut stage, algorithm, _) = self.stage();
            algorithm.initialize(&mut stage)?;
            let converged = self
                .store
                .iter()
                .zip(&prev)
                .all(|(&a, &b)| settled(a, b, tol));
            if converged {
                return Ok(());
            }
            if iterations >= max {
                return Err(self.not_converged(&prev, iterations));
            }
            prev.copy_from_slice(&self.store);
        }
    }

    fn not_converged(&self, prev: &[f64], iterations: u32) -> ExecError {
        let tol = self.config.init_tolerance;
        let mut changing = Vec::new();
        let mut components = Vec::new();
        for (r, &s) in &self.slot_of {
            let (a, b) = (self.store[s], prev[s]);
            if !settled(a, b, tol) || !a.is_finite() {
                let name = match self.system.connections.iter().find(|c| c.to == *r) {
                    Some(c) => format!(
                        "{} -> {}",
                        self.system.describe(c.from),
                        self.system.describe(c.to)
                    ),
                    None => self.system.describe(*r),
                };
                changing.push(format!("{name} ({b:e} -> {a:e})"));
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

    /// Performs one macro step: the manipulators, then the algorithm (retrying with
    /// smaller steps when a step is rejected). Returns `false` once the run is over.
    pub fn step(&mut self) -> Result<bool, ExecError> {
        if !self.initialized {
            return Err(ExecError::Config("step() before initialize()".into()));
        }
        if self.is_finished() {
            return Ok(false);
        }
        let n = self.n;
        let t = self.clock.time_at(n);
        self.manipulate(t)?;
        if self.rejection {
            self.save_states(n)?;
        }
        let mut level = 0u32;
        loop {
            match self.attempt(n, level)? {
                StepResult::Done => break,
                StepResult::Terminate(ci) => {
                    self.terminated_by = Some(self.comps[ci].name.clone());
                    break;
                }
                StepResult::NonFinite { component, time } => {
                    return Err(self.non_finite(component, time));
                }
                StepResult::Discarded(ci) => {
                    if !self.rejection || level >= self.config.max_retries {
                        return Err(self.discarded(ci, t, level));
                    }
                    self.rejected += 1;
                    level += 1;
                    self.restore_states()?;
                }
            }
        }
        if self.rejection {
            self.free_states()?;
        }
        self.n += 1;
        Ok(!self.is_finished())
    }

    /// Macro step `n` as `2^level` equal sub-steps.
    fn attempt(&mut self, n: u64, level: u32) -> Result<StepResult, ExecError> {
        let parts = 1u64 << level;
        let (mut stage, algorithm, _) = self.stage();
        for part in 0..parts {
            match algorithm.do_step(&mut stage, n, part, parts)? {
                StepResult::Done => {}
                other => return Ok(other),
            }
        }
        Ok(StepResult::Done)
    }

    fn discarded(&self, ci: usize, t: f64, level: u32) -> ExecError {
        let hint = if !self.config.step_rejection {
            " (enable step rejection, --step-rejection, to retry it with smaller steps)".to_owned()
        } else if !self.rejection {
            " (step rejection needs every FMU to support canGetAndSetFMUstate)".to_owned()
        } else {
            format!(" even with the step divided by {}", 1u64 << level)
        };
        ExecError::Discarded {
            time: t,
            component: self.comps[ci].name.clone(),
            hint,
        }
    }

    /// Saves the store and the state of every component active at step `n`.
    fn save_states(&mut self, n: u64) -> Result<(), ExecError> {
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
        Ok(())
    }

    fn restore_states(&mut self) -> Result<(), ExecError> {
        self.store.copy_from_slice(&self.snapshot);
        for c in &mut self.comps {
            if let Some(s) = c.saved {
                let name = c.name.clone();
                c.inst
                    .restore_state(s)
                    .map_err(fmu_err(format!("component '{name}': restoring state")))?;
            }
        }
        Ok(())
    }

    fn free_states(&mut self) -> Result<(), ExecError> {
        for c in &mut self.comps {
            if let Some(s) = c.saved.take() {
                let name = c.name.clone();
                c.inst
                    .free_state(s)
                    .map_err(fmu_err(format!("component '{name}': freeing state")))?;
            }
        }
        Ok(())
    }

    fn record(&self, observers: &mut [&mut dyn Observer]) -> Result<(), ExecError> {
        let t = self.time();
        for o in observers.iter_mut() {
            o.record(t, &self.store)?;
        }
        Ok(())
    }

    /// Initializes, steps to the stop time and terminates, recording at output intervals.
    ///
    /// On an error the observers are still finished, so the files hold every row recorded
    /// before it (an MCAP file is closed with its summary); the error is returned after.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer]) -> Result<RunSummary, ExecError> {
        let wall = Instant::now();
        self.initialize()?;
        let init_time = wall.elapsed();
        for o in observers.iter_mut() {
            o.start(&self.layout)?;
        }
        self.exchanged_only = observers.is_empty();
        let stepped = self.step_to_end(observers);
        let stepped = match stepped {
            Ok(s) if self.exchanged_only => self.read_all_outputs().map(|()| s),
            other => other,
        };
        self.exchanged_only = false;
        match stepped {
            Ok(stepped) => {
                self.terminate_all()?;
                for o in observers.iter_mut() {
                    o.finish()?;
                }
                Ok(self.summary(stepped, wall.elapsed(), init_time))
            }
            Err(e) => {
                // Best effort: the run's own error is the one to report.
                if !matches!(e, ExecError::Fmu { .. }) {
                    let _ = self.terminate_all();
                }
                for o in observers.iter_mut() {
                    let _ = o.finish();
                }
                Err(e)
            }
        }
    }

    /// The stepping loop of [`Execution::run`]: per macro step the manipulators (events,
    /// input signals), the algorithm, then the observers and the pacer.
    fn step_to_end(&mut self, observers: &mut [&mut dyn Observer]) -> Result<Stepped, ExecError> {
        self.record(observers)?;
        let mut rows = 1u64;
        let mut pacer = self
            .config
            .real_time
            .map(|f| Pacer::new(f, self.clock.start));
        if let Some(p) = &mut pacer {
            p.restart();
        }
        let loop_start = Instant::now();
        let loop_ticks_start = ticks::now();
        while !self.is_finished() {
            self.step()?;
            if self.n.is_multiple_of(self.output_every) || self.is_finished() {
                self.record(observers)?;
                rows += 1;
            }
            if let Some(p) = &mut pacer {
                p.wait_until(self.time());
            }
            if self.n.is_multiple_of(PROGRESS_EVERY) {
                let p = Progress {
                    steps: self.n,
                    total_steps: self.clock.total_steps,
                    time: self.time(),
                };
                if let Some(f) = &mut self.progress {
                    f(&p);
                }
            }
            if let Some(flag) = &self.stop_flag
                && flag.load(Ordering::Relaxed)
            {
                if !self.n.is_multiple_of(self.output_every) {
                    self.record(observers)?;
                }
                return Err(ExecError::Interrupted {
                    time: self.time(),
                    steps: self.n,
                });
            }
        }
        Ok(Stepped {
            rows,
            loop_time: loop_start.elapsed(),
            loop_ticks: ticks::now().wrapping_sub(loop_ticks_start).max(1),
            pacer,
        })
    }

    /// Reads every output of every component (after a run that read only the exchanged
    /// ones), checking that the Real ones are finite.
    fn read_all_outputs(&mut self) -> Result<(), ExecError> {
        let t = self.time();
        for ci in 0..self.comps.len() {
            let c = &mut self.comps[ci];
            c.get_outputs(&mut self.store).map_err(|e| step_err(t, e))?;
            if !c.outputs_finite(&self.store, false) {
                return Err(self.non_finite(ci, t));
            }
        }
        Ok(())
    }

    fn terminate_all(&mut self) -> Result<(), ExecError> {
        for c in &mut self.comps {
            let name = c.name.clone();
            c.inst
                .terminate()
                .map_err(fmu_err(format!("component '{name}': terminate")))?;
        }
        Ok(())
    }

    fn summary(&self, stepped: Stepped, wall_time: Duration, init_time: Duration) -> RunSummary {
        // Convert the components' tick counts with the tick rate seen over the loop.
        let per_tick = stepped.loop_time.as_secs_f64() / stepped.loop_ticks as f64;
        let busy_of = |c: &Comp| Duration::from_secs_f64(c.busy_ticks as f64 * per_tick);
        let busy: Duration = self.comps.iter().map(busy_of).sum();
        let pacer = stepped.pacer;
        RunSummary {
            algorithm: self.config.algorithm,
            macro_steps: self.n,
            step_size: self.clock.h,
            start_time: self.clock.start,
            end_time: self.time(),
            wall_time,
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
            master_time: stepped
                .loop_time
                .saturating_sub(busy)
                .saturating_sub(pacer.as_ref().map_or(Duration::ZERO, Pacer::waited)),
            rejected_steps: self.rejected,
            output_rows: stepped.rows,
            realtime: pacer.map(|p| p.stats()),
            terminated_by: self.terminated_by.clone(),
        }
    }

    /// The first non-finite Real output of component `ci`, as an error at time `t`.
    #[cold]
    fn non_finite(&self, ci: usize, t: f64) -> ExecError {
        let c = &self.comps[ci];
        let slot = c
            .real_out
            .clone()
            .find(|&s| !self.store[s].is_finite())
            .unwrap_or(c.real_out.start);
        let variable = self
            .layout
            .variables
            .iter()
            .find(|v| v.slot == slot)
            .map_or_else(|| format!("slot {slot}"), |v| v.name.clone());
        ExecError::NonFinite {
            time: t,
            component: c.name.clone(),
            variable,
            value: self.store[slot],
        }
    }
}

/// What the stepping loop measured.
struct Stepped {
    rows: u64,
    loop_time: Duration,
    loop_ticks: u64,
    pacer: Option<Pacer>,
}

/// Whether a value stopped changing between two initialization iterations: within the
/// relative tolerance, or the same (infinities included), or NaN both times.
fn settled(a: f64, b: f64, tol: f64) -> bool {
    a == b || (a - b).abs() <= tol * (1.0 + b.abs()) || (a.is_nan() && b.is_nan())
}

fn step_err(t: f64, source: FmuError) -> ExecError {
    ExecError::Fmu {
        context: format!("t = {t}"),
        source,
    }
}
