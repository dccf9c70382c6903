//! Drive FMU: the EPOS4 in Cyclic Synchronous Position mode, from `exo_control::epos4`.
//!
//! # Interface (all joint-side SI; increments only where named)
//!
//! | variable | causality | unit | meaning |
//! |---|---|---|---|
//! | `target_position` | input | rad | position target (used when `target_source` = position) |
//! | `target_increments` | input (Int32) | incr | target from the lower stop (when `target_source` = increments) |
//! | `motor_angle`, `motor_speed` | input | rad, rad/s | from `Motor.angle` / `Motor.speed` |
//! | `enable` | input (Boolean) | — | false: no current, integrators cleared (default true) |
//! | `fault_reset` | input (Boolean) | — | a rising edge clears the latched fault if the error is back inside the window |
//! | `current_command` | output | A | to `Motor.current_command` (feedthrough of the four inputs) |
//! | `position_actual` | output | rad | motor angle / ratio, quantised to the encoder |
//! | `position_actual_increments` | output (Int32) | incr | the same from the lower stop |
//! | `following_error` | output | rad | limited target − position actual |
//! | `velocity_demand` | output | rad/s | output of the position loop |
//! | `limited_target` | output | rad | target after the software limits (the stops) |
//! | `fault` | output (Boolean) | — | latched following-error fault |
//! | `current_limited`, `target_limited` | output (Boolean) | — | saturation flags |
//!
//! Parameters: `motor` (EC45flat / EC90flat: increments and default gains), `joint`
//! (the stops of a thesis joint, Table 2.14 / 2.12, or `custom` = `lower_stop`/`upper_stop`),
//! `target_source`, `structure` (cascaded / pid), and the overridable gains
//! `position_kp` [1/s], `position_ki` [1/s²], `position_kd` [A·s/rad], `velocity_kp` [A·s/rad],
//! `velocity_ki` [A/rad], `velocity_feedforward` [-], `acceleration_feedforward` [A·s²/rad],
//! `current_limit` \[A\], `following_error_window` \[rad\], `increments_per_revolution`,
//! `gear_ratio`, plus `lower_stop`, `upper_stop` \[rad\].

use exo_control::{DriveMotor, Epos4, Epos4Inputs, Epos4Outputs, Epos4Params, Structure};
use fmu_export::{Context, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable};
use serde::{Deserialize, Serialize};

/// Value references.
pub mod vr {
    pub const TARGET_POSITION: u32 = 1;
    pub const TARGET_INCREMENTS: u32 = 2;
    pub const MOTOR_ANGLE: u32 = 3;
    pub const MOTOR_SPEED: u32 = 4;
    pub const ENABLE: u32 = 5;
    pub const FAULT_RESET: u32 = 6;
    pub const CURRENT_COMMAND: u32 = 10;
    pub const POSITION_ACTUAL: u32 = 11;
    pub const POSITION_ACTUAL_INCREMENTS: u32 = 12;
    pub const FOLLOWING_ERROR: u32 = 13;
    pub const VELOCITY_DEMAND: u32 = 14;
    pub const LIMITED_TARGET: u32 = 15;
    pub const FAULT: u32 = 16;
    pub const CURRENT_LIMITED: u32 = 17;
    pub const TARGET_LIMITED: u32 = 18;
    pub const MOTOR: u32 = 100;
    pub const JOINT: u32 = 101;
    pub const TARGET_SOURCE: u32 = 102;
    pub const STRUCTURE: u32 = 103;
    pub const LOWER_STOP: u32 = 104;
    pub const UPPER_STOP: u32 = 105;
}

pub static DRIVE_MOTOR: EnumType = EnumType {
    name: "DriveMotor",
    description: "Motor behind the drive: increments per revolution and default gains",
    items: &[
        (
            "EC45flat",
            1,
            "EC 45 flat + CSD-17-2A-100: 819200 increments/rev",
        ),
        (
            "EC90flat",
            2,
            "EC 90 flat + CSD-17-2A-100: 2560000 increments/rev",
        ),
    ],
};

