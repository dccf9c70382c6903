//! Maxon flat BLDC motor driven in current mode by an ESCON 70/10 (thesis §2.3.1,
//! §2.3.5, Tables 2.1, 2.3, 2.4).
//!
//! ## Model
//!
//! * **Current loop**: the ESCON closes a current loop on the reference
//!   `i_ref = clamp(i_cmd, ±drive_current_limit)`. While the supply has headroom we model
//!   its closed-loop response as a first-order lag `di/dt = (i_ref − i)/τ_i`. The thesis's
//!   Simscape block took the datasheet *mechanical* time constant as its "torque control
//!   time constant" (Tables 2.3/2.4: 21.1 ms EC90, 6.35 ms EC45); we keep that as the
//!   default of [`MotorParams::current_time_constant`] so the models agree, although a
//!   real ESCON current loop is about an order of magnitude faster.
//! * **Supply limit**: the lag needs the terminal voltage
//!   `V* = R·i + L·(i_ref − i)/τ_i + k_e·ω`; the bridge can apply at most the supply, so
//!   `V = clamp(V*, −V_s, V_s)`, and when it saturates the current follows what that
//!   voltage allows against back-EMF and resistance: `L·di/dt = V − R·i − k_e·ω`. The
//!   terminal voltage therefore never exceeds `supply_voltage`, and a resisting load can
//!   never drive the shaft above `V_s/k_e`. With no load the speed saturates where
//!   `k_t·i = friction`, i.e. at `(V_s − R·I0)/k_e`, near the datasheet no-load speed.
//!   (An earlier model clamped only the lag's *target* to `(±V_s − k_e·ω)/R`; the lagging
//!   current then pushed the terminal voltage to 25–30 V on a 24 V supply and the free
//!   run overshot `V_s/k_e`.)
//! * **Torque** `τ_em = k_t·i`; back-EMF `k_e·ω` with `k_e` from the speed constant.
//! * **Mechanics** `J·dω/dt = τ_em − τ_friction(ω) − τ_load` with
//!   `J = rotor_inertia + extra_inertia` and `τ_friction = τ_c·tanh(ω/ω_reg) + b·ω`,
//!   where the Coulomb part `τ_c = k_t·I0` is the torque the no-load current overcomes.
//! * **Terminal voltage** `V = R·i + L·di/dt + k_e·ω` holds in both regimes, which keeps
//!   the energy bookkeeping exact through the magnetic energy ½·L·i². The inductance
//!   must therefore be positive (it sets the electrical time constant L/R ≈ 0.5 ms that
//!   the current follows when the voltage saturates; the default 0.1 ms internal step
//!   resolves it; the exact step of [`Motor::step`] integrates it in closed form).
//!
//! ## Integration
//!
//! With the inputs held over a communication step the motor is linear time-invariant
//! wherever one electrical regime (current loop, or the supply saturated at ±V_s) holds
//! for the whole step and the friction slides (|ω| ≥ 14·ω_reg, where tanh is ±1 to
//! 1.4e-12). [`Motor::step`] then takes the exact solution: the matrix exponential of the
//! linear system, and every accumulator (∫ω, ∫i, ∫ω², ∫ω·i, ∫i² and the thermal filter)
//! as an exact integral (Van Loan), all computed once per step size and cached. Whether
//! the regime holds is decided exactly, not by sampling: within a regime speed and voltage
//! demand are a constant plus two exponentials (or a line and an exponential), whose slope
//! changes sign at most once per step, so values and slopes at both ends decide (with an
//! a-priori voltage bound and a braking bound on the speed tried first). Near standstill
//! in the current loop the current stays exact and only the friction is integrated, by RK4
//! on sub-steps sized by the friction's stiffness and by the speed's travel across the
//! tanh. A step in which the supply limit switches in or out, or that is saturated near
//! standstill, falls back to the full RK4 on `internal_step` ([`Motor::step_rk4`]).
//! [`Motor::last_step_kind`] says which a step took. Against an RK4 on a 1e-6 s step the
//! exact step is as accurate as the full RK4 on 1e-4 s (tested); the full RK4 costs about
//! ten times as much.
//!
//! ## Sign convention
//!
//! [`MotorInputs::load_torque`] is the torque the gear exerts back on the shaft;
//! **positive acts against positive rotation** (it is a load). Mechanical work
//! delivered to the load is `∫ τ_load·ω dt`.
//!
//! ## Energy bookkeeping
//!
//! `electrical_energy = copper_loss + friction_loss + load_work + ΔE_kin + ΔE_mag +
//! ∫(k_e − k_t)·ω·i dt`. The last term is zero for an ideal machine (k_e = k_t in SI);
//! the datasheet constants differ by rounding (EC45: 40.46 vs 40.4 mV·s/rad, EC90:
//! 70.74 vs 70.5), i.e. by 0.15–0.35 % of the converted power.

mod exact;

use crate::integrate::integrate;
use crate::{ParamError, RPM, require_internal_step, require_non_negative, require_positive};
use serde::{Deserialize, Serialize};

/// The two motors of the bench (thesis Table 2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MotorPreset {
    /// Maxon EC 45 flat Ø43.5 mm, 24 V (used with the SPT1P spring).
    Ec45Flat,
    /// Maxon EC 90 flat Ø90 mm, 24 V (used with the STA and SPT2P springs).
    Ec90Flat,
}

