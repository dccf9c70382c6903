//! First-order Takagi–Sugeno ANFIS (thesis §2.1.3) with grid partition and hybrid learning.
//!
//! Layers: (1) membership values `μ_{i,m}(u_i)`, (2) rule strengths `w_r = Π_i μ_{i,m_r(i)}`
//! (product T-norm), (3) normalisation `w̄_r = w_r / Σ w`, (4) linear consequents
//! `g_r = p_r · u + p_r0`, (5) output `f = Σ w̄_r g_r`.
//!
//! Training follows MATLAB's `anfis` hybrid scheme: every epoch the consequents are the exact
//! least-squares solution for the current premise, then the premise parameters take one
//! normalised gradient step whose length adapts (×1.1 after four error decreases in a row,
//! ×0.9 after two up/down alternations).
//!
//! Two implementation choices matter for scale:
//! * the least-squares step never forms the N × P design matrix (P = rules × (inputs + 1));
//!   each thread accumulates the normal equations `AᵀA`, `Aᵀy` from blocks of
//!   [`BLOCK`] samples with a matrix–matrix product, so memory is O(P²) and the arithmetic runs
//!   at GEMM speed; the sum is solved by a ridge-regularised Cholesky factorisation;
//! * inputs are affinely normalised to [−1, 1] from the training data, so one step size suits
//!   inputs in metres and in radians alike and the normal equations stay well conditioned.

use std::time::Instant;

use anyhow::{Context, bail};
use nalgebra::{DMatrix, DMatrixView, DVector};
use serde::{Deserialize, Serialize};

/// Version of the JSON network format written by [`IkNetworks::save`].
pub const FORMAT_VERSION: u32 = 1;

/// Samples per block of the normal-equation accumulation: large enough for GEMM to reach its
/// speed, small enough that a block (P × BLOCK doubles) stays far below the O(P²) matrix.
pub const BLOCK: usize = 128;

/// Largest supported input count (the rule count `Mf^inputs` explodes long before this).
pub const MAX_INPUTS: usize = 16;

/// Shape of the membership functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MfKind {
    /// Generalised bell `1 / (1 + |(u − c)/a|^{2b})` (MATLAB `gbellmf`, the thesis's choice).
    Bell,
    /// Gaussian `exp(−(u − c)² / (2a²))`; `b` unused.
    Gaussian,
}

crate::names::named_enum!(MfKind, "membership-function kind", { Bell => "bell", Gaussian => "gaussian" });

/// Parameters of one membership function, in normalised input units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mf {
    /// Width (`a` of the bell, σ of the Gaussian).
    pub a: f64,
    /// Bell slope exponent.
    pub b: f64,
    /// Centre.
    pub c: f64,
}

impl Mf {
    /// Membership value.
    #[inline]
    pub fn value(&self, kind: MfKind, u: f64) -> f64 {
        let z = (u - self.c) / self.a;
        match kind {
            MfKind::Bell => 1.0 / (1.0 + (z * z).powf(self.b)),
            MfKind::Gaussian => (-0.5 * z * z).exp(),
        }
    }

    /// Membership value and its derivatives with respect to `(a, b, c)`.
    #[inline]
    fn value_and_grad(&self, kind: MfKind, u: f64) -> (f64, [f64; 3]) {
        let z = (u - self.c) / self.a;
        match kind {
            MfKind::Bell => {
                let t = z * z;
                if t == 0.0 {
                    return (1.0, [0.0; 3]);
                }
                let p = t.powf(self.b); // |z|^{2b}
                let mu = 1.0 / (1.0 + p);
                let mu2 = mu * mu;
                let da = mu2 * 2.0 * self.b * p / self.a;
                let db = -mu2 * p * t.ln();
                let dc = mu2 * 2.0 * self.b * p / (z * self.a);
                (mu, [da, db, dc])
            }
            MfKind::Gaussian => {
                let mu = (-0.5 * z * z).exp();
                (mu, [mu * z * z / self.a, 0.0, mu * z / self.a])
            }
        }
    }
}

