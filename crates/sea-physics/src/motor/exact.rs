//! Exact integration of the motor over one communication step where its equations are
//! linear, and a reduced RK4 where only the friction is not.
//!
//! With the inputs held over the step, the motor is linear time-invariant in each of three
//! *regimes*, as long as it stays in it for the whole step:
//!
//! * **current loop** (`|V*| ≤ V_s`, V* the terminal voltage the lag demands):
//!   `di/dt = (i_ref − i)/τ_i`;
//! * **supply-saturated** (`|V*| > V_s`): `L·di/dt = ±V_s − R·i − k_e·ω`;
//! * and, for both, **sliding** friction: `|ω| ≥ 14·ω_reg`, where `tanh(ω/ω_reg)` is ±1 to
//!   within 1.4e-12, so the friction is the constant `τ_c·tanh(ω₀/ω_reg)` plus `b·ω`.
//!
//! In a linear regime, with `y = (ω, i, e, m)` (`e` = i_ref or ±V_s, `m` = −τ_friction − τ_load
//! held), the state after the step is `exp(M h)·y₀` and every accumulator is an exact
//! integral: `∫ω dt` and `∫i dt` from two integrator rows added to `M`, `∫ω²`, `∫ω·i`, `∫i²`
//! and the thermal filter's `∫e^{−(h−t)/τ_th}·i² dt` as quadratic forms `y₀ᵀ W y₀`
//! (Van Loan's integrals). All of them depend only on the parameters and `h`: they are
//! computed once ([`ExactStep::new`]) and cached by the motor until `h` changes.
//!
//! ## Which integration a step takes (the rule)
//!
//! 1. **Linear** when the step starts sliding and the regime holds for the whole step. The
//!    check is exact, not sampled: within a regime ω(t) and V*(t) are each a constant plus
//!    two exponentials (or a line and an exponential), so their derivative changes sign at
//!    most once per step (for the saturated regime this needs real eigenvalues or
//!    `h·ω_d < π`, checked with the cache). A switching function (`±ω − 14·ω_reg`,
//!    `V_s ∓ V*`) that is non-negative at both ends of the step and has no interior minimum
//!    (its derivative is not negative at the start *and* positive at the end) is
//!    non-negative throughout. In the current loop an a-priori bound is tried first:
//!    `|V*| ≤ |R − L/τ_i|·max(|i₀|, |i_ref|) + (L/τ_i)·|i_ref| + k_e·(|ω₀| + h·(k_t·max|i| +
//!    |τ_load|)/J)` (friction only ever slows the rotor), which covers every step of a
//!    position loop far from the supply.
//! 2. **Friction zone** (current loop, the a-priori bound holds, but the speed is or may
//!    come within 14·ω_reg): the current, `∫i²` and the thermal filter are still exact; only
//!    `(θ, ω, ∫τ_f·ω, ∫ω·i)` are integrated, by RK4 with the current evaluated exactly at
//!    each stage, on sub-steps no longer than `0.25/λ_f`, `λ_f = (τ_c/ω_reg + b)/J` the
//!    steepest friction slope (3 sub-steps per 1 ms for the EC 45, 1 for the EC 90) — or
//!    its slope `λ_f·sech²(x)` at the nearest distance `x = |ω|/ω_reg` ∈ {1, 1.5, 2, 3} the
//!    step stays beyond (by its start less twice the estimated travel; one sub-step for the
//!    EC 45 from 1.5·ω_reg, which is most of a moving position loop's friction zone) — more
//!    when the speed would move by more than `0.25·ω_reg` per sub-step across the tanh
//!    (a fast reversal), but never more than the full RK4 takes (`h/internal_step`).
//! 3. **Fallback**: anything else — the supply limit switching in or out within the step,
//!    or the supply saturated near standstill — takes the full RK4 on `internal_step` as
//!    before.

use super::{MotorInputs, MotorParams, MotorState, StepKind};
use crate::linear::{Matrix, QuadraticForm4, monomials};

/// `|ω|/ω_reg` from which the friction counts as sliding: `1 − tanh(14) = 1.4e-12`.
pub(super) const SLIDING: f64 = 14.0;

/// Longest friction-zone RK4 sub-step as a fraction of the friction time constant
/// `1/λ_f` (λ_f·dt ≤ 0.25 keeps RK4's error per sub-step below 1e-5 of the state change).
const FRICTION_ZONE_REACH: f64 = 0.25;

