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
//! * **Stopping**: below `tolerance`, or once the residual is orthogonal to the free Jacobian
//!   columns (`stationarity`): the least-squares optimum of a target no configuration reaches
//!   exactly, e.g. position and axis interpolated separately between path rows. Without the
//!   second test such a target spent the whole budget on rejected steps at every call.
//! * **Continuity** ([`Refinement::solve_with`]): the refinement runs from the previous output
//!   and, unless that run settles close by on a reaching result (continuation: smooth tracking,
//!   two Gauss–Newton steps, the seed never computed), also from the seed (the network's
//!   output); of the results that reach the pose, the one nearest the previous output wins,
//!   otherwise the one with the lower residual. So directions the pose determines badly are
//!   resolved continuously, and a seed on the wrong side of a fold cannot make the output jump.
//!
//! Allocation-free for chains up to [`MAX_DOF`] joints: it runs once per 1 ms control step.

use nalgebra::{Isometry3, Vector3};

use crate::chain::{JointFrames, Limits};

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
    /// Levenberg–Marquardt trial steps taken (all runs of [`Refinement::solve`]).
    pub iterations: usize,
    /// Position within `reach_tolerance` and axis within `reach_tolerance / axis_length`.
    pub reachable: bool,
    /// The seed was asked for and refined; `false` when the continuation from the previous
    /// output was accepted on its own (see [`Refinement::solve_with`]).
    pub seeded: bool,
    /// The output is a fixed point of [`Refinement::solve_with`] for this target: its final
    /// evaluation passed the convergence tests and it reaches the pose, so a call with the
    /// same target and this output as `previous` returns it unchanged, without the seed.
    pub fixed_point: bool,
}

/// Settings of the refinement (see the module documentation).
///
/// Budget per call: `max_iterations` trial steps from the previous output and as many from
/// the seed (×4 from the seed at the start of a path), ×4 more for the better run while the
/// pose is out of reach. A run stops early once it has converged (`tolerance`,
/// `stationarity`), so the budget is spent only where the iteration does not settle.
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
    /// A run also stops once the residual is orthogonal to the Jacobian within this cosine,
    /// `|J_iᵀ r| ≤ stationarity · |J_i| · |r|` for every joint not held on a stop: the
    /// least-squares optimum of a target that no configuration reaches exactly — position
    /// and axis interpolated separately between path rows, rounded inputs, a pose out of
    /// reach. There the residual cannot fall below `tolerance`, and without this test every
    /// run would spend its whole budget on rejected steps. At the stop the distance from
    /// the optimum is below `stationarity · κ · |r|` in the residual's metric (κ the
    /// Jacobian's condition number, < 100 on the shipped chains).
    pub stationarity: f64,
    /// Largest weighted residual still reported as reachable \[m\].
    pub reach_tolerance: f64,
    /// Continuation: a run from the previous output that converges to a reaching result no
    /// farther than this from the previous output (largest joint move \[rad\]) is accepted
    /// without the seed; larger moves, non-convergence and unreachable poses fall back to
    /// both runs (see [`Refinement::solve_with`]).
    pub continuation_step: f64,
}

impl Default for Refinement {
    fn default() -> Self {
        Self {
            max_iterations: 8,
            axis_length: 0.25,
            tolerance: 1e-12,
            stationarity: 1e-7,
            reach_tolerance: 1e-5,
            continuation_step: 0.1,
        }
    }
}

/// Work arrays of one evaluation: residual, Jacobian (column-major, 6 × n: all six rows,
/// also for a position-only target, so that it does not depend on the target), cost, and
/// the reached position and y axis.
#[derive(Clone, Copy)]
struct Eval {
    r: [f64; 6],
    j: [[f64; 6]; MAX_DOF],
    rows: usize,
    cost: f64,
    p: Vector3<f64>,
    y: Vector3<f64>,
}

