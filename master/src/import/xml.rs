//! Lenient `modelDescription.xml` parser for FMI 2.0 and FMI 3.0.
//!
//! Lenient means: elements and attributes the master does not use (annotations, ME
//! interface, terminals, clocks' scheduling attributes, display units' `inverse`, …) are
//! skipped; only what the master relies on is checked: the FMI version, the variables'
//! names and value references, unique value references (FMI 3.0) or alias sets with at
//! most one settable member (FMI 2.0), legal causality/variability/initial combinations,
//! and that `<ModelStructure>` points at existing variables. Errors name the variable and
//! its line in the file.
//!
//! FMI 3.0 array variables (with `<Dimension>` children) are parsed but left out of
//! [`ModelDescription::variables`]: the master exchanges scalars only, and listing an
//! array as a scalar would let a getter write past a one-element buffer. A `tracing`
//! warning names each skipped array.

use std::collections::HashMap;

use roxmltree::{Document, Node};

use super::ImportError;
use crate::model_description::{
    Causality, CoSimulationCapabilities, DeclaredType, DefaultExperiment, DisplayUnit, FmiVersion,
    Initial, ModelDescription, ScalarVariable, StartValue, UnitDefinition, Unknown, Variability,
};
use crate::ssp::xml_text::{LineIndex, check_depth};

/// Parse a model description from its XML text. `file` names the source in errors.
pub(crate) fn parse(xml: &str, file: &str) -> Result<ModelDescription, ImportError> {
    // Deep nesting would overflow the stack inside roxmltree (see `ssp::xml_text`).
    check_depth(xml).map_err(|e| ImportError::Xml {
        file: file.to_string(),
        line: e.line,
        message: e.to_string(),
    })?;
    let doc = Document::parse(xml).map_err(|e| ImportError::Xml {
        file: file.to_string(),
        line: e.pos().row,
        message: e.to_string(),
    })?;
    let lines = LineIndex::new(xml);
    let p = Parser {
        doc: &doc,
        file,
        lines,
    };
    p.model_description()
}

/// The items (name, value) of every Enumeration variable's type, by variable name. FMI 2.0:
/// `<ScalarVariable name><Enumeration declaredType/>` with `<SimpleType name><Enumeration>
/// <Item/>`; FMI 3.0: `<Enumeration name declaredType/>` with `<EnumerationType name><Item/>`.
pub(crate) fn enumeration_items(
    xml: &str,
    file: &str,
) -> Result<HashMap<String, Vec<(String, i64)>>, ImportError> {
    check_depth(xml).map_err(|e| ImportError::Xml {
        file: file.to_string(),
        line: e.line,
        message: e.to_string(),
    })?;
    let doc = Document::parse(xml).map_err(|e| ImportError::Xml {
        file: file.to_string(),
        line: e.pos().row,
        message: e.to_string(),
    })?;
    let root = doc.root_element();
    let mut types: HashMap<&str, Vec<(String, i64)>> = HashMap::new();
    for defs in children_named(root, "TypeDefinitions") {
        for t in defs.children().filter(Node::is_element) {
            let Some(name) = t.attribute("name") else {
                continue;
            };
            let body = if t.tag_name().name() == "SimpleType" {
                match children_named(t, "Enumeration").next() {
                    Some(b) => b,
                    None => continue,
                }
            } else if t.tag_name().name() == "EnumerationType" {
                t
            } else {
                continue;
            };
            let items = children_named(body, "Item")
                .filter_map(|i| {
                    let v = i.attribute("value")?.trim().parse().ok()?;
                    Some((i.attribute("name")?.to_string(), v))
                })
                .collect();
            types.insert(name, items);
        }
    }
    let mut out = HashMap::new();
    for vars in children_named(root, "ModelVariables") {
        for v in vars.children().filter(Node::is_element) {
            let (name, decl) = match v.tag_name().name() {
                "ScalarVariable" => match children_named(v, "Enumeration").next() {
                    Some(e) => (v.attribute("name"), e.attribute("declaredType")),
                    None => continue,
                },
                "Enumeration" => (v.attribute("name"), v.attribute("declaredType")),
                _ => continue,
            };
            if let (Some(name), Some(items)) = (name, decl.and_then(|d| types.get(d))) {
                out.insert(name.to_string(), items.clone());
            }
        }
    }
    Ok(out)
}

struct Parser<'a, 'input> {
    #[allow(dead_code)] // kept for lookups beyond line numbers
    doc: &'a Document<'input>,
    file: &'a str,
    lines: LineIndex,
}

