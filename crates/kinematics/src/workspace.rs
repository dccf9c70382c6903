//! Workspace ("cloud point", §2.6.3, §2.7.2): joint-space sampling over the limits, files in
//! CSV and ASCII PLY, bounding box, sphere fit, and three-view scatter plots.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use nalgebra::{Isometry3, Matrix4, Vector3, Vector4};
use rand::{Rng, SeedableRng};
use serde::Serialize;

use crate::chain::Chain;
use crate::png::Canvas;

/// How joint configurations are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sampling {
    /// Regular grid including both stops; `step` is the wanted spacing [rad], rounded so that
    /// every joint range is divided into whole intervals.
    Grid {
        /// Nominal spacing [rad].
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
    /// Joint angles [rad].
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

/// Axis-aligned bounding box of a point set [m].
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

    /// Edge lengths [m].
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
    /// Centre [m].
    pub centre: [f64; 3],
    /// Radius [m].
    pub radius: f64,
    /// RMS of the radial residuals `|p − c| − r` [m].
    pub rms_residual: f64,
    /// Largest |radial residual| [m].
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

/// Writes samples as CSV: joint angles [rad], position [m], ZYX angles [rad].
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

/// Colours of the plots: workspace points, and up to two overlaid paths.
pub const CLOUD_RGB: [u8; 3] = [120, 150, 210];
/// Colour of the first overlaid path (target trajectory).
pub const PATH_RGB: [u8; 3] = [200, 30, 30];
/// Colour of the second overlaid path (e.g. the IK result).
pub const PATH2_RGB: [u8; 3] = [20, 140, 40];

/// Renders three orthographic views side by side — x–y (top), x–z (front), y–z (side) — each
/// panel `panel` pixels square, with one common scale so the panels compare directly.
/// `overlays` are paths drawn on top with their colours. The image has no text; the caption
/// lives in the documentation.
pub fn three_views(
    points: &[Vector3<f64>],
    overlays: &[(&[Vector3<f64>], [u8; 3])],
    panel: usize,
) -> Canvas {
    let mut all: Vec<Vector3<f64>> = points.to_vec();
    for (o, _) in overlays {
        all.extend_from_slice(o);
    }
    let mut canvas = Canvas::new(3 * panel, panel);
    let Some(bb) = BoundingBox::of(&all) else {
        return canvas;
    };
    let extent = bb.size().iter().cloned().fold(1e-9, f64::max);
    let margin = panel as f64 * 0.06;
    let scale = (panel as f64 - 2.0 * margin) / extent;
    let views = [(0usize, 1usize), (0, 2), (1, 2)];
    for (v, &(h, k)) in views.iter().enumerate() {
        let x0 = (v * panel) as f64;
        let centre_h = 0.5 * (bb.min[h] + bb.max[h]);
        let centre_k = 0.5 * (bb.min[k] + bb.max[k]);
        let to_px = |p: &Vector3<f64>| {
            let px = x0 + 0.5 * panel as f64 + (p[h] - centre_h) * scale;
            let py = 0.5 * panel as f64 - (p[k] - centre_k) * scale;
            (px.round() as i64, py.round() as i64)
        };
        canvas.frame(
            x0 as i64 + 2,
            2,
            x0 as i64 + panel as i64 - 3,
            panel as i64 - 3,
            [160, 160, 160],
        );
        for p in points {
            let (x, y) = to_px(p);
            canvas.dot(x, y, 0, CLOUD_RGB);
        }
        // The first overlay (the target) is drawn wider so a path drawn over it stays visible.
        for (o, (path, rgb)) in overlays.iter().enumerate() {
            let r = if o == 0 { 2 } else { 1 };
            for p in path.iter() {
                let (x, y) = to_px(p);
                canvas.dot(x, y, r, *rgb);
            }
        }
    }
    canvas
}

/// Renders time series as stacked panels (one per entry of `panels`), each `width` × `height`
/// pixels, every panel scaled to the range of its own series. A series is drawn as one dot per
/// pixel column (min–max over the samples falling in that column), so a jump shows as a
/// vertical streak. No text, as for [`three_views`].
pub fn time_series(panels: &[Vec<(&[f64], [u8; 3])>], width: usize, height: usize) -> Canvas {
    let mut canvas = Canvas::new(width, height * panels.len().max(1));
    for (p, series) in panels.iter().enumerate() {
        let y0 = (p * height) as i64;
        canvas.frame(
            2,
            y0 + 2,
            width as i64 - 3,
            y0 + height as i64 - 3,
            [160, 160, 160],
        );
        let (lo, hi) = series
            .iter()
            .flat_map(|(s, _)| s.iter())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(*v), h.max(*v))
            });
        if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
            continue;
        }
        let margin = height as f64 * 0.08;
        let to_y = |v: f64| {
            y0 + (height as f64 - margin - (v - lo) / (hi - lo) * (height as f64 - 2.0 * margin))
                .round() as i64
        };
        for (s, rgb) in series {
            let n = s.len().max(1);
            for x in 0..width {
                let a = x * n / width;
                let b = ((x + 1) * n / width).max(a + 1).min(n);
                // Include the previous column's last sample so a jump between columns is drawn.
                let (mn, mx) = s[a.saturating_sub(1)..b]
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                        (l.min(*v), h.max(*v))
                    });
                for y in to_y(mx)..=to_y(mn) {
                    canvas.set(x as i64, y, *rgb);
                }
            }
        }
    }
    canvas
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
    fn time_series_marks_a_jump_as_a_vertical_streak() {
        let mut s = vec![0.0; 100];
        s.extend(vec![1.0; 100]);
        let c = time_series(&[vec![(&s[..], PATH_RGB)]], 200, 100);
        // Column 100 holds the step: it is painted from the low to the high level.
        let painted = (0..100)
            .filter(|&y| c.get(100, y) == Some(PATH_RGB))
            .count();
        assert!(painted > 50, "{painted}");
        assert_eq!(c.get(50, 20), Some([255, 255, 255]));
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
