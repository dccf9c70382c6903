//! SignalSource FMU: the stimuli of the SEA bench (thesis §2.5.1, §3.1.2) from
//! `sea_physics::signals`, plus a table read from a CSV file.
//!
//! `waveform` selects the signal; each waveform reads only its own parameters:
//!
//! | waveform | y(t) | parameters |
//! |---|---|---|
//! | constant | `offset` | offset |
//! | step | `initial_value` before `step_time`, `final_value` from it on | step_time, initial_value, final_value |
//! | sine | `offset + amplitude·sin(2π·sine_frequency·t + sine_phase)` | amplitude, offset, sine_frequency, sine_phase |
//! | chirp | swept cosine `offset + amplitude·cos(φ(t) + initial_phase)` from `f0` to `f1` over `duration` (bidirectional: up in the first half, mirrored down in the second), linear or logarithmic, periodic | amplitude, offset, f0, f1, duration, sweep, bidirectional, initial_phase |
//! | ramped_steps | steps to the levels of `ramp_steps` ("t1:v1;t2:v2;…", times in s, non-decreasing), each approached at `ramp_slope` units/s from `initial_value` | ramp_steps, ramp_slope, initial_value |
//! | table | linear interpolation of a two-column CSV (time, value; a header row is allowed), held outside its range | table_file |
//!
//! FMI has no array parameters, so the ramped steps are one string parameter: any number
//! of `time:level` pairs separated by `;` (whitespace ignored). `table_file` is a path;
//! a relative one is resolved against the FMU's `resources/` directory (which ships
//! `ramp_-4A_4A.csv`, a −4 A → 4 A triangle, as the default).
//!
//! Outputs: `y` and `frequency` (the chirp's instantaneous frequency, the sine's
//! frequency, 0 otherwise). Outputs are evaluated at the FMU's current time; the source
//! has no inputs and no state other than time, and it assumes the experiment starts at
//! t = 0 until the first `doStep` tells it the time.

use fmu_export::{
    Context, EnumItems, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable,
};
use sea_physics::signals::{Chirp, ChirpSweep, Constant, RampedSteps, Sine, Step, Stimulus};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Value references, named (as the Reference FMUs' `config.h`). 0 is `time`; the
/// overridable constants keep their numbers in the `overridable_parameters!` table.
pub mod vr {
    pub const Y: u32 = 1;
    pub const FREQUENCY: u32 = 2;
    pub const WAVEFORM: u32 = 100;
    pub const AMPLITUDE: u32 = 101;
    pub const OFFSET: u32 = 102;
    pub const F0: u32 = 103;
    pub const F1: u32 = 104;
    pub const DURATION: u32 = 105;
    pub const INITIAL_PHASE: u32 = 106;
    pub const SWEEP: u32 = 107;
    pub const BIDIRECTIONAL: u32 = 108;
    pub const SINE_FREQUENCY: u32 = 109;
    pub const SINE_PHASE: u32 = 110;
    pub const STEP_TIME: u32 = 111;
    pub const INITIAL_VALUE: u32 = 112;
    pub const FINAL_VALUE: u32 = 113;
    pub const RAMP_STEPS: u32 = 114;
    pub const RAMP_SLOPE: u32 = 115;
    pub const TABLE_FILE: u32 = 116;
}

/// The signal shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Waveform {
    Constant,
    Step,
    Sine,
    Chirp,
    RampedSteps,
    Table,
}

pub static WAVEFORM: EnumItems<Waveform> = EnumItems {
    variants: &[
        Waveform::Constant,
        Waveform::Step,
        Waveform::Sine,
        Waveform::Chirp,
        Waveform::RampedSteps,
        Waveform::Table,
    ],
    ty: EnumType {
        name: "Waveform",
        description: "Signal shape",
        items: &[
            ("constant", 1, "y = offset"),
            (
                "step",
                2,
                "initial_value, then final_value from step_time on",
            ),
            (
                "sine",
                3,
                "offset + amplitude*sin(2*pi*sine_frequency*t + sine_phase)",
            ),
            (
                "chirp",
                4,
                "swept cosine f0 -> f1 over duration (thesis 3.1.2)",
            ),
            (
                "ramped_steps",
                5,
                "steps of ramp_steps approached at ramp_slope (thesis 2.5.1)",
            ),
            ("table", 6, "linear interpolation of the CSV table_file"),
        ],
    },
};

