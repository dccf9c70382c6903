//! Cost of the Trajectory FMU's `fmi2DoStep` for one 1 ms step through the C entry points,
//! playing the shipped abduction path (monotone cubic) and reading its twelve channels back
//! as a master does.
//! Run: `cargo bench -p trajectory-fmu --bench do_step`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmu_export::host::Fmi2Host;
use std::time::{Duration, Instant};
use trajectory_fmu::{TrajectoryFmu, vr};

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    let refs: Vec<u32> = (0..12).map(|k| vr::CHANNEL + k).collect();
    let mut values = [0.0; 12];
    // Fresh instances every 9 s of simulated time, so every step is inside the profile
    // (past its end the outputs hold, which is cheaper).
    c.bench_function("trajectory_fmu_do_step_1ms_and_read", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut left = iters;
            while left > 0 {
                let mut fmu = Fmi2Host::<TrajectoryFmu>::initialized(|_| {});
                let n = left.min(9000);
                let mut t = 0.0;
                let start = Instant::now();
                for _ in 0..n {
                    black_box(fmu.do_step(black_box(t), h));
                    fmu.get_reals(&refs, &mut values);
                    black_box(values[0]);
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
