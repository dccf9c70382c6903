//! SSP 1.0 System Structure Description reader: `.ssd` files, `.ssp` archives and `.ssv`
//! parameter files, flattened into a [`SystemSpec`].
//!
//! The reader only knows names and files: it does not open FMUs. Whether a connector names a
//! real FMU variable, whether causalities and types match and which unit an FMU variable has
//! are decided by [`crate::system::System::from_spec`], which has the model descriptions. This
//! split lets `exocosim check` report SSD mistakes (unknown elements, inputs with two
//! sources) with file and line even when an FMU is missing.
//!
//! Nested systems are flattened: a component `arm` inside the subsystem `leg` becomes
//! `leg.arm`, and connections that run through system connectors are traced back to the
//! component output that drives them, carrying every hop's transformation and units so the
//! system layer can compose one affine map per flattened connection.

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use crate::model_description::{StartValue, UnitDefinition, ValueKind};

pub mod pack;
pub mod xml_text;

use xml_text::{LineIndex, check_depth};

pub const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
pub const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
pub const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// Annotation type under which exocosim reads per-component settings (`stepMultiple`).
pub const ANNOTATION_TYPE: &str = "org.exocosim";

/// Where something was declared: a file and a 1-based line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Origin {
    pub file: PathBuf,
    pub line: u32,
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}", self.file.display())
        } else {
            write!(f, "{}:{}", self.file.display(), self.line)
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SspError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not well-formed XML: {message}")]
    Xml { path: PathBuf, message: String },
    #[error("{path}: cannot read the SSP archive: {message}")]
    Archive { path: PathBuf, message: String },
    #[error("{origin}: {message}")]
    Invalid { origin: Origin, message: String },
}

/// A bound value, where it was written, and whether it is an `ssv:Enumeration` item name
/// still to be resolved against the FMU's enumeration type.
type Bound = (StartValue, Origin, bool);

fn invalid(origin: Origin, message: impl Into<String>) -> SspError {
    SspError::Invalid {
        origin,
        message: message.into(),
    }
}

/// `y = factor * x + offset`: the shape of every SSP transformation and unit conversion the
/// master applies, so a chain of hops composes into one map evaluated per step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    pub factor: f64,
    pub offset: f64,
}

impl Affine {
    pub const IDENTITY: Affine = Affine {
        factor: 1.0,
        offset: 0.0,
    };
    /// `self` applied after `first`.
    pub fn after(self, first: Affine) -> Affine {
        Affine {
            factor: self.factor * first.factor,
            offset: self.factor * first.offset + self.offset,
        }
    }
    pub fn apply(self, x: f64) -> f64 {
        self.factor * x + self.offset
    }
    pub fn is_identity(self) -> bool {
        self.factor == 1.0 && self.offset == 0.0
    }
}

/// A connector declared on a component in the SSD.
#[derive(Debug, Clone)]
pub struct ConnectorSpec {
    pub name: String,
    /// The `kind` attribute as written (`input`, `output`, `parameter`, …).
    pub kind: String,
    /// The type element (`ssc:Real`, …), if any.
    pub value_kind: Option<ValueKind>,
    pub unit: Option<String>,
    pub origin: Origin,
}

/// A value bound to a component variable, from an inline parameter set, an `.ssv` file or
/// the command line.
#[derive(Debug, Clone)]
pub struct ParameterValue {
    pub variable: String,
    pub value: StartValue,
    pub origin: Origin,
}

#[derive(Debug, Clone)]
pub struct ComponentSpec {
    /// Hierarchical name (`subsystem.component`).
    pub name: String,
    /// Absolute path of the FMU.
    pub source: PathBuf,
    pub connectors: Vec<ConnectorSpec>,
    pub parameters: Vec<ParameterValue>,
    /// The component steps every `step_multiple`-th macro step with `step_multiple · h`.
    pub step_multiple: u32,
    /// Run this component's FMU in a child process (`isolate="true"` in the component's
    /// `org.exocosim` annotation; see [`crate::proxy`]).
    pub isolate: bool,
    pub origin: Origin,
}

/// One hop of a flattened connection (one `ssd:Connection` element).
#[derive(Debug, Clone)]
pub struct Hop {
    pub transform: Option<Affine>,
    pub suppress_unit_conversion: bool,
    /// Unit of the hop's start connector as declared in the SSD (`None` at a component
    /// connector without a declared unit: the FMU variable's unit applies).
    pub start_unit: Option<String>,
    pub end_unit: Option<String>,
    pub origin: Origin,
}

/// A flattened connection from one component connector to another.
#[derive(Debug, Clone)]
pub struct ConnectionSpec {
    pub from_component: usize,
    pub from_connector: String,
    pub to_component: usize,
    pub to_connector: String,
    /// Hops in signal-flow order; one for a direct component-to-component connection.
    pub hops: Vec<Hop>,
}

impl ConnectionSpec {
    /// Origin of the last hop (the `ssd:Connection` that ends at the input).
    pub fn origin(&self) -> &Origin {
        &self
            .hops
            .last()
            .expect("a connection has at least one hop")
            .origin
    }
}

