//! ANFIS + Levenberg–Marquardt refinement on random smooth paths over the whole joint ranges
//! (near-singular band and stops included), with deliberately rough networks (a few epochs on
//! a coarse grid, seconds to train): the refinement must reach the targets whatever
//! the seed's accuracy — Cartesian RMSE ≤ 0.01 mm per axis, max ≤ 0.1 mm, no output step
//! above twice the path's own largest step — and an unreachable pose must give the nearest
//! configuration inside the limits with a clear status and no NaN.

use kinematics::anfis::{self, FORMAT_VERSION, IkNetworks, TrainOptions};
use kinematics::refine::Target;
use kinematics::trajectory::{DT, training_sets};
use kinematics::workspace::Sampling;
use kinematics::{AnfisIk, Builtin, IkErrors, InputRepr, JointTrajectory};
use nalgebra::{Isometry3, Translation3, Vector3};

fn rough_networks(b: Builtin, step_deg: f64, epochs: usize) -> IkNetworks {
    let chain = b.chain();
    let joints: Vec<usize> = (0..chain.dof()).collect();
    let sets = training_sets(
        &chain,
        Sampling::Grid {
            step: step_deg.to_radians(),
        },
        InputRepr::Continuous,
        &joints,
        0.2,
    );
    let opts = TrainOptions {
        epochs,
        ..Default::default()
    };
    IkNetworks {
        format_version: FORMAT_VERSION,
        chain,
        repr: InputRepr::Continuous,
        joints: sets
            .iter()
            .zip(&joints)
            .map(|(s, &j)| (j, anfis::train(s, None, &opts, |_| {}).unwrap().0))
            .collect(),
    }
}

/// Worst figures over three 20 s random paths: (RMSE per axis, max |Δp|, step ratio, share of
/// samples with σ < 0.2, plain-ANFIS max |Δp|).
fn run(b: Builtin, nets: IkNetworks) -> ([f64; 3], f64, f64, f64, f64) {
    let chain = b.chain();
    let mut ik = AnfisIk::new(nets);
    let (mut rmse, mut max, mut ratio, mut band, mut plain_max) =
        ([0.0f64; 3], 0.0f64, 0.0f64, 0.0, 0.0f64);
    for seed in [11, 12, 13] {
        let traj = JointTrajectory::random_smooth(&chain, seed, 20.0, DT);
        let poses = traj.poses(&chain);
        let refined = ik.solve_path(&poses, true);
        assert!(refined.iter().flatten().all(|v| v.is_finite()));
        let e = IkErrors::measure(&chain, &traj, &refined);
        for (r, e) in rmse.iter_mut().zip(e.cartesian_rmse) {
            *r = r.max(e);
        }
        max = max.max(e.cartesian_max);
        for (a, t) in e.max_step.iter().zip(&e.true_max_step) {
            ratio = ratio.max(a / t);
        }
        band = traj
            .q
            .iter()
            .filter(|q| chain.orientation_conditioning(q) < 0.2)
            .count() as f64
            / traj.q.len() as f64;
        let plain = ik.solve_path(&poses, false);
        plain_max = plain_max.max(IkErrors::measure(&chain, &traj, &plain).cartesian_max);
    }
    (rmse, max, ratio, band, plain_max)
}

fn check(b: Builtin, nets: IkNetworks) {
    let (rmse, max, ratio, band, plain_max) = run(b, nets);
    println!(
        "{b:?}: RMSE {rmse:?} m, max {max:e} m, step ratio {ratio:.3}, σ<0.2 share {band:.2}, plain ANFIS max {plain_max:e} m"
    );
    assert!(rmse.iter().all(|&r| r <= 1e-5), "{b:?}: RMSE {rmse:?} m");
    assert!(max <= 1e-4, "{b:?}: max |Δp| {max} m");
    assert!(ratio <= 2.0, "{b:?}: step ratio {ratio}");
    // The seeds are rough on purpose: the refinement, not the network, meets the targets.
    assert!(
        plain_max > 10.0 * max,
        "{b:?}: plain ANFIS max {plain_max} m"
    );
}

#[test]
fn refined_rough_networks_meet_the_targets_on_random_three_dof_paths() {
    let b = Builtin::ThreeDof;
    let (_, _, _, band, _) = run(b, rough_networks(b, 30.0, 2));
    assert!(band > 0.2, "the paths visit the near-singular band: {band}");
    check(b, rough_networks(b, 30.0, 2));
}

#[test]
fn refined_rough_networks_meet_the_targets_on_random_two_dof_paths() {
    for b in [Builtin::TwoDofCaseDh, Builtin::TwoDofBenchDh] {
        let step = kinematics::Density::Sds.step(&b.chain()).to_degrees() * 2.0;
        check(b, rough_networks(b, step, 2));
    }
}

#[test]
fn an_unreachable_pose_gives_the_nearest_configuration_and_says_so() {
    let chain = Builtin::ThreeDof.chain();
    let lim = chain.limits();
    let nets = rough_networks(Builtin::ThreeDof, 30.0, 2);
    let mut ik = AnfisIk::new(nets);
    let mut q = [0.0; 3];
    let good = chain.fk(&[0.1, 1.2, 0.4]);
    let o = ik.solve_refined_into(&good, None, &mut q);
    assert!(o.reachable && o.position_residual < 1e-9, "{o:?}");
    let prev = q;
    // 0.5 m beyond the sphere the chain's tool moves on, and a pose far away.
    for shift in [
        Vector3::new(0.3, -0.4, 0.0),
        Vector3::new(50.0, -80.0, 30.0),
    ] {
        let far = Isometry3::from_parts(
            Translation3::from(good.translation.vector + shift),
            good.rotation,
        );
        let o = ik.solve_refined_into(&far, Some(&prev), &mut q);
        assert!(!o.reachable, "{o:?}");
        assert!(q.iter().all(|v| v.is_finite()) && o.position_residual.is_finite());
        assert!(
            q.iter().zip(&lim).all(|(v, l)| l.contains(*v, 0.0)),
            "{q:?}"
        );
        // Nearest: no configuration on a 6° grid over the ranges does better (weighted).
        let r = ik.refinement;
        let cost = |q: &[f64]| {
            let s = r.status(&chain, &Target::from_isometry(&far), q);
            let t = chain.fk(q);
            let dy = far.rotation * Vector3::y() - t.rotation * Vector3::y();
            s.position_residual.powi(2) + (r.axis_length * dy.norm()).powi(2)
        };
        let got = cost(&q);
        let mut best_grid = f64::INFINITY;
        let n = 30;
        for i in 0..=n {
            for j in 0..=n {
                for k in 0..=n {
                    let g = [
                        lim[0].lower + lim[0].span() * i as f64 / n as f64,
                        lim[1].lower + lim[1].span() * j as f64 / n as f64,
                        lim[2].lower + lim[2].span() * k as f64 / n as f64,
                    ];
                    best_grid = best_grid.min(cost(&g));
                }
            }
        }
        assert!(got <= best_grid * (1.0 + 1e-9), "{got} vs grid {best_grid}");
    }
}
