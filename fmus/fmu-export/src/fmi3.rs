//! FMI 3.0 entry points, generic over the model. Every function of `fmi3Functions.h` is
//! exported (the standard requires all of them, whatever interfaces an FMU supports); the
//! ones that belong to Model Exchange, Scheduled Execution, clocks, event mode or
//! configuration mode return `fmi3Error` with a message saying why.
//!
//! Every function here is `unsafe` because its pointer arguments come from the host; each
//! unsafe operation inside sits in its own block with the reason it is sound. The shared
//! bodies (state machine, checks, variables, FMU state) are in `instance.rs`, `access.rs`
//! and `fmu_state.rs`, common to both standards.

use crate::access::{get_strings, get_values, set_float64s, set_values};
use crate::ffi::{out, slice, slice_mut, str_arg};
use crate::fmu_state::{self, FMI3};
use crate::guard::{contain, live, with_instance};
use crate::instance::{
    Fmi3LogMessage, Instance, Logger, SetValue, Standard, Status, free_handle, new_handle,
};
use crate::model::{FmuModel, StepResult};
use crate::states::Call;
use crate::variables::{Causality, VarType};
use std::ffi::{c_char, c_int, c_void};
use std::path::PathBuf;

pub type Fmi3Instance = *mut c_void;
pub type Fmi3Status = c_int;

const SE: Standard = Standard::Fmi3;

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// Log through the host's callback before an instance exists.
///
/// # Safety
/// `cb` must be NULL or the host's logger, callable with `env`.
unsafe fn log_raw(cb: Option<Fmi3LogMessage>, env: *mut c_void, message: &str) {
    if let Some(cb) = cb {
        let msg = std::ffi::CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the host's callback (caller contract) with NUL-terminated strings that
        // outlive the call.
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

/// Run a call with no pointer arguments but the instance.
///
/// # Safety
/// `instance` is NULL or a handle from [`instantiate_co_simulation`].
unsafe fn call<M: FmuModel>(
    instance: Fmi3Instance,
    function: &'static str,
    body: impl FnOnce(&mut Instance<M>) -> Status,
) -> Fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { with_instance::<M>(instance, SE, function, body) as Fmi3Status }
}

/// # Safety
/// FMI 3.0 contract for `fmi3InstantiateCoSimulation`: strings NULL or NUL-terminated;
/// `log_message` NULL or the host's logger, callable with `instance_environment` until
/// `fmi3FreeInstance`.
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
    contain("fmi3InstantiateCoSimulation", std::ptr::null_mut(), || {
        let refuse = |message: &str| {
            // SAFETY: the host's logger and environment (caller contract).
            unsafe { log_raw(log_message, instance_environment, message) };
            std::ptr::null_mut()
        };
        // SAFETY: instanceName is NULL or a NUL-terminated string (FMI 3.0 contract).
        let name = unsafe { str_arg(instance_name) };
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            return refuse("fmi3InstantiateCoSimulation: instanceName is NULL or empty");
        };
        // SAFETY: instantiationToken is NULL or a NUL-terminated string (FMI 3.0 contract).
        let token = unsafe { str_arg(instantiation_token) };
        if token != Some(M::INSTANTIATION_TOKEN) {
            return refuse(&format!(
                "fmi3InstantiateCoSimulation: instantiationToken {:?} does not match this \
                 binary's {:?} (modelDescription.xml and binary are from different builds)",
                token.unwrap_or("<NULL>"),
                M::INSTANTIATION_TOKEN
            ));
        }
        // resourcePath may be NULL (FMI 3.0 §2.3.1): the model then has no resources.
        // SAFETY: resourcePath is NULL or a NUL-terminated string (FMI 3.0 contract).
        let resource = unsafe { str_arg(resource_path) };
        let logger = Logger::Fmi3 {
            callback: log_message,
            env: instance_environment,
        };
        let inst = Instance::<M>::new(name, logger, logging_on, resource.map(PathBuf::from));
        new_handle(SE, inst)
    })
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
    let message = format!(
        "{function}: {} offers only the Co-Simulation interface",
        M::MODEL_IDENTIFIER
    );
    // SAFETY: the host's logger and environment (caller contract).
    unsafe { log_raw(log_message, env, &message) };
    std::ptr::null_mut()
}

