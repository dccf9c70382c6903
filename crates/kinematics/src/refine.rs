//! Levenberg–Marquardt refinement of an inverse-kinematics estimate on the forward kinematics.
//!
//! Why it exists: the ANFIS networks are smooth fits, accurate to ~0.1 mm where they were
//! trained but off by millimetres to centimetres in the 3-dof chain's near-singular band
//! (σ < 0.2, left out of training) and wherever the fit is coarse. The forward kinematics is
//! exact and cheap, so a few damped Gauss–Newton steps from the network's output make the
//! answer exact wherever the pose is reachable, and the network only has to land in the basin
//! of the right solution.
//!
//! The residual is the end-effector position and the end-effector y axis (the orientation the
//! continuous ANFIS inputs carry), `r = [p* − p(q); L·(y* − y(q))]`, with `L` a length that
//! makes an axis error of 1 rad weigh like `L` metres of position. Its Jacobian is analytic:
//! column i is `[z_i × (p − o_i); L·(z_i × y)]` with joint axis `z_i` through `o_i`.
//!
//! * **Damping** (Levenberg): `(JᵀJ + λI)·δ = Jᵀr`, λ divided by 10 after a step that lowers
//!   the cost, multiplied by 10 after one that does not. In a direction the pose does not
//!   determine (singular value ≈ 0) the step is ≈ 0, so the solution keeps the starting
//!   point's value there — which is why the starting point matters (below).
//! * **Joint limits**: every iterate is clamped into the limits, and a joint sitting on a stop
//!   whose gradient pushes it outward is held fixed for that step (a one-step active set), so
//!   an unreachable pose ends at the nearest configuration inside the limits in the weighted
//!   least-squares sense, never outside them.
//! * **Continuity** ([`Refinement::solve`]): the refinement runs twice, from the seed (the
//!   network's output) and from the previous output; of the results that reach the pose, the
//!   one nearest the previous output wins, otherwise the one with the lower residual. So
//!   directions the pose determines badly are resolved continuously, and a seed on the wrong
//!   side of a fold cannot make the output jump.
//!
//! Allocation-free for chains up to [`MAX_DOF`] joints: it runs once per 1 ms control step.

use nalgebra::{Isometry3, Vector3};

use crate::chain::{Chain, Limits};

/// Largest number of joints the refinement handles (fixed-size work arrays).
pub const MAX_DOF: usize = 6;

/// What the refinement should reach: an end-effector position and, optionally, the
/// end-effector y axis (second column of the rotation), both in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// Position \[m\].
    pub position: Vector3<f64>,
    /// Unit y axis, or `None` for a position-only target.
    pub axis: Option<Vector3<f64>>,
}

impl Target {
    /// Position and y axis of an end-effector transform.
    pub fn from_isometry(t: &Isometry3<f64>) -> Self {
        Self {
            position: t.translation.vector,
            axis: Some(t.rotation * Vector3::y()),
        }
    }

    /// Position and a y axis that need not be normalised (it is normalised here). A zero or
    /// non-finite axis — e.g. FMU inputs left unconnected — gives a position-only target.
    pub fn new(position: Vector3<f64>, axis: Vector3<f64>) -> Self {
        let n = axis.norm();
        Self {
            position,
            axis: (n.is_finite() && n > 1e-6).then(|| axis / n),
        }
    }
}

/// How well a configuration reaches a [`Target`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outcome {
    /// `|p* − p(q)|` \[m\].
    pub position_residual: f64,
    /// Angle between the target and the reached y axis \[rad\]; 0 for a position-only target.
    pub axis_residual: f64,
    /// Levenberg–Marquardt trial steps taken (both runs of [`Refinement::solve`]).
    pub iterations: usize,
    /// Position within `reach_tolerance` and axis within `reach_tolerance / axis_length`.
    pub reachable: bool,
}

/// Settings of the refinement (see the module documentation).
///
/// Budget per call: `max_iterations` trial steps from the seed and as many from the previous
/// output; ×4 from the seed at the start of a path; ×4 more for the better run while the pose
/// is out of reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refinement {
    /// Trial steps per run when there is a previous output to start from; the first sample
    /// of a path (no previous output, the seed alone) gets four times as many.
    pub max_iterations: usize,
    /// Weight `L` of the axis residual \[m\]: about the distance from the joint axes to the
    /// end effector (0.25 m on the 3-dof chain, 0.27–0.33 m on the 2-dof chains), so a rotation
    /// moves the position and the axis residual by comparable amounts.
    pub axis_length: f64,
    /// A run stops once the weighted residual is below this \[m\].
    pub tolerance: f64,
    /// Largest weighted residual still reported as reachable \[m\].
    pub reach_tolerance: f64,
}

