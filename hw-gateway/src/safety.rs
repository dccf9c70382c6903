//! What keeps a patient's arm safe on the gateway side (the drives' own limits, 0x607D and
//! the following-error window, and the hardware e-stop on STO are the other layers):
//! target shaping and latched faults.

use serde::{Deserialize, Serialize};

/// Mechanical range and motion limits of one joint (link side, rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Mechanical stops \[rad\].
    pub stop_min: f64,
    pub stop_max: f64,
    /// Targets stay this far inside the stops \[rad\].
    pub margin: f64,
    /// Largest target speed \[rad/s\] (CSP has no trajectory generator: a jump in 0x607A
    /// becomes a torque spike).
    pub max_speed: f64,
}

impl JointLimits {
    pub fn soft_min(&self) -> f64 {
        self.stop_min + self.margin
    }
    pub fn soft_max(&self) -> f64 {
        self.stop_max - self.margin
    }
    pub fn validate(&self, joint: usize) -> Result<(), String> {
        let ok = self.stop_min.is_finite()
            && self.stop_max.is_finite()
            && self.margin.is_finite()
            && self.margin >= 0.0
            && self.soft_min() < self.soft_max()
            && self.max_speed.is_finite()
            && self.max_speed > 0.0;
        if ok {
            Ok(())
        } else {
            Err(format!(
                "joint {joint}: limits {self:?} invalid (need finite stops with stop_min + margin < stop_max - margin, margin >= 0, max_speed > 0)"
            ))
        }
    }
}

/// Shapes θ_ctrl into what goes on the wire: NaN/inf hold the last target, the value is
/// clamped to the stops minus the margin, and its change per cycle to `max_speed · dt`.
/// The result never leaves `[stop_min, stop_max]`, whatever the input.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TargetShaper {
    pub limits: JointLimits,
    last: f64,
}

impl TargetShaper {
    /// Start from the actual position (target = actual before enabling), brought inside
    /// the stops.
    pub fn new(limits: JointLimits, actual: f64) -> Self {
        let mut s = TargetShaper { limits, last: 0.0 };
        s.reset(actual);
        s
    }

    pub fn reset(&mut self, actual: f64) {
        let a = if actual.is_finite() {
            actual
        } else {
            self.last
        };
        self.last = a.clamp(self.limits.stop_min, self.limits.stop_max);
    }

    pub fn last(&self) -> f64 {
        self.last
    }

    pub fn shape(&mut self, theta_ctrl: f64, dt: f64) -> f64 {
        let l = self.limits;
        let want = if theta_ctrl.is_finite() {
            theta_ctrl.clamp(l.soft_min(), l.soft_max())
        } else {
            self.last
        };
        let step = l.max_speed * dt.max(0.0);
        let next = self.last + (want - self.last).clamp(-step, step);
        self.last = next.clamp(l.stop_min, l.stop_max);
        self.last
    }
}

/// Why the gateway stopped the drives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FaultKind {
    EStop,
    TpdoMissing {
        node: u8,
        cycles: u32,
    },
    EncoderMissing {
        joint: usize,
        link: bool,
        cycles: u32,
    },
    HeartbeatLost {
        node: u8,
        ms: u64,
    },
    UnexpectedBoot {
        node: u8,
    },
    Emcy {
        node: u8,
        code: u16,
    },
    DriveFault {
        node: u8,
    },
    EncoderError {
        joint: usize,
        link: bool,
    },
    SpringTorque {
        joint: usize,
        torque: f64,
        limit: f64,
    },
    PositionMismatch {
        joint: usize,
        difference: f64,
        limit: f64,
    },
    OutsideStops {
        joint: usize,
        angle: f64,
    },
    Transport(String),
}

impl FaultKind {
    /// A stable numeric code for FMU outputs (EMCY: the EPOS4 code itself).
    pub fn code(&self) -> i32 {
        match self {
            FaultKind::EStop => 1,
            FaultKind::TpdoMissing { .. } => 2,
            FaultKind::EncoderMissing { .. } => 3,
            FaultKind::HeartbeatLost { .. } => 4,
            FaultKind::UnexpectedBoot { .. } => 5,
            FaultKind::DriveFault { .. } => 6,
            FaultKind::EncoderError { .. } => 7,
            FaultKind::SpringTorque { .. } => 8,
            FaultKind::PositionMismatch { .. } => 9,
            FaultKind::OutsideStops { .. } => 10,
            FaultKind::Transport(_) => 11,
            FaultKind::Emcy { code, .. } => i32::from(*code),
        }
    }

