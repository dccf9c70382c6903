//! modelDescription.xml for FMI 2.0 and FMI 3.0, generated from the variable table. The
//! checked-in copies under `modelDescriptions/` are compared against the table by tests,
//! and packaging writes these into the `.fmu`.

use crate::instance::TIME_VR;
use crate::model::{FmuModel, LogCategory};
use crate::variables::{Access, Causality, EnumType, Initial, UNITS, Variability, Variable};
use std::fmt::Write;

/// Which standard to write (the shared FMI vocabulary, crate `fmi-schema`).
pub use fmi_schema::FmiVersion;

fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

/// Shortest text that parses back to the same f64.
pub fn real(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        format!("{x:.1}")
    } else {
        format!("{x:?}")
    }
}

/// A declared `min`/`max` as XML text: integers for Int32 and Enumeration variables (the
/// schemas type those attributes `xs:int`; `1.0` is invalid there), the shortest
/// round-trip real otherwise. [`check_table`] has made sure an integer bound is integral.
pub fn bound_text<M>(v: &Variable<M>, x: f64) -> String {
    match v.access {
        Access::Int32 { .. } | Access::Enumeration { .. } => format!("{}", x as i64),
        _ => real(x),
    }
}

/// The start value of `v` as XML text, read from a fresh model.
fn start_text<M: FmuModel>(v: &Variable<M>, model: &M) -> String {
    match &v.access {
        Access::Float64 { get, .. } => real(get(model)),
        Access::Int32 { get, .. } | Access::Enumeration { get, .. } => get(model).to_string(),
        Access::Boolean { get, .. } => get(model).to_string(),
        Access::String { get, .. } => get(model).to_owned(),
    }
}

fn enum_types<M: FmuModel>() -> Vec<&'static EnumType> {
    let mut types: Vec<&'static EnumType> = Vec::new();
    for v in M::variables() {
        if let Access::Enumeration { ty, .. } = v.access
            && !types.iter().any(|t| t.name == ty.name)
        {
            types.push(ty);
        }
    }
    types
}

fn used_units<M: FmuModel>() -> Result<Vec<&'static str>, String> {
    let mut units: Vec<&'static str> = vec!["s"]; // time
    for v in M::variables() {
        if let Some(u) = v.unit {
            if !UNITS.iter().any(|k| k.name == u) {
                return Err(format!(
                    "variable `{}` uses unit `{u}`, which fmu-export's UNITS table does not define",
                    v.name
                ));
            }
            if !units.contains(&u) {
                units.push(u);
            }
        }
    }
    Ok(units)
}

fn unit_definitions(out: &mut String, units: &[&str]) {
    const BASE: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
    out.push_str("  <UnitDefinitions>\n");
    for name in units {
        let info = UNITS.iter().find(|u| u.name == *name).expect("checked");
        let mut base = String::new();
        for (exp, b) in info.exponents.iter().zip(BASE) {
            if *exp != 0 {
                let _ = write!(base, " {b}=\"{exp}\"");
            }
        }
        let _ = writeln!(out, "    <Unit name=\"{}\">", esc(name));
        let _ = writeln!(out, "      <BaseUnit{base}/>");
        if let Some((d, f)) = info.display {
            let _ = writeln!(
                out,
                "      <DisplayUnit name=\"{}\" factor=\"{}\"/>",
                esc(d),
                real(f)
            );
        }
        out.push_str("    </Unit>\n");
    }
    out.push_str("  </UnitDefinitions>\n");
}

fn log_categories(out: &mut String) {
    out.push_str("  <LogCategories>\n");
    for c in LogCategory::ALL {
        let _ = writeln!(
            out,
            "    <Category name=\"{}\" description=\"{}\"/>",
            c.name(),
            esc(c.description())
        );
    }
    out.push_str("  </LogCategories>\n");
}