/// Result of one damped Gauss–Newton run ([`Refinement::refine`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    /// Final cost `|r|²` \[m²\].
    pub cost: f64,
    /// Trial steps taken.
    pub steps: usize,
    /// The final point passed a convergence test (residual below `tolerance`, or residual
    /// orthogonal to the free Jacobian columns); `false` when the budget or the damping ran
    /// out, or steps fell below rounding first.
    pub converged: bool,
}

/// Initial Levenberg damping relative to the largest diagonal entry of `JᵀJ`: from a seed
/// (possibly far off) the first steps are cautious; from the previous output, a short
/// distance away along a path, nearly plain Gauss–Newton, which converges quadratically
/// (rejected steps raise the damping as usual).
const DAMPING_FROM_SEED: f64 = 1e-3;
const DAMPING_FROM_PREVIOUS: f64 = 1e-6;

/// The forward kinematics and Jacobian of the configuration a
/// [`Refinement::solve_with_memo`] call returned. The next call along a path starts its
/// continuation run from exactly that configuration (`previous`), so its first evaluation
/// needs only the residual against the new target — one forward kinematics saved per call
/// (of about three along a smooth path) — with the same result to the bit.
///
/// Valid for one chain: start from `FrameMemo::default()` again when the chain changes.
/// It is looked up by the configuration's bits and the axis weight, so a stale memo is
/// never used for another configuration.
#[derive(Clone, Copy, Default)]
pub struct FrameMemo {
    entry: Option<MemoEntry>,
}

#[derive(Clone, Copy)]
struct MemoEntry {
    q: [f64; MAX_DOF],
    n: usize,
    axis_length: f64,
    p: Vector3<f64>,
    y: Vector3<f64>,
    j: [[f64; 6]; MAX_DOF],
}

impl std::fmt::Debug for FrameMemo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.entry {
            Some(e) => write!(f, "FrameMemo({:?})", &e.q[..e.n]),
            None => f.write_str("FrameMemo(empty)"),
        }
    }
}

impl FrameMemo {
    /// The memorised evaluation of `q` (bit for bit) under `axis_length`.
    fn lookup(&self, q: &[f64], axis_length: f64) -> Option<&MemoEntry> {
        self.entry.as_ref().filter(|e| {
            e.n == q.len()
                && e.axis_length.to_bits() == axis_length.to_bits()
                && e.q[..e.n]
                    .iter()
                    .zip(q)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
        })
    }

    /// Overwrites the entry in place, copying only the `q.len()` Jacobian columns there are
    /// (the others are never read: a lookup matches the joint count).
    #[inline]
    fn store(&mut self, q: &[f64], axis_length: f64, e: &Eval) {
        let n = q.len();
        let m = self.entry.get_or_insert(MemoEntry {
            q: [0.0; MAX_DOF],
            n,
            axis_length,
            p: e.p,
            y: e.y,
            j: [[0.0; 6]; MAX_DOF],
        });
        m.q[..n].copy_from_slice(q);
        (m.n, m.axis_length, m.p, m.y) = (n, axis_length, e.p, e.y);
        m.j[..n].copy_from_slice(&e.j[..n]);
    }
}

/// An evaluation buffer before its first use (zero Jacobian columns beyond the joints).
const EMPTY_EVAL: Eval = Eval {
    r: [0.0; 6],
    j: [[0.0; 6]; MAX_DOF],
    rows: 0,
    cost: 0.0,
    p: Vector3::new(0.0, 0.0, 0.0),
    y: Vector3::new(0.0, 0.0, 0.0),
};

impl Refinement {
    fn eval(&self, chain: &impl JointFrames, target: &Target, q: &[f64], jacobian: bool) -> Eval {
        let mut e = EMPTY_EVAL;
        self.eval_into(chain, target, q, jacobian, &mut e);
        e
    }

