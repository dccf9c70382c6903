//! The bench twin: EPOS4 nodes and AksIM-2 boards on a CAN transport, so the gateway (or
//! python-canopen, or a python-can tool) can be run without the bench.
//!
//! Each node has an NMT slave (boot-up, heartbeat producer 0x1017, heartbeat consumer
//! 0x1016), an SDO server over the objects the gateway configures (and python-canopen's
//! `BaseNode402` uses: 0x6040/0x6041 by SDO too), the CiA 402 device state machine,
//! SYNC-driven PDOs (RPDO1 applied at the SYNC after it, TPDO1 on every SYNC, TPDO2 on
//! every n-th per 0x1801:02), and CSP following through the same physics as the FMUs: the
//! EPOS4 cascade of `exo-control::epos4` driving the `sea-physics` drivetrain (EC45 +
//! CSD-17-2A-100 + the joint's FSJ45 spring). The springs drive the links of the 3-dof
//! spherical chain as the simulated systems' ArmDynamics FMU integrates them (`arm-dynamics`
//! with [`ArmParams::defaults_for`]: gravity, the 3 kg tip load, viscous friction, the
//! Table 2.14 stops), so the twin answers a gateway as the simulated `exo-3dof-*` systems'
//! plant does; with fewer than three joints (or `--no-arm`) each spring drives a free load.
//! Motors start at ratio·q0 with the link at q0, so the springs start relaxed (as the
//! system generator sets `initial_angle` and `initial_q`). After each SYNC the joint's
//! AksIM-2 board sends the gear- and link-side angles on the encoder bus with the layout.
//!
//! Drive-side safety as EPOS4 does it: following error beyond 0x6065 → EMCY 0x8611 and
//! Fault; target outside 0x607D → 0x8A82; gateway heartbeat missing → 0x8130; no RPDO
//! within 0x1400:05 → 0x8250. Fault injection: [`Injection`].

use crate::canopen::cia402::{self, State, sw};
use crate::canopen::emcy::Emcy;
use crate::canopen::nmt::{self, NmtCommand, NmtState};
use crate::canopen::pdo::{Rpdo1, Tpdo1, Tpdo2};
use crate::canopen::sdo::{AbortCode, ObjectDictionary, SdoServer};
use crate::canopen::{cob, is_sync, split_cob};
use crate::encoder::{EncoderLayout, Side};
use crate::frame::Frame;
use crate::transport::{self, CanBus};
use arm_dynamics::{Arm, ArmInputs, ArmModel, ArmParams};
use exo_control::epos4::{DriveMotor, Epos4, Epos4Inputs, Epos4Params};
use sea_physics::{
    Drivetrain, DrivetrainParams, LoadParams, MotorState, SpringParams, SpringPreset,
};
use std::collections::{BTreeMap, VecDeque};
use std::f64::consts::TAU;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// One simulated joint.
#[derive(Debug, Clone)]
pub struct TwinJoint {
    pub node: u8,
    pub initial_angle: f64,
    pub increments_per_rev: f64,
    pub zero_increments: i32,
    pub rated_current: f64,
    pub drivetrain: DrivetrainParams,
}

/// What the twin simulates and where.
#[derive(Debug, Clone)]
pub struct TwinOptions {
    pub drive_bus: String,
    /// "" = the drive bus.
    pub encoder_bus: String,
    pub joints: Vec<TwinJoint>,
    pub layout: EncoderLayout,
    /// Stop after this long (None: until stopped).
    pub duration: Option<Duration>,
    /// Injections applied at start (the CLI's `--fault`), each with its delay.
    pub scheduled: Vec<(Duration, Injection)>,
    pub verbose: bool,
    /// Couple the links through the 3-dof arm (only with exactly three joints; otherwise
    /// each spring drives a free load).
    pub arm: bool,
    /// The drives' position-loop gain Kp_p \[1/s\] (None: the EPOS4 EC45 default). A
    /// real EPOS4 keeps its tuned gains in its own memory, so the gateway does not write
    /// them; the twin takes them here to match a simulated system's Drive `position_kp`.
    pub position_kp: Option<f64>,
}

impl TwinOptions {
    /// The 3-dof bench: nodes 1..3, FSJ45A01..03 springs, joints starting mid-range of
    /// the Table 2.14 stops, the default buses and encoder layout.
    pub fn bench_3dof() -> Self {
        let presets = [
            SpringPreset::Fsj45a01,
            SpringPreset::Fsj45a02,
            SpringPreset::Fsj45a03,
        ];
        let initial = [-9.0f64, 88.0, 40.0];
        TwinOptions {
            drive_bus: "udp:239.74.163.2:43113".into(),
            encoder_bus: "udp:239.74.163.2:43114".into(),
            joints: (0..3)
                .map(|i| TwinJoint {
                    node: i as u8 + 1,
                    initial_angle: initial[i].to_radians(),
                    increments_per_rev: 819_200.0,
                    zero_increments: 0,
                    rated_current: 3.96,
                    drivetrain: DrivetrainParams {
                        spring: SpringParams::preset(presets[i]),
                        ..DrivetrainParams::ec45_spt1p(LoadParams::free())
                    },
                })
                .collect(),
            layout: EncoderLayout::default_3dof(),
            duration: None,
            scheduled: Vec::new(),
            verbose: false,
            arm: true,
            position_kp: None,
        }
    }
}