fn common_attrs<M>(v: &Variable<M>) -> String {
    let mut a = format!("name=\"{}\" valueReference=\"{}\"", esc(v.name), v.vr);
    if !v.description.is_empty() {
        let _ = write!(a, " description=\"{}\"", esc(v.description));
    }
    let _ = write!(
        a,
        " causality=\"{}\" variability=\"{}\"",
        v.causality.as_str(),
        v.variability.as_str()
    );
    if let Some(init) = v.initial {
        let _ = write!(a, " initial=\"{}\"", init.as_str());
    }
    a
}

/// Check the table against the rules the XML must obey, so a bad table fails early with a
/// message naming the variable.
pub fn check_table<M: FmuModel>() -> Result<(), String> {
    let vars = M::variables();
    let model = M::new();
    for (i, v) in vars.iter().enumerate() {
        if v.vr == TIME_VR {
            return Err(format!(
                "`{}` uses value reference 0, which is reserved for time",
                v.name
            ));
        }
        if v.name == "time" {
            return Err("the name `time` is reserved for the independent variable".into());
        }
        if vars[..i].iter().any(|w| w.vr == v.vr) {
            return Err(format!(
                "value reference {} is used twice (second: `{}`)",
                v.vr, v.name
            ));
        }
        if vars[..i].iter().any(|w| w.name == v.name) {
            return Err(format!("variable name `{}` is used twice", v.name));
        }
        let settable = matches!(v.causality, Causality::Parameter | Causality::Input);
        if settable != v.is_settable() {
            return Err(format!(
                "`{}`: {} variables {} a setter",
                v.name,
                v.causality.as_str(),
                if settable { "need" } else { "must not have" }
            ));
        }
        if v.causality == Causality::Parameter
            && !matches!(v.variability, Variability::Fixed | Variability::Tunable)
        {
            return Err(format!("parameter `{}` must be fixed or tunable", v.name));
        }
        for d in v.depends_on {
            let ok = vars
                .iter()
                .any(|w| w.vr == *d && w.causality == Causality::Input);
            if !ok {
                return Err(format!(
                    "`{}` depends on value reference {d}, which is not an input",
                    v.name
                ));
            }
        }
        check_bounds(v, &model)?;
        if v.causality != Causality::Output && !v.depends_on.is_empty() {
            return Err(format!(
                "`{}` lists dependencies but is not an output",
                v.name
            ));
        }
    }
    Ok(())
}

/// A declared range must be one the XML can say and the start value must lie in it: only
/// numeric types carry `min`/`max`, Int32/Enumeration bounds are `i32` integers, `min` is not
/// above `max`, and a start value outside the range (which fmpy's validation and any host
/// would refuse) is a table error.
fn check_bounds<M: FmuModel>(v: &Variable<M>, model: &M) -> Result<(), String> {
    let bounds = [("min", v.min), ("max", v.max)];
    let integer = match v.access {
        Access::Float64 { .. } => false,
        Access::Int32 { .. } | Access::Enumeration { .. } => true,
        Access::Boolean { .. } | Access::String { .. } => {
            return match bounds.iter().find(|(_, b)| b.is_some()) {
                Some((what, _)) => Err(format!(
                    "`{}`: a {} variable has no {what}",
                    v.name,
                    v.var_type().fmi3_name()
                )),
                None => Ok(()),
            };
        }
    };
    for (what, b) in bounds {
        let Some(x) = b else { continue };
        let representable = if integer {
            x == x.trunc() && x >= f64::from(i32::MIN) && x <= f64::from(i32::MAX)
        } else {
            !x.is_nan()
        };
        if !representable {
            return Err(format!(
                "`{}`: {what} = {x} is not a valid {} bound",
                v.name,
                v.var_type().fmi3_name()
            ));
        }
    }
    if let (Some(lo), Some(hi)) = (v.min, v.max)
        && lo > hi
    {
        return Err(format!("`{}`: min {lo} is above max {hi}", v.name));
    }
    if v.has_start() {
        let start = match v.access {
            Access::Float64 { get, .. } => Some(get(model)),
            Access::Int32 { get, .. } | Access::Enumeration { get, .. } => {
                Some(f64::from(get(model)))
            }
            _ => None,
        };
        if let Some(x) = start
            && (v.min.is_some_and(|lo| x < lo) || v.max.is_some_and(|hi| x > hi))
        {
            return Err(format!(
                "`{}`: start {x} is outside its declared range [{}, {}]",
                v.name,
                v.min.map_or("-inf".into(), |m| bound_text(v, m)),
                v.max.map_or("+inf".into(), |m| bound_text(v, m)),
            ));
        }
    }
    Ok(())
}

