//! Plain-Rust models implementing [`CoSimInstance`], for tests and benchmarks.
//!
//! They make the exact-solution tests independent of any FMU binary and let the benchmark
//! measure the master's own overhead. Each model has a hand-written model description with
//! honest `ModelStructure` dependencies, because the master's ordering relies on them.
//!
//! | model | variables (value reference) | behaviour |
//! |---|---|---|
//! | `first_order` | u in 0, y out 1, k 2, tau 3, x0 4 | `x' = (k·u − x)/tau`, exact step with `u` held; `y = x` (no feedthrough) |
//! | `gain` | u in 0, y out 1 (depends on u), g 2 | `y = g·u` (direct feedthrough) |
//! | `counter` | count out 0 (Integer), time out 1, last_h out 2, u in 3, u_seen out 4 | counts steps, records time, step size and the input seen at the last step |
//! | `discarder` | as `first_order`, plus max_h 5, discards out 6 (Integer) | Discards any step longer than `max_h`; can save/restore state |
//! | `trivial` | u in 0, y out 1 | `y = u + 1` at each step (benchmark load) |

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use crate::instance::{CoSimInstance, FmuError, SavedState, StepOutcome};
use crate::model_description::*;

use super::{Model, ModelLoader};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MockKind {
    FirstOrder,
    Gain,
    Counter,
    Discarder,
    Trivial,
}

fn var(
    name: &str,
    vr: u32,
    t: DeclaredType,
    causality: Causality,
    start: Option<StartValue>,
    unit: Option<&str>,
) -> ScalarVariable {
    let variability = match causality {
        Causality::Parameter => Variability::Fixed,
        _ if t == DeclaredType::Integer => Variability::Discrete,
        _ => Variability::Continuous,
    };
    ScalarVariable {
        name: name.into(),
        value_reference: vr,
        declared_type: t,
        causality,
        variability,
        initial: match causality {
            Causality::Output => Some(Initial::Calculated),
            _ => Some(Initial::Exact),
        },
        start,
        description: None,
        unit: unit.map(str::to_owned),
        min: None,
        max: None,
        line: 0,
    }
}

fn real(name: &str, vr: u32, c: Causality, start: f64) -> ScalarVariable {
    let start = if c == Causality::Output {
        None
    } else {
        Some(StartValue::Real(start))
    };
    var(name, vr, DeclaredType::Real, c, start, None)
}

fn int_out(name: &str, vr: u32) -> ScalarVariable {
    var(
        name,
        vr,
        DeclaredType::Integer,
        Causality::Output,
        None,
        None,
    )
}

fn out(vr: u32, deps: &[u32]) -> Unknown {
    Unknown {
        value_reference: vr,
        dependencies: Some(deps.to_vec()),
    }
}

impl MockKind {
    pub fn model_description(self) -> ModelDescription {
        use Causality::*;
        let (name, variables, outputs, can_save) = match self {
            MockKind::FirstOrder | MockKind::Discarder => {
                let mut v = vec![
                    real("u", 0, Input, 0.0),
                    real("y", 1, Output, 0.0),
                    real("k", 2, Parameter, 1.0),
                    real("tau", 3, Parameter, 1.0),
                    real("x0", 4, Parameter, 0.0),
                ];
                let mut o = vec![out(1, &[])];
                if self == MockKind::Discarder {
                    v.push(real("max_h", 5, Parameter, f64::INFINITY));
                    v.push(int_out("discards", 6));
                    o.push(out(6, &[]));
                }
                let name = if self == MockKind::Discarder {
                    "Discarder"
                } else {
                    "FirstOrder"
                };
                (name, v, o, true)
            }
            MockKind::Gain => (
                "Gain",
                vec![
                    real("u", 0, Input, 0.0),
                    real("y", 1, Output, 0.0),
                    real("g", 2, Parameter, 1.0),
                ],
                vec![out(1, &[0])],
                true,
            ),
            MockKind::Counter => (
                "Counter",
                vec![
                    int_out("count", 0),
                    real("time", 1, Output, 0.0),
                    real("last_h", 2, Output, 0.0),
                    real("u", 3, Input, 0.0),
                    real("u_seen", 4, Output, 0.0),
                ],
                vec![out(0, &[]), out(1, &[]), out(2, &[]), out(4, &[])],
                false,
            ),
            MockKind::Trivial => (
                "Trivial",
                vec![real("u", 0, Input, 0.0), real("y", 1, Output, 0.0)],
                vec![out(1, &[])],
                false,
            ),
        };
        ModelDescription {
            fmi_version: FmiVersion::Fmi2,
            model_name: name.into(),
            instantiation_token: format!("{{mock-{name}}}"),
            description: Some("in-crate mock model".into()),
            generation_tool: Some("exocosim mock".into()),
            co_simulation: Some(CoSimulationCapabilities {
                model_identifier: name.into(),
                can_handle_variable_communication_step_size: true,
                can_get_and_set_fmu_state: can_save,
                can_serialize_fmu_state: false,
                can_interpolate_inputs: false,
                can_be_instantiated_only_once_per_process: false,
            }),
            default_experiment: None,
            unit_definitions: Vec::new(),
            log_categories: Vec::new(),
            variables,
            initial_unknowns: outputs.clone(),
            outputs,
        }
    }
}

