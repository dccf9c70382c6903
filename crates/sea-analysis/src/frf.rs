//! Frequency response from a chirp run: Welch-averaged H1 estimate
//! `H(f) = S_xy(f)/S_xx(f)` (Hann window, 50 % overlap, mean removed per segment), its
//! coherence, and the resonant peak.

use anyhow::{Result, bail};
use rustfft::{FftPlanner, num_complex::Complex};

/// A frequency response estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Frf {
    /// Frequencies \[Hz\] (0 … Nyquist).
    pub frequency: Vec<f64>,
    /// H1 estimate, output units per input unit.
    pub response: Vec<Complex<f64>>,
    /// Magnitude-squared coherence (0 … 1).
    pub coherence: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
}

/// The resonant peak of |H|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Frequency \[Hz\], refined by a parabola through log|H| at the three bins around
    /// the maximum.
    pub frequency: f64,
    /// |H| at the peak (bin maximum).
    pub magnitude: f64,
    /// 20·log10 of the peak over |H| at the lowest analysed frequency \[dB\] (the
    /// "resonant peak" relative to the quasi-static gain).
    pub peak_db: f64,
}

/// Welch H1 estimate of the response of `y` to `x`, sampled every `dt` seconds, with
/// segments of `nperseg` samples (a power of two is fastest).
pub fn welch_h1(x: &[f64], y: &[f64], dt: f64, nperseg: usize) -> Result<Frf> {
    if x.len() != y.len() {
        bail!(
            "input and output lengths differ ({} vs {})",
            x.len(),
            y.len()
        );
    }
    if nperseg < 16 || nperseg > x.len() {
        bail!(
            "segment length {nperseg} must be in [16, {}] (the record length)",
            x.len()
        );
    }
    let window: Vec<f64> = (0..nperseg)
        .map(|i| {
            let s = (std::f64::consts::PI * i as f64 / nperseg as f64).sin();
            s * s
        })
        .collect();
    let fft = FftPlanner::new().plan_fft_forward(nperseg);
    let nf = nperseg / 2 + 1;
    let mut sxx = vec![0.0; nf];
    let mut syy = vec![0.0; nf];
    let mut sxy = vec![Complex::new(0.0, 0.0); nf];
    let hop = nperseg / 2;
    let mut segments = 0;
    let mut bx = vec![Complex::new(0.0, 0.0); nperseg];
    let mut by = vec![Complex::new(0.0, 0.0); nperseg];
    let mut start = 0;
    while start + nperseg <= x.len() {
        let xs = &x[start..start + nperseg];
        let ys = &y[start..start + nperseg];
        let mx = xs.iter().sum::<f64>() / nperseg as f64;
        let my = ys.iter().sum::<f64>() / nperseg as f64;
        for i in 0..nperseg {
            bx[i] = Complex::new((xs[i] - mx) * window[i], 0.0);
            by[i] = Complex::new((ys[i] - my) * window[i], 0.0);
        }
        fft.process(&mut bx);
        fft.process(&mut by);
        for k in 0..nf {
            sxx[k] += bx[k].norm_sqr();
            syy[k] += by[k].norm_sqr();
            sxy[k] += bx[k].conj() * by[k];
        }
        segments += 1;
        start += hop;
    }
    let df = 1.0 / (nperseg as f64 * dt);
    let mut response = Vec::with_capacity(nf);
    let mut coherence = Vec::with_capacity(nf);
    for k in 0..nf {
        if sxx[k] > 0.0 {
            response.push(sxy[k] / sxx[k]);
            coherence.push(if syy[k] > 0.0 {
                sxy[k].norm_sqr() / (sxx[k] * syy[k])
            } else {
                0.0
            });
        } else {
            response.push(Complex::new(0.0, 0.0));
            coherence.push(0.0);
        }
    }
    Ok(Frf {
        frequency: (0..nf).map(|k| k as f64 * df).collect(),
        response,
        coherence,
        segments,
    })
}

impl Frf {
    /// |H| per bin.
    pub fn magnitude(&self) -> Vec<f64> {
        self.response.iter().map(|h| h.norm()).collect()
    }

    /// The largest |H| with `f_min ≤ f ≤ f_max`.
    pub fn peak(&self, f_min: f64, f_max: f64) -> Result<Peak> {
        let mag = self.magnitude();
        let band: Vec<usize> = (0..mag.len())
            .filter(|&k| self.frequency[k] >= f_min && self.frequency[k] <= f_max)
            .collect();
        let (Some(&first), Some(_)) = (band.first(), band.last()) else {
            bail!("no frequency bin in [{f_min}, {f_max}] Hz");
        };
        let &k = band
            .iter()
            .max_by(|&&a, &&b| mag[a].total_cmp(&mag[b]))
            .expect("band is not empty");
        let df = self.frequency[1] - self.frequency[0];
        let mut f = self.frequency[k];
        if k > 0 && k + 1 < mag.len() && mag[k - 1] > 0.0 && mag[k + 1] > 0.0 {
            let (a, b, c) = (mag[k - 1].ln(), mag[k].ln(), mag[k + 1].ln());
            let denom = a - 2.0 * b + c;
            if denom < 0.0 {
                f += 0.5 * (a - c) / denom * df;
            }
        }
        Ok(Peak {
            frequency: f,
            magnitude: mag[k],
            peak_db: 20.0 * (mag[k] / mag[first]).log10(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A discretised second-order system driven by white-ish noise: the estimate must find
    /// its resonance and its static gain.
    #[test]
    fn h1_of_a_known_resonator() {
        let dt = 1e-3;
        let (wn, zeta, gain) = (2.0 * std::f64::consts::PI * 5.0, 0.05, 3.0);
        let n = 1 << 17;
        // Deterministic pseudo-random input (xorshift).
        let mut s: u64 = 0x9E3779B97F4A7C15;
        let mut x = Vec::with_capacity(n);
        for _ in 0..n {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            x.push((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        }
        // Semi-implicit Euler at a 10× finer step with the input held.
        let (mut q, mut v) = (0.0, 0.0);
        let mut y = Vec::with_capacity(n);
        for &u in &x {
            for _ in 0..10 {
                let a = wn * wn * (gain * u - q) - 2.0 * zeta * wn * v;
                v += a * dt / 10.0;
                q += v * dt / 10.0;
            }
            y.push(q);
        }
        let frf = welch_h1(&x, &y, dt, 8192).unwrap();
        let peak = frf.peak(1.0, 20.0).unwrap();
        assert!((peak.frequency - 5.0).abs() < 0.05, "{peak:?}");
        // Peak gain ≈ gain/(2ζ) = 30, quasi-static gain 3 → ≈ 20 dB.
        assert!((peak.magnitude / 30.0 - 1.0).abs() < 0.1, "{peak:?}");
        let k_low = frf.frequency.iter().position(|&f| f >= 0.5).unwrap();
        assert!((frf.magnitude()[k_low] / gain - 1.0).abs() < 0.05);
        assert!(frf.coherence[k_low] > 0.95);
        assert!(welch_h1(&x, &y[1..], dt, 8192).is_err());
        assert!(frf.peak(600.0, 700.0).is_err());
    }
}