fn outputs<M: FmuModel>() -> Vec<&'static Variable<M>> {
    M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .collect()
}

fn initial_unknowns<M: FmuModel>() -> Vec<&'static Variable<M>> {
    M::variables()
        .iter()
        .filter(|v| {
            (v.causality == Causality::Output
                && matches!(
                    v.effective_initial(),
                    Some(Initial::Approx | Initial::Calculated)
                ))
                || v.causality == Causality::CalculatedParameter
        })
        .collect()
}

/// The modelDescription.xml text for `version`.
pub fn model_description<M: FmuModel>(version: FmiVersion) -> Result<String, String> {
    check_table::<M>()?;
    let units = used_units::<M>()?;
    let model = M::new();
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let generation_tool = concat!("exocosim fmu-export ", env!("CARGO_PKG_VERSION"));
    let ex = M::DEFAULT_EXPERIMENT;
    match version {
        FmiVersion::Fmi2 => {
            let _ = writeln!(
                out,
                "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{id}\" guid=\"{tok}\" \
                 description=\"{desc}\" generationTool=\"{generation_tool}\" \
                 variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">",
                id = esc(M::MODEL_IDENTIFIER),
                tok = esc(M::INSTANTIATION_TOKEN),
                desc = esc(M::DESCRIPTION),
            );
            let _ = writeln!(
                out,
                "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" \
                 canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" \
                 canNotUseMemoryManagementFunctions=\"true\" canInterpolateInputs=\"false\" \
                 maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" \
                 canBeInstantiatedOnlyOncePerProcess=\"false\" providesDirectionalDerivative=\"false\"/>",
                esc(M::MODEL_IDENTIFIER)
            );
            unit_definitions(&mut out, &units);
            let enums = enum_types::<M>();
            if !enums.is_empty() {
                out.push_str("  <TypeDefinitions>\n");
                for t in enums {
                    let _ = writeln!(
                        out,
                        "    <SimpleType name=\"{}\" description=\"{}\">",
                        esc(t.name),
                        esc(t.description)
                    );
                    out.push_str("      <Enumeration>\n");
                    for (n, val, d) in t.items {
                        let _ = writeln!(
                            out,
                            "        <Item name=\"{}\" value=\"{val}\" description=\"{}\"/>",
                            esc(n),
                            esc(d)
                        );
                    }
                    out.push_str("      </Enumeration>\n    </SimpleType>\n");
                }
                out.push_str("  </TypeDefinitions>\n");
            }
            log_categories(&mut out);
            let _ = writeln!(
                out,
                "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
                real(ex.start_time),
                real(ex.stop_time),
                real(ex.step_size)
            );
            out.push_str("  <ModelVariables>\n");
            // FMI 2.0 ModelStructure refers to variables by 1-based index.
            out.push_str("    <!-- index 1 -->\n");
            out.push_str(
                "    <ScalarVariable name=\"time\" valueReference=\"0\" description=\"Simulation time\" \
                 causality=\"independent\" variability=\"continuous\">\n      <Real unit=\"s\"/>\n    </ScalarVariable>\n",
            );
            for (i, v) in M::variables().iter().enumerate() {
                let _ = writeln!(out, "    <!-- index {} -->", i + 2);
                let _ = writeln!(out, "    <ScalarVariable {}>", common_attrs(v));
                let ty = v.var_type().fmi2_name();
                let mut attrs = String::new();
                if let Access::Enumeration { ty, .. } = v.access {
                    let _ = write!(attrs, " declaredType=\"{}\"", esc(ty.name));
                }
                if let Some(u) = v.unit {
                    let _ = write!(attrs, " unit=\"{}\"", esc(u));
                }
                if let Some(m) = v.min {
                    let _ = write!(attrs, " min=\"{}\"", bound_text(v, m));
                }
                if let Some(m) = v.max {
                    let _ = write!(attrs, " max=\"{}\"", bound_text(v, m));
                }
                if v.has_start() {
                    let _ = write!(attrs, " start=\"{}\"", esc(&start_text(v, &model)));
                }
                let _ = writeln!(out, "      <{ty}{attrs}/>");
                out.push_str("    </ScalarVariable>\n");
            }
            out.push_str("  </ModelVariables>\n  <ModelStructure>\n");
            let index_of = |vr: u32| -> usize {
                M::variables()
                    .iter()
                    .position(|v| v.vr == vr)
                    .expect("checked")
                    + 2
            };
            let outs = outputs::<M>();
            if !outs.is_empty() {
                out.push_str("    <Outputs>\n");
                for v in &outs {
                    let deps: Vec<String> = v
                        .depends_on
                        .iter()
                        .map(|d| index_of(*d).to_string())
                        .collect();
                    let _ = writeln!(
                        out,
                        "      <Unknown index=\"{}\" dependencies=\"{}\"/>",
                        index_of(v.vr),
                        deps.join(" ")
                    );
                }
                out.push_str("    </Outputs>\n");
            }
            let inits = initial_unknowns::<M>();
            if !inits.is_empty() {
                out.push_str("    <InitialUnknowns>\n");
                for v in inits {
                    let _ = writeln!(out, "      <Unknown index=\"{}\"/>", index_of(v.vr));
                }
                out.push_str("    </InitialUnknowns>\n");
            }
            out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
        }
        FmiVersion::Fmi3 => {
            let _ = writeln!(
                out,
                "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{id}\" instantiationToken=\"{tok}\" \
                 description=\"{desc}\" generationTool=\"{generation_tool}\" variableNamingConvention=\"structured\">",
                id = esc(M::MODEL_IDENTIFIER),
                tok = esc(M::INSTANTIATION_TOKEN),
                desc = esc(M::DESCRIPTION),
            );
            let _ = writeln!(
                out,
                "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" \
                 canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" \
                 canBeInstantiatedOnlyOncePerProcess=\"false\" providesDirectionalDerivatives=\"false\" \
                 providesAdjointDerivatives=\"false\" hasEventMode=\"false\" \
                 providesIntermediateUpdate=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\" \
                 maxOutputDerivativeOrder=\"0\"/>",
                esc(M::MODEL_IDENTIFIER)
            );
            unit_definitions(&mut out, &units);
            let enums = enum_types::<M>();
            if !enums.is_empty() {
                out.push_str("  <TypeDefinitions>\n");
                for t in enums {
                    let _ = writeln!(
                        out,
                        "    <EnumerationType name=\"{}\" description=\"{}\">",
                        esc(t.name),
                        esc(t.description)
                    );
                    for (n, val, d) in t.items {
                        let _ = writeln!(
                            out,
                            "      <Item name=\"{}\" value=\"{val}\" description=\"{}\"/>",
                            esc(n),
                            esc(d)
                        );
                    }
                    out.push_str("    </EnumerationType>\n");
                }
                out.push_str("  </TypeDefinitions>\n");
            }
            log_categories(&mut out);
            let _ = writeln!(
                out,
                "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
                real(ex.start_time),
                real(ex.stop_time),
                real(ex.step_size)
            );
            out.push_str("  <ModelVariables>\n");
            out.push_str(
                "    <Float64 name=\"time\" valueReference=\"0\" description=\"Simulation time\" \
                 causality=\"independent\" variability=\"continuous\" unit=\"s\"/>\n",
            );
            for v in M::variables() {
                let ty = v.var_type().fmi3_name();
                let mut attrs = common_attrs(v);
                if let Access::Enumeration { ty, .. } = v.access {
                    let _ = write!(attrs, " declaredType=\"{}\"", esc(ty.name));
                }
                if let Some(u) = v.unit {
                    let _ = write!(attrs, " unit=\"{}\"", esc(u));
                }
                if let Some(m) = v.min {
                    let _ = write!(attrs, " min=\"{}\"", bound_text(v, m));
                }
                if let Some(m) = v.max {
                    let _ = write!(attrs, " max=\"{}\"", bound_text(v, m));
                }
                let is_string = matches!(v.access, Access::String { .. });
                if v.has_start() && !is_string {
                    let _ = write!(attrs, " start=\"{}\"", esc(&start_text(v, &model)));
                }
                if is_string && v.has_start() {
                    let _ = writeln!(out, "    <{ty} {attrs}>");
                    let _ = writeln!(
                        out,
                        "      <Start value=\"{}\"/>",
                        esc(&start_text(v, &model))
                    );
                    let _ = writeln!(out, "    </{ty}>");
                } else {
                    let _ = writeln!(out, "    <{ty} {attrs}/>");
                }
            }
            out.push_str("  </ModelVariables>\n  <ModelStructure>\n");
            for v in outputs::<M>() {
                let deps: Vec<String> = v.depends_on.iter().map(|d| d.to_string()).collect();
                let _ = writeln!(
                    out,
                    "    <Output valueReference=\"{}\" dependencies=\"{}\"/>",
                    v.vr,
                    deps.join(" ")
                );
            }
            for v in initial_unknowns::<M>() {
                let _ = writeln!(out, "    <InitialUnknown valueReference=\"{}\"/>", v.vr);
            }
            out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
        }
    }
    Ok(out)
}

