//! Manipulators change a run from outside at the start of a macro step, before the
//! algorithm steps: the scenario's timed events and the CSV input signals. Each is one
//! type implementing [`Manipulator`].

use super::component::Modifier;
use super::stage::Stage;
use super::{ExecError, fmu_err};
use crate::model_description::ValueKind;
use crate::scenario::{ActionKind, InputTable, Interpolation};

/// Something that acts on a run at the start of each macro step (and once at the start
/// time, during initialization).
pub trait Manipulator {
    /// Acts at time `t`, before the macro step starting at `t`.
    fn step_commencing(&mut self, t: f64, stage: &mut Stage) -> Result<(), ExecError>;
}

/// What a scenario event acts on.
#[derive(Debug, Clone, Copy)]
pub(super) enum Target {
    InputSlot(usize),
    OutputSlot(usize),
    /// An external (unconnected) input's base value.
    ExternalBase(usize),
    Direct(u32, ValueKind),
}

/// A scenario event resolved to its target.
pub(super) struct ResolvedEvent {
    pub time: f64,
    pub component: usize,
    pub target: Target,
    pub action: ActionKind,
    pub value: f64,
    pub label: String,
}

/// The scenario's events, applied in time order: each at the first macro step starting
/// at or after its time.
pub(super) struct ScenarioEvents {
    /// Sorted by time.
    pub events: Vec<ResolvedEvent>,
    pub next: usize,
    /// Events within this of a step's start belong to that step (rounding of `n·h`).
    pub tolerance: f64,
}

impl Manipulator for ScenarioEvents {
    fn step_commencing(&mut self, t: f64, stage: &mut Stage) -> Result<(), ExecError> {
        while self.next < self.events.len() && self.events[self.next].time <= t + self.tolerance {
            apply_event(&self.events[self.next], stage)?;
            self.next += 1;
        }
        Ok(())
    }
}

fn apply_event(e: &ResolvedEvent, stage: &mut Stage) -> Result<(), ExecError> {
    let comp = &mut stage.comps[e.component];
    let (slot, outputs) = match e.target {
        Target::InputSlot(s) => (s, false),
        Target::OutputSlot(s) => (s, true),
        Target::ExternalBase(x) => {
            stage.ext[x] = e.value;
            return Ok(());
        }
        Target::Direct(vr, kind) => {
            let r = match kind {
                ValueKind::Real => comp.inst.set_real(&[vr], &[e.value]),
                ValueKind::Integer => comp.inst.set_integer(&[vr], &[e.value.round() as i64]),
                _ => comp.inst.set_boolean(&[vr], &[e.value != 0.0]),
            };
            return r.map_err(fmu_err(e.label.clone()));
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
    if outputs && stage.initialized {
        // Outputs of a component that is not stepping now must show the change too.
        comp.get_outputs(stage.store)
            .map_err(fmu_err(e.label.clone()))?;
    }
    Ok(())
}

/// A CSV column driving an input.
pub(super) struct Signal {
    pub table: usize,
    pub column: usize,
    /// Index of the driven input's external value.
    pub ext: usize,
    /// Zero-order hold (Integer and Boolean inputs, or `--input-interpolation hold`).
    pub hold: bool,
    /// Row where the last lookup ended (lookups move forward in time).
    pub hint: usize,
}

/// The CSV input signals: each sets its input's external value at every macro step.
pub(super) struct InputSignals {
    pub tables: Vec<InputTable>,
    pub signals: Vec<Signal>,
}

impl Manipulator for InputSignals {
    fn step_commencing(&mut self, t: f64, stage: &mut Stage) -> Result<(), ExecError> {
        for s in &mut self.signals {
            let interp = if s.hold {
                Interpolation::Hold
            } else {
                Interpolation::Linear
            };
            stage.ext[s.ext] = self.tables[s.table].value(s.column, t, interp, &mut s.hint);
        }
        Ok(())
    }
}
