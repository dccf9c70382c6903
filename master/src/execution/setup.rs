//! The set-up sections of [`Execution::new`](super::Execution::new): times, order, which
//! inputs are driven, slot allocation, links, external inputs, events.

use std::collections::{HashMap, HashSet};
use std::ops::Range;

use super::component::{Comp, KindLists, Link, SlotCopy};
use super::manipulators::{ResolvedEvent, Target};
use super::{ExecError, fmu_err};
use crate::execution::ExecutionConfig;
use crate::model_description::{Causality, StartValue, ValueKind, Variability};
use crate::observer::{Layout, LoggedVariable};
use crate::scenario::{ActionKind, InputTable, Scenario};
use crate::system::{System, VarRef};

fn cfg_err(m: String) -> ExecError {
    ExecError::Config(m)
}

/// The run's times and step counts.
pub(super) struct Timing {
    pub start: f64,
    pub stop: f64,
    pub h: f64,
    pub total_steps: u64,
    /// The last step is shorter than `h` (stop time not a multiple of `h`).
    pub short_last: bool,
    pub output_every: u64,
}

/// A time and where it came from, for the error message.
fn finite(what: &str, value: f64, origin: &str) -> Result<f64, ExecError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(cfg_err(format!("{what} {value} ({origin}) is not finite")))
    }
}

impl Timing {
    pub fn resolve(
        system: &System,
        config: &ExecutionConfig,
        warnings: &mut Vec<String>,
    ) -> Result<Timing, ExecError> {
        let defaults: Vec<_> = system
            .components
            .iter()
            .filter_map(|c| {
                let d = c.model_description().default_experiment.clone()?;
                Some((c.name.as_str(), d))
            })
            .collect();
        let pick =
            |given: Option<f64>,
             sys: Option<f64>,
             of: fn(&crate::model_description::DefaultExperiment) -> Option<f64>| {
                if let Some(v) = given {
                    return Some((v, "given".to_owned()));
                }
                if let Some(v) = sys {
                    return Some((v, "the system's DefaultExperiment".to_owned()));
                }
                defaults.iter().find_map(|(name, d)| {
                    of(d).map(|v| (v, format!("the DefaultExperiment of component '{name}'")))
                })
            };
        let start = match pick(config.start_time, system.start_time, |d| d.start_time) {
            Some((v, origin)) => finite("start time", v, &origin)?,
            None => 0.0,
        };
        let stop = match pick(config.stop_time, system.stop_time, |d| d.stop_time) {
            Some((v, origin)) => finite("stop time", v, &origin)?,
            None => start + 1.0,
        };
        if stop.partial_cmp(&start) != Some(std::cmp::Ordering::Greater) {
            return Err(cfg_err(format!(
                "stop time {stop} is not after start time {start}"
            )));
        }
        let h = match config.step_size {
            Some(h) => h,
            None => defaults
                .iter()
                .filter_map(|(_, d)| d.step_size)
                .filter(|h| *h > 0.0 && h.is_finite())
                .min_by(f64::total_cmp)
                .unwrap_or((stop - start) / 1000.0),
        };
        if h.is_nan() || h <= 0.0 || h.is_infinite() {
            return Err(cfg_err(format!("step size {h} is not positive and finite")));
        }
        let ratio = (stop - start) / h;
        // Tolerate rounding in stop/h (1/0.1 may come out as 10.000000000000002).
        let steps = if ratio.is_finite() {
            (ratio - 1e-9 * ratio.max(1.0)).ceil().max(1.0)
        } else {
            f64::INFINITY
        };
        if steps > config.max_steps as f64 {
            return Err(cfg_err(format!(
                "the run from {start} s to {stop} s in steps of {h} s takes {steps:e} macro steps, \
                 more than the limit of {}; check the step size and stop time, or raise the limit \
                 (--max-steps)",
                config.max_steps
            )));
        }
        let total_steps = steps as u64;
        let short_last = start + total_steps as f64 * h > stop + 1e-9 * h;
        let output_every = match config.output_interval {
            None => 1,
            Some(i) if i > 0.0 && i.is_finite() => {
                let k = (i / h).round().max(1.0);
                if ((k * h - i) / i).abs() > 1e-6 {
                    warnings.push(format!(
                        "output interval {i} is not a multiple of the step size {h}; using {}",
                        k * h
                    ));
                }
                k as u64
            }
            Some(i) => {
                return Err(cfg_err(format!(
                    "output interval {i} is not positive and finite"
                )));
            }
        };
        Ok(Timing {
            start,
            stop,
            h,
            total_steps,
            short_last,
            output_every,
        })
    }
}

