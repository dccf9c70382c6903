//! Inverse kinematics: the analytic semi-recursive solution of the 2-dof chain and the
//! differential (Jacobian pseudo-inverse) solution of §2.6.5, plus the ANFIS evaluator, alone
//! or as the seed of the Levenberg–Marquardt refinement of [`crate::refine`].

use anyhow::bail;
use nalgebra::{DMatrix, DVector, Isometry3, Vector3};

use crate::anfis::{IkNetworks, Scratch};
use crate::chain::{Chain, CompiledChain, Convention, Limits};
use crate::refine::{FrameMemo, Outcome, Refinement, Target};

/// Geometry of the 2-dof scapular chain: `x = a2·c2·c1 − d2·s1`, `y = a2·c2·s1 + d2·c1`,
/// `z = a2·s2 + d1` (§2.6.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoDof {
    /// Arm length a2 \[m\].
    pub a2: f64,
    /// Height d1 \[m\].
    pub d1: f64,
    /// Lateral offset d2 \[m\].
    pub d2: f64,
    /// Limits of θ1 and θ2.
    pub limits: [Limits; 2],
}

impl TwoDof {
    /// Reads `a2, d1, d2` off a 2-dof chain written as in Table 2.8 (standard) or Table 2.9
    /// (modified, with the fixed third row), refusing other structures.
    pub fn from_chain(chain: &Chain) -> anyhow::Result<Self> {
        let lim = chain.limits();
        if lim.len() != 2 || chain.base.translation.vector.norm() > 0.0 {
            bail!(
                "chain {} is not a 2-dof chain of the thesis's form",
                chain.name
            );
        }
        let l = &chain.links;
        let (a2, d1, d2) = match (chain.convention, l.len()) {
            (Convention::Standard, 2) => (l[1].a, l[0].d, -l[1].d),
            (Convention::Modified, 3) => (l[2].a, l[0].d, -l[1].d),
            _ => bail!(
                "chain {} is not a 2-dof chain of the thesis's form",
                chain.name
            ),
        };
        let g = Self {
            a2,
            d1,
            d2,
            limits: [lim[0], lim[1]],
        };
        // Guard against look-alike tables: the closed form must reproduce the chain.
        for q in [
            [lim[0].lower, lim[1].upper],
            [lim[0].mid(), lim[1].mid()],
            [lim[0].upper, lim[1].lower],
        ] {
            if (g.position(q) - chain.position(&q)).norm() > 1e-9 {
                bail!("chain {} does not follow the 2-dof closed form", chain.name);
            }
        }
        Ok(g)
    }

