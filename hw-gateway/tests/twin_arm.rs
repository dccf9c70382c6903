//! The twin's links are the 3-dof arm (`arm-dynamics`, the ArmDynamics FMU's defaults):
//! statics checked through the gateway, on an in-process bus (no real time needed: the
//! twin's physics advances one SYNC period per SYNC, whenever it comes).

use arm_dynamics::{ArmModel, ArmParams};
use hw_gateway::canopen::cia402::State;
use hw_gateway::master::{CycleInputs, Gateway, GatewayConfig, JointOutputs};
use hw_gateway::transport;
use hw_gateway::twin::{self, TwinOptions};

const ENABLE: CycleInputs = CycleInputs {
    enable: true,
    fault_reset: false,
    estop: false,
};

/// Boot a gateway against a twin on the in-process buses `name-*`, enable, hold the
/// initial targets for `seconds` of SYNC periods and return the last outputs.
fn hold(name: &str, arm: bool, seconds: f64) -> (Vec<f64>, Vec<JointOutputs>) {
    let drive = format!("memory:{name}-drive");
    let enc = format!("memory:{name}-encoder");
    let mut opts = TwinOptions::bench_3dof();
    opts.drive_bus = drive.clone();
    opts.encoder_bus = enc.clone();
    opts.arm = arm;
    let q0: Vec<f64> = opts.joints.iter().map(|j| j.initial_angle).collect();
    let handle = twin::spawn(opts).expect("twin starts");
    // This test is about statics, not timing: on a loaded machine the twin's thread can
    // miss the 0.8 ms reply window for a few cycles in a row (it failed 2 of 5 runs at load
    // average 4–6 with TpdoMissing), so the frame watchdogs get a wide margin here. The
    // default budgets are tested where timing is the point: `gateway_twin_udp.rs` injects
    // each fault (dropped and late TPDOs, lost heartbeat, …) against them.
    let mut cfg = GatewayConfig {
        drive_bus: drive.clone(),
        encoder_bus: enc.clone(),
        ..GatewayConfig::default()
    };
    cfg.watchdog.tpdo_missing_cycles = 200;
    cfg.watchdog.encoder_missing_cycles = 200;
    cfg.watchdog.drive_heartbeat_ms = 100;
    let budgets = cfg.budgets();
    let mut gw = Gateway::with_buses(
        cfg,
        transport::open(&drive).unwrap(),
        Some(transport::open(&enc).unwrap()),
        budgets,
    );
    gw.boot().expect("boot");
    let cycles = (seconds / 1e-3).round() as usize;
    for _ in 0..cycles {
        gw.cycle(&q0, ENABLE);
        assert!(gw.fault.is_none(), "{:?}", gw.fault);
    }
    assert!(
        gw.drive_states()
            .iter()
            .all(|s| *s == Some(State::OperationEnabled))
    );
    let out = gw.outputs.clone();
    handle.stop().unwrap();
    (q0, out)
}

/// Holding the start pose, the springs carry the arm's weight: in equilibrium the spring
/// torque equals g(q) of the arm at the link angles (M q̈ = τ_spring − g(q) with q̇ = 0),
/// and the sensed torque K·Δθ reads it. A twin with free loads (no arm) reads ~0 there.
#[test]
fn springs_carry_the_arms_gravity_torque_at_rest() {
    let (q0, out) = hold("twin-arm-statics", true, 3.0);
    let chain = kinematics::Builtin::ThreeDof.chain();
    let model = ArmModel::new(&chain, ArmParams::defaults_for(&chain)).unwrap();
    let q: Vec<f64> = out.iter().map(|o| o.link_angle).collect();
    let g = model.gravity_torques(&q);
    assert!(
        g.iter().any(|t| t.abs() > 2.0),
        "the start pose loads the springs: {g:?}"
    );
    for j in 0..3 {
        let sensed = out[j].sensed_torque;
        eprintln!(
            "joint {}: link {:.3} deg (start {:.3}), sensed {sensed:.3} N.m, g(q) {:.3} N.m",
            j + 1,
            q[j].to_degrees(),
            q0[j].to_degrees(),
            g[j]
        );
        // Measured within 0.004 N·m; 2 % + 0.02 N·m allows for the sensed torque being the
        // configured K times the 18/20-bit encoders' Δθ (a 20-bit tick is 6e-6 rad, 6 mN·m
        // at 1073 N·m/rad) and for the arm's residual creep after 3 s.
        assert!(
            (sensed - g[j]).abs() < 0.02 * g[j].abs() + 0.02,
            "joint {}: sensed {sensed} vs g(q) {}",
            j + 1,
            g[j]
        );
    }
    let (_, free) = hold("twin-free-statics", false, 0.5);
    for (j, o) in free.iter().enumerate() {
        assert!(
            o.sensed_torque.abs() < 0.1,
            "joint {}: free load {}",
            j + 1,
            o.sensed_torque
        );
    }
}
