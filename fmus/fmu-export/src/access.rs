//! The typed getters and setters of both standards, written once: FMI 2.0's
//! `fmi2Get/SetReal…String` and FMI 3.0's `fmi3Get/SetFloat64…String` differ only in their
//! names, their C value types and FMI 3.0's extra `nValues` (arrays; every variable here
//! is a scalar, so it must equal `nValueReferences`).

use crate::ffi::{slice, slice_mut};
use crate::guard::with_instance;
use crate::instance::{Instance, SetValue, Standard, Status};
use crate::model::FmuModel;
use crate::states::Call;
use crate::variables::VarType;
use std::ffi::{c_char, c_void};

/// `Err` (after failing the instance) when FMI 3.0's `nValues` differs from the count.
#[inline]
fn check_scalar_count<M: FmuModel>(
    inst: &mut Instance<M>,
    function: &str,
    nvr: usize,
    n_values: Option<usize>,
) -> Result<(), Status> {
    match n_values {
        Some(n) if n != nvr => Err(count_mismatch(inst, function, nvr, n)),
        _ => Ok(()),
    }
}

#[cold]
#[inline(never)]
fn count_mismatch<M: FmuModel>(
    inst: &mut Instance<M>,
    function: &str,
    nvr: usize,
    n: usize,
) -> Status {
    inst.fail(&format!(
        "{function}: nValues = {n} but nValueReferences = {nvr}; this FMU has only scalar variables"
    ))
}

/// A getter: mode check, outputs brought up to date, then `get` per value reference.
///
/// # Safety
/// `c` NULL or an instance of `M` for `standard`; `vr` and `values` NULL or holding `nvr`
/// elements (readable and writable respectively).
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn get_values<M: FmuModel, T>(
    c: *mut c_void,
    standard: Standard,
    function: &'static str,
    vr: *const u32,
    nvr: usize,
    values: *mut T,
    n_values: Option<usize>,
    get: impl Fn(&mut Instance<M>, u32) -> Result<T, Status>,
) -> Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.begin_get(function) {
            return s;
        }
        if let Err(s) = check_scalar_count(inst, function, nvr, n_values) {
            return s;
        }
        // SAFETY: the host passes `nvr` value references (caller contract).
        let vrs = unsafe { slice(vr, nvr) };
        // SAFETY: the host passes room for `nvr` values (caller contract).
        let slots = unsafe { slice_mut(values, nvr) };
        let (Some(vrs), Some(slots)) = (vrs, slots) else {
            return inst.fail(&format!(
                "{function}: valueReferences or values is NULL with {nvr} value references"
            ));
        };
        for (&r, slot) in vrs.iter().zip(slots.iter_mut()) {
            match get(inst, r) {
                Ok(v) => *slot = v,
                Err(s) => return s,
            }
        }
        Status::Ok
    };
    // SAFETY: `c` is NULL or an instance of `M` (caller contract).
    unsafe { with_instance::<M>(c, standard, function, body) }
}

/// The string getter: the strings stay valid until the next call on this instance.
///
/// # Safety
/// As [`get_values`].
pub(crate) unsafe fn get_strings<M: FmuModel>(
    c: *mut c_void,
    standard: Standard,
    function: &'static str,
    vr: *const u32,
    nvr: usize,
    values: *mut *const c_char,
    n_values: Option<usize>,
) -> Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.begin_get(function) {
            return s;
        }
        if let Err(s) = check_scalar_count(inst, function, nvr, n_values) {
            return s;
        }
        // SAFETY: the host passes `nvr` value references (caller contract).
        let vrs = unsafe { slice(vr, nvr) };
        // SAFETY: the host passes room for `nvr` string pointers (caller contract).
        let slots = unsafe { slice_mut(values, nvr) };
        let (Some(vrs), Some(slots)) = (vrs, slots) else {
            return inst.fail(&format!(
                "{function}: valueReferences or values is NULL with {nvr} value references"
            ));
        };
        let mut strings = Vec::with_capacity(nvr);
        for &r in vrs {
            match inst.get_str(function, r) {
                Ok(s) => strings.push(s),
                Err(s) => return s,
            }
        }
        inst.string_buffer = strings;
        for (slot, s) in slots.iter_mut().zip(&inst.string_buffer) {
            *slot = s.as_ptr();
        }
        Status::Ok
    };
    // SAFETY: `c` is NULL or an instance of `M` (caller contract).
    unsafe { with_instance::<M>(c, standard, function, body) }
}

