//! Chain description files (TOML or JSON) and the built-in chains of the thesis.
//!
//! A file is written in the units of a drawing (millimetres, degrees by default) so that a DH
//! table can be copied in as printed; [`ChainSpec::to_chain`] converts to SI once.
//!
//! ```toml
//! name = "3dof"
//! convention = "modified"          # or "standard"
//! length_unit = "mm"               # "m" | "mm"
//! angle_unit = "deg"               # "rad" | "deg"
//! base = [{ ty = -950.186 }, { rz = 20.0 }, { rx = 90.0 }]
//! tool = [{ ty = -107.8 }]
//!
//! [[links]]
//! a = 0.0
//! alpha = 0.0
//! d = -721.02
//! joint = { lower = -64.0, upper = 46.0 }   # omit for a fixed row; `theta` is its angle
//! ```

use std::path::Path;

use anyhow::{Context, bail};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::chain::{Chain, Convention, Limits, Link};

/// Length unit of a chain file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LengthUnit {
    /// Metres.
    M,
    /// Millimetres (the thesis tables).
    #[default]
    Mm,
}

/// Angle unit of a chain file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AngleUnit {
    /// Radians.
    Rad,
    /// Degrees (the thesis tables).
    #[default]
    Deg,
}

/// One elementary transform of a constant base or tool transform, composed left to right as
/// in `T_y(t_y1) · R_z(β1) · R_x(β2)` of §2.7.1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Elementary {
    /// Translation along x.
    Tx(f64),
    /// Translation along y.
    Ty(f64),
    /// Translation along z.
    Tz(f64),
    /// Rotation about x.
    Rx(f64),
    /// Rotation about y.
    Ry(f64),
    /// Rotation about z.
    Rz(f64),
}

/// Joint limits as written in a file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LimitsSpec {
    /// Lower stop (file angle unit).
    pub lower: f64,
    /// Upper stop (file angle unit).
    pub upper: f64,
}

/// One DH row as written in a file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkSpec {
    /// Link length (file length unit).
    #[serde(default)]
    pub a: f64,
    /// Twist (file angle unit).
    #[serde(default)]
    pub alpha: f64,
    /// Offset (file length unit).
    #[serde(default)]
    pub d: f64,
    /// Fixed angle of a fixed row, or offset added to the joint variable (file angle unit).
    #[serde(default)]
    pub theta: f64,
    /// Present for a revolute joint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint: Option<LimitsSpec>,
}

/// A whole chain file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainSpec {
    /// Chain name.
    pub name: String,
    /// DH convention of the rows.
    pub convention: Convention,
    /// Unit of `a`, `d` and translations.
    #[serde(default)]
    pub length_unit: LengthUnit,
    /// Unit of `alpha`, `theta`, rotations and limits.
    #[serde(default)]
    pub angle_unit: AngleUnit,
    /// Constant base transform, composed left to right.
    #[serde(default)]
    pub base: Vec<Elementary>,
    /// Constant tool transform, composed left to right.
    #[serde(default)]
    pub tool: Vec<Elementary>,
    /// DH rows, base to tip.
    pub links: Vec<LinkSpec>,
}

impl ChainSpec {
    fn compose(&self, parts: &[Elementary]) -> Isometry3<f64> {
        let l = |v: f64| self.length(v);
        let a = |v: f64| self.angle(v);
        parts.iter().fold(Isometry3::identity(), |acc, e| {
            let step = match *e {
                Elementary::Tx(v) => Isometry3::from_parts(
                    Translation3::new(l(v), 0.0, 0.0),
                    UnitQuaternion::identity(),
                ),
                Elementary::Ty(v) => Isometry3::from_parts(
                    Translation3::new(0.0, l(v), 0.0),
                    UnitQuaternion::identity(),
                ),
                Elementary::Tz(v) => Isometry3::from_parts(
                    Translation3::new(0.0, 0.0, l(v)),
                    UnitQuaternion::identity(),
                ),
                Elementary::Rx(v) => rot(Vector3::x_axis(), a(v)),
                Elementary::Ry(v) => rot(Vector3::y_axis(), a(v)),
                Elementary::Rz(v) => rot(Vector3::z_axis(), a(v)),
            };
            acc * step
        })
    }

