//! The version-neutral core of an FMU instance: mode (state machine), variable access with
//! checks, stepping, FMU state, and logging. `fmi2.rs` and `fmi3.rs` translate the C calls
//! of each standard onto these methods.

use crate::model::{Context, FmuModel, LogCategory, ModelError, StepResult};
use crate::states::{Call, allowed_mask, allowed_modes};
use crate::variables::{Access, Causality, Initial, VarType, Variability, Variable};
use serde::{Deserialize, Serialize};
use std::ffi::{CString, c_char, c_int, c_void};
use std::path::PathBuf;

/// FMI status codes; FMI 2.0 and FMI 3.0 use the same numbering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(i32)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "OK",
            Status::Warning => "Warning",
            Status::Discard => "Discard",
            Status::Error => "Error",
            Status::Fatal => "Fatal",
        }
    }
}

/// The instance's place in the FMI state machine. FMI 2.0's `stepComplete` and FMI 3.0's
/// Step Mode are [`Mode::StepMode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    Instantiated,
    InitializationMode,
    StepMode,
    /// FMI 2.0 `stepFailed`: the last `doStep` returned Discard.
    StepFailed,
    Terminated,
    Error,
}

impl Mode {
    /// This mode's bit in a set of modes ([`crate::states::allowed_mask`]).
    #[inline]
    pub(crate) const fn bit(self) -> u8 {
        1 << self as u8
    }

    pub fn name(self) -> &'static str {
        match self {
            Mode::Instantiated => "Instantiated",
            Mode::InitializationMode => "InitializationMode",
            Mode::StepMode => "StepMode",
            Mode::StepFailed => "StepFailed",
            Mode::Terminated => "Terminated",
            Mode::Error => "Error",
        }
    }
}

/// FMI 2.0 logger: variadic in C, with `message` a printf format. We pass the formatted
/// message with every `%` doubled as the format and no further arguments, so a host that
/// formats (C importers) prints the text exactly and a host that does not (fmpy) prints it
/// unchanged unless it contained `%`.
pub type Fmi2Logger = unsafe extern "C" fn(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
    ...
);

/// FMI 3.0 `fmi3LogMessageCallback`.
pub type Fmi3LogMessage = unsafe extern "C" fn(
    env: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
);

/// The host's logging callback, per standard.
pub(crate) enum Logger {
    Fmi2 {
        callback: Option<Fmi2Logger>,
        env: *mut c_void,
    },
    Fmi3 {
        callback: Option<Fmi3LogMessage>,
        env: *mut c_void,
    },
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).unwrap_or_default()
}

/// Value reference reserved for the independent variable `time`.
pub const TIME_VR: u32 = 0;

/// A Float64 variable's accessor in the variable table.
type Float64Getter<M> = fn(&M) -> f64;

/// What the per-step Float64 calls need about one value reference, resolved once at
/// instantiation: a `GetFloat64` of an output is then one indexed load and the getter, a
/// `SetFloat64` of an input one indexed load, one interval test and the setter, with no
/// walk through the variable table (a `LazyLock` in most models), its type, causality,
/// variability and `initial`. Whatever this fast path does not accept (time, parameters,
/// unknown references, NaN, ±inf, out-of-range values) goes to the full lookup, which
/// decides it exactly as before and writes the error naming the variable.
struct Float64Slot<M> {
    /// The getter of a Float64 variable; `None` for time, other types and unused numbers.
    get: Option<Float64Getter<M>>,
    /// The setter of a Float64 *input* that has one: inputs may be set in every state
    /// `SetFloat64` is allowed in, and need no `validate` after a set. `None` for
    /// everything else (parameters are checked by the full path).
    set_input: Option<fn(&mut M, f64)>,
    /// The closed interval an input accepts: its declared range clipped to the finite
    /// numbers, so `lo <= x && x <= hi` refuses NaN, ±inf and out-of-range values at once.
    lo: f64,
    hi: f64,
}

impl<M: FmuModel> Float64Slot<M> {
    const NONE: Self = Float64Slot {
        get: None,
        set_input: None,
        lo: 0.0,
        hi: -1.0,
    };

    fn of(v: &Variable<M>) -> Self {
        let Access::Float64 { get, set } = v.access else {
            return Self::NONE;
        };
        let input = v.causality == Causality::Input && v.variability != Variability::Constant;
        Float64Slot {
            get: Some(get),
            set_input: set.filter(|_| input),
            // `f64::max`/`min` ignore a NaN bound; the full path then decides alone.
            lo: v.min.unwrap_or(f64::MIN).max(f64::MIN),
            hi: v.max.unwrap_or(f64::MAX).min(f64::MAX),
        }
    }
}

