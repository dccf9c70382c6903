//! `exocosim anfis train`, `anfis eval` and `exocosim workspace`: the arguments, the progress
//! bars and the printed tables around the computations of `kinematics::tasks`, so the
//! `kinematics` library builds without clap or indicatif.

use std::path::PathBuf;
use std::str::FromStr;

use anyhow::{Context, bail};
use clap::builder::{PossibleValuesParser, TypedValueParser};
use indicatif::{ProgressBar, ProgressStyle};
use kinematics::anfis::{IkNetworks, MfKind};
use kinematics::pose::InputRepr;
use kinematics::spec::load_chain;
use kinematics::tasks::{self, TrainConfig, Training, WorkspaceSurvey};
use kinematics::trajectory::{Density, IkErrors, JointTrajectory};
use kinematics::workspace::Sampling;

use crate::figures;

/// The `anfis` command group, mounted as `exocosim anfis <train|eval>`.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum AnfisCommand {
    /// Train per-joint ANFIS networks on a chain's workspace.
    Train(TrainArgs),
    /// Evaluate trained networks (and, for 2-dof chains, the analytic and differential IK).
    Eval(EvalArgs),
}

/// Runs one `anfis` subcommand.
pub fn run_anfis(cmd: &AnfisCommand) -> anyhow::Result<()> {
    match cmd {
        AnfisCommand::Train(a) => run_train(a),
        AnfisCommand::Eval(a) => run_eval(a),
    }
}

/// A clap parser for one of the library's named enums: the choices are the library's own
/// name table, so the command line cannot drift from `FromStr`.
fn named<T>(names: &'static [&'static str]) -> impl TypedValueParser<Value = T>
where
    T: FromStr<Err = kinematics::names::UnknownName> + Clone + Send + Sync + 'static,
{
    PossibleValuesParser::new(names).try_map(|s| s.parse::<T>())
}

