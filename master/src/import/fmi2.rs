//! FMI 2.0 Co-Simulation: the C API (types declared from the standard's text) and
//! [`Fmi2Instance`].

use std::ffi::{CString, c_char, c_int, c_void};
use std::path::Path;

use super::common::{
    DISCARD, FMI2_STATE, Guard, OK, StateFns, WARNING, instantiate_strings, opt, req,
    shared_instance_methods,
};
use super::logging::{self, Fmi2LogEnv, LogContext};
use super::{Claim, ImportError};
use crate::instance::{
    CheckedVrs, CoSimInstance, FmuError, InstanceId, Resolved, SavedState, StepOutcome,
};
use crate::model_description::{
    CoSimulationCapabilities, DeclaredType, ModelDescription, ValueKind,
};

type Component = *mut c_void;
type Vr = u32; // fmi2ValueReference = unsigned int
type Status = c_int; // fmi2Status enum
type Boolean = c_int; // fmi2Boolean

const CO_SIMULATION: c_int = 1; // fmi2Type::fmi2CoSimulation
const STATUS_KIND_TERMINATED: c_int = 3; // fmi2StatusKind::fmi2Terminated

type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
struct CallbackFunctions {
    logger: Option<Logger>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    component_environment: *mut c_void,
}

type InstantiateFn = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const CallbackFunctions,
    Boolean,
    Boolean,
) -> Component;
type FreeInstanceFn = unsafe extern "C" fn(Component);
type SetDebugLoggingFn =
    unsafe extern "C" fn(Component, Boolean, usize, *const *const c_char) -> Status;
type SetupExperimentFn = unsafe extern "C" fn(Component, Boolean, f64, f64, Boolean, f64) -> Status;
type ComponentFn = unsafe extern "C" fn(Component) -> Status;
type GetFn<T> = unsafe extern "C" fn(Component, *const Vr, usize, *mut T) -> Status;
type SetFn<T> = unsafe extern "C" fn(Component, *const Vr, usize, *const T) -> Status;
type DoStepFn = unsafe extern "C" fn(Component, f64, f64, Boolean) -> Status;
type GetBooleanStatusFn = unsafe extern "C" fn(Component, c_int, *mut Boolean) -> Status;

/// The resolved functions. Only instantiate/free are required at load time; the rest are
/// `None` when the binary does not export them and fail the call that needs them.
#[derive(Clone, Copy)]
pub(super) struct Api {
    instantiate: InstantiateFn,
    free_instance: FreeInstanceFn,
    set_debug_logging: Option<SetDebugLoggingFn>,
    setup_experiment: Option<SetupExperimentFn>,
    enter_initialization_mode: Option<ComponentFn>,
    exit_initialization_mode: Option<ComponentFn>,
    terminate: Option<ComponentFn>,
    reset: Option<ComponentFn>,
    get_real: Option<GetFn<f64>>,
    get_integer: Option<GetFn<c_int>>,
    get_boolean: Option<GetFn<Boolean>>,
    get_string: Option<GetFn<*const c_char>>,
    set_real: Option<SetFn<f64>>,
    set_integer: Option<SetFn<c_int>>,
    set_boolean: Option<SetFn<Boolean>>,
    set_string: Option<SetFn<*const c_char>>,
    /// The FMU-state functions.
    state: StateFns,
    do_step: Option<DoStepFn>,
    get_boolean_status: Option<GetBooleanStatusFn>,
}

impl Api {
    pub(super) fn load(lib: &libloading::Library, path: &Path) -> Result<Api, ImportError> {
        Ok(Api {
            instantiate: req(lib, path, "fmi2Instantiate")?,
            free_instance: req(lib, path, "fmi2FreeInstance")?,
            set_debug_logging: opt(lib, "fmi2SetDebugLogging"),
            setup_experiment: opt(lib, "fmi2SetupExperiment"),
            enter_initialization_mode: opt(lib, "fmi2EnterInitializationMode"),
            exit_initialization_mode: opt(lib, "fmi2ExitInitializationMode"),
            terminate: opt(lib, "fmi2Terminate"),
            reset: opt(lib, "fmi2Reset"),
            get_real: opt(lib, "fmi2GetReal"),
            get_integer: opt(lib, "fmi2GetInteger"),
            get_boolean: opt(lib, "fmi2GetBoolean"),
            get_string: opt(lib, "fmi2GetString"),
            set_real: opt(lib, "fmi2SetReal"),
            set_integer: opt(lib, "fmi2SetInteger"),
            set_boolean: opt(lib, "fmi2SetBoolean"),
            set_string: opt(lib, "fmi2SetString"),
            state: StateFns::load(lib, FMI2_STATE),
            do_step: opt(lib, "fmi2DoStep"),
            get_boolean_status: opt(lib, "fmi2GetBooleanStatus"),
        })
    }
}

