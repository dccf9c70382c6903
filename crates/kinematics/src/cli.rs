//! Command-line front ends (`anfis train`, `anfis eval`, `workspace`) as clap argument structs
//! and plain `run_*` functions, so the `exocosim` binary can mount them as subcommands.

use std::path::PathBuf;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::Vector3;
use serde::Serialize;

use crate::anfis::{self, FORMAT_VERSION, IkNetworks, MfKind, TrainOptions, TrainSummary};
use crate::chain::Chain;
use crate::ik::{AnfisIk, Branch, Differential, TwoDof, moving_average};
use crate::pose::InputRepr;
use crate::spec::load_chain;
use crate::trajectory::{Density, IkErrors, JointTrajectory, training_sets};
use crate::workspace::{self, BoundingBox, PATH_RGB, PATH2_RGB, Sampling, SphereFit};

/// The `anfis` command group, ready to mount as `exocosim anfis <train|eval>`.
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
        AnfisCommand::Eval(a) => run_eval(a).map(|_| ()),
    }
}

/// Seed of the validation samples (random configurations, so they fall between grid points).
pub const VALIDATION_SEED: u64 = 0x5EED;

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
    /// Training-set density.
    #[arg(long, value_enum, default_value_t = Density::Sds)]
    pub dataset: Density,
    /// `all` or a 1-based joint number.
    #[arg(long, default_value = "all")]
    pub joint: String,
    /// Input representation.
    #[arg(long, value_enum, default_value_t = InputRepr::Continuous)]
    pub repr: InputRepr,
    /// Membership-function shape.
    #[arg(long, value_enum, default_value_t = MfKind::Bell)]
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

