//! Cost of one 1 ms step of each drivetrain model of an exoskeleton joint — the EPOS4 CSP
//! cascade, the motor, the harmonic drive and the spring — on the inputs a position loop
//! gives them: the EPOS4 moving an EC45 + CSD-17 + SPT1P joint on the bench pendulum along
//! slow min-jerk moves (0 → 0.4 rad → 0 in 2.25 s each) with 0.25 s holds against gravity,
//! so that, as for the joints of `systems/exo-3dof-viscous-elastic.ssd` (joint 1: 49 % of
//! the steps below 14 rad/s, 7.5 % below 1 rad/s), the motor spends about half the steps
//! in the friction zone and a few of them at standstill.
//!
//! The loop runs once (10 s, 10 000 steps) to record each model's inputs; each benchmark
//! then replays them, one step per iteration, through a fresh model: what the model's FMU
//! spends in physics per `doStep` and output update, without the FMI layer. Compare two
//! builds with criterion's baselines:
//! `cargo bench -p exo-control --bench drivetrain_step -- --save-baseline old`, change,
//! then `-- --baseline old`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use exo_control::{DriveMotor, Epos4, Epos4Inputs, Epos4Params};
use sea_physics::{
    Drivetrain, DrivetrainParams, HarmonicDrive, HarmonicDriveInputs, HarmonicDriveParams,
    LoadParams, Motor, MotorInputs, MotorParams, Spring, SpringInputs, SpringParams, StepKind,
};

const H: f64 = 1e-3;
const STEPS: usize = 10_000;

/// The joint target: a 2.25 s min-jerk move up by 0.4 rad, a 0.25 s hold, the move back, a
/// 0.25 s hold, repeated.
fn target(t: f64) -> f64 {
    let (period, travel, hold) = (5.0, 2.25, 0.25);
    let phase = t % period;
    let min_jerk = |s: f64| s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    0.4 * if phase < travel {
        min_jerk(phase / travel)
    } else if phase < travel + hold {
        1.0
    } else if phase < 2.0 * travel + hold {
        1.0 - min_jerk((phase - travel - hold) / travel)
    } else {
        0.0
    }
}

/// Every model's inputs, per step, of one closed-loop run.
struct Recording {
    drive: Vec<Epos4Inputs>,
    motor: Vec<MotorInputs>,
    gear: Vec<HarmonicDriveInputs>,
    spring: Vec<SpringInputs>,
}

fn record() -> Recording {
    let mut plant = Drivetrain::new(DrivetrainParams::ec45_spt1p(LoadParams::bench_pendulum()))
        .expect("the EC45-SPT1P bench is valid");
    plant.initialize();
    let mut drive = Epos4::new(Epos4Params::for_motor(DriveMotor::Ec45)).expect("defaults");
    let mut rec = Recording {
        drive: Vec::with_capacity(STEPS),
        motor: Vec::with_capacity(STEPS),
        gear: Vec::with_capacity(STEPS),
        spring: Vec::with_capacity(STEPS),
    };
    for k in 0..STEPS {
        let before = plant.outputs();
        let inputs = Epos4Inputs {
            target: target(k as f64 * H),
            motor_angle: before.motor.angle,
            motor_speed: before.motor.speed,
        };
        let command = drive.outputs(&inputs).current_command;
        rec.drive.push(inputs);
        rec.motor.push(MotorInputs {
            current_command: command,
            load_torque: plant.shaft_torque(),
        });
        plant.step(command, H);
        drive.step(&inputs, H);
        let after = plant.outputs();
        rec.gear.push(HarmonicDriveInputs {
            motor_angle: after.motor.angle,
            motor_speed: after.motor.speed,
            output_torque: after.exchanged_spring_torque,
        });
        rec.spring.push(SpringInputs {
            gear_angle: after.gear.output_angle,
            gear_speed: after.gear.output_speed,
            load_angle: after.load.angle,
            load_speed: after.load.speed,
        });
    }
    rec
}

fn bench(c: &mut Criterion) {
    let rec = record();
    let mut census = Motor::new(MotorParams::ec45_flat()).expect("preset");
    let mut near = [0usize; 4];
    let friction_zone = rec
        .motor
        .iter()
        .filter(|u| {
            let speed = census.state().speed.abs();
            census.step(u, H);
            let zone = census.last_step_kind() == StepKind::FrictionZone;
            if zone {
                near[[1.0, 3.0, 7.0, f64::INFINITY]
                    .iter()
                    .position(|&b| speed < b)
                    .unwrap_or(3)] += 1;
            }
            zone
        })
        .count();
    eprintln!("friction-zone steps starting at |ω| < 1, 3, 7, 14 rad/s: {near:?}");
    eprintln!(
        "motor steps in the friction zone: {:.1} % of {STEPS}",
        100.0 * friction_zone as f64 / STEPS as f64
    );
    let mut group = c.benchmark_group("drivetrain_1ms");

    // Motor: the FMU's doStep is a step and one output evaluation.
    let fresh = Motor::new(MotorParams::ec45_flat()).expect("preset");
    let mut motor = fresh.clone();
    let mut k = 0;
    group.bench_function("motor_step_and_outputs", |b| {
        b.iter(|| {
            if k == STEPS {
                motor.clone_from(&fresh);
                k = 0;
            }
            let u = black_box(&rec.motor[k]);
            motor.step(u, H);
            k += 1;
            motor.outputs(u)
        })
    });

    let gear = HarmonicDrive::new(HarmonicDriveParams::default()).expect("preset");
    let mut k = 0;
    group.bench_function("harmonic_drive_outputs", |b| {
        b.iter(|| {
            k = (k + 1) % STEPS;
            gear.outputs(black_box(&rec.gear[k]))
        })
    });

    let mut spring = Spring::new(SpringParams::spt1p()).expect("preset");
    let mut k = 0;
    group.bench_function("spring_step_and_outputs", |b| {
        b.iter(|| {
            k = (k + 1) % STEPS;
            let u = black_box(&rec.spring[k]);
            spring.step(u, H);
            spring.outputs(u)
        })
    });

    // Drive: the FMU evaluates the outputs for the master, then steps (which needs them
    // again), then brings the outputs up to date after the step.
    let fresh = Epos4::new(Epos4Params::for_motor(DriveMotor::Ec45)).expect("defaults");
    let mut drive = fresh.clone();
    let mut k = 0;
    group.bench_function("epos4_outputs_step_outputs", |b| {
        b.iter(|| {
            if k == STEPS {
                drive.clone_from(&fresh);
                k = 0;
            }
            let u = black_box(&rec.drive[k]);
            let before = drive.outputs(u);
            drive.step(u, H);
            k += 1;
            (before, drive.outputs(u))
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
