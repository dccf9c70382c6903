//! [`Stage`]: what an algorithm or a manipulator works on during one macro step — the
//! components, the value store and the external input values — with the calls that move
//! values between them, each error already carrying the time it happened at.

use super::component::Comp;
use super::{ExecError, fmu_err, step_err};
use crate::instance::StepOutcome;

/// The run's time grid: macro step `n` starts at `t_n = start + n·h`; the last one ends
/// at the stop time (and is shorter when the interval is not a multiple of `h`).
#[derive(Debug, Clone, Copy)]
pub(super) struct Clock {
    pub start: f64,
    pub stop: f64,
    pub h: f64,
    pub total_steps: u64,
    /// The last step is shorter than `h`.
    pub short_last: bool,
}

impl Clock {
    pub fn time_at(&self, n: u64) -> f64 {
        if n >= self.total_steps {
            self.stop
        } else {
            self.start + n as f64 * self.h
        }
    }

    /// The communication step of a component with step multiple `k` active at step `n`.
    pub fn comp_step(&self, n: u64, k: u64) -> f64 {
        let m = (n + k).min(self.total_steps);
        if m == self.total_steps && self.short_last {
            self.stop - self.time_at(n)
        } else {
            (m - n) as f64 * self.h
        }
    }
}

/// The components and values of a run, lent to an algorithm or manipulator for a step.
pub struct Stage<'a> {
    pub(super) comps: &'a mut [Comp],
    pub(super) store: &'a mut [f64],
    pub(super) ext: &'a mut [f64],
    pub(super) clock: Clock,
    pub(super) profile: bool,
    /// Whether initialization is over (events on outputs then refresh them at once).
    pub(super) initialized: bool,
    /// Nothing records the outputs: a step reads only those the run needs
    /// ([`Comp::get_exchanged`]).
    pub(super) exchanged_only: bool,
}

impl Stage<'_> {
    /// The number of components.
    pub fn len(&self) -> usize {
        self.comps.len()
    }

    /// Whether there are no components.
    pub fn is_empty(&self) -> bool {
        self.comps.is_empty()
    }

    /// The name of component `ci`.
    pub fn name(&self, ci: usize) -> &str {
        &self.comps[ci].name
    }

    /// Whether component `ci` steps at macro step `n` (its step multiple divides `n`).
    /// Most components step every macro step: they skip the integer division.
    #[inline]
    pub fn is_active(&self, ci: usize, n: u64) -> bool {
        let k = self.comps[ci].step_multiple;
        k == 1 || n.is_multiple_of(k)
    }

    /// The start time of macro step `n`.
    #[inline]
    pub fn time_at(&self, n: u64) -> f64 {
        self.clock.time_at(n)
    }

    /// Component `ci`'s communication step at macro step `n`, divided into `parts` equal
    /// sub-steps (step rejection retries a step in 2, 4, 8, … parts).
    #[inline]
    pub fn sub_step(&self, ci: usize, n: u64, parts: u64) -> f64 {
        let step = self.clock.comp_step(n, self.comps[ci].step_multiple);
        // A step not being retried is not divided (a division per component and step).
        if parts == 1 {
            step
        } else {
            step / parts as f64
        }
    }

    /// Evaluates component `ci`'s links and external inputs and sets its inputs.
    #[inline]
    pub fn set_inputs(&mut self, ci: usize, t: f64) -> Result<(), ExecError> {
        self.comps[ci]
            .set_inputs(self.store, self.ext)
            .map_err(|e| step_err(t, e))
    }

    /// Steps component `ci` from `t` by `dt` (timed when profiling).
    #[inline]
    pub fn do_step(&mut self, ci: usize, t: f64, dt: f64) -> Result<StepOutcome, ExecError> {
        self.comps[ci]
            .do_step(t, dt, self.profile)
            .map_err(|e| step_err(t, e))
    }

    /// Reads component `ci`'s outputs into the store (only the exchanged ones when
    /// nothing records them); `false` when a Real output read is not finite (the caller
    /// stops the run with [`ExecError::NonFinite`]).
    #[inline]
    pub fn get_outputs(&mut self, ci: usize, t: f64) -> Result<bool, ExecError> {
        let c = &mut self.comps[ci];
        let read = if self.exchanged_only {
            c.get_exchanged(self.store)
        } else {
            c.get_outputs(self.store)
        };
        read.map_err(|e| step_err(t, e))?;
        Ok(c.outputs_finite(self.store, self.exchanged_only))
    }

    /// Sets component `ci`'s inputs and reads its outputs, in initialization mode.
    pub fn exchange_for_initialization(&mut self, ci: usize) -> Result<(), ExecError> {
        let c = &mut self.comps[ci];
        let r = c
            .set_inputs(self.store, self.ext)
            .and_then(|()| c.get_outputs(self.store));
        r.map_err(fmu_err(format!("component '{}': initialization", c.name)))
    }
}
