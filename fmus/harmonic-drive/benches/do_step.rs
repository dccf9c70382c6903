//! Cost of the HarmonicDrive FMU's `fmi2DoStep` for one 1 ms step through the C entry
//! points, with its inputs changing every step.
//! Run: `cargo bench -p harmonic-drive-fmu --bench do_step`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmu_export::host::Fmi2Host;
use harmonic_drive_fmu::{HarmonicDriveFmu, vr};

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    let mut fmu = Fmi2Host::<HarmonicDriveFmu>::initialized(|_| {});
    let mut t = 0.0;
    let mut k = 0u64;
    c.bench_function("harmonic_drive_fmu_do_step_1ms", |b| {
        b.iter(|| {
            let s = (k as f64 * 1e-3).sin();
            fmu.set_real(vr::MOTOR_SPEED, 30.0 * s);
            fmu.set_real(vr::OUTPUT_TORQUE, 5.0 * s);
            let r = fmu.do_step(black_box(t), h);
            t += h;
            k += 1;
            r
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