/// A mock model: a kind plus its (possibly customised) model description.
pub struct MockModel {
    pub kind: MockKind,
    pub md: Arc<ModelDescription>,
}

impl MockModel {
    pub fn new(kind: MockKind) -> Arc<MockModel> {
        Arc::new(MockModel {
            kind,
            md: Arc::new(kind.model_description()),
        })
    }
    /// The same model with a customised description (e.g. units, or a `gain` whose output
    /// is declared independent of its input).
    pub fn with_description(kind: MockKind, md: ModelDescription) -> Arc<MockModel> {
        Arc::new(MockModel {
            kind,
            md: Arc::new(md),
        })
    }
}

impl Model for MockModel {
    fn model_description(&self) -> &ModelDescription {
        &self.md
    }
    fn instantiate(
        &self,
        name: &str,
        _logging_on: bool,
    ) -> Result<Box<dyn CoSimInstance>, FmuError> {
        let n = self
            .md
            .variables
            .iter()
            .map(|v| v.value_reference)
            .max()
            .unwrap_or(0) as usize
            + 1;
        let mut reals = vec![0.0; n];
        for v in &self.md.variables {
            if let Some(StartValue::Real(x)) = v.start {
                reals[v.value_reference as usize] = x;
            }
        }
        Ok(Box::new(MockInstance {
            name: name.to_owned(),
            kind: self.kind,
            md: self.md.clone(),
            reals,
            ints: vec![0; n],
            states: Vec::new(),
            initialized: false,
            steps: 0,
        }))
    }
}

/// Maps SSD `source` file names (the last path component) to mock models, so SSD files
/// in tests can name `firstorder.fmu` without an FMU existing.
#[derive(Default)]
pub struct MockLoader {
    pub models: HashMap<String, Arc<dyn Model>>,
}

impl MockLoader {
    /// `first_order.fmu`, `gain.fmu`, `counter.fmu`, `discarder.fmu`, `trivial.fmu`.
    pub fn standard() -> MockLoader {
        let mut l = MockLoader::default();
        l.insert("first_order.fmu", MockModel::new(MockKind::FirstOrder));
        l.insert("gain.fmu", MockModel::new(MockKind::Gain));
        l.insert("counter.fmu", MockModel::new(MockKind::Counter));
        l.insert("discarder.fmu", MockModel::new(MockKind::Discarder));
        l.insert("trivial.fmu", MockModel::new(MockKind::Trivial));
        l
    }
    pub fn insert(&mut self, file: &str, model: Arc<dyn Model>) {
        self.models.insert(file.to_owned(), model);
    }
}

impl ModelLoader for MockLoader {
    fn load(&mut self, path: &Path) -> Result<Arc<dyn Model>, String> {
        let file = path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        self.models
            .get(&file)
            .cloned()
            .ok_or_else(|| format!("FMU file not found: {}", path.display()))
    }
}