/// Which inputs get slots: connected ones, CSV-driven ones, scenario targets.
pub(super) struct Drive {
    /// Every driven input and what drives it.
    pub driven: HashMap<VarRef, String>,
    /// `(table, column, input)` of every CSV column.
    pub signals: Vec<(usize, usize, VarRef)>,
    /// The variable of each scenario event, in file order.
    pub scenario: Vec<VarRef>,
}

impl Drive {
    pub fn resolve(
        system: &System,
        inputs: &[InputTable],
        scenario: Option<&Scenario>,
    ) -> Result<Drive, ExecError> {
        let mut driven: HashMap<VarRef, String> = HashMap::new();
        for c in &system.connections {
            driven.insert(c.to, format!("connection {}", c.origin));
        }
        let mut signals = Vec::new();
        for (ti, t) in inputs.iter().enumerate() {
            for (ci, col) in t.columns.iter().enumerate() {
                let r = signal_target(system, col)?;
                if let Some(other) = driven.get(&r) {
                    return Err(cfg_err(format!(
                        "input '{col}' has two sources: the input file column and {other}"
                    )));
                }
                driven.insert(r, format!("input file column '{col}'"));
                signals.push((ti, ci, r));
            }
        }
        let mut targets = Vec::new();
        if let Some(s) = scenario {
            for e in &s.events {
                let r = system
                    .resolve(&e.variable)
                    .map_err(|m| cfg_err(format!("scenario event at t = {}: {m}", e.time)))?;
                targets.push(r);
            }
        }
        Ok(Drive {
            driven,
            signals,
            scenario: targets,
        })
    }

    fn drives(&self, r: &VarRef) -> bool {
        self.driven.contains_key(r) || self.scenario.contains(r)
    }
}

/// The input a CSV column drives; only Real, Integer and Boolean inputs qualify.
fn signal_target(system: &System, col: &str) -> Result<VarRef, ExecError> {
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
    Ok(r)
}

/// The value store and the instantiated components owning its slot ranges.
pub(super) struct Slots {
    pub comps: Vec<Comp>,
    pub slot_of: HashMap<VarRef, usize>,
    pub store: Vec<f64>,
    pub layout: Layout,
}

impl Slots {
    pub fn allocate(
        system: &System,
        config: &ExecutionConfig,
        drive: &Drive,
    ) -> Result<Slots, ExecError> {
        let sources: HashSet<VarRef> = system.connections.iter().map(|c| c.from).collect();
        let mut slots = Slots {
            comps: Vec::new(),
            slot_of: HashMap::new(),
            store: Vec::new(),
            layout: Layout {
                components: system.components.iter().map(|c| c.name.clone()).collect(),
                variables: Vec::new(),
            },
        };
        for ci in 0..system.components.len() {
            let comp = slots.component(system, config, drive, &sources, ci)?;
            slots.comps.push(comp);
        }
        Ok(slots)
    }

    /// Allocates the slots of the variables of component `ci` that `want` selects, in
    /// declaration order, each initialised from its binding or start value.
    fn take(
        &mut self,
        system: &System,
        ci: usize,
        want: &dyn Fn(usize) -> bool,
    ) -> (Vec<u32>, Range<usize>) {
        let c = &system.components[ci];
        let md = c.model_description();
        let begin = self.store.len();
        let mut vrs = Vec::new();
        for (vi, v) in md.variables.iter().enumerate() {
            if !want(vi) {
                continue;
            }
            vrs.push(v.value_reference);
            self.slot_of.insert(
                VarRef {
                    component: ci,
                    variable: vi,
                },
                self.store.len(),
            );
            let binding = c.bindings.iter().rev().find(|b| b.variable == vi);
            let start = binding.map(|b| &b.value).or(v.start.as_ref());
            self.store.push(match start {
                Some(StartValue::Real(x)) => *x,
                Some(StartValue::Integer(i)) => *i as f64,
                Some(StartValue::Boolean(b)) => f64::from(u8::from(*b)),
                _ => 0.0,
            });
        }
        (vrs, begin..self.store.len())
    }