/// Motor and drive parameters. Datasheet values are converted to SI here; the
/// comment of each field gives the thesis table or the reason for an assumption.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotorParams {
    /// Drive supply voltage \[V\]. Thesis Tables 2.1/2.3/2.4: 24 V nominal voltage,
    /// supplied to the ESCON at 24 V.
    pub supply_voltage: f64,
    /// Terminal resistance phase–phase \[Ω\] (Table 2.1; "supply series resistance" in
    /// Tables 2.3/2.4).
    pub terminal_resistance: f64,
    /// Terminal inductance phase–phase \[H\] (Table 2.1).
    pub terminal_inductance: f64,
    /// Torque constant k_t \[N·m/A\] (Table 2.1).
    pub torque_constant: f64,
    /// Back-EMF constant k_e \[V·s/rad\] = 1/(speed constant in rad/s/V); Table 2.1 speed
    /// constant 236 rpm/V (EC45) and 135 rpm/V (EC90).
    pub back_emf_constant: f64,
    /// Rotor inertia \[kg·m²\] (Table 2.1: 181 g·cm² EC45, 3060 g·cm² EC90).
    pub rotor_inertia: f64,
    /// Inertia rigidly attached to the shaft and lumped into the rotor \[kg·m²\]: e.g.
    /// the harmonic drive's wave generator
    /// ([`crate::harmonic_drive::HarmonicDriveParams::wave_generator_inertia`]) and the
    /// coupling. Default 0, as in the thesis's Simscape model.
    pub extra_inertia: f64,
    /// Closed-loop current (torque) response time constant \[s\]. Default = the datasheet
    /// mechanical time constant (Tables 2.3/2.4: 6.35 ms EC45, 21.1 ms EC90), which the
    /// thesis used as "torque control time constant".
    pub current_time_constant: f64,
    /// Peak output current of the drive \[A\]. ESCON 70/10 datasheet: 30 A peak
    /// (10 A continuous). This, not the supply, limits the stall current on the bench.
    pub drive_current_limit: f64,
    /// No-load current I0 \[A\] (Table 2.1: 270 mA EC45, 544 mA EC90).
    pub no_load_current: f64,
    /// Coulomb friction torque \[N·m\]; preset = k_t·I0, the torque the no-load current
    /// overcomes. Set to 0 to reproduce the thesis's Simscape "Simplified PMSM drive",
    /// which has no mechanical friction (its efficiency only scales electrical losses).
    pub coulomb_friction_torque: f64,
    /// Viscous friction \[N·m·s/rad\]. Default 0: Maxon lumps all no-load losses into I0.
    pub viscous_friction: f64,
    /// Speed below which the Coulomb friction is smoothed (tanh) \[rad/s\]. Assumed
    /// 1 rad/s (≈ 10 rpm, < 0.3 % of the no-load speed): small enough not to change the
    /// speed/torque line, large enough that RK4 at 1e-4 s resolves it (the friction
    /// slope τ_c/(ω_reg·J) is ≤ 600 1/s for both rotors, ×1e-4 s ≪ 2.8).
    pub friction_regularisation_speed: f64,
    /// Nominal (max continuous) current \[A\] (Table 2.1: 3.96 A EC45, 6.06 A EC90):
    /// threshold of the thermal warning.
    pub nominal_current: f64,
    /// Winding thermal time constant \[s\] of the filtered i² used for the thermal
    /// warning. Not in the thesis: assumed 20 s (EC45) and 40 s (EC90), the order of
    /// the winding time constants in Maxon's flat-motor datasheets (the larger rotor
    /// and winding of the EC90 heat more slowly). Check the actual datasheet revision.
    pub thermal_time_constant: f64,
    /// Datasheet no-load speed \[rad/s\] (Table 2.1: 5600 rpm EC45, 3190 rpm EC90).
    /// Reference only (validation and tests); the simulated free-run speed follows
    /// from the supply limit.
    pub datasheet_no_load_speed: f64,
    /// Datasheet nominal torque (max continuous) \[N·m\] (Table 2.1: 167 / 444 mN·m).
    /// Reference only.
    pub datasheet_nominal_torque: f64,
    /// Datasheet stall torque \[N·m\] (Table 2.1: 1690 / 4940 mN·m). Reference only.
    pub datasheet_stall_torque: f64,
    /// Datasheet stall current \[A\] (Table 2.1: 42 / 70 A). Reference only.
    pub datasheet_stall_current: f64,
    /// RK4 step \[s\] of the steps that are not integrated exactly (the supply limit
    /// switching within a step, or saturated near standstill; see [`Motor::step`]), and the
    /// shortest friction-zone sub-step. Default 1e-4 s: ≥ 60 steps per EC45 current-loop
    /// time constant and well inside RK4's stability for the friction regularisation.
    pub internal_step: f64,
}

impl MotorParams {
    /// Datasheet constants of a preset (thesis Tables 2.1, 2.3, 2.4).
    pub fn preset(preset: MotorPreset) -> Self {
        match preset {
            MotorPreset::Ec45Flat => Self::ec45_flat(),
            MotorPreset::Ec90Flat => Self::ec90_flat(),
        }
    }

    /// Maxon EC 45 flat, 24 V (Table 2.1 and 2.4).
    pub fn ec45_flat() -> Self {
        let torque_constant = 40.4e-3;
        let no_load_current = 0.270;
        Self {
            supply_voltage: 24.0,
            terminal_resistance: 0.573,
            terminal_inductance: 0.301e-3,
            torque_constant,
            back_emf_constant: 1.0 / (236.0 * RPM),
            rotor_inertia: 181e-7,
            extra_inertia: 0.0,
            current_time_constant: 6.35e-3,
            drive_current_limit: 30.0,
            no_load_current,
            coulomb_friction_torque: torque_constant * no_load_current,
            viscous_friction: 0.0,
            friction_regularisation_speed: 1.0,
            nominal_current: 3.96,
            thermal_time_constant: 20.0,
            datasheet_no_load_speed: 5600.0 * RPM,
            datasheet_nominal_torque: 0.167,
            datasheet_stall_torque: 1.690,
            datasheet_stall_current: 42.0,
            internal_step: 1e-4,
        }
    }

    /// Maxon EC 90 flat, 24 V (Table 2.1 and 2.3).
    pub fn ec90_flat() -> Self {
        let torque_constant = 70.5e-3;
        let no_load_current = 0.544;
        Self {
            supply_voltage: 24.0,
            terminal_resistance: 0.343,
            terminal_inductance: 0.264e-3,
            torque_constant,
            back_emf_constant: 1.0 / (135.0 * RPM),
            rotor_inertia: 3060e-7,
            extra_inertia: 0.0,
            current_time_constant: 21.1e-3,
            drive_current_limit: 30.0,
            no_load_current,
            coulomb_friction_torque: torque_constant * no_load_current,
            viscous_friction: 0.0,
            friction_regularisation_speed: 1.0,
            nominal_current: 6.06,
            thermal_time_constant: 40.0,
            datasheet_no_load_speed: 3190.0 * RPM,
            datasheet_nominal_torque: 0.444,
            datasheet_stall_torque: 4.940,
            datasheet_stall_current: 70.0,
            internal_step: 1e-4,
        }
    }

    /// Total inertia on the shaft \[kg·m²\].
    pub fn total_inertia(&self) -> f64 {
        self.rotor_inertia + self.extra_inertia
    }

    /// Checks every parameter's range; the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        require_positive("supply_voltage", self.supply_voltage)?;
        require_positive("terminal_resistance", self.terminal_resistance)?;
        require_positive("terminal_inductance", self.terminal_inductance)?;
        require_positive("torque_constant", self.torque_constant)?;
        require_positive("back_emf_constant", self.back_emf_constant)?;
        require_positive("rotor_inertia", self.rotor_inertia)?;
        require_non_negative("extra_inertia", self.extra_inertia)?;
        require_positive("current_time_constant", self.current_time_constant)?;
        require_positive("drive_current_limit", self.drive_current_limit)?;
        require_non_negative("no_load_current", self.no_load_current)?;
        require_non_negative("coulomb_friction_torque", self.coulomb_friction_torque)?;
        require_non_negative("viscous_friction", self.viscous_friction)?;
        require_positive(
            "friction_regularisation_speed",
            self.friction_regularisation_speed,
        )?;
        require_positive("nominal_current", self.nominal_current)?;
        require_positive("thermal_time_constant", self.thermal_time_constant)?;
        require_positive("datasheet_no_load_speed", self.datasheet_no_load_speed)?;
        require_positive("datasheet_nominal_torque", self.datasheet_nominal_torque)?;
        require_positive("datasheet_stall_torque", self.datasheet_stall_torque)?;
        require_positive("datasheet_stall_current", self.datasheet_stall_current)?;
        require_internal_step(self.internal_step)?;
        Ok(())
    }
}

impl Default for MotorParams {
    /// EC 45 flat: the thesis's first actuator (EC45-SPT1P, also the 3-dof bench's
    /// FSJ45 joints).
    fn default() -> Self {
        Self::ec45_flat()
    }
}

