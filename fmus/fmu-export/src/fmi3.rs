//! FMI 3.0 entry points, generic over the model. Every function of `fmi3Functions.h` is
//! exported (the standard requires all of them, whatever interfaces an FMU supports); the
//! ones that belong to Model Exchange, Scheduled Execution, clocks, event mode or
//! configuration mode return `fmi3Error` with a message saying why.

use crate::guard::{contain, with_instance};
use crate::instance::{
    Fmi3LogMessage, Instance, Logger, SetValue, Standard, Status, describe_bad_handle, free_handle,
    instance_mut, new_handle,
};
use crate::model::{FmuModel, StepResult};
use crate::variables::{Causality, VarType};
use std::ffi::{CStr, c_char, c_int, c_void};
use std::path::PathBuf;

pub type Fmi3Instance = *mut c_void;
pub type Fmi3Status = c_int;

const SE: Standard = Standard::Fmi3;

unsafe fn slice<'a, T>(ptr: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: caller contract: ptr holds n elements.
        Some(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: caller contract: ptr holds n elements.
        Some(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
    }
}

unsafe fn str_arg<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        return None;
    }
    // SAFETY: caller contract: NUL-terminated.
    unsafe { CStr::from_ptr(s) }.to_str().ok()
}

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

unsafe fn log_raw(cb: Option<Fmi3LogMessage>, env: *mut c_void, message: &str) {
    if let Some(cb) = cb {
        let msg = std::ffi::CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: host callback, valid strings.
        unsafe {
            cb(
                env,
                Status::Error as c_int,
                c"logStatusError".as_ptr(),
                msg.as_ptr(),
            )
        };
    }
}

/// # Safety
/// FMI 3.0 contract for `fmi3InstantiateCoSimulation`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: FmuModel>(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    _event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const u32,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: Option<Fmi3LogMessage>,
    _intermediate_update: *mut c_void,
) -> Fmi3Instance {
    contain(
        "fmi3InstantiateCoSimulation",
        std::ptr::null_mut(),
        || unsafe {
            let Some(name) = str_arg(instance_name).filter(|n| !n.is_empty()) else {
                log_raw(
                    log_message,
                    instance_environment,
                    "fmi3InstantiateCoSimulation: instanceName is NULL or empty",
                );
                return std::ptr::null_mut();
            };
            let token = str_arg(instantiation_token);
            if token != Some(M::INSTANTIATION_TOKEN) {
                log_raw(
                    log_message,
                    instance_environment,
                    &format!(
                        "fmi3InstantiateCoSimulation: instantiationToken {:?} does not match this \
                     binary's {:?} (modelDescription.xml and binary are from different builds)",
                        token.unwrap_or("<NULL>"),
                        M::INSTANTIATION_TOKEN
                    ),
                );
                return std::ptr::null_mut();
            }
            // resourcePath may be NULL (FMI 3.0 §2.3.1): the model then has no resources.
            let resource_dir = str_arg(resource_path).map(PathBuf::from);
            let logger = Logger::Fmi3 {
                callback: log_message,
                env: instance_environment,
            };
            new_handle(
                SE,
                Instance::<M>::new(name, logger, logging_on, resource_dir),
            )
        },
    )
}

/// Model Exchange / Scheduled Execution instantiation: not offered; logs why.
///
/// # Safety
/// `log_message` and `env` as given by the host.
pub unsafe fn instantiate_unsupported<M: FmuModel>(
    function: &str,
    log_message: Option<Fmi3LogMessage>,
    env: *mut c_void,
) -> Fmi3Instance {
    unsafe {
        log_raw(
            log_message,
            env,
            &format!(
                "{function}: {} offers only the Co-Simulation interface",
                M::MODEL_IDENTIFIER
            ),
        )
    };
    std::ptr::null_mut()
}

/// # Safety
/// `instance` as returned by [`instantiate_co_simulation`] (or NULL).
pub unsafe fn free_instance<M: FmuModel>(instance: Fmi3Instance) {
    contain("fmi3FreeInstance", (), || unsafe {
        if !free_handle::<M>(instance, SE)
            && let Err(why) = instance_mut::<M>(instance, SE)
        {
            describe_bad_handle("fmi3FreeInstance", why);
        }
    })
}

