//! The closed-loop exoskeleton systems (issue 8): the 3-dof spherical chain (and the 2-dof
//! test bench) with one SEA per joint, position-controlled by EPOS4 drives, following an
//! ANFIS IK target and, with the admittance, yielding to the patient.
//!
//! ```text
//! trajectory (pose) ─► ik (AnfisIK) ─► θ_ik ─► admittance ─► θ_ctrl ─► joint_i ─► spring torque ─► arm
//!                                                  ▲                     │  ▲                       │
//!                                       sensed Δθ  └─────────────────────┘  └── link angle, speed ──┘
//! patient (InteractionTorque) ─► arm.interaction_torque_i        arm.x, y, z: the end effector
//! ```
//!
//! # The per-joint plant `joint_i`
//!
//! Each joint is a nested `ssd:System` — Drive → Motor → HarmonicDrive → Spring — whose
//! connectors carry the names of the hardware Gateway FMU's per-joint variables
//! (`fmus/gateway`: `theta_ctrl_j`, `gear_angle_j`, `delta_j`, `sensed_torque_j`,
//! `position_actual_j`, `fault`), so that the real EPOS4 drives and AksIM-2 encoders on the
//! CAN bus replace the simulated plant by rewiring these connectors to one component:
//!
//! | connector | kind | unit | meaning |
//! |---|---|---|---|
//! | `theta_ctrl` | input | rad | joint position target (the drive's CSP target) |
//! | `arm_angle`, `arm_speed` | input | rad, rad/s | the link's state from the simulated arm (the mechanical port; with hardware the real spring acts on the real arm and these go away) |
//! | `spring_torque` | output | N·m | the spring's torque on the link, to the simulated arm (mechanical port) |
//! | `gear_angle` | output | rad | gear-side angle (simulated: the gear's output angle) |
//! | `delta` | output | rad | Δθ from the two encoder readings (`Spring.sensed_deflection`) |
//! | `sensed_torque` | output | N·m | K·Δθ (`Spring.sensed_torque`) |
//! | `gear_encoder_ticks`, `link_encoder_ticks` | output | counts | the AksIM-2 readings, gear and link side |
//! | `position_actual` | output | rad | the drive's motor-encoder position actual, joint side |
//! | `fault` | output | — | the drive's latched following-error fault |
//!
//! The link-side angle is the arm's joint angle (`arm.q_j`) in simulation.
//!
//! Actuators: EC45 flat + CSD-17-2A-100 + the per-joint SPT1P springs of the 3-dof bench
//! (FSJ45A01…A03, Tables 3.5–3.7), every constant bound explicitly.

use super::{
    Component, Connection, Description, Element, SspType, System, SystemConnector, Value,
    gear_bindings, motor_bindings, spring_bindings,
};
use sea_physics::{HarmonicDriveParams, MotorParams, SpringParams, SpringPreset};

#[path = "replay.rs"]
pub mod replay;

/// Which chain a system drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chain {
    /// The 3-dof spherical (glenohumeral) chain, Tables 2.13–2.14.
    Spherical,
    /// The 2-dof test bench, Tables 2.11–2.12.
    TestBench,
}

impl Chain {
    /// Number of joints.
    pub fn joints(self) -> usize {
        match self {
            Chain::Spherical => 3,
            Chain::TestBench => 2,
        }
    }
    /// The `chain` enumeration item of the kinematics FMUs.
    pub fn item(self) -> &'static str {
        match self {
            Chain::Spherical => "spherical",
            Chain::TestBench => "test_bench",
        }
    }
    /// The Drive FMU's `joint` item for joint `j` (0-based): its mechanical stops.
    fn drive_joint(self, j: usize) -> &'static str {
        match (self, j) {
            (Chain::Spherical, 0) => "spherical_1",
            (Chain::Spherical, 1) => "spherical_2",
            (Chain::Spherical, _) => "spherical_3",
            (Chain::TestBench, 0) => "bench_1",
            (Chain::TestBench, _) => "bench_2",
        }
    }
    /// The spring of joint `j`: FSJ45A01, A02, A03.
    fn spring(self, j: usize) -> (SpringPreset, &'static str) {
        match j {
            0 => (SpringPreset::Fsj45a01, "FSJ45A01"),
            1 => (SpringPreset::Fsj45a02, "FSJ45A02"),
            _ => (SpringPreset::Fsj45a03, "FSJ45A03"),
        }
    }
}