/// A flattened system, ready for [`crate::system::System::from_spec`].
#[derive(Debug)]
pub struct SystemSpec {
    pub name: String,
    /// The file the user gave (`.ssd`, `.ssp` or `.fmu`).
    pub file: PathBuf,
    pub components: Vec<ComponentSpec>,
    pub connections: Vec<ConnectionSpec>,
    pub units: Vec<UnitDefinition>,
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    /// Things that do not stop a run but that the user should know about.
    pub warnings: Vec<String>,
    /// The extracted `.ssp` archive; FMU paths point into it, so it lives as long as the spec.
    pub archive_dir: Option<std::sync::Arc<tempfile::TempDir>>,
}

impl SystemSpec {
    /// A lone FMU is a system of one component named after the file stem.
    pub fn single_fmu(path: &Path) -> SystemSpec {
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "fmu".to_owned());
        let source = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
        SystemSpec {
            name: name.clone(),
            file: path.to_owned(),
            components: vec![ComponentSpec {
                name,
                source,
                connectors: Vec::new(),
                parameters: Vec::new(),
                step_multiple: 1,
                isolate: false,
                origin: Origin {
                    file: path.to_owned(),
                    line: 0,
                },
            }],
            connections: Vec::new(),
            units: Vec::new(),
            start_time: None,
            stop_time: None,
            warnings: Vec::new(),
            archive_dir: None,
        }
    }

    pub fn component_index(&self, name: &str) -> Option<usize> {
        self.components.iter().position(|c| c.name == name)
    }
}

/// Reads a system from a `.fmu`, `.ssd` or `.ssp` path, chosen by extension.
pub fn load(path: &Path) -> Result<SystemSpec, SspError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if path.is_dir() && path.join("modelDescription.xml").exists() {
        // An unpacked FMU directory.
        return Ok(SystemSpec::single_fmu(path));
    }
    match ext.as_str() {
        "fmu" => {
            if !path.exists() {
                return Err(SspError::Io {
                    path: path.to_owned(),
                    source: std::io::Error::new(std::io::ErrorKind::NotFound, "FMU file not found"),
                });
            }
            require_regular(path)?;
            Ok(SystemSpec::single_fmu(path))
        }
        "ssp" => load_ssp(path),
        _ => load_ssd(path),
    }
}

/// Extracts an `.ssp` archive into a temporary directory and reads its
/// `SystemStructure.ssd`; FMU sources resolve relative to the archive root.
pub fn load_ssp(path: &Path) -> Result<SystemSpec, SspError> {
    let archive_err = |message: String| SspError::Archive {
        path: path.to_owned(),
        message,
    };
    require_regular(path)?;
    let dir = crate::import::archive::unpack(path, "exocosim-ssp-")
        .map_err(|e| archive_err(e.to_string()))?;
    let ssd = dir.path().join("SystemStructure.ssd");
    if !ssd.exists() {
        return Err(archive_err(
            "no SystemStructure.ssd at the archive root".into(),
        ));
    }
    let text = read_text(&ssd)?;
    // Errors name the archive member, not the temporary path.
    let display = path.join("SystemStructure.ssd");
    let mut spec = parse_ssd(&text, &display, dir.path())?;
    spec.file = path.to_owned();
    spec.archive_dir = Some(std::sync::Arc::new(dir));
    Ok(spec)
}

fn require_regular(path: &Path) -> Result<(), SspError> {
    xml_text::require_regular_file(path)
        .map(|_| ())
        .map_err(|e| match e {
            xml_text::ReadError::Io(source) => SspError::Io {
                path: path.to_owned(),
                source,
            },
            other => SspError::Io {
                path: path.to_owned(),
                source: std::io::Error::new(std::io::ErrorKind::InvalidInput, other.to_string()),
            },
        })
}

pub fn load_ssd(path: &Path) -> Result<SystemSpec, SspError> {
    let text = read_text(path)?;
    let base = path
        .parent()
        .map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        })
        .unwrap_or(Path::new("."));
    let base = std::path::absolute(base).unwrap_or_else(|_| base.to_owned());
    parse_ssd(&text, path, &base)
}

fn read_text(path: &Path) -> Result<String, SspError> {
    xml_text::read_regular_file(path).map_err(|e| match e {
        xml_text::ReadError::Io(source) => SspError::Io {
            path: path.to_owned(),
            source,
        },
        other => SspError::Io {
            path: path.to_owned(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, other.to_string()),
        },
    })
}

/// Parses XML text after the depth pre-scan of [`xml_text::check_depth`]; errors name the
/// file and line.
fn parse_xml<'t>(text: &'t str, path: &Path) -> Result<Document<'t>, SspError> {
    if let Err(e) = check_depth(text) {
        return Err(SspError::Xml {
            path: path.to_owned(),
            message: format!("line {}: {e}", e.line),
        });
    }
    Document::parse(text).map_err(|e| SspError::Xml {
        path: path.to_owned(),
        message: e.to_string(),
    })
}

