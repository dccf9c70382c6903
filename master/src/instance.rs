//! The version-neutral interface the system layer drives: one co-simulation instance of an
//! FMU. The import layer implements it for FMI 2.0 and FMI 3.0 binaries; tests implement it
//! with plain Rust models.
//!
//! Errors name the instance, the FMI function and the status, so a failing run tells the
//! user which FMU failed where.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::model_description::{DeclaredType, ModelDescription, ValueKind};

/// Outcome of a successful (or discarded) `doStep`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOutcome {
    /// The step completed to `t + h`.
    Completed,
    /// The FMU rejected the step (FMI `Discard`); it may be retried after a state restore.
    Discarded,
    /// The FMU asked to end the simulation (FMI 3.0 `terminateSimulation`, FMI 2.0
    /// `fmi2Terminated` status).
    Terminate,
}

#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    #[error("{instance}: {function} returned {status}")]
    Status {
        instance: String,
        function: &'static str,
        status: &'static str,
    },
    #[error("{instance}: the FMU does not export {function}, which this run needs")]
    MissingFunction {
        instance: String,
        function: &'static str,
    },
    #[error("{instance}: {message}")]
    Other { instance: String, message: String },
}

/// An opaque saved FMU state. Freed with the instance that made it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SavedState(pub usize);

/// Who checked a [`CheckedVrs`]: a number unique to one live instance of this process.
/// The import layer's instances take one each ([`InstanceId::fresh`]); a list checked by
/// one instance is not trusted by another (it would check it again).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct InstanceId(u64);

impl InstanceId {
    /// Nobody: a list that was not checked ([`CheckedVrs::unchecked`]).
    const NONE: InstanceId = InstanceId(0);

    pub(crate) fn fresh() -> InstanceId {
        static NEXT: AtomicU64 = AtomicU64::new(1);
        InstanceId(NEXT.fetch_add(1, Ordering::Relaxed))
    }
}

/// What an instance found when it checked a value-reference list.
#[derive(Debug, Clone)]
pub(crate) enum Resolved {
    /// Not checked (an instance without a checking constructor, or an empty list): the
    /// `*_checked` accessors take the generic, checking path.
    Unchecked,
    /// Every reference is a variable of this declared type.
    Uniform(DeclaredType),
    /// Variables of several declared types of one value kind (FMI 3.0 Int8 and
    /// Enumeration outputs read with one `get_integer`, say): the generic path, which
    /// remembers the list's split by type, serves it.
    Mixed,
}

/// A value-reference list of one value kind that one instance has checked once — every
/// reference a variable of that kind, and the declared type they share — so that the
/// `*_checked` accessors of [`CoSimInstance`] pass it to the FMU without looking at it
/// again. A master asks for the same few lists every step: checking them when the run is
/// built moves a wrong reference's error to that moment and takes the per-call check
/// (hundreds of comparisons per macro step) out of the step.
///
/// Only [`CoSimInstance::check_vrs`] makes one that skips checks, and an instance trusts
/// only the lists it checked itself; any other list, a buffer of another length or an
/// accessor of another kind falls back to the generic accessor, which checks as always.
#[derive(Debug, Clone)]
pub struct CheckedVrs {
    vrs: Box<[u32]>,
    kind: ValueKind,
    checker: InstanceId,
    resolved: Resolved,
}

impl CheckedVrs {
    /// A list nobody checked: its accessors take the generic path (the default of
    /// [`CoSimInstance::check_vrs`], for instances that check every call anyway).
    pub fn unchecked(kind: ValueKind, vrs: &[u32]) -> CheckedVrs {
        CheckedVrs {
            vrs: vrs.into(),
            kind,
            checker: InstanceId::NONE,
            resolved: Resolved::Unchecked,
        }
    }

    /// A list `checker` checked (the import layer's validating constructors only).
    pub(crate) fn checked(
        checker: InstanceId,
        kind: ValueKind,
        vrs: &[u32],
        resolved: Resolved,
    ) -> CheckedVrs {
        CheckedVrs {
            vrs: vrs.into(),
            kind,
            checker,
            resolved,
        }
    }

    pub fn vrs(&self) -> &[u32] {
        &self.vrs
    }

    pub fn len(&self) -> usize {
        self.vrs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.vrs.is_empty()
    }

    pub fn kind(&self) -> ValueKind {
        self.kind
    }

    /// The declared type of every reference, if instance `me` checked this list for
    /// `kind` and a buffer of `values` values matches it; `None` sends the call down the
    /// generic, checking path.
    #[inline]
    pub(crate) fn uniform_for(
        &self,
        me: InstanceId,
        kind: ValueKind,
        values: usize,
    ) -> Option<DeclaredType> {
        match self.resolved {
            Resolved::Uniform(ty)
                if self.checker == me && self.kind == kind && self.vrs.len() == values =>
            {
                Some(ty)
            }
            _ => None,
        }
    }
}

