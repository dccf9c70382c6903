//! The `exocosim` command line: `run`, `info`, `check`.
//!
//! [`Command`] is a plain clap `Subcommand` enum so that a larger binary can mount it next
//! to its own groups (`exocosim anfis …`, `exocosim analyse …`) with
//! `#[command(flatten)] Sim(exocosim::cli::Command)` and call [`execute`].

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::{Args, Parser, Subcommand};

use crate::algorithm::Algorithm;
use crate::execution::{Execution, ExecutionConfig};
use crate::model_description::{Causality, StartValue, Variability};
use crate::observer::{self, Observer};
use crate::scenario::{InputTable, Interpolation, Scenario};
use crate::ssp;
use crate::system::{self, FmuLoader, ModelLoader, System, SystemError, kind_name};

#[derive(Debug, Parser)]
#[command(
    name = "exocosim",
    version,
    about = "FMI co-simulation master for SSP systems"
)]
pub struct Cli {
    /// More log output (repeat for debug).
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate an FMU, SSD or SSP.
    Run(RunArgs),
    /// Show variables (with units and causality), components and connections.
    Info(InfoArgs),
    /// Validate a system's wiring without running it.
    Check(CheckArgs),
    /// ANFIS inverse kinematics: train per-joint networks, evaluate them on trajectories.
    #[command(subcommand)]
    Anfis(kinematics::cli::AnfisCommand),
    /// Sample a chain's workspace: CSV, PLY, a three-view PNG, bounding box and sphere fit.
    Workspace(kinematics::cli::WorkspaceArgs),
    /// Analyse single-actuator bench runs: frequency response, stiffness regression, figures.
    #[command(subcommand)]
    Analyse(sea_analysis::cli::Command),
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// An `.fmu`, `.ssd` or `.ssp` file.
    pub system: PathBuf,
    /// Start time in seconds (default: the SSD's or FMU's default experiment, else 0).
    #[arg(long)]
    pub start_time: Option<f64>,
    /// Stop time in seconds (default: the SSD's or FMU's default experiment, else start + 1).
    #[arg(long)]
    pub stop_time: Option<f64>,
    /// Macro step size h in seconds (default: the smallest FMU default step size, else
    /// (stop − start)/1000).
    #[arg(long)]
    pub step_size: Option<f64>,
    /// `component.variable=value`, applied before initialization (repeatable).
    #[arg(long = "start-value", value_name = "COMP.VAR=VALUE")]
    pub start_values: Vec<String>,
    /// Co-simulation algorithm.
    #[arg(long, value_enum, default_value_t = Algorithm::GaussSeidel)]
    pub algorithm: Algorithm,
    /// Result file, `.csv` or `.mcap` (repeatable).
    #[arg(short, long = "output")]
    pub outputs: Vec<PathBuf>,
    /// Record every this many seconds (a multiple of the step size).
    #[arg(long)]
    pub output_interval: Option<f64>,
    /// Pace the run against the wall clock; optional real-time factor (default 1).
    #[arg(long, num_args = 0..=1, default_missing_value = "1.0", value_name = "FACTOR")]
    pub real_time: Option<f64>,
    /// Timed events (YAML, JSON or TOML; see the scenario module docs).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Input signals: CSV with `time` and `component.variable` columns (repeatable).
    #[arg(long = "input")]
    pub inputs: Vec<PathBuf>,
    /// Interpolation of Real input signals (Integer and Boolean ones are always held).
    #[arg(long, value_enum, default_value_t = Interpolation::Linear)]
    pub input_interpolation: Interpolation,
    /// Retry a macro step that an FMU Discards, restoring all FMU states and halving the
    /// step (needs canGetAndSetFMUstate on every FMU; saves all states every step).
    #[arg(long)]
    pub step_rejection: bool,
    /// Halvings allowed per rejected macro step.
    #[arg(long, default_value_t = 8)]
    pub max_retries: u32,
    /// Relative tolerance of the initialization fixed point.
    #[arg(long, default_value_t = 1e-10)]
    pub init_tolerance: f64,
    /// Iteration cap of the initialization fixed point.
    #[arg(long, default_value_t = 100)]
    pub init_max_iterations: u32,
    /// Also record the connected and driven inputs.
    #[arg(long)]
    pub log_inputs: bool,
    /// Skip timing each doStep (saves two clock reads per FMU step; the summary then shows
    /// no per-component time).
    #[arg(long)]
    pub no_profile: bool,
    /// Turn on FMU logging.
    #[arg(long)]
    pub fmu_logging: bool,
    /// Do not print the run summary.
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    pub system: PathBuf,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    pub system: PathBuf,
    /// Algorithm to check against (algebraic loops are errors only for Gauss–Seidel).
    #[arg(long, value_enum, default_value_t = Algorithm::GaussSeidel)]
    pub algorithm: Algorithm,
}

