//! What the FMI 2.0 and FMI 3.0 instances share, written once: the status check (a
//! Fatal status latches), the errors naming the instance and the call, the guard that
//! refuses calls after Fatal or to functions the FMU does not export, and the FMU-state
//! bookkeeping (save, restore, free, serialize, deserialize). The C calls themselves stay
//! with each version, passed in as closures, because their signatures differ.

use std::ffi::{CStr, CString, c_char, c_int, c_void};

use super::logging;
use crate::instance::{FmuError, SavedState};

/// The FMI status codes, equal in both standards.
pub(super) const OK: c_int = 0;
pub(super) const WARNING: c_int = 1;
pub(super) const DISCARD: c_int = 2;
pub(super) const ERROR: c_int = 3;
pub(super) const FATAL: c_int = 4;

/// An `fmi2FMUstate` / `fmi3FMUState`: an opaque pointer owned by the FMU.
pub(super) type RawState = *mut c_void;

/// Per-instance bookkeeping shared by both FMI versions.
pub(super) struct Guard {
    /// The instance name, in every error.
    pub name: String,
    /// `"fmi2"` or `"fmi3"`, for status names and messages.
    version: &'static str,
    /// After a Fatal status no function may be called any more (not even FreeInstance).
    pub fatal: bool,
    /// The FMU returned Error and is in its Error state: both standards then allow only
    /// getters, the FMU-state functions, Reset and FreeInstance, so Terminate is not
    /// called (a successful Reset or state restore leaves the Error state).
    pub errored: bool,
    /// The FMU states this instance made and has not freed.
    pub states: Vec<RawState>,
}

impl Guard {
    pub fn new(name: &str, version: &'static str) -> Guard {
        Guard {
            name: name.to_owned(),
            version,
            fatal: false,
            errored: false,
            states: Vec::new(),
        }
    }

    /// OK and Warning pass; anything else is an error naming the call (Fatal latches).
    #[inline]
    pub fn check(&mut self, function: &'static str, status: c_int) -> Result<(), FmuError> {
        match status {
            OK | WARNING => Ok(()),
            s => Err(self.failed(function, s)),
        }
    }

    /// The error for a failed status (out of line: the hot path only compares).
    #[cold]
    #[inline(never)]
    fn failed(&mut self, function: &'static str, status: c_int) -> FmuError {
        match status {
            FATAL => self.fatal = true,
            ERROR => self.errored = true,
            _ => {}
        }
        FmuError::Status {
            instance: self.name.clone(),
            function,
            status: logging::status_name(self.version, status),
        }
    }

    /// Refuses Terminate after an Error status (see [`Guard::errored`]).
    pub fn not_errored(&self, function: &'static str) -> Result<(), FmuError> {
        if self.errored {
            Err(self.other(format!(
                "{function}: not called, the FMU is in its Error state after an earlier \
                 {v}Error (only {v}Reset or {v}FreeInstance may follow)",
                v = self.version
            )))
        } else {
            Ok(())
        }
    }

    pub fn missing(&self, function: &'static str) -> FmuError {
        FmuError::MissingFunction {
            instance: self.name.clone(),
            function,
        }
    }

    pub fn other(&self, message: String) -> FmuError {
        FmuError::Other {
            instance: self.name.clone(),
            message,
        }
    }

    /// Refuses any call after a Fatal status.
    #[inline]
    pub fn alive(&self, function: &'static str) -> Result<(), FmuError> {
        if self.fatal {
            Err(self.dead(function))
        } else {
            Ok(())
        }
    }

    #[cold]
    #[inline(never)]
    fn dead(&self, function: &'static str) -> FmuError {
        self.other(format!(
            "{function}: not called, the FMU reported {}Fatal earlier",
            self.version
        ))
    }

    /// The function to call, once the instance is alive and the FMU exports it.
    pub fn prepare<F: Copy>(&self, function: &'static str, f: Option<F>) -> Result<F, FmuError> {
        self.alive(function)?;
        f.ok_or_else(|| self.missing(function))
    }