pub static JOINT: EnumType = EnumType {
    name: "DriveJoint",
    description: "Mechanical stops of the joint (zero of the increments = lower stop)",
    items: &[
        ("custom", 1, "lower_stop / upper_stop as set"),
        (
            "spherical_1",
            2,
            "3-dof joint 1: -64 .. 46 deg (Table 2.14)",
        ),
        ("spherical_2", 3, "3-dof joint 2: 3 .. 173 deg (Table 2.14)"),
        (
            "spherical_3",
            4,
            "3-dof joint 3: -50 .. 130 deg (Table 2.14)",
        ),
        (
            "bench_1",
            5,
            "2-dof test bench joint 1: -15 .. 15 deg (Table 2.12)",
        ),
        (
            "bench_2",
            6,
            "2-dof test bench joint 2: -30 .. 5 deg (Table 2.12)",
        ),
    ],
};

pub static TARGET_SOURCE: EnumType = EnumType {
    name: "TargetSource",
    description: "Which target input the drive follows",
    items: &[
        ("position", 1, "target_position [rad]"),
        ("increments", 2, "target_increments from the lower stop"),
    ],
};

pub static STRUCTURE: EnumType = EnumType {
    name: "ControllerStructure",
    description: "EPOS4 position controller structure",
    items: &[
        ("cascaded", 1, "position PI + velocity PI with feed-forward"),
        ("pid", 2, "single position PID producing the current"),
    ],
};

/// `DriveMotor` enumeration values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
enum MotorItem {
    Ec45 = 1,
    Ec90 = 2,
}

impl MotorItem {
    fn from_i32(v: i32) -> Option<Self> {
        match v {
            1 => Some(Self::Ec45),
            2 => Some(Self::Ec90),
            _ => None,
        }
    }
    fn motor(self) -> DriveMotor {
        match self {
            Self::Ec45 => DriveMotor::Ec45,
            Self::Ec90 => DriveMotor::Ec90,
        }
    }
}

/// `DriveJoint` enumeration values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
enum JointItem {
    Custom = 1,
    Spherical1 = 2,
    Spherical2 = 3,
    Spherical3 = 4,
    Bench1 = 5,
    Bench2 = 6,
}

impl JointItem {
    fn from_i32(v: i32) -> Option<Self> {
        Some(match v {
            1 => Self::Custom,
            2 => Self::Spherical1,
            3 => Self::Spherical2,
            4 => Self::Spherical3,
            5 => Self::Bench1,
            6 => Self::Bench2,
            _ => return None,
        })
    }
    /// Stops in degrees (`None` for custom).
    fn stops_deg(self) -> Option<(f64, f64)> {
        match self {
            Self::Custom => None,
            Self::Spherical1 => Some((-64.0, 46.0)),
            Self::Spherical2 => Some((3.0, 173.0)),
            Self::Spherical3 => Some((-50.0, 130.0)),
            Self::Bench1 => Some((-15.0, 15.0)),
            Self::Bench2 => Some((-30.0, 5.0)),
        }
    }
}

fmu_export::overridable_parameters! {
    model: DriveFmu, params: Epos4Params;
    0 => position_kp, 110, "", "Position P gain [1/s] (cascaded) or PID Kp [A/rad]; default 6 (both motors)";
    1 => position_ki, 111, "", "Position I gain [1/s2] (cascaded) or PID Ki [A/(rad.s)]; default 0";
    2 => position_kd, 112, "A.s/rad", "PID derivative gain [A.s/rad] (structure = pid only); default 0";
    3 => velocity_kp, 113, "A.s/rad", "Velocity P gain [A.s/rad] (joint side); default EC45 32, EC90 64";
    4 => velocity_ki, 114, "A/rad", "Velocity I gain [A/rad] (joint side); default EC45 192, EC90 384";
    5 => velocity_feedforward, 115, "", "Velocity feed-forward factor (1 = target rate)";
    6 => acceleration_feedforward, 116, "A.s2/rad", "Acceleration feed-forward [A.s2/rad]; default 0";
    7 => current_limit, 117, "A", "Output current limit; default twice the motor's nominal current (EC45 8 A, EC90 12 A)";
    8 => following_error_window, 118, "rad", "Following error window (EPOS4 0x6065); default 5 deg";
    9 => increments_per_revolution, 119, "", "Output-side increments per revolution (EC45 819200, EC90 2560000)";
    10 => gear_ratio, 120, "", "Motor turns per joint turn (CSD-17-2A-100: 100)";
}