    /// Closed-form forward kinematics (position).
    pub fn position(&self, q: [f64; 2]) -> Vector3<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        Vector3::new(
            self.a2 * c2 * c1 - self.d2 * s1,
            self.a2 * c2 * s1 + self.d2 * c1,
            self.a2 * s2 + self.d1,
        )
    }

    /// Both algebraic solutions, for `c2 = +√…` first and `c2 = −√…` second (§2.6.5):
    /// `s2 = (z − d1)/a2`, `c2 = ±√((x² + y² − d2²)/a2²)`, then `(c1, s1)` from the 2×2
    /// rotation `[x; y] = Rz(θ1)·[a2·c2; d2]`. Angles are wrapped into the joint ranges when
    /// a 2π shift allows it.
    pub fn candidates(&self, p: &Vector3<f64>) -> [[f64; 2]; 2] {
        let s2 = ((p.z - self.d1) / self.a2).clamp(-1.0, 1.0);
        let c2_abs = ((p.x * p.x + p.y * p.y - self.d2 * self.d2) / (self.a2 * self.a2))
            .max(0.0)
            .sqrt();
        [c2_abs, -c2_abs].map(|c2| {
            let u = self.a2 * c2;
            let den = u * u + self.d2 * self.d2;
            let c1 = (u * p.x + self.d2 * p.y) / den;
            let s1 = (u * p.y - self.d2 * p.x) / den;
            [
                self.limits[0].wrap(s1.atan2(c1)),
                self.limits[1].wrap(s2.atan2(c2)),
            ]
        })
    }

    fn in_range(&self, q: &[f64; 2]) -> bool {
        self.limits.iter().zip(q).all(|(l, v)| l.contains(*v, 1e-9))
    }

    /// Semi-recursive solution: take `c2 > 0`; switch sign if that leaves the joint ranges;
    /// when both signs are in range, `rule` decides against `reference` (see [`Branch`]).
    /// `None` if neither sign is in range.
    pub fn solve(
        &self,
        p: &Vector3<f64>,
        reference: Option<[f64; 2]>,
        rule: Branch,
    ) -> Option<[f64; 2]> {
        let [plus, minus] = self.candidates(p);
        let dist = |q: &[f64; 2], r: &[f64; 2]| {
            q.iter()
                .zip(r)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        match (self.in_range(&plus), self.in_range(&minus)) {
            (true, false) => Some(plus),
            (false, true) => Some(minus),
            (false, false) => None,
            (true, true) => match (reference, rule) {
                (Some(r), Branch::Threshold(t)) if dist(&plus, &r) > t => Some(minus),
                (Some(r), Branch::Nearest) if dist(&minus, &r) < dist(&plus, &r) => Some(minus),
                _ => Some(plus),
            },
        }
    }

    /// Solves a whole path sample by sample. The reference of the branch choice is the previous
    /// solution for [`Branch::Threshold`] and the linear extrapolation `2q(k−1) − q(k−2)` for
    /// [`Branch::Nearest`]. Unreachable samples repeat the previous solution (or the range
    /// centre at the start).
    pub fn solve_path(&self, points: &[Vector3<f64>], rule: Branch) -> Vec<[f64; 2]> {
        let mut out: Vec<[f64; 2]> = Vec::with_capacity(points.len());
        for p in points {
            let n = out.len();
            let reference = match (rule, n) {
                (_, 0) => None,
                (Branch::Nearest, n) if n >= 2 => Some([
                    2.0 * out[n - 1][0] - out[n - 2][0],
                    2.0 * out[n - 1][1] - out[n - 2][1],
                ]),
                _ => Some(out[n - 1]),
            };
            let q = self
                .solve(p, reference, rule)
                .or(out.last().copied())
                .unwrap_or([self.limits[0].mid(), self.limits[1].mid()]);
            out.push(q);
        }
        out
    }
}

/// How the analytic 2-dof solution picks the cosine sign when both signs are in range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Branch {
    /// The thesis's rule (§2.6.5): keep `c2 > 0` unless it lies farther than the threshold
    /// \[rad\] from the previous sample. At the fold `c2 = 0` the two branches touch, so the
    /// wrong one also passes the threshold and is followed until it leaves the joint range.
    Threshold(f64),
    /// The candidate nearest to the linear extrapolation of the two previous samples; near the
    /// fold the true branch keeps its velocity while the mirrored one turns back.
    Nearest,
}

/// Differential inverse kinematics `q(k+1) = q(k) + J⁺(q(k))·v(k)·Δt` with the 3×n position
/// Jacobian, damped near singularities.
///
/// The damping follows the usual variable scheme: with the smallest singular value σ_min,
/// `λ² = 0` when `σ_min ≥ ε` and `λ² = (1 − (σ_min/ε)²)·λ_max²` below, and
/// `J⁺ = Σ_i σ_i/(σ_i² + λ²) · v_i u_iᵀ`. Away from singularities this is the plain
/// pseudo-inverse of the thesis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Differential {
    /// Singular-value threshold ε below which damping starts [m/rad].
    pub epsilon: f64,
    /// Largest damping λ_max [m/rad].
    pub lambda_max: f64,
    /// Optional position feedback gain K [1/s] (closed-loop variant, `v + K·(p_d − p(q))`);
    /// 0 reproduces the open-loop method of the thesis.
    pub feedback_gain: f64,
}

