//! Gateway FMU: the per-joint plant interface (θ_ctrl in; encoder angles, Δθ, sensed
//! torque, drive position, fault out) backed by the real bench or its twin through
//! `hw-gateway`. Thin: the variable table and one [`Gateway::cycle`] per `doStep`.
//!
//! FMU state: get/set state copies the parameters and the last outputs; the live bus
//! connection is shared, not rewound (hardware cannot be rolled back).

// `!(x > 0.0)` is deliberate in the parameter checks: NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use fmu_export::{Context, FmuModel, ModelError, ParamError, StepResult, Variable};
use hw_gateway::encoder::EncoderLayout;
use hw_gateway::master::{CycleInputs, Gateway, GatewayConfig, JointConfig};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};

/// Most joints the variable table carries.
pub const MAX_JOINTS: usize = 3;

#[derive(Clone, Copy, Default, Serialize, Deserialize)]
pub struct JointOut {
    gear_angle: f64,
    link_angle: f64,
    delta: f64,
    sensed_torque: f64,
    position_actual: f64,
    position_actual_increments: i32,
    velocity: f64,
    current: f64,
    drive_state: i32,
    target: f64,
}

/// The live connection (not serialisable, shared between FMU-state copies).
#[derive(Clone, Default)]
struct Live(Option<Arc<Mutex<Gateway>>>);

#[derive(Clone, Serialize, Deserialize)]
pub struct GatewayFmu {
    drive_transport: String,
    encoder_transport: String,
    node_ids: String,
    layout_file: String,
    joints: i32,
    stop_min: [f64; MAX_JOINTS],
    stop_max: [f64; MAX_JOINTS],
    stiffness: [f64; MAX_JOINTS],
    margin: f64,
    max_speed: f64,
    increments_per_rev: f64,
    spring_torque_limit: f64,
    position_mismatch_limit: f64,
    tpdo_missing_cycles: i32,
    encoder_missing_cycles: i32,
    drive_bitrate: f64,
    encoder_bitrate: f64,
    busload_threshold: f64,
    rpdo_deadline_ms: i32,
    heartbeat_ms: i32,
    cycle: f64,
    theta_ctrl: [f64; MAX_JOINTS],
    enable: bool,
    fault_reset: bool,
    estop: bool,
    out: [JointOut; MAX_JOINTS],
    fault: bool,
    fault_code: i32,
    fault_text: String,
    frames_rx: i32,
    frames_tx: i32,
    frames_missing: i32,
    missed_deadlines: i32,
    drive_bus_load: f64,
    encoder_bus_load: f64,
    #[serde(skip)]
    live: Live,
}

impl GatewayFmu {
    fn config(&self, resources: Option<&std::path::Path>) -> Result<GatewayConfig, String> {
        let d = GatewayConfig::default();
        let n = usize::try_from(self.joints).unwrap_or(0);
        let nodes: Vec<u8> = self
            .node_ids
            .split(',')
            .map(|s| s.trim().parse::<u8>())
            .collect::<Result<_, _>>()
            .map_err(|_| {
                format!(
                    "node_ids `{}`: expected comma-separated node ids 1..127",
                    self.node_ids
                )
            })?;
        if nodes.len() != n {
            return Err(format!(
                "node_ids `{}` lists {} nodes but joints = {n}",
                self.node_ids,
                nodes.len()
            ));
        }
        let layout = if self.layout_file.is_empty() {
            EncoderLayout::default_for(n)
        } else {
            let p = fmu_export::resource_file("layout_file", &self.layout_file, resources)?;
            EncoderLayout::load(&p).map_err(|e| e.to_string())?
        };
        let mut joints: Vec<JointConfig> = JointConfig::bench_3dof();
        joints.truncate(n);
        for (j, jc) in joints.iter_mut().enumerate() {
            jc.node = nodes[j];
            jc.limits.stop_min = self.stop_min[j];
            jc.limits.stop_max = self.stop_max[j];
            jc.limits.margin = self.margin;
            jc.limits.max_speed = self.max_speed;
            jc.stiffness = self.stiffness[j];
            jc.increments_per_rev = self.increments_per_rev;
        }
        let mut c = GatewayConfig {
            drive_bus: self.drive_transport.clone(),
            encoder_bus: self.encoder_transport.clone(),
            drive_bitrate: self.drive_bitrate,
            encoder_bitrate: self.encoder_bitrate,
            busload_threshold: self.busload_threshold,
            cycle: self.cycle,
            joints,
            layout,
            ..d
        };
        c.rpdo_deadline_ms = u16::try_from(self.rpdo_deadline_ms).unwrap_or(20);
        let heartbeat = u16::try_from(self.heartbeat_ms).unwrap_or(20);
        c.watchdog.drive_heartbeat_ms = heartbeat;
        c.watchdog.gateway_heartbeat_ms = heartbeat;
        c.watchdog.spring_torque_limit = self.spring_torque_limit;
        c.watchdog.position_mismatch_limit = self.position_mismatch_limit;
        c.watchdog.tpdo_missing_cycles = self.tpdo_missing_cycles.max(0) as u32;
        c.watchdog.encoder_missing_cycles = self.encoder_missing_cycles.max(0) as u32;
        Ok(c)
    }

