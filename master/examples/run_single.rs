//! Run one FMU alone with a fixed communication step and print an fmpy-style CSV
//! (`"time"` first, then one column per variable) to stdout. Used by
//! `tests/python/test_import_vs_fmpy.py` to compare the import layer with fmpy.
//!
//! ```text
//! cargo run -p exocosim --example run_single -- --build-test-fmus [DIR]
//!     compile tests/c-fmus into DIR/{fmi2,fmi3}/<Name>.fmu (default DIR: target/test-fmus)
//! cargo run -p exocosim --example run_single -- FMU --step H --stop T
//!         [--start T0] [--set NAME=VALUE]... [--vars a,b,c]
//!     without --vars: every Real/Integer/Boolean output, in modelDescription order
//! ```
//!
//! The time grid is fmpy's: t_k = start + k·step, doStep(t_k, t_{k+1} − t_k); rows at t_0
//! (after initialization) and after every step. Booleans print as 0/1.

#[path = "../tests/import_support/mod.rs"]
mod import_support;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, bail};
use exocosim::import::Fmu;
use exocosim::instance::StepOutcome;
use exocosim::model_description::{Causality, ValueKind};

struct Args {
    fmu: PathBuf,
    start: f64,
    stop: f64,
    step: f64,
    sets: Vec<(String, String)>,
    vars: Option<Vec<String>>,
}

fn parse_args(mut it: impl Iterator<Item = String>) -> anyhow::Result<Args> {
    let mut fmu = None;
    let (mut start, mut stop, mut step) = (0.0, None, None);
    let mut sets = Vec::new();
    let mut vars = None;
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().with_context(|| format!("{name} needs a value"));
        match a.as_str() {
            "--start" => start = value("--start")?.parse()?,
            "--stop" => stop = Some(value("--stop")?.parse::<f64>()?),
            "--step" => step = Some(value("--step")?.parse::<f64>()?),
            "--set" => {
                let s = value("--set")?;
                let (n, v) = s.split_once('=').context("--set takes NAME=VALUE")?;
                sets.push((n.to_string(), v.to_string()));
            }
            "--vars" => vars = Some(value("--vars")?.split(',').map(str::to_string).collect()),
            _ if a.starts_with("--") => bail!("unknown option {a}"),
            _ => fmu = Some(PathBuf::from(a)),
        }
    }
    Ok(Args {
        fmu: fmu.context("no FMU given")?,
        start,
        stop: stop.context("--stop is required")?,
        step: step.context("--step is required")?,
        sets,
        vars,
    })
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .init();
    let mut argv = std::env::args().skip(1).peekable();
    if argv.peek().map(String::as_str) == Some("--build-test-fmus") {
        argv.next();
        let dir = argv
            .next()
            .map_or_else(|| PathBuf::from("target/test-fmus"), PathBuf::from);
        let built = import_support::build_all(&dir).map_err(anyhow::Error::msg)?;
        for p in built {
            println!("{}", p.display());
        }
        return Ok(());
    }
    let args = parse_args(argv)?;
    run(&args)
}

fn run(args: &Args) -> anyhow::Result<()> {
    let fmu = Arc::new(Fmu::load(Path::new(&args.fmu))?);
    let md = fmu.model_description().clone();
    let columns: Vec<_> = match &args.vars {
        Some(names) => names
            .iter()
            .map(|n| {
                md.variable(n)
                    .with_context(|| format!("no variable {n}"))
                    .cloned()
            })
            .collect::<anyhow::Result<_>>()?,
        None => md
            .variables
            .iter()
            .filter(|v| {
                v.causality == Causality::Output
                    && matches!(
                        v.declared_type.kind(),
                        ValueKind::Real | ValueKind::Integer | ValueKind::Boolean
                    )
            })
            .cloned()
            .collect(),
    };
    let mut inst = fmu.instantiate("run_single", false)?;
    for (name, value) in &args.sets {
        let v = md
            .variable(name)
            .with_context(|| format!("no variable {name}"))?;
        let vr = [v.value_reference];
        match v.declared_type.kind() {
            ValueKind::Real => inst.set_real(&vr, &[value.parse()?])?,
            ValueKind::Integer => inst.set_integer(&vr, &[value.parse()?])?,
            ValueKind::Boolean => {
                inst.set_boolean(&vr, &[matches!(value.as_str(), "1" | "true")])?
            }
            ValueKind::String => inst.set_string(&vr, std::slice::from_ref(value))?,
            ValueKind::Other => bail!("{name}: cannot set a {:?} variable", v.declared_type),
        }
    }
    inst.enter_initialization_mode(args.start, Some(args.stop), None)?;
    inst.exit_initialization_mode()?;

    let header: Vec<String> = std::iter::once("\"time\"".to_string())
        .chain(columns.iter().map(|v| format!("\"{}\"", v.name)))
        .collect();
    println!("{}", header.join(","));
    let row = |t: f64, inst: &mut dyn exocosim::instance::CoSimInstance| -> anyhow::Result<()> {
        let mut cells = vec![format!("{t}")];
        for v in &columns {
            let vr = [v.value_reference];
            cells.push(match v.declared_type.kind() {
                ValueKind::Real => {
                    let mut x = [0.0];
                    inst.get_real(&vr, &mut x)?;
                    format!("{}", x[0])
                }
                ValueKind::Integer => {
                    let mut x = [0i64];
                    inst.get_integer(&vr, &mut x)?;
                    format!("{}", x[0])
                }
                ValueKind::Boolean => {
                    let mut x = [false];
                    inst.get_boolean(&vr, &mut x)?;
                    (if x[0] { "1" } else { "0" }).to_string()
                }
                _ => bail!(
                    "{}: only Real/Integer/Boolean columns are supported",
                    v.name
                ),
            });
        }
        println!("{}", cells.join(","));
        Ok(())
    };
    let mut t = args.start;
    row(t, inst.as_mut())?;
    let mut k: u64 = 0;
    while !(t > args.stop || is_close(t, args.stop)) {
        let mut next = args.start + (k + 1) as f64 * args.step;
        if next > args.stop && !is_close(next, args.stop) {
            next = args.stop;
        }
        match inst.do_step(t, next - t)? {
            StepOutcome::Completed => {}
            StepOutcome::Discarded => bail!("the FMU discarded the step at t = {t}"),
            StepOutcome::Terminate => {
                t = next;
                row(t, inst.as_mut())?;
                break;
            }
        }
        k += 1;
        t = next;
        row(t, inst.as_mut())?;
    }
    inst.terminate()?;
    Ok(())
}

/// Python's `math.isclose` with its default relative tolerance (as fmpy uses it).
fn is_close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}
