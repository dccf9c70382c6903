//! The system layer: a flattened SSP description bound to loaded models and validated.
//!
//! [`System::from_spec`] is where SSD names meet model descriptions. Every check that
//! needs both happens here — variables that do not exist, causality and type mismatches,
//! parameter bindings to outputs, unit conversions — and all problems are collected, so
//! `exocosim check` lists every mistake in one go instead of one per run.

mod build;
#[cfg(any(test, feature = "testing"))]
pub mod mock;

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::instance::{CoSimInstance, FmuError};
use crate::model_description::{
    Causality, Initial, ModelDescription, ScalarVariable, StartValue, UnitDefinition, ValueKind,
    Variability,
};
use crate::ssp::{Affine, SspError, SystemSpec};

/// A loaded FMU (or a mock) that can be instantiated any number of times.
pub trait Model: Send + Sync {
    fn model_description(&self) -> &ModelDescription;
    fn instantiate(
        &self,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Box<dyn CoSimInstance>, FmuError>;
}

/// Turns a component's `source` path into a [`Model`]. Errors are plain messages; the
/// system layer adds the component name and SSD location.
pub trait ModelLoader {
    fn load(&mut self, path: &Path) -> Result<Arc<dyn Model>, String>;
}

/// Index of a variable: component index and index into its `model_description().variables`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct VarRef {
    pub component: usize,
    pub variable: usize,
}

/// A value set before initialization (SSP parameter binding or `--start-value`).
#[derive(Debug, Clone)]
pub struct Binding {
    pub variable: usize,
    pub value: StartValue,
    pub origin: String,
}

pub struct Component {
    pub name: String,
    pub source: PathBuf,
    pub model: Arc<dyn Model>,
    pub step_multiple: u32,
    pub bindings: Vec<Binding>,
}

impl Component {
    pub fn model_description(&self) -> &ModelDescription {
        self.model.model_description()
    }
    pub fn variable(&self, index: usize) -> &ScalarVariable {
        &self.model_description().variables[index]
    }
}

impl fmt::Debug for Component {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Component")
            .field("name", &self.name)
            .field("source", &self.source)
            .field("step_multiple", &self.step_multiple)
            .finish()
    }
}

/// A validated, flattened connection from an output to an input.
#[derive(Debug, Clone)]
pub struct Connection {
    pub from: VarRef,
    pub to: VarRef,
    pub kind: ValueKind,
    /// Composed SSP transformations and unit conversions.
    pub transform: Affine,
    /// `file:line` of the `ssd:Connection` ending at the input.
    pub origin: String,
}

#[derive(Debug, thiserror::Error)]
pub enum SystemError {
    #[error(transparent)]
    Ssp(#[from] SspError),
    /// One or more validation errors; the message shows the first and the count.
    #[error("{}", summarize(.errors))]
    Invalid { errors: Vec<String> },
}

fn summarize(errors: &[String]) -> String {
    match errors {
        [] => "invalid system".to_owned(),
        [one] => one.clone(),
        [first, rest @ ..] => format!("{first} (and {} more errors)", rest.len()),
    }
}

impl SystemError {
    /// Every message, for `exocosim check`.
    pub fn messages(&self) -> Vec<String> {
        match self {
            SystemError::Ssp(e) => vec![e.to_string()],
            SystemError::Invalid { errors } => errors.clone(),
        }
    }
}

pub struct System {
    pub name: String,
    pub file: PathBuf,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub warnings: Vec<String>,
    /// Keeps an extracted `.ssp` alive while its FMUs are in use.
    _archive: Option<Arc<tempfile::TempDir>>,
}

impl fmt::Debug for System {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("System")
            .field("name", &self.name)
            .field("components", &self.components)
            .field("connections", &self.connections)
            .finish()
    }
}

/// Reads `path` (`.fmu`, `.ssd`, `.ssp`) and binds it with `loader`.
pub fn load(path: &Path, loader: &mut dyn ModelLoader) -> Result<System, SystemError> {
    let spec = crate::ssp::load(path)?;
    System::from_spec(spec, loader)
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
        Causality::StructuralParameter => "structuralParameter",
    }
}

pub(crate) fn kind_name(k: ValueKind) -> &'static str {
    match k {
        ValueKind::Real => "Real",
        ValueKind::Integer => "Integer",
        ValueKind::Boolean => "Boolean",
        ValueKind::String => "String",
        ValueKind::Other => "Binary/Clock",
    }
}

/// The affine map from values in unit `from` to values in unit `to`, through their common
/// SI base (`base = factor · value + offset`).
pub fn unit_conversion(from: &UnitDefinition, to: &UnitDefinition) -> Result<Affine, String> {
    if from.exponents != to.exponents {
        return Err(format!(
            "units '{}' and '{}' have different base units",
            from.name, to.name
        ));
    }
    Ok(Affine {
        factor: from.factor / to.factor,
        offset: (from.offset - to.offset) / to.factor,
    })
}

