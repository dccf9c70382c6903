//! The FMU-state entry points (get, set, free, serialized size, serialize, deserialize),
//! written once for both standards. `fmi2.rs` and `fmi3.rs` forward to these with their
//! function names ([`FMI2`], [`FMI3`]); the only behavioural difference between the
//! standards is named in [`StateCalls::deserialize_reuses`].

use crate::ffi::{out, slice, slice_mut};
use crate::guard::with_instance;
use crate::instance::{Instance, Standard, Status};
use crate::model::FmuModel;
use crate::states::Call;
use std::ffi::c_void;

/// One standard's spelling of the FMU-state calls.
pub(crate) struct StateCalls {
    pub standard: Standard,
    pub get: &'static str,
    pub set: &'static str,
    pub free: &'static str,
    pub size: &'static str,
    pub serialize: &'static str,
    pub deserialize: &'static str,
    /// FMI 2.0's `fmi2FMUstate` / FMI 3.0's `fmi3FMUState`, for messages.
    pub noun: &'static str,
    /// FMI 2.0 hosts may pass a previous state to `fmi2DeSerializeFMUstate` for reuse; it
    /// is freed and replaced. FMI 3.0 hosts pass an output slot, which is only written.
    pub deserialize_reuses: bool,
}

pub(crate) const FMI2: StateCalls = StateCalls {
    standard: Standard::Fmi2,
    get: "fmi2GetFMUstate",
    set: "fmi2SetFMUstate",
    free: "fmi2FreeFMUstate",
    size: "fmi2SerializedFMUstateSize",
    serialize: "fmi2SerializeFMUstate",
    deserialize: "fmi2DeSerializeFMUstate",
    noun: "FMUstate",
    deserialize_reuses: true,
};

pub(crate) const FMI3: StateCalls = StateCalls {
    standard: Standard::Fmi3,
    get: "fmi3GetFMUState",
    set: "fmi3SetFMUState",
    free: "fmi3FreeFMUState",
    size: "fmi3SerializedFMUStateSize",
    serialize: "fmi3SerializeFMUState",
    deserialize: "fmi3DeserializeFMUState",
    noun: "FMUState",
    deserialize_reuses: false,
};

/// # Safety
/// `c` NULL or an instance of `M` for `calls.standard`; `state` NULL or a writable slot
/// holding NULL or a state of this model.
pub(crate) unsafe fn get<M: FmuModel>(
    c: *mut c_void,
    calls: &StateCalls,
    state: *mut *mut c_void,
) -> Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(calls.get, Call::FmuState) {
            return s;
        }
        // SAFETY: `state` is the host's output slot (caller contract).
        let Some(slot) = (unsafe { out(state) }) else {
            return inst.fail(&format!("{}: {} is NULL", calls.get, calls.noun));
        };
        // SAFETY: the slot holds NULL or a state of this model (caller contract).
        unsafe { inst.save_state(slot) };
        Status::Ok
    };
    // SAFETY: `c` is NULL or an instance of `M` (caller contract).
    unsafe { with_instance::<M>(c, calls.standard, calls.get, body) }
}

/// # Safety
/// `c` as for [`get`]; `state` NULL or a state of this model.
pub(crate) unsafe fn set<M: FmuModel>(
    c: *mut c_void,
    calls: &StateCalls,
    state: *mut c_void,
) -> Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(calls.set, Call::FmuState) {
            return s;
        }
        // SAFETY: `state` is NULL or a state of this model (caller contract).
        match unsafe { inst.state_ref(calls.set, state) } {
            Ok(s) => {
                inst.restore_state(s);
                Status::Ok
            }
            Err(s) => s,
        }
    };
    // SAFETY: `c` is NULL or an instance of `M` (caller contract).
    unsafe { with_instance::<M>(c, calls.standard, calls.set, body) }
}

/// # Safety
/// `c` as for [`get`]; `state` NULL or a writable slot holding NULL or a state of this
/// model.
pub(crate) unsafe fn free<M: FmuModel>(
    c: *mut c_void,
    calls: &StateCalls,
    state: *mut *mut c_void,
) -> Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(calls.free, Call::FmuState) {
            return s;
        }
        // SAFETY: `state` is the host's slot (caller contract).
        let Some(slot) = (unsafe { out(state) }) else {
            return inst.fail(&format!("{}: {} is NULL", calls.free, calls.noun));
        };
        // SAFETY: the slot holds NULL or a state of this model (caller contract).
        unsafe { inst.free_state(calls.free, slot) }
    };
    // SAFETY: `c` is NULL or an instance of `M` (caller contract).
    unsafe { with_instance::<M>(c, calls.standard, calls.free, body) }
}