/// A fault to inject.
#[derive(Debug, Clone, PartialEq)]
pub enum Injection {
    /// Drop the next `count` TPDOs of `node` (TPDO1 and TPDO2).
    DropTpdos {
        node: u8,
        count: u32,
    },
    /// Delay every TPDO of `node` by `delay` (None: stop delaying).
    DelayTpdos {
        node: u8,
        delay: Option<Duration>,
    },
    /// Stop (true) or resume (false) `node`'s heartbeat.
    StopHeartbeat {
        node: u8,
        stopped: bool,
    },
    /// Make `node` report a following error (EMCY 0x8611, Fault).
    FollowingError {
        node: u8,
    },
    /// Set (or clear) the error bit of a joint's encoder.
    EncoderError {
        joint: usize,
        side: Side,
        on: bool,
    },
    /// Drop a joint's encoder frames (or resume).
    EncoderSilent {
        joint: usize,
        side: Side,
        on: bool,
    },
    /// The whole twin goes bus-off: no frame leaves it until `BusOn`.
    BusOff,
    BusOn,
    /// Add `offset` \[rad\] to a joint's encoder reading (sensor slip on its shaft).
    EncoderSlip {
        joint: usize,
        side: Side,
        offset: f64,
    },
    /// Apply an external torque on a joint's link (N·m), e.g. to trip the torque limit.
    ExternalTorque {
        joint: usize,
        torque: f64,
    },
}

impl Injection {
    /// Parse the CLI form: `drop:NODE:COUNT`, `delay:NODE:MS`, `heartbeat:NODE`,
    /// `following:NODE`, `encoder-error:JOINT:gear|link`, `bus-off`.
    pub fn parse(s: &str) -> Result<Injection, String> {
        let p: Vec<&str> = s.split(':').collect();
        let num = |i: usize| -> Result<u64, String> {
            p.get(i)
                .ok_or_else(|| format!("fault `{s}`: missing field {i}"))?
                .parse()
                .map_err(|_| format!("fault `{s}`: field {i} is not a number"))
        };
        let side = |i: usize| match p.get(i).copied() {
            Some("gear") => Ok(Side::Gear),
            Some("link") => Ok(Side::Link),
            _ => Err(format!("fault `{s}`: expected gear or link")),
        };
        Ok(match p[0] {
            "drop" => Injection::DropTpdos {
                node: num(1)? as u8,
                count: num(2)? as u32,
            },
            "delay" => Injection::DelayTpdos {
                node: num(1)? as u8,
                delay: Some(Duration::from_millis(num(2)?)),
            },
            "heartbeat" => Injection::StopHeartbeat {
                node: num(1)? as u8,
                stopped: true,
            },
            "following" => Injection::FollowingError {
                node: num(1)? as u8,
            },
            "encoder-error" => Injection::EncoderError {
                joint: num(1)? as usize,
                side: side(2)?,
                on: true,
            },
            "bus-off" => Injection::BusOff,
            other => {
                return Err(format!(
                    "unknown fault kind `{other}` (drop, delay, heartbeat, following, encoder-error, bus-off)"
                ));
            }
        })
    }
}

struct Node {
    joint: TwinJoint,
    nmt: NmtState,
    state: State,
    prev_cw: u16,
    pending: Option<Rpdo1>,
    target_inc: i32,
    od: BTreeMap<(u16, u8), Vec<u8>>,
    sdo: SdoServer,
    physics: Drivetrain,
    drive: Epos4,
    last_hb: Instant,
    last_rpdo: Option<Instant>,
    last_gw_hb: Option<Instant>,
    syncs: u64,
    hb_stopped: bool,
    drop_tpdo: u32,
    delay: Option<Duration>,
    force_fe: bool,
    current: f64,
    external_torque: f64,
}

fn u(v: &[u8]) -> u64 {
    v.iter().rev().fold(0u64, |a, &b| (a << 8) | u64::from(b))
}

