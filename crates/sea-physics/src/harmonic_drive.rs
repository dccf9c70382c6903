//! Harmonic drive CSD-17-2A-100 (thesis §2.3.2, §2.5.2, Table 2.5, Figs 2.29–2.30).
//!
//! A stateless element: the flexspline's own torsional compliance is neglected, as in
//! the thesis's Simscape model. It is in series with the SEA spring; Harmonic Drive
//! catalogues give a low-torque (K1) stiffness of a few 10³ N·m/rad for size 17 (not
//! in the thesis, not verified here), which would lower the wall resonance noticeably —
//! it is the most plausible cause of the gap between the undamped mode and the
//! thesis's measured peaks. Kinematics: `θ_out = θ_motor/N`, `ω_out = ω_motor/N`.
//!
//! ## Losses
//!
//! * **Load-dependent (meshing) loss**, efficiency `η = K(V)·η_nom·c_corr`, with
//!   `V = |τ_out|/τ_nom` and `K(V)` the catalogue's normalised K–V curve
//!   ([`HarmonicDriveParams::efficiency_table`]). The loss always acts against the
//!   direction of power flow:
//!   * motoring (power motor → load, `τ_out·ω > 0`): `τ_shaft = τ_out/(N·η)`;
//!   * back-driving (load drags motor, `τ_out·ω < 0`): `τ_shaft = τ_out·η/N`.
//!
//!   Through zero speed the two are blended smoothly around the ideal transmission:
//!   `τ_shaft = (τ_out + c·|τ_out|·tanh(ω/ω_reg))/N` with `c = 1/η − 1` when motoring
//!   and `c = 1 − η` when back-driving. At ω = 0 the transmission is ideal (no stored
//!   energy is created or destroyed), and the loss `(τ_shaft − τ_out/N)·ω` is ≥ 0 for
//!   every speed — a naive average of 1/η and η would not have that property and would
//!   inject energy near standstill.
//! * **No-load running torque** at the input, `τ_nl·tanh(ω/ω_reg)` (Table 2.5:
//!   0.014 N·m, "input shaft torque at no load").
//!
//! The efficiency *at* nominal output torque of the meshing part is η_nom = 0.77
//! (Table 2.5); together with the no-load torque the overall input→output efficiency
//! at nominal torque is `0.16/(0.16/0.77 + 0.014) = 0.72`. The thesis's Simscape block
//! read Table 2.5's 0.77 as the overall figure; set `nominal_efficiency = 0.826` to
//! reproduce that reading exactly.
//!
//! ## Why the regularisation speed is not tiny
//!
//! The shaft torque is a feedthrough of the motor speed and is exchanged with one
//! step of delay. Its slope `∂τ_shaft/∂ω ≈ (c·|τ_out|/N + τ_nl)/ω_reg` acts on the
//! rotor like an explicitly integrated damper; it must satisfy `slope·h/J ≲ 0.5` at
//! h = 1 ms. For the EC45 rotor (J = 1.81e-5 kg·m²) at 35 N·m output torque
//! (c·|τ|/N ≈ 0.1 N·m) this needs ω_reg ≳ 13 rad/s; the default 20 rad/s (≈ 190 rpm
//! at the motor, 0.2 rad/s at the output) keeps a margin.

use crate::{ParamError, require_in_range, require_non_negative, require_positive};
use serde::{Deserialize, Serialize};

