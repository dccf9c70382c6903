//! Torsional compliant element between the gear output and the load (thesis §2.3.2,
//! Table 2.6, §3.1.2, Tables 3.5–3.8, Fig. 3.11), with the bench's AksIM-2 torque
//! sensing.
//!
//! ## Model
//!
//! `τ = K·Δθ + c·Δθ̇ + τ_h`, `Δθ = θ_gear − θ_load`. Positive τ twists the load forward
//! and loads the gear output (see the crate's coupling convention).
//!
//! * `K` — stiffness (Table 2.6).
//! * `c` — viscous damping. Default 1.0 N·m·s/rad, assumed: the thesis gives none.
//!   Physically it stands for the pin-contact and material losses that show up as the
//!   loops of Fig. 3.11; 1 N·m·s/rad is ≈ 4 % of critical for the EC45-SPT1P wall mode
//!   and ≈ 1 % for the EC90 ones, the range of bolted/pinned metal flexures. It must
//!   also exceed the negative damping `h·K/2` (≈ 0.54 N·m·s/rad for K = 1073 at
//!   h = 1 ms) that the zero-order-hold torque exchange adds in co-simulation (see
//!   [`crate::drivetrain`]).
//! * `τ_h` — a Dahl hysteresis element integrated from the deflection rate:
//!   `dτ_h/dt = σ·Δθ̇·(1 − sgn(Δθ̇)·τ_h/τ_max)`. With the deflection rate held over a
//!   communication step (as a master holds it) this is linear in τ_h and is integrated
//!   exactly: τ_h relaxes to ±τ_max with rate σ·|Δθ̇|/τ_max, however stiff that is (an
//!   explicit integrator diverges when light loads ring fast). `τ_max` is the half-width of the
//!   torque–deflection loop (the loop is 2·τ_max tall once the deflection sweeps more
//!   than a few τ_max/σ), `σ` the initial slope after a reversal. Default τ_max = 0
//!   (off): Fig. 3.11 shows the loops but the thesis gives no number. As a guide, with
//!   the gear's nominal output torque 16 N·m as full scale, τ_max = 0.16 N·m is a loop
//!   of ±1 % FS, comparable with the regression RMSE of 0.16–0.38 N·m (Tables 3.5–3.8);
//!   the star (STA) geometry showed wider loops than the spirals.
//!
//! ## Sensing
//!
//! The bench measures Δθ with two AksIM-2 encoders ([`crate::encoder`]) and computes
//! `τ_sensed = K_configured·Δθ_sensed`, where `K_configured` is the stiffness typed into
//! the bench GUI (it need not equal the physical K, e.g. Table 2.6's 988 vs the
//! regression's 961.47 N·m/rad for SPT1P).

use crate::encoder::{AksimEncoder, EncoderMounting, sensed_deflection_of_ticks};
use crate::{ParamError, require_non_negative, require_positive};
use serde::{Deserialize, Serialize};

/// The compliant elements of the thesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SpringPreset {
    /// Steel star, EC90 (Table 2.6: 1073 N·m/rad).
    Sta,
    /// Titanium spiral, two pins, EC90 (Table 2.6: 385 N·m/rad).
    Spt2p,
    /// Titanium spiral, single pin, EC45 (Table 2.6: 988 N·m/rad).
    Spt1p,
    /// 3-dof bench joint FSJ45A01, SPT1P on EC45 (Table 3.5: 901.52 N·m/rad).
    Fsj45a01,
    /// FSJ45A02 (Table 3.6: 838.02 N·m/rad).
    Fsj45a02,
    /// FSJ45A03 (Table 3.7: 950.05 N·m/rad).
    Fsj45a03,
    /// FSJ45A04 (Table 3.8: 987.14 N·m/rad).
    Fsj45a04,
}

