//! Panic containment and handle resolution: no panic may unwind into the host, and no call
//! touches an instance through a pointer that is not a live instance of this model.

use crate::instance::{Instance, Standard, Status, describe_bad_handle, instance_mut};
use crate::model::FmuModel;
use std::ffi::c_void;
use std::panic::{AssertUnwindSafe, catch_unwind};

pub(crate) fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_owned()
    }
}

/// The live instance behind a host pointer, or `None` after explaining on stderr why the
/// pointer was refused (NULL, freed, another model's or another standard's).
///
/// # Safety
/// `ptr` must be NULL or a pointer made by this crate's instantiate functions for `M`
/// (freed or not), and no other reference to that instance may be alive.
pub(crate) unsafe fn live<'a, M: FmuModel>(
    ptr: *mut c_void,
    standard: Standard,
    function: &'static str,
) -> Option<&'a mut Instance<M>> {
    // SAFETY: forwarded contract.
    match unsafe { instance_mut::<M>(ptr, standard) } {
        Ok(inst) => Some(inst),
        Err(why) => {
            describe_bad_handle(function, why);
            None
        }
    }
}

/// Run `body` on a live instance with the call traced and any panic turned into `Error`:
/// after a panic the instance is in the Error state and the panic message is logged.
pub(crate) fn guarded<M: FmuModel>(
    inst: &mut Instance<M>,
    function: &'static str,
    body: impl FnOnce(&mut Instance<M>) -> Status,
) -> Status {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        inst.trace(|| function.to_owned());
        body(inst)
    }));
    match outcome {
        Ok(status) => status,
        Err(payload) => {
            let text = panic_text(payload.as_ref());
            inst.fail(&format!(
                "{function}: internal error (panic: {text}); the instance is unusable until reset"
            ))
        }
    }
}

/// [`live`] then [`guarded`]: `Error` for a refused pointer.
///
/// # Safety
/// As [`live`].
pub(crate) unsafe fn with_instance<M: FmuModel>(
    ptr: *mut c_void,
    standard: Standard,
    function: &'static str,
    body: impl FnOnce(&mut Instance<M>) -> Status,
) -> Status {
    // SAFETY: forwarded contract.
    match unsafe { live::<M>(ptr, standard, function) } {
        Some(inst) => guarded(inst, function, body),
        None => Status::Error,
    }
}

/// Like [`guarded`] for functions with no instance (GetVersion) or no status.
pub(crate) fn contain<T>(function: &'static str, fallback: T, body: impl FnOnce() -> T) -> T {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(v) => v,
        Err(payload) => {
            eprintln!(
                "[fmu-export] {function}: internal error (panic: {})",
                panic_text(payload.as_ref())
            );
            fallback
        }
    }
}