impl Node {
    fn new(joint: TwinJoint, position_kp: Option<f64>) -> Result<Node, String> {
        let n = joint.node;
        let mut physics = Drivetrain::new(joint.drivetrain.clone()).map_err(|e| e.to_string())?;
        let ratio = joint.drivetrain.gear.ratio;
        physics.motor.set_state(MotorState {
            angle: joint.initial_angle * ratio,
            ..Default::default()
        });
        let mut ls = *physics.load.state();
        ls.angle = joint.initial_angle;
        physics.load.set_state(ls);
        physics.initialize();
        let mut p = Epos4Params::for_motor(DriveMotor::Ec45);
        p.increments_per_revolution = joint.increments_per_rev;
        p.min_position = -1e3;
        p.max_position = 1e3;
        p.following_error_window = 1e3;
        if let Some(kp) = position_kp {
            p.position_kp = kp;
        }
        let drive = Epos4::new(p).map_err(|e| e.to_string())?;
        let mut od = BTreeMap::new();
        let mut put = |i: u16, s: u8, v: &[u8]| {
            od.insert((i, s), v.to_vec());
        };
        put(0x1000, 0, &0x0002_0192u32.to_le_bytes());
        put(0x1001, 0, &[0]);
        put(0x1005, 0, &0x80u32.to_le_bytes());
        put(0x1006, 0, &1000u32.to_le_bytes());
        put(0x1008, 0, b"EPOS4 twin (exocosim)");
        put(0x1014, 0, &(0x80u32 + u32::from(n)).to_le_bytes());
        put(0x1016, 0, &[1]);
        put(0x1016, 1, &0u32.to_le_bytes());
        put(0x1017, 0, &0u16.to_le_bytes());
        put(0x1018, 0, &[4]);
        put(0x1018, 1, &0xFBu32.to_le_bytes());
        put(0x1018, 2, &0x6505_0000u32.to_le_bytes());
        put(0x1018, 3, &1u32.to_le_bytes());
        put(0x1018, 4, &u32::from(n).to_le_bytes());
        for (comm, map, cobid, ttype, entries) in [
            (0x1400u16, 0x1600u16, 0x200 + u32::from(n), 0xFFu8, 2u8),
            (0x1800, 0x1A00, 0x180 + u32::from(n), 0xFF, 2),
            (0x1801, 0x1A01, 0x280 + u32::from(n), 0xFF, 3),
        ] {
            put(comm, 0, &[5]);
            put(comm, 1, &cobid.to_le_bytes());
            put(comm, 2, &[ttype]);
            put(comm, 3, &0u16.to_le_bytes());
            put(comm, 5, &0u16.to_le_bytes());
            put(map, 0, &[0]);
            for s in 1..=entries.max(4) {
                put(map, s, &0u32.to_le_bytes());
            }
        }
        put(0x603F, 0, &0u16.to_le_bytes());
        put(0x605A, 0, &6i16.to_le_bytes());
        put(0x6060, 0, &[0]);
        put(0x6065, 0, &20_000u32.to_le_bytes());
        put(
            0x6075,
            0,
            &((joint.rated_current * 1e3) as u32).to_le_bytes(),
        );
        put(0x607D, 0, &[2]);
        put(0x607D, 1, &i32::MIN.to_le_bytes());
        put(0x607D, 2, &i32::MAX.to_le_bytes());
        put(0x60C2, 0, &[2]);
        put(0x60C2, 1, &[1]);
        put(0x60C2, 2, &[(-3i8) as u8]);
        let now = Instant::now();
        let mut node = Node {
            target_inc: 0,
            joint,
            nmt: NmtState::BootUp,
            state: State::SwitchOnDisabled,
            prev_cw: 0,
            pending: None,
            od,
            sdo: SdoServer::new(n),
            physics,
            drive,
            last_hb: now,
            last_rpdo: None,
            last_gw_hb: None,
            syncs: 0,
            hb_stopped: false,
            drop_tpdo: 0,
            delay: None,
            force_fe: false,
            current: 0.0,
            external_torque: 0.0,
        };
        node.target_inc = node.position();
        Ok(node)
    }

    fn ratio(&self) -> f64 {
        self.joint.drivetrain.gear.ratio
    }

    /// Position actual 0x6064 from the motor encoder.
    fn position(&self) -> i32 {
        let joint = self.physics.motor.state().angle / self.ratio();
        ((joint * self.joint.increments_per_rev / TAU).round() as i64
            + i64::from(self.joint.zero_increments))
        .clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32
    }

    fn inc_to_rad(&self, inc: i32) -> f64 {
        (i64::from(inc) - i64::from(self.joint.zero_increments)) as f64 * TAU
            / self.joint.increments_per_rev
    }

    fn statusword(&self) -> u16 {
        let mut s = self.state.statusword_bits() | sw::REMOTE;
        if self.state == State::OperationEnabled {
            s |= sw::FOLLOWS_COMMAND;
        }
        s
    }

    fn get_u(&self, i: u16, s: u8) -> u64 {
        self.od.get(&(i, s)).map(|v| u(v)).unwrap_or(0)
    }

    fn apply_controlword(&mut self, c: u16) {
        let holds = matches!(self.get_u(0x605A, 0) as i16, 5..=8);
        let before = self.state;
        self.state = cia402::device_transition(self.state, self.prev_cw, c, holds);
        self.prev_cw = c;
        if self.state != before {
            if self.state == State::OperationEnabled || self.state == State::QuickStopActive {
                // CSP starts from (and quick stop holds) the actual position.
                if before != State::OperationEnabled || self.state == State::QuickStopActive {
                    self.target_inc = self.position();
                }
            }
            if before == State::Fault {
                self.od.insert((0x603F, 0), 0u16.to_le_bytes().to_vec());
                self.force_fe = false;
            }
        }
        self.od.insert((0x6040, 0), c.to_le_bytes().to_vec());
    }

    /// Enter Fault with an EMCY.
    fn fault(&mut self, code: u16, out: &mut Vec<Frame>) {
        if matches!(self.state, State::Fault | State::FaultReactionActive) {
            return;
        }
        self.state = State::Fault;
        self.od.insert((0x603F, 0), code.to_le_bytes().to_vec());
        out.push(
            Emcy {
                node: self.joint.node,
                code,
                register: 0x01 | if code >> 8 == 0x81 { 0x10 } else { 0x20 },
                manufacturer: [0; 5],
            }
            .frame(),
        );
    }