/// A trained (or initial) single-output network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Anfis {
    /// Membership-function shape.
    pub kind: MfKind,
    /// Membership functions per input.
    pub mf_per_input: usize,
    /// Input normalisation `u = (x − offset) · scale`.
    pub offset: Vec<f64>,
    /// See `offset`.
    pub scale: Vec<f64>,
    /// `mfs[i][m]`: membership function `m` of input `i`.
    pub mfs: Vec<Vec<Mf>>,
    /// Consequents, rule-major: rule `r` owns `[p_1 … p_n, p_0]` at `r·(n+1)`. Rule `r` uses
    /// membership function `m_i` of input `i` where `r = Σ m_i · Mf^(n−1−i)`.
    pub consequents: Vec<f64>,
}

/// Reusable buffers for allocation-free evaluation (the 1 kHz loop must not allocate).
#[derive(Debug, Clone)]
pub struct Scratch {
    u: Vec<f64>,
    mu: Vec<f64>,
    w: Vec<f64>,
}

impl Anfis {
    /// Number of inputs.
    pub fn inputs(&self) -> usize {
        self.offset.len()
    }

    /// Number of rules, `Mf^inputs`.
    pub fn rules(&self) -> usize {
        self.mf_per_input.pow(self.inputs() as u32)
    }

    /// Number of consequent parameters P = rules × (inputs + 1).
    pub fn consequent_count(&self) -> usize {
        self.rules() * (self.inputs() + 1)
    }

    /// Grid-partition initial network in the spirit of MATLAB `genfis1`: `mf` functions per
    /// input, evenly spaced over the data range, neighbours crossing at membership 0.5;
    /// consequents zero.
    pub fn grid(kind: MfKind, mf: usize, inputs: &[f64], n_inputs: usize) -> Self {
        assert!(
            mf >= 1
                && (1..=MAX_INPUTS).contains(&n_inputs)
                && inputs.len().is_multiple_of(n_inputs)
                && !inputs.is_empty()
        );
        let mut lo = vec![f64::INFINITY; n_inputs];
        let mut hi = vec![f64::NEG_INFINITY; n_inputs];
        for row in inputs.chunks_exact(n_inputs) {
            for i in 0..n_inputs {
                lo[i] = lo[i].min(row[i]);
                hi[i] = hi[i].max(row[i]);
            }
        }
        let offset: Vec<f64> = lo.iter().zip(&hi).map(|(l, h)| 0.5 * (l + h)).collect();
        // A constant input (e.g. yaw of the 2-dof chains) keeps scale 1: u is then always 0.
        let scale: Vec<f64> = lo
            .iter()
            .zip(&hi)
            .map(|(l, h)| if h - l > 1e-12 { 2.0 / (h - l) } else { 1.0 })
            .collect();
        let spacing = if mf > 1 { 2.0 / (mf - 1) as f64 } else { 4.0 };
        let one = |m: usize| {
            let c = if mf > 1 {
                -1.0 + spacing * m as f64
            } else {
                0.0
            };
            match kind {
                // |z| = 1 at half spacing gives μ = 0.5 for any b.
                MfKind::Bell => Mf {
                    a: 0.5 * spacing,
                    b: 2.0,
                    c,
                },
                MfKind::Gaussian => Mf {
                    a: 0.5 * spacing / (2.0 * std::f64::consts::LN_2).sqrt(),
                    b: 0.0,
                    c,
                },
            }
        };
        let mfs = (0..n_inputs).map(|_| (0..mf).map(one).collect()).collect();
        let rules = mf.pow(n_inputs as u32);
        Self {
            kind,
            mf_per_input: mf,
            offset,
            scale,
            mfs,
            consequents: vec![0.0; rules * (n_inputs + 1)],
        }
    }

    /// Buffers sized for this network.
    pub fn scratch(&self) -> Scratch {
        Scratch {
            u: vec![0.0; self.inputs()],
            mu: vec![0.0; self.inputs() * self.mf_per_input],
            w: vec![0.0; self.rules()],
        }
    }