impl Default for Differential {
    fn default() -> Self {
        Self {
            epsilon: 0.02,
            lambda_max: 0.02,
            feedback_gain: 0.0,
        }
    }
}

impl Differential {
    /// Damped pseudo-inverse of a 3×n Jacobian, as an n×3 matrix.
    pub fn pseudo_inverse(&self, j: &DMatrix<f64>) -> DMatrix<f64> {
        let svd = j.clone().svd(true, true);
        let (u, vt) = (
            svd.u.as_ref().expect("u requested"),
            svd.v_t.as_ref().expect("v_t requested"),
        );
        let smin = svd
            .singular_values
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let lambda2 = if smin >= self.epsilon {
            0.0
        } else {
            (1.0 - (smin / self.epsilon).powi(2)) * self.lambda_max * self.lambda_max
        };
        let mut pinv = DMatrix::zeros(j.ncols(), j.nrows());
        for (k, &s) in svd.singular_values.iter().enumerate() {
            let f = if s * s + lambda2 > 0.0 {
                s / (s * s + lambda2)
            } else {
                0.0
            };
            pinv += vt.row(k).transpose() * u.column(k).transpose() * f;
        }
        pinv
    }

    /// One integration step from `q` with the Cartesian velocity `v` [m/s] over `dt` \[s\];
    /// `target` is the desired position at the current sample (used only by the feedback term).
    pub fn step(
        &self,
        chain: &Chain,
        q: &[f64],
        v: &Vector3<f64>,
        target: &Vector3<f64>,
        dt: f64,
    ) -> Vec<f64> {
        let j = chain.position_jacobian(q);
        let jd = DMatrix::from_column_slice(3, j.ncols(), j.as_slice());
        let err = if self.feedback_gain != 0.0 {
            (target - chain.position(q)) * self.feedback_gain
        } else {
            Vector3::zeros()
        };
        let vv = DVector::from_column_slice((v + err).as_slice());
        let dq = self.pseudo_inverse(&jd) * vv * dt;
        q.iter().zip(dq.iter()).map(|(a, b)| a + b).collect()
    }

    /// Tracks a sampled Cartesian path from the known start configuration `q0`. The velocity of
    /// sample k is the forward difference `(p(k+1) − p(k))/Δt`, so step k moves towards
    /// sample k+1.
    pub fn track(
        &self,
        chain: &Chain,
        q0: &[f64],
        points: &[Vector3<f64>],
        dt: f64,
    ) -> Vec<Vec<f64>> {
        let mut out = Vec::with_capacity(points.len());
        let mut q = q0.to_vec();
        for k in 0..points.len() {
            out.push(q.clone());
            if k + 1 < points.len() {
                let v = (points[k + 1] - points[k]) / dt;
                q = self.step(chain, &q, &v, &points[k], dt);
            }
        }
        out
    }
}

/// Evaluates trained per-joint networks as inverse kinematics: pose in, joint angles out,
/// clamped to the joint limits as the real-time model's saturation blocks do; optionally
/// refined on the forward kinematics ([`AnfisIk::solve_refined_into`]).
#[derive(Debug, Clone)]
pub struct AnfisIk {
    nets: IkNetworks,
    scratch: Vec<Scratch>,
    limits: Vec<Limits>,
    /// The networks' chain multiplied out for the refinement's FK.
    fast: CompiledChain,
    /// The FK of the last refined output, where the next call's continuation starts.
    memo: FrameMemo,
    /// Settings of the refinement stage.
    pub refinement: Refinement,
}

impl AnfisIk {
    /// Wraps a network set, with the default refinement settings.
    pub fn new(nets: IkNetworks) -> Self {
        let scratch = nets.joints.iter().map(|(_, n)| n.scratch()).collect();
        let limits = nets.chain.limits();
        let fast = CompiledChain::new(&nets.chain);
        Self {
            nets,
            scratch,
            limits,
            fast,
            memo: FrameMemo::default(),
            refinement: Refinement::default(),
        }
    }