    fn powered(&self) -> bool {
        matches!(self.state, State::OperationEnabled | State::QuickStopActive)
    }

    /// One SYNC: apply the RPDO, step the physics over the SYNC period, check limits.
    ///
    /// `free_load`: the spring drives the node's own free load (no arm); with the arm the
    /// external torque is applied on the arm instead and the load state is the arm's.
    fn on_sync(&mut self, out: &mut Vec<Frame>, free_load: bool) {
        self.syncs += 1;
        if let Some(r) = self.pending.take() {
            self.apply_controlword(r.controlword);
            if self.state == State::OperationEnabled {
                self.target_inc = r.target;
            }
        }
        let h = (self.get_u(0x1006, 0) as f64 * 1e-6).clamp(1e-4, 0.1);
        if self.state == State::OperationEnabled {
            let lo = self.get_u(0x607D, 1) as u32 as i32;
            let hi = self.get_u(0x607D, 2) as u32 as i32;
            if self.target_inc < lo || self.target_inc > hi {
                self.fault(0x8A82, out);
            }
        }
        let m = *self.physics.motor.state();
        let inputs = Epos4Inputs {
            target: self.inc_to_rad(self.target_inc),
            motor_angle: m.angle,
            motor_speed: m.speed,
        };
        self.current = if self.powered() {
            self.drive.outputs(&inputs).current_command
        } else {
            0.0
        };
        if self.powered() {
            self.drive.step(&inputs, h);
        } else {
            self.drive =
                Epos4::new(self.drive.params().clone()).unwrap_or_else(|_| self.drive.clone());
        }
        // An external torque on the link enters as a load-state nudge: integrate it on
        // the load's speed over the step (free load inertia).
        if free_load && self.external_torque != 0.0 {
            let mut ls = *self.physics.load.state();
            ls.speed += self.external_torque / self.physics.load.params().inertia() * h;
            self.physics.load.set_state(ls);
        }
        self.physics.step(self.current, h);
        let fe = i64::from(self.target_inc) - i64::from(self.position());
        self.od
            .insert((0x60F4, 0), (fe as i32).to_le_bytes().to_vec());
        if self.state == State::OperationEnabled
            && (self.force_fe || fe.unsigned_abs() > self.get_u(0x6065, 0))
        {
            self.fault(0x8611, out);
        }
    }

    fn tpdos(&self) -> Vec<Frame> {
        let mut v = Vec::new();
        let n = self.joint.node;
        if self.get_u(0x1800, 1) & 0x8000_0000 == 0 && self.get_u(0x1800, 2) as u8 <= 240 {
            v.push(
                Tpdo1 {
                    statusword: self.statusword(),
                    position: self.position(),
                }
                .frame(n),
            );
        }
        let every = self.get_u(0x1801, 2).max(1);
        if self.get_u(0x1801, 1) & 0x8000_0000 == 0
            && every <= 240
            && self.syncs.is_multiple_of(every)
        {
            let o = self.physics.outputs();
            let rpm = o.motor.speed * 30.0 / std::f64::consts::PI;
            let permille = |x: f64| (x * 1e3).round().clamp(-32768.0, 32767.0) as i16;
            let kt = self.joint.drivetrain.motor.torque_constant;
            v.push(
                Tpdo2 {
                    velocity: rpm.round() as i32,
                    current_permille: permille(o.motor.current / self.joint.rated_current),
                    torque_permille: permille(
                        o.motor.current * kt / (self.joint.rated_current * kt),
                    ),
                }
                .frame(n),
            );
        }
        v
    }
}

impl ObjectDictionary for Node {
    fn read(&mut self, index: u16, sub: u8) -> Result<Vec<u8>, AbortCode> {
        match (index, sub) {
            (0x6041, 0) => return Ok(self.statusword().to_le_bytes().to_vec()),
            (0x6064, 0) => return Ok(self.position().to_le_bytes().to_vec()),
            (0x6061, 0) => return Ok(vec![self.get_u(0x6060, 0) as u8]),
            (0x607A, 0) => return Ok(self.target_inc.to_le_bytes().to_vec()),
            (0x606C, 0) => {
                let rpm = self.physics.motor.state().speed * 30.0 / std::f64::consts::PI;
                return Ok((rpm.round() as i32).to_le_bytes().to_vec());
            }
            _ => {}
        }
        if let Some(v) = self.od.get(&(index, sub)) {
            return Ok(v.clone());
        }
        Err(if self.od.keys().any(|(i, _)| *i == index) {
            AbortCode::NO_SUBINDEX
        } else {
            AbortCode::NO_OBJECT
        })
    }

