//! Cost of the InteractionTorque FMU's `fmi2DoStep` for one 1 ms step through the C entry
//! points, over the default 10 s profile (pushes on all three joints).
//! Run: `cargo bench -p interaction-torque-fmu --bench do_step`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmu_export::host::Fmi2Host;
use interaction_torque_fmu::InteractionTorqueFmu;
use std::time::{Duration, Instant};

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    // Fresh instances every 9 s of simulated time, so every step is inside the profile
    // (past its end the outputs hold, which is cheaper).
    c.bench_function("interaction_torque_fmu_do_step_1ms", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut left = iters;
            while left > 0 {
                let mut fmu = Fmi2Host::<InteractionTorqueFmu>::initialized(|_| {});
                let n = left.min(9000);
                let mut t = 0.0;
                let start = Instant::now();
                for _ in 0..n {
                    black_box(fmu.do_step(black_box(t), h));
                    t += h;
                }
                total += start.elapsed();
                left -= n;
            }
            total
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
