//! The issue-4 targets on direct bench runs (sea-physics, the same exchange as the SSD
//! systems): wall resonances within ±10 % of the thesis with one parameter set, stiffness
//! regression within 1 % with a thesis-sized RMSE, Table 3.1's four behaviours, run time.

use sea_analysis::bench::{self, Actuator, LoadCase};
use sea_analysis::cli::{FrfArgs, RegressArgs, frf_of, regress_of};
use sea_analysis::regress;
use sea_physics::signals::Stimulus;
use std::path::PathBuf;

fn frf_args() -> FrfArgs {
    FrfArgs {
        run: PathBuf::new(),
        input: "source.y".into(),
        outputs: vec!["spring.sensed_deflection".into(), "spring.torque".into()],
        segment: 8192,
        f_min: 0.3,
        f_max: 20.0,
        csv: None,
        plot: None,
    }
}

fn regress_args() -> RegressArgs {
    RegressArgs {
        run: PathBuf::new(),
        deflection: "spring.sensed_deflection".into(),
        torque: "spring.torque".into(),
        t_start: None,
        t_end: None,
        bins: 40,
        plot: None,
    }
}

/// 40 s chirps (the thesis's are 120 s; the shorter sweep keeps the test quick and moves
/// the peaks by < 1 %, checked against the 120 s figures in docs/results.md).
#[test]
fn wall_resonances_and_regression_match_the_thesis() {
    for a in Actuator::ALL {
        let run = bench::wall_chirp(a, 40.0).unwrap();
        let r = frf_of(&run, &frf_args()).unwrap();
        let f = r[0].peak.frequency;
        let f_thesis = a.thesis_resonance();
        let f_model = a.params(bench::bench_wall()).natural_frequency();
        eprintln!(
            "{}: Δθ/i peak {f:.3} Hz (thesis {f_thesis}, undamped model {f_model:.3}); τ/i peak {:.3} Hz",
            a.name(),
            r[1].peak.frequency
        );
        assert!(
            (f / f_thesis - 1.0).abs() < 0.10,
            "{}: {f} vs {f_thesis}",
            a.name()
        );
        // The peak is the model's series-spring mode, not an artefact of the estimate.
        assert!(
            (f / f_model - 1.0).abs() < 0.03,
            "{}: {f} vs {f_model}",
            a.name()
        );
        // τ = K·Δθ: both responses peak at the same frequency (Fig. 3.7).
        assert!((r[1].peak.frequency / f - 1.0).abs() < 0.02);

        let (fit, hyst) = regress_of(&run, &regress_args()).unwrap();
        let k = a.params(bench::bench_wall()).spring.configured_stiffness;
        eprintln!(
            "  K = {:.2} (configured {k}), RMSE {:.3} N·m, R² {:.5}, hysteresis {:.2} % FS",
            fit.slope.estimate, fit.rmse, fit.r_squared, hyst.percent_full_scale
        );
        assert!(
            (fit.slope.estimate / k - 1.0).abs() < 0.01,
            "{}",
            fit.slope.estimate
        );
        // Thesis Tables 3.2–3.8: 0.16–0.38 N·m.
        assert!(fit.rmse > 0.1 && fit.rmse < 0.5, "{}", fit.rmse);
        assert!(fit.r_squared > 0.99);
        assert!(hyst.percent_full_scale > 0.2 && hyst.percent_full_scale < 10.0);
    }
}

#[test]
fn hysteresis_and_quantisation_set_the_regression_residual() {
    // Same EC90-STA chirp without hysteresis: the residual shrinks, the loop closes, and
    // the quantised Δθ still gives K. The encoders alone (18 bit: 2.4e-5 rad·1073 N·m/rad
    // = 0.026 N·m per count) are far below the thesis's RMSE.
    let a = Actuator::Ec90Sta;
    let stim = Stimulus::Chirp(bench::bench_chirp(20.0));
    let with = bench::simulate(a.params(bench::bench_wall()), &stim, 20.0, 1e-3, 1).unwrap();
    let mut p = a.params(bench::bench_wall());
    p.spring.hysteresis_torque = 0.0;
    let without = bench::simulate(p, &stim, 20.0, 1e-3, 1).unwrap();
    let fit = |t: &sea_analysis::RunTable| {
        let args = regress_args();
        regress_of(t, &args).unwrap()
    };
    let (fw, hw) = fit(&with);
    let (fo, ho) = fit(&without);
    eprintln!(
        "EC90-STA 20 s chirp: RMSE {:.3} with hysteresis, {:.3} without; loop {:.3} vs {:.3} N·m",
        fw.rmse, fo.rmse, hw.width, ho.width
    );
    assert!(fw.rmse > 1.3 * fo.rmse);
    // Without hysteresis the loop left is the viscous damping c·Δθ̇ (1 N·m·s/rad).
    assert!(hw.width > 1.5 * ho.width);
    assert!((fo.slope.estimate / 1073.0 - 1.0).abs() < 0.005);
    // Regressing on the true deflection gives the same slope: quantisation is not biasing.
    let x = without.column("spring.deflection").unwrap();
    let y = without.column("spring.torque").unwrap();
    let exact = regress::fit(x, y).unwrap();
    assert!((exact.slope.estimate / fo.slope.estimate - 1.0).abs() < 1e-3);
}

