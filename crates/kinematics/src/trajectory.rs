//! Test trajectories (joint space, 1 kHz), training sets from the workspace, and the error
//! metrics of an inverse-kinematics solution against a known trajectory.

use std::path::Path;

use anyhow::{Context, bail};
use nalgebra::{Isometry3, Vector3};
use serde::Serialize;

use crate::anfis::DataSet;
use crate::chain::Chain;
use crate::pose::InputRepr;
use crate::workspace::{self, Sampling};

/// Sample time of the real-time target (1 kHz, §2.3.4).
pub const DT: f64 = 1e-3;

/// A joint-space trajectory sampled every `dt`.
#[derive(Debug, Clone)]
pub struct JointTrajectory {
    /// Name for reports.
    pub name: String,
    /// Sample time \[s\].
    pub dt: f64,
    /// Joint angles per sample \[rad\].
    pub q: Vec<Vec<f64>>,
}

/// Minimum-jerk blend 0 → 1 on τ ∈ [0, 1] (zero velocity and acceleration at both ends).
fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

/// Out-and-back move between two configurations in `seconds`: rest → target (first half),
/// target → rest (second half), each half a minimum-jerk blend, as an exercise repetition.
fn out_and_back(name: &str, from_deg: [f64; 3], to_deg: [f64; 3], seconds: f64) -> JointTrajectory {
    let n = (seconds / DT).round() as usize;
    let q = (0..=n)
        .map(|k| {
            let tau = k as f64 / n as f64;
            let s = if tau <= 0.5 {
                min_jerk(2.0 * tau)
            } else {
                min_jerk(2.0 - 2.0 * tau)
            };
            (0..3)
                .map(|j| (from_deg[j] + (to_deg[j] - from_deg[j]) * s).to_radians())
                .collect()
        })
        .collect();
    JointTrajectory {
        name: name.into(),
        dt: DT,
        q,
    }
}

impl JointTrajectory {
    /// Shoulder abduction test path for the 3-dof chain: 10 s out-and-back from
    /// (θ1, θ2, θ3) = (−20°, 40°, 0°) to (20°, 130°, 90°). All three joints move, θ2 stays
    /// ≥ 37° away from the θ2 = 0 alignment of axes 1 and 3, and every joint keeps ≥ 10° from
    /// its stops. The thesis's recorded paths are not available, so the label follows the
    /// thesis and the end points were chosen for a large, interior, multi-joint sweep.
    pub fn abduction() -> Self {
        out_and_back("abduction", [-20.0, 40.0, 0.0], [20.0, 130.0, 90.0], 10.0)
    }

    /// Shoulder flexion test path for the 3-dof chain: 10 s out-and-back from
    /// (−45°, 50°, 100°) to (30°, 150°, −30°), chosen like [`JointTrajectory::abduction`]
    /// but with θ1 and θ3 moving in opposite directions so the path crosses the other one.
    pub fn flexion() -> Self {
        out_and_back("flexion", [-45.0, 50.0, 100.0], [30.0, 150.0, -30.0], 10.0)
    }

    /// 2-dof test-bench path: 100 s (100 001 samples, as the thesis's 100 000-sample test) of
    /// `θ1 = 12°·sin(2πt/20)`, `θ2 = −12.5° + 15°·sin(2πt/12.5)`, inside ±15° and −30…5°.
    pub fn bench() -> Self {
        Self::lissajous("bench", [0.0, 12.0, 20.0], [-12.5, 15.0, 12.5], 100.0)
    }

    /// 2-dof case-study path: 100 s of `θ1 = 147.5° + 55°·sin(2πt/20)`,
    /// `θ2 = 90° + 85°·sin(2πt/12.5)`, inside 85…210° and −5…185°; it crosses θ2 = 90°, where
    /// the two cosine signs meet and the RPY angles degenerate.
    pub fn case_study() -> Self {
        Self::lissajous("case", [147.5, 55.0, 20.0], [90.0, 85.0, 12.5], 100.0)
    }