/// The heap block whose address is the FMI 2.0 `componentEnvironment`: the logger
/// environment first (the C shim reads its first field), then the callback struct the FMU
/// may keep a pointer to. Freed after `fmi2FreeInstance`.
#[repr(C)]
struct Env {
    log: Fmi2LogEnv,
    callbacks: CallbackFunctions,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialization,
    Stepping,
    Terminated,
}

const SET_REAL: &str = "fmi2SetReal";
const GET_REAL: &str = "fmi2GetReal";

/// One FMI 2.0 co-simulation instance.
pub struct Fmi2Instance {
    api: Api,
    component: Component,
    env: *mut Env,
    /// Name, Fatal latch and FMU states.
    guard: Guard,
    /// Marks the value-reference lists this instance checked ([`CheckedVrs`]).
    id: InstanceId,
    phase: Phase,
    // Strings passed to fmi2Instantiate: kept, since some FMUs keep the pointers.
    _c_strings: [CString; 3],
    ints: Vec<c_int>,
    strs: Vec<*const c_char>,
    // Last: the FMU (library) outlives everything above.
    fmu: Claim,
}

// SAFETY: FMI 2.0 lets the master call an instance from any thread as long as calls into
// one instance are never concurrent. The raw pointers are owned by this instance (the FMU
// component, its environment block, saved states) and are only used through `&mut self`,
// which guarantees exclusive access. The type is deliberately not `Sync`.
unsafe impl Send for Fmi2Instance {}

impl Fmi2Instance {
    pub(super) fn new(
        fmu: Claim,
        api: Api,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Fmi2Instance, FmuError> {
        let md = fmu.model_description();
        let token = ("guid", md.instantiation_token.as_str());
        let resources = super::file_uri(&fmu.resources_dir());
        let [c_name, c_guid, c_resources] = instantiate_strings(instance_name, token, resources)?;
        let env = Box::into_raw(Box::new(Env {
            log: Fmi2LogEnv {
                forward: logging::fmi2_forward,
                context: LogContext {
                    instance_name: instance_name.to_string(),
                    model_name: md.model_name.clone(),
                },
            },
            callbacks: CallbackFunctions {
                logger: Some(logging::exocosim_fmi2_logger),
                allocate_memory: Some(logging::exocosim_fmi2_allocate),
                free_memory: Some(logging::exocosim_fmi2_free),
                step_finished: None,
                component_environment: std::ptr::null_mut(),
            },
        }));
        // SAFETY: env was just allocated; the environment points at its own first field.
        unsafe { (*env).callbacks.component_environment = env.cast() };
        // SAFETY: env was just allocated and is freed only after fmi2FreeInstance.
        let callbacks = unsafe { &raw const (*env).callbacks };
        // SAFETY: FMI 2.0 signature; all pointers are valid NUL-terminated strings or our
        // callback block, which lives until after fmi2FreeInstance.
        let component = unsafe {
            (api.instantiate)(
                c_name.as_ptr(),
                CO_SIMULATION,
                c_guid.as_ptr(),
                c_resources.as_ptr(),
                callbacks,
                0,
                Boolean::from(logging_on),
            )
        };
        if component.is_null() {
            // SAFETY: the FMU did not keep the block (no instance exists).
            drop(unsafe { Box::from_raw(env) });
            return Err(FmuError::Status {
                instance: instance_name.to_string(),
                function: "fmi2Instantiate",
                status: "NULL (instantiation failed)",
            });
        }
        let mut inst = Fmi2Instance {
            api,
            component,
            env,
            guard: Guard::new(instance_name, "fmi2"),
            id: InstanceId::fresh(),
            phase: Phase::Instantiated,
            _c_strings: [c_name, c_guid, c_resources],
            ints: Vec::new(),
            strs: Vec::new(),
            fmu,
        };
        if logging_on && let Some(f) = inst.api.set_debug_logging {
            // nCategories = 0: all categories.
            // SAFETY: FMI 2.0 signature, valid component.
            let s = unsafe { f(inst.component, 1, 0, std::ptr::null()) };
            inst.guard.check("fmi2SetDebugLogging", s)?;
        }
        Ok(inst)
    }

    /// Calls an `fmi2…(component)` function (enter/exit initialization, terminate, reset).
    fn call_component(
        &mut self,
        f: Option<ComponentFn>,
        function: &'static str,
    ) -> Result<(), FmuError> {
        let c = self.component;
        // SAFETY: FMI 2.0 signature, valid component.
        self.guard.call(function, f, |f| unsafe { f(c) })
    }

    /// Whether the model description's Co-Simulation element declares a capability.
    fn declares(&self, flag: impl Fn(&CoSimulationCapabilities) -> bool) -> bool {
        let cs = self.fmu.model_description().co_simulation.as_ref();
        cs.is_some_and(flag)
    }
}

impl CoSimInstance for Fmi2Instance {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        let f = self
            .guard
            .prepare_values(SET_REAL, self.api.set_real, vrs.len(), values.len())?;
        self.guard
            .set_direct(SET_REAL, f, self.component, vrs, values)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        let f = self
            .guard
            .prepare_values(GET_REAL, self.api.get_real, vrs.len(), values.len())?;
        self.guard
            .get_direct(GET_REAL, f, self.component, vrs, values)
    }

