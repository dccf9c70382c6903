//! FMI 2.0 Co-Simulation entry points, generic over the model. The `export_fmu!` macro
//! instantiates each of these as an unprefixed `extern "C"` symbol (FMI 2.0 §2.1.1: a
//! shared-library FMU exports the plain `fmi2…` names).

use crate::guard::{contain, with_instance};
use crate::instance::{
    Fmi2Logger, Instance, Logger, Mode, SetValue, Standard, Status, describe_bad_handle,
    free_handle, instance_mut, new_handle,
};
use crate::model::{FmuModel, StepResult};
use crate::variables::VarType;
use std::ffi::{CStr, c_char, c_int, c_void};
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

/// Slice from a C array; `None` when the pointer is NULL but elements are expected.
///
/// # Safety
/// `ptr` must point at `n` valid elements when it is not NULL.
unsafe fn slice<'a, T>(ptr: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: caller contract.
        Some(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

/// # Safety
/// As [`slice`], mutable.
unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: caller contract.
        Some(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
    }
}

/// # Safety
/// `s` must be NULL or a NUL-terminated string.
unsafe fn str_arg<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        return None;
    }
    // SAFETY: caller contract.
    unsafe { CStr::from_ptr(s) }.to_str().ok()
}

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
unsafe fn log_raw(functions: &Fmi2CallbackFunctions, name: *const c_char, message: &str) {
    if let Some(cb) = functions.logger {
        let msg = std::ffi::CString::new(message.replace('\0', " ").replace('%', "%%"))
            .unwrap_or_default();
        let name = if name.is_null() { c"".as_ptr() } else { name };
        // SAFETY: host callback with valid NUL-terminated strings.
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
/// Arguments as in FMI 2.0 `fmi2Instantiate`.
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
        if functions.is_null() {
            eprintln!("[fmu-export] fmi2Instantiate: functions is NULL; refusing to instantiate");
            return std::ptr::null_mut();
        }
        // SAFETY: non-null, host-owned for the instance's lifetime.
        let functions = unsafe { &*functions };
        // SAFETY: strings from the host.
        let name = unsafe { str_arg(instance_name) };
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            unsafe {
                log_raw(
                    functions,
                    instance_name,
                    "fmi2Instantiate: instanceName is NULL or empty",
                )
            };
            return std::ptr::null_mut();
        };
        if fmu_type != FMI2_CO_SIMULATION {
            let what = if fmu_type == FMI2_MODEL_EXCHANGE {
                "Model Exchange"
            } else {
                "an unknown interface type"
            };
            unsafe {
                log_raw(
                    functions,
                    instance_name,
                    &format!(
                        "fmi2Instantiate: {} is a Co-Simulation FMU; {what} ({fmu_type}) is not supported",
                        M::MODEL_IDENTIFIER
                    ),
                )
            };
            return std::ptr::null_mut();
        }
        let guid = unsafe { str_arg(guid) };
        if guid != Some(M::INSTANTIATION_TOKEN) {
            unsafe {
                log_raw(
                    functions,
                    instance_name,
                    &format!(
                        "fmi2Instantiate: GUID {:?} does not match this binary's {:?} \
                         (modelDescription.xml and binary are from different builds)",
                        guid.unwrap_or("<NULL>"),
                        M::INSTANTIATION_TOKEN
                    ),
                )
            };
            return std::ptr::null_mut();
        }
        let resource_dir = unsafe { str_arg(resource_location) }.and_then(resource_uri_to_path);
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
        // SAFETY: forwarded contract.
        if !unsafe { free_handle::<M>(c, CS) } {
            // SAFETY: as above; only used to explain the refusal.
            if let Err(why) = unsafe { instance_mut::<M>(c, CS) } {
                describe_bad_handle("fmi2FreeInstance", why);
            }
        }
    })
}

