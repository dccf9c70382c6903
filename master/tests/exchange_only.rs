//! A run that records nothing reads only the outputs the run needs each step (connection
//! sources, scenario targets) and every output once at the end: its results must be those
//! of a recorded run, for every output, connected or not, of every type.

mod import_support;

use exocosim::algorithm::Algorithm;
use exocosim::execution::{Execution, ExecutionConfig};
use exocosim::observer::{MemoryObserver, Observer};
use exocosim::system::{self, FmuLoader};
use import_support::{FMI3, fmu_path, test_fmus};

/// Two FMI 3.0 TypesAll instances, a's Float64/Int8/Enumeration/Boolean outputs feeding
/// b, the other outputs of both (Float32, Int16…UInt64) connected nowhere; and a Counter
/// whose outputs (Int32 count, Float64 decaying state, Boolean event flag) change with
/// time and are connected nowhere either.
fn pair_ssd() -> String {
    let fmu = fmu_path(test_fmus(), FMI3, "TypesAll");
    let counter = fmu_path(test_fmus(), FMI3, "Counter");
    let mut s = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="pair">
<ssd:System name="pair"><ssd:Elements>
<ssd:Component name="a" source="{0}"/>
<ssd:Component name="b" source="{0}"/>
<ssd:Component name="k" source="{1}"/>
</ssd:Elements><ssd:Connections>
"#,
        fmu.display(),
        counter.display()
    );
    for (from, to) in [
        ("f64_out", "f64_in"),
        ("i8_out", "i8_in"),
        ("e_out", "e_in"),
        ("b_out", "b_in"),
    ] {
        s.push_str(&format!(
            "<ssd:Connection startElement=\"a\" startConnector=\"{from}\" endElement=\"b\" endConnector=\"{to}\"/>\n"
        ));
    }
    s.push_str("</ssd:Connections></ssd:System></ssd:SystemStructureDescription>\n");
    s
}

fn run(algorithm: Algorithm, record: bool) -> (Vec<String>, Vec<f64>) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("pair.ssd");
    std::fs::write(&path, pair_ssd()).unwrap();
    let sys = system::load(&path, &mut FmuLoader).expect("TypesAll pair");
    let cfg = ExecutionConfig {
        step_size: Some(0.1),
        stop_time: Some(1.0),
        algorithm,
        ..ExecutionConfig::default()
    };
    let mut exec = Execution::new(sys, cfg, None, Vec::new()).unwrap();
    let mut mem = MemoryObserver::default();
    if record {
        exec.run(&mut [&mut mem as &mut dyn Observer]).unwrap();
    } else {
        exec.run(&mut []).unwrap();
    }
    let names: Vec<String> = exec
        .layout()
        .variables
        .iter()
        .map(|v| exec.layout().column_name(v))
        .collect();
    let values = names
        .iter()
        .map(|n| exec.value(n).unwrap_or_else(|| panic!("no value of {n}")))
        .collect();
    (names, values)
}

#[test]
fn an_unrecorded_run_ends_with_the_values_of_a_recorded_one() {
    for algorithm in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let (names, recorded) = run(algorithm, true);
        let (names_lean, lean) = run(algorithm, false);
        assert_eq!(names, names_lean);
        // Unconnected outputs of both types are among the compared values.
        for n in ["a.f32_out", "b.f32_out", "b.u64_out", "b.b_out", "b.e_out"] {
            assert!(names.iter().any(|c| c == n), "{n} is not logged: {names:?}");
        }
        // The Counter's unconnected outputs moved during the run: a stale read would show.
        let at = |n: &str| lean[names.iter().position(|c| c == n).unwrap()];
        assert_eq!(at("k.counter"), 10.0);
        assert!((at("k.x") - (-1.0f64).exp()).abs() < 1e-9, "{}", at("k.x"));
        assert_eq!(at("k.below"), 1.0);
        for ((n, r), l) in names.iter().zip(&recorded).zip(&lean) {
            assert_eq!(
                r.to_bits(),
                l.to_bits(),
                "{algorithm}: {n} = {l}, recorded {r}"
            );
        }
    }
}
