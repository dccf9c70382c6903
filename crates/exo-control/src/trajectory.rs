//! Exercise paths and the patient's interaction torques.
//!
//! * [`Path`]: columns of a CSV (`t` or `time` \[s\], then any named channels: joint angles,
//!   poses) sampled at any time with linear or cubic interpolation, holding the first value
//!   before the start and the last after the end (an exercise ends at rest, not
//!   extrapolated past the stops).
//! * [`PushRelease`]: the torque a patient applies to one joint — a smooth rise, a plateau and
//!   a smooth release — with its impulse, which the viscous admittance turns into a
//!   displacement (impulse/β).

use serde::{Deserialize, Serialize};

/// How samples between CSV rows are interpolated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Interpolation {
    /// Piecewise linear.
    Linear,
    /// Monotone cubic Hermite (Fritsch–Carlson): C¹, and never overshoots the data, so a
    /// path that stays inside the stops stays inside between samples too.
    Cubic,
}

/// A sampled path: strictly increasing times and one column per channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Path {
    names: Vec<String>,
    times: Vec<f64>,
    columns: Vec<Vec<f64>>,
    /// Hermite slopes per column (for [`Interpolation::Cubic`]).
    slopes: Vec<Vec<f64>>,
}

impl Path {
    /// Builds a path; every column has one value per time, times strictly increase.
    pub fn new(
        names: Vec<String>,
        times: Vec<f64>,
        columns: Vec<Vec<f64>>,
    ) -> Result<Self, String> {
        if times.is_empty() {
            return Err("the path has no rows".into());
        }
        if names.len() != columns.len() {
            return Err(format!(
                "{} names for {} columns",
                names.len(),
                columns.len()
            ));
        }
        for w in times.windows(2) {
            if w[1].is_nan() || w[0].is_nan() || w[1] <= w[0] {
                return Err(format!(
                    "times must increase strictly: {} is followed by {}",
                    w[0], w[1]
                ));
            }
        }
        for (n, c) in names.iter().zip(&columns) {
            if c.len() != times.len() {
                return Err(format!(
                    "column `{n}` has {} values for {} times",
                    c.len(),
                    times.len()
                ));
            }
            if let Some(v) = c.iter().find(|v| !v.is_finite()) {
                return Err(format!("column `{n}` holds a non-finite value {v}"));
            }
        }
        let slopes = columns.iter().map(|c| monotone_slopes(&times, c)).collect();
        Ok(Self {
            names,
            times,
            columns,
            slopes,
        })
    }