    fn component(
        &mut self,
        system: &System,
        config: &ExecutionConfig,
        drive: &Drive,
        sources: &HashSet<VarRef>,
        ci: usize,
    ) -> Result<Comp, ExecError> {
        let c = &system.components[ci];
        let md = c.model_description();
        let r = |vi: usize| VarRef {
            component: ci,
            variable: vi,
        };
        // Outputs, and locals that feed a connection (SSP: a connected local acts as an
        // output).
        let is_out = |vi: usize, k: ValueKind| {
            let v = &md.variables[vi];
            v.declared_type.kind() == k
                && (v.causality == Causality::Output
                    || (v.causality == Causality::Local && sources.contains(&r(vi))))
        };
        let is_in = |vi: usize, k: ValueKind| {
            let v = &md.variables[vi];
            v.causality == Causality::Input && v.declared_type.kind() == k && drive.drives(&r(vi))
        };
        // What the run needs every step even when nothing is recorded; these come first in
        // each output range (see `Comp::get_exchanged`).
        let exchanged = |vi: usize| sources.contains(&r(vi)) || drive.scenario.contains(&r(vi));
        let mut outputs = |k: ValueKind| {
            let (mut vrs, hot) = self.take(system, ci, &|vi| is_out(vi, k) && exchanged(vi));
            let (rest, cold) = self.take(system, ci, &|vi| is_out(vi, k) && !exchanged(vi));
            vrs.extend(rest);
            (vrs, hot.start..cold.end, hot.len())
        };
        let (real_out_vrs, real_out, real_hot) = outputs(ValueKind::Real);
        let (int_out_vrs, int_out, int_hot) = outputs(ValueKind::Integer);
        let (bool_out_vrs, bool_out, bool_hot) = outputs(ValueKind::Boolean);
        let (real_in_vrs, real_in) = self.take(system, ci, &|vi| is_in(vi, ValueKind::Real));
        let (int_in_vrs, int_in) = self.take(system, ci, &|vi| is_in(vi, ValueKind::Integer));
        let (bool_in_vrs, bool_in) = self.take(system, ci, &|vi| is_in(vi, ValueKind::Boolean));
        let mut logged_ranges = vec![&real_out, &int_out, &bool_out];
        if config.log_inputs {
            logged_ranges.extend([&real_in, &int_in, &bool_in]);
        }
        for range in logged_ranges {
            // Recorded in declaration order, whatever the slot order.
            let mut slotted: Vec<(usize, usize)> = self
                .slot_of
                .iter()
                .filter(|(r, s)| r.component == ci && range.contains(*s))
                .map(|(r, s)| (r.variable, *s))
                .collect();
            slotted.sort_unstable();
            for (_, s) in slotted {
                let v = logged(system, &self.slot_of, ci, s);
                self.layout.variables.push(v);
            }
        }
        let mut inst = c
            .model
            .instantiate(&c.name, config.fmu_logging)
            .map_err(fmu_err(format!("instantiating component '{}'", c.name)))?;
        // Every list a step passes is checked here, once: a wrong value reference fails
        // the set-up naming the component, not a step.
        let mut check = |kind: ValueKind, what: &str, vrs: &[u32]| {
            inst.check_vrs(kind, vrs).map_err(fmu_err(format!(
                "component '{}': checking its {what}",
                c.name
            )))
        };
        let outputs_of = |vrs: &[u32], hot: usize| (vrs.to_vec(), vrs[..hot].to_vec());
        let (real_all, real_hot) = outputs_of(&real_out_vrs, real_hot);
        let (int_all, int_hot) = outputs_of(&int_out_vrs, int_hot);
        let (bool_all, bool_hot) = outputs_of(&bool_out_vrs, bool_hot);
        let outputs = KindLists {
            real: check(ValueKind::Real, "Real outputs", &real_all)?,
            int: check(ValueKind::Integer, "Integer outputs", &int_all)?,
            bool: check(ValueKind::Boolean, "Boolean outputs", &bool_all)?,
        };
        let exchanged = KindLists {
            real: check(ValueKind::Real, "connected Real outputs", &real_hot)?,
            int: check(ValueKind::Integer, "connected Integer outputs", &int_hot)?,
            bool: check(ValueKind::Boolean, "connected Boolean outputs", &bool_hot)?,
        };
        let inputs = KindLists {
            real: check(ValueKind::Real, "Real inputs", &real_in_vrs)?,
            int: check(ValueKind::Integer, "Integer inputs", &int_in_vrs)?,
            bool: check(ValueKind::Boolean, "Boolean inputs", &bool_in_vrs)?,
        };
        let nint = int_in_vrs.len().max(int_out_vrs.len());
        let nbool = bool_in_vrs.len().max(bool_out_vrs.len());
        Ok(Comp {
            name: c.name.clone(),
            inst,
            step_multiple: u64::from(c.step_multiple.max(1)),
            outputs,
            exchanged,
            real_out,
            int_out,
            bool_out,
            inputs,
            real_in,
            int_in,
            bool_in,
            int_buf: vec![0; nint],
            bool_buf: vec![false; nbool],
            copies: Vec::new(),
            real_links: Vec::new(),
            int_links: Vec::new(),
            externals: Vec::new(),
            in_mods: Vec::new(),
            out_mods: Vec::new(),
            busy_ticks: 0,
            steps: 0,
            saved: None,
        })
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

/// Turns each connection into a link of the receiving component.
pub(super) fn link_connections(
    system: &System,
    comps: &mut [Comp],
    slot_of: &HashMap<VarRef, usize>,
) {
    for c in &system.connections {
        let link = Link {
            dst: slot_of[&c.to],
            src: slot_of[&c.from],
            factor: c.transform.factor,
            offset: c.transform.offset,
        };
        let comp = &mut comps[c.to.component];
        let slots = u32::try_from(link.dst)
            .ok()
            .zip(u32::try_from(link.src).ok());
        match (c.kind, slots) {
            (ValueKind::Real, Some((dst, src))) if link.factor == 1.0 && link.offset == 0.0 => {
                comp.copies.push(SlotCopy { dst, src });
            }
            (ValueKind::Real, _) => comp.real_links.push(link),
            _ => comp.int_links.push(link),
        }
    }
}

/// Unconnected slotted inputs (driven by signals or events) get an external base value.
pub(super) fn external_inputs(
    system: &System,
    comps: &mut [Comp],
    slot_of: &HashMap<VarRef, usize>,
    store: &[f64],
) -> (Vec<f64>, HashMap<VarRef, usize>) {
    let mut ext = Vec::new();
    let mut ext_of: HashMap<VarRef, usize> = HashMap::new();
    let connected: HashSet<VarRef> = system.connections.iter().map(|c| c.to).collect();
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
    (ext, ext_of)
}

/// Resolves the scenario's events to slots and value references, sorted by time.
pub(super) fn resolve_events(
    system: &System,
    scenario: &Scenario,
    targets: &[VarRef],
    slot_of: &HashMap<VarRef, usize>,
    ext_of: &HashMap<VarRef, usize>,
) -> Result<Vec<ResolvedEvent>, ExecError> {
    let mut events = Vec::new();
    for (e, r) in scenario.events.iter().zip(targets) {
        let v = system.variable(*r);
        let label = format!(
            "scenario event {:?} {} at t = {}",
            e.action, e.variable, e.time
        );
        let slot = slot_of.get(r).copied();
        let target = match (e.action, slot) {
            (ActionKind::Set, Some(_)) if v.causality == Causality::Input => match ext_of.get(r) {
                Some(&x) => Target::ExternalBase(x),
                None => {
                    return Err(cfg_err(format!(
                        "{label}: the input is connected; use override"
                    )));
                }
            },
            (ActionKind::Set, _) => {
                let kind = v.declared_type.kind();
                if !matches!(
                    kind,
                    ValueKind::Real | ValueKind::Integer | ValueKind::Boolean
                ) || matches!(
                    v.causality,
                    Causality::Output | Causality::CalculatedParameter | Causality::Independent
                ) || v.variability == Variability::Constant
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
    Ok(events)
}

/// Whether step rejection can be on: requested, and every FMU can save its state.
pub(super) fn step_rejection_possible(
    comps: &[Comp],
    config: &ExecutionConfig,
    warnings: &mut Vec<String>,
) -> bool {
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
    config.step_rejection && cannot_save.is_empty()
}
