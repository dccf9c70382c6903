//! The SSP 1.0 system descriptions `systems/*.ssd`, generated so the co-simulation and the
//! direct runs cannot drift apart (a test compares the checked-in files with
//! [`all_systems`]).
//!
//! Every file is written to run unchanged in other SSP masters (ecos, libcosim; issue 10):
//!
//! - each component declares an `ssd:Connector` (kind and type read from the FMU's
//!   checked-in modelDescription, `modelDescriptions/fmi3/`) for every variable that is
//!   connected or bound, because SSP connections refer to *declared* connectors;
//! - every value that defines the actuator (motor constants, gear, spring, load) is bound
//!   explicitly, not only the `preset` enumeration, so a master that ignores an
//!   enumeration binding still simulates the right actuator;
//! - enumerations are bound as `ssv:Enumeration` with the item name, and their types are
//!   declared in `ssd:Enumerations` (see [`ENUMERATION_BINDING`]).
//!
//! FMU sources are relative to the `.ssd`: `../target/fmus/fmi3/<Model>.fmu`, where
//! `cargo xtask fmus` puts them with the default target directory. A `.ssp` archive
//! rewrites them to `resources/<Model>.fmu`.

pub mod exoskeleton;

use crate::bench::{self, Actuator, LoadCase};
use sea_physics::{DrivetrainParams, LoadMode};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Where the FMUs are, relative to `systems/`.
pub const FMU_DIR: &str = "../target/fmus/fmi3";

/// How enumeration parameters are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnumerationBinding {
    /// `ssv:Enumeration value="<item name>"` (SSP 1.0's own form).
    ItemName,
    /// `ssv:Integer value="<item value>"` and `ssc:Integer` connectors, no
    /// `ssd:Enumerations`: for readers without SSP enumerations. ecos 0.7.2 throws on an
    /// `ssv:Enumeration` value and libcosim 0.0.6 aborts on an `ssc:Enumeration`
    /// connector; both accept this form (FMI 2 enumerations are integers on the wire).
    Integer,
}

/// The form the checked-in systems use.
pub const ENUMERATION_BINDING: EnumerationBinding = EnumerationBinding::ItemName;

/// The name of every component's inline parameter set. SSP applies every binding; ecos
/// applies only the parameter set named at initialisation (`init(parameter_set=…)`) and
/// groups sets by name across components, so one common name selects them all.
pub const PARAMETER_SET: &str = "default";

/// A parameter value in a binding.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `ssv:Real`.
    Real(f64),
    /// `ssv:Integer`.
    Integer(i64),
    /// `ssv:Boolean`.
    Boolean(bool),
    /// `ssv:String`.
    String(String),
    /// An enumeration item, by name (`ssv:Enumeration`); the item must exist in the
    /// variable's declared type.
    Enumeration(&'static str),
}

/// The type of a variable as SSP names it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SspType {
    /// `ssc:Real` (FMI 3 Float64/Float32, FMI 2 Real).
    Real,
    /// `ssc:Integer` (FMI integers).
    Integer,
    /// `ssc:Boolean`.
    Boolean,
    /// `ssc:String`.
    String,
    /// `ssc:Enumeration name="<declared type>"`.
    Enumeration(String),
}

/// One variable of a modelDescription.
#[derive(Debug, Clone)]
pub struct VariableInfo {
    /// `input`, `output`, `parameter`, `calculatedParameter`, `local`, `independent`.
    pub causality: String,
    /// Its SSP type.
    pub ty: SspType,
}

/// What the generator needs from one FMU's modelDescription.
#[derive(Debug, Clone)]
pub struct ModelInfo {
    /// Model name (the FMU file stem).
    pub model: String,
    /// Variables by name.
    pub variables: BTreeMap<String, VariableInfo>,
    /// Enumeration types: name → items `(name, value)`.
    pub enumerations: BTreeMap<String, Vec<(String, i64)>>,
}

/// The checked-in FMI 3.0 modelDescription of a model, embedded at compile time so the
/// generator works from an installed binary too.
fn model_description_text(model: &str) -> Option<&'static str> {
    macro_rules! md {
        ($($name:literal),* $(,)?) => {
            match model {
                $($name => Some(include_str!(concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/../../modelDescriptions/fmi3/",
                    $name,
                    ".xml"
                ))),)*
                _ => None,
            }
        };
    }
    md!(
        "Motor",
        "HarmonicDrive",
        "Spring",
        "Load",
        "SignalSource",
        "Kinematics",
        "AnfisIK",
        "Drive",
        "ArmDynamics",
        "Admittance",
        "Trajectory",
        "InteractionTorque",
        "Gateway"
    )
}

