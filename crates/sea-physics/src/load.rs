//! Loads on the far side of the spring (thesis §2.5.2–2.5.4, §3.1, Table 2.7).
//!
//! Equation of motion (all modes with a finite inertia):
//! `J·θ̈ = τ_spring − τ_gravity(θ) − τ_resistive`, with `τ_spring` the spring torque
//! (positive drives the load forward).
//!
//! * [`LoadMode::Wall`] — infinite inertia: the spring's far side is held at zero
//!   angle and speed (§2.5.3, "infinite inertial load"); the output reaction torque is
//!   the torque the wall must supply. Optionally ([`LoadParams::fixture_stiffness`] > 0)
//!   the wall is reached through a compliant fixture: the attached parts (inertia
//!   `attached_inertia`) ride on a torsional spring `K_f` (damping `c_f`) to ground,
//!   `J_a·θ̈ = τ_spring − K_f·θ − c_f·θ̇`, and the reaction torque is `K_f·θ + c_f·θ̇`
//!   (what a torsiometer in the fixture reads). Default off (rigid wall).
//! * [`LoadMode::FiniteInertia`] — the bench's 3 kg mass at the end of a 0.6 m steel rod
//!   rotating about the joint axis (§3.1.2, §2.5.4). θ = 0 with the rod hanging straight
//!   down; for a horizontal joint axis `τ_gravity = m·g·l_cg·sin θ`, scaled by
//!   `cos(axis_tilt)` when the axis is tilted towards the vertical.
//! * [`LoadMode::Free`] — only the attached parts' inertia.
//! * [`LoadMode::ConstantTorque`] — a resistive torque independent of speed, like a
//!   hanging weight (Table 3.1: 0 / 25 / 15 / 35 N·m), plus the attached inertia. It
//!   acts against positive rotation and **does** drive the load backwards when it wins
//!   (the "load drags motor" case).

use crate::integrate::integrate;
use crate::{
    ParamError, require_in_range, require_internal_step, require_non_negative, require_positive,
};
use serde::{Deserialize, Serialize};

/// Which load is attached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LoadMode {
    /// Far side fixed (infinite inertia).
    Wall,
    /// Mass on a rod under gravity.
    FiniteInertia,
    /// Attached parts only.
    Free,
    /// Constant resistive torque plus attached inertia.
    ConstantTorque,
}

/// Load parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoadParams {
    /// Load mode.
    pub mode: LoadMode,
    /// Point mass at the rod's end \[kg\] (§3.1.2: 3 kg).
    pub mass: f64,
    /// Distance of the mass's centre from the joint axis \[m\] (§3.1.2: 0.6 m rod, the
    /// mass assumed at its end).
    pub mass_distance: f64,
    /// The mass's own moment of inertia about its centre, parallel to the joint axis
    /// \[kg·m²\]. Default 0 (point mass; a 3 kg steel cylinder of Ø60 mm would add only
    /// 1.4e-3 kg·m², 0.1 % of m·l²).
    pub mass_inertia: f64,
    /// Rod length \[m\] (§3.1.2: 0.6 m).
    pub rod_length: f64,
    /// Rod mass \[kg\]. Not in the thesis: assumed a solid steel rod of Ø12 mm
    /// (ρ = 7850 kg/m³): 7850·π·0.006²·0.6 = 0.533 kg. Inertia m·L²/3 about its end.
    pub rod_mass: f64,
    /// Whether gravity acts.
    pub gravity: bool,
    /// Gravitational acceleration \[m/s²\].
    pub gravity_acceleration: f64,
    /// Tilt of the joint axis from horizontal \[rad\]: 0 = horizontal axis (full pendulum),
    /// π/2 = vertical axis (no gravity torque).
    pub axis_tilt: f64,
    /// Inertia of the parts that always turn with the load side \[kg·m²\]: spring output
    /// flange, load-side encoder ring, couplings/torsiometer. Not in the thesis; assumed
    /// 0.01 kg·m² (a ~2 kg steel flange/coupling stack of ~0.1 m radius). It also keeps
    /// the load-side spring mode (√(K/J) ≈ 330 rad/s for 1073 N·m/rad) resolvable at
    /// h = 1 ms.
    pub attached_inertia: f64,
    /// Resistive torque in `ConstantTorque` mode \[N·m\], positive opposes positive
    /// rotation.
    pub resistive_torque: f64,
    /// Fixed internal RK4 step \[s\] (default 1e-4).
    pub internal_step: f64,
    /// `Wall` mode only: torsional stiffness between the attached parts and ground
    /// \[N·m/rad\]; 0 (default) = rigid wall, the far side held at zero. A finite value
    /// stands for whatever compliance is in series with the SEA spring on the wall bench
    /// (Fig. 2.18: bellows, torsiometer, steel bars; and, for the first mode, the
    /// harmonic drive's flexspline, which is in series with the same spring and the same
    /// dominant inertia). Not in the thesis.
    #[serde(default)]
    pub fixture_stiffness: f64,
    /// `Wall` mode only: viscous damping of the fixture \[N·m·s/rad\] (default 0).
    #[serde(default)]
    pub fixture_damping: f64,
}

