//! Stimuli as pure functions of time (thesis §2.5.1, §3.1.2, Fig. 3.5).
//!
//! Pure functions so an FMU, the master and the analysis code evaluate exactly the
//! same signal at the same instant, without any hidden integrator state.
//!
//! * [`Chirp`] — swept-frequency cosine like Simulink's chirp block: linear or
//!   logarithmic sweep from f0 to f1, optionally bidirectional (up then mirrored down,
//!   the thesis's choice with f1 = 20 Hz). The signal repeats with period `duration`.
//! * [`RampedSteps`] — the bench's "ramp current": a variable step smoothed by a slope
//!   limit (e.g. −4 A → 4 A for the stiffness ramps).
//! * [`Step`], [`Sine`], [`Constant`].

use crate::{ParamError, require_non_negative, require_positive};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Frequency law of a chirp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ChirpSweep {
    /// f(t) = f0 + (f1 − f0)·t/T.
    Linear,
    /// f(t) = f0·(f1/f0)^(t/T) (needs f0 > 0).
    Logarithmic,
}

/// Swept-frequency cosine `offset + amplitude·cos(φ(t) + initial_phase)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chirp {
    /// Amplitude \[signal unit, e.g. A\].
    pub amplitude: f64,
    /// Constant offset added to the signal.
    pub offset: f64,
    /// Start frequency \[Hz\].
    pub f0: f64,
    /// Target frequency \[Hz\] (thesis: 20 Hz).
    pub f1: f64,
    /// Period of one full sweep \[s\] (for a bidirectional chirp: up *and* down).
    pub duration: f64,
    /// Sweep law.
    pub sweep: ChirpSweep,
    /// Up-then-down (mirrored) sweep.
    pub bidirectional: bool,
    /// Phase added to the cosine \[rad\]; −π/2 gives a sine that starts at zero.
    pub initial_phase: f64,
}

impl Default for Chirp {
    /// The thesis's wall test: logarithmic, bidirectional, up to 20 Hz. Amplitude,
    /// f0 and the duration are not stated in the text: assumed 1 A, 0.1 Hz and 120 s
    /// (120 000 samples at 1 kHz per regression record, Tables 3.2–3.4).
    fn default() -> Self {
        Self {
            amplitude: 1.0,
            offset: 0.0,
            f0: 0.1,
            f1: 20.0,
            duration: 120.0,
            sweep: ChirpSweep::Logarithmic,
            bidirectional: true,
            initial_phase: 0.0,
        }
    }
}

impl Chirp {
    /// Checks the parameters; the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        require_non_negative("amplitude", self.amplitude)?;
        require_positive("duration", self.duration)?;
        match self.sweep {
            ChirpSweep::Linear => {
                require_non_negative("f0", self.f0)?;
                require_non_negative("f1", self.f1)?;
            }
            ChirpSweep::Logarithmic => {
                require_positive("f0", self.f0)?;
                require_positive("f1", self.f1)?;
            }
        }
        Ok(())
    }

    /// Duration of the single-direction sweep.
    fn sweep_time(&self) -> f64 {
        if self.bidirectional {
            0.5 * self.duration
        } else {
            self.duration
        }
    }

    /// Position inside the current sweep, and whether the signal is mirrored.
    fn local_time(&self, t: f64) -> f64 {
        let tau = t.max(0.0).rem_euclid(self.duration);
        let ts = self.sweep_time();
        if self.bidirectional && tau > ts {
            self.duration - tau
        } else {
            tau
        }
    }

    /// Phase φ(τ) = 2π∫f of the up-sweep.
    fn phase(&self, tau: f64) -> f64 {
        let ts = self.sweep_time();
        match self.sweep {
            ChirpSweep::Linear => {
                TAU * (self.f0 * tau + 0.5 * (self.f1 - self.f0) * tau * tau / ts)
            }
            ChirpSweep::Logarithmic => {
                let ratio = self.f1 / self.f0;
                if (ratio - 1.0).abs() < 1e-12 {
                    return TAU * self.f0 * tau;
                }
                let ln = ratio.ln();
                TAU * self.f0 * ts / ln * ((ln * tau / ts).exp() - 1.0)
            }
        }
    }

    /// Signal value at time `t` \[s\] (t < 0 is treated as 0).
    pub fn value(&self, t: f64) -> f64 {
        self.offset + self.amplitude * (self.phase(self.local_time(t)) + self.initial_phase).cos()
    }

    /// Instantaneous frequency at time `t` \[Hz\] (for the mirrored half, the frequency of
    /// the mirrored up-sweep: it falls back from f1 to f0).
    pub fn instantaneous_frequency(&self, t: f64) -> f64 {
        let tau = self.local_time(t);
        let x = tau / self.sweep_time();
        match self.sweep {
            ChirpSweep::Linear => self.f0 + (self.f1 - self.f0) * x,
            ChirpSweep::Logarithmic => self.f0 * (self.f1 / self.f0).powf(x),
        }
    }
}