    /// [`Refinement::eval`] written into `e` in place: the run keeps two buffers and swaps
    /// their roles on an accepted step instead of copying 400 bytes. Without `jacobian` the
    /// columns are left as they were (no caller reads them then); with it the first
    /// `q.len()` columns are written and the others stay as they were (zero).
    #[inline(always)]
    fn eval_into(
        &self,
        chain: &impl JointFrames,
        target: &Target,
        q: &[f64],
        jacobian: bool,
        e: &mut Eval,
    ) {
        let mut origins = [Vector3::zeros(); MAX_DOF];
        let mut axes = [Vector3::zeros(); MAX_DOF];
        let (p, rot) = chain.frames(q, &mut origins, &mut axes);
        let y = rot.column(1).into_owned();
        if jacobian {
            for (i, col) in e.j.iter_mut().enumerate().take(q.len()) {
                let lin = axes[i].cross(&(p - origins[i]));
                col[..3].copy_from_slice(lin.as_slice());
                let ang = axes[i].cross(&y) * self.axis_length;
                col[3..6].copy_from_slice(ang.as_slice());
            }
        }
        e.p = p;
        e.y = y;
        self.residual_into(target, e);
    }

    /// Residual and cost of an evaluation whose position, y axis and Jacobian are set.
    #[inline(always)]
    fn residual_into(&self, target: &Target, e: &mut Eval) {
        let dp = target.position - e.p;
        e.r = [dp.x, dp.y, dp.z, 0.0, 0.0, 0.0];
        e.rows = 3;
        if let Some(ys) = target.axis {
            let dy = (ys - e.y) * self.axis_length;
            e.r[3..6].copy_from_slice(dy.as_slice());
            e.rows = 6;
        }
        e.cost = e.r[..e.rows].iter().map(|v| v * v).sum();
    }

    /// Residuals and reachability from a reached position and y axis.
    fn outcome(&self, target: &Target, p: &Vector3<f64>, y: &Vector3<f64>) -> Outcome {
        let position_residual = (target.position - p).norm();
        let axis_residual = target
            .axis
            .map_or(0.0, |ys| ys.cross(y).norm().atan2(ys.dot(y)));
        Outcome {
            position_residual,
            axis_residual,
            iterations: 0,
            reachable: position_residual <= self.reach_tolerance
                && axis_residual * self.axis_length <= self.reach_tolerance,
            seeded: false,
            fixed_point: false,
        }
    }

    /// Residuals and reachability of a given configuration (any IK method's output).
    pub fn status(&self, chain: &impl JointFrames, target: &Target, q: &[f64]) -> Outcome {
        let e = self.eval(chain, target, q, false);
        self.outcome(target, &e.p, &e.y)
    }

    /// Damped Gauss–Newton iterations from `q` (in place, kept inside `limits`); returns the
    /// final cost `|r|²` and the number of trial steps.
    pub fn refine(
        &self,
        chain: &impl JointFrames,
        limits: &[Limits],
        target: &Target,
        q: &mut [f64],
        max_iterations: usize,
    ) -> (f64, usize) {
        let (run, _) = self.run(
            chain,
            limits,
            target,
            q,
            max_iterations,
            DAMPING_FROM_SEED,
            None,
        );
        (run.cost, run.steps)
    }