pub static SWEEP: EnumItems<ChirpSweep> = EnumItems {
    variants: &[ChirpSweep::Linear, ChirpSweep::Logarithmic],
    ty: EnumType {
        name: "Sweep",
        description: "Frequency law of the chirp",
        items: &[
            ("linear", 1, "f = f0 + (f1 - f0)*tau/T"),
            ("logarithmic", 2, "f = f0*(f1/f0)^(tau/T)"),
        ],
    },
};

/// A (time, value) table, linearly interpolated and held outside its range.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Table {
    pub points: Vec<[f64; 2]>,
}

impl Table {
    /// Parses a two-column CSV; a first row that is not numeric is taken as a header.
    pub fn parse(text: &str) -> Result<Table, String> {
        let mut points: Vec<[f64; 2]> = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let parsed = (cells.len() >= 2)
                .then(|| Some([cells[0].parse::<f64>().ok()?, cells[1].parse::<f64>().ok()?]))
                .flatten();
            match parsed {
                Some(p) if p[0].is_finite() && p[1].is_finite() => {
                    if let Some(last) = points.last()
                        && p[0] < last[0]
                    {
                        return Err(format!(
                            "line {}: time {} is before the previous {}",
                            i + 1,
                            p[0],
                            last[0]
                        ));
                    }
                    points.push(p);
                }
                None if points.is_empty() && i == 0 => {} // header
                _ => {
                    return Err(format!(
                        "line {}: expected `time,value`, got `{line}`",
                        i + 1
                    ));
                }
            }
        }
        if points.is_empty() {
            return Err("the table has no rows".into());
        }
        Ok(Table { points })
    }

    /// Value at `t`.
    pub fn value(&self, t: f64) -> f64 {
        let p = &self.points;
        if t <= p[0][0] {
            return p[0][1];
        }
        let last = p[p.len() - 1];
        if t >= last[0] {
            return last[1];
        }
        // First point with time > t; p[i-1][0] <= t < p[i][0].
        let i = p.partition_point(|q| q[0] <= t);
        let (a, b) = (p[i - 1], p[i]);
        a[1] + (b[1] - a[1]) * (t - a[0]) / (b[0] - a[0])
    }
}

/// Parses "t1:v1;t2:v2;…" into `[time, level]` pairs.
pub fn parse_steps(s: &str) -> Result<Vec<[f64; 2]>, String> {
    let mut out = Vec::new();
    for (i, item) in s.split(';').enumerate() {
        let item = item.trim();
        if item.is_empty() {
            continue;
        }
        let (t, v) = item
            .split_once(':')
            .ok_or_else(|| format!("item {} `{item}` is not `time:level`", i + 1))?;
        let t: f64 = t
            .trim()
            .parse()
            .map_err(|_| format!("item {}: time `{}` is not a number", i + 1, t.trim()))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| format!("item {}: level `{}` is not a number", i + 1, v.trim()))?;
        if !t.is_finite() || !v.is_finite() {
            return Err(format!("item {}: `{item}` is not finite", i + 1));
        }
        out.push([t, v]);
    }
    Ok(out)
}

#[derive(Clone, Serialize, Deserialize)]
pub struct SignalSourceFmu {
    waveform: Waveform,
    sweep: ChirpSweep,
    bidirectional: bool,
    amplitude: f64,
    offset: f64,
    f0: f64,
    f1: f64,
    duration: f64,
    initial_phase: f64,
    sine_frequency: f64,
    sine_phase: f64,
    step_time: f64,
    initial_value: f64,
    final_value: f64,
    ramp_steps: String,
    ramp_slope: f64,
    table_file: String,
    table: Table,
    time: f64,
    y: f64,
    frequency: f64,
}

impl SignalSourceFmu {
    fn chirp(&self) -> Chirp {
        Chirp {
            amplitude: self.amplitude,
            offset: self.offset,
            f0: self.f0,
            f1: self.f1,
            duration: self.duration,
            sweep: self.sweep,
            bidirectional: self.bidirectional,
            initial_phase: self.initial_phase,
        }
    }