    pub fn text(&self) -> String {
        let side = |l: &bool| if *l { "link" } else { "gear" };
        match self {
            FaultKind::EStop => "e-stop input".into(),
            FaultKind::TpdoMissing { node, cycles } => {
                format!("node {node}: no TPDO for {cycles} cycles")
            }
            FaultKind::EncoderMissing {
                joint,
                link,
                cycles,
            } => {
                format!(
                    "joint {joint} {}-side encoder: no frame for {cycles} cycles",
                    side(link)
                )
            }
            FaultKind::HeartbeatLost { node, ms } => {
                format!("node {node}: heartbeat lost ({ms} ms without one)")
            }
            FaultKind::UnexpectedBoot { node } => {
                format!("node {node}: unexpected boot-up (drive reset)")
            }
            FaultKind::Emcy { node, code } => format!(
                "node {node}: EMCY 0x{code:04X} {}",
                crate::canopen::emcy::code_name(*code)
            ),
            FaultKind::DriveFault { node } => format!("node {node}: drive in Fault state"),
            FaultKind::EncoderError { joint, link } => {
                format!("joint {joint} {}-side encoder reports an error", side(link))
            }
            FaultKind::SpringTorque {
                joint,
                torque,
                limit,
            } => {
                format!(
                    "joint {joint}: sensed spring torque {torque:.2} N.m beyond the {limit:.2} N.m limit"
                )
            }
            FaultKind::PositionMismatch {
                joint,
                difference,
                limit,
            } => format!(
                "joint {joint}: drive position and gear-side encoder differ by {:.2} deg (limit {:.2} deg)",
                difference.to_degrees(),
                limit.to_degrees()
            ),
            FaultKind::OutsideStops { joint, angle } => format!(
                "joint {joint}: position {:.2} deg outside the mechanical stops, refusing to enable",
                angle.to_degrees()
            ),
            FaultKind::Transport(e) => format!("transport: {e}"),
        }
    }
}

/// A latched fault with the cycle it was detected in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatchedFault {
    pub kind: FaultKind,
    pub cycle: u64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn limits() -> JointLimits {
        JointLimits {
            stop_min: (-64f64).to_radians(),
            stop_max: 46f64.to_radians(),
            margin: 2f64.to_radians(),
            max_speed: 2.0,
        }
    }

    #[test]
    fn clamps_rate_limits_and_holds_on_nan() {
        let mut s = TargetShaper::new(limits(), 0.0);
        assert!((s.shape(1.0, 1e-3) - 2e-3).abs() < 1e-15);
        assert_eq!(s.shape(f64::NAN, 1e-3), 2e-3);
        for _ in 0..2000 {
            s.shape(10.0, 1e-3);
        }
        assert!((s.last() - limits().soft_max()).abs() < 1e-12);
        // Starting outside the stops is brought to the stop.
        let s = TargetShaper::new(limits(), 3.0);
        assert_eq!(s.last(), limits().stop_max);
    }

    /// Property: over random θ_ctrl sequences (NaN, ±inf, huge values, jumps included)
    /// and random starting positions, no target ever leaves the stops and no step exceeds
    /// max_speed·dt (except the initial clamp of an actual position outside them).
    #[test]
    fn never_outside_the_stops() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let l = limits();
        for _ in 0..500 {
            let start: f64 = rng.random_range(-3.0..3.0);
            let mut s = TargetShaper::new(l, start);
            let mut prev = s.last();
            assert!((l.stop_min..=l.stop_max).contains(&prev));
            for _ in 0..400 {
                let x = match rng.random_range(0..6) {
                    0 => f64::NAN,
                    1 => f64::INFINITY,
                    2 => f64::NEG_INFINITY,
                    3 => rng.random_range(-1e9..1e9),
                    _ => rng.random_range(-2.0..2.0),
                };
                let dt = rng.random_range(0.0..0.01);
                let t = s.shape(x, dt);
                assert!(
                    t.is_finite() && (l.stop_min..=l.stop_max).contains(&t),
                    "{t}"
                );
                assert!((t - prev).abs() <= l.max_speed * dt + 1e-12);
                prev = t;
            }
        }
    }
}