/// Harmonic drive parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HarmonicDriveParams {
    /// Reduction ratio N (Table 2.5: flexspline 100 teeth, circular spline 101 → 100).
    pub ratio: f64,
    /// Nominal output torque τ_nom \[N·m\] (Table 2.5: 15.997 N·m), normalises V.
    pub nominal_output_torque: f64,
    /// Efficiency at nominal output torque η_nom (Table 2.5: 0.77).
    pub nominal_efficiency: f64,
    /// Normalised K–V curve as `[V, K]` rows, `V = |τ_out|/τ_nom` strictly increasing
    /// from 0, linearly interpolated, held constant beyond the last row.
    ///
    /// Default: the shape of the Harmonic Drive catalogue's efficiency-compensation
    /// curve that the thesis digitised (Fig. 2.30a, not reproduced numerically in the
    /// text): K rises steeply at light load and saturates at K = 1 at and above the
    /// nominal torque. Values (V: K) 0: 0.30, 0.1: 0.50, 0.2: 0.65, 0.3: 0.75,
    /// 0.4: 0.82, 0.5: 0.87, 0.6: 0.91, 0.8: 0.97, 1.0: 1.0. K(0) > 0 keeps the
    /// efficiency finite at zero torque (where the no-load torque dominates anyway).
    /// These are read from the catalogue shape, not measured: replace them with the
    /// digitised Fig. 2.30 points when available.
    pub efficiency_table: Vec<[f64; 2]>,
    /// Multiplicative speed/temperature correction of the efficiency (Fig. 2.29: the
    /// thesis reads the curve at 25 °C; 1 = no correction). The product is capped at 1.
    pub efficiency_correction: f64,
    /// No-load running torque at the input τ_nl \[N·m\] (Table 2.5: 0.0140 N·m).
    pub no_load_input_torque: f64,
    /// Motor-side speed below which loss directions are blended \[rad/s\]. Numerical,
    /// 20 rad/s by default (see the module docs for the stability argument).
    pub regularisation_speed: f64,
    /// Wave-generator inertia \[kg·m²\]. The gear is stateless, so this is **not** used
    /// here: lump it into [`crate::motor::MotorParams::extra_inertia`] (it rotates at
    /// motor speed). Value 0.054e-4 kg·m² from the Harmonic Drive CSD-2A component-set
    /// catalogue for size 17 as recalled (not verified against the datasheet revision
    /// used in the thesis); the thesis's Simscape model omits it.
    pub wave_generator_inertia: f64,
}

impl Default for HarmonicDriveParams {
    fn default() -> Self {
        Self::csd_17_2a_100()
    }
}

impl HarmonicDriveParams {
    /// CSD-17-2A-100 (Table 2.5).
    pub fn csd_17_2a_100() -> Self {
        Self {
            ratio: 100.0,
            nominal_output_torque: 15.997,
            nominal_efficiency: 0.77,
            efficiency_table: vec![
                [0.0, 0.30],
                [0.1, 0.50],
                [0.2, 0.65],
                [0.3, 0.75],
                [0.4, 0.82],
                [0.5, 0.87],
                [0.6, 0.91],
                [0.8, 0.97],
                [1.0, 1.00],
            ],
            efficiency_correction: 1.0,
            no_load_input_torque: 0.014,
            regularisation_speed: 20.0,
            wave_generator_inertia: 0.054e-4,
        }
    }

    /// An ideal (lossless) gear of the same ratio: η = 1, no no-load torque.
    pub fn ideal(ratio: f64) -> Self {
        Self {
            ratio,
            nominal_efficiency: 1.0,
            efficiency_table: vec![[0.0, 1.0]],
            no_load_input_torque: 0.0,
            ..Self::csd_17_2a_100()
        }
    }

    /// Checks every parameter's range; the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        require_positive("ratio", self.ratio)?;
        require_positive("nominal_output_torque", self.nominal_output_torque)?;
        require_in_range("nominal_efficiency", self.nominal_efficiency, 1e-3, 1.0)?;
        require_positive("efficiency_correction", self.efficiency_correction)?;
        require_non_negative("no_load_input_torque", self.no_load_input_torque)?;
        require_positive("regularisation_speed", self.regularisation_speed)?;
        require_non_negative("wave_generator_inertia", self.wave_generator_inertia)?;
        let table = &self.efficiency_table;
        let first = table.first().ok_or_else(|| ParamError {
            name: "efficiency_table",
            value: 0.0,
            allowed: "efficiency_table must have at least one [V, K] row".to_string(),
        })?;
        if first[0] != 0.0 {
            return Err(ParamError {
                name: "efficiency_table",
                value: first[0],
                allowed: "efficiency_table must start at V = 0".to_string(),
            });
        }
        for w in table.windows(2) {
            if w[1][0].partial_cmp(&w[0][0]) != Some(std::cmp::Ordering::Greater) {
                return Err(ParamError {
                    name: "efficiency_table",
                    value: w[1][0],
                    allowed: "efficiency_table V must be strictly increasing".to_string(),
                });
            }
        }
        for row in table {
            if !(row[1].is_finite() && row[1] > 0.0) {
                return Err(ParamError {
                    name: "efficiency_table",
                    value: row[1],
                    allowed: "efficiency_table K must be finite and > 0".to_string(),
                });
            }
        }
        Ok(())
    }

    /// Meshing efficiency at output torque `output_torque` (sign ignored), in
    /// (0, 1]: `K(V)·η_nom·c_corr`, capped at 1 and floored at 1e-3.
    pub fn efficiency(&self, output_torque: f64) -> f64 {
        let v = output_torque.abs() / self.nominal_output_torque;
        let k = interpolate(&self.efficiency_table, v);
        (k * self.nominal_efficiency * self.efficiency_correction).clamp(1e-3, 1.0)
    }
}