    /// The `sea_physics` stimulus for every waveform but `table`.
    fn stimulus(&self) -> Option<Stimulus> {
        Some(match self.waveform {
            Waveform::Constant => Stimulus::Constant(Constant { value: self.offset }),
            Waveform::Step => Stimulus::Step(Step {
                time: self.step_time,
                before: self.initial_value,
                after: self.final_value,
            }),
            Waveform::Sine => Stimulus::Sine(Sine {
                amplitude: self.amplitude,
                frequency: self.sine_frequency,
                phase: self.sine_phase,
                offset: self.offset,
            }),
            Waveform::Chirp => Stimulus::Chirp(self.chirp()),
            Waveform::RampedSteps => Stimulus::RampedSteps(RampedSteps {
                initial: self.initial_value,
                steps: parse_steps(&self.ramp_steps).unwrap_or_default(),
                slope: self.ramp_slope,
            }),
            Waveform::Table => return None,
        })
    }

    fn table_path(&self, resources: Option<&Path>) -> Result<PathBuf, String> {
        fmu_export::resource_file("table_file", &self.table_file, resources)
    }
}

fn finite(name: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            allowed: format!("{name} must be finite"),
        })
    }
}

static VARIABLES: std::sync::LazyLock<Vec<Variable<SignalSourceFmu>>> = std::sync::LazyLock::new(
    || {
        vec![
            Variable::float64("y", vr::Y, |m: &SignalSourceFmu| m.y)
                .output()
                .describe("The signal (for the bench: the current command in A)"),
            Variable::float64("frequency", vr::FREQUENCY, |m: &SignalSourceFmu| m.frequency)
                .output()
                .unit("Hz")
                .describe("Instantaneous frequency (chirp), the sine's frequency, else 0"),
            Variable::enumeration("waveform", vr::WAVEFORM, &WAVEFORM.ty, |m: &SignalSourceFmu| {
                WAVEFORM.value_of(m.waveform)
            })
            .set_i32(|m, v| {
                if let Some(w) = WAVEFORM.from_value(v) {
                    m.waveform = w
                }
            })
                .parameter()
                .describe("Signal shape"),
            Variable::float64("amplitude", vr::AMPLITUDE, |m: &SignalSourceFmu| m.amplitude)
                .set_f64(|m, v| m.amplitude = v)
                .parameter()
                .describe("Amplitude (sine, chirp)"),
            Variable::float64("offset", vr::OFFSET, |m: &SignalSourceFmu| m.offset)
                .set_f64(|m, v| m.offset = v)
                .parameter()
                .describe("Offset (sine, chirp) and the constant's value"),
            Variable::float64("f0", vr::F0, |m: &SignalSourceFmu| m.f0)
                .set_f64(|m, v| m.f0 = v)
                .parameter()
                .unit("Hz")
                .describe("Chirp start frequency (> 0 for the logarithmic sweep)"),
            Variable::float64("f1", vr::F1, |m: &SignalSourceFmu| m.f1)
                .set_f64(|m, v| m.f1 = v)
                .parameter()
                .unit("Hz")
                .describe("Chirp target frequency (thesis: 20 Hz)"),
            Variable::float64("duration", vr::DURATION, |m: &SignalSourceFmu| m.duration)
                .set_f64(|m, v| m.duration = v)
                .parameter()
                .unit("s")
                .describe("Chirp period (bidirectional: up and down together); the chirp repeats after it"),
            Variable::float64("initial_phase", vr::INITIAL_PHASE, |m: &SignalSourceFmu| m.initial_phase)
                .set_f64(|m, v| m.initial_phase = v)
                .parameter()
                .unit("rad")
                .describe("Chirp phase at t = 0 (0: the swept cosine starts at its maximum)"),
            Variable::enumeration("sweep", vr::SWEEP, &SWEEP.ty, |m: &SignalSourceFmu| {
                SWEEP.value_of(m.sweep)
            })
            .set_i32(|m, v| {
                if let Some(sweep) = SWEEP.from_value(v) {
                    m.sweep = sweep
                }
            })
                .parameter()
                .describe("Chirp frequency law"),
            Variable::boolean("bidirectional", vr::BIDIRECTIONAL, |m: &SignalSourceFmu| m.bidirectional)
                .set_bool(|m, v| m.bidirectional = v)
                .parameter()
                .describe("Chirp sweeps up in the first half of duration and mirrored down in the second (thesis 3.1.2)"),
            Variable::float64("sine_frequency", vr::SINE_FREQUENCY, |m: &SignalSourceFmu| m.sine_frequency)
                .set_f64(|m, v| m.sine_frequency = v)
                .parameter()
                .unit("Hz")
                .describe("Sine frequency"),
            Variable::float64("sine_phase", vr::SINE_PHASE, |m: &SignalSourceFmu| m.sine_phase)
                .set_f64(|m, v| m.sine_phase = v)
                .parameter()
                .unit("rad")
                .describe("Sine phase at t = 0"),
            Variable::float64("step_time", vr::STEP_TIME, |m: &SignalSourceFmu| m.step_time)
                .set_f64(|m, v| m.step_time = v)
                .parameter()
                .unit("s")
                .describe("Time of the step"),
            Variable::float64("initial_value", vr::INITIAL_VALUE, |m: &SignalSourceFmu| m.initial_value)
                .set_f64(|m, v| m.initial_value = v)
                .parameter()
                .describe("Value before the step / before the first ramped step"),
            Variable::float64("final_value", vr::FINAL_VALUE, |m: &SignalSourceFmu| m.final_value)
                .set_f64(|m, v| m.final_value = v)
                .parameter()
                .describe("Value after the step"),
            Variable::string("ramp_steps", vr::RAMP_STEPS, |m: &SignalSourceFmu| m.ramp_steps.as_str())
                .set_str(|m, v| m.ramp_steps = v.to_string())
                .parameter()
                .describe("Ramped steps as \"t1:v1;t2:v2;...\" (times in s, non-decreasing)"),
            Variable::float64("ramp_slope", vr::RAMP_SLOPE, |m: &SignalSourceFmu| m.ramp_slope)
                .set_f64(|m, v| m.ramp_slope = v)
                .parameter()
                .describe("Slope limit of the ramped steps [units/s, A/s for a current] (> 0)"),
            Variable::string("table_file", vr::TABLE_FILE, |m: &SignalSourceFmu| m.table_file.as_str())
                .set_str(|m, v| m.table_file = v.to_string())
                .parameter()
                .describe("CSV (time,value) for the table waveform; relative paths are in the FMU's resources/"),
        ]
    },
);

