//! Cost of recording one output row: CSV, MCAP (zstd, lz4, uncompressed) and CSV + MCAP
//! together, for a layout like the 3-dof closed loop's with every output recorded
//! (17 components, 182 values: most change every row, some are held, some constant, a few
//! are integers and flags).
//!
//! Each figure is the throughput of the whole pipeline (the copy on the simulation thread,
//! formatting and compression on the writer threads, back-pressure when a writer is the
//! slower one, `finish`), not just the copy. The budget: ≥ 100× real time at 1 ms output on
//! one core leaves 10 µs per row for the FMUs *and* the writers together, so the figure
//! that counts is the CPU time of all threads per row; run the bench on one core to see the
//! wall time equal it:
//!
//! ```sh
//! taskset -c 0 cargo bench -p exocosim --bench observers
//! EXOCOSIM_BENCH_CSV=run.csv taskset -c 0 cargo bench -p exocosim --bench observers -- direct
//! ```
//!
//! `EXOCOSIM_BENCH_CSV` replays the rows of a result CSV (say of `exocosim run
//! systems/exo-3dof-viscous-elastic.ssd -o run.csv`) instead of the synthetic rows, so the
//! compression ratio is the real one. The direct figures (after the criterion group, or
//! alone with the filter `direct`) are the best of five interleaved rounds, with the cost
//! of producing the rows subtracted; `EXOCOSIM_BENCH_ONLY=<part of a case name>` runs only
//! the matching cases (for profiling one writer).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use exocosim::model_description::ValueKind;
use exocosim::observer::{
    CsvObserver, Layout, LoggedVariable, McapCompression, McapObserver, Observer,
};

/// The rows fed to the observers: a layout and a way to produce row `i`.
struct Rows {
    layout: Layout,
    source: Source,
    label: String,
}

enum Source {
    /// Rows of a result CSV, `time` first, replayed in a loop.
    Recorded { width: usize, values: Vec<f64> },
    /// Signals like a simulation's; see [`Rows::synthetic`].
    Synthetic(Synthetic),
}

/// 17 components: 128 smooth signals that change every row (each a sinusoid advanced by a
/// rotation, so every mantissa bit moves as in a simulation's outputs), 26 held values that
/// change every 50–300 rows (some integers and flags), 28 constants.
struct Synthetic {
    /// Per smooth signal: `(cos, sin)` of its phase, the rotation per row, amplitude, offset.
    waves: Vec<([f64; 2], [f64; 2], f64, f64)>,
    /// Per held value: its slot, period in rows, and whether it is an integer.
    held: Vec<(usize, u64, bool)>,
    values: Vec<f64>,
}

const SMOOTH: usize = 128;
const HELD: usize = 26;
const CONSTANT: usize = 28;
const COMPONENTS: usize = 17;

impl Rows {
    fn synthetic() -> Rows {
        let n = SMOOTH + HELD + CONSTANT;
        let mut variables = Vec::new();
        let mut waves = Vec::new();
        let mut held = Vec::new();
        let mut values = vec![0.0; n];
        for (slot, value) in values.iter_mut().enumerate() {
            let (kind, name) = if slot < SMOOTH {
                let f = 0.05 + slot as f64 * 0.173;
                let w = 2.0 * std::f64::consts::PI * f * 1e-3;
                let amp = 10f64.powi((slot % 7) as i32 - 3);
                waves.push(([1.0, 0.0], [w.cos(), w.sin()], amp, amp * 0.3));
                (ValueKind::Real, format!("signal_{slot}"))
            } else if slot < SMOOTH + HELD {
                let k = slot - SMOOTH;
                let integer = k.is_multiple_of(3);
                held.push((slot, 50 + (k as u64 * 37) % 250, integer));
                let kind = match k % 6 {
                    0 => ValueKind::Integer,
                    3 => ValueKind::Boolean,
                    _ => ValueKind::Real,
                };
                (kind, format!("held_{k}"))
            } else {
                *value = 1.0 / (slot as f64 + 0.5);
                (ValueKind::Real, format!("constant_{slot}"))
            };
            variables.push(LoggedVariable {
                component: slot % COMPONENTS,
                name,
                kind,
                slot,
            });
        }
        let label = format!(
            "synthetic rows: {n} values ({SMOOTH} change every row, {HELD} held, {CONSTANT} constant)"
        );
        Rows {
            layout: Layout {
                components: (0..COMPONENTS).map(|c| format!("component{c}")).collect(),
                variables,
            },
            source: Source::Synthetic(Synthetic {
                waves,
                held,
                values,
            }),
            label,
        }
    }