pub(crate) struct Instance<M: FmuModel> {
    pub model: M,
    pub mode: Mode,
    pub time: f64,
    pub stop_time: Option<f64>,
    /// An input or parameter changed since the outputs were last computed.
    pub dirty: bool,
    pub logger: Logger,
    /// Per-category switch (`SetDebugLogging`); errors are delivered regardless.
    pub categories: [bool; LogCategory::ALL.len()],
    pub instance_name: String,
    instance_name_c: CString,
    pub resource_dir: Option<PathBuf>,
    messages: Vec<(LogCategory, String)>,
    /// Keeps the strings handed out by GetString alive until the next call.
    pub string_buffer: Vec<CString>,
    /// Variable-table index by value reference (`u32::MAX` where unused).
    index: Vec<u32>,
    /// The Float64 fast path by value reference (see [`Float64Slot`]).
    f64_slots: Vec<Float64Slot<M>>,
    /// Getter of every Float64 output, in table order: what the finiteness check after
    /// every step reads, without walking the whole variable table each time.
    output_getters: Vec<Float64Getter<M>>,
    /// The names of `output_getters`, read only to report a non-finite output.
    output_names: Vec<&'static str>,
    /// The model asked to end the simulation (FMI 2.0 `fmi2Terminated` status).
    pub terminate_requested: bool,
}

/// How a set call's value is checked and written.
pub(crate) enum SetValue<'a> {
    F64(f64),
    I32(i32),
    Bool(bool),
    Str(&'a str),
}

impl<M: FmuModel> Instance<M> {
    pub fn new(
        instance_name: &str,
        logger: Logger,
        logging_on: bool,
        resource_dir: Option<PathBuf>,
    ) -> Self {
        let vars = M::variables();
        let max_vr = vars.iter().map(|v| v.vr).max().unwrap_or(0) as usize;
        let mut index = vec![u32::MAX; max_vr + 1];
        for (i, v) in vars.iter().enumerate() {
            index[v.vr as usize] = i as u32;
        }
        let mut f64_slots: Vec<_> = (0..=max_vr).map(|_| Float64Slot::NONE).collect();
        for v in vars {
            // Time (value reference 0) is the instance's, not the model's: full path.
            if v.vr != TIME_VR {
                f64_slots[v.vr as usize] = Float64Slot::of(v);
            }
        }
        let (output_names, output_getters) = vars
            .iter()
            .filter_map(|v| match v.access {
                Access::Float64 { get, .. } if v.causality == Causality::Output => {
                    Some((v.name, get))
                }
                _ => None,
            })
            .unzip();
        Instance {
            model: M::new(),
            mode: Mode::Instantiated,
            time: 0.0,
            stop_time: None,
            dirty: true,
            logger,
            // `loggingOn` at instantiation enables every category but the per-call trace,
            // which a host asks for explicitly.
            categories: LogCategory::ALL.map(|c| logging_on && c != LogCategory::Calls),
            instance_name: instance_name.to_owned(),
            instance_name_c: c_string(instance_name),
            resource_dir,
            messages: Vec::new(),
            string_buffer: Vec::new(),
            index,
            f64_slots,
            output_getters,
            output_names,
            terminate_requested: false,
        }
    }

    // ---------------------------------------------------------------- logging

    /// Send a message to the host. Errors and fatal messages always go out; everything
    /// else only with logging on and its category enabled (`SetDebugLogging`).
    pub fn log(&self, status: Status, category: LogCategory, message: &str) {
        let always = status >= Status::Error;
        if !always && !self.categories[category.index()] {
            return;
        }
        let cat = c_string(category.name());
        let msg = match self.logger {
            Logger::Fmi2 { .. } => c_string(&message.replace('%', "%%")),
            Logger::Fmi3 { .. } => c_string(message),
        };
        match self.logger {
            Logger::Fmi2 {
                callback: Some(cb),
                env,
            } => {
                // SAFETY: the host's callback and environment, given at instantiation and
                // valid until FreeInstance (FMI 2.0 §2.1.5); the strings outlive the call
                // and the message is a format without conversions (`%` doubled).
                unsafe {
                    cb(
                        env,
                        self.instance_name_c.as_ptr(),
                        status as c_int,
                        cat.as_ptr(),
                        msg.as_ptr(),
                    )
                }
            }
            Logger::Fmi3 {
                callback: Some(cb),
                env,
            } => {
                // SAFETY: the host's callback and environment, given at instantiation and
                // valid until FreeInstance (FMI 3.0 §2.3.1); the strings outlive the call.
                unsafe { cb(env, status as c_int, cat.as_ptr(), msg.as_ptr()) }
            }
            _ => {}
        }
    }

    /// Log an error, enter the Error state, return `Status::Error`.
    pub fn fail(&mut self, message: &str) -> Status {
        self.log(Status::Error, LogCategory::Error, message);
        self.mode = Mode::Error;
        Status::Error
    }

    /// Log the call (category `logCalls`). Every call pays the switch test; only a host
    /// that asked for the trace pays for the message.
    #[inline]
    pub fn trace(&self, message: impl FnOnce() -> String) {
        if self.categories[LogCategory::Calls.index()] {
            self.trace_message(&message());
        }
    }