/// How the joint targets are made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// θ_ctrl = θ_ik: position tracking, no admittance.
    Tracking,
    /// The thesis's viscous admittance (K = 0, β = 20).
    Viscous,
    /// The thesis's viscous-elastic admittance (β = 15, 15, 10; K = 10, 15, 16).
    ViscousElastic,
    /// Transparency for recording (§4.4): viscous with a low damping
    /// ([`TRANSPARENCY_DAMPING`]) and a raised virtual inertia ([`TRANSPARENCY_INERTIA`]),
    /// so the patient moves the arm almost freely and the loop stays stable.
    Transparency,
}

/// The drives' position-loop gain Kp_p [1/s] for pure position tracking. The Drive FMU's
/// EC45 default (6 1/s) lets the joints lag the 10 s abduction path by up to 4.6° (RMSE
/// 2.5° on joints 2 and 3); 40 1/s keeps the RMSE below 0.52° on every joint (measured,
/// `exo-3dof-tracking`).
pub const TRACKING_POSITION_KP: f64 = 40.0;

/// Kp_p under the admittance [1/s]. With 20–40 1/s the loop admittance → drive → spring →
/// admittance rings after a release (user-torque estimate ±25 N·m with no patient); with
/// the default 6 1/s joint 3 lags the moving abduction path by 5° and the following-error
/// fault latches at 2.4 s. 10 1/s: largest following error 3.3°, no ringing (±3.9 N·m), and
/// θ_dyn decays with the time constants of J s² + β s + K (measured).
pub const ADMITTANCE_POSITION_KP: f64 = 10.0;

pub use replay::{TRANSPARENCY_DAMPING, TRANSPARENCY_INERTIA};

/// The plant subsystem of one joint (see the module documentation).
///
/// `q0` is the joint's initial angle \[rad\]: the motor starts at `ratio·q0`, so the spring
/// starts undeflected with the link at `q0` (the arm's `initial_q`).
/// `position_kp` overrides the drive's default position gain when set.
pub fn joint_plant(chain: Chain, j: usize, q0: f64, position_kp: Option<f64>) -> System {
    let (preset, preset_name) = chain.spring(j);
    let gear = HarmonicDriveParams::default();
    let c = |name: &str, kind: &'static str, ty: SspType, description: &str| SystemConnector {
        name: name.into(),
        kind,
        ty,
        description: description.into(),
    };
    let connectors = vec![
        c(
            "theta_ctrl",
            "input",
            SspType::Real,
            "joint position target [rad]",
        ),
        c(
            "arm_angle",
            "input",
            SspType::Real,
            "link angle from the simulated arm [rad]",
        ),
        c(
            "arm_speed",
            "input",
            SspType::Real,
            "link speed from the simulated arm [rad/s]",
        ),
        c(
            "spring_torque",
            "output",
            SspType::Real,
            "spring torque on the link [N.m]",
        ),
        c(
            "gear_angle",
            "output",
            SspType::Real,
            "gear-side angle [rad]",
        ),
        c(
            "delta",
            "output",
            SspType::Real,
            "deflection from the two encoder readings [rad]",
        ),
        c(
            "sensed_torque",
            "output",
            SspType::Real,
            "K times delta [N.m]",
        ),
        c(
            "gear_encoder_ticks",
            "output",
            SspType::Integer,
            "gear-side AksIM-2 reading [counts]",
        ),
        c(
            "link_encoder_ticks",
            "output",
            SspType::Integer,
            "link-side AksIM-2 reading [counts]",
        ),
        c(
            "position_actual",
            "output",
            SspType::Real,
            "drive position actual, joint side [rad]",
        ),
        c(
            "fault",
            "output",
            SspType::Boolean,
            "latched following-error fault",
        ),
    ];
    let elements = vec![
        Element::Component({
            let drive = Component::new("drive", "Drive")
                .bind("motor", Value::Enumeration("EC45flat"))
                .bind("joint", Value::Enumeration(chain.drive_joint(j)));
            match position_kp {
                Some(kp) => drive.bind("position_kp", Value::Real(kp)),
                None => drive,
            }
        }),
        Element::Component(
            Component::new("motor", "Motor")
                .bind_all(motor_bindings(&MotorParams::ec45_flat(), "EC45flat"))
                .bind("initial_angle", Value::Real(gear.ratio * q0)),
        ),
        Element::Component(Component::new("gear", "HarmonicDrive").bind_all(gear_bindings(&gear))),
        Element::Component(
            Component::new("spring", "Spring")
                .bind_all(spring_bindings(&SpringParams::preset(preset), preset_name)),
        ),
    ];
    let n = Connection::new;
    let connections = vec![
        Connection::from_system("theta_ctrl", "drive", "target_position"),
        n("motor", "angle", "drive", "motor_angle"),
        n("motor", "speed", "drive", "motor_speed"),
        n("drive", "current_command", "motor", "current_command"),
        n("motor", "angle", "gear", "motor_angle"),
        n("motor", "speed", "gear", "motor_speed"),
        n("gear", "output_angle", "spring", "gear_angle"),
        n("gear", "output_speed", "spring", "gear_speed"),
        Connection::from_system("arm_angle", "spring", "load_angle"),
        Connection::from_system("arm_speed", "spring", "load_speed"),
        n("spring", "torque", "gear", "output_torque"),
        n("gear", "shaft_torque", "motor", "load_torque"),
        Connection::to_system("spring", "torque", "spring_torque"),
        Connection::to_system("gear", "output_angle", "gear_angle"),
        Connection::to_system("spring", "sensed_deflection", "delta"),
        Connection::to_system("spring", "sensed_torque", "sensed_torque"),
        Connection::to_system("spring", "gear_encoder_ticks", "gear_encoder_ticks"),
        Connection::to_system("spring", "load_encoder_ticks", "link_encoder_ticks"),
        Connection::to_system("drive", "position_actual", "position_actual"),
        Connection::to_system("drive", "fault", "fault"),
    ];
    System {
        name: format!("joint{}", j + 1),
        connectors,
        elements,
        connections,
    }
}

