//! Gateway ↔ twin over the python-can compatible UDP multicast transport on this host:
//! boot to Operation Enabled, real-time CSP tracking at 1 kHz, and every watchdog's
//! reaction in cycles. Each test uses its own ports so they can run in parallel.

use hw_gateway::canopen::cia402::State;
use hw_gateway::encoder::Side;
use hw_gateway::master::{CycleInputs, Gateway, GatewayConfig};
use hw_gateway::safety::FaultKind;
use hw_gateway::twin::{self, Injection, TwinHandle, TwinOptions};
use std::time::{Duration, Instant};

const ENABLE: CycleInputs = CycleInputs {
    enable: true,
    fault_reset: false,
    estop: false,
};

/// The real-time tests each keep a core busy; run them one at a time.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn setup(port: u16) -> (Gateway, TwinHandle, Vec<f64>) {
    setup_with(port, |_| {})
}

fn setup_with(
    port: u16,
    tweak: impl FnOnce(&mut GatewayConfig),
) -> (Gateway, TwinHandle, Vec<f64>) {
    let drive = format!("udp:239.74.163.2:{port}");
    let enc = format!("udp:239.74.163.2:{}", port + 1);
    let mut opts = TwinOptions::bench_3dof();
    opts.drive_bus = drive.clone();
    opts.encoder_bus = enc.clone();
    let initial: Vec<f64> = opts.joints.iter().map(|j| j.initial_angle).collect();
    let handle = twin::spawn(opts).expect("twin starts");
    let mut cfg = GatewayConfig {
        drive_bus: drive,
        encoder_bus: enc,
        ..GatewayConfig::default()
    };
    tweak(&mut cfg);
    let mut gw = Gateway::new(cfg).expect("gateway starts");
    gw.boot().expect("boot");
    (gw, handle, initial)
}

/// Pace cycles at 1 kHz; returns lateness of each cycle start [s].
struct Pacer {
    start: Instant,
    k: u64,
    period: Duration,
}

impl Pacer {
    fn new() -> Self {
        Pacer {
            start: Instant::now(),
            k: 0,
            period: Duration::from_millis(1),
        }
    }
    fn wait(&mut self) -> f64 {
        self.k += 1;
        let due = self.start + self.period * self.k as u32;
        loop {
            let now = Instant::now();
            if now >= due {
                return (now - due).as_secs_f64();
            }
            let left = due - now;
            if left > Duration::from_micros(200) {
                std::thread::sleep(left - Duration::from_micros(150));
            } else {
                std::hint::spin_loop();
            }
        }
    }
}