/// Piecewise-constant targets, approached with a slope limit: the bench's "ramp"
/// current (a variable step smoothed so the current changes gradually).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RampedSteps {
    /// Value before the first step (and at t = 0).
    pub initial: f64,
    /// `[time, level]` rows: from `time` on the target is `level`. Times increasing.
    pub steps: Vec<[f64; 2]>,
    /// Maximum rate of change \[unit/s\].
    pub slope: f64,
}

impl Default for RampedSteps {
    /// −4 A → 4 A → −4 A with 4 A/s ramps (§3.1.2 stiffness ramps; the slope is not in
    /// the text: assumed so that a full 8 A swing takes 2 s).
    fn default() -> Self {
        Self {
            initial: 0.0,
            steps: vec![[1.0, -4.0], [5.0, 4.0], [10.0, -4.0], [15.0, 0.0]],
            slope: 4.0,
        }
    }
}

impl RampedSteps {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ParamError> {
        require_positive("slope", self.slope)?;
        for w in self.steps.windows(2) {
            if w[1][0].is_nan() || w[1][0] < w[0][0] {
                return Err(ParamError {
                    name: "steps",
                    value: w[1][0],
                    allowed: "steps times must be non-decreasing".into(),
                });
            }
        }
        Ok(())
    }

    /// Value at time `t`: walks the step list, ramping towards each target at `slope`.
    pub fn value(&self, t: f64) -> f64 {
        let mut value = self.initial;
        let mut target = self.initial;
        let mut time = f64::NEG_INFINITY;
        for &[t_step, level] in &self.steps {
            if t_step > t {
                break;
            }
            // Ramp from `time` to `t_step` towards the old target.
            if time.is_finite() {
                value = approach(value, target, self.slope * (t_step - time));
            }
            time = t_step;
            target = level;
        }
        if time.is_finite() {
            approach(value, target, self.slope * (t - time))
        } else {
            value
        }
    }
}

fn approach(from: f64, to: f64, max_change: f64) -> f64 {
    if to > from {
        (from + max_change).min(to)
    } else {
        (from - max_change).max(to)
    }
}

/// A step from `before` to `after` at `time`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Step {
    /// Step time \[s\].
    pub time: f64,
    /// Value before the step.
    pub before: f64,
    /// Value from the step on.
    pub after: f64,
}

impl Step {
    /// Value at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        if t >= self.time {
            self.after
        } else {
            self.before
        }
    }
}

/// `offset + amplitude·sin(2π·f·t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Sine {
    /// Amplitude.
    pub amplitude: f64,
    /// Frequency \[Hz\].
    pub frequency: f64,
    /// Phase \[rad\].
    pub phase: f64,
    /// Offset.
    pub offset: f64,
}

impl Sine {
    /// Value at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        self.offset + self.amplitude * (TAU * self.frequency * t + self.phase).sin()
    }
}

/// A constant.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Constant {
    /// The value.
    pub value: f64,
}

/// Any stimulus, for FMU parameters and scenario files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Stimulus {
    /// Swept cosine.
    Chirp(Chirp),
    /// Slope-limited steps.
    RampedSteps(RampedSteps),
    /// Step.
    Step(Step),
    /// Sine.
    Sine(Sine),
    /// Constant.
    Constant(Constant),
}