impl System {
    /// Loads every component's model and validates the wiring. Warnings end up in
    /// [`System::warnings`]; errors are all collected into [`SystemError::Invalid`].
    /// Binds a flattened SSP description to loaded models and validates it, collecting
    /// every problem.
    pub fn from_spec(
        spec: SystemSpec,
        loader: &mut dyn ModelLoader,
    ) -> Result<System, SystemError> {
        let mut errors = Vec::new();
        let mut warnings = spec.warnings.clone();
        let models = build::load_models(&spec, loader, &mut errors);
        build::check_once_per_process(&spec, &models, &mut errors);
        build::check_connectors(&spec, &models, &mut errors, &mut warnings);
        let connections: Vec<Connection> = build::oriented(&spec, &models)
            .iter()
            .filter_map(|conn| build::connection(&spec, &models, conn, &mut errors))
            .collect();
        build::check_single_sources(&spec, &models, &connections, &mut errors);
        let components = build::bind_parameters(&spec, &models, &mut errors, &mut warnings);
        if !errors.is_empty() {
            return Err(SystemError::Invalid { errors });
        }
        Ok(System {
            name: spec.name,
            file: spec.file,
            components,
            connections,
            start_time: spec.start_time,
            stop_time: spec.stop_time,
            warnings,
            _archive: spec.archive_dir,
        })
    }

    pub fn component_index(&self, name: &str) -> Option<usize> {
        self.components.iter().position(|c| c.name == name)
    }

    /// Resolves `component.variable`. Component names may contain dots (nested systems), so
    /// the longest component name that is a prefix wins.
    pub fn resolve(&self, path: &str) -> Result<VarRef, String> {
        let mut best: Option<usize> = None;
        for (i, c) in self.components.iter().enumerate() {
            if path.len() > c.name.len()
                && path.starts_with(&c.name)
                && path.as_bytes()[c.name.len()] == b'.'
                && best.is_none_or(|b| self.components[b].name.len() < c.name.len())
            {
                best = Some(i);
            }
        }
        let Some(ci) = best else {
            // A single-FMU system also accepts bare variable names.
            if self.components.len() == 1
                && let Some(v) = self.components[0]
                    .model_description()
                    .variables
                    .iter()
                    .position(|v| v.name == path)
            {
                return Ok(VarRef {
                    component: 0,
                    variable: v,
                });
            }
            return Err(format!(
                "'{path}' names no component (expected component.variable)"
            ));
        };
        let var = &path[self.components[ci].name.len() + 1..];
        let md = self.components[ci].model_description();
        md.variables
            .iter()
            .position(|v| v.name == var)
            .map(|v| VarRef {
                component: ci,
                variable: v,
            })
            .ok_or_else(|| {
                format!(
                    "component '{}' has no variable '{var}'",
                    self.components[ci].name
                )
            })
    }

    pub fn variable(&self, r: VarRef) -> &ScalarVariable {
        self.components[r.component].variable(r.variable)
    }

    pub fn describe(&self, r: VarRef) -> String {
        format!(
            "{}.{}",
            self.components[r.component].name,
            self.variable(r).name
        )
    }

    /// Adds a `--start-value`-style binding after validation.
    pub fn bind(&mut self, path: &str, text: &str, origin: &str) -> Result<(), String> {
        let r = self.resolve(path)?;
        let c = &self.components[r.component];
        let v = c.variable(r.variable);
        let value = parse_value(v.declared_type.kind(), text).ok_or_else(|| {
            format!(
                "{path}: \"{text}\" is not a valid {} value",
                kind_name(v.declared_type.kind())
            )
        })?;
        let (variable, value) = check_binding(&c.name, c.model_description(), &v.name, &value)
            .map_err(|e| match e {
                BindingError::NoSuchVariable(m) | BindingError::Invalid(m) => m,
            })?;
        self.components[r.component].bindings.push(Binding {
            variable,
            value,
            origin: origin.to_owned(),
        });
        Ok(())
    }
}

/// Parses a textual value for a variable of kind `kind`.
pub fn parse_value(kind: ValueKind, text: &str) -> Option<StartValue> {
    let t = text.trim();
    match kind {
        ValueKind::Real => t.parse().ok().map(StartValue::Real),
        ValueKind::Integer => t.parse().ok().map(StartValue::Integer),
        ValueKind::Boolean => match t {
            "true" | "1" => Some(StartValue::Boolean(true)),
            "false" | "0" => Some(StartValue::Boolean(false)),
            _ => None,
        },
        ValueKind::String => Some(StartValue::String(text.to_owned())),
        ValueKind::Other => None,
    }
}

/// Why a binding was refused.
enum BindingError {
    /// The name matches no variable: SSP 1.0 says such names are ignored.
    NoSuchVariable(String),
    Invalid(String),
}

