//! The version-neutral interface the system layer drives: one co-simulation instance of an
//! FMU. The import layer implements it for FMI 2.0 and FMI 3.0 binaries; tests implement it
//! with plain Rust models.
//!
//! Errors name the instance, the FMI function and the status, so a failing run tells the
//! user which FMU failed where.

use crate::model_description::ModelDescription;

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

/// One instantiated co-simulation FMU.
///
/// Not `Sync`: FMI forbids concurrent calls into one instance; methods take `&mut self`.
pub trait CoSimInstance: Send {
    fn instance_name(&self) -> &str;
    fn model_description(&self) -> &ModelDescription;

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