impl Default for Refinement {
    fn default() -> Self {
        Self {
            max_iterations: 8,
            axis_length: 0.25,
            tolerance: 1e-12,
            reach_tolerance: 1e-5,
        }
    }
}

/// Work arrays of one evaluation: residual, Jacobian (column-major, 6 × n), cost.
struct Eval {
    r: [f64; 6],
    j: [[f64; 6]; MAX_DOF],
    rows: usize,
    cost: f64,
}

impl Refinement {
    fn eval(&self, chain: &Chain, target: &Target, q: &[f64], jacobian: bool) -> Eval {
        let mut origins = [Vector3::zeros(); MAX_DOF];
        let mut axes = [Vector3::zeros(); MAX_DOF];
        let t = chain.fk_with_axes(q, &mut origins, &mut axes);
        let p = t.translation.vector;
        let y = t.rotation * Vector3::y();
        let dp = target.position - p;
        let mut e = Eval {
            r: [dp.x, dp.y, dp.z, 0.0, 0.0, 0.0],
            j: [[0.0; 6]; MAX_DOF],
            rows: 3,
            cost: 0.0,
        };
        if let Some(ys) = target.axis {
            let dy = (ys - y) * self.axis_length;
            e.r[3..6].copy_from_slice(dy.as_slice());
            e.rows = 6;
        }
        e.cost = e.r[..e.rows].iter().map(|v| v * v).sum();
        if jacobian {
            for (i, col) in e.j.iter_mut().enumerate().take(q.len()) {
                let lin = axes[i].cross(&(p - origins[i]));
                col[..3].copy_from_slice(lin.as_slice());
                if e.rows == 6 {
                    let ang = axes[i].cross(&y) * self.axis_length;
                    col[3..6].copy_from_slice(ang.as_slice());
                }
            }
        }
        e
    }

    /// Residuals and reachability of a given configuration (any IK method's output).
    pub fn status(&self, chain: &Chain, target: &Target, q: &[f64]) -> Outcome {
        let t = chain.fk(q);
        let position_residual = (target.position - t.translation.vector).norm();
        let axis_residual = target.axis.map_or(0.0, |ys| {
            let y = t.rotation * Vector3::y();
            ys.cross(&y).norm().atan2(ys.dot(&y))
        });
        Outcome {
            position_residual,
            axis_residual,
            iterations: 0,
            reachable: position_residual <= self.reach_tolerance
                && axis_residual * self.axis_length <= self.reach_tolerance,
        }
    }

    /// Damped Gauss–Newton iterations from `q` (in place, kept inside `limits`); returns the
    /// final cost `|r|²` and the number of trial steps.
    // Index loops read like the matrix algebra they implement.
    #[allow(clippy::needless_range_loop)]
    pub fn refine(
        &self,
        chain: &Chain,
        limits: &[Limits],
        target: &Target,
        q: &mut [f64],
        max_iterations: usize,
    ) -> (f64, usize) {
        let n = q.len();
        assert!(
            n <= MAX_DOF && n == limits.len(),
            "refinement takes up to {MAX_DOF} joints matching the limits"
        );
        for (v, l) in q.iter_mut().zip(limits) {
            *v = if v.is_finite() { l.clamp(*v) } else { l.mid() };
        }
        let mut cur = self.eval(chain, target, q, true);
        let tol2 = self.tolerance * self.tolerance;
        let mut lambda = -1.0;
        let mut trial = [0.0; MAX_DOF];
        let mut steps = 0;
        while steps < max_iterations && cur.cost > tol2 {
            // Normal equations JᵀJ and gradient Jᵀr.
            let mut a = [[0.0; MAX_DOF]; MAX_DOF];
            let mut g = [0.0; MAX_DOF];
            for i in 0..n {
                let ci = &cur.j[i][..cur.rows];
                g[i] = ci.iter().zip(&cur.r).map(|(x, y)| x * y).sum();
                for k in 0..=i {
                    let v: f64 = ci
                        .iter()
                        .zip(&cur.j[k][..cur.rows])
                        .map(|(x, y)| x * y)
                        .sum();
                    a[i][k] = v;
                    a[k][i] = v;
                }
            }
            let scale = (0..n).map(|i| a[i][i]).fold(0.0, f64::max).max(1e-12);
            if lambda < 0.0 {
                lambda = 1e-3 * scale;
            }
            // A joint on a stop that the gradient pushes outward stays there this step.
            let mut free = [true; MAX_DOF];
            for i in 0..n {
                let (l, v) = (limits[i], q[i]);
                free[i] = !((v <= l.lower && g[i] < 0.0) || (v >= l.upper && g[i] > 0.0));
            }
            for i in 0..n {
                for k in 0..n {
                    if !(free[i] && free[k]) {
                        a[i][k] = if i == k { 1.0 } else { 0.0 };
                    }
                }
                if free[i] {
                    a[i][i] += lambda.max(1e-9 * scale);
                } else {
                    g[i] = 0.0;
                }
            }
            steps += 1;
            if !solve_spd(&mut a, &mut g, n) {
                lambda *= 10.0;
                continue;
            }
            for i in 0..n {
                trial[i] = limits[i].clamp(q[i] + g[i]);
            }
            let next = self.eval(chain, target, &trial[..n], true);
            if next.cost.is_finite() && next.cost < cur.cost {
                let moved = (0..n).map(|i| (trial[i] - q[i]).abs()).fold(0.0, f64::max);
                q.copy_from_slice(&trial[..n]);
                cur = next;
                lambda /= 10.0;
                if moved < 1e-15 {
                    break;
                }
            } else {
                lambda *= 10.0;
                if !lambda.is_finite() || lambda > 1e12 * scale {
                    break;
                }
            }
        }
        (cur.cost, steps)
    }