    /// Layers 1–2: normalised inputs, per-input membership values (computed once per sample)
    /// and rule strengths as an outer product built input by input, so a rule costs one
    /// multiplication instead of `inputs`. Returns Σw.
    fn strengths(&self, x: &[f64], s: &mut Scratch) -> f64 {
        let n = self.inputs();
        let mf = self.mf_per_input;
        for (i, ((u, xi), mfs)) in s.u.iter_mut().zip(x).zip(&self.mfs).enumerate() {
            *u = (xi - self.offset[i]) * self.scale[i];
            for (mu, f) in s.mu[i * mf..(i + 1) * mf].iter_mut().zip(mfs) {
                *mu = f.value(self.kind, *u);
            }
        }
        s.w[0] = 1.0;
        let mut len = 1;
        for i in 0..n {
            let mu = &s.mu[i * mf..(i + 1) * mf];
            // Expand in place from the back: w[r·mf + m] = w[r]·μ_m never overwrites an unread w[r].
            for r in (0..len).rev() {
                let v = s.w[r];
                for m in (0..mf).rev() {
                    s.w[r * mf + m] = v * mu[m];
                }
            }
            len *= mf;
        }
        let sum: f64 = s.w.iter().sum();
        if sum > 1e-300 && sum.is_finite() {
            sum
        } else {
            // Far outside the training range every bell underflows; fall back to the rule whose
            // centres are nearest, so the output stays that rule's (finite) linear model.
            let mut r = 0;
            for i in 0..n {
                let best = (0..mf)
                    .min_by(|&a, &b| {
                        (s.u[i] - self.mfs[i][a].c)
                            .abs()
                            .total_cmp(&(s.u[i] - self.mfs[i][b].c).abs())
                    })
                    .unwrap_or(0);
                r = r * mf + best;
            }
            s.w.fill(0.0);
            s.w[r] = 1.0;
            1.0
        }
    }

    /// Output for one input vector, reusing `s`.
    pub fn eval_with(&self, x: &[f64], s: &mut Scratch) -> f64 {
        let sum = self.strengths(x, s);
        let n = self.inputs();
        let acc: f64 =
            s.w.iter()
                .zip(self.consequents.chunks_exact(n + 1))
                .map(|(w, p)| w * rule_output(p, &s.u))
                .sum();
        acc / sum
    }

    /// Output for one input vector (allocates; use [`Anfis::eval_with`] in loops).
    pub fn eval(&self, x: &[f64]) -> f64 {
        let mut s = self.scratch();
        self.eval_with(x, &mut s)
    }
}

/// Layer 4 of one rule: `p · u + p_0` with the rule's `[p_1 … p_n, p_0]`.
#[inline]
fn rule_output(p: &[f64], u: &[f64]) -> f64 {
    let n = u.len();
    p[n] + p[..n].iter().zip(u).map(|(a, b)| a * b).sum::<f64>()
}

/// Training settings.
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// Membership functions per input.
    pub mf: usize,
    /// Membership-function shape.
    pub kind: MfKind,
    /// Number of epochs.
    pub epochs: usize,
    /// Initial premise step length (MATLAB default 0.01).
    pub initial_step: f64,
    /// Step growth after four consecutive error decreases.
    pub step_increase: f64,
    /// Step shrink after two up/down alternations.
    pub step_decrease: f64,
    /// Ridge added to the normal equations, relative to their mean diagonal. It keeps the
    /// factorisation defined when a rule is almost never fired or an input is constant.
    pub ridge: f64,
    /// Worker threads (0: all available cores).
    pub threads: usize,
}

impl Default for TrainOptions {
    fn default() -> Self {
        Self {
            mf: 2,
            kind: MfKind::Bell,
            epochs: 350,
            initial_step: 0.01,
            step_increase: 1.1,
            step_decrease: 0.9,
            ridge: 1e-12,
            threads: 0,
        }
    }
}

/// Inputs (row-major, `n` per sample) and targets of a training or validation set.
#[derive(Debug, Clone)]
pub struct DataSet {
    /// Inputs per sample.
    pub n_inputs: usize,
    /// Row-major inputs.
    pub x: Vec<f64>,
    /// Targets.
    pub y: Vec<f64>,
}

impl DataSet {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.y.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    fn row(&self, k: usize) -> &[f64] {
        &self.x[k * self.n_inputs..(k + 1) * self.n_inputs]
    }
}

/// What one epoch did.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct EpochReport {
    /// Epoch index, from 1.
    pub epoch: usize,
    /// Training RMSE after the least-squares step.
    pub train_rmse: f64,
    /// Validation RMSE of the same parameters, if a validation set was given.
    pub validation_rmse: Option<f64>,
    /// Premise step length used after this epoch.
    pub step: f64,
}