    #[cold]
    #[inline(never)]
    fn trace_message(&self, message: &str) {
        self.log(Status::Ok, LogCategory::Calls, message);
    }

    /// Deliver what the model logged; Warning if it warned. Nearly every call has nothing
    /// queued, and then costs one length test.
    #[inline]
    fn flush_messages(&mut self) -> Status {
        if self.messages.is_empty() {
            return Status::Ok;
        }
        self.deliver_messages()
    }

    #[cold]
    #[inline(never)]
    fn deliver_messages(&mut self) -> Status {
        let messages = std::mem::take(&mut self.messages);
        let mut status = Status::Ok;
        for (cat, msg) in &messages {
            let s = if *cat == LogCategory::Warning {
                status = Status::Warning;
                Status::Warning
            } else {
                Status::Ok
            };
            self.log(s, *cat, msg);
        }
        self.messages = messages;
        self.messages.clear();
        status
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status {
        if categories.is_empty() {
            self.categories = [on; LogCategory::ALL.len()];
            return Status::Ok;
        }
        for name in categories {
            match LogCategory::from_name(name) {
                Some(c) => self.categories[c.index()] = on,
                None => {
                    let known: Vec<_> = LogCategory::ALL.iter().map(|c| c.name()).collect();
                    return self.fail(&format!(
                        "SetDebugLogging: unknown log category `{name}` (known: {})",
                        known.join(", ")
                    ));
                }
            }
        }
        Status::Ok
    }

    // ---------------------------------------------------------------- state machine

    /// Check the call is legal in the current mode (the one table, [`crate::states`]);
    /// otherwise log why and enter Error.
    #[inline]
    pub fn require(&mut self, function: &str, call: Call) -> Result<(), Status> {
        // `call` is a constant at every call site, so the mask folds to one bit test.
        if allowed_mask(call) & self.mode.bit() != 0 {
            return Ok(());
        }
        Err(self.refuse(function, call))
    }

    /// The error of [`Instance::require`], out of the hot path.
    #[cold]
    #[inline(never)]
    fn refuse(&mut self, function: &str, call: Call) -> Status {
        let allowed = allowed_modes(call);
        let names: Vec<_> = allowed.iter().map(|m| m.name()).collect();
        let msg = format!(
            "{function} is not allowed in state {} (allowed in: {})",
            self.mode.name(),
            names.join(", ")
        );
        self.fail(&msg)
    }

    fn context_parts(&mut self) -> (&mut M, Context<'_>) {
        (
            &mut self.model,
            Context {
                messages: &mut self.messages,
                resource_dir: self.resource_dir.as_deref(),
                instance_name: &self.instance_name,
            },
        )
    }

    pub fn enter_initialization_mode(
        &mut self,
        function: &str,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        if let Err(s) = self.require(function, Call::EnterInitializationMode) {
            return s;
        }
        if !start_time.is_finite() {
            return self.fail(&format!(
                "{function}: startTime = {start_time} is not finite"
            ));
        }
        if let Some(stop) = stop_time
            && (stop.is_nan() || stop < start_time)
        {
            return self.fail(&format!(
                "{function}: stopTime = {stop} is before startTime = {start_time}"
            ));
        }
        self.time = start_time;
        self.stop_time = stop_time;
        self.mode = Mode::InitializationMode;
        self.dirty = true;
        Status::Ok
    }

    pub fn exit_initialization_mode(&mut self, function: &str) -> Status {
        if let Err(s) = self.require(function, Call::ExitInitializationMode) {
            return s;
        }
        if let Err(msg) = check_parameter_ranges(&self.model) {
            return self.fail(&format!("{function}: {msg}"));
        }
        if let Err(e) = self.model.validate() {
            return self.fail(&format!("{function}: {e}"));
        }
        let (model, mut ctx) = self.context_parts();
        let result = model.initialize(&mut ctx);
        let status = self.flush_messages();
        if let Err(e) = result {
            return self.fail(&format!("{function}: {e}"));
        }
        self.model.update_outputs();
        self.dirty = false;
        self.mode = Mode::StepMode;
        status
    }

    pub fn do_step(&mut self, function: &str, t: f64, h: f64) -> (Status, StepResult) {
        if let Err(s) = self.require(function, Call::DoStep) {
            return (s, StepResult::Discard);
        }
        // One comparison pair refuses NaN, zero, negative and infinite steps.
        if !(h > 0.0 && h <= f64::MAX) {
            return (
                self.fail(&format!(
                    "{function}: communicationStepSize = {h} must be positive and finite"
                )),
                StepResult::Discard,
            );
        }
        let tolerance = 1e-9 * self.time.abs().max(1.0);
        if !t.is_finite() || (t - self.time).abs() > tolerance {
            return (
                self.fail(&format!(
                    "{function}: currentCommunicationPoint = {t} does not match the FMU's time {}",
                    self.time
                )),
                StepResult::Discard,
            );
        }
        let (model, mut ctx) = self.context_parts();
        let result = model.do_step(&mut ctx, t, h);
        let status = self.flush_messages();
        let result = match result {
            Ok(r @ (StepResult::Complete | StepResult::Terminate)) => {
                self.check_outputs(t + h).map(|()| r)
            }
            other => other,
        };
        match result {
            Ok(StepResult::Complete) => {
                self.time = t + h;
                // check_outputs just brought the outputs up to date.
                self.dirty = false;
                (status, StepResult::Complete)
            }
            Ok(StepResult::Terminate) => {
                self.time = t + h;
                self.dirty = false;
                self.terminate_requested = true;
                self.log(
                    Status::Ok,
                    LogCategory::Events,
                    "the model requests the simulation to terminate",
                );
                (status, StepResult::Terminate)
            }
            Ok(StepResult::Discard) => {
                self.log(
                    Status::Discard,
                    LogCategory::Discard,
                    &format!("{function}: step from t = {t} with h = {h} discarded"),
                );
                (Status::Discard, StepResult::Discard)
            }
            Err(e) => (self.fail(&format!("{function}: {e}")), StepResult::Discard),
        }
    }

    /// Bring the outputs up to date after a step and refuse to hand out a non-finite one:
    /// a NaN or an overflow is a model failure the host must hear about (as Error, naming
    /// the variable), not a number to pass on.
    ///
    /// The refresh is skipped for a model whose `do_step` leaves its outputs current
    /// ([`FmuModel::STEP_UPDATES_OUTPUTS`]); the check always runs. It reads every output
    /// without branching on each (all are finite on every step but the last of a failing
    /// run) and looks for the culprit only when one is not.
    #[inline]
    fn check_outputs(&mut self, end_time: f64) -> Result<(), ModelError> {
        if !M::STEP_UPDATES_OUTPUTS {
            self.model.update_outputs();
        }
        let model = &self.model;
        let all_finite = self
            .output_getters
            .iter()
            .fold(true, |ok, get| ok & get(model).is_finite());
        if all_finite {
            Ok(())
        } else {
            Err(self.non_finite_output(end_time))
        }
    }

    /// The error of [`Instance::check_outputs`]: the first output that is not finite.
    #[cold]
    #[inline(never)]
    fn non_finite_output(&self, end_time: f64) -> ModelError {
        let model = &self.model;
        let (name, x) = self
            .output_names
            .iter()
            .zip(&self.output_getters)
            .map(|(&name, get)| (name, get(model)))
            .find(|(_, x)| !x.is_finite())
            .unwrap_or(("<none>", f64::NAN));
        ModelError::Failed(format!(
            "output `{name}` = {x} is not finite after the step to t = {end_time}; the inputs or \
             parameters drive the model outside the range its numbers can represent"
        ))
    }

    pub fn terminate(&mut self, function: &str) -> Status {
        if let Err(s) = self.require(function, Call::Terminate) {
            return s;
        }
        self.mode = Mode::Terminated;
        Status::Ok
    }

    /// Back to the state right after instantiation, with every start value restored.
    pub fn reset(&mut self) -> Status {
        self.model = M::new();
        self.mode = Mode::Instantiated;
        self.time = 0.0;
        self.stop_time = None;
        self.dirty = true;
        self.terminate_requested = false;
        Status::Ok
    }

    // ---------------------------------------------------------------- variables

    #[inline]
    pub fn variable(&self, vr: u32) -> Option<&'static Variable<M>> {
        let i = *self.index.get(vr as usize)?;
        M::variables().get(i as usize)
    }