    fn copy_outputs(&mut self, gw: &Gateway) {
        for (o, g) in self.out.iter_mut().zip(&gw.outputs) {
            *o = JointOut {
                gear_angle: g.gear_angle,
                link_angle: g.link_angle,
                delta: g.delta,
                sensed_torque: g.sensed_torque,
                position_actual: g.motor_position,
                position_actual_increments: g.position_increments,
                velocity: g.velocity,
                current: g.current,
                drive_state: g.state.map(|s| s.code()).unwrap_or(-1),
                target: g.target,
            };
        }
        self.fault = gw.fault.is_some();
        self.fault_code = gw.fault.as_ref().map(|f| f.kind.code()).unwrap_or(0);
        self.fault_text = gw.fault.as_ref().map(|f| f.kind.text()).unwrap_or_default();
        let sat = |x: u64| i32::try_from(x).unwrap_or(i32::MAX);
        self.frames_rx = sat(u64::from(gw.stats.cycle_rx));
        self.frames_tx = sat(u64::from(gw.stats.cycle_tx));
        self.frames_missing = sat(u64::from(gw.stats.cycle_missing));
        self.missed_deadlines = sat(gw.stats.missed_deadlines);
    }
}

macro_rules! joint_vars {
    ($v:ident, $j:literal, $base:literal) => {
        $v.extend([
            Variable::float64(concat!("theta_ctrl_", $j), $base, |m: &GatewayFmu| m.theta_ctrl[$j - 1])
                .set_f64(|m, x| m.theta_ctrl[$j - 1] = x)
                .input()
                .unit("rad")
                .describe("Joint position command theta_ctrl (clamped to the stops minus margin and rate-limited before it goes on the wire)"),
            Variable::float64(concat!("gear_angle_", $j), $base + 1, |m: &GatewayFmu| m.out[$j - 1].gear_angle)
                .output().unit("rad").describe("Gear-side AksIM-2 angle (wrapped to [-pi, pi))"),
            Variable::float64(concat!("link_angle_", $j), $base + 2, |m: &GatewayFmu| m.out[$j - 1].link_angle)
                .output().unit("rad").describe("Link-side AksIM-2 angle (wrapped to [-pi, pi))"),
            Variable::float64(concat!("delta_", $j), $base + 3, |m: &GatewayFmu| m.out[$j - 1].delta)
                .output().unit("rad").describe("Spring deflection gear - link from the encoders"),
            Variable::float64(concat!("sensed_torque_", $j), $base + 4, |m: &GatewayFmu| m.out[$j - 1].sensed_torque)
                .output().unit("N.m").describe("K * delta"),
            Variable::float64(concat!("position_actual_", $j), $base + 5, |m: &GatewayFmu| m.out[$j - 1].position_actual)
                .output().unit("rad").describe("Drive position actual 0x6064 as joint angle"),
            Variable::int32(concat!("position_actual_increments_", $j), $base + 6, |m: &GatewayFmu| m.out[$j - 1].position_actual_increments)
                .output().discrete().describe("Drive position actual 0x6064 [inc]"),
            Variable::float64(concat!("velocity_", $j), $base + 7, |m: &GatewayFmu| m.out[$j - 1].velocity)
                .output().unit("rad/s").describe("Joint velocity from 0x606C (TPDO2, every n-th SYNC)"),
            Variable::float64(concat!("current_", $j), $base + 8, |m: &GatewayFmu| m.out[$j - 1].current)
                .output().unit("A").describe("Motor current from 0x6078 (TPDO2)"),
            Variable::int32(concat!("drive_state_", $j), $base + 9, |m: &GatewayFmu| m.out[$j - 1].drive_state)
                .output().discrete().int_range(-1, 7).describe("CiA 402 state: 0 not ready, 1 switch on disabled, 2 ready to switch on, 3 switched on, 4 operation enabled, 5 quick stop active, 6 fault reaction active, 7 fault, -1 unknown"),
            Variable::float64(concat!("target_position_", $j), $base + 10, |m: &GatewayFmu| m.out[$j - 1].target)
                .output().unit("rad").describe("Target sent to the drive this cycle (after clamping and rate limiting)"),
            Variable::float64(concat!("stop_min_", $j), $base + 11, |m: &GatewayFmu| m.stop_min[$j - 1])
                .set_f64(|m, x| m.stop_min[$j - 1] = x).parameter().unit("rad").describe("Lower mechanical stop (default: Table 2.14)"),
            Variable::float64(concat!("stop_max_", $j), $base + 12, |m: &GatewayFmu| m.stop_max[$j - 1])
                .set_f64(|m, x| m.stop_max[$j - 1] = x).parameter().unit("rad").describe("Upper mechanical stop (default: Table 2.14)"),
            Variable::float64(concat!("stiffness_", $j), $base + 13, |m: &GatewayFmu| m.stiffness[$j - 1])
                .set_f64(|m, x| m.stiffness[$j - 1] = x).parameter().unit("N.m/rad").describe("Spring stiffness K for the sensed torque (default: FSJ45A01..03)"),
        ]);
    };
}