#[derive(Clone, Serialize, Deserialize)]
pub struct DriveFmu {
    motor: i32,
    joint: i32,
    target_source: i32,
    structure: i32,
    overrides: Vec<Option<f64>>,
    lower_stop: Option<f64>,
    upper_stop: Option<f64>,
    params: Epos4Params,
    target_position: f64,
    target_increments: i32,
    motor_angle: f64,
    motor_speed: f64,
    enable: bool,
    fault_reset: bool,
    previous_reset: bool,
    drive: Epos4,
    out: Epos4Outputs,
    fault_reported: bool,
}

impl DriveFmu {
    fn stops(&self) -> (f64, f64) {
        let preset = JointItem::from_i32(self.joint)
            .and_then(JointItem::stops_deg)
            .unwrap_or((-180.0, 180.0));
        (
            self.lower_stop.unwrap_or(preset.0.to_radians()),
            self.upper_stop.unwrap_or(preset.1.to_radians()),
        )
    }

    fn resolve(&mut self) {
        let motor = MotorItem::from_i32(self.motor).unwrap_or(MotorItem::Ec45);
        let mut p = Epos4Params::for_motor(motor.motor());
        p.structure = if self.structure == 2 {
            Structure::Pid
        } else {
            Structure::Cascaded
        };
        fmu_export::apply_overrides(&mut p, OVERRIDABLE_FIELDS, &self.overrides);
        let (lo, hi) = self.stops();
        self.params = p.with_stops(lo, hi);
        if let Ok(d) = Epos4::new(self.params.clone()) {
            self.drive = d;
        }
    }

    fn set_override(&mut self, index: usize, value: f64) {
        self.overrides[index] = Some(value);
        self.resolve();
    }

    fn inputs(&self) -> Epos4Inputs {
        let target = if self.target_source == 2 {
            self.drive
                .increments_to_rad(f64::from(self.target_increments))
        } else {
            self.target_position
        };
        Epos4Inputs {
            target,
            motor_angle: self.motor_angle,
            motor_speed: self.motor_speed,
        }
    }
}

fn param_error(e: exo_control::ParamError) -> ParamError {
    let name = DriveFmu::variables()
        .iter()
        .find(|v| v.name == e.name)
        .map_or("parameter", |v| v.name);
    ParamError {
        name,
        value: e.value,
        allowed: format!("{} {}", e.name, e.allowed),
    }
}

const ALL_INPUTS: &[u32] = &[
    vr::TARGET_POSITION,
    vr::TARGET_INCREMENTS,
    vr::MOTOR_ANGLE,
    vr::MOTOR_SPEED,
    vr::ENABLE,
];