impl ModelInfo {
    /// Parses an FMI 3.0 modelDescription.
    pub fn parse(model: &str, xml: &str) -> Result<ModelInfo, String> {
        let doc = roxmltree::Document::parse(xml)
            .map_err(|e| format!("modelDescription of {model}: {e}"))?;
        let root = doc.root_element();
        let mut enumerations = BTreeMap::new();
        let mut variables = BTreeMap::new();
        for section in root.children().filter(|n| n.is_element()) {
            match section.tag_name().name() {
                "TypeDefinitions" => {
                    for t in section
                        .children()
                        .filter(|n| n.has_tag_name("EnumerationType"))
                    {
                        let items = t
                            .children()
                            .filter(|n| n.has_tag_name("Item"))
                            .map(|i| {
                                let name = i.attribute("name").unwrap_or_default().to_owned();
                                let value = i
                                    .attribute("value")
                                    .and_then(|v| v.parse().ok())
                                    .unwrap_or_default();
                                (name, value)
                            })
                            .collect();
                        enumerations
                            .insert(t.attribute("name").unwrap_or_default().to_owned(), items);
                    }
                }
                "ModelVariables" => {
                    for v in section.children().filter(|n| n.is_element()) {
                        let ty = match v.tag_name().name() {
                            "Float64" | "Float32" => SspType::Real,
                            "Int8" | "Int16" | "Int32" | "Int64" | "UInt8" | "UInt16"
                            | "UInt32" | "UInt64" => SspType::Integer,
                            "Boolean" => SspType::Boolean,
                            "String" => SspType::String,
                            "Enumeration" => SspType::Enumeration(
                                v.attribute("declaredType").unwrap_or_default().to_owned(),
                            ),
                            _ => continue,
                        };
                        let name = v.attribute("name").unwrap_or_default().to_owned();
                        let causality = v.attribute("causality").unwrap_or("local").to_owned();
                        variables.insert(name, VariableInfo { causality, ty });
                    }
                }
                _ => {}
            }
        }
        Ok(ModelInfo {
            model: model.to_owned(),
            variables,
            enumerations,
        })
    }

    /// The checked-in modelDescription of `model`.
    pub fn load(model: &str) -> Result<ModelInfo, String> {
        let xml = model_description_text(model)
            .ok_or_else(|| format!("no checked-in modelDescription for model {model}"))?;
        ModelInfo::parse(model, xml)
    }

    fn variable(&self, name: &str) -> Result<&VariableInfo, String> {
        self.variables
            .get(name)
            .ok_or_else(|| format!("{} has no variable `{name}`", self.model))
    }
}

/// An FMU component of a system.
#[derive(Debug, Clone)]
pub struct Component {
    /// Instance name.
    pub name: String,
    /// Model (FMU file stem under [`FMU_DIR`]).
    pub model: &'static str,
    /// Parameter bindings in the order written.
    pub params: Vec<(String, Value)>,
}

impl Component {
    /// A component without bindings.
    pub fn new(name: impl Into<String>, model: &'static str) -> Self {
        Component {
            name: name.into(),
            model,
            params: Vec::new(),
        }
    }

    /// Adds a binding.
    pub fn bind(mut self, name: &str, value: Value) -> Self {
        self.params.push((name.to_owned(), value));
        self
    }

