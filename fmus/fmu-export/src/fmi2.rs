//! FMI 2.0 Co-Simulation entry points, generic over the model. The `export_fmu!` macro
//! instantiates each of these as an unprefixed `extern "C"` symbol (FMI 2.0 §2.1.1: a
//! shared-library FMU exports the plain `fmi2…` names).
//!
//! Every function here is `unsafe` because its pointer arguments come from the host; each
//! unsafe operation inside sits in its own block with the reason it is sound. The shared
//! bodies (state machine, checks, variables, FMU state) are in `instance.rs`, `access.rs`
//! and `fmu_state.rs`, common to both standards.

use crate::access::{get_strings, get_values, set_float64s, set_values};
use crate::ffi::{out, slice, str_arg};
use crate::fmu_state::{self, FMI2};
use crate::guard::{contain, live, with_instance};
use crate::instance::{
    Fmi2Logger, Instance, Logger, Mode, SetValue, Standard, Status, free_handle, new_handle,
};
use crate::model::{FmuModel, StepResult};
use crate::states::Call;
use crate::variables::VarType;
use std::ffi::{c_char, c_int, c_void};
use std::path::PathBuf;

pub type Fmi2Component = *mut c_void;
pub type Fmi2Boolean = c_int;
pub type Fmi2Status = c_int;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Fmi2CallbackFunctions {
    pub logger: Option<Fmi2Logger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

const FMI2_MODEL_EXCHANGE: c_int = 0;
const FMI2_CO_SIMULATION: c_int = 1;

// fmi2StatusKind
const FMI2_DO_STEP_STATUS: c_int = 0;
const FMI2_PENDING_STATUS: c_int = 1;
const FMI2_LAST_SUCCESSFUL_TIME: c_int = 2;
const FMI2_TERMINATED: c_int = 3;

const CS: Standard = Standard::Fmi2;

/// Decode `file:///path/to/resources` (or `file:/path`) into a path.
pub(crate) fn resource_uri_to_path(uri: &str) -> Option<PathBuf> {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))?;
    let mut bytes = Vec::with_capacity(rest.len());
    let raw = rest.as_bytes();
    let mut i = 0;
    while i < raw.len() {
        if raw[i] == b'%'
            && i + 2 < raw.len()
            && let Ok(b) = u8::from_str_radix(std::str::from_utf8(&raw[i + 1..i + 3]).ok()?, 16)
        {
            bytes.push(b);
            i += 3;
            continue;
        }
        bytes.push(raw[i]);
        i += 1;
    }
    let decoded = String::from_utf8(bytes).ok()?;
    // "file:///C:/dir" on Windows: drop the slash before the drive letter.
    let decoded = if cfg!(windows) && decoded.len() > 2 && decoded.as_bytes()[2] == b':' {
        decoded[1..].to_owned()
    } else {
        decoded
    };
    Some(PathBuf::from(decoded))
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// Log through the host's callback before an instance exists.
///
/// # Safety
/// `functions.logger` must be NULL or the host's logger, callable with
/// `functions.component_environment`; `name` NULL or NUL-terminated.
unsafe fn log_raw(functions: &Fmi2CallbackFunctions, name: *const c_char, message: &str) {
    if let Some(cb) = functions.logger {
        let msg = std::ffi::CString::new(message.replace('\0', " ").replace('%', "%%"))
            .unwrap_or_default();
        let name = if name.is_null() { c"".as_ptr() } else { name };
        // SAFETY: the host's callback (caller contract) with NUL-terminated strings that
        // outlive the call; the message is a format without conversions (`%` doubled).
        unsafe {
            cb(
                functions.component_environment,
                name,
                Status::Error as c_int,
                c"logStatusError".as_ptr(),
                msg.as_ptr(),
            )
        };
    }
}