/// Spring and sensing parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpringParams {
    /// Torsional stiffness K \[N·m/rad\] (Table 2.6 / Tables 3.5–3.8 per preset).
    pub stiffness: f64,
    /// Viscous damping c \[N·m·s/rad\]; assumed 1.0 (see module docs).
    pub damping: f64,
    /// Dahl hysteresis half-width τ_max \[N·m\]; 0 = off (default).
    pub hysteresis_torque: f64,
    /// Dahl initial slope σ \[N·m/rad\]. Default = the stiffness, so right after a
    /// reversal the element is at most twice as stiff as the spring alone (assumed).
    pub hysteresis_stiffness: f64,
    /// Stiffness the bench uses to turn Δθ into torque \[N·m/rad\]; default = `stiffness`.
    pub configured_stiffness: f64,
    /// Encoder resolution \[bit\]: 18 on EC90 actuators, 20 on EC45 (§2.3.2).
    pub encoder_bits: u32,
    /// Mounting of the load-side encoder: parallel on EC90, specular on EC45.
    pub load_encoder_mounting: EncoderMounting,
    /// Zero offset of the gear-side encoder \[rad\] (default 0: bench zeroes it).
    pub gear_encoder_offset: f64,
    /// Zero offset of the load-side encoder \[rad\] (default 0).
    pub load_encoder_offset: f64,
}

impl SpringParams {
    /// Parameters of a preset with the encoder configuration of its actuator.
    pub fn preset(preset: SpringPreset) -> Self {
        let (stiffness, ec90) = match preset {
            SpringPreset::Sta => (1073.0, true),
            SpringPreset::Spt2p => (385.0, true),
            SpringPreset::Spt1p => (988.0, false),
            SpringPreset::Fsj45a01 => (901.52, false),
            SpringPreset::Fsj45a02 => (838.02, false),
            SpringPreset::Fsj45a03 => (950.05, false),
            SpringPreset::Fsj45a04 => (987.14, false),
        };
        Self {
            stiffness,
            damping: 1.0,
            hysteresis_torque: 0.0,
            hysteresis_stiffness: stiffness,
            configured_stiffness: stiffness,
            encoder_bits: if ec90 { 18 } else { 20 },
            load_encoder_mounting: if ec90 {
                EncoderMounting::Parallel
            } else {
                EncoderMounting::Specular
            },
            gear_encoder_offset: 0.0,
            load_encoder_offset: 0.0,
        }
    }

    /// STA (EC90).
    pub fn sta() -> Self {
        Self::preset(SpringPreset::Sta)
    }

    /// SPT2P (EC90).
    pub fn spt2p() -> Self {
        Self::preset(SpringPreset::Spt2p)
    }

    /// SPT1P (EC45).
    pub fn spt1p() -> Self {
        Self::preset(SpringPreset::Spt1p)
    }

    /// Gear-side encoder (always parallel).
    pub fn gear_encoder(&self) -> AksimEncoder {
        AksimEncoder {
            bits: self.encoder_bits,
            mounting: EncoderMounting::Parallel,
            offset: self.gear_encoder_offset,
        }
    }

    /// Load-side encoder.
    pub fn load_encoder(&self) -> AksimEncoder {
        AksimEncoder {
            bits: self.encoder_bits,
            mounting: self.load_encoder_mounting,
            offset: self.load_encoder_offset,
        }
    }

    /// Checks every parameter's range; the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        require_positive("stiffness", self.stiffness)?;
        require_non_negative("damping", self.damping)?;
        require_non_negative("hysteresis_torque", self.hysteresis_torque)?;
        require_positive("hysteresis_stiffness", self.hysteresis_stiffness)?;
        require_positive("configured_stiffness", self.configured_stiffness)?;
        if !(8..=24).contains(&self.encoder_bits) {
            return Err(ParamError {
                name: "encoder_bits",
                value: f64::from(self.encoder_bits),
                allowed: "encoder_bits must be in [8, 24] (AksIM-2 offers 18–20)".to_string(),
            });
        }
        if !self.gear_encoder_offset.is_finite() {
            return Err(ParamError {
                name: "gear_encoder_offset",
                value: self.gear_encoder_offset,
                allowed: "gear_encoder_offset must be finite".into(),
            });
        }
        if !self.load_encoder_offset.is_finite() {
            return Err(ParamError {
                name: "load_encoder_offset",
                value: self.load_encoder_offset,
                allowed: "load_encoder_offset must be finite".into(),
            });
        }
        Ok(())
    }
}