/// `anfis train`: one network per joint from a workspace grid.
#[derive(Debug, Clone, clap::Args)]
pub struct TrainArgs {
    /// Built-in chain (2dof-bench, 2dof-case, 3dof, …-mdh) or a TOML/JSON chain file.
    #[arg(long, default_value = "3dof")]
    pub chain: String,
    /// Membership functions per input.
    #[arg(long, default_value_t = 2)]
    pub mf: usize,
    /// Training epochs.
    #[arg(long, default_value_t = 350)]
    pub epochs: usize,
    /// Training-set density: `sds` (grid step = widest joint range / 18) or `bds` (/ 36).
    #[arg(long, value_parser = named::<Density>(Density::NAMES), default_value_t = Density::Sds)]
    pub dataset: Density,
    /// `all` or a 1-based joint number.
    #[arg(long, default_value = "all")]
    pub joint: String,
    /// Input representation: `rpy` (x, y, z, roll, pitch, yaw, the thesis's) or `continuous`
    /// (x, y, z and the end-effector y axis, smooth over the whole workspace).
    #[arg(long, value_parser = named::<InputRepr>(InputRepr::NAMES),
          default_value_t = InputRepr::Continuous)]
    pub repr: InputRepr,
    /// Membership-function shape: `bell` (generalised bell, the thesis's) or `gaussian`.
    #[arg(long, value_parser = named::<MfKind>(MfKind::NAMES), default_value_t = MfKind::Bell)]
    pub mf_kind: MfKind,
    /// Random validation configurations for best-epoch selection (0: select on training error).
    #[arg(long, default_value_t = 2000)]
    pub validation: usize,
    /// Leave out training poses whose orientation conditioning (smallest singular value of the
    /// angular Jacobian) is below this; 0 keeps the whole workspace. The 2-dof chains are at 1
    /// everywhere; the default drops the 3-dof chain's band near θ2 = 3° and 173°.
    #[arg(long, default_value_t = 0.2)]
    pub min_conditioning: f64,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output network file (JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Optional JSON file receiving the training summaries.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_joints(spec: &str, dof: usize) -> anyhow::Result<Vec<usize>> {
    if spec == "all" {
        return Ok((0..dof).collect());
    }
    let j: usize = spec
        .parse()
        .with_context(|| format!("--joint must be `all` or 1…{dof}, got `{spec}`"))?;
    if j == 0 || j > dof {
        bail!("--joint {j} out of range 1…{dof}");
    }
    Ok(vec![j - 1])
}

/// A progress bar over one joint's epochs (hidden with `--quiet`).
fn epoch_bar(joint: usize, epochs: usize, quiet: bool) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(epochs as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "joint {prefix} [{bar:30}] {pos}/{len} epochs {elapsed} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_prefix(format!("{}", joint + 1));
    bar
}

/// Runs `anfis train`.
pub fn run_train(args: &TrainArgs) -> anyhow::Result<()> {
    let chain = load_chain(&args.chain)?;
    let joints = parse_joints(&args.joint, chain.dof())?;
    let config = TrainConfig {
        joints,
        mf: args.mf,
        epochs: args.epochs,
        dataset: args.dataset,
        repr: args.repr,
        mf_kind: args.mf_kind,
        validation: args.validation,
        min_conditioning: args.min_conditioning,
        threads: args.threads,
        ..TrainConfig::new(chain)
    };
    let training = Training::new(config)?;
    let (chain, inputs) = (&training.config().chain, InputRepr::INPUTS);
    println!(
        "chain {} ({} dof), {:?} grid step {:.2}°: {} poses, {} inputs ({:?}), Mf = {}, {} rules, {} consequents",
        chain.name,
        chain.dof(),
        args.dataset,
        training.step().to_degrees(),
        training.poses(),
        inputs,
        args.repr,
        args.mf,
        args.mf.pow(inputs as u32),
        args.mf.pow(inputs as u32) * (inputs + 1)
    );
    let mut nets = Vec::new();
    let mut summaries = Vec::new();
    for (k, &j) in training.config().joints.iter().enumerate() {
        let bar = epoch_bar(j, args.epochs, args.quiet);
        let (net, summary) = training.train_joint(k, |r| {
            bar.set_position(r.epoch as u64);
            bar.set_message(format!(
                "rmse {:.3e} rad",
                r.validation_rmse.unwrap_or(r.train_rmse)
            ));
        })?;
        bar.finish_and_clear();
        println!(
            "joint {}: best epoch {} of {}, train RMSE {:.3e} rad, validation RMSE {}, {:.1} s",
            j + 1,
            summary.best_epoch,
            args.epochs,
            summary.train_rmse,
            summary
                .validation_rmse
                .map_or("-".into(), |v| format!("{v:.3e} rad")),
            summary.seconds
        );
        nets.push((j, net));
        summaries.push((j, summary));
    }
    training.networks(nets).save(&args.out)?;
    println!("wrote {}", args.out.display());
    if let Some(path) = &args.summary {
        std::fs::write(path, serde_json::to_string_pretty(&summaries)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// `anfis eval`: errors of trained networks (and, for 2-dof chains, of the analytic and
/// differential solutions) on a test trajectory.
#[derive(Debug, Clone, clap::Args)]
pub struct EvalArgs {
    /// Network file written by `anfis train`.
    #[arg(long)]
    pub network: PathBuf,
    /// `abduction`, `flexion`, `bench`, `case` or a CSV of joint angles (columns q1…qn, rad).
    #[arg(long)]
    pub trajectory: String,
    /// Moving-average window in samples for the filtered comparison (thesis: 900).
    #[arg(long, default_value_t = 900)]
    pub window: usize,
    /// Optional CSV with the true, ANFIS and filtered joint angles per sample.
    #[arg(long)]
    pub out_csv: Option<PathBuf>,
    /// Optional JSON file receiving the error report.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Optional PNG: workspace (grey-blue), target path (red), ANFIS path (green), three views.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Optional PNG of the joint angles over time, one panel per joint: target (red),
    /// ANFIS (green), moving average (blue).
    #[arg(long)]
    pub plot_joints: Option<PathBuf>,
}

fn fmt_errors(label: &str, e: &IkErrors) -> String {
    let j: Vec<String> = e.joint_rmse.iter().map(|v| format!("{v:.2e}")).collect();
    let ratio: Vec<String> = e
        .max_step
        .iter()
        .zip(&e.true_max_step)
        .map(|(a, b)| format!("{:.2}", a / b.max(1e-300)))
        .collect();
    format!(
        "{label:<22} joint RMSE [rad] {:<28} cart RMSE x/y/z [mm] {:.4}/{:.4}/{:.4}  max |Δp| {:.4} mm  max-step ratio {}",
        j.join(" "),
        e.cartesian_rmse[0] * 1e3,
        e.cartesian_rmse[1] * 1e3,
        e.cartesian_rmse[2] * 1e3,
        e.cartesian_max * 1e3,
        ratio.join(" ")
    )
}

/// Runs `anfis eval`: prints the error table and writes the requested files and figures.
pub fn run_eval(args: &EvalArgs) -> anyhow::Result<()> {
    let nets = IkNetworks::load(&args.network)?;
    let traj = JointTrajectory::load(&args.trajectory)?;
    let ev = tasks::evaluate(nets, traj, args.window)
        .with_context(|| format!("evaluating {}", args.network.display()))?;
    let (chain, traj, report) = (&ev.chain, &ev.trajectory, &ev.report);
    println!(
        "{} on {} ({} samples, dt {} ms), networks {:?} inputs",
        chain.name,
        traj.name,
        report.samples,
        traj.dt * 1e3,
        ev.repr
    );
    println!("{}", fmt_errors("ANFIS", &report.anfis));
    println!(
        "{}",
        fmt_errors(
            &format!("ANFIS + MA({})", args.window),
            &report.anfis_filtered
        )
    );
    for (label, e) in [
        ("analytic (threshold)", &report.analytic_threshold),
        ("analytic (nearest)", &report.analytic_nearest),
        ("differential", &report.differential),
        ("differential K=100", &report.differential_clik),
    ] {
        if let Some(e) = e {
            println!("{}", fmt_errors(label, e));
        }
    }
    println!(
        "ANFIS evaluation: {:.0} ns per sample for {} joints",
        report.anfis_ns_per_sample,
        chain.dof()
    );
    if let Some(path) = &args.out_csv {
        ev.write_csv(path)?;
    }
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(report)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    figures::eval(args, &ev)
}

/// `workspace`: sampled cloud point as CSV, PLY and a three-view PNG, with bounding box and
/// (for every chain) a sphere fit.
#[derive(Debug, Clone, clap::Args)]
pub struct WorkspaceArgs {
    /// Built-in chain or chain file.
    #[arg(long, default_value = "3dof")]
    pub chain: String,
    /// Output directory (created).
    #[arg(long)]
    pub out_dir: PathBuf,
    /// Grid step in degrees; default: the `bds` training step.
    #[arg(long)]
    pub step_deg: Option<f64>,
    /// Random samples instead of a grid.
    #[arg(long)]
    pub random: Option<usize>,
    /// Seed of the random samples.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Panel size of the PNG in pixels.
    #[arg(long, default_value_t = 400)]
    pub panel: usize,
}

/// Runs `workspace`: the CSV, PLY and JSON files, a summary, the PNG, and the report as JSON
/// on stdout.
pub fn run_workspace(args: &WorkspaceArgs) -> anyhow::Result<()> {
    let chain = load_chain(&args.chain)?;
    let sampling = match args.random {
        Some(count) => Sampling::Random {
            count,
            seed: args.seed,
        },
        None => Sampling::Grid {
            step: args
                .step_deg
                .map_or_else(|| Density::Bds.step(&chain), f64::to_radians),
        },
    };
    let WorkspaceSurvey {
        report,
        points,
        stem,
    } = tasks::survey_workspace(&chain, sampling, &args.out_dir)?;
    let b = &report.bounding_box;
    println!(
        "{}: {} points; bounding box x {:.4}…{:.4} y {:.4}…{:.4} z {:.4}…{:.4} m",
        chain.name, report.points, b.min[0], b.max[0], b.min[1], b.max[1], b.min[2], b.max[2]
    );
    if let Some(s) = &report.sphere {
        println!(
            "sphere fit: centre ({:.5}, {:.5}, {:.5}) m, radius {:.5} m, RMS residual {:.2e} m, max {:.2e} m",
            s.centre[0], s.centre[1], s.centre[2], s.radius, s.rms_residual, s.max_residual
        );
    }
    println!("wrote {}.{{csv,ply,json}}", stem.display());
    figures::workspace(args, &report, &points)?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Wrap {
        #[command(subcommand)]
        cmd: AnfisCommand,
    }

    #[test]
    fn train_flags_keep_their_names_and_defaults() {
        let Wrap {
            cmd: AnfisCommand::Train(t),
        } = Wrap::parse_from(["x", "train", "--out", "n.json"])
        else {
            panic!("parsed the wrong subcommand")
        };
        assert_eq!(
            (t.dataset, t.repr, t.mf_kind),
            (Density::Sds, InputRepr::Continuous, MfKind::Bell)
        );
        assert_eq!(
            (t.mf, t.epochs, t.validation, t.chain.as_str()),
            (2, 350, 2000, "3dof")
        );
        let Wrap {
            cmd: AnfisCommand::Train(t),
        } = Wrap::parse_from([
            "x",
            "train",
            "--out",
            "n.json",
            "--dataset",
            "bds",
            "--repr",
            "rpy",
            "--mf-kind",
            "gaussian",
        ])
        else {
            panic!("parsed the wrong subcommand")
        };
        assert_eq!(
            (t.dataset, t.repr, t.mf_kind),
            (Density::Bds, InputRepr::Rpy, MfKind::Gaussian)
        );
        let err = Wrap::try_parse_from(["x", "train", "--out", "n", "--dataset", "dense"])
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains("[possible values: sds, bds]"), "{err}");
    }

    #[test]
    fn joint_flag_names_the_range() {
        assert_eq!(parse_joints("all", 3).unwrap(), vec![0, 1, 2]);
        assert_eq!(parse_joints("2", 3).unwrap(), vec![1]);
        let e = parse_joints("4", 3).unwrap_err().to_string();
        assert_eq!(e, "--joint 4 out of range 1…3");
        assert!(
            parse_joints("x", 3)
                .unwrap_err()
                .to_string()
                .contains("`all` or 1…3")
        );
    }
}