/// Runs `anfis train`.
pub fn run_train(args: &TrainArgs) -> anyhow::Result<()> {
    let chain = load_chain(&args.chain)?;
    let joints = parse_joints(&args.joint, chain.dof())?;
    let step = args.dataset.step(&chain);
    let sets = training_sets(
        &chain,
        Sampling::Grid { step },
        args.repr,
        &joints,
        args.min_conditioning,
    );
    let all = workspace::sample_joints(&chain, Sampling::Grid { step }).len();
    if sets[0].len() * 2 < all {
        bail!(
            "--min-conditioning {} keeps only {} of {} poses of {}; lower it (0 keeps all)",
            args.min_conditioning,
            sets[0].len(),
            all,
            chain.name
        );
    }
    let vals = (args.validation > 0).then(|| {
        training_sets(
            &chain,
            Sampling::Random {
                count: args.validation,
                seed: VALIDATION_SEED,
            },
            args.repr,
            &joints,
            args.min_conditioning,
        )
    });
    let opts = TrainOptions {
        mf: args.mf,
        kind: args.mf_kind,
        epochs: args.epochs,
        threads: args.threads,
        ..Default::default()
    };
    println!(
        "chain {} ({} dof), {:?} grid step {:.2}°: {} poses, {} inputs ({:?}), Mf = {}, {} rules, {} consequents",
        chain.name,
        chain.dof(),
        args.dataset,
        step.to_degrees(),
        sets[0].len(),
        InputRepr::INPUTS,
        args.repr,
        args.mf,
        args.mf.pow(InputRepr::INPUTS as u32),
        args.mf.pow(InputRepr::INPUTS as u32) * (InputRepr::INPUTS + 1)
    );
    let mut nets = Vec::new();
    let mut summaries: Vec<(usize, TrainSummary)> = Vec::new();
    for (k, &j) in joints.iter().enumerate() {
        let bar = if args.quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(args.epochs as u64)
        };
        bar.set_style(
            ProgressStyle::with_template(
                "joint {prefix} [{bar:30}] {pos}/{len} epochs {elapsed} {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_prefix(format!("{}", j + 1));
        let val = vals.as_ref().map(|v| &v[k]);
        let (net, summary) = anfis::train(&sets[k], val, &opts, |r| {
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
    let file = IkNetworks {
        format_version: FORMAT_VERSION,
        chain,
        repr: args.repr,
        joints: nets,
    };
    file.save(&args.out)?;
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

/// Errors of every method run by `anfis eval`.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// Trajectory name.
    pub trajectory: String,
    /// Samples.
    pub samples: usize,
    /// ANFIS (clamped to the limits).
    pub anfis: IkErrors,
    /// ANFIS followed by the moving average.
    pub anfis_filtered: IkErrors,
    /// Mean ANFIS evaluation time per sample for all joints [ns].
    pub anfis_ns_per_sample: f64,
    /// Analytic solution, thesis threshold rule (2-dof chains only).
    pub analytic_threshold: Option<IkErrors>,
    /// Analytic solution, nearest-to-extrapolation rule (2-dof chains only).
    pub analytic_nearest: Option<IkErrors>,
    /// Open-loop differential solution (2-dof chains only).
    pub differential: Option<IkErrors>,
    /// Closed-loop differential solution, K = 100 1/s (2-dof chains only).
    pub differential_clik: Option<IkErrors>,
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

/// Runs `anfis eval`, printing a table and returning the report.
pub fn run_eval(args: &EvalArgs) -> anyhow::Result<EvalReport> {
    let nets = IkNetworks::load(&args.network)?;
    let chain = nets.chain.clone();
    if nets.joints.len() != chain.dof() {
        bail!(
            "{} holds networks for {} of {} joints; eval needs all of them",
            args.network.display(),
            nets.joints.len(),
            chain.dof()
        );
    }
    let traj = JointTrajectory::load(&args.trajectory)?;
    traj.check_limits(&chain)?;
    let poses = traj.poses(&chain);
    let mut ik = AnfisIk::new(nets);
    let mut q_hat = vec![vec![0.0; chain.dof()]; poses.len()];
    let start = std::time::Instant::now();
    for (p, q) in poses.iter().zip(q_hat.iter_mut()) {
        ik.solve_into(p, q);
    }
    let ns = start.elapsed().as_secs_f64() * 1e9 / poses.len() as f64;
    let filtered = filter_columns(&q_hat, args.window);
    let anfis = IkErrors::measure(&chain, &traj, &q_hat);
    let anfis_filtered = IkErrors::measure(&chain, &traj, &filtered);
    let mut report = EvalReport {
        trajectory: traj.name.clone(),
        samples: poses.len(),
        anfis,
        anfis_filtered,
        anfis_ns_per_sample: ns,
        analytic_threshold: None,
        analytic_nearest: None,
        differential: None,
        differential_clik: None,
    };
    if let Ok(two) = TwoDof::from_chain(&chain) {
        let pts: Vec<Vector3<f64>> = poses.iter().map(|p| p.translation.vector).collect();
        let to_vec = |s: Vec<[f64; 2]>| s.into_iter().map(|q| q.to_vec()).collect::<Vec<_>>();
        report.analytic_threshold = Some(IkErrors::measure(
            &chain,
            &traj,
            &to_vec(two.solve_path(&pts, Branch::Threshold(0.05))),
        ));
        report.analytic_nearest = Some(IkErrors::measure(
            &chain,
            &traj,
            &to_vec(two.solve_path(&pts, Branch::Nearest)),
        ));
        report.differential = Some(IkErrors::measure(
            &chain,
            &traj,
            &Differential::default().track(&chain, &traj.q[0], &pts, traj.dt),
        ));
        let clik = Differential {
            feedback_gain: 100.0,
            ..Default::default()
        };
        report.differential_clik = Some(IkErrors::measure(
            &chain,
            &traj,
            &clik.track(&chain, &traj.q[0], &pts, traj.dt),
        ));
    }
    println!(
        "{} on {} ({} samples, dt {} ms), networks {:?} inputs",
        chain.name,
        traj.name,
        poses.len(),
        traj.dt * 1e3,
        ik.networks().repr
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
        "ANFIS evaluation: {ns:.0} ns per sample for {} joints",
        chain.dof()
    );
    if let Some(path) = &args.out_csv {
        write_eval_csv(path, &traj, &q_hat, &filtered)?;
    }
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        let cloud: Vec<_> = workspace::sample(
            &chain,
            Sampling::Grid {
                step: Density::Sds.step(&chain) / 2.0,
            },
        )
        .iter()
        .map(|s| s.pose.translation.vector)
        .collect();
        let target: Vec<_> = poses
            .iter()
            .step_by(20)
            .map(|p| p.translation.vector)
            .collect();
        let solved: Vec<_> = q_hat
            .iter()
            .step_by(20)
            .map(|q| chain.position(q))
            .collect();
        workspace::three_views(&cloud, &[(&target, PATH_RGB), (&solved, PATH2_RGB)], 400)
            .save(path)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot_joints {
        let col = |q: &[Vec<f64>], j: usize| q.iter().map(|r| r[j]).collect::<Vec<_>>();
        let data: Vec<[Vec<f64>; 3]> = (0..chain.dof())
            .map(|j| [col(&traj.q, j), col(&q_hat, j), col(&filtered, j)])
            .collect();
        let panels: Vec<Vec<(&[f64], [u8; 3])>> = data
            .iter()
            .map(|[t, a, f]| {
                vec![
                    (&t[..], PATH_RGB),
                    (&f[..], FILTER_RGB),
                    (&a[..], PATH2_RGB),
                ]
            })
            .collect();
        workspace::time_series(&panels, 1000, 200)
            .save(path)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(report)
}

/// Colour of the moving-average curve in the joint plots.
const FILTER_RGB: [u8; 3] = [40, 80, 220];

fn filter_columns(q: &[Vec<f64>], window: usize) -> Vec<Vec<f64>> {
    let dof = q.first().map_or(0, Vec::len);
    let cols: Vec<Vec<f64>> = (0..dof)
        .map(|j| moving_average(&q.iter().map(|r| r[j]).collect::<Vec<_>>(), window))
        .collect();
    (0..q.len())
        .map(|k| cols.iter().map(|c| c[k]).collect())
        .collect()
}

fn write_eval_csv(
    path: &std::path::Path,
    traj: &JointTrajectory,
    q_hat: &[Vec<f64>],
    filtered: &[Vec<f64>],
) -> anyhow::Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
    let dof = traj.q.first().map_or(0, Vec::len);
    let mut header = vec!["t_s".to_string()];
    for prefix in ["q", "anfis_q", "filtered_q"] {
        header.extend((1..=dof).map(|j| format!("{prefix}{j}_rad")));
    }
    w.write_record(&header)?;
    for (k, ((q, a), f)) in traj.q.iter().zip(q_hat).zip(filtered).enumerate() {
        let mut rec = vec![format!("{:.6}", k as f64 * traj.dt)];
        rec.extend(q.iter().chain(a).chain(f).map(|v| format!("{v:.9}")));
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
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
    /// Grid step [deg]; default: the `bds` training step.
    #[arg(long)]
    pub step_deg: Option<f64>,
    /// Random samples instead of a grid.
    #[arg(long)]
    pub random: Option<usize>,
    /// Seed of the random samples.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Panel size of the PNG [px].
    #[arg(long, default_value_t = 400)]
    pub panel: usize,
}

/// What `workspace` found.
#[derive(Debug, Clone, Serialize)]
pub struct WorkspaceReport {
    /// Chain name.
    pub chain: String,
    /// Number of points.
    pub points: usize,
    /// Bounding box [m].
    pub bounding_box: BoundingBox,
    /// Least-squares sphere (meaningful for the spherical 3-dof chain).
    pub sphere: Option<SphereFit>,
}

/// Runs `workspace`.
pub fn run_workspace(args: &WorkspaceArgs) -> anyhow::Result<WorkspaceReport> {
    let chain: Chain = load_chain(&args.chain)?;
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
    let samples = workspace::sample(&chain, sampling);
    let pts: Vec<Vector3<f64>> = samples.iter().map(|s| s.pose.translation.vector).collect();
    std::fs::create_dir_all(&args.out_dir)
        .with_context(|| format!("creating {}", args.out_dir.display()))?;
    let stem = args.out_dir.join(format!("{}-workspace", chain.name));
    workspace::write_csv(&stem.with_extension("csv"), &samples)?;
    workspace::write_ply(&stem.with_extension("ply"), &pts)?;
    workspace::three_views(&pts, &[], args.panel)
        .save(&stem.with_extension("png"))
        .context("writing PNG")?;
    let report = WorkspaceReport {
        chain: chain.name.clone(),
        points: pts.len(),
        bounding_box: BoundingBox::of(&pts).context("no points")?,
        sphere: workspace::fit_sphere(&pts),
    };
    std::fs::write(
        stem.with_extension("json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    let b = &report.bounding_box;
    println!(
        "{}: {} points; bounding box x {:.4}…{:.4} y {:.4}…{:.4} z {:.4}…{:.4} m",
        chain.name,
        pts.len(),
        b.min[0],
        b.max[0],
        b.min[1],
        b.max[1],
        b.min[2],
        b.max[2]
    );
    if let Some(s) = &report.sphere {
        println!(
            "sphere fit: centre ({:.5}, {:.5}, {:.5}) m, radius {:.5} m, RMS residual {:.2e} m, max {:.2e} m",
            s.centre[0], s.centre[1], s.centre[2], s.radius, s.rms_residual, s.max_residual
        );
    }
    println!("wrote {}.{{csv,ply,png,json}}", stem.display());
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Wrap {
        #[command(subcommand)]
        cmd: AnfisCommand,
    }

    #[test]
    fn train_then_eval_through_the_cli_types() {
        let dir = std::env::temp_dir().join(format!("kin-cli-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let net = dir.join("bench.json");
        let train = Wrap::parse_from([
            "x",
            "train",
            "--chain",
            "2dof-bench",
            "--epochs",
            "2",
            "--repr",
            "rpy",
            "--validation",
            "50",
            "--quiet",
            "--out",
            net.to_str().unwrap(),
        ]);
        run_anfis(&train.cmd).unwrap();
        // A short joint-space CSV keeps the unoptimised test build quick.
        let csv = dir.join("path.csv");
        let mut text = String::from("t_s,q1_rad,q2_rad\n");
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            text.push_str(&format!(
                "{t},{},{}\n",
                0.1 * (10.0 * t).sin(),
                -0.2 + 0.1 * (7.0 * t).cos()
            ));
        }
        std::fs::write(&csv, text).unwrap();
        let AnfisCommand::Eval(eval) = Wrap::parse_from([
            "x",
            "eval",
            "--network",
            net.to_str().unwrap(),
            "--trajectory",
            csv.to_str().unwrap(),
            "--window",
            "10",
        ])
        .cmd
        else {
            panic!("parsed the wrong subcommand")
        };
        let report = run_eval(&eval).unwrap();
        assert_eq!(report.samples, 200);
        assert!(
            report.anfis.joint_rmse.iter().all(|&e| e < 1e-5),
            "{:?}",
            report.anfis.joint_rmse
        );
        assert!(report.analytic_nearest.unwrap().cartesian_max < 1e-12);
        // Networks for one joint cannot be evaluated as full inverse kinematics.
        let one = dir.join("one.json");
        let t1 = Wrap::parse_from([
            "x",
            "train",
            "--chain",
            "2dof-bench",
            "--epochs",
            "1",
            "--joint",
            "2",
            "--quiet",
            "--out",
            one.to_str().unwrap(),
        ]);
        run_anfis(&t1.cmd).unwrap();
        let e1 = EvalArgs {
            network: one,
            ..eval
        };
        assert!(
            run_eval(&e1)
                .unwrap_err()
                .to_string()
                .contains("1 of 2 joints")
        );
    }

    #[test]
    fn workspace_command_writes_all_files_and_fits_the_sphere() {
        let dir = std::env::temp_dir().join(format!("kin-ws-{}", std::process::id()));
        let args = WorkspaceArgs {
            chain: "3dof".into(),
            out_dir: dir.clone(),
            step_deg: Some(30.0),
            random: None,
            seed: 1,
            panel: 60,
        };
        let report = run_workspace(&args).unwrap();
        assert!((report.sphere.unwrap().radius - 0.25395).abs() < 1e-5);
        for ext in ["csv", "ply", "png", "json"] {
            assert!(dir.join(format!("3dof-workspace.{ext}")).exists(), "{ext}");
        }
    }
}