/// # Safety
/// FMI 2.0 contract for `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2SetDebugLogging", |inst| {
            let Some(cats) = slice(categories, n) else {
                return inst.fail("fmi2SetDebugLogging: categories is NULL but nCategories > 0");
            };
            let mut names = Vec::with_capacity(n);
            for &p in cats {
                match str_arg(p) {
                    Some(s) => names.push(s),
                    None => return inst.fail("fmi2SetDebugLogging: a category is NULL"),
                }
            }
            inst.set_debug_logging(logging_on != 0, &names)
        }) as Fmi2Status
    }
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
    unsafe {
        with_instance::<M>(c, CS, "fmi2SetupExperiment", |inst| {
            if let Err(s) = inst.require("fmi2SetupExperiment", &[Mode::Instantiated]) {
                return s;
            }
            if !start_time.is_finite() {
                return inst.fail(&format!(
                    "fmi2SetupExperiment: startTime = {start_time} is not finite"
                ));
            }
            inst.time = start_time;
            inst.stop_time = (stop_time_defined != 0).then_some(stop_time);
            Status::Ok
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn enter_initialization_mode<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2EnterInitializationMode", |inst| {
            let (t, stop) = (inst.time, inst.stop_time);
            inst.enter_initialization_mode("fmi2EnterInitializationMode", t, stop)
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn exit_initialization_mode<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2ExitInitializationMode", |inst| {
            inst.exit_initialization_mode("fmi2ExitInitializationMode")
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn terminate<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2Terminate", |inst| {
            inst.terminate("fmi2Terminate")
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn reset<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    unsafe { with_instance::<M>(c, CS, "fmi2Reset", |inst| inst.reset()) as Fmi2Status }
}

macro_rules! getter {
    ($name:ident, $fname:literal, $t:ty, |$inst:ident, $vr:ident| $get:expr) => {
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
        pub unsafe fn $name<M: FmuModel>(
            c: Fmi2Component,
            vr: *const u32,
            nvr: usize,
            value: *mut $t,
        ) -> Fmi2Status {
            unsafe {
                with_instance::<M>(c, CS, $fname, |$inst| {
                    if let Err(s) = $inst.begin_get($fname) {
                        return s;
                    }
                    let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                        return $inst.fail(concat!($fname, ": vr or value is NULL with nvr > 0"));
                    };
                    for (&$vr, slot) in vrs.iter().zip(out.iter_mut()) {
                        match $get {
                            Ok(v) => *slot = v,
                            Err(s) => return s,
                        }
                    }
                    Status::Ok
                }) as Fmi2Status
            }
        }
    };
}

getter!(get_real, "fmi2GetReal", f64, |inst, vr| inst
    .get_f64("fmi2GetReal", vr));
getter!(get_integer, "fmi2GetInteger", c_int, |inst, vr| inst
    .get_i32(
        "fmi2GetInteger",
        vr,
        &[VarType::Int32, VarType::Enumeration]
    ));
getter!(get_boolean, "fmi2GetBoolean", Fmi2Boolean, |inst, vr| inst
    .get_bool("fmi2GetBoolean", vr)
    .map(|b| b as Fmi2Boolean));

/// # Safety
/// FMI 2.0 contract. The returned strings stay valid until the next call on this instance.
pub unsafe fn get_string<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut *const c_char,
) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2GetString", |inst| {
            if let Err(s) = inst.begin_get("fmi2GetString") {
                return s;
            }
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                return inst.fail("fmi2GetString: vr or value is NULL with nvr > 0");
            };
            let mut strings = Vec::with_capacity(nvr);
            for &r in vrs {
                match inst.get_str("fmi2GetString", r) {
                    Ok(s) => strings.push(s),
                    Err(s) => return s,
                }
            }
            inst.string_buffer = strings;
            for (slot, s) in out.iter_mut().zip(&inst.string_buffer) {
                *slot = s.as_ptr();
            }
            Status::Ok
        }) as Fmi2Status
    }
}

macro_rules! setter {
    ($name:ident, $fname:literal, $t:ty, $types:expr, |$x:ident| $conv:expr) => {
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
        pub unsafe fn $name<M: FmuModel>(
            c: Fmi2Component,
            vr: *const u32,
            nvr: usize,
            value: *const $t,
        ) -> Fmi2Status {
            unsafe {
                with_instance::<M>(c, CS, $fname, |inst| {
                    if let Err(s) = inst.require($fname, Instance::<M>::SET_MODES) {
                        return s;
                    }
                    let (Some(vrs), Some(vals)) = (slice(vr, nvr), slice(value, nvr)) else {
                        return inst.fail(concat!($fname, ": vr or value is NULL with nvr > 0"));
                    };
                    for (&r, &$x) in vrs.iter().zip(vals) {
                        if let Err(s) = inst.set_value($fname, r, $types, $conv) {
                            return s;
                        }
                    }
                    Status::Ok
                }) as Fmi2Status
            }
        }
    };
}