static VARIABLES: std::sync::LazyLock<Vec<Variable<GatewayFmu>>> = std::sync::LazyLock::new(|| {
    let mut v: Vec<Variable<GatewayFmu>> = Vec::new();
    joint_vars!(v, 1, 100);
    joint_vars!(v, 2, 200);
    joint_vars!(v, 3, 300);
    v.extend([
        Variable::boolean("enable", 1, |m: &GatewayFmu| m.enable).set_bool(|m, x| m.enable = x).input().discrete()
            .describe("Bring the drives to Operation Enabled (target = actual first) and keep them there"),
        Variable::boolean("fault_reset", 2, |m: &GatewayFmu| m.fault_reset).set_bool(|m, x| m.fault_reset = x).input().discrete()
            .describe("Rising edge clears the latched fault and resets faulted drives"),
        Variable::boolean("estop", 3, |m: &GatewayFmu| m.estop).set_bool(|m, x| m.estop = x).input().discrete()
            .describe("Quick stop of all drives (latches until fault_reset)"),
        Variable::boolean("fault", 10, |m: &GatewayFmu| m.fault).output().discrete().describe("A fault is latched"),
        Variable::int32("fault_code", 11, |m: &GatewayFmu| m.fault_code).output().discrete().int_range(0, 0xFFFF)
            .describe("Latched fault: EPOS4 EMCY code, or 1 e-stop, 2 TPDO missing, 3 encoder frame missing, 4 heartbeat lost, 5 unexpected boot-up, 6 drive fault, 7 encoder error, 8 spring torque, 9 position mismatch, 10 outside stops, 11 transport"),
        Variable::string("fault_text", 12, |m: &GatewayFmu| m.fault_text.as_str()).output().discrete().describe("The latched fault in words"),
        Variable::int32("frames_rx", 13, |m: &GatewayFmu| m.frames_rx).output().discrete().int_range(0, i32::MAX).describe("Frames received in the last cycle"),
        Variable::int32("frames_tx", 14, |m: &GatewayFmu| m.frames_tx).output().discrete().int_range(0, i32::MAX).describe("Frames sent in the last cycle"),
        Variable::int32("frames_missing", 15, |m: &GatewayFmu| m.frames_missing).output().discrete().int_range(0, i32::MAX).describe("Expected frames not in by the deadline in the last cycle"),
        Variable::int32("missed_deadlines", 16, |m: &GatewayFmu| m.missed_deadlines).output().discrete().int_range(0, i32::MAX).describe("Cycles with missing frames since start"),
        Variable::float64("drive_bus_load", 17, |m: &GatewayFmu| m.drive_bus_load).output().describe("Worst-case load of the drive bus (0..1)"),
        Variable::float64("encoder_bus_load", 18, |m: &GatewayFmu| m.encoder_bus_load).output().describe("Worst-case load of the encoder bus (0..1; 0 when shared)"),
        Variable::string("drive_transport", 20, |m: &GatewayFmu| m.drive_transport.as_str()).set_str(|m, x| m.drive_transport = x.to_owned()).parameter()
            .describe("Drive bus: udp:GROUP:PORT (python-can udp_multicast), socketcan:can0, slcan:/dev/ttyACM0@1000000"),
        Variable::string("encoder_transport", 21, |m: &GatewayFmu| m.encoder_transport.as_str()).set_str(|m, x| m.encoder_transport = x.to_owned()).parameter()
            .describe("AksIM-2 bus (empty: the drive bus)"),
        Variable::string("node_ids", 22, |m: &GatewayFmu| m.node_ids.as_str()).set_str(|m, x| m.node_ids = x.to_owned()).parameter()
            .describe("CANopen node ids of the drives of joints 1..n, comma-separated"),
        Variable::string("layout_file", 23, |m: &GatewayFmu| m.layout_file.as_str()).set_str(|m, x| m.layout_file = x.to_owned()).parameter()
            .describe("AksIM-2 frame layout (TOML; relative paths in resources/; empty: the built-in default, hw-gateway/encoders.toml)"),
        Variable::int32("joints", 24, |m: &GatewayFmu| m.joints).set_i32(|m, x| m.joints = x).parameter().int_range(1, MAX_JOINTS as i32).describe("Number of joints (1..3)"),
        Variable::float64("margin", 25, |m: &GatewayFmu| m.margin).set_f64(|m, x| m.margin = x).parameter().unit("rad").min(0.0).describe("Targets stay this far inside the stops"),
        Variable::float64("max_speed", 26, |m: &GatewayFmu| m.max_speed).set_f64(|m, x| m.max_speed = x).parameter().unit("rad/s").describe("Rate limit of the targets"),
        Variable::float64("increments_per_rev", 27, |m: &GatewayFmu| m.increments_per_rev).set_f64(|m, x| m.increments_per_rev = x).parameter()
            .describe("Drive increments per joint revolution (EC45: 819200, EC90: 2560000)"),
        Variable::float64("spring_torque_limit", 28, |m: &GatewayFmu| m.spring_torque_limit).set_f64(|m, x| m.spring_torque_limit = x).parameter().unit("N.m").describe("Quick stop above this |K*delta|"),
        Variable::float64("position_mismatch_limit", 29, |m: &GatewayFmu| m.position_mismatch_limit).set_f64(|m, x| m.position_mismatch_limit = x).parameter().unit("rad")
            .describe("Quick stop when the drive position and the gear-side encoder differ by more"),
        Variable::int32("tpdo_missing_cycles", 30, |m: &GatewayFmu| m.tpdo_missing_cycles).set_i32(|m, x| m.tpdo_missing_cycles = x).parameter().int_range(1, 1000)
            .describe("Quick stop when a TPDO is missing for more cycles (1..1000)"),
        Variable::int32("encoder_missing_cycles", 31, |m: &GatewayFmu| m.encoder_missing_cycles).set_i32(|m, x| m.encoder_missing_cycles = x).parameter().int_range(1, 1000)
            .describe("Quick stop when an encoder frame is missing for more cycles (1..1000)"),
        Variable::float64("drive_bitrate", 32, |m: &GatewayFmu| m.drive_bitrate).set_f64(|m, x| m.drive_bitrate = x).parameter().unit("bit/s").range(10e3, 1e6).describe("Drive bus bitrate (bus-load budget; classic CAN 10 kbit/s .. 1 Mbit/s)"),
        Variable::float64("encoder_bitrate", 33, |m: &GatewayFmu| m.encoder_bitrate).set_f64(|m, x| m.encoder_bitrate = x).parameter().unit("bit/s").range(10e3, 1e6).describe("Encoder bus bitrate (classic CAN 10 kbit/s .. 1 Mbit/s)"),
        Variable::float64("busload_threshold", 34, |m: &GatewayFmu| m.busload_threshold).set_f64(|m, x| m.busload_threshold = x).parameter().range(0.05, 1.0)
            .describe("Refuse to start above this worst-case bus load"),
        Variable::int32("rpdo_deadline_ms", 36, |m: &GatewayFmu| m.rpdo_deadline_ms)
            .set_i32(|m, x| m.rpdo_deadline_ms = x)
            .parameter()
            .int_range(1, 60_000)
            .describe("RPDO deadline written to the drives' 0x1400:05 [ms] (1..60000): a drive without set-points for longer faults with 0x8250"),
        Variable::int32("heartbeat_ms", 37, |m: &GatewayFmu| m.heartbeat_ms)
            .set_i32(|m, x| m.heartbeat_ms = x)
            .parameter()
            .int_range(1, 10_000)
            .describe("Heartbeat period of the drives (0x1017) and of the gateway (consumed by the drives, 0x1016) [ms] (1..10000); a heartbeat is lost after 3 periods"),
        Variable::float64("cycle", 35, |m: &GatewayFmu| m.cycle).set_f64(|m, x| m.cycle = x).parameter().unit("s").range(1e-4, 0.1)
            .describe("CANopen cycle = SYNC period = interpolation period; the communication step must equal it"),
    ]);
    v
});