/// Distances from standstill, |ω|/ω_reg, with upper bounds of sech² there (1 − tanh²: 3 →
/// 0.009866, 2 → 0.070651, 1.5 → 0.180707, 1 → 0.419974), nearest last.
const STIFFNESS_TIERS: [(f64, f64); 4] =
    [(3.0, 0.00987), (2.0, 0.0707), (1.5, 0.1808), (1.0, 0.42)];

/// Largest speed change per friction-zone sub-step, in units of ω_reg: the tanh bends over
/// about one ω_reg, and RK4 must resolve the bend when the rotor crosses it quickly.
const TRAVEL: f64 = 0.25;

/// One regime's exact step: rows of `exp(M h)` and the quadratic forms, on
/// `y = (ω, i, e, m)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Propagator {
    /// θ(h) − θ(0).
    angle: [f64; 4],
    /// ∫ i dt.
    charge: [f64; 4],
    speed: [f64; 4],
    current: [f64; 4],
    speed_sq: QuadraticForm4,
    speed_current: QuadraticForm4,
    current_sq: QuadraticForm4,
    /// ∫ e^{−(h−t)/τ_th} i² dt.
    thermal: QuadraticForm4,
    /// The regime's switching functions have at most one critical point per step.
    single_extremum: bool,
}

#[inline]
fn dot(a: &[f64; 4], y: &[f64; 4]) -> f64 {
    a[0] * y[0] + a[1] * y[1] + a[2] * y[2] + a[3] * y[3]
}

impl Propagator {
    /// `electrical[i][j]`: the current row of `M` on `(ω, i, e)` for this regime.
    fn new(p: &MotorParams, current_row: [f64; 3], h: f64) -> Self {
        let j = p.total_inertia();
        // z = (θ, q, ω, i, e, m).
        let mut m = Matrix::zeros(6);
        m[(0, 2)] = 1.0;
        m[(1, 3)] = 1.0;
        m[(2, 2)] = -p.viscous_friction / j;
        m[(2, 3)] = p.torque_constant / j;
        m[(2, 5)] = 1.0 / j;
        m[(3, 2)] = current_row[0];
        m[(3, 3)] = current_row[1];
        m[(3, 4)] = current_row[2];
        let phi = m.expm(h);
        let row = |r: usize| [phi[(r, 2)], phi[(r, 3)], phi[(r, 4)], phi[(r, 5)]];
        let mut my = Matrix::zeros(4);
        for a in 0..4 {
            for b in 0..4 {
                my[(a, b)] = m[(a + 2, b + 2)];
            }
        }
        let form = |qa: usize, qb: usize, shift: f64| {
            let mut q = Matrix::zeros(4);
            q[(qa, qb)] += 0.5;
            q[(qb, qa)] += 0.5;
            let mut ms = my.clone();
            for a in 0..4 {
                ms[(a, a)] += shift;
            }
            ms.quadratic_integral(&q, h)
        };
        let inv_thermal = 1.0 / p.thermal_time_constant;
        // ∫ e^{−(h−t)/τ_th}·i² dt = e^{−h/τ_th}·∫ (e^{t/(2τ_th)}·y)ᵀ Q (e^{t/(2τ_th)}·y) dt.
        let thermal = QuadraticForm4::from_matrix(
            &form(1, 1, 0.5 * inv_thermal).scaled((-h * inv_thermal).exp()),
        );
        let packed = |w: Matrix| QuadraticForm4::from_matrix(&w);
        // Eigenvalues of the (ω, i) block: real, or oscillating slowly enough that a
        // derivative changes sign at most once within h.
        let (a, b, c, d) = (my[(0, 0)], my[(0, 1)], my[(1, 0)], my[(1, 1)]);
        let trace = a + d;
        let disc = trace * trace - 4.0 * (a * d - b * c);
        let single_extremum = disc >= 0.0 || 0.5 * (-disc).sqrt() * h < std::f64::consts::PI;
        Self {
            angle: row(0),
            charge: row(1),
            speed: row(2),
            current: row(3),
            speed_sq: packed(form(0, 0, 0.0)),
            speed_current: packed(form(0, 1, 0.0)),
            current_sq: packed(form(1, 1, 0.0)),
            thermal,
            single_extremum,
        }
    }
}