    /// As [`Guard::prepare`], for a getter or setter of `values` values for `vrs` value
    /// references (which must be as many).
    pub fn prepare_values<F: Copy>(
        &self,
        function: &'static str,
        f: Option<F>,
        vrs: usize,
        values: usize,
    ) -> Result<F, FmuError> {
        super::check_len(&self.name, function, vrs, values)?;
        self.prepare(function, f)
    }

    /// Calls `f` through `call` (which makes the C call) and checks its status.
    pub fn call<F: Copy>(
        &mut self,
        function: &'static str,
        f: Option<F>,
        call: impl FnOnce(F) -> c_int,
    ) -> Result<(), FmuError> {
        let f = self.prepare(function, f)?;
        let status = call(f);
        self.check(function, status)
    }

    /// Refuses a call the model description does not allow (`allowed` = its flag).
    pub fn require(
        &self,
        function: &'static str,
        allowed: bool,
        flag: &str,
    ) -> Result<(), FmuError> {
        if allowed {
            Ok(())
        } else {
            Err(self.other(format!("{function}: the FMU does not declare {flag}")))
        }
    }

    fn known_state(&self, state: SavedState) -> Result<usize, FmuError> {
        self.states
            .iter()
            .position(|p| *p as usize == state.0)
            .ok_or_else(|| self.other(format!("unknown saved state {:#x}", state.0)))
    }

    fn add_state(&mut self, p: RawState) -> SavedState {
        self.states.push(p);
        SavedState(p as usize)
    }

    /// Get-FMU-state: a new state of `instance` (`allowed`: the FMU declares the
    /// capability).
    pub fn save_state(
        &mut self,
        fns: &StateFns,
        instance: *mut c_void,
        allowed: bool,
    ) -> Result<SavedState, FmuError> {
        let n = fns.names;
        let f = self.prepare(n.get, fns.get)?;
        self.require(n.get, allowed, n.get_set_flag)?;
        let mut state: RawState = std::ptr::null_mut();
        // SAFETY: the standard's signature; a null state asks the FMU to allocate one.
        let status = unsafe { f(instance, &mut state) };
        self.check(n.get, status)?;
        Ok(self.add_state(state))
    }

    /// Set-FMU-state with a state this instance made and has not freed.
    pub fn restore_state(
        &mut self,
        fns: &StateFns,
        instance: *mut c_void,
        state: SavedState,
    ) -> Result<(), FmuError> {
        let n = fns.names;
        let f = self.prepare(n.set, fns.set)?;
        let p = self.states[self.known_state(state)?];
        // SAFETY: a live state of this instance (checked above).
        let status = unsafe { f(instance, p) };
        self.check(n.set, status)?;
        // The instance is back in the state it was saved in, which was not Error.
        self.errored = false;
        Ok(())
    }

    /// Free-FMU-state; the state is forgotten whatever the status.
    pub fn free_state(
        &mut self,
        fns: &StateFns,
        instance: *mut c_void,
        state: SavedState,
    ) -> Result<(), FmuError> {
        let n = fns.names;
        let f = self.prepare(n.free, fns.free)?;
        let i = self.known_state(state)?;
        let mut p = self.states.swap_remove(i);
        // SAFETY: a live state of this instance (checked above), freed once.
        let status = unsafe { f(instance, &mut p) };
        self.check(n.free, status)
    }

    /// Serialize-FMU-state: asks for the size, then for the bytes.
    pub fn serialize_state(
        &mut self,
        fns: &StateFns,
        instance: *mut c_void,
        allowed: bool,
        state: SavedState,
    ) -> Result<Vec<u8>, FmuError> {
        let n = fns.names;
        self.alive(n.serialize)?;
        let size_fn = fns.size.ok_or_else(|| self.missing(n.size))?;
        let f = fns.serialize.ok_or_else(|| self.missing(n.serialize))?;
        self.require(n.serialize, allowed, n.serialize_flag)?;
        let p = self.states[self.known_state(state)?];
        let mut size = 0usize;
        // SAFETY: the standard's signature, a live state and a valid out pointer.
        let status = unsafe { size_fn(instance, p, &mut size) };
        self.check(n.size, status)?;
        let mut bytes = vec![0u8; size];
        // SAFETY: the buffer holds `size` bytes, as the FMU asked.
        let status = unsafe { f(instance, p, bytes.as_mut_ptr(), size) };
        self.check(n.serialize, status)?;
        Ok(bytes)
    }