/// # Safety
/// Arguments as in FMI 2.0 `fmi2Instantiate`: strings NULL or NUL-terminated, `functions`
/// NULL or the host's callbacks, valid until `fmi2FreeInstance`.
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    contain("fmi2Instantiate", std::ptr::null_mut(), || {
        // SAFETY: `functions` is NULL or the host's callbacks, alive for the instance's
        // lifetime (FMI 2.0 §2.1.5).
        let Some(functions) = (unsafe { functions.as_ref() }) else {
            eprintln!("[fmu-export] fmi2Instantiate: functions is NULL; refusing to instantiate");
            return std::ptr::null_mut();
        };
        let refuse = |message: &str| {
            // SAFETY: the host's logger from `functions`; the name is the host's string.
            unsafe { log_raw(functions, instance_name, message) };
            std::ptr::null_mut()
        };
        // SAFETY: instanceName is NULL or a NUL-terminated string (FMI 2.0 contract).
        let name = unsafe { str_arg(instance_name) };
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            return refuse("fmi2Instantiate: instanceName is NULL or empty");
        };
        if fmu_type != FMI2_CO_SIMULATION {
            let what = if fmu_type == FMI2_MODEL_EXCHANGE {
                "Model Exchange"
            } else {
                "an unknown interface type"
            };
            return refuse(&format!(
                "fmi2Instantiate: {} is a Co-Simulation FMU; {what} ({fmu_type}) is not supported",
                M::MODEL_IDENTIFIER
            ));
        }
        // SAFETY: fmuGUID is NULL or a NUL-terminated string (FMI 2.0 contract).
        let guid = unsafe { str_arg(guid) };
        if guid != Some(M::INSTANTIATION_TOKEN) {
            return refuse(&format!(
                "fmi2Instantiate: GUID {:?} does not match this binary's {:?} \
                 (modelDescription.xml and binary are from different builds)",
                guid.unwrap_or("<NULL>"),
                M::INSTANTIATION_TOKEN
            ));
        }
        // SAFETY: fmuResourceLocation is NULL or a NUL-terminated string (FMI 2.0 contract).
        let resource = unsafe { str_arg(resource_location) };
        let resource_dir = resource.and_then(resource_uri_to_path);
        let logger = Logger::Fmi2 {
            callback: functions.logger,
            env: functions.component_environment,
        };
        let inst = Instance::<M>::new(name, logger, logging_on != 0, resource_dir);
        new_handle(CS, inst)
    })
}

/// # Safety
/// `c` as returned by [`instantiate`] (or NULL).
pub unsafe fn free_instance<M: FmuModel>(c: Fmi2Component) {
    contain("fmi2FreeInstance", (), || {
        // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
        if !unsafe { free_handle::<M>(c, CS) } {
            // SAFETY: as above; only used to explain the refusal.
            let _ = unsafe { live::<M>(c, CS, "fmi2FreeInstance") };
        }
    })
}

/// # Safety
/// FMI 2.0 contract for `fmi2SetDebugLogging`: `categories` NULL or `n` strings.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    const F: &str = "fmi2SetDebugLogging";
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(F, Call::SetDebugLogging) {
            return s;
        }
        // SAFETY: the host passes `n` category pointers (FMI 2.0 contract).
        let Some(cats) = (unsafe { slice(categories, n) }) else {
            return inst.fail("fmi2SetDebugLogging: categories is NULL but nCategories > 0");
        };
        let mut names = Vec::with_capacity(n);
        for &p in cats {
            // SAFETY: each category is NULL or a NUL-terminated string (FMI 2.0 contract).
            match unsafe { str_arg(p) } {
                Some(s) => names.push(s),
                None => return inst.fail("fmi2SetDebugLogging: a category is NULL"),
            }
        }
        inst.set_debug_logging(logging_on != 0, &names)
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { with_instance::<M>(c, CS, F, body) as Fmi2Status }
}

