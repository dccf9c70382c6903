//! The CANopen master for N EPOS4 drives in CSP, one [`Gateway::cycle`] per communication
//! step: RPDO1s, SYNC, then TPDOs and encoder frames collected until a deadline.
//!
//! Boot ([`Gateway::boot`]): NMT reset communication, wait for every boot-up, SDO
//! configuration (mode 8 checked in 0x6061, 0x60C2 = 0x1006 = the cycle, 0x607D from the
//! stops, 0x6065, heartbeat producer 0x1017 and consumer 0x1016, quick-stop option 0x605A,
//! RPDO1/TPDO1/TPDO2 mapping with transmission type 1 (TPDO2 every n-th SYNC) and the
//! RPDO deadline 0x1400:05), NMT start. The CiA 402 walk to Operation Enabled happens in
//! the cycles, with target = actual before "enable operation".

use crate::busload::{BusBudget, FrameClass};
use crate::canopen::cia402::{self, State, cw};
use crate::canopen::emcy;
use crate::canopen::nmt::{self, NmtCommand, NmtState};
use crate::canopen::pdo::{self, Rpdo1, Tpdo1, Tpdo2};
use crate::canopen::sdo::{ClientStep, SdoClient, SdoError};
use crate::canopen::{cob, split_cob, sync_frame};
use crate::encoder::{EncoderLayout, Side};
use crate::frame::Frame;
use crate::safety::{FaultKind, JointLimits, LatchedFault, TargetShaper};
use crate::transport::{self, CanBus, TransportError};
use std::f64::consts::TAU;
use std::time::{Duration, Instant};

/// One joint: its drive, its limits and its sensing.
#[derive(Debug, Clone, PartialEq)]
pub struct JointConfig {
    pub node: u8,
    pub limits: JointLimits,
    /// Drive increments per joint revolution (EC45: 2048·4·100 = 819200; EC90: 2560000).
    pub increments_per_rev: f64,
    /// Drive position at joint angle 0 \[inc\].
    pub zero_increments: i32,
    /// Motor rated current 0x6075 \[A\] (scales 0x6078).
    pub rated_current: f64,
    /// Gear ratio (velocity 0x606C is motor rpm).
    pub gear_ratio: f64,
    /// Spring stiffness for τ = K·Δθ \[N·m/rad\].
    pub stiffness: f64,
    /// Following error window 0x6065 \[inc\].
    pub following_error_window: u32,
}

impl JointConfig {
    /// The 3-dof bench (thesis §2.4.3): EC45 + CSD-17-2A-100 + SPT1P joints FSJ45A01..03,
    /// stops of Table 2.14, nodes 1..3.
    pub fn bench_3dof() -> Vec<JointConfig> {
        let stops = [(-64.0, 46.0), (3.0, 173.0), (-50.0, 130.0)];
        let k = [901.52, 838.02, 950.05];
        (0..3)
            .map(|i| JointConfig {
                node: i as u8 + 1,
                limits: JointLimits {
                    stop_min: f64::to_radians(stops[i].0),
                    stop_max: f64::to_radians(stops[i].1),
                    margin: 2f64.to_radians(),
                    max_speed: 1.5,
                },
                increments_per_rev: 819_200.0,
                zero_increments: 0,
                rated_current: 3.96,
                gear_ratio: 100.0,
                stiffness: k[i],
                following_error_window: 20_000,
            })
            .collect()
    }

    pub fn to_increments(&self, theta: f64) -> i32 {
        let inc = (theta * self.increments_per_rev / TAU).round() + f64::from(self.zero_increments);
        inc.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    }

    pub fn to_angle(&self, inc: i32) -> f64 {
        (i64::from(inc) - i64::from(self.zero_increments)) as f64 * TAU / self.increments_per_rev
    }
}

/// Watchdog thresholds.
#[derive(Debug, Clone, PartialEq)]
pub struct WatchdogConfig {
    /// Trip when a drive's TPDO1 is missing for more than this many cycles.
    pub tpdo_missing_cycles: u32,
    /// Trip when an encoder frame is missing for more than this many cycles.
    pub encoder_missing_cycles: u32,
    /// Drive heartbeat producer time 0x1017 \[ms\]; lost after 3 periods.
    pub drive_heartbeat_ms: u16,
    /// The gateway's own heartbeat (consumed by the drives via 0x1016) \[ms\].
    pub gateway_heartbeat_ms: u16,
    /// |K·Δθ| limit \[N·m\].
    pub spring_torque_limit: f64,
    /// |drive position − gear-side encoder| limit \[rad\].
    pub position_mismatch_limit: f64,
}

impl Default for WatchdogConfig {
    fn default() -> Self {
        WatchdogConfig {
            tpdo_missing_cycles: 3,
            encoder_missing_cycles: 3,
            drive_heartbeat_ms: 20,
            gateway_heartbeat_ms: 20,
            spring_torque_limit: 30.0,
            position_mismatch_limit: 3f64.to_radians(),
        }
    }
}