/// A function this FMU does not support: validate the instance, log, return Error.
///
/// # Safety
/// `instance` as returned by [`instantiate_co_simulation`] (or NULL).
pub unsafe fn unsupported<M: FmuModel>(
    instance: Fmi3Instance,
    function: &'static str,
    reason: &'static str,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, function, |inst| {
            inst.fail(&format!("{function}: {reason}"))
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_debug_logging<M: FmuModel>(
    instance: Fmi3Instance,
    logging_on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3SetDebugLogging", |inst| {
            let Some(cats) = slice(categories, n) else {
                return inst.fail("fmi3SetDebugLogging: categories is NULL but nCategories > 0");
            };
            let mut names = Vec::with_capacity(n);
            for &p in cats {
                match str_arg(p) {
                    Some(s) => names.push(s),
                    None => return inst.fail("fmi3SetDebugLogging: a category is NULL"),
                }
            }
            inst.set_debug_logging(logging_on, &names)
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn enter_initialization_mode<M: FmuModel>(
    instance: Fmi3Instance,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: bool,
    stop_time: f64,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3EnterInitializationMode", |inst| {
            inst.enter_initialization_mode(
                "fmi3EnterInitializationMode",
                start_time,
                stop_time_defined.then_some(stop_time),
            )
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn exit_initialization_mode<M: FmuModel>(instance: Fmi3Instance) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3ExitInitializationMode", |inst| {
            inst.exit_initialization_mode("fmi3ExitInitializationMode")
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn terminate<M: FmuModel>(instance: Fmi3Instance) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3Terminate", |inst| {
            inst.terminate("fmi3Terminate")
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn reset<M: FmuModel>(instance: Fmi3Instance) -> Fmi3Status {
    unsafe { with_instance::<M>(instance, SE, "fmi3Reset", |inst| inst.reset()) as Fmi3Status }
}

/// Shared body of the scalar getters: checks, then `get` per value reference.
unsafe fn get_values<M: FmuModel, T>(
    instance: Fmi3Instance,
    function: &'static str,
    vr: *const u32,
    nvr: usize,
    values: *mut T,
    n_values: usize,
    get: impl Fn(&mut Instance<M>, u32) -> Result<T, Status>,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, function, |inst| {
            if let Err(s) = inst.begin_get(function) {
                return s;
            }
            if n_values != nvr {
                return inst.fail(&format!(
                    "{function}: nValues = {n_values} but nValueReferences = {nvr}; this FMU has only scalar variables"
                ));
            }
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(values, nvr)) else {
                return inst.fail(&format!("{function}: valueReferences or values is NULL"));
            };
            for (&r, slot) in vrs.iter().zip(out.iter_mut()) {
                match get(inst, r) {
                    Ok(v) => *slot = v,
                    Err(s) => return s,
                }
            }
            Status::Ok
        }) as Fmi3Status
    }
}

