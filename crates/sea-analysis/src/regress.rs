//! Linear model `τ ~ 1 + Δθ` as in thesis Tables 3.2–3.8 (ordinary least squares), and
//! the hysteresis width of the τ–Δθ loop (Fig. 3.11) as a percentage of full scale.

use anyhow::{Result, bail};

/// One coefficient of the linear model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficient {
    /// Estimate.
    pub estimate: f64,
    /// Standard error.
    pub se: f64,
    /// t statistic (estimate / SE).
    pub t_stat: f64,
    /// Two-sided p-value (normal approximation of Student's t, exact enough for the
    /// 10⁴–10⁵ degrees of freedom of these records).
    pub p_value: f64,
}

/// Result of the fit, with the fields of the thesis's tables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearFit {
    /// Intercept \[N·m\].
    pub intercept: Coefficient,
    /// Slope = stiffness \[N·m/rad\].
    pub slope: Coefficient,
    /// Number of observations.
    pub observations: usize,
    /// Error degrees of freedom (n − 2).
    pub dof: usize,
    /// Root mean squared error √(SSE/(n − 2)) \[N·m\].
    pub rmse: f64,
    /// R².
    pub r_squared: f64,
    /// Adjusted R².
    pub adjusted_r_squared: f64,
    /// F statistic vs the constant model.
    pub f_statistic: f64,
}

/// Complementary error function (Numerical Recipes' Chebyshev fit, |error| < 1.2e-7).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.265_512_23
            + t * (1.000_023_68
                + t * (0.374_091_96
                    + t * (0.096_784_18
                        + t * (-0.186_288_06
                            + t * (0.278_868_07
                                + t * (-1.135_203_98
                                    + t * (1.488_515_87
                                        + t * (-0.822_152_23 + t * 0.170_872_77)))))))))
            .exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

fn coefficient(estimate: f64, se: f64) -> Coefficient {
    let t_stat = estimate / se;
    Coefficient {
        estimate,
        se,
        t_stat,
        p_value: erfc(t_stat.abs() / std::f64::consts::SQRT_2),
    }
}

