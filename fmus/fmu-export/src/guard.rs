//! Panic containment: no panic may unwind into the host.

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

/// Run `body` on the live instance behind `ptr`, converting a bad handle or a panic into
/// `Error`. After a panic the instance is in the Error state and the panic is logged.
///
/// # Safety
/// `ptr` must be NULL or a pointer made by this crate's instantiate functions.
pub(crate) unsafe fn with_instance<M: FmuModel>(
    ptr: *mut c_void,
    standard: Standard,
    function: &'static str,
    body: impl FnOnce(&mut Instance<M>) -> Status,
) -> Status {
    // SAFETY: forwarded contract.
    let instance = match unsafe { instance_mut::<M>(ptr, standard) } {
        Ok(i) => i,
        Err(why) => {
            describe_bad_handle(function, why);
            return Status::Error;
        }
    };
    let raw: *mut Instance<M> = instance;
    match catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: raw comes from the &mut above, which is not used while this runs.
        let inst = unsafe { &mut *raw };
        inst.trace(|| function.to_owned());
        body(inst)
    })) {
        Ok(status) => status,
        Err(payload) => {
            // SAFETY: the closure (and its borrow) is gone; the instance memory is intact.
            let inst = unsafe { &mut *raw };
            let text = panic_text(payload.as_ref());
            inst.fail(&format!(
                "{function}: internal error (panic: {text}); the instance is unusable until reset"
            ))
        }
    }
}

/// Like [`with_instance`] for functions with no instance (GetVersion) or no status.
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
