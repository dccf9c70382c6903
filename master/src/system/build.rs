//! The sections of [`System::from_spec`](super::System::from_spec): loading the models,
//! checking the SSD's connectors, resolving connections (orientation, variables, units),
//! and binding parameters. Each collects its problems into `errors`/`warnings`.

use std::collections::{HashMap, HashSet};
use std::path::PathBuf;
use std::sync::Arc;

use super::{
    Binding, BindingError, Component, Connection, Model, ModelLoader, VarRef, causality_name,
    check_binding, kind_name, unit_conversion,
};
use crate::model_description::{
    Causality, ModelDescription, ScalarVariable, UnitDefinition, ValueKind,
};
use crate::ssp::{Affine, ConnectionSpec, SystemSpec};

/// Loads each component's model (once per source file); a model that fails to load or has
/// no Co-Simulation interface is `None`, with the reason in `errors`.
pub(super) fn load_models(
    spec: &SystemSpec,
    loader: &mut dyn ModelLoader,
    errors: &mut Vec<String>,
) -> Vec<Option<Arc<dyn Model>>> {
    let mut cache: HashMap<PathBuf, Arc<dyn Model>> = HashMap::new();
    let mut models: Vec<Option<Arc<dyn Model>>> = Vec::new();
    for c in &spec.components {
        let model = match cache.get(&c.source) {
            Some(m) => Some(m.clone()),
            None => match loader.load(&c.source) {
                Ok(m) => {
                    cache.insert(c.source.clone(), m.clone());
                    Some(m)
                }
                Err(e) => {
                    errors.push(format!("{}: component '{}': {e}", c.origin, c.name));
                    None
                }
            },
        };
        if let Some(m) = &model
            && m.model_description().co_simulation.is_none()
        {
            errors.push(format!(
                "{}: component '{}': {} has no Co-Simulation interface",
                c.origin,
                c.name,
                c.source.display()
            ));
        }
        models.push(model);
    }

    models
}

/// An FMU that may be instantiated only once per process cannot back two components.
pub(super) fn check_once_per_process(
    spec: &SystemSpec,
    models: &[Option<Arc<dyn Model>>],
    errors: &mut Vec<String>,
) {
    for (ci, c) in spec.components.iter().enumerate() {
        let Some(m) = &models[ci] else { continue };
        let once = m
            .model_description()
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_be_instantiated_only_once_per_process);
        if let Some(first) = spec.components[..ci].iter().find(|o| o.source == c.source)
            && once
        {
            errors.push(format!(
                "{}: components '{}' and '{}' both use {}, which can be instantiated only once per process",
                c.origin,
                first.name,
                c.name,
                c.source.display()
            ));
        }
    }
}

/// Connectors declared in the SSD must name real variables of matching kind.
pub(super) fn check_connectors(
    spec: &SystemSpec,
    models: &[Option<Arc<dyn Model>>],
    errors: &mut Vec<String>,
    warnings: &mut Vec<String>,
) {
    let connected: HashSet<(usize, &str)> = spec
        .connections
        .iter()
        .flat_map(|c| {
            [
                (c.from_component, c.from_connector.as_str()),
                (c.to_component, c.to_connector.as_str()),
            ]
        })
        .collect();
    for (ci, c) in spec.components.iter().enumerate() {
        let Some(model) = &models[ci] else { continue };
        let md = model.model_description();
        for k in &c.connectors {
            match md.variable(&k.name) {
                None => {
                    let msg = format!(
                        "{}: component '{}' declares connector '{}' but {} has no such variable",
                        k.origin,
                        c.name,
                        k.name,
                        c.source.display()
                    );
                    if connected.contains(&(ci, k.name.as_str())) {
                        continue; // reported with the connection below
                    } else if k.kind == "input" {
                        // An unconnected input connector without a variable has no start
                        // value anywhere and drives nothing: harmless, so a warning.
                        warnings.push(format!("{msg}; it is unconnected and ignored"));
                    } else {
                        warnings.push(msg);
                    }
                }
                Some(v) => {
                    if let Some(kind) = k.value_kind
                        && kind != v.declared_type.kind()
                    {
                        errors.push(format!(
                            "{}: connector '{}.{}' is declared {} but the FMU variable is {}",
                            k.origin,
                            c.name,
                            k.name,
                            kind_name(kind),
                            kind_name(v.declared_type.kind())
                        ));
                    }
                    let expected = match k.kind.as_str() {
                        "input" => Some(Causality::Input),
                        "output" => Some(Causality::Output),
                        "parameter" => Some(Causality::Parameter),
                        "calculatedParameter" => Some(Causality::CalculatedParameter),
                        _ => None,
                    };
                    if let Some(exp) = expected
                        && exp != v.causality
                    {
                        errors.push(format!(
                            "{}: connector '{}.{}' is declared kind=\"{}\" but the FMU variable has causality {}",
                            k.origin,
                            c.name,
                            k.name,
                            k.kind,
                            causality_name(v.causality)
                        ));
                    }
                }
            }
        }
    }
}