/// Everything the gateway needs.
#[derive(Debug, Clone, PartialEq)]
pub struct GatewayConfig {
    /// Drive bus transport spec.
    pub drive_bus: String,
    /// Encoder bus transport spec ("" = the drive bus).
    pub encoder_bus: String,
    pub drive_bitrate: f64,
    pub encoder_bitrate: f64,
    /// Refuse to start above this worst-case load (0..1).
    pub busload_threshold: f64,
    /// The gateway's node id for its heartbeat (0x700 + id).
    pub gateway_node: u8,
    /// Communication cycle = SYNC period = interpolation period \[s\].
    pub cycle: f64,
    /// TPDO2 (velocity/current/torque) transmission type: every n-th SYNC.
    pub tpdo2_every: u8,
    /// Collect TPDOs and encoder frames until this fraction of the cycle.
    pub deadline_fraction: f64,
    /// 0x605A: 6 = quick-stop ramp, then stay in Quick Stop Active holding position.
    pub quick_stop_option: i16,
    /// RPDO deadline monitoring in the drives, 0x1400:05 \[ms\]: a drive that gets no
    /// RPDO for this long faults with 0x8250. Default 20 ms (20 cycles at 1 kHz): long
    /// enough for a loaded host's scheduling hiccups; the heartbeat consumer (60 ms)
    /// covers a dead gateway as well.
    pub rpdo_deadline_ms: u16,
    pub sdo_timeout: Duration,
    pub boot_timeout: Duration,
    pub joints: Vec<JointConfig>,
    pub layout: EncoderLayout,
    pub watchdog: WatchdogConfig,
}

impl Default for GatewayConfig {
    fn default() -> Self {
        GatewayConfig {
            drive_bus: "udp:239.74.163.2:43113".into(),
            encoder_bus: "udp:239.74.163.2:43114".into(),
            drive_bitrate: 1e6,
            encoder_bitrate: 1e6,
            busload_threshold: 0.8,
            gateway_node: 0x7E,
            cycle: 1e-3,
            tpdo2_every: 10,
            deadline_fraction: 0.8,
            quick_stop_option: 6,
            rpdo_deadline_ms: 20,
            sdo_timeout: Duration::from_millis(200),
            boot_timeout: Duration::from_secs(3),
            joints: JointConfig::bench_3dof(),
            layout: EncoderLayout::default_3dof(),
            watchdog: WatchdogConfig::default(),
        }
    }
}

/// Why the gateway could not start or run.
#[derive(Debug, thiserror::Error)]
pub enum GatewayError {
    #[error("configuration: {0}")]
    Config(String),
    #[error("bus-load budget: {0}")]
    BusLoad(String),
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error(transparent)]
    Sdo(#[from] SdoError),
    #[error("boot: {0}")]
    Boot(String),
}

impl GatewayConfig {
    pub fn validate(&self) -> Result<(), GatewayError> {
        let bad = |m: String| Err(GatewayError::Config(m));
        if !(self.cycle.is_finite() && self.cycle >= 1e-4 && self.cycle <= 0.1) {
            return bad(format!("cycle {} s outside 0.1 ms .. 100 ms", self.cycle));
        }
        if (self.cycle * 1e6).round() > f64::from(u32::MAX)
            || self.tpdo2_every == 0
            || self.tpdo2_every > 240
        {
            return bad("tpdo2_every must be 1..240".into());
        }
        if self.joints.is_empty() {
            return bad("no joints configured".into());
        }
        for (i, j) in self.joints.iter().enumerate() {
            if !crate::canopen::valid_node(j.node) {
                return bad(format!(
                    "joint {}: node id {} outside 1..127",
                    i + 1,
                    j.node
                ));
            }
            if self.joints[..i].iter().any(|o| o.node == j.node) {
                return bad(format!("node id {} used twice", j.node));
            }
            j.limits.validate(i + 1).map_err(GatewayError::Config)?;
            if !(j.increments_per_rev > 0.0
                && j.gear_ratio > 0.0
                && j.stiffness > 0.0
                && j.rated_current > 0.0)
            {
                return bad(format!(
                    "joint {}: increments_per_rev, gear_ratio, stiffness, rated_current must be > 0",
                    i + 1
                ));
            }
            for side in [Side::Gear, Side::Link] {
                if self.layout.of(i + 1, side).is_none() {
                    return bad(format!(
                        "encoder layout has no {side:?}-side encoder for joint {}",
                        i + 1
                    ));
                }
            }
        }
        if !crate::canopen::valid_node(self.gateway_node)
            || self.joints.iter().any(|j| j.node == self.gateway_node)
        {
            return bad(format!(
                "gateway node id {} invalid or used by a drive",
                self.gateway_node
            ));
        }
        self.layout
            .validate()
            .map_err(|e| GatewayError::Config(e.to_string()))?;
        Ok(())
    }

    fn shared_bus(&self) -> bool {
        self.encoder_bus.is_empty() || self.encoder_bus == self.drive_bus
    }