    /// Deserialize-FMU-state: a new state of `instance` made from `bytes`.
    pub fn deserialize_state(
        &mut self,
        fns: &StateFns,
        instance: *mut c_void,
        bytes: &[u8],
    ) -> Result<SavedState, FmuError> {
        let n = fns.names;
        let f = self.prepare(n.deserialize, fns.deserialize)?;
        let mut state: RawState = std::ptr::null_mut();
        // SAFETY: the buffer holds bytes.len() bytes; a null state: the FMU allocates.
        let status = unsafe { f(instance, bytes.as_ptr(), bytes.len(), &mut state) };
        self.check(n.deserialize, status)?;
        Ok(self.add_state(state))
    }

    /// Frees every state still held (when the instance is dropped).
    pub fn free_all_states(&mut self, fns: &StateFns, instance: *mut c_void) {
        let Some(free) = fns.free else { return };
        for mut p in std::mem::take(&mut self.states) {
            // SAFETY: a state made by this instance and not yet freed.
            unsafe { free(instance, &mut p) };
        }
    }
}

type GetStateFn = unsafe extern "C" fn(*mut c_void, *mut RawState) -> c_int;
type SetStateFn = unsafe extern "C" fn(*mut c_void, RawState) -> c_int;
type StateSizeFn = unsafe extern "C" fn(*mut c_void, RawState, *mut usize) -> c_int;
// fmi2Byte is `char`, fmi3Byte `uint8_t`: the same pointer ABI.
type SerializeFn = unsafe extern "C" fn(*mut c_void, RawState, *mut u8, usize) -> c_int;
type DeserializeFn = unsafe extern "C" fn(*mut c_void, *const u8, usize, *mut RawState) -> c_int;

/// The names of the FMU-state functions and capability flags in one FMI version.
#[derive(Debug, Clone, Copy)]
pub(super) struct StateNames {
    pub get: &'static str,
    pub set: &'static str,
    pub free: &'static str,
    pub size: &'static str,
    pub serialize: &'static str,
    pub deserialize: &'static str,
    pub get_set_flag: &'static str,
    pub serialize_flag: &'static str,
}

pub(super) const FMI2_STATE: StateNames = StateNames {
    get: "fmi2GetFMUstate",
    set: "fmi2SetFMUstate",
    free: "fmi2FreeFMUstate",
    size: "fmi2SerializedFMUstateSize",
    serialize: "fmi2SerializeFMUstate",
    deserialize: "fmi2DeSerializeFMUstate",
    get_set_flag: "canGetAndSetFMUstate",
    serialize_flag: "canSerializeFMUstate",
};

pub(super) const FMI3_STATE: StateNames = StateNames {
    get: "fmi3GetFMUState",
    set: "fmi3SetFMUState",
    free: "fmi3FreeFMUState",
    size: "fmi3SerializedFMUStateSize",
    serialize: "fmi3SerializeFMUState",
    deserialize: "fmi3DeserializeFMUState",
    get_set_flag: "canGetAndSetFMUState",
    serialize_flag: "canSerializeFMUState",
};

/// The FMU-state functions (same signatures in FMI 2.0 and 3.0); `None` where the
/// binary does not export one.
#[derive(Clone, Copy)]
pub(super) struct StateFns {
    names: StateNames,
    get: Option<GetStateFn>,
    set: Option<SetStateFn>,
    free: Option<GetStateFn>,
    size: Option<StateSizeFn>,
    serialize: Option<SerializeFn>,
    deserialize: Option<DeserializeFn>,
}

/// The function `name` of an FMU binary, if it exports it.
///
/// The caller's `T` must be the standard's signature of the function of that name (every
/// use is a field of an `Api` declared from the standard's text).
pub(super) fn opt<T: Copy>(lib: &libloading::Library, name: &str) -> Option<T> {
    // SAFETY: T is the standard's signature of the function of that name (see above).
    unsafe { lib.get::<T>(name.as_bytes()) }.ok().map(|s| *s)
}