/// Summary of a training run.
#[derive(Debug, Clone, Serialize)]
pub struct TrainSummary {
    /// Epoch whose parameters were kept (lowest validation error, else lowest training error).
    pub best_epoch: usize,
    /// Training RMSE of the kept parameters.
    pub train_rmse: f64,
    /// Validation RMSE of the kept parameters.
    pub validation_rmse: Option<f64>,
    /// Wall time \[s\].
    pub seconds: f64,
    /// Per-epoch history.
    pub history: Vec<EpochReport>,
}

/// Rule digits: `digits[r·n + i]` is the membership function input `i` uses in rule `r`.
fn rule_digits(mf: usize, n: usize) -> Vec<u16> {
    let rules = mf.pow(n as u32);
    let mut d = vec![0u16; rules * n];
    for r in 0..rules {
        let mut k = r;
        for i in (0..n).rev() {
            d[r * n + i] = (k % mf) as u16;
            k /= mf;
        }
    }
    d
}

fn thread_count(requested: usize) -> usize {
    if requested > 0 {
        requested
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
}

/// Splits `0..n` into `parts` contiguous ranges and runs `f` on each in its own scoped thread.
fn parallel<T: Send>(
    n: usize,
    parts: usize,
    f: impl Fn(std::ops::Range<usize>) -> T + Sync,
) -> Vec<T> {
    let parts = parts.clamp(1, n.max(1));
    let chunk = n.div_ceil(parts);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..parts)
            .map(|p| {
                let f = &f;
                scope.spawn(move || f(p * chunk..((p + 1) * chunk).min(n)))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("training worker panicked"))
            .collect()
    })
}

/// Accumulates `AᵀA` and `Aᵀy` for the samples in `range` without storing `A`.
fn normal_equations(
    net: &Anfis,
    data: &DataSet,
    range: std::ops::Range<usize>,
) -> (DMatrix<f64>, DVector<f64>) {
    let n = net.inputs();
    let p = net.consequent_count();
    let mut ata = DMatrix::<f64>::zeros(p, p);
    let mut aty = DVector::<f64>::zeros(p);
    let mut block = vec![0.0; p * BLOCK];
    let mut s = net.scratch();
    let mut filled = 0;
    let flush = |ata: &mut DMatrix<f64>, block: &[f64], cols: usize| {
        let a = DMatrixView::from_slice_with_strides(&block[..p * cols], p, cols, 1, p);
        let at = DMatrixView::from_slice_with_strides(&block[..p * cols], cols, p, p, 1);
        crate::linalg::syrk_lower(ata, 1.0, &a, &at, crate::linalg::CHUNK);
    };
    for k in range {
        let sum = net.strengths(data.row(k), &mut s);
        let col = &mut block[filled * p..(filled + 1) * p];
        for (r, w) in s.w.iter().enumerate() {
            let wb = w / sum;
            let dst = &mut col[r * (n + 1)..(r + 1) * (n + 1)];
            for (d, u) in dst.iter_mut().zip(&s.u) {
                *d = wb * u;
            }
            dst[n] = wb;
        }
        let y = data.y[k];
        for (a, v) in aty.iter_mut().zip(col.iter()) {
            *a += v * y;
        }
        filled += 1;
        if filled == BLOCK {
            flush(&mut ata, &block, filled);
            filled = 0;
        }
    }
    if filled > 0 {
        flush(&mut ata, &block, filled);
    }
    ata.fill_upper_triangle_with_lower_triangle();
    (ata, aty)
}

/// Solves the ridge-regularised normal equations, raising the ridge if the factorisation fails.
fn solve_spd(
    mut ata: DMatrix<f64>,
    aty: &DVector<f64>,
    ridge: f64,
) -> anyhow::Result<DVector<f64>> {
    let p = ata.nrows();
    let mean_diag = (ata.trace() / p as f64).max(f64::MIN_POSITIVE);
    let mut lambda = ridge * mean_diag;
    let mut added = 0.0;
    for _ in 0..8 {
        for d in 0..p {
            ata[(d, d)] += lambda - added;
        }
        added = lambda;
        if let Some(ch) = crate::linalg::cholesky(&ata) {
            return Ok(ch.solve(aty));
        }
        lambda = (lambda * 100.0).max(1e-14 * mean_diag);
    }
    bail!("normal equations are not positive definite even with ridge {lambda:e}")
}

