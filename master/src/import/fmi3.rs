//! FMI 3.0 Co-Simulation: the C API (types declared from the standard's text) and
//! [`Fmi3Instance`].

use std::ffi::{CString, c_char, c_int, c_void};
use std::path::Path;

use super::common::{
    DISCARD, FMI3_STATE, Guard, StateFns, instantiate_strings, opt, req, shared_instance_methods,
};
use super::logging::{self, LogContext};
use super::{Claim, ImportError, check_len};
use crate::instance::{
    CheckedVrs, CoSimInstance, FmuError, InstanceId, Resolved, SavedState, StepOutcome,
};
use crate::model_description::{
    CoSimulationCapabilities, DeclaredType, ModelDescription, ValueKind,
};

type Instance = *mut c_void;
type Vr = u32; // fmi3ValueReference = uint32_t
type Status = c_int; // fmi3Status enum

type LogMessageFn = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);
type IntermediateUpdateFn =
    unsafe extern "C" fn(*mut c_void, f64, bool, bool, bool, bool, *mut bool, *mut f64);
type InstantiateCsFn = unsafe extern "C" fn(
    *const c_char,                // instanceName
    *const c_char,                // instantiationToken
    *const c_char,                // resourcePath
    bool,                         // visible
    bool,                         // loggingOn
    bool,                         // eventModeUsed
    bool,                         // earlyReturnAllowed
    *const Vr,                    // requiredIntermediateVariables
    usize,                        // nRequiredIntermediateVariables
    *mut c_void,                  // instanceEnvironment
    Option<LogMessageFn>,         // logMessage
    Option<IntermediateUpdateFn>, // intermediateUpdate
) -> Instance;
type FreeInstanceFn = unsafe extern "C" fn(Instance);
type SetDebugLoggingFn =
    unsafe extern "C" fn(Instance, bool, usize, *const *const c_char) -> Status;
type EnterInitFn = unsafe extern "C" fn(Instance, bool, f64, f64, bool, f64) -> Status;
type InstanceFn = unsafe extern "C" fn(Instance) -> Status;
type GetFn<T> = unsafe extern "C" fn(Instance, *const Vr, usize, *mut T, usize) -> Status;
type SetFn<T> = unsafe extern "C" fn(Instance, *const Vr, usize, *const T, usize) -> Status;
type GetBinaryFn =
    unsafe extern "C" fn(Instance, *const Vr, usize, *mut usize, *mut *const u8, usize) -> Status;
type SetBinaryFn = unsafe extern "C" fn(
    Instance,
    *const Vr,
    usize,
    *const usize,
    *const *const u8,
    usize,
) -> Status;
type DoStepFn = unsafe extern "C" fn(
    Instance,
    f64,       // currentCommunicationPoint
    f64,       // communicationStepSize
    bool,      // noSetFMUStatePriorToCurrentPoint
    *mut bool, // eventHandlingNeeded
    *mut bool, // terminateSimulation
    *mut bool, // earlyReturn
    *mut f64,  // lastSuccessfulTime
) -> Status;

/// The resolved functions; see the FMI 2.0 counterpart for the `Option` policy.
#[derive(Clone, Copy)]
pub(super) struct Api {
    instantiate: InstantiateCsFn,
    free_instance: FreeInstanceFn,
    set_debug_logging: Option<SetDebugLoggingFn>,
    enter_initialization_mode: Option<EnterInitFn>,
    exit_initialization_mode: Option<InstanceFn>,
    terminate: Option<InstanceFn>,
    reset: Option<InstanceFn>,
    get_float32: Option<GetFn<f32>>,
    get_float64: Option<GetFn<f64>>,
    get_int8: Option<GetFn<i8>>,
    get_uint8: Option<GetFn<u8>>,
    get_int16: Option<GetFn<i16>>,
    get_uint16: Option<GetFn<u16>>,
    get_int32: Option<GetFn<i32>>,
    get_uint32: Option<GetFn<u32>>,
    get_int64: Option<GetFn<i64>>,
    get_uint64: Option<GetFn<u64>>,
    get_boolean: Option<GetFn<bool>>,
    get_string: Option<GetFn<*const c_char>>,
    get_binary: Option<GetBinaryFn>,
    set_float32: Option<SetFn<f32>>,
    set_float64: Option<SetFn<f64>>,
    set_int8: Option<SetFn<i8>>,
    set_uint8: Option<SetFn<u8>>,
    set_int16: Option<SetFn<i16>>,
    set_uint16: Option<SetFn<u16>>,
    set_int32: Option<SetFn<i32>>,
    set_uint32: Option<SetFn<u32>>,
    set_int64: Option<SetFn<i64>>,
    set_uint64: Option<SetFn<u64>>,
    set_boolean: Option<SetFn<bool>>,
    set_string: Option<SetFn<*const c_char>>,
    set_binary: Option<SetBinaryFn>,
    /// The FMU-state functions.
    state: StateFns,
    do_step: Option<DoStepFn>,
}

