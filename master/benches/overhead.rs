//! Master overhead per FMU per macro step: a chain of 1, 10 and 100 trivial mock
//! components (`y = u + 1`, no state), so nearly all the time measured is the master's own
//! work: evaluating links, the `set_real`/`doStep`/`get_real` calls and bookkeeping.
//! Target: ≤ 200 ns per FMU-step at 10 FMUs.
//!
//! Each benchmark iteration is one macro step; the "per FMU-step" figure printed at the end
//! divides by the component count. Runs with and without per-component `doStep` timing
//! (`profile`), since the two clock reads per component are part of the default cost.

use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use exocosim::algorithm::Algorithm;
use exocosim::execution::{Execution, ExecutionConfig};
use exocosim::system::mock::{MockLoader, chain_ssd, write_temp_ssd};
use exocosim::system::{self};

fn execution(n: usize, algorithm: Algorithm, profile: bool) -> (tempfile::TempDir, Execution) {
    let (dir, path) = write_temp_ssd(&chain_ssd(n));
    let sys = system::load(&path, &mut MockLoader::standard()).expect("chain system");
    let cfg = ExecutionConfig {
        step_size: Some(1e-3),
        stop_time: Some(1e9),
        // Stepped by hand for as long as criterion wants: no step limit.
        max_steps: u64::MAX,
        algorithm,
        profile,
        ..ExecutionConfig::default()
    };
    let mut exec = Execution::new(sys, cfg, None, Vec::new()).expect("execution");
    exec.initialize().expect("initialize");
    (dir, exec)
}

fn time_steps(exec: &mut Execution, iters: u64) -> Duration {
    let start = Instant::now();
    for _ in 0..iters {
        exec.step().expect("step");
    }
    start.elapsed()
}

fn overhead(c: &mut Criterion) {
    let mut summary = Vec::new();
    for algorithm in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        for profile in [true, false] {
            let name = format!("{algorithm}{}", if profile { "" } else { "-noprofile" });
            let mut group = c.benchmark_group(format!("macro_step/{name}"));
            group.measurement_time(Duration::from_secs(2));
            group.warm_up_time(Duration::from_millis(500));
            for n in [1usize, 10, 100] {
                group.throughput(Throughput::Elements(n as u64));
                let (_dir, mut exec) = execution(n, algorithm, profile);
                group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
                    b.iter_custom(|iters| time_steps(&mut exec, iters));
                });
                // A direct figure for the report, independent of criterion's statistics:
                // the fastest of 20 batches, since on a shared machine a mean carries the
                // other processes' load and the minimum is what a step costs.
                let steps = (100_000 / n as u64).max(1_000);
                let ns = (0..20)
                    .map(|_| {
                        let t = time_steps(&mut exec, steps);
                        t.as_nanos() as f64 / (steps * n as u64) as f64
                    })
                    .fold(f64::INFINITY, f64::min);
                summary.push((name.clone(), n, ns));
            }
            group.finish();
        }
    }
    println!("\nmaster overhead per FMU-step (ns):");
    for (name, n, ns) in summary {
        println!("  {name:<24} {n:>4} FMUs  {ns:>7.1} ns");
    }
}

criterion_group!(benches, overhead);
criterion_main!(benches);
