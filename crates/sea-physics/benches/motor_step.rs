//! Cost of one 1 ms communication step of the motor (what the Motor FMU's `doStep` spends
//! in physics), in the two regimes a run sees: the current loop tracking a moderate command
//! (voltage headroom) and the supply-saturated free run at high speed.
//! Run: `cargo bench -p sea-physics --bench motor_step`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use sea_physics::{Motor, MotorInputs, MotorParams};

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    for (name, command, load) in [
        ("motor_step_1ms/tracking_2A", 2.0, 0.05),
        ("motor_step_1ms/supply_saturated_30A", 30.0, 0.0),
    ] {
        let mut motor = Motor::new(MotorParams::ec45_flat()).unwrap();
        let inputs = MotorInputs {
            current_command: command,
            load_torque: load,
        };
        // Into the regime first (the saturated case reaches its free-run speed).
        for _ in 0..200 {
            motor.step(&inputs, h);
        }
        c.bench_function(name, |b| {
            b.iter(|| {
                motor.step(black_box(&inputs), black_box(h));
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