/// SSP: start/end do not fix the direction, connector kinds do. The SSD reader used
/// declared kinds; a direct connection between undeclared connectors is oriented here
/// from the FMU causalities.
pub(super) fn oriented(
    spec: &SystemSpec,
    models: &[Option<Arc<dyn Model>>],
) -> Vec<ConnectionSpec> {
    spec.connections
        .iter()
        .map(|c| {
            let mut c = c.clone();
            if c.hops.len() == 1
                && let (Some(fm), Some(tm)) = (&models[c.from_component], &models[c.to_component])
                && let (Some(fv), Some(tv)) = (
                    fm.model_description().variable(&c.from_connector),
                    tm.model_description().variable(&c.to_connector),
                )
                && fv.causality == Causality::Input
                && matches!(tv.causality, Causality::Output | Causality::Local)
            {
                std::mem::swap(&mut c.from_component, &mut c.to_component);
                std::mem::swap(&mut c.from_connector, &mut c.to_connector);
                let hop = &mut c.hops[0];
                std::mem::swap(&mut hop.start_unit, &mut hop.end_unit);
            }
            c
        })
        .collect()
}

/// Resolves one (oriented) connection to variables and its affine map; `None` (with the
/// problem in `errors`) when it is invalid.
pub(super) fn connection(
    spec: &SystemSpec,
    models: &[Option<Arc<dyn Model>>],
    conn: &ConnectionSpec,
    errors: &mut Vec<String>,
) -> Option<Connection> {
    let origin = conn.origin().to_string();
    let fc = &spec.components[conn.from_component];
    let tc = &spec.components[conn.to_component];
    let label = format!(
        "{}.{} -> {}.{}",
        fc.name, conn.from_connector, tc.name, conn.to_connector
    );
    let (Some(fm), Some(tm)) = (&models[conn.from_component], &models[conn.to_component]) else {
        return None;
    };
    let (fmd, tmd) = (fm.model_description(), tm.model_description());
    let fvi = fmd
        .variables
        .iter()
        .position(|v| v.name == conn.from_connector);
    let tvi = tmd
        .variables
        .iter()
        .position(|v| v.name == conn.to_connector);
    let mut bad = false;
    if fvi.is_none() {
        errors.push(format!(
            "{origin}: connection {label}: {} has no variable '{}'",
            fc.source.display(),
            conn.from_connector
        ));
        bad = true;
    }
    if tvi.is_none() {
        errors.push(format!(
            "{origin}: connection {label}: {} has no variable '{}'",
            tc.source.display(),
            conn.to_connector
        ));
        bad = true;
    }
    if bad {
        return None;
    }
    let (fvi, tvi) = (fvi.unwrap(), tvi.unwrap());
    let (fv, tv) = (&fmd.variables[fvi], &tmd.variables[tvi]);
    // A connected `local` has the semantics of an output (SSP 1.0).
    if !matches!(fv.causality, Causality::Output | Causality::Local) {
        errors.push(format!(
            "{origin}: connection {label}: start '{}.{}' has causality {}, expected output",
            fc.name,
            fv.name,
            causality_name(fv.causality)
        ));
        return None;
    }
    if tv.causality != Causality::Input {
        errors.push(format!(
            "{origin}: connection {label}: end '{}.{}' has causality {}, expected input",
            tc.name,
            tv.name,
            causality_name(tv.causality)
        ));
        return None;
    }
    let (fk, tk) = (fv.declared_type.kind(), tv.declared_type.kind());
    if fk != tk {
        errors.push(format!(
            "{origin}: connection {label}: type mismatch, {} -> {}",
            kind_name(fk),
            kind_name(tk)
        ));
        return None;
    }
    if !matches!(
        fk,
        ValueKind::Real | ValueKind::Integer | ValueKind::Boolean
    ) {
        errors.push(format!(
            "{origin}: connection {label}: {} variables cannot be connected",
            kind_name(fk)
        ));
        return None;
    }
    let total = match compose_hops(spec, conn, fmd, tmd, fv, tv) {
        Ok(t) => t,
        Err(e) => {
            errors.push(format!("{origin}: connection {label}: {e}"));
            return None;
        }
    };
    if fk == ValueKind::Boolean && !total.is_identity() {
        errors.push(format!(
            "{origin}: connection {label}: Boolean connections cannot be transformed"
        ));
        return None;
    }
    Some(Connection {
        from: VarRef {
            component: conn.from_component,
            variable: fvi,
        },
        to: VarRef {
            component: conn.to_component,
            variable: tvi,
        },
        kind: fk,
        transform: total,
        origin,
    })
}