impl Default for SpringParams {
    /// SPT1P, the spring of the default EC45 actuator.
    fn default() -> Self {
        Self::spt1p()
    }
}

/// Spring state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SpringState {
    /// Dahl hysteresis torque τ_h \[N·m\].
    pub hysteresis_torque: f64,
    /// Energy dissipated by damping and hysteresis, ∫(c·Δθ̇² + τ_h·Δθ̇) dt \[J\]. (For the
    /// Dahl element this includes the small elastic energy τ_h²/(2σ) it stores.)
    pub dissipated_energy: f64,
}

/// Spring inputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SpringInputs {
    /// Gear output angle \[rad\].
    pub gear_angle: f64,
    /// Gear output speed \[rad/s\].
    pub gear_speed: f64,
    /// Load-side angle \[rad\].
    pub load_angle: f64,
    /// Load-side speed \[rad/s\].
    pub load_speed: f64,
}

/// Spring outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SpringOutputs {
    /// Physical torque transmitted \[N·m\].
    pub torque: f64,
    /// Deflection Δθ = θ_gear − θ_load \[rad\].
    pub deflection: f64,
    /// Deflection rate \[rad/s\].
    pub deflection_rate: f64,
    /// Deflection as the two quantised encoders report it \[rad\].
    pub sensed_deflection: f64,
    /// Torque as the bench computes it, K_configured·Δθ_sensed \[N·m\].
    pub sensed_torque: f64,
    /// Elastic energy ½·K·Δθ² \[J\].
    pub potential_energy: f64,
    /// Hysteresis torque τ_h \[N·m\].
    pub hysteresis_torque: f64,
    /// Energy dissipated so far \[J\].
    pub dissipated_energy: f64,
    /// Gear-side encoder reading \[ticks\].
    pub gear_encoder_ticks: u32,
    /// Load-side encoder reading \[ticks\].
    pub load_encoder_ticks: u32,
}

/// The compliant element.
///
/// Serde (de)serialises parameters and state together (FMI get/set FMU state);
/// deserialising does not re-run `validate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spring {
    params: SpringParams,
    state: SpringState,
}

impl Spring {
    /// Validates the parameters; starts with no hysteresis torque.
    pub fn new(params: SpringParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            state: SpringState::default(),
        })
    }

    /// Parameters.
    pub fn params(&self) -> &SpringParams {
        &self.params
    }

    /// State.
    pub fn state(&self) -> &SpringState {
        &self.state
    }

    /// Replaces the state.
    pub fn set_state(&mut self, state: SpringState) {
        self.state = state;
    }

    /// Advances the hysteresis state by `h` with the inputs held constant (the
    /// deflection rate is the held quantity), in closed form: with `s = sgn(Δθ̇)` and
    /// `λ = σ·|Δθ̇|/τ_max`, `τ_h(h) = s·τ_max + (τ_h(0) − s·τ_max)·e^(−λh)`, and the energy
    /// dissipated is `∫ (c·Δθ̇² + τ_h·Δθ̇) dt` over the step.
    pub fn step(&mut self, inputs: &SpringInputs, h: f64) {
        if h.is_nan() || h <= 0.0 {
            return;
        }
        let rate = inputs.gear_speed - inputs.load_speed;
        let p = &self.params;
        let z0 = self.state.hysteresis_torque;
        let (z, z_integral) = if p.hysteresis_torque == 0.0 || rate == 0.0 {
            (z0, z0 * h)
        } else {
            let target = rate.signum() * p.hysteresis_torque;
            let lambda = p.hysteresis_stiffness * rate.abs() / p.hysteresis_torque;
            // 1 − e^(−λh), accurate for small λh.
            let decayed = -(-lambda * h).exp_m1();
            (
                target + (z0 - target) * (1.0 - decayed),
                target * h + (z0 - target) * decayed / lambda,
            )
        };
        self.state = SpringState {
            hysteresis_torque: z,
            dissipated_energy: self.state.dissipated_energy
                + p.damping * rate * rate * h
                + rate * z_integral,
        };
    }

    /// Torque, deflection and the sensed values (feedthrough of all inputs).
    pub fn outputs(&self, inputs: &SpringInputs) -> SpringOutputs {
        let p = &self.params;
        let deflection = inputs.gear_angle - inputs.load_angle;
        let rate = inputs.gear_speed - inputs.load_speed;
        let gear_enc = p.gear_encoder();
        let load_enc = p.load_encoder();
        // Each encoder is read once: the ticks are outputs and give the sensed deflection.
        let (gear_ticks, load_ticks) = (
            gear_enc.ticks(inputs.gear_angle),
            load_enc.ticks(inputs.load_angle),
        );
        let sensed = sensed_deflection_of_ticks(&gear_enc, &load_enc, gear_ticks, load_ticks);
        SpringOutputs {
            torque: p.stiffness * deflection + p.damping * rate + self.state.hysteresis_torque,
            deflection,
            deflection_rate: rate,
            sensed_deflection: sensed,
            sensed_torque: p.configured_stiffness * sensed,
            potential_energy: 0.5 * p.stiffness * deflection * deflection,
            hysteresis_torque: self.state.hysteresis_torque,
            dissipated_energy: self.state.dissipated_energy,
            gear_encoder_ticks: gear_ticks,
            load_encoder_ticks: load_ticks,
        }
    }
}