/// As [`opt`], for a function the binary must export.
pub(super) fn req<T: Copy>(
    lib: &libloading::Library,
    path: &std::path::Path,
    name: &'static str,
) -> Result<T, super::ImportError> {
    opt(lib, name).ok_or_else(|| super::ImportError::MissingRequiredFunction {
        library: path.to_path_buf(),
        function: name,
    })
}

impl StateFns {
    pub fn load(lib: &libloading::Library, names: StateNames) -> StateFns {
        StateFns {
            get: opt(lib, names.get),
            set: opt(lib, names.set),
            free: opt(lib, names.free),
            size: opt(lib, names.size),
            serialize: opt(lib, names.serialize),
            deserialize: opt(lib, names.deserialize),
            names,
        }
    }

    /// Whether states can be saved, restored and freed (`declared`: the capability flag).
    pub fn supported(&self, declared: bool) -> bool {
        declared && self.get.is_some() && self.set.is_some() && self.free.is_some()
    }
}

/// The lifecycle and FMU-state methods of `CoSimInstance`, the same in both versions:
/// exit initialization, terminate and reset through `$call` (the version's one-argument call), the state
/// methods through the [`Guard`] on the instance handle field `$handle`.
macro_rules! shared_instance_methods {
    ($handle:ident, $call:ident, $exit:literal, $terminate:literal, $reset:literal) => {
        fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
            // FMI 3.0: eventModeUsed = false, so the FMU goes straight to Step Mode.
            self.$call(self.api.exit_initialization_mode, $exit)?;
            self.phase = Phase::Stepping;
            Ok(())
        }

        fn terminate(&mut self) -> Result<(), FmuError> {
            self.guard.not_errored($terminate)?;
            self.$call(self.api.terminate, $terminate)?;
            self.phase = Phase::Terminated;
            Ok(())
        }

        fn reset(&mut self) -> Result<(), FmuError> {
            self.$call(self.api.reset, $reset)?;
            self.guard.errored = false;
            self.phase = Phase::Instantiated;
            Ok(())
        }

        fn can_save_state(&self) -> bool {
            let declared = self.declares(|c| c.can_get_and_set_fmu_state);
            self.api.state.supported(declared)
        }

        fn save_state(&mut self) -> Result<SavedState, FmuError> {
            let allowed = self.declares(|c| c.can_get_and_set_fmu_state);
            self.guard
                .save_state(&self.api.state, self.$handle, allowed)
        }

        fn restore_state(&mut self, state: SavedState) -> Result<(), FmuError> {
            self.guard
                .restore_state(&self.api.state, self.$handle, state)
        }

        fn free_state(&mut self, state: SavedState) -> Result<(), FmuError> {
            self.guard.free_state(&self.api.state, self.$handle, state)
        }

        fn serialize_state(&mut self, state: SavedState) -> Result<Vec<u8>, FmuError> {
            let allowed = self.declares(|c| c.can_serialize_fmu_state);
            self.guard
                .serialize_state(&self.api.state, self.$handle, allowed, state)
        }

        fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, FmuError> {
            self.guard
                .deserialize_state(&self.api.state, self.$handle, bytes)
        }

        fn instance_name(&self) -> &str {
            &self.guard.name
        }

        fn model_description(&self) -> &ModelDescription {
            self.fmu.model_description()
        }
    };
}
pub(super) use shared_instance_methods;

/// The instance name, the instantiation token (`token_name`: what the standard calls it)
/// and the resource location passed to either standard's instantiate function, as C
/// strings; a NUL byte in any of them is an error naming it.
pub(super) fn instantiate_strings(
    instance_name: &str,
    (token_name, token): (&str, &str),
    resources: String,
) -> Result<[CString; 3], FmuError> {
    let c_string = |text: &str, what: &str| {
        CString::new(text).map_err(|_| FmuError::Other {
            instance: instance_name.to_string(),
            message: format!("{what} contains a NUL byte"),
        })
    };
    Ok([
        c_string(instance_name, "instance name")?,
        c_string(token, token_name)?,
        c_string(&resources, "resource path")?,
    ])
}

