//! Fixed-step classical Runge–Kutta integration shared by the stateful components.

/// One classical RK4 step of `dx/dt = f(x)` (autonomous: inputs are held constant over
/// the communication step, so the right-hand side does not depend on time).
pub(crate) fn rk4_step<const N: usize>(
    x: &[f64; N],
    dt: f64,
    f: &impl Fn(&[f64; N]) -> [f64; N],
) -> [f64; N] {
    let add = |a: &[f64; N], b: &[f64; N], s: f64| -> [f64; N] {
        let mut r = *a;
        for (ri, bi) in r.iter_mut().zip(b) {
            *ri += s * bi;
        }
        r
    };
    let k1 = f(x);
    let k2 = f(&add(x, &k1, 0.5 * dt));
    let k3 = f(&add(x, &k2, 0.5 * dt));
    let k4 = f(&add(x, &k3, dt));
    let mut r = *x;
    for i in 0..N {
        r[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    r
}

/// Advances `x` by the communication step `h` with sub-steps of exactly `internal_step`
/// and, if `h` is not a multiple of it, one final shorter sub-step for the remainder.
///
/// The sub-step count is `floor(h/internal_step)` with a relative tolerance of 1e-9, so
/// that e.g. 1e-3/1e-4 (which is 9.999… or 10.000…02 in floating point) gives 10 equal
/// sub-steps and no spurious 1e-19 s remainder step. This is what makes 10 × 1 ms and
/// 1 × 10 ms identical: both are the same sequence of equal RK4 sub-steps.
pub(crate) fn integrate<const N: usize>(
    x: &[f64; N],
    h: f64,
    internal_step: f64,
    f: impl Fn(&[f64; N]) -> [f64; N],
) -> [f64; N] {
    if h.is_nan() || h <= 0.0 {
        return *x;
    }
    let ratio = h / internal_step;
    let full = (ratio + 1e-9).floor();
    let remainder = h - full * internal_step;
    let mut state = *x;
    for _ in 0..(full as u64) {
        state = rk4_step(&state, internal_step, &f);
    }
    if remainder > 1e-9 * internal_step {
        state = rk4_step(&state, remainder, &f);
    }
    state
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_harmonic_oscillator_is_fourth_order_accurate() {
        // x'' = -x, exact solution cos(t). Error of RK4 at dt = 1e-2 over 2π is ~1e-9.
        let f = |x: &[f64; 2]| [x[1], -x[0]];
        let t_end = 2.0 * std::f64::consts::PI;
        let x = integrate(&[1.0, 0.0], t_end, 1e-2, f);
        assert!((x[0] - 1.0).abs() < 1e-8, "x = {}", x[0]);
        assert!(x[1].abs() < 1e-8, "v = {}", x[1]);
    }

    #[test]
    fn remainder_step_covers_the_whole_interval() {
        // dx/dt = 1 integrates exactly: the result must be h regardless of the split.
        let f = |_: &[f64; 1]| [1.0];
        let x = integrate(&[0.0], 0.00123, 1e-4, f);
        assert!((x[0] - 0.00123).abs() < 1e-15);
        let x = integrate(&[0.0], 1e-3, 1e-4, f);
        assert!((x[0] - 1e-3).abs() < 1e-16);
    }
}
