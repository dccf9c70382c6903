//! Kinematics FMU: forward kinematics of the exoskeleton chains from `kinematics::Chain`.
//!
//! Inputs are the joint angles q1…q3; outputs are the end-effector pose (position and the
//! ZYX roll–pitch–yaw angles of thesis §2.1.1), the continuous orientation representation the
//! ANFIS networks use (the end-effector y axis, `kinematics::InputRepr::Continuous`), and, for
//! 2-dof chains, the 3×2 position Jacobian. Everything is an algebraic function of the inputs
//! (direct feedthrough, computed in `update_outputs`); the model has no state and `do_step`
//! only returns Complete.

use std::path::Path;

use fmu_export::{Context, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable};
use kinematics::{Builtin, Chain, Pose, load_chain};
use serde::{Deserialize, Serialize};

/// Value references, named (as the Reference FMUs' `config.h`). 0 is `time`; the
/// overridable constants keep their numbers in the `overridable_parameters!` table.
/// Joint angles beyond ±1000 rad (160 turns) are not a pose but a unit or wiring error;
/// refused when set.
const MAX_JOINT_ANGLE: f64 = 1000.0;

pub mod vr {
    pub const Q1: u32 = 1;
    pub const Q2: u32 = 2;
    pub const Q3: u32 = 3;
    pub const X: u32 = 10;
    pub const Y: u32 = 11;
    pub const Z: u32 = 12;
    pub const ROLL: u32 = 13;
    pub const PITCH: u32 = 14;
    pub const YAW: u32 = 15;
    pub const R12: u32 = 16;
    pub const R22: u32 = 17;
    pub const R32: u32 = 18;
    pub const CHAIN: u32 = 100;
    pub const CHAIN_FILE: u32 = 101;
}

/// The built-in chains selectable by the `chain` parameter (shared with AnfisIK).
pub static CHAIN_SELECT: EnumType = EnumType {
    name: "ChainSelect",
    description: "Built-in chain of the thesis",
    items: kinematics::CHAIN_ITEMS,
};

/// Output values, recomputed from the inputs by `update_outputs`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Position \[m\].
    pub p: [f64; 3],
    /// ZYX roll φ (about z), pitch θ (about y), yaw ψ (about x) \[rad\].
    pub rpy: [f64; 3],
    /// End-effector y axis in the base frame (r12, r22, r32).
    pub y_axis: [f64; 3],
    /// Position Jacobian, row-major (J11, J12, J21, J22, J31, J32) [m/rad]; zero unless 2 dof.
    pub jacobian: [f64; 6],
}

/// The Kinematics model.
#[derive(Clone, Serialize, Deserialize)]
pub struct KinematicsFmu {
    chain_select: i32,
    chain_file: String,
    chain: Chain,
    q: [f64; 3],
    out: Outputs,
}

impl KinematicsFmu {
    /// The chain in use (the built-in until `initialize` loads `chain_file`).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Loads `chain_file` if set (else the selected built-in), checking that the chain has
    /// two or three joints. Called by `initialize`; public so that tests can give their
    /// own resources directory.
    pub fn load(&mut self, resources: Option<&Path>) -> Result<(), ModelError> {
        let chain = if self.chain_file.is_empty() {
            Builtin::from_item(self.chain_select)
                .ok_or_else(|| ModelError::Failed(format!("chain = {}", self.chain_select)))?
                .chain()
        } else {
            let path = fmu_export::resource_file("chain_file", &self.chain_file, resources)
                .map_err(ModelError::Failed)?;
            let text = path.to_str().ok_or_else(|| {
                ModelError::Failed(format!("chain_file {} is not valid UTF-8", path.display()))
            })?;
            if !path.is_file() {
                return Err(ModelError::Failed(format!(
                    "chain_file `{}`: no such file {}",
                    self.chain_file,
                    path.display()
                )));
            }
            load_chain(text).map_err(|e| {
                ModelError::Failed(format!(
                    "chain_file `{}` ({}): {e:#}",
                    self.chain_file,
                    path.display()
                ))
            })?
        };
        let dof = chain.dof();
        if !(2..=3).contains(&dof) {
            return Err(ModelError::Failed(format!(
                "chain_file `{}`: chain {} has {dof} joints; this FMU takes 2 or 3",
                self.chain_file, chain.name
            )));
        }
        self.chain = chain;
        Ok(())
    }

