//! The computations behind `exocosim anfis train`, `anfis eval` and `workspace`, without
//! argument parsing, printing or progress bars: those belong to the `exocosim` binary, which
//! feeds these functions plain values and shows progress through the callbacks they take.
//! The shipped networks of the AnfisIK FMU are trained through the same [`TrainConfig`], so
//! the binary and `fmus/anfis-ik/examples/train_networks.rs` cannot drift apart.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use nalgebra::Vector3;
use serde::Serialize;

use crate::anfis::{
    self, Anfis, DataSet, EpochReport, FORMAT_VERSION, IkNetworks, MfKind, TrainOptions,
    TrainSummary,
};
use crate::chain::Chain;
use crate::ik::{AnfisIk, Branch, Differential, TwoDof, moving_average};
use crate::pose::InputRepr;
use crate::trajectory::{Density, IkErrors, JointTrajectory, training_sets};
use crate::workspace::{self, BoundingBox, Sampling, SphereFit};

/// Seed of the validation samples (random configurations, so they fall between grid points).
pub const VALIDATION_SEED: u64 = 0x5EED;

/// Everything `anfis train` needs; [`TrainConfig::new`] gives the documented defaults (the
/// ones the shipped networks were trained with, except the thread count).
#[derive(Debug, Clone)]
pub struct TrainConfig {
    /// The chain whose workspace is learnt.
    pub chain: Chain,
    /// 0-based joints to train one network each for.
    pub joints: Vec<usize>,
    /// Membership functions per input.
    pub mf: usize,
    /// Training epochs.
    pub epochs: usize,
    /// Training-set density.
    pub dataset: Density,
    /// Input representation.
    pub repr: InputRepr,
    /// Membership-function shape.
    pub mf_kind: MfKind,
    /// Random validation configurations for best-epoch selection (0: select on training error).
    pub validation: usize,
    /// Leave out training poses whose orientation conditioning (smallest singular value of the
    /// angular Jacobian) is below this; 0 keeps the whole workspace.
    pub min_conditioning: f64,
    /// Worker threads (0: all cores).
    pub threads: usize,
}

impl TrainConfig {
    /// Defaults for every joint of `chain`: Mf = 2, 350 epochs, `sds` grid, continuous inputs,
    /// bell functions, 2000 validation configurations, conditioning ≥ 0.2, all cores.
    pub fn new(chain: Chain) -> Self {
        Self {
            joints: (0..chain.dof()).collect(),
            chain,
            mf: 2,
            epochs: 350,
            dataset: Density::Sds,
            repr: InputRepr::Continuous,
            mf_kind: MfKind::Bell,
            validation: 2000,
            min_conditioning: 0.2,
            threads: 0,
        }
    }
}

/// A training run with its data sets built: train its joints one by one
/// ([`Training::train_joint`]) to report between them, or all at once ([`Training::run`]).
#[derive(Debug)]
pub struct Training {
    config: TrainConfig,
    step: f64,
    sets: Vec<DataSet>,
    validation: Option<Vec<DataSet>>,
}