/// Everything a step of length `h` needs, computed once per parameter set and `h`.
#[derive(Debug, Clone, PartialEq, Default)]
pub(super) struct ExactStep {
    h: f64,
    lag: Propagator,
    saturated: Propagator,
    thermal_decay: f64,
    /// Friction-zone RK4: the number of sub-steps the friction's stiffness asks for, their
    /// length and e^{−dt/(2τ_i)}; the most sub-steps a step may take (those of the full
    /// RK4); `(1 − e^{−h/τ_i})·k_t·h/J`, the most speed change per ampere of `i_ref − i`
    /// that the current's approach adds over the step.
    substeps: u32,
    substep: f64,
    half_decay: f64,
    /// `(x, sub-steps, their length, e^{−dt/(2τ_i)})` for a step that stays at least x·ω_reg
    /// from standstill (x from [`STIFFNESS_TIERS`], farthest first), where the friction's
    /// slope is at most that tier's sech² times its slope at standstill.
    tiers: [(f64, u32, f64, f64); STIFFNESS_TIERS.len()],
    max_substeps: u32,
    current_reach: f64,
}

impl ExactStep {
    pub(super) fn new(p: &MotorParams, h: f64) -> Self {
        let inv_tau = 1.0 / p.current_time_constant;
        let inv_l = 1.0 / p.terminal_inductance;
        let lag = Propagator::new(p, [0.0, -inv_tau, inv_tau], h);
        let saturated = Propagator::new(
            p,
            [
                -p.back_emf_constant * inv_l,
                -p.terminal_resistance * inv_l,
                inv_l,
            ],
            h,
        );
        let max_substeps = (h / p.internal_step - 1e-9).ceil().clamp(1.0, 1e6) as u32;
        // Sub-steps for a friction slope of `sech2` times the slope at standstill.
        let split = |sech2: f64| {
            let slope = (sech2 * p.coulomb_friction_torque / p.friction_regularisation_speed
                + p.viscous_friction)
                / p.total_inertia();
            let longest = if slope > 0.0 {
                (FRICTION_ZONE_REACH / slope).max(p.internal_step)
            } else {
                h
            };
            let n = ((h / longest - 1e-9).ceil().max(1.0) as u32).min(max_substeps);
            let dt = h / f64::from(n);
            (n, dt, (-0.5 * dt * inv_tau).exp())
        };
        let (substeps, substep, half_decay) = split(1.0);
        let tiers = STIFFNESS_TIERS.map(|(x, sech2)| {
            let (n, dt, half_decay) = split(sech2);
            (x, n, dt, half_decay)
        });
        Self {
            h,
            lag,
            saturated,
            thermal_decay: (-h / p.thermal_time_constant).exp(),
            substeps,
            substep,
            half_decay,
            tiers,
            max_substeps,
            current_reach: -(-h * inv_tau).exp_m1() * p.torque_constant * h / p.total_inertia(),
        }
    }

    pub(super) fn step_size(&self) -> f64 {
        self.h
    }
}

