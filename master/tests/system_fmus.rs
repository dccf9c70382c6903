//! The system layer driving real FMU binaries: the C test FMUs of `tests/c-fmus`, built by
//! the import layer's test support. `Discarder` integrates its input (`y' = u`), discards
//! steps longer than `max_step` and can save/restore its state; one FMI 2.0 and one
//! FMI 3.0 instance are coupled in one system.

#[path = "import_support/mod.rs"]
mod import_support;

use std::path::Path;

use exocosim::algorithm::Algorithm;
use exocosim::execution::{Execution, ExecutionConfig};
use exocosim::observer::{MemoryObserver, Observer};
use exocosim::system::mock::{real_parameters, ssd_document, write_temp_ssd};
use exocosim::system::{self, FmuLoader};
use import_support::{FMI2, FMI3, fmu_path, test_fmus};

/// `d1.u = d2.y + 1`, `d2.u = −d1.y` (a harmonic oscillator of two integrators), with
/// `max_step` on both.
fn coupled_ssd(fmus: &Path, max_step: f64) -> String {
    let d1 = fmu_path(fmus, FMI2, "Discarder");
    let d2 = fmu_path(fmus, FMI3, "Discarder");
    ssd_document(&format!(
        r#"<ssd:Elements>
  <ssd:Component name="d1" source="{}">{}</ssd:Component>
  <ssd:Component name="d2" source="{}">{}</ssd:Component>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="d2" startConnector="y" endElement="d1" endConnector="u">
    <ssc:LinearTransformation factor="1" offset="1"/>
  </ssd:Connection>
  <ssd:Connection startElement="d1" startConnector="y" endElement="d2" endConnector="u">
    <ssc:LinearTransformation factor="-1"/>
  </ssd:Connection>
</ssd:Connections>"#,
        d1.display(),
        real_parameters(&[("max_step", max_step)]),
        d2.display(),
        real_parameters(&[("max_step", max_step)]),
    ))
}

/// Explicit-Euler-like recurrence of the two integrators with inputs held over a step.
fn expected(algorithm: Algorithm, h: f64, n: usize) -> Vec<(f64, f64)> {
    let (mut y1, mut y2) = (0.0f64, 0.0f64);
    let mut out = vec![(y1, y2)];
    for _ in 0..n {
        let y1_new = y1 + h * (y2 + 1.0);
        let u2 = match algorithm {
            Algorithm::GaussSeidel => -y1_new,
            Algorithm::Jacobi => -y1,
        };
        y2 += h * u2;
        y1 = y1_new;
        out.push((y1, y2));
    }
    out
}

fn run(ssd: &str, cfg: ExecutionConfig) -> (MemoryObserver, exocosim::execution::RunSummary) {
    let (_dir, path) = write_temp_ssd(ssd);
    let sys = system::load(&path, &mut FmuLoader).expect("system of real FMUs");
    let mut exec = Execution::new(sys, cfg, None, Vec::new()).expect("execution");
    let mut mem = MemoryObserver::default();
    let summary = exec.run(&mut [&mut mem as &mut dyn Observer]).expect("run");
    (mem, summary)
}

#[test]
fn coupled_fmi2_and_fmi3_fmus_match_the_exact_discrete_solution() {
    let fmus = test_fmus();
    for algorithm in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let cfg = ExecutionConfig {
            algorithm,
            step_size: Some(0.05),
            stop_time: Some(2.0),
            ..ExecutionConfig::default()
        };
        let (mem, summary) = run(&coupled_ssd(fmus, 1.0), cfg);
        assert_eq!(summary.rejected_steps, 0);
        let want = expected(algorithm, 0.05, 40);
        let (y1, y2) = (mem.column("d1.y").unwrap(), mem.column("d2.y").unwrap());
        for (i, (e1, e2)) in want.iter().enumerate() {
            assert!(
                (y1[i] - e1).abs() < 1e-12,
                "{algorithm} d1.y row {i}: {} vs {e1}",
                y1[i]
            );
            assert!(
                (y2[i] - e2).abs() < 1e-12,
                "{algorithm} d2.y row {i}: {} vs {e2}",
                y2[i]
            );
        }
        assert_eq!(mem.column("d1.steps").unwrap()[40], 40.0);
    }
}

#[test]
fn real_fmus_discarding_steps_are_retried_with_restored_state() {
    let fmus = test_fmus();
    let cfg = ExecutionConfig {
        step_rejection: true,
        algorithm: Algorithm::GaussSeidel,
        step_size: Some(0.1),
        stop_time: Some(1.0),
        ..ExecutionConfig::default()
    };
    let (mem, summary) = run(&coupled_ssd(fmus, 0.05), cfg);
    // Every macro step is rejected once and redone as two exchanged half steps, which is
    // the same computation as stepping with h/2 (rows every second half step).
    assert_eq!(summary.rejected_steps, 10);
    let want = expected(Algorithm::GaussSeidel, 0.05, 20);
    let (y1, y2) = (mem.column("d1.y").unwrap(), mem.column("d2.y").unwrap());
    for row in 0..=10 {
        assert!((y1[row] - want[2 * row].0).abs() < 1e-12, "d1.y row {row}");
        assert!((y2[row] - want[2 * row].1).abs() < 1e-12, "d2.y row {row}");
    }
}

#[test]
fn info_and_check_on_a_real_fmu() {
    let fmus = test_fmus();
    let fmu = fmu_path(fmus, FMI2, "Counter");
    let text = exocosim::inspect::info(&fmu, &mut FmuLoader).unwrap();
    assert!(
        text.contains("component Counter = Counter.fmu (Fmi2"),
        "{text}"
    );
    assert!(
        text.lines()
            .any(|l| l.contains("threshold") && l.contains("parameter")),
        "{text}"
    );
    let (_d, path) = write_temp_ssd(&coupled_ssd(fmus, 1.0));
    let report = exocosim::inspect::check(&path, Algorithm::GaussSeidel, &mut FmuLoader);
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    assert!(
        report.summary.contains("2 components, 2 connections"),
        "{}",
        report.summary
    );
}

#[test]
fn an_fmu_asking_to_terminate_ends_the_run_early() {
    let fmus = test_fmus();
    let ssd = ssd_document(&format!(
        r#"<ssd:Elements><ssd:Component name="d" source="{}">{}</ssd:Component></ssd:Elements>"#,
        fmu_path(fmus, FMI3, "Discarder").display(),
        real_parameters(&[("terminate_at", 0.3)]),
    ));
    let cfg = ExecutionConfig {
        step_size: Some(0.1),
        stop_time: Some(1.0),
        ..ExecutionConfig::default()
    };
    let (mem, summary) = run(&ssd, cfg);
    assert_eq!(summary.terminated_by.as_deref(), Some("d"), "{summary}");
    assert!(summary.end_time < 1.0, "{summary}");
    assert_eq!(*mem.times.last().unwrap(), summary.end_time);
}