    /// The worst-case budgets of the drive bus and (if separate) the encoder bus.
    pub fn budgets(&self) -> Vec<BusBudget> {
        let n = self.joints.len() as f64;
        let per_hb = |ms: u16| self.cycle / (f64::from(ms) * 1e-3);
        let c = |name: String, bytes: u8, per: f64, movable: bool| FrameClass {
            name,
            data_bytes: bytes,
            extended: false,
            per_cycle: per,
            movable,
        };
        let nodes = format!(
            "nodes {}",
            self.joints
                .iter()
                .map(|j| j.node.to_string())
                .collect::<Vec<_>>()
                .join(",")
        );
        let mut drive = vec![
            c("SYNC 0x080".into(), 0, 1.0, false),
            c(format!("RPDO1 0x200+n ({nodes})"), 6, n, false),
            c(format!("TPDO1 0x180+n ({nodes})"), 6, n, false),
            c(
                format!("TPDO2 0x280+n every {} SYNC", self.tpdo2_every),
                8,
                n / f64::from(self.tpdo2_every),
                false,
            ),
            c(
                "heartbeats 0x700+n".into(),
                1,
                n * per_hb(self.watchdog.drive_heartbeat_ms)
                    + per_hb(self.watchdog.gateway_heartbeat_ms),
                false,
            ),
        ];
        let enc: Vec<FrameClass> = self
            .layout
            .encoder
            .iter()
            .filter(|e| e.joint <= self.joints.len())
            .map(|e| FrameClass {
                name: format!("AksIM-2 joint {} {:?} 0x{:03X}", e.joint, e.side, e.can_id),
                data_bytes: e.dlc,
                extended: e.extended,
                per_cycle: 1.0,
                movable: true,
            })
            .collect();
        if self.shared_bus() {
            drive.extend(enc);
            vec![BusBudget {
                bus: self.drive_bus.clone(),
                bitrate: self.drive_bitrate,
                cycle: self.cycle,
                classes: drive,
            }]
        } else {
            vec![
                BusBudget {
                    bus: self.drive_bus.clone(),
                    bitrate: self.drive_bitrate,
                    cycle: self.cycle,
                    classes: drive,
                },
                BusBudget {
                    bus: self.encoder_bus.clone(),
                    bitrate: self.encoder_bitrate,
                    cycle: self.cycle,
                    classes: enc,
                },
            ]
        }
    }

    /// Refuse configurations whose worst-case bus load exceeds the threshold.
    pub fn check_busload(&self) -> Result<Vec<BusBudget>, GatewayError> {
        let b = self.budgets();
        for bus in &b {
            bus.check(self.busload_threshold)
                .map_err(GatewayError::BusLoad)?;
        }
        Ok(b)
    }
}

/// Per-cycle inputs besides θ_ctrl.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CycleInputs {
    /// Bring the drives to Operation Enabled (and keep them there).
    pub enable: bool,
    /// Clears a latched fault on its rising edge.
    pub fault_reset: bool,
    /// Quick stop all drives while true (latches an e-stop fault).
    pub estop: bool,
}

/// What one joint reports.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointOutputs {
    pub gear_angle: f64,
    pub link_angle: f64,
    pub delta: f64,
    pub sensed_torque: f64,
    pub position_increments: i32,
    /// Drive position as joint angle \[rad\].
    pub motor_position: f64,
    /// Joint-side velocity from 0x606C \[rad/s\].
    pub velocity: f64,
    /// Motor current from 0x6078 \[A\].
    pub current: f64,
    pub statusword: u16,
    pub state: Option<State>,
    /// Target sent this cycle \[rad\] and \[inc\].
    pub target: f64,
    pub target_increments: i32,
    pub encoder_warning: bool,
}

/// Frame counts of the last cycle and in total.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameStats {
    pub cycle_rx: u32,
    pub cycle_tx: u32,
    pub total_rx: u64,
    pub total_tx: u64,
    /// Cycles whose expected frames were not all in by the deadline.
    pub missed_deadlines: u64,
    /// Expected frames missing at the deadline this cycle.
    pub cycle_missing: u32,
    pub transport_errors: u64,
}

#[derive(Debug, Clone)]
struct Drive {
    node: u8,
    statusword: u16,
    position: i32,
    tpdo2: Tpdo2,
    last_tpdo1: u64,
    last_tpdo2: u64,
    last_heartbeat: Instant,
    nmt: NmtState,
    last_cw: u16,
    emcy: Option<u16>,
}

/// The gateway.
pub struct Gateway {
    pub config: GatewayConfig,
    drive_bus: Box<dyn CanBus>,
    encoder_bus: Option<Box<dyn CanBus>>,
    drives: Vec<Drive>,
    shapers: Vec<TargetShaper>,
    enc_last: Vec<u64>,
    enc_angle: Vec<Option<f64>>,
    enc_error: Vec<bool>,
    enc_warning: Vec<bool>,
    pub outputs: Vec<JointOutputs>,
    pub stats: FrameStats,
    pub fault: Option<LatchedFault>,
    /// Cycle count since boot.
    pub cycle_count: u64,
    prev_reset: bool,
    /// Drive faults are expected (not latched) until this cycle after a reset.
    resetting_until: u64,
    last_gw_heartbeat: Instant,
    booted: bool,
    pub budgets: Vec<BusBudget>,
}

fn state_of(sw: u16) -> Option<State> {
    State::from_statusword(sw)
}