/// The FMU packages the exoskeleton systems use (for `cargo xtask fmus --only`).
pub const FMU_PACKAGES: [&str; 9] = [
    "drive-fmu",
    "motor-fmu",
    "harmonic-drive-fmu",
    "spring-fmu",
    "arm-dynamics-fmu",
    "admittance-fmu",
    "trajectory-fmu",
    "interaction-torque-fmu",
    "anfis-ik-fmu",
];

/// Variable names of the new FMUs, in one place.
mod names {
    /// `ArmDynamics` input: spring torque on joint `j` (1-based).
    pub fn arm_torque(j: usize) -> String {
        format!("spring_torque_{j}")
    }
    /// `ArmDynamics` input: the patient's torque on joint `j`.
    pub fn arm_interaction(j: usize) -> String {
        format!("interaction_torque_{j}")
    }
    /// `ArmDynamics` output: joint angle.
    pub fn arm_angle(j: usize) -> String {
        format!("q{j}")
    }
    /// `ArmDynamics` output: joint speed.
    pub fn arm_speed(j: usize) -> String {
        format!("qd{j}")
    }
    /// `Admittance` input: θ_ik of joint `j`.
    pub fn adm_theta_ik(j: usize) -> String {
        format!("theta_ik_{j}")
    }
    /// `Admittance` input: the spring's sensed deflection of joint `j`.
    pub fn adm_deflection(j: usize) -> String {
        format!("sensed_deflection_{j}")
    }
    /// `Admittance` input: the joint angle for the gravity model.
    pub fn adm_q(j: usize) -> String {
        format!("q_{j}")
    }
    /// `Admittance` parameter: the spring stiffness scaling Δθ.
    pub fn adm_spring_stiffness(j: usize) -> String {
        format!("spring_stiffness_{j}")
    }
    /// `Admittance` output: θ_ctrl.
    pub fn adm_theta_ctrl(j: usize) -> String {
        format!("theta_ctrl_{j}")
    }
    /// `Admittance` output: θ_dyn.
    pub fn adm_theta_dyn(j: usize) -> String {
        format!("theta_dyn_{j}")
    }
    /// `Admittance` output: the user-torque estimate.
    pub fn adm_user_torque(j: usize) -> String {
        format!("user_torque_{j}")
    }
    /// `InteractionTorque` output for joint `j`.
    pub fn patient_torque(j: usize) -> String {
        format!("interaction_torque_{j}")
    }
    /// The pose channels shared by `Trajectory` (outputs), `AnfisIK` (inputs) and
    /// `Kinematics` (outputs).
    pub const POSE: [&str; 9] = ["x", "y", "z", "roll", "pitch", "yaw", "r12", "r22", "r32"];
}