    /// FMI 2.0 value references are unique per base type (a Real and an Integer may share
    /// one), so a list is checked against the variables of its kind; Integer and
    /// Enumeration variables both travel through `fmi2GetInteger`/`fmi2SetInteger`.
    fn check_vrs(&mut self, kind: ValueKind, vrs: &[u32]) -> Result<CheckedVrs, FmuError> {
        let ty = match kind {
            ValueKind::Real => DeclaredType::Real,
            ValueKind::Integer => DeclaredType::Integer,
            ValueKind::Boolean => DeclaredType::Boolean,
            // No checked accessors for the other kinds: their lists stay unchecked.
            _ => return Ok(CheckedVrs::unchecked(kind, vrs)),
        };
        if vrs.is_empty() {
            return Ok(CheckedVrs::unchecked(kind, vrs));
        }
        let md = self.fmu.model_description();
        for &vr in vrs {
            let mut same_vr = md.variables.iter().filter(|v| v.value_reference == vr);
            if !same_vr.clone().any(|v| v.declared_type.kind() == kind) {
                return Err(self.guard.other(match same_vr.next() {
                    Some(v) => format!(
                        "value-reference list: value reference {vr} is a {:?} variable, not {kind:?}",
                        v.declared_type
                    ),
                    None => format!(
                        "value-reference list: value reference {vr} is not a variable of this FMU"
                    ),
                }));
            }
        }
        Ok(CheckedVrs::checked(
            self.id,
            kind,
            vrs,
            Resolved::Uniform(ty),
        ))
    }

    fn set_real_checked(&mut self, vrs: &CheckedVrs, values: &[f64]) -> Result<(), FmuError> {
        match vrs.uniform_for(self.id, ValueKind::Real, values.len()) {
            Some(_) => {
                let f = self.guard.prepare(SET_REAL, self.api.set_real)?;
                self.guard
                    .set_direct(SET_REAL, f, self.component, vrs.vrs(), values)
            }
            None => self.set_real(vrs.vrs(), values),
        }
    }

