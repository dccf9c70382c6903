//! The export layer's own cost per FMI call: a model whose physics is a few additions, with
//! the shape of the drivetrain FMUs (four range-checked Float64 inputs, eight Float64
//! outputs, a `LazyLock` variable table), driven through the C entry points the way the
//! exocosim master drives every instance each macro step: one `SetFloat64` of all inputs,
//! `DoStep`, one `GetFloat64` of the outputs. Whatever this costs is paid by every instance
//! of every FMU on every step, on top of its physics.
//!
//! Run: `cargo bench -p fmu-export --features testing --bench call_overhead`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmu_export::host::{Fmi2Host, Fmi3Host};
use fmu_export::{Context, FmuModel, ModelError, ParamError, StepResult, Variable};
use serde::{Deserialize, Serialize};
use std::sync::LazyLock;

/// Four inputs integrated into eight outputs: the cheapest physics with a drivetrain FMU's
/// variable layout, so the bench sees the layer and not the model.
#[derive(Clone, Serialize, Deserialize)]
struct Probe {
    u: [f64; 4],
    gain: f64,
    y: [f64; 8],
}

const INPUTS: [u32; 4] = [1, 2, 3, 4];
const OUTPUTS: [u32; 8] = [10, 11, 12, 13, 14, 15, 16, 17];
const GAIN: u32 = 100;

macro_rules! input {
    ($name:literal, $i:literal) => {
        Variable::float64($name, INPUTS[$i], |m: &Probe| m.u[$i])
            .set_f64(|m, x| m.u[$i] = x)
            .input()
            .unit("rad")
            .range(-1e3, 1e3)
    };
}
macro_rules! output {
    ($name:literal, $i:literal) => {
        Variable::float64($name, OUTPUTS[$i], |m: &Probe| m.y[$i])
            .output()
            .unit("rad")
    };
}

static VARIABLES: LazyLock<Vec<Variable<Probe>>> = LazyLock::new(|| {
    vec![
        input!("u0", 0),
        input!("u1", 1),
        input!("u2", 2),
        input!("u3", 3),
        output!("y0", 0),
        output!("y1", 1),
        output!("y2", 2),
        output!("y3", 3),
        output!("y4", 4),
        output!("y5", 5),
        output!("y6", 6),
        output!("y7", 7),
        Variable::float64("gain", GAIN, |m: &Probe| m.gain)
            .set_f64(|m, x| m.gain = x)
            .parameter()
            .range(0.0, 10.0),
    ]
});

impl FmuModel for Probe {
    const MODEL_IDENTIFIER: &'static str = "Probe";
    const INSTANTIATION_TOKEN: &'static str = "{fmu-export-call-overhead-probe}";
    const DESCRIPTION: &'static str = "export-layer call-overhead probe";
    const DOCUMENTATION_HTML: &'static str = "<p>y += h gain u</p>";

    fn new() -> Self {
        Probe {
            u: [0.0; 4],
            gain: 1.0,
            y: [0.0; 8],
        }
    }
    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }
    fn validate(&self) -> Result<(), ParamError> {
        Ok(())
    }
    fn do_step(&mut self, _ctx: &mut Context, _t: f64, h: f64) -> Result<StepResult, ModelError> {
        for (i, y) in self.y.iter_mut().enumerate() {
            *y += h * self.gain * self.u[i % 4];
        }
        Ok(StepResult::Complete)
    }
}

fn bench(c: &mut Criterion) {
    let h = 1e-3;
    let mut outputs = [0.0; 8];

    let mut fmu3 = Fmi3Host::<Probe>::initialized(|_| {});
    let mut t = 0.0;
    let mut k = 0u32;
    c.bench_function("fmi3_set4_step_get8", |b| {
        b.iter(|| {
            let x = f64::from(k % 1000) * 1e-3;
            fmu3.set_float64s(&INPUTS, &[x, -x, 0.5 * x, 2.0 * x]);
            let s = fmu3.do_step(black_box(t), h);
            fmu3.get_float64s(&OUTPUTS, &mut outputs);
            t += h;
            k += 1;
            black_box((s, outputs[7]))
        })
    });
    c.bench_function("fmi3_set_float64_4", |b| {
        b.iter(|| fmu3.set_float64s(black_box(&INPUTS), black_box(&[0.1, 0.2, 0.3, 0.4])))
    });
    c.bench_function("fmi3_get_float64_8", |b| {
        b.iter(|| {
            fmu3.get_float64s(black_box(&OUTPUTS), &mut outputs);
            black_box(outputs[0])
        })
    });
    c.bench_function("fmi3_do_step", |b| {
        b.iter(|| {
            let s = fmu3.do_step(black_box(t), h);
            t += h;
            s
        })
    });

    let mut fmu2 = Fmi2Host::<Probe>::initialized(|_| {});
    let mut t = 0.0;
    let mut k = 0u32;
    c.bench_function("fmi2_set4_step_get8", |b| {
        b.iter(|| {
            let x = f64::from(k % 1000) * 1e-3;
            fmu2.set_reals(&INPUTS, &[x, -x, 0.5 * x, 2.0 * x]);
            let s = fmu2.do_step(black_box(t), h);
            fmu2.get_reals(&OUTPUTS, &mut outputs);
            t += h;
            k += 1;
            black_box((s, outputs[7]))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