/// A push and release by the patient on one joint: start \[s\], plateau torque [N·m], length
/// from the start of the rise to the end of the release \[s\], rise/release time \[s\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Push {
    /// Start of the rise \[s\].
    pub start: f64,
    /// Plateau torque [N·m].
    pub torque: f64,
    /// Rise + plateau + release \[s\].
    pub duration: f64,
    /// Rise and release time \[s\].
    pub ramp: f64,
}

/// Where the joint targets come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference {
    /// A pose path of the Trajectory FMU (`abduction`, `flexion`) through AnfisIK.
    Pose(&'static str),
    /// A recorded joint path played by the Trajectory FMU (`path = file`; the run sets
    /// `trajectory.path_file`), starting at the first pose of the named shipped path.
    RecordedJoints(&'static str),
    /// Per joint a sine (SignalSource `target_j`): `(offset, amplitude)` \[rad\] at
    /// `frequency` \[Hz\].
    Sines {
        /// `(offset, amplitude)` per joint \[rad\].
        joints: [(f64, f64); 2],
        /// Frequency \[Hz\].
        frequency: f64,
    },
}

/// The shipped paths of the Trajectory FMU (its `resources/`), for their first row.
fn shipped_path(name: &str) -> Option<&'static str> {
    match name {
        "abduction" => Some(include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fmus/trajectory/resources/abduction.csv"
        ))),
        "flexion" => Some(include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fmus/trajectory/resources/flexion.csv"
        ))),
        _ => None,
    }
}

impl Reference {
    /// The joint angles at t = 0 \[rad\] (unused joints 0).
    pub fn start(&self) -> [f64; 3] {
        match self {
            Reference::Pose(path) | Reference::RecordedJoints(path) => {
                let text = shipped_path(path)
                    .unwrap_or_else(|| panic!("no shipped Trajectory path `{path}`"));
                let mut lines = text.lines();
                let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
                let row: Vec<f64> = lines
                    .next()
                    .unwrap_or_default()
                    .split(',')
                    .map(|x| x.trim().parse().unwrap_or(f64::NAN))
                    .collect();
                let col = |name: &str| {
                    header
                        .iter()
                        .position(|h| h.trim() == name)
                        .and_then(|i| row.get(i).copied())
                        .unwrap_or_else(|| panic!("path `{path}` has no column {name}"))
                };
                [col("q1"), col("q2"), col("q3")]
            }
            Reference::Sines { joints, .. } => [joints[0].0, joints[1].0, 0.0],
        }
    }
}

/// One exoskeleton system to generate.
#[derive(Debug, Clone)]
pub struct Exercise {
    /// File name under `systems/`.
    pub file: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Chain.
    pub chain: Chain,
    /// Controller.
    pub control: Control,
    /// The joint reference.
    pub reference: Reference,
    /// One push per joint (empty: no patient).
    pub pushes: Vec<Push>,
    /// Default stop time \[s\].
    pub stop_time: f64,
}