/// The affine map of a connection through its hops: a transformation replaces the unit
/// conversion of its hop; hops without one convert between the units on either side when
/// both are known.
fn compose_hops(
    spec: &SystemSpec,
    conn: &ConnectionSpec,
    fmd: &ModelDescription,
    tmd: &ModelDescription,
    fv: &ScalarVariable,
    tv: &ScalarVariable,
) -> Result<Affine, String> {
    let find_unit = |name: &str| -> Option<&UnitDefinition> {
        spec.units
            .iter()
            .chain(fmd.unit_definitions.iter())
            .chain(tmd.unit_definitions.iter())
            .find(|u| u.name == name)
    };
    let mut total = Affine::IDENTITY;
    let mut current = fv.unit.clone().or_else(|| conn.hops[0].start_unit.clone());
    let last = conn.hops.len() - 1;
    let mut unit_error = None;
    for (i, hop) in conn.hops.iter().enumerate() {
        let next = if i == last {
            tv.unit.clone().or_else(|| hop.end_unit.clone())
        } else {
            hop.end_unit.clone()
        };
        if let Some(t) = hop.transform {
            total = t.after(total);
        } else if !hop.suppress_unit_conversion
            && let (Some(a), Some(b)) = (&current, &next)
            && a != b
        {
            match (find_unit(a), find_unit(b)) {
                (Some(ua), Some(ub)) => match unit_conversion(ua, ub) {
                    Ok(conv) => total = conv.after(total),
                    Err(e) => unit_error = Some(e),
                },
                (None, _) => unit_error = Some(format!("unit '{a}' has no definition")),
                (_, None) => unit_error = Some(format!("unit '{b}' has no definition")),
            }
        }
        if next.is_some() {
            current = next;
        }
    }
    match unit_error {
        Some(e) => Err(e),
        None => Ok(total),
    }
}

/// Every input has at most one connection feeding it.
pub(super) fn check_single_sources(
    spec: &SystemSpec,
    models: &[Option<Arc<dyn Model>>],
    connections: &[Connection],
    errors: &mut Vec<String>,
) {
    let mut first_source: HashMap<VarRef, &Connection> = HashMap::new();
    for c in connections {
        if let Some(prev) = first_source.insert(c.to, c) {
            let name = |r: VarRef| {
                format!(
                    "{}.{}",
                    spec.components[r.component].name,
                    models[r.component]
                        .as_ref()
                        .map(|m| m.model_description().variables[r.variable].name.clone())
                        .unwrap_or_default()
                )
            };
            errors.push(format!(
                "{}: {} has two sources: {} ({}) and {} ({})",
                c.origin,
                name(c.to),
                name(prev.from),
                prev.origin,
                name(c.from),
                c.origin
            ));
        }
    }
}

/// The components with their parameter bindings checked against their variables.
pub(super) fn bind_parameters(
    spec: &SystemSpec,
    models: &[Option<Arc<dyn Model>>],
    errors: &mut Vec<String>,
    warnings: &mut Vec<String>,
) -> Vec<Component> {
    let mut components = Vec::new();
    for (ci, c) in spec.components.iter().enumerate() {
        let Some(model) = models[ci].clone() else {
            continue;
        };
        let mut bindings = Vec::new();
        for p in &c.parameters {
            match check_binding(&c.name, model.model_description(), &p.variable, &p.value) {
                Ok((variable, value)) => bindings.push(Binding {
                    variable,
                    value,
                    origin: p.origin.to_string(),
                }),
                Err(BindingError::NoSuchVariable(e)) => {
                    warnings.push(format!("{}: {e}; ignored", p.origin));
                }
                Err(BindingError::Invalid(e)) => errors.push(format!("{}: {e}", p.origin)),
            }
        }
        components.push(Component {
            name: c.name.clone(),
            source: c.source.clone(),
            model,
            step_multiple: c.step_multiple,
            bindings,
        });
    }
    components
}