/// Advances `s` by the cached step with the inputs held and says how; `None` (and `s`
/// untouched) when the step needs the full RK4 fallback.
pub(super) fn step(
    p: &MotorParams,
    c: &ExactStep,
    s: &mut MotorState,
    inputs: &MotorInputs,
    reference: f64,
) -> Option<StepKind> {
    let h = c.h;
    let (w0, i0) = (s.speed, s.current);
    let inv_tau = 1.0 / p.current_time_constant;
    let (r, l, ke, kt) = (
        p.terminal_resistance,
        p.terminal_inductance,
        p.back_emf_constant,
        p.torque_constant,
    );
    let j = p.total_inertia();
    let load = inputs.load_torque;
    // The lag's voltage demand V* = (R − L/τ)·i + (L/τ)·i_ref + k_e·ω.
    let demand = |i: f64, w: f64| (r - l * inv_tau) * i + l * inv_tau * reference + ke * w;
    let demand0 = demand(i0, w0);
    let saturated = demand0.abs() > p.supply_voltage;
    // The a-priori bound of |V*| over the step in the current loop (see the module doc).
    let i_max = i0.abs().max(reference.abs());
    let w_max = w0.abs() + h * (kt * i_max + load.abs()) / j;
    let lag_bounded = !saturated
        && (r - l * inv_tau).abs() * i_max + l * inv_tau * reference.abs() + ke * w_max
            <= p.supply_voltage;
    let x0 = w0 / p.friction_regularisation_speed;
    if x0.abs() >= SLIDING {
        let coulomb = p.coulomb_friction_torque * sliding_tanh(x0);
        let m = -coulomb - load;
        let (prop, e) = if saturated {
            (&c.saturated, p.supply_voltage.copysign(demand0))
        } else {
            (&c.lag, reference)
        };
        let y = [w0, i0, e, m];
        let w1 = dot(&prop.speed, &y);
        let i1 = dot(&prop.current, &y);
        let accel = |i: f64, w: f64| (kt * i - p.viscous_friction * w + m) / j;
        let di = |i: f64, w: f64| {
            if saturated {
                (e - r * i - ke * w) / l
            } else {
                (reference - i) * inv_tau
            }
        };
        let (a0, a1) = (accel(i0, w0), accel(i1, w1));
        // A function non-negative at both ends, with at most one critical point, is
        // non-negative throughout unless it has an interior minimum.
        let holds = |f1: f64, d0: f64, d1: f64| f1 >= 0.0 && !(d0 < 0.0 && d1 > 0.0);
        let sign = w0.signum();
        let boundary = SLIDING * p.friction_regularisation_speed;
        // In the current loop |ω| cannot fall faster than the largest braking torque
        // allows: s·ω(t) ≥ s·ω₀·(1 − (b/J)·h) − h·(k_t·max|i| + τ_c + |τ_load|)/J.
        let slowest = w0.abs() * (1.0 - h * p.viscous_friction / j)
            - h * (kt * i_max + p.coulomb_friction_torque + load.abs()) / j;
        // Without viscous friction the current loop's acceleration is monotone (it follows
        // the current's exponential), so an interior minimum of s·ω lies at most h·|a₀|
        // below s·ω₀.
        let monotone_dip = !saturated
            && p.viscous_friction == 0.0
            && sign * w0 - h * a0.abs() >= boundary
            && sign * w1 >= boundary;
        let mut valid = (!saturated && slowest >= boundary)
            || monotone_dip
            || (prop.single_extremum && holds(sign * w1 - boundary, sign * a0, sign * a1));
        if valid && !lag_bounded {
            let v1 = demand(i1, w1);
            let dv = |i: f64, w: f64, a: f64| (r - l * inv_tau) * di(i, w) + ke * a;
            let (dv0, dv1) = (dv(i0, w0, a0), dv(i1, w1, a1));
            valid = if saturated {
                // σ·V* − V_s must stay positive.
                let sigma = e.signum();
                let f1 = sigma * v1 - p.supply_voltage;
                f1 > 0.0 && holds(f1, sigma * dv0, sigma * dv1)
            } else {
                holds(p.supply_voltage - v1, -dv0, -dv1) && holds(p.supply_voltage + v1, dv0, dv1)
            };
        }
        if valid {
            let mono = monomials(&y);
            let travel = dot(&prop.angle, &y);
            let current_sq = prop.current_sq.eval(&mono);
            let electrical = if saturated {
                e * dot(&prop.charge, &y)
            } else {
                r * current_sq + 0.5 * l * (i1 * i1 - i0 * i0) + ke * prop.speed_current.eval(&mono)
            };
            s.angle += travel;
            s.speed = w1;
            s.current = i1;
            s.filtered_current_squared = c.thermal_decay * s.filtered_current_squared
                + prop.thermal.eval(&mono) / p.thermal_time_constant;
            s.electrical_energy += electrical;
            s.copper_loss += r * current_sq;
            s.friction_loss += coulomb * travel + p.viscous_friction * prop.speed_sq.eval(&mono);
            s.load_work += load * travel;
            return Some(StepKind::Linear);
        }
    }
    if !lag_bounded {
        return None;
    }
    friction_zone(p, c, s, load, reference);
    Some(StepKind::FrictionZone)
}

