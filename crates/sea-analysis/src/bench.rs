//! The single-actuator bench of thesis §2.4.1 run directly with
//! [`sea_physics::Drivetrain`] (the same Gauss–Seidel exchange the SSD systems in
//! `systems/sea-*.ssd` get from the master), with **one** parameter set per component.
//!
//! ## The bench parameter set (everything not in the thesis is marked)
//!
//! * **Motor** — datasheet preset (Tables 2.1/2.3/2.4), plus
//!   * `extra_inertia` = harmonic-drive wave generator 0.054e-4 kg·m² (catalogue value
//!     quoted in `sea_physics::harmonic_drive`, *not in the thesis*) + the thesis's
//!     "fast axis inertia" (Tables 2.3/2.4: 1.48 kg·mm² EC45, 3.46 kg·mm² EC90).
//!   * friction: the no-load current I0 is measured at no-load speed; in these
//!     multi-pole flat motors it pays mostly speed-dependent (iron and bearing-drag)
//!     losses, so it is represented as **viscous** friction `b = k_t·I0/ω_0` instead of a
//!     Coulomb torque `k_t·I0` (*modelling choice, not in the thesis*; the thesis's
//!     Simscape motor has no mechanical friction at all). With the Coulomb reading the
//!     35 N·m case of Table 3.1 is self-locking (see `sea-physics/tests/drivetrain.rs`).
//! * **Harmonic drive** — CSD-17-2A-100 preset (Table 2.5), unchanged.
//! * **Spring** — Table 2.6 preset, quantised AksIM-2 sensing (18/20 bit), plus a Dahl
//!   hysteresis half-width per element ([`Actuator::hysteresis_torque`], *not in the
//!   thesis*: chosen so the regression RMSE on the wall chirp is of the order the thesis
//!   reports, 0.18–0.26 N·m, with the star wider than the spirals as in Fig. 3.11).
//!   The Dahl initial slope stays at the sea-physics default (= K); the hysteresis state
//!   is integrated in closed form by sea-physics, so no step size is needed for it.
//! * **Load** — Wall: rigid wall reached through a compliant fixture,
//!   [`FIXTURE_STIFFNESS`] (*not in the thesis*: series compliance of the harmonic
//!   drive's flexspline and the bench's bellows/torsiometer/bars, each of order
//!   5e3 N·m/rad, in series ≈ 2.5e3 N·m/rad; the same value for all three actuators).
//!   Finite load: 3 kg at 0.6 m on a Ø12 mm steel rod (§3.1.2, rod diameter assumed).

use crate::table::RunTable;
use sea_physics::{
    Drivetrain, DrivetrainParams, LoadParams, MotorParams,
    signals::{Chirp, ChirpSweep, Constant, RampedSteps, Stimulus},
};

/// Series stiffness between the spring's output flange and ground on the wall bench
/// \[N·m/rad\] (see the module docs; not in the thesis).
pub const FIXTURE_STIFFNESS: f64 = 2500.0;

/// Harmonic-drive wave-generator inertia \[kg·m²\] (sea-physics' catalogue value).
pub const WAVE_GENERATOR_INERTIA: f64 = 0.054e-4;

/// The three actuators of §2.4.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Actuator {
    /// EC45 flat + SPT1P (20-bit specular encoders).
    #[value(name = "ec45-spt1p")]
    Ec45Spt1p,
    /// EC90 flat + STA (18-bit parallel encoders).
    #[value(name = "ec90-sta")]
    Ec90Sta,
    /// EC90 flat + SPT2P (18-bit parallel encoders).
    #[value(name = "ec90-spt2p")]
    Ec90Spt2p,
}

impl Actuator {
    /// All three, in the thesis's order.
    pub const ALL: [Actuator; 3] = [Actuator::Ec45Spt1p, Actuator::Ec90Sta, Actuator::Ec90Spt2p];