impl Gateway {
    /// Validate, check the bus budget, open the transports.
    pub fn new(config: GatewayConfig) -> Result<Gateway, GatewayError> {
        config.validate()?;
        let budgets = config.check_busload()?;
        let drive_bus = transport::open(&config.drive_bus)?;
        let encoder_bus = if config.shared_bus() {
            None
        } else {
            Some(transport::open(&config.encoder_bus)?)
        };
        Ok(Self::with_buses(config, drive_bus, encoder_bus, budgets))
    }

    /// Use already-open transports (tests).
    pub fn with_buses(
        config: GatewayConfig,
        drive_bus: Box<dyn CanBus>,
        encoder_bus: Option<Box<dyn CanBus>>,
        budgets: Vec<BusBudget>,
    ) -> Gateway {
        let now = Instant::now();
        let n = config.joints.len();
        let ne = config.layout.encoder.len();
        Gateway {
            drives: config
                .joints
                .iter()
                .map(|j| Drive {
                    node: j.node,
                    statusword: 0,
                    position: j.zero_increments,
                    tpdo2: Tpdo2::default(),
                    last_tpdo1: 0,
                    last_tpdo2: 0,
                    last_heartbeat: now,
                    nmt: NmtState::BootUp,
                    last_cw: 0,
                    emcy: None,
                })
                .collect(),
            shapers: config
                .joints
                .iter()
                .map(|j| TargetShaper::new(j.limits, 0.0))
                .collect(),
            enc_last: vec![0; ne],
            enc_angle: vec![None; ne],
            enc_error: vec![false; ne],
            enc_warning: vec![false; ne],
            outputs: vec![JointOutputs::default(); n],
            stats: FrameStats::default(),
            fault: None,
            cycle_count: 0,
            prev_reset: false,
            resetting_until: 0,
            last_gw_heartbeat: now,
            booted: false,
            budgets,
            config,
            drive_bus,
            encoder_bus,
        }
    }

    fn send(&mut self, f: &Frame) {
        match self.drive_bus.send(f) {
            Ok(()) => {
                self.stats.cycle_tx += 1;
                self.stats.total_tx += 1;
            }
            Err(e) => self.transport_fault(e),
        }
    }

    fn transport_fault(&mut self, e: TransportError) {
        self.stats.transport_errors += 1;
        if !e.is_recoverable() {
            self.latch(FaultKind::Transport(e.to_string()));
        }
    }

    fn latch(&mut self, kind: FaultKind) {
        if self.fault.is_none() {
            self.fault = Some(LatchedFault {
                kind,
                cycle: self.cycle_count,
            });
            if self.booted {
                self.send_quick_stop();
            }
        }
    }

    fn send_quick_stop(&mut self) {
        for i in 0..self.drives.len() {
            let target = self.config.joints[i].to_increments(self.shapers[i].last());
            let f = Rpdo1 {
                controlword: cw::QUICK_STOP,
                target,
            }
            .frame(self.drives[i].node);
            self.drives[i].last_cw = cw::QUICK_STOP;
            self.send(&f);
        }
    }

