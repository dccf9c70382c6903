//! RLS AksIM-2 off-axis absolute encoder (thesis §2.3.2, §2.3.3, §2.5.1).
//!
//! The encoder reports an integer position in `[0, 2^bits)` per revolution. The bench
//! converts ticks to radians and wraps them to `[−π, π)`. Two encoders, one each side
//! of the spring, give the deflection:
//!
//! * EC90 actuators, 18 bit, mounted in **parallel**: both read the joint angle with the
//!   same sign, `Δθ = wrap(r_gear − r_load)`;
//! * EC45 actuators, 20 bit, mounted **specularly** (the load-side read head faces the
//!   other way, so it sees `−θ`): `Δθ = wrap(r_gear + r_load)`.
//!
//! The CAN gateway reuses this type to turn simulated angles into the bytes the bench
//! would send.

use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// Wraps an angle to `[−π, π)`.
pub fn wrap_to_pi(angle: f64) -> f64 {
    let r = rem_tau(angle + PI) - PI;
    // rem_euclid can return TAU itself for tiny negative inputs through rounding.
    if r >= PI { r - TAU } else { r }
}

/// `y.rem_euclid(TAU)`, the same value to the bit, without the `fmod` call for
/// `y ∈ (−2π, 4π)` (every angle the encoders wrap: a tick angle plus π, a difference of two
/// wrapped readings): there the remainder is `y`, `y − 2π` (exact, Sterbenz) or `y + 2π`
/// (rounded once, as `rem_euclid` rounds it).
#[inline]
fn rem_tau(y: f64) -> f64 {
    if (0.0..TAU).contains(&y) {
        y
    } else if (TAU..2.0 * TAU).contains(&y) {
        y - TAU
    } else if y < 0.0 && y > -TAU {
        y + TAU
    } else {
        y.rem_euclid(TAU)
    }
}

/// How an encoder's read head faces the shaft.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum EncoderMounting {
    /// Reads `+θ`.
    Parallel,
    /// Mirrored: reads `−θ`.
    Specular,
}

impl EncoderMounting {
    /// The sign the encoder applies to the shaft angle.
    pub fn sign(self) -> f64 {
        match self {
            EncoderMounting::Parallel => 1.0,
            EncoderMounting::Specular => -1.0,
        }
    }
}

/// One AksIM-2 encoder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AksimEncoder {
    /// Resolution in bits per revolution (AksIM-2: 18 bit on EC90, 20 bit on EC45).
    pub bits: u32,
    /// Orientation of the read head.
    pub mounting: EncoderMounting,
    /// Angle of the encoder's zero with respect to the shaft's zero \[rad\]: the reading
    /// corresponds to `sign·θ + offset`.
    pub offset: f64,
}

impl AksimEncoder {
    /// 18-bit encoder, as on the EC90 actuators.
    pub fn bits18(mounting: EncoderMounting) -> Self {
        Self {
            bits: 18,
            mounting,
            offset: 0.0,
        }
    }

    /// 20-bit encoder, as on the EC45 actuators.
    pub fn bits20(mounting: EncoderMounting) -> Self {
        Self {
            bits: 20,
            mounting,
            offset: 0.0,
        }
    }

    /// Counts per revolution, 2^bits.
    pub fn counts_per_revolution(&self) -> u64 {
        1u64 << self.bits
    }

    /// Size of one tick \[rad\].
    pub fn resolution(&self) -> f64 {
        TAU / self.counts_per_revolution() as f64
    }

    /// Reading in ticks for shaft angle `angle` \[rad\]: the nearest tick of
    /// `sign·angle + offset`, modulo one revolution.
    pub fn ticks(&self, angle: f64) -> u32 {
        let seen = self.mounting.sign() * angle + self.offset;
        let counts = self.counts_per_revolution() as f64;
        let nearest = (seen / TAU * counts).round();
        if nearest.abs() < 9.0e15 {
            // An integer below 2^53: modulo the power of two in two's complement is the
            // Euclidean remainder, without `fmod`.
            ((nearest as i64) & (self.counts_per_revolution() as i64 - 1)) as u32
        } else {
            // rem_euclid of an integer-valued float is exact; it lies in [0, counts).
            // (NaN gives 0.)
            nearest.rem_euclid(counts) as u32
        }
    }

    /// Reading in ticks converted to an angle wrapped to `[−π, π)` \[rad\], as the bench
    /// software does. This is the encoder's own frame (includes sign and offset).
    pub fn angle(&self, ticks: u32) -> f64 {
        wrap_to_pi(f64::from(ticks) * self.resolution())
    }

    /// Convenience: the wrapped reading the bench would compute for shaft angle `angle`.
    pub fn read(&self, angle: f64) -> f64 {
        self.angle(self.ticks(angle))
    }
}

/// Spring deflection as the bench computes it from the two readings: difference for
/// parallel mounting of the load-side encoder, sum for specular mounting, wrapped.
pub fn sensed_deflection(
    gear_side: &AksimEncoder,
    load_side: &AksimEncoder,
    gear_angle: f64,
    load_angle: f64,
) -> f64 {
    sensed_deflection_of_ticks(
        gear_side,
        load_side,
        gear_side.ticks(gear_angle),
        load_side.ticks(load_angle),
    )
}

