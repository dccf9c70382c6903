//! Per-call cost of the FMI path outside `doStep`'s physics: the importer's checks
//! (`master/src/import`) plus the export layer's entry points (`fmus/fmu-export`: handle
//! check, panic guard, state machine, value-reference lookup, NaN/range checks of inputs,
//! finiteness checks of outputs), measured on the packaged exocosim FMUs.
//!
//! Each FMU is driven as the master drives it in a run: set every input, `doStep`, get every
//! Real, Integer and Boolean output, with the same value-reference lists every step —
//! through the lists checked once (`CoSimInstance::check_vrs`, the `*_checked` accessors
//! the execution uses) and, for comparison, through the generic accessors that check every
//! call. Both FMI 3.0 and FMI 2.0 builds of each FMU. The figures printed at the end (the
//! fastest of 30 batches of 10 000 calls, robust to other load on the machine) are
//! nanoseconds per call and per value; `doStep` includes the model's own step (the
//! HarmonicDrive and the Spring are closed-form, so nearly all of it is the export layer).
//!
//! Needs the FMUs packaged (`cargo xtask fmus`); `EXOCOSIM_FMU_DIR` picks another
//! `fmus/` directory (e.g. one saved before a change, to compare side by side). Without
//! FMUs the bench says so and measures nothing. A directory `fmi{2,3}/<Model>/` (an
//! unpacked FMU) next to `fmi{2,3}/<Model>.fmu` is preferred, so `perf` can name the FMU's
//! functions.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use exocosim::import::Fmu;
use exocosim::instance::{CheckedVrs, CoSimInstance};
use exocosim::model_description::{Causality, ValueKind};

/// The FMUs measured: closed-form ones (export-layer cost dominates) and one with many
/// outputs of every type.
const MODELS: [&str; 4] = ["HarmonicDrive", "Spring", "Drive", "Admittance"];

fn fmu_dir() -> PathBuf {
    std::env::var_os("EXOCOSIM_FMU_DIR").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmus"),
        PathBuf::from,
    )
}

/// One instance in step mode with its value-reference lists, as the master holds them.
struct Driven {
    inst: Box<dyn CoSimInstance>,
    real_in: Vec<u32>,
    real_in_values: Vec<f64>,
    real_out: Vec<u32>,
    int_out: Vec<u32>,
    bool_out: Vec<u32>,
    /// The same lists, checked once by the instance.
    checked: [CheckedVrs; 4],
    reals: Vec<f64>,
    ints: Vec<i64>,
    bools: Vec<bool>,
    t: f64,
}

const H: f64 = 1e-3;

impl Driven {
    fn new(fmu: &Arc<Fmu>, name: &str) -> Driven {
        let md = fmu.model_description();
        let select = |c: Causality, k: ValueKind| -> Vec<u32> {
            md.variables
                .iter()
                .filter(|v| v.causality == c && v.declared_type.kind() == k)
                .map(|v| v.value_reference)
                .collect()
        };
        let real_in = select(Causality::Input, ValueKind::Real);
        // The inputs' start values: inside their declared ranges.
        let real_in_values = md
            .variables
            .iter()
            .filter(|v| {
                v.causality == Causality::Input && v.declared_type.kind() == ValueKind::Real
            })
            .map(|v| match v.start {
                Some(exocosim::model_description::StartValue::Real(x)) => x,
                _ => 0.0,
            })
            .collect();
        let real_out = select(Causality::Output, ValueKind::Real);
        let int_out = select(Causality::Output, ValueKind::Integer);
        let bool_out = select(Causality::Output, ValueKind::Boolean);
        let mut inst = fmu.instantiate(name, false).expect("instantiate");
        inst.enter_initialization_mode(0.0, None, None)
            .expect("enter initialization mode");
        inst.exit_initialization_mode()
            .expect("exit initialization mode");
        let mut check = |k: ValueKind, vrs: &[u32]| inst.check_vrs(k, vrs).expect("check_vrs");
        let checked = [
            check(ValueKind::Real, &real_in),
            check(ValueKind::Real, &real_out),
            check(ValueKind::Integer, &int_out),
            check(ValueKind::Boolean, &bool_out),
        ];
        Driven {
            checked,
            inst,
            reals: vec![0.0; real_out.len()],
            ints: vec![0; int_out.len()],
            bools: vec![false; bool_out.len()],
            real_in,
            real_in_values,
            real_out,
            int_out,
            bool_out,
            t: 0.0,
        }
    }