    /// One blocking SDO transfer during boot (other frames are handled normally).
    pub fn sdo(&mut self, mut client: SdoClient, first: Frame) -> Result<Vec<u8>, GatewayError> {
        self.send(&first);
        let mut deadline = Instant::now() + self.config.sdo_timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                let abort = client.abort_frame(crate::canopen::sdo::AbortCode::TIMEOUT);
                self.send(&abort);
                return Err(SdoError::Timeout {
                    node: client.node,
                    index: client.index,
                    sub: client.sub,
                    timeout_ms: self.config.sdo_timeout.as_millis() as u64,
                }
                .into());
            }
            match self.drive_bus.recv(left)? {
                Some(f) if client.is_response(&f) => match client.on_response(&f)? {
                    ClientStep::Send(n) => {
                        self.send(&n);
                        deadline = Instant::now() + self.config.sdo_timeout;
                    }
                    ClientStep::Done(d) => return Ok(d),
                    ClientStep::Stale => {}
                },
                Some(f) => self.handle(&f),
                None => {}
            }
        }
    }

    pub fn sdo_write(
        &mut self,
        node: u8,
        index: u16,
        sub: u8,
        data: &[u8],
    ) -> Result<(), GatewayError> {
        let (c, f) = SdoClient::download(node, index, sub, data);
        self.sdo(c, f).map(|_| ())
    }

    pub fn sdo_read(&mut self, node: u8, index: u16, sub: u8) -> Result<Vec<u8>, GatewayError> {
        let (c, f) = SdoClient::upload(node, index, sub);
        self.sdo(c, f)
    }

    /// NMT reset communication, boot-ups, SDO configuration, NMT start.
    pub fn boot(&mut self) -> Result<(), GatewayError> {
        self.send(&nmt::command_frame(NmtCommand::ResetCommunication, 0));
        let deadline = Instant::now() + self.config.boot_timeout;
        let mut booted = vec![false; self.drives.len()];
        while booted.iter().any(|b| !b) {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                let missing: Vec<String> = self
                    .drives
                    .iter()
                    .zip(&booted)
                    .filter(|(_, b)| !**b)
                    .map(|(d, _)| d.node.to_string())
                    .collect();
                return Err(GatewayError::Boot(format!(
                    "no boot-up from node(s) {} within {:?} on {}",
                    missing.join(", "),
                    self.config.boot_timeout,
                    self.drive_bus.describe()
                )));
            }
            if let Some(f) = self.drive_bus.recv(left)?
                && let Some((node, NmtState::BootUp)) = nmt::parse_heartbeat(&f)
                && let Some(i) = self.drives.iter().position(|d| d.node == node)
            {
                booted[i] = true;
            }
        }
        for i in 0..self.drives.len() {
            self.configure(i)?;
        }
        for i in 0..self.drives.len() {
            let node = self.drives[i].node;
            self.send(&nmt::command_frame(NmtCommand::Start, node));
            self.drives[i].nmt = NmtState::Operational;
            self.drives[i].last_heartbeat = Instant::now();
        }
        self.booted = true;
        Ok(())
    }

    fn configure(&mut self, i: usize) -> Result<(), GatewayError> {
        let j = self.config.joints[i].clone();
        let n = j.node;
        let cycle_us = (self.config.cycle * 1e6).round() as u32;
        let (period_value, period_index) =
            if cycle_us.is_multiple_of(1000) && cycle_us / 1000 <= 255 {
                ((cycle_us / 1000) as u8, -3i8)
            } else {
                ((cycle_us / 100).min(255) as u8, -4i8)
            };
        let wd = self.config.watchdog.clone();
        // The drive's own position limits sit at the mechanical stops, just outside the
        // gateway's clamp (stops minus margin), so 0x8A82 trips if the gateway is wrong.
        let lo = j.to_increments(j.limits.stop_min);
        let hi = j.to_increments(j.limits.stop_max);
        let rpdo_deadline_ms = self.config.rpdo_deadline_ms;
        let writes: Vec<(u16, u8, Vec<u8>)> = vec![
            (0x6060, 0, vec![8]),
            (0x60C2, 1, vec![period_value]),
            (0x60C2, 2, vec![period_index as u8]),
            (0x1006, 0, cycle_us.to_le_bytes().to_vec()),
            (0x607D, 1, lo.to_le_bytes().to_vec()),
            (0x607D, 2, hi.to_le_bytes().to_vec()),
            (0x6065, 0, j.following_error_window.to_le_bytes().to_vec()),
            (
                0x605A,
                0,
                self.config.quick_stop_option.to_le_bytes().to_vec(),
            ),
            (0x1017, 0, wd.drive_heartbeat_ms.to_le_bytes().to_vec()),
            (
                0x1016,
                1,
                ((u32::from(self.config.gateway_node) << 16)
                    | (3 * u32::from(wd.gateway_heartbeat_ms)))
                .to_le_bytes()
                .to_vec(),
            ),
            // RPDO1: disable, map, type 1, deadline, enable.
            (
                0x1400,
                1,
                (0x8000_0000u32 | (0x200 + u32::from(n)))
                    .to_le_bytes()
                    .to_vec(),
            ),
            (0x1600, 0, vec![0]),
            (0x1600, 1, pdo::RPDO1_MAP[0].to_le_bytes().to_vec()),
            (0x1600, 2, pdo::RPDO1_MAP[1].to_le_bytes().to_vec()),
            (0x1600, 0, vec![2]),
            (0x1400, 2, vec![1]),
            (0x1400, 5, rpdo_deadline_ms.to_le_bytes().to_vec()),
            (0x1400, 1, (0x200 + u32::from(n)).to_le_bytes().to_vec()),
            // TPDO1.
            (
                0x1800,
                1,
                (0x8000_0000u32 | (0x180 + u32::from(n)))
                    .to_le_bytes()
                    .to_vec(),
            ),
            (0x1A00, 0, vec![0]),
            (0x1A00, 1, pdo::TPDO1_MAP[0].to_le_bytes().to_vec()),
            (0x1A00, 2, pdo::TPDO1_MAP[1].to_le_bytes().to_vec()),
            (0x1A00, 0, vec![2]),
            (0x1800, 2, vec![1]),
            (0x1800, 1, (0x180 + u32::from(n)).to_le_bytes().to_vec()),
            // TPDO2.
            (
                0x1801,
                1,
                (0x8000_0000u32 | (0x280 + u32::from(n)))
                    .to_le_bytes()
                    .to_vec(),
            ),
            (0x1A01, 0, vec![0]),
            (0x1A01, 1, pdo::TPDO2_MAP[0].to_le_bytes().to_vec()),
            (0x1A01, 2, pdo::TPDO2_MAP[1].to_le_bytes().to_vec()),
            (0x1A01, 3, pdo::TPDO2_MAP[2].to_le_bytes().to_vec()),
            (0x1A01, 0, vec![3]),
            (0x1801, 2, vec![self.config.tpdo2_every]),
            (0x1801, 1, (0x280 + u32::from(n)).to_le_bytes().to_vec()),
        ];
        for (index, sub, data) in writes {
            self.sdo_write(n, index, sub, &data)?;
        }
        let mode = self.sdo_read(n, 0x6061, 0)?;
        if mode.first() != Some(&8) {
            return Err(GatewayError::Boot(format!(
                "node {n}: modes of operation display 0x6061 = {mode:?}, expected 8 (CSP)"
            )));
        }
        let pos = self.sdo_read(n, 0x6064, 0)?;
        if pos.len() == 4 {
            let p = i32::from_le_bytes([pos[0], pos[1], pos[2], pos[3]]);
            self.drives[i].position = p;
            self.shapers[i].reset(j.to_angle(p));
            // Until the first cycle, report target = actual (what will be sent first).
            let o = &mut self.outputs[i];
            o.position_increments = p;
            o.motor_position = j.to_angle(p);
            o.target = self.shapers[i].last();
            o.target_increments = j.to_increments(o.target);
        }
        Ok(())
    }

    /// Process one received frame.
    fn handle(&mut self, f: &Frame) {
        self.stats.cycle_rx += 1;
        self.stats.total_rx += 1;
        if let Some(k) = self.config.layout.find(f) {
            let e = &self.config.layout.encoder[k];
            if let Some(s) = e.decode(f, self.enc_angle[k]) {
                self.enc_angle[k] = Some(s.angle);
                self.enc_error[k] = s.error;
                self.enc_warning[k] = s.warning;
                self.enc_last[k] = self.cycle_count;
            }
            return;
        }
        let Some((func, node)) = split_cob(f) else {
            return;
        };
        let Some(i) = self.drives.iter().position(|d| d.node == node) else {
            return;
        };
        match func {
            cob::TPDO1 => {
                if let Some(t) = Tpdo1::parse(f) {
                    let d = &mut self.drives[i];
                    d.statusword = t.statusword;
                    d.position = t.position;
                    d.last_tpdo1 = self.cycle_count;
                }
            }
            cob::TPDO2 => {
                if let Some(t) = Tpdo2::parse(f) {
                    self.drives[i].tpdo2 = t;
                    self.drives[i].last_tpdo2 = self.cycle_count;
                }
            }
            cob::EMCY => {
                if let Some(e) = emcy::parse(f)
                    && e.is_error()
                {
                    self.drives[i].emcy = Some(e.code);
                    self.latch(FaultKind::Emcy { node, code: e.code });
                }
            }
            cob::HEARTBEAT => {
                if let Some((_, s)) = nmt::parse_heartbeat(f) {
                    self.drives[i].last_heartbeat = Instant::now();
                    if s == NmtState::BootUp && self.booted {
                        self.latch(FaultKind::UnexpectedBoot { node });
                    }
                    self.drives[i].nmt = s;
                }
            }
            _ => {}
        }
    }

    fn recv_all(&mut self, deadline: Instant, want: &dyn Fn(&Gateway) -> bool) {
        loop {
            let mut got = false;
            for which in 0..2 {
                let r = if which == 0 {
                    self.drive_bus.recv(Duration::ZERO)
                } else if let Some(b) = self.encoder_bus.as_mut() {
                    b.recv(Duration::ZERO)
                } else {
                    continue;
                };
                match r {
                    Ok(Some(f)) => {
                        got = true;
                        self.handle(&f);
                    }
                    Ok(None) => {}
                    Err(e) => self.transport_fault(e),
                }
            }
            if got {
                continue;
            }
            if want(self) || Instant::now() >= deadline {
                return;
            }
            let mut fds = Vec::new();
            fds.extend(self.drive_bus.raw_fd());
            if let Some(b) = &self.encoder_bus {
                fds.extend(b.raw_fd());
            }
            if fds.is_empty() {
                std::thread::sleep(Duration::from_micros(50));
            } else {
                transport::wait_readable(&fds, deadline);
            }
        }
    }

    /// Whether this cycle's TPDO1s and encoder frames are all in.
    fn complete(&self) -> bool {
        let c = self.cycle_count;
        let tpdo2_due = c.is_multiple_of(u64::from(self.config.tpdo2_every));
        self.drives
            .iter()
            .all(|d| d.last_tpdo1 == c && (!tpdo2_due || d.last_tpdo2 == c))
            && self.enc_last.iter().all(|&l| l == c)
    }

    /// The names of this cycle's expected frames that are not in (for error messages).
    fn missing_frames(&self) -> Vec<String> {
        let c = self.cycle_count;
        let tpdo2_due = c.is_multiple_of(u64::from(self.config.tpdo2_every));
        let mut v = Vec::new();
        for d in &self.drives {
            if d.last_tpdo1 != c {
                v.push(format!(
                    "TPDO1 0x{:03X} of node {}",
                    0x180 + u16::from(d.node),
                    d.node
                ));
            }
            if tpdo2_due && d.last_tpdo2 != c {
                v.push(format!(
                    "TPDO2 0x{:03X} of node {}",
                    0x280 + u16::from(d.node),
                    d.node
                ));
            }
        }
        for (k, e) in self.config.layout.encoder.iter().enumerate() {
            if self.enc_last[k] != c {
                v.push(format!(
                    "AksIM-2 joint {} {:?} 0x{:03X}",
                    e.joint, e.side, e.can_id
                ));
            }
        }
        v
    }

    /// One SYNC exchange without set-points, for the end of initialization (the Gateway
    /// FMU's `ExitInitializationMode`): SYNC, then every TPDO and encoder frame it
    /// triggers, so the outputs a host reads at the start time are measured (link angle,
    /// Δθ, sensed torque, drive state) instead of the zeros of a gateway that has not
    /// cycled yet — an admittance controller's first step would otherwise see q = 0 and
    /// Δθ = 0. No RPDO1 is sent: the drives keep their state and target, the CiA 402 walk
    /// starts in the first [`Gateway::cycle`], which then knows each drive's state.
    ///
    /// There is no real-time deadline here: each exchange waits up to the SDO timeout for
    /// its frames, and a lost frame gets up to three exchanges (each counts as a cycle,
    /// so the cycle counter stays the SYNC counter the drives keep). Still incomplete
    /// after three, it fails naming the frames that never came: a bench that cannot
    /// deliver its encoder readings must not start.
    pub fn initial_exchange(&mut self) -> Result<(), GatewayError> {
        if !self.booted {
            return Err(GatewayError::Boot(
                "initial SYNC exchange before the boot".into(),
            ));
        }
        const ATTEMPTS: usize = 3;
        for _ in 0..ATTEMPTS {
            let start = self.begin_cycle();
            self.send(&sync_frame());
            let deadline = start + self.config.sdo_timeout;
            self.recv_all(deadline, &Gateway::complete);
            self.finish_cycle();
            if self.complete() {
                return Ok(());
            }
        }
        Err(GatewayError::Boot(format!(
            "no complete SYNC exchange in {ATTEMPTS} tries ({:?} each) on {}: missing {}",
            self.config.sdo_timeout,
            self.drive_bus.describe(),
            self.missing_frames().join(", ")
        )))
    }

    /// Start a cycle: count it, take in whatever arrived since the last one (EMCY,
    /// heartbeats, late frames) and send the gateway's heartbeat when it is due.
    fn begin_cycle(&mut self) -> Instant {
        let start = Instant::now();
        self.cycle_count += 1;
        self.stats.cycle_rx = 0;
        self.stats.cycle_tx = 0;
        self.recv_all(start, &|_| true);
        let hb = Duration::from_millis(u64::from(self.config.watchdog.gateway_heartbeat_ms));
        if start.duration_since(self.last_gw_heartbeat) >= hb {
            self.last_gw_heartbeat = start;
            self.send(&nmt::heartbeat_frame(
                self.config.gateway_node,
                NmtState::Operational,
            ));
        }
        start
    }

    /// One communication cycle. `theta_ctrl[j]` is joint j's commanded angle \[rad\].
    pub fn cycle(&mut self, theta_ctrl: &[f64], inputs: CycleInputs) {
        // 1. Count the cycle, take in what arrived since the last one, gateway heartbeat.
        let start = self.begin_cycle();
        let c = self.cycle_count;
        // 2. Inputs that stop or reset.
        if inputs.estop {
            self.latch(FaultKind::EStop);
        }
        let reset_edge = inputs.fault_reset && !self.prev_reset;
        self.prev_reset = inputs.fault_reset;
        if reset_edge {
            self.fault = None;
            self.resetting_until = c + 10;
            for d in &mut self.drives {
                d.emcy = None;
            }
        }
        // 3. RPDO1 per drive, then SYNC.
        let dt = self.config.cycle;
        for i in 0..self.drives.len() {
            let j = &self.config.joints[i];
            let d = &self.drives[i];
            let state = state_of(d.statusword);
            let actual = j.to_angle(d.position);
            let (controlword, target) = if self.fault.is_some() {
                (cw::QUICK_STOP, self.shapers[i].last())
            } else if !inputs.enable {
                self.shapers[i].reset(actual);
                (cw::SHUTDOWN, actual)
            } else {
                match state {
                    Some(State::Fault) => {
                        // Rising edge of bit 7: alternate with 0.
                        self.shapers[i].reset(actual);
                        let cwd = if reset_edge && d.last_cw & cw::FAULT_RESET == 0 {
                            cw::FAULT_RESET
                        } else {
                            0
                        };
                        (cwd, actual)
                    }
                    Some(State::OperationEnabled) => {
                        let th = theta_ctrl.get(i).copied().unwrap_or(f64::NAN);
                        (cw::ENABLE_OPERATION, self.shapers[i].shape(th, dt))
                    }
                    Some(s) => {
                        // Walking up: target = actual until enabled.
                        if !(j.limits.stop_min..=j.limits.stop_max).contains(&actual) {
                            let kind = FaultKind::OutsideStops {
                                joint: i + 1,
                                angle: actual,
                            };
                            self.latch(kind);
                        }
                        self.shapers[i].reset(actual);
                        (cia402::command_towards_enabled(s).unwrap_or(0), actual)
                    }
                    None => (cw::SHUTDOWN, actual),
                }
            };
            let target_inc = self.config.joints[i].to_increments(target);
            let node = self.drives[i].node;
            self.drives[i].last_cw = controlword;
            self.outputs[i].target = target;
            self.outputs[i].target_increments = target_inc;
            let f = Rpdo1 {
                controlword,
                target: target_inc,
            }
            .frame(node);
            self.send(&f);
        }
        self.send(&sync_frame());
        // 4. Collect until complete or the deadline.
        let deadline = start + Duration::from_secs_f64(dt * self.config.deadline_fraction);
        self.recv_all(deadline, &Gateway::complete);
        // 5. Watchdogs and outputs.
        self.finish_cycle();
    }

    /// End a cycle on what came in: the watchdogs, the outputs, the frame statistics.
    fn finish_cycle(&mut self) {
        let c = self.cycle_count;
        let mut missing = 0;
        let wd = self.config.watchdog.clone();
        let hb_timeout = Duration::from_millis(3 * u64::from(wd.drive_heartbeat_ms));
        for i in 0..self.drives.len() {
            let d = self.drives[i].clone();
            if d.last_tpdo1 != c {
                missing += 1;
            }
            let gap = (c - d.last_tpdo1) as u32;
            if self.booted && gap > wd.tpdo_missing_cycles {
                self.latch(FaultKind::TpdoMissing {
                    node: d.node,
                    cycles: gap,
                });
            }
            let since = Instant::now().saturating_duration_since(d.last_heartbeat);
            if self.booted && since > hb_timeout {
                self.latch(FaultKind::HeartbeatLost {
                    node: d.node,
                    ms: since.as_millis() as u64,
                });
            }
            if state_of(d.statusword) == Some(State::Fault)
                && d.last_tpdo1 == c
                && c > self.resetting_until
            {
                self.latch(FaultKind::DriveFault { node: d.node });
            }
        }
        for j in 0..self.config.joints.len() {
            let jc = self.config.joints[j].clone();
            let g = self.config.layout.of(j + 1, Side::Gear).unwrap_or(0);
            let l = self.config.layout.of(j + 1, Side::Link).unwrap_or(0);
            for (k, link) in [(g, false), (l, true)] {
                if self.enc_last[k] != c {
                    missing += 1;
                }
                let gap = (c - self.enc_last[k]) as u32;
                if self.booted && gap > wd.encoder_missing_cycles {
                    self.latch(FaultKind::EncoderMissing {
                        joint: j + 1,
                        link,
                        cycles: gap,
                    });
                }
                if self.enc_error[k] {
                    self.latch(FaultKind::EncoderError { joint: j + 1, link });
                }
            }
            let d = self.drives[j].clone();
            let o = &mut self.outputs[j];
            o.gear_angle = self.enc_angle[g].unwrap_or(f64::NAN);
            o.link_angle = self.enc_angle[l].unwrap_or(f64::NAN);
            o.delta = o.gear_angle - o.link_angle;
            o.sensed_torque = jc.stiffness * o.delta;
            o.position_increments = d.position;
            o.motor_position = jc.to_angle(d.position);
            o.velocity = f64::from(d.tpdo2.velocity) * std::f64::consts::PI / 30.0 / jc.gear_ratio;
            o.current = f64::from(d.tpdo2.current_permille) * 1e-3 * jc.rated_current;
            o.statusword = d.statusword;
            o.state = state_of(d.statusword);
            o.encoder_warning = self.enc_warning[g] || self.enc_warning[l];
            let (torque, mismatch) = (o.sensed_torque, (o.motor_position - o.gear_angle).abs());
            let fresh = self.enc_last[g] == c && self.enc_last[l] == c;
            if self.booted && fresh && torque.abs() > wd.spring_torque_limit {
                self.latch(FaultKind::SpringTorque {
                    joint: j + 1,
                    torque,
                    limit: wd.spring_torque_limit,
                });
            }
            if self.booted && fresh && d.last_tpdo1 == c && mismatch > wd.position_mismatch_limit {
                self.latch(FaultKind::PositionMismatch {
                    joint: j + 1,
                    difference: mismatch,
                    limit: wd.position_mismatch_limit,
                });
            }
        }
        self.stats.cycle_missing = missing;
        if missing > 0 {
            self.stats.missed_deadlines += 1;
        }
    }

    /// Quick stop, then disable voltage: for `Terminate`/`FreeInstance`.
    pub fn shutdown(&mut self) {
        self.send_quick_stop();
        for i in 0..self.drives.len() {
            let node = self.drives[i].node;
            let target = self.config.joints[i].to_increments(self.shapers[i].last());
            self.send(
                &Rpdo1 {
                    controlword: cw::DISABLE_VOLTAGE,
                    target,
                }
                .frame(node),
            );
        }
        self.send(&sync_frame());
    }

    pub fn is_booted(&self) -> bool {
        self.booted
    }

    pub fn drive_states(&self) -> Vec<Option<State>> {
        self.drives.iter().map(|d| state_of(d.statusword)).collect()
    }
}

impl Drop for Gateway {
    /// On `Terminate`/`FreeInstance` (or any drop): quick stop, then disable voltage.
    fn drop(&mut self) {
        if self.booted {
            self.shutdown();
        }
    }
}