/// Motor state: mechanics, current, thermal filter and energy accumulators.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MotorState {
    /// Shaft angle \[rad\] (unwrapped).
    pub angle: f64,
    /// Shaft speed \[rad/s\].
    pub speed: f64,
    /// Actual winding current \[A\].
    pub current: f64,
    /// First-order filtered i² \[A²\] (thermal warning).
    pub filtered_current_squared: f64,
    /// ∫ V·i dt \[J\]: electrical energy drawn from the drive output.
    pub electrical_energy: f64,
    /// ∫ R·i² dt \[J\].
    pub copper_loss: f64,
    /// ∫ τ_friction·ω dt \[J\].
    pub friction_loss: f64,
    /// ∫ τ_load·ω dt \[J\]: mechanical work delivered to the load through the shaft.
    pub load_work: f64,
}

/// Motor inputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MotorInputs {
    /// Current command to the ESCON \[A\].
    pub current_command: f64,
    /// Torque the gear exerts back on the shaft \[N·m\]; positive acts against positive
    /// rotation (a load).
    pub load_torque: f64,
}

/// Motor outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MotorOutputs {
    /// Shaft angle \[rad\].
    pub angle: f64,
    /// Shaft speed \[rad/s\].
    pub speed: f64,
    /// Shaft angular acceleration \[rad/s²\] (depends on the current load torque input).
    pub acceleration: f64,
    /// Actual current \[A\].
    pub current: f64,
    /// Current the drive is steering to after the supply and drive limits \[A\].
    pub current_target: f64,
    /// Electromagnetic torque k_t·i \[N·m\].
    pub electromagnetic_torque: f64,
    /// Friction torque (opposing positive rotation) \[N·m\].
    pub friction_torque: f64,
    /// Terminal voltage R·i + L·di/dt + k_e·ω \[V\].
    pub terminal_voltage: f64,
    /// Back-EMF k_e·ω \[V\].
    pub back_emf: f64,
    /// Electrical power V·i \[W\].
    pub electrical_power: f64,
    /// Energy accumulators \[J\] (see [`MotorState`]).
    pub electrical_energy: f64,
    /// ∫ R·i² dt \[J\].
    pub copper_loss: f64,
    /// ∫ τ_friction·ω dt \[J\].
    pub friction_loss: f64,
    /// ∫ τ_load·ω dt \[J\].
    pub load_work: f64,
    /// ½·J·ω² \[J\].
    pub kinetic_energy: f64,
    /// ½·L·i² \[J\].
    pub magnetic_energy: f64,
    /// Filtered i² \[A²\].
    pub filtered_current_squared: f64,
    /// True when the filtered i² exceeds the nominal current² (continuous rating).
    pub thermal_warning: bool,
    /// True when the supply or drive limit is clamping the current command.
    pub current_limited: bool,
}

/// The motor with its current-mode drive.
///
/// Serde (de)serialises parameters and state together (FMI get/set FMU state);
/// deserialising does not re-run `validate`. The cached exact-step coefficients are not
/// serialised (they are rebuilt on the next step) and do not take part in `==`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Motor {
    params: MotorParams,
    state: MotorState,
    /// [`exact::ExactStep`] for the last communication step size.
    #[serde(skip)]
    exact: Option<exact::ExactStep>,
    #[serde(skip)]
    last_step: StepKind,
}

/// How [`Motor::step`] integrated a step (see the module doc's *Integration*).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StepKind {
    /// No step taken yet.
    #[default]
    None,
    /// Linear over the whole step (current loop or supply-saturated, friction sliding):
    /// the closed-form (matrix-exponential) solution.
    Linear,
    /// Current loop near standstill: the current exact, the friction by a reduced RK4.
    FrictionZone,
    /// The full RK4 on `internal_step` (the supply limit switching within the step, or
    /// saturated near standstill).
    Rk4,
}

impl PartialEq for Motor {
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params && self.state == other.state
    }
}

const N_STATES: usize = 8;

impl Motor {
    /// Validates the parameters and starts at rest with zero current.
    pub fn new(params: MotorParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            state: MotorState::default(),
            exact: None,
            last_step: StepKind::None,
        })
    }

    /// Parameters.
    pub fn params(&self) -> &MotorParams {
        &self.params
    }

    /// Current state.
    pub fn state(&self) -> &MotorState {
        &self.state
    }

    /// Replaces the state (FMI set-state, initial conditions).
    pub fn set_state(&mut self, state: MotorState) {
        self.state = state;
    }

    /// Current range \[A\] the drive can hold at shaft speed `speed`.
    ///
    /// The supply bounds the current to `[(−V_s − k_e·ω)/R, (V_s − k_e·ω)/R]` and the
    /// drive to `±drive_current_limit`. When the motor is driven so far beyond its
    /// no-load speed that the back-EMF exceeds `V_s + R·I_max`, the two ranges no longer
    /// overlap: the bridge's freewheel diodes conduct and the back-EMF, not the drive,
    /// sets the (braking) current, so the supply bound nearest the drive range wins.
    pub fn current_limits(&self, speed: f64) -> (f64, f64) {
        let p = &self.params;
        let emf = p.back_emf_constant * speed;
        let supply_lo = (-p.supply_voltage - emf) / p.terminal_resistance;
        let supply_hi = (p.supply_voltage - emf) / p.terminal_resistance;
        if supply_hi < -p.drive_current_limit {
            (supply_hi, supply_hi)
        } else if supply_lo > p.drive_current_limit {
            (supply_lo, supply_lo)
        } else {
            (
                supply_lo.max(-p.drive_current_limit),
                supply_hi.min(p.drive_current_limit),
            )
        }
    }

    fn current_target(&self, command: f64, speed: f64) -> f64 {
        let (lo, hi) = self.current_limits(speed);
        // max/min rather than clamp: never panics, even on a non-finite speed.
        command.max(lo).min(hi)
    }

    /// The current loop's reference: the command within the drive's peak current.
    fn current_reference(&self, command: f64) -> f64 {
        let limit = self.params.drive_current_limit;
        command.max(-limit).min(limit)
    }

    fn friction(&self, speed: f64) -> f64 {
        let p = &self.params;
        p.coulomb_friction_torque * exact::sliding_tanh(speed / p.friction_regularisation_speed)
            + p.viscous_friction * speed
    }

    /// True when the filtered i² exceeds the nominal current² (what
    /// [`MotorOutputs::thermal_warning`] reports), from the state alone.
    pub fn thermal_warning(&self) -> bool {
        let nominal = self.params.nominal_current;
        self.state.filtered_current_squared > nominal * nominal
    }

    /// Advances by `h` with inputs held constant.
    ///
    /// Exact where the motor is linear over the step, a reduced RK4 where only the friction
    /// is not, and the full RK4 of [`Motor::step_rk4`] where the supply limit switches
    /// within the step (the rule is in the module doc's *Integration*). The exact coefficients are
    /// computed on the first step of a given `h` and cached.
    pub fn step(&mut self, inputs: &MotorInputs, h: f64) {
        if h.is_nan() || h <= 0.0 {
            return;
        }
        let reference = self.current_reference(inputs.current_command);
        if h.is_finite() {
            if self.exact.as_ref().is_none_or(|c| c.step_size() != h) {
                self.exact = Some(exact::ExactStep::new(&self.params, h));
            }
            if let Some(cache) = &self.exact
                && let Some(kind) =
                    exact::step(&self.params, cache, &mut self.state, inputs, reference)
            {
                self.last_step = kind;
                return;
            }
        }
        self.rk4(inputs, reference, h);
        self.last_step = StepKind::Rk4;
    }

    /// How the last [`Motor::step`] was integrated.
    pub fn last_step_kind(&self) -> StepKind {
        self.last_step
    }

    /// Advances by `h` with the classical RK4 on `internal_step` sub-steps for every step
    /// (the integration [`Motor::step`] falls back to): the reference the exact step is
    /// tested against, about ten times slower.
    pub fn step_rk4(&mut self, inputs: &MotorInputs, h: f64) {
        let reference = self.current_reference(inputs.current_command);
        self.rk4(inputs, reference, h);
    }

    fn rk4(&mut self, inputs: &MotorInputs, reference: f64, h: f64) {
        let s = &self.state;
        let x = [
            s.angle,
            s.speed,
            s.current,
            s.filtered_current_squared,
            s.electrical_energy,
            s.copper_loss,
            s.friction_loss,
            s.load_work,
        ];
        let rhs = Rhs::new(&self.params, inputs, reference);
        let x = integrate(&x, h, self.params.internal_step, |x| rhs.derivatives(x));
        self.state = MotorState {
            angle: x[0],
            speed: x[1],
            current: x[2],
            filtered_current_squared: x[3],
            electrical_energy: x[4],
            copper_loss: x[5],
            friction_loss: x[6],
            load_work: x[7],
        };
    }

    /// Outputs at the current state with the current inputs (feedthrough of the
    /// acceleration and the L·di/dt voltage).
    pub fn outputs(&self, inputs: &MotorInputs) -> MotorOutputs {
        let p = &self.params;
        let s = &self.state;
        let reference = self.current_reference(inputs.current_command);
        let rhs = Rhs::new(p, inputs, reference);
        let (voltage, _, saturated) = rhs.electrical(s.current, s.speed);
        let friction = self.friction(s.speed);
        let torque = p.torque_constant * s.current;
        let back_emf = p.back_emf_constant * s.speed;
        let target = self.current_target(inputs.current_command, s.speed);
        MotorOutputs {
            angle: s.angle,
            speed: s.speed,
            acceleration: (torque - friction - inputs.load_torque) / p.total_inertia(),
            current: s.current,
            current_target: target,
            electromagnetic_torque: torque,
            friction_torque: friction,
            terminal_voltage: voltage,
            back_emf,
            electrical_power: voltage * s.current,
            electrical_energy: s.electrical_energy,
            copper_loss: s.copper_loss,
            friction_loss: s.friction_loss,
            load_work: s.load_work,
            kinetic_energy: 0.5 * p.total_inertia() * s.speed * s.speed,
            magnetic_energy: 0.5 * p.terminal_inductance * s.current * s.current,
            filtered_current_squared: s.filtered_current_squared,
            thermal_warning: self.thermal_warning(),
            current_limited: saturated || reference != inputs.current_command,
        }
    }
}

