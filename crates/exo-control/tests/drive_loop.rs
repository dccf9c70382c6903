//! The default EPOS4 gains close a stable, well-damped position loop through each of the
//! three actuators' springs (EC45 + SPT1P, EC90 + STA, EC90 + SPT2P), on the bench pendulum
//! (3 kg on a 0.6 m rod, under gravity) and on a free inertia, with sea-physics' motor,
//! harmonic drive and spring stepped like a Gauss–Seidel master at the 1 kHz CSP cycle.
//!
//! Two inputs: a raw 2° step (the loop the drive closes, on the motor encoder: gear-side
//! overshoot and settling asserted; the link rings on its own lightly damped spring mode,
//! ζ ≈ c/(2√(K·J_load)) ≈ 0.02, which no collocated loop removes — its figures are printed
//! and bounded), and the same 2° as a 1 s minimum-jerk move, as the trajectory delivers
//! targets (link overshoot asserted).

use exo_control::{DriveMotor, Epos4, Epos4Inputs, Epos4Params};
use sea_physics::{Drivetrain, DrivetrainParams, LoadMode, LoadParams};

const H: f64 = 1e-3;
const SETTLE: f64 = 2.0;

#[derive(Debug)]
struct Response {
    gear_overshoot: f64,
    gear_settling: f64,
    link_overshoot: f64,
    link_settling: f64,
    final_gear_error: f64,
    fault: bool,
}

/// Overshoot [% of the move] and 2 % settling time [s] of a sampled response.
fn figures(rows: &[(f64, f64)], start: f64, target: f64) -> (f64, f64) {
    let span = target - start;
    let peak = rows
        .iter()
        .map(|r| (r.1 - start) / span)
        .fold(f64::MIN, f64::max);
    let settling = rows
        .iter()
        .filter(|r| ((r.1 - target) / span).abs() > 0.02)
        .map(|r| r.0)
        .fold(0.0, f64::max);
    (100.0 * (peak - 1.0).max(0.0), settling)
}

fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

fn respond(params: DrivetrainParams, motor: DriveMotor, step: f64, ramp: f64) -> Response {
    let mut plant = Drivetrain::new(params).unwrap();
    let mut drive = Epos4::new(Epos4Params::for_motor(motor)).unwrap();
    let mut t = 0.0;
    let (mut gear, mut link) = (Vec::new(), Vec::new());
    let mut link_start = 0.0;
    while t < SETTLE + 4.0 {
        let target = if t < SETTLE {
            0.0
        } else if ramp > 0.0 {
            step * min_jerk((t - SETTLE) / ramp)
        } else {
            step
        };
        let m = *plant.motor.state();
        let inputs = Epos4Inputs {
            target,
            motor_angle: m.angle,
            motor_speed: m.speed,
        };
        let out = drive.outputs(&inputs);
        plant.step(out.current_command, H);
        drive.step(&inputs, H);
        t += H;
        if t < SETTLE {
            link_start = plant.load.state().angle;
        } else {
            gear.push((t - SETTLE, plant.motor.state().angle / 100.0));
            link.push((t - SETTLE, plant.load.state().angle));
        }
    }
    // The link ends where the spring holds it (a gravity load keeps the spring deflected).
    let link_end = link.last().unwrap().1;
    let (gear_overshoot, gear_settling) = figures(&gear, 0.0, step);
    let (link_overshoot, link_settling) = figures(&link, link_start, link_end);
    Response {
        gear_overshoot,
        gear_settling,
        link_overshoot,
        link_settling,
        final_gear_error: (gear.last().unwrap().1 - step).abs(),
        fault: drive.state().fault,
    }
}

type Actuator = (&'static str, fn(LoadParams) -> DrivetrainParams, DriveMotor);

fn actuators() -> [Actuator; 3] {
    [
        ("EC45+SPT1P", DrivetrainParams::ec45_spt1p, DriveMotor::Ec45),
        ("EC90+STA", DrivetrainParams::ec90_sta, DriveMotor::Ec90),
        ("EC90+SPT2P", DrivetrainParams::ec90_spt2p, DriveMotor::Ec90),
    ]
}

fn loads() -> [(&'static str, LoadParams); 2] {
    let mut inertia = LoadParams::free();
    inertia.mode = LoadMode::FiniteInertia;
    inertia.gravity = false;
    [
        ("pendulum", LoadParams::bench_pendulum()),
        ("inertia", inertia),
    ]
}

#[test]
fn a_raw_step_settles_on_the_drive_side_for_every_actuator() {
    let step = 2f64.to_radians();
    for (name, params, motor) in actuators() {
        for (load_name, load) in loads() {
            let r = respond(params(load), motor, step, 0.0);
            println!(
                "step  {name:10} {load_name:8}: gear overshoot {:4.1} % settling {:.3} s | link overshoot {:4.1} % settling {:.2} s | final error {:.1e} rad",
                r.gear_overshoot,
                r.gear_settling,
                r.link_overshoot,
                r.link_settling,
                r.final_gear_error
            );
            assert!(!r.fault, "{name} {load_name}: following-error fault");
            assert!(
                r.gear_overshoot < 5.0,
                "{name} {load_name}: gear overshoot {:.1} %",
                r.gear_overshoot
            );
            assert!(
                r.gear_settling < 1.0,
                "{name} {load_name}: gear settling {:.3} s",
                r.gear_settling
            );
            assert!(
                r.final_gear_error < 1e-4,
                "{name} {load_name}: error {}",
                r.final_gear_error
            );
            // Stable: the link's ringing decays inside the 4 s window.
            assert!(
                r.link_overshoot < 40.0,
                "{name} {load_name}: link overshoot {:.1} %",
                r.link_overshoot
            );
        }
    }
}

#[test]
fn a_smooth_move_reaches_the_link_without_ringing() {
    let step = 2f64.to_radians();
    for (name, params, motor) in actuators() {
        for (load_name, load) in loads() {
            let r = respond(params(load), motor, step, 1.0);
            println!(
                "ramp  {name:10} {load_name:8}: gear overshoot {:4.1} % settling {:.3} s | link overshoot {:4.1} % settling {:.2} s",
                r.gear_overshoot, r.gear_settling, r.link_overshoot, r.link_settling
            );
            assert!(!r.fault);
            assert!(
                r.gear_overshoot < 3.0,
                "{name} {load_name}: gear overshoot {:.1} %",
                r.gear_overshoot
            );
            assert!(
                r.link_overshoot < 5.0,
                "{name} {load_name}: link overshoot {:.1} %",
                r.link_overshoot
            );
            assert!(
                r.gear_settling < 1.0,
                "{name} {load_name}: gear settling {:.3} s",
                r.gear_settling
            );
        }
    }
}