/// # Safety
/// `c` as for [`get`]; `state` NULL or a state of this model; `size` NULL or writable.
pub(crate) unsafe fn serialized_size<M: FmuModel>(
    c: *mut c_void,
    calls: &StateCalls,
    state: *mut c_void,
    size: *mut usize,
) -> Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(calls.size, Call::FmuState) {
            return s;
        }
        // SAFETY: `size` is the host's output (caller contract).
        let Some(size) = (unsafe { out(size) }) else {
            return inst.fail(&format!("{}: size is NULL", calls.size));
        };
        // SAFETY: `state` is NULL or a state of this model (caller contract).
        let s = match unsafe { inst.state_ref(calls.size, state) } {
            Ok(s) => s,
            Err(st) => return st,
        };
        match inst.serialize_state(s) {
            Ok(bytes) => {
                *size = bytes.len();
                Status::Ok
            }
            Err(e) => inst.fail(&format!("{}: {e}", calls.size)),
        }
    };
    // SAFETY: `c` is NULL or an instance of `M` (caller contract).
    unsafe { with_instance::<M>(c, calls.standard, calls.size, body) }
}

/// # Safety
/// `c` as for [`get`]; `state` NULL or a state of this model; `bytes` NULL or `size`
/// writable bytes.
pub(crate) unsafe fn serialize<M: FmuModel>(
    c: *mut c_void,
    calls: &StateCalls,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(calls.serialize, Call::FmuState) {
            return s;
        }
        // SAFETY: `state` is NULL or a state of this model (caller contract).
        let s = match unsafe { inst.state_ref(calls.serialize, state) } {
            Ok(s) => s,
            Err(st) => return st,
        };
        let data = match inst.serialize_state(s) {
            Ok(d) => d,
            Err(e) => return inst.fail(&format!("{}: {e}", calls.serialize)),
        };
        if data.len() > size {
            return inst.fail(&format!(
                "{}: buffer of {size} bytes is smaller than the state ({} bytes)",
                calls.serialize,
                data.len()
            ));
        }
        // SAFETY: `bytes` holds `size` ≥ data.len() writable bytes (caller contract).
        let Some(buffer) = (unsafe { slice_mut(bytes, data.len()) }) else {
            return inst.fail(&format!("{}: serializedState is NULL", calls.serialize));
        };
        buffer.copy_from_slice(&data);
        Status::Ok
    };
    // SAFETY: `c` is NULL or an instance of `M` (caller contract).
    unsafe { with_instance::<M>(c, calls.standard, calls.serialize, body) }
}

/// # Safety
/// `c` as for [`get`]; `bytes` NULL or `size` readable bytes; `state` NULL or a writable
/// slot (for FMI 2.0: holding NULL or a state of this model).
pub(crate) unsafe fn deserialize<M: FmuModel>(
    c: *mut c_void,
    calls: &StateCalls,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = inst.require(calls.deserialize, Call::FmuState) {
            return s;
        }
        // SAFETY: `state` is the host's output slot (caller contract).
        let Some(slot) = (unsafe { out(state) }) else {
            return inst.fail(&format!("{}: {} is NULL", calls.deserialize, calls.noun));
        };
        // SAFETY: `bytes` holds `size` readable bytes (caller contract).
        let Some(data) = (unsafe { slice(bytes, size) }) else {
            return inst.fail(&format!("{}: serializedState is NULL", calls.deserialize));
        };
        match inst.deserialize_state(data) {
            Ok(s) => {
                if calls.deserialize_reuses && !slot.is_null() {
                    // SAFETY: an FMI 2.0 slot holds NULL or a state of this model.
                    let st = unsafe { inst.free_state(calls.deserialize, slot) };
                    if st != Status::Ok {
                        return st;
                    }
                }
                *slot = Instance::<M>::boxed_state(s);
                Status::Ok
            }
            Err(e) => inst.fail(&format!("{}: {e}", calls.deserialize)),
        }
    };
    // SAFETY: `c` is NULL or an instance of `M` (caller contract).
    unsafe { with_instance::<M>(c, calls.standard, calls.deserialize, body) }
}
