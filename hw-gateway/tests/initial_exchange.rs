//! The SYNC exchange at the end of initialization (the Gateway FMU's
//! `ExitInitializationMode`): before the first cycle the outputs are the twin's measured
//! encoder readings and drive states, not zeros. On in-process buses (the twin's physics
//! advances one SYNC period per SYNC, whenever it comes, so no real time is needed).

use arm_dynamics::{Arm, ArmInputs, ArmModel, ArmParams};
use hw_gateway::canopen::cia402::State;
use hw_gateway::encoder::{EncoderLayout, Side};
use hw_gateway::frame::Frame;
use hw_gateway::master::{Gateway, GatewayConfig};
use hw_gateway::transport::{self, CanBus};
use hw_gateway::twin::{self, Injection, TwinHandle, TwinOptions};
use std::f64::consts::TAU;
use std::time::Duration;

/// A twin of the 3-dof bench (with the arm, links at `q0`) and a booted gateway on the
/// in-process buses `name-*`; plus a third member of the encoder bus that hears every
/// AksIM-2 frame the twin sends.
fn booted(
    name: &str,
    inject: Option<Injection>,
) -> (Gateway, TwinHandle, Box<dyn CanBus>, Vec<f64>) {
    let drive = format!("memory:{name}-drive");
    let enc = format!("memory:{name}-encoder");
    let mut opts = TwinOptions::bench_3dof();
    opts.drive_bus = drive.clone();
    opts.encoder_bus = enc.clone();
    let q0: Vec<f64> = opts.joints.iter().map(|j| j.initial_angle).collect();
    let handle = twin::spawn(opts).expect("twin starts");
    if let Some(i) = inject {
        handle.inject(i);
    }
    let listener = transport::open(&enc).unwrap();
    let cfg = GatewayConfig {
        drive_bus: drive.clone(),
        encoder_bus: enc.clone(),
        ..GatewayConfig::default()
    };
    let budgets = cfg.budgets();
    let mut gw = Gateway::with_buses(
        cfg,
        transport::open(&drive).unwrap(),
        Some(transport::open(&enc).unwrap()),
        budgets,
    );
    gw.boot().expect("boot");
    (gw, handle, listener, q0)
}

/// Every frame waiting on `bus`.
fn drain(bus: &mut Box<dyn CanBus>) -> Vec<Frame> {
    let mut v = Vec::new();
    while let Some(f) = bus.recv(Duration::from_millis(20)).unwrap() {
        v.push(f);
    }
    v
}

#[test]
fn outputs_before_the_first_cycle_are_the_twins_encoder_readings() {
    let (mut gw, twin, mut listener, q0) = booted("initial-exchange", None);
    // Before the fix a booted gateway reported link_angle = delta = 0 until its first cycle.
    assert!(
        drain(&mut listener).is_empty(),
        "no encoder frame before a SYNC"
    );
    gw.initial_exchange().expect("initial exchange");
    let frames = drain(&mut listener);
    assert_eq!(frames.len(), 6, "one frame per AksIM-2 for the one SYNC");
    let layout = EncoderLayout::default_3dof();
    let chain = kinematics::Builtin::ThreeDof.chain();
    let mut arm = Arm::new(
        ArmModel::new(&chain, ArmParams::defaults_for(&chain)).unwrap(),
        &q0,
        &[0.0; 3],
    );
    arm.step(&ArmInputs::default(), gw.config.cycle);
    let expected = arm.state().q;
    for (j, o) in gw.outputs.iter().enumerate() {
        let reading = |side: Side| {
            let k = layout.of(j + 1, side).unwrap();
            let e = &layout.encoder[k];
            let sample = frames
                .iter()
                .find_map(|f| e.decode(f, None))
                .expect("frame sent");
            (sample.angle, TAU / f64::from(e.counts()))
        };
        let (gear, tick_g) = reading(Side::Gear);
        let (link, tick_l) = reading(Side::Link);
        eprintln!(
            "joint {}: link {:.5} deg (start {:.5}), gear {:.5} deg, delta {:.2e} rad, {:?}",
            j + 1,
            o.link_angle.to_degrees(),
            q0[j].to_degrees(),
            o.gear_angle.to_degrees(),
            o.delta,
            o.state
        );
        // Exactly what the twin put on the wire for this SYNC.
        assert_eq!(o.gear_angle, gear, "joint {}", j + 1);
        assert_eq!(o.link_angle, link, "joint {}", j + 1);
        assert_eq!(o.delta, gear - link);
        assert_eq!(o.sensed_torque, gw.config.joints[j].stiffness * o.delta);
        // And that is the physics: the arm released from rest at q0 with relaxed springs
        // (motors at ratio·q0) sags under gravity for one SYNC period; its first 1 ms
        // with no spring torque predicts the link angle within the quantisation (the
        // spring torque that builds up over the step, K·1e-5 rad, changes it by ~1 %).
        let sag = expected[j] - q0[j];
        assert!(
            (o.link_angle - expected[j]).abs() < tick_l + 0.05 * sag.abs(),
            "joint {}: link {} vs the arm's {} (q0 {})",
            j + 1,
            o.link_angle,
            expected[j],
            q0[j]
        );
        assert!(
            (o.gear_angle - q0[j]).abs() < tick_g,
            "the motor has not moved"
        );
        assert!((o.delta - (o.gear_angle - expected[j])).abs() < tick_l + 0.05 * sag.abs());
        // The drive answered the SYNC: its state and position actual are known.
        assert_eq!(o.state, Some(State::SwitchOnDisabled));
        let inc = gw.config.joints[j].to_increments(q0[j]);
        assert!((o.position_increments - inc).abs() <= 2, "joint {}", j + 1);
    }
    assert!(gw.fault.is_none(), "{:?}", gw.fault);
    assert_eq!(gw.cycle_count, 1);
    assert_eq!(gw.stats.missed_deadlines, 0);
    twin.stop().unwrap();
}

#[test]
fn a_silent_encoder_fails_the_initial_exchange_naming_it() {
    let silent = Injection::EncoderSilent {
        joint: 2,
        side: Side::Link,
        on: true,
    };
    let (mut gw, twin, _listener, _) = booted("initial-exchange-silent", Some(silent));
    let err = gw.initial_exchange().unwrap_err().to_string();
    assert!(
        err.contains("missing AksIM-2 joint 2 Link 0x113"),
        "error names the frame: {err}"
    );
    assert!(!err.contains("0x111"), "only the silent one: {err}");
    assert_eq!(gw.cycle_count, 3, "three tries");
    twin.stop().unwrap();
}

#[test]
fn the_initial_exchange_needs_a_boot() {
    let cfg = GatewayConfig {
        drive_bus: "memory:initial-exchange-unbooted".into(),
        encoder_bus: String::new(),
        ..GatewayConfig::default()
    };
    let budgets = cfg.budgets();
    let mut gw = Gateway::with_buses(
        cfg,
        transport::open("memory:initial-exchange-unbooted").unwrap(),
        None,
        budgets,
    );
    let err = gw.initial_exchange().unwrap_err().to_string();
    assert!(err.contains("before the boot"), "{err}");
}