    fn get_real_checked(&mut self, vrs: &CheckedVrs, values: &mut [f64]) -> Result<(), FmuError> {
        match vrs.uniform_for(self.id, ValueKind::Real, values.len()) {
            Some(_) => {
                let f = self.guard.prepare(GET_REAL, self.api.get_real)?;
                self.guard
                    .get_direct(GET_REAL, f, self.component, vrs.vrs(), values)
            }
            None => self.get_real(vrs.vrs(), values),
        }
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i64]) -> Result<(), FmuError> {
        const F: &str = "fmi2SetInteger";
        let f = self
            .guard
            .prepare_values(F, self.api.set_integer, vrs.len(), values.len())?;
        let (values, c_type) = ((values, &mut self.ints), "fmi2Integer (32 bits)");
        self.guard
            .set_converted(F, f, self.component, vrs, values, c_type, |v| {
                c_int::try_from(v).ok()
            })
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i64]) -> Result<(), FmuError> {
        const F: &str = "fmi2GetInteger";
        let f = self
            .guard
            .prepare_values(F, self.api.get_integer, vrs.len(), values.len())?;
        let out = (values, &mut self.ints);
        self.guard
            .get_converted(F, f, self.component, vrs, out, i64::from)
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        const F: &str = "fmi2SetBoolean";
        let f = self
            .guard
            .prepare_values(F, self.api.set_boolean, vrs.len(), values.len())?;
        let (values, c_type) = ((values, &mut self.ints), "fmi2Boolean");
        self.guard
            .set_converted(F, f, self.component, vrs, values, c_type, |b| {
                Some(Boolean::from(b))
            })
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        const F: &str = "fmi2GetBoolean";
        let f = self
            .guard
            .prepare_values(F, self.api.get_boolean, vrs.len(), values.len())?;
        let out = (values, &mut self.ints);
        self.guard
            .get_converted(F, f, self.component, vrs, out, |b: Boolean| b != 0)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), FmuError> {
        const F: &str = "fmi2SetString";
        let f = self
            .guard
            .prepare_values(F, self.api.set_string, vrs.len(), values.len())?;
        self.guard.set_strings(F, f, self.component, vrs, values)
    }

    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        const F: &str = "fmi2GetString";
        let f = self
            .guard
            .prepare_values(F, self.api.get_string, vrs.len(), values.len())?;
        let out = (values, &mut self.strs);
        self.guard.get_strings(F, f, self.component, vrs, out)
    }

    fn enter_initialization_mode(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), FmuError> {
        let c = self.component;
        self.guard
            .call("fmi2SetupExperiment", self.api.setup_experiment, |f| {
                // SAFETY: FMI 2.0 signature, valid component.
                unsafe {
                    f(
                        c,
                        Boolean::from(tolerance.is_some()),
                        tolerance.unwrap_or(0.0),
                        start_time,
                        Boolean::from(stop_time.is_some()),
                        stop_time.unwrap_or(0.0),
                    )
                }
            })?;
        self.call_component(
            self.api.enter_initialization_mode,
            "fmi2EnterInitializationMode",
        )?;
        self.phase = Phase::Initialization;
        Ok(())
    }

    fn do_step(&mut self, current_time: f64, step_size: f64) -> Result<StepOutcome, FmuError> {
        const F: &str = "fmi2DoStep";
        let f = self.guard.prepare(F, self.api.do_step)?;
        // noSetFMUStatePriorToCurrentPoint = false: the master may restore earlier states.
        // SAFETY: FMI 2.0 signature, valid component.
        let s = unsafe { f(self.component, current_time, step_size, 0) };
        if s == DISCARD {
            // fmi2Discard: either the step was rejected, or the FMU wants to stop
            // (fmi2GetBooleanStatus(fmi2Terminated) tells which).
            if let Some(g) = self.api.get_boolean_status {
                let mut terminated: Boolean = 0;
                // SAFETY: FMI 2.0 signature, valid out pointer.
                let s2 = unsafe { g(self.component, STATUS_KIND_TERMINATED, &mut terminated) };
                if (s2 == OK || s2 == WARNING) && terminated != 0 {
                    return Ok(StepOutcome::Terminate);
                }
            }
            return Ok(StepOutcome::Discarded);
        }
        self.guard.check(F, s)?;
        Ok(StepOutcome::Completed)
    }

    shared_instance_methods!(
        component,
        call_component,
        "fmi2ExitInitializationMode",
        "fmi2Terminate",
        "fmi2Reset"
    );
}

impl Drop for Fmi2Instance {
    fn drop(&mut self) {
        if !self.guard.fatal {
            // Terminate only an instance that may take it: not after an Error status.
            if matches!(self.phase, Phase::Initialization | Phase::Stepping)
                && !self.guard.errored
                && let Err(e) = self.terminate()
            {
                tracing::warn!(instance = %self.guard.name, "while dropping the instance: {e}");
            }
            self.guard.free_all_states(&self.api.state, self.component);
            // SAFETY: valid component, freed exactly once; no call into it follows.
            unsafe { (self.api.free_instance)(self.component) };
            // SAFETY: allocated in `new`; the FMU instance that used it is gone.
            drop(unsafe { Box::from_raw(self.env) });
        } else {
            // After fmi2Fatal the FMU may not be called, so the instance cannot be freed;
            // the environment block is leaked with it, since the FMU may still hold it.
            tracing::error!(instance = %self.guard.name, "FMU reported fmi2Fatal: instance leaked");
        }
    }
}