    /// The wrapped networks.
    pub fn networks(&self) -> &IkNetworks {
        &self.nets
    }

    /// Joint angles for a pose; joints without a network are `NaN`. Allocation-free.
    pub fn solve_into(&mut self, pose: &Isometry3<f64>, out: &mut [f64]) {
        let x = self.nets.repr.features(pose);
        out.fill(f64::NAN);
        for ((j, net), s) in self.nets.joints.iter().zip(self.scratch.iter_mut()) {
            out[*j] = self.limits[*j].clamp(net.eval_with(&x, s));
        }
    }

    /// Joint angles for a pose (allocates).
    pub fn solve(&mut self, pose: &Isometry3<f64>) -> Vec<f64> {
        let mut q = vec![0.0; self.limits.len()];
        self.solve_into(pose, &mut q);
        q
    }

    /// The network output refined on the forward kinematics (position and end-effector y
    /// axis of `pose`), continuous with `previous` (the last output along a path; `None` at
    /// the start). Along a smooth path the networks are evaluated only when the continuation
    /// from `previous` does not settle ([`Refinement::solve_with`]). Allocation-free for up to
    /// [`crate::refine::MAX_DOF`] joints.
    pub fn solve_refined_into(
        &mut self,
        pose: &Isometry3<f64>,
        previous: Option<&[f64]>,
        out: &mut [f64],
    ) -> Outcome {
        let features = self.nets.repr.features(pose);
        self.solve_refined_target(&features, &Target::from_isometry(pose), previous, out)
    }

    /// [`AnfisIk::solve_refined_into`] for network inputs and a target given separately, as
    /// an FMU receives them: e.g. position and y axis interpolated channel by channel, which
    /// no configuration reaches exactly (the refinement then ends at the least-squares
    /// optimum).
    pub fn solve_refined_target(
        &mut self,
        features: &[f64; 6],
        target: &Target,
        previous: Option<&[f64]>,
        out: &mut [f64],
    ) -> Outcome {
        let Self {
            nets,
            scratch,
            limits,
            fast,
            memo,
            refinement,
        } = self;
        let seed = |s: &mut [f64]| {
            s.fill(f64::NAN);
            for ((j, net), sc) in nets.joints.iter().zip(scratch.iter_mut()) {
                s[*j] = limits[*j].clamp(net.eval_with(features, sc));
            }
        };
        refinement.solve_with_memo(fast, limits, target, seed, previous, out, memo)
    }

    /// Solves a whole path, each sample refined from the network output and continuous with
    /// the previous one (`refined = true`), or the plain network outputs (`false`).
    pub fn solve_path(&mut self, poses: &[Isometry3<f64>], refined: bool) -> Vec<Vec<f64>> {
        let n = self.limits.len();
        let mut out: Vec<Vec<f64>> = Vec::with_capacity(poses.len());
        for pose in poses {
            let mut q = vec![0.0; n];
            if refined {
                let prev = out.last().map(Vec::as_slice);
                self.solve_refined_into(pose, prev, &mut q);
            } else {
                self.solve_into(pose, &mut q);
            }
            out.push(q);
        }
        out
    }
}

