//! The error table of docs/kinematics.md on random smooth paths: each shipped network on
//! seeded random paths over the whole joint ranges (`JointTrajectory::random_smooth`, seeds
//! 1…4, 20 s at 1 ms each), as pure ANFIS, ANFIS + the thesis's 900-sample moving average
//! (the old FMU default) and ANFIS + refinement (the FMU default); on the 2-dof chains also
//! the analytic and the open-loop differential methods; on the 3-dof chain also inside the
//! near-singular band (σ < 0.2) alone.
//!
//! ```text
//! cargo run --release -p anfis-ik-fmu --example random_path_errors
//! ```
//!
//! The cost column is wall time per sample of the whole path solve on this machine (a rough
//! figure; the criterion bench `cargo bench -p kinematics --bench ik_refined` is the measured
//! one).

use std::path::Path;
use std::time::Instant;

use kinematics::ik::moving_average;
use kinematics::{
    AnfisIk, Branch, Chain, Differential, IkErrors, IkNetworks, JointTrajectory, TwoDof,
};

const SEEDS: [u64; 4] = [1, 2, 3, 4];
const SECONDS: f64 = 20.0;
const DT: f64 = 1e-3;

#[derive(Clone, Copy, PartialEq)]
enum Method {
    Anfis,
    AnfisMa900,
    AnfisRefined,
    Analytic,
    Differential,
}

impl Method {
    fn label(self) -> &'static str {
        match self {
            Method::Anfis => "anfis",
            Method::AnfisMa900 => "anfis + MA(900) (old default)",
            Method::AnfisRefined => "**anfis_refined (default)**",
            Method::Analytic => "analytic (nearest branch)",
            Method::Differential => "differential, open loop",
        }
    }

    fn solve(self, nets: &IkNetworks, traj: &JointTrajectory) -> Vec<Vec<f64>> {
        let chain = &nets.chain;
        let poses = traj.poses(chain);
        let points: Vec<_> = poses.iter().map(|p| p.translation.vector).collect();
        match self {
            Method::Anfis => AnfisIk::new(nets.clone()).solve_path(&poses, false),
            Method::AnfisRefined => AnfisIk::new(nets.clone()).solve_path(&poses, true),
            Method::AnfisMa900 => {
                let mut out = AnfisIk::new(nets.clone()).solve_path(&poses, false);
                for j in 0..chain.dof() {
                    let col: Vec<f64> = out.iter().map(|q| q[j]).collect();
                    for (q, v) in out.iter_mut().zip(moving_average(&col, 900)) {
                        q[j] = v;
                    }
                }
                out
            }
            Method::Analytic => TwoDof::from_chain(chain)
                .expect("2-dof chain")
                .solve_path(&points, Branch::Nearest)
                .into_iter()
                .map(|q| q.to_vec())
                .collect(),
            Method::Differential => Differential::default().track(chain, &traj.q[0], &points, DT),
        }
    }
}

/// Pools the samples of all paths (optionally only those with σ < 0.2) into one error measure;
/// the step ratio is the worst over the paths.
fn row(nets: &IkNetworks, method: Method, band_only: bool) -> String {
    let chain: &Chain = &nets.chain;
    let dof = chain.dof();
    let mut truth = Vec::new();
    let mut out = Vec::new();
    let mut ratio = vec![0.0f64; dof];
    let mut seconds = 0.0;
    for seed in SEEDS {
        let traj = JointTrajectory::random_smooth(chain, seed, SECONDS, DT);
        let start = Instant::now();
        let q_hat = method.solve(nets, &traj);
        seconds += start.elapsed().as_secs_f64();
        let e = IkErrors::measure(chain, &traj, &q_hat);
        for (r, (a, t)) in ratio
            .iter_mut()
            .zip(e.max_step.iter().zip(&e.true_max_step))
        {
            *r = r.max(a / t);
        }
        for (q, o) in traj.q.into_iter().zip(q_hat) {
            if !band_only || chain.orientation_conditioning(&q) < 0.2 {
                truth.push(q);
                out.push(o);
            }
        }
    }
    let samples = truth.len();
    let pooled = JointTrajectory {
        name: "pooled".into(),
        dt: DT,
        q: truth,
    };
    let e = IkErrors::measure(chain, &pooled, &out);
    let mm = |v: f64| {
        let v = v * 1e3;
        if v >= 0.01 {
            format!("{v:.3}")
        } else {
            format!("{v:.1e}")
        }
    };
    let join = |v: &[f64], f: &dyn Fn(f64) -> String| {
        v.iter().map(|x| f(*x)).collect::<Vec<_>>().join(" / ")
    };
    let per_sample = seconds / (SEEDS.len() as f64 * (SECONDS / DT + 1.0)) * 1e6;
    format!(
        "| {} | {}{} | {samples} | {} | {} | {} | {} | {} |",
        chain.name,
        method.label(),
        if band_only { ", σ < 0.2 only" } else { "" },
        join(&e.cartesian_rmse, &mm),
        mm(e.cartesian_max),
        join(&e.joint_rmse, &|x| format!("{x:.1e}")),
        if band_only {
            "—".into()
        } else {
            join(&ratio, &|x| format!("{x:.2}"))
        },
        if band_only {
            "—".into()
        } else {
            format!("{per_sample:.1}")
        },
    )
}

fn main() -> anyhow::Result<()> {
    let resources = Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    println!(
        "| chain | method | samples | Cartesian RMSE x / y / z [mm] | max \\|Δp\\| [mm] | joint RMSE [rad] | step ratio | wall time per sample [µs] |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for name in anfis_ik_fmu::SHIPPED_CHAINS {
        let nets = IkNetworks::load(&resources.join(anfis_ik_fmu::network_file_name(name)))?;
        let mut methods = vec![Method::Anfis, Method::AnfisMa900, Method::AnfisRefined];
        if nets.chain.dof() == 2 {
            methods.extend([Method::Analytic, Method::Differential]);
        }
        for m in methods {
            println!("{}", row(&nets, m, false));
            if nets.chain.dof() == 3 && m != Method::AnfisMa900 {
                println!("{}", row(&nets, m, true));
            }
        }
    }
    Ok(())
}