    /// The rows of a result CSV (header `time,component.variable,…`); columns whose every
    /// value is a whole number are recorded as integers.
    fn recorded(path: &Path) -> Rows {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("EXOCOSIM_BENCH_CSV={}: {e}", path.display()));
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
        let width = header.len();
        let mut values = Vec::new();
        let mut whole = vec![true; width];
        for line in lines {
            for (j, cell) in line.split(',').enumerate() {
                whole[j] &= !cell.contains(['.', 'e', 'n', 'i']);
                values.push(cell.parse::<f64>().expect("a number"));
            }
        }
        let mut components: Vec<String> = Vec::new();
        let mut variables = Vec::new();
        for (j, name) in header.iter().enumerate().skip(1) {
            let (comp, var) = name.rsplit_once('.').unwrap_or(("system", name));
            let component = match components.iter().position(|c| c == comp) {
                Some(c) => c,
                None => {
                    components.push(comp.to_owned());
                    components.len() - 1
                }
            };
            variables.push(LoggedVariable {
                component,
                name: var.to_owned(),
                kind: if whole[j] {
                    ValueKind::Integer
                } else {
                    ValueKind::Real
                },
                slot: j - 1,
            });
        }
        let label = format!(
            "rows of {}: {} rows of {} values",
            path.display(),
            values.len() / width,
            width - 1
        );
        Rows {
            layout: Layout {
                components,
                variables,
            },
            source: Source::Recorded { width, values },
            label,
        }
    }

    /// Row `i`: its time and the value store.
    fn row(&mut self, i: u64) -> (f64, &[f64]) {
        match &mut self.source {
            Source::Recorded { width, values } => {
                let rows = values.len() / *width;
                let at = (i as usize % rows) * *width;
                (i as f64 * 1e-3, &values[at + 1..at + *width])
            }
            Source::Synthetic(s) => {
                for (k, (cs, rot, amp, offset)) in s.waves.iter_mut().enumerate() {
                    let [c, sn] = *cs;
                    *cs = [c * rot[0] - sn * rot[1], sn * rot[0] + c * rot[1]];
                    s.values[k] = *offset + *amp * cs[1];
                }
                for &(slot, period, integer) in &s.held {
                    if i.is_multiple_of(period) {
                        let step = (i / period) as f64;
                        s.values[slot] = if integer {
                            (step * 7.0) % 2.0
                        } else {
                            0.25 * step + 1.0 / period as f64
                        };
                    }
                }
                (i as f64 * 1e-3, &s.values)
            }
        }
    }
}

/// One timed case: a fresh set of observers per run.
struct Case {
    name: &'static str,
    make: Box<dyn Fn() -> Vec<Box<dyn Observer>>>,
    files: Vec<PathBuf>,
}

fn cases(dir: &Path) -> Vec<Case> {
    let path = |name: &str| dir.join(name);
    let mcap = |p: PathBuf, c: McapCompression| {
        Box::new(McapObserver::new(&p).with_compression(c)) as Box<dyn Observer>
    };
    let csv = |p: PathBuf| Box::new(CsvObserver::new(&p)) as Box<dyn Observer>;
    let (c, z, l, n) = (
        path("bench.csv"),
        path("bench-zstd.mcap"),
        path("bench-lz4.mcap"),
        path("bench-raw.mcap"),
    );
    let (both_c, both_m) = (path("both.csv"), path("both.mcap"));
    vec![
        Case {
            name: "csv",
            make: Box::new({
                let c = c.clone();
                move || vec![csv(c.clone())]
            }),
            files: vec![c],
        },
        Case {
            name: "mcap (default)",
            make: Box::new({
                let z = z.clone();
                move || vec![Box::new(McapObserver::new(&z)) as Box<dyn Observer>]
            }),
            files: vec![z],
        },
        Case {
            name: "mcap zstd",
            make: Box::new({
                let p = path("bench-zstd-explicit.mcap");
                move || vec![mcap(p.clone(), McapCompression::Zstd)]
            }),
            files: vec![path("bench-zstd-explicit.mcap")],
        },
        Case {
            name: "mcap lz4",
            make: Box::new({
                let l = l.clone();
                move || vec![mcap(l.clone(), McapCompression::Lz4)]
            }),
            files: vec![l],
        },
        Case {
            name: "mcap uncompressed",
            make: Box::new({
                let n = n.clone();
                move || vec![mcap(n.clone(), McapCompression::None)]
            }),
            files: vec![n],
        },
        Case {
            name: "csv + mcap",
            make: Box::new({
                let (c, m) = (both_c.clone(), both_m.clone());
                move || {
                    vec![
                        csv(c.clone()),
                        Box::new(McapObserver::new(&m)) as Box<dyn Observer>,
                    ]
                }
            }),
            files: vec![both_c, both_m],
        },
    ]
}