impl LoadParams {
    fn base(mode: LoadMode) -> Self {
        Self {
            mode,
            mass: 3.0,
            mass_distance: 0.6,
            mass_inertia: 0.0,
            rod_length: 0.6,
            rod_mass: 7850.0 * std::f64::consts::PI * 0.006 * 0.006 * 0.6,
            gravity: true,
            gravity_acceleration: 9.81,
            axis_tilt: 0.0,
            attached_inertia: 0.01,
            resistive_torque: 0.0,
            internal_step: 1e-4,
            fixture_stiffness: 0.0,
            fixture_damping: 0.0,
        }
    }

    /// Wall reached through a compliant fixture of stiffness `fixture_stiffness`
    /// \[N·m/rad\] (see [`LoadParams::fixture_stiffness`]).
    pub fn compliant_wall(fixture_stiffness: f64) -> Self {
        Self {
            fixture_stiffness,
            ..Self::base(LoadMode::Wall)
        }
    }

    /// Whether the load side moves (every mode but the rigid wall).
    pub fn has_motion(&self) -> bool {
        self.mode != LoadMode::Wall || self.fixture_stiffness > 0.0
    }

    /// Output fixed to the wall (infinite inertial load, §2.5.3).
    pub fn wall() -> Self {
        Self::base(LoadMode::Wall)
    }

    /// The bench's 3 kg on a 0.6 m steel rod, horizontal axis (§3.1.2).
    pub fn bench_pendulum() -> Self {
        Self::base(LoadMode::FiniteInertia)
    }

    /// Attached parts only.
    pub fn free() -> Self {
        Self::base(LoadMode::Free)
    }

    /// Constant resistive torque (Table 3.1) plus the attached inertia.
    pub fn constant_torque(resistive_torque: f64) -> Self {
        Self {
            resistive_torque,
            ..Self::base(LoadMode::ConstantTorque)
        }
    }

    /// The 3-dof bench's "load" body of Table 2.7 (6.5 kg) as a pendulum, without rod.
    /// Assumption: the joint axis is the body frame's z axis, so the CoG distance is
    /// √(130.56² + 268.30²) mm = 0.2984 m and the own inertia is I_zz = 18203.2 kg·mm².
    pub fn table_2_7_load_body() -> Self {
        Self {
            mass: 6.5,
            mass_distance: (0.13056f64.powi(2) + 0.26830f64.powi(2)).sqrt(),
            mass_inertia: 18203.2e-6,
            rod_length: 0.0,
            rod_mass: 0.0,
            ..Self::base(LoadMode::FiniteInertia)
        }
    }

    /// Moment of inertia about the joint axis \[kg·m²\] (infinite for `Wall`).
    pub fn inertia(&self) -> f64 {
        match self.mode {
            LoadMode::Wall => f64::INFINITY,
            LoadMode::FiniteInertia => {
                self.attached_inertia
                    + self.mass * self.mass_distance * self.mass_distance
                    + self.mass_inertia
                    + self.rod_mass * self.rod_length * self.rod_length / 3.0
            }
            LoadMode::Free | LoadMode::ConstantTorque => self.attached_inertia,
        }
    }

