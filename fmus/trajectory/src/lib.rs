//! Trajectory FMU: plays a joint or pose path from a CSV, from `exo_control::trajectory`.
//!
//! # Interface
//!
//! | variable | causality | unit | meaning |
//! |---|---|---|---|
//! | `q1`, `q2`, `q3` | output | rad | joint angles (→ Admittance.theta_ik_i or Drive.target_position) |
//! | `x`, `y`, `z` | output | m | end-effector position (→ AnfisIK) |
//! | `roll`, `pitch`, `yaw` | output | rad | ZYX angles (→ AnfisIK) |
//! | `r12`, `r22`, `r32` | output | — | end-effector y axis (→ AnfisIK) |
//! | `path_time` | output | s | time within the path (simulation time − `start_time`) |
//! | `finished` | output (Boolean) | — | past the last row (the path holds its last sample) |
//!
//! Parameters: `path` (abduction / flexion / file; default abduction), `path_file` (String:
//! absolute, or relative to the FMU's `resources/`), `interpolation` (linear / cubic; default
//! cubic), `start_time` \[s\] (simulation time of the path's t = 0; default 0).
//! Outputs are functions of time only (no inputs), so the FMU needs no ordering.

use exo_control::{Interpolation, Path};
use fmu_export::{Context, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable};
use serde::{Deserialize, Serialize};

/// Value references.
pub mod vr {
    /// Channel outputs: CHANNEL + index in [`super::CHANNELS`].
    pub const CHANNEL: u32 = 1;
    pub const PATH_TIME: u32 = 20;
    pub const FINISHED: u32 = 21;
    pub const PATH: u32 = 100;
    pub const PATH_FILE: u32 = 101;
    pub const INTERPOLATION: u32 = 102;
    pub const START_TIME: u32 = 103;
}

/// The channels a path file may hold, in output order.
pub const CHANNELS: [&str; 12] = [
    "q1", "q2", "q3", "x", "y", "z", "roll", "pitch", "yaw", "r12", "r22", "r32",
];

pub static PATH_SELECT: EnumType = EnumType {
    name: "PathSelect",
    description: "Which path to play",
    items: &[
        (
            "abduction",
            1,
            "3-dof shoulder abduction test path (10 s, shipped)",
        ),
        (
            "flexion",
            2,
            "3-dof shoulder flexion test path (10 s, shipped)",
        ),
        ("file", 3, "the CSV named by path_file"),
    ],
};

pub static INTERPOLATION: EnumType = EnumType {
    name: "Interpolation",
    description: "Interpolation between CSV rows",
    items: &[
        ("linear", 1, "piecewise linear"),
        ("cubic", 2, "monotone cubic Hermite (C1, no overshoot)"),
    ],
};

const ABDUCTION_CSV: &str = include_str!("../resources/abduction.csv");
const FLEXION_CSV: &str = include_str!("../resources/flexion.csv");

#[derive(Clone, Serialize, Deserialize)]
pub struct TrajectoryFmu {
    path: i32,
    path_file: String,
    interpolation: i32,
    start_time: f64,
    time: f64,
    loaded: Option<Path>,
    /// Column of each channel in `loaded` (None: absent, output 0).
    columns: [Option<usize>; 12],
    /// The channels at `time`, computed once per step by `update_outputs` (the getters
    /// and the export layer's finiteness check read them), and the path interval they
    /// came from, where the next step's search starts.
    values: [f64; 12],
    cursor: usize,
}

impl TrajectoryFmu {
    fn interpolation(&self) -> Interpolation {
        if self.interpolation == 1 {
            Interpolation::Linear
        } else {
            Interpolation::Cubic
        }
    }

    fn load(&self, resources: Option<&std::path::Path>) -> Result<Path, String> {
        match self.path {
            1 => Path::from_csv(ABDUCTION_CSV),
            2 => Path::from_csv(FLEXION_CSV),
            _ => {
                if self.path_file.is_empty() {
                    return Err("path = file but path_file is empty".into());
                }
                let file = fmu_export::resource_file("path_file", &self.path_file, resources)?;
                Path::from_csv_file(&file)
            }
        }
    }

    /// Samples every channel at the current time: one interval search (from the previous
    /// step's interval) and one set of interpolation weights for all twelve.
    fn sample_channels(&mut self) {
        let Some(p) = &self.loaded else {
            self.values = [0.0; 12];
            return;
        };
        let at = p.locate(self.time - self.start_time, self.cursor);
        let weights = p.weights(at, self.interpolation());
        for (value, column) in self.values.iter_mut().zip(self.columns) {
            *value = column.map_or(0.0, |c| p.value_with(c, &weights));
        }
        self.cursor = at.hint();
    }

    fn finished(&self) -> bool {
        self.loaded
            .as_ref()
            .is_some_and(|p| self.time - self.start_time >= p.end_time())
    }

    fn install(&mut self, path: Path) -> Result<(), String> {
        if let Some(bad) = path
            .names()
            .iter()
            .find(|n| !CHANNELS.contains(&n.as_str()))
        {
            return Err(format!(
                "path column `{bad}` is not a channel of this FMU (expected any of {})",
                CHANNELS.join(", ")
            ));
        }
        self.columns = CHANNELS.map(|c| path.column(c));
        self.loaded = Some(path);
        self.cursor = 0;
        Ok(())
    }
}