    fn lissajous(name: &str, j1: [f64; 3], j2: [f64; 3], seconds: f64) -> Self {
        use std::f64::consts::TAU;
        let n = (seconds / DT).round() as usize;
        let q = (0..=n)
            .map(|k| {
                let t = k as f64 * DT;
                vec![
                    (j1[0] + j1[1] * (TAU * t / j1[2]).sin()).to_radians(),
                    (j2[0] + j2[1] * (TAU * t / j2[2]).sin()).to_radians(),
                ]
            })
            .collect();
        Self {
            name: name.into(),
            dt: DT,
            q,
        }
    }

    /// A random smooth path over the *whole* range of every joint of `chain`, reproducible
    /// from `seed` (ChaCha8): per joint `q = lower + span·(1 − cos u(t))/2` with the phase
    /// `u(t) = u0 + 2π·f0·t + Σ_{k=1..3} a_k·sin(2π·f_k·t + φ_k)`, f0 ∈ [0.05, 0.2] Hz,
    /// a_k ∈ [0.2, 1] rad, f_k ∈ [0.02, 0.1] Hz.
    ///
    /// Why this form: the cosine map covers the range end to end and lingers near both stops
    /// (it is the arcsine distribution in time), so the stops and, on the 3-dof chain, the
    /// near-singular band (θ2 within ≈ 16° of either stop, σ < 0.2) get about 40 % of the
    /// samples, where a uniformly spread path would give them little; the phase never stands
    /// still or reverses (|u̇| ≤ 2π·0.5 rad/s), so every joint keeps sweeping its range, at up to
    /// `span·π/2` rad/s (4.5 rad/s for the 166° of θ2), a fast arm movement.
    pub fn random_smooth(chain: &Chain, seed: u64, seconds: f64, dt: f64) -> Self {
        use rand::{Rng, SeedableRng};
        use std::f64::consts::TAU;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let joints: Vec<_> = chain
            .limits()
            .into_iter()
            .map(|l| {
                let u0: f64 = rng.random_range(0.0..TAU);
                let f0: f64 = rng.random_range(0.05..0.2);
                let terms: Vec<[f64; 3]> = (0..3)
                    .map(|_| {
                        [
                            rng.random_range(0.2..1.0),
                            rng.random_range(0.02..0.1),
                            rng.random_range(0.0..TAU),
                        ]
                    })
                    .collect();
                (l, u0, f0, terms)
            })
            .collect();
        let n = (seconds / dt).round() as usize;
        let q = (0..=n)
            .map(|k| {
                let t = k as f64 * dt;
                joints
                    .iter()
                    .map(|(l, u0, f0, terms)| {
                        let u = u0
                            + TAU * f0 * t
                            + terms
                                .iter()
                                .map(|[a, f, p]| a * (TAU * f * t + p).sin())
                                .sum::<f64>();
                        l.clamp(l.lower + l.span() * 0.5 * (1.0 - u.cos()))
                    })
                    .collect()
            })
            .collect();
        Self {
            name: format!("random-{seed}"),
            dt,
            q,
        }
    }