/// [`sensed_deflection`] from the two encoders' readings in ticks (for a caller that
/// reports the ticks too and so has them already).
pub fn sensed_deflection_of_ticks(
    gear_side: &AksimEncoder,
    load_side: &AksimEncoder,
    gear_ticks: u32,
    load_ticks: u32,
) -> f64 {
    let r1 = gear_side.angle(gear_ticks);
    let r2 = load_side.angle(load_ticks);
    let raw = match load_side.mounting {
        EncoderMounting::Parallel => r1 - r2,
        EncoderMounting::Specular => r1 + r2,
    };
    // The gear-side encoder's sign: if someone mounts it specularly too, the result is
    // the negated deflection; fold it back so Δθ is always gear − load.
    gear_side.mounting.sign() * wrap_to_pi(raw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_covers_the_half_open_interval() {
        assert_eq!(wrap_to_pi(0.0), 0.0);
        assert!((wrap_to_pi(PI) + PI).abs() < 1e-15, "π maps to −π");
        assert!((wrap_to_pi(-PI) + PI).abs() < 1e-15);
        assert!((wrap_to_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_to_pi(-7.0 * PI + 0.1) - (-PI + 0.1)).abs() < 1e-12);
        for i in -1000..1000 {
            let x = i as f64 * 0.0173;
            let w = wrap_to_pi(x);
            assert!((-PI..PI).contains(&w));
            let k = ((x - w) / TAU).round();
            assert!((x - w - k * TAU).abs() < 1e-12);
        }
    }

    #[test]
    fn the_fast_paths_are_bit_identical_to_libm() {
        // Against `rem_euclid` and the float tick formula over the ranges the fast paths
        // take and past them, including the boundaries, signed zeros and ties.
        let mut samples = vec![0.0, -0.0, PI, -PI, TAU, -TAU, 2.0 * TAU, 1e300, -1e300];
        samples.extend([f64::INFINITY, f64::NEG_INFINITY, 4.5e15, -4.5e15, 2.5, -2.5]);
        samples.extend([
            0.5,
            -0.5,
            0.49999999999999994,
            1.5,
            -1.5,
            4503599627370495.5,
        ]);
        for i in -300_000..300_000 {
            samples.push(f64::from(i) * 6.3e-5 * std::f64::consts::SQRT_2);
            samples.push(f64::from(i) * 0.25);
        }
        for x in samples {
            if x.is_finite() {
                assert_eq!(
                    rem_tau(x).to_bits(),
                    x.rem_euclid(TAU).to_bits(),
                    "rem {x:e}"
                );
            }
            let reference = {
                let r = (x + PI).rem_euclid(TAU) - PI;
                if r >= PI { r - TAU } else { r }
            };
            assert_eq!(wrap_to_pi(x).to_bits(), reference.to_bits(), "wrap {x:e}");
            for enc in [
                AksimEncoder::bits18(EncoderMounting::Parallel),
                AksimEncoder::bits20(EncoderMounting::Specular),
            ] {
                let counts = enc.counts_per_revolution() as f64;
                let seen = enc.mounting.sign() * x + enc.offset;
                let old = (seen / TAU * counts).round().rem_euclid(counts) as u32;
                assert_eq!(enc.ticks(x), old, "ticks {x:e}");
            }
        }
        assert_eq!(
            AksimEncoder::bits18(EncoderMounting::Parallel).ticks(f64::NAN),
            0
        );
    }

    #[test]
    fn quantisation_error_at_most_half_a_tick() {
        for enc in [
            AksimEncoder::bits18(EncoderMounting::Parallel),
            AksimEncoder::bits20(EncoderMounting::Parallel),
        ] {
            let q = enc.resolution();
            let mut max_err: f64 = 0.0;
            for i in 0..20_000 {
                // Irrational step so the samples fall everywhere inside a tick.
                let a = -3.0 + i as f64 * 3.0e-4 * std::f64::consts::SQRT_2;
                let err = wrap_to_pi(enc.read(a) - a).abs();
                max_err = max_err.max(err);
            }
            assert!(
                max_err <= 0.5 * q * (1.0 + 1e-9),
                "{} bits: {max_err} > {}",
                enc.bits,
                0.5 * q
            );
            // The bound is attained (within 1 %): otherwise the test would pass for a
            // finer quantiser too.
            assert!(max_err > 0.49 * q);
        }
    }

    #[test]
    fn ticks_and_angles_round_trip() {
        let enc = AksimEncoder::bits18(EncoderMounting::Parallel);
        assert_eq!(enc.ticks(0.0), 0);
        assert_eq!(enc.ticks(-enc.resolution()), (1 << 18) - 1);
        assert_eq!(enc.ticks(PI), 1 << 17);
        assert!((enc.angle(1 << 17) + PI).abs() < 1e-15);
        for t in [0u32, 1, 12345, (1 << 18) - 1] {
            assert_eq!(enc.ticks(enc.angle(t)), t);
        }
    }

    #[test]
    fn specular_and_parallel_pairs_give_the_same_deflection() {
        let g18 = AksimEncoder::bits18(EncoderMounting::Parallel);
        let l18 = AksimEncoder::bits18(EncoderMounting::Parallel);
        let g20 = AksimEncoder::bits20(EncoderMounting::Parallel);
        let l20 = AksimEncoder::bits20(EncoderMounting::Specular);
        // Across the ±π wrap of the joint angle the deflection must stay small.
        for (theta_g, theta_l) in [
            (0.3, 0.29),
            (PI - 0.001, PI + 0.004),
            (-5.0, -5.02),
            (10.0, 10.01),
        ] {
            let d = theta_g - theta_l;
            let d18 = sensed_deflection(&g18, &l18, theta_g, theta_l);
            let d20 = sensed_deflection(&g20, &l20, theta_g, theta_l);
            assert!(
                (d18 - d).abs() <= g18.resolution() * 1.0001,
                "18 bit {d18} vs {d}"
            );
            assert!(
                (d20 - d).abs() <= g20.resolution() * 1.0001,
                "20 bit {d20} vs {d}"
            );
        }
        // Specular head really sees the negated angle.
        assert_eq!(l20.ticks(0.5), g20.ticks(-0.5));
    }
}