    /// Adds several bindings.
    pub fn bind_all(mut self, params: impl IntoIterator<Item = (&'static str, Value)>) -> Self {
        self.params
            .extend(params.into_iter().map(|(n, v)| (n.to_owned(), v)));
        self
    }
}

/// A connector of a (sub)system: its interface to the enclosing system.
#[derive(Debug, Clone)]
pub struct SystemConnector {
    /// Name.
    pub name: String,
    /// `input` or `output`.
    pub kind: &'static str,
    /// Its type.
    pub ty: SspType,
    /// What it carries (documentation).
    pub description: String,
}

/// A connection; `None` as element is the enclosing system's own connector.
#[derive(Debug, Clone)]
pub struct Connection {
    /// Start element and connector.
    pub from: (Option<String>, String),
    /// End element and connector.
    pub to: (Option<String>, String),
}

impl Connection {
    /// `a.x → b.y` between two elements.
    pub fn new(a: &str, ac: &str, b: &str, bc: &str) -> Self {
        Connection {
            from: (Some(a.to_owned()), ac.to_owned()),
            to: (Some(b.to_owned()), bc.to_owned()),
        }
    }
    /// The enclosing system's connector `sc` → `b.bc`.
    pub fn from_system(sc: &str, b: &str, bc: &str) -> Self {
        Connection {
            from: (None, sc.to_owned()),
            to: (Some(b.to_owned()), bc.to_owned()),
        }
    }
    /// `a.ac` → the enclosing system's connector `sc`.
    pub fn to_system(a: &str, ac: &str, sc: &str) -> Self {
        Connection {
            from: (Some(a.to_owned()), ac.to_owned()),
            to: (None, sc.to_owned()),
        }
    }
}

/// An element of a system.
#[derive(Debug, Clone)]
pub enum Element {
    /// An FMU.
    Component(Component),
    /// A nested system.
    System(System),
}

/// An `ssd:System`.
#[derive(Debug, Clone, Default)]
pub struct System {
    /// Name.
    pub name: String,
    /// Its connectors (for nested systems: the documented interface).
    pub connectors: Vec<SystemConnector>,
    /// Components and subsystems.
    pub elements: Vec<Element>,
    /// Connections inside it.
    pub connections: Vec<Connection>,
}

/// A whole `.ssd` file.
#[derive(Debug, Clone)]
pub struct Description {
    /// `name` of the SystemStructureDescription.
    pub name: String,
    /// What it is (an XML comment at the top).
    pub description: String,
    /// The root system.
    pub system: System,
    /// Default stop time.
    pub stop_time: f64,
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn ssc_type(ty: &SspType) -> String {
    match ty {
        SspType::Real => "<ssc:Real/>".into(),
        SspType::Integer => "<ssc:Integer/>".into(),
        SspType::Boolean => "<ssc:Boolean/>".into(),
        SspType::String => "<ssc:String/>".into(),
        SspType::Enumeration(t) => format!("<ssc:Enumeration name=\"{}\"/>", xml_escape(t)),
    }
}

struct Writer {
    out: String,
    /// Enumeration types used by connectors: name → items.
    enumerations: BTreeMap<String, Vec<(String, i64)>>,
    binding: EnumerationBinding,
}

impl Writer {
    fn line(&mut self, depth: usize, text: &str) {
        for _ in 0..depth {
            self.out.push_str("  ");
        }
        self.out.push_str(text);
        self.out.push('\n');
    }