    /// Forward kinematics of the current inputs (q3 ignored on 2-dof chains).
    pub fn compute(&mut self) {
        let n = self.chain.dof();
        let q = &self.q[..n];
        let t = self.chain.fk(q);
        let pose = Pose::from_isometry(&t);
        let r = t.rotation.to_rotation_matrix();
        let m = r.matrix();
        let mut out = Outputs {
            p: [pose.x, pose.y, pose.z],
            rpy: [pose.roll, pose.pitch, pose.yaw],
            y_axis: [m[(0, 1)], m[(1, 1)], m[(2, 1)]],
            jacobian: [0.0; 6],
        };
        if n == 2 {
            let j = self.chain.position_jacobian(q);
            for row in 0..3 {
                for col in 0..2 {
                    out.jacobian[2 * row + col] = j[(row, col)];
                }
            }
        }
        self.out = out;
    }
}

pub const Q1: u32 = vr::Q1;
pub const Q2: u32 = vr::Q2;
pub const Q3: u32 = vr::Q3;
const ALL_Q: &[u32] = &[vr::Q1, vr::Q2, vr::Q3];
const Q12: &[u32] = &[vr::Q1, vr::Q2];

static VARIABLES: &[Variable<KinematicsFmu>] = &[
    Variable::float64("q1", vr::Q1, |m: &KinematicsFmu| m.q[0])
        .set_f64(|m, x| m.q[0] = x)
        .input()
        .unit("rad")
        .range(-MAX_JOINT_ANGLE, MAX_JOINT_ANGLE)
        .describe("Joint angle 1 (theta1)"),
    Variable::float64("q2", vr::Q2, |m: &KinematicsFmu| m.q[1])
        .set_f64(|m, x| m.q[1] = x)
        .input()
        .unit("rad")
        .range(-MAX_JOINT_ANGLE, MAX_JOINT_ANGLE)
        .describe("Joint angle 2 (theta2)"),
    Variable::float64("q3", vr::Q3, |m: &KinematicsFmu| m.q[2])
        .set_f64(|m, x| m.q[2] = x)
        .input()
        .unit("rad")
        .range(-MAX_JOINT_ANGLE, MAX_JOINT_ANGLE)
        .describe("Joint angle 3 (theta3); unused on 2-dof chains"),
    Variable::float64("x", vr::X, |m: &KinematicsFmu| m.out.p[0])
        .output()
        .unit("m")
        .depends_on(ALL_Q)
        .describe("End-effector position x in the base frame"),
    Variable::float64("y", vr::Y, |m: &KinematicsFmu| m.out.p[1])
        .output()
        .unit("m")
        .depends_on(ALL_Q)
        .describe("End-effector position y in the base frame"),
    Variable::float64("z", vr::Z, |m: &KinematicsFmu| m.out.p[2])
        .output()
        .unit("m")
        .depends_on(ALL_Q)
        .describe("End-effector position z in the base frame"),
    Variable::float64("roll", vr::ROLL, |m: &KinematicsFmu| m.out.rpy[0])
        .output()
        .unit("rad")
        .depends_on(ALL_Q)
        .describe("ZYX roll phi (about z), R = Rz(roll) Ry(pitch) Rx(yaw), in (-pi, pi]"),
    Variable::float64("pitch", vr::PITCH, |m: &KinematicsFmu| m.out.rpy[1])
        .output()
        .unit("rad")
        .depends_on(ALL_Q)
        .describe("ZYX pitch theta (about y), in [-pi/2, pi/2]"),
    Variable::float64("yaw", vr::YAW, |m: &KinematicsFmu| m.out.rpy[2])
        .output()
        .unit("rad")
        .depends_on(ALL_Q)
        .describe("ZYX yaw psi (about x), in (-pi, pi]; 0 at gimbal lock"),
    Variable::float64("r12", vr::R12, |m: &KinematicsFmu| m.out.y_axis[0])
        .output()
        .depends_on(ALL_Q)
        .describe("End-effector y axis, x component (rotation matrix entry r12): continuous ANFIS input"),
    Variable::float64("r22", vr::R22, |m: &KinematicsFmu| m.out.y_axis[1])
        .output()
        .depends_on(ALL_Q)
        .describe("End-effector y axis, y component (r22): continuous ANFIS input"),
    Variable::float64("r32", vr::R32, |m: &KinematicsFmu| m.out.y_axis[2])
        .output()
        .depends_on(ALL_Q)
        .describe("End-effector y axis, z component (r32): continuous ANFIS input"),
    Variable::float64("J11", 20, |m: &KinematicsFmu| m.out.jacobian[0])
        .output()
        .unit("m/rad")
        .depends_on(Q12)
        .describe("Position Jacobian dx/dq1 (2-dof chains; 0 on the 3-dof chain)"),
    Variable::float64("J12", 21, |m: &KinematicsFmu| m.out.jacobian[1])
        .output()
        .unit("m/rad")
        .depends_on(Q12)
        .describe("Position Jacobian dx/dq2 (2-dof chains; 0 on the 3-dof chain)"),
    Variable::float64("J21", 22, |m: &KinematicsFmu| m.out.jacobian[2])
        .output()
        .unit("m/rad")
        .depends_on(Q12)
        .describe("Position Jacobian dy/dq1 (2-dof chains; 0 on the 3-dof chain)"),
    Variable::float64("J22", 23, |m: &KinematicsFmu| m.out.jacobian[3])
        .output()
        .unit("m/rad")
        .depends_on(Q12)
        .describe("Position Jacobian dy/dq2 (2-dof chains; 0 on the 3-dof chain)"),
    Variable::float64("J31", 24, |m: &KinematicsFmu| m.out.jacobian[4])
        .output()
        .unit("m/rad")
        .depends_on(Q12)
        .describe("Position Jacobian dz/dq1 (2-dof chains; 0 on the 3-dof chain)"),
    Variable::float64("J32", 25, |m: &KinematicsFmu| m.out.jacobian[5])
        .output()
        .unit("m/rad")
        .depends_on(Q12)
        .describe("Position Jacobian dz/dq2 (2-dof chains; 0 on the 3-dof chain)"),
    Variable::enumeration("chain", vr::CHAIN, &CHAIN_SELECT, |m: &KinematicsFmu| m.chain_select)
        .set_i32(|m, v| {
            m.chain_select = v;
            // Out-of-range values are kept so that ExitInitializationMode names them.
            if let Some(b) = Builtin::from_item(v) {
                m.chain = b.chain();
            }
        })
        .parameter()
        .describe("Built-in chain; ignored when chain_file is set"),
    Variable::string("chain_file", vr::CHAIN_FILE, |m: &KinematicsFmu| m.chain_file.as_str())
        .set_str(|m, s| m.chain_file = s.to_owned())
        .parameter()
        .describe("TOML/JSON chain file (kinematics crate format, mm/deg by default); absolute, or relative to the FMU's resources/; empty: use `chain`"),
];