/// The controller of an exercise — the reference (Trajectory → AnfisIK, a recorded path,
/// or sines) and, unless tracking, the Admittance — shared by the simulated and the
/// hardware-in-the-loop systems so that both run the same controller.
fn push_controller(e: &Exercise, elements: &mut Vec<Element>, connections: &mut Vec<Connection>) {
    let n = e.chain.joints();
    let chain = Value::Enumeration(e.chain.item());
    match e.reference {
        Reference::Pose(path) => {
            let mut trajectory =
                Component::new("trajectory", "Trajectory").bind("path", Value::Enumeration(path));
            if e.control == Control::Transparency {
                // Hold the start pose: the path begins long after the run ends.
                trajectory = trajectory.bind("start_time", Value::Real(1.0e3));
            }
            elements.push(Element::Component(trajectory));
            elements.push(Element::Component(
                Component::new("ik", "AnfisIK")
                    .bind("chain", chain.clone())
                    .bind("moving_average_window", Value::Integer(0)),
            ));
            for p in names::POSE {
                connections.push(Connection::new("trajectory", p, "ik", p));
            }
        }
        Reference::RecordedJoints(_) => {
            elements.push(Element::Component(
                Component::new("trajectory", "Trajectory")
                    .bind("path", Value::Enumeration("file"))
                    .bind("interpolation", Value::Enumeration("linear")),
            ));
        }
        Reference::Sines { joints, frequency } => {
            for (j, (offset, amplitude)) in joints.iter().enumerate().take(n) {
                elements.push(Element::Component(
                    Component::new(format!("target{}", j + 1), "SignalSource")
                        .bind("waveform", Value::Enumeration("sine"))
                        .bind("offset", Value::Real(*offset))
                        .bind("amplitude", Value::Real(*amplitude))
                        .bind("sine_frequency", Value::Real(frequency)),
                ));
            }
        }
    }
    if e.control != Control::Tracking {
        let mut admittance = Component::new("admittance", "Admittance")
            .bind("chain", chain.clone())
            .bind(
                "preset",
                Value::Enumeration(match e.control {
                    Control::Viscous | Control::Transparency => "viscous",
                    _ => "viscous_elastic",
                }),
            )
            .bind(
                "structure_compensation",
                Value::Enumeration("gravity_model"),
            );
        if e.control == Control::Transparency {
            for j in 0..n {
                admittance = admittance
                    .bind(
                        &format!("damping_{}", j + 1),
                        Value::Real(TRANSPARENCY_DAMPING),
                    )
                    .bind(
                        &format!("inertia_{}", j + 1),
                        Value::Real(TRANSPARENCY_INERTIA),
                    );
            }
        }
        for j in 0..n {
            // The user-torque estimate uses the stiffness the spring's readings are scaled by.
            let spring = SpringParams::preset(e.chain.spring(j).0);
            admittance = admittance.bind(
                &names::adm_spring_stiffness(j + 1),
                Value::Real(spring.configured_stiffness),
            );
        }
        elements.push(Element::Component(admittance));
    }
}

/// The system of an exercise.
pub fn exercise_system(e: &Exercise) -> Description {
    let n = e.chain.joints();
    let chain = Value::Enumeration(e.chain.item());
    let q0 = e.reference.start();
    let mut arm = Component::new("arm", "ArmDynamics").bind("chain", chain.clone());
    for (j, q) in q0.iter().enumerate().take(n) {
        arm = arm.bind(&format!("initial_q{}", j + 1), Value::Real(*q));
    }
    let mut elements = vec![Element::Component(arm)];
    let mut connections = Vec::new();
    // (element, variable) of joint k's θ_ik.
    let target = |k: usize| -> (String, String) {
        match e.reference {
            Reference::Pose(_) => ("ik".into(), format!("q{k}")),
            Reference::RecordedJoints(_) => ("trajectory".into(), format!("q{k}")),
            Reference::Sines { .. } => (format!("target{k}"), "y".into()),
        }
    };
    push_controller(e, &mut elements, &mut connections);
    if !e.pushes.is_empty() {
        let mut patient = Component::new("patient", "InteractionTorque");
        for (j, p) in e.pushes.iter().enumerate() {
            let k = j + 1;
            patient = patient
                .bind(&format!("push_start_{k}"), Value::Real(p.start))
                .bind(&format!("push_torque_{k}"), Value::Real(p.torque))
                .bind(&format!("push_duration_{k}"), Value::Real(p.duration))
                .bind(&format!("push_ramp_{k}"), Value::Real(p.ramp));
        }
        elements.push(Element::Component(patient));
    }
    let c = Connection::new;
    for (j, &q0_j) in q0.iter().enumerate().take(n) {
        let k = j + 1;
        let joint = format!("joint{k}");
        let kp = Some(match e.control {
            Control::Tracking => TRACKING_POSITION_KP,
            _ => ADMITTANCE_POSITION_KP,
        });
        elements.push(Element::System(joint_plant(e.chain, j, q0_j, kp)));
        let q = format!("q{k}");
        let (te, tv) = target(k);
        if e.control == Control::Tracking {
            connections.push(c(&te, &tv, &joint, "theta_ctrl"));
        } else {
            connections.push(c(&te, &tv, "admittance", &names::adm_theta_ik(k)));
            connections.push(c(&joint, "delta", "admittance", &names::adm_deflection(k)));
            connections.push(c("arm", &q, "admittance", &names::adm_q(k)));
            connections.push(c(
                "admittance",
                &names::adm_theta_ctrl(k),
                &joint,
                "theta_ctrl",
            ));
        }
        connections.push(c(&joint, "spring_torque", "arm", &names::arm_torque(k)));
        connections.push(c("arm", &names::arm_angle(k), &joint, "arm_angle"));
        connections.push(c("arm", &names::arm_speed(k), &joint, "arm_speed"));
        if !e.pushes.is_empty() {
            connections.push(c(
                "patient",
                &names::patient_torque(k),
                "arm",
                &names::arm_interaction(k),
            ));
        }
    }
    Description {
        name: e.file.trim_end_matches(".ssd").to_owned(),
        description: e.description.to_owned(),
        system: System {
            name: "exoskeleton".into(),
            connectors: Vec::new(),
            elements,
            connections,
        },
        stop_time: e.stop_time,
    }
}