    /// m·g·l_cg·cos(tilt) \[N·m\]: the gravity torque amplitude (0 unless `FiniteInertia`
    /// with gravity on).
    pub fn gravity_torque_amplitude(&self) -> f64 {
        if self.mode != LoadMode::FiniteInertia || !self.gravity {
            return 0.0;
        }
        let first_moment = self.mass * self.mass_distance + self.rod_mass * self.rod_length / 2.0;
        first_moment * self.gravity_acceleration * self.axis_tilt.cos()
    }

    /// Checks every parameter's range; the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        require_non_negative("mass", self.mass)?;
        require_non_negative("mass_distance", self.mass_distance)?;
        require_non_negative("mass_inertia", self.mass_inertia)?;
        require_non_negative("rod_length", self.rod_length)?;
        require_non_negative("rod_mass", self.rod_mass)?;
        require_non_negative("gravity_acceleration", self.gravity_acceleration)?;
        require_in_range(
            "axis_tilt",
            self.axis_tilt,
            -std::f64::consts::PI,
            std::f64::consts::PI,
        )?;
        require_positive("attached_inertia", self.attached_inertia)?;
        if !self.resistive_torque.is_finite() {
            return Err(ParamError {
                name: "resistive_torque",
                value: self.resistive_torque,
                allowed: "resistive_torque must be finite".into(),
            });
        }
        require_internal_step(self.internal_step)?;
        require_non_negative("fixture_stiffness", self.fixture_stiffness)?;
        require_non_negative("fixture_damping", self.fixture_damping)?;
        Ok(())
    }
}

impl Default for LoadParams {
    /// The wall: the thesis's main identification test (infinite inertial load, chirp).
    fn default() -> Self {
        Self::wall()
    }
}

/// Load state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LoadState {
    /// Load angle \[rad\].
    pub angle: f64,
    /// Load speed \[rad/s\].
    pub speed: f64,
}

/// Load inputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LoadInputs {
    /// Spring torque on the load \[N·m\], positive drives it forward.
    pub spring_torque: f64,
}

/// Load outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LoadOutputs {
    /// Load angle \[rad\].
    pub angle: f64,
    /// Load speed \[rad/s\].
    pub speed: f64,
    /// Load acceleration \[rad/s²\] (feedthrough of the spring torque).
    pub acceleration: f64,
    /// Torque the support must provide \[N·m\]: the spring torque for `Wall`, the sum of
    /// gravity and resistive torque otherwise.
    pub reaction_torque: f64,
    /// Gravity torque opposing positive rotation \[N·m\].
    pub gravity_torque: f64,
    /// ½·J·ω² \[J\] (0 for the wall).
    pub kinetic_energy: f64,
    /// Gravity potential m·g·l(1 − cos θ) plus resistive-torque potential τ_r·θ \[J\].
    pub potential_energy: f64,
}

/// The load.
///
/// Serde (de)serialises parameters and state together (FMI get/set FMU state);
/// deserialising does not re-run `validate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Load {
    params: LoadParams,
    state: LoadState,
}

