//! Coupled-chain tests: Table 3.1 load cases, wall resonance, co-simulation stability.

use sea_physics::{
    Drivetrain, DrivetrainParams, HarmonicDriveParams, LoadParams, LoadState, MotorState,
    signals::{Chirp, ChirpSweep},
};
use std::f64::consts::TAU;

const H: f64 = 1e-3;

fn actuators(load: LoadParams) -> Vec<(&'static str, DrivetrainParams)> {
    vec![
        ("EC45-SPT1P", DrivetrainParams::ec45_spt1p(load.clone())),
        ("EC90-STA", DrivetrainParams::ec90_sta(load.clone())),
        ("EC90-SPT2P", DrivetrainParams::ec90_spt2p(load)),
    ]
}

/// Runs one Table 3.1 case: motor torque 0.25 N·m at the shaft (current = 0.25/k_t),
/// constant resistive load. Returns output speeds at 0.05, 0.1, 0.5, 1, 2, 3 s, the
/// final deflection and the largest |output speed| over the last second.
fn load_case(mut params: DrivetrainParams, resistive: f64) -> (Vec<f64>, f64, f64) {
    params.load = LoadParams::constant_torque(resistive);
    let current = 0.25 / params.motor.torque_constant;
    let mut d = Drivetrain::new(params).unwrap();
    let mut speeds = Vec::new();
    let mut max_late_speed: f64 = 0.0;
    for k in 1..=3000 {
        d.step(current, H);
        let o = d.outputs();
        if [50, 100, 500, 1000, 2000, 3000].contains(&k) {
            speeds.push(o.gear.output_speed);
        }
        if k > 2000 {
            max_late_speed = max_late_speed.max(o.gear.output_speed.abs());
        }
    }
    (speeds, d.outputs().spring.deflection, max_late_speed)
}

/// The thesis's Simscape motor block ("Simplified PMSM drive") has no mechanical
/// friction; its Table 3.1 runs are reproduced with the Coulomb friction off. The
/// harmonic drive keeps all its losses.
fn thesis_like(mut p: DrivetrainParams) -> DrivetrainParams {
    p.motor.coulomb_friction_torque = 0.0;
    p
}

#[test]
fn table_3_1_load_cases() {
    for (name, params) in [
        ("EC90-STA", DrivetrainParams::ec90_sta(LoadParams::wall())),
        (
            "EC45-SPT1P",
            DrivetrainParams::ec45_spt1p(LoadParams::wall()),
        ),
    ] {
        let params = thesis_like(params);
        let k = params.spring.stiffness;
        let (free, _, _) = load_case(params.clone(), 0.0);
        let (hold, hold_deflection, hold_late) = load_case(params.clone(), 25.0);
        let (drag, _, _) = load_case(params.clone(), 15.0);
        let (back, _, _) = load_case(params.clone(), 35.0);
        eprintln!("{name} Table 3.1 output speeds [rad/s] at 0.05/0.1/0.5/1/2/3 s:");
        eprintln!("  free run (0 N·m):       {free:.4?}");
        eprintln!("  no movement (25 N·m):   {hold:.3?}  (max |ω| over 2–3 s {hold_late:.2e})");
        eprintln!("  motor drags (15 N·m):   {drag:.4?}");
        eprintln!("  load drags (35 N·m):    {back:.4?}");
        // Free run: accelerates, then runs at the supply-limited output speed
        // V_s/(k_e·N) = 3.39 rad/s (EC90) / 5.93 rad/s (EC45), less the gear's no-load
        // torque; the current-loop lag and back-EMF limit overshoot it by ~1 % first.
        let supply_limited =
            params.motor.supply_voltage / params.motor.back_emf_constant / params.gear.ratio;
        assert!(
            free[0] > 0.0 && free[1] > free[0] && free[2] > free[1],
            "{free:?}"
        );
        assert!(
            (free[5] / supply_limited - 1.0).abs() < 0.02,
            "{free:?} vs {supply_limited}"
        );
        // No movement: 0.25 N·m × 100 balances 25 N·m exactly, so the equilibrium is at
        // rest; the bound 1e-3 rad/s at the output is 1/2000 of the free-run speed and
        // 1/20 of the gear's regularisation speed at the output (0.2 rad/s), i.e. the
        // transient has decayed rather than creeping.
        assert!(hold_late < 1e-3, "{hold_late}");
        assert!(
            (hold_deflection * k - 25.0).abs() < 0.05,
            "spring holds 25 N·m: {}",
            hold_deflection * k
        );
        // Motor drags load: positive speed, increasing until it settles (the EC45 reaches
        // its supply-limited speed within 0.5 s, after which it holds it to 1e-9 rad/s).
        assert!(
            drag[5] >= drag[3] - 1e-9 && drag[3] > drag[1] && drag[1] > 0.0,
            "{drag:?}"
        );
        // Load drags motor: negative and increasingly negative speed, beyond the
        // regularisation band (|ω_motor| > 20 rad/s ⇔ |ω_out| > 0.2 rad/s).
        assert!(
            back[5] < back[3] && back[3] < back[1] && back[1] < 0.0,
            "{back:?}"
        );
        assert!(back[5] < -0.2, "{back:?}");
    }
}

