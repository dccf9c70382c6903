//! Cost of the Drive FMU's `fmi2DoStep` (the EPOS4 CSP cascade) for one 1 ms step through the
//! C entry points, tracking a slowly moving target with the motor following it.
//! Run: `cargo bench -p drive-fmu --bench do_step`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use drive_fmu::{DriveFmu, vr};
use fmu_export::host::Fmi2Host;

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    let mut fmu = Fmi2Host::<DriveFmu>::initialized(|_| {});
    let mut t = 0.0;
    let mut k = 0u64;
    c.bench_function("drive_fmu_do_step_1ms", |b| {
        b.iter(|| {
            let q = 0.2 + 0.1 * (k as f64 * 1e-3).sin();
            fmu.set_real(vr::TARGET_POSITION, q);
            fmu.set_real(vr::MOTOR_ANGLE, 100.0 * q + 1e-3);
            let r = fmu.do_step(black_box(t), h);
            t += h;
            k += 1;
            r
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