/// Parses the process arguments, runs, and turns any error into one line on stderr and
/// exit code 1 (2 for usage errors, from clap).
pub fn main_entry() -> ExitCode {
    let cli = Cli::parse();
    let level = match cli.verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(level));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .without_time()
        .try_init();
    match execute(cli.command, &mut FmuLoader) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("exocosim: error: {msg}");
            ExitCode::FAILURE
        }
    }
}

/// Runs one subcommand with the given model loader (tests pass a mock loader).
pub fn execute(command: Command, loader: &mut dyn ModelLoader) -> anyhow::Result<()> {
    match command {
        Command::Run(a) => run(a, loader),
        Command::Info(a) => {
            let text = info(&a.system, loader)?;
            print!("{text}");
            Ok(())
        }
        Command::Anfis(c) => kinematics::cli::run_anfis(&c),
        Command::Analyse(c) => sea_analysis::cli::execute(&c),
        Command::Workspace(a) => {
            let report = kinematics::cli::run_workspace(&a)?;
            println!("{}", serde_json::to_string_pretty(&report)?);
            Ok(())
        }
        Command::Check(a) => {
            let report = check(&a.system, a.algorithm, loader);
            for w in &report.warnings {
                eprintln!("warning: {w}");
            }
            for e in &report.errors {
                eprintln!("error: {e}");
            }
            if report.errors.is_empty() {
                println!("{}", report.summary);
                Ok(())
            } else {
                bail!(
                    "{} is invalid: {} error(s), first: {}",
                    a.system.display(),
                    report.errors.len(),
                    report.errors[0]
                )
            }
        }
    }
}

fn run(a: RunArgs, loader: &mut dyn ModelLoader) -> anyhow::Result<()> {
    let mut system = system::load(&a.system, loader)?;
    for sv in &a.start_values {
        let (path, value) = sv
            .split_once('=')
            .with_context(|| format!("--start-value '{sv}': expected component.variable=value"))?;
        system
            .bind(path.trim(), value, "--start-value")
            .map_err(|e| anyhow::anyhow!("--start-value '{sv}': {e}"))?;
    }
    let scenario = a.scenario.as_deref().map(Scenario::load).transpose()?;
    let inputs = a
        .inputs
        .iter()
        .map(|p| InputTable::load(p))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(f) = a.real_time
        && !(f > 0.0 && f.is_finite())
    {
        bail!("--real-time factor {f} is not positive");
    }
    let config = ExecutionConfig {
        start_time: a.start_time,
        stop_time: a.stop_time,
        step_size: a.step_size,
        algorithm: a.algorithm,
        output_interval: a.output_interval,
        real_time: a.real_time,
        step_rejection: a.step_rejection,
        max_retries: a.max_retries,
        init_tolerance: a.init_tolerance,
        init_max_iterations: a.init_max_iterations.max(1),
        log_inputs: a.log_inputs,
        fmu_logging: a.fmu_logging,
        profile: !a.no_profile,
        interpolation: a.input_interpolation,
        progress: std::io::stderr().is_terminal(),
    };
    let mut exec = Execution::new(system, config, scenario.as_ref(), inputs)?;
    for w in &exec.warnings {
        tracing::warn!("{w}");
    }
    let mut observers: Vec<Box<dyn Observer>> = a
        .outputs
        .iter()
        .map(|p| observer::for_path(p))
        .collect::<Result<_, _>>()?;
    let mut refs: Vec<&mut dyn Observer> = observers
        .iter_mut()
        .map(|o| o.as_mut() as &mut dyn Observer)
        .collect();
    let summary = exec.run(&mut refs)?;
    if !a.quiet {
        eprintln!("{summary}");
    }
    Ok(())
}

/// Result of `exocosim check`.
#[derive(Debug, Default)]
pub struct CheckReport {
    pub errors: Vec<String>,
    pub warnings: Vec<String>,
    pub summary: String,
}