/// The right-hand side over one communication step: the parameters' reciprocals and the
/// held inputs folded in once, so the RK4 evaluations (40 per 1 ms step) multiply instead
/// of divide.
struct Rhs {
    resistance: f64,
    back_emf_constant: f64,
    torque_constant: f64,
    supply_voltage: f64,
    inductance: f64,
    inv_inductance: f64,
    inv_current_tau: f64,
    inv_inertia: f64,
    inv_thermal_tau: f64,
    inv_friction_speed: f64,
    coulomb: f64,
    viscous: f64,
    reference: f64,
    load_torque: f64,
}

impl Rhs {
    fn new(p: &MotorParams, inputs: &MotorInputs, reference: f64) -> Self {
        Rhs {
            resistance: p.terminal_resistance,
            back_emf_constant: p.back_emf_constant,
            torque_constant: p.torque_constant,
            supply_voltage: p.supply_voltage,
            inductance: p.terminal_inductance,
            inv_inductance: 1.0 / p.terminal_inductance,
            inv_current_tau: 1.0 / p.current_time_constant,
            inv_inertia: 1.0 / p.total_inertia(),
            inv_thermal_tau: 1.0 / p.thermal_time_constant,
            inv_friction_speed: 1.0 / p.friction_regularisation_speed,
            coulomb: p.coulomb_friction_torque,
            viscous: p.viscous_friction,
            reference,
            load_torque: inputs.load_torque,
        }
    }

    /// Terminal voltage, di/dt and whether the supply saturates: the lag's demand while
    /// it fits inside ±V_s, else the supply voltage and the current it allows.
    fn electrical(&self, current: f64, speed: f64) -> (f64, f64, bool) {
        let emf = self.back_emf_constant * speed;
        let lag = (self.reference - current) * self.inv_current_tau;
        let demand = self.resistance * current + self.inductance * lag + emf;
        if demand.abs() <= self.supply_voltage {
            (demand, lag, false)
        } else {
            let voltage = self.supply_voltage.copysign(demand);
            let di = (voltage - self.resistance * current - emf) * self.inv_inductance;
            (voltage, di, true)
        }
    }

