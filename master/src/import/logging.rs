//! FMU log messages → `tracing`.
//!
//! FMI 2.0's logger is variadic (`printf`-style); Rust cannot define C-variadic functions
//! on stable, so `csrc/fmi2_logger.c` provides the logger the FMU calls. It formats the
//! message with `vsnprintf` and calls the Rust function stored at the start of the
//! environment block ([`Fmi2LogEnv::forward`]) with the finished string. FMI 3.0's
//! `logMessage` is not variadic and is a Rust `extern "C"` function directly; it gets its
//! [`LogContext`] back through `instanceEnvironment`.
//!
//! No panic may unwind into C: every entry point runs under `catch_unwind`.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Who is logging: heap-allocated per instance, freed after `fmiXFreeInstance`.
pub(crate) struct LogContext {
    pub instance_name: String,
    pub model_name: String,
}

/// The status names of FMI 2.0 (`fmi2OK` = 0 … `fmi2Pending` = 5) and FMI 3.0 (same
/// numbering up to `fmi3Fatal` = 4).
pub(crate) fn status_name(version_prefix: &'static str, status: c_int) -> &'static str {
    match (version_prefix, status) {
        ("fmi2", 0) => "fmi2OK",
        ("fmi2", 1) => "fmi2Warning",
        ("fmi2", 2) => "fmi2Discard",
        ("fmi2", 3) => "fmi2Error",
        ("fmi2", 4) => "fmi2Fatal",
        ("fmi2", 5) => "fmi2Pending",
        ("fmi3", 0) => "fmi3OK",
        ("fmi3", 1) => "fmi3Warning",
        ("fmi3", 2) => "fmi3Discard",
        ("fmi3", 3) => "fmi3Error",
        ("fmi3", 4) => "fmi3Fatal",
        _ => "unknown status",
    }
}

/// Emit one FMU log message as a `tracing` event (target `exocosim::fmu`).
pub(crate) fn emit(ctx: &LogContext, status: &'static str, category: &str, message: &str) {
    let instance = ctx.instance_name.as_str();
    let model = ctx.model_name.as_str();
    match status {
        "fmi2OK" | "fmi3OK" | "fmi2Pending" => tracing::info!(
            target: "exocosim::fmu", instance, model, status, category, "{message}"
        ),
        "fmi2Warning" | "fmi3Warning" | "fmi2Discard" | "fmi3Discard" => tracing::warn!(
            target: "exocosim::fmu", instance, model, status, category, "{message}"
        ),
        _ => tracing::error!(
            target: "exocosim::fmu", instance, model, status, category, "{message}"
        ),
    }
}

/// # Safety
/// `p` is null or a NUL-terminated string valid for the duration of the call.
unsafe fn text<'a>(p: *const c_char) -> std::borrow::Cow<'a, str> {
    if p.is_null() {
        std::borrow::Cow::Borrowed("")
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { CStr::from_ptr(p) }.to_string_lossy()
    }
}

/// The function the C shim forwards formatted FMI 2.0 messages to.
pub(crate) type ForwardFn = unsafe extern "C" fn(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
);

/// The FMI 2.0 `componentEnvironment`. `#[repr(C)]` with `forward` first: the C shim
/// reads that one field (`struct { forward_fn forward; }` in `csrc/fmi2_logger.c`).
#[repr(C)]
pub(crate) struct Fmi2LogEnv {
    pub forward: ForwardFn,
    pub context: LogContext,
}

/// Called by the C shim with an already formatted message.
///
/// # Safety
/// `env` is the `Fmi2LogEnv` registered with the instance (or null); the strings are null
/// or NUL-terminated.
pub(crate) unsafe extern "C" fn fmi2_forward(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: see the function contract (category is null or NUL-terminated).
        let category = unsafe { text(category) };
        // SAFETY: see the function contract (message is null or NUL-terminated).
        let message = unsafe { text(message) };
        let status = status_name("fmi2", status);
        if env.is_null() {
            // SAFETY: see the function contract.
            let name = unsafe { text(instance_name) };
            let ctx = LogContext {
                instance_name: name.into_owned(),
                model_name: String::new(),
            };
            emit(&ctx, status, &category, &message);
        } else {
            // SAFETY: a non-null env is our live Fmi2LogEnv (freed only after FreeInstance).
            let env = unsafe { &*(env as *const Fmi2LogEnv) };
            emit(&env.context, status, &category, &message);
        }
    }));
}

/// FMI 3.0 `fmi3LogMessageCallback`.
///
/// # Safety
/// `env` is the `LogContext` registered as `instanceEnvironment` (or null); the strings
/// are null or NUL-terminated.
pub(crate) unsafe extern "C" fn fmi3_log_message(
    env: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: see the function contract (category is null or NUL-terminated).
        let category = unsafe { text(category) };
        // SAFETY: see the function contract (message is null or NUL-terminated).
        let message = unsafe { text(message) };
        let status = status_name("fmi3", status);
        if env.is_null() {
            let ctx = LogContext {
                instance_name: String::from("?"),
                model_name: String::new(),
            };
            emit(&ctx, status, &category, &message);
        } else {
            // SAFETY: a non-null env is our live LogContext (freed only after FreeInstance).
            let ctx = unsafe { &*(env as *const LogContext) };
            emit(ctx, status, &category, &message);
        }
    }));
}

// The variadic logger and memory callbacks from csrc/fmi2_logger.c.
unsafe extern "C" {
    /// `void exocosim_fmi2_logger(void*, const char*, int, const char*, const char*, ...)`.
    pub(crate) fn exocosim_fmi2_logger(
        env: *mut c_void,
        instance_name: *const c_char,
        status: c_int,
        category: *const c_char,
        message: *const c_char,
        ...
    );
    /// `calloc` with the `fmi2CallbackAllocateMemory` signature.
    pub(crate) fn exocosim_fmi2_allocate(nobj: usize, size: usize) -> *mut c_void;
    /// `free` with the `fmi2CallbackFreeMemory` signature.
    pub(crate) fn exocosim_fmi2_free(obj: *mut c_void);
}