impl Stimulus {
    /// Value at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Stimulus::Chirp(c) => c.value(t),
            Stimulus::RampedSteps(r) => r.value(t),
            Stimulus::Step(s) => s.value(t),
            Stimulus::Sine(s) => s.value(t),
            Stimulus::Constant(c) => c.value,
        }
    }

    /// Instantaneous frequency \[Hz\] where defined (chirp, sine).
    pub fn instantaneous_frequency(&self, t: f64) -> Option<f64> {
        match self {
            Stimulus::Chirp(c) => Some(c.instantaneous_frequency(t)),
            Stimulus::Sine(s) => Some(s.frequency),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// dφ/dt / 2π by central differences must equal the stated instantaneous frequency.
    fn check_phase_derivative(c: &Chirp) {
        let ts = c.sweep_time();
        for i in 1..100 {
            let tau = ts * i as f64 / 100.0;
            let d = 1e-6;
            let f_num = (c.phase(tau + d) - c.phase(tau - d)) / (2.0 * d) / TAU;
            let f = c.instantaneous_frequency(tau);
            assert!(
                (f_num - f).abs() < 1e-5 * f.max(1.0),
                "τ={tau}: {f_num} vs {f}"
            );
        }
    }

    #[test]
    fn chirp_frequency_laws() {
        let log = Chirp {
            duration: 20.0,
            ..Chirp::default()
        };
        check_phase_derivative(&log);
        assert!((log.instantaneous_frequency(0.0) - 0.1).abs() < 1e-12);
        assert!((log.instantaneous_frequency(10.0) - 20.0).abs() < 1e-9);
        // Geometric mean at a quarter: √(0.1·20).
        assert!((log.instantaneous_frequency(5.0) - (2.0f64).sqrt()).abs() < 1e-9);
        // Mirrored: same frequency at t and duration − t; signal value mirrored too.
        for t in [1.0, 3.3, 7.9] {
            assert!(
                (log.instantaneous_frequency(t) - log.instantaneous_frequency(20.0 - t)).abs()
                    < 1e-9
            );
            assert!((log.value(t) - log.value(20.0 - t)).abs() < 1e-9);
        }
        // Periodic.
        assert!((log.value(3.3) - log.value(43.3)).abs() < 1e-9);
        let lin = Chirp {
            sweep: ChirpSweep::Linear,
            bidirectional: false,
            f0: 1.0,
            f1: 5.0,
            duration: 4.0,
            ..Chirp::default()
        };
        check_phase_derivative(&lin);
        assert!((lin.instantaneous_frequency(2.0) - 3.0).abs() < 1e-12);
        // φ(T) = 2π(f0 + f1)/2·T = 2π·12 → cos = 1 at the end.
        assert!((lin.value(4.0 - 1e-12) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn chirp_validation() {
        let c = Chirp {
            f0: 0.0,
            ..Chirp::default()
        };
        assert_eq!(c.validate().unwrap_err().name, "f0");
        assert!(
            Chirp {
                sweep: ChirpSweep::Linear,
                ..c
            }
            .validate()
            .is_ok()
        );
    }

    #[test]
    fn ramped_steps_respect_slope_and_levels() {
        let r = RampedSteps::default();
        assert_eq!(r.value(0.5), 0.0);
        assert!((r.value(1.5) + 2.0).abs() < 1e-12);
        assert!((r.value(2.0) + 4.0).abs() < 1e-12);
        assert!((r.value(4.9) + 4.0).abs() < 1e-12);
        assert!((r.value(6.0) - 0.0).abs() < 1e-12);
        assert!((r.value(7.0) - 4.0).abs() < 1e-12);
        let mut prev = r.value(0.0);
        for i in 1..20_000 {
            let t = i as f64 * 1e-3;
            let v = r.value(t);
            assert!(
                (v - prev).abs() <= 4.0 * 1e-3 * (1.0 + 1e-9),
                "slope violated at {t}"
            );
            assert!((-4.0..=4.0).contains(&v));
            prev = v;
        }
        // A step that interrupts a ramp continues from where the ramp was.
        let r = RampedSteps {
            initial: 0.0,
            steps: vec![[0.0, 4.0], [0.5, -4.0]],
            slope: 4.0,
        };
        assert!((r.value(0.5) - 2.0).abs() < 1e-12);
        assert!((r.value(1.0) - 0.0).abs() < 1e-12);
    }

    #[test]
    fn simple_signals() {
        let s = Step {
            time: 1.0,
            before: -1.0,
            after: 2.0,
        };
        assert_eq!(s.value(0.999), -1.0);
        assert_eq!(s.value(1.0), 2.0);
        let sine = Sine {
            amplitude: 2.0,
            frequency: 0.25,
            phase: 0.0,
            offset: 1.0,
        };
        assert!((sine.value(1.0) - 3.0).abs() < 1e-12);
        let st = Stimulus::Sine(sine);
        assert_eq!(st.instantaneous_frequency(3.0), Some(0.25));
        assert_eq!(Stimulus::Constant(Constant { value: 4.0 }).value(9.0), 4.0);
    }
}