/// A typed getter of either standard, called on one value per value reference: FMI 2.0's
/// `(c, vr, nvr, values)` and FMI 3.0's `(instance, vr, nvr, values, nValues)` (scalars
/// only, so `nValues = nvr`). The [`Guard`]'s value methods below are written once over it.
pub(super) trait GetValues<C>: Copy {
    /// # Safety
    /// `instance` is a live instance of the FMU that exported `self`, and `out` holds
    /// `vrs.len()` elements.
    unsafe fn get(self, instance: *mut c_void, vrs: &[u32], out: *mut C) -> c_int;
}

/// A typed setter of either standard; see [`GetValues`].
pub(super) trait SetValues<C>: Copy {
    /// # Safety
    /// `instance` is a live instance of the FMU that exported `self`, and `values` holds
    /// `vrs.len()` elements.
    unsafe fn set(self, instance: *mut c_void, vrs: &[u32], values: *const C) -> c_int;
}

impl<C> GetValues<C> for unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut C) -> c_int {
    unsafe fn get(self, instance: *mut c_void, vrs: &[u32], out: *mut C) -> c_int {
        // SAFETY: forwarded from the caller (live instance, `out` holds vrs.len() values).
        unsafe { self(instance, vrs.as_ptr(), vrs.len(), out) }
    }
}

impl<C> GetValues<C>
    for unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut C, usize) -> c_int
{
    unsafe fn get(self, instance: *mut c_void, vrs: &[u32], out: *mut C) -> c_int {
        // SAFETY: forwarded from the caller; scalars only, so nValues = nvr.
        unsafe { self(instance, vrs.as_ptr(), vrs.len(), out, vrs.len()) }
    }
}

impl<C> SetValues<C> for unsafe extern "C" fn(*mut c_void, *const u32, usize, *const C) -> c_int {
    unsafe fn set(self, instance: *mut c_void, vrs: &[u32], values: *const C) -> c_int {
        // SAFETY: forwarded from the caller (live instance, vrs.len() values).
        unsafe { self(instance, vrs.as_ptr(), vrs.len(), values) }
    }
}

impl<C> SetValues<C>
    for unsafe extern "C" fn(*mut c_void, *const u32, usize, *const C, usize) -> c_int
{
    unsafe fn set(self, instance: *mut c_void, vrs: &[u32], values: *const C) -> c_int {
        // SAFETY: forwarded from the caller; scalars only, so nValues = nvr.
        unsafe { self(instance, vrs.as_ptr(), vrs.len(), values, vrs.len()) }
    }
}

/// The typed getters and setters of both standards, given the function already resolved
/// (by [`Guard::prepare_values`] or the FMI 3.0 per-type dispatch) and a live instance.
/// Each checks the lengths itself, so its single C call is sound on its own.
impl Guard {
    /// Values whose C type is the carrier type: the FMU writes straight into `out`.
    pub fn get_direct<C>(
        &mut self,
        function: &'static str,
        f: impl GetValues<C>,
        instance: *mut c_void,
        vrs: &[u32],
        out: &mut [C],
    ) -> Result<(), FmuError> {
        super::check_len(&self.name, function, vrs.len(), out.len())?;
        // SAFETY: live instance (caller); `out` holds vrs.len() elements (checked above).
        let status = unsafe { f.get(instance, vrs, out.as_mut_ptr()) };
        self.check(function, status)
    }

    /// Values whose C type is the carrier type, passed straight from `values`.
    pub fn set_direct<C>(
        &mut self,
        function: &'static str,
        f: impl SetValues<C>,
        instance: *mut c_void,
        vrs: &[u32],
        values: &[C],
    ) -> Result<(), FmuError> {
        super::check_len(&self.name, function, vrs.len(), values.len())?;
        // SAFETY: live instance (caller); `values` holds vrs.len() elements (checked above).
        let status = unsafe { f.set(instance, vrs, values.as_ptr()) };
        self.check(function, status)
    }