    fn angle(&self, v: f64) -> f64 {
        match self.angle_unit {
            AngleUnit::Rad => v,
            AngleUnit::Deg => v.to_radians(),
        }
    }

    fn length(&self, v: f64) -> f64 {
        match self.length_unit {
            LengthUnit::M => v,
            LengthUnit::Mm => v * 1e-3,
        }
    }

    /// Converts to an SI [`Chain`], checking that the description is usable.
    pub fn to_chain(&self) -> anyhow::Result<Chain> {
        let mut links = Vec::with_capacity(self.links.len());
        for (i, l) in self.links.iter().enumerate() {
            let joint = match l.joint {
                Some(lim) => {
                    let lim = Limits {
                        lower: self.angle(lim.lower),
                        upper: self.angle(lim.upper),
                    };
                    if !(lim.lower.is_finite() && lim.upper.is_finite() && lim.lower < lim.upper) {
                        bail!(
                            "chain {}: link {} has limits lower {} >= upper {}",
                            self.name,
                            i + 1,
                            lim.lower,
                            lim.upper
                        );
                    }
                    Some(lim)
                }
                None => None,
            };
            links.push(Link {
                a: self.length(l.a),
                alpha: self.angle(l.alpha),
                d: self.length(l.d),
                theta: self.angle(l.theta),
                joint,
            });
        }
        if links.iter().all(|l| l.joint.is_none()) {
            bail!("chain {} has no revolute joint", self.name);
        }
        Ok(Chain {
            name: self.name.clone(),
            convention: self.convention,
            base: self.compose(&self.base),
            tool: self.compose(&self.tool),
            links,
        })
    }

    /// Parses TOML or JSON text; JSON is recognised by a leading `{`.
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        if text.trim_start().starts_with('{') {
            serde_json::from_str(text).context("parsing chain JSON")
        } else {
            toml::from_str(text).context("parsing chain TOML")
        }
    }
}

fn rot(axis: nalgebra::Unit<Vector3<f64>>, angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&axis, angle),
    )
}

/// Built-in chains, shipped as the files under `crates/kinematics/chains/` (compiled in so that
/// the files and the built-ins cannot drift apart).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Builtin {
    /// 2-dof case study, standard DH (Tables 2.8, 2.10).
    TwoDofCaseDh,
    /// 2-dof case study, modified DH (Tables 2.9, 2.10).
    TwoDofCaseMdh,
    /// 2-dof test bench, standard DH (Tables 2.11, 2.12).
    TwoDofBenchDh,
    /// 2-dof test bench, modified DH (Tables 2.11, 2.12 in the form of Table 2.9).
    TwoDofBenchMdh,
    /// 3-dof spherical chain, modified DH (Tables 2.13, 2.14, §2.7.1).
    ThreeDof,
}

/// The chains an FMU `chain` enumeration offers, as `(item name, value, description)`,
/// with [`Builtin::from_item`] mapping a value back. Shared by the Kinematics and AnfisIK
/// FMUs so their `ChainSelect` types agree.
pub static CHAIN_ITEMS: &[(&str, i32, &str)] = &[
    (
        "case_study",
        1,
        "2-dof scapular chain, case study (Tables 2.8, 2.10; standard DH)",
    ),
    (
        "test_bench",
        2,
        "2-dof scapular chain, test bench (Tables 2.11, 2.12; standard DH)",
    ),
    (
        "spherical",
        3,
        "3-dof spherical glenohumeral chain (Tables 2.13, 2.14; modified DH)",
    ),
];

