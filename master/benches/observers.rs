//! Cost of recording one output row: CSV and zstd-compressed MCAP, for a layout the size of
//! the 3-dof closed loop with every output recorded (20 components × 8 Real outputs).
//!
//! Each iteration records one row; an iteration batch ends with `finish`, so the figure is
//! the throughput of the whole pipeline (copy on the simulation thread, formatting and
//! compression on the writer thread, back-pressure when the writer is the slower one),
//! not just the copy. The budget: ≥ 100× real time at 1 ms output leaves 10 µs per row for
//! the FMUs *and* the observers together.

use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use exocosim::model_description::ValueKind;
use exocosim::observer::{
    CsvObserver, Layout, LoggedVariable, McapCompression, McapObserver, Observer,
};

const COMPONENTS: usize = 20;
const PER_COMPONENT: usize = 8;

fn layout() -> Layout {
    let mut variables = Vec::new();
    for c in 0..COMPONENTS {
        for v in 0..PER_COMPONENT {
            variables.push(LoggedVariable {
                component: c,
                name: format!("output_{v}"),
                kind: ValueKind::Real,
                slot: c * PER_COMPONENT + v,
            });
        }
    }
    Layout {
        components: (0..COMPONENTS).map(|c| format!("component{c}")).collect(),
        variables,
    }
}

/// Smooth signals like a simulation's (a chirp-ish sweep per slot), not random bits.
fn fill(values: &mut [f64], t: f64) {
    for (i, v) in values.iter_mut().enumerate() {
        let f = 0.5 + i as f64 * 0.37;
        *v = (f * t * (1.0 + t)).sin() * (1.0 + i as f64 * 0.1);
    }
}

/// Makes a fresh observer for one timed batch.
type Factory<'a> = Box<dyn Fn() -> Box<dyn Observer> + 'a>;

fn time_rows(make: &dyn Fn() -> Box<dyn Observer>, rows: u64) -> Duration {
    let layout = layout();
    let mut values = vec![0.0; COMPONENTS * PER_COMPONENT];
    let mut obs = make();
    let start = Instant::now();
    obs.start(&layout).unwrap();
    for i in 0..rows {
        let t = i as f64 * 1e-3;
        fill(&mut values, t);
        obs.record(t, &values).unwrap();
    }
    obs.finish().unwrap();
    start.elapsed()
}

fn observers(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bench.csv");
    let mcap_z = dir.path().join("bench.mcap");
    let mcap_raw = dir.path().join("bench-raw.mcap");
    let mcap_lz4 = dir.path().join("bench-lz4.mcap");
    let cases: Vec<(&str, Factory)> = vec![
        ("csv", Box::new(|| Box::new(CsvObserver::new(&csv)))),
        (
            "mcap-zstd",
            Box::new(|| Box::new(McapObserver::new(&mcap_z))),
        ),
        (
            "mcap-lz4",
            Box::new(|| {
                Box::new(McapObserver::new(&mcap_lz4).with_compression(McapCompression::Lz4))
            }),
        ),
        (
            "mcap-uncompressed",
            Box::new(|| {
                Box::new(McapObserver::new(&mcap_raw).with_compression(McapCompression::None))
            }),
        ),
    ];
    let mut group = c.benchmark_group("record_row_160_variables");
    group.throughput(Throughput::Elements(1));
    group.measurement_time(Duration::from_secs(4));
    group.sample_size(10);
    for (name, make) in &cases {
        group.bench_function(*name, |b| {
            b.iter_custom(|iters| time_rows(make.as_ref(), iters))
        });
    }
    group.finish();
    // Direct figures for the report: 120 000 rows (120 s at 1 ms), time and file size,
    // after the cost of making the rows themselves (subtract it from the figures below).
    let mut values = vec![0.0; COMPONENTS * PER_COMPONENT];
    let start = Instant::now();
    for i in 0..120_000 {
        fill(&mut values, i as f64 * 1e-3);
        std::hint::black_box(&values);
    }
    println!(
        "{:>18}: {:.2} µs/row",
        "making the rows",
        start.elapsed().as_secs_f64() * 1e6 / 120_000.0
    );
    // EXOCOSIM_BENCH_ONLY=mcap-zstd (say) runs only the direct figures of matching cases,
    // for profiling one writer.
    let only = std::env::var("EXOCOSIM_BENCH_ONLY").unwrap_or_default();
    for (name, make) in cases.iter().filter(|(n, _)| n.contains(only.as_str())) {
        let rows = 120_000;
        let cpu0 = process_cpu();
        let t = time_rows(make.as_ref(), rows);
        let cpu = process_cpu() - cpu0;
        let path = match *name {
            "csv" => &csv,
            "mcap-zstd" => &mcap_z,
            "mcap-lz4" => &mcap_lz4,
            _ => &mcap_raw,
        };
        let size = std::fs::metadata(path).unwrap().len();
        println!(
            "{name:>18}: {:.2} µs/row wall, {:.2} µs/row CPU (all threads) over {rows} rows of {} values, {:.1} MB",
            t.as_secs_f64() * 1e6 / rows as f64,
            cpu * 1e6 / rows as f64,
            COMPONENTS * PER_COMPONENT,
            size as f64 / 1e6
        );
    }
}

/// CPU seconds of this process so far, all threads (Linux `/proc/self/stat`; 0 elsewhere).
/// On a loaded machine wall time includes waiting for a core; CPU time does not.
fn process_cpu() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the parenthesised command name: utime and stime are the 12th and 13th.
    let after = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(11) + ticks(12)) / 100.0
}

criterion_group!(benches, observers);
criterion_main!(benches);