    /// Built-in by name (`abduction`, `flexion`, `bench`, `case`) or a CSV file whose columns
    /// named `q1…qn` (optionally `q1_rad…`) hold radians; an optional `t` / `t_s` column sets
    /// the sample time from its first two rows.
    pub fn load(name_or_path: &str) -> anyhow::Result<Self> {
        match name_or_path {
            "abduction" => return Ok(Self::abduction()),
            "flexion" => return Ok(Self::flexion()),
            "bench" => return Ok(Self::bench()),
            "case" => return Ok(Self::case_study()),
            _ => {}
        }
        let path = Path::new(name_or_path);
        let mut rd = csv::Reader::from_path(path).with_context(|| {
            format!("`{name_or_path}` is neither a built-in trajectory nor a readable CSV")
        })?;
        let headers = rd.headers()?.clone();
        let mut cols: Vec<(usize, usize)> = Vec::new();
        let mut tcol = None;
        for (c, h) in headers.iter().enumerate() {
            let h = h.trim();
            if h == "t" || h == "t_s" {
                tcol = Some(c);
            } else if let Some(num) = h
                .strip_prefix('q')
                .map(|s| s.trim_end_matches("_rad"))
                .and_then(|s| s.parse::<usize>().ok())
            {
                cols.push((num, c));
            }
        }
        cols.sort_unstable();
        if cols.is_empty() || cols.iter().enumerate().any(|(i, (n, _))| *n != i + 1) {
            bail!("{}: need columns q1, q2, … (radians)", path.display());
        }
        let mut q = Vec::new();
        let mut times = Vec::new();
        for rec in rd.records() {
            let rec = rec?;
            let row = cols
                .iter()
                .map(|(_, c)| rec[*c].trim().parse::<f64>())
                .collect::<Result<Vec<_>, _>>()
                .with_context(|| format!("{}: bad number", path.display()))?;
            if let Some(c) = tcol {
                times.push(rec[c].trim().parse::<f64>()?);
            }
            q.push(row);
        }
        let dt = if times.len() >= 2 {
            times[1] - times[0]
        } else {
            DT
        };
        if dt <= 0.0 || q.is_empty() {
            bail!(
                "{}: empty trajectory or non-increasing time",
                path.display()
            );
        }
        Ok(Self {
            name: path
                .file_stem()
                .map_or("csv".into(), |s| s.to_string_lossy().into_owned()),
            dt,
            q,
        })
    }

    /// End-effector transforms along the path (the IK inputs).
    pub fn poses(&self, chain: &Chain) -> Vec<Isometry3<f64>> {
        self.q.iter().map(|q| chain.fk(q)).collect()
    }

    /// Checks that every sample lies within the chain's limits.
    pub fn check_limits(&self, chain: &Chain) -> anyhow::Result<()> {
        let lim = chain.limits();
        for (k, q) in self.q.iter().enumerate() {
            if q.len() != lim.len() || q.iter().zip(&lim).any(|(v, l)| !l.contains(*v, 1e-9)) {
                bail!(
                    "trajectory {} sample {k} is outside the joint limits of {}",
                    self.name,
                    chain.name
                );
            }
        }
        Ok(())
    }
}

/// Training-set density (thesis §3.3.2: "sds" smaller, more spaced; "bds" bigger, denser).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Density {
    /// Grid step = widest joint range / 18 (10° for the 3-dof chain: 12 × 18 × 19 = 4104 poses).
    Sds,
    /// Grid step = widest joint range / 36 (5° for the 3-dof chain: 23 × 35 × 37 = 29 785 poses).
    Bds,
}

crate::names::named_enum!(Density, "density", { Sds => "sds", Bds => "bds" });

impl Density {
    /// Grid step for a chain \[rad\].
    pub fn step(self, chain: &Chain) -> f64 {
        let widest = chain.limits().iter().map(|l| l.span()).fold(0.0, f64::max);
        widest
            / match self {
                Density::Sds => 18.0,
                Density::Bds => 36.0,
            }
    }
}

/// Workspace samples turned into `(features, joint angle)` pairs for each requested joint.
///
/// Samples whose [`Chain::orientation_conditioning`] is below `min_conditioning` are left out:
/// there the pose barely determines the individual joint angles (near the 3-dof chain's
/// θ2 = 0 alignment, θ1 and θ3 change with slope ~1/σ for a fixed pose), and fitting those
/// steep pieces costs the network accuracy everywhere else. 0 keeps every sample.
pub fn training_sets(
    chain: &Chain,
    sampling: Sampling,
    repr: InputRepr,
    joints: &[usize],
    min_conditioning: f64,
) -> Vec<DataSet> {
    let mut samples = workspace::sample(chain, sampling);
    if min_conditioning > 0.0 {
        samples.retain(|s| chain.orientation_conditioning(&s.q) >= min_conditioning);
    }
    let x: Vec<f64> = samples
        .iter()
        .flat_map(|s| repr.features(&s.pose))
        .collect();
    joints
        .iter()
        .map(|&j| DataSet {
            n_inputs: InputRepr::INPUTS,
            x: x.clone(),
            y: samples.iter().map(|s| s.q[j]).collect(),
        })
        .collect()
}

