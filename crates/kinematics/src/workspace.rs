//! Workspace ("cloud point", §2.6.3, §2.7.2): joint-space sampling over the limits, files in
//! CSV and ASCII PLY, bounding box and sphere fit. (The three-view figures are drawn with
//! plotters by the `exocosim` binary, `sea_analysis::plot::three_views`.)

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use nalgebra::{Isometry3, Matrix4, Vector3, Vector4};
use rand::{Rng, SeedableRng};
use serde::Serialize;

use crate::chain::Chain;

/// How joint configurations are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sampling {
    /// Regular grid including both stops; `step` is the wanted spacing \[rad\], rounded so that
    /// every joint range is divided into whole intervals.
    Grid {
        /// Nominal spacing \[rad\].
        step: f64,
    },
    /// Uniform random configurations, reproducible from `seed`.
    Random {
        /// Number of samples.
        count: usize,
        /// Seed of the ChaCha8 generator.
        seed: u64,
    },
}

/// One workspace sample: the joint configuration and the end-effector transform it reaches.
#[derive(Debug, Clone)]
pub struct Sample {
    /// Joint angles \[rad\].
    pub q: Vec<f64>,
    /// End-effector pose in the base frame.
    pub pose: Isometry3<f64>,
}

/// Draws joint configurations over the chain's limits.
pub fn sample_joints(chain: &Chain, sampling: Sampling) -> Vec<Vec<f64>> {
    let limits = chain.limits();
    match sampling {
        Sampling::Grid { step } => {
            assert!(step > 0.0, "grid step must be positive");
            let axes: Vec<Vec<f64>> = limits
                .iter()
                .map(|l| {
                    let n = (l.span() / step).round().max(1.0) as usize;
                    (0..=n)
                        .map(|k| l.lower + l.span() * k as f64 / n as f64)
                        .collect()
                })
                .collect();
            let total: usize = axes.iter().map(Vec::len).product();
            let mut out = Vec::with_capacity(total);
            for mut idx in 0..total {
                let mut q = vec![0.0; axes.len()];
                for (j, axis) in axes.iter().enumerate().rev() {
                    q[j] = axis[idx % axis.len()];
                    idx /= axis.len();
                }
                out.push(q);
            }
            out
        }
        Sampling::Random { count, seed } => {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            (0..count)
                .map(|_| {
                    limits
                        .iter()
                        .map(|l| rng.random_range(l.lower..=l.upper))
                        .collect()
                })
                .collect()
        }
    }
}

/// Samples the workspace: joint configurations and their forward kinematics.
pub fn sample(chain: &Chain, sampling: Sampling) -> Vec<Sample> {
    sample_joints(chain, sampling)
        .into_iter()
        .map(|q| Sample {
            pose: chain.fk(&q),
            q,
        })
        .collect()
}

/// Axis-aligned bounding box of a point set \[m\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoundingBox {
    /// Smallest coordinates.
    pub min: [f64; 3],
    /// Largest coordinates.
    pub max: [f64; 3],
}

impl BoundingBox {
    /// Box of the given points; `None` for an empty set.
    pub fn of(points: &[Vector3<f64>]) -> Option<Self> {
        let first = points.first()?;
        let mut b = Self {
            min: [first.x, first.y, first.z],
            max: [first.x, first.y, first.z],
        };
        for p in points {
            for k in 0..3 {
                b.min[k] = b.min[k].min(p[k]);
                b.max[k] = b.max[k].max(p[k]);
            }
        }
        Some(b)
    }

    /// Edge lengths \[m\].
    pub fn size(&self) -> [f64; 3] {
        [
            self.max[0] - self.min[0],
            self.max[1] - self.min[1],
            self.max[2] - self.min[2],
        ]
    }
}

/// Result of a least-squares sphere fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SphereFit {
    /// Centre \[m\].
    pub centre: [f64; 3],
    /// Radius \[m\].
    pub radius: f64,
    /// RMS of the radial residuals `|p − c| − r` \[m\].
    pub rms_residual: f64,
    /// Largest |radial residual| \[m\].
    pub max_residual: f64,
}