/// SSP 1.0 (for FMI 2.0): a binding may set any non-constant variable with `initial` exact
/// or approx — parameters, inputs and outputs/locals that have a start value — but never a
/// calculated variable (calculated parameters, most outputs) or the independent variable.
/// The value must be of the variable's kind (an integer value may initialise a Real).
fn check_binding(
    component: &str,
    md: &ModelDescription,
    name: &str,
    value: &StartValue,
) -> Result<(usize, StartValue), BindingError> {
    let Some(vi) = md.variables.iter().position(|v| v.name == name) else {
        return Err(BindingError::NoSuchVariable(format!(
            "parameter binding '{name}': component '{component}' has no such variable"
        )));
    };
    let v = &md.variables[vi];
    let settable = matches!(
        v.causality,
        Causality::Parameter | Causality::Input | Causality::StructuralParameter
    ) || matches!(v.initial, Some(Initial::Exact | Initial::Approx));
    if !settable || v.variability == Variability::Constant {
        return Err(BindingError::Invalid(format!(
            "parameter binding '{component}.{name}': the variable has causality {}{}; only parameters, inputs and variables with initial=\"exact\" or \"approx\" can be bound",
            causality_name(v.causality),
            if v.variability == Variability::Constant {
                " and is constant"
            } else {
                ""
            }
        )));
    }
    let kind = v.declared_type.kind();
    let value = match (kind, value) {
        (ValueKind::Real, StartValue::Real(x)) => StartValue::Real(*x),
        (ValueKind::Real, StartValue::Integer(i)) => StartValue::Real(*i as f64),
        (ValueKind::Integer, StartValue::Integer(i)) => StartValue::Integer(*i),
        (ValueKind::Boolean, StartValue::Boolean(b)) => StartValue::Boolean(*b),
        (ValueKind::String, StartValue::String(s)) => StartValue::String(s.clone()),
        _ => {
            return Err(BindingError::Invalid(format!(
                "parameter binding '{component}.{name}': value {value:?} does not fit a {} variable",
                kind_name(kind)
            )));
        }
    };
    Ok((vi, value))
}

/// Loads FMU files through the import layer; checks that the file exists first so the
/// message names the missing path.
#[derive(Default)]
pub struct FmuLoader;

impl ModelLoader for FmuLoader {
    fn load(&mut self, path: &Path) -> Result<Arc<dyn Model>, String> {
        if !path.exists() {
            return Err(format!("FMU file not found: {}", path.display()));
        }
        load_fmu(path)
    }
}

fn load_fmu(path: &Path) -> Result<Arc<dyn Model>, String> {
    let fmu = crate::import::Fmu::load(path).map_err(|e| e.to_string())?;
    Ok(Arc::new(ImportedFmu(Arc::new(fmu))))
}

/// Adapts the import layer's [`crate::import::Fmu`] (whose `instantiate` takes
/// `self: &Arc<Self>`) to [`Model`].
pub struct ImportedFmu(pub Arc<crate::import::Fmu>);

impl Model for ImportedFmu {
    fn model_description(&self) -> &ModelDescription {
        self.0.model_description()
    }
    fn instantiate(
        &self,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Box<dyn CoSimInstance>, FmuError> {
        self.0.instantiate(instance_name, logging_on)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(name: &str, k: i32, factor: f64, offset: f64) -> UnitDefinition {
        let mut u = UnitDefinition {
            name: name.into(),
            factor,
            offset,
            ..Default::default()
        };
        u.exponents[4] = k;
        u
    }

    #[test]
    fn unit_conversion_with_factor_and_offset() {
        let kelvin = unit("K", 1, 1.0, 0.0);
        let celsius = unit("degC", 1, 1.0, 273.15);
        let fahrenheit = unit("degF", 1, 5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0);
        let c_to_k = unit_conversion(&celsius, &kelvin).unwrap();
        assert!((c_to_k.apply(25.0) - 298.15).abs() < 1e-12);
        let c_to_f = unit_conversion(&celsius, &fahrenheit).unwrap();
        assert!((c_to_f.apply(100.0) - 212.0).abs() < 1e-9);
        assert!((c_to_f.apply(-40.0) + 40.0).abs() < 1e-9);
        let mut metre = unit("m", 0, 1.0, 0.0);
        metre.exponents[1] = 1;
        assert!(unit_conversion(&metre, &kelvin).is_err());
    }

    #[test]
    fn affine_composition_order() {
        let a = Affine {
            factor: 2.0,
            offset: 1.0,
        };
        let b = Affine {
            factor: 3.0,
            offset: -4.0,
        };
        // b after a: 3 (2x + 1) − 4
        assert_eq!(b.after(a).apply(5.0), 3.0 * 11.0 - 4.0);
    }
}
