//! One component at run time: its slot ranges in the value store, its links, and the
//! set-inputs / doStep / get-outputs calls that move values between store and FMU.

use std::ops::Range;

use crate::instance::{CheckedVrs, CoSimInstance, FmuError, SavedState, StepOutcome};

#[derive(Debug, Clone, Copy)]
pub(super) struct Link {
    pub dst: usize,
    pub src: usize,
    pub factor: f64,
    pub offset: f64,
}

/// A Real connection without a transformation (factor 1, offset 0; every connection of the
/// exoskeleton systems): two slot indices, a quarter of a [`Link`]'s bytes, so a component's
/// copies share a cache line or two.
#[derive(Debug, Clone, Copy)]
pub(super) struct SlotCopy {
    pub dst: u32,
    pub src: u32,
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

/// The value-reference lists of one direction of a component, one per value kind, each
/// checked by the component's instance when the execution was built
/// ([`CoSimInstance::check_vrs`]), so a step passes them to the FMU unexamined.
pub(super) struct KindLists {
    pub real: CheckedVrs,
    pub int: CheckedVrs,
    pub bool: CheckedVrs,
}

/// Runtime state of one component.
pub(super) struct Comp {
    pub name: String,
    pub inst: Box<dyn CoSimInstance>,
    pub step_multiple: u64,
    /// Every Real, Integer and Boolean output, in slot order.
    pub outputs: KindLists,
    /// The outputs the run needs every step whether or not anything is recorded
    /// (connection sources and scenario targets): the leading ones of each of
    /// [`Comp::outputs`]' lists. The rest only feed observers (see [`Comp::get_exchanged`]).
    pub exchanged: KindLists,
    pub real_out: Range<usize>,
    pub int_out: Range<usize>,
    pub bool_out: Range<usize>,
    pub inputs: KindLists,
    pub real_in: Range<usize>,
    pub int_in: Range<usize>,
    pub bool_in: Range<usize>,
    pub int_buf: Vec<i64>,
    pub bool_buf: Vec<bool>,
    /// Real connections without a transformation.
    pub copies: Vec<SlotCopy>,
    /// Real connections with a linear transformation.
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
        for c in &self.copies {
            // `+ 0.0` is what the affine map 1·x + 0 gives bit for bit (−0 becomes +0).
            store[c.dst as usize] = store[c.src as usize] + 0.0;
        }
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
        // The Real inputs' slots are contiguous: the store is the buffer of the C call.
        if !self.inputs.real.is_empty() {
            self.inst
                .set_real_checked(&self.inputs.real, &store[self.real_in.clone()])?;
        }
        if !self.inputs.int.is_empty() {
            let n = self.inputs.int.len();
            for (b, v) in self.int_buf[..n]
                .iter_mut()
                .zip(&store[self.int_in.clone()])
            {
                *b = *v as i64;
            }
            self.inst
                .set_integer_checked(&self.inputs.int, &self.int_buf[..n])?;
        }
        if !self.inputs.bool.is_empty() {
            let n = self.inputs.bool.len();
            for (b, v) in self.bool_buf[..n]
                .iter_mut()
                .zip(&store[self.bool_in.clone()])
            {
                *b = *v != 0.0;
            }
            self.inst
                .set_boolean_checked(&self.inputs.bool, &self.bool_buf[..n])?;
        }
        Ok(())
    }

    /// Reads every output into the store.
    #[inline]
    pub fn get_outputs(&mut self, store: &mut [f64]) -> Result<(), FmuError> {
        self.read_outputs(false, store)
    }

    /// Reads only the outputs the run needs every step (connection sources, scenario
    /// targets), for a run that records nothing: the others would be fetched from the FMU
    /// only to be overwritten unread at the next step.
    #[inline]
    pub fn get_exchanged(&mut self, store: &mut [f64]) -> Result<(), FmuError> {
        self.read_outputs(true, store)
    }

    #[inline(always)]
    fn read_outputs(&mut self, exchanged_only: bool, store: &mut [f64]) -> Result<(), FmuError> {
        let lists = if exchanged_only {
            &self.exchanged
        } else {
            &self.outputs
        };
        fetch(
            self.inst.as_mut(),
            lists,
            self.real_out.start,
            self.int_out.start,
            self.bool_out.start,
            (&mut self.int_buf, &mut self.bool_buf),
            store,
        )?;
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
            self.real_out.start + self.exchanged.real.len()
        } else {
            self.real_out.end
        };
        store[self.real_out.start..end]
            .iter()
            .all(|v| v.is_finite())
    }

    /// Steps the FMU, timing the call when `profile`.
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

/// Reads the outputs of `lists` into the store, Reals straight into their slots (from
/// `real_at` on), Integers and Booleans through the conversion buffers `bufs`.
#[inline]
fn fetch(
    inst: &mut dyn CoSimInstance,
    lists: &KindLists,
    real_at: usize,
    int_at: usize,
    bool_at: usize,
    (int_buf, bool_buf): (&mut [i64], &mut [bool]),
    store: &mut [f64],
) -> Result<(), FmuError> {
    let nr = lists.real.len();
    if nr > 0 {
        inst.get_real_checked(&lists.real, &mut store[real_at..real_at + nr])?;
    }
    let ni = lists.int.len();
    if ni > 0 {
        inst.get_integer_checked(&lists.int, &mut int_buf[..ni])?;
        for (s, v) in store[int_at..int_at + ni].iter_mut().zip(&int_buf[..ni]) {
            *s = *v as f64;
        }
    }
    let nb = lists.bool.len();
    if nb > 0 {
        inst.get_boolean_checked(&lists.bool, &mut bool_buf[..nb])?;
        for (s, v) in store[bool_at..bool_at + nb].iter_mut().zip(&bool_buf[..nb]) {
            *s = if *v { 1.0 } else { 0.0 };
        }
    }
    Ok(())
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