#[test]
fn with_motor_friction_35_nm_is_self_locking() {
    // Physics finding, not a thesis claim: with the datasheet no-load current as
    // Coulomb friction (k_t·I0 = 38 mN·m on the EC90) the back-driving torque
    // 35·0.77/100 = 0.2695 N·m does not beat 0.25 + 0.014 + 0.038 N·m, so the load
    // cannot drag the motor. Only the friction regularisation lets it creep, at a speed
    // inside the regularisation band.
    let params = DrivetrainParams::ec90_sta(LoadParams::wall());
    let (back, _, _) = load_case(params.clone(), 35.0);
    eprintln!("EC90-STA with motor friction, 35 N·m: output speeds {back:.4?}");
    assert!(back[5] < 0.0);
    assert!(
        back[5].abs() < 0.2,
        "creep must stay inside the regularisation band: {back:?}"
    );
    assert!(
        (back[5] - back[4]).abs() < 0.01,
        "creep is steady, not accelerating: {back:?}"
    );
    let (free, _, _) = load_case(params, 0.0);
    assert!(free[5] > 2.0);
}

/// Zero-crossing period of the spring deflection after an initial deflection.
fn free_oscillation_frequency(params: DrivetrainParams, initial_deflection: f64) -> f64 {
    let n = params.gear.ratio;
    let mut d = Drivetrain::new(params).unwrap();
    d.motor.set_state(MotorState {
        angle: initial_deflection * n,
        ..MotorState::default()
    });
    d.initialize();
    let mut prev = d.outputs().spring.deflection;
    let mut crossings = Vec::new();
    let mut t = 0.0;
    while crossings.len() < 13 && t < 20.0 {
        d.step(0.0, H);
        t += H;
        let x = d.outputs().spring.deflection;
        if prev > 0.0 && x <= 0.0 {
            crossings.push(t - H * x / (x - prev));
        }
        prev = x;
    }
    assert!(crossings.len() >= 13, "oscillation died out");
    let period = (crossings[12] - crossings[2]) / 10.0;
    1.0 / period
}

#[test]
fn wall_resonance_matches_analytic_natural_frequency() {
    eprintln!("wall natural frequencies (motor+gear+spring, reflected N²·J):");
    for (name, params) in actuators(LoadParams::wall()) {
        // Lossless gear, no motor friction: the free oscillation is then the linear
        // mode (plus the small spring damping, which shifts it by < 0.1 %).
        let mut ideal = params.clone();
        ideal.gear = HarmonicDriveParams::ideal(100.0);
        ideal.motor.coulomb_friction_torque = 0.0;
        let f_analytic = ideal.natural_frequency();
        let f_sim = free_oscillation_frequency(ideal, 0.01);
        let err = (f_sim - f_analytic) / f_analytic;
        let thesis = match name {
            "EC45-SPT1P" => 7.93,
            "EC90-STA" => 2.53,
            _ => 1.64,
        };
        let with_wg = params
            .clone()
            .with_wave_generator_inertia()
            .natural_frequency();
        // Extra motor-side inertia that would put the undamped mode at the thesis's peak.
        let j_needed =
            params.spring.stiffness / (TAU * thesis).powi(2) / 1e4 - params.motor.total_inertia();
        eprintln!(
            "  {name}: analytic {f_analytic:.3} Hz, simulated {f_sim:.3} Hz ({:+.2} %), with wave generator {with_wg:.3} Hz, thesis measured {thesis} Hz; extra motor-side inertia to match: {j_needed:.3e} kg·m²",
            100.0 * err
        );
        assert!(err.abs() < 0.02, "{name}: {f_sim} vs {f_analytic}");
    }
}