#[cfg(test)]
mod nan_tests {
    use super::*;

    #[test]
    fn nan_torque_gives_nan_efficiency_not_a_panic() {
        let p = HarmonicDriveParams::csd_17_2a_100();
        assert!(p.efficiency(f64::NAN).is_nan());
        assert!(p.efficiency(1.0).is_finite());
    }
}

/// Piecewise-linear interpolation, held constant outside the table. NaN propagates (the
/// FMU layer rejects NaN inputs; a direct caller gets NaN back, not a panic).
fn interpolate(table: &[[f64; 2]], x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    let last = table[table.len() - 1];
    if x >= last[0] {
        return last[1];
    }
    if x <= table[0][0] {
        return table[0][1];
    }
    let i = table.partition_point(|row| row[0] <= x);
    let (a, b) = (table[i - 1], table[i]);
    a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
}

/// Harmonic drive inputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct HarmonicDriveInputs {
    /// Motor shaft (wave generator) angle \[rad\].
    pub motor_angle: f64,
    /// Motor shaft speed \[rad/s\].
    pub motor_speed: f64,
    /// Torque the output-side spring exerts on the gear output \[N·m\]; positive acts
    /// against positive output rotation (the spring torque K·Δθ).
    pub output_torque: f64,
}

/// Harmonic drive outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct HarmonicDriveOutputs {
    /// Output (flexspline) angle θ/N \[rad\].
    pub output_angle: f64,
    /// Output speed ω/N \[rad/s\].
    pub output_speed: f64,
    /// Torque reflected to the motor shaft \[N·m\] (the motor's `load_torque`).
    pub shaft_torque: f64,
    /// Power lost in the gear `τ_shaft·ω − τ_out·ω_out` \[W\], ≥ 0.
    pub power_loss: f64,
    /// Meshing efficiency used at this output torque.
    pub efficiency: f64,
}

/// The harmonic drive: a pure function of its inputs.
///
/// Serde (de)serialises the parameters; deserialising does not re-run `validate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HarmonicDrive {
    params: HarmonicDriveParams,
}