#[test]
fn finite_load_ramp_recovers_the_ec45_stiffness() {
    // Tables 3.5–3.8 are EC45-SPT1P ramps −4 A → 4 A.
    let a = Actuator::Ec45Spt1p;
    let run = bench::pendulum_ramp(a).unwrap();
    let (fit, _) = regress_of(&run, &regress_args()).unwrap();
    eprintln!(
        "EC45-SPT1P ramp: K {:.2}, RMSE {:.3}, R² {:.5}",
        fit.slope.estimate, fit.rmse, fit.r_squared
    );
    assert!((fit.slope.estimate / 988.0 - 1.0).abs() < 0.01);
    // Quasi-static: only the hysteresis (0.1 N·m) and the quantisation remain, about half
    // the thesis's 0.16–0.38 N·m (which also holds spring-to-spring scatter, Fig. 3.12).
    assert!(fit.rmse > 0.04 && fit.rmse < 0.5, "{}", fit.rmse);
    assert_eq!(fit.observations, 44_001);
    // The rod is held as a pendulum (|angle| < 90°), not spun over the top.
    let angle = run.column("load.angle").unwrap();
    assert!(angle.iter().all(|x| x.abs() < std::f64::consts::FRAC_PI_2));
    assert!(angle.iter().cloned().fold(0.0, f64::max) > 0.5);
}

#[test]
fn table_3_1_load_cases_behave_as_in_figs_3_1_to_3_4() {
    let speed_at = |case: LoadCase| {
        let run = bench::load_case(Actuator::Ec90Sta, case, 3.0).unwrap();
        let t = run.time().unwrap().to_vec();
        let w = run.column("gear.output_speed").unwrap().to_vec();
        (t, w)
    };
    let at = |t: &[f64], w: &[f64], time: f64| w[t.iter().position(|&x| x >= time - 1e-9).unwrap()];
    // Free run: accelerates, then runs at the supply-limited speed V/(k_e·N) = 3.39 rad/s.
    let (t, w) = speed_at(LoadCase::FreeRun);
    assert!(at(&t, &w, 0.1) > 0.0 && at(&t, &w, 0.3) > at(&t, &w, 0.1));
    assert!((at(&t, &w, 3.0) - 3.39).abs() < 0.1, "{}", at(&t, &w, 3.0));
    // No movement: 0.25 N·m × 100 = 25 N·m; after the initial ringing |ω| < 1e-4 rad/s.
    let (t, w) = speed_at(LoadCase::NoMovement);
    let late = t
        .iter()
        .zip(&w)
        .filter(|(x, _)| **x >= 1.0)
        .map(|(_, v)| v.abs());
    assert!(late.fold(0.0, f64::max) < 1e-4);
    // Motor drags load: positive, increasing speed.
    let (t, w) = speed_at(LoadCase::MotorDragsLoad);
    assert!(at(&t, &w, 0.5) > 0.1 && at(&t, &w, 3.0) > at(&t, &w, 1.0));
    // Load drags motor: negative speed beyond the gear's 0.2 rad/s regularisation band.
    let (t, w) = speed_at(LoadCase::LoadDragsMotor);
    assert!(at(&t, &w, 3.0) < -0.2 && at(&t, &w, 3.0) < at(&t, &w, 0.5));
}

/// The 20 s chirp runs to the end with finite values (its wall time is measured by
/// `cargo bench -p sea-analysis --bench chirp`, not here).
#[test]
fn twenty_second_chirp_runs_to_the_end() {
    let run = bench::wall_chirp(Actuator::Ec90Sta, 20.0).unwrap();
    assert_eq!(run.len(), 20_001);
    assert!(
        run.column("spring.torque")
            .unwrap()
            .iter()
            .all(|x| x.is_finite())
    );
}

#[test]
fn checked_in_systems_are_generated_from_the_bench_parameters() {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../systems"));
    for (file, text) in sea_analysis::ssd::all_systems() {
        let current = std::fs::read_to_string(dir.join(&file)).unwrap_or_default();
        assert!(
            current == text,
            "systems/{file} is out of date: run `exocosim analyse systems`"
        );
    }
}

/// A 20 s EC90-STA wall chirp written where the Python suite finds the FMUs' references;
/// `tests/python/test_bench.py` runs `systems/sea-wall-chirp-ec90-sta.ssd` through
/// `exocosim` (with `source.duration = 20`) and compares.
#[test]
fn direct_wall_chirp_reference_for_the_cosimulation() {
    let run = bench::wall_chirp(Actuator::Ec90Sta, 20.0).unwrap();
    let dir = fmu_export::reference::reference_dir();
    std::fs::create_dir_all(&dir).unwrap();
    run.write_csv(&dir.join("Bench_wall_chirp_ec90_sta.csv"))
        .unwrap();
    let back =
        sea_analysis::RunTable::read_csv(&dir.join("Bench_wall_chirp_ec90_sta.csv")).unwrap();
    assert_eq!(back.len(), 20_001);
    assert_eq!(back.names[0], "time");
}