    /// [`Refinement::refine`] with the convergence flag, the initial damping (relative to the
    /// largest diagonal entry of `JᵀJ`) and the final evaluation; `memo` may hold the
    /// starting point's forward kinematics.
    // The arguments are the run's.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &self,
        chain: &impl JointFrames,
        limits: &[Limits],
        target: &Target,
        q: &mut [f64],
        max_iterations: usize,
        initial_damping: f64,
        memo: Option<&FrameMemo>,
    ) -> (Run, Eval) {
        let mut evals = [EMPTY_EVAL; 2];
        let (run, c) = self.run_in(
            chain,
            limits,
            target,
            q,
            max_iterations,
            initial_damping,
            memo,
            &mut evals,
        );
        (run, evals[c])
    }

    /// [`Refinement::run`] with the evaluation buffers given: the final evaluation is
    /// `evals[i]` for the returned `i` (no copy of it on the path of a tracking call).
    #[allow(clippy::too_many_arguments)]
    fn run_in(
        &self,
        chain: &impl JointFrames,
        limits: &[Limits],
        target: &Target,
        q: &mut [f64],
        max_iterations: usize,
        initial_damping: f64,
        memo: Option<&FrameMemo>,
        evals: &mut [Eval; 2],
    ) -> (Run, usize) {
        // One copy of the body per joint count of the shipped chains, with the count a
        // constant: every loop over the joints (normal equations, Cholesky, Jacobian
        // columns) unrolls and the work arrays stay in registers. The arithmetic and its
        // order are the same in every copy, so the results are too, to the bit.
        match q.len() {
            3 => self.run_n(
                chain,
                limits,
                target,
                q,
                max_iterations,
                initial_damping,
                memo,
                evals,
                3,
            ),
            2 => self.run_n(
                chain,
                limits,
                target,
                q,
                max_iterations,
                initial_damping,
                memo,
                evals,
                2,
            ),
            n => self.run_n(
                chain,
                limits,
                target,
                q,
                max_iterations,
                initial_damping,
                memo,
                evals,
                n,
            ),
        }
    }

    /// The body of [`Refinement::run`] for `n = q.len()` joints.
    // Index loops read like the matrix algebra they implement; the arguments are the run's.
    #[allow(clippy::needless_range_loop, clippy::too_many_arguments)]
    #[inline(always)]
    fn run_n(
        &self,
        chain: &impl JointFrames,
        limits: &[Limits],
        target: &Target,
        q: &mut [f64],
        max_iterations: usize,
        initial_damping: f64,
        memo: Option<&FrameMemo>,
        evals: &mut [Eval; 2],
        n: usize,
    ) -> (Run, usize) {
        assert!(
            n <= MAX_DOF && n == q.len() && n == limits.len(),
            "refinement takes up to {MAX_DOF} joints matching the limits"
        );
        let (q, limits) = (&mut q[..n], &limits[..n]);
        for (v, l) in q.iter_mut().zip(limits) {
            *v = if v.is_finite() { l.clamp(*v) } else { l.mid() };
        }
        // `evals[c]` is the current point's evaluation, the other buffer the trial's.
        let mut c = 0;
        match memo.and_then(|m| m.lookup(q, self.axis_length)) {
            Some(m) => {
                (evals[0].p, evals[0].y) = (m.p, m.y);
                evals[0].j[..n].copy_from_slice(&m.j[..n]);
                self.residual_into(target, &mut evals[0]);
            }
            None => self.eval_into(chain, target, q, true, &mut evals[0]),
        }
        let tol2 = self.tolerance * self.tolerance;
        // Rounding of the residual: the FK's coordinates carry tens of ulps after the chain
        // of link products (measured: the gradient stalls at |J_iᵀr|/|J_i| ≈ 1e-15 m on the
        // 3-dof chain). Below this no column sees the residual, whatever its size.
        let floor = 64.0 * f64::EPSILON * (target.position.norm() + self.axis_length);
        let mut lambda = -1.0;
        let mut trial = [0.0; MAX_DOF];
        let mut steps = 0;
        let mut converged = false;
        loop {
            let cur = &evals[c];
            if cur.cost <= tol2 {
                converged = true;
                break;
            }
            if steps >= max_iterations {
                break;
            }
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
                lambda = initial_damping * scale;
            }
            // A joint on a stop that the gradient pushes outward stays there this step.
            let mut free = [true; MAX_DOF];
            for i in 0..n {
                let (l, v) = (limits[i], q[i]);
                free[i] = !((v <= l.lower && g[i] < 0.0) || (v >= l.upper && g[i] > 0.0));
            }
            // Stationary (the optimality condition of the bounded least-squares problem): no
            // free joint's column sees the residual beyond `stationarity` and rounding.
            let seen = self.stationarity * cur.cost.sqrt() + floor;
            if (0..n).all(|i| !free[i] || g[i] * g[i] <= a[i][i] * seen * seen) {
                converged = true;
                break;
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
            let cur_cost = cur.cost;
            let next = &mut evals[1 - c];
            self.eval_into(chain, target, &trial[..n], true, next);
            if next.cost.is_finite() && next.cost < cur_cost {
                let moved = (0..n).map(|i| (trial[i] - q[i]).abs()).fold(0.0, f64::max);
                q.copy_from_slice(&trial[..n]);
                c = 1 - c;
                lambda /= 10.0;
                if moved < 1e-15 {
                    // Steps below rounding: nothing left to gain, although the tests above
                    // did not pass (so the point is not reported as converged).
                    break;
                }
            } else {
                lambda *= 10.0;
                if !lambda.is_finite() || lambda > 1e12 * scale {
                    break;
                }
            }
        }
        let run = Run {
            cost: evals[c].cost,
            steps,
            converged,
        };
        (run, c)
    }

    /// Refined joint angles for `target`, written to `out`, from `seed` (e.g. the ANFIS
    /// output) and, when given, `previous` (the last output); see
    /// [`Refinement::solve_with`], which asks for the seed only when it is needed.
    pub fn solve(
        &self,
        chain: &impl JointFrames,
        limits: &[Limits],
        target: &Target,
        seed: &[f64],
        previous: Option<&[f64]>,
        out: &mut [f64],
    ) -> Outcome {
        let n = out.len();
        self.solve_with(
            chain,
            limits,
            target,
            |s| s.copy_from_slice(&seed[..n]),
            previous,
            out,
        )
    }

    /// Refined joint angles for `target`, written to `out`. Never writes a non-finite value:
    /// non-finite seeds start from the range centre.
    ///
    /// * **Continuation** (with `previous`, the last output along a path): a run from
    ///   `previous` first. If it converges, reaches the pose and moves no joint farther than
    ///   `continuation_step`, it is the answer and `seed` is never called — the common case
    ///   of smooth tracking, where a couple of Gauss–Newton steps suffice and the network
    ///   evaluation would be wasted.
    /// * **Otherwise** (first sample, a jump, near-singular stretches where the short run
    ///   does not settle, an unreachable pose): `seed` writes the seed (e.g. evaluates the
    ///   networks) and a run starts from it; of the results that reach the pose, the one
    ///   nearest `previous` wins, otherwise the one with the lower residual, which gets ×4
    ///   the budget more if it has not converged (see the module documentation).
    ///
    /// Both branches give the answer the two-run rule would give: inside the limits the
    /// shipped chains have one solution per reachable pose with its axis, so a reaching run
    /// from `previous` that stayed close is the result nearest `previous`.
    pub fn solve_with(
        &self,
        chain: &impl JointFrames,
        limits: &[Limits],
        target: &Target,
        seed: impl FnOnce(&mut [f64]),
        previous: Option<&[f64]>,
        out: &mut [f64],
    ) -> Outcome {
        let mut memo = FrameMemo::default();
        self.solve_with_memo(chain, limits, target, seed, previous, out, &mut memo)
    }

    /// [`Refinement::solve_with`] for a caller that tracks a path and keeps a [`FrameMemo`]
    /// for `chain` between the calls: the run from `previous` (the last call's output)
    /// starts from the memorised evaluation instead of the forward kinematics, and the memo
    /// is left holding this call's output. Same results as `solve_with` to the bit.
    // The arguments are `solve_with`'s and the memo.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_with_memo(
        &self,
        chain: &impl JointFrames,
        limits: &[Limits],
        target: &Target,
        seed: impl FnOnce(&mut [f64]),
        previous: Option<&[f64]>,
        out: &mut [f64],
        memo: &mut FrameMemo,
    ) -> Outcome {
        let n = out.len();
        let reach = self.reach_tolerance * self.reach_tolerance;
        let mut iterations = 0;
        let mut from_previous = None;
        if let Some(prev) = previous {
            let mut b = [0.0; MAX_DOF];
            b[..n].copy_from_slice(&prev[..n]);
            let mut evals = [EMPTY_EVAL; 2];
            let (run, c) = self.run_in(
                chain,
                limits,
                target,
                &mut b[..n],
                self.max_iterations,
                DAMPING_FROM_PREVIOUS,
                Some(memo),
                &mut evals,
            );
            let e = &evals[c];
            iterations += run.steps;
            let moved = (0..n).map(|i| (b[i] - prev[i]).abs()).fold(0.0, f64::max);
            if run.converged && run.cost <= reach && moved <= self.continuation_step {
                out.copy_from_slice(&b[..n]);
                memo.store(out, self.axis_length, e);
                let mut outcome = self.outcome(target, &e.p, &e.y);
                outcome.iterations = iterations;
                outcome.fixed_point = true;
                return outcome;
            }
            from_previous = Some((b, run, *e));
        }
        let mut a = [0.0; MAX_DOF];
        seed(&mut a[..n]);
        let first_iterations = if previous.is_some() {
            self.max_iterations
        } else {
            4 * self.max_iterations
        };
        let (run_a, e_a) = self.run(
            chain,
            limits,
            target,
            &mut a[..n],
            first_iterations,
            DAMPING_FROM_SEED,
            None,
        );
        iterations += run_a.steps;
        let (mut best, mut best_run, mut best_eval) = (a, run_a, e_a);
        if let (Some(prev), Some((b, run_b, e_b))) = (previous, from_previous) {
            let dist =
                |q: &[f64; MAX_DOF]| -> f64 { (0..n).map(|i| (q[i] - prev[i]).powi(2)).sum() };
            let take_b = match (run_a.cost <= reach, run_b.cost <= reach) {
                (true, true) => dist(&b) <= dist(&a),
                (false, true) => true,
                (true, false) => false,
                (false, false) => run_b.cost <= run_a.cost,
            };
            if take_b {
                (best, best_run, best_eval) = (b, run_b, e_b);
            }
        }
        // Far from a reachable pose Gauss–Newton converges only linearly: give the better
        // run more steps, so that an unreachable pose ends at the nearest configuration
        // instead of wherever the budget ran out (costs time only while out of reach).
        if best_run.cost > reach && !best_run.converged {
            let (run, e) = self.run(
                chain,
                limits,
                target,
                &mut best[..n],
                4 * self.max_iterations,
                DAMPING_FROM_SEED,
                None,
            );
            iterations += run.steps;
            (best_run, best_eval) = (run, e);
        }
        out.copy_from_slice(&best[..n]);
        memo.store(out, self.axis_length, &best_eval);
        let mut outcome = self.outcome(target, &best_eval.p, &best_eval.y);
        outcome.iterations = iterations;
        outcome.seeded = true;
        outcome.fixed_point = best_run.converged && best_run.cost <= reach;
        outcome
    }
}

