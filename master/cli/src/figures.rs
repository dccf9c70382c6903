//! The kinematics figures (`anfis eval --plot/--plot-joints`, `workspace`), drawn with the
//! same plotters code as the bench analysis' figures (`sea_analysis::plot`), so the
//! `kinematics` library stays free of plotting.

use anyhow::Context;
use kinematics::Density;
use kinematics::tasks::{Evaluation, WorkspaceReport};
use kinematics::workspace::{self, Sampling};
use sea_analysis::plot::{self, Panel};

use crate::kinematics_cmd::{EvalArgs, WorkspaceArgs};

/// Every how many samples a path point is drawn (paths have thousands of samples).
const PATH_STRIDE: usize = 20;

/// `anfis eval`'s optional figures.
pub fn eval(args: &EvalArgs, ev: &Evaluation) -> anyhow::Result<()> {
    if let Some(path) = &args.plot {
        let chain = &ev.chain;
        let cloud: Vec<[f64; 3]> = workspace::sample(
            chain,
            Sampling::Grid {
                step: Density::Sds.step(chain) / 2.0,
            },
        )
        .iter()
        .map(|s| s.pose.translation.vector.into())
        .collect();
        let every = |p: &[[f64; 3]]| p.iter().step_by(PATH_STRIDE).copied().collect::<Vec<_>>();
        let (target, solved) = (every(&ev.target), every(&ev.solved));
        plot::three_views(
            path,
            &format!("{}: {} trajectory", chain.name, ev.trajectory.name),
            ("workspace", &cloud),
            &[("target", &target), ("ANFIS", &solved)],
            400,
        )
        .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot_joints {
        let traj = &ev.trajectory;
        let time: Vec<f64> = (0..traj.q.len()).map(|i| i as f64 * traj.dt).collect();
        let col = |q: &[Vec<f64>], j: usize| q.iter().map(|r| r[j]).collect::<Vec<_>>();
        let data: Vec<[Vec<f64>; 3]> = (0..ev.chain.dof())
            .map(|j| [col(&traj.q, j), col(&ev.q_hat, j), col(&ev.filtered, j)])
            .collect();
        let panels: Vec<Panel> = data
            .iter()
            .enumerate()
            .map(|(j, [t, a, f])| Panel {
                label: format!("q{} [rad]", j + 1),
                curves: vec![
                    ("target".into(), &t[..]),
                    ("ANFIS".into(), &a[..]),
                    (format!("moving average ({})", args.window), &f[..]),
                ],
            })
            .collect();
        plot::time_series(
            path,
            &format!("{}: joint angles, {}", ev.chain.name, traj.name),
            &time,
            &panels,
        )
        .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// `workspace`'s three-view PNG beside the CSV, PLY and JSON files.
pub fn workspace(
    args: &WorkspaceArgs,
    report: &WorkspaceReport,
    points: &[[f64; 3]],
) -> anyhow::Result<()> {
    let path = args
        .out_dir
        .join(format!("{}-workspace", report.chain))
        .with_extension("png");
    plot::three_views(
        &path,
        &format!("{} workspace ({} points)", report.chain, report.points),
        ("workspace", points),
        &[],
        args.panel as u32,
    )
    .with_context(|| format!("writing {}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}