    fn value_xml(&self, info: &ModelInfo, name: &str, v: &Value) -> Result<String, String> {
        let var = info.variable(name)?;
        let mismatch = |what: &str| {
            Err(format!(
                "{}.{name} is {:?}, bound as {what}",
                info.model, var.ty
            ))
        };
        Ok(match (v, &var.ty) {
            (Value::Real(x), SspType::Real) => format!("<ssv:Real value=\"{x:?}\"/>"),
            (Value::Integer(i), SspType::Integer) => format!("<ssv:Integer value=\"{i}\"/>"),
            (Value::Boolean(b), SspType::Boolean) => format!("<ssv:Boolean value=\"{b}\"/>"),
            (Value::String(s), SspType::String) => {
                format!("<ssv:String value=\"{}\"/>", xml_escape(s))
            }
            (Value::Enumeration(item), SspType::Enumeration(t)) => {
                let items = info
                    .enumerations
                    .get(t)
                    .ok_or_else(|| format!("{}: enumeration type {t} not declared", info.model))?;
                let Some((_, code)) = items.iter().find(|(n, _)| n == item) else {
                    return Err(format!(
                        "{}.{name}: `{item}` is not an item of {t} ({})",
                        info.model,
                        items
                            .iter()
                            .map(|(n, _)| n.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                };
                match self.binding {
                    EnumerationBinding::ItemName => {
                        format!("<ssv:Enumeration value=\"{}\"/>", xml_escape(item))
                    }
                    EnumerationBinding::Integer => format!("<ssv:Integer value=\"{code}\"/>"),
                }
            }
            (Value::Real(_), _) => return mismatch("ssv:Real"),
            (Value::Integer(_), _) => return mismatch("ssv:Integer"),
            (Value::Boolean(_), _) => return mismatch("ssv:Boolean"),
            (Value::String(_), _) => return mismatch("ssv:String"),
            (Value::Enumeration(_), _) => return mismatch("ssv:Enumeration"),
        })
    }

    fn component(
        &mut self,
        depth: usize,
        c: &Component,
        used: &[String],
        source_dir: &str,
    ) -> Result<(), String> {
        let info = ModelInfo::load(c.model)?;
        // Connectors: connected variables in model order, then bound ones.
        let mut names: Vec<&str> = Vec::new();
        for n in used
            .iter()
            .map(String::as_str)
            .chain(c.params.iter().map(|(n, _)| n.as_str()))
        {
            if !names.contains(&n) {
                names.push(n);
            }
        }
        self.line(
            depth,
            &format!(
                "<ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{source_dir}/{}.fmu\">",
                c.name, c.model
            ),
        );
        self.line(depth + 1, "<ssd:Connectors>");
        for n in &names {
            let var = info.variable(n)?;
            let kind = match var.causality.as_str() {
                k @ ("input" | "output" | "parameter" | "calculatedParameter") => k,
                other => {
                    return Err(format!(
                        "{}.{n} has causality {other}: it cannot be a connector",
                        info.model
                    ));
                }
            };
            let ty = match (&var.ty, self.binding) {
                (SspType::Enumeration(t), EnumerationBinding::ItemName) => {
                    if let Some(items) = info.enumerations.get(t) {
                        self.enumerations.insert(t.clone(), items.clone());
                    }
                    var.ty.clone()
                }
                (SspType::Enumeration(_), EnumerationBinding::Integer) => SspType::Integer,
                (ty, _) => ty.clone(),
            };
            self.line(
                depth + 2,
                &format!(
                    "<ssd:Connector name=\"{n}\" kind=\"{kind}\">{}</ssd:Connector>",
                    ssc_type(&ty)
                ),
            );
        }
        self.line(depth + 1, "</ssd:Connectors>");
        if !c.params.is_empty() {
            self.line(depth + 1, "<ssd:ParameterBindings>");
            self.line(depth + 2, "<ssd:ParameterBinding>");
            self.line(depth + 3, "<ssd:ParameterValues>");
            self.line(
                depth + 4,
                &format!("<ssv:ParameterSet version=\"1.0\" name=\"{PARAMETER_SET}\">"),
            );
            self.line(depth + 5, "<ssv:Parameters>");
            for (p, v) in &c.params {
                let value = self.value_xml(&info, p, v)?;
                self.line(
                    depth + 6,
                    &format!("<ssv:Parameter name=\"{p}\">{value}</ssv:Parameter>"),
                );
            }
            self.line(depth + 5, "</ssv:Parameters>");
            self.line(depth + 4, "</ssv:ParameterSet>");
            self.line(depth + 3, "</ssd:ParameterValues>");
            self.line(depth + 2, "</ssd:ParameterBinding>");
            self.line(depth + 1, "</ssd:ParameterBindings>");
        }
        self.line(depth, "</ssd:Component>");
        Ok(())
    }

    fn system(&mut self, depth: usize, s: &System, source_dir: &str) -> Result<(), String> {
        let element_names: Vec<&str> = s
            .elements
            .iter()
            .map(|e| match e {
                Element::Component(c) => c.name.as_str(),
                Element::System(s) => s.name.as_str(),
            })
            .collect();
        for c in &s.connections {
            for (e, k) in [&c.from, &c.to] {
                match e {
                    Some(e) if !element_names.contains(&e.as_str()) => {
                        return Err(format!(
                            "system {}: connection to unknown element {e}",
                            s.name
                        ));
                    }
                    None if !s.connectors.iter().any(|sc| &sc.name == k) => {
                        return Err(format!("system {}: no connector {k}", s.name));
                    }
                    _ => {}
                }
            }
        }
        self.line(depth, &format!("<ssd:System name=\"{}\">", s.name));
        if !s.connectors.is_empty() {
            self.line(depth + 1, "<ssd:Connectors>");
            for c in &s.connectors {
                self.line(
                    depth + 2,
                    &format!(
                        "<!-- {} -->",
                        xml_escape(&c.description).replace("--", "- -")
                    ),
                );
                self.line(
                    depth + 2,
                    &format!(
                        "<ssd:Connector name=\"{}\" kind=\"{}\">{}</ssd:Connector>",
                        c.name,
                        c.kind,
                        ssc_type(&c.ty)
                    ),
                );
            }
            self.line(depth + 1, "</ssd:Connectors>");
        }
        self.line(depth + 1, "<ssd:Elements>");
        for e in &s.elements {
            match e {
                Element::Component(c) => {
                    let used: Vec<String> = s
                        .connections
                        .iter()
                        .flat_map(|k| [&k.from, &k.to])
                        .filter(|(e, _)| e.as_deref() == Some(c.name.as_str()))
                        .map(|(_, k)| k.clone())
                        .collect();
                    self.component(depth + 2, c, &used, source_dir)?;
                }
                Element::System(sub) => self.system(depth + 2, sub, source_dir)?,
            }
        }
        self.line(depth + 1, "</ssd:Elements>");
        if !s.connections.is_empty() {
            self.line(depth + 1, "<ssd:Connections>");
            for c in &s.connections {
                let end = |(e, k): &(Option<String>, String), which: &str| match e {
                    Some(e) => format!("{which}Element=\"{e}\" {which}Connector=\"{k}\""),
                    None => format!("{which}Connector=\"{k}\""),
                };
                self.line(
                    depth + 2,
                    &format!(
                        "<ssd:Connection {} {}/>",
                        end(&c.from, "start"),
                        end(&c.to, "end")
                    ),
                );
            }
            self.line(depth + 1, "</ssd:Connections>");
        }
        self.line(depth, "</ssd:System>");
        Ok(())
    }
}

impl Description {
    /// The SSD text with FMU sources under `source_dir` (relative to the file) and
    /// enumerations bound in the form `binding`.
    pub fn to_xml_with(
        &self,
        source_dir: &str,
        binding: EnumerationBinding,
    ) -> Result<String, String> {
        let mut w = Writer {
            out: String::new(),
            enumerations: BTreeMap::new(),
            binding,
        };
        w.line(0, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
        w.line(
            0,
            &format!(
                "<!-- Generated by `exocosim analyse systems` (crates/sea-analysis/src/ssd.rs). {} -->",
                xml_escape(&self.description).replace("--", "- -")
            ),
        );
        w.line(
            0,
            &format!(
                "<ssd:SystemStructureDescription xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"{}\">",
                self.name
            ),
        );
        w.system(1, &self.system, source_dir)?;
        if !w.enumerations.is_empty() {
            w.line(1, "<ssd:Enumerations>");
            let enums = std::mem::take(&mut w.enumerations);
            for (name, items) in &enums {
                w.line(2, &format!("<ssc:Enumeration name=\"{name}\">"));
                for (item, value) in items {
                    w.line(3, &format!("<ssc:Item name=\"{item}\" value=\"{value}\"/>"));
                }
                w.line(2, "</ssc:Enumeration>");
            }
            w.line(1, "</ssd:Enumerations>");
        }
        let _ = writeln!(
            w.out,
            "  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"{}\"/>",
            self.stop_time
        );
        w.line(0, "</ssd:SystemStructureDescription>");
        Ok(w.out)
    }

    /// The SSD text as checked in under `systems/`.
    pub fn to_xml(&self) -> Result<String, String> {
        self.to_xml_with(FMU_DIR, ENUMERATION_BINDING)
    }
}

/// The wiring of the bench (issue 4): source → motor → gear → spring ↔ load, torques back.
pub const CONNECTIONS: [(&str, &str, &str, &str); 9] = [
    ("source", "y", "motor", "current_command"),
    ("motor", "angle", "gear", "motor_angle"),
    ("motor", "speed", "gear", "motor_speed"),
    ("gear", "output_angle", "spring", "gear_angle"),
    ("gear", "output_speed", "spring", "gear_speed"),
    ("load", "angle", "spring", "load_angle"),
    ("load", "speed", "spring", "load_speed"),
    ("spring", "torque", "gear", "output_torque"),
    ("spring", "torque", "load", "torque"),
];

/// The gear's shaft torque back to the motor (listed apart for readability).
pub const SHAFT_CONNECTION: (&str, &str, &str, &str) =
    ("gear", "shaft_torque", "motor", "load_torque");

/// Every constant of the Motor FMU that defines the actuator, from `m`, with the preset.
pub fn motor_bindings(
    m: &sea_physics::MotorParams,
    preset: &'static str,
) -> Vec<(&'static str, Value)> {
    vec![
        ("preset", Value::Enumeration(preset)),
        ("supply_voltage", Value::Real(m.supply_voltage)),
        ("terminal_resistance", Value::Real(m.terminal_resistance)),
        ("terminal_inductance", Value::Real(m.terminal_inductance)),
        ("torque_constant", Value::Real(m.torque_constant)),
        ("back_emf_constant", Value::Real(m.back_emf_constant)),
        ("rotor_inertia", Value::Real(m.rotor_inertia)),
        ("extra_inertia", Value::Real(m.extra_inertia)),
        (
            "current_time_constant",
            Value::Real(m.current_time_constant),
        ),
        ("drive_current_limit", Value::Real(m.drive_current_limit)),
        ("no_load_current", Value::Real(m.no_load_current)),
        (
            "coulomb_friction_torque",
            Value::Real(m.coulomb_friction_torque),
        ),
        ("viscous_friction", Value::Real(m.viscous_friction)),
        (
            "friction_regularisation_speed",
            Value::Real(m.friction_regularisation_speed),
        ),
        ("nominal_current", Value::Real(m.nominal_current)),
        (
            "thermal_time_constant",
            Value::Real(m.thermal_time_constant),
        ),
    ]
}

/// Every constant of the HarmonicDrive FMU.
pub fn gear_bindings(g: &sea_physics::HarmonicDriveParams) -> Vec<(&'static str, Value)> {
    vec![
        ("ratio", Value::Real(g.ratio)),
        (
            "nominal_output_torque",
            Value::Real(g.nominal_output_torque),
        ),
        ("nominal_efficiency", Value::Real(g.nominal_efficiency)),
        (
            "efficiency_correction",
            Value::Real(g.efficiency_correction),
        ),
        ("no_load_input_torque", Value::Real(g.no_load_input_torque)),
        ("regularisation_speed", Value::Real(g.regularisation_speed)),
    ]
}

/// Every constant of the Spring FMU, with the preset.
pub fn spring_bindings(
    s: &sea_physics::SpringParams,
    preset: &'static str,
) -> Vec<(&'static str, Value)> {
    vec![
        ("preset", Value::Enumeration(preset)),
        ("stiffness", Value::Real(s.stiffness)),
        ("damping", Value::Real(s.damping)),
        ("hysteresis_torque", Value::Real(s.hysteresis_torque)),
        ("hysteresis_stiffness", Value::Real(s.hysteresis_stiffness)),
        ("configured_stiffness", Value::Real(s.configured_stiffness)),
        ("encoder_bits", Value::Integer(i64::from(s.encoder_bits))),
        (
            "load_encoder_mounting",
            Value::Enumeration(match s.load_encoder_mounting {
                sea_physics::EncoderMounting::Parallel => "parallel",
                sea_physics::EncoderMounting::Specular => "specular",
            }),
        ),
        ("gear_encoder_offset", Value::Real(s.gear_encoder_offset)),
        ("load_encoder_offset", Value::Real(s.load_encoder_offset)),
    ]
}

/// Bindings of the Motor, HarmonicDrive, Spring and Load FMUs for a parameter set.
fn drivetrain_bindings(
    actuator: Actuator,
    p: &DrivetrainParams,
) -> [Vec<(&'static str, Value)>; 4] {
    let motor = motor_bindings(
        &p.motor,
        match actuator {
            Actuator::Ec45Spt1p => "EC45flat",
            _ => "EC90flat",
        },
    );
    let spring = spring_bindings(
        &p.spring,
        match actuator {
            Actuator::Ec90Sta => "STA",
            Actuator::Ec90Spt2p => "SPT2P",
            Actuator::Ec45Spt1p => "SPT1P",
        },
    );
    let l = &p.load;
    let load = vec![
        (
            "mode",
            Value::Enumeration(match l.mode {
                LoadMode::Wall => "wall",
                LoadMode::FiniteInertia => "finite_inertia",
                LoadMode::Free => "free",
                LoadMode::ConstantTorque => "constant_torque",
            }),
        ),
        ("mass", Value::Real(l.mass)),
        ("mass_distance", Value::Real(l.mass_distance)),
        ("mass_inertia", Value::Real(l.mass_inertia)),
        ("rod_length", Value::Real(l.rod_length)),
        ("rod_mass", Value::Real(l.rod_mass)),
        ("gravity", Value::Boolean(l.gravity)),
        ("gravity_acceleration", Value::Real(l.gravity_acceleration)),
        ("axis_tilt", Value::Real(l.axis_tilt)),
        ("attached_inertia", Value::Real(l.attached_inertia)),
        ("resistive_torque", Value::Real(l.resistive_torque)),
        ("fixture_stiffness", Value::Real(l.fixture_stiffness)),
        ("fixture_damping", Value::Real(l.fixture_damping)),
    ];
    [motor, gear_bindings(&p.gear), spring, load]
}

/// One bench system.
pub fn bench_system(
    name: &str,
    description: &str,
    stop_time: f64,
    actuator: Actuator,
    params: &DrivetrainParams,
    source: &[(&'static str, Value)],
) -> Description {
    let [motor, gear, spring, load] = drivetrain_bindings(actuator, params);
    let elements = vec![
        Element::Component(Component::new("source", "SignalSource").bind_all(source.to_vec())),
        Element::Component(Component::new("motor", "Motor").bind_all(motor)),
        Element::Component(Component::new("gear", "HarmonicDrive").bind_all(gear)),
        Element::Component(Component::new("spring", "Spring").bind_all(spring)),
        Element::Component(Component::new("load", "Load").bind_all(load)),
    ];
    let connections = CONNECTIONS
        .iter()
        .chain([&SHAFT_CONNECTION])
        .map(|(a, ac, b, bc)| Connection::new(a, ac, b, bc))
        .collect();
    Description {
        name: name.to_owned(),
        description: format!(
            "Bench parameter set of crates/sea-analysis/src/bench.rs. {description}"
        ),
        system: System {
            name: "bench".into(),
            connectors: Vec::new(),
            elements,
            connections,
        },
        stop_time,
    }
}

/// One bench system's SSD text.
pub fn system_xml(
    name: &str,
    description: &str,
    stop_time: f64,
    actuator: Actuator,
    params: &DrivetrainParams,
    source: &[(&'static str, Value)],
) -> String {
    bench_system(name, description, stop_time, actuator, params, source)
        .to_xml()
        .unwrap_or_else(|e| panic!("system {name}: {e}"))
}

/// The bench systems as descriptions: `(file name, description)`.
pub fn bench_descriptions() -> Vec<(String, Description)> {
    let mut out = Vec::new();
    for a in Actuator::ALL {
        let slug = a.name().to_lowercase();
        let c = bench::bench_chirp(120.0);
        let source = vec![
            ("waveform", Value::Enumeration("chirp")),
            ("amplitude", Value::Real(c.amplitude)),
            ("offset", Value::Real(c.offset)),
            ("f0", Value::Real(c.f0)),
            ("f1", Value::Real(c.f1)),
            ("duration", Value::Real(c.duration)),
            ("sweep", Value::Enumeration("logarithmic")),
            ("bidirectional", Value::Boolean(c.bidirectional)),
        ];
        let name = format!("sea-wall-chirp-{slug}");
        out.push((
            format!("{name}.ssd"),
            bench_system(
                &name,
                &format!(
                    "{} on the wall (thesis 2.4.1, 3.1.2), logarithmic bidirectional chirp to 20 Hz",
                    a.name()
                ),
                c.duration,
                a,
                &a.params(bench::bench_wall()),
                &source,
            ),
        ));
        let r = bench::bench_ramp(a);
        let steps = r
            .steps
            .iter()
            .map(|[t, v]| format!("{t}:{v}"))
            .collect::<Vec<_>>()
            .join(";");
        let source = vec![
            ("waveform", Value::Enumeration("ramped_steps")),
            ("initial_value", Value::Real(r.initial)),
            ("ramp_steps", Value::String(steps)),
            ("ramp_slope", Value::Real(r.slope)),
        ];
        let name = format!("sea-pendulum-ramp-{slug}");
        out.push((
            format!("{name}.ssd"),
            bench_system(
                &name,
                &format!(
                    "{} with 3 kg on a 0.6 m rod (thesis 2.4.1, 3.1.2), ramped steps -4 A to 4 A (EC45) or the same torque (EC90)",
                    a.name()
                ),
                44.0,
                a,
                &a.params(sea_physics::LoadParams::bench_pendulum()),
                &source,
            ),
        ));
    }
    for case in LoadCase::ALL {
        let a = Actuator::Ec90Sta;
        let p = a.params(case.load());
        let source = vec![
            ("waveform", Value::Enumeration("constant")),
            ("offset", Value::Real(bench::table_3_1_current(&p))),
        ];
        let slug = case.name().replace(' ', "-");
        let name = format!("sea-load-case-{slug}");
        out.push((
            format!("{name}.ssd"),
            bench_system(
                &name,
                &format!(
                    "Table 3.1 '{}': EC90-STA, 0.25 N.m at the motor, {} N.m resistive load",
                    case.name(),
                    case.load_torque()
                ),
                3.0,
                a,
                &p,
                &source,
            ),
        ));
    }
    out
}

/// Every generated system: `(file name, SSD text)`.
pub fn all_systems() -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = bench_descriptions()
        .into_iter()
        .map(|(file, d)| {
            let text = d.to_xml().unwrap_or_else(|e| panic!("systems/{file}: {e}"));
            (file, text)
        })
        .collect();
    out.extend(exoskeleton::all_systems());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The checked-in files equal the generator's; with `EXOCOSIM_BLESS_SYSTEMS=1` this
    /// rewrites them instead (what `exocosim analyse systems` does, without the master).
    #[test]
    fn checked_in_systems_match_or_are_blessed() {
        let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../systems"));
        let bless = std::env::var_os("EXOCOSIM_BLESS_SYSTEMS").is_some();
        for (file, text) in all_systems() {
            let path = dir.join(&file);
            if bless {
                std::fs::write(&path, &text).unwrap();
            } else {
                let current = std::fs::read_to_string(&path).unwrap_or_default();
                assert!(current == text, "systems/{file} is out of date");
            }
        }
    }

    #[test]
    fn connectors_carry_kind_and_type_from_the_model_description() {
        let xml = all_systems()
            .into_iter()
            .find(|(f, _)| f == "sea-wall-chirp-ec90-sta.ssd")
            .unwrap()
            .1;
        assert!(xml.contains(
            "<ssd:Connector name=\"current_command\" kind=\"input\"><ssc:Real/></ssd:Connector>"
        ));
        assert!(xml.contains(
            "<ssd:Connector name=\"preset\" kind=\"parameter\"><ssc:Enumeration name=\"MotorPreset\"/></ssd:Connector>"
        ));
        assert!(xml.contains("<ssc:Item name=\"EC90flat\" value=\"2\"/>"));
        assert!(xml.contains("<ssv:Parameter name=\"stiffness\"><ssv:Real value=\"1073.0\"/>"));
    }

    #[test]
    fn a_wrong_binding_is_named() {
        let d = Description {
            name: "x".into(),
            description: String::new(),
            system: System {
                name: "s".into(),
                elements: vec![Element::Component(
                    Component::new("m", "Motor").bind("preset", Value::Enumeration("EC60")),
                )],
                ..System::default()
            },
            stop_time: 1.0,
        };
        let e = d.to_xml().unwrap_err();
        assert!(e.contains("`EC60` is not an item of MotorPreset"), "{e}");
        let d2 = Description {
            system: System {
                elements: vec![Element::Component(
                    Component::new("m", "Motor").bind("torque_constant", Value::Integer(1)),
                )],
                ..d.system.clone()
            },
            ..d.clone()
        };
        assert!(d2.to_xml().unwrap_err().contains("torque_constant"));
    }

    #[test]
    fn integer_form_writes_the_item_value() {
        let (_, d) = bench_descriptions().into_iter().next().unwrap();
        let xml = d.to_xml_with(FMU_DIR, EnumerationBinding::Integer).unwrap();
        assert!(xml.contains("<ssv:Parameter name=\"preset\"><ssv:Integer value=\"1\"/>"));
        assert!(!xml.contains("Enumeration"));
    }
}