impl Load {
    /// Validates the parameters; starts at rest at θ = 0.
    pub fn new(params: LoadParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            state: LoadState::default(),
        })
    }

    /// Parameters.
    pub fn params(&self) -> &LoadParams {
        &self.params
    }

    /// State.
    pub fn state(&self) -> &LoadState {
        &self.state
    }

    /// Replaces the state (ignored for the wall, which stays at zero).
    pub fn set_state(&mut self, state: LoadState) {
        if self.params.has_motion() {
            self.state = state;
        }
    }

    fn resistive(&self) -> f64 {
        if self.params.mode == LoadMode::ConstantTorque {
            self.params.resistive_torque
        } else {
            0.0
        }
    }

    /// Torque of the compliant wall fixture on the attached parts (0 unless `Wall` with
    /// `fixture_stiffness > 0`), positive against positive rotation.
    fn fixture_torque(&self, angle: f64, speed: f64) -> f64 {
        let p = &self.params;
        if p.mode == LoadMode::Wall {
            p.fixture_stiffness * angle + p.fixture_damping * speed
        } else {
            0.0
        }
    }

    /// Inertia that moves with the load-side angle (the attached parts on a compliant
    /// wall).
    fn moving_inertia(&self) -> f64 {
        match self.params.mode {
            LoadMode::Wall => self.params.attached_inertia,
            _ => self.params.inertia(),
        }
    }

    fn acceleration(&self, angle: f64, speed: f64, spring_torque: f64) -> f64 {
        let p = &self.params;
        let gravity = p.gravity_torque_amplitude() * angle.sin();
        (spring_torque - gravity - self.resistive() - self.fixture_torque(angle, speed))
            / self.moving_inertia()
    }

    /// Advances by `h` with the spring torque held constant.
    pub fn step(&mut self, inputs: &LoadInputs, h: f64) {
        if !self.params.has_motion() {
            return;
        }
        let tau = inputs.spring_torque;
        let x = [self.state.angle, self.state.speed];
        let x = integrate(&x, h, self.params.internal_step, |x| {
            [x[1], self.acceleration(x[0], x[1], tau)]
        });
        self.state = LoadState {
            angle: x[0],
            speed: x[1],
        };
    }

    /// Outputs with the current spring torque.
    pub fn outputs(&self, inputs: &LoadInputs) -> LoadOutputs {
        let p = &self.params;
        let s = &self.state;
        if !p.has_motion() {
            return LoadOutputs {
                reaction_torque: inputs.spring_torque,
                ..LoadOutputs::default()
            };
        }
        if p.mode == LoadMode::Wall {
            return LoadOutputs {
                angle: s.angle,
                speed: s.speed,
                acceleration: self.acceleration(s.angle, s.speed, inputs.spring_torque),
                reaction_torque: self.fixture_torque(s.angle, s.speed),
                gravity_torque: 0.0,
                kinetic_energy: 0.5 * p.attached_inertia * s.speed * s.speed,
                potential_energy: 0.5 * p.fixture_stiffness * s.angle * s.angle,
            };
        }
        let mgl = p.gravity_torque_amplitude();
        let gravity_torque = mgl * s.angle.sin();
        LoadOutputs {
            angle: s.angle,
            speed: s.speed,
            acceleration: self.acceleration(s.angle, s.speed, inputs.spring_torque),
            reaction_torque: gravity_torque + self.resistive(),
            gravity_torque,
            kinetic_energy: 0.5 * p.inertia() * s.speed * s.speed,
            potential_energy: mgl * (1.0 - s.angle.cos()) + self.resistive() * s.angle,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pendulum_small_oscillation_period() {
        let params = LoadParams::bench_pendulum();
        let j = params.inertia();
        let mgl = params.gravity_torque_amplitude();
        let expected = 2.0 * std::f64::consts::PI * (j / mgl).sqrt();
        let mut load = Load::new(params).unwrap();
        load.set_state(LoadState {
            angle: 0.01,
            speed: 0.0,
        });
        // Time the downward zero crossings of the speed... use angle zero crossings.
        let h = 1e-3;
        let mut t = 0.0;
        let mut prev = load.state().angle;
        let mut crossings = Vec::new();
        while crossings.len() < 11 {
            load.step(&LoadInputs::default(), h);
            t += h;
            let a = load.state().angle;
            if prev > 0.0 && a <= 0.0 {
                // Linear interpolation of the crossing instant.
                crossings.push(t - h * a / (a - prev));
            }
            prev = a;
        }
        let period = (crossings[10] - crossings[0]) / 10.0;
        eprintln!(
            "pendulum: J = {j:.4} kg·m², period {period:.5} s vs 2π√(J/mgl) = {expected:.5} s"
        );
        // Amplitude 0.01 rad: the finite-amplitude correction is θ0²/16 = 6e-6.
        assert!(
            (period - expected).abs() / expected < 1e-4,
            "{period} vs {expected}"
        );
    }

    #[test]
    fn pendulum_conserves_energy() {
        let mut load = Load::new(LoadParams::bench_pendulum()).unwrap();
        load.set_state(LoadState {
            angle: 1.0,
            speed: 0.0,
        });
        let e = |l: &Load| {
            let o = l.outputs(&LoadInputs::default());
            o.kinetic_energy + o.potential_energy
        };
        let e0 = e(&load);
        for _ in 0..10_000 {
            load.step(&LoadInputs::default(), 1e-3);
        }
        assert!((e(&load) - e0).abs() < 1e-9 * e0);
    }

    #[test]
    fn constant_torque_accelerates_uniformly() {
        let params = LoadParams::constant_torque(25.0);
        let j = params.inertia();
        let mut load = Load::new(params).unwrap();
        let inputs = LoadInputs {
            spring_torque: 15.0,
        };
        load.step(&inputs, 0.5);
        let a = -10.0 / j;
        assert!((load.state().speed - a * 0.5).abs() < 1e-9);
        assert!((load.state().angle - 0.5 * a * 0.25).abs() < 1e-9);
    }

    #[test]
    fn wall_holds_and_reports_reaction() {
        let mut load = Load::new(LoadParams::wall()).unwrap();
        let inputs = LoadInputs { spring_torque: 7.0 };
        load.step(&inputs, 1.0);
        let o = load.outputs(&inputs);
        assert_eq!((o.angle, o.speed, o.acceleration), (0.0, 0.0, 0.0));
        assert_eq!(o.reaction_torque, 7.0);
    }

    #[test]
    fn compliant_wall_settles_at_the_fixture_deflection() {
        let mut p = LoadParams::compliant_wall(2500.0);
        p.fixture_damping = 5.0;
        let mut load = Load::new(p).unwrap();
        let inputs = LoadInputs {
            spring_torque: 10.0,
        };
        for _ in 0..2000 {
            load.step(&inputs, 1e-3);
        }
        let o = load.outputs(&inputs);
        assert!((o.angle - 10.0 / 2500.0).abs() < 1e-9, "{}", o.angle);
        assert!((o.reaction_torque - 10.0).abs() < 1e-6);
        assert!(o.speed.abs() < 1e-6);
        // Undamped, it oscillates at √(K_f/J_a) about the same point.
        let mut load = Load::new(LoadParams::compliant_wall(2500.0)).unwrap();
        let mut crossings = 0;
        let mut prev = 0.0 - 10.0 / 2500.0;
        for _ in 0..1000 {
            load.step(&inputs, 1e-4);
            let x = load.state().angle - 10.0 / 2500.0;
            if prev < 0.0 && x >= 0.0 {
                crossings += 1;
            }
            prev = x;
        }
        // 0.1 s at √(2500/0.01)/2π = 79.6 Hz: 7 or 8 upward crossings.
        assert!((7..=8).contains(&crossings), "{crossings}");
        let e = LoadParams {
            fixture_stiffness: -1.0,
            ..LoadParams::wall()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.name, "fixture_stiffness");
    }

    #[test]
    fn step_size_independence() {
        let mut a = Load::new(LoadParams::bench_pendulum()).unwrap();
        a.set_state(LoadState {
            angle: 0.4,
            speed: -0.2,
        });
        let mut b = a.clone();
        let inputs = LoadInputs { spring_torque: 3.0 };
        for _ in 0..10 {
            a.step(&inputs, 1e-3);
        }
        b.step(&inputs, 1e-2);
        assert!((a.state().angle - b.state().angle).abs() < 1e-12);
        assert!((a.state().speed - b.state().speed).abs() < 1e-12);
    }

    #[test]
    fn rod_mass_is_the_documented_steel_rod() {
        let p = LoadParams::bench_pendulum();
        assert!((p.rod_mass - 0.5327).abs() < 1e-3);
        // J = 0.01 + 3·0.6² + 0.533·0.6²/3 = 1.154 kg·m².
        assert!((p.inertia() - 1.1539).abs() < 1e-3);
        // Table 2.7 load body: 0.01 + 0.0182032 + 6.5·0.2984² = 0.607 kg·m².
        let body = LoadParams::table_2_7_load_body();
        assert!((body.inertia() - 0.6070).abs() < 1e-3, "{}", body.inertia());
        let e = LoadParams {
            attached_inertia: 0.0,
            ..p
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.name, "attached_inertia");
    }
}