/// Attributes a `<SimpleType>` / `<Float64Type>` etc. can pass on to variables.
#[derive(Default, Clone)]
struct TypeDef {
    unit: Option<String>,
    min: Option<f64>,
    max: Option<f64>,
    /// Enumeration items (name → value), for FMI 3.0 start values given as item names.
    items: Vec<(String, i64)>,
}

impl<'a, 'input> Parser<'a, 'input> {
    fn line(&self, node: Node) -> u32 {
        self.lines.line(node.range().start)
    }

    fn err(&self, node: Node, message: impl Into<String>) -> ImportError {
        ImportError::Invalid {
            file: self.file.to_string(),
            line: self.line(node),
            message: message.into(),
        }
    }

    fn bool_attr(&self, node: Node, name: &str) -> Result<bool, ImportError> {
        match node.attribute(name) {
            None => Ok(false),
            Some(v) => parse_bool(v).ok_or_else(|| {
                self.err(
                    node,
                    format!("attribute {name}=\"{v}\" is not a boolean (true/false)"),
                )
            }),
        }
    }

    fn f64_attr(&self, node: Node, name: &str) -> Result<Option<f64>, ImportError> {
        match node.attribute(name) {
            None => Ok(None),
            Some(v) => match v.trim().parse::<f64>() {
                Ok(x) if !x.is_nan() => Ok(Some(x)),
                _ => Err(self.err(node, format!("attribute {name}=\"{v}\" is not a number"))),
            },
        }
    }

    fn model_description(&self) -> Result<ModelDescription, ImportError> {
        let root = self.doc.root_element();
        let mut md = self.root_attributes(root)?;
        let mut type_defs: HashMap<String, TypeDef> = HashMap::new();
        let mut model_variables = None;
        let mut model_structure = None;
        for child in root.children().filter(Node::is_element) {
            match child.tag_name().name() {
                "CoSimulation" => md.co_simulation = Some(self.co_simulation(child)?),
                "DefaultExperiment" => {
                    md.default_experiment = Some(self.default_experiment(child)?)
                }
                "UnitDefinitions" => {
                    for unit in children_named(child, "Unit") {
                        md.unit_definitions.push(self.unit(unit)?);
                    }
                }
                "TypeDefinitions" => self.type_definitions(child, &mut type_defs)?,
                "LogCategories" => {
                    for cat in children_named(child, "Category") {
                        if let Some(name) = cat.attribute("name") {
                            md.log_categories.push(name.to_string());
                        }
                    }
                }
                "ModelVariables" => model_variables = Some(child),
                "ModelStructure" => model_structure = Some(child),
                _ => {}
            }
        }

        let (index_to_vr, skipped_vrs) = match model_variables {
            Some(mv) => self.model_variables(mv, &type_defs, &mut md)?,
            None => (Vec::new(), std::collections::HashSet::new()),
        };
        self.check_value_references(&md)?;
        self.check_names_and_units(&md)?;

        if let Some(ms) = model_structure {
            self.model_structure(ms, &mut md, &index_to_vr, &skipped_vrs)?;
        }
        Ok(md)
    }

    /// The description with only `<fmiModelDescription>`'s own attributes filled in. The
    /// FMI version is decided here, first, because it picks the name of the token attribute
    /// and, later, how every variable and the model structure are read.
    fn root_attributes(&self, root: Node) -> Result<ModelDescription, ImportError> {
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(self.err(
                root,
                format!(
                    "root element is <{}>, expected <fmiModelDescription>",
                    root.tag_name().name()
                ),
            ));
        }
        let version_text = root
            .attribute("fmiVersion")
            .ok_or_else(|| self.err(root, "<fmiModelDescription> has no fmiVersion attribute"))?;
        let fmi_version = if version_text.trim() == "2.0" {
            FmiVersion::Fmi2
        } else if version_text.trim().starts_with("3.") {
            FmiVersion::Fmi3
        } else {
            return Err(self.err(
                root,
                format!("fmiVersion=\"{version_text}\" is not supported (only 2.0 and 3.x)"),
            ));
        };
        let model_name = root
            .attribute("modelName")
            .ok_or_else(|| self.err(root, "<fmiModelDescription> has no modelName attribute"))?
            .to_string();
        let token_attr = match fmi_version {
            FmiVersion::Fmi2 => "guid",
            FmiVersion::Fmi3 => "instantiationToken",
        };
        let instantiation_token = root
            .attribute(token_attr)
            .ok_or_else(|| {
                self.err(
                    root,
                    format!("<fmiModelDescription> has no {token_attr} attribute"),
                )
            })?
            .to_string();