    fn derivatives(&self, x: &[f64; N_STATES]) -> [f64; N_STATES] {
        let speed = x[1];
        let current = x[2];
        let (voltage, di, _) = self.electrical(current, speed);
        let friction =
            self.coulomb * (speed * self.inv_friction_speed).tanh() + self.viscous * speed;
        let accel =
            (self.torque_constant * current - friction - self.load_torque) * self.inv_inertia;
        [
            speed,
            accel,
            di,
            (current * current - x[3]) * self.inv_thermal_tau,
            voltage * current,
            self.resistance * current * current,
            friction * speed,
            self.load_torque * speed,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(motor: &mut Motor, inputs: &MotorInputs, t_end: f64) {
        let h = 1e-3;
        let n = (t_end / h).round() as usize;
        for _ in 0..n {
            motor.step(inputs, h);
        }
    }

    #[test]
    fn free_run_speed_within_5_percent_of_datasheet() {
        for (preset, rpm) in [
            (MotorPreset::Ec45Flat, 5600.0),
            (MotorPreset::Ec90Flat, 3190.0),
        ] {
            let mut motor = Motor::new(MotorParams::preset(preset)).unwrap();
            // 25 A command: well above what the supply allows near no-load speed.
            let inputs = MotorInputs {
                current_command: 25.0,
                load_torque: 0.0,
            };
            run(&mut motor, &inputs, 3.0);
            let speed_rpm = motor.state().speed / RPM;
            let err = (speed_rpm - rpm) / rpm;
            eprintln!(
                "{preset:?}: free-run {speed_rpm:.1} rpm vs datasheet {rpm} rpm ({:+.2} %)",
                100.0 * err
            );
            assert!(err.abs() < 0.05, "{preset:?}: {speed_rpm} rpm");
            // Steady state: the drive supplies only the friction current.
            let out = motor.outputs(&inputs);
            assert!(out.current_limited);
            let p = motor.params();
            let friction_current = p.coulomb_friction_torque / p.torque_constant;
            assert!((out.current - friction_current).abs() < 1e-3 * friction_current.max(1.0));
        }
    }

    /// Samples every 1 ms of a run from rest: (max terminal voltage, max |speed|).
    fn peaks(params: MotorParams, command: f64, load: f64, t_end: f64) -> (f64, f64) {
        let mut motor = Motor::new(params).unwrap();
        let inputs = MotorInputs {
            current_command: command,
            load_torque: load,
        };
        let (mut v_max, mut w_max) = (0.0f64, 0.0f64);
        for _ in 0..(t_end / 1e-3).round() as usize {
            motor.step(&inputs, 1e-3);
            let out = motor.outputs(&inputs);
            v_max = v_max.max(out.terminal_voltage.abs());
            w_max = w_max.max(out.speed.abs());
        }
        (v_max, w_max)
    }

    #[test]
    fn terminal_voltage_never_exceeds_the_supply_and_speed_stays_below_v_over_ke() {
        // Issue 10 §2: the old model reached 30.1 V and 5818 rpm (> V/k_e = 5664 rpm) on
        // the EC45's 24 V supply.
        for preset in [MotorPreset::Ec45Flat, MotorPreset::Ec90Flat] {
            let p = MotorParams::preset(preset);
            let v_over_ke = p.supply_voltage / p.back_emf_constant;
            for command in [25.0f64, 30.0, -30.0, 60.0] {
                // Loads up to 90 % of the torque the command asks for: resisting, never
                // overhauling (an overhauling load may drive the shaft past V/k_e).
                let asked = p.torque_constant
                    * command.clamp(-p.drive_current_limit, p.drive_current_limit);
                for load_fraction in [0.0, 0.01, 0.1, 0.3, 0.9] {
                    let load = load_fraction * asked;
                    let (v_max, w_max) = peaks(p.clone(), command, load, 1.0);
                    assert!(
                        v_max <= p.supply_voltage,
                        "{preset:?} cmd {command} A load {load} N·m: {v_max} V"
                    );
                    assert!(
                        w_max < v_over_ke,
                        "{preset:?} cmd {command} A load {load} N·m: {} rpm > {} rpm",
                        w_max / RPM,
                        v_over_ke / RPM
                    );
                }
            }
            let (v_max, w_max) = peaks(p.clone(), 30.0, 0.0, 3.0);
            eprintln!(
                "{preset:?}: 30 A free run peaks at {v_max:.4} V, {:.1} rpm (V/k_e = {:.1} rpm)",
                w_max / RPM,
                v_over_ke / RPM
            );
            // The free run ends on the supply: the voltage reaches it, the speed settles at
            // (V_s − R·I0)/k_e.
            assert!(v_max > 0.999 * p.supply_voltage);
            let settled = (p.supply_voltage - p.terminal_resistance * p.no_load_current)
                / p.back_emf_constant;
            assert!(
                (w_max - settled).abs() < 2e-3 * settled,
                "{w_max} vs {settled}"
            );
        }
    }

    #[test]
    fn supply_saturated_current_follows_the_voltage_and_back_emf() {
        // Spinning at 80 % of V/k_e with a 30 A reference, the supply allows less than the
        // reference: V = V_s and L·di/dt = V_s − R·i − k_e·ω, exactly.
        let p = MotorParams::ec45_flat();
        let mut motor = Motor::new(p.clone()).unwrap();
        let w = 0.8 * p.supply_voltage / p.back_emf_constant;
        motor.set_state(MotorState {
            speed: w,
            current: 8.0,
            ..MotorState::default()
        });
        let inputs = MotorInputs {
            current_command: 30.0,
            load_torque: 0.0,
        };
        let out = motor.outputs(&inputs);
        assert!(out.current_limited);
        assert_eq!(out.terminal_voltage, p.supply_voltage);
        let emf = p.back_emf_constant * w;
        let di = (p.supply_voltage - p.terminal_resistance * 8.0 - emf) / p.terminal_inductance;
        let rhs = Rhs::new(&p, &inputs, 30.0);
        let (_, di_model, saturated) = rhs.electrical(8.0, w);
        assert!(saturated);
        assert!((di_model - di).abs() < 1e-9 * di.abs());
        // The steady-state current the supply allows at this speed: (V_s − k_e·ω)/R.
        assert!(
            (out.current_target - (p.supply_voltage - emf) / p.terminal_resistance).abs() < 1e-9
        );
    }

    #[test]
    fn energy_balance_closes_on_the_supply_limit() {
        // ±30 A square wave: most of the run is voltage-saturated, with regeneration on
        // every reversal. With k_e = k_t the balance is exact up to integration error.
        for preset in [MotorPreset::Ec45Flat, MotorPreset::Ec90Flat] {
            let mut p = MotorParams::preset(preset);
            p.back_emf_constant = p.torque_constant;
            let mut motor = Motor::new(p).unwrap();
            let e0 = motor.outputs(&MotorInputs::default());
            let mut saturated_steps = 0;
            for k in 0..3000 {
                let inputs = MotorInputs {
                    current_command: if (k / 250) % 2 == 0 { 30.0 } else { -30.0 },
                    load_torque: 0.02,
                };
                motor.step(&inputs, 1e-3);
                if motor.outputs(&inputs).terminal_voltage.abs() == motor.params().supply_voltage {
                    saturated_steps += 1;
                }
            }
            assert!(saturated_steps > 1000, "{preset:?}: {saturated_steps}");
            let out = motor.outputs(&MotorInputs::default());
            let rhs = out.copper_loss
                + out.friction_loss
                + out.load_work
                + (out.kinetic_energy - e0.kinetic_energy)
                + (out.magnetic_energy - e0.magnetic_energy);
            let rel = (out.electrical_energy - rhs) / out.copper_loss;
            eprintln!("{preset:?}: saturated ±30 A, balance error {rel:.2e}");
            assert!(rel.abs() < 1e-8, "{preset:?}: {rel}");
        }
    }

    #[test]
    fn stall_current_and_torque_match_datasheet() {
        for preset in [MotorPreset::Ec45Flat, MotorPreset::Ec90Flat] {
            let mut params = MotorParams::preset(preset);
            // Remove the ESCON's 30 A peak limit so only the supply limits the current,
            // as in the datasheet's stall definition, and hold the rotor at standstill
            // with a huge attached inertia.
            params.drive_current_limit = 1000.0;
            params.extra_inertia = 1e9;
            let mut motor = Motor::new(params.clone()).unwrap();
            let inputs = MotorInputs {
                current_command: 500.0,
                load_torque: 0.0,
            };
            run(&mut motor, &inputs, 0.5);
            let out = motor.outputs(&inputs);
            assert!(motor.state().speed.abs() < 1e-6);
            let v_over_r = params.supply_voltage / params.terminal_resistance;
            assert!((out.current - v_over_r).abs() < 1e-3 * v_over_r);
            let cur_err =
                (out.current - params.datasheet_stall_current) / params.datasheet_stall_current;
            let torque_err = (out.electromagnetic_torque - params.datasheet_stall_torque)
                / params.datasheet_stall_torque;
            eprintln!(
                "{preset:?}: stall {:.2} A ({:+.2} %), {:.4} N·m ({:+.2} %)",
                out.current,
                100.0 * cur_err,
                out.electromagnetic_torque,
                100.0 * torque_err
            );
            assert!(cur_err.abs() < 0.02, "stall current {}", out.current);
            assert!(
                torque_err.abs() < 0.02,
                "stall torque {}",
                out.electromagnetic_torque
            );
            assert!(
                (out.electromagnetic_torque - params.torque_constant * out.current).abs() < 1e-12
            );
            // Stalled: all electrical power goes to copper.
            assert!((out.terminal_voltage - params.supply_voltage).abs() < 1e-3);
        }
    }

    #[test]
    fn drive_peak_limit_caps_current() {
        let mut motor = Motor::new(MotorParams {
            extra_inertia: 1e9,
            ..MotorParams::ec90_flat()
        })
        .unwrap();
        let inputs = MotorInputs {
            current_command: 60.0,
            load_torque: 0.0,
        };
        run(&mut motor, &inputs, 0.5);
        assert!((motor.state().current - 30.0).abs() < 1e-3);
    }

    #[test]
    fn overspeed_braking_current_is_symmetric() {
        let motor = Motor::new(MotorParams::ec45_flat()).unwrap();
        let p = motor.params();
        // Driven to 3× no-load speed in either direction: back-EMF ≈ 72 V ≫ 24 V + R·30 A.
        let w = 3.0 * 24.0 / p.back_emf_constant;
        let (lo_p, hi_p) = motor.current_limits(w);
        let (lo_n, hi_n) = motor.current_limits(-w);
        assert_eq!(lo_p, hi_p);
        assert!((lo_p + lo_n).abs() < 1e-12 && (hi_p + hi_n).abs() < 1e-12);
        assert!((hi_p - (24.0 - p.back_emf_constant * w) / p.terminal_resistance).abs() < 1e-9);
        // At standstill both limits are the drive's.
        assert_eq!(motor.current_limits(0.0), (-30.0, 30.0));
    }

    #[test]
    fn current_loop_is_first_order_lag() {
        // Held rotor, small command: i(t) = i_cmd (1 − e^(−t/τ)).
        let params = MotorParams {
            extra_inertia: 1e9,
            ..MotorParams::ec45_flat()
        };
        let tau = params.current_time_constant;
        let mut motor = Motor::new(params).unwrap();
        let inputs = MotorInputs {
            current_command: 2.0,
            load_torque: 0.0,
        };
        motor.step(&inputs, tau);
        let expected = 2.0 * (1.0 - (-1.0f64).exp());
        assert!(
            (motor.state().current - expected).abs() < 1e-9,
            "{}",
            motor.state().current
        );
    }

    fn energy_residual(params: MotorParams) -> (f64, f64) {
        let mut motor = Motor::new(params).unwrap();
        let h = 1e-3;
        let e0 = motor.outputs(&MotorInputs::default());
        for k in 0..4000 {
            let t = k as f64 * h;
            // Varying current (reversing) and a load that is sometimes driven, sometimes
            // driving (negative work).
            let inputs = MotorInputs {
                current_command: 3.0 * (2.0 * std::f64::consts::PI * 0.7 * t).sin() + 1.0,
                load_torque: 0.02 + 0.05 * (2.0 * std::f64::consts::PI * 0.3 * t).cos(),
            };
            motor.step(&inputs, h);
        }
        let out = motor.outputs(&MotorInputs::default());
        let lhs = out.electrical_energy;
        let rhs = out.copper_loss
            + out.friction_loss
            + out.load_work
            + (out.kinetic_energy - e0.kinetic_energy)
            + (out.magnetic_energy - e0.magnetic_energy);
        ((lhs - rhs) / lhs.abs(), lhs)
    }

    #[test]
    fn energy_balance_closes_within_one_percent() {
        for preset in [MotorPreset::Ec45Flat, MotorPreset::Ec90Flat] {
            let (rel, e_in) = energy_residual(MotorParams::preset(preset));
            eprintln!(
                "{preset:?}: E_in = {e_in:.3} J, balance error {:.4} %",
                100.0 * rel
            );
            assert!(rel.abs() < 0.01, "{preset:?}: {rel}");
            // With k_e = k_t the balance is exact up to integration error: this checks
            // the accumulators themselves, not just the datasheet's rounding.
            let mut p = MotorParams::preset(preset);
            p.back_emf_constant = p.torque_constant;
            let (rel, _) = energy_residual(p);
            assert!(rel.abs() < 1e-8, "{preset:?} ideal: {rel}");
        }
    }

    #[test]
    fn thermal_warning_after_sustained_overcurrent_only() {
        let params = MotorParams {
            extra_inertia: 1e9,
            ..MotorParams::ec45_flat()
        };
        let tau = params.thermal_time_constant;
        let mut motor = Motor::new(params).unwrap();
        let over = MotorInputs {
            current_command: 6.0,
            load_torque: 0.0,
        };
        motor.step(&over, 0.1 * tau);
        assert!(
            !motor.outputs(&over).thermal_warning,
            "a short peak must not warn"
        );
        motor.step(&over, 2.0 * tau);
        assert!(motor.outputs(&over).thermal_warning);
        let mut motor = Motor::new(MotorParams {
            extra_inertia: 1e9,
            ..MotorParams::ec45_flat()
        })
        .unwrap();
        let cont = MotorInputs {
            current_command: 3.5,
            load_torque: 0.0,
        };
        motor.step(&cont, 5.0 * tau);
        assert!(!motor.outputs(&cont).thermal_warning);
    }

    #[test]
    fn step_size_independence() {
        // Sliding at speed in the current loop the step is exact, so ten steps of 1 ms and
        // one of 10 ms agree to rounding.
        let inputs = MotorInputs {
            current_command: 4.0,
            load_torque: 0.05,
        };
        let mut a = Motor::new(MotorParams::ec45_flat()).unwrap();
        a.set_state(MotorState {
            speed: 100.0,
            current: 1.0,
            ..MotorState::default()
        });
        let mut b = a.clone();
        for _ in 0..10 {
            a.step(&inputs, 1e-3);
            assert_eq!(a.last_step_kind(), StepKind::Linear);
        }
        b.step(&inputs, 1e-2);
        assert_eq!(b.last_step_kind(), StepKind::Linear);
        let (sa, sb) = (a.state(), b.state());
        assert!((sa.angle - sb.angle).abs() < 1e-12 * sa.angle.abs());
        assert!((sa.speed - sb.speed).abs() < 1e-12 * sa.speed.abs());
        assert!((sa.current - sb.current).abs() < 1e-12);
        assert!((sa.electrical_energy - sb.electrical_energy).abs() < 1e-12);
        assert!((sa.filtered_current_squared - sb.filtered_current_squared).abs() < 1e-14);
        // From rest the step crosses the friction zone: 1 ms and 10 ms steps then differ by
        // the friction-zone RK4's error only, far below anything physical.
        let mut a = Motor::new(MotorParams::ec45_flat()).unwrap();
        let mut b = a.clone();
        for _ in 0..10 {
            a.step(&inputs, 1e-3);
        }
        b.step(&inputs, 1e-2);
        let (sa, sb) = (a.state(), b.state());
        assert!(
            (sa.speed - sb.speed).abs() < 1e-6 * sa.speed.abs(),
            "{sa:?} {sb:?}"
        );
        assert!((sa.angle - sb.angle).abs() < 1e-6 * sa.angle.abs());
    }

    /// One step of `params` from `state`, exactly and with RK4 on a 1e-7 s step (whose
    /// error, ~1e-16 relative, makes it the analytic solution for this comparison).
    fn exact_and_fine(
        params: &MotorParams,
        state: MotorState,
        inputs: &MotorInputs,
        h: f64,
    ) -> (Motor, Motor) {
        let mut exact = Motor::new(params.clone()).unwrap();
        exact.set_state(state);
        let mut fine = Motor::new(MotorParams {
            internal_step: 1e-7,
            ..params.clone()
        })
        .unwrap();
        fine.set_state(state);
        exact.step(inputs, h);
        fine.step_rk4(inputs, h);
        (exact, fine)
    }

    fn assert_states_close(a: &MotorState, b: &MotorState, rel: f64, what: &str) {
        let pairs = [
            ("angle", a.angle, b.angle),
            ("speed", a.speed, b.speed),
            ("current", a.current, b.current),
            (
                "filtered_current_squared",
                a.filtered_current_squared,
                b.filtered_current_squared,
            ),
            (
                "electrical_energy",
                a.electrical_energy,
                b.electrical_energy,
            ),
            ("copper_loss", a.copper_loss, b.copper_loss),
            ("friction_loss", a.friction_loss, b.friction_loss),
            ("load_work", a.load_work, b.load_work),
        ];
        for (name, x, y) in pairs {
            assert!(
                (x - y).abs() <= rel * x.abs().max(y.abs()).max(1e-9),
                "{what}: {name} {x} vs {y}"
            );
        }
    }

    #[test]
    fn linear_steps_are_the_analytic_solution() {
        for preset in [MotorPreset::Ec45Flat, MotorPreset::Ec90Flat] {
            let mut p = MotorParams::preset(preset);
            p.viscous_friction = 1e-5; // exercise the viscous terms too
            let v_over_ke = p.supply_voltage / p.back_emf_constant;
            // Current loop, sliding forward and backward, with a load.
            for (w0, i0, cmd, load) in [
                (200.0, 1.0, 3.0, 0.05),
                (-150.0, -2.0, 1.5, -0.02),
                (60.0, 0.3, -0.5, 0.01),
            ] {
                let state = MotorState {
                    angle: 3.0,
                    speed: w0,
                    current: i0,
                    filtered_current_squared: 2.0,
                    ..MotorState::default()
                };
                let inputs = MotorInputs {
                    current_command: cmd,
                    load_torque: load,
                };
                let (a, b) = exact_and_fine(&p, state, &inputs, 1e-3);
                assert_eq!(a.last_step_kind(), StepKind::Linear, "{preset:?} {w0}");
                assert_states_close(a.state(), b.state(), 1e-10, "current loop");
            }
            // Supply-saturated near the free-run speed with a 30 A reference.
            let state = MotorState {
                speed: 0.97 * v_over_ke,
                current: 3.0,
                ..MotorState::default()
            };
            let inputs = MotorInputs {
                current_command: 30.0,
                load_torque: 0.0,
            };
            let (a, b) = exact_and_fine(&p, state, &inputs, 1e-3);
            assert_eq!(a.last_step_kind(), StepKind::Linear, "{preset:?} saturated");
            assert!(a.outputs(&inputs).terminal_voltage == p.supply_voltage);
            assert_states_close(a.state(), b.state(), 1e-10, "saturated");
        }
    }

    #[test]
    fn the_regime_rule_picks_the_integration() {
        let p = MotorParams::ec45_flat();
        let run = |state: MotorState, cmd: f64, load: f64, params: &MotorParams| {
            let mut m = Motor::new(params.clone()).unwrap();
            m.set_state(state);
            m.step(
                &MotorInputs {
                    current_command: cmd,
                    load_torque: load,
                },
                1e-3,
            );
            m.last_step_kind()
        };
        let at = |speed: f64, current: f64| MotorState {
            speed,
            current,
            ..MotorState::default()
        };
        // Sliding in the current loop: linear.
        assert_eq!(run(at(100.0, 1.0), 1.0, 0.03, &p), StepKind::Linear);
        // Near standstill: the friction is nonlinear.
        assert_eq!(run(at(0.5, 0.3), 0.3, 0.01, &p), StepKind::FrictionZone);
        // Sliding into the friction zone within the step (braking from 15 rad/s).
        assert_eq!(run(at(15.0, -3.0), -3.0, 0.0, &p), StepKind::FrictionZone);
        // The supply saturating part-way through the step: the demand is just below the
        // supply at the start and rises with the current.
        let lag_demand = |i: f64, i_ref: f64, w: f64| {
            p.terminal_resistance * i
                + p.terminal_inductance * (i_ref - i) / p.current_time_constant
                + p.back_emf_constant * w
        };
        let w = (p.supply_voltage - 0.05 - lag_demand(0.2, 3.0, 0.0)) / p.back_emf_constant;
        assert!(lag_demand(0.2, 3.0, w) < p.supply_voltage);
        let mut m = Motor::new(p.clone()).unwrap();
        m.set_state(at(w, 0.2));
        let inputs = MotorInputs {
            current_command: 3.0,
            load_torque: 0.0,
        };
        m.step(&inputs, 1e-3);
        assert_eq!(m.last_step_kind(), StepKind::Rk4);
        assert!(
            m.outputs(&inputs).current_limited,
            "saturated at the end of the step"
        );
        // Saturated at standstill (the stall test's rotor): the full RK4.
        let stall = MotorParams {
            drive_current_limit: 1000.0,
            extra_inertia: 1e9,
            ..p.clone()
        };
        assert_eq!(run(at(0.0, 30.0), 500.0, 0.0, &stall), StepKind::Rk4);
    }

    #[test]
    fn friction_zone_steps_away_from_standstill_stay_accurate() {
        // A step that stays beyond 1.5·ω_reg takes one friction-zone sub-step (the friction's
        // slope there is sech² ≤ 0.18 of its standstill value), a step near standstill three
        // (RK4 at λ_f·dt = 0.2): against the analytic solution (an RK4 on 1e-7 s) over 1 ms,
        // with the current approaching its reference and a load, the single sub-step is no
        // less accurate than the three at standstill, and both are far below the motion.
        let (mut near, mut away) = ([0.0f64; 3], [0.0f64; 3]);
        for w0 in [0.2, 0.8, -0.5, 2.0, 5.0, 12.0, -3.0] {
            for (i0, cmd, load) in [(0.3, 0.35, 0.01), (-0.2, 0.4, -0.012), (0.0, 0.0, 0.0)] {
                let state = MotorState {
                    speed: w0,
                    current: i0,
                    ..MotorState::default()
                };
                let inputs = MotorInputs {
                    current_command: cmd,
                    load_torque: load,
                };
                let (a, b) = exact_and_fine(&MotorParams::ec45_flat(), state, &inputs, 1e-3);
                assert_eq!(a.last_step_kind(), StepKind::FrictionZone, "{w0}");
                let (sa, sb) = (a.state(), b.state());
                let err = [
                    (sa.speed - sb.speed).abs(),
                    (sa.angle - sb.angle).abs(),
                    (sa.friction_loss - sb.friction_loss).abs(),
                ];
                let worst = if w0.abs() < 1.5 { &mut near } else { &mut away };
                for (m, e) in worst.iter_mut().zip(err) {
                    *m = m.max(e);
                }
            }
        }
        eprintln!(
            "friction-zone step error (speed rad/s, angle rad, friction loss J): near \
             standstill {}, beyond 1.5·ω_reg {}",
            sci3(&near),
            sci3(&away)
        );
        for (k, bound) in [5e-6, 5e-9, 1e-10].into_iter().enumerate() {
            assert!(near[k] < bound && away[k] < bound, "{near:?} {away:?}");
            assert!(away[k] <= near[k], "{near:?} {away:?}");
        }
    }

    fn sci3(v: &[f64; 3]) -> String {
        let parts: Vec<String> = v.iter().map(|x| format!("{x:.2e}")).collect();
        parts.join(" ")
    }

    /// Max |difference| of (angle, speed, current, electrical energy) from a reference RK4
    /// on a 1e-6 s step, over a sequence of inputs at 1 ms: for `step` and for `step_rk4`
    /// (the integration before the exact step).
    fn errors_against_fine_rk4(
        params: &MotorParams,
        inputs: impl Fn(usize) -> MotorInputs,
        n: usize,
    ) -> ([f64; 4], [f64; 4]) {
        let mut exact = Motor::new(params.clone()).unwrap();
        let mut old = exact.clone();
        let mut reference = Motor::new(MotorParams {
            internal_step: 1e-6,
            ..params.clone()
        })
        .unwrap();
        let diff = |a: &MotorState, b: &MotorState| {
            [
                a.angle - b.angle,
                a.speed - b.speed,
                a.current - b.current,
                a.electrical_energy - b.electrical_energy,
            ]
        };
        let (mut e_exact, mut e_old) = ([0.0f64; 4], [0.0f64; 4]);
        for k in 0..n {
            let u = inputs(k);
            exact.step(&u, 1e-3);
            old.step_rk4(&u, 1e-3);
            reference.step_rk4(&u, 1e-3);
            for (m, x) in e_exact
                .iter_mut()
                .zip(diff(exact.state(), reference.state()))
            {
                *m = m.max(x.abs());
            }
            for (m, x) in e_old.iter_mut().zip(diff(old.state(), reference.state())) {
                *m = m.max(x.abs());
            }
        }
        (e_exact, e_old)
    }

    /// Inputs per 1 ms step index.
    type InputProfile = Box<dyn Fn(usize) -> MotorInputs>;

    fn sci(v: &[f64; 4]) -> String {
        let parts: Vec<String> = v.iter().map(|x| format!("{x:.2e}")).collect();
        parts.join(" ")
    }

    #[test]
    fn exact_step_is_as_accurate_as_the_old_rk4() {
        use std::f64::consts::TAU;
        for preset in [MotorPreset::Ec45Flat, MotorPreset::Ec90Flat] {
            let p = MotorParams::preset(preset);
            // Sine current through zero speed against a varying load (the energy test's
            // profile), ±30 A square wave on the supply limit, a position-loop-like current
            // around the friction level.
            let cases: [(&str, InputProfile); 3] = [
                (
                    "sine",
                    Box::new(|k| {
                        let t = k as f64 * 1e-3;
                        MotorInputs {
                            current_command: 3.0 * (TAU * 0.7 * t).sin() + 1.0,
                            load_torque: 0.02 + 0.05 * (TAU * 0.3 * t).cos(),
                        }
                    }),
                ),
                (
                    "square",
                    Box::new(|k| MotorInputs {
                        current_command: if (k / 250) % 2 == 0 { 30.0 } else { -30.0 },
                        load_torque: 0.02,
                    }),
                ),
                (
                    "holding",
                    Box::new(|k| {
                        let s = (TAU * 2.0 * k as f64 * 1e-3).sin();
                        MotorInputs {
                            current_command: 0.6 * s,
                            load_torque: 0.018 * s - 0.004,
                        }
                    }),
                ),
            ];
            for (name, inputs) in cases {
                let (exact, old) = errors_against_fine_rk4(&p, inputs, 2000);
                eprintln!(
                    "{preset:?} {name}: max error (angle rad, speed rad/s, current A, energy J) \
                     exact {}, old RK4 {}",
                    sci(&exact),
                    sci(&old)
                );
                // As accurate as the old RK4 (whose supply-switching steps the exact step
                // still takes, and which dominate the error where the supply saturates), up
                // to a margin far below the motion (hundreds of rad and rad/s, tens of J).
                let margin = [2e-6, 2e-5, 1e-7, 1e-6];
                for (i, what) in ["angle", "speed", "current", "energy"].iter().enumerate() {
                    assert!(
                        exact[i] <= old[i] + margin[i],
                        "{preset:?} {name}: {what} error {} (old RK4 {})",
                        exact[i],
                        old[i]
                    );
                }
            }
        }
    }

    #[test]
    fn the_cache_follows_the_step_size() {
        // Alternating step sizes rebuild the cached coefficients each time; the result must
        // equal a motor that only ever saw each h once.
        let inputs = MotorInputs {
            current_command: 2.0,
            load_torque: 0.03,
        };
        let start = MotorState {
            speed: 300.0,
            current: 1.0,
            ..MotorState::default()
        };
        let mut alternating = Motor::new(MotorParams::ec45_flat()).unwrap();
        alternating.set_state(start);
        for h in [1e-3, 5e-4, 1e-3, 2e-3] {
            alternating.step(&inputs, h);
        }
        let mut fresh = Motor::new(MotorParams::ec45_flat()).unwrap();
        fresh.set_state(start);
        fresh.step(&inputs, 4.5e-3);
        let (a, b) = (alternating.state(), fresh.state());
        assert!(
            (a.speed - b.speed).abs() < 1e-11 * a.speed.abs(),
            "{a:?} {b:?}"
        );
        assert!((a.angle - b.angle).abs() < 1e-11 * a.angle.abs());
        // A serde round trip drops the cache and gives the same next step.
        let json = serde_json::to_string(&alternating).unwrap();
        let mut restored: Motor = serde_json::from_str(&json).unwrap();
        assert_eq!(restored, alternating);
        restored.step(&inputs, 1e-3);
        alternating.step(&inputs, 1e-3);
        assert_eq!(restored.state(), alternating.state());
    }

    #[test]
    fn validate_names_the_field() {
        let p = MotorParams {
            torque_constant: -1.0,
            ..MotorParams::default()
        };
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, "torque_constant");
        assert!(e.allowed.contains("> 0"));
        let p = MotorParams {
            internal_step: 0.0,
            ..MotorParams::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "internal_step");
    }

    #[test]
    fn params_round_trip_through_serde() {
        let p = MotorParams::ec90_flat();
        let json = serde_json::to_string(&p).unwrap();
        let back: MotorParams = serde_json::from_str(&json).unwrap();
        assert_eq!(p, back);
    }
}