impl Builtin {
    /// The built-in of a [`CHAIN_ITEMS`] value (`None` outside 1…3).
    pub fn from_item(value: i32) -> Option<Builtin> {
        match value {
            1 => Some(Self::TwoDofCaseDh),
            2 => Some(Self::TwoDofBenchDh),
            3 => Some(Self::ThreeDof),
            _ => None,
        }
    }

    /// Every built-in.
    pub const ALL: [Builtin; 5] = [
        Self::TwoDofCaseDh,
        Self::TwoDofCaseMdh,
        Self::TwoDofBenchDh,
        Self::TwoDofBenchMdh,
        Self::ThreeDof,
    ];

    /// File text.
    pub fn source(self) -> &'static str {
        match self {
            Self::TwoDofCaseDh => include_str!("../chains/2dof-case-dh.toml"),
            Self::TwoDofCaseMdh => include_str!("../chains/2dof-case-mdh.toml"),
            Self::TwoDofBenchDh => include_str!("../chains/2dof-bench-dh.toml"),
            Self::TwoDofBenchMdh => include_str!("../chains/2dof-bench-mdh.toml"),
            Self::ThreeDof => include_str!("../chains/3dof.toml"),
        }
    }

    /// Parsed chain. The embedded files are tested, so failure here is a build defect.
    pub fn chain(self) -> Chain {
        ChainSpec::parse(self.source())
            .and_then(|s| s.to_chain())
            .expect("built-in chain files are valid")
    }

    /// Looks a built-in up by the names the CLI accepts (`2dof-case`, `2dof-case-mdh`,
    /// `2dof-bench`, `2dof-bench-mdh`, `3dof`).
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "2dof-case" | "2dof-case-dh" => Self::TwoDofCaseDh,
            "2dof-case-mdh" => Self::TwoDofCaseMdh,
            "2dof-bench" | "2dof-bench-dh" => Self::TwoDofBenchDh,
            "2dof-bench-mdh" => Self::TwoDofBenchMdh,
            "3dof" => Self::ThreeDof,
            _ => return None,
        })
    }
}

/// Resolves a CLI chain argument: a built-in name or a path to a TOML/JSON chain file.
pub fn load_chain(name_or_path: &str) -> anyhow::Result<Chain> {
    if let Some(b) = Builtin::from_name(name_or_path) {
        return Ok(b.chain());
    }
    let path = Path::new(name_or_path);
    let text = std::fs::read_to_string(path).with_context(|| {
        format!("`{name_or_path}` is neither a built-in chain nor a readable file")
    })?;
    ChainSpec::parse(&text)?
        .to_chain()
        .with_context(|| format!("loading chain file {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_and_has_the_table_dof() {
        for b in Builtin::ALL {
            let c = b.chain();
            let dof = if b == Builtin::ThreeDof { 3 } else { 2 };
            assert_eq!(c.dof(), dof, "{b:?}");
        }
        let lim = Builtin::ThreeDof.chain().limits();
        assert!(
            (lim[1].lower.to_degrees() - 3.0).abs() < 1e-12
                && (lim[2].upper.to_degrees() - 130.0).abs() < 1e-12
        );
    }

    #[test]
    fn json_and_toml_describe_the_same_chain() {
        let spec = ChainSpec::parse(Builtin::ThreeDof.source()).unwrap();
        let json = serde_json::to_string(&spec).unwrap();
        assert_eq!(ChainSpec::parse(&json).unwrap(), spec);
    }

    #[test]
    fn bad_files_are_rejected() {
        let bad = "name = \"x\"\nconvention = \"standard\"\n[[links]]\nd = 1.0\njoint = { lower = 10.0, upper = -10.0 }\n";
        assert!(ChainSpec::parse(bad).unwrap().to_chain().is_err());
        assert!(ChainSpec::parse("name = \"x\"\nconvention = \"sideways\"\nlinks = []\n").is_err());
    }
}