impl Api {
    pub(super) fn load(lib: &libloading::Library, path: &Path) -> Result<Api, ImportError> {
        Ok(Api {
            instantiate: req(lib, path, "fmi3InstantiateCoSimulation")?,
            free_instance: req(lib, path, "fmi3FreeInstance")?,
            set_debug_logging: opt(lib, "fmi3SetDebugLogging"),
            enter_initialization_mode: opt(lib, "fmi3EnterInitializationMode"),
            exit_initialization_mode: opt(lib, "fmi3ExitInitializationMode"),
            terminate: opt(lib, "fmi3Terminate"),
            reset: opt(lib, "fmi3Reset"),
            get_float32: opt(lib, "fmi3GetFloat32"),
            get_float64: opt(lib, "fmi3GetFloat64"),
            get_int8: opt(lib, "fmi3GetInt8"),
            get_uint8: opt(lib, "fmi3GetUInt8"),
            get_int16: opt(lib, "fmi3GetInt16"),
            get_uint16: opt(lib, "fmi3GetUInt16"),
            get_int32: opt(lib, "fmi3GetInt32"),
            get_uint32: opt(lib, "fmi3GetUInt32"),
            get_int64: opt(lib, "fmi3GetInt64"),
            get_uint64: opt(lib, "fmi3GetUInt64"),
            get_boolean: opt(lib, "fmi3GetBoolean"),
            get_string: opt(lib, "fmi3GetString"),
            get_binary: opt(lib, "fmi3GetBinary"),
            set_float32: opt(lib, "fmi3SetFloat32"),
            set_float64: opt(lib, "fmi3SetFloat64"),
            set_int8: opt(lib, "fmi3SetInt8"),
            set_uint8: opt(lib, "fmi3SetUInt8"),
            set_int16: opt(lib, "fmi3SetInt16"),
            set_uint16: opt(lib, "fmi3SetUInt16"),
            set_int32: opt(lib, "fmi3SetInt32"),
            set_uint32: opt(lib, "fmi3SetUInt32"),
            set_int64: opt(lib, "fmi3SetInt64"),
            set_uint64: opt(lib, "fmi3SetUInt64"),
            set_boolean: opt(lib, "fmi3SetBoolean"),
            set_string: opt(lib, "fmi3SetString"),
            set_binary: opt(lib, "fmi3SetBinary"),
            state: StateFns::load(lib, FMI3_STATE),
            do_step: opt(lib, "fmi3DoStep"),
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialization,
    Stepping,
    Terminated,
}

/// One FMI 3.0 co-simulation instance.
pub struct Fmi3Instance {
    api: Api,
    instance: Instance,
    /// The `instanceEnvironment` given to the FMU; freed after `fmi3FreeInstance`.
    env: *mut LogContext,
    /// Name, Fatal latch and FMU states.
    guard: Guard,
    /// Marks the value-reference lists this instance checked ([`CheckedVrs`]).
    id: InstanceId,
    phase: Phase,
    /// Declared type of every (scalar) variable, by value reference (unique in FMI 3.0).
    types: TypeTable,
    /// Value-reference lists checked before (the master asks for the same few lists every
    /// step): a repeated list is recognised by one comparison of its contents and not
    /// checked again; a list of mixed declared types keeps its split into one list per type.
    lists: Vec<CheckedList>,
    /// Conversion buffers, reused so that no get or set allocates once they have grown.
    scratch: Scratch,
    _c_strings: [CString; 3],
    fmu: Claim,
}

// SAFETY: as for `Fmi2Instance`: FMI 3.0 allows calls from any thread if they are not
// concurrent, and every use of the raw pointers goes through `&mut self`. Not `Sync`.
unsafe impl Send for Fmi3Instance {}

/// The declared type of every variable by value reference, looked up on every get and
/// set to refuse a reference of the wrong type before the FMU sees it. A dense table
/// indexed by value reference when the references are compact (the usual numbering
/// 0, 1, 2, …), else a sorted list searched by bisection: either costs a few nanoseconds
/// per value reference, where hashing each one cost more than the C call it guarded.
enum TypeTable {
    Dense(Vec<Option<DeclaredType>>),
    Sorted(Vec<(u32, DeclaredType)>),
}

impl TypeTable {
    /// Largest dense table per variable: beyond it (value references such as 1e9 in a
    /// small FMU) the sorted list keeps memory proportional to the variable count.
    const DENSE_SLACK: usize = 4;

    fn new(entries: impl Iterator<Item = (u32, DeclaredType)>) -> TypeTable {
        let mut sorted: Vec<(u32, DeclaredType)> = entries.collect();
        // Stable sort, then keep the last of equal references (as a map insert would).
        sorted.sort_by_key(|(vr, _)| *vr);
        let mut dedup: Vec<(u32, DeclaredType)> = Vec::with_capacity(sorted.len());
        for e in sorted {
            match dedup.last_mut() {
                Some(last) if last.0 == e.0 => *last = e,
                _ => dedup.push(e),
            }
        }
        let max = dedup.last().map_or(0, |(vr, _)| *vr as usize);
        if max < Self::DENSE_SLACK * dedup.len() + 1024 {
            let mut dense = vec![None; max + 1];
            for (vr, ty) in dedup {
                dense[vr as usize] = Some(ty);
            }
            TypeTable::Dense(dense)
        } else {
            TypeTable::Sorted(dedup)
        }
    }

    #[inline]
    fn get(&self, vr: u32) -> Option<DeclaredType> {
        match self {
            TypeTable::Dense(d) => d.get(vr as usize).copied().flatten(),
            TypeTable::Sorted(s) => s
                .binary_search_by_key(&vr, |(v, _)| *v)
                .ok()
                .map(|i| s[i].1),
        }
    }
}

/// A value-reference list found to be variables of value kind `kind`: their common
/// declared type, or (say Int32 and Enumeration outputs read with one `get_integer`) one
/// sub-list per declared type, with the positions its values go to, in first-seen order.
struct CheckedList {
    kind: ValueKind,
    vrs: Box<[u32]>,
    uniform: Option<DeclaredType>,
    groups: Vec<TypeGroup>,
}

/// What a checked list resolves to.
enum Checked {
    Uniform(DeclaredType),
    /// Mixed types; the index of its [`CheckedList`].
    Mixed(usize),
    /// Mixed types, not remembered (the instance's list of lists is full).
    MixedOnce(Vec<TypeGroup>),
}

struct TypeGroup {
    ty: DeclaredType,
    vrs: Vec<u32>,
    positions: Vec<usize>,
}

const SET_BOOLEAN: &str = "fmi3SetBoolean";
const GET_BOOLEAN: &str = "fmi3GetBoolean";

/// How many lists an instance remembers; a master asks for a handful per instance, and
/// beyond the limit a list is checked (and split) afresh on each call: correct, slower.
const MAX_LISTS: usize = 64;

/// Buffers for values whose C type is not the carrier type, and for regrouping mixed lists.
#[derive(Default)]
struct Scratch {
    f32: Vec<f32>,
    i8: Vec<i8>,
    u8: Vec<u8>,
    i16: Vec<i16>,
    u16: Vec<u16>,
    i32: Vec<i32>,
    u32: Vec<u32>,
    u64: Vec<u64>,
    f64: Vec<f64>,
    i64: Vec<i64>,
}

/// The carrier types of the trait's getters and setters, each with its regrouping buffer.
trait Carrier: Copy + Default {
    fn scratch(s: &mut Scratch) -> &mut Vec<Self>;
}

impl Carrier for f64 {
    fn scratch(s: &mut Scratch) -> &mut Vec<f64> {
        &mut s.f64
    }
}

impl Carrier for i64 {
    fn scratch(s: &mut Scratch) -> &mut Vec<i64> {
        &mut s.i64
    }
}

/// A per-declared-type getter / setter (one C call for value references of one type).
type GetTyped<T> = fn(&mut Fmi3Instance, DeclaredType, &[u32], &mut [T]) -> Result<(), FmuError>;
type SetTyped<T> = fn(&mut Fmi3Instance, DeclaredType, &[u32], &[T]) -> Result<(), FmuError>;

/// The FMI 3.0 function in `Api` field `$field`, or the missing-function error.
macro_rules! resolve {
    ($self:ident, $field:ident, $name:literal) => {
        $self.api.$field.ok_or_else(|| $self.guard.missing($name))?
    };
}

/// Call one typed FMI 3.0 getter and convert the values to the trait's carrier type.
macro_rules! get_typed {
    ($self:ident, $field:ident, $name:literal, $cty:ident, $vrs:expr, $out:expr, $conv:expr) => {{
        let f = resolve!($self, $field, $name);
        let out = ($out, &mut $self.scratch.$cty);
        $self
            .guard
            .get_converted($name, f, $self.instance, $vrs, out, $conv)
    }};
}

/// Call one typed FMI 3.0 setter after converting (range-checked) from the carrier type.
macro_rules! set_typed {
    ($self:ident, $field:ident, $name:literal, $cty:ident, $vrs:expr, $vals:expr) => {{
        let f = resolve!($self, $field, $name);
        let vals = ($vals, &mut $self.scratch.$cty);
        let c_type = stringify!($cty);
        $self
            .guard
            .set_converted($name, f, $self.instance, $vrs, vals, c_type, |v| {
                <$cty>::try_from(v).ok()
            })
    }};
}

/// Call an FMI 3.0 getter or setter whose C type is the carrier type.
macro_rules! direct {
    ($method:ident, $self:ident, $field:ident, $name:literal, $vrs:expr, $vals:expr) => {{
        let f = resolve!($self, $field, $name);
        $self.guard.$method($name, f, $self.instance, $vrs, $vals)
    }};
}

impl Fmi3Instance {
    pub(super) fn new(
        fmu: Claim,
        api: Api,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Fmi3Instance, FmuError> {
        let md = fmu.model_description();
        // FMI 3.0: absolute path of the resources directory, with a trailing separator.
        let mut resources = std::path::absolute(fmu.resources_dir())
            .unwrap_or_else(|_| fmu.resources_dir())
            .to_string_lossy()
            .into_owned();
        resources.push(std::path::MAIN_SEPARATOR);
        let token = ("instantiationToken", md.instantiation_token.as_str());
        let [c_name, c_token, c_resources] = instantiate_strings(instance_name, token, resources)?;
        let types = TypeTable::new(
            md.variables
                .iter()
                .map(|v| (v.value_reference, v.declared_type)),
        );
        let env = Box::into_raw(Box::new(LogContext {
            instance_name: instance_name.to_string(),
            model_name: md.model_name.clone(),
        }));
        // SAFETY: FMI 3.0 signature; strings are NUL-terminated; env lives until after
        // fmi3FreeInstance.
        let instance = unsafe {
            (api.instantiate)(
                c_name.as_ptr(),
                c_token.as_ptr(),
                c_resources.as_ptr(),
                false,
                logging_on,
                false, // eventModeUsed
                false, // earlyReturnAllowed
                std::ptr::null(),
                0,
                env.cast(),
                Some(logging::fmi3_log_message),
                None,
            )
        };
        if instance.is_null() {
            // SAFETY: no instance exists that could hold env.
            drop(unsafe { Box::from_raw(env) });
            return Err(FmuError::Status {
                instance: instance_name.to_string(),
                function: "fmi3InstantiateCoSimulation",
                status: "NULL (instantiation failed)",
            });
        }
        let mut inst = Fmi3Instance {
            api,
            instance,
            env,
            guard: Guard::new(instance_name, "fmi3"),
            id: InstanceId::fresh(),
            phase: Phase::Instantiated,
            types,
            lists: Vec::new(),
            scratch: Scratch::default(),
            _c_strings: [c_name, c_token, c_resources],
            fmu,
        };
        if logging_on && let Some(f) = inst.api.set_debug_logging {
            // SAFETY: FMI 3.0 signature; nCategories = 0 enables all categories.
            let s = unsafe { f(inst.instance, true, 0, std::ptr::null()) };
            inst.guard.check("fmi3SetDebugLogging", s)?;
        }
        Ok(inst)
    }

    fn call_instance(
        &mut self,
        f: Option<InstanceFn>,
        function: &'static str,
    ) -> Result<(), FmuError> {
        let instance = self.instance;
        // SAFETY: FMI 3.0 signature, valid instance.
        self.guard.call(function, f, |f| unsafe { f(instance) })
    }

    /// The declared type shared by all `vrs` (`Ok(None)` if they mix types), checking that
    /// each is a known variable of the expected value kind.
    fn uniform_type(
        &self,
        vrs: &[u32],
        kind: ValueKind,
        op: &str,
    ) -> Result<Option<DeclaredType>, FmuError> {
        let mut first = None;
        let mut uniform = true;
        for vr in vrs {
            let ty = self.type_of(*vr, kind, op)?;
            match first {
                None => first = Some(ty),
                Some(t) if t != ty => uniform = false,
                Some(_) => {}
            }
        }
        Ok(if uniform { first } else { None })
    }

    #[inline]
    fn type_of(&self, vr: u32, kind: ValueKind, op: &str) -> Result<DeclaredType, FmuError> {
        match self.types.get(vr) {
            Some(t) if t.kind() == kind => Ok(t),
            Some(t) => Err(self.wrong_type(vr, t, kind, op)),
            None => Err(self.unknown_vr(vr, op)),
        }
    }

    #[cold]
    fn wrong_type(
        &self,
        vr: u32,
        t: DeclaredType,
        wanted: impl std::fmt::Debug,
        op: &str,
    ) -> FmuError {
        self.guard.other(format!(
            "{op}: value reference {vr} is a {t:?} variable, not {wanted:?}"
        ))
    }

    #[cold]
    fn unknown_vr(&self, vr: u32, op: &str) -> FmuError {
        self.guard.other(format!(
            "{op}: value reference {vr} is not a scalar variable of this FMU"
        ))
    }

    /// Checks that every value reference of `vrs` is a variable of value kind `kind`,
    /// once per distinct list: a list seen before is recognised by comparing its contents
    /// (a few nanoseconds for the master's lists, where a lookup per value reference cost
    /// more than the C call). Single references are looked up directly, not remembered
    /// (the one-off parameter bindings would fill the list of lists).
    fn check_list(&mut self, vrs: &[u32], kind: ValueKind, op: &str) -> Result<Checked, FmuError> {
        if let [vr] = vrs {
            return Ok(Checked::Uniform(self.type_of(*vr, kind, op)?));
        }
        let found = self
            .lists
            .iter()
            .position(|l| l.vrs.len() == vrs.len() && l.kind == kind && *l.vrs == *vrs);
        if let Some(i) = found {
            return Ok(match self.lists[i].uniform {
                Some(ty) => Checked::Uniform(ty),
                None => Checked::Mixed(i),
            });
        }
        let uniform = self.uniform_type(vrs, kind, op)?;
        let groups = match uniform {
            Some(_) => Vec::new(),
            None => self.split_by_type(vrs),
        };
        if self.lists.len() >= MAX_LISTS {
            return Ok(match uniform {
                Some(ty) => Checked::Uniform(ty),
                None => Checked::MixedOnce(groups),
            });
        }
        self.lists.push(CheckedList {
            kind,
            vrs: vrs.into(),
            uniform,
            groups,
        });
        Ok(match uniform {
            Some(ty) => Checked::Uniform(ty),
            None => Checked::Mixed(self.lists.len() - 1),
        })
    }

    /// One sub-list per declared type of the (checked) list `vrs`, in first-seen order.
    fn split_by_type(&self, vrs: &[u32]) -> Vec<TypeGroup> {
        let mut groups: Vec<TypeGroup> = Vec::new();
        for (i, &vr) in vrs.iter().enumerate() {
            let Some(ty) = self.types.get(vr) else {
                continue; // not reached: the list was checked
            };
            match groups.iter_mut().find(|g| g.ty == ty) {
                Some(g) => {
                    g.vrs.push(vr);
                    g.positions.push(i);
                }
                None => groups.push(TypeGroup {
                    ty,
                    vrs: vec![vr],
                    positions: vec![i],
                }),
            }
        }
        groups
    }

    /// Runs `each` over the type groups of a mixed list, lending the remembered groups out
    /// of `lists` for the duration (no copy, no allocation).
    fn for_each_group(
        &mut self,
        mixed: Checked,
        mut each: impl FnMut(&mut Self, &TypeGroup) -> Result<(), FmuError>,
    ) -> Result<(), FmuError> {
        let (slot, groups) = match mixed {
            Checked::Mixed(i) => (Some(i), std::mem::take(&mut self.lists[i].groups)),
            Checked::MixedOnce(groups) => (None, groups),
            Checked::Uniform(_) => (None, Vec::new()),
        };
        let mut result = Ok(());
        for g in &groups {
            result = each(self, g);
            if result.is_err() {
                break;
            }
        }
        if let Some(i) = slot {
            self.lists[i].groups = groups;
        }
        result
    }

    #[inline]
    fn get_real_typed(
        &mut self,
        ty: DeclaredType,
        vrs: &[u32],
        out: &mut [f64],
    ) -> Result<(), FmuError> {
        match ty {
            DeclaredType::Float64 => {
                direct!(get_direct, self, get_float64, "fmi3GetFloat64", vrs, out)
            }
            _ => get_typed!(
                self,
                get_float32,
                "fmi3GetFloat32",
                f32,
                vrs,
                out,
                f64::from
            ),
        }
    }

    #[inline]
    fn set_real_typed(
        &mut self,
        ty: DeclaredType,
        vrs: &[u32],
        vals: &[f64],
    ) -> Result<(), FmuError> {
        match ty {
            DeclaredType::Float64 => {
                direct!(set_direct, self, set_float64, "fmi3SetFloat64", vrs, vals)
            }
            _ => {
                let f = resolve!(self, set_float32, "fmi3SetFloat32");
                let vals = (vals, &mut self.scratch.f32);
                // f32 has no range check: rounding to the nearest f32 is what a Float32 is.
                self.guard.set_converted(
                    "fmi3SetFloat32",
                    f,
                    self.instance,
                    vrs,
                    vals,
                    "f32",
                    |v| Some(v as f32),
                )
            }
        }
    }

    fn get_int_typed(
        &mut self,
        ty: DeclaredType,
        vrs: &[u32],
        out: &mut [i64],
    ) -> Result<(), FmuError> {
        use DeclaredType as T;
        match ty {
            T::Int64 | T::Enumeration => {
                direct!(get_direct, self, get_int64, "fmi3GetInt64", vrs, out)
            }
            T::Int8 => get_typed!(self, get_int8, "fmi3GetInt8", i8, vrs, out, i64::from),
            T::UInt8 => get_typed!(self, get_uint8, "fmi3GetUInt8", u8, vrs, out, i64::from),
            T::Int16 => get_typed!(self, get_int16, "fmi3GetInt16", i16, vrs, out, i64::from),
            T::UInt16 => get_typed!(self, get_uint16, "fmi3GetUInt16", u16, vrs, out, i64::from),
            T::Int32 => get_typed!(self, get_int32, "fmi3GetInt32", i32, vrs, out, i64::from),
            T::UInt32 => get_typed!(self, get_uint32, "fmi3GetUInt32", u32, vrs, out, i64::from),
            // Bit pattern: values above i64::MAX come out negative (documented).
            _ => get_typed!(
                self,
                get_uint64,
                "fmi3GetUInt64",
                u64,
                vrs,
                out,
                |v: u64| v as i64
            ),
        }
    }

    fn set_int_typed(
        &mut self,
        ty: DeclaredType,
        vrs: &[u32],
        vals: &[i64],
    ) -> Result<(), FmuError> {
        use DeclaredType as T;
        match ty {
            T::Int64 | T::Enumeration => {
                direct!(set_direct, self, set_int64, "fmi3SetInt64", vrs, vals)
            }
            T::Int8 => set_typed!(self, set_int8, "fmi3SetInt8", i8, vrs, vals),
            T::UInt8 => set_typed!(self, set_uint8, "fmi3SetUInt8", u8, vrs, vals),
            T::Int16 => set_typed!(self, set_int16, "fmi3SetInt16", i16, vrs, vals),
            T::UInt16 => set_typed!(self, set_uint16, "fmi3SetUInt16", u16, vrs, vals),
            T::Int32 => set_typed!(self, set_int32, "fmi3SetInt32", i32, vrs, vals),
            T::UInt32 => set_typed!(self, set_uint32, "fmi3SetUInt32", u32, vrs, vals),
            // Bit pattern, the inverse of the getter's.
            _ => {
                let f = resolve!(self, set_uint64, "fmi3SetUInt64");
                let vals = (vals, &mut self.scratch.u64);
                self.guard
                    .set_converted("fmi3SetUInt64", f, self.instance, vrs, vals, "u64", |v| {
                        Some(v as u64)
                    })
            }
        }
    }

    /// Getter over possibly mixed declared types: one C call per type, results scattered
    /// back into request order.
    fn get_grouped<T: Carrier>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
        kind: ValueKind,
        op: &'static str,
        call: GetTyped<T>,
    ) -> Result<(), FmuError> {
        check_len(&self.guard.name, op, vrs.len(), out.len())?;
        self.guard.alive(op)?;
        if vrs.is_empty() {
            return Ok(());
        }
        let mixed = match self.check_list(vrs, kind, op)? {
            Checked::Uniform(ty) => return call(self, ty, vrs, out),
            mixed => mixed,
        };
        let mut sub = std::mem::take(T::scratch(&mut self.scratch));
        let result = self.for_each_group(mixed, |inst, g| {
            sub.clear();
            sub.resize(g.vrs.len(), T::default());
            call(inst, g.ty, &g.vrs, &mut sub)?;
            for (&i, &v) in g.positions.iter().zip(&sub) {
                out[i] = v;
            }
            Ok(())
        });
        *T::scratch(&mut self.scratch) = sub;
        result
    }

    fn set_grouped<T: Carrier>(
        &mut self,
        vrs: &[u32],
        vals: &[T],
        kind: ValueKind,
        op: &'static str,
        call: SetTyped<T>,
    ) -> Result<(), FmuError> {
        check_len(&self.guard.name, op, vrs.len(), vals.len())?;
        self.guard.alive(op)?;
        if vrs.is_empty() {
            return Ok(());
        }
        let mixed = match self.check_list(vrs, kind, op)? {
            Checked::Uniform(ty) => return call(self, ty, vrs, vals),
            mixed => mixed,
        };
        let mut sub = std::mem::take(T::scratch(&mut self.scratch));
        let result = self.for_each_group(mixed, |inst, g| {
            sub.clear();
            sub.extend(g.positions.iter().map(|&i| vals[i]));
            call(inst, g.ty, &g.vrs, &sub)
        });
        *T::scratch(&mut self.scratch) = sub;
        result
    }

    /// `fmi3SetBoolean` of a list already checked to be Boolean variables.
    fn set_boolean_with(
        &mut self,
        f: SetFn<bool>,
        vrs: &[u32],
        values: &[bool],
    ) -> Result<(), FmuError> {
        check_len(&self.guard.name, SET_BOOLEAN, vrs.len(), values.len())?;
        // SAFETY: both buffers hold vrs.len() elements (checked above); Rust bool has C99
        // bool's ABI.
        let s = unsafe {
            f(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                vrs.len(),
            )
        };
        self.guard.check(SET_BOOLEAN, s)
    }

    /// `fmi3GetBoolean` of a list already checked to be Boolean variables.
    fn get_boolean_with(
        &mut self,
        f: GetFn<bool>,
        vrs: &[u32],
        values: &mut [bool],
    ) -> Result<(), FmuError> {
        check_len(&self.guard.name, GET_BOOLEAN, vrs.len(), values.len())?;
        // Read into bytes first: an FMU writing a value other than 0/1 must not produce an
        // invalid Rust bool.
        let buf = &mut self.scratch.u8;
        buf.clear();
        buf.resize(vrs.len(), 0);
        // SAFETY: the buffer holds vrs.len() one-byte bools.
        let s = unsafe {
            f(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                buf.as_mut_ptr().cast::<bool>(),
                vrs.len(),
            )
        };
        self.guard.check(GET_BOOLEAN, s)?;
        for (o, b) in values.iter_mut().zip(&self.scratch.u8) {
            *o = *b != 0;
        }
        Ok(())
    }

    fn check_kind(&self, vrs: &[u32], ty: DeclaredType, op: &str) -> Result<(), FmuError> {
        for &vr in vrs {
            match self.types.get(vr) {
                Some(t) if t == ty => {}
                Some(t) => return Err(self.wrong_type(vr, t, ty, op)),
                None => return Err(self.unknown_vr(vr, op)),
            }
        }
        Ok(())
    }

    /// Whether the model description's Co-Simulation element declares a capability.
    fn declares(&self, flag: impl Fn(&CoSimulationCapabilities) -> bool) -> bool {
        let cs = self.fmu.model_description().co_simulation.as_ref();
        cs.is_some_and(flag)
    }
}

impl CoSimInstance for Fmi3Instance {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        self.set_grouped(
            vrs,
            values,
            ValueKind::Real,
            "set_real",
            Self::set_real_typed,
        )
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        self.get_grouped(
            vrs,
            values,
            ValueKind::Real,
            "get_real",
            Self::get_real_typed,
        )
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i64]) -> Result<(), FmuError> {
        self.set_grouped(
            vrs,
            values,
            ValueKind::Integer,
            "set_integer",
            Self::set_int_typed,
        )
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i64]) -> Result<(), FmuError> {
        self.get_grouped(
            vrs,
            values,
            ValueKind::Integer,
            "get_integer",
            Self::get_int_typed,
        )
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        let f = self.guard.prepare_values(
            SET_BOOLEAN,
            self.api.set_boolean,
            vrs.len(),
            values.len(),
        )?;
        // Boolean is the only declared type of value kind Boolean.
        self.check_list(vrs, ValueKind::Boolean, SET_BOOLEAN)?;
        self.set_boolean_with(f, vrs, values)
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        let f = self.guard.prepare_values(
            GET_BOOLEAN,
            self.api.get_boolean,
            vrs.len(),
            values.len(),
        )?;
        // Boolean is the only declared type of value kind Boolean.
        self.check_list(vrs, ValueKind::Boolean, GET_BOOLEAN)?;
        self.get_boolean_with(f, vrs, values)
    }