    fn set(&mut self) {
        self.inst
            .set_real(&self.real_in, &self.real_in_values)
            .expect("set_real");
    }

    fn set_checked(&mut self) {
        self.inst
            .set_real_checked(&self.checked[0], &self.real_in_values)
            .expect("set_real_checked");
    }

    fn get_real_checked(&mut self) {
        self.inst
            .get_real_checked(&self.checked[1], &mut self.reals)
            .expect("get_real_checked");
    }

    fn get_integer_checked(&mut self) {
        self.inst
            .get_integer_checked(&self.checked[2], &mut self.ints)
            .expect("get_integer_checked");
    }

    fn get_boolean_checked(&mut self) {
        self.inst
            .get_boolean_checked(&self.checked[3], &mut self.bools)
            .expect("get_boolean_checked");
    }

    fn step(&mut self) {
        self.inst.do_step(self.t, H).expect("do_step");
        self.t += H;
    }

    fn get_real(&mut self) {
        self.inst
            .get_real(&self.real_out, &mut self.reals)
            .expect("get_real");
    }

    fn get_integer(&mut self) {
        self.inst
            .get_integer(&self.int_out, &mut self.ints)
            .expect("get_integer");
    }

    fn get_boolean(&mut self) {
        self.inst
            .get_boolean(&self.bool_out, &mut self.bools)
            .expect("get_boolean");
    }
}

type Op = fn(&mut Driven);

fn time(d: &mut Driven, op: Op, iters: u64) -> Duration {
    let start = Instant::now();
    for _ in 0..iters {
        op(d);
    }
    start.elapsed()
}

fn calls(c: &mut Criterion) {
    let dir = fmu_dir();
    let mut summary = Vec::new();
    for (fmi, model) in ["fmi3", "fmi2"]
        .into_iter()
        .flat_map(|v| MODELS.map(|m| (v, m)))
    {
        // An unpacked FMU directory of the same name is used first (lets `perf` resolve
        // the FMU's symbols, which it cannot in a temporary directory removed at exit).
        let unpacked = dir.join(fmi).join(model);
        let path = if unpacked.is_dir() {
            unpacked
        } else {
            dir.join(fmi).join(format!("{model}.fmu"))
        };
        if !path.exists() {
            eprintln!(
                "{} is missing: package the FMUs with `cargo xtask fmus`; skipped",
                path.display()
            );
            continue;
        }
        let fmu = Arc::new(Fmu::load(&path).expect("load FMU"));
        let mut d = Driven::new(&fmu, model);
        let (ni, no) = (d.real_in.len(), d.real_out.len());
        let (nint, nbool) = (d.int_out.len(), d.bool_out.len());
        let ops: [(&str, Op, usize); 9] = [
            ("set_real_checked", Driven::set_checked, ni),
            ("set_real (generic)", Driven::set, ni),
            ("do_step", Driven::step, 1),
            ("get_real_checked", Driven::get_real_checked, no),
            ("get_real (generic)", Driven::get_real, no),
            ("get_integer_checked", Driven::get_integer_checked, nint),
            ("get_integer (generic)", Driven::get_integer, nint),
            ("get_boolean_checked", Driven::get_boolean_checked, nbool),
            ("get_boolean (generic)", Driven::get_boolean, nbool),
        ];
        let mut group = c.benchmark_group(format!("{fmi}/{model}"));
        group.measurement_time(Duration::from_millis(500));
        group.warm_up_time(Duration::from_millis(200));
        for (name, op, n) in ops {
            if n == 0 {
                continue;
            }
            group.bench_function(name, |b| b.iter_custom(|iters| time(&mut d, op, iters)));
            // The fastest of 30 batches: on a shared machine the mean carries everyone
            // else's load, the minimum is what the call costs.
            let iters = 10_000;
            let ns = (0..30)
                .map(|_| time(&mut d, op, iters).as_nanos() as f64 / iters as f64)
                .fold(f64::INFINITY, f64::min);
            summary.push((fmi, model, name, n, ns));
        }
        group.finish();
    }
    println!("\nFMI call cost, importer + export layer (ns):");
    for (fmi, model, name, n, ns) in summary {
        println!(
            "  {fmi} {model:<14} {name:<22} {n:>3} values  {ns:>7.1} ns/call  {:>6.1} ns/value",
            ns / n as f64
        );
    }
}

criterion_group!(benches, calls);
criterion_main!(benches);