    fn write(&mut self, index: u16, sub: u8, data: &[u8]) -> Result<(), AbortCode> {
        match (index, sub) {
            (
                0x1000 | 0x1001 | 0x1008 | 0x1018 | 0x6041 | 0x6061 | 0x6064 | 0x606C | 0x60F4
                | 0x603F,
                _,
            ) => {
                return Err(AbortCode::READ_ONLY);
            }
            (0x6040, 0) if data.len() == 2 => {
                self.apply_controlword(u(data) as u16);
                return Ok(());
            }
            (0x607A, 0) if data.len() == 4 => {
                self.target_inc = u(data) as u32 as i32;
                return Ok(());
            }
            (0x6060, 0) if data.len() == 1 && data[0] != 8 && data[0] != 0 => {
                return Err(AbortCode::VALUE_RANGE);
            }
            _ => {}
        }
        let Some(old) = self.od.get(&(index, sub)) else {
            return Err(if self.od.keys().any(|(i, _)| *i == index) {
                AbortCode::NO_SUBINDEX
            } else {
                AbortCode::NO_OBJECT
            });
        };
        if old.len() != data.len() {
            return Err(AbortCode::LENGTH);
        }
        self.od.insert((index, sub), data.to_vec());
        Ok(())
    }
}

/// A handle on a running twin.
pub struct TwinHandle {
    inject: Arc<Mutex<Vec<Injection>>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<Result<(), String>>>,
}

impl TwinHandle {
    pub fn inject(&self, i: Injection) {
        self.inject
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(i);
    }
    /// Several injections applied in the same twin iteration.
    pub fn inject_all(&self, v: Vec<Injection>) {
        self.inject
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .extend(v);
    }
    pub fn stop(mut self) -> Result<(), String> {
        self.stop.store(true, Ordering::SeqCst);
        self.thread
            .take()
            .map(|t| {
                t.join()
                    .unwrap_or_else(|_| Err("twin thread panicked".into()))
            })
            .unwrap_or(Ok(()))
    }
}

impl Drop for TwinHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The twin itself.
pub struct Twin {
    options: TwinOptions,
    drive_bus: Box<dyn CanBus>,
    encoder_bus: Option<Box<dyn CanBus>>,
    nodes: Vec<Node>,
    /// The links (None: free loads).
    arm: Option<Arm>,
    delayed: VecDeque<(Instant, Frame)>,
    enc_error: Vec<bool>,
    enc_silent: Vec<bool>,
    enc_offset: Vec<f64>,
    bus_off: bool,
    pub frames_rx: u64,
    pub frames_tx: u64,
}

impl Twin {
    pub fn new(options: TwinOptions) -> Result<Twin, String> {
        options.layout.validate().map_err(|e| e.to_string())?;
        let drive_bus = transport::open(&options.drive_bus).map_err(|e| e.to_string())?;
        let encoder_bus =
            if options.encoder_bus.is_empty() || options.encoder_bus == options.drive_bus {
                None
            } else {
                Some(transport::open(&options.encoder_bus).map_err(|e| e.to_string())?)
            };
        Self::with_buses(options, drive_bus, encoder_bus)
    }

    pub fn with_buses(
        options: TwinOptions,
        drive_bus: Box<dyn CanBus>,
        encoder_bus: Option<Box<dyn CanBus>>,
    ) -> Result<Twin, String> {
        let nodes = options
            .joints
            .iter()
            .cloned()
            .map(|j| Node::new(j, options.position_kp))
            .collect::<Result<Vec<_>, _>>()?;
        let arm = if options.arm && nodes.len() == 3 {
            let chain = kinematics::Builtin::ThreeDof.chain();
            let model = ArmModel::new(&chain, ArmParams::defaults_for(&chain))
                .map_err(|e| format!("arm: {e}"))?;
            let q0: Vec<f64> = nodes.iter().map(|n| n.joint.initial_angle).collect();
            Some(Arm::new(model, &q0, &[0.0; 3]))
        } else {
            None
        };
        let ne = options.layout.encoder.len();
        let mut twin = Twin {
            options,
            drive_bus,
            encoder_bus,
            nodes,
            arm,
            delayed: VecDeque::new(),
            enc_error: vec![false; ne],
            enc_silent: vec![false; ne],
            enc_offset: vec![0.0; ne],
            bus_off: false,
            frames_rx: 0,
            frames_tx: 0,
        };
        twin.links_from_arm();
        Ok(twin)
    }

    /// The links' angles \[rad\] (the arm's, or the free loads').
    pub fn link_angles(&self) -> Vec<f64> {
        self.nodes
            .iter()
            .map(|n| n.physics.load.state().angle)
            .collect()
    }

    /// Copy the arm's joint state into each drivetrain's load, so the springs see the
    /// links where the arm has them (and the link-side encoders read the arm's angles).
    fn links_from_arm(&mut self) {
        let Some(arm) = &self.arm else { return };
        let s = *arm.state();
        for (i, n) in self.nodes.iter_mut().enumerate() {
            let mut ls = *n.physics.load.state();
            ls.angle = s.q[i];
            ls.speed = s.qd[i];
            n.physics.load.set_state(ls);
            n.physics.initialize();
        }
    }

