//! Cost of the Spring FMU's `fmi2DoStep` for one 1 ms step through the C entry points, with
//! the gear and load angles changing every step.
//! Run: `cargo bench -p spring-fmu --bench do_step`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmu_export::host::Fmi2Host;
use spring_fmu::{SpringFmu, vr};

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    let mut fmu = Fmi2Host::<SpringFmu>::initialized(|_| {});
    let mut t = 0.0;
    let mut k = 0u64;
    c.bench_function("spring_fmu_do_step_1ms", |b| {
        b.iter(|| {
            let s = (k as f64 * 1e-3).sin();
            fmu.set_real(vr::GEAR_ANGLE, 0.3 * s + 2e-3);
            fmu.set_real(vr::LOAD_ANGLE, 0.3 * s);
            let r = fmu.do_step(black_box(t), h);
            t += h;
            k += 1;
            r
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
