//! Cost of the Admittance FMU's `fmi2DoStep` (three joints) for one 1 ms step, through the C
//! entry points: with the constant structure offset and with the gravity model, the joint
//! angles `q_i` changing every step as in the closed loop (so g(q) is recomputed each step).
//! Run: `cargo bench -p admittance-fmu --bench do_step`.

use admittance_fmu::{AdmittanceFmu, vr};
use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmu_export::host::Fmi2Host;

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    for (name, compensation) in [("offset", 1), ("gravity_model", 2)] {
        let mut fmu = Fmi2Host::<AdmittanceFmu>::initialized(|f| {
            f.set_integer(vr::STRUCTURE_COMPENSATION, compensation)
        });
        let mut t = 0.0;
        let mut k = 0u64;
        c.bench_function(&format!("admittance_fmu_do_step_1ms/{name}"), |b| {
            b.iter(|| {
                let s = (k as f64 * 1e-3).sin();
                for j in 0..3 {
                    fmu.set_real(vr::Q + j, 0.3 * s + 0.1 * f64::from(j));
                    fmu.set_real(vr::SENSED_DEFLECTION + j, 1e-3 * s);
                }
                let r = fmu.do_step(black_box(t), h);
                t += h;
                k += 1;
                r
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