        Ok(ModelDescription {
            fmi_version,
            model_name,
            instantiation_token,
            description: root.attribute("description").map(str::to_string),
            generation_tool: root.attribute("generationTool").map(str::to_string),
            co_simulation: None,
            default_experiment: None,
            unit_definitions: Vec::new(),
            log_categories: Vec::new(),
            variables: Vec::new(),
            outputs: Vec::new(),
            initial_unknowns: Vec::new(),
        })
    }

    /// `<DefaultExperiment>`: every time present must be finite, because the master uses
    /// them as the run's defaults.
    fn default_experiment(&self, node: Node) -> Result<DefaultExperiment, ImportError> {
        let finite = |attr: &str| -> Result<Option<f64>, ImportError> {
            match self.f64_attr(node, attr)? {
                Some(x) if !x.is_finite() => Err(self.err(
                    node,
                    format!("<DefaultExperiment {attr}=\"{x}\">: times must be finite"),
                )),
                x => Ok(x),
            }
        };
        Ok(DefaultExperiment {
            start_time: finite("startTime")?,
            stop_time: finite("stopTime")?,
            tolerance: finite("tolerance")?,
            step_size: finite("stepSize")?,
        })
    }

    /// Reads `<ModelVariables>` into `md.variables`. Returns what `<ModelStructure>` needs
    /// to resolve its references: FMI 2.0 refers to variables by 1-based index in
    /// `<ModelVariables>` (index → value reference, `None` where the variable was skipped),
    /// and the value references of skipped variables, whose entries are dropped rather
    /// than refused.
    fn model_variables(
        &self,
        mv: Node,
        type_defs: &HashMap<String, TypeDef>,
        md: &mut ModelDescription,
    ) -> Result<(Vec<Option<u32>>, std::collections::HashSet<u32>), ImportError> {
        let mut index_to_vr: Vec<Option<u32>> = Vec::new();
        let mut skipped_vrs: std::collections::HashSet<u32> = std::collections::HashSet::new();
        for node in mv.children().filter(Node::is_element) {
            let parsed = match md.fmi_version {
                FmiVersion::Fmi2 => {
                    if node.tag_name().name() != "ScalarVariable" {
                        continue;
                    }
                    self.fmi2_variable(node, type_defs)?
                }
                FmiVersion::Fmi3 => self.fmi3_variable(node, type_defs)?,
            };
            index_to_vr.push(parsed.as_ref().map(|v| v.value_reference));
            match parsed {
                Some(v) => md.variables.push(v),
                // Arrays and unknown variable kinds are skipped; ModelStructure entries
                // that name them are dropped rather than refused.
                None => skipped_vrs.extend(
                    node.attribute("valueReference")
                        .and_then(|t| t.trim().parse::<u32>().ok()),
                ),
            }
        }
        Ok((index_to_vr, skipped_vrs))
    }

    fn co_simulation(&self, node: Node) -> Result<CoSimulationCapabilities, ImportError> {
        let model_identifier = node
            .attribute("modelIdentifier")
            .ok_or_else(|| self.err(node, "<CoSimulation> has no modelIdentifier attribute"))?
            .to_string();
        if let Err(why) = check_model_identifier(&model_identifier) {
            return Err(self.err(
                node,
                format!("modelIdentifier=\"{model_identifier}\" is not allowed: {why}"),
            ));
        }
        // FMI 2.0 spells it "FMUstate", FMI 3.0 "FMUState".
        let either = |a: &str, b: &str| -> Result<bool, ImportError> {
            Ok(self.bool_attr(node, a)? || self.bool_attr(node, b)?)
        };
        Ok(CoSimulationCapabilities {
            model_identifier,
            can_handle_variable_communication_step_size: self
                .bool_attr(node, "canHandleVariableCommunicationStepSize")?,
            can_get_and_set_fmu_state: either("canGetAndSetFMUstate", "canGetAndSetFMUState")?,
            can_serialize_fmu_state: either("canSerializeFMUstate", "canSerializeFMUState")?,
            can_interpolate_inputs: self.bool_attr(node, "canInterpolateInputs")?,
            can_be_instantiated_only_once_per_process: self
                .bool_attr(node, "canBeInstantiatedOnlyOncePerProcess")?,
        })
    }

    fn unit(&self, node: Node) -> Result<UnitDefinition, ImportError> {
        let name = node
            .attribute("name")
            .ok_or_else(|| self.err(node, "<Unit> has no name attribute"))?
            .to_string();
        let mut unit = UnitDefinition {
            name,
            factor: 1.0,
            ..UnitDefinition::default()
        };
        for child in node.children().filter(Node::is_element) {
            match child.tag_name().name() {
                "BaseUnit" => {
                    for (i, key) in ["kg", "m", "s", "A", "K", "mol", "cd", "rad"]
                        .iter()
                        .enumerate()
                    {
                        if let Some(v) = child.attribute(*key) {
                            unit.exponents[i] = v.trim().parse().map_err(|_| {
                                self.err(
                                    child,
                                    format!("<BaseUnit {key}=\"{v}\"> is not an integer"),
                                )
                            })?;
                        }
                    }
                    unit.factor = self.f64_attr(child, "factor")?.unwrap_or(1.0);
                    unit.offset = self.f64_attr(child, "offset")?.unwrap_or(0.0);
                    if !(unit.factor.is_finite() && unit.factor != 0.0 && unit.offset.is_finite()) {
                        return Err(self.err(
                            child,
                            format!(
                                "unit \"{}\": <BaseUnit factor=\"{}\" offset=\"{}\">: the factor must be finite and non-zero, the offset finite",
                                unit.name, unit.factor, unit.offset
                            ),
                        ));
                    }
                }
                "DisplayUnit" => {
                    let Some(name) = child.attribute("name") else {
                        return Err(self.err(child, "<DisplayUnit> has no name attribute"));
                    };
                    let display = DisplayUnit {
                        name: name.to_string(),
                        factor: self.f64_attr(child, "factor")?.unwrap_or(1.0),
                        offset: self.f64_attr(child, "offset")?.unwrap_or(0.0),
                    };
                    if !(display.factor.is_finite()
                        && display.factor != 0.0
                        && display.offset.is_finite())
                    {
                        return Err(self.err(
                            child,
                            format!(
                                "display unit \"{name}\": the factor must be finite and non-zero, the offset finite"
                            ),
                        ));
                    }
                    unit.display_units.push(display);
                }
                _ => {}
            }
        }
        Ok(unit)
    }

    fn type_definitions(
        &self,
        node: Node,
        out: &mut HashMap<String, TypeDef>,
    ) -> Result<(), ImportError> {
        for t in node.children().filter(Node::is_element) {
            let Some(name) = t.attribute("name") else {
                continue;
            };
            // FMI 2.0: <SimpleType name><Real unit …/></SimpleType>;
            // FMI 3.0: <Float64Type name unit …/>, <EnumerationType name><Item …/></…>.
            let body = if t.tag_name().name() == "SimpleType" {
                match t.children().find(Node::is_element) {
                    Some(b) => b,
                    None => continue,
                }
            } else {
                t
            };
            let mut def = TypeDef {
                unit: body.attribute("unit").map(str::to_string),
                min: self.f64_attr(body, "min").ok().flatten(),
                max: self.f64_attr(body, "max").ok().flatten(),
                items: Vec::new(),
            };
            for item in children_named(body, "Item") {
                if let (Some(n), Some(v)) = (item.attribute("name"), item.attribute("value"))
                    && let Ok(v) = v.trim().parse()
                {
                    def.items.push((n.to_string(), v));
                }
            }
            out.insert(name.to_string(), def);
        }
        Ok(())
    }

    fn common_attrs(
        &self,
        node: Node,
    ) -> Result<(String, u32, Causality, Variability, Option<Initial>), ImportError> {
        let name = node
            .attribute("name")
            .ok_or_else(|| self.err(node, "variable has no name attribute"))?
            .to_string();
        if name.trim().is_empty() {
            return Err(self.err(node, "variable has an empty name"));
        }
        let vr_text = node.attribute("valueReference").ok_or_else(|| {
            self.err(
                node,
                format!("variable \"{name}\" has no valueReference attribute"),
            )
        })?;
        let value_reference = vr_text.trim().parse::<u32>().map_err(|_| {
            self.err(
                node,
                format!("variable \"{name}\": valueReference=\"{vr_text}\" is not an unsigned 32-bit integer"),
            )
        })?;
        let causality = match node.attribute("causality").unwrap_or("local") {
            "parameter" => Causality::Parameter,
            "calculatedParameter" => Causality::CalculatedParameter,
            "input" => Causality::Input,
            "output" => Causality::Output,
            "local" => Causality::Local,
            "independent" => Causality::Independent,
            "structuralParameter" => Causality::StructuralParameter,
            other => {
                return Err(self.err(
                    node,
                    format!("variable \"{name}\": unknown causality \"{other}\""),
                ));
            }
        };
        let variability = match node.attribute("variability") {
            Some("constant") => Some(Variability::Constant),
            Some("fixed") => Some(Variability::Fixed),
            Some("tunable") => Some(Variability::Tunable),
            Some("discrete") => Some(Variability::Discrete),
            Some("continuous") => Some(Variability::Continuous),
            None => None,
            Some(other) => {
                return Err(self.err(
                    node,
                    format!("variable \"{name}\": unknown variability \"{other}\""),
                ));
            }
        };
        let initial = match node.attribute("initial") {
            Some("exact") => Some(Initial::Exact),
            Some("approx") => Some(Initial::Approx),
            Some("calculated") => Some(Initial::Calculated),
            None => None,
            Some(other) => {
                return Err(self.err(
                    node,
                    format!("variable \"{name}\": unknown initial \"{other}\""),
                ));
            }
        };
        // The default variability is "continuous"; resolved per type by the caller.
        Ok((
            name,
            value_reference,
            causality,
            variability.unwrap_or(Variability::Continuous),
            initial,
        ))
    }

    fn fmi2_variable(
        &self,
        node: Node,
        type_defs: &HashMap<String, TypeDef>,
    ) -> Result<Option<ScalarVariable>, ImportError> {
        let explicit_variability = node.attribute("variability").is_some();
        let (name, value_reference, causality, mut variability, initial) =
            self.common_attrs(node)?;
        let Some(ty) = node.children().find(|c| {
            c.is_element()
                && matches!(
                    c.tag_name().name(),
                    "Real" | "Integer" | "Boolean" | "String" | "Enumeration"
                )
        }) else {
            return Err(self.err(
                node,
                format!("variable \"{name}\" has no <Real>/<Integer>/<Boolean>/<String>/<Enumeration> element"),
            ));
        };
        let declared_type = match ty.tag_name().name() {
            "Real" => DeclaredType::Real,
            "Integer" => DeclaredType::Integer,
            "Boolean" => DeclaredType::Boolean,
            "String" => DeclaredType::String,
            _ => DeclaredType::Enumeration,
        };
        if !explicit_variability && declared_type != DeclaredType::Real {
            // FMI 2.0: default "continuous" is only legal for Real; others default discrete.
            variability = Variability::Discrete;
        }
        let td = ty
            .attribute("declaredType")
            .and_then(|t| type_defs.get(t))
            .cloned()
            .unwrap_or_default();
        let start = match ty.attribute("start") {
            None => None,
            Some(s) => Some(self.start_value(ty, &name, declared_type, s, &td)?),
        };
        let v = ScalarVariable {
            description: node.attribute("description").map(str::to_string),
            unit: ty.attribute("unit").map(str::to_string).or(td.unit.clone()),
            min: self.f64_attr(ty, "min")?.or(td.min),
            max: self.f64_attr(ty, "max")?.or(td.max),
            line: self.line(node),
            name,
            value_reference,
            declared_type,
            causality,
            variability,
            initial,
            start,
        };
        self.check_combination(node, &v, FmiVersion::Fmi2)?;
        Ok(Some(v))
    }

    fn fmi3_variable(
        &self,
        node: Node,
        type_defs: &HashMap<String, TypeDef>,
    ) -> Result<Option<ScalarVariable>, ImportError> {
        let declared_type = match node.tag_name().name() {
            "Float32" => DeclaredType::Float32,
            "Float64" => DeclaredType::Float64,
            "Int8" => DeclaredType::Int8,
            "UInt8" => DeclaredType::UInt8,
            "Int16" => DeclaredType::Int16,
            "UInt16" => DeclaredType::UInt16,
            "Int32" => DeclaredType::Int32,
            "UInt32" => DeclaredType::UInt32,
            "Int64" => DeclaredType::Int64,
            "UInt64" => DeclaredType::UInt64,
            "Boolean" => DeclaredType::Boolean,
            "String" => DeclaredType::String,
            "Binary" => DeclaredType::Binary,
            "Enumeration" => DeclaredType::Enumeration,
            "Clock" => DeclaredType::Clock,
            _ => return Ok(None), // unknown element: ignored (lenient)
        };
        let explicit_variability = node.attribute("variability").is_some();
        let (name, value_reference, causality, mut variability, initial) =
            self.common_attrs(node)?;
        if !explicit_variability
            && !matches!(
                declared_type.kind(),
                crate::model_description::ValueKind::Real
            )
        {
            variability = Variability::Discrete;
        }
        if children_named(node, "Dimension").next().is_some() {
            tracing::warn!(
                file = self.file,
                variable = %name,
                line = self.line(node),
                "array variable skipped: the master exchanges scalar variables only"
            );
            return Ok(None);
        }
        let td = node
            .attribute("declaredType")
            .and_then(|t| type_defs.get(t))
            .cloned()
            .unwrap_or_default();
        let start = match declared_type {
            // FMI 3.0 strings carry their start as <Start value="…"/> children.
            DeclaredType::String => children_named(node, "Start")
                .next()
                .and_then(|s| s.attribute("value"))
                .or(node.attribute("start"))
                .map(|s| StartValue::String(s.to_string())),
            // Binary start values are hex strings; clocks have none. Not exchanged.
            DeclaredType::Binary | DeclaredType::Clock => None,
            _ => match node.attribute("start") {
                None => None,
                Some(s) => Some(self.start_value(node, &name, declared_type, s, &td)?),
            },
        };
        let v = ScalarVariable {
            description: node.attribute("description").map(str::to_string),
            unit: node
                .attribute("unit")
                .map(str::to_string)
                .or(td.unit.clone()),
            min: self.f64_attr(node, "min")?.or(td.min),
            max: self.f64_attr(node, "max")?.or(td.max),
            line: self.line(node),
            name,
            value_reference,
            declared_type,
            causality,
            variability,
            initial,
            start,
        };
        self.check_combination(node, &v, FmiVersion::Fmi3)?;
        Ok(Some(v))
    }

    fn start_value(
        &self,
        node: Node,
        name: &str,
        ty: DeclaredType,
        text: &str,
        td: &TypeDef,
    ) -> Result<StartValue, ImportError> {
        use crate::model_description::ValueKind;
        let bad = || {
            self.err(
                node,
                format!("variable \"{name}\": start=\"{text}\" is not a valid {ty:?} value"),
            )
        };
        let t = text.trim();
        Ok(match ty.kind() {
            ValueKind::Real => match t.parse::<f64>() {
                Ok(x) if !x.is_nan() => StartValue::Real(x),
                _ => return Err(bad()),
            },
            ValueKind::Integer => match t.parse::<i64>() {
                Ok(v) => StartValue::Integer(v),
                // UInt64 above i64::MAX: carried as its two's-complement bit pattern.
                Err(_) if ty == DeclaredType::UInt64 => {
                    StartValue::Integer(t.parse::<u64>().map_err(|_| bad())? as i64)
                }
                Err(_) => match td.items.iter().find(|(n, _)| n == t) {
                    Some((_, v)) => StartValue::Integer(*v),
                    None => return Err(bad()),
                },
            },
            ValueKind::Boolean => StartValue::Boolean(parse_bool(t).ok_or_else(bad)?),
            ValueKind::String => StartValue::String(text.to_string()),
            ValueKind::Other => return Err(bad()),
        })
    }

    /// FMI 2.0 section 2.2.7 table (and its FMI 3.0 counterpart, section 2.4.7.4): which
    /// causality/variability pairs are legal, and which `initial` each allows.
    fn check_combination(
        &self,
        node: Node,
        v: &ScalarVariable,
        version: FmiVersion,
    ) -> Result<(), ImportError> {
        use Causality as C;
        use Variability as V;
        let illegal = |why: &str| {
            self.err(
                node,
                format!(
                    "variable \"{}\" (line {}): causality={:?} with variability={:?} is illegal: {why}",
                    v.name, v.line, v.causality, v.variability
                ),
            )
        };
        let ok_pair = matches!(
            (v.causality, v.variability),
            (
                C::Parameter | C::StructuralParameter | C::CalculatedParameter,
                V::Fixed | V::Tunable
            ) | (C::Input, V::Discrete | V::Continuous)
                | (C::Output, V::Constant | V::Discrete | V::Continuous)
                | (C::Local, _)
                | (C::Independent, V::Continuous)
        );
        if !ok_pair {
            return Err(illegal(match v.causality {
                C::Parameter | C::CalculatedParameter | C::StructuralParameter => {
                    "parameters must be fixed or tunable"
                }
                C::Input => "inputs must be discrete or continuous",
                C::Output => "outputs cannot be fixed or tunable",
                C::Independent => "the independent variable must be continuous",
                C::Local => unreachable!("local allows every variability"),
            }));
        }
        if v.causality == C::StructuralParameter && version == FmiVersion::Fmi2 {
            return Err(illegal("structuralParameter exists only in FMI 3.0"));
        }
        if v.variability == V::Continuous
            && v.declared_type.kind() != crate::model_description::ValueKind::Real
        {
            return Err(self.err(
                node,
                format!(
                    "variable \"{}\" (line {}): only real (float) variables can be continuous, not {:?}",
                    v.name, v.line, v.declared_type
                ),
            ));
        }
        // Allowed `initial` values for the pair (FMI 2.0 cases A–E).
        let allowed: &[Initial] = match (v.causality, v.variability) {
            (C::Output | C::Local, V::Constant) => &[Initial::Exact],
            (C::Parameter | C::StructuralParameter, _) => &[Initial::Exact],
            (C::CalculatedParameter, _) | (C::Local, V::Fixed | V::Tunable) => {
                &[Initial::Approx, Initial::Calculated]
            }
            // FMI 2.0 inputs have no `initial`; FMI 3.0 allows (only) "exact".
            (C::Input, _) => match version {
                FmiVersion::Fmi2 => &[],
                FmiVersion::Fmi3 => &[Initial::Exact],
            },
            (C::Independent, _) => &[],
            _ => &[Initial::Exact, Initial::Approx, Initial::Calculated],
        };
        if let Some(init) = v.initial
            && !allowed.contains(&init)
        {
            return Err(self.err(
                    node,
                    format!(
                        "variable \"{}\" (line {}): initial={:?} is illegal for causality={:?}, variability={:?} (allowed: {:?})",
                        v.name, v.line, init, v.causality, v.variability, allowed
                    ),
                ));
        }
        let needs_start = matches!(v.initial, Some(Initial::Exact | Initial::Approx))
            || matches!(
                v.causality,
                C::Input | C::Parameter | C::StructuralParameter
            )
            || v.variability == V::Constant;
        if needs_start
            && v.start.is_none()
            && !matches!(v.declared_type, DeclaredType::Binary | DeclaredType::Clock)
        {
            return Err(self.err(
                node,
                format!(
                    "variable \"{}\" (line {}): a start value is required for causality={:?}, variability={:?}",
                    v.name, v.line, v.causality, v.variability
                ),
            ));
        }
        Ok(())
    }

    /// FMI 3.0: value references are unique across all variables. FMI 2.0: unique per
    /// base type, except that variables sharing one are aliases; an alias set may contain
    /// at most one variable the master can set (an input or a parameter), else setting
    /// one would silently change the other.
    fn check_value_references(&self, md: &ModelDescription) -> Result<(), ImportError> {
        let mut seen: HashMap<(u8, u32), &ScalarVariable> = HashMap::new();
        for v in &md.variables {
            let class = match md.fmi_version {
                FmiVersion::Fmi3 => 0,
                FmiVersion::Fmi2 => match v.declared_type {
                    DeclaredType::Real => 1,
                    DeclaredType::Integer | DeclaredType::Enumeration => 2,
                    DeclaredType::Boolean => 3,
                    _ => 4,
                },
            };
            let settable =
                |x: &ScalarVariable| matches!(x.causality, Causality::Input | Causality::Parameter);
            match seen.get(&(class, v.value_reference)) {
                None => {
                    seen.insert((class, v.value_reference), v);
                }
                Some(first) => {
                    let dup =
                        md.fmi_version == FmiVersion::Fmi3 || (settable(first) && settable(v));
                    if dup {
                        return Err(ImportError::Invalid {
                            file: self.file.to_string(),
                            line: v.line,
                            message: format!(
                                "variable \"{}\" (line {}): duplicate value reference {} (already used by \"{}\" on line {}){}",
                                v.name,
                                v.line,
                                v.value_reference,
                                first.name,
                                first.line,
                                if md.fmi_version == FmiVersion::Fmi2 {
                                    "; both are settable, so they cannot be aliases"
                                } else {
                                    ""
                                }
                            ),
                        });
                    }
                    if settable(v) {
                        // Keep the settable member as the representative of the alias set.
                        seen.insert((class, v.value_reference), v);
                    }
                }
            }
        }
        Ok(())
    }

    /// Variable names are unique and non-empty (the master addresses variables by name), and
    /// every unit a variable names is defined in `<UnitDefinitions>` (FMI 2.0 section 2.2.2,
    /// FMI 3.0 section 2.4.3): an undefined unit cannot be converted and would be passed on
    /// unconverted.
    fn check_names_and_units(&self, md: &ModelDescription) -> Result<(), ImportError> {
        let mut seen: HashMap<&str, u32> = HashMap::with_capacity(md.variables.len());
        for v in &md.variables {
            if let Some(first) = seen.insert(v.name.as_str(), v.line) {
                return Err(ImportError::Invalid {
                    file: self.file.to_string(),
                    line: v.line,
                    message: format!(
                        "variable \"{}\" (line {}): the name is already used by the variable on line {first}",
                        v.name, v.line
                    ),
                });
            }
        }
        let units: std::collections::HashSet<&str> = md
            .unit_definitions
            .iter()
            .map(|u| u.name.as_str())
            .collect();
        for v in &md.variables {
            if let Some(u) = &v.unit
                && !units.contains(u.as_str())
            {
                return Err(ImportError::Invalid {
                    file: self.file.to_string(),
                    line: v.line,
                    message: format!(
                        "variable \"{}\" (line {}): unit \"{u}\" is not defined in <UnitDefinitions>",
                        v.name, v.line
                    ),
                });
            }
        }
        Ok(())
    }

    fn model_structure(
        &self,
        node: Node,
        md: &mut ModelDescription,
        index_to_vr: &[Option<u32>],
        skipped_vrs: &std::collections::HashSet<u32>,
    ) -> Result<(), ImportError> {
        let version = md.fmi_version;
        let known: std::collections::HashSet<u32> =
            md.variables.iter().map(|v| v.value_reference).collect();
        let resolve = |n: Node, text: &str, what: &str| -> Result<Option<u32>, ImportError> {
            let num: u64 = text.trim().parse().map_err(|_| {
                self.err(
                    n,
                    format!(
                        "<{}>: {what} \"{text}\" is not a number",
                        n.tag_name().name()
                    ),
                )
            })?;
            match version {
                FmiVersion::Fmi2 => {
                    let idx = num as usize;
                    match idx.checked_sub(1).and_then(|i| index_to_vr.get(i)) {
                        Some(vr) => Ok(*vr),
                        None => Err(self.err(
                            n,
                            format!(
                                "<{}>: {what} {num} does not name a ScalarVariable (there are {})",
                                n.tag_name().name(),
                                index_to_vr.len()
                            ),
                        )),
                    }
                }
                FmiVersion::Fmi3 => match u32::try_from(num) {
                    Ok(vr) if known.contains(&vr) => Ok(Some(vr)),
                    // References to skipped array variables are dropped.
                    Ok(vr) if skipped_vrs.contains(&vr) => Ok(None),
                    _ => Err(self.err(
                        n,
                        format!(
                            "<{}>: {what} {num} is not the value reference of any variable",
                            n.tag_name().name()
                        ),
                    )),
                },
            }
        };
        let unknown = |n: Node| -> Result<Option<Unknown>, ImportError> {
            let (attr, what) = match version {
                FmiVersion::Fmi2 => ("index", "index"),
                FmiVersion::Fmi3 => ("valueReference", "valueReference"),
            };
            let Some(text) = n.attribute(attr) else {
                return Err(self.err(
                    n,
                    format!("<{}> has no {attr} attribute", n.tag_name().name()),
                ));
            };
            let Some(vr) = resolve(n, text, what)? else {
                return Ok(None);
            };
            let dependencies = match n.attribute("dependencies") {
                None => None,
                Some(deps) => {
                    let mut out = Vec::new();
                    for d in deps.split_whitespace() {
                        if let Some(vr) = resolve(n, d, "dependency")? {
                            out.push(vr);
                        }
                    }
                    Some(out)
                }
            };
            Ok(Some(Unknown {
                value_reference: vr,
                dependencies,
            }))
        };
        for child in node.children().filter(Node::is_element) {
            match (version, child.tag_name().name()) {
                (FmiVersion::Fmi2, "Outputs") => {
                    for u in children_named(child, "Unknown") {
                        md.outputs.extend(unknown(u)?);
                    }
                }
                (FmiVersion::Fmi2, "InitialUnknowns") => {
                    for u in children_named(child, "Unknown") {
                        md.initial_unknowns.extend(unknown(u)?);
                    }
                }
                (FmiVersion::Fmi3, "Output") => md.outputs.extend(unknown(child)?),
                (FmiVersion::Fmi3, "InitialUnknown") => md.initial_unknowns.extend(unknown(child)?),
                _ => {}
            }
        }
        Ok(())
    }
}

fn children_named<'a, 'input>(
    node: Node<'a, 'input>,
    name: &'static str,
) -> impl Iterator<Item = Node<'a, 'input>> {
    node.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == name)
}

fn parse_bool(s: &str) -> Option<bool> {
    match s.trim() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

/// A model identifier names the binary `binaries/<platform>/<modelIdentifier>.<ext>`
/// inside the FMU, so it must be a plain file name: a path (`/abs/evil`, `../../x`) would
/// make the master load a library outside the archive.
pub(crate) fn check_model_identifier(id: &str) -> Result<(), &'static str> {
    if id.is_empty() {
        return Err("it is empty");
    }
    if id == "." || id == ".." {
        return Err("it must be a plain file name");
    }
    if id.contains(['/', '\\', ':', '\0']) {
        return Err("it must be a plain file name, without path separators");
    }
    if id.chars().any(char::is_control) {
        return Err("it contains control characters");
    }
    Ok(())
}