/// Squared-error sum and premise gradient for the samples in `range`.
fn error_and_gradient(
    net: &Anfis,
    data: &DataSet,
    digits: &[u16],
    range: std::ops::Range<usize>,
) -> (f64, Vec<f64>) {
    let n = net.inputs();
    let mf = net.mf_per_input;
    let rules = net.rules();
    let mut grad = vec![0.0; n * mf * 3];
    let mut s = net.scratch();
    let mut g = vec![0.0; rules];
    let mut dmu = vec![0.0; n * mf];
    let mut sse = 0.0;
    for k in range {
        let x = data.row(k);
        let sum = net.strengths(x, &mut s);
        let mut f = 0.0;
        for (r, p) in net.consequents.chunks_exact(n + 1).enumerate() {
            g[r] = rule_output(p, &s.u);
            f += s.w[r] * g[r];
        }
        f /= sum;
        let e = data.y[k] - f;
        sse += e * e;
        // dE/dw_r = −2e (g_r − f)/Σw; dw_r/dμ_{i,m_r(i)} = Π_{j≠i} μ_{j,m_r(j)}.
        dmu.fill(0.0);
        let scale = -2.0 * e / sum;
        for r in 0..rules {
            let h = scale * (g[r] - f);
            if h == 0.0 {
                continue;
            }
            let dig = &digits[r * n..(r + 1) * n];
            // Products of the other inputs' memberships via prefix/suffix products, so an
            // underflowed μ never has to be divided out.
            let mut prefix = [1.0f64; MAX_INPUTS + 1];
            for i in 0..n {
                prefix[i + 1] = prefix[i] * s.mu[i * mf + dig[i] as usize];
            }
            let mut suffix = 1.0;
            for i in (0..n).rev() {
                dmu[i * mf + dig[i] as usize] += h * prefix[i] * suffix;
                suffix *= s.mu[i * mf + dig[i] as usize];
            }
        }
        for i in 0..n {
            for m in 0..mf {
                let d = dmu[i * mf + m];
                if d != 0.0 {
                    let (_, dp) = net.mfs[i][m].value_and_grad(net.kind, s.u[i]);
                    for (q, dpq) in dp.iter().enumerate() {
                        grad[(i * mf + m) * 3 + q] += d * dpq;
                    }
                }
            }
        }
    }
    (sse, grad)
}

/// RMSE of a network over a data set (parallel).
pub fn rmse(net: &Anfis, data: &DataSet, threads: usize) -> f64 {
    let parts = parallel(data.len(), thread_count(threads), |range| {
        let mut s = net.scratch();
        range
            .map(|k| (data.y[k] - net.eval_with(data.row(k), &mut s)).powi(2))
            .sum::<f64>()
    });
    (parts.iter().sum::<f64>() / data.len().max(1) as f64).sqrt()
}

/// MATLAB-style step-size rule on the error history (oldest first).
fn adapt_step(step: f64, history: &[f64], opts: &TrainOptions) -> f64 {
    if history.len() < 5 {
        return step;
    }
    let h = &history[history.len() - 5..];
    let down: Vec<bool> = h.windows(2).map(|w| w[1] < w[0]).collect();
    if down.iter().all(|&d| d) {
        step * opts.step_increase
    } else if down == [true, false, true, false] || down == [false, true, false, true] {
        step * opts.step_decrease
    } else {
        step
    }
}