/// Run a call with no pointer arguments but the instance.
///
/// # Safety
/// `c` is NULL or a handle from [`instantiate`].
unsafe fn call<M: FmuModel>(
    c: Fmi2Component,
    function: &'static str,
    body: impl FnOnce(&mut Instance<M>) -> Status,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { with_instance::<M>(c, CS, function, body) as Fmi2Status }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn setup_experiment<M: FmuModel>(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: Fmi2Boolean,
    stop_time: f64,
) -> Fmi2Status {
    const F: &str = "fmi2SetupExperiment";
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(F, Call::SetupExperiment) {
            return s;
        }
        if !start_time.is_finite() {
            return inst.fail(&format!("{F}: startTime = {start_time} is not finite"));
        }
        inst.time = start_time;
        inst.stop_time = (stop_time_defined != 0).then_some(stop_time);
        Status::Ok
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, F, body) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn enter_initialization_mode<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    const F: &str = "fmi2EnterInitializationMode";
    let body = |inst: &mut Instance<M>| {
        let (t, stop) = (inst.time, inst.stop_time);
        inst.enter_initialization_mode(F, t, stop)
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, F, body) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn exit_initialization_mode<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    const F: &str = "fmi2ExitInitializationMode";
    let body = |inst: &mut Instance<M>| inst.exit_initialization_mode(F);
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, F, body) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn terminate<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    const F: &str = "fmi2Terminate";
    let body = |inst: &mut Instance<M>| inst.terminate(F);
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, F, body) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn reset<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    const F: &str = "fmi2Reset";
    let body = |inst: &mut Instance<M>| match inst.require(F, Call::Reset) {
        Ok(()) => inst.reset(),
        Err(s) => s,
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, F, body) }
}

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_real<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut f64,
) -> Fmi2Status {
    const F: &str = "fmi2GetReal";
    let get = |inst: &mut Instance<M>, r| inst.get_f64(F, r);
    // SAFETY: forwarded contract.
    unsafe { get_values::<M, f64>(c, CS, F, vr, nvr, value, None, get) as Fmi2Status }
}

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_integer<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut c_int,
) -> Fmi2Status {
    const F: &str = "fmi2GetInteger";
    let get =
        |inst: &mut Instance<M>, r| inst.get_i32(F, r, &[VarType::Int32, VarType::Enumeration]);
    // SAFETY: forwarded contract.
    unsafe { get_values::<M, c_int>(c, CS, F, vr, nvr, value, None, get) as Fmi2Status }
}

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_boolean<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    const F: &str = "fmi2GetBoolean";
    let get = |inst: &mut Instance<M>, r| inst.get_bool(F, r).map(Fmi2Boolean::from);
    // SAFETY: forwarded contract.
    unsafe { get_values::<M, Fmi2Boolean>(c, CS, F, vr, nvr, value, None, get) as Fmi2Status }
}

/// # Safety
/// FMI 2.0 contract. The returned strings stay valid until the next call on this instance.
pub unsafe fn get_string<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut *const c_char,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { get_strings::<M>(c, CS, "fmi2GetString", vr, nvr, value, None) as Fmi2Status }
}

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn set_real<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const f64,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { set_float64s::<M>(c, CS, "fmi2SetReal", vr, nvr, value, None) as Fmi2Status }
}

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn set_integer<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const c_int,
) -> Fmi2Status {
    let conv = |x| Some(SetValue::I32(x));
    let types = &[VarType::Int32, VarType::Enumeration];
    // SAFETY: forwarded contract.
    unsafe {
        set_values::<M, c_int>(c, CS, "fmi2SetInteger", vr, nvr, value, None, types, conv)
            as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn set_boolean<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const Fmi2Boolean,
) -> Fmi2Status {
    let conv = |x: Fmi2Boolean| Some(SetValue::Bool(x != 0));
    let types = &[VarType::Boolean];
    // SAFETY: forwarded contract.
    unsafe {
        set_values::<M, Fmi2Boolean>(c, CS, "fmi2SetBoolean", vr, nvr, value, None, types, conv)
            as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements, each string NULL or
/// NUL-terminated.
pub unsafe fn set_string<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const *const c_char,
) -> Fmi2Status {
    // SAFETY: each value is NULL or a NUL-terminated string alive for the call (caller
    // contract); the setter copies it before returning.
    let conv = |p| unsafe { str_arg(p) }.map(SetValue::Str);
    let types = &[VarType::String];
    // SAFETY: forwarded contract.
    unsafe {
        set_values::<M, *const c_char>(c, CS, "fmi2SetString", vr, nvr, value, None, types, conv)
            as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn do_step<M: FmuModel>(
    c: Fmi2Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: Fmi2Boolean,
) -> Fmi2Status {
    const F: &str = "fmi2DoStep";
    let body = |inst: &mut Instance<M>| {
        let (status, result) =
            inst.do_step(F, current_communication_point, communication_step_size);
        match result {
            StepResult::Complete => status,
            // FMI 2.0 signals "stop the simulation" as Discard + fmi2Terminated status.
            StepResult::Terminate => Status::Discard,
            StepResult::Discard => {
                if status == Status::Discard {
                    inst.mode = Mode::StepFailed;
                }
                status
            }
        }
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, F, body) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn cancel_step<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.fail("fmi2CancelStep: this FMU steps synchronously; there is no step to cancel")
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, "fmi2CancelStep", body) }
}

/// # Safety
/// FMI 2.0 contract: `value` NULL or writable.
pub unsafe fn get_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Status,
) -> Fmi2Status {
    const F: &str = "fmi2GetStatus";
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(F, Call::GetStatus) {
            return s;
        }
        // SAFETY: `value` is the host's output (caller contract).
        let Some(value) = (unsafe { out(value) }) else {
            return inst.fail("fmi2GetStatus: value is NULL");
        };
        match kind {
            FMI2_DO_STEP_STATUS => {
                *value = Status::Ok as Fmi2Status;
                Status::Ok
            }
            FMI2_PENDING_STATUS => {
                inst.fail("fmi2GetStatus(fmi2PendingStatus): no asynchronous step is pending")
            }
            _ => inst.fail(&format!(
                "fmi2GetStatus: status kind {kind} is not an fmi2Status query"
            )),
        }
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, F, body) }
}