/// Records `rows` rows through fresh observers; returns (wall, CPU of all threads).
fn time_rows(
    make: &dyn Fn() -> Vec<Box<dyn Observer>>,
    files: &[PathBuf],
    data: &mut Rows,
    rows: u64,
) -> (f64, f64) {
    // Not timed: truncating the last run's file (its pages) is not the writer's cost.
    for f in files {
        let _ = std::fs::remove_file(f);
    }
    let mut obs = make();
    let layout = data.layout.clone();
    let cpu0 = process_cpu();
    let start = Instant::now();
    for o in &mut obs {
        o.start(&layout).unwrap();
    }
    for i in 0..rows {
        let (t, values) = data.row(i);
        for o in &mut obs {
            o.record(t, values).unwrap();
        }
    }
    for o in &mut obs {
        o.finish().unwrap();
    }
    (start.elapsed().as_secs_f64(), process_cpu() - cpu0)
}

/// CPU seconds of this process so far, all threads. On a loaded machine wall time
/// includes waiting for a core; CPU time does not.
fn process_cpu() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec for the duration of the call.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_PROCESS_CPUTIME_ID)");
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

fn rows_from_env() -> Rows {
    match std::env::var_os("EXOCOSIM_BENCH_CSV") {
        Some(p) => Rows::recorded(Path::new(&p)),
        None => Rows::synthetic(),
    }
}

fn observers(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let cases = cases(dir.path());
    let mut data = rows_from_env();
    let mut group = c.benchmark_group("record_row_3dof_layout");
    group.throughput(Throughput::Elements(1));
    group.measurement_time(Duration::from_secs(4));
    group.sample_size(10);
    for case in cases
        .iter()
        .filter(|c| ["csv", "mcap (default)", "csv + mcap"].contains(&c.name))
    {
        group.bench_function(case.name, |b| {
            b.iter_custom(|iters| {
                Duration::from_secs_f64(
                    time_rows(case.make.as_ref(), &case.files, &mut data, iters).0,
                )
            })
        });
    }
    group.finish();
}

/// The figures for a report: per case the best of five interleaved rounds of 30 000 rows
/// (30 s at 1 ms), CPU and wall time per row after the cost of producing the rows, and the
/// file sizes.
fn direct(c: &mut Criterion) {
    // Honour criterion's name filter (`cargo bench … -- direct`, `-- csv`).
    let filter = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .unwrap_or_default();
    if !filter.is_empty() && !"direct".contains(filter.as_str()) {
        let _ = c;
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // EXOCOSIM_BENCH_ONLY=lz4 (say): only the cases whose name contains it, for profiling.
    let only = std::env::var("EXOCOSIM_BENCH_ONLY").unwrap_or_default();
    let cases: Vec<Case> = cases(dir.path())
        .into_iter()
        .filter(|c| c.name.contains(only.as_str()))
        .collect();
    let mut data = rows_from_env();
    const ROWS: u64 = 30_000;
    const ROUNDS: usize = 5;
    let mut making = f64::MAX;
    for _ in 0..ROUNDS {
        let cpu0 = process_cpu();
        for i in 0..ROWS {
            std::hint::black_box(data.row(i));
        }
        making = making.min(process_cpu() - cpu0);
    }
    let mut best = vec![(f64::MAX, f64::MAX); cases.len()];
    for _ in 0..ROUNDS {
        for (case, best) in cases.iter().zip(&mut best) {
            let (wall, cpu) = time_rows(case.make.as_ref(), &case.files, &mut data, ROWS);
            best.0 = best.0.min(wall);
            best.1 = best.1.min(cpu);
        }
    }
    let per_row = |s: f64| (s - making) * 1e6 / ROWS as f64;
    println!("{}", data.label);
    println!(
        "producing the rows: {:.2} µs/row (subtracted below); best of {ROUNDS} rounds of {ROWS} rows",
        making * 1e6 / ROWS as f64
    );
    for (case, (wall, cpu)) in cases.iter().zip(&best) {
        let sizes: Vec<String> = case
            .files
            .iter()
            .map(|f| {
                let n = std::fs::metadata(f).map(|m| m.len()).unwrap_or(0);
                format!("{:.2} MB", n as f64 / 1e6)
            })
            .collect();
        println!(
            "{:>18}: {:5.2} µs/row CPU (all threads), {:5.2} µs/row wall, {}",
            case.name,
            per_row(*cpu),
            per_row(*wall),
            sizes.join(" + ")
        );
    }
}

criterion_group!(benches, observers, direct);
criterion_main!(benches);