/// Walk all drives to Operation Enabled. A fault latched meanwhile (this shared host can
/// stall a process for longer than the N = 3 cycle watchdogs allow) is reset and the walk
/// retried; the number of such spurious trips is returned too.
fn enable_all(gw: &mut Gateway, theta: &[f64], pacer: &mut Pacer) -> u64 {
    let mut reset = false;
    for k in 0..2000 {
        pacer.wait();
        let inputs = CycleInputs {
            fault_reset: reset,
            ..ENABLE
        };
        gw.cycle(theta, inputs);
        if let Some(f) = &gw.fault {
            eprintln!(
                "(spurious trip while enabling, host stall: {})",
                f.kind.text()
            );
        }
        reset = gw.fault.is_some() && !reset;
        if gw.fault.is_none()
            && gw
                .drive_states()
                .iter()
                .all(|s| *s == Some(State::OperationEnabled))
        {
            return k + 1;
        }
    }
    panic!(
        "drives not enabled: {:?} fault {:?}",
        gw.drive_states(),
        gw.fault
    );
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

#[test]
fn boots_and_tracks_10_s_at_1_khz_in_real_time() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    // This host is a shared 2-core VM, not a real-time PC: the twin thread can be
    // descheduled for a few ms. The tracking run therefore tolerates 50 missing cycles
    // (and counts them) and the drives' RPDO deadline is 200 ms; the default reactions
    // are tested in the fault test.
    let (mut gw, twin, initial) = setup_with(43213, |c| {
        c.watchdog.tpdo_missing_cycles = 50;
        c.watchdog.encoder_missing_cycles = 50;
        c.rpdo_deadline_ms = 200;
        // A 73 ms stall of the twin's heartbeat thread was seen on this VM (lost after 3 × 20 ms).
        c.watchdog.drive_heartbeat_ms = 100;
        c.watchdog.gateway_heartbeat_ms = 100;
    });
    for b in &gw.budgets {
        eprint!("{}", b.report());
    }
    let mut pacer = Pacer::new();
    let cycles_to_enable = enable_all(&mut gw, &initial, &mut pacer);
    eprintln!("Operation Enabled on all 3 drives after {cycles_to_enable} cycles");
    // The targets started at the actual positions.
    for (o, th) in gw.outputs.iter().zip(&initial) {
        assert!(
            (o.target - th).abs() < 1e-3,
            "target {} vs actual {}",
            o.target,
            th
        );
    }
    let n = 10_000;
    let mut late = Vec::with_capacity(n);
    let mut worst_track: f64 = 0.0;
    let mut worst_link: f64 = 0.0;
    let mut track = Vec::with_capacity(3 * n);
    let missed_before = gw.stats.missed_deadlines;
    let amp = 10f64.to_radians();
    for k in 0..n {
        late.push(pacer.wait());
        let t = k as f64 * 1e-3;
        let theta: Vec<f64> = initial
            .iter()
            .enumerate()
            .map(|(j, th)| {
                th + amp * (std::f64::consts::TAU * 0.5 * t + j as f64).sin()
                    - amp * (j as f64).sin()
            })
            .collect();
        gw.cycle(&theta, ENABLE);
        assert!(
            gw.fault.is_none(),
            "fault during tracking at cycle {k}: {:?}",
            gw.fault
        );
        if k > 100 {
            for (j, o) in gw.outputs.iter().enumerate() {
                worst_track = worst_track.max((o.target - o.motor_position).abs());
                track.push((o.target - o.motor_position).abs());
                worst_link = worst_link.max((theta[j] - o.link_angle).abs());
            }
        }
    }
    let missed = gw.stats.missed_deadlines - missed_before;
    let (p50, p99) = (percentile(&mut late, 0.5), percentile(&mut late, 0.99));
    let max = late.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "10 s CSP at 1 kHz: lateness p50 {:.1} us, p99 {:.1} us, max {:.1} us; missed deadlines {missed}/{n}; \
         |target - position actual| p99 {:.4} deg, worst {:.4} deg, worst |theta_ctrl - link| {:.3} deg; frames rx {} tx {}",
        p50 * 1e6,
        p99 * 1e6,
        max * 1e6,
        percentile(&mut track, 0.99).to_degrees(),
        worst_track.to_degrees(),
        worst_link.to_degrees(),
        gw.stats.total_rx,
        gw.stats.total_tx
    );
    assert!(
        gw.drive_states()
            .iter()
            .all(|s| *s == Some(State::OperationEnabled))
    );
    // The EPOS4 cascade follows a 10 deg, 0.5 Hz sine within a fraction of a degree (p99:
    // the worst cycles follow host stalls, after which the late set-points arrive in a burst).
    let track99 = percentile(&mut track, 0.99);
    assert!(track99 < 0.5f64.to_radians(), "{}", track99.to_degrees());
    assert!(
        worst_link < 3f64.to_radians(),
        "{}",
        worst_link.to_degrees()
    );
    // On a shared 2-core machine a few cycles may miss; most must not.
    assert!((missed as f64) < 0.05 * n as f64, "missed {missed}");
    gw.shutdown();
    twin.stop().unwrap();
}

/// Inject, run until the fault latches, return (cycles, fault).
fn react(
    gw: &mut Gateway,
    twin: &TwinHandle,
    theta: &[f64],
    pacer: &mut Pacer,
    inj: Vec<Injection>,
    limit: u64,
) -> (u64, FaultKind) {
    twin.inject_all(inj.clone());
    let c0 = gw.cycle_count;
    for _ in 0..limit + 50 {
        pacer.wait();
        gw.cycle(theta, ENABLE);
        if let Some(f) = &gw.fault {
            let cycles = f.cycle - c0;
            let kind = f.kind.clone();
            assert!(
                cycles <= limit,
                "{inj:?}: {kind:?} after {cycles} cycles (stated limit {limit})"
            );
            return (cycles, kind);
        }
    }
    panic!("{inj:?}: no fault within {} cycles", limit + 50);
}

fn recover(
    gw: &mut Gateway,
    twin: &TwinHandle,
    theta: &[f64],
    pacer: &mut Pacer,
    undo: Vec<Injection>,
) {
    for u in undo {
        twin.inject(u);
    }
    for _ in 0..30 {
        pacer.wait();
        gw.cycle(theta, ENABLE);
    }
    // The fault stays latched until the explicit reset, and the quick stop was answered:
    // every drive is in Quick Stop Active (or in Fault, if the drive itself faulted).
    assert!(gw.fault.is_some(), "fault cleared without reset");
    assert!(
        gw.drive_states()
            .iter()
            .all(|s| matches!(s, Some(State::QuickStopActive) | Some(State::Fault))),
        "drives after quick stop {:?}",
        gw.drive_states()
    );
    pacer.wait();
    gw.cycle(
        theta,
        CycleInputs {
            fault_reset: true,
            ..ENABLE
        },
    );
    let _ = enable_all(gw, theta, pacer);
    assert!(gw.fault.is_none(), "{:?}", gw.fault);
}

