//! One component at run time: its slot ranges in the value store, its links, and the
//! set-inputs / doStep / get-outputs calls that move values between store and FMU.

use std::ops::Range;

use crate::instance::{CoSimInstance, FmuError, SavedState, StepOutcome};

#[derive(Debug, Clone, Copy)]
pub(super) struct Link {
    pub dst: usize,
    pub src: usize,
    pub factor: f64,
    pub offset: f64,
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Modifier {
    pub slot: usize,
    pub override_value: Option<f64>,
    pub bias: f64,
}

fn apply_mods(store: &mut [f64], mods: &[Modifier]) {
    for m in mods {
        let base = m.override_value.unwrap_or(store[m.slot]);
        store[m.slot] = base + m.bias;
    }
}

/// Runtime state of one component.
pub(super) struct Comp {
    pub name: String,
    pub inst: Box<dyn CoSimInstance>,
    pub step_multiple: u64,
    pub real_out_vrs: Vec<u32>,
    pub real_out: Range<usize>,
    pub int_out_vrs: Vec<u32>,
    pub int_out: Range<usize>,
    pub bool_out_vrs: Vec<u32>,
    pub bool_out: Range<usize>,
    /// How many of the Real, Integer and Boolean outputs (each list's leading ones) the run
    /// needs every step whether or not anything is recorded: connection sources and
    /// scenario targets. The rest only feed observers (see [`Comp::get_exchanged`]).
    pub exchanged: [usize; 3],
    pub real_in_vrs: Vec<u32>,
    pub real_in: Range<usize>,
    pub int_in_vrs: Vec<u32>,
    pub int_in: Range<usize>,
    pub bool_in_vrs: Vec<u32>,
    pub bool_in: Range<usize>,
    pub int_buf: Vec<i64>,
    pub bool_buf: Vec<bool>,
    pub real_links: Vec<Link>,
    /// Integer and Boolean links (rounded after the affine map).
    pub int_links: Vec<Link>,
    /// `(slot, index into Execution::ext)` for inputs not fed by a connection.
    pub externals: Vec<(usize, usize)>,
    pub in_mods: Vec<Modifier>,
    pub out_mods: Vec<Modifier>,
    /// Time inside doStep, in [`ticks`] (converted to seconds at the end of a run).
    pub busy_ticks: u64,
    pub steps: u64,
    pub saved: Option<SavedState>,
}

impl Comp {
    #[inline]
    pub fn set_inputs(&mut self, store: &mut [f64], ext: &[f64]) -> Result<(), FmuError> {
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

    /// Reads every output into the store.
    #[inline]
    pub fn get_outputs(&mut self, store: &mut [f64]) -> Result<(), FmuError> {
        let all = [
            self.real_out_vrs.len(),
            self.int_out_vrs.len(),
            self.bool_out_vrs.len(),
        ];
        self.fetch(store, all)
    }

    /// Reads only the outputs the run needs every step (connection sources, scenario
    /// targets), for a run that records nothing: the others would be fetched from the FMU
    /// only to be overwritten unread at the next step.
    #[inline]
    pub fn get_exchanged(&mut self, store: &mut [f64]) -> Result<(), FmuError> {
        self.fetch(store, self.exchanged)
    }

    /// Reads the first `n[0]` Real, `n[1]` Integer and `n[2]` Boolean outputs.
    #[inline]
    fn fetch(&mut self, store: &mut [f64], [nr, ni, nb]: [usize; 3]) -> Result<(), FmuError> {
        if nr > 0 {
            let at = self.real_out.start;
            self.inst
                .get_real(&self.real_out_vrs[..nr], &mut store[at..at + nr])?;
        }
        if ni > 0 {
            self.inst
                .get_integer(&self.int_out_vrs[..ni], &mut self.int_buf[..ni])?;
            let at = self.int_out.start;
            for (s, v) in store[at..at + ni].iter_mut().zip(&self.int_buf[..ni]) {
                *s = *v as f64;
            }
        }
        if nb > 0 {
            self.inst
                .get_boolean(&self.bool_out_vrs[..nb], &mut self.bool_buf[..nb])?;
            let at = self.bool_out.start;
            for (s, v) in store[at..at + nb].iter_mut().zip(&self.bool_buf[..nb]) {
                *s = if *v { 1.0 } else { 0.0 };
            }
        }
        if !self.out_mods.is_empty() {
            apply_mods(store, &self.out_mods);
        }
        Ok(())
    }

    /// Whether every Real output in the store is finite (Integer and Boolean ones are);
    /// with `exchanged_only`, those read by [`Comp::get_exchanged`].
    #[inline]
    pub fn outputs_finite(&self, store: &[f64], exchanged_only: bool) -> bool {
        let end = if exchanged_only {
            self.real_out.start + self.exchanged[0]
        } else {
            self.real_out.end
        };
        store[self.real_out.start..end]
            .iter()
            .all(|v| v.is_finite())
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64, profile: bool) -> Result<StepOutcome, FmuError> {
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

/// A cheap monotonic counter for per-component doStep timing. Reading the OS clock twice
/// per FMU step costs tens of nanoseconds on virtual machines, as much as a trivial FMU's
/// whole step; the x86-64 time-stamp counter costs a few. Counts are converted to seconds
/// with the rate observed over the run, so only their ratio to wall time matters.
pub(super) mod ticks {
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