/// Fits `y = a + b·x` by ordinary least squares.
pub fn fit(x: &[f64], y: &[f64]) -> Result<LinearFit> {
    let n = x.len();
    if n != y.len() {
        bail!("x and y lengths differ ({} vs {})", n, y.len());
    }
    if n < 3 {
        bail!("need at least 3 observations, have {n}");
    }
    let nf = n as f64;
    let mx = x.iter().sum::<f64>() / nf;
    let my = y.iter().sum::<f64>() / nf;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (&xi, &yi) in x.iter().zip(y) {
        let (dx, dy) = (xi - mx, yi - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    if sxx <= 0.0 {
        bail!("x is constant: the slope is undetermined");
    }
    let b = sxy / sxx;
    let a = my - b * mx;
    let sse: f64 = x
        .iter()
        .zip(y)
        .map(|(&xi, &yi)| {
            let r = yi - a - b * xi;
            r * r
        })
        .sum();
    let dof = n - 2;
    let s2 = sse / dof as f64;
    let r_squared = if syy > 0.0 { 1.0 - sse / syy } else { 1.0 };
    Ok(LinearFit {
        intercept: coefficient(a, (s2 * (1.0 / nf + mx * mx / sxx)).sqrt()),
        slope: coefficient(b, (s2 / sxx).sqrt()),
        observations: n,
        dof,
        rmse: s2.sqrt(),
        r_squared,
        adjusted_r_squared: 1.0 - (1.0 - r_squared) * (nf - 1.0) / dof as f64,
        f_statistic: if sse > 0.0 {
            (syy - sse) / s2
        } else {
            f64::INFINITY
        },
    })
}

impl LinearFit {
    /// The fit as a Markdown table laid out like the thesis's Tables 3.2–3.8.
    pub fn markdown(&self, title: &str) -> String {
        let row = |name: &str, c: &Coefficient| {
            format!(
                "| {name} | {:.6} | {:.4e} | {:.2} | {:.3e} |\n",
                c.estimate, c.se, c.t_stat, c.p_value
            )
        };
        let mut s = format!("**{title}** — linear regression model τ ~ 1 + Δθ\n\n");
        s += "| | Estimate | SE | tStat | pValue |\n|---|---|---|---|---|\n";
        s += &row("Intercept", &self.intercept);
        s += &row("Δθ", &self.slope);
        s += "\n| Observations | Error DoF | RMSE [N·m] | R² | adjusted R² | F vs constant |\n|---|---|---|---|---|---|\n";
        s += &format!(
            "| {} | {} | {:.4} | {:.5} | {:.5} | {:.4e} |\n",
            self.observations,
            self.dof,
            self.rmse,
            self.r_squared,
            self.adjusted_r_squared,
            self.f_statistic
        );
        s
    }
}

/// Hysteresis of the τ–Δθ characteristic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hysteresis {
    /// Largest difference between the mean torque on the loading (Δθ increasing) and the
    /// unloading branch at the same deflection \[N·m\].
    pub width: f64,
    /// Full scale: max − min torque of the record \[N·m\].
    pub full_scale: f64,
    /// `100·width/full_scale` \[%\].
    pub percent_full_scale: f64,
}

/// Hysteresis per the thesis's definition (§2.3.2: the maximum difference between the
/// "there and back" readings, as % of full scale). The deflection range between its 5th
/// and 95th percentiles is cut into `bins` bins; in each, the mean torque of samples with
/// increasing deflection is compared with that of decreasing ones (bins with fewer than
/// 5 samples on either branch are skipped). The comparison uses the residuals of the
/// linear fit, so that the slope within a bin does not leak into the width.
pub fn hysteresis(deflection: &[f64], torque: &[f64], bins: usize) -> Result<Hysteresis> {
    let n = deflection.len();
    if n != torque.len() || n < 10 {
        bail!("need equal-length records of at least 10 samples");
    }
    let mut sorted: Vec<f64> = deflection.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (lo, hi) = (sorted[n / 20], sorted[n - 1 - n / 20]);
    if hi <= lo {
        bail!("the deflection does not vary");
    }
    let line = fit(deflection, torque)?;
    let residual =
        |i: usize| torque[i] - line.intercept.estimate - line.slope.estimate * deflection[i];
    let min_samples = 5;
    let mut up = vec![(0.0, 0usize); bins];
    let mut down = vec![(0.0, 0usize); bins];
    for i in 1..n - 1 {
        let d = deflection[i];
        if d < lo || d >= hi {
            continue;
        }
        let rate = deflection[i + 1] - deflection[i - 1];
        if rate == 0.0 {
            continue;
        }
        let b = (((d - lo) / (hi - lo)) * bins as f64) as usize;
        let slot = if rate > 0.0 { &mut up[b] } else { &mut down[b] };
        slot.0 += residual(i);
        slot.1 += 1;
    }
    let mut width: f64 = 0.0;
    let mut compared = 0;
    for b in 0..bins {
        if up[b].1 >= min_samples && down[b].1 >= min_samples {
            let diff = up[b].0 / up[b].1 as f64 - down[b].0 / down[b].1 as f64;
            width = width.max(diff.abs());
            compared += 1;
        }
    }
    if compared == 0 {
        bail!("no deflection bin has samples on both branches");
    }
    let (tmin, tmax) = torque
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
            (a.min(t), b.max(t))
        });
    let full_scale = tmax - tmin;
    Ok(Hysteresis {
        width,
        full_scale,
        percent_full_scale: 100.0 * width / full_scale,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ols_matches_hand_computed_statistics() {
        // y = 1 + 2x + residuals (+1, −1, −1, +1): Sxx = 5, Sxy = 10, Syy = 24, SSE = 4.
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [2.0, 2.0, 4.0, 8.0];
        let f = fit(&x, &y).unwrap();
        assert!((f.slope.estimate - 2.0).abs() < 1e-12);
        assert!((f.intercept.estimate - 1.0).abs() < 1e-12);
        assert_eq!((f.observations, f.dof), (4, 2));
        assert!((f.rmse - 2f64.sqrt()).abs() < 1e-12);
        assert!((f.slope.se - (2.0f64 / 5.0).sqrt()).abs() < 1e-12);
        // SE(a) = √(s²·(1/n + x̄²/Sxx)) = √(2·(0.25 + 0.45)).
        assert!((f.intercept.se - 1.4f64.sqrt()).abs() < 1e-12);
        assert!((f.r_squared - (1.0 - 4.0 / 24.0)).abs() < 1e-12);
        assert!((f.adjusted_r_squared - (1.0 - (4.0 / 24.0) * 3.0 / 2.0)).abs() < 1e-12);
        assert!((f.f_statistic - 10.0).abs() < 1e-9);
        assert!(fit(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).is_err());
    }

    #[test]
    fn erfc_reference_values() {
        assert!((erfc(0.0) - 1.0).abs() < 1e-7);
        assert!((erfc(1.0) - 0.157_299_207).abs() < 2e-7);
        assert!((erfc(-1.0) - 1.842_700_793).abs() < 2e-7);
        assert!(erfc(40.0) < 1e-300);
    }

    #[test]
    fn hysteresis_of_a_parallelogram_loop() {
        // τ = K·Δθ ± 0.5 depending on the direction: width 1 N·m.
        let k = 1000.0;
        let mut d = Vec::new();
        let mut t = Vec::new();
        for i in 0..4000 {
            let phase = i as f64 / 1000.0 * std::f64::consts::TAU;
            let x = 0.01 * phase.sin();
            let rising = phase.cos() > 0.0;
            d.push(x);
            t.push(k * x + if rising { 0.5 } else { -0.5 });
        }
        let h = hysteresis(&d, &t, 40).unwrap();
        assert!((h.width - 1.0).abs() < 1e-5, "{h:?}");
        assert!((h.full_scale - 21.0).abs() < 1e-3);
        assert!((h.percent_full_scale - 100.0 * h.width / 21.0).abs() < 1e-9);
        // Without the loop: zero width.
        let t0: Vec<f64> = d.iter().map(|x| k * x).collect();
        assert!(hysteresis(&d, &t0, 40).unwrap().width < 1e-9);
    }
}