    /// Prepare a get call: check the mode and bring the outputs up to date.
    #[inline]
    pub fn begin_get(&mut self, function: &str) -> Result<(), Status> {
        self.require(function, Call::GetVariable)?;
        if self.dirty && self.mode != Mode::Error {
            self.model.update_outputs();
            self.dirty = false;
        }
        Ok(())
    }

    /// Look up `vr` as a variable of one of the `expected` types.
    #[inline]
    pub fn lookup(
        &mut self,
        function: &str,
        vr: u32,
        expected: &[VarType],
    ) -> Result<&'static Variable<M>, Status> {
        match self.variable(vr) {
            Some(v) if expected.contains(&v.var_type()) => Ok(v),
            found => Err(self.lookup_failed(function, vr, found)),
        }
    }

    /// The error of [`Instance::lookup`], out of the hot path.
    #[cold]
    #[inline(never)]
    fn lookup_failed(
        &mut self,
        function: &str,
        vr: u32,
        found: Option<&'static Variable<M>>,
    ) -> Status {
        match found {
            Some(v) => self.fail(&format!(
                "{function}: value reference {vr} is `{}`, a {:?} variable",
                v.name,
                v.var_type()
            )),
            None => self.fail(&format!(
                "{function}: unknown value reference {vr} for {}",
                M::MODEL_IDENTIFIER
            )),
        }
    }

    /// One Float64 value: the slot's getter, or the full path (time, errors).
    #[inline]
    pub fn get_f64(&mut self, function: &str, vr: u32) -> Result<f64, Status> {
        if let Some(get) = self.f64_slots.get(vr as usize).and_then(|s| s.get) {
            return Ok(get(&self.model));
        }
        self.get_f64_by_lookup(function, vr)
    }

    #[inline(never)]
    fn get_f64_by_lookup(&mut self, function: &str, vr: u32) -> Result<f64, Status> {
        if vr == TIME_VR {
            return Ok(self.time);
        }
        let v = self.lookup(function, vr, &[VarType::Float64])?;
        match v.access {
            Access::Float64 { get, .. } => Ok(get(&self.model)),
            _ => unreachable!("lookup checked the type"),
        }
    }

    #[inline]
    pub fn get_i32(&mut self, function: &str, vr: u32, types: &[VarType]) -> Result<i32, Status> {
        let v = self.lookup(function, vr, types)?;
        match v.access {
            Access::Int32 { get, .. } | Access::Enumeration { get, .. } => Ok(get(&self.model)),
            _ => unreachable!("lookup checked the type"),
        }
    }

    #[inline]
    pub fn get_bool(&mut self, function: &str, vr: u32) -> Result<bool, Status> {
        let v = self.lookup(function, vr, &[VarType::Boolean])?;
        match v.access {
            Access::Boolean { get, .. } => Ok(get(&self.model)),
            _ => unreachable!("lookup checked the type"),
        }
    }

    pub fn get_str(&mut self, function: &str, vr: u32) -> Result<CString, Status> {
        let v = self.lookup(function, vr, &[VarType::String])?;
        match v.access {
            Access::String { get, .. } => Ok(c_string(get(&self.model))),
            _ => unreachable!("lookup checked the type"),
        }
    }

    /// Whether a variable may be set in the current mode (FMI 2.0 §4.2.4 / FMI 3.0 §4.1).
    fn settable_now(&self, v: &Variable<M>) -> bool {
        if v.variability == Variability::Constant || !v.is_settable() {
            return false;
        }
        let exact_or_approx = matches!(
            v.effective_initial(),
            Some(Initial::Exact) | Some(Initial::Approx)
        );
        match self.mode {
            Mode::Instantiated | Mode::InitializationMode => {
                exact_or_approx || v.causality == Causality::Input
            }
            Mode::StepMode => {
                v.causality == Causality::Input
                    || (v.causality == Causality::Parameter
                        && v.variability == Variability::Tunable)
            }
            _ => false,
        }
    }

    /// Write one Float64 value. An input inside its declared range takes the slot's setter
    /// directly (it is settable in every state `SetFloat64` is allowed in, which the caller
    /// has checked); anything else goes through [`Instance::set_value`], which accepts or
    /// refuses it with every check and message of the full path.
    #[inline]
    pub fn set_f64(&mut self, function: &str, vr: u32, x: f64) -> Result<(), Status> {
        if let Some(slot) = self.f64_slots.get(vr as usize)
            && let Some(set) = slot.set_input
            && slot.lo <= x
            && x <= slot.hi
        {
            set(&mut self.model, x);
            self.dirty = true;
            return Ok(());
        }
        self.set_value(function, vr, &[VarType::Float64], SetValue::F64(x))
    }

    /// Write one value, with every check the standard and the model ask for.
    #[inline(never)]
    pub fn set_value(
        &mut self,
        function: &str,
        vr: u32,
        expected: &[VarType],
        value: SetValue,
    ) -> Result<(), Status> {
        if vr == TIME_VR {
            return Err(self.fail(&format!(
                "{function}: `time` (value reference 0) is the independent variable and cannot be set"
            )));
        }
        let v = self.lookup(function, vr, expected)?;
        if !self.settable_now(v) {
            return Err(self.fail(&format!(
                "{function}: `{}` ({} {}) cannot be set in state {}",
                v.name,
                v.causality.as_str(),
                v.variability.as_str(),
                self.mode.name()
            )));
        }
        match (&v.access, value) {
            (Access::Float64 { set: Some(set), .. }, SetValue::F64(x)) => {
                if !x.is_finite() {
                    return Err(self.fail(&format!(
                        "{function}: `{}` set to {x}; values must be finite",
                        v.name
                    )));
                }
                if v.causality == Causality::Input
                    && let Err(msg) = check_range(v, x)
                {
                    return Err(self.fail(&format!("{function}: {msg}")));
                }
                set(&mut self.model, x);
            }
            (Access::Int32 { set: Some(set), .. }, SetValue::I32(x)) => set(&mut self.model, x),
            (
                Access::Enumeration {
                    ty, set: Some(set), ..
                },
                SetValue::I32(x),
            ) => {
                if !ty.contains(x) {
                    let msg = enum_error(v, ty, x);
                    return Err(self.fail(&format!("{function}: {msg}")));
                }
                set(&mut self.model, x)
            }
            (Access::Boolean { set: Some(set), .. }, SetValue::Bool(x)) => set(&mut self.model, x),
            (Access::String { set: Some(set), .. }, SetValue::Str(x)) => set(&mut self.model, x),
            _ => {
                return Err(self.fail(&format!(
                    "{function}: `{}` has no setter of this type",
                    v.name
                )));
            }
        }
        self.dirty = true;
        // A tunable parameter changed during the run: check it now, not at the next init.
        if self.mode == Mode::StepMode && v.causality == Causality::Parameter {
            if let Access::Float64 { get, .. } = v.access
                && let Err(msg) = check_range(v, get(&self.model))
            {
                return Err(self.fail(&format!("{function}: {msg}")));
            }
            if let Err(e) = self.model.validate() {
                return Err(self.fail(&format!("{function}: {e}")));
            }
        }
        Ok(())
    }
}