setter!(set_real, "fmi2SetReal", f64, &[VarType::Float64], |x| {
    SetValue::F64(x)
});
setter!(
    set_integer,
    "fmi2SetInteger",
    c_int,
    &[VarType::Int32, VarType::Enumeration],
    |x| SetValue::I32(x)
);
setter!(
    set_boolean,
    "fmi2SetBoolean",
    Fmi2Boolean,
    &[VarType::Boolean],
    |x| SetValue::Bool(x != 0)
);

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_string<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const *const c_char,
) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2SetString", |inst| {
            if let Err(s) = inst.require("fmi2SetString", Instance::<M>::SET_MODES) {
                return s;
            }
            let (Some(vrs), Some(vals)) = (slice(vr, nvr), slice(value, nvr)) else {
                return inst.fail("fmi2SetString: vr or value is NULL with nvr > 0");
            };
            for (&r, &p) in vrs.iter().zip(vals) {
                let Some(s) = str_arg(p) else {
                    return inst.fail(&format!(
                        "fmi2SetString: the value for value reference {r} is NULL or not UTF-8"
                    ));
                };
                if let Err(st) =
                    inst.set_value("fmi2SetString", r, &[VarType::String], SetValue::Str(s))
                {
                    return st;
                }
            }
            Status::Ok
        }) as Fmi2Status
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
    unsafe {
        with_instance::<M>(c, CS, "fmi2DoStep", |inst| {
            let (status, result) = inst.do_step(
                "fmi2DoStep",
                current_communication_point,
                communication_step_size,
            );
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
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn cancel_step<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2CancelStep", |inst| {
            inst.fail("fmi2CancelStep: this FMU steps synchronously; there is no step to cancel")
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Status,
) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2GetStatus", |inst| {
            if value.is_null() {
                return inst.fail("fmi2GetStatus: value is NULL");
            }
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
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_real_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    value: *mut f64,
) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2GetRealStatus", |inst| {
            if value.is_null() {
                return inst.fail("fmi2GetRealStatus: value is NULL");
            }
            if kind == FMI2_LAST_SUCCESSFUL_TIME {
                *value = inst.time;
                Status::Ok
            } else {
                inst.fail(&format!("fmi2GetRealStatus: status kind {kind} has no real value (only fmi2LastSuccessfulTime)"))
            }
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_integer_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2GetIntegerStatus", |inst| {
            inst.fail(&format!(
                "fmi2GetIntegerStatus: status kind {kind} has no integer value"
            ))
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_boolean_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2GetBooleanStatus", |inst| {
            if value.is_null() {
                return inst.fail("fmi2GetBooleanStatus: value is NULL");
            }
            if kind == FMI2_TERMINATED {
                *value = inst.terminate_requested as Fmi2Boolean;
                Status::Ok
            } else {
                inst.fail(&format!("fmi2GetBooleanStatus: status kind {kind} has no boolean value (only fmi2Terminated)"))
            }
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_string_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    _value: *mut *const c_char,
) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2GetStringStatus", |inst| {
            inst.fail(&format!("fmi2GetStringStatus: status kind {kind} has no string value (no asynchronous steps)"))
        }) as Fmi2Status
    }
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
    unsafe {
        with_instance::<M>(c, CS, "fmi2SetRealInputDerivatives", |inst| {
            inst.fail("fmi2SetRealInputDerivatives: canInterpolateInputs is false for this FMU")
        }) as Fmi2Status
    }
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
    unsafe {
        with_instance::<M>(c, CS, "fmi2GetRealOutputDerivatives", |inst| {
            inst.fail("fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder is 0 for this FMU")
        }) as Fmi2Status
    }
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
    unsafe {
        with_instance::<M>(c, CS, "fmi2GetDirectionalDerivative", |inst| {
            inst.fail(
                "fmi2GetDirectionalDerivative: providesDirectionalDerivative is false for this FMU",
            )
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_fmu_state<M: FmuModel>(c: Fmi2Component, state: *mut *mut c_void) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2GetFMUstate", |inst| {
            if let Err(s) = inst.require("fmi2GetFMUstate", Instance::<M>::STATE_MODES) {
                return s;
            }
            if state.is_null() {
                return inst.fail("fmi2GetFMUstate: FMUstate is NULL");
            }
            inst.save_state(&mut *state);
            Status::Ok
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_fmu_state<M: FmuModel>(c: Fmi2Component, state: *mut c_void) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2SetFMUstate", |inst| {
            if let Err(s) = inst.require("fmi2SetFMUstate", Instance::<M>::STATE_MODES) {
                return s;
            }
            match inst.state_ref("fmi2SetFMUstate", state) {
                Ok(s) => {
                    inst.restore_state(s);
                    Status::Ok
                }
                Err(s) => s,
            }
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn free_fmu_state<M: FmuModel>(c: Fmi2Component, state: *mut *mut c_void) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2FreeFMUstate", |inst| {
            if state.is_null() {
                return inst.fail("fmi2FreeFMUstate: FMUstate is NULL");
            }
            inst.free_state("fmi2FreeFMUstate", &mut *state)
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    c: Fmi2Component,
    state: *mut c_void,
    size: *mut usize,
) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2SerializedFMUstateSize", |inst| {
            if size.is_null() {
                return inst.fail("fmi2SerializedFMUstateSize: size is NULL");
            }
            let s = match inst.state_ref("fmi2SerializedFMUstateSize", state) {
                Ok(s) => s,
                Err(st) => return st,
            };
            match inst.serialize_state(s) {
                Ok(bytes) => {
                    *size = bytes.len();
                    Status::Ok
                }
                Err(e) => inst.fail(&format!("fmi2SerializedFMUstateSize: {e}")),
            }
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract: `bytes` holds `size` bytes.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    c: Fmi2Component,
    state: *mut c_void,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2SerializeFMUstate", |inst| {
            let s = match inst.state_ref("fmi2SerializeFMUstate", state) {
                Ok(s) => s,
                Err(st) => return st,
            };
            let data = match inst.serialize_state(s) {
                Ok(d) => d,
                Err(e) => return inst.fail(&format!("fmi2SerializeFMUstate: {e}")),
            };
            if data.len() > size {
                return inst.fail(&format!(
                    "fmi2SerializeFMUstate: buffer of {size} bytes is smaller than the state ({} bytes)",
                    data.len()
                ));
            }
            let Some(out) = slice_mut(bytes.cast::<u8>(), data.len()) else {
                return inst.fail("fmi2SerializeFMUstate: serializedState is NULL");
            };
            out.copy_from_slice(&data);
            Status::Ok
        }) as Fmi2Status
    }
}

/// # Safety
/// FMI 2.0 contract: `bytes` holds `size` bytes.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    c: Fmi2Component,
    bytes: *const c_char,
    size: usize,
    state: *mut *mut c_void,
) -> Fmi2Status {
    unsafe {
        with_instance::<M>(c, CS, "fmi2DeSerializeFMUstate", |inst| {
            if state.is_null() {
                return inst.fail("fmi2DeSerializeFMUstate: FMUstate is NULL");
            }
            let Some(data) = slice(bytes.cast::<u8>(), size) else {
                return inst.fail("fmi2DeSerializeFMUstate: serializedState is NULL");
            };
            match inst.deserialize_state(data) {
                Ok(s) => {
                    if !(*state).is_null() {
                        let st = inst.free_state("fmi2DeSerializeFMUstate", &mut *state);
                        if st != Status::Ok {
                            return st;
                        }
                    }
                    *state = Instance::<M>::boxed_state(s);
                    Status::Ok
                }
                Err(e) => inst.fail(&format!("fmi2DeSerializeFMUstate: {e}")),
            }
        }) as Fmi2Status
    }
}