/// Solves `a·x = b` in place (`b` becomes `x`) for a symmetric positive-definite `n × n`
/// block by Cholesky; `false` if a pivot is not positive.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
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
    /// A target no configuration reaches exactly: the pose of `q` with the position moved
    /// 1 µm off (as interpolating position and axis separately does).
    fn least_squares_target(chain: &crate::chain::Chain, q: &[f64]) -> Target {
        let mut t = Target::from_isometry(&chain.fk(q));
        t.position += Vector3::new(0.6e-6, -0.5e-6, 0.62e-6);
        t
    }

    #[test]
    fn a_least_squares_target_converges_in_a_few_steps_to_a_stationary_point() {
        let r = Refinement::default();
        let chain = Builtin::ThreeDof.chain();
        let lim = chain.limits();
        let truth = [0.2, 1.3, 0.6];
        let target = least_squares_target(&chain, &truth);
        // From 1e-3 rad off, the previous output of a fast path.
        let mut q = [0.201, 1.299, 0.601];
        let (run, _) = r.run(
            &chain,
            &lim,
            &target,
            &mut q,
            8,
            DAMPING_FROM_PREVIOUS,
            None,
        );
        assert!(run.converged && run.steps <= 3, "{run:?}");
        // The residual is the offset (it cannot go), and the cost is stationary: central
        // differences of the cost vanish next to their size 1 mrad away.
        assert!(
            run.cost.sqrt() > 1e-7 && run.cost.sqrt() < 1.1e-6,
            "{run:?}"
        );
        let cost = |q: &[f64]| r.eval(&chain, &target, q, false).cost;
        for i in 0..3 {
            let h = 1e-6;
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let g = (cost(&qp) - cost(&qm)) / (2.0 * h);
            let (mut fp, mut fm) = ([0.201, 1.299, 0.601], [0.201, 1.299, 0.601]);
            fp[i] += h;
            fm[i] -= h;
            let g0 = (cost(&fp) - cost(&fm)) / (2.0 * h);
            assert!(
                g.abs() < 1e-9 * g0.abs().max(1e-6),
                "joint {i}: {g:e} vs {g0:e}"
            );
        }
    }

    #[test]
    fn continuation_skips_the_seed_along_a_path_and_agrees_with_both_runs() {
        let chain = Builtin::ThreeDof.chain();
        let lim = chain.limits();
        let r = Refinement::default();
        // Both runs every sample: no continuation move is small enough.
        let both = Refinement {
            continuation_step: -1.0,
            ..r
        };
        let seed = [0.0, 1.0, 0.0];
        let (mut prev_c, mut prev_b) = ([0.0; 3], [0.0; 3]);
        let mut seeds_asked = 0;
        for k in 0..400 {
            let s = k as f64 * 1e-3;
            let q = [0.3 * (2.0 * s).sin(), 1.2 + 0.4 * s, 0.5 - 0.3 * s];
            let target = least_squares_target(&chain, &q);
            let (mut out_c, mut out_b) = ([0.0; 3], [0.0; 3]);
            let first = k == 0;
            let o = r.solve_with(
                &chain,
                &lim,
                &target,
                |x| {
                    seeds_asked += 1;
                    x.copy_from_slice(&seed);
                },
                (!first).then_some(&prev_c[..]),
                &mut out_c,
            );
            assert!(
                o.reachable && o.fixed_point && o.seeded == first,
                "{k}: {o:?}"
            );
            assert!(first || o.iterations <= 3, "{k}: {o:?}");
            let ob = both.solve(
                &chain,
                &lim,
                &target,
                &seed,
                (!first).then_some(&prev_b[..]),
                &mut out_b,
            );
            assert!(ob.seeded);
            for j in 0..3 {
                assert!(
                    (out_c[j] - out_b[j]).abs() < 1e-12,
                    "{k}: {out_c:?} {out_b:?}"
                );
            }
            // Its own output as the previous one: the same answer, no step, no seed.
            let mut again = [0.0; 3];
            let oa = r.solve_with(
                &chain,
                &lim,
                &target,
                |_| panic!("seed"),
                Some(&out_c),
                &mut again,
            );
            assert!(
                again == out_c && oa.iterations == 0 && !oa.seeded,
                "{k}: {oa:?}"
            );
            (prev_c, prev_b) = (out_c, out_b);
        }
        assert_eq!(seeds_asked, 1, "the seed only at the start");
        // A jump beyond continuation_step (here a previous output far from the pose) asks
        // for the seed again.
        let target = least_squares_target(&chain, &[0.1, 1.0, 0.2]);
        let mut out = [0.0; 3];
        let o = r.solve(
            &chain,
            &lim,
            &target,
            &[0.1, 1.0, 0.2],
            Some(&[-0.6, 2.5, 1.2]),
            &mut out,
        );
        assert!(o.seeded && o.reachable, "{o:?}");
    }

    /// Counts the forward kinematics a refinement asks for.
    struct Counting<'a, C: JointFrames> {
        chain: &'a C,
        calls: std::cell::Cell<usize>,
    }

    impl<C: JointFrames> JointFrames for Counting<'_, C> {
        fn joints(&self) -> usize {
            self.chain.joints()
        }

        fn frames(
            &self,
            q: &[f64],
            origins: &mut [Vector3<f64>],
            axes: &mut [Vector3<f64>],
        ) -> (Vector3<f64>, nalgebra::Matrix3<f64>) {
            self.calls.set(self.calls.get() + 1);
            self.chain.frames(q, origins, axes)
        }
    }

    #[test]
    fn the_frame_memo_saves_one_forward_kinematics_per_call_and_changes_no_result() {
        // Along a least-squares path and a position-only stretch, with a jump (both runs)
        // in between: the outputs and outcomes with the memo equal those without, bit for bit.
        let plain = Builtin::ThreeDof.chain();
        let chain = Counting {
            chain: &crate::chain::CompiledChain::new(&plain),
            calls: std::cell::Cell::new(0),
        };
        let lim = plain.limits();
        let r = Refinement::default();
        let seed = [0.1, 1.0, 0.2];
        let mut memo = FrameMemo::default();
        let (mut prev_m, mut prev_p) = ([0.0; 3], [0.0; 3]);
        let (mut calls_memo, mut calls_plain) = (0, 0);
        for k in 0..600 {
            let s = k as f64 * 1e-3;
            let jump = if k >= 300 { 0.3 } else { 0.0 };
            let q = [0.3 * (2.0 * s).sin(), 1.2 + 0.4 * s + jump, 0.5 - 0.3 * s];
            let mut target = least_squares_target(&plain, &q);
            if k >= 450 {
                target.axis = None;
            }
            let first = k == 0;
            let (mut out_m, mut out_p) = ([0.0; 3], [0.0; 3]);
            chain.calls.set(0);
            let om = r.solve_with_memo(
                &chain,
                &lim,
                &target,
                |x| x.copy_from_slice(&seed),
                (!first).then_some(&prev_m[..]),
                &mut out_m,
                &mut memo,
            );
            calls_memo += chain.calls.get();
            chain.calls.set(0);
            let op = r.solve(
                &chain,
                &lim,
                &target,
                &seed,
                (!first).then_some(&prev_p[..]),
                &mut out_p,
            );
            calls_plain += chain.calls.get();
            assert_eq!(om, op, "{k}");
            assert!(
                out_m
                    .iter()
                    .zip(&out_p)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{k}: {out_m:?} {out_p:?}"
            );
            (prev_m, prev_p) = (out_m, out_p);
        }
        // One FK saved on every call after the first.
        assert_eq!(calls_plain - calls_memo, 599, "{calls_plain} {calls_memo}");
        // A memo of another configuration is not used.
        let other = [0.0, 1.0, 0.0];
        let mut out = [0.0; 3];
        chain.calls.set(0);
        r.solve_with_memo(
            &chain,
            &lim,
            &least_squares_target(&plain, &other),
            |x| x.copy_from_slice(&seed),
            Some(&other),
            &mut out,
            &mut memo,
        );
        let with_stale = chain.calls.get();
        chain.calls.set(0);
        r.solve(
            &chain,
            &lim,
            &least_squares_target(&plain, &other),
            &seed,
            Some(&other),
            &mut out,
        );
        assert_eq!(with_stale, chain.calls.get());
    }
}
