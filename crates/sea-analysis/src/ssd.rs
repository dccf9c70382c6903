//! The SSP 1.0 system descriptions `systems/sea-*.ssd` of the bench experiments, generated
//! from [`crate::bench`]'s parameter set so the co-simulation and the direct runs cannot
//! drift apart (a test compares the checked-in files with [`all_systems`]).
//!
//! FMU sources are relative to the `.ssd`: `../target/fmus/fmi3/<Model>.fmu`, where
//! `cargo xtask fmus` puts them with the default target directory.

use crate::bench::{self, Actuator, LoadCase};
use sea_physics::{DrivetrainParams, LoadMode};
use std::fmt::Write as _;

/// Where the FMUs are, relative to `systems/`.
pub const FMU_DIR: &str = "../target/fmus/fmi3";

/// A parameter value in a binding.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `ssv:Real`.
    Real(f64),
    /// `ssv:Integer` (also enumerations).
    Integer(i64),
    /// `ssv:Boolean`.
    Boolean(bool),
    /// `ssv:String`.
    String(String),
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn component(out: &mut String, name: &str, model: &str, params: &[(&str, Value)]) {
    let source = format!("{FMU_DIR}/{model}.fmu");
    if params.is_empty() {
        let _ = writeln!(
            out,
            "      <ssd:Component name=\"{name}\" source=\"{source}\"/>"
        );
        return;
    }
    let _ = writeln!(
        out,
        "      <ssd:Component name=\"{name}\" source=\"{source}\">"
    );
    out.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n");
    let _ = writeln!(
        out,
        "              <ssv:ParameterSet version=\"1.0\" name=\"{name}\">\n                <ssv:Parameters>"
    );
    for (p, v) in params {
        let value = match v {
            Value::Real(x) => format!("<ssv:Real value=\"{x:?}\"/>"),
            Value::Integer(i) => format!("<ssv:Integer value=\"{i}\"/>"),
            Value::Boolean(b) => format!("<ssv:Boolean value=\"{b}\"/>"),
            Value::String(s) => format!("<ssv:String value=\"{}\"/>", xml_escape(s)),
        };
        let _ = writeln!(
            out,
            "                  <ssv:Parameter name=\"{p}\">{value}</ssv:Parameter>"
        );
    }
    out.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n      </ssd:Component>\n");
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

/// Bindings of the Motor, Spring and Load FMUs for a parameter set.
fn drivetrain_bindings(
    actuator: Actuator,
    p: &DrivetrainParams,
) -> [Vec<(&'static str, Value)>; 3] {
    let motor = vec![
        (
            "preset",
            Value::Integer(match actuator {
                Actuator::Ec45Spt1p => 1,
                _ => 2,
            }),
        ),
        ("extra_inertia", Value::Real(p.motor.extra_inertia)),
        (
            "coulomb_friction_torque",
            Value::Real(p.motor.coulomb_friction_torque),
        ),
        ("viscous_friction", Value::Real(p.motor.viscous_friction)),
    ];
    let spring = vec![
        (
            "preset",
            Value::Integer(match actuator {
                Actuator::Ec90Sta => 1,
                Actuator::Ec90Spt2p => 2,
                Actuator::Ec45Spt1p => 3,
            }),
        ),
        ("hysteresis_torque", Value::Real(p.spring.hysteresis_torque)),
    ];
    let l = &p.load;
    let mut load = vec![(
        "mode",
        Value::Integer(match l.mode {
            LoadMode::Wall => 1,
            LoadMode::FiniteInertia => 2,
            LoadMode::Free => 3,
            LoadMode::ConstantTorque => 4,
        }),
    )];
    match l.mode {
        LoadMode::Wall => load.push(("fixture_stiffness", Value::Real(l.fixture_stiffness))),
        LoadMode::ConstantTorque => {
            load.push(("resistive_torque", Value::Real(l.resistive_torque)))
        }
        _ => {}
    }
    [motor, spring, load]
}

/// One system's SSD text.
pub fn system_xml(
    name: &str,
    description: &str,
    stop_time: f64,
    actuator: Actuator,
    params: &DrivetrainParams,
    source: &[(&'static str, Value)],
) -> String {
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        s,
        "<!-- Generated by `exocosim analyse systems` (crates/sea-analysis/src/ssd.rs) from the parameter set of crates/sea-analysis/src/bench.rs. {} -->",
        xml_escape(description).replace("--", "- -")
    );
    let _ = writeln!(
        s,
        "<ssd:SystemStructureDescription xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"{name}\">"
    );
    s.push_str("  <ssd:System name=\"bench\">\n    <ssd:Elements>\n");
    let [motor, spring, load] = drivetrain_bindings(actuator, params);
    component(&mut s, "source", "SignalSource", source);
    component(&mut s, "motor", "Motor", &motor);
    component(&mut s, "gear", "HarmonicDrive", &[]);
    component(&mut s, "spring", "Spring", &spring);
    component(&mut s, "load", "Load", &load);
    s.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (a, ac, b, bc) in CONNECTIONS.iter().chain([&SHAFT_CONNECTION]) {
        let _ = writeln!(
            s,
            "      <ssd:Connection startElement=\"{a}\" startConnector=\"{ac}\" endElement=\"{b}\" endConnector=\"{bc}\"/>"
        );
    }
    s.push_str("    </ssd:Connections>\n  </ssd:System>\n");
    let _ = writeln!(
        s,
        "  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"{stop_time}\"/>"
    );
    s.push_str("</ssd:SystemStructureDescription>\n");
    s
}

/// Every bench system: `(file name, SSD text)`.
pub fn all_systems() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for a in Actuator::ALL {
        let slug = a.name().to_lowercase();
        let c = bench::bench_chirp(120.0);
        let source = vec![
            ("waveform", Value::Integer(4)),
            ("amplitude", Value::Real(c.amplitude)),
            ("offset", Value::Real(c.offset)),
            ("f0", Value::Real(c.f0)),
            ("f1", Value::Real(c.f1)),
            ("duration", Value::Real(c.duration)),
            ("sweep", Value::Integer(2)),
            ("bidirectional", Value::Boolean(c.bidirectional)),
        ];
        let name = format!("sea-wall-chirp-{slug}");
        out.push((
            format!("{name}.ssd"),
            system_xml(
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
            ("waveform", Value::Integer(5)),
            ("initial_value", Value::Real(r.initial)),
            ("ramp_steps", Value::String(steps)),
            ("ramp_slope", Value::Real(r.slope)),
        ];
        let name = format!("sea-pendulum-ramp-{slug}");
        out.push((
            format!("{name}.ssd"),
            system_xml(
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
            ("waveform", Value::Integer(1)),
            ("offset", Value::Real(bench::table_3_1_current(&p))),
        ];
        let slug = case.name().replace(' ', "-");
        let name = format!("sea-load-case-{slug}");
        out.push((
            format!("{name}.ssd"),
            system_xml(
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