fn stored_energy_trace(
    params: DrivetrainParams,
    initial_deflection: f64,
    seconds: f64,
) -> Vec<f64> {
    let n = params.gear.ratio;
    let mut d = Drivetrain::new(params).unwrap();
    d.motor.set_state(MotorState {
        angle: initial_deflection * n,
        ..MotorState::default()
    });
    d.load.set_state(LoadState::default());
    d.initialize();
    let mut e = vec![d.outputs().mechanical_energy];
    let steps = (seconds / H).round() as usize;
    for _ in 0..steps {
        d.step(0.0, H);
        let o = d.outputs();
        assert!(o.mechanical_energy.is_finite());
        e.push(o.mechanical_energy);
    }
    e
}

#[test]
fn chain_is_stable_at_1ms_without_input() {
    for load in [LoadParams::wall(), LoadParams::bench_pendulum()] {
        for (name, params) in actuators(load.clone()) {
            // 0.02 rad initial deflection: ~20 N·m (8 N·m on SPT2P), the working range.
            let e = stored_energy_trace(params, 0.02, 10.0);
            let e0 = e[0];
            let max = e.iter().cloned().fold(0.0, f64::max);
            let last = *e.last().unwrap();
            // Energy must never exceed its initial value: nothing is fed in.
            eprintln!(
                "{name} on {:?}: E0 = {e0:.4} J, max/E0 = {:.6}, E(10 s)/E0 = {:.2e}",
                load.mode,
                max / e0,
                last / e0
            );
            assert!(
                max <= e0 * (1.0 + 1e-6),
                "{name} {:?}: energy grew to {max} from {e0}",
                load.mode
            );
            assert!(
                last < 0.05 * e0,
                "{name} {:?}: did not decay ({last})",
                load.mode
            );
            // And over every 1 s window the peak energy decreases.
            let peaks: Vec<f64> = e
                .chunks(1000)
                .map(|c| c.iter().cloned().fold(0.0, f64::max))
                .collect();
            assert!(
                peaks.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-9)),
                "{name}: {peaks:?}"
            );
        }
    }
    // The Dahl hysteresis element is passive too (STA, ±0.16 N·m ≈ ±1 % of 16 N·m).
    let mut params = DrivetrainParams::ec90_sta(LoadParams::bench_pendulum());
    params.spring.hysteresis_torque = 0.16;
    let e = stored_energy_trace(params, 0.02, 10.0);
    let max = e.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "EC90-STA pendulum with hysteresis: max/E0 = {:.6}, E(10 s)/E0 = {:.2e}",
        max / e[0],
        e.last().unwrap() / e[0]
    );
    assert!(
        max <= e[0] * (1.0 + 1e-6) && *e.last().unwrap() < 0.05 * e[0],
        "hysteresis: {max} / {}",
        e[0]
    );
}

#[test]
fn ideal_chain_energy_does_not_grow_with_default_spring_damping() {
    // Worst case for the exchange delay: no gear loss, no friction; only the spring's
    // 1 N·m·s/rad stands against the ≈ h·K/2 negative damping of the 1 ms exchange.
    for (name, mut params) in actuators(LoadParams::wall()) {
        params.gear = HarmonicDriveParams::ideal(100.0);
        params.motor.coulomb_friction_torque = 0.0;
        let e = stored_energy_trace(params.clone(), 0.01, 10.0);
        let peaks: Vec<f64> = e
            .chunks(1000)
            .map(|c| c.iter().cloned().fold(0.0, f64::max))
            .collect();
        eprintln!(
            "{name} ideal chain: energy peak per second / E0: {:.3?}",
            peaks.iter().map(|p| p / e[0]).collect::<Vec<_>>()
        );
        assert!(peaks.windows(2).all(|w| w[1] < w[0]), "{name}: {peaks:?}");
        // Without that damping the same chain is unstable at 1 ms: the test would catch
        // a regression of the default.
        params.spring.damping = 0.0;
        let e = stored_energy_trace(params, 0.01, 10.0);
        assert!(
            e.last().unwrap() > &e[0],
            "{name}: undamped chain should gain energy from the exchange delay"
        );
    }
}

