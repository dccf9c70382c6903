//! The stimuli of `sea_physics::signals` evaluated directly on the scenarios the Python
//! suite (`tests/python/test_bench.py`) replays through the packaged SignalSource FMU with
//! fmpy, with the start values named in each scenario.

use sea_physics::signals::{Chirp, ChirpSweep, RampedSteps, Stimulus};

fn write(name: &str, s: &Stimulus, h: f64, n: usize) -> Vec<f64> {
    let outputs: Vec<(f64, Vec<f64>)> = (0..=n)
        .map(|k| {
            let t = k as f64 * h;
            (
                t,
                vec![s.value(t), s.instantaneous_frequency(t).unwrap_or(0.0)],
            )
        })
        .collect();
    // A source has no inputs: the inputs file has only the time column.
    let inputs: Vec<(f64, Vec<f64>)> = (0..=n).map(|k| (k as f64 * h, vec![])).collect();
    fmu_export::reference::write_reference(name, &[], &inputs, &["y", "frequency"], &outputs)
        .unwrap();
    outputs.iter().map(|r| r.1[0]).collect()
}

/// Start values: `duration = 4`, `f0 = 0.5`, `amplitude = 1.5` (logarithmic, bidirectional).
#[test]
fn chirp_reference_for_fmpy() {
    let chirp = Chirp {
        amplitude: 1.5,
        f0: 0.5,
        duration: 4.0,
        ..Chirp::default()
    };
    assert_eq!(chirp.sweep, ChirpSweep::Logarithmic);
    assert!(chirp.bidirectional);
    let y = write(
        "SignalSource_chirp",
        &Stimulus::Chirp(chirp.clone()),
        1e-3,
        4000,
    );
    // Bidirectional: the second half mirrors the first.
    for k in [100, 777, 1500] {
        assert!((y[k] - y[4000 - k]).abs() < 1e-9);
    }
    assert!((chirp.instantaneous_frequency(2.0) - 20.0).abs() < 1e-9);
}

/// Start values: `waveform = 5` (ramped_steps) with the default `ramp_steps` and slope.
#[test]
fn ramp_reference_for_fmpy() {
    let ramp = RampedSteps::default();
    let y = write(
        "SignalSource_ramp",
        &Stimulus::RampedSteps(ramp),
        1e-2,
        2000,
    );
    // −4 A → 4 A at 4 A/s takes 2 s: from t = 5 s it is at 4 A by 7 s.
    assert!((y[700] - 4.0).abs() < 1e-12);
    assert!((y[600] - 0.0).abs() < 1e-9, "{}", y[600]);
}
