//! The parts of an FMI 2.0 / 3.0 `modelDescription.xml` the master relies on.
//!
//! These types are version-neutral: the FMI 2.0 `Real`/`Integer`/`Enumeration` and the FMI 3.0
//! `Float32`/`Float64`/`Int8`…`UInt64`/`Enumeration` variables are all mapped onto the four
//! value kinds the master exchanges over connections ([`ValueKind`]), while the exact declared
//! type is kept in [`ScalarVariable::declared_type`] so the import layer calls the right getter.

use serde::Serialize;

// The FMI vocabulary (which standard; causality, variability, initial) is shared with the
// exporter `fmu-export`, so the words an FMU is written with and read with are one
// definition (crate `fmi-schema`, with their XML spellings and `FromStr`).
pub use fmi_schema::{Causality, FmiVersion, Initial, Variability};

/// The exact type a variable is declared with in its modelDescription.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum DeclaredType {
    // FMI 2.0
    Real,
    Integer,
    // shared
    Boolean,
    String,
    Enumeration,
    // FMI 3.0
    Float32,
    Float64,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Binary,
    Clock,
}

/// The value kinds the master exchanges over connections and logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum ValueKind {
    /// Real / Float32 / Float64, carried as f64.
    Real,
    /// Integer / Int* / UInt* / Enumeration, carried as i64.
    Integer,
    Boolean,
    String,
    /// Binary and Clock variables: parsed and listed, never connected or logged.
    Other,
}

impl DeclaredType {
    pub fn kind(self) -> ValueKind {
        use DeclaredType::*;
        match self {
            Real | Float32 | Float64 => ValueKind::Real,
            Integer | Enumeration | Int8 | UInt8 | Int16 | UInt16 | Int32 | UInt32 | Int64
            | UInt64 => ValueKind::Integer,
            Boolean => ValueKind::Boolean,
            String => ValueKind::String,
            Binary | Clock => ValueKind::Other,
        }
    }
}

/// A start value as written in the XML (already parsed to the variable's kind).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum StartValue {
    Real(f64),
    Integer(i64),
    Boolean(bool),
    String(String),
}

#[derive(Debug, Clone, Serialize)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub declared_type: DeclaredType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Option<StartValue>,
    pub description: Option<String>,
    /// Unit name (resolved through `declaredType` where the variable has none of its own).
    pub unit: Option<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Line in modelDescription.xml, for error messages.
    pub line: u32,
}

/// A `<BaseUnit>`-annotated unit from `<UnitDefinitions>`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct UnitDefinition {
    pub name: String,
    /// SI base-unit exponents kg, m, s, A, K, mol, cd, rad.
    pub exponents: [i32; 8],
    pub factor: f64,
    pub offset: f64,
    pub display_units: Vec<DisplayUnit>,
}

#[derive(Debug, Clone, Serialize)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
}

/// One `<Output>`/`<InitialUnknown>` entry of `<ModelStructure>`.
#[derive(Debug, Clone, Serialize)]
pub struct Unknown {
    pub value_reference: u32,
    /// `None` means "depends on everything" (no `dependencies` attribute);
    /// `Some(vec![])` means "depends on nothing".
    pub dependencies: Option<Vec<u32>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct CoSimulationCapabilities {
    pub model_identifier: String,
    pub can_handle_variable_communication_step_size: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub can_interpolate_inputs: bool,
    pub can_be_instantiated_only_once_per_process: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ModelDescription {
    pub fmi_version: FmiVersion,
    pub model_name: String,
    /// FMI 2.0 `guid` / FMI 3.0 `instantiationToken`.
    pub instantiation_token: String,
    pub description: Option<String>,
    pub generation_tool: Option<String>,
    /// `None` when the FMU has no Co-Simulation interface.
    pub co_simulation: Option<CoSimulationCapabilities>,
    pub default_experiment: Option<DefaultExperiment>,
    pub unit_definitions: Vec<UnitDefinition>,
    pub log_categories: Vec<String>,
    pub variables: Vec<ScalarVariable>,
    pub outputs: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
}

impl ModelDescription {
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }
}