/// Declared min/max of every Float64 parameter and the items of every enumeration
/// parameter, checked at the end of initialization and on a deserialized state (inputs
/// are checked when they are set).
fn check_parameter_ranges<M: FmuModel>(model: &M) -> Result<(), String> {
    for v in M::variables() {
        if v.causality != Causality::Parameter {
            continue;
        }
        if let Access::Float64 { get, .. } = v.access {
            check_range(v, get(model))?;
        }
        if let Access::Enumeration { ty, get, .. } = v.access {
            let value = get(model);
            if !ty.contains(value) {
                return Err(enum_error(v, ty, value));
            }
        }
    }
    Ok(())
}

/// What a deserialized state must satisfy before it may be restored: everything
/// `ExitInitializationMode` checks on parameters (for a state saved after initialization),
/// declared input ranges, finite values, and the model's own [`FmuModel::validate_state`].
fn check_restored_state<M: FmuModel>(s: &SavedState<M>) -> Result<(), String> {
    if !s.time.is_finite() {
        return Err(format!("time = {} is not finite", s.time));
    }
    let initialized = matches!(s.mode, Mode::StepMode | Mode::StepFailed | Mode::Terminated);
    if initialized {
        check_parameter_ranges(&s.model)?;
        s.model.validate().map_err(|e| e.to_string())?;
    }
    if s.mode != Mode::Error {
        for v in M::variables() {
            if let Access::Float64 { get, .. } = v.access {
                let x = get(&s.model);
                if !x.is_finite() {
                    return Err(format!("`{}` = {x} is not finite", v.name));
                }
                if v.causality == Causality::Input {
                    check_range(v, x)?;
                }
            }
        }
    }
    if initialized {
        s.model.validate_state().map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn check_range<M>(v: &Variable<M>, x: f64) -> Result<(), String> {
    if !x.is_finite() {
        return Err(format!("`{}` = {x} must be finite", v.name));
    }
    let below = v.min.is_some_and(|m| x < m);
    let above = v.max.is_some_and(|m| x > m);
    if below || above {
        let lo = v.min.map_or("-inf".to_owned(), |m| m.to_string());
        let hi = v.max.map_or("+inf".to_owned(), |m| m.to_string());
        let unit = v.unit.unwrap_or("");
        return Err(format!(
            "`{}` = {x} {unit} is outside its allowed range [{lo}, {hi}] {unit}",
            v.name
        ));
    }
    Ok(())
}

fn enum_error<M>(v: &Variable<M>, ty: &crate::variables::EnumType, value: i32) -> String {
    let items: Vec<_> = ty
        .items
        .iter()
        .map(|(n, val, _)| format!("{val} = {n}"))
        .collect();
    format!(
        "`{}` = {value} is not a {} (allowed: {})",
        v.name,
        ty.name,
        items.join(", ")
    )
}

// -------------------------------------------------------------------- handles and states

const LIVE_FMI2: u64 = 0x4558_4F43_4F53_4932; // "EXOCOSI2"
const LIVE_FMI3: u64 = 0x4558_4F43_4F53_4933; // "EXOCOSI3"
const FREED: u64 = 0x4652_4545_4445_4421; // "FREEDED!"

/// Which standard a handle was created for; a handle from one is rejected by the other.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Standard {
    Fmi2,
    Fmi3,
}

impl Standard {
    fn magic(self) -> u64 {
        match self {
            Standard::Fmi2 => LIVE_FMI2,
            Standard::Fmi3 => LIVE_FMI3,
        }
    }
}

/// What the host holds as `fmi2Component` / `fmi3Instance`.
///
/// The handle itself is never deallocated: `FreeInstance` drops the instance inside and
/// marks the handle freed, so a second `FreeInstance` or any later call on the same pointer
/// finds the mark and is refused instead of touching freed memory. The cost is 16 bytes
/// per instance ever created.
#[repr(C)]
pub(crate) struct Handle<M: FmuModel> {
    magic: u64,
    instance: Option<Box<Instance<M>>>,
}

pub(crate) fn new_handle<M: FmuModel>(standard: Standard, instance: Instance<M>) -> *mut c_void {
    Box::into_raw(Box::new(Handle {
        magic: standard.magic(),
        instance: Some(Box::new(instance)),
    }))
    .cast()
}

/// Why a pointer was refused.
pub(crate) enum BadHandle {
    Null,
    Freed,
    Foreign,
}

/// Resolve a host pointer to its live instance.
///
/// # Safety
/// `ptr` must be NULL or a pointer returned by this crate's instantiate functions (freed
/// or not); anything else is outside the standard's contract.
pub(crate) unsafe fn instance_mut<'a, M: FmuModel>(
    ptr: *mut c_void,
    standard: Standard,
) -> Result<&'a mut Instance<M>, BadHandle> {
    if ptr.is_null() {
        return Err(BadHandle::Null);
    }
    // SAFETY: by the caller's contract ptr points at a (possibly freed) Handle<M>, whose
    // memory is never released.
    let handle = unsafe { &mut *ptr.cast::<Handle<M>>() };
    // A live handle of this standard is one compare; telling a freed from a foreign one
    // is the error path's job.
    if handle.magic != standard.magic() {
        return Err(if handle.magic == FREED {
            BadHandle::Freed
        } else {
            BadHandle::Foreign
        });
    }
    handle.instance.as_deref_mut().ok_or(BadHandle::Freed)
}