/// Watchdog figures of the hardware-in-the-loop systems: a TPDO or an encoder frame may be
/// missing for this many 1 ms cycles before the Gateway quick-stops (its default is 3).
/// The default is right for the bench PC (an isolated core, SocketCAN); on a loaded 2-core
/// machine running the master, the Gateway and the twin as ordinary processes, either can
/// be descheduled for tens of milliseconds, which the default reads as a dead drive. 50
/// cycles is what the Gateway tests against the twin use on this kind of host; on the
/// bench, unbind these parameters and [`HIL_HEARTBEAT_MS`].
pub const HIL_MISSING_CYCLES: i32 = 50;
/// RPDO deadline written to the drives' 0x1400:05 in the HIL systems \[ms\] (Gateway default
/// 20 ms), loosened for the same reason as [`HIL_MISSING_CYCLES`].
pub const HIL_RPDO_DEADLINE_MS: i32 = 200;
/// Heartbeat period of drives and gateway in the HIL systems \[ms\] (default 20, lost after
/// three periods): a loaded VM stalls the twin's heartbeat thread for 70 ms now and then.
pub const HIL_HEARTBEAT_MS: i32 = 100;

/// The hardware-in-the-loop file of a simulated exercise: `exo-3dof-X.ssd` →
/// `exo-3dof-hil-X.ssd`.
pub fn hil_file(e: &Exercise) -> String {
    let stem = e.file.trim_start_matches("exo-3dof-");
    format!("exo-3dof-hil-{stem}")
}