    /// Step the arm over one SYNC period with the torques the springs applied over it
    /// (Gauss–Seidel: drivetrains first, with the links where they were, then the arm).
    fn step_arm(&mut self) {
        let Some(arm) = self.arm.as_mut() else { return };
        let mut inputs = ArmInputs::default();
        let mut h = 0.0;
        for (i, n) in self.nodes.iter().enumerate() {
            inputs.spring_torque[i] = n.physics.outputs().exchanged_spring_torque;
            inputs.interaction_torque[i] = n.external_torque;
            h = (n.get_u(0x1006, 0) as f64 * 1e-6).clamp(1e-4, 0.1);
        }
        arm.step(&inputs, h);
        self.links_from_arm();
    }

    fn log(&self, m: impl AsRef<str>) {
        if self.options.verbose {
            eprintln!("twin: {}", m.as_ref());
        }
    }

    fn send_drive(&mut self, f: &Frame) {
        if self.bus_off {
            return;
        }
        self.frames_tx += 1;
        if let Err(e) = self.drive_bus.send(f) {
            self.log(format!("send failed: {e}"));
        }
    }

    fn send_encoder(&mut self, f: &Frame) {
        if self.bus_off {
            return;
        }
        self.frames_tx += 1;
        let r = match self.encoder_bus.as_mut() {
            Some(b) => b.send(f),
            None => self.drive_bus.send(f),
        };
        if let Err(e) = r {
            self.log(format!("send failed: {e}"));
        }
    }

    fn apply(&mut self, i: Injection) {
        self.log(format!("inject {i:?}"));
        let node = |t: &mut Twin, n: u8| t.nodes.iter().position(|x| x.joint.node == n);
        match i {
            Injection::DropTpdos { node: n, count } => {
                if let Some(k) = node(self, n) {
                    self.nodes[k].drop_tpdo = count;
                }
            }
            Injection::DelayTpdos { node: n, delay } => {
                if let Some(k) = node(self, n) {
                    self.nodes[k].delay = delay;
                }
            }
            Injection::StopHeartbeat { node: n, stopped } => {
                if let Some(k) = node(self, n) {
                    self.nodes[k].hb_stopped = stopped;
                }
            }
            Injection::FollowingError { node: n } => {
                if let Some(k) = node(self, n) {
                    self.nodes[k].force_fe = true;
                }
            }
            Injection::EncoderError { joint, side, on } => {
                if let Some(k) = self.options.layout.of(joint, side) {
                    self.enc_error[k] = on;
                }
            }
            Injection::EncoderSilent { joint, side, on } => {
                if let Some(k) = self.options.layout.of(joint, side) {
                    self.enc_silent[k] = on;
                }
            }
            Injection::EncoderSlip {
                joint,
                side,
                offset,
            } => {
                if let Some(k) = self.options.layout.of(joint, side) {
                    self.enc_offset[k] = offset;
                }
            }
            Injection::BusOff => self.bus_off = true,
            Injection::BusOn => self.bus_off = false,
            Injection::ExternalTorque { joint, torque } => {
                if let Some(n) = self.nodes.get_mut(joint.wrapping_sub(1)) {
                    n.external_torque = torque;
                }
            }
        }
    }

    fn handle(&mut self, f: &Frame) {
        self.frames_rx += 1;
        if self.bus_off {
            return;
        }
        let mut out = Vec::new();
        if let Some((cmd, target)) = nmt::parse_command(f) {
            for k in 0..self.nodes.len() {
                let n = &mut self.nodes[k];
                if target != 0 && target != n.joint.node {
                    continue;
                }
                match cmd {
                    NmtCommand::Start => n.nmt = NmtState::Operational,
                    NmtCommand::Stop => n.nmt = NmtState::Stopped,
                    NmtCommand::EnterPreOperational => n.nmt = NmtState::PreOperational,
                    NmtCommand::ResetNode | NmtCommand::ResetCommunication => {
                        if cmd == NmtCommand::ResetNode {
                            n.state = State::SwitchOnDisabled;
                        }
                        n.last_gw_hb = None;
                        n.last_rpdo = None;
                        n.pending = None;
                        out.push(nmt::heartbeat_frame(n.joint.node, NmtState::BootUp));
                        n.nmt = NmtState::PreOperational;
                        n.last_hb = Instant::now();
                    }
                }
            }
        } else if is_sync(f) {
            let free_load = self.arm.is_none();
            let mut stepped = false;
            for k in 0..self.nodes.len() {
                if self.nodes[k].nmt != NmtState::Operational {
                    continue;
                }
                stepped = true;
                self.nodes[k].on_sync(&mut out, free_load);
                let tp = self.nodes[k].tpdos();
                let n = &mut self.nodes[k];
                for t in tp {
                    if n.drop_tpdo > 0 {
                        n.drop_tpdo -= 1;
                        continue;
                    }
                    match n.delay {
                        Some(d) => self.delayed.push_back((Instant::now() + d, t)),
                        None => out.push(t),
                    }
                }
            }
            if stepped {
                self.step_arm();
            }
            for f in out.drain(..) {
                self.send_drive(&f);
            }
            self.send_encoders();
            return;
        } else if let Some((func, node)) = split_cob(f) {
            let gw = self
                .nodes
                .first()
                .map(|n| (n.get_u(0x1016, 1) >> 16) as u8)
                .unwrap_or(0);
            if func == cob::HEARTBEAT && node == gw && gw != 0 {
                for n in &mut self.nodes {
                    n.last_gw_hb = Some(Instant::now());
                }
            }
            if let Some(k) = self.nodes.iter().position(|n| n.joint.node == node) {
                let n = &mut self.nodes[k];
                if func == cob::SDO_RX && n.nmt != NmtState::Stopped {
                    let mut sdo = std::mem::take(&mut n.sdo);
                    let resp = sdo.on_request(f, n);
                    n.sdo = sdo;
                    out.extend(resp);
                } else if func == cob::RPDO1
                    && n.nmt == NmtState::Operational
                    && let Some(r) = Rpdo1::parse(f)
                {
                    n.pending = Some(r);
                    n.last_rpdo = Some(Instant::now());
                }
            }
        }
        for f in out {
            self.send_drive(&f);
        }
    }

