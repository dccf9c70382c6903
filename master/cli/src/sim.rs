//! The co-simulation commands: `run` (simulate an FMU, SSD or SSP), `info` (variables,
//! components, connections) and `check` (validate the wiring). The work is the `exocosim`
//! library's; here are the flags, their mapping onto [`ExecutionConfig`] and the printing.

use std::fmt;
use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Args, Subcommand, ValueEnum};

use exocosim::algorithm::Algorithm;
use exocosim::execution::{DEFAULT_MAX_STEPS, Execution, ExecutionConfig};
use exocosim::inspect;
use exocosim::observer::{Overwrite, ResultFiles, ViewSpec};
use exocosim::scenario::{InputTable, Interpolation, Scenario};
use exocosim::system::ModelLoader;

use crate::{progress, signals};

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate an FMU, SSD or SSP.
    Run(Box<RunArgs>),
    /// Show variables (with units and causality), components and connections.
    Info(InfoArgs),
    /// Validate a system's wiring without running it.
    Check(CheckArgs),
    /// Write an `.ssp` archive: the SSD as `SystemStructure.ssd`, its FMUs and `.ssv` files
    /// under `resources/`, `source` attributes rewritten to point there.
    Pack(PackArgs),
    /// Rewrite an MCAP file cut short (a killed run) into a complete one: every message up
    /// to the first unreadable record, then the summary and footer.
    Recover(RecoverArgs),
}

#[derive(Debug, Args)]
pub struct PackArgs {
    /// The system description (`.ssd`).
    pub ssd: PathBuf,
    /// The archive to write (`.ssp`).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Replace an existing archive.
    #[arg(long)]
    pub force: bool,
}

#[derive(Debug, Args)]
pub struct RecoverArgs {
    /// The truncated `.mcap` file (rewritten in place unless `--output` is given).
    pub file: PathBuf,
    /// Write the recovered file here instead.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// `--algorithm`: the library's [`Algorithm`] as a flag value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AlgorithmArg {
    /// Sequential, in dependency order; each component sees the freshest outputs.
    GaussSeidel,
    /// All components step in parallel on the previous macro step's outputs.
    Jacobi,
}

impl From<AlgorithmArg> for Algorithm {
    fn from(a: AlgorithmArg) -> Algorithm {
        match a {
            AlgorithmArg::GaussSeidel => Algorithm::GaussSeidel,
            AlgorithmArg::Jacobi => Algorithm::Jacobi,
        }
    }
}

impl fmt::Display for AlgorithmArg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Algorithm::from(*self).fmt(f)
    }
}

/// `--input-interpolation`: the library's [`Interpolation`] as a flag value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum InterpolationArg {
    /// Straight line between neighbouring rows.
    Linear,
    /// Zero-order hold: the value of the last row at or before `t`.
    Hold,
}

impl From<InterpolationArg> for Interpolation {
    fn from(i: InterpolationArg) -> Interpolation {
        match i {
            InterpolationArg::Linear => Interpolation::Linear,
            InterpolationArg::Hold => Interpolation::Hold,
        }
    }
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
    /// Co-simulation algorithm. Gauss–Seidel is the default because Jacobi's one-step
    /// delay on both sides of the stiff SEA springs makes the SEA systems unstable at
    /// 1 ms (they diverge after about 20 s; Jacobi needs 0.5 ms or less there).
    #[arg(long, value_enum, default_value_t = AlgorithmArg::GaussSeidel)]
    pub algorithm: AlgorithmArg,
    /// Result file, `.csv` or `.mcap` (repeatable). Written as `<name>.partial.<ext>` and
    /// renamed when the run succeeds: an existing file is replaced only by a successful
    /// run; a failed or killed run leaves it alone and keeps its results in the partial file.
    #[arg(short, long = "output")]
    pub outputs: Vec<PathBuf>,
    /// Run every FMU in a child process (`exocosim fmu-host`): a crash or hang inside an FMU
    /// becomes an error naming the component, the FMI call and the signal, and the results
    /// up to the last completed step are kept. Costs about 3.5 µs per FMI call.
    #[arg(long)]
    pub isolate: bool,
    /// Run this component in a child process (repeatable; hierarchical names as in `info`).
    /// An SSD can ask for it too: `<exocosim isolate="true"/>` in an `org.exocosim` annotation.
    #[arg(long = "isolate-component", value_name = "NAME")]
    pub isolate_components: Vec<String>,
    /// Longest time in seconds one FMI call of an isolated FMU may take; the host process is
    /// then killed and the run stops with an error (implies `--isolate` when no component
    /// is named).
    #[arg(long, value_name = "SECONDS")]
    pub call_timeout: Option<f64>,
    /// Refuse to start when a result file already exists.
    #[arg(long)]
    pub no_overwrite: bool,
    /// Foxglove view for the MCAP outputs: link frames, arm bodies, joint states and
    /// controller signals from recorded variables (TOML, YAML or JSON; see
    /// `exocosim::observer::foxglove`).
    #[arg(long, value_name = "SPEC")]
    pub view: Option<PathBuf>,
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
    #[arg(long, value_enum, default_value_t = InterpolationArg::Linear)]
    pub input_interpolation: InterpolationArg,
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
    /// Refuse runs of more macro steps than this (a mistyped step size or stop time would
    /// otherwise run for days).
    #[arg(long, default_value_t = DEFAULT_MAX_STEPS, value_name = "N")]
    pub max_steps: u64,
    /// Do not print the run's step count and summary.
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
    #[arg(long, value_enum, default_value_t = AlgorithmArg::GaussSeidel)]
    pub algorithm: AlgorithmArg,
}