struct MockInstance {
    name: String,
    kind: MockKind,
    md: Arc<ModelDescription>,
    /// Real values indexed by value reference.
    reals: Vec<f64>,
    ints: Vec<i64>,
    states: Vec<Option<(Vec<f64>, Vec<i64>)>>,
    initialized: bool,
    steps: u64,
}

impl MockInstance {
    fn err(&self, message: String) -> FmuError {
        FmuError::Other {
            instance: self.name.clone(),
            message,
        }
    }
    fn check(&self, vr: u32) -> Result<usize, FmuError> {
        let i = vr as usize;
        if i < self.reals.len() {
            Ok(i)
        } else {
            Err(self.err(format!("unknown value reference {vr}")))
        }
    }
    fn refresh(&mut self) {
        match self.kind {
            MockKind::Gain => self.reals[1] = self.reals[2] * self.reals[0],
            MockKind::FirstOrder | MockKind::Discarder if !self.initialized => {
                self.reals[1] = self.reals[4];
            }
            _ => {}
        }
    }
}

impl CoSimInstance for MockInstance {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn model_description(&self) -> &ModelDescription {
        &self.md
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        for (vr, v) in vrs.iter().zip(values) {
            let i = self.check(*vr)?;
            self.reals[i] = *v;
        }
        Ok(())
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        self.refresh();
        for (vr, v) in vrs.iter().zip(values.iter_mut()) {
            *v = self.reals[self.check(*vr)?];
        }
        Ok(())
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i64]) -> Result<(), FmuError> {
        for (vr, v) in vrs.iter().zip(values) {
            let i = self.check(*vr)?;
            self.ints[i] = *v;
        }
        Ok(())
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i64]) -> Result<(), FmuError> {
        for (vr, v) in vrs.iter().zip(values.iter_mut()) {
            *v = self.ints[self.check(*vr)?];
        }
        Ok(())
    }
    fn set_boolean(&mut self, vrs: &[u32], _values: &[bool]) -> Result<(), FmuError> {
        match vrs.first() {
            None => Ok(()),
            Some(vr) => Err(self.err(format!("no Boolean variable with value reference {vr}"))),
        }
    }
    fn get_boolean(&mut self, vrs: &[u32], _values: &mut [bool]) -> Result<(), FmuError> {
        self.set_boolean(vrs, &[])
    }
    fn set_string(&mut self, vrs: &[u32], _values: &[String]) -> Result<(), FmuError> {
        self.set_boolean(vrs, &[])
    }
    fn get_string(&mut self, vrs: &[u32], _values: &mut [String]) -> Result<(), FmuError> {
        self.set_boolean(vrs, &[])
    }
    fn enter_initialization_mode(
        &mut self,
        _start_time: f64,
        _stop_time: Option<f64>,
        _tolerance: Option<f64>,
    ) -> Result<(), FmuError> {
        self.initialized = false;
        Ok(())
    }
    fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        self.refresh();
        self.initialized = true;
        Ok(())
    }
    fn do_step(&mut self, current_time: f64, h: f64) -> Result<StepOutcome, FmuError> {
        if !self.initialized {
            return Err(self.err("doStep before exitInitializationMode".into()));
        }
        self.steps += 1;
        match self.kind {
            MockKind::FirstOrder | MockKind::Discarder => {
                if self.kind == MockKind::Discarder && h > self.reals[5] * (1.0 + 1e-12) {
                    self.ints[6] += 1;
                    return Ok(StepOutcome::Discarded);
                }
                let (u, x, k, tau) = (self.reals[0], self.reals[1], self.reals[2], self.reals[3]);
                let target = k * u;
                self.reals[1] = target + (x - target) * (-h / tau).exp();
            }
            MockKind::Gain => {}
            MockKind::Counter => {
                self.ints[0] += 1;
                self.reals[1] = current_time + h;
                self.reals[2] = h;
                self.reals[4] = self.reals[3];
            }
            MockKind::Trivial => self.reals[1] = self.reals[0] + 1.0,
        }
        Ok(StepOutcome::Completed)
    }
    fn terminate(&mut self) -> Result<(), FmuError> {
        Ok(())
    }
    fn reset(&mut self) -> Result<(), FmuError> {
        Err(FmuError::MissingFunction {
            instance: self.name.clone(),
            function: "reset",
        })
    }
    fn can_save_state(&self) -> bool {
        self.md
            .co_simulation
            .as_ref()
            .is_some_and(|c| c.can_get_and_set_fmu_state)
    }
    fn save_state(&mut self) -> Result<SavedState, FmuError> {
        if !self.can_save_state() {
            return Err(FmuError::MissingFunction {
                instance: self.name.clone(),
                function: "getFMUstate",
            });
        }
        let snapshot = Some((self.reals.clone(), self.ints.clone()));
        if let Some(i) = self.states.iter().position(Option::is_none) {
            self.states[i] = snapshot;
            Ok(SavedState(i))
        } else {
            self.states.push(snapshot);
            Ok(SavedState(self.states.len() - 1))
        }
    }
    fn restore_state(&mut self, state: SavedState) -> Result<(), FmuError> {
        let Some(Some((r, i))) = self.states.get(state.0) else {
            return Err(self.err(format!("unknown saved state {}", state.0)));
        };
        // The discard counter survives restores so tests can count rejected attempts.
        let discards = self.ints.get(6).copied();
        self.reals.clone_from(r);
        self.ints.clone_from(i);
        if let Some(d) = discards {
            self.ints[6] = d;
        }
        Ok(())
    }
    fn free_state(&mut self, state: SavedState) -> Result<(), FmuError> {
        match self.states.get_mut(state.0) {
            Some(s @ Some(_)) => {
                *s = None;
                Ok(())
            }
            _ => Err(self.err(format!("unknown saved state {}", state.0))),
        }
    }
    fn serialize_state(&mut self, _state: SavedState) -> Result<Vec<u8>, FmuError> {
        Err(FmuError::MissingFunction {
            instance: self.name.clone(),
            function: "serializeFMUstate",
        })
    }
    fn deserialize_state(&mut self, _bytes: &[u8]) -> Result<SavedState, FmuError> {
        Err(FmuError::MissingFunction {
            instance: self.name.clone(),
            function: "deSerializeFMUstate",
        })
    }
}