    fn send_encoders(&mut self) {
        for k in 0..self.options.layout.encoder.len() {
            let e = self.options.layout.encoder[k].clone();
            let Some(n) = self.nodes.get(e.joint - 1) else {
                continue;
            };
            if self.enc_silent[k] {
                continue;
            }
            let o = n.physics.outputs();
            let angle = match e.side {
                Side::Gear => o.gear.output_angle,
                Side::Link => o.load.angle,
            };
            let f = e.encode(angle + self.enc_offset[k], self.enc_error[k], false);
            self.send_encoder(&f);
        }
    }

    /// Time-driven duties: heartbeats, consumer and RPDO deadline monitoring, delayed
    /// frames.
    fn tick(&mut self) {
        let now = Instant::now();
        let mut out = Vec::new();
        for n in &mut self.nodes {
            let period = n.get_u(0x1017, 0);
            if period > 0
                && n.nmt != NmtState::BootUp
                && !n.hb_stopped
                && now.duration_since(n.last_hb) >= Duration::from_millis(period)
            {
                n.last_hb = now;
                out.push(nmt::heartbeat_frame(n.joint.node, n.nmt));
            }
            let consumer = n.get_u(0x1016, 1);
            let ms = consumer & 0xFFFF;
            if ms > 0
                && n.powered()
                && let Some(t) = n.last_gw_hb
                && now.duration_since(t) > Duration::from_millis(ms)
            {
                n.fault(0x8130, &mut out);
            }
            let deadline = n.get_u(0x1400, 5);
            if deadline > 0
                && n.state == State::OperationEnabled
                && let Some(t) = n.last_rpdo
                && now.duration_since(t) > Duration::from_millis(deadline)
            {
                n.fault(0x8250, &mut out);
            }
        }
        while let Some((t, _)) = self.delayed.front() {
            if *t > now {
                break;
            }
            if let Some((_, f)) = self.delayed.pop_front() {
                out.push(f);
            }
        }
        for f in out {
            self.send_drive(&f);
        }
    }

    /// Run until `stop` is set or the duration passes.
    pub fn run(&mut self, stop: &AtomicBool, inject: &Mutex<Vec<Injection>>) -> Result<(), String> {
        let start = Instant::now();
        let mut scheduled = std::mem::take(&mut self.options.scheduled);
        self.log(format!(
            "{} node(s) on {}, encoders on {}",
            self.nodes.len(),
            self.drive_bus.describe(),
            self.encoder_bus
                .as_ref()
                .map(|b| b.describe())
                .unwrap_or_else(|| "the drive bus".into())
        ));
        while !stop.load(Ordering::Relaxed) {
            if self.options.duration.is_some_and(|d| start.elapsed() >= d) {
                break;
            }
            let pending: Vec<Injection> =
                std::mem::take(&mut *inject.lock().unwrap_or_else(|p| p.into_inner()));
            for i in pending {
                self.apply(i);
            }
            let now = start.elapsed();
            let (due, later): (Vec<_>, Vec<_>) =
                scheduled.into_iter().partition(|(t, _)| *t <= now);
            scheduled = later;
            for (_, i) in due {
                self.apply(i);
            }
            // Everything queued is handled before the time-driven checks, so a stall of the
            // twin itself is not mistaken for a silent gateway.
            let mut wait = Duration::from_micros(500);
            loop {
                match self.drive_bus.recv(wait) {
                    Ok(Some(f)) => self.handle(&f),
                    Ok(None) => break,
                    Err(e) => {
                        self.log(format!("receive: {e}"));
                        break;
                    }
                }
                wait = Duration::ZERO;
            }
            if let Some(b) = self.encoder_bus.as_mut() {
                while let Ok(Some(_)) = b.recv(Duration::ZERO) {}
            }
            self.tick();
        }
        Ok(())
    }
}

/// Start a twin in a thread.
pub fn spawn(options: TwinOptions) -> Result<TwinHandle, String> {
    let mut twin = Twin::new(options)?;
    let inject = Arc::new(Mutex::new(Vec::new()));
    let stop = Arc::new(AtomicBool::new(false));
    let (i2, s2) = (inject.clone(), stop.clone());
    let thread = std::thread::Builder::new()
        .name("exocosim-twin".into())
        .spawn(move || twin.run(&s2, &i2))
        .map_err(|e| e.to_string())?;
    Ok(TwinHandle {
        inject,
        stop,
        thread: Some(thread),
    })
}