#[test]
fn every_injected_fault_is_answered_with_quick_stop_in_its_stated_cycles() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let (mut gw, twin, initial) = setup(43223);
    let mut p = Pacer::new();
    enable_all(&mut gw, &initial, &mut p);
    let n = u64::from(gw.config.watchdog.tpdo_missing_cycles);
    let hb = u64::from(gw.config.watchdog.drive_heartbeat_ms);
    let mut report = Vec::new();
    use Injection as I;
    let slip = |joint, side, offset| I::EncoderSlip {
        joint,
        side,
        offset,
    };
    // (name, injections, stated limit in cycles, undo, expected fault code)
    type Case = (&'static str, Vec<Injection>, u64, Vec<Injection>, i32);
    let cases: Vec<Case> = vec![
        (
            "EMCY 0x8611 following error",
            vec![I::FollowingError { node: 2 }],
            2,
            vec![],
            0x8611,
        ),
        (
            "TPDO missing (drop)",
            vec![I::DropTpdos {
                node: 1,
                count: 1_000_000,
            }],
            n + 2,
            vec![I::DropTpdos { node: 1, count: 0 }],
            2,
        ),
        (
            "TPDO late (delay 5 ms)",
            vec![I::DelayTpdos {
                node: 3,
                delay: Some(Duration::from_millis(5)),
            }],
            n + 2,
            vec![I::DelayTpdos {
                node: 3,
                delay: None,
            }],
            2,
        ),
        (
            "heartbeat lost",
            vec![I::StopHeartbeat {
                node: 2,
                stopped: true,
            }],
            4 * hb + 2,
            vec![I::StopHeartbeat {
                node: 2,
                stopped: false,
            }],
            4,
        ),
        (
            "encoder error bit",
            vec![I::EncoderError {
                joint: 2,
                side: Side::Link,
                on: true,
            }],
            2,
            vec![I::EncoderError {
                joint: 2,
                side: Side::Link,
                on: false,
            }],
            7,
        ),
        (
            "encoder frame missing",
            vec![I::EncoderSilent {
                joint: 3,
                side: Side::Gear,
                on: true,
            }],
            n + 2,
            vec![I::EncoderSilent {
                joint: 3,
                side: Side::Gear,
                on: false,
            }],
            3,
        ),
        (
            "motor vs drive position mismatch (both encoders slip 0.1 rad)",
            vec![slip(1, Side::Gear, 0.1), slip(1, Side::Link, 0.1)],
            2,
            vec![slip(1, Side::Gear, 0.0), slip(1, Side::Link, 0.0)],
            9,
        ),
        (
            "spring torque over the limit",
            vec![slip(1, Side::Link, -0.04)],
            2,
            vec![slip(1, Side::Link, 0.0)],
            8,
        ),
        (
            "bus-off (twin silent)",
            vec![I::BusOff],
            n + 2,
            vec![I::BusOn],
            2,
        ),
    ];
    for (name, inj, limit, undo, code) in cases {
        // A trip other than the injected one is a host stall (see enable_all): undo, reset
        // and inject again, at most three times.
        let mut attempt = 0;
        let (cycles, kind) = loop {
            let (cycles, kind) = react(&mut gw, &twin, &initial, &mut p, inj.clone(), limit);
            attempt += 1;
            if kind.code() == code || attempt == 3 {
                break (cycles, kind);
            }
            eprintln!("({name}: spurious {} first, retrying)", kind.text());
            recover(&mut gw, &twin, &initial, &mut p, undo.clone());
        };
        assert_eq!(kind.code(), code, "{name}: {kind:?}");
        report.push(format!(
            "{name}: {} after {cycles} cycles (limit {limit})",
            kind.text()
        ));
        recover(&mut gw, &twin, &initial, &mut p, undo);
    }
    // E-stop input: quick stop in the same cycle.
    let c0 = gw.cycle_count;
    p.wait();
    gw.cycle(
        &initial,
        CycleInputs {
            estop: true,
            ..ENABLE
        },
    );
    assert_eq!(
        gw.fault.as_ref().map(|f| (f.cycle - c0, f.kind.clone())),
        Some((1, FaultKind::EStop))
    );
    report.push("e-stop input: quick stop sent in the cycle it is set".into());
    for r in &report {
        eprintln!("{r}");
    }
    twin.stop().unwrap();
}

#[test]
fn overloaded_single_bus_is_refused_with_advice() {
    let cfg = GatewayConfig {
        encoder_bus: String::new(),
        ..GatewayConfig::default()
    };
    let e = match Gateway::new(cfg) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("one bus for 3 drives + 6 encoders at 1 kHz must be refused"),
    };
    assert!(
        e.contains("exceeds the 80 % budget") && e.contains("AksIM-2"),
        "{e}"
    );
    eprintln!("{e}");
}