/// Errors of an IK solution `q_hat` against the trajectory it should reproduce.
#[derive(Debug, Clone, Serialize)]
pub struct IkErrors {
    /// Per-joint RMSE \[rad\].
    pub joint_rmse: Vec<f64>,
    /// Per-joint largest |error| \[rad\].
    pub joint_max: Vec<f64>,
    /// RMSE of FK(q_hat) − FK(q) per axis x, y, z \[m\].
    pub cartesian_rmse: [f64; 3],
    /// Largest Euclidean position error \[m\].
    pub cartesian_max: f64,
    /// Per joint: largest |q̂(k+1) − q̂(k)| \[rad\].
    pub max_step: Vec<f64>,
    /// Per joint: largest |q(k+1) − q(k)| of the true trajectory \[rad\].
    pub true_max_step: Vec<f64>,
}

impl IkErrors {
    /// Compares a solution with the trajectory on `chain`.
    pub fn measure(chain: &Chain, truth: &JointTrajectory, q_hat: &[Vec<f64>]) -> Self {
        assert_eq!(
            truth.q.len(),
            q_hat.len(),
            "solution and trajectory lengths differ"
        );
        let dof = chain.dof();
        let n = q_hat.len().max(1) as f64;
        let mut joint_sq = vec![0.0; dof];
        let mut joint_max = vec![0.0f64; dof];
        let mut cart_sq = [0.0; 3];
        let mut cart_max = 0.0f64;
        for (q, qh) in truth.q.iter().zip(q_hat) {
            for j in 0..dof {
                let e = qh[j] - q[j];
                joint_sq[j] += e * e;
                joint_max[j] = joint_max[j].max(e.abs());
            }
            let d: Vector3<f64> = chain.position(qh) - chain.position(q);
            for k in 0..3 {
                cart_sq[k] += d[k] * d[k];
            }
            cart_max = cart_max.max(d.norm());
        }
        let steps = |qs: &[Vec<f64>]| {
            (0..dof)
                .map(|j| {
                    qs.windows(2)
                        .map(|w| (w[1][j] - w[0][j]).abs())
                        .fold(0.0, f64::max)
                })
                .collect::<Vec<_>>()
        };
        Self {
            joint_rmse: joint_sq.iter().map(|s| (s / n).sqrt()).collect(),
            joint_max,
            cartesian_rmse: cart_sq.map(|s| (s / n).sqrt()),
            cartesian_max: cart_max,
            max_step: steps(q_hat),
            true_max_step: steps(&truth.q),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Builtin;

    #[test]
    fn built_in_trajectories_respect_their_chains_and_are_smooth() {
        let three = Builtin::ThreeDof.chain();
        for t in [JointTrajectory::abduction(), JointTrajectory::flexion()] {
            t.check_limits(&three).unwrap();
            assert_eq!(t.q.len(), 10_001);
            assert!(
                (t.q[0][1] - t.q[t.q.len() - 1][1]).abs() < 1e-12,
                "out and back"
            );
        }
        JointTrajectory::bench()
            .check_limits(&Builtin::TwoDofBenchDh.chain())
            .unwrap();
        JointTrajectory::case_study()
            .check_limits(&Builtin::TwoDofCaseDh.chain())
            .unwrap();
        assert!(
            JointTrajectory::abduction()
                .check_limits(&Builtin::TwoDofBenchDh.chain())
                .is_err()
        );
    }

    #[test]
    fn errors_of_the_truth_are_zero_and_of_an_offset_are_the_offset() {
        let chain = Builtin::TwoDofBenchDh.chain();
        let mut t = JointTrajectory::bench();
        t.q.truncate(1000);
        let e = IkErrors::measure(&chain, &t, &t.q);
        assert!(e.joint_rmse.iter().all(|v| *v == 0.0) && e.cartesian_max == 0.0);
        let shifted: Vec<Vec<f64>> = t.q.iter().map(|q| vec![q[0] + 1e-3, q[1]]).collect();
        let e = IkErrors::measure(&chain, &t, &shifted);
        assert!((e.joint_rmse[0] - 1e-3).abs() < 1e-12 && e.joint_rmse[1] == 0.0);
        assert!((e.max_step[0] - e.true_max_step[0]).abs() < 1e-12);
    }

    #[test]
    fn conditioning_filter_drops_only_the_near_singular_band() {
        let chain = Builtin::ThreeDof.chain();
        let grid = Sampling::Grid {
            step: 10f64.to_radians(),
        };
        let all = training_sets(&chain, grid, InputRepr::Continuous, &[1], 0.0);
        let kept = training_sets(&chain, grid, InputRepr::Continuous, &[1], 0.2);
        assert_eq!(all[0].len(), 12 * 18 * 19);
        assert!(kept[0].len() < all[0].len() && kept[0].len() > all[0].len() / 2);
        // The dropped samples are the small-θ2 ones (joint 2 is the target here).
        let min_kept = kept[0].y.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            min_kept > 15f64.to_radians(),
            "smallest kept θ2 {}",
            min_kept.to_degrees()
        );
        for theta2 in [90f64, 150.0] {
            assert!(
                kept[0]
                    .y
                    .iter()
                    .any(|y| (y - theta2.to_radians()).abs() < 0.1)
            );
        }
    }

    #[test]
    fn random_smooth_paths_cover_the_ranges_and_are_reproducible() {
        let chain = Builtin::ThreeDof.chain();
        let lim = chain.limits();
        let t = JointTrajectory::random_smooth(&chain, 4, 30.0, DT);
        assert_eq!(t.q.len(), 30_001);
        t.check_limits(&chain).unwrap();
        assert_eq!(t.q, JointTrajectory::random_smooth(&chain, 4, 30.0, DT).q);
        assert_ne!(t.q, JointTrajectory::random_smooth(&chain, 5, 30.0, DT).q);
        for (j, l) in lim.iter().enumerate() {
            let lo = t.q.iter().map(|q| q[j]).fold(f64::INFINITY, f64::min);
            let hi = t.q.iter().map(|q| q[j]).fold(f64::NEG_INFINITY, f64::max);
            assert!(lo - l.lower < 0.01 * l.span() && l.upper - hi < 0.01 * l.span());
        }
        // Smooth at 1 kHz: no step above span·π/2 rad/s · dt.
        for w in t.q.windows(2) {
            for j in 0..3 {
                assert!((w[1][j] - w[0][j]).abs() <= lim[j].span() * 1.6 * DT);
            }
        }
        let band =
            t.q.iter()
                .filter(|q| chain.orientation_conditioning(q) < 0.2)
                .count() as f64
                / t.q.len() as f64;
        assert!(band > 0.2 && band < 0.6, "near-singular share {band}");
    }

    #[test]
    fn csv_trajectories_load_with_time_column() {
        let dir = std::env::temp_dir().join(format!("kin-traj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        std::fs::write(&path, "t_s,q2_rad,q1_rad\n0,0.1,0.2\n0.002,0.11,0.21\n").unwrap();
        let t = JointTrajectory::load(path.to_str().unwrap()).unwrap();
        assert_eq!(t.q, vec![vec![0.2, 0.1], vec![0.21, 0.11]]);
        assert!((t.dt - 0.002).abs() < 1e-15);
        std::fs::write(&path, "a,b\n1,2\n").unwrap();
        assert!(JointTrajectory::load(path.to_str().unwrap()).is_err());
    }
}