fn param(name: &'static str, value: f64, allowed: impl Into<String>) -> ParamError {
    ParamError {
        name,
        value,
        allowed: allowed.into(),
    }
}

impl FmuModel for GatewayFmu {
    const MODEL_IDENTIFIER: &'static str = "Gateway";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-Gateway-0.1.0-2}";
    const DESCRIPTION: &'static str = "HIL gateway: EPOS4 drives over CANopen CSP and AksIM-2 encoders over CAN, in place of the simulated joint plant";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");

    fn new() -> Self {
        let d = GatewayConfig::default();
        let j = &d.joints;
        GatewayFmu {
            drive_transport: d.drive_bus.clone(),
            encoder_transport: d.encoder_bus.clone(),
            node_ids: "1,2,3".into(),
            layout_file: String::new(),
            joints: 3,
            stop_min: [
                j[0].limits.stop_min,
                j[1].limits.stop_min,
                j[2].limits.stop_min,
            ],
            stop_max: [
                j[0].limits.stop_max,
                j[1].limits.stop_max,
                j[2].limits.stop_max,
            ],
            stiffness: [j[0].stiffness, j[1].stiffness, j[2].stiffness],
            margin: j[0].limits.margin,
            max_speed: j[0].limits.max_speed,
            increments_per_rev: j[0].increments_per_rev,
            spring_torque_limit: d.watchdog.spring_torque_limit,
            position_mismatch_limit: d.watchdog.position_mismatch_limit,
            tpdo_missing_cycles: d.watchdog.tpdo_missing_cycles as i32,
            encoder_missing_cycles: d.watchdog.encoder_missing_cycles as i32,
            drive_bitrate: d.drive_bitrate,
            encoder_bitrate: d.encoder_bitrate,
            busload_threshold: d.busload_threshold,
            rpdo_deadline_ms: i32::from(d.rpdo_deadline_ms),
            heartbeat_ms: i32::from(d.watchdog.drive_heartbeat_ms),
            cycle: d.cycle,
            theta_ctrl: [0.0; MAX_JOINTS],
            enable: true,
            fault_reset: false,
            estop: false,
            out: [JointOut::default(); MAX_JOINTS],
            fault: false,
            fault_code: 0,
            fault_text: String::new(),
            frames_rx: 0,
            frames_tx: 0,
            frames_missing: 0,
            missed_deadlines: 0,
            drive_bus_load: 0.0,
            encoder_bus_load: 0.0,
            live: Live::default(),
        }
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        if !(1..=MAX_JOINTS as i32).contains(&self.joints) {
            return Err(param("joints", f64::from(self.joints), "1..3"));
        }
        if !(1..=60_000).contains(&self.rpdo_deadline_ms) {
            return Err(param(
                "rpdo_deadline_ms",
                f64::from(self.rpdo_deadline_ms),
                "1..60000",
            ));
        }
        if !(1..=10_000).contains(&self.heartbeat_ms) {
            return Err(param(
                "heartbeat_ms",
                f64::from(self.heartbeat_ms),
                "1..10000",
            ));
        }
        for (name, v) in [
            ("tpdo_missing_cycles", self.tpdo_missing_cycles),
            ("encoder_missing_cycles", self.encoder_missing_cycles),
        ] {
            if !(1..=1000).contains(&v) {
                return Err(param(name, f64::from(v), "1..1000"));
            }
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(param("margin", self.margin, "must be finite and >= 0"));
        }
        if !(self.max_speed.is_finite() && self.max_speed > 0.0) {
            return Err(param("max_speed", self.max_speed, "must be finite and > 0"));
        }
        if !(self.spring_torque_limit > 0.0) {
            return Err(param(
                "spring_torque_limit",
                self.spring_torque_limit,
                "must be > 0",
            ));
        }
        if !(self.position_mismatch_limit > 0.0) {
            return Err(param(
                "position_mismatch_limit",
                self.position_mismatch_limit,
                "must be > 0",
            ));
        }
        if !(self.increments_per_rev > 0.0) {
            return Err(param(
                "increments_per_rev",
                self.increments_per_rev,
                "must be > 0",
            ));
        }
        for b in [
            ("drive_bitrate", self.drive_bitrate),
            ("encoder_bitrate", self.encoder_bitrate),
        ] {
            if !(b.1 >= 10e3 && b.1 <= 1e6) {
                return Err(param(b.0, b.1, "classic CAN: 10 kbit/s .. 1 Mbit/s"));
            }
        }
        for j in 0..MAX_JOINTS {
            if !(self.stop_min[j] + 2.0 * self.margin < self.stop_max[j]) {
                return Err(param(
                    "stop_max_1",
                    self.stop_max[j],
                    format!("joint {}: need stop_min + 2 margin < stop_max", j + 1),
                ));
            }
            if !(self.stiffness[j] > 0.0) {
                return Err(param(
                    "stiffness_1",
                    self.stiffness[j],
                    format!("joint {}: must be > 0", j + 1),
                ));
            }
        }
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut Context) -> Result<(), ModelError> {
        let cfg = self
            .config(ctx.resource_dir())
            .map_err(ModelError::Failed)?;
        let mut gw = Gateway::new(cfg).map_err(|e| ModelError::Failed(e.to_string()))?;
        for b in &gw.budgets {
            ctx.event(b.report());
        }
        let loads: Vec<f64> = gw.budgets.iter().map(|b| b.load()).collect();
        self.drive_bus_load = loads.first().copied().unwrap_or(0.0);
        self.encoder_bus_load = loads.get(1).copied().unwrap_or(0.0);
        gw.boot().map_err(|e| ModelError::Failed(e.to_string()))?;
        ctx.event("all drives booted and configured for CSP");
        // One SYNC exchange before the first doStep, so the outputs at the start time are
        // the measured encoder angles, Δθ and drive states (not zeros: an admittance
        // controller's first step would take q = 0, Δθ = 0 for real).
        gw.initial_exchange()
            .map_err(|e| ModelError::Failed(e.to_string()))?;
        ctx.event(format!(
            "initial SYNC exchange: {} frames in, outputs measured",
            gw.stats.cycle_rx
        ));
        self.copy_outputs(&gw);
        self.live = Live(Some(Arc::new(Mutex::new(gw))));
        Ok(())
    }