/// Trains a network with hybrid learning; `on_epoch` is called after each epoch (progress).
///
/// The returned network holds the parameters of the best epoch (validation error if
/// `validation` is given, training error otherwise), mirroring MATLAB's checking-data option.
pub fn train(
    data: &DataSet,
    validation: Option<&DataSet>,
    opts: &TrainOptions,
    mut on_epoch: impl FnMut(&EpochReport),
) -> anyhow::Result<(Anfis, TrainSummary)> {
    if data.is_empty() {
        bail!("empty training set");
    }
    let start = Instant::now();
    let threads = thread_count(opts.threads);
    let mut net = Anfis::grid(opts.kind, opts.mf, &data.x, data.n_inputs);
    let digits = rule_digits(opts.mf, data.n_inputs);
    let p = net.consequent_count();
    let mut step = opts.initial_step;
    let mut errors = Vec::with_capacity(opts.epochs);
    let mut history = Vec::with_capacity(opts.epochs);
    let mut best: Option<(f64, usize, Anfis, f64, Option<f64>)> = None;
    for epoch in 1..=opts.epochs.max(1) {
        // Least squares for the consequents with the premise fixed.
        let parts = parallel(data.len(), threads, |range| {
            normal_equations(&net, data, range)
        });
        let mut parts = parts.into_iter();
        let (mut ata, mut aty) = parts
            .next()
            .unwrap_or_else(|| (DMatrix::zeros(p, p), DVector::zeros(p)));
        for (a, b) in parts {
            ata += a;
            aty += b;
        }
        let sol = solve_spd(ata, &aty, opts.ridge).context("least-squares step")?;
        net.consequents.copy_from_slice(sol.as_slice());
        // Error and premise gradient with the new consequents.
        let parts = parallel(data.len(), threads, |range| {
            error_and_gradient(&net, data, &digits, range)
        });
        let mut sse = 0.0;
        let mut grad = vec![0.0; net.inputs() * opts.mf * 3];
        for (e, g) in parts {
            sse += e;
            for (a, b) in grad.iter_mut().zip(&g) {
                *a += b;
            }
        }
        let train_rmse = (sse / data.len() as f64).sqrt();
        let validation_rmse = validation.map(|v| rmse(&net, v, threads));
        let score = validation_rmse.unwrap_or(train_rmse);
        if best.as_ref().is_none_or(|b| score < b.0) {
            best = Some((score, epoch, net.clone(), train_rmse, validation_rmse));
        }
        errors.push(train_rmse);
        step = adapt_step(step, &errors, opts);
        let report = EpochReport {
            epoch,
            train_rmse,
            validation_rmse,
            step,
        };
        on_epoch(&report);
        history.push(report);
        // Normalised gradient step on the premise parameters.
        let norm = grad.iter().map(|g| g * g).sum::<f64>().sqrt();
        if norm > 0.0 && epoch < opts.epochs {
            let k = step / norm;
            for i in 0..net.inputs() {
                for m in 0..opts.mf {
                    let base = (i * opts.mf + m) * 3;
                    let mfp = &mut net.mfs[i][m];
                    // Floors keep every function a bump: a width at or below 0 would flip or
                    // collapse it, and a bell slope b → 0 flattens it to 0.5 everywhere
                    // (1e-3 of the normalised [−1, 1] range and 0.1 are far from trained values).
                    mfp.a = (mfp.a - k * grad[base]).max(1e-3);
                    if net.kind == MfKind::Bell {
                        mfp.b = (mfp.b - k * grad[base + 1]).max(0.1);
                    }
                    mfp.c -= k * grad[base + 2];
                }
            }
        }
    }
    let (_, best_epoch, net, train_rmse, validation_rmse) = best.expect("at least one epoch ran");
    Ok((
        net,
        TrainSummary {
            best_epoch,
            train_rmse,
            validation_rmse,
            seconds: start.elapsed().as_secs_f64(),
            history,
        },
    ))
}

/// A set of per-joint networks for a chain, with the input representation they expect: the
/// unit that is saved, loaded and evaluated as inverse kinematics.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IkNetworks {
    /// Must equal [`FORMAT_VERSION`].
    pub format_version: u32,
    /// The chain the networks invert (SI), so a file is self-contained.
    pub chain: crate::chain::Chain,
    /// Input representation.
    pub repr: crate::pose::InputRepr,
    /// `(joint index from 0, network)` pairs.
    pub joints: Vec<(usize, Anfis)>,
}

impl IkNetworks {
    /// Writes the networks as compact JSON (a 729-rule network is ~100 kB).
    pub fn save(&self, path: &std::path::Path) -> anyhow::Result<()> {
        let text = serde_json::to_string(self)?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
    }

