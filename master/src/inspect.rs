//! What `exocosim info` and `exocosim check` report: a system's variables, components and
//! connections, and the validation of its wiring. Plain functions returning text and
//! reports, so the command line (the `exocosim-cli` crate) only prints them.

use std::path::Path;

use crate::algorithm::{self, Algorithm};
use crate::model_description::{Causality, StartValue, Variability};
use crate::ssp;
use crate::system::{self, ModelLoader, System, SystemError, kind_name};

/// Result of `exocosim check`.
#[derive(Debug, Default)]
pub struct CheckReport {
    pub errors: Vec<String>,
    pub warnings: Vec<String>,
    pub summary: String,
}

/// Validates a system: SSD structure, FMU variables, units, algebraic loops.
pub fn check(path: &Path, algorithm: Algorithm, loader: &mut dyn ModelLoader) -> CheckReport {
    let mut report = CheckReport::default();
    let spec = match ssp::load(path) {
        Ok(s) => s,
        Err(e) => {
            report.errors.push(e.to_string());
            return report;
        }
    };
    let system = match System::from_spec(spec, loader) {
        Ok(s) => s,
        Err(SystemError::Invalid { errors }) => {
            report.errors = errors;
            return report;
        }
        Err(e) => {
            report.errors = e.messages();
            return report;
        }
    };
    report.warnings = system.warnings.clone();
    for l in algorithm::algebraic_loops(&system) {
        match algorithm {
            Algorithm::GaussSeidel => report.errors.push(l.to_string()),
            Algorithm::Jacobi => report
                .warnings
                .push(format!("{l}; Jacobi breaks it with a one-step delay")),
        }
    }
    let order = algorithm::gauss_seidel_order(&system);
    report.summary = format!(
        "{}: ok, {} components, {} connections; Gauss-Seidel order: {}",
        path.display(),
        system.components.len(),
        system.connections.len(),
        order
            .iter()
            .map(|&c| system.components[c].name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    report
}

fn causality(c: Causality) -> &'static str {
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

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn start_text(s: &Option<StartValue>) -> String {
    match s {
        None => String::new(),
        Some(StartValue::Real(x)) => format!("{x}"),
        Some(StartValue::Integer(i)) => format!("{i}"),
        Some(StartValue::Boolean(b)) => format!("{b}"),
        Some(StartValue::String(s)) => format!("{s:?}"),
    }
}

/// The text of `exocosim info`.
pub fn info(path: &Path, loader: &mut dyn ModelLoader) -> anyhow::Result<String> {
    use std::fmt::Write;
    let system = system::load(path, loader)?;
    let mut out = String::new();
    writeln!(out, "system {} ({})", system.name, path.display())?;
    if system.start_time.is_some() || system.stop_time.is_some() {
        writeln!(
            out,
            "default experiment: start {} stop {}",
            system
                .start_time
                .map(|t| t.to_string())
                .unwrap_or_else(|| "-".into()),
            system
                .stop_time
                .map(|t| t.to_string())
                .unwrap_or_else(|| "-".into())
        )?;
    }
    for c in &system.components {
        let md = c.model_description();
        writeln!(out)?;
        writeln!(
            out,
            "component {} = {} ({:?}, model '{}'{}{})",
            c.name,
            c.source
                .file_name()
                .map(|f| f.to_string_lossy())
                .unwrap_or_default(),
            md.fmi_version,
            md.model_name,
            if c.step_multiple > 1 {
                format!(", step multiple {}", c.step_multiple)
            } else {
                String::new()
            },
            md.default_experiment
                .as_ref()
                .and_then(|d| d.step_size)
                .map(|h| format!(", default step {h}"))
                .unwrap_or_default()
        )?;
        writeln!(
            out,
            "  {:<28} {:<12} {:<11} {:<8} {:<8} start",
            "variable", "causality", "variability", "type", "unit"
        )?;
        for v in &md.variables {
            if matches!(v.causality, Causality::Local) {
                continue;
            }
            writeln!(
                out,
                "  {:<28} {:<12} {:<11} {:<8} {:<8} {}",
                v.name,
                causality(v.causality),
                variability(v.variability),
                kind_name(v.declared_type.kind()),
                v.unit.as_deref().unwrap_or(""),
                start_text(&v.start)
            )?;
        }
        for b in &c.bindings {
            writeln!(
                out,
                "  bound: {} = {} ({})",
                md.variables[b.variable].name,
                start_text(&Some(b.value.clone())),
                b.origin
            )?;
        }
    }
    if !system.connections.is_empty() {
        writeln!(out)?;
        writeln!(out, "connections:")?;
        for c in &system.connections {
            let t = if c.transform.is_identity() {
                String::new()
            } else {
                format!("  (y = {} x + {})", c.transform.factor, c.transform.offset)
            };
            writeln!(
                out,
                "  {} -> {}{t}",
                system.describe(c.from),
                system.describe(c.to)
            )?;
        }
    }
    for w in &system.warnings {
        writeln!(out, "warning: {w}")?;
    }
    Ok(out)
}