    fn check_vrs(&mut self, kind: ValueKind, vrs: &[u32]) -> Result<CheckedVrs, FmuError> {
        const OP: &str = "value-reference list";
        if vrs.is_empty() {
            return Ok(CheckedVrs::unchecked(kind, vrs));
        }
        let resolved = match self.uniform_type(vrs, kind, OP)? {
            Some(ty) => Resolved::Uniform(ty),
            None => {
                // Split by type now, so that the first step finds the split remembered.
                self.check_list(vrs, kind, OP)?;
                Resolved::Mixed
            }
        };
        Ok(CheckedVrs::checked(self.id, kind, vrs, resolved))
    }

    fn set_real_checked(&mut self, vrs: &CheckedVrs, values: &[f64]) -> Result<(), FmuError> {
        match vrs.uniform_for(self.id, ValueKind::Real, values.len()) {
            Some(ty) => {
                self.guard.alive("set_real")?;
                self.set_real_typed(ty, vrs.vrs(), values)
            }
            None => self.set_real(vrs.vrs(), values),
        }
    }

    fn get_real_checked(&mut self, vrs: &CheckedVrs, values: &mut [f64]) -> Result<(), FmuError> {
        match vrs.uniform_for(self.id, ValueKind::Real, values.len()) {
            Some(ty) => {
                self.guard.alive("get_real")?;
                self.get_real_typed(ty, vrs.vrs(), values)
            }
            None => self.get_real(vrs.vrs(), values),
        }
    }