    fn do_step(&mut self, ctx: &mut Context, _t: f64, h: f64) -> Result<StepResult, ModelError> {
        if h < 0.5 * self.cycle {
            // A host's rounding remainder at the stop time: no SYNC for a sliver of a cycle.
            ctx.event(format!(
                "step {h} s is shorter than half the cycle: no CANopen cycle"
            ));
            return Ok(StepResult::Complete);
        }
        // One doStep is one SYNC cycle. A step of k whole cycles (a host that merged steps)
        // runs k cycles with the same command, with a warning; anything else is an error.
        let k = (h / self.cycle).round();
        if (h - k * self.cycle).abs() > 1e-6 * self.cycle {
            return Err(ModelError::Failed(format!(
                "communication step {h} s is not a whole number of CANopen cycles ({} s): one doStep is one SYNC cycle",
                self.cycle
            )));
        }
        if k > 1.0 {
            ctx.warn(format!(
                "communication step {h} s = {k} cycles of {} s: {k} SYNC cycles back to back",
                self.cycle
            ));
        }
        let Some(live) = self.live.0.clone() else {
            return Err(ModelError::Failed("gateway not initialized".into()));
        };
        let mut gw = live.lock().unwrap_or_else(|p| p.into_inner());
        let had_fault = gw.fault.is_some();
        for _ in 0..(k as u32).max(1) {
            gw.cycle(
                &self.theta_ctrl,
                CycleInputs {
                    enable: self.enable,
                    fault_reset: self.fault_reset,
                    estop: self.estop,
                },
            );
        }
        if !had_fault && let Some(f) = &gw.fault {
            ctx.warn(format!("quick stop: {}", f.kind.text()));
        }
        self.copy_outputs(&gw);
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(GatewayFmu);
fmu_export::model_description_tests!(GatewayFmu);