impl FmuModel for SignalSourceFmu {
    const MODEL_IDENTIFIER: &'static str = "SignalSource";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-SignalSource-0.1.0-2}";
    const DESCRIPTION: &'static str = "Bench stimulus: constant, step, sine, linear/logarithmic (bidirectional) chirp, slope-limited ramped steps, CSV table";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");

    fn new() -> Self {
        let chirp = Chirp::default();
        let ramp = RampedSteps::default();
        let mut m = SignalSourceFmu {
            waveform: Waveform::Chirp,
            sweep: ChirpSweep::Logarithmic,
            bidirectional: chirp.bidirectional,
            amplitude: chirp.amplitude,
            offset: 0.0,
            f0: chirp.f0,
            f1: chirp.f1,
            duration: chirp.duration,
            initial_phase: 0.0,
            sine_frequency: 1.0,
            sine_phase: 0.0,
            step_time: 1.0,
            initial_value: ramp.initial,
            final_value: 1.0,
            ramp_steps: ramp
                .steps
                .iter()
                .map(|[t, v]| format!("{t}:{v}"))
                .collect::<Vec<_>>()
                .join(";"),
            ramp_slope: ramp.slope,
            table_file: "ramp_-4A_4A.csv".into(),
            table: Table::default(),
            time: 0.0,
            y: 0.0,
            frequency: 0.0,
        };
        m.update_outputs();
        m
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        for (name, value) in [
            ("amplitude", self.amplitude),
            ("offset", self.offset),
            ("initial_phase", self.initial_phase),
            ("sine_frequency", self.sine_frequency),
            ("sine_phase", self.sine_phase),
            ("step_time", self.step_time),
            ("initial_value", self.initial_value),
            ("final_value", self.final_value),
        ] {
            finite(name, value)?;
        }
        match self.waveform {
            Waveform::Chirp => self
                .chirp()
                .validate()
                .map_err(|e| fmu_export::param_error!(e))?,
            Waveform::RampedSteps => {
                let steps = parse_steps(&self.ramp_steps).map_err(|e| ParamError {
                    name: "ramp_steps",
                    value: f64::NAN,
                    allowed: format!("\"t1:v1;t2:v2;...\": {e}"),
                })?;
                RampedSteps {
                    initial: self.initial_value,
                    steps,
                    slope: self.ramp_slope,
                }
                .validate()
                .map_err(|e| {
                    let mut e = fmu_export::param_error!(e);
                    if e.name == "slope" {
                        e.name = "ramp_slope";
                    } else if e.name == "steps" {
                        e.name = "ramp_steps";
                    }
                    e
                })?;
            }
            Waveform::Constant | Waveform::Step | Waveform::Sine | Waveform::Table => {}
        }
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut Context) -> Result<(), ModelError> {
        if self.waveform == Waveform::Table {
            let path = self
                .table_path(ctx.resource_dir())
                .map_err(ModelError::Failed)?;
            let text = std::fs::read_to_string(&path).map_err(|e| {
                ModelError::Failed(format!("cannot read table_file {}: {e}", path.display()))
            })?;
            self.table = Table::parse(&text)
                .map_err(|e| ModelError::Failed(format!("table_file {}: {e}", path.display())))?;
            ctx.event(format!(
                "table of {} points from {}",
                self.table.points.len(),
                path.display()
            ));
        }
        Ok(())
    }