/// A setter: mode check, then each value converted by `conv` (`None`: a NULL or non-UTF-8
/// string) and written with every check of `Instance::set_value`.
///
/// # Safety
/// `c` NULL or an instance of `M` for `standard`; `vr` and `values` NULL or holding `nvr`
/// readable elements; `conv` must be sound for every element the host passes.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn set_values<'v, M: FmuModel, T: Copy>(
    c: *mut c_void,
    standard: Standard,
    function: &'static str,
    vr: *const u32,
    nvr: usize,
    values: *const T,
    n_values: Option<usize>,
    types: &'static [VarType],
    conv: impl Fn(T) -> Option<SetValue<'v>>,
) -> Status {
    let store = |inst: &mut Instance<M>, r: u32, x: T| {
        let Some(v) = conv(x) else {
            return Err(inst.fail(&format!(
                "{function}: the value for value reference {r} is NULL or not UTF-8"
            )));
        };
        inst.set_value(function, r, types, v)
    };
    // SAFETY: the caller's contract is `set_each`'s.
    unsafe { set_each(c, standard, function, vr, nvr, values, n_values, store) }
}

/// The Float64 setter (`fmi2SetReal`, `fmi3SetFloat64`), the one a master calls for every
/// instance on every step: each value takes [`Instance::set_f64`] (an indexed store for an
/// in-range input, the full checks for anything else).
///
/// # Safety
/// As [`set_values`].
pub(crate) unsafe fn set_float64s<M: FmuModel>(
    c: *mut c_void,
    standard: Standard,
    function: &'static str,
    vr: *const u32,
    nvr: usize,
    values: *const f64,
    n_values: Option<usize>,
) -> Status {
    let store = |inst: &mut Instance<M>, r: u32, x: f64| inst.set_f64(function, r, x);
    // SAFETY: the caller's contract is `set_each`'s.
    unsafe { set_each(c, standard, function, vr, nvr, values, n_values, store) }
}

/// What every setter shares: the state is checked once per call, the counts and pointers
/// once, then `store` writes each value (and stops at the first refusal, which it logged).
///
/// # Safety
/// As [`set_values`].
#[allow(clippy::too_many_arguments)]
#[inline(always)]
unsafe fn set_each<M: FmuModel, T: Copy>(
    c: *mut c_void,
    standard: Standard,
    function: &'static str,
    vr: *const u32,
    nvr: usize,
    values: *const T,
    n_values: Option<usize>,
    store: impl Fn(&mut Instance<M>, u32, T) -> Result<(), Status>,
) -> Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(function, Call::SetVariable) {
            return s;
        }
        if let Err(s) = check_scalar_count(inst, function, nvr, n_values) {
            return s;
        }
        // SAFETY: the host passes `nvr` value references (caller contract).
        let vrs = unsafe { slice(vr, nvr) };
        // SAFETY: the host passes `nvr` values (caller contract).
        let vals = unsafe { slice(values, nvr) };
        let (Some(vrs), Some(vals)) = (vrs, vals) else {
            return inst.fail(&format!(
                "{function}: valueReferences or values is NULL with {nvr} value references"
            ));
        };
        for (&r, &x) in vrs.iter().zip(vals) {
            if let Err(s) = store(inst, r, x) {
                return s;
            }
        }
        Status::Ok
    };
    // SAFETY: `c` is NULL or an instance of `M` (caller contract).
    unsafe { with_instance::<M>(c, standard, function, body) }
}