#[cfg(test)]
mod tests {

    fn hysteretic() -> Spring {
        let mut p = SpringParams::sta();
        p.hysteresis_torque = 0.25;
        Spring::new(p).unwrap()
    }

    #[test]
    fn hysteresis_step_is_exact_and_split_independent() {
        let inputs = SpringInputs {
            gear_speed: 0.3,
            ..Default::default()
        };
        let (mut a, mut b) = (hysteretic(), hysteretic());
        for _ in 0..10 {
            a.step(&inputs, 1e-3);
        }
        b.step(&inputs, 1e-2);
        assert!((a.state().hysteresis_torque - b.state().hysteresis_torque).abs() < 1e-14);
        assert!((a.state().dissipated_energy - b.state().dissipated_energy).abs() < 1e-14);
        // Against the closed form of dτ/dt = σ r (1 − τ/τmax) from τ = 0.
        let lambda = 1073.0 * 0.3 / 0.25;
        let exact = 0.25 * (1.0 - (-lambda * 1e-2f64).exp());
        assert!((b.state().hysteresis_torque - exact).abs() < 1e-15);
    }

    #[test]
    fn stiff_hysteresis_stays_within_its_half_width() {
        // |Δθ̇| = 50 rad/s: λ = 2e5 1/s, far beyond what an explicit 1e-4 s step survives.
        let mut s = hysteretic();
        for k in 0..200 {
            let r = if (k / 7) % 2 == 0 { 50.0 } else { -50.0 };
            let inputs = SpringInputs {
                gear_speed: r,
                ..Default::default()
            };
            s.step(&inputs, 1e-3);
            assert!(s.state().hysteresis_torque.abs() <= 0.25 + 1e-12);
            assert!(s.state().dissipated_energy >= 0.0);
        }
    }

    use super::*;

    #[test]
    fn ideal_spring_torque_is_k_times_deflection() {
        for preset in [
            SpringPreset::Sta,
            SpringPreset::Spt2p,
            SpringPreset::Spt1p,
            SpringPreset::Fsj45a03,
        ] {
            let params = SpringParams {
                damping: 0.0,
                ..SpringParams::preset(preset)
            };
            let k = params.stiffness;
            let s = Spring::new(params).unwrap();
            let i = SpringInputs {
                gear_angle: 1.234,
                gear_speed: 3.0,
                load_angle: 1.2,
                load_speed: -1.0,
            };
            let o = s.outputs(&i);
            assert!((o.torque - k * 0.034).abs() < 1e-12 * k);
            assert!((o.potential_energy - 0.5 * k * 0.034 * 0.034).abs() < 1e-12 * k);
        }
        let s = Spring::new(SpringParams::sta()).unwrap();
        let o = s.outputs(&SpringInputs {
            gear_angle: 0.0,
            gear_speed: 0.5,
            load_angle: 0.0,
            load_speed: 0.0,
        });
        assert!((o.torque - 0.5).abs() < 1e-12, "damping term c·Δθ̇");
    }