/// # Safety
/// `instance` as returned by [`instantiate_co_simulation`] (or NULL).
pub unsafe fn free_instance<M: FmuModel>(instance: Fmi3Instance) {
    contain("fmi3FreeInstance", (), || {
        // SAFETY: `instance` is NULL or a handle from instantiate (caller contract).
        if !unsafe { free_handle::<M>(instance, SE) } {
            // SAFETY: as above; only used to explain the refusal.
            let _ = unsafe { live::<M>(instance, SE, "fmi3FreeInstance") };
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
    let body = |inst: &mut Instance<M>| inst.fail(&format!("{function}: {reason}"));
    // SAFETY: forwarded contract.
    unsafe { call::<M>(instance, function, body) }
}

/// # Safety
/// FMI 3.0 contract: `categories` NULL or `n` strings.
pub unsafe fn set_debug_logging<M: FmuModel>(
    instance: Fmi3Instance,
    logging_on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Fmi3Status {
    const F: &str = "fmi3SetDebugLogging";
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(F, Call::SetDebugLogging) {
            return s;
        }
        // SAFETY: the host passes `n` category pointers (FMI 3.0 contract).
        let Some(cats) = (unsafe { slice(categories, n) }) else {
            return inst.fail("fmi3SetDebugLogging: categories is NULL but nCategories > 0");
        };
        let mut names = Vec::with_capacity(n);
        for &p in cats {
            // SAFETY: each category is NULL or a NUL-terminated string (FMI 3.0 contract).
            match unsafe { str_arg(p) } {
                Some(s) => names.push(s),
                None => return inst.fail("fmi3SetDebugLogging: a category is NULL"),
            }
        }
        inst.set_debug_logging(logging_on, &names)
    };
    // SAFETY: `instance` is NULL or a handle from instantiate (caller contract).
    unsafe { call::<M>(instance, F, body) }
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
    const F: &str = "fmi3EnterInitializationMode";
    let body = |inst: &mut Instance<M>| {
        inst.enter_initialization_mode(F, start_time, stop_time_defined.then_some(stop_time))
    };
    // SAFETY: `instance` is NULL or a handle from instantiate (caller contract).
    unsafe { call::<M>(instance, F, body) }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn exit_initialization_mode<M: FmuModel>(instance: Fmi3Instance) -> Fmi3Status {
    const F: &str = "fmi3ExitInitializationMode";
    let body = |inst: &mut Instance<M>| inst.exit_initialization_mode(F);
    // SAFETY: `instance` is NULL or a handle from instantiate (caller contract).
    unsafe { call::<M>(instance, F, body) }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn terminate<M: FmuModel>(instance: Fmi3Instance) -> Fmi3Status {
    const F: &str = "fmi3Terminate";
    let body = |inst: &mut Instance<M>| inst.terminate(F);
    // SAFETY: `instance` is NULL or a handle from instantiate (caller contract).
    unsafe { call::<M>(instance, F, body) }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn reset<M: FmuModel>(instance: Fmi3Instance) -> Fmi3Status {
    const F: &str = "fmi3Reset";
    let body = |inst: &mut Instance<M>| match inst.require(F, Call::Reset) {
        Ok(()) => inst.reset(),
        Err(s) => s,
    };
    // SAFETY: `instance` is NULL or a handle from instantiate (caller contract).
    unsafe { call::<M>(instance, F, body) }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `v` `nv` elements.
pub unsafe fn get_float64<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *mut f64,
    nv: usize,
) -> Fmi3Status {
    const F: &str = "fmi3GetFloat64";
    let get = |inst: &mut Instance<M>, r| inst.get_f64(F, r);
    // SAFETY: forwarded contract.
    unsafe { get_values::<M, f64>(i, SE, F, vr, nvr, v, Some(nv), get) as Fmi3Status }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `v` `nv` elements.
pub unsafe fn get_int32<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *mut i32,
    nv: usize,
) -> Fmi3Status {
    const F: &str = "fmi3GetInt32";
    let get = |inst: &mut Instance<M>, r| inst.get_i32(F, r, &[VarType::Int32]);
    // SAFETY: forwarded contract.
    unsafe { get_values::<M, i32>(i, SE, F, vr, nvr, v, Some(nv), get) as Fmi3Status }
}

/// Enumerations are read with `fmi3GetInt64` (FMI 3.0 §2.4.7.7).
///
/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `v` `nv` elements.
pub unsafe fn get_int64<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *mut i64,
    nv: usize,
) -> Fmi3Status {
    const F: &str = "fmi3GetInt64";
    let get =
        |inst: &mut Instance<M>, r| inst.get_i32(F, r, &[VarType::Enumeration]).map(i64::from);
    // SAFETY: forwarded contract.
    unsafe { get_values::<M, i64>(i, SE, F, vr, nvr, v, Some(nv), get) as Fmi3Status }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `v` `nv` elements.
pub unsafe fn get_boolean<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *mut bool,
    nv: usize,
) -> Fmi3Status {
    const F: &str = "fmi3GetBoolean";
    let get = |inst: &mut Instance<M>, r| inst.get_bool(F, r);
    // SAFETY: forwarded contract.
    unsafe { get_values::<M, bool>(i, SE, F, vr, nvr, v, Some(nv), get) as Fmi3Status }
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
    const F: &str = "fmi3GetString";
    // SAFETY: forwarded contract.
    unsafe { get_strings::<M>(instance, SE, F, vr, nvr, values, Some(n_values)) as Fmi3Status }
}

/// A getter or setter for a type this FMU has no variables of: the value reference is
/// looked up so the message says what it really is.
///
/// # Safety
/// FMI 3.0 contract: `vr` NULL or `nvr` elements.
pub unsafe fn access_absent_type<M: FmuModel>(
    instance: Fmi3Instance,
    function: &'static str,
    vr: *const u32,
    nvr: usize,
) -> Fmi3Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the host passes `nvr` value references (caller contract).
        let Some(vrs) = (unsafe { slice(vr, nvr) }) else {
            return inst.fail(&format!("{function}: valueReferences is NULL"));
        };
        match vrs.first() {
            Some(&r) => match inst.lookup(function, r, &[]) {
                Err(s) => s,
                Ok(_) => unreachable!("no type is expected"),
            },
            None => Status::Ok,
        }
    };
    // SAFETY: `instance` is NULL or a handle from instantiate (caller contract).
    unsafe { call::<M>(instance, function, body) }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `v` `nv` elements.
pub unsafe fn set_float64<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *const f64,
    nv: usize,
) -> Fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { set_float64s::<M>(i, SE, "fmi3SetFloat64", vr, nvr, v, Some(nv)) as Fmi3Status }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `v` `nv` elements.
pub unsafe fn set_int32<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *const i32,
    nv: usize,
) -> Fmi3Status {
    let conv = |x| Some(SetValue::I32(x));
    let types = &[VarType::Int32];
    // SAFETY: forwarded contract.
    unsafe {
        set_values::<M, i32>(i, SE, "fmi3SetInt32", vr, nvr, v, Some(nv), types, conv) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `v` `nv` elements.
pub unsafe fn set_int64<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *const i64,
    nv: usize,
) -> Fmi3Status {
    // Out-of-i32 values cannot be an item of our enumerations; map them to a value no
    // enumeration uses so the item check names the variable.
    let conv = |x: i64| Some(SetValue::I32(i32::try_from(x).unwrap_or(i32::MIN)));
    let types = &[VarType::Enumeration];
    // SAFETY: forwarded contract.
    unsafe {
        set_values::<M, i64>(i, SE, "fmi3SetInt64", vr, nvr, v, Some(nv), types, conv) as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `v` `nv` elements.
pub unsafe fn set_boolean<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *const bool,
    nv: usize,
) -> Fmi3Status {
    let conv = |x| Some(SetValue::Bool(x));
    let types = &[VarType::Boolean];
    // SAFETY: forwarded contract.
    unsafe {
        set_values::<M, bool>(i, SE, "fmi3SetBoolean", vr, nvr, v, Some(nv), types, conv)
            as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `v` `nv` elements, each string NULL or
/// NUL-terminated.
pub unsafe fn set_string<M: FmuModel>(
    i: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    v: *const *const c_char,
    nv: usize,
) -> Fmi3Status {
    // SAFETY: each value is NULL or a NUL-terminated string alive for the call (caller
    // contract); the setter copies it before returning.
    let conv = |p| unsafe { str_arg(p) }.map(SetValue::Str);
    let types = &[VarType::String];
    // SAFETY: forwarded contract.
    unsafe {
        set_values::<M, *const c_char>(i, SE, "fmi3SetString", vr, nvr, v, Some(nv), types, conv)
            as Fmi3Status
    }
}

/// # Safety
/// FMI 3.0 contract: `n` NULL or writable.
pub unsafe fn get_number_of_variable_dependencies<M: FmuModel>(
    instance: Fmi3Instance,
    vr: u32,
    n: *mut usize,
) -> Fmi3Status {
    const F: &str = "fmi3GetNumberOfVariableDependencies";
    let body = |inst: &mut Instance<M>| {
        // SAFETY: `n` is the host's output (caller contract).
        let Some(n) = (unsafe { out(n) }) else {
            return inst.fail("fmi3GetNumberOfVariableDependencies: nDependencies is NULL");
        };
        match dependencies(inst, F, vr) {
            Ok(d) => {
                *n = d.len();
                Status::Ok
            }
            Err(s) => s,
        }
    };
    // SAFETY: `instance` is NULL or a handle from instantiate (caller contract).
    unsafe { call::<M>(instance, F, body) }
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
/// FMI 3.0 contract: the arrays NULL or holding `n` writable elements.
pub unsafe fn get_variable_dependencies<M: FmuModel>(
    instance: Fmi3Instance,
    dependent: u32,
    element_indices_of_dependent: *mut usize,
    independents: *mut u32,
    element_indices_of_independents: *mut usize,
    dependency_kinds: *mut c_int,
    n: usize,
) -> Fmi3Status {
    const F: &str = "fmi3GetVariableDependencies";
    let body = |inst: &mut Instance<M>| {
        let deps = match dependencies(inst, F, dependent) {
            Ok(d) => d,
            Err(s) => return s,
        };
        if n != deps.len() {
            return inst.fail(&format!(
                "fmi3GetVariableDependencies: nDependencies = {n}, but the variable has {}",
                deps.len()
            ));
        }
        // SAFETY: each output array holds `n` writable elements (caller contract).
        let ed = unsafe { slice_mut(element_indices_of_dependent, n) };
        // SAFETY: as above.
        let ind = unsafe { slice_mut(independents, n) };
        // SAFETY: as above.
        let ei = unsafe { slice_mut(element_indices_of_independents, n) };
        // SAFETY: as above.
        let kinds = unsafe { slice_mut(dependency_kinds, n) };
        let (Some(ed), Some(ind), Some(ei), Some(kinds)) = (ed, ind, ei, kinds) else {
            return inst.fail("fmi3GetVariableDependencies: an output array is NULL");
        };
        for k in 0..n {
            ed[k] = 0;
            ind[k] = deps[k];
            ei[k] = 0;
            kinds[k] = 5; // fmi3Dependent
        }
        Status::Ok
    };
    // SAFETY: `instance` is NULL or a handle from instantiate (caller contract).
    unsafe { call::<M>(instance, F, body) }
}

/// # Safety
/// FMI 3.0 contract: the four outputs NULL or writable.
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
    const F: &str = "fmi3DoStep";
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the host's output flag (caller contract).
        let event = unsafe { out(event_handling_needed) };
        // SAFETY: as above.
        let terminate = unsafe { out(terminate_simulation) };
        // SAFETY: as above.
        let early = unsafe { out(early_return) };
        // SAFETY: the host's output time (caller contract).
        let last = unsafe { out(last_successful_time) };
        let (Some(event), Some(terminate), Some(early), Some(last)) =
            (event, terminate, early, last)
        else {
            return inst.fail(
                "fmi3DoStep: eventHandlingNeeded, terminateSimulation, earlyReturn and \
                 lastSuccessfulTime must not be NULL",
            );
        };
        let (status, result) =
            inst.do_step(F, current_communication_point, communication_step_size);
        *event = false;
        *early = false;
        *terminate = result == StepResult::Terminate;
        *last = inst.time;
        status
    };
    // SAFETY: `instance` is NULL or a handle from instantiate (caller contract).
    unsafe { call::<M>(instance, F, body) }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_fmu_state<M: FmuModel>(
    instance: Fmi3Instance,
    state: *mut *mut c_void,
) -> Fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::get::<M>(instance, &FMI3, state) as Fmi3Status }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_fmu_state<M: FmuModel>(instance: Fmi3Instance, state: *mut c_void) -> Fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::set::<M>(instance, &FMI3, state) as Fmi3Status }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn free_fmu_state<M: FmuModel>(
    instance: Fmi3Instance,
    state: *mut *mut c_void,
) -> Fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::free::<M>(instance, &FMI3, state) as Fmi3Status }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    instance: Fmi3Instance,
    state: *mut c_void,
    size: *mut usize,
) -> Fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::serialized_size::<M>(instance, &FMI3, state, size) as Fmi3Status }
}

/// # Safety
/// FMI 3.0 contract: `bytes` holds `size` bytes.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    instance: Fmi3Instance,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::serialize::<M>(instance, &FMI3, state, bytes, size) as Fmi3Status }
}

/// # Safety
/// FMI 3.0 contract: `bytes` holds `size` bytes.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    instance: Fmi3Instance,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { fmu_state::deserialize::<M>(instance, &FMI3, bytes, size, state) as Fmi3Status }
}

/// `fmi3EnterStepMode` is only legal from Event Mode, which this FMU never enters
/// (`hasEventMode="false"`).
///
/// # Safety
/// FMI 3.0 contract.
pub unsafe fn enter_step_mode<M: FmuModel>(instance: Fmi3Instance) -> Fmi3Status {
    let body = |inst: &mut Instance<M>| {
        let mode = inst.mode;
        inst.fail(&format!(
            "fmi3EnterStepMode is only allowed in Event Mode, which this FMU does not have \
             (hasEventMode=\"false\"); the instance is in {} and steps without it",
            mode.name()
        ))
    };
    // SAFETY: `instance` is NULL or a handle from instantiate (caller contract).
    unsafe { call::<M>(instance, "fmi3EnterStepMode", body) }
}