/// The hardware-in-the-loop counterpart of a 3-dof pose exercise: the same controller
/// (Trajectory → AnfisIK, and the Admittance unless tracking) with the three `joint<i>`
/// plants and the ArmDynamics replaced by ONE `Gateway` component on its default transports
/// (the UDP multicast buses that `exocosim twin` serves on this machine, or the bench's
/// buses once `drive_transport`/`encoder_transport` are bound). The Gateway's per-joint
/// variables carry the `joint<i>` connectors' names (`theta_ctrl_i`, `delta_i`, …), and
/// its link-side encoder angle stands in for the arm's `q_i`.
///
/// The patient model is left out: at the bench the patient is at the real arm. The drives'
/// position gain is the drive's own tuning (EPOS Studio on the bench; `exocosim twin
/// --position-kp` for the twin), so the system does not carry it; for agreement with the
/// simulated system give the twin [`TRACKING_POSITION_KP`] or [`ADMITTANCE_POSITION_KP`].
pub fn hil_system(e: &Exercise) -> Result<Description, String> {
    if e.chain != Chain::Spherical || !matches!(e.reference, Reference::Pose(_)) {
        return Err(format!(
            "{}: a HIL system needs the 3-dof chain and a pose reference",
            e.file
        ));
    }
    let n = e.chain.joints();
    let mut elements = Vec::new();
    let mut connections = Vec::new();
    push_controller(e, &mut elements, &mut connections);
    elements.push(Element::Component(
        Component::new("gateway", "Gateway")
            .bind("joints", Value::Integer(n as i64))
            .bind(
                "tpdo_missing_cycles",
                Value::Integer(HIL_MISSING_CYCLES.into()),
            )
            .bind(
                "encoder_missing_cycles",
                Value::Integer(HIL_MISSING_CYCLES.into()),
            )
            .bind(
                "rpdo_deadline_ms",
                Value::Integer(HIL_RPDO_DEADLINE_MS.into()),
            )
            .bind("heartbeat_ms", Value::Integer(HIL_HEARTBEAT_MS.into())),
    ));
    let c = Connection::new;
    for k in 1..=n {
        let theta_ctrl = format!("theta_ctrl_{k}");
        if e.control == Control::Tracking {
            connections.push(c("ik", &format!("q{k}"), "gateway", &theta_ctrl));
        } else {
            connections.push(c(
                "ik",
                &format!("q{k}"),
                "admittance",
                &names::adm_theta_ik(k),
            ));
            connections.push(c(
                "gateway",
                &format!("delta_{k}"),
                "admittance",
                &names::adm_deflection(k),
            ));
            connections.push(c(
                "gateway",
                &format!("link_angle_{k}"),
                "admittance",
                &names::adm_q(k),
            ));
            connections.push(c(
                "admittance",
                &names::adm_theta_ctrl(k),
                "gateway",
                &theta_ctrl,
            ));
        }
    }
    Ok(Description {
        name: hil_file(e).trim_end_matches(".ssd").to_owned(),
        description: format!(
            "Hardware in the loop: {} - the joint plants and the arm are one Gateway (EPOS4 drives and AksIM-2 encoders over CAN; on this machine `exocosim twin`)",
            e.description
        ),
        system: System {
            name: "exoskeleton".into(),
            connectors: Vec::new(),
            elements,
            connections,
        },
        stop_time: e.stop_time,
    })
}

/// The exercises that have a HIL counterpart.
pub const HIL_EXERCISES: [&str; 2] = ["exo-3dof-tracking.ssd", "exo-3dof-viscous-elastic.ssd"];

/// The main job's pushes: each joint in turn, 2 N·m for 1 s (0.2 s rise and release),
/// joint 1 at 1.5 s, joint 2 at 4.5 s, joint 3 at 7.5 s.
pub fn main_pushes(joints: usize) -> Vec<Push> {
    (0..joints)
        .map(|j| Push {
            start: 1.5 + 3.0 * j as f64,
            torque: 2.0,
            duration: 1.0,
            ramp: 0.2,
        })
        .collect()
}

/// Every generated exoskeleton system.
pub fn exercises() -> Vec<Exercise> {
    vec![
        Exercise {
            file: "exo-3dof-tracking.ssd",
            description: "3-dof spherical chain tracking the abduction path through AnfisIK (no admittance, no moving average)",
            chain: Chain::Spherical,
            control: Control::Tracking,
            reference: Reference::Pose("abduction"),
            pushes: Vec::new(),
            stop_time: 10.0,
        },
        Exercise {
            file: "exo-3dof-tracking-flexion.ssd",
            description: "3-dof spherical chain tracking the flexion path through AnfisIK (no admittance, no moving average)",
            chain: Chain::Spherical,
            control: Control::Tracking,
            reference: Reference::Pose("flexion"),
            pushes: Vec::new(),
            stop_time: 10.0,
        },
        Exercise {
            file: "exo-3dof-viscous.ssd",
            description: "3-dof abduction under the viscous admittance (K = 0, beta = 20 N.m.s/rad), the patient pushing each joint in turn",
            chain: Chain::Spherical,
            control: Control::Viscous,
            reference: Reference::Pose("abduction"),
            pushes: main_pushes(3),
            stop_time: 10.0,
        },
        Exercise {
            file: "exo-3dof-viscous-elastic.ssd",
            description: "3-dof abduction under the viscous-elastic admittance (beta = 15, 15, 10; K = 10, 15, 16), the patient pushing each joint in turn: the main job",
            chain: Chain::Spherical,
            control: Control::ViscousElastic,
            reference: Reference::Pose("abduction"),
            pushes: main_pushes(3),
            stop_time: 10.0,
        },
        Exercise {
            file: "exo-2dof-bench-tracking.ssd",
            description: "2-dof test bench tracking sine joint targets inside its stops (Table 2.12: -15..15 deg, -30..5 deg), no admittance",
            chain: Chain::TestBench,
            control: Control::Tracking,
            reference: Reference::Sines {
                joints: [
                    (0.0, 0.174_532_925_199_432_95),
                    (-0.218_166_156_499_291_2, 0.218_166_156_499_291_2 * 0.8),
                ],
                frequency: 0.2,
            },
            pushes: Vec::new(),
            stop_time: 10.0,
        },
    ]
}