/// The current loop with the friction integrated numerically (rule 2 of the module doc).
fn friction_zone(p: &MotorParams, c: &ExactStep, s: &mut MotorState, load: f64, reference: f64) {
    let prop = &c.lag;
    let i0 = s.current;
    // The current and its integrals do not depend on ω or m in the current loop.
    let ye = [0.0, i0, reference, 0.0];
    let mono = monomials(&ye);
    let i1 = dot(&prop.current, &ye);
    let current_sq = prop.current_sq.eval(&mono);
    let (kt, coulomb, viscous) = (
        p.torque_constant,
        p.coulomb_friction_torque,
        p.viscous_friction,
    );
    let inv_j = 1.0 / p.total_inertia();
    let inv_wr = 1.0 / p.friction_regularisation_speed;
    // (ω', τ_f·ω, i·ω) at speed w and current i. tanh(x) = 1 − 2/(e^{2x} + 1): one exp
    // instead of libm's tanh (half the cost; the same value to ~1e-16 absolute, and no
    // overflow since e^{2x} = inf gives exactly 1).
    let f = |w: f64, i: f64| {
        let tanh = 1.0 - 2.0 / ((2.0 * w * inv_wr).exp() + 1.0);
        let friction = coulomb * tanh + viscous * w;
        ((kt * i - friction - load) * inv_j, friction * w, i * w)
    };
    // Sub-steps: as many as the friction's stiffness asks for, and enough that the speed
    // moves at most TRAVEL·ω_reg per sub-step across the tanh (estimated from the
    // acceleration now and what the current's approach adds), at most the full RK4's.
    // Away from standstill the friction's slope is the standstill slope times
    // sech²(ω/ω_reg): a step that stays beyond a tier's distance (its start less twice the
    // estimated travel) takes that tier's fewer sub-steps.
    let (a0, _, _) = f(s.speed, i0);
    let travel = c.h * a0.abs() + c.current_reach * (i0 - reference).abs();
    let nearest = (s.speed.abs() - 2.0 * travel) * inv_wr;
    let (stiff_n, stiff_dt, stiff_decay) = c.tiers.iter().find(|tier| nearest >= tier.0).map_or(
        (c.substeps, c.substep, c.half_decay),
        |&(_, n, dt, decay)| (n, dt, decay),
    );
    let wanted = (travel * inv_wr / TRAVEL).ceil();
    let (substeps, dt, half_decay) = if wanted <= f64::from(stiff_n) {
        (stiff_n, stiff_dt, stiff_decay)
    } else {
        let n = (wanted as u32).min(c.max_substeps).max(stiff_n);
        let dt = c.h / f64::from(n);
        (n, dt, (-0.5 * dt / p.current_time_constant).exp())
    };
    let (mut angle, mut w, mut friction_loss, mut power) = (0.0, s.speed, 0.0, 0.0);
    let mut offset = i0 - reference;
    for _ in 0..substeps {
        let i_start = reference + offset;
        let offset_mid = offset * half_decay;
        let i_mid = reference + offset_mid;
        offset = offset_mid * half_decay;
        let i_end = reference + offset;
        let (a1, f1, p1) = f(w, i_start);
        let w2 = w + 0.5 * dt * a1;
        let (a2, f2, p2) = f(w2, i_mid);
        let w3 = w + 0.5 * dt * a2;
        let (a3, f3, p3) = f(w3, i_mid);
        let w4 = w + dt * a3;
        let (a4, f4, p4) = f(w4, i_end);
        angle += dt / 6.0 * (w + 2.0 * w2 + 2.0 * w3 + w4);
        friction_loss += dt / 6.0 * (f1 + 2.0 * f2 + 2.0 * f3 + f4);
        power += dt / 6.0 * (p1 + 2.0 * p2 + 2.0 * p3 + p4);
        w += dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }
    let (r, l) = (p.terminal_resistance, p.terminal_inductance);
    s.angle += angle;
    s.speed = w;
    s.current = i1;
    s.filtered_current_squared = c.thermal_decay * s.filtered_current_squared
        + prop.thermal.eval(&mono) / p.thermal_time_constant;
    s.electrical_energy +=
        r * current_sq + 0.5 * l * (i1 * i1 - i0 * i0) + p.back_emf_constant * power;
    s.copper_loss += r * current_sq;
    s.friction_loss += friction_loss;
    s.load_work += load * angle;
}

/// |x| from which tanh(x) rounds to ±1 exactly: 1 − tanh(20) = 8.5e-18 is below half an
/// ulp of 1 (5.6e-17).
const TANH_IS_ONE: f64 = 20.0;

/// libm's tanh, without the call where its result is exactly ±1 (the sliding steps beyond
/// 20·ω_reg).
#[inline]
pub(super) fn sliding_tanh(x: f64) -> f64 {
    if x.abs() >= TANH_IS_ONE {
        1.0f64.copysign(x)
    } else {
        x.tanh()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sliding_tanh_is_libm_tanh() {
        for i in 0..=20_000 {
            let x = 10.0 + f64::from(i) * 1e-3;
            assert_eq!(sliding_tanh(x).to_bits(), x.tanh().to_bits(), "{x}");
            assert_eq!(sliding_tanh(-x).to_bits(), (-x).tanh().to_bits(), "{x}");
        }
        assert_eq!(sliding_tanh(f64::INFINITY), 1.0);
        assert!(sliding_tanh(f64::NAN).is_nan());
    }
}