impl FmuModel for KinematicsFmu {
    const MODEL_IDENTIFIER: &'static str = "Kinematics";
    const INSTANTIATION_TOKEN: &'static str = "{exocosim-Kinematics-0.1.0-1}";
    const DESCRIPTION: &'static str = "Forward kinematics of the exoskeleton chains (2-dof case study, 2-dof test bench, 3-dof spherical): pose, continuous orientation inputs of the ANFIS, position Jacobian";
    const DOCUMENTATION_HTML: &'static str = include_str!("../documentation.html");

    fn new() -> Self {
        let mut m = KinematicsFmu {
            chain_select: 3,
            chain_file: String::new(),
            chain: Builtin::ThreeDof.chain(),
            q: [0.0; 3],
            out: Outputs::default(),
        };
        m.compute();
        m
    }

    fn variables() -> &'static [Variable<Self>] {
        VARIABLES
    }

    fn validate(&self) -> Result<(), ParamError> {
        if Builtin::from_item(self.chain_select).is_none() {
            return Err(ParamError {
                name: "chain",
                value: self.chain_select as f64,
                allowed: "1 (case_study), 2 (test_bench) or 3 (spherical)".into(),
            });
        }
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut Context) -> Result<(), ModelError> {
        self.load(ctx.resource_dir())?;
        ctx.event(format!(
            "chain {} ({} dof)",
            self.chain.name,
            self.chain.dof()
        ));
        Ok(())
    }

    fn update_outputs(&mut self) {
        self.compute();
    }

    fn do_step(&mut self, _ctx: &mut Context, _t: f64, _h: f64) -> Result<StepResult, ModelError> {
        Ok(StepResult::Complete)
    }
}