    /// Parses CSV text: a header with a time column (`t`, `time`, `t_s` or `time_s`) and
    /// named value columns.
    pub fn from_csv(text: &str) -> Result<Self, String> {
        let mut rd = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let header = rd
            .headers()
            .map_err(|e| format!("CSV header: {e}"))?
            .clone();
        let time_col = header
            .iter()
            .position(|h| matches!(h, "t" | "time" | "t_s" | "time_s"))
            .ok_or_else(|| {
                format!(
                    "no time column (`t` or `time`) in the header `{}`",
                    header.iter().collect::<Vec<_>>().join(",")
                )
            })?;
        let names: Vec<String> = header
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != time_col)
            .map(|(_, h)| h.to_string())
            .collect();
        let mut times = Vec::new();
        let mut columns = vec![Vec::new(); names.len()];
        for (row, rec) in rd.records().enumerate() {
            let rec = rec.map_err(|e| format!("CSV row {}: {e}", row + 2))?;
            let mut k = 0;
            for (i, field) in rec.iter().enumerate() {
                let v: f64 = field.parse().map_err(|_| {
                    format!(
                        "CSV row {} column `{}`: `{field}` is not a number",
                        row + 2,
                        &header[i]
                    )
                })?;
                if i == time_col {
                    times.push(v);
                } else {
                    columns[k].push(v);
                    k += 1;
                }
            }
        }
        Self::new(names, times, columns)
    }

    /// Reads a CSV file (see [`Path::from_csv`]).
    pub fn from_csv_file(path: &std::path::Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read path file {}: {e}", path.display()))?;
        Self::from_csv(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Channel names, in file order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Index of a channel.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Time of the last row \[s\].
    pub fn end_time(&self) -> f64 {
        *self.times.last().expect("a path has rows")
    }

    /// Time of the first row \[s\].
    pub fn start_time(&self) -> f64 {
        self.times[0]
    }

    /// Value of channel `column` at time `t`.
    pub fn sample(&self, column: usize, t: f64, interpolation: Interpolation) -> f64 {
        self.value_at(column, self.locate(t, 0), interpolation)
    }

    /// Where `t` falls in the path, searching from the interval `hint` (the previous
    /// call's): a player stepping forward by less than a row finds its interval in one or
    /// two comparisons instead of a binary search over the whole table.
    pub fn locate(&self, t: f64, hint: usize) -> PathPosition {
        let ts = &self.times;
        let n = ts.len();
        if n == 1 || t <= ts[0] {
            return PathPosition::Start;
        }
        if t >= ts[n - 1] {
            return PathPosition::End;
        }
        // The interval [ts[i], ts[i+1]) that contains t (times increase strictly).
        let inside = |i: usize| i + 1 < n && ts[i] <= t && t < ts[i + 1];
        let index = if inside(hint) {
            hint
        } else if inside(hint + 1) {
            hint + 1
        } else {
            ts.partition_point(|&x| x <= t) - 1
        };
        PathPosition::Interval {
            index,
            fraction: (t - ts[index]) / (ts[index + 1] - ts[index]),
        }
    }

    /// Value of channel `column` at a position from [`Path::locate`].
    pub fn value_at(&self, column: usize, at: PathPosition, interpolation: Interpolation) -> f64 {
        self.value_with(column, &self.weights(at, interpolation))
    }

    /// The interpolation weights at a position from [`Path::locate`]: they depend on the
    /// position only, so a player sampling many channels at one time computes them once
    /// ([`Path::value_with`] per channel gives what [`Path::value_at`] gives, to the bit).
    pub fn weights(&self, at: PathPosition, interpolation: Interpolation) -> PathWeights {
        match at {
            PathPosition::Start => PathWeights::Row(0),
            PathPosition::End => PathWeights::Row(self.times.len() - 1),
            PathPosition::Interval { index, fraction } => match interpolation {
                Interpolation::Linear => PathWeights::Linear { index, fraction },
                Interpolation::Cubic => {
                    let dt = self.times[index + 1] - self.times[index];
                    let s = fraction;
                    let (s2, s3) = (s * s, s * s * s);
                    PathWeights::Cubic {
                        index,
                        h00: 2.0 * s3 - 3.0 * s2 + 1.0,
                        h10_dt: (s3 - 2.0 * s2 + s) * dt,
                        h01: -2.0 * s3 + 3.0 * s2,
                        h11_dt: (s3 - s2) * dt,
                    }
                }
            },
        }
    }

    /// Value of channel `column` with the weights from [`Path::weights`].
    pub fn value_with(&self, column: usize, w: &PathWeights) -> f64 {
        let ys = &self.columns[column];
        match *w {
            PathWeights::Row(i) => ys[i],
            PathWeights::Linear {
                index: i,
                fraction: s,
            } => ys[i] + s * (ys[i + 1] - ys[i]),
            PathWeights::Cubic {
                index: i,
                h00,
                h10_dt,
                h01,
                h11_dt,
            } => {
                // The Hermite basis: values at both rows, slopes scaled by the interval.
                let m = &self.slopes[column];
                h00 * ys[i] + h10_dt * m[i] + h01 * ys[i + 1] + h11_dt * m[i + 1]
            }
        }
    }
}

/// Interpolation weights at one time of a [`Path`] (see [`Path::weights`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathWeights {
    /// Before or after the path: this row's value is held.
    Row(usize),
    /// Linear between rows `index` and `index + 1`.
    Linear {
        /// First row of the interval.
        index: usize,
        /// Position in the interval, [0, 1).
        fraction: f64,
    },
    /// Cubic Hermite between rows `index` and `index + 1`: the basis functions, the slope
    /// ones multiplied by the interval's length.
    Cubic {
        /// First row of the interval.
        index: usize,
        /// Weight of the first row's value.
        h00: f64,
        /// Weight of the first row's slope × interval.
        h10_dt: f64,
        /// Weight of the second row's value.
        h01: f64,
        /// Weight of the second row's slope × interval.
        h11_dt: f64,
    },
}

/// Where a time falls in a [`Path`] (see [`Path::locate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathPosition {
    /// At or before the first row: the first value is held.
    Start,
    /// At or after the last row: the last value is held.
    End,
    /// Inside the interval from row `index` to `index + 1`, at `fraction` ∈ [0, 1).
    Interval {
        /// First row of the interval.
        index: usize,
        /// (t − t_index)/(t_index+1 − t_index).
        fraction: f64,
    },
}

impl PathPosition {
    /// The interval's first row (0 before the path, the last interval's after it): the
    /// hint for the next [`Path::locate`].
    pub fn hint(self) -> usize {
        match self {
            PathPosition::Interval { index, .. } => index,
            _ => 0,
        }
    }
}