/// SSD text for a chain of `n` trivial components `c0 → c1 → … → c(n−1)` (benchmarks).
pub fn chain_ssd(n: usize) -> String {
    let mut s = String::from(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="chain">
<ssd:System name="chain"><ssd:Elements>
"#,
    );
    for i in 0..n {
        s.push_str(&format!(
            "<ssd:Component name=\"c{i}\" source=\"trivial.fmu\"/>\n"
        ));
    }
    s.push_str("</ssd:Elements><ssd:Connections>\n");
    for i in 1..n {
        s.push_str(&format!(
            "<ssd:Connection startElement=\"c{}\" startConnector=\"y\" endElement=\"c{i}\" endConnector=\"u\"/>\n",
            i - 1
        ));
    }
    s.push_str("</ssd:Connections></ssd:System></ssd:SystemStructureDescription>\n");
    s
}

/// Wraps the body of an `ssd:System` (Elements, Connections, …) into a full SSD document
/// with the SSP 1.0 namespaces bound to `ssd`, `ssc` and `ssv`.
pub fn ssd_document(system_body: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="test">
<ssd:System name="root">
{system_body}
</ssd:System>
</ssd:SystemStructureDescription>
"#
    )
}

/// An inline parameter set binding Real values, for use inside an `ssd:Component`.
pub fn real_parameters(values: &[(&str, f64)]) -> String {
    let mut s = String::from(
        "<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version=\"1.0\" name=\"p\"><ssv:Parameters>",
    );
    for (name, v) in values {
        s.push_str(&format!(
            "<ssv:Parameter name=\"{name}\"><ssv:Real value=\"{v:?}\"/></ssv:Parameter>"
        ));
    }
    s.push_str("</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>");
    s
}

/// Writes `text` as `system.ssd` into a fresh temporary directory.
pub fn write_temp_ssd(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir.path().join("system.ssd");
    std::fs::write(&path, text).expect("write SSD");
    (dir, path)
}