static VARIABLES: std::sync::LazyLock<Vec<Variable<DriveFmu>>> = std::sync::LazyLock::new(|| {
    let mut v = vec![
        Variable::float64("target_position", vr::TARGET_POSITION, |m: &DriveFmu| m.target_position)
            .set_f64(|m, x| m.target_position = x)
            .input()
            .unit("rad")
            .describe("Position target, joint side (target_source = position)"),
        Variable::int32("target_increments", vr::TARGET_INCREMENTS, |m: &DriveFmu| m.target_increments)
            .set_i32(|m, x| m.target_increments = x)
            .input()
            .discrete()
            .describe("Position target in increments from the lower stop (target_source = increments)"),
        Variable::float64("motor_angle", vr::MOTOR_ANGLE, |m: &DriveFmu| m.motor_angle)
            .set_f64(|m, x| m.motor_angle = x)
            .input()
            .unit("rad")
            .describe("Motor shaft angle (Motor.angle)"),
        Variable::float64("motor_speed", vr::MOTOR_SPEED, |m: &DriveFmu| m.motor_speed)
            .set_f64(|m, x| m.motor_speed = x)
            .input()
            .unit("rad/s")
            .describe("Motor shaft speed (Motor.speed)"),
        Variable::boolean("enable", vr::ENABLE, |m: &DriveFmu| m.enable)
            .set_bool(|m, x| m.enable = x)
            .input()
            .discrete()
            .describe("Operation enabled; false: zero current and cleared integrators"),
        Variable::boolean("fault_reset", vr::FAULT_RESET, |m: &DriveFmu| m.fault_reset)
            .set_bool(|m, x| m.fault_reset = x)
            .input()
            .discrete()
            .describe("Rising edge: clear the latched fault if the following error is inside the window"),
        Variable::float64("current_command", vr::CURRENT_COMMAND, |m: &DriveFmu| m.out.current_command)
            .output()
            .unit("A")
            .depends_on(ALL_INPUTS)
            .describe("Current command to the motor (0 while faulted or disabled)"),
        Variable::float64("position_actual", vr::POSITION_ACTUAL, |m: &DriveFmu| m.out.position_actual)
            .output()
            .unit("rad")
            .depends_on(&[vr::MOTOR_ANGLE])
            .describe("Position actual value, joint side (motor encoder / ratio)"),
        Variable::int32("position_actual_increments", vr::POSITION_ACTUAL_INCREMENTS, |m: &DriveFmu| {
            m.out.position_actual_increments.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32
        })
        .output()
        .discrete()
        .depends_on(&[vr::MOTOR_ANGLE])
        .describe("Position actual value in increments from the lower stop"),
        Variable::float64("following_error", vr::FOLLOWING_ERROR, |m: &DriveFmu| m.out.following_error)
            .output()
            .unit("rad")
            .depends_on(&[vr::TARGET_POSITION, vr::TARGET_INCREMENTS, vr::MOTOR_ANGLE])
            .describe("Limited target minus position actual"),
        Variable::float64("velocity_demand", vr::VELOCITY_DEMAND, |m: &DriveFmu| m.out.velocity_demand)
            .output()
            .unit("rad/s")
            .depends_on(&[vr::TARGET_POSITION, vr::TARGET_INCREMENTS, vr::MOTOR_ANGLE])
            .describe("Velocity demand of the position loop, joint side"),
        Variable::float64("limited_target", vr::LIMITED_TARGET, |m: &DriveFmu| m.out.limited_target)
            .output()
            .unit("rad")
            .depends_on(&[vr::TARGET_POSITION, vr::TARGET_INCREMENTS])
            .describe("Target after saturation into the stops"),
        Variable::boolean("fault", vr::FAULT, |m: &DriveFmu| m.out.fault)
            .output()
            .discrete()
            .describe("Latched following-error fault"),
        Variable::boolean("current_limited", vr::CURRENT_LIMITED, |m: &DriveFmu| m.out.current_limited)
            .output()
            .discrete()
            .depends_on(ALL_INPUTS)
            .describe("The current command is at current_limit"),
        Variable::boolean("target_limited", vr::TARGET_LIMITED, |m: &DriveFmu| m.out.target_limited)
            .output()
            .discrete()
            .depends_on(&[vr::TARGET_POSITION, vr::TARGET_INCREMENTS])
            .describe("The target was outside the stops and was saturated"),
        Variable::enumeration("motor", vr::MOTOR, &DRIVE_MOTOR, |m: &DriveFmu| m.motor)
            .set_i32(|m, v| {
                m.motor = v;
                m.resolve();
            })
            .parameter()
            .describe("Motor: increments per revolution and default gains"),
        Variable::enumeration("joint", vr::JOINT, &JOINT, |m: &DriveFmu| m.joint)
            .set_i32(|m, v| {
                m.joint = v;
                m.resolve();
            })
            .parameter()
            .describe("Joint whose stops set the zero and the software limits"),
        Variable::enumeration("target_source", vr::TARGET_SOURCE, &TARGET_SOURCE, |m: &DriveFmu| m.target_source)
            .set_i32(|m, v| m.target_source = v)
            .parameter()
            .describe("Follow target_position (rad) or target_increments"),
        Variable::enumeration("structure", vr::STRUCTURE, &STRUCTURE, |m: &DriveFmu| m.structure)
            .set_i32(|m, v| {
                m.structure = v;
                m.resolve();
            })
            .parameter()
            .describe("Position controller structure"),
        Variable::float64("lower_stop", vr::LOWER_STOP, |m: &DriveFmu| m.stops().0)
            .set_f64(|m, v| {
                m.lower_stop = Some(v);
                m.resolve();
            })
            .parameter()
            .unit("rad")
            .describe("Lower mechanical stop: increment zero and lower software limit (default: the joint's)"),
        Variable::float64("upper_stop", vr::UPPER_STOP, |m: &DriveFmu| m.stops().1)
            .set_f64(|m, v| {
                m.upper_stop = Some(v);
                m.resolve();
            })
            .parameter()
            .unit("rad")
            .describe("Upper mechanical stop: upper software limit (default: the joint's)"),
    ];
    v.extend_from_slice(OVERRIDABLE_VARIABLES);
    v
});

