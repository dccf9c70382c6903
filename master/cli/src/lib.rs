//! The `exocosim` command line: mounts the co-simulation master's commands (`run`, `info`,
//! `check`, in [`sim`]), the bench analysis (`analyse …`, from `sea-analysis`) and the
//! inverse kinematics (`anfis …`, `workspace`, from `kinematics`).
//!
//! The libraries stay free of argument parsing, progress bars and signal handling: they
//! are here, so the `exocosim` library builds without clap, indicatif, plotters or any
//! system library.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use exocosim::system::{FmuLoader, ModelLoader};

pub mod figures;
pub mod kinematics_cmd;
pub mod progress;
pub mod signals;
pub mod sim;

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
    #[command(flatten)]
    Sim(sim::Command),
    /// ANFIS inverse kinematics: train per-joint networks, evaluate them on trajectories.
    #[command(subcommand)]
    Anfis(kinematics_cmd::AnfisCommand),
    /// Sample a chain's workspace: CSV, PLY, a three-view PNG, bounding box and sphere fit.
    Workspace(kinematics_cmd::WorkspaceArgs),
    /// Analyse single-actuator bench runs: frequency response, stiffness regression, figures.
    #[command(subcommand)]
    Analyse(sea_analysis::cli::Command),
    /// Simulate the bench on a CAN transport: EPOS4 drives (CiA 402, SDO server, SYNC-driven
    /// PDOs, heartbeats, EMCY) and AksIM-2 boards, with fault injection
    /// (`exocosim twin --help` lists the options; see hw-gateway/README.md).
    Twin {
        /// Options of the twin, passed on as they are.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
}

/// Parses the process arguments, runs, and turns any error into one line on stderr and
/// exit code 1 (2 for usage errors, from clap; 128 + the signal's number for a run stopped
/// by SIGINT or SIGTERM).
pub fn main_entry() -> ExitCode {
    // The child side of `run --isolate`: its stdout is the protocol pipe, so nothing may be
    // parsed or printed before it takes over.
    if std::env::args().nth(1).as_deref() == Some(exocosim::proxy::HOST_SUBCOMMAND) {
        return exocosim::proxy::host::serve_stdio();
    }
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
            match signals::received() {
                Some(sig) => ExitCode::from(128u8.saturating_add(sig as u8)),
                None => ExitCode::FAILURE,
            }
        }
    }
}

/// Runs one subcommand with the given model loader (tests pass a mock loader).
pub fn execute(command: Command, loader: &mut dyn ModelLoader) -> anyhow::Result<()> {
    match command {
        Command::Sim(c) => sim::execute(c, loader),
        Command::Anfis(c) => kinematics_cmd::run_anfis(&c),
        Command::Analyse(c) => sea_analysis::cli::execute(&c),
        Command::Twin { args } => hw_gateway::twin::parse_args(&args)
            .and_then(hw_gateway::twin::run_twin)
            .map_err(|e| anyhow::anyhow!("twin: {e}")),
        Command::Workspace(a) => kinematics_cmd::run_workspace(&a),
    }
}