    /// Name as in the thesis.
    pub fn name(self) -> &'static str {
        match self {
            Actuator::Ec45Spt1p => "EC45-SPT1P",
            Actuator::Ec90Sta => "EC90-STA",
            Actuator::Ec90Spt2p => "EC90-SPT2P",
        }
    }

    /// Measured resonance of Δθ/current on the wall \[Hz\] (§3.1.2, Fig. 3.6).
    pub fn thesis_resonance(self) -> f64 {
        match self {
            Actuator::Ec45Spt1p => 7.93,
            Actuator::Ec90Sta => 2.53,
            Actuator::Ec90Spt2p => 1.64,
        }
    }

    /// Regressed stiffness \[N·m/rad\] (Tables 3.2–3.4, sign dropped) and RMSE \[N·m\].
    pub fn thesis_regression(self) -> (f64, f64) {
        match self {
            Actuator::Ec45Spt1p => (961.47, 0.184),
            Actuator::Ec90Sta => (1072.6, 0.243),
            Actuator::Ec90Spt2p => (384.88, 0.262),
        }
    }

    /// The thesis's "fast axis inertia" (Tables 2.3/2.4) \[kg·m²\].
    pub fn fast_axis_inertia(self) -> f64 {
        match self {
            Actuator::Ec45Spt1p => 1.48e-6,
            Actuator::Ec90Sta | Actuator::Ec90Spt2p => 3.46e-6,
        }
    }

    /// Dahl hysteresis half-width of the compliant element \[N·m\] (not in the thesis,
    /// see the module docs). Ordered by pin count as the thesis's explanation of Fig. 3.11
    /// suggests (single-pin spiral < two-pin spiral < star).
    pub fn hysteresis_torque(self) -> f64 {
        match self {
            Actuator::Ec45Spt1p => 0.1,
            Actuator::Ec90Sta => 0.25,
            Actuator::Ec90Spt2p => 0.2,
        }
    }

    /// The bench parameter set with the given load.
    pub fn params(self, load: LoadParams) -> DrivetrainParams {
        let mut p = match self {
            Actuator::Ec45Spt1p => DrivetrainParams::ec45_spt1p(load),
            Actuator::Ec90Sta => DrivetrainParams::ec90_sta(load),
            Actuator::Ec90Spt2p => DrivetrainParams::ec90_spt2p(load),
        };
        p.motor.extra_inertia = WAVE_GENERATOR_INERTIA + self.fast_axis_inertia();
        p.motor.viscous_friction = viscous_friction(&p.motor);
        p.motor.coulomb_friction_torque = 0.0;
        p.spring.hysteresis_torque = self.hysteresis_torque();
        p
    }
}

/// `k_t·I0/ω_0`: the no-load current's torque as a viscous loss at the no-load speed.
pub fn viscous_friction(m: &sea_physics::MotorParams) -> f64 {
    m.torque_constant * m.no_load_current / m.datasheet_no_load_speed
}

/// The wall of the bench (compliant fixture, [`FIXTURE_STIFFNESS`]).
pub fn bench_wall() -> LoadParams {
    LoadParams::compliant_wall(FIXTURE_STIFFNESS)
}

/// The bench's chirp (§3.1.2): logarithmic, bidirectional, up to 20 Hz. Amplitude 1.5 A
/// and f0 = 0.1 Hz are not in the thesis (assumed). 1.5 A is below both motors' nominal
/// current and gives a torque spread (σ_τ ≈ 4.5 N·m on the EC45) of the order the thesis's
/// R² and RMSE imply (σ_τ = RMSE/√(1 − R²) ≈ 4–6 N·m). `duration` 120 s gives the
/// 120 000 samples of Tables 3.2–3.4 at 1 kHz.
pub fn bench_chirp(duration: f64) -> Chirp {
    Chirp {
        amplitude: 1.5,
        offset: 0.0,
        f0: 0.1,
        f1: 20.0,
        duration,
        sweep: ChirpSweep::Logarithmic,
        bidirectional: true,
        initial_phase: 0.0,
    }
}

/// The finite-load ramp (§3.1.2: −4 A → 4 A, "a smoothed variable step", run on the
/// EC45 FSJ45 joints, Tables 3.5–3.8). Levels and times, and the slope 2 A/s, are not in
/// the thesis (assumed): 44 s like the 44 001 samples of those tables. The EC90 actuators
/// get the same *torque* ramp (currents × k_t,EC45/k_t,EC90 = ±2.29 A): ±4 A on an EC90
/// would give 28 N·m at the output, more than the rod's m·g·l = 19.2 N·m, and the 3 kg
/// rod would spin over the top instead of being held.
pub fn bench_ramp(actuator: Actuator) -> RampedSteps {
    let scale = MotorParams::ec45_flat().torque_constant
        / actuator.params(LoadParams::wall()).motor.torque_constant;
    RampedSteps {
        initial: 0.0,
        steps: [
            [2.0, -4.0],
            [12.0, 4.0],
            [22.0, -4.0],
            [32.0, 4.0],
            [40.0, 0.0],
        ]
        .iter()
        .map(|[t, i]| [*t, i * scale])
        .collect(),
        slope: 2.0 * scale,
    }
}

/// Current for Table 3.1's 0.25 N·m motor torque.
pub fn table_3_1_current(p: &DrivetrainParams) -> f64 {
    0.25 / p.motor.torque_constant
}

/// Column names of [`simulate`], named like the SSD systems' `component.variable`.
pub const COLUMNS: [&str; 16] = [
    "time",
    "source.y",
    "source.frequency",
    "motor.current",
    "motor.angle",
    "motor.speed",
    "gear.output_angle",
    "gear.output_speed",
    "spring.torque",
    "spring.deflection",
    "spring.sensed_deflection",
    "spring.sensed_torque",
    "load.angle",
    "load.speed",
    "load.acceleration",
    "load.reaction_torque",
];

