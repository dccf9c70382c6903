//! One exoskeleton joint in closed loop, stepped like a Gauss–Seidel master at 1 kHz:
//! admittance → EPOS4 (default EC45 gains) → sea-physics motor, harmonic drive and SPT1P
//! spring → arm-dynamics link (3 kg at 0.3 m, horizontal so gravity does not act, joint
//! friction b = 0.5 N·m·s/rad) pushed by the patient.
//!
//! The admittance sees the spring torque, which during a push is the patient's torque minus
//! the link's inertial and friction reactions; integrated over a push that returns to rest
//! the inertial part vanishes and the friction adds to β. So the viscous joint ends displaced
//! by impulse/(β + b), and the viscous-elastic one returns with the slow root of
//! J s² + (β + b) s + K.

use arm_dynamics::{Arm, ArmInputs, ArmModel, ArmParams, Body};
use exo_control::{
    Admittance, AdmittanceGains, AdmittanceInputs, AdmittancePreset, DriveMotor, Epos4,
    Epos4Inputs, Epos4Params, PushRelease, THETA_DYN_LIMIT, user_torque,
};
use kinematics::{Chain, Convention, Limits, Link};
use sea_physics::{
    HarmonicDrive, HarmonicDriveInputs, HarmonicDriveParams, Motor, MotorInputs, MotorParams,
    Spring, SpringInputs, SpringParams,
};

const H: f64 = 1e-3;
const FRICTION: f64 = 0.5;
const STOPS: (f64, f64) = (-1.0, 1.0);

struct Joint {
    adm: Admittance,
    drive: Epos4,
    motor: Motor,
    gear: HarmonicDrive,
    spring: Spring,
    arm: Arm,
    spring_torque: f64,
    shaft_torque: f64,
    k_spring: f64,
}

impl Joint {
    fn new(gains: AdmittanceGains) -> Self {
        let chain = Chain {
            name: "one joint".into(),
            convention: Convention::Standard,
            base: nalgebra::Isometry3::identity(),
            tool: nalgebra::Isometry3::identity(),
            links: vec![Link {
                a: 0.3,
                alpha: 0.0,
                d: 0.0,
                theta: 0.0,
                joint: Some(Limits {
                    lower: STOPS.0,
                    upper: STOPS.1,
                }),
            }],
        };
        let mut p = ArmParams::defaults_for(&chain);
        p.bodies = vec![Body::sphere(3.0, [0.0; 3], 0.05)];
        p.friction = vec![FRICTION];
        let spring = SpringParams::spt1p();
        let k_spring = spring.configured_stiffness;
        Self {
            adm: Admittance::new(gains, STOPS, THETA_DYN_LIMIT).unwrap(),
            drive: Epos4::new(
                Epos4Params::for_motor(DriveMotor::Ec45).with_stops(STOPS.0, STOPS.1),
            )
            .unwrap(),
            motor: Motor::new(MotorParams::ec45_flat()).unwrap(),
            gear: HarmonicDrive::new(HarmonicDriveParams::default()).unwrap(),
            spring: Spring::new(spring).unwrap(),
            arm: Arm::new(ArmModel::new(&chain, p).unwrap(), &[0.0], &[0.0]),
            spring_torque: 0.0,
            shaft_torque: 0.0,
            k_spring,
        }
    }