impl Training {
    /// Samples the training grid (and the validation configurations) of `config`.
    ///
    /// Fails for a joint outside the chain, and when the conditioning threshold leaves out
    /// more than half of the workspace (the network would learn a fragment of it).
    pub fn new(config: TrainConfig) -> anyhow::Result<Self> {
        let chain = &config.chain;
        if config.joints.is_empty() {
            bail!("no joint to train");
        }
        if let Some(&j) = config.joints.iter().find(|&&j| j >= chain.dof()) {
            bail!(
                "joint {} out of range 1…{} of {}",
                j + 1,
                chain.dof(),
                chain.name
            );
        }
        let step = config.dataset.step(chain);
        let grid = Sampling::Grid { step };
        let sets = training_sets(
            chain,
            grid,
            config.repr,
            &config.joints,
            config.min_conditioning,
        );
        let all = workspace::sample_joints(chain, grid).len();
        if sets[0].len() * 2 < all {
            bail!(
                "--min-conditioning {} keeps only {} of {} poses of {}; lower it (0 keeps all)",
                config.min_conditioning,
                sets[0].len(),
                all,
                chain.name
            );
        }
        let validation = (config.validation > 0).then(|| {
            training_sets(
                chain,
                Sampling::Random {
                    count: config.validation,
                    seed: VALIDATION_SEED,
                },
                config.repr,
                &config.joints,
                config.min_conditioning,
            )
        });
        Ok(Self {
            config,
            step,
            sets,
            validation,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &TrainConfig {
        &self.config
    }

    /// Grid step of the training set \[rad\].
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Training poses (the same for every joint).
    pub fn poses(&self) -> usize {
        self.sets[0].len()
    }

    /// Trains the network of the `k`-th configured joint (`config().joints[k]`), calling
    /// `on_epoch` after every epoch.
    pub fn train_joint(
        &self,
        k: usize,
        on_epoch: impl FnMut(&EpochReport),
    ) -> anyhow::Result<(Anfis, TrainSummary)> {
        let opts = TrainOptions {
            mf: self.config.mf,
            kind: self.config.mf_kind,
            epochs: self.config.epochs,
            threads: self.config.threads,
            ..Default::default()
        };
        let val = self.validation.as_ref().map(|v| &v[k]);
        anfis::train(&self.sets[k], val, &opts, on_epoch)
    }

    /// Bundles trained networks (`(joint, network)`, as from [`Training::train_joint`]) into
    /// the versioned network file of this run's chain and representation.
    pub fn networks(&self, joints: Vec<(usize, Anfis)>) -> IkNetworks {
        IkNetworks {
            format_version: FORMAT_VERSION,
            chain: self.config.chain.clone(),
            repr: self.config.repr,
            joints,
        }
    }

    /// Trains every configured joint; `on_epoch` receives the joint (0-based) and the epoch.
    pub fn run(
        &self,
        mut on_epoch: impl FnMut(usize, &EpochReport),
    ) -> anyhow::Result<(IkNetworks, Vec<(usize, TrainSummary)>)> {
        let mut nets = Vec::new();
        let mut summaries = Vec::new();
        for (k, &j) in self.config.joints.iter().enumerate() {
            let (net, summary) = self.train_joint(k, |r| on_epoch(j, r))?;
            nets.push((j, net));
            summaries.push((j, summary));
        }
        Ok((self.networks(nets), summaries))
    }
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
    /// Mean ANFIS evaluation time per sample for all joints \[ns\].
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

/// What `anfis eval` computed, for the caller's table, files and figures.
#[derive(Debug)]
pub struct Evaluation {
    /// The errors, as printed and written to `--json`.
    pub report: EvalReport,
    /// The networks' chain.
    pub chain: Chain,
    /// Input representation of the networks.
    pub repr: InputRepr,
    /// Moving-average window of the filtered solution \[samples\].
    pub window: usize,
    /// The test trajectory (target joint angles).
    pub trajectory: JointTrajectory,
    /// Target end-effector positions \[m\], one per sample.
    pub target: Vec<[f64; 3]>,
    /// Positions reached by the ANFIS joint angles \[m\].
    pub solved: Vec<[f64; 3]>,
    /// ANFIS joint angles per sample \[rad\].
    pub q_hat: Vec<Vec<f64>>,
    /// The same after the moving average.
    pub filtered: Vec<Vec<f64>>,
}

/// Runs the networks over `trajectory`, filters their output with a moving average of
/// `window` samples, and measures both (and, for 2-dof chains, the analytic and
/// differential solutions) against the trajectory.
///
/// Fails when the networks do not cover every joint or the trajectory leaves the limits.
pub fn evaluate(
    nets: IkNetworks,
    trajectory: JointTrajectory,
    window: usize,
) -> anyhow::Result<Evaluation> {
    let chain = nets.chain.clone();
    if nets.joints.len() != chain.dof() {
        bail!(
            "the network file holds networks for {} of {} joints; eval needs all of them",
            nets.joints.len(),
            chain.dof()
        );
    }
    let traj = trajectory;
    traj.check_limits(&chain)?;
    let poses = traj.poses(&chain);
    let repr = nets.repr;
    let mut ik = AnfisIk::new(nets);
    let mut q_hat = vec![vec![0.0; chain.dof()]; poses.len()];
    let start = std::time::Instant::now();
    for (p, q) in poses.iter().zip(q_hat.iter_mut()) {
        ik.solve_into(p, q);
    }
    let ns = start.elapsed().as_secs_f64() * 1e9 / poses.len() as f64;
    let filtered = filter_columns(&q_hat, window);
    let mut report = EvalReport {
        trajectory: traj.name.clone(),
        samples: poses.len(),
        anfis: IkErrors::measure(&chain, &traj, &q_hat),
        anfis_filtered: IkErrors::measure(&chain, &traj, &filtered),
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
    Ok(Evaluation {
        report,
        target: poses.iter().map(|p| p.translation.vector.into()).collect(),
        solved: q_hat.iter().map(|q| chain.position(q).into()).collect(),
        chain,
        repr,
        window,
        trajectory: traj,
        q_hat,
        filtered,
    })
}

fn filter_columns(q: &[Vec<f64>], window: usize) -> Vec<Vec<f64>> {
    let dof = q.first().map_or(0, Vec::len);
    let cols: Vec<Vec<f64>> = (0..dof)
        .map(|j| moving_average(&q.iter().map(|r| r[j]).collect::<Vec<_>>(), window))
        .collect();
    (0..q.len())
        .map(|k| cols.iter().map(|c| c[k]).collect())
        .collect()
}

impl Evaluation {
    /// Writes the true, ANFIS and filtered joint angles per sample as CSV
    /// (`t_s`, `q1_rad`…, `anfis_q1_rad`…, `filtered_q1_rad`…).
    pub fn write_csv(&self, path: &Path) -> anyhow::Result<()> {
        let traj = &self.trajectory;
        let mut w =
            csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
        let dof = traj.q.first().map_or(0, Vec::len);
        let mut header = vec!["t_s".to_string()];
        for prefix in ["q", "anfis_q", "filtered_q"] {
            header.extend((1..=dof).map(|j| format!("{prefix}{j}_rad")));
        }
        w.write_record(&header)?;
        for (k, ((q, a), f)) in traj
            .q
            .iter()
            .zip(&self.q_hat)
            .zip(&self.filtered)
            .enumerate()
        {
            let mut rec = vec![format!("{:.6}", k as f64 * traj.dt)];
            rec.extend(q.iter().chain(a).chain(f).map(|v| format!("{v:.9}")));
            w.write_record(&rec)?;
        }
        w.flush()?;
        Ok(())
    }
}

/// What `workspace` found.
#[derive(Debug, Clone, Serialize)]
pub struct WorkspaceReport {
    /// Chain name.
    pub chain: String,
    /// Number of points.
    pub points: usize,
    /// Bounding box \[m\].
    pub bounding_box: BoundingBox,
    /// Least-squares sphere (meaningful for the spherical 3-dof chain).
    pub sphere: Option<SphereFit>,
}

/// A sampled workspace written to disk.
#[derive(Debug, Clone)]
pub struct WorkspaceSurvey {
    /// Bounding box and sphere fit, also written as `<stem>.json`.
    pub report: WorkspaceReport,
    /// The end-effector positions \[m\].
    pub points: Vec<[f64; 3]>,
    /// `<out_dir>/<chain>-workspace`; the files are this with `.csv`, `.ply`, `.json`.
    pub stem: PathBuf,
}

/// Samples `chain`'s workspace and writes the samples (CSV), the point cloud (PLY) and the
/// report (JSON) into `out_dir` (created).
pub fn survey_workspace(
    chain: &Chain,
    sampling: Sampling,
    out_dir: &Path,
) -> anyhow::Result<WorkspaceSurvey> {
    let samples = workspace::sample(chain, sampling);
    let pts: Vec<Vector3<f64>> = samples.iter().map(|s| s.pose.translation.vector).collect();
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let stem = out_dir.join(format!("{}-workspace", chain.name));
    workspace::write_csv(&stem.with_extension("csv"), &samples)?;
    workspace::write_ply(&stem.with_extension("ply"), &pts)?;
    let report = WorkspaceReport {
        chain: chain.name.clone(),
        points: pts.len(),
        bounding_box: BoundingBox::of(&pts).context("no points")?,
        sphere: workspace::fit_sphere(&pts),
    };
    let json = stem.with_extension("json");
    std::fs::write(&json, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("writing {}", json.display()))?;
    Ok(WorkspaceSurvey {
        report,
        points: pts.iter().map(|p| (*p).into()).collect(),
        stem,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::load_chain;

    #[test]
    fn train_then_evaluate_a_two_dof_chain() {
        let chain = load_chain("2dof-bench").unwrap();
        let config = TrainConfig {
            epochs: 2,
            repr: InputRepr::Rpy,
            validation: 50,
            ..TrainConfig::new(chain.clone())
        };
        let mut epochs = 0;
        let (nets, summaries) = Training::new(config)
            .unwrap()
            .run(|_, _| epochs += 1)
            .unwrap();
        assert_eq!(epochs, 4, "2 epochs × 2 joints");
        assert_eq!(summaries.len(), 2);
        // A short joint-space trajectory keeps the test quick.
        let q = (0..200)
            .map(|k| {
                let t = k as f64 * 1e-3;
                vec![0.1 * (10.0 * t).sin(), -0.2 + 0.1 * (7.0 * t).cos()]
            })
            .collect();
        let traj = JointTrajectory {
            name: "wave".into(),
            dt: 1e-3,
            q,
        };
        let ev = evaluate(nets, traj.clone(), 10).unwrap();
        assert_eq!(ev.report.samples, 200);
        assert!(
            ev.report.anfis.joint_rmse.iter().all(|&e| e < 1e-5),
            "{:?}",
            ev.report.anfis.joint_rmse
        );
        assert!(ev.report.analytic_nearest.unwrap().cartesian_max < 1e-12);
        // Networks for one joint cannot be evaluated as full inverse kinematics.
        let one = TrainConfig {
            epochs: 1,
            joints: vec![1],
            ..TrainConfig::new(chain.clone())
        };
        let (nets, _) = Training::new(one).unwrap().run(|_, _| {}).unwrap();
        let err = evaluate(nets, traj, 10).unwrap_err().to_string();
        assert!(err.contains("1 of 2 joints"), "{err}");
        // A joint the chain does not have is named.
        let bad = TrainConfig {
            joints: vec![2],
            ..TrainConfig::new(chain)
        };
        let err = Training::new(bad).unwrap_err().to_string();
        assert!(err.contains("joint 3 out of range 1…2"), "{err}");
    }

    #[test]
    fn workspace_survey_writes_all_files_and_fits_the_sphere() {
        let dir = std::env::temp_dir().join(format!("kin-ws-{}", std::process::id()));
        let chain = load_chain("3dof").unwrap();
        let survey = survey_workspace(
            &chain,
            Sampling::Grid {
                step: 30f64.to_radians(),
            },
            &dir,
        )
        .unwrap();
        assert_eq!(survey.points.len(), survey.report.points);
        assert!((survey.report.sphere.unwrap().radius - 0.25395).abs() < 1e-5);
        for ext in ["csv", "ply", "json"] {
            assert!(dir.join(format!("3dof-workspace.{ext}")).exists(), "{ext}");
        }
    }
}