impl HarmonicDrive {
    /// Validates the parameters.
    pub fn new(params: HarmonicDriveParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self { params })
    }

    /// Parameters.
    pub fn params(&self) -> &HarmonicDriveParams {
        &self.params
    }

    /// Kinematics and reflected torque.
    pub fn outputs(&self, inputs: &HarmonicDriveInputs) -> HarmonicDriveOutputs {
        let p = &self.params;
        let n = p.ratio;
        let tau = inputs.output_torque;
        let omega = inputs.motor_speed;
        let eta = p.efficiency(tau);
        let blend = (omega / p.regularisation_speed).tanh();
        // Power flows motor → load when the gear output does positive work on the
        // spring, τ_out·ω_out > 0 (ω_out has the sign of ω). At the boundary either
        // τ_out or tanh(ω/ω_reg) is zero, so the switch of `loss_factor` is continuous.
        let loss_factor = if tau * omega > 0.0 {
            1.0 / eta - 1.0
        } else {
            1.0 - eta
        };
        let shaft_torque =
            (tau + loss_factor * tau.abs() * blend) / n + p.no_load_input_torque * blend;
        let output_speed = omega / n;
        HarmonicDriveOutputs {
            output_angle: inputs.motor_angle / n,
            output_speed,
            shaft_torque,
            power_loss: shaft_torque * omega - tau * output_speed,
            efficiency: eta,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gear() -> HarmonicDrive {
        HarmonicDrive::new(HarmonicDriveParams::default()).unwrap()
    }

    #[test]
    fn ideal_gear_conserves_power() {
        let g = HarmonicDrive::new(HarmonicDriveParams::ideal(100.0)).unwrap();
        for (omega, tau) in [(150.0, 12.0), (-80.0, 12.0), (3.0, -30.0), (-0.01, 0.5)] {
            let o = g.outputs(&HarmonicDriveInputs {
                motor_angle: 2.0,
                motor_speed: omega,
                output_torque: tau,
            });
            let p_in = o.shaft_torque * omega;
            let p_out = tau * o.output_speed;
            assert!(
                (p_in - p_out).abs() < 1e-12 * p_in.abs().max(1.0),
                "{p_in} vs {p_out}"
            );
            assert!(o.power_loss.abs() < 1e-12);
            assert!((o.output_angle - 0.02).abs() < 1e-15);
            assert!((o.shaft_torque - tau / 100.0).abs() < 1e-15);
        }
    }

    #[test]
    fn motoring_and_back_driving_efficiency_at_nominal_torque() {
        let g = gear();
        let tau = 15.997;
        // Far above the regularisation speed: tanh ≈ 1.
        let fast = 2000.0;
        let m = g.outputs(&HarmonicDriveInputs {
            motor_angle: 0.0,
            motor_speed: fast,
            output_torque: tau,
        });
        let expected = tau / (100.0 * 0.77) + 0.014;
        assert!(
            (m.shaft_torque - expected).abs() < 1e-9,
            "{} vs {expected}",
            m.shaft_torque
        );
        // Overall efficiency at nominal torque (documented 0.72).
        let overall = tau * m.output_speed / (m.shaft_torque * fast);
        assert!((overall - 0.7217).abs() < 1e-3, "{overall}");
        // Load drags motor: the output is pushed backwards by the spring.
        let b = g.outputs(&HarmonicDriveInputs {
            motor_angle: 0.0,
            motor_speed: -fast,
            output_torque: tau,
        });
        let expected = tau * 0.77 / 100.0 - 0.014;
        assert!(
            (b.shaft_torque - expected).abs() < 1e-9,
            "{} vs {expected}",
            b.shaft_torque
        );
    }

    #[test]
    fn loss_is_never_negative() {
        let g = gear();
        for i in -200..=200 {
            let omega = i as f64 * 0.37;
            for tau in [-40.0, -15.0, -1.0, -1e-3, 0.0, 1e-3, 2.0, 16.0, 35.0] {
                let o = g.outputs(&HarmonicDriveInputs {
                    motor_angle: 0.0,
                    motor_speed: omega,
                    output_torque: tau,
                });
                assert!(
                    o.power_loss >= -1e-12,
                    "ω={omega} τ={tau}: loss {}",
                    o.power_loss
                );
            }
        }
    }

    #[test]
    fn efficiency_follows_table_and_saturates() {
        let p = HarmonicDriveParams::default();
        assert!((p.efficiency(15.997) - 0.77).abs() < 1e-12);
        assert!((p.efficiency(35.0) - 0.77).abs() < 1e-12);
        assert!((p.efficiency(-0.45 * 15.997) - 0.845 * 0.77).abs() < 1e-12);
        assert!((p.efficiency(0.0) - 0.30 * 0.77).abs() < 1e-12);
        let boosted = HarmonicDriveParams {
            efficiency_correction: 2.0,
            ..p
        };
        assert_eq!(boosted.efficiency(16.0), 1.0);
    }

    #[test]
    fn shaft_torque_is_continuous_through_zero_speed() {
        let g = gear();
        let at = |w: f64| {
            g.outputs(&HarmonicDriveInputs {
                motor_angle: 0.0,
                motor_speed: w,
                output_torque: 20.0,
            })
            .shaft_torque
        };
        assert!((at(1e-9) - at(-1e-9)).abs() < 1e-9);
        assert!((at(0.0) - 0.2).abs() < 1e-15, "ideal at standstill");
    }

    #[test]
    fn validate_rejects_bad_table() {
        let p = HarmonicDriveParams {
            efficiency_table: vec![[0.0, 0.3], [0.5, 0.8], [0.4, 0.9]],
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "efficiency_table");
        let p = HarmonicDriveParams {
            nominal_efficiency: 1.2,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "nominal_efficiency");
    }
}