    fn set_integer_checked(&mut self, vrs: &CheckedVrs, values: &[i64]) -> Result<(), FmuError> {
        match vrs.uniform_for(self.id, ValueKind::Integer, values.len()) {
            Some(ty) => {
                self.guard.alive("set_integer")?;
                self.set_int_typed(ty, vrs.vrs(), values)
            }
            None => self.set_integer(vrs.vrs(), values),
        }
    }

    fn get_integer_checked(
        &mut self,
        vrs: &CheckedVrs,
        values: &mut [i64],
    ) -> Result<(), FmuError> {
        match vrs.uniform_for(self.id, ValueKind::Integer, values.len()) {
            Some(ty) => {
                self.guard.alive("get_integer")?;
                self.get_int_typed(ty, vrs.vrs(), values)
            }
            None => self.get_integer(vrs.vrs(), values),
        }
    }

    fn set_boolean_checked(&mut self, vrs: &CheckedVrs, values: &[bool]) -> Result<(), FmuError> {
        match vrs.uniform_for(self.id, ValueKind::Boolean, values.len()) {
            Some(_) => {
                let f = self.guard.prepare(SET_BOOLEAN, self.api.set_boolean)?;
                self.set_boolean_with(f, vrs.vrs(), values)
            }
            None => self.set_boolean(vrs.vrs(), values),
        }
    }

