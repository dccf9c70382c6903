//! Cost of one 1 ms communication step of the motor (what the Motor FMU's `doStep` spends
//! in physics), side by side for the exact step (`step`) and the full RK4 it falls back to
//! (`step_rk4`, ten RK4 sub-steps of 0.1 ms: the integration before the exact step), in
//! the regimes a run sees:
//!
//! * `sliding_2A`: the current loop tracking a moderate command at speed (linear, exact);
//! * `supply_saturated_30A`: the free run on the supply limit (linear, exact);
//! * `friction_zone`: the rotor held near standstill by a load, as in a position loop
//!   (the current exact, the friction by the reduced RK4);
//! * `exo_joint_replay`: a recorded-like position-loop current and load sequence that
//!   crosses zero speed, cycling through all of the above.
//!
//! Run: `cargo bench -p sea-physics --bench motor_step`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use sea_physics::{Motor, MotorInputs, MotorParams};

type StepFn = fn(&mut Motor, &MotorInputs, f64);

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    let methods: [(&str, StepFn); 2] = [
        ("exact", |m, i, h| m.step(i, h)),
        ("rk4", |m, i, h| m.step_rk4(i, h)),
    ];
    for (case, command, load) in [
        ("sliding_2A", 2.0, 0.05),
        ("supply_saturated_30A", 30.0, 0.0),
        ("friction_zone", 0.3, 0.0121),
    ] {
        for (method, step) in methods {
            let mut motor = Motor::new(MotorParams::ec45_flat()).unwrap();
            let inputs = MotorInputs {
                current_command: command,
                load_torque: load,
            };
            // Into the regime first (the saturated case reaches its free-run speed).
            for _ in 0..200 {
                step(&mut motor, &inputs, h);
            }
            c.bench_function(&format!("motor_step_1ms/{case}/{method}"), |b| {
                b.iter(|| step(&mut motor, black_box(&inputs), black_box(h)))
            });
        }
    }
    // A position-loop-like sequence: a 2 Hz current around the friction level against a
    // load that follows it, so the rotor reverses and crosses the friction zone.
    let sequence: Vec<MotorInputs> = (0..2000)
        .map(|k| {
            let t = k as f64 * h;
            let s = (std::f64::consts::TAU * 2.0 * t).sin();
            MotorInputs {
                current_command: 0.6 * s,
                load_torque: 0.018 * s - 0.004,
            }
        })
        .collect();
    for (method, step) in methods {
        let mut motor = Motor::new(MotorParams::ec45_flat()).unwrap();
        let mut k = 0;
        c.bench_function(&format!("motor_step_1ms/exo_joint_replay/{method}"), |b| {
            b.iter(|| {
                step(&mut motor, black_box(&sequence[k]), black_box(h));
                k = (k + 1) % sequence.len();
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