/// Validates a system: SSD structure, FMU variables, units, algebraic loops.
pub fn check(path: &Path, algorithm: Algorithm, loader: &mut dyn ModelLoader) -> CheckReport {
    let mut report = CheckReport::default();
    let spec = match ssp::load(path) {
        Ok(s) => s,
        Err(e) => {
            report.errors.push(e.to_string());
            return report;
        }
    };
    let system = match System::from_spec(spec, loader) {
        Ok(s) => s,
        Err(SystemError::Invalid { errors }) => {
            report.errors = errors;
            return report;
        }
        Err(e) => {
            report.errors = e.messages();
            return report;
        }
    };
    report.warnings = system.warnings.clone();
    for l in crate::algorithm::algebraic_loops(&system) {
        match algorithm {
            Algorithm::GaussSeidel => report.errors.push(l.to_string()),
            Algorithm::Jacobi => report
                .warnings
                .push(format!("{l}; Jacobi breaks it with a one-step delay")),
        }
    }
    let order = crate::algorithm::gauss_seidel_order(&system);
    report.summary = format!(
        "{}: ok, {} components, {} connections; Gauss-Seidel order: {}",
        path.display(),
        system.components.len(),
        system.connections.len(),
        order
            .iter()
            .map(|&c| system.components[c].name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    report
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
        Causality::StructuralParameter => "structuralParameter",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn start_text(s: &Option<StartValue>) -> String {
    match s {
        None => String::new(),
        Some(StartValue::Real(x)) => format!("{x}"),
        Some(StartValue::Integer(i)) => format!("{i}"),
        Some(StartValue::Boolean(b)) => format!("{b}"),
        Some(StartValue::String(s)) => format!("{s:?}"),
    }
}

/// The text of `exocosim info`.
pub fn info(path: &Path, loader: &mut dyn ModelLoader) -> anyhow::Result<String> {
    use std::fmt::Write;
    let system = system::load(path, loader)?;
    let mut out = String::new();
    writeln!(out, "system {} ({})", system.name, path.display())?;
    if system.start_time.is_some() || system.stop_time.is_some() {
        writeln!(
            out,
            "default experiment: start {} stop {}",
            system
                .start_time
                .map(|t| t.to_string())
                .unwrap_or_else(|| "-".into()),
            system
                .stop_time
                .map(|t| t.to_string())
                .unwrap_or_else(|| "-".into())
        )?;
    }
    for c in &system.components {
        let md = c.model_description();
        writeln!(out)?;
        writeln!(
            out,
            "component {} = {} ({:?}, model '{}'{}{})",
            c.name,
            c.source
                .file_name()
                .map(|f| f.to_string_lossy())
                .unwrap_or_default(),
            md.fmi_version,
            md.model_name,
            if c.step_multiple > 1 {
                format!(", step multiple {}", c.step_multiple)
            } else {
                String::new()
            },
            md.default_experiment
                .as_ref()
                .and_then(|d| d.step_size)
                .map(|h| format!(", default step {h}"))
                .unwrap_or_default()
        )?;
        writeln!(
            out,
            "  {:<28} {:<12} {:<11} {:<8} {:<8} start",
            "variable", "causality", "variability", "type", "unit"
        )?;
        for v in &md.variables {
            if matches!(v.causality, Causality::Local) {
                continue;
            }
            writeln!(
                out,
                "  {:<28} {:<12} {:<11} {:<8} {:<8} {}",
                v.name,
                causality(v.causality),
                variability(v.variability),
                kind_name(v.declared_type.kind()),
                v.unit.as_deref().unwrap_or(""),
                start_text(&v.start)
            )?;
        }
        for b in &c.bindings {
            writeln!(
                out,
                "  bound: {} = {} ({})",
                md.variables[b.variable].name,
                start_text(&Some(b.value.clone())),
                b.origin
            )?;
        }
    }
    if !system.connections.is_empty() {
        writeln!(out)?;
        writeln!(out, "connections:")?;
        for c in &system.connections {
            let t = if c.transform.is_identity() {
                String::new()
            } else {
                format!("  (y = {} x + {})", c.transform.factor, c.transform.offset)
            };
            writeln!(
                out,
                "  {} -> {}{t}",
                system.describe(c.from),
                system.describe(c.to)
            )?;
        }
    }
    for w in &system.warnings {
        writeln!(out, "warning: {w}")?;
    }
    Ok(out)
}