    fn get_boolean_checked(
        &mut self,
        vrs: &CheckedVrs,
        values: &mut [bool],
    ) -> Result<(), FmuError> {
        match vrs.uniform_for(self.id, ValueKind::Boolean, values.len()) {
            Some(_) => {
                let f = self.guard.prepare(GET_BOOLEAN, self.api.get_boolean)?;
                self.get_boolean_with(f, vrs.vrs(), values)
            }
            None => self.get_boolean(vrs.vrs(), values),
        }
    }

    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), FmuError> {
        const F: &str = "fmi3SetString";
        let f = self
            .guard
            .prepare_values(F, self.api.set_string, vrs.len(), values.len())?;
        self.check_kind(vrs, DeclaredType::String, F)?;
        self.guard.set_strings(F, f, self.instance, vrs, values)
    }

    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        const F: &str = "fmi3GetString";
        let f = self
            .guard
            .prepare_values(F, self.api.get_string, vrs.len(), values.len())?;
        self.check_kind(vrs, DeclaredType::String, F)?;
        let out = (values, &mut Vec::new());
        self.guard.get_strings(F, f, self.instance, vrs, out)
    }

    fn set_binary(&mut self, vrs: &[u32], values: &[Vec<u8>]) -> Result<(), FmuError> {
        const F: &str = "fmi3SetBinary";
        let f = self
            .guard
            .prepare_values(F, self.api.set_binary, vrs.len(), values.len())?;
        self.check_kind(vrs, DeclaredType::Binary, F)?;
        let sizes: Vec<usize> = values.iter().map(Vec::len).collect();
        let ptrs: Vec<*const u8> = values.iter().map(|v| v.as_ptr()).collect();
        // SAFETY: all three buffers hold vrs.len() elements; each value has its size.
        let s = unsafe {
            f(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                sizes.as_ptr(),
                ptrs.as_ptr(),
                vrs.len(),
            )
        };
        self.guard.check(F, s)
    }

    fn get_binary(&mut self, vrs: &[u32], values: &mut [Vec<u8>]) -> Result<(), FmuError> {
        const F: &str = "fmi3GetBinary";
        let f = self
            .guard
            .prepare_values(F, self.api.get_binary, vrs.len(), values.len())?;
        self.check_kind(vrs, DeclaredType::Binary, F)?;
        let mut sizes = vec![0usize; vrs.len()];
        let mut ptrs: Vec<*const u8> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: all three buffers hold vrs.len() elements.
        let s = unsafe {
            f(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                sizes.as_mut_ptr(),
                ptrs.as_mut_ptr(),
                vrs.len(),
            )
        };
        self.guard.check(F, s)?;
        for ((o, p), n) in values.iter_mut().zip(ptrs).zip(sizes) {
            o.clear();
            if !p.is_null() && n > 0 {
                // SAFETY: the FMU returned n valid bytes at p, valid until the next call.
                o.extend_from_slice(unsafe { std::slice::from_raw_parts(p, n) });
            }
        }
        Ok(())
    }

    fn enter_initialization_mode(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), FmuError> {
        const F: &str = "fmi3EnterInitializationMode";
        self.guard.alive(F)?;
        let f = self
            .api
            .enter_initialization_mode
            .ok_or_else(|| self.guard.missing(F))?;
        // SAFETY: FMI 3.0 signature, valid instance.
        let s = unsafe {
            f(
                self.instance,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start_time,
                stop_time.is_some(),
                stop_time.unwrap_or(0.0),
            )
        };
        self.guard.check(F, s)?;
        self.phase = Phase::Initialization;
        Ok(())
    }

    fn do_step(&mut self, current_time: f64, step_size: f64) -> Result<StepOutcome, FmuError> {
        const F: &str = "fmi3DoStep";
        self.guard.alive(F)?;
        let f = self.api.do_step.ok_or_else(|| self.guard.missing(F))?;
        let mut event_handling_needed = false;
        let mut terminate_simulation = false;
        let mut early_return = false;
        let mut last_successful_time = current_time;
        // SAFETY: FMI 3.0 signature; all out pointers are valid.
        let s = unsafe {
            f(
                self.instance,
                current_time,
                step_size,
                false,
                &mut event_handling_needed,
                &mut terminate_simulation,
                &mut early_return,
                &mut last_successful_time,
            )
        };
        if s == DISCARD {
            return Ok(if terminate_simulation {
                StepOutcome::Terminate
            } else {
                StepOutcome::Discarded
            });
        }
        self.guard.check(F, s)?;
        Ok(if terminate_simulation {
            StepOutcome::Terminate
        } else {
            StepOutcome::Completed
        })
    }

    shared_instance_methods!(
        instance,
        call_instance,
        "fmi3ExitInitializationMode",
        "fmi3Terminate",
        "fmi3Reset"
    );
}

impl Drop for Fmi3Instance {
    fn drop(&mut self) {
        if self.guard.fatal {
            tracing::error!(instance = %self.guard.name, "FMU reported fmi3Fatal: instance leaked");
            return;
        }
        // Terminate only an instance that may take it: not after an Error status.
        if matches!(self.phase, Phase::Initialization | Phase::Stepping)
            && !self.guard.errored
            && let Err(e) = self.terminate()
        {
            tracing::warn!(instance = %self.guard.name, "while dropping the instance: {e}");
        }
        self.guard.free_all_states(&self.api.state, self.instance);
        // SAFETY: valid instance, freed exactly once.
        unsafe { (self.api.free_instance)(self.instance) };
        // SAFETY: allocated in `new`; the FMU instance that used it is gone.
        drop(unsafe { Box::from_raw(self.env) });
    }
}