    /// Reads networks, rejecting files of another format version with a clear message.
    pub fn load(path: &std::path::Path) -> anyhow::Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        Self::from_json(&text).with_context(|| format!("loading networks from {}", path.display()))
    }

    /// Parses networks from JSON text (see [`IkNetworks::load`]).
    pub fn from_json(text: &str) -> anyhow::Result<Self> {
        #[derive(Deserialize)]
        struct Probe {
            format_version: Option<u32>,
        }
        let probe: Probe = serde_json::from_str(text).context("not a JSON object")?;
        match probe.format_version {
            Some(FORMAT_VERSION) => {}
            Some(v) => bail!(
                "network file has format version {v}, this build reads only version {FORMAT_VERSION}; retrain or convert it"
            ),
            None => bail!(
                "network file has no `format_version` field; it was not written by this crate"
            ),
        }
        let nets: Self = serde_json::from_str(text).context("malformed network file")?;
        for (j, net) in &nets.joints {
            if *j >= nets.chain.dof() {
                bail!(
                    "network for joint {} but the chain has {} joints",
                    j + 1,
                    nets.chain.dof()
                );
            }
            if net.consequents.len() != net.consequent_count()
                || net.mfs.len() != net.inputs()
                || net.scale.len() != net.inputs()
            {
                bail!("network for joint {} is internally inconsistent", j + 1);
            }
        }
        Ok(nets)
    }

    /// Network of joint `j` (0-based), if present.
    pub fn joint(&self, j: usize) -> Option<&Anfis> {
        self.joints.iter().find(|(k, _)| *k == j).map(|(_, n)| n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(f: impl Fn(f64, f64) -> f64, n: usize) -> DataSet {
        let mut x = Vec::new();
        let mut y = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (a, b) = (
                    i as f64 / (n - 1) as f64 * 2.0 - 0.5,
                    j as f64 / (n - 1) as f64 * 3.0,
                );
                x.extend([a, b]);
                y.push(f(a, b));
            }
        }
        DataSet { n_inputs: 2, x, y }
    }

    #[test]
    fn a_linear_target_is_reproduced_exactly_by_the_least_squares_step() {
        let data = set(|a, b| 3.0 * a - 2.0 * b + 0.5, 15);
        let opts = TrainOptions {
            epochs: 1,
            ..Default::default()
        };
        let (net, summary) = train(&data, None, &opts, |_| {}).unwrap();
        assert!(summary.train_rmse < 1e-9, "rmse {}", summary.train_rmse);
        assert!((net.eval(&[0.3, 1.1]) - (0.9 - 2.2 + 0.5)).abs() < 1e-9);
    }

    #[test]
    fn hybrid_learning_reduces_error_on_a_nonlinear_target() {
        let data = set(|a, b| (2.0 * a).sin() * b.cos(), 21);
        let opts = TrainOptions {
            epochs: 40,
            mf: 3,
            ..Default::default()
        };
        let (_, summary) = train(&data, None, &opts, |_| {}).unwrap();
        let first = summary.history[0].train_rmse;
        assert!(
            summary.train_rmse < 0.8 * first,
            "first {first}, best {}",
            summary.train_rmse
        );
        assert!(summary.train_rmse < 0.05);
    }

    #[test]
    fn premise_gradient_matches_finite_differences() {
        let data = set(|a, b| (a * b).tanh() + a * a, 7);
        for kind in [MfKind::Bell, MfKind::Gaussian] {
            let mut net = Anfis::grid(kind, 2, &data.x, 2);
            net.mfs[0][1].c += 0.13; // move away from the symmetric start
            net.mfs[1][0].a *= 1.3;
            let (ata, aty) = normal_equations(&net, &data, 0..data.len());
            let sol = solve_spd(ata, &aty, 1e-12).unwrap();
            net.consequents.copy_from_slice(sol.as_slice());
            let digits = rule_digits(2, 2);
            let (_, grad) = error_and_gradient(&net, &data, &digits, 0..data.len());
            let sse = |n: &Anfis| error_and_gradient(n, &data, &digits, 0..data.len()).0;
            for (i, m, q) in [(0, 1, 2), (1, 0, 0), (0, 0, 1), (1, 1, 2)] {
                if kind == MfKind::Gaussian && q == 1 {
                    continue;
                }
                let h = 1e-6;
                let mut plus = net.clone();
                let mut minus = net.clone();
                let set_param = |n: &mut Anfis, delta: f64| {
                    let mf = &mut n.mfs[i][m];
                    match q {
                        0 => mf.a += delta,
                        1 => mf.b += delta,
                        _ => mf.c += delta,
                    }
                };
                set_param(&mut plus, h);
                set_param(&mut minus, -h);
                let fd = (sse(&plus) - sse(&minus)) / (2.0 * h);
                let an = grad[(i * 2 + m) * 3 + q];
                assert!(
                    (fd - an).abs() < 1e-5 * (1.0 + fd.abs()),
                    "{kind:?} ({i},{m},{q}): fd {fd} analytic {an}"
                );
            }
        }
    }

    #[test]
    fn accumulated_normal_equations_equal_the_explicit_design_matrix_ones() {
        // 3 inputs, Mf = 3: P = 27 · 4 = 108 and 343 samples, so several blocks and a partial one.
        let mut x = Vec::new();
        let mut y = Vec::new();
        for k in 0..343 {
            let (a, b, c) = ((k % 7) as f64, ((k / 7) % 7) as f64, (k / 49) as f64);
            x.extend([a, b * 0.5, c - 3.0]);
            y.push((a * b).sin() + c);
        }
        let data = DataSet { n_inputs: 3, x, y };
        let net = Anfis::grid(MfKind::Bell, 3, &data.x, 3);
        let (ata, aty) = normal_equations(&net, &data, 0..data.len());
        let p = net.consequent_count();
        let mut design = DMatrix::zeros(data.len(), p);
        let mut s = net.scratch();
        for k in 0..data.len() {
            let sum = net.strengths(data.row(k), &mut s);
            for r in 0..net.rules() {
                for i in 0..3 {
                    design[(k, r * 4 + i)] = s.w[r] / sum * s.u[i];
                }
                design[(k, r * 4 + 3)] = s.w[r] / sum;
            }
        }
        let ref_ata = design.transpose() * &design;
        let ref_aty = design.transpose() * DVector::from_column_slice(&data.y);
        assert!((ata - ref_ata).norm() < 1e-10 && (aty - ref_aty).norm() < 1e-10);
    }

    #[test]
    fn rule_strengths_match_the_direct_product() {
        let data = set(|a, b| a + b, 5);
        let mut x3 = Vec::new();
        for row in data.x.chunks(2) {
            x3.extend([row[0], row[1], row[0] * row[1]]);
        }
        let net = Anfis::grid(MfKind::Bell, 3, &x3, 3);
        let mut s = net.scratch();
        let x = [0.2, 1.7, 0.4];
        let sum = net.strengths(&x, &mut s);
        let digits = rule_digits(3, 3);
        let mut total = 0.0;
        for r in 0..27 {
            let direct: f64 = (0..3)
                .map(|i| {
                    net.mfs[i][digits[r * 3 + i] as usize]
                        .value(MfKind::Bell, (x[i] - net.offset[i]) * net.scale[i])
                })
                .product();
            assert!((direct - s.w[r]).abs() < 1e-15);
            total += direct;
        }
        assert!((total - sum).abs() < 1e-12);
    }

    #[test]
    fn other_format_versions_are_rejected_clearly() {
        let nets = IkNetworks {
            format_version: FORMAT_VERSION,
            chain: crate::spec::Builtin::TwoDofBenchDh.chain(),
            repr: crate::pose::InputRepr::Rpy,
            joints: vec![],
        };
        let text = serde_json::to_string(&nets).unwrap();
        assert!(IkNetworks::from_json(&text).is_ok());
        let bumped = text.replace("\"format_version\":1", "\"format_version\":2");
        let err = IkNetworks::from_json(&bumped).unwrap_err().to_string();
        assert!(err.contains("format version 2"), "{err}");
        assert!(
            IkNetworks::from_json("{}")
                .unwrap_err()
                .to_string()
                .contains("no `format_version`")
        );
    }

    #[test]
    fn step_size_rule_follows_matlab() {
        let o = TrainOptions::default();
        assert!((adapt_step(1.0, &[5.0, 4.0, 3.0, 2.0, 1.0], &o) - 1.1).abs() < 1e-12);
        assert!((adapt_step(1.0, &[5.0, 4.0, 4.5, 4.2, 4.4], &o) - 0.9).abs() < 1e-12);
        assert_eq!(adapt_step(1.0, &[5.0, 4.0, 3.0, 3.5, 3.4], &o), 1.0);
    }
}