/// Drop the instance behind `ptr` and mark the handle freed. Returns false when it was
/// NULL, already freed or not ours.
///
/// # Safety
/// As [`instance_mut`].
pub(crate) unsafe fn free_handle<M: FmuModel>(ptr: *mut c_void, standard: Standard) -> bool {
    // SAFETY: forwarded contract.
    if unsafe { instance_mut::<M>(ptr, standard) }.is_err() {
        return false;
    }
    // SAFETY: instance_mut just validated ptr as a live Handle<M>.
    let handle = unsafe { &mut *ptr.cast::<Handle<M>>() };
    handle.instance = None;
    handle.magic = FREED;
    true
}

#[cold]
#[inline(never)]
pub(crate) fn describe_bad_handle(function: &str, why: BadHandle) {
    // No callbacks can be reached without a live instance; stderr is all there is.
    let what = match why {
        BadHandle::Null => "a NULL instance",
        BadHandle::Freed => "an instance that was already freed",
        BadHandle::Foreign => "a pointer that is not an instance of this FMU and FMI version",
    };
    eprintln!("[fmu-export] {function} called with {what}; returning Error");
}

const STATE_MAGIC: u64 = 0x4558_4F53_5441_5445; // "EXOSTATE"
const STATE_FREED: u64 = 0x5354_4154_4546_5245;
/// Format 2: header, postcard body, CRC-32 of header and body (format 1 had no checksum).
const STATE_FORMAT: u32 = 2;
const STATE_HEADER: usize = 20;
const STATE_TRAILER: usize = 4;

/// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320). A CRC detects every single-bit
/// and every burst error up to 32 bits, which a hash such as FNV does not guarantee; a
/// serialized state is small, so the bitwise form is fast enough (≈ 1 µs for 200 bytes).
pub(crate) fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            let mask = (crc & 1).wrapping_neg();
            crc = (crc >> 1) ^ (0xEDB8_8320 & mask);
        }
    }
    !crc
}

/// A saved FMU state (`fmi2FMUstate` / `fmi3FMUState`).
pub(crate) struct SavedState<M: FmuModel> {
    magic: u64,
    pub model: M,
    pub time: f64,
    pub mode: Mode,
    pub dirty: bool,
}

#[derive(Serialize, Deserialize)]
struct SerializedState<M> {
    model: M,
    time: f64,
    mode: Mode,
    dirty: bool,
}

/// FNV-1a over the things that decide whether a serialized state can be read back.
pub(crate) fn state_tag<M: FmuModel>() -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in [
        M::MODEL_IDENTIFIER,
        M::INSTANTIATION_TOKEN,
        std::any::type_name::<M>(),
        env!("CARGO_PKG_VERSION"),
    ] {
        for b in part.bytes().chain(std::iter::once(0)) {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

impl<M: FmuModel> Instance<M> {
    /// Save into `*slot`: a new state, or overwrite the one already there (FMI 2.0 allows
    /// passing a previous state for reuse).
    ///
    /// # Safety
    /// `*slot` must be NULL or a state made by this instance's model type.
    pub unsafe fn save_state(&mut self, slot: &mut *mut c_void) {
        let saved = SavedState {
            magic: STATE_MAGIC,
            model: self.model.clone(),
            time: self.time,
            mode: self.mode,
            dirty: self.dirty,
        };
        if !slot.is_null() {
            // SAFETY: caller contract.
            let existing = unsafe { &mut *slot.cast::<SavedState<M>>() };
            if existing.magic == STATE_MAGIC {
                *existing = saved;
                return;
            }
        }
        *slot = Box::into_raw(Box::new(saved)).cast();
    }

    /// # Safety
    /// `state` must be NULL or a state made by this model type.
    pub unsafe fn state_ref<'a>(
        &mut self,
        function: &str,
        state: *mut c_void,
    ) -> Result<&'a SavedState<M>, Status> {
        if state.is_null() {
            return Err(self.fail(&format!("{function}: the FMU state is NULL")));
        }
        // SAFETY: caller contract.
        let s = unsafe { &*state.cast::<SavedState<M>>() };
        if s.magic != STATE_MAGIC {
            return Err(self.fail(&format!(
                "{function}: the FMU state was freed or is not a state of {}",
                M::MODEL_IDENTIFIER
            )));
        }
        Ok(s)
    }

    pub fn restore_state(&mut self, s: &SavedState<M>) {
        self.model = s.model.clone();
        self.time = s.time;
        self.mode = s.mode;
        self.dirty = s.dirty;
    }

    /// # Safety
    /// `*slot` must be NULL or a state made by this model type.
    pub unsafe fn free_state(&mut self, function: &str, slot: &mut *mut c_void) -> Status {
        if slot.is_null() {
            return Status::Ok;
        }
        // SAFETY: caller contract.
        let s = unsafe { &mut *slot.cast::<SavedState<M>>() };
        if s.magic != STATE_MAGIC {
            return self.fail(&format!(
                "{function}: the FMU state was already freed or is not a state of {}",
                M::MODEL_IDENTIFIER
            ));
        }
        s.magic = STATE_FREED;
        // SAFETY: validated above as a live Box<SavedState<M>> made by save_state.
        drop(unsafe { Box::from_raw(slot.cast::<SavedState<M>>()) });
        *slot = std::ptr::null_mut();
        Status::Ok
    }

    pub fn serialize_state(&self, s: &SavedState<M>) -> Result<Vec<u8>, String> {
        let mut bytes = Vec::with_capacity(64);
        bytes.extend_from_slice(&STATE_MAGIC.to_le_bytes());
        bytes.extend_from_slice(&STATE_FORMAT.to_le_bytes());
        bytes.extend_from_slice(&state_tag::<M>().to_le_bytes());
        let payload = SerializedState {
            model: &s.model,
            time: s.time,
            mode: s.mode,
            dirty: s.dirty,
        };
        let body = postcard::to_allocvec(&payload).map_err(|e| e.to_string())?;
        bytes.extend_from_slice(&body);
        let crc = crc32(&bytes);
        bytes.extend_from_slice(&crc.to_le_bytes());
        Ok(bytes)
    }

    /// Read a serialized state back: header (magic, format, build tag), checksum, body,
    /// then every check `ExitInitializationMode` makes (see `check_restored_state`), so a
    /// corrupted or forged state is refused here, not misread or run.
    pub fn deserialize_state(&self, bytes: &[u8]) -> Result<SavedState<M>, String> {
        if bytes.len() < STATE_HEADER + STATE_TRAILER {
            return Err(format!(
                "serialized state of {} bytes is too short to be an exocosim FMU state",
                bytes.len()
            ));
        }
        let field = |range: std::ops::Range<usize>| {
            let mut b = [0u8; 8];
            b[..range.len()].copy_from_slice(&bytes[range]);
            u64::from_le_bytes(b)
        };
        let magic = field(0..8);
        let format = field(8..12);
        let tag = field(12..20);
        if magic != STATE_MAGIC {
            return Err("the bytes are not an exocosim FMU state".into());
        }
        if format != u64::from(STATE_FORMAT) {
            return Err(format!(
                "serialized state format {format} is not the supported format {STATE_FORMAT}"
            ));
        }
        if tag != state_tag::<M>() {
            return Err(format!(
                "the serialized state comes from an incompatible build (state tag {tag:016x}, \
                 this {} build expects {:016x})",
                M::MODEL_IDENTIFIER,
                state_tag::<M>()
            ));
        }
        let (covered, trailer) = bytes.split_at(bytes.len() - STATE_TRAILER);
        let stored = field(bytes.len() - STATE_TRAILER..bytes.len());
        let computed = crc32(covered);
        if stored != u64::from(computed) {
            return Err(format!(
                "corrupt FMU state: checksum {stored:08x} does not match the content ({computed:08x}); \
                 the {} bytes were changed after serialization",
                bytes.len()
            ));
        }
        debug_assert_eq!(trailer.len(), STATE_TRAILER);
        let (payload, rest): (SerializedState<M>, _) =
            postcard::take_from_bytes(&covered[STATE_HEADER..])
                .map_err(|e| format!("corrupt FMU state: {e}"))?;
        if !rest.is_empty() {
            return Err(format!(
                "corrupt FMU state: {} bytes after the end of the state",
                rest.len()
            ));
        }
        let state = SavedState {
            magic: STATE_MAGIC,
            model: payload.model,
            time: payload.time,
            mode: payload.mode,
            dirty: payload.dirty,
        };
        check_restored_state(&state).map_err(|e| format!("invalid FMU state: {e}"))?;
        Ok(state)
    }

    pub fn boxed_state(state: SavedState<M>) -> *mut c_void {
        Box::into_raw(Box::new(state)).cast()
    }
}