    /// One macro step with the patient's torque `tau_p`; returns the link angle.
    fn step(&mut self, tau_p: f64) -> f64 {
        let theta_ik = 0.0;
        let target = self.adm.outputs(theta_ik).theta_ctrl;
        let m = *self.motor.state();
        let drive_in = Epos4Inputs {
            target,
            motor_angle: m.angle,
            motor_speed: m.speed,
        };
        let current = self.drive.outputs(&drive_in).current_command;
        self.motor.step(
            &MotorInputs {
                current_command: current,
                load_torque: self.shaft_torque,
            },
            H,
        );
        let m = *self.motor.state();
        let g = self.gear.outputs(&HarmonicDriveInputs {
            motor_angle: m.angle,
            motor_speed: m.speed,
            output_torque: self.spring_torque,
        });
        let s = self.arm.state();
        let spring_in = SpringInputs {
            gear_angle: g.output_angle,
            gear_speed: g.output_speed,
            load_angle: s.q[0],
            load_speed: s.qd[0],
        };
        self.spring.step(&spring_in, H);
        let so = self.spring.outputs(&spring_in);
        self.spring_torque = so.torque;
        let mut inputs = ArmInputs::default();
        inputs.spring_torque[0] = so.torque;
        inputs.interaction_torque[0] = tau_p;
        self.arm.step(&inputs, H);
        self.shaft_torque = self
            .gear
            .outputs(&HarmonicDriveInputs {
                motor_angle: m.angle,
                motor_speed: m.speed,
                output_torque: self.spring_torque,
            })
            .shaft_torque;
        let tau_user = user_torque(self.k_spring, so.sensed_deflection, 0.0);
        self.adm.step(
            &AdmittanceInputs {
                theta_ik,
                user_torque: tau_user,
            },
            H,
        );
        self.drive.step(&drive_in, H);
        assert!(!self.drive.state().fault, "following-error fault");
        self.arm.state().q[0]
    }
}

fn push() -> PushRelease {
    PushRelease {
        start: 0.5,
        duration: 1.0,
        torque: 5.0,
        ramp: 0.2,
    }
}

#[test]
fn viscous_joint_stays_displaced_by_the_impulse_over_beta() {
    let gains = AdmittancePreset::Viscous.gains(0);
    let mut j = Joint::new(gains);
    let p = push();
    let mut q = 0.0;
    let mut t = 0.0;
    let mut at_5s = 0.0;
    while t < 8.0 {
        q = j.step(p.torque_at(t));
        t += H;
        if (t - 5.0).abs() < 0.5 * H {
            at_5s = q;
        }
    }
    let predicted = p.impulse() / (gains.damping + FRICTION);
    let rel = (q - predicted).abs() / predicted;
    println!(
        "viscous: link displaced {:.4} rad, impulse/(beta+b) = {predicted:.4} rad ({:.2} %), impulse/beta = {:.4} rad",
        q,
        100.0 * rel,
        p.impulse() / gains.damping
    );
    assert!(rel < 0.02, "displacement {q} vs {predicted}");
    // It stays there: no return in the last 3 s.
    assert!(
        (q - at_5s).abs() < 1e-3 * predicted,
        "drifted from {at_5s} to {q}"
    );
}

#[test]
fn viscous_elastic_joint_returns_with_the_predicted_time_constant() {
    let gains = AdmittancePreset::ViscousElastic.gains(0);
    let mut j = Joint::new(gains);
    let p = push();
    let mut rows = Vec::new();
    let mut t = 0.0;
    while t < 12.0 {
        let q = j.step(p.torque_at(t));
        t += H;
        rows.push((t, q));
    }
    let x0 = rows.iter().find(|r| r.0 >= p.end()).unwrap().1;
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.0 > p.end() + 0.3 && r.1 < 0.6 * x0 && r.1 > 0.1 * x0)
        .map(|r| (r.0, r.1.ln()))
        .collect();
    let n = pts.len() as f64;
    let mt = pts.iter().map(|r| r.0).sum::<f64>() / n;
    let my = pts.iter().map(|r| r.1).sum::<f64>() / n;
    let slope = pts.iter().map(|r| (r.0 - mt) * (r.1 - my)).sum::<f64>()
        / pts.iter().map(|r| (r.0 - mt).powi(2)).sum::<f64>();
    let tau = -1.0 / slope;
    let beta = gains.damping + FRICTION;
    let slow = (-beta + (beta * beta - 4.0 * gains.inertia * gains.stiffness).sqrt())
        / (2.0 * gains.inertia);
    let predicted = -1.0 / slow;
    let rel = (tau - predicted).abs() / predicted;
    println!(
        "viscous-elastic: return time constant {tau:.4} s, predicted {predicted:.4} s ({:.2} %), beta/K = {:.4} s",
        100.0 * rel,
        gains.return_time_constant()
    );
    assert!(rel < 0.03, "time constant {tau} vs {predicted}");
    // And it came back: within 1 % of the peak after 8 time constants.
    assert!(rows.last().unwrap().1.abs() < 0.01 * x0);
}