/// The entry point the CLI mounts as `exocosim twin`: run in the foreground.
pub fn run_twin(options: TwinOptions) -> Result<(), String> {
    let mut twin = Twin::new(options)?;
    twin.run(&AtomicBool::new(false), &Mutex::new(Vec::new()))
}

/// Parse `exocosim twin` arguments (see the `exocosim-twin` binary's documentation).
pub fn parse_args(args: &[String]) -> Result<TwinOptions, String> {
    let mut o = TwinOptions::bench_3dof();
    let mut joints = 3usize;
    let mut nodes: Option<Vec<u8>> = None;
    let mut initial: Option<Vec<f64>> = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut val = |name: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{name} needs a value"))
        };
        match a.as_str() {
            "--bus" => o.drive_bus = val("--bus")?,
            "--encoder-bus" => o.encoder_bus = val("--encoder-bus")?,
            "--joints" => {
                joints = val("--joints")?
                    .parse()
                    .map_err(|_| "--joints: expected 1, 2 or 3".to_string())?;
                if !(1..=3).contains(&joints) {
                    return Err("--joints: expected 1, 2 or 3".into());
                }
            }
            "--nodes" => {
                nodes = Some(
                    val("--nodes")?
                        .split(',')
                        .map(|s| {
                            s.trim()
                                .parse::<u8>()
                                .map_err(|_| format!("--nodes: `{s}` is not a node id"))
                        })
                        .collect::<Result<_, _>>()?,
                )
            }
            "--layout" => {
                let p = val("--layout")?;
                o.layout =
                    EncoderLayout::load(std::path::Path::new(&p)).map_err(|e| e.to_string())?;
            }
            "--duration" => {
                let s: f64 = val("--duration")?
                    .parse()
                    .map_err(|_| "--duration: seconds".to_string())?;
                o.duration = Some(Duration::from_secs_f64(s.max(0.0)));
            }
            "--fault" => {
                let v = val("--fault")?;
                let (at, spec) = v
                    .split_once(':')
                    .ok_or_else(|| format!("--fault `{v}`: expected AT_S:KIND[:ARGS]"))?;
                let at: f64 = at
                    .parse()
                    .map_err(|_| format!("--fault `{v}`: `{at}` is not a time in s"))?;
                o.scheduled.push((
                    Duration::from_secs_f64(at.max(0.0)),
                    Injection::parse(spec)?,
                ));
            }
            "--no-arm" => o.arm = false,
            "--position-kp" => {
                let v = val("--position-kp")?;
                let kp: f64 = v
                    .parse()
                    .map_err(|_| format!("--position-kp: `{v}` is not a number"))?;
                if !(kp.is_finite() && kp > 0.0) {
                    return Err(format!("--position-kp: {kp} must be finite and > 0 [1/s]"));
                }
                o.position_kp = Some(kp);
            }
            "--initial-q" => {
                let v = val("--initial-q")?;
                initial = Some(
                    v.split(',')
                        .map(|s| {
                            s.trim()
                                .parse::<f64>()
                                .ok()
                                .filter(|x| x.is_finite())
                                .ok_or_else(|| format!("--initial-q: `{s}` is not an angle in rad"))
                        })
                        .collect::<Result<Vec<_>, _>>()?,
                )
            }
            "--verbose" | "-v" => o.verbose = true,
            "--help" | "-h" => {
                return Err("usage: exocosim-twin [--bus SPEC] [--encoder-bus SPEC] [--joints N] [--nodes 1,2,3] [--layout FILE] [--duration S] [--initial-q Q1,Q2,Q3] [--position-kp KP] [--no-arm] [--fault AT_S:KIND[:ARGS]]... [--verbose]\n  --initial-q  joint angles at start [rad] (default: mid-range of the stops); motors start at ratio*q so the springs are relaxed\n  --position-kp  drives' position-loop gain [1/s] (default: the EPOS4 EC45 default)\n  --no-arm     free loads instead of the 3-dof arm (gravity, friction, stops)".into());
            }
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    o.joints.truncate(joints);
    if let Some(n) = nodes {
        if n.len() != joints {
            return Err(format!("--nodes lists {} ids for {joints} joints", n.len()));
        }
        for (j, id) in o.joints.iter_mut().zip(n) {
            if !crate::canopen::valid_node(id) {
                return Err(format!("--nodes: {id} outside 1..127"));
            }
            j.node = id;
        }
    }
    if let Some(q) = initial {
        if q.len() != joints {
            return Err(format!(
                "--initial-q lists {} angles for {joints} joints",
                q.len()
            ));
        }
        let limits = kinematics::Builtin::ThreeDof.chain().limits();
        for (k, (j, q)) in o.joints.iter_mut().zip(q).enumerate() {
            let l = limits[k];
            if !(l.lower..=l.upper).contains(&q) {
                return Err(format!(
                    "--initial-q: joint {} at {q} rad is outside its stops {}..{} rad",
                    k + 1,
                    l.lower,
                    l.upper
                ));
            }
            j.initial_angle = q;
        }
    }
    o.layout.encoder.retain(|e| e.joint <= joints);
    Ok(o)
}