fmu_export::export_fmu!(KinematicsFmu);
fmu_export::model_description_tests!(KinematicsFmu);

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_export::by_name;

    fn set(m: &mut KinematicsFmu, name: &str, x: f64) {
        by_name::set_f64(m, name, x)
    }
    fn get(m: &KinematicsFmu, name: &str) -> f64 {
        by_name::get_f64(m, name)
    }
    fn set_enum(m: &mut KinematicsFmu, name: &str, v: i32) {
        by_name::set_i32(m, name, v)
    }

    /// Deterministic configurations spread over the joint ranges (a Halton-like sequence).
    fn configurations(chain: &Chain, n: usize) -> Vec<Vec<f64>> {
        let lim = chain.limits();
        (0..n)
            .map(|k| {
                lim.iter()
                    .enumerate()
                    .map(|(j, l)| {
                        let f = ((k as f64 + 0.5) * [0.618_034, 0.754_877, 0.569_840][j]).fract();
                        l.lower + f * l.span()
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn outputs_match_the_kinematics_crate_on_every_builtin() {
        for (sel, b) in [
            (1, Builtin::TwoDofCaseDh),
            (2, Builtin::TwoDofBenchDh),
            (3, Builtin::ThreeDof),
        ] {
            let chain = b.chain();
            let mut m = KinematicsFmu::new();
            set_enum(&mut m, "chain", sel);
            assert!(m.validate().is_ok());
            m.load(None).unwrap();
            for q in configurations(&chain, 200) {
                for (i, name) in ["q1", "q2", "q3"].iter().enumerate() {
                    set(&mut m, name, q.get(i).copied().unwrap_or(0.7));
                }
                m.update_outputs();
                let pose = chain.fk_pose(&q);
                let feats = kinematics::InputRepr::Continuous.features(&chain.fk(&q));
                let want = [
                    ("x", pose.x),
                    ("y", pose.y),
                    ("z", pose.z),
                    ("roll", pose.roll),
                    ("pitch", pose.pitch),
                    ("yaw", pose.yaw),
                    ("r12", feats[3]),
                    ("r22", feats[4]),
                    ("r32", feats[5]),
                ];
                for (name, w) in want {
                    assert!(
                        (get(&m, name) - w).abs() < 1e-12,
                        "{b:?} {q:?} {name}: {} vs {w}",
                        get(&m, name)
                    );
                }
                let names = ["J11", "J12", "J21", "J22", "J31", "J32"];
                if chain.dof() == 2 {
                    let j = chain.position_jacobian(&q);
                    for (k, name) in names.iter().enumerate() {
                        assert!((get(&m, name) - j[(k / 2, k % 2)]).abs() < 1e-12, "{name}");
                    }
                    // The 2-dof closed form of §2.6.1.
                    let g = kinematics::TwoDof::from_chain(&chain).unwrap();
                    let p = g.position([q[0], q[1]]);
                    assert!((get(&m, "x") - p.x).abs() < 1e-12);
                    assert!((get(&m, "z") - p.z).abs() < 1e-12);
                } else {
                    assert!(names.iter().all(|n| get(&m, n) == 0.0));
                }
            }
        }
    }

    #[test]
    fn jacobian_is_the_derivative_of_the_position_outputs() {
        let mut m = KinematicsFmu::new();
        set_enum(&mut m, "chain", 2);
        m.load(None).unwrap();
        let q0 = [0.1, -0.2];
        let h = 1e-6;
        for col in 0..2 {
            let mut plus = q0;
            let mut minus = q0;
            plus[col] += h;
            minus[col] -= h;
            let mut pos = |q: [f64; 2]| {
                set(&mut m, "q1", q[0]);
                set(&mut m, "q2", q[1]);
                m.update_outputs();
                [get(&m, "x"), get(&m, "y"), get(&m, "z")]
            };
            let (a, b) = (pos(plus), pos(minus));
            set(&mut m, "q1", q0[0]);
            set(&mut m, "q2", q0[1]);
            m.update_outputs();
            for row in 0..3 {
                let fd = (a[row] - b[row]) / (2.0 * h);
                let name = format!("J{}{}", row + 1, col + 1);
                assert!((get(&m, &name) - fd).abs() < 1e-8, "{name}");
            }
        }
    }

    #[test]
    fn q3_does_not_move_a_two_dof_chain() {
        let mut m = KinematicsFmu::new();
        set_enum(&mut m, "chain", 2);
        set(&mut m, "q1", 0.1);
        set(&mut m, "q2", -0.3);
        m.update_outputs();
        let before = m.out;
        set(&mut m, "q3", 2.5);
        m.update_outputs();
        assert_eq!(m.out, before);
        // ...while it does move the 3-dof chain.
        set_enum(&mut m, "chain", 3);
        set(&mut m, "q2", 1.0);
        m.update_outputs();
        let a = m.out;
        set(&mut m, "q3", 0.5);
        m.update_outputs();
        assert!((a.p[0] - m.out.p[0]).abs() > 1e-3);
    }

    #[test]
    fn chain_file_loads_from_resources_and_absolute_paths() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("bench.toml"),
            Builtin::TwoDofBenchDh.source(),
        )
        .unwrap();
        let spec = kinematics::ChainSpec::parse(Builtin::ThreeDof.source()).unwrap();
        let json = dir.path().join("three.json");
        std::fs::write(&json, serde_json::to_string_pretty(&spec).unwrap()).unwrap();
        let mut m = KinematicsFmu::new();
        m.chain_file = "bench.toml".into();
        m.load(Some(dir.path())).unwrap();
        assert_eq!(m.chain(), &Builtin::TwoDofBenchDh.chain());
        m.chain_file = json.display().to_string();
        m.load(None).unwrap();
        assert_eq!(m.chain().dof(), 3);
        let q = [0.2, 1.0, -0.4];
        m.q = q;
        m.update_outputs();
        let want = Builtin::ThreeDof.chain().fk_pose(&q);
        assert!((m.out.p[1] - want.y).abs() < 1e-12);
    }

    // A file that does not exist, a relative path without resources and a one-joint chain
    // are refused with messages naming the parameter and the path.
    #[test]
    fn bad_chain_files_name_the_parameter_and_path() {
        let dir = tempfile::tempdir().unwrap();
        let mut m = KinematicsFmu::new();
        m.chain_file = "missing.toml".into();
        let e = m.load(Some(dir.path())).unwrap_err().to_string();
        assert!(
            e.contains("chain_file")
                && e.contains(&dir.path().join("missing.toml").display().to_string()),
            "{e}"
        );
        let e = m.load(None).unwrap_err().to_string();
        assert!(e.contains("no resources directory"), "{e}");
        std::fs::write(
            dir.path().join("one.toml"),
            "name = \"one\"\nconvention = \"standard\"\n[[links]]\na = 100.0\njoint = { lower = -10.0, upper = 10.0 }\n",
        )
        .unwrap();
        m.chain_file = "one.toml".into();
        let e = m.load(Some(dir.path())).unwrap_err().to_string();
        assert!(e.contains("1 joints"), "{e}");
        std::fs::write(dir.path().join("bad.toml"), "name = 3").unwrap();
        m.chain_file = "bad.toml".into();
        let e = m.load(Some(dir.path())).unwrap_err().to_string();
        assert!(
            e.contains("bad.toml") && e.contains("parsing chain TOML"),
            "{e}"
        );
    }

    #[test]
    fn out_of_range_chain_is_named_by_validate() {
        let mut m = KinematicsFmu::new();
        set_enum(&mut m, "chain", 7);
        assert_eq!(m.validate().unwrap_err().name, "chain");
    }
}