/// What the main job runs and how it reads the result.
#[derive(Debug, Clone)]
pub struct MainExercise {
    /// File under `systems/`.
    pub file: &'static str,
    /// Stop time \[s\].
    pub stop_time: f64,
    /// Communication step \[s\].
    pub step_size: f64,
    /// Start-up transient skipped by the tracking RMSE \[s\].
    pub settle: f64,
    /// The run's columns.
    pub columns: crate::exercise::ExerciseColumns,
}

/// The CSV columns of an exercise's run.
pub fn columns(e: &Exercise) -> crate::exercise::ExerciseColumns {
    use crate::exercise::{ExerciseColumns, JointColumns};
    let target = |k: usize| match e.reference {
        Reference::Pose(_) => format!("ik.q{k}"),
        Reference::RecordedJoints(_) => format!("trajectory.q{k}"),
        Reference::Sines { .. } => format!("target{k}.y"),
    };
    let joints = (1..=e.chain.joints())
        .map(|k| JointColumns {
            target: target(k),
            command: if e.control == Control::Tracking {
                target(k)
            } else {
                format!("admittance.{}", names::adm_theta_ctrl(k))
            },
            actual: format!("arm.{}", names::arm_angle(k)),
            user_torque: format!("admittance.{}", names::adm_user_torque(k)),
            theta_dyn: format!("admittance.{}", names::adm_theta_dyn(k)),
            spring_torque: format!("joint{k}.spring.torque"),
        })
        .collect();
    ExerciseColumns {
        joints,
        end_effector: ["arm.x".into(), "arm.y".into(), "arm.z".into()],
        end_effector_target: [
            "trajectory.x".into(),
            "trajectory.y".into(),
            "trajectory.z".into(),
        ],
        pushes: e
            .pushes
            .iter()
            .map(|p| (p.start, p.start + p.duration))
            .collect(),
    }
}

/// The main job: the 3-dof viscous-elastic abduction exercise, 10 s at 1 ms.
pub fn main_exercise() -> MainExercise {
    let e = exercises()
        .into_iter()
        .find(|e| e.file == "exo-3dof-viscous-elastic.ssd")
        .expect("the main exercise is generated");
    MainExercise {
        file: e.file,
        stop_time: e.stop_time,
        step_size: 1e-3,
        settle: 0.5,
        columns: columns(&e),
    }
}

/// Every exoskeleton system: `(file name, SSD text)`.
pub fn all_systems() -> Vec<(String, String)> {
    exercises()
        .iter()
        .chain(replay::exercises().iter())
        .map(|e| {
            let text = exercise_system(e)
                .to_xml()
                .unwrap_or_else(|err| panic!("systems/{}: {err}", e.file));
            (e.file.to_owned(), text)
        })
        .chain(
            exercises()
                .iter()
                .filter(|e| HIL_EXERCISES.contains(&e.file))
                .map(|e| {
                    let text = hil_system(e)
                        .and_then(|d| d.to_xml())
                        .unwrap_or_else(|err| panic!("systems/{}: {err}", hil_file(e)));
                    (hil_file(e), text)
                }),
        )
        .collect()
}