    /// Values of another C type: read into `scratch`, then converted into `out` (only
    /// after a successful call).
    pub fn get_converted<C: Copy + Default, T>(
        &mut self,
        function: &'static str,
        f: impl GetValues<C>,
        instance: *mut c_void,
        vrs: &[u32],
        (out, scratch): (&mut [T], &mut Vec<C>),
        convert: impl Fn(C) -> T,
    ) -> Result<(), FmuError> {
        super::check_len(&self.name, function, vrs.len(), out.len())?;
        scratch.clear();
        scratch.resize(vrs.len(), C::default());
        // SAFETY: live instance (caller); `scratch` holds vrs.len() elements.
        let status = unsafe { f.get(instance, vrs, scratch.as_mut_ptr()) };
        self.check(function, status)?;
        for (o, v) in out.iter_mut().zip(scratch.iter()) {
            *o = convert(*v);
        }
        Ok(())
    }

    /// Values of another C type: converted into `scratch` first; a value `convert` cannot
    /// represent (`None`) fails the call naming it, the value reference and `c_type`.
    #[allow(clippy::too_many_arguments)]
    pub fn set_converted<C, T: Copy + std::fmt::Display>(
        &mut self,
        function: &'static str,
        f: impl SetValues<C>,
        instance: *mut c_void,
        vrs: &[u32],
        (values, scratch): (&[T], &mut Vec<C>),
        c_type: &str,
        convert: impl Fn(T) -> Option<C>,
    ) -> Result<(), FmuError> {
        super::check_len(&self.name, function, vrs.len(), values.len())?;
        scratch.clear();
        scratch.reserve(vrs.len());
        for (vr, v) in vrs.iter().zip(values) {
            match convert(*v) {
                Some(c) => scratch.push(c),
                None => {
                    return Err(self.other(format!(
                        "{function}: value {v} for value reference {vr} does not fit {c_type}"
                    )));
                }
            }
        }
        // SAFETY: live instance (caller); `scratch` holds vrs.len() elements.
        let status = unsafe { f.set(instance, vrs, scratch.as_ptr()) };
        self.check(function, status)
    }

    /// Strings: passed as NUL-terminated copies that outlive the call.
    pub fn set_strings(
        &mut self,
        function: &'static str,
        f: impl SetValues<*const c_char>,
        instance: *mut c_void,
        vrs: &[u32],
        values: &[String],
    ) -> Result<(), FmuError> {
        super::check_len(&self.name, function, vrs.len(), values.len())?;
        let owned: Vec<CString> = values
            .iter()
            .map(|v| CString::new(v.as_str()))
            .collect::<Result<_, _>>()
            .map_err(|_| self.other(format!("{function}: a value contains a NUL byte")))?;
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: live instance (caller); `ptrs` holds vrs.len() pointers to strings that
        // live until after the call.
        let status = unsafe { f.set(instance, vrs, ptrs.as_ptr()) };
        self.check(function, status)
    }

    /// Strings: the FMU's pointers (in `scratch`) are copied at once, since the FMU owns
    /// them only until the next call into it; a null pointer reads as "".
    pub fn get_strings(
        &mut self,
        function: &'static str,
        f: impl GetValues<*const c_char>,
        instance: *mut c_void,
        vrs: &[u32],
        (out, scratch): (&mut [String], &mut Vec<*const c_char>),
    ) -> Result<(), FmuError> {
        super::check_len(&self.name, function, vrs.len(), out.len())?;
        scratch.clear();
        scratch.resize(vrs.len(), std::ptr::null());
        // SAFETY: live instance (caller); `scratch` holds vrs.len() elements.
        let status = unsafe { f.get(instance, vrs, scratch.as_mut_ptr()) };
        let result = self.check(function, status);
        if result.is_ok() {
            for (o, p) in out.iter_mut().zip(scratch.iter()) {
                o.clear();
                if !p.is_null() {
                    // SAFETY: the FMU returned a NUL-terminated string, valid until the
                    // next call into this instance.
                    o.push_str(&unsafe { CStr::from_ptr(*p) }.to_string_lossy());
                }
            }
        }
        scratch.clear();
        result
    }
}