/// # Safety
/// FMI 2.0 contract: `value` NULL or writable.
pub unsafe fn get_real_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    value: *mut f64,
) -> Fmi2Status {
    const F: &str = "fmi2GetRealStatus";
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(F, Call::GetStatus) {
            return s;
        }
        // SAFETY: `value` is the host's output (caller contract).
        let Some(value) = (unsafe { out(value) }) else {
            return inst.fail("fmi2GetRealStatus: value is NULL");
        };
        if kind == FMI2_LAST_SUCCESSFUL_TIME {
            *value = inst.time;
            Status::Ok
        } else {
            inst.fail(&format!(
                "fmi2GetRealStatus: status kind {kind} has no real value (only fmi2LastSuccessfulTime)"
            ))
        }
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, F, body) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_integer_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.fail(&format!(
            "fmi2GetIntegerStatus: status kind {kind} has no integer value"
        ))
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, "fmi2GetIntegerStatus", body) }
}

/// # Safety
/// FMI 2.0 contract: `value` NULL or writable.
pub unsafe fn get_boolean_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    const F: &str = "fmi2GetBooleanStatus";
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(F, Call::GetStatus) {
            return s;
        }
        // SAFETY: `value` is the host's output (caller contract).
        let Some(value) = (unsafe { out(value) }) else {
            return inst.fail("fmi2GetBooleanStatus: value is NULL");
        };
        if kind == FMI2_TERMINATED {
            *value = Fmi2Boolean::from(inst.terminate_requested);
            Status::Ok
        } else {
            inst.fail(&format!(
                "fmi2GetBooleanStatus: status kind {kind} has no boolean value (only fmi2Terminated)"
            ))
        }
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, F, body) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_string_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    _value: *mut *const c_char,
) -> Fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.fail(&format!(
            "fmi2GetStringStatus: status kind {kind} has no string value (no asynchronous steps)"
        ))
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, "fmi2GetStringStatus", body) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_real_input_derivatives<M: FmuModel>(
    c: Fmi2Component,
    _vr: *const u32,
    _nvr: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.fail("fmi2SetRealInputDerivatives: canInterpolateInputs is false for this FMU")
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, "fmi2SetRealInputDerivatives", body) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_real_output_derivatives<M: FmuModel>(
    c: Fmi2Component,
    _vr: *const u32,
    _nvr: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.fail("fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder is 0 for this FMU")
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, "fmi2GetRealOutputDerivatives", body) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_directional_derivative<M: FmuModel>(
    c: Fmi2Component,
    _unknown: *const u32,
    _n_unknown: usize,
    _known: *const u32,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.fail(
            "fmi2GetDirectionalDerivative: providesDirectionalDerivative is false for this FMU",
        )
    };
    // SAFETY: `c` is NULL or a handle from `instantiate` (caller contract).
    unsafe { call::<M>(c, "fmi2GetDirectionalDerivative", body) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_fmu_state<M: FmuModel>(c: Fmi2Component, state: *mut *mut c_void) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::get::<M>(c, &FMI2, state) as Fmi2Status }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_fmu_state<M: FmuModel>(c: Fmi2Component, state: *mut c_void) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::set::<M>(c, &FMI2, state) as Fmi2Status }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn free_fmu_state<M: FmuModel>(c: Fmi2Component, state: *mut *mut c_void) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::free::<M>(c, &FMI2, state) as Fmi2Status }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    c: Fmi2Component,
    state: *mut c_void,
    size: *mut usize,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::serialized_size::<M>(c, &FMI2, state, size) as Fmi2Status }
}

/// # Safety
/// FMI 2.0 contract: `bytes` holds `size` bytes.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    c: Fmi2Component,
    state: *mut c_void,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::serialize::<M>(c, &FMI2, state, bytes.cast(), size) as Fmi2Status }
}

/// # Safety
/// FMI 2.0 contract: `bytes` holds `size` bytes.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    c: Fmi2Component,
    bytes: *const c_char,
    size: usize,
    state: *mut *mut c_void,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::deserialize::<M>(c, &FMI2, bytes.cast(), size, state) as Fmi2Status }
}
