//! The contract between a model crate and the export layer.

use crate::variables::Variable;
use serde::{Serialize, de::DeserializeOwned};

/// A parameter outside its allowed range, reported at `ExitInitializationMode` (or when a
/// tunable parameter is set) with the variable's name and the allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter `{name}` = {value} is invalid: {allowed}")]
pub struct ParamError {
    pub name: &'static str,
    pub value: f64,
    pub allowed: String,
}

impl ParamError {
    pub fn new(name: &'static str, value: f64, allowed: impl Into<String>) -> Self {
        ParamError {
            name,
            value,
            allowed: allowed.into(),
        }
    }
}

/// Convert a physics crate's parameter error — any struct with the fields `name:
/// &'static str`, `value: f64` and `allowed: String`, such as `sea_physics::ParamError` —
/// into the export layer's [`ParamError`]: `.map_err(|e| fmu_export::param_error!(e))`.
/// One helper for every model crate (the physics crates stay free of FMI types).
#[macro_export]
macro_rules! param_error {
    ($e:expr) => {{
        let e = $e;
        $crate::ParamError::new(e.name, e.value, e.allowed)
    }};
}

/// A failure inside the model (not a misuse of the FMI API).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("{0}")]
    Failed(String),
}

/// What a communication step ended with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepResult {
    /// The step reached `t + h`.
    Complete,
    /// The step was rejected; the FMU state is as before the step (FMI `Discard`).
    Discard,
    /// The model asks the master to stop the simulation (e.g. a latched safety fault that
    /// should end a run).
    Terminate,
}

/// Log message categories declared in every modelDescription.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogCategory {
    Events,
    Warning,
    Discard,
    Error,
    Fatal,
    /// Every FMI call, for tracing a host's call sequence.
    Calls,
}

impl LogCategory {
    pub const ALL: [LogCategory; 6] = [
        LogCategory::Events,
        LogCategory::Warning,
        LogCategory::Discard,
        LogCategory::Error,
        LogCategory::Fatal,
        LogCategory::Calls,
    ];

    pub fn name(self) -> &'static str {
        match self {
            LogCategory::Events => "logEvents",
            LogCategory::Warning => "logStatusWarning",
            LogCategory::Discard => "logStatusDiscard",
            LogCategory::Error => "logStatusError",
            LogCategory::Fatal => "logStatusFatal",
            LogCategory::Calls => "logCalls",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            LogCategory::Events => "Model events (mode changes, warnings raised by the model)",
            LogCategory::Warning => "Calls that return a warning",
            LogCategory::Discard => "Calls that return discard",
            LogCategory::Error => "Calls that return an error",
            LogCategory::Fatal => "Calls that return fatal",
            LogCategory::Calls => "Every FMI function call",
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }

    pub fn from_name(name: &str) -> Option<LogCategory> {
        LogCategory::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// What a model may do while it runs: log, and find its resources.
pub struct Context<'a> {
    pub(crate) messages: &'a mut Vec<(LogCategory, String)>,
    pub(crate) resource_dir: Option<&'a std::path::Path>,
    pub(crate) instance_name: &'a str,
}

impl Context<'_> {
    /// A model event (e.g. "thermal envelope exceeded"); logged under `logEvents`.
    pub fn event(&mut self, message: impl Into<String>) {
        self.messages.push((LogCategory::Events, message.into()));
    }
    /// A warning: logged under `logStatusWarning`, and the FMI call returns Warning.
    pub fn warn(&mut self, message: impl Into<String>) {
        self.messages.push((LogCategory::Warning, message.into()));
    }
    /// The FMU's `resources/` directory, when the host gave one.
    pub fn resource_dir(&self) -> Option<&std::path::Path> {
        self.resource_dir
    }
    pub fn instance_name(&self) -> &str {
        self.instance_name
    }
}

/// Default experiment written into the modelDescription.
#[derive(Debug, Clone, Copy)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// A co-simulation model. Implemented by each model crate; the FMI plumbing (state machine,
/// checks, logging, FMU state) is the export layer's.
///
/// The model's whole state is its struct: `Clone` is `GetFMUstate`, serde is
/// `SerializeFMUstate`. Parameters and inputs are written through the variable table's
/// setters; outputs are read through its getters after [`FmuModel::update_outputs`].
pub trait FmuModel: Clone + Serialize + DeserializeOwned + Send + 'static {
    /// `modelIdentifier`: the binary's file name and the FMU's name.
    const MODEL_IDENTIFIER: &'static str;
    /// FMI 2.0 `guid` / FMI 3.0 `instantiationToken`. Change it whenever the variable table
    /// or the model's state layout changes: saved FMU states carry a tag derived from it.
    const INSTANTIATION_TOKEN: &'static str;
    /// One-line model description for the modelDescription.
    const DESCRIPTION: &'static str;
    /// Body of `documentation/index.html` (HTML fragment): equations, parameter sources.
    const DOCUMENTATION_HTML: &'static str;
    const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {
        start_time: 0.0,
        stop_time: 1.0,
        step_size: 1e-3,
    };

    /// `true` when [`FmuModel::do_step`] ends with the outputs already computed from the
    /// state it reached and the current inputs — exactly what
    /// [`FmuModel::update_outputs`] would compute then — so the export layer skips its own
    /// refresh after every step (the finiteness check of the outputs still runs). Default
    /// `false`: the layer calls `update_outputs` after each step.
    const STEP_UPDATES_OUTPUTS: bool = false;

    /// A fresh instance holding every variable's start value.
    fn new() -> Self;

    /// The variable table (value reference 0 is reserved for `time`).
    fn variables() -> &'static [Variable<Self>];

    /// Check every parameter; called at `ExitInitializationMode` and after a tunable
    /// parameter is set. Name the offending variable and its allowed range.
    fn validate(&self) -> Result<(), ParamError>;

    /// Check what [`FmuModel::validate`] cannot see in a state read back by
    /// `DeserializeFMUState` (saved after initialization): e.g. that the physics component
    /// was built from the parameters the model declares. The export layer has already
    /// checked the checksum, every declared range, finiteness and `validate`. Default:
    /// nothing more to check.
    fn validate_state(&self) -> Result<(), ModelError> {
        Ok(())
    }

    /// Called once at `ExitInitializationMode`, after `validate`, to derive the internal
    /// state from the parameters (e.g. load a resource file, set initial angles).
    fn initialize(&mut self, _ctx: &mut Context) -> Result<(), ModelError> {
        Ok(())
    }

    /// Recompute the outputs from the current inputs and state (direct feedthrough). The
    /// export layer calls it lazily, before any getter, whenever an input or parameter
    /// changed since the last call.
    fn update_outputs(&mut self) {}

    /// Advance from `t` to `t + h`. The model sub-steps internally with its own fixed step,
    /// so the result does not depend on how a run is cut into communication steps.
    fn do_step(&mut self, ctx: &mut Context, t: f64, h: f64) -> Result<StepResult, ModelError>;
}