/// One instantiated co-simulation FMU.
///
/// Not `Sync`: FMI forbids concurrent calls into one instance; methods take `&mut self`.
pub trait CoSimInstance: Send {
    fn instance_name(&self) -> &str;
    fn model_description(&self) -> &ModelDescription;

    /// Checks once that every reference of `vrs` is a variable of value kind `kind` of
    /// this instance, for the `*_checked` accessors (see [`CheckedVrs`]); a wrong
    /// reference is an error naming it. The default checks nothing (its accessors then
    /// check every call through the generic ones).
    fn check_vrs(&mut self, kind: ValueKind, vrs: &[u32]) -> Result<CheckedVrs, FmuError> {
        Ok(CheckedVrs::unchecked(kind, vrs))
    }
    /// [`CoSimInstance::set_real`] of a list checked by [`CoSimInstance::check_vrs`].
    fn set_real_checked(&mut self, vrs: &CheckedVrs, values: &[f64]) -> Result<(), FmuError> {
        self.set_real(vrs.vrs(), values)
    }
    /// [`CoSimInstance::get_real`] of a list checked by [`CoSimInstance::check_vrs`].
    fn get_real_checked(&mut self, vrs: &CheckedVrs, values: &mut [f64]) -> Result<(), FmuError> {
        self.get_real(vrs.vrs(), values)
    }
    /// [`CoSimInstance::set_integer`] of a list checked by [`CoSimInstance::check_vrs`].
    fn set_integer_checked(&mut self, vrs: &CheckedVrs, values: &[i64]) -> Result<(), FmuError> {
        self.set_integer(vrs.vrs(), values)
    }
    /// [`CoSimInstance::get_integer`] of a list checked by [`CoSimInstance::check_vrs`].
    fn get_integer_checked(
        &mut self,
        vrs: &CheckedVrs,
        values: &mut [i64],
    ) -> Result<(), FmuError> {
        self.get_integer(vrs.vrs(), values)
    }
    /// [`CoSimInstance::set_boolean`] of a list checked by [`CoSimInstance::check_vrs`].
    fn set_boolean_checked(&mut self, vrs: &CheckedVrs, values: &[bool]) -> Result<(), FmuError> {
        self.set_boolean(vrs.vrs(), values)
    }
    /// [`CoSimInstance::get_boolean`] of a list checked by [`CoSimInstance::check_vrs`].
    fn get_boolean_checked(
        &mut self,
        vrs: &CheckedVrs,
        values: &mut [bool],
    ) -> Result<(), FmuError> {
        self.get_boolean(vrs.vrs(), values)
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError>;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError>;
    fn set_integer(&mut self, vrs: &[u32], values: &[i64]) -> Result<(), FmuError>;
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i64]) -> Result<(), FmuError>;
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError>;
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError>;
    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), FmuError>;
    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError>;
    /// FMI 3.0 `Binary` variables (never connected or logged by the master). The default
    /// implementation refuses: FMI 2.0 and plain-Rust instances have no binary variables.
    fn set_binary(&mut self, vrs: &[u32], values: &[Vec<u8>]) -> Result<(), FmuError> {
        let _ = (vrs, values);
        Err(FmuError::Other {
            instance: self.instance_name().to_string(),
            message: "this instance has no Binary variables".into(),
        })
    }
    fn get_binary(&mut self, vrs: &[u32], values: &mut [Vec<u8>]) -> Result<(), FmuError> {
        let _ = (vrs, values);
        Err(FmuError::Other {
            instance: self.instance_name().to_string(),
            message: "this instance has no Binary variables".into(),
        })
    }

    /// FMI 2.0: `fmi2SetupExperiment` + `fmi2EnterInitializationMode`;
    /// FMI 3.0: `fmi3EnterInitializationMode`.
    fn enter_initialization_mode(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), FmuError>;
    fn exit_initialization_mode(&mut self) -> Result<(), FmuError>;
    fn do_step(&mut self, current_time: f64, step_size: f64) -> Result<StepOutcome, FmuError>;
    fn terminate(&mut self) -> Result<(), FmuError>;
    fn reset(&mut self) -> Result<(), FmuError>;

    /// Whether `save_state`/`restore_state` work (declared `canGetAndSetFMUstate`).
    fn can_save_state(&self) -> bool;
    fn save_state(&mut self) -> Result<SavedState, FmuError>;
    fn restore_state(&mut self, state: SavedState) -> Result<(), FmuError>;
    fn free_state(&mut self, state: SavedState) -> Result<(), FmuError>;
    /// Serialized bytes of a saved state (declared `canSerializeFMUstate`).
    fn serialize_state(&mut self, state: SavedState) -> Result<Vec<u8>, FmuError>;
    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, FmuError>;
}