/// Runs one co-simulation command with the given model loader.
pub fn execute(command: Command, loader: &mut dyn ModelLoader) -> anyhow::Result<()> {
    match command {
        Command::Run(a) => run(*a, loader),
        Command::Pack(a) => {
            let report = exocosim::ssp::pack::pack(&a.ssd, &a.output, a.force)?;
            for (entry, source) in &report.entries {
                println!("{entry}  <-  {}", source.display());
            }
            println!(
                "wrote {} ({} entries)",
                a.output.display(),
                report.entries.len()
            );
            Ok(())
        }
        Command::Recover(a) => {
            let output = a.output.as_deref().unwrap_or(&a.file);
            let report = exocosim::observer::recover(&a.file, output)?;
            println!("{}: recovered {report}", output.display());
            Ok(())
        }
        Command::Info(a) => {
            let text = inspect::info(&a.system, loader)?;
            print!("{text}");
            Ok(())
        }
        Command::Check(a) => {
            let report = inspect::check(&a.system, a.algorithm.into(), loader);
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

/// `--isolate`, `--isolate-component` and `--call-timeout` as the library's policy.
fn isolation(a: &RunArgs) -> anyhow::Result<exocosim::proxy::IsolationPolicy> {
    let call_timeout = match a.call_timeout {
        Some(t) if !(t.is_finite() && t > 0.0) => {
            bail!("--call-timeout {t} is not a positive number of seconds")
        }
        Some(t) => Some(std::time::Duration::from_secs_f64(t)),
        None => None,
    };
    Ok(exocosim::proxy::IsolationPolicy {
        all: a.isolate || (call_timeout.is_some() && a.isolate_components.is_empty()),
        components: a.isolate_components.iter().cloned().collect(),
        call_timeout,
        host: None,
    })
}

fn run(a: RunArgs, loader: &mut dyn ModelLoader) -> anyhow::Result<()> {
    // Every output is checked (and its partial file created) before anything runs.
    let view = a
        .view
        .as_deref()
        .map(ViewSpec::load)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    let mut read: Vec<&std::path::Path> = vec![a.system.as_path()];
    read.extend(a.scenario.as_deref());
    read.extend(a.view.as_deref());
    read.extend(a.inputs.iter().map(PathBuf::as_path));
    let overwrite = if a.no_overwrite {
        Overwrite::Refuse
    } else {
        Overwrite::Replace
    };
    let mut results = ResultFiles::prepare(&a.outputs, &read, overwrite, view.as_ref())?;
    let mut system = exocosim::proxy::load_system_with(&a.system, isolation(&a)?, loader)?;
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
        algorithm: a.algorithm.into(),
        output_interval: a.output_interval,
        real_time: a.real_time,
        step_rejection: a.step_rejection,
        max_retries: a.max_retries,
        init_tolerance: a.init_tolerance,
        init_max_iterations: a.init_max_iterations.max(1),
        log_inputs: a.log_inputs,
        fmu_logging: a.fmu_logging,
        profile: !a.no_profile,
        interpolation: a.input_interpolation.into(),
        max_steps: a.max_steps,
    };
    let mut exec = Execution::new(system, config, scenario.as_ref(), inputs)?;
    for w in &exec.warnings {
        tracing::warn!("{w}");
    }
    let mut refs = results.observers();
    if !a.quiet {
        eprintln!(
            "running {} macro steps of {} s from {} s to {} s ({})",
            exec.total_steps(),
            exec.step_size(),
            exec.time(),
            exec.stop_time(),
            a.algorithm
        );
    }
    exec.set_stop_flag(signals::stop_flag()?);
    let _bar = if std::io::stderr().is_terminal() {
        let (callback, bar) = progress::bar();
        exec.on_progress(callback);
        Some(bar)
    } else {
        None
    };
    let outcome = exec.run(&mut refs);
    drop(refs);
    let summary = match outcome {
        Ok(summary) => {
            results.commit()?;
            summary
        }
        Err(e) => {
            for k in results.abandon() {
                eprintln!(
                    "exocosim: the results so far are in {} ({} is unchanged)",
                    k.partial.display(),
                    k.target.display()
                );
            }
            return Err(e.into());
        }
    };
    if !a.quiet {
        eprintln!("{summary}");
    }
    Ok(())
}
