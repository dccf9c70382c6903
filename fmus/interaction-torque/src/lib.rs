//! InteractionTorque FMU: the patient's push-and-release on each joint, from
//! `exo_control::PushRelease`.
//!
//! # Interface
//!
//! | variable | causality | unit | meaning |
//! |---|---|---|---|
//! | `interaction_torque_1..3` | output | N·m | → `ArmDynamics.interaction_torque_i` (positive forward) |
//! | `impulse_1..3` | output | N·m·s | ∫τ dt of each push (× gain) |
//!
//! Parameters per joint: `push_start_i` \[s\], `push_duration_i` \[s\], `push_torque_i` [N·m],
//! `push_ramp_i` \[s\]; tunable `gain` [-] (default 1). Defaults: 5 N·m, 1 s, 0.2 s ramps, at
//! 2 s / 4.5 s / 7 s on joints 1 / 2 / 3.

use exo_control::PushRelease;
use fmu_export::{Context, FmuModel, ModelError, ParamError, StepResult, Variable};
use serde::{Deserialize, Serialize};

/// Value references (per joint: base + joint index 0..2).
pub mod vr {
    pub const INTERACTION_TORQUE: u32 = 1;
    pub const IMPULSE: u32 = 4;
    pub const GAIN: u32 = 100;
    pub const PUSH_START: u32 = 110;
    pub const PUSH_DURATION: u32 = 113;
    pub const PUSH_TORQUE: u32 = 116;
    pub const PUSH_RAMP: u32 = 119;
}

#[derive(Clone, Serialize, Deserialize)]
pub struct InteractionTorqueFmu {
    pushes: [PushRelease; 3],
    gain: f64,
    time: f64,
}

impl InteractionTorqueFmu {
    fn torque(&self, i: usize) -> f64 {
        self.gain * self.pushes[i].torque_at(self.time)
    }
}

macro_rules! joint_vars {
    ($v:ident, $i:literal, $n:literal) => {
        $v.extend([
            Variable::float64(
                concat!("interaction_torque_", $n),
                vr::INTERACTION_TORQUE + $i,
                |m: &InteractionTorqueFmu| m.torque($i),
            )
            .output()
            .unit("N.m")
            .describe(concat!(
                "Patient's torque on joint ",
                $n,
                ", positive forward"
            )),
            Variable::float64(
                concat!("impulse_", $n),
                vr::IMPULSE + $i,
                |m: &InteractionTorqueFmu| m.gain * m.pushes[$i].impulse(),
            )
            .output()
            .unit("N.m.s")
            .describe(concat!("Impulse of the push on joint ", $n, " [N.m.s]")),
            Variable::float64(
                concat!("push_start_", $n),
                vr::PUSH_START + $i,
                |m: &InteractionTorqueFmu| m.pushes[$i].start,
            )
            .set_f64(|m, x| m.pushes[$i].start = x)
            .parameter()
            .unit("s")
            .describe(concat!("Start of the push on joint ", $n)),
            Variable::float64(
                concat!("push_duration_", $n),
                vr::PUSH_DURATION + $i,
                |m: &InteractionTorqueFmu| m.pushes[$i].duration,
            )
            .set_f64(|m, x| m.pushes[$i].duration = x)
            .parameter()
            .unit("s")
            .min(0.0)
            .describe(concat!(
                "Push on joint ",
                $n,
                " from start of rise to end of release"
            )),
            Variable::float64(
                concat!("push_torque_", $n),
                vr::PUSH_TORQUE + $i,
                |m: &InteractionTorqueFmu| m.pushes[$i].torque,
            )
            .set_f64(|m, x| m.pushes[$i].torque = x)
            .parameter()
            .unit("N.m")
            .describe(concat!("Plateau torque of the push on joint ", $n)),
            Variable::float64(
                concat!("push_ramp_", $n),
                vr::PUSH_RAMP + $i,
                |m: &InteractionTorqueFmu| m.pushes[$i].ramp,
            )
            .set_f64(|m, x| m.pushes[$i].ramp = x)
            .parameter()
            .unit("s")
            .min(0.0)
            .describe(concat!("Rise and release time of the push on joint ", $n)),
        ]);
    };
}

static VARIABLES: std::sync::LazyLock<Vec<Variable<InteractionTorqueFmu>>> =
    std::sync::LazyLock::new(|| {
        let mut v = Vec::new();
        joint_vars!(v, 0, 1);
        joint_vars!(v, 1, 2);
        joint_vars!(v, 2, 3);
        v.push(
            Variable::float64("gain", vr::GAIN, |m: &InteractionTorqueFmu| m.gain)
                .set_f64(|m, x| m.gain = x)
                .tunable()
                .describe("Scale of every torque (0: no patient)"),
        );
        v
    });

const PUSH_NAMES: [&str; 3] = ["push_duration_1", "push_duration_2", "push_duration_3"];

impl FmuModel for InteractionTorqueFmu {
    const MODEL_IDENTIFIER: &'static str = "InteractionTorque";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-InteractionTorque-0.1.0-1}";
    const DESCRIPTION: &'static str =
        "The patient's push-and-release torque on each joint (raised-cosine rise and release)";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");
    const DEFAULT_EXPERIMENT: fmu_export::DefaultExperiment = fmu_export::DefaultExperiment {
        start_time: 0.0,
        stop_time: 10.0,
        step_size: 1e-3,
    };

    fn new() -> Self {
        let push = |start| PushRelease {
            start,
            duration: 1.0,
            torque: 5.0,
            ramp: 0.2,
        };
        InteractionTorqueFmu {
            pushes: [push(2.0), push(4.5), push(7.0)],
            gain: 1.0,
            time: 0.0,
        }
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        for (i, p) in self.pushes.iter().enumerate() {
            p.validate().map_err(|allowed| ParamError {
                name: PUSH_NAMES[i],
                value: p.duration,
                allowed,
            })?;
        }
        Ok(())
    }

    fn do_step(&mut self, _ctx: &mut Context, t: f64, h: f64) -> Result<StepResult, ModelError> {
        self.time = t + h;
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(InteractionTorqueFmu);
fmu_export::model_description_tests!(InteractionTorqueFmu);