macro_rules! channel_var {
    ($v:ident, $k:literal, $unit:literal, $desc:literal) => {
        $v.push(
            Variable::float64(CHANNELS[$k], vr::CHANNEL + $k, |m: &TrajectoryFmu| {
                m.values[$k]
            })
            .output()
            .unit($unit)
            .describe($desc),
        );
    };
}

static VARIABLES: std::sync::LazyLock<Vec<Variable<TrajectoryFmu>>> =
    std::sync::LazyLock::new(|| {
        let mut v = Vec::new();
        channel_var!(v, 0, "rad", "Joint 1 angle of the path");
        channel_var!(v, 1, "rad", "Joint 2 angle of the path");
        channel_var!(v, 2, "rad", "Joint 3 angle of the path");
        channel_var!(v, 3, "m", "End-effector x of the path");
        channel_var!(v, 4, "m", "End-effector y of the path");
        channel_var!(v, 5, "m", "End-effector z of the path");
        channel_var!(v, 6, "rad", "ZYX roll of the path");
        channel_var!(v, 7, "rad", "ZYX pitch of the path");
        channel_var!(v, 8, "rad", "ZYX yaw of the path");
        channel_var!(v, 9, "", "End-effector y axis, x component (r12)");
        channel_var!(v, 10, "", "End-effector y axis, y component (r22)");
        channel_var!(v, 11, "", "End-effector y axis, z component (r32)");
        v.extend([
            Variable::float64("path_time", vr::PATH_TIME, |m: &TrajectoryFmu| {
                m.time - m.start_time
            })
            .output()
            .unit("s")
            .describe("Time within the path"),
            Variable::boolean("finished", vr::FINISHED, |m: &TrajectoryFmu| m.finished())
                .output()
                .discrete()
                .describe("Past the path's last row (holding its last sample)"),
            Variable::enumeration("path", vr::PATH, &PATH_SELECT, |m: &TrajectoryFmu| m.path)
                .set_i32(|m, x| m.path = x)
                .parameter()
                .describe("Shipped path or file"),
            Variable::string("path_file", vr::PATH_FILE, |m: &TrajectoryFmu| {
                m.path_file.as_str()
            })
            .set_str(|m, x| m.path_file = x.to_string())
            .parameter()
            .describe("CSV path file (path = file): absolute, or relative to resources/"),
            Variable::enumeration(
                "interpolation",
                vr::INTERPOLATION,
                &INTERPOLATION,
                |m: &TrajectoryFmu| m.interpolation,
            )
            .set_i32(|m, x| m.interpolation = x)
            .parameter()
            .describe("Interpolation between rows"),
            Variable::float64("start_time", vr::START_TIME, |m: &TrajectoryFmu| {
                m.start_time
            })
            .set_f64(|m, x| m.start_time = x)
            .parameter()
            .unit("s")
            .describe("Simulation time at which the path's t = 0 is played"),
        ]);
        v
    });

impl FmuModel for TrajectoryFmu {
    const MODEL_IDENTIFIER: &'static str = "Trajectory";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-Trajectory-0.1.0-1}";
    const DESCRIPTION: &'static str = "Exercise path player: joint angles and poses from CSV, linear or monotone cubic, holding at the end";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");
    const DEFAULT_EXPERIMENT: fmu_export::DefaultExperiment = fmu_export::DefaultExperiment {
        start_time: 0.0,
        stop_time: 10.0,
        step_size: 1e-3,
    };

    fn new() -> Self {
        let mut m = TrajectoryFmu {
            path: 1,
            path_file: String::new(),
            interpolation: 2,
            start_time: 0.0,
            time: 0.0,
            loaded: None,
            columns: [None; 12],
            values: [0.0; 12],
            cursor: 0,
        };
        let p = Path::from_csv(ABDUCTION_CSV).expect("the shipped abduction path parses");
        m.install(p)
            .expect("the shipped path has only known channels");
        m
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        if !(1..=3).contains(&self.path) {
            return Err(ParamError {
                name: "path",
                value: f64::from(self.path),
                allowed: "path must be 1 (abduction), 2 (flexion) or 3 (file)".into(),
            });
        }
        if !(1..=2).contains(&self.interpolation) {
            return Err(ParamError {
                name: "interpolation",
                value: f64::from(self.interpolation),
                allowed: "interpolation must be 1 (linear) or 2 (cubic)".into(),
            });
        }
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut Context) -> Result<(), ModelError> {
        let path = self.load(ctx.resource_dir()).map_err(ModelError::Failed)?;
        self.install(path).map_err(ModelError::Failed)?;
        Ok(())
    }

    fn update_outputs(&mut self) {
        self.sample_channels();
    }

    fn do_step(&mut self, _ctx: &mut Context, t: f64, h: f64) -> Result<StepResult, ModelError> {
        self.time = t + h;
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(TrajectoryFmu);
fmu_export::model_description_tests!(TrajectoryFmu);