/// Fits a sphere to points with the algebraic least-squares form
/// `|p|² = 2 c·p + (r² − |c|²)`, which is linear in `(c, r² − |c|²)` and so needs no start
/// value; the 4×4 normal equations are accumulated point by point. Residuals are then measured
/// geometrically. Returns `None` for fewer than four points or a degenerate (planar) set.
pub fn fit_sphere(points: &[Vector3<f64>]) -> Option<SphereFit> {
    if points.len() < 4 {
        return None;
    }
    // Centre the data first so the normal equations stay well conditioned far from the origin.
    let mean = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    let mut ata = Matrix4::zeros();
    let mut atb = Vector4::zeros();
    for p in points {
        let d = p - mean;
        let row = Vector4::new(2.0 * d.x, 2.0 * d.y, 2.0 * d.z, 1.0);
        ata += row * row.transpose();
        atb += row * d.norm_squared();
    }
    let sol = ata.cholesky()?.solve(&atb);
    let c = Vector3::new(sol[0], sol[1], sol[2]);
    let r2 = sol[3] + c.norm_squared();
    if r2 <= 0.0 {
        return None;
    }
    let radius = r2.sqrt();
    let (mut sq, mut max) = (0.0f64, 0.0f64);
    for p in points {
        let e = (p - mean - c).norm() - radius;
        sq += e * e;
        max = max.max(e.abs());
    }
    let centre = c + mean;
    Some(SphereFit {
        centre: [centre.x, centre.y, centre.z],
        radius,
        rms_residual: (sq / points.len() as f64).sqrt(),
        max_residual: max,
    })
}

/// Writes samples as CSV: joint angles \[rad\], position \[m\], ZYX angles \[rad\].
pub fn write_csv(path: &Path, samples: &[Sample]) -> anyhow::Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
    let dof = samples.first().map_or(0, |s| s.q.len());
    let mut header: Vec<String> = (1..=dof).map(|i| format!("q{i}_rad")).collect();
    header.extend(["x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad"].map(String::from));
    w.write_record(&header)?;
    for s in samples {
        let pose = crate::pose::Pose::from_isometry(&s.pose);
        let mut rec: Vec<String> = s.q.iter().map(|v| format!("{v:.9}")).collect();
        rec.extend(
            [pose.x, pose.y, pose.z, pose.roll, pose.pitch, pose.yaw].map(|v| format!("{v:.9}")),
        );
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}

/// Writes positions as an ASCII PLY point cloud (vertex x, y, z as float, metres), readable by
/// MeshLab, CloudCompare and Blender.
pub fn write_ply(path: &Path, points: &[Vector3<f64>]) -> anyhow::Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    write_ply_to(&mut w, points)?;
    w.flush()?;
    Ok(())
}

/// PLY body writer, separate from the file so tests can check the text.
pub fn write_ply_to(w: &mut impl Write, points: &[Vector3<f64>]) -> std::io::Result<()> {
    writeln!(w, "ply")?;
    writeln!(w, "format ascii 1.0")?;
    writeln!(w, "comment exocosim kinematics workspace, metres")?;
    writeln!(w, "element vertex {}", points.len())?;
    writeln!(w, "property float x")?;
    writeln!(w, "property float y")?;
    writeln!(w, "property float z")?;
    writeln!(w, "end_header")?;
    for p in points {
        writeln!(w, "{:.6} {:.6} {:.6}", p.x, p.y, p.z)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Builtin;

    #[test]
    fn grid_includes_both_stops_and_counts_match() {
        let chain = Builtin::TwoDofBenchDh.chain();
        let q = sample_joints(
            &chain,
            Sampling::Grid {
                step: 5f64.to_radians(),
            },
        );
        // 30°/5° + 1 = 7 and 35°/5° + 1 = 8 points.
        assert_eq!(q.len(), 7 * 8);
        let lim = chain.limits();
        assert!(q.iter().any(|c| (c[0] - lim[0].lower).abs() < 1e-15 && (c[1] - lim[1].upper).abs() < 1e-15));
        assert!(
            q.iter()
                .all(|c| c.iter().zip(&lim).all(|(v, l)| l.contains(*v, 1e-12)))
        );
    }

    #[test]
    fn sphere_fit_recovers_a_known_sphere_and_flags_non_spheres() {
        let c = Vector3::new(0.3, -0.9, 0.2);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let pts: Vec<_> = (0..500)
            .map(|_| {
                let v = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(0.2..1.0),
                )
                .normalize();
                c + v * 0.25
            })
            .collect();
        let fit = fit_sphere(&pts).unwrap();
        assert!((Vector3::from(fit.centre) - c).norm() < 1e-9 && (fit.radius - 0.25).abs() < 1e-9);
        assert!(fit.max_residual < 1e-9);
        // A cube's corners and edges are no sphere: the residual must show it.
        let cube: Vec<_> = (0..1000)
            .map(|i| Vector3::new((i % 10) as f64, ((i / 10) % 10) as f64, (i / 100) as f64))
            .collect();
        assert!(fit_sphere(&cube).unwrap().rms_residual > 0.5);
    }

    #[test]
    fn ply_header_counts_vertices() {
        let mut buf = Vec::new();
        write_ply_to(&mut buf, &[Vector3::new(1.0, 2.0, 3.0), Vector3::zeros()]).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert!(text.contains("element vertex 2\n"));
        assert!(
            text.ends_with("end_header\n1.000000 2.000000 3.000000\n0.000000 0.000000 0.000000\n")
        );
    }
}