/// Parses SSD text. `display` names the file in errors; `base` resolves relative sources.
pub fn parse_ssd(text: &str, display: &Path, base: &Path) -> Result<SystemSpec, SspError> {
    let doc = parse_xml(text, display)?;
    let mut reader = Reader {
        file: display.to_owned(),
        base: base.to_owned(),
        doc: &doc,
        lines: LineIndex::new(text),
        components: Vec::new(),
        element_map: HashMap::new(),
        system_connectors: HashMap::new(),
        edges: Vec::new(),
        units: Vec::new(),
        warnings: Vec::new(),
        next_system: 0,
        undeclared: Default::default(),
        pending_enums: Vec::new(),
        system_units: Vec::new(),
    };
    let root = doc.root_element();
    if !is(root, NS_SSD, "SystemStructureDescription") {
        return Err(invalid(
            reader.origin(root),
            format!(
                "root element is <{}>, expected ssd:SystemStructureDescription (namespace {NS_SSD})",
                root.tag_name().name()
            ),
        ));
    }
    let name = root.attribute("name").unwrap_or("system").to_owned();
    let mut start_time = None;
    let mut stop_time = None;
    let mut system = None;
    for child in root.children().filter(Node::is_element) {
        if is(child, NS_SSD, "System") {
            system = Some(child);
        } else if is(child, NS_SSD, "DefaultExperiment") {
            start_time = reader.opt_f64(child, "startTime")?;
            stop_time = reader.opt_f64(child, "stopTime")?;
        } else if is(child, NS_SSD, "Units") {
            reader.read_units(child)?;
        }
    }
    let system = system.ok_or_else(|| invalid(reader.origin(root), "no ssd:System element"))?;
    reader.read_system(system, "")?;
    let connections = reader.flatten()?;
    reader.resolve_enumerations()?;
    reader.check_connector_units()?;
    for (c, (origin, connectors)) in reader.undeclared.take() {
        let comp = &reader.components[c];
        let declared = if comp.connectors.is_empty() {
            "declares no ssd:Connectors".to_owned()
        } else {
            format!(
                "declares only the ssd:Connectors {}",
                comp.connectors
                    .iter()
                    .map(|k| k.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        reader.warnings.push(format!(
            "{origin}: component '{}' {declared}, but connections refer to its undeclared connectors {}; SSP 1.0 requires them to be declared (ecos and libcosim reject this system)",
            comp.name,
            connectors
                .iter()
                .map(|k| format!("'{k}'"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    Ok(SystemSpec {
        name,
        file: display.to_owned(),
        components: reader.components,
        connections,
        units: reader.units,
        start_time,
        stop_time,
        warnings: reader.warnings,
        archive_dir: None,
    })
}

fn is(node: Node, ns: &str, name: &str) -> bool {
    node.is_element() && node.tag_name().name() == name && node.tag_name().namespace() == Some(ns)
}

fn child<'a, 'i>(node: Node<'a, 'i>, ns: &str, name: &str) -> Option<Node<'a, 'i>> {
    node.children().find(|c| is(*c, ns, name))
}

/// What an element name inside a system refers to.
#[derive(Debug, Clone, Copy)]
enum ElementRef {
    Component(usize),
    System(usize),
}

/// A signal node of the un-flattened graph.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum Endpoint {
    Component(usize, String),
    System(usize, String),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Source,
    Sink,
    Unknown,
}

struct Edge {
    from: Endpoint,
    to: Endpoint,
    hop: Hop,
}

struct Reader<'a, 'i> {
    file: PathBuf,
    base: PathBuf,
    #[allow(dead_code)] // the tree the nodes belong to; lines come from `lines`
    doc: &'a Document<'i>,
    lines: LineIndex,
    components: Vec<ComponentSpec>,
    /// (system id, element name) → element.
    element_map: HashMap<(usize, String), ElementRef>,
    /// (system id, connector name) → (declared kind, declared unit).
    system_connectors: HashMap<(usize, String), (String, Option<String>)>,
    edges: Vec<Edge>,
    units: Vec<UnitDefinition>,
    warnings: Vec<String>,
    next_system: usize,
    /// Units named by system connectors: (unit, connector, where).
    system_units: Vec<(String, String, Origin)>,
    /// `ssv:Enumeration` bindings still holding an item name: (component, parameter index).
    pending_enums: Vec<(usize, usize)>,
    /// Components without `ssd:Connectors` that connections refer to: the first such
    /// connection and the connector names, for one warning per component.
    undeclared: std::cell::RefCell<std::collections::BTreeMap<usize, (Origin, Vec<String>)>>,
}

impl<'a, 'i> Reader<'a, 'i> {
    fn origin(&self, node: Node) -> Origin {
        Origin {
            file: self.file.clone(),
            line: self.lines.line(node.range().start),
        }
    }

    fn opt_f64(&self, node: Node, attr: &str) -> Result<Option<f64>, SspError> {
        match node.attribute(attr) {
            None => Ok(None),
            Some(v) => match v.trim().parse::<f64>() {
                Ok(x) if !x.is_nan() => Ok(Some(x)),
                _ => Err(invalid(
                    self.origin(node),
                    format!("attribute {attr}=\"{v}\" is not a number"),
                )),
            },
        }
    }

    fn required<'n>(&self, node: Node<'n, '_>, attr: &str) -> Result<&'n str, SspError> {
        node.attribute(attr).ok_or_else(|| {
            invalid(
                self.origin(node),
                format!("<{}> has no {attr} attribute", node.tag_name().name()),
            )
        })
    }

    fn read_units(&mut self, units: Node) -> Result<(), SspError> {
        for unit in units.children().filter(|c| is(*c, NS_SSC, "Unit")) {
            let name = self.required(unit, "name")?.to_owned();
            let mut def = UnitDefinition {
                name,
                factor: 1.0,
                ..Default::default()
            };
            if let Some(b) = child(unit, NS_SSC, "BaseUnit") {
                for (i, key) in ["kg", "m", "s", "A", "K", "mol", "cd", "rad"]
                    .iter()
                    .enumerate()
                {
                    if let Some(v) = b.attribute(*key) {
                        def.exponents[i] = v.trim().parse().map_err(|_| {
                            invalid(self.origin(b), format!("{key}=\"{v}\" is not an integer"))
                        })?;
                    }
                }
                def.factor = self.opt_f64(b, "factor")?.unwrap_or(1.0);
                def.offset = self.opt_f64(b, "offset")?.unwrap_or(0.0);
                if !(def.factor.is_finite() && def.factor != 0.0 && def.offset.is_finite()) {
                    return Err(invalid(
                        self.origin(b),
                        format!(
                            "unit '{}': factor=\"{}\" offset=\"{}\": the factor must be finite and non-zero, the offset finite",
                            def.name, def.factor, def.offset
                        ),
                    ));
                }
            }
            self.units.retain(|u| u.name != def.name);
            self.units.push(def);
        }
        Ok(())
    }

    fn read_system(&mut self, system: Node, prefix: &str) -> Result<usize, SspError> {
        let id = self.next_system;
        self.next_system += 1;
        if let Some(connectors) = child(system, NS_SSD, "Connectors") {
            for c in connectors
                .children()
                .filter(|c| is(*c, NS_SSD, "Connector"))
            {
                let name = self.required(c, "name")?.to_owned();
                let (_, unit) = connector_type(c);
                let kind = c.attribute("kind").unwrap_or("").to_owned();
                if let Some(u) = &unit {
                    self.system_units
                        .push((u.clone(), name.clone(), self.origin(c)));
                }
                self.system_connectors.insert((id, name), (kind, unit));
            }
        }
        if let Some(units) = child(system, NS_SSD, "Units") {
            self.read_units(units)?;
        }
        if let Some(elements) = child(system, NS_SSD, "Elements") {
            for e in elements.children().filter(Node::is_element) {
                if is(e, NS_SSD, "Component") {
                    let name = self.required(e, "name")?.to_owned();
                    let index = self.read_component(e, &format!("{prefix}{name}"))?;
                    self.insert_element(id, name, ElementRef::Component(index), e)?;
                } else if is(e, NS_SSD, "System") {
                    let name = self.required(e, "name")?.to_owned();
                    let sub = self.read_system(e, &format!("{prefix}{name}."))?;
                    self.insert_element(id, name, ElementRef::System(sub), e)?;
                } else if is(e, NS_SSD, "SignalDictionaryReference") {
                    self.warnings.push(format!(
                        "{}: ssd:SignalDictionaryReference is not supported and was ignored",
                        self.origin(e)
                    ));
                }
            }
        }
        if let Some(bindings) = child(system, NS_SSD, "ParameterBindings") {
            for (name, value) in self.read_bindings(bindings)? {
                self.bind_system_parameter(id, &name, value, bindings)?;
            }
        }
        if let Some(connections) = child(system, NS_SSD, "Connections") {
            for c in connections
                .children()
                .filter(|c| is(*c, NS_SSD, "Connection"))
            {
                self.read_connection(id, c)?;
            }
        }
        Ok(id)
    }

    fn insert_element(
        &mut self,
        system: usize,
        name: String,
        element: ElementRef,
        node: Node,
    ) -> Result<(), SspError> {
        if self
            .element_map
            .insert((system, name.clone()), element)
            .is_some()
        {
            return Err(invalid(
                self.origin(node),
                format!("two elements are named '{name}' in the same system"),
            ));
        }
        Ok(())
    }

    fn read_component(&mut self, node: Node, name: &str) -> Result<usize, SspError> {
        let origin = self.origin(node);
        if let Some(t) = node.attribute("type")
            && t != "application/x-fmu-sharedlibrary"
        {
            return Err(invalid(
                origin,
                format!(
                    "component '{name}' has type \"{t}\"; only FMUs (application/x-fmu-sharedlibrary) are supported"
                ),
            ));
        }
        let source = self.required(node, "source")?;
        let source = self.resolve(source);
        let mut connectors = Vec::new();
        if let Some(cs) = child(node, NS_SSD, "Connectors") {
            for c in cs.children().filter(|c| is(*c, NS_SSD, "Connector")) {
                let (value_kind, unit) = connector_type(c);
                connectors.push(ConnectorSpec {
                    name: self.required(c, "name")?.to_owned(),
                    kind: c.attribute("kind").unwrap_or("").to_owned(),
                    value_kind,
                    unit,
                    origin: self.origin(c),
                });
            }
        }
        let step_multiple = self.step_multiple(node, name)?;
        let isolate = self.isolate_flag(node, name)?;
        let mut parameters = Vec::new();
        let mut enums = Vec::new();
        if let Some(bindings) = child(node, NS_SSD, "ParameterBindings") {
            for (variable, (value, origin, enumeration)) in self.read_bindings(bindings)? {
                if enumeration {
                    enums.push(parameters.len());
                }
                parameters.push(ParameterValue {
                    variable,
                    value,
                    origin,
                });
            }
        }
        let index = self.components.len();
        self.pending_enums
            .extend(enums.into_iter().map(|p| (index, p)));
        self.components.push(ComponentSpec {
            name: name.to_owned(),
            source,
            connectors,
            parameters,
            step_multiple,
            isolate,
            origin,
        });
        Ok(self.components.len() - 1)
    }

    /// `stepMultiple` from an attribute in any namespace, or from an
    /// `ssd:Annotation type="org.exocosim"` child element's attribute.
    fn step_multiple(&self, node: Node, name: &str) -> Result<u32, SspError> {
        let mut found: Option<(Node, &str)> = node
            .attributes()
            .find(|a| a.name() == "stepMultiple")
            .map(|a| (node, a.value()));
        if found.is_none()
            && let Some(anns) = child(node, NS_SSC, "Annotations")
        {
            for ann in anns.children().filter(|c| is(*c, NS_SSC, "Annotation")) {
                if ann.attribute("type") == Some(ANNOTATION_TYPE) {
                    for e in ann.descendants().filter(Node::is_element) {
                        if let Some(v) = e.attribute("stepMultiple") {
                            found = Some((e, v));
                        }
                    }
                }
            }
        }
        match found {
            None => Ok(1),
            Some((n, v)) => match v.trim().parse::<u32>() {
                Ok(k) if k >= 1 => Ok(k),
                _ => Err(invalid(
                    self.origin(n),
                    format!("component '{name}': stepMultiple=\"{v}\" is not a positive integer"),
                )),
            },
        }
    }

    /// Turns `ssv:Enumeration` item names into the integer values of the bound variable's
    /// enumeration type, read from the component FMU's modelDescription (XML only, no code
    /// and no unpacking). An FMU that cannot be read is left to the system layer, which
    /// reports it; an item the type does not have is an error listing the ones it has.
    fn resolve_enumerations(&mut self) -> Result<(), SspError> {
        let mut cache: HashMap<PathBuf, HashMap<String, Vec<(String, i64)>>> = HashMap::new();
        for (c, p) in std::mem::take(&mut self.pending_enums) {
            let source = self.components[c].source.clone();
            if !cache.contains_key(&source) {
                match crate::import::Fmu::read_enumeration_items(&source) {
                    Ok(items) => {
                        cache.insert(source.clone(), items);
                    }
                    Err(_) => continue,
                }
            }
            let comp = &self.components[c];
            let param = &comp.parameters[p];
            let StartValue::String(item) = &param.value else {
                continue;
            };
            let Some(items) = cache[&source].get(&param.variable) else {
                // Not an enumeration variable (or none at all): the system layer says so.
                continue;
            };
            match items.iter().find(|(n, _)| n == item) {
                Some((_, v)) => {
                    let v = *v;
                    self.components[c].parameters[p].value = StartValue::Integer(v);
                }
                None => {
                    return Err(invalid(
                        param.origin.clone(),
                        format!(
                            "parameter '{}.{}': ssv:Enumeration value \"{item}\" is not an item of the variable's enumeration type (items: {})",
                            comp.name,
                            param.variable,
                            items
                                .iter()
                                .map(|(n, v)| format!("{n} = {v}"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Every unit a connector names must be defined: in the SSD's `ssd:Units` or, for a
    /// component connector, in its FMU's `UnitDefinitions` (for a system connector, in any
    /// FMU's). An undefined unit (`unit="furlong"`) cannot be converted, so a value would
    /// pass unconverted. FMUs that cannot be read are skipped here; the system layer
    /// reports them.
    fn check_connector_units(&self) -> Result<(), SspError> {
        let ssd_units: std::collections::HashSet<&str> =
            self.units.iter().map(|u| u.name.as_str()).collect();
        let mut fmu_units: HashMap<&Path, Option<std::collections::HashSet<String>>> =
            HashMap::new();
        for c in &self.components {
            fmu_units.entry(c.source.as_path()).or_insert_with(|| {
                crate::import::Fmu::read_model_description(&c.source)
                    .ok()
                    .map(|md| md.unit_definitions.into_iter().map(|u| u.name).collect())
            });
        }
        for c in &self.components {
            let Some(Some(defined)) = fmu_units.get(c.source.as_path()) else {
                continue;
            };
            for k in &c.connectors {
                if let Some(u) = &k.unit
                    && !ssd_units.contains(u.as_str())
                    && !defined.contains(u)
                {
                    return Err(invalid(
                        k.origin.clone(),
                        format!(
                            "connector '{}' of component '{}': unit '{u}' is defined neither in ssd:Units nor in the FMU's UnitDefinitions",
                            k.name, c.name
                        ),
                    ));
                }
            }
        }
        // System connectors: only judged when every FMU could be read.
        if fmu_units.values().all(Option::is_some) {
            for (u, name, origin) in &self.system_units {
                let known = ssd_units.contains(u.as_str())
                    || fmu_units.values().flatten().any(|set| set.contains(u));
                if !known {
                    return Err(invalid(
                        origin.clone(),
                        format!(
                            "system connector '{name}': unit '{u}' is defined neither in ssd:Units nor in any FMU's UnitDefinitions"
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// `isolate="true|false"` on the component's `ssc:Annotation type="org.exocosim"`.
    fn isolate_flag(&self, node: Node, name: &str) -> Result<bool, SspError> {
        let Some(anns) = child(node, NS_SSC, "Annotations") else {
            return Ok(false);
        };
        let mut isolate = false;
        for ann in anns.children().filter(|c| is(*c, NS_SSC, "Annotation")) {
            if ann.attribute("type") != Some(ANNOTATION_TYPE) {
                continue;
            }
            for e in ann.descendants().filter(Node::is_element) {
                if let Some(v) = e.attribute("isolate") {
                    isolate = match v.trim() {
                        "true" | "1" => true,
                        "false" | "0" => false,
                        _ => {
                            return Err(invalid(
                                self.origin(e),
                                format!("component '{name}': isolate=\"{v}\" is not a boolean"),
                            ));
                        }
                    };
                }
            }
        }
        Ok(isolate)
    }

    fn resolve(&self, source: &str) -> PathBuf {
        let s = source.strip_prefix("file:").unwrap_or(source);
        let p = Path::new(s);
        if p.is_absolute() {
            p.to_owned()
        } else {
            self.base.join(p)
        }
    }

    /// All parameter values of an `ssd:ParameterBindings` element, keyed by name with the
    /// binding's `prefix` prepended, inline sets and `.ssv` files alike.
    #[allow(clippy::type_complexity)]
    fn read_bindings(&mut self, bindings: Node) -> Result<Vec<(String, Bound)>, SspError> {
        let mut out = Vec::new();
        for b in bindings
            .children()
            .filter(|c| is(*c, NS_SSD, "ParameterBinding"))
        {
            let prefix = b.attribute("prefix").unwrap_or("");
            if b.attribute("sourceBase") == Some("component") {
                return Err(invalid(
                    self.origin(b),
                    "sourceBase=\"component\" (a parameter file inside the FMU) is not supported",
                ));
            }
            if let Some(m) = child(b, NS_SSD, "ParameterMapping") {
                self.warnings.push(format!(
                    "{}: ssd:ParameterMapping is not supported; parameter names are used as they are",
                    self.origin(m)
                ));
            }
            if let Some(source) = b.attribute("source") {
                let path = self.resolve(source);
                let text = xml_text::read_regular_file(&path).map_err(|e| {
                    invalid(
                        self.origin(b),
                        format!("cannot read parameter file '{}': {e}", path.display()),
                    )
                })?;
                let doc = parse_xml(&text, &path)?;
                let sub = Reader {
                    file: path.clone(),
                    base: self.base.clone(),
                    doc: &doc,
                    lines: LineIndex::new(&text),
                    components: Vec::new(),
                    element_map: HashMap::new(),
                    system_connectors: HashMap::new(),
                    edges: Vec::new(),
                    units: Vec::new(),
                    warnings: Vec::new(),
                    next_system: 0,
                    undeclared: Default::default(),
                    pending_enums: Vec::new(),
                    system_units: Vec::new(),
                };
                let root = doc.root_element();
                let set = if is(root, NS_SSV, "ParameterSet") {
                    root
                } else {
                    return Err(invalid(
                        sub.origin(root),
                        format!(
                            "root element is <{}>, expected ssv:ParameterSet",
                            root.tag_name().name()
                        ),
                    ));
                };
                sub.read_parameter_set(set, prefix, &mut out)?;
            }
            if let Some(values) = child(b, NS_SSD, "ParameterValues") {
                for set in values.children().filter(|c| is(*c, NS_SSV, "ParameterSet")) {
                    self.read_parameter_set(set, prefix, &mut out)?;
                }
            }
        }
        Ok(out)
    }

    fn read_parameter_set(
        &self,
        set: Node,
        prefix: &str,
        out: &mut Vec<(String, Bound)>,
    ) -> Result<(), SspError> {
        let Some(params) = child(set, NS_SSV, "Parameters") else {
            return Ok(());
        };
        for p in params.children().filter(|c| is(*c, NS_SSV, "Parameter")) {
            let name = self.required(p, "name")?;
            let Some(v) = p
                .children()
                .find(|c| c.is_element() && c.tag_name().namespace() == Some(NS_SSV))
            else {
                return Err(invalid(
                    self.origin(p),
                    format!("parameter '{name}' has no value element"),
                ));
            };
            let raw = self.required(v, "value")?;
            let bad = || {
                invalid(
                    self.origin(v),
                    format!(
                        "parameter '{name}': value \"{raw}\" does not match <{}>",
                        v.tag_name().name()
                    ),
                )
            };
            let value = match v.tag_name().name() {
                "Real" => match raw.trim().parse::<f64>() {
                    Ok(x) if !x.is_nan() => StartValue::Real(x),
                    _ => return Err(bad()),
                },
                "Integer" => StartValue::Integer(raw.trim().parse().map_err(|_| bad())?),
                "Boolean" => StartValue::Boolean(match raw.trim() {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    _ => return Err(bad()),
                }),
                "String" => StartValue::String(raw.to_owned()),
                // An item name, resolved against the FMU's enumeration type once the
                // whole system is read ([`Reader::resolve_enumerations`]).
                "Enumeration" => StartValue::String(raw.trim().to_owned()),
                other => {
                    return Err(invalid(
                        self.origin(v),
                        format!("parameter '{name}': value type ssv:{other} is not supported"),
                    ));
                }
            };
            let enumeration = v.tag_name().name() == "Enumeration";
            out.push((
                format!("{prefix}{name}"),
                (value, self.origin(p), enumeration),
            ));
        }
        Ok(())
    }

    /// A system-level binding names `element.connector`, possibly through subsystems.
    fn bind_system_parameter(
        &mut self,
        system: usize,
        name: &str,
        (value, origin, enumeration): Bound,
        node: Node,
    ) -> Result<(), SspError> {
        let mut sys = system;
        let mut rest = name;
        loop {
            let Some((element, tail)) = rest.split_once('.') else {
                self.warnings.push(format!(
                    "{origin}: parameter '{name}' names a system connector; only component variables can be bound, ignored"
                ));
                return Ok(());
            };
            match self.element_map.get(&(sys, element.to_owned())) {
                Some(ElementRef::Component(c)) => {
                    let c = *c;
                    self.components[c].parameters.push(ParameterValue {
                        variable: tail.to_owned(),
                        value,
                        origin,
                    });
                    if enumeration {
                        self.pending_enums
                            .push((c, self.components[c].parameters.len() - 1));
                    }
                    return Ok(());
                }
                Some(ElementRef::System(s)) => {
                    sys = *s;
                    rest = tail;
                }
                None => {
                    // SSP 1.0: names that match nothing are ignored; say so.
                    self.warnings.push(format!(
                        "{origin}: parameter '{name}' names an unknown component '{element}' (binding at line {}); ignored",
                        self.origin(node).line
                    ));
                    return Ok(());
                }
            }
        }
    }

    fn endpoint(
        &self,
        system: usize,
        element: Option<&str>,
        connector: &str,
        node: Node,
    ) -> Result<Endpoint, SspError> {
        match element {
            None | Some("") => {
                if !self
                    .system_connectors
                    .contains_key(&(system, connector.to_owned()))
                {
                    return Err(invalid(
                        self.origin(node),
                        format!("unknown connector '{connector}' of the enclosing system"),
                    ));
                }
                Ok(Endpoint::System(system, connector.to_owned()))
            }
            Some(e) => match self.element_map.get(&(system, e.to_owned())) {
                None => Err(invalid(
                    self.origin(node),
                    format!("connection names an unknown component '{e}'"),
                )),
                Some(ElementRef::System(s)) => {
                    if !self
                        .system_connectors
                        .contains_key(&(*s, connector.to_owned()))
                    {
                        return Err(invalid(
                            self.origin(node),
                            format!("unknown connector '{connector}' of subsystem '{e}'"),
                        ));
                    }
                    Ok(Endpoint::System(*s, connector.to_owned()))
                }
                Some(ElementRef::Component(c)) => {
                    let comp = &self.components[*c];
                    if !comp.connectors.iter().any(|k| k.name == connector) {
                        // SSP 1.0 connections refer to declared connectors; ecos and
                        // libcosim refuse this, exocosim accepts it with a warning. A
                        // connector the FMU has no variable for is still an error, when
                        // the system is built against the modelDescription.
                        let mut undeclared = self.undeclared.borrow_mut();
                        let entry = undeclared
                            .entry(*c)
                            .or_insert_with(|| (self.origin(node), Vec::new()));
                        if !entry.1.iter().any(|k| k == connector) {
                            entry.1.push(connector.to_owned());
                        }
                    }
                    Ok(Endpoint::Component(*c, connector.to_owned()))
                }
            },
        }
    }

    fn endpoint_unit(&self, e: &Endpoint) -> Option<String> {
        match e {
            Endpoint::System(s, c) => self
                .system_connectors
                .get(&(*s, c.clone()))
                .and_then(|(_, unit)| unit.clone()),
            Endpoint::Component(i, c) => self.components[*i]
                .connectors
                .iter()
                .find(|k| &k.name == c)
                .and_then(|k| k.unit.clone()),
        }
    }

    /// Which way data flows through an endpoint of a connection in system `system`, from
    /// the declared connector kinds. SSP says start/end do not imply direction: the kinds
    /// do. A system's own input is a source inside it; a subsystem's input is a sink.
    fn role(&self, system: usize, e: &Endpoint) -> Role {
        let (kind, inverted) = match e {
            Endpoint::Component(i, c) => {
                match self.components[*i].connectors.iter().find(|k| &k.name == c) {
                    Some(k) => (k.kind.as_str(), false),
                    None => return Role::Unknown,
                }
            }
            Endpoint::System(s, c) => match self.system_connectors.get(&(*s, c.clone())) {
                Some((kind, _)) => (kind.as_str(), *s == system),
                None => return Role::Unknown,
            },
        };
        let role = match kind {
            "input" | "parameter" | "structuralParameter" => Role::Sink,
            "output" | "calculatedParameter" | "local" | "constant" => Role::Source,
            _ => return Role::Unknown,
        };
        match (role, inverted) {
            (r, false) => r,
            (Role::Sink, true) => Role::Source,
            (_, true) => Role::Sink,
        }
    }

    fn read_connection(&mut self, system: usize, node: Node) -> Result<(), SspError> {
        let from = self.endpoint(
            system,
            node.attribute("startElement"),
            self.required(node, "startConnector")?,
            node,
        )?;
        let to = self.endpoint(
            system,
            node.attribute("endElement"),
            self.required(node, "endConnector")?,
            node,
        )?;
        let mut transform = None;
        for t in node.children().filter(Node::is_element) {
            if is(t, NS_SSC, "LinearTransformation") {
                let affine = Affine {
                    factor: self.opt_f64(t, "factor")?.unwrap_or(1.0),
                    offset: self.opt_f64(t, "offset")?.unwrap_or(0.0),
                };
                if !(affine.factor.is_finite() && affine.offset.is_finite()) {
                    return Err(invalid(
                        self.origin(t),
                        format!(
                            "ssc:LinearTransformation factor=\"{}\" offset=\"{}\": both must be finite",
                            affine.factor, affine.offset
                        ),
                    ));
                }
                transform = Some(affine);
            } else if t.tag_name().namespace() == Some(NS_SSC)
                && t.tag_name().name().ends_with("Transformation")
            {
                return Err(invalid(
                    self.origin(t),
                    format!(
                        "ssc:{} is not supported (only ssc:LinearTransformation)",
                        t.tag_name().name()
                    ),
                ));
            }
        }
        let (from_role, to_role) = (self.role(system, &from), self.role(system, &to));
        let reversed = (from_role == Role::Sink && to_role != Role::Sink)
            || (to_role == Role::Source && from_role != Role::Source);
        let (from, to) = if reversed { (to, from) } else { (from, to) };
        let hop = Hop {
            transform,
            suppress_unit_conversion: node.attribute("suppressUnitConversion") == Some("true"),
            start_unit: self.endpoint_unit(&from),
            end_unit: self.endpoint_unit(&to),
            origin: self.origin(node),
        };
        self.edges.push(Edge { from, to, hop });
        Ok(())
    }

    fn describe(&self, e: &Endpoint) -> String {
        match e {
            Endpoint::Component(c, k) => format!("{}.{k}", self.components[*c].name),
            Endpoint::System(_, k) => format!("system connector '{k}'"),
        }
    }

    /// Traces every edge that ends at a component back through system connectors to the
    /// component that drives it.
    fn flatten(&mut self) -> Result<Vec<ConnectionSpec>, SspError> {
        let mut incoming: HashMap<&Endpoint, Vec<usize>> = HashMap::new();
        for (i, e) in self.edges.iter().enumerate() {
            incoming.entry(&e.to).or_default().push(i);
        }
        let mut two_sources = None;
        for (to, list) in &incoming {
            if list.len() > 1 {
                let first = &self.edges[list[0]];
                let second = &self.edges[list[1]];
                two_sources = Some(invalid(
                    second.hop.origin.clone(),
                    format!(
                        "{} has two sources: {} (line {}) and {} (line {})",
                        self.describe(to),
                        self.describe(&first.from),
                        first.hop.origin.line,
                        self.describe(&second.from),
                        second.hop.origin.line
                    ),
                ));
                break;
            }
        }
        if let Some(e) = two_sources {
            return Err(e);
        }
        let mut out = Vec::new();
        let mut warnings = Vec::new();
        for e in &self.edges {
            let Endpoint::Component(to_c, to_k) = &e.to else {
                continue;
            };
            let mut hops = vec![e.hop.clone()];
            let mut from = &e.from;
            let mut guard = 0;
            let resolved = loop {
                match from {
                    Endpoint::Component(c, k) => break Some((*c, k.clone())),
                    Endpoint::System(..) => match incoming.get(from) {
                        None => break None,
                        Some(list) => {
                            let prev = &self.edges[list[0]];
                            hops.push(prev.hop.clone());
                            from = &prev.from;
                            guard += 1;
                            if guard > self.edges.len() {
                                return Err(invalid(
                                    e.hop.origin.clone(),
                                    "connections through system connectors form a cycle",
                                ));
                            }
                        }
                    },
                }
            };
            match resolved {
                Some((from_c, from_k)) => {
                    hops.reverse();
                    out.push(ConnectionSpec {
                        from_component: from_c,
                        from_connector: from_k,
                        to_component: *to_c,
                        to_connector: to_k.clone(),
                        hops,
                    });
                }
                None => warnings.push(format!(
                    "{}: {}.{} is fed from a system connector that nothing drives; it keeps its start value",
                    e.hop.origin, self.components[*to_c].name, to_k
                )),
            }
        }
        self.warnings.extend(warnings);
        Ok(out)
    }
}

/// The type element of a connector (`ssc:Real unit=…`, …).
fn connector_type(c: Node) -> (Option<ValueKind>, Option<String>) {
    for t in c
        .children()
        .filter(|t| t.is_element() && t.tag_name().namespace() == Some(NS_SSC))
    {
        let kind = match t.tag_name().name() {
            "Real" => ValueKind::Real,
            "Integer" | "Enumeration" => ValueKind::Integer,
            "Boolean" => ValueKind::Boolean,
            "String" => ValueKind::String,
            "Binary" => ValueKind::Other,
            _ => continue,
        };
        return (Some(kind), t.attribute("unit").map(str::to_owned));
    }
    (None, None)
}