    fn update_outputs(&mut self) {
        let t = self.time;
        match self.stimulus() {
            Some(s) => {
                self.y = s.value(t);
                self.frequency = s.instantaneous_frequency(t).unwrap_or(0.0);
            }
            None => {
                self.y = if self.table.points.is_empty() {
                    0.0
                } else {
                    self.table.value(t)
                };
                self.frequency = 0.0;
            }
        }
    }

    fn do_step(&mut self, _ctx: &mut Context, t: f64, h: f64) -> Result<StepResult, ModelError> {
        self.time = t + h;
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(SignalSourceFmu);
fmu_export::model_description_tests!(SignalSourceFmu);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_interpolates_and_holds() {
        let t = Table::parse("time,current\n0,0\n1,2\n3,-2\n").unwrap();
        assert_eq!(t.value(-1.0), 0.0);
        assert_eq!(t.value(0.5), 1.0);
        assert_eq!(t.value(2.0), 0.0);
        assert_eq!(t.value(1.0), 2.0);
        assert_eq!(t.value(10.0), -2.0);
        assert!(Table::parse("0,1\n2,x\n").unwrap_err().contains("line 2"));
        assert!(Table::parse("0,1\n-1,2\n").unwrap_err().contains("before"));
        assert!(Table::parse("time,value\n").is_err());
    }

    #[test]
    fn steps_string_parses_and_reports_errors() {
        assert_eq!(
            parse_steps(" 1:-4; 5 : 4 ;10:0;").unwrap(),
            vec![[1.0, -4.0], [5.0, 4.0], [10.0, 0.0]]
        );
        assert!(parse_steps("1-4").unwrap_err().contains("not `time:level`"));
        assert!(parse_steps("1:a").unwrap_err().contains("level `a`"));
        let mut m = SignalSourceFmu::new();
        m.waveform = Waveform::RampedSteps;
        m.ramp_steps = "2:1;1:0".into();
        assert_eq!(m.validate().unwrap_err().name, "ramp_steps");
        m.ramp_steps = "1:1".into();
        m.ramp_slope = 0.0;
        assert_eq!(m.validate().unwrap_err().name, "ramp_slope");
    }

    #[test]
    fn default_ramp_string_is_the_sea_physics_default() {
        let m = SignalSourceFmu::new();
        assert_eq!(
            parse_steps(&m.ramp_steps).unwrap(),
            RampedSteps::default().steps
        );
    }

    #[test]
    fn shipped_table_is_the_documented_triangle() {
        let text = include_str!("../resources/ramp_-4A_4A.csv");
        let t = Table::parse(text).unwrap();
        let (lo, hi) = t
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[1]), b.max(p[1]))
            });
        assert_eq!((lo, hi), (-4.0, 4.0));
    }
}
