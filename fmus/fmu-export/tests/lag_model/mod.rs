//! A first-order lag used to test the export layer: y' = (u − y)/tau, plus a feedthrough
//! output, a counter, and one variable of every supported type.

use fmu_export::{Context, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable};
use serde::{Deserialize, Serialize};

#[derive(Clone, Serialize, Deserialize)]
pub struct Lag {
    pub u: f64,
    pub tau: f64,
    pub k: f64,
    pub y: f64,
    pub gain_out: f64,
    pub steps: i32,
    pub label: String,
    pub enabled: bool,
    pub shape: i32,
}

pub static SHAPE: EnumType = EnumType {
    name: "Shape",
    description: "test enumeration",
    items: &[("linear", 1, "a line"), ("square", 2, "a square")],
};

pub const U: u32 = 1;
pub const TAU: u32 = 2;
pub const Y: u32 = 3;
pub const GAIN_OUT: u32 = 4;
pub const K: u32 = 5;
pub const LABEL: u32 = 6;
pub const ENABLED: u32 = 7;
pub const SHAPE_VR: u32 = 8;
pub const STEPS: u32 = 9;

static VARS: &[Variable<Lag>] = &[
    Variable::float64("u", U, |m: &Lag| m.u)
        .set_f64(|m, v| m.u = v)
        .input()
        .unit("A")
        .range(-1000.0, 1000.0)
        .describe("input"),
    Variable::float64("tau", TAU, |m: &Lag| m.tau)
        .set_f64(|m, v| m.tau = v)
        .parameter()
        .unit("s")
        .describe("time constant"),
    Variable::float64("y", Y, |m: &Lag| m.y)
        .output()
        .unit("A")
        .describe("lagged u"),
    Variable::float64("gain_out", GAIN_OUT, |m: &Lag| m.gain_out)
        .output()
        .depends_on(&[U])
        .describe("k·u"),
    Variable::float64("k", K, |m: &Lag| m.k)
        .set_f64(|m, v| m.k = v)
        .tunable(),
    Variable::string("label", LABEL, |m: &Lag| &m.label)
        .set_str(|m, v| m.label = v.to_owned())
        .parameter(),
    Variable::boolean("enabled", ENABLED, |m: &Lag| m.enabled)
        .set_bool(|m, v| m.enabled = v)
        .input()
        .discrete(),
    Variable::enumeration("shape", SHAPE_VR, &SHAPE, |m: &Lag| m.shape)
        .set_i32(|m, v| m.shape = v)
        .parameter(),
    Variable::int32("steps", STEPS, |m: &Lag| m.steps)
        .output()
        .discrete(),
];

impl FmuModel for Lag {
    const MODEL_IDENTIFIER: &'static str = "Lag";
    const INSTANTIATION_TOKEN: &'static str = "{lag-test-1}";
    const DESCRIPTION: &'static str = "first-order lag";
    const DOCUMENTATION_HTML: &'static str = "<p>y' = (u - y)/tau</p>";

    fn new() -> Self {
        Lag {
            u: 0.0,
            tau: 0.1,
            k: 2.0,
            y: 0.0,
            gain_out: 0.0,
            steps: 0,
            label: "lag".into(),
            enabled: true,
            shape: 1,
        }
    }
    fn variables() -> &'static [Variable<Self>] {
        VARS
    }
    fn validate(&self) -> Result<(), ParamError> {
        if self.tau.is_nan() || self.tau <= 0.0 {
            return Err(ParamError {
                name: "tau",
                value: self.tau,
                allowed: "must be > 0 s".into(),
            });
        }
        Ok(())
    }
    fn update_outputs(&mut self) {
        self.gain_out = self.k * self.u;
    }
    fn do_step(&mut self, ctx: &mut Context, _t: f64, h: f64) -> Result<StepResult, ModelError> {
        if self.u == 666.0 {
            panic!("the test model was asked to panic");
        }
        if self.u == 777.0 {
            ctx.warn("u is suspicious");
        }
        if self.u == -999.0 {
            return Ok(StepResult::Discard);
        }
        let dt = 1e-3;
        let n = (h / dt).round().max(1.0) as usize;
        let dt = h / n as f64;
        let f = |y: f64| (self.u - y) / self.tau;
        for _ in 0..n {
            let k1 = f(self.y);
            let k2 = f(self.y + 0.5 * dt * k1);
            let k3 = f(self.y + 0.5 * dt * k2);
            let k4 = f(self.y + dt * k3);
            self.y += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        self.steps += 1;
        Ok(StepResult::Complete)
    }
}