    /// Refined joint angles for `target`, written to `out`: runs from `seed` (e.g. the ANFIS
    /// output) and, when given, from `previous` (the last output), and keeps the reaching
    /// result nearest `previous` (see the module documentation). Never writes a non-finite
    /// value: non-finite seeds start from the range centre.
    pub fn solve(
        &self,
        chain: &Chain,
        limits: &[Limits],
        target: &Target,
        seed: &[f64],
        previous: Option<&[f64]>,
        out: &mut [f64],
    ) -> Outcome {
        let n = out.len();
        let mut a = [0.0; MAX_DOF];
        a[..n].copy_from_slice(&seed[..n]);
        let first_iterations = if previous.is_some() {
            self.max_iterations
        } else {
            4 * self.max_iterations
        };
        let (cost_a, it_a) = self.refine(chain, limits, target, &mut a[..n], first_iterations);
        let mut iterations = it_a;
        let mut best = a;
        if let Some(prev) = previous {
            let mut b = [0.0; MAX_DOF];
            b[..n].copy_from_slice(&prev[..n]);
            let (cost_b, it_b) =
                self.refine(chain, limits, target, &mut b[..n], self.max_iterations);
            iterations += it_b;
            let reach = self.reach_tolerance * self.reach_tolerance;
            let dist =
                |q: &[f64; MAX_DOF]| -> f64 { (0..n).map(|i| (q[i] - prev[i]).powi(2)).sum() };
            let take_b = match (cost_a <= reach, cost_b <= reach) {
                (true, true) => dist(&b) <= dist(&a),
                (false, true) => true,
                (true, false) => false,
                (false, false) => cost_b <= cost_a,
            };
            if take_b {
                best = b;
            }
        }
        // Far from a reachable pose Gauss–Newton converges only linearly: give the better
        // run more steps, so that an unreachable pose ends at the nearest configuration
        // instead of wherever the budget ran out (costs time only while out of reach).
        let best_cost = self.eval(chain, target, &best[..n], false).cost;
        if best_cost > self.reach_tolerance * self.reach_tolerance {
            let (_, it) = self.refine(
                chain,
                limits,
                target,
                &mut best[..n],
                4 * self.max_iterations,
            );
            iterations += it;
        }
        out.copy_from_slice(&best[..n]);
        let mut outcome = self.status(chain, target, out);
        outcome.iterations = iterations;
        outcome
    }
}