/// Fritsch–Carlson slopes: second-order three-point estimates (exact for a parabola), zero at
/// local extrema, then limited per interval (α² + β² ≤ 9) so each interval stays monotone.
fn monotone_slopes(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let h: Vec<f64> = (0..n - 1).map(|i| t[i + 1] - t[i]).collect();
    let d: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    let mut m = vec![0.0; n];
    if n == 2 {
        return vec![d[0], d[0]];
    }
    for i in 1..n - 1 {
        m[i] = if d[i - 1] * d[i] <= 0.0 {
            0.0
        } else {
            (h[i] * d[i - 1] + h[i - 1] * d[i]) / (h[i - 1] + h[i])
        };
    }
    // One-sided three-point end slopes, kept to the sign of the end secant.
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if s * d0 <= 0.0 { 0.0 } else { s }
    };
    m[0] = end(h[0], h[1], d[0], d[1]);
    m[n - 1] = end(h[n - 2], h[n - 3], d[n - 2], d[n - 3]);
    for k in 0..n - 1 {
        if d[k] == 0.0 {
            m[k] = 0.0;
            m[k + 1] = 0.0;
            continue;
        }
        let (a, b) = (m[k] / d[k], m[k + 1] / d[k]);
        let r = a * a + b * b;
        if r > 9.0 {
            let tau = 3.0 / r.sqrt();
            m[k] = tau * a * d[k];
            m[k + 1] = tau * b * d[k];
        }
    }
    m
}

/// A push-and-release of the patient on one joint: a raised-cosine rise over `ramp`
/// starting at `start`, the plateau `torque`, and a raised-cosine release ending at
/// `start + duration`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PushRelease {
    /// Start of the rise \[s\].
    pub start: f64,
    /// From the start of the rise to the end of the release \[s\] (≥ 2·ramp).
    pub duration: f64,
    /// Plateau torque [N·m], positive in the joint's positive direction.
    pub torque: f64,
    /// Rise and release time \[s\].
    pub ramp: f64,
}

impl PushRelease {
    /// Checks the timing; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.start.is_finite()
            && self.duration.is_finite()
            && self.torque.is_finite()
            && self.ramp.is_finite())
        {
            return Err("push start, duration, torque and ramp must be finite".into());
        }
        if self.ramp < 0.0 || self.duration < 2.0 * self.ramp {
            return Err(format!(
                "push duration {} must be >= 2 * ramp {} (and ramp >= 0)",
                self.duration, self.ramp
            ));
        }
        Ok(())
    }

    /// Torque at time `t` [N·m].
    pub fn torque_at(&self, t: f64) -> f64 {
        let x = t - self.start;
        if x <= 0.0 || x >= self.duration {
            return 0.0;
        }
        let r = self.ramp;
        let shape = if r > 0.0 && x < r {
            0.5 * (1.0 - (std::f64::consts::PI * x / r).cos())
        } else if r > 0.0 && x > self.duration - r {
            0.5 * (1.0 - (std::f64::consts::PI * (self.duration - x) / r).cos())
        } else {
            1.0
        };
        self.torque * shape
    }

    /// ∫ τ dt [N·m·s]: each raised-cosine ramp contributes half its length.
    pub fn impulse(&self) -> f64 {
        self.torque * (self.duration - self.ramp)
    }

    /// End of the release \[s\].
    pub fn end(&self) -> f64 {
        self.start + self.duration
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_weights_give_the_hermite_and_linear_formulas_to_the_bit() {
        // Two channels on uneven rows; the reference is the per-channel formula written out.
        let times: Vec<f64> = (0..30)
            .map(|k| 0.1 * k as f64 + 0.013 * (k % 4) as f64)
            .collect();
        let a: Vec<f64> = times.iter().map(|t| (2.0 * t).sin()).collect();
        let b: Vec<f64> = times.iter().map(|t| t * t - 0.5 * t).collect();
        let p = Path::new(vec!["a".into(), "b".into()], times.clone(), vec![a, b]).unwrap();
        let mut hint = 0;
        let mut checked = 0;
        for k in 0..3300 {
            let t = k as f64 * 1e-3 - 0.1;
            let at = p.locate(t, hint);
            hint = at.hint();
            for interpolation in [Interpolation::Linear, Interpolation::Cubic] {
                let w = p.weights(at, interpolation);
                for c in 0..2 {
                    let ys = &p.columns[c];
                    let want = match at {
                        PathPosition::Start => ys[0],
                        PathPosition::End => ys[ys.len() - 1],
                        PathPosition::Interval {
                            index: i,
                            fraction: s,
                        } => match interpolation {
                            Interpolation::Linear => ys[i] + s * (ys[i + 1] - ys[i]),
                            Interpolation::Cubic => {
                                let dt = times[i + 1] - times[i];
                                let m = &p.slopes[c];
                                let (s2, s3) = (s * s, s * s * s);
                                (2.0 * s3 - 3.0 * s2 + 1.0) * ys[i]
                                    + (s3 - 2.0 * s2 + s) * dt * m[i]
                                    + (-2.0 * s3 + 3.0 * s2) * ys[i + 1]
                                    + (s3 - s2) * dt * m[i + 1]
                            }
                        },
                    };
                    let got = p.value_with(c, &w);
                    assert_eq!(got.to_bits(), want.to_bits(), "t = {t}, channel {c}");
                    assert_eq!(got.to_bits(), p.value_at(c, at, interpolation).to_bits());
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 3300 * 4);
    }
}