/// Causal moving average over the last `window` samples (the thesis used 900 at 1 kHz); the
/// first samples average over what is available, so the output has the input's length.
pub fn moving_average(signal: &[f64], window: usize) -> Vec<f64> {
    let window = window.max(1);
    let mut out = Vec::with_capacity(signal.len());
    let mut acc = 0.0;
    for (k, v) in signal.iter().enumerate() {
        acc += v;
        if k >= window {
            acc -= signal[k - window];
        }
        out.push(acc / (k + 1).min(window) as f64);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Builtin;

    #[test]
    fn analytic_solution_inverts_the_closed_form_on_both_chains() {
        for b in [
            Builtin::TwoDofCaseDh,
            Builtin::TwoDofCaseMdh,
            Builtin::TwoDofBenchDh,
        ] {
            let chain = b.chain();
            let g = TwoDof::from_chain(&chain).unwrap();
            let lim = chain.limits();
            for i in 0..=10 {
                for k in 0..=10 {
                    let q = [
                        lim[0].lower + lim[0].span() * i as f64 / 10.0,
                        lim[1].lower + lim[1].span() * k as f64 / 10.0,
                    ];
                    let p = chain.position(&q);
                    let cands = g.candidates(&p);
                    assert!(
                        cands.iter().any(|c| (g.position(*c) - p).norm() < 1e-9),
                        "{b:?} {q:?}"
                    );
                    // With the true previous sample the continuity check must pick the true branch.
                    let sol = g.solve(&p, Some(q), Branch::Nearest).unwrap();
                    assert!((g.position(sol) - p).norm() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn branch_rules_across_the_case_study_fold() {
        // θ2 sweeps 60°→120° at θ1 = 150°; both cosine signs are in range near θ2 = 90°.
        let chain = Builtin::TwoDofCaseDh.chain();
        let g = TwoDof::from_chain(&chain).unwrap();
        let path: Vec<[f64; 2]> = (0..=600)
            .map(|k| [150f64.to_radians(), (60.0 + 0.1 * k as f64).to_radians()])
            .collect();
        let pts: Vec<_> = path.iter().map(|q| chain.position(q)).collect();
        let worst = |sol: &[[f64; 2]]| {
            sol.iter()
                .zip(&path)
                .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
                .fold(0.0, f64::max)
        };
        let nearest = worst(&g.solve_path(&pts, Branch::Nearest));
        assert!(
            nearest < 1e-6,
            "nearest-to-extrapolation worst joint error {nearest}"
        );
        // The thesis's threshold rule follows the mirrored branch after the fold.
        let threshold = worst(&g.solve_path(&pts, Branch::Threshold(0.05)));
        assert!(
            threshold > 0.1,
            "threshold rule unexpectedly exact: {threshold}"
        );
    }

    #[test]
    fn differential_tracking_follows_a_smooth_path() {
        let chain = Builtin::TwoDofBenchDh.chain();
        let dt = 1e-3;
        let qs: Vec<Vec<f64>> = (0..2000)
            .map(|k| {
                let t = k as f64 * dt;
                vec![0.2 * (t * 2.0).sin(), -0.2 + 0.2 * (t * 3.0).sin()]
            })
            .collect();
        let pts: Vec<_> = qs.iter().map(|q| chain.position(q)).collect();
        let open = Differential::default().track(&chain, &qs[0], &pts, dt);
        let err = |sol: &[Vec<f64>]| {
            sol.iter()
                .zip(&qs)
                .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
                .fold(0.0, f64::max)
        };
        assert!(err(&open) < 1e-3, "open loop {}", err(&open));
        let closed = Differential {
            feedback_gain: 200.0,
            ..Default::default()
        }
        .track(&chain, &qs[0], &pts, dt);
        assert!(err(&closed) < err(&open));
    }

    #[test]
    fn damping_bounds_the_step_at_a_singularity() {
        let d = Differential::default();
        let j = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1e-9, 0.0, 0.0]);
        let pinv = d.pseudo_inverse(&j);
        assert!(
            pinv.norm() < 10.0,
            "undamped would be 1e9, got {}",
            pinv.norm()
        );
        let regular = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 0.5, 0.0, 0.0]);
        let p = d.pseudo_inverse(&regular);
        assert!(
            (p[(1, 1)] - 2.0).abs() < 1e-12,
            "no damping away from singularities"
        );
    }

    #[test]
    fn moving_average_of_a_step_ramps_over_the_window() {
        let mut sig = vec![0.0; 10];
        sig.extend(vec![1.0; 10]);
        let f = moving_average(&sig, 4);
        assert_eq!(f[9], 0.0);
        assert!((f[11] - 0.5).abs() < 1e-12);
        assert_eq!(f[13], 1.0);
    }
}