/// Solves `a·x = b` in place (`b` becomes `x`) for a symmetric positive-definite `n × n`
/// block by Cholesky; `false` if a pivot is not positive.
#[allow(clippy::needless_range_loop)]
fn solve_spd(a: &mut [[f64; MAX_DOF]; MAX_DOF], b: &mut [f64; MAX_DOF], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j][j];
        for k in 0..j {
            d -= a[j][k] * a[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[j][j] = d;
        for i in j + 1..n {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k];
            }
            a[i][j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i][k] * b[k];
        }
        b[i] = s / a[i][i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k][i] * b[k];
        }
        b[i] = s / a[i][i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Builtin;

    #[test]
    fn cholesky_block_solves_a_small_system() {
        let mut a = [[0.0; MAX_DOF]; MAX_DOF];
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        for i in 0..3 {
            a[i][..3].copy_from_slice(&m[i]);
        }
        let x = [0.3, -1.2, 2.0];
        let mut b = [0.0; MAX_DOF];
        for i in 0..3 {
            b[i] = (0..3).map(|k| m[i][k] * x[k]).sum();
        }
        assert!(solve_spd(&mut a, &mut b, 3));
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14, "{b:?}");
        }
        let mut neg = [[0.0; MAX_DOF]; MAX_DOF];
        neg[0][0] = -1.0;
        assert!(!solve_spd(&mut neg, &mut [1.0; MAX_DOF], 1));
    }

    #[test]
    fn the_analytic_jacobian_matches_central_differences_of_the_residual() {
        let r = Refinement::default();
        for b in [Builtin::ThreeDof, Builtin::TwoDofCaseDh] {
            let chain = b.chain();
            let target = Target::from_isometry(&chain.fk(&chain.mid_configuration()));
            let q: Vec<f64> = chain.mid_configuration().iter().map(|v| v + 0.3).collect();
            let e = r.eval(&chain, &target, &q, true);
            for i in 0..q.len() {
                let h = 1e-6;
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                let (ep, em) = (
                    r.eval(&chain, &target, &qp, false),
                    r.eval(&chain, &target, &qm, false),
                );
                for k in 0..6 {
                    // r = target − f(q), so dr/dq = −J.
                    let fd = -(ep.r[k] - em.r[k]) / (2.0 * h);
                    assert!((fd - e.j[i][k]).abs() < 1e-8, "{b:?} col {i} row {k}");
                }
            }
        }
    }

    #[test]
    fn a_rough_seed_converges_to_the_pose_and_stays_inside_the_limits() {
        let r = Refinement::default();
        let chain = Builtin::ThreeDof.chain();
        let lim = chain.limits();
        // Near the θ2 = 3° stop (σ ≈ 0.04), seed 0.05 rad off on every joint.
        let truth = [0.2, 0.08, 1.0];
        let target = Target::from_isometry(&chain.fk(&truth));
        let seed = [0.25, 0.13, 0.95];
        let mut out = [0.0; 3];
        let o = r.solve(&chain, &lim, &target, &seed, None, &mut out);
        assert!(o.reachable && o.position_residual < 1e-9, "{o:?}");
        for j in 0..3 {
            assert!((out[j] - truth[j]).abs() < 1e-6, "{out:?}");
        }
        // Beyond the upper stop of θ1 the answer sits on the stop.
        let beyond = [lim[0].upper + 0.3, 1.5, 0.5];
        let target = Target::from_isometry(&chain.fk(&beyond));
        let o = r.solve(&chain, &lim, &target, &[0.0, 1.5, 0.5], None, &mut out);
        assert!(!o.reachable && o.position_residual > 1e-2, "{o:?}");
        assert!((out[0] - lim[0].upper).abs() < 1e-12, "{out:?}");
        assert!(out.iter().zip(&lim).all(|(v, l)| l.contains(*v, 0.0)));
    }

    #[test]
    fn a_position_only_target_keeps_the_undetermined_direction_of_the_previous_output() {
        // The 3-dof chain's position fixes two of three angles: the third stays continuous.
        let r = Refinement::default();
        let chain = Builtin::ThreeDof.chain();
        let lim = chain.limits();
        let prev = [0.1, 1.2, 0.4];
        let moved = [0.1005, 1.2005, 0.4005];
        let target = Target::new(chain.position(&moved), Vector3::zeros());
        assert!(target.axis.is_none());
        let mut out = [0.0; 3];
        // A far seed on purpose: the previous output must win.
        let o = r.solve(
            &chain,
            &lim,
            &target,
            &[-0.5, 2.0, 1.5],
            Some(&prev),
            &mut out,
        );
        assert!(o.reachable, "{o:?}");
        let step = (0..3).map(|i| (out[i] - prev[i]).abs()).fold(0.0, f64::max);
        assert!(step < 0.01, "output moved {step} rad from the previous one");
    }
}