    #[test]
    fn sensed_torque_error_bounded_by_quantisation() {
        for (preset, bits) in [(SpringPreset::Sta, 18), (SpringPreset::Spt1p, 20)] {
            let params = SpringParams::preset(preset);
            assert_eq!(params.encoder_bits, bits);
            let k = params.configured_stiffness;
            let q = std::f64::consts::TAU / f64::from(1u32 << bits);
            let s = Spring::new(params).unwrap();
            for j in 0..2000 {
                let theta_l = -9.0 + j as f64 * 0.00917;
                let d = 0.02 * (j as f64 * 0.1).sin();
                let o = s.outputs(&SpringInputs {
                    gear_angle: theta_l + d,
                    gear_speed: 0.0,
                    load_angle: theta_l,
                    load_speed: 0.0,
                });
                // Two readings, each within half a tick.
                assert!((o.sensed_deflection - d).abs() <= q * (1.0 + 1e-9));
                assert!((o.sensed_torque - k * d).abs() <= k * q * (1.0 + 1e-9));
            }
        }
    }

    #[test]
    fn hysteresis_loop_has_width_two_tau_max_and_dissipates() {
        let tau_max = 0.16;
        let params = SpringParams {
            hysteresis_torque: tau_max,
            damping: 0.0,
            ..SpringParams::sta()
        };
        let mut s = Spring::new(params).unwrap();
        // Sweep the deflection slowly up and down between ±0.01 rad (≫ τ_max/σ).
        let h = 1e-3;
        let rate = 0.02;
        let mut angle = 0.0;
        let mut up = Vec::new();
        let mut down = Vec::new();
        for cycle in 0..3 {
            for dir in [1.0, -1.0, -1.0, 1.0] {
                for _ in 0..500 {
                    let inputs = SpringInputs {
                        gear_angle: angle,
                        gear_speed: dir * rate,
                        load_angle: 0.0,
                        load_speed: 0.0,
                    };
                    s.step(&inputs, h);
                    angle += dir * rate * h;
                    let o = s.outputs(&SpringInputs {
                        gear_angle: angle,
                        ..inputs
                    });
                    if cycle == 2 && angle.abs() < 1e-6 + rate * h / 2.0 {
                        if dir > 0.0 {
                            up.push(o.torque)
                        } else {
                            down.push(o.torque)
                        }
                    }
                }
            }
        }
        // At zero deflection the loop's branches sit at ±τ_max (Dahl saturates as
        // 1 − e^(−σ·Δθ/τ_max); σ·0.01/0.16 ≈ 67 ⇒ fully saturated).
        let width =
            up.iter().sum::<f64>() / up.len() as f64 - down.iter().sum::<f64>() / down.len() as f64;
        assert!(
            (width - 2.0 * tau_max).abs() < 0.02 * tau_max,
            "loop width {width}"
        );
        assert!(s.state().dissipated_energy > 0.0);
    }

    #[test]
    fn step_size_independence_with_hysteresis() {
        let params = SpringParams {
            hysteresis_torque: 0.2,
            ..SpringParams::sta()
        };
        let mut a = Spring::new(params).unwrap();
        let mut b = a.clone();
        let inputs = SpringInputs {
            gear_angle: 0.01,
            gear_speed: 0.03,
            load_angle: 0.0,
            load_speed: -0.01,
        };
        for _ in 0..10 {
            a.step(&inputs, 1e-3);
        }
        b.step(&inputs, 1e-2);
        assert!(
            a.state().hysteresis_torque > 0.1,
            "the state actually moved"
        );
        assert!((a.state().hysteresis_torque - b.state().hysteresis_torque).abs() < 1e-12);
        assert!((a.state().dissipated_energy - b.state().dissipated_energy).abs() < 1e-12);
    }

    #[test]
    fn validate_names_the_field() {
        let e = SpringParams {
            stiffness: 0.0,
            ..SpringParams::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.name, "stiffness");
        assert_eq!(e.allowed, "stiffness must be finite and > 0");
        let e = SpringParams {
            encoder_bits: 40,
            ..SpringParams::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.name, "encoder_bits");
    }
}