/// `documentation/index.html` for the FMU.
pub fn documentation_html<M: FmuModel>() -> String {
    let mut rows = String::new();
    for v in M::variables() {
        let _ = writeln!(
            rows,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(v.name),
            v.causality.as_str(),
            v.var_type().fmi3_name(),
            esc(v.unit.unwrap_or("")),
            esc(v.description)
        );
    }
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{id}</title></head><body>\n\
         <h1>{id}</h1>\n<p>{desc}</p>\n{body}\n<h2>Variables</h2>\n\
         <table border=\"1\"><tr><th>name</th><th>causality</th><th>type</th><th>unit</th><th>description</th></tr>\n{rows}</table>\n\
         <p>Generated by exocosim fmu-export {ver}. Co-Simulation, FMI 2.0 and 3.0 from one binary; \
         the model integrates with its own fixed internal step inside each communication step.</p>\n</body></html>\n",
        id = esc(M::MODEL_IDENTIFIER),
        desc = esc(M::DESCRIPTION),
        body = M::DOCUMENTATION_HTML,
        ver = env!("CARGO_PKG_VERSION"),
    )
}

/// Compare a modelDescription (as text) with the variable table, variable by variable and
/// in both directions. Returns one line per disagreement, naming the variable.
pub fn compare_with_table<M: FmuModel>(xml: &str, version: FmiVersion) -> Vec<String> {
    let mut problems = Vec::new();
    let doc = match roxmltree::Document::parse(xml) {
        Ok(d) => d,
        Err(e) => return vec![format!("not well-formed XML: {e}")],
    };
    let root = doc.root_element();
    let token_attr = match version {
        FmiVersion::Fmi2 => "guid",
        FmiVersion::Fmi3 => "instantiationToken",
    };
    if root.attribute(token_attr) != Some(M::INSTANTIATION_TOKEN) {
        problems.push(format!(
            "{token_attr} is {:?}, the binary expects {:?}",
            root.attribute(token_attr),
            M::INSTANTIATION_TOKEN
        ));
    }
    let Some(vars_node) = root.children().find(|n| n.has_tag_name("ModelVariables")) else {
        return vec!["no <ModelVariables>".into()];
    };
    // (name, vr, type, causality, variability, initial, start, unit, min, max)
    let mut in_xml = Vec::new();
    for node in vars_node.children().filter(|n| n.is_element()) {
        let (ty, attrs) = match version {
            FmiVersion::Fmi2 => {
                let Some(t) = node.children().find(|c| c.is_element()) else {
                    problems.push(format!(
                        "ScalarVariable {:?} has no type element",
                        node.attribute("name")
                    ));
                    continue;
                };
                (t.tag_name().name().to_owned(), t)
            }
            FmiVersion::Fmi3 => (node.tag_name().name().to_owned(), node),
        };
        let start = attrs.attribute("start").map(str::to_owned).or_else(|| {
            attrs
                .children()
                .find(|c| c.has_tag_name("Start"))
                .and_then(|c| c.attribute("value").map(str::to_owned))
        });
        in_xml.push((
            node.attribute("name").unwrap_or("").to_owned(),
            node.attribute("valueReference")
                .and_then(|v| v.parse::<u32>().ok()),
            ty,
            node.attribute("causality").unwrap_or("local").to_owned(),
            node.attribute("variability").map(str::to_owned),
            node.attribute("initial").map(str::to_owned),
            start,
            attrs.attribute("unit").map(str::to_owned),
            attrs.attribute("min").map(str::to_owned),
            attrs.attribute("max").map(str::to_owned),
            node.attribute("description").unwrap_or("").to_owned(),
        ));
    }
    let model = M::new();
    for v in M::variables() {
        let Some(x) = in_xml.iter().find(|x| x.0 == v.name) else {
            problems.push(format!(
                "`{}` (vr {}) is in the code but not in the XML",
                v.name, v.vr
            ));
            continue;
        };
        let ty = match version {
            FmiVersion::Fmi2 => v.var_type().fmi2_name(),
            FmiVersion::Fmi3 => v.var_type().fmi3_name(),
        };
        let mut differ = |what: &str, code: String, xml: String| {
            if code != xml {
                problems.push(format!(
                    "`{}`: {what} is {code} in the code but {xml} in the XML",
                    v.name
                ));
            }
        };
        differ(
            "valueReference",
            format!("{:?}", Some(v.vr)),
            format!("{:?}", x.1),
        );
        differ("type", ty.to_owned(), x.2.clone());
        differ("causality", v.causality.as_str().to_owned(), x.3.clone());
        differ(
            "variability",
            v.variability.as_str().to_owned(),
            x.4.clone().unwrap_or_else(|| "continuous".into()),
        );
        differ(
            "initial",
            format!("{:?}", v.initial.map(|i| i.as_str().to_owned())),
            format!("{:?}", x.5),
        );
        let start = v.has_start().then(|| start_text(v, &model));
        differ("start", format!("{start:?}"), format!("{:?}", x.6));
        differ(
            "unit",
            format!("{:?}", v.unit),
            format!("{:?}", x.7.as_deref()),
        );
        differ(
            "min",
            format!("{:?}", v.min.map(|m| bound_text(v, m))),
            format!("{:?}", x.8),
        );
        differ(
            "max",
            format!("{:?}", v.max.map(|m| bound_text(v, m))),
            format!("{:?}", x.9),
        );
        differ("description", v.description.to_owned(), x.10.clone());
    }
    for x in &in_xml {
        if x.0 != "time" && !M::variables().iter().any(|v| v.name == x.0) {
            problems.push(format!(
                "`{}` (vr {:?}) is in the XML but not in the code",
                x.0, x.1
            ));
        }
    }
    problems
}