impl FmuModel for DriveFmu {
    const MODEL_IDENTIFIER: &'static str = "Drive";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-Drive-0.1.0-1}";
    const DESCRIPTION: &'static str = "Maxon EPOS4 in Cyclic Synchronous Position mode: cascaded position/velocity loop, current limit, latched following-error fault";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");

    fn new() -> Self {
        let mut m = DriveFmu {
            motor: MotorItem::Ec45 as i32,
            joint: JointItem::Spherical1 as i32,
            target_source: 1,
            structure: 1,
            overrides: vec![None; OVERRIDABLE_FIELDS.len()],
            lower_stop: None,
            upper_stop: None,
            params: Epos4Params::default(),
            target_position: 0.0,
            target_increments: 0,
            motor_angle: 0.0,
            motor_speed: 0.0,
            enable: true,
            fault_reset: false,
            previous_reset: false,
            drive: Epos4::new(Epos4Params::default()).expect("default drive parameters are valid"),
            out: Epos4Outputs::default(),
            fault_reported: false,
        };
        m.resolve();
        m
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        if MotorItem::from_i32(self.motor).is_none() {
            return Err(ParamError {
                name: "motor",
                value: f64::from(self.motor),
                allowed: "motor must be 1 (EC45flat) or 2 (EC90flat)".into(),
            });
        }
        if JointItem::from_i32(self.joint).is_none() {
            return Err(ParamError {
                name: "joint",
                value: f64::from(self.joint),
                allowed: "joint must be one of the DriveJoint items 1..6".into(),
            });
        }
        let (lo, hi) = self.stops();
        if lo.is_nan() || hi.is_nan() || lo >= hi {
            return Err(ParamError {
                name: "upper_stop",
                value: hi,
                allowed: format!("upper_stop must be above lower_stop = {lo}"),
            });
        }
        self.params.validate().map_err(param_error)
    }

    fn initialize(&mut self, _ctx: &mut Context) -> Result<(), ModelError> {
        self.drive = Epos4::new(self.params.clone()).map_err(param_error)?;
        Ok(())
    }

    fn update_outputs(&mut self) {
        let mut out = self.drive.outputs(&self.inputs());
        if !self.enable {
            out.current_command = 0.0;
            out.current_limited = false;
        }
        self.out = out;
    }

    fn do_step(&mut self, ctx: &mut Context, _t: f64, h: f64) -> Result<StepResult, ModelError> {
        let inputs = self.inputs();
        if self.fault_reset && !self.previous_reset {
            if self.drive.reset_fault(&inputs) {
                if self.fault_reported {
                    ctx.event("fault reset: following error back inside the window");
                }
                self.fault_reported = false;
            } else {
                ctx.warn("fault reset refused: the following error is still outside the window");
            }
        }
        self.previous_reset = self.fault_reset;
        if self.enable {
            self.drive.step(&inputs, h);
        } else {
            self.drive.clear_integrators();
        }
        if self.drive.state().fault && !self.fault_reported {
            self.fault_reported = true;
            let e = self.drive.outputs(&inputs).following_error;
            ctx.warn(format!(
                "following error {:.4} rad exceeds the window {:.4} rad: fault latched, current disabled until fault_reset",
                e, self.params.following_error_window
            ));
        }
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(DriveFmu);
fmu_export::model_description_tests!(DriveFmu);