/// Shared body of the scalar setters.
#[allow(clippy::too_many_arguments)]
unsafe fn set_values<M: FmuModel, T: Copy>(
    instance: Fmi3Instance,
    function: &'static str,
    vr: *const u32,
    nvr: usize,
    values: *const T,
    n_values: usize,
    types: &'static [VarType],
    conv: impl Fn(T) -> Option<SetValue<'static>>,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, function, |inst| {
            if let Err(s) = inst.require(function, Instance::<M>::SET_MODES) {
                return s;
            }
            if n_values != nvr {
                return inst.fail(&format!(
                    "{function}: nValues = {n_values} but nValueReferences = {nvr}; this FMU has only scalar variables"
                ));
            }
            let (Some(vrs), Some(vals)) = (slice(vr, nvr), slice(values, nvr)) else {
                return inst.fail(&format!("{function}: valueReferences or values is NULL"));
            };
            for (&r, &x) in vrs.iter().zip(vals) {
                let Some(v) = conv(x) else {
                    return inst.fail(&format!(
                        "{function}: the value for value reference {r} is NULL or not UTF-8"
                    ));
                };
                if let Err(s) = inst.set_value(function, r, types, v) {
                    return s;
                }
            }
            Status::Ok
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_float64<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *mut f64,
    nv: usize,
) -> Fmi3Status {
    unsafe {
        get_values::<M, f64>(i, "fmi3GetFloat64", vr, nvr, v, nv, |inst, r| {
            inst.get_f64("fmi3GetFloat64", r)
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_int32<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *mut i32,
    nv: usize,
) -> Fmi3Status {
    unsafe {
        get_values::<M, i32>(i, "fmi3GetInt32", vr, nvr, v, nv, |inst, r| {
            inst.get_i32("fmi3GetInt32", r, &[VarType::Int32])
        })
    }
}

/// Enumerations are read with `fmi3GetInt64` (FMI 3.0 §2.4.7.7).
///
/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_int64<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *mut i64,
    nv: usize,
) -> Fmi3Status {
    unsafe {
        get_values::<M, i64>(i, "fmi3GetInt64", vr, nvr, v, nv, |inst, r| {
            inst.get_i32("fmi3GetInt64", r, &[VarType::Enumeration])
                .map(i64::from)
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_boolean<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *mut bool,
    nv: usize,
) -> Fmi3Status {
    unsafe {
        get_values::<M, bool>(i, "fmi3GetBoolean", vr, nvr, v, nv, |inst, r| {
            inst.get_bool("fmi3GetBoolean", r)
        })
    }
}

/// # Safety
/// FMI 3.0 contract. The strings stay valid until the next call on this instance.
pub unsafe fn get_string<M: FmuModel>(
    instance: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    values: *mut *const c_char,
    n_values: usize,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3GetString", |inst| {
            if let Err(s) = inst.begin_get("fmi3GetString") {
                return s;
            }
            if n_values != nvr {
                return inst.fail("fmi3GetString: nValues differs from nValueReferences");
            }
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(values, nvr)) else {
                return inst.fail("fmi3GetString: valueReferences or values is NULL");
            };
            let mut strings = Vec::with_capacity(nvr);
            for &r in vrs {
                match inst.get_str("fmi3GetString", r) {
                    Ok(s) => strings.push(s),
                    Err(s) => return s,
                }
            }
            inst.string_buffer = strings;
            for (slot, s) in out.iter_mut().zip(&inst.string_buffer) {
                *slot = s.as_ptr();
            }
            Status::Ok
        }) as Fmi3Status
    }
}

/// A getter or setter for a type this FMU has no variables of: the value reference is
/// looked up so the message says what it really is.
///
/// # Safety
/// FMI 3.0 contract.
pub unsafe fn access_absent_type<M: FmuModel>(
    instance: Fmi3Instance,
    function: &'static str,
    vr: *const u32,
    nvr: usize,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, function, |inst| {
            let Some(vrs) = slice(vr, nvr) else {
                return inst.fail(&format!("{function}: valueReferences is NULL"));
            };
            match vrs.first() {
                Some(&r) => match inst.lookup(function, r, &[]) {
                    Err(s) => s,
                    Ok(_) => unreachable!("no type is expected"),
                },
                None => Status::Ok,
            }
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_float64<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *const f64,
    nv: usize,
) -> Fmi3Status {
    unsafe {
        set_values::<M, f64>(
            i,
            "fmi3SetFloat64",
            vr,
            nvr,
            v,
            nv,
            &[VarType::Float64],
            |x| Some(SetValue::F64(x)),
        )
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_int32<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *const i32,
    nv: usize,
) -> Fmi3Status {
    unsafe {
        set_values::<M, i32>(i, "fmi3SetInt32", vr, nvr, v, nv, &[VarType::Int32], |x| {
            Some(SetValue::I32(x))
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_int64<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *const i64,
    nv: usize,
) -> Fmi3Status {
    unsafe {
        set_values::<M, i64>(
            i,
            "fmi3SetInt64",
            vr,
            nvr,
            v,
            nv,
            &[VarType::Enumeration],
            // Out-of-i32 values cannot be an item of our enumerations; map them to a value
            // no enumeration uses so the item check names the variable.
            |x| Some(SetValue::I32(i32::try_from(x).unwrap_or(i32::MIN))),
        )
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_boolean<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *const bool,
    nv: usize,
) -> Fmi3Status {
    unsafe {
        set_values::<M, bool>(
            i,
            "fmi3SetBoolean",
            vr,
            nvr,
            v,
            nv,
            &[VarType::Boolean],
            |x| Some(SetValue::Bool(x)),
        )
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_string<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *const *const c_char,
    nv: usize,
) -> Fmi3Status {
    unsafe {
        set_values::<M, *const c_char>(
            i,
            "fmi3SetString",
            vr,
            nvr,
            v,
            nv,
            &[VarType::String],
            |p| str_arg(p).map(SetValue::Str),
        )
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_number_of_variable_dependencies<M: FmuModel>(
    instance: Fmi3Instance,
    vr: u32,
    n: *mut usize,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(
            instance,
            SE,
            "fmi3GetNumberOfVariableDependencies",
            |inst| {
                if n.is_null() {
                    return inst.fail("fmi3GetNumberOfVariableDependencies: nDependencies is NULL");
                }
                match dependencies(inst, "fmi3GetNumberOfVariableDependencies", vr) {
                    Ok(d) => {
                        *n = d.len();
                        Status::Ok
                    }
                    Err(s) => s,
                }
            },
        ) as Fmi3Status
    }
}

fn dependencies<M: FmuModel>(
    inst: &mut Instance<M>,
    function: &str,
    vr: u32,
) -> Result<&'static [u32], Status> {
    let all = [
        VarType::Float64,
        VarType::Int32,
        VarType::Boolean,
        VarType::String,
        VarType::Enumeration,
    ];
    let v = inst.lookup(function, vr, &all)?;
    if v.causality == Causality::Output {
        Ok(v.depends_on)
    } else {
        Ok(&[])
    }
}

/// # Safety
/// FMI 3.0 contract: the arrays hold `n` elements.
pub unsafe fn get_variable_dependencies<M: FmuModel>(
    instance: Fmi3Instance,
    dependent: u32,
    element_indices_of_dependent: *mut usize,
    independents: *mut u32,
    element_indices_of_independents: *mut usize,
    dependency_kinds: *mut c_int,
    n: usize,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3GetVariableDependencies", |inst| {
            let deps = match dependencies(inst, "fmi3GetVariableDependencies", dependent) {
                Ok(d) => d,
                Err(s) => return s,
            };
            if n != deps.len() {
                return inst.fail(&format!(
                    "fmi3GetVariableDependencies: nDependencies = {n}, but the variable has {}",
                    deps.len()
                ));
            }
            let (Some(ed), Some(ind), Some(ei), Some(kinds)) = (
                slice_mut(element_indices_of_dependent, n),
                slice_mut(independents, n),
                slice_mut(element_indices_of_independents, n),
                slice_mut(dependency_kinds, n),
            ) else {
                return inst.fail("fmi3GetVariableDependencies: an output array is NULL");
            };
            for k in 0..n {
                ed[k] = 0;
                ind[k] = deps[k];
                ei[k] = 0;
                kinds[k] = 5; // fmi3Dependent
            }
            Status::Ok
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: FmuModel>(
    instance: Fmi3Instance,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3DoStep", |inst| {
            if event_handling_needed.is_null()
                || terminate_simulation.is_null()
                || early_return.is_null()
                || last_successful_time.is_null()
            {
                return inst.fail(
                    "fmi3DoStep: eventHandlingNeeded, terminateSimulation, earlyReturn and \
                     lastSuccessfulTime must not be NULL",
                );
            }
            let (status, result) = inst.do_step(
                "fmi3DoStep",
                current_communication_point,
                communication_step_size,
            );
            *event_handling_needed = false;
            *early_return = false;
            *terminate_simulation = result == StepResult::Terminate;
            *last_successful_time = inst.time;
            status
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_fmu_state<M: FmuModel>(
    instance: Fmi3Instance,
    state: *mut *mut c_void,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3GetFMUState", |inst| {
            if let Err(s) = inst.require("fmi3GetFMUState", Instance::<M>::STATE_MODES) {
                return s;
            }
            if state.is_null() {
                return inst.fail("fmi3GetFMUState: FMUState is NULL");
            }
            inst.save_state(&mut *state);
            Status::Ok
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_fmu_state<M: FmuModel>(instance: Fmi3Instance, state: *mut c_void) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3SetFMUState", |inst| {
            if let Err(s) = inst.require("fmi3SetFMUState", Instance::<M>::STATE_MODES) {
                return s;
            }
            match inst.state_ref("fmi3SetFMUState", state) {
                Ok(s) => {
                    inst.restore_state(s);
                    Status::Ok
                }
                Err(s) => s,
            }
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn free_fmu_state<M: FmuModel>(
    instance: Fmi3Instance,
    state: *mut *mut c_void,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3FreeFMUState", |inst| {
            if state.is_null() {
                return inst.fail("fmi3FreeFMUState: FMUState is NULL");
            }
            inst.free_state("fmi3FreeFMUState", &mut *state)
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    instance: Fmi3Instance,
    state: *mut c_void,
    size: *mut usize,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3SerializedFMUStateSize", |inst| {
            if size.is_null() {
                return inst.fail("fmi3SerializedFMUStateSize: size is NULL");
            }
            let s = match inst.state_ref("fmi3SerializedFMUStateSize", state) {
                Ok(s) => s,
                Err(st) => return st,
            };
            match inst.serialize_state(s) {
                Ok(b) => {
                    *size = b.len();
                    Status::Ok
                }
                Err(e) => inst.fail(&format!("fmi3SerializedFMUStateSize: {e}")),
            }
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract: `bytes` holds `size` bytes.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    instance: Fmi3Instance,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3SerializeFMUState", |inst| {
            let s = match inst.state_ref("fmi3SerializeFMUState", state) {
                Ok(s) => s,
                Err(st) => return st,
            };
            let data = match inst.serialize_state(s) {
                Ok(d) => d,
                Err(e) => return inst.fail(&format!("fmi3SerializeFMUState: {e}")),
            };
            if data.len() > size {
                return inst.fail(&format!(
                    "fmi3SerializeFMUState: buffer of {size} bytes is smaller than the state ({} bytes)",
                    data.len()
                ));
            }
            let Some(out) = slice_mut(bytes, data.len()) else {
                return inst.fail("fmi3SerializeFMUState: serializedState is NULL");
            };
            out.copy_from_slice(&data);
            Status::Ok
        }) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract: `bytes` holds `size` bytes.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    instance: Fmi3Instance,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3DeserializeFMUState", |inst| {
            if state.is_null() {
                return inst.fail("fmi3DeserializeFMUState: FMUState is NULL");
            }
            let Some(data) = slice(bytes, size) else {
                return inst.fail("fmi3DeserializeFMUState: serializedState is NULL");
            };
            match inst.deserialize_state(data) {
                Ok(s) => {
                    *state = Instance::<M>::boxed_state(s);
                    Status::Ok
                }
                Err(e) => inst.fail(&format!("fmi3DeserializeFMUState: {e}")),
            }
        }) as Fmi3Status
    }
}

/// `fmi3EnterStepMode` is only legal from Event Mode, which this FMU never enters
/// (`hasEventMode="false"`).
///
/// # Safety
/// FMI 3.0 contract.
pub unsafe fn enter_step_mode<M: FmuModel>(instance: Fmi3Instance) -> Fmi3Status {
    unsafe {
        with_instance::<M>(instance, SE, "fmi3EnterStepMode", |inst| {
            let mode = inst.mode;
            inst.fail(&format!(
                "fmi3EnterStepMode is only allowed in Event Mode, which this FMU does not have \
                 (hasEventMode=\"false\"); the instance is in {} and steps without it",
                mode.name()
            ))
        }) as Fmi3Status
    }
}