#[test]
fn chirp_on_the_wall_and_pendulum_stays_bounded() {
    let chirp = Chirp {
        amplitude: 2.0,
        f0: 0.5,
        f1: 20.0,
        duration: 10.0,
        sweep: ChirpSweep::Logarithmic,
        bidirectional: true,
        ..Chirp::default()
    };
    let mut results = Vec::new();
    for load in [LoadParams::wall(), LoadParams::bench_pendulum()] {
        for (name, params) in actuators(load.clone()) {
            let run = |h: f64| {
                let mut d = Drivetrain::new(params.clone()).unwrap();
                let mut max_torque: f64 = 0.0;
                let steps = (10.0 / h).round() as usize;
                for k in 0..steps {
                    d.step(chirp.value(k as f64 * h), h);
                    max_torque = max_torque.max(d.outputs().spring.torque.abs());
                }
                // 1 s of rest after the chirp: energy must decay, not grow.
                let e_end = d.outputs().mechanical_energy;
                for _ in 0..(1.0 / h).round() as usize {
                    d.step(0.0, h);
                }
                (max_torque, e_end, d.outputs().mechanical_energy)
            };
            let (peak, e_end, e_rest) = run(1e-3);
            let (peak_ref, _, _) = run(1e-4);
            eprintln!(
                "{name} on {:?}: chirp peak spring torque {peak:.3} N·m at h = 1 ms, {peak_ref:.3} at 0.1 ms ({:+.1} %)",
                load.mode,
                100.0 * (peak / peak_ref - 1.0)
            );
            results.push((name, peak, peak_ref, e_end, e_rest));
        }
    }
    for (name, peak, peak_ref, e_end, e_rest) in results {
        assert!(
            peak.is_finite() && e_rest <= e_end * (1.0 + 1e-6) + 1e-9,
            "{name}"
        );
        // The 1 ms co-simulation agrees with a 10× finer exchange to within the
        // resonance-peak sensitivity to the exchange's negative damping (h·K/2 is half
        // the spring damping at 1 ms, a twentieth at 0.1 ms).
        assert!(
            (peak - peak_ref).abs() < 0.25 * peak_ref,
            "{name}: {peak} vs {peak_ref}"
        );
        {}
    }
}

/// Amplitude of the spring deflection in steady state under a sine current.
fn deflection_amplitude(params: &DrivetrainParams, current_amplitude: f64, f: f64) -> f64 {
    let mut d = Drivetrain::new(params.clone()).unwrap();
    let settle = 3.0;
    let measure = 2.0;
    let steps = ((settle + measure) / H).round() as usize;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..steps {
        let t = k as f64 * H;
        d.step(current_amplitude * (TAU * f * t).sin(), H);
        if t >= settle {
            let x = d.outputs().spring.deflection;
            lo = lo.min(x);
            hi = hi.max(x);
        }
    }
    0.5 * (hi - lo)
}

#[test]
fn wall_frequency_response_peak_is_below_the_undamped_mode() {
    // The thesis measured the peak of |Δθ/i| (Fig. 3.6). With the current-loop lag and
    // the gear's losses the simulated peak can only sit at or below the undamped mode.
    for (name, params) in actuators(LoadParams::wall()) {
        let f_n = params.natural_frequency();
        let grid: Vec<f64> = (0..=24)
            .map(|i| f_n * (0.4 + 0.7 * i as f64 / 24.0))
            .collect();
        let amps: Vec<f64> = grid
            .iter()
            .map(|&f| deflection_amplitude(&params, 2.0, f))
            .collect();
        let (i_peak, a_peak) = amps
            .iter()
            .cloned()
            .enumerate()
            .fold((0, 0.0), |acc, (i, a)| if a > acc.1 { (i, a) } else { acc });
        // Quasi-static deflection for the same current: k_t·i·N·η/K (upper bound with η = 1).
        let static_defl = params.motor.torque_constant * 2.0 * 100.0 / params.spring.stiffness;
        eprintln!(
            "{name}: |Δθ| peak {:.3} Hz (undamped {f_n:.3} Hz), peak {:.2e} rad = {:.1}× quasi-static",
            grid[i_peak],
            a_peak,
            a_peak / static_defl
        );
        assert!(grid[i_peak] <= 1.02 * f_n, "{name}");
        assert!(
            a_peak > 1.5 * amps[0],
            "{name}: no resonance visible: {amps:?}"
        );
    }
}