/// Runs the chain with a stimulus from 0 to `stop` at communication step `h`, recording
/// every `record_every` steps (and the initial point).
pub fn simulate(
    params: DrivetrainParams,
    stimulus: &Stimulus,
    stop: f64,
    h: f64,
    record_every: usize,
) -> anyhow::Result<RunTable> {
    let mut d = Drivetrain::new(params).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut table = RunTable::with_columns(&COLUMNS);
    let steps = (stop / h).round() as usize;
    let record_every = record_every.max(1);
    let mut command = stimulus.value(0.0);
    let record = |d: &Drivetrain, command: f64, t: f64, table: &mut RunTable| {
        let o = d.outputs();
        table.push_row(&[
            t,
            command,
            stimulus.instantaneous_frequency(t).unwrap_or(0.0),
            o.motor.current,
            o.motor.angle,
            o.motor.speed,
            o.gear.output_angle,
            o.gear.output_speed,
            // Re-evaluated with the new load state, like the Spring FMU's output at the
            // communication point (the exchanged torque lags the load by one step, which
            // would draw a false loop of K·ω_load·h against the sensed deflection).
            o.spring.torque,
            o.spring.deflection,
            o.spring.sensed_deflection,
            o.spring.sensed_torque,
            o.load.angle,
            o.load.speed,
            o.load.acceleration,
            o.load.reaction_torque,
        ]);
    };
    record(&d, command, 0.0, &mut table);
    for k in 0..steps {
        let t = k as f64 * h;
        command = stimulus.value(t);
        d.step(command, h);
        if (k + 1) % record_every == 0 {
            record(&d, stimulus.value(t + h), t + h, &mut table);
        }
    }
    Ok(table)
}

/// A wall chirp run of one actuator at 1 ms.
pub fn wall_chirp(actuator: Actuator, duration: f64) -> anyhow::Result<RunTable> {
    simulate(
        actuator.params(bench_wall()),
        &Stimulus::Chirp(bench_chirp(duration)),
        duration,
        1e-3,
        1,
    )
}

/// A finite-load ramp run of one actuator at 1 ms.
pub fn pendulum_ramp(actuator: Actuator) -> anyhow::Result<RunTable> {
    let ramp = bench_ramp(actuator);
    simulate(
        actuator.params(LoadParams::bench_pendulum()),
        &Stimulus::RampedSteps(ramp),
        44.0,
        1e-3,
        1,
    )
}

/// Table 3.1 load cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LoadCase {
    /// Free run (0 N·m).
    #[value(name = "free-run")]
    FreeRun,
    /// No movement (25 N·m).
    #[value(name = "no-movement")]
    NoMovement,
    /// Motor drags load (15 N·m).
    #[value(name = "motor-drags-load")]
    MotorDragsLoad,
    /// Load drags motor (35 N·m).
    #[value(name = "load-drags-motor")]
    LoadDragsMotor,
}

impl LoadCase {
    /// All four, in Table 3.1's order.
    pub const ALL: [LoadCase; 4] = [
        LoadCase::FreeRun,
        LoadCase::NoMovement,
        LoadCase::MotorDragsLoad,
        LoadCase::LoadDragsMotor,
    ];

    /// Resistive torque at the output \[N·m\] (Table 3.1).
    pub fn load_torque(self) -> f64 {
        match self {
            LoadCase::FreeRun => 0.0,
            LoadCase::NoMovement => 25.0,
            LoadCase::MotorDragsLoad => 15.0,
            LoadCase::LoadDragsMotor => 35.0,
        }
    }

    /// Name as in Table 3.1.
    pub fn name(self) -> &'static str {
        match self {
            LoadCase::FreeRun => "free run",
            LoadCase::NoMovement => "no movement",
            LoadCase::MotorDragsLoad => "motor drags load",
            LoadCase::LoadDragsMotor => "load drags motor",
        }
    }

    /// The load: free (only the attached parts) or a constant resistive torque.
    pub fn load(self) -> LoadParams {
        match self {
            LoadCase::FreeRun => LoadParams::free(),
            c => LoadParams::constant_torque(c.load_torque()),
        }
    }
}

/// One Table 3.1 run (EC90-STA unless told; 0.25 N·m at the motor shaft from t = 0).
pub fn load_case(actuator: Actuator, case: LoadCase, stop: f64) -> anyhow::Result<RunTable> {
    let p = actuator.params(case.load());
    let current = table_3_1_current(&p);
    simulate(
        p,
        &Stimulus::Constant(Constant { value: current }),
        stop,
        1e-3,
        1,
    )
}
