//! The main job's analysis: a closed-loop exoskeleton exercise run (issue 8) reduced to the
//! figures a therapist or a controls engineer asks for first, and its plots.
//!
//! Per joint: the tracking error before the patient pushes, how far the push moves the
//! joint off its target, how long the joint takes to come back within 1° after the
//! release, and the largest torque the spring carried. The columns come from
//! [`ExerciseColumns`], which the system generator ([`crate::ssd::exoskeleton`]) fills in
//! for its own component names.

use crate::plot::{self, Panel};
use crate::table::RunTable;
use anyhow::{Context, Result, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The return band after a release: |θ − θ_target| below this counts as "back" \[rad\].
pub const RETURN_BAND: f64 = 1.0_f64 * std::f64::consts::PI / 180.0;

/// Columns of one joint in a run's CSV.
#[derive(Debug, Clone)]
pub struct JointColumns {
    /// The joint's reference without the patient: the IK target θ_ik \[rad\].
    pub target: String,
    /// The admittance's commanded position θ_ctrl \[rad\].
    pub command: String,
    /// The link angle \[rad\].
    pub actual: String,
    /// The estimated user torque [N·m].
    pub user_torque: String,
    /// The admittance displacement θ_dyn \[rad\].
    pub theta_dyn: String,
    /// The spring torque [N·m].
    pub spring_torque: String,
}

/// Columns of a whole run, and when the patient pushes each joint.
#[derive(Debug, Clone)]
pub struct ExerciseColumns {
    /// Per joint.
    pub joints: Vec<JointColumns>,
    /// End-effector position actually reached `[x, y, z]` \[m\].
    pub end_effector: [String; 3],
    /// End-effector target `[x, y, z]` \[m\].
    pub end_effector_target: [String; 3],
    /// Per joint: `(start of the push, end of the release)` \[s\].
    pub pushes: Vec<(f64, f64)>,
}

/// The summary of one joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSummary {
    /// RMS of θ − θ_target before the first push (after `settle`) \[rad\].
    pub rmse_before_push: f64,
    /// Largest |θ − θ_target| from the push's start to its release's end \[rad\].
    pub peak_deviation: f64,
    /// From the end of the release until |θ_dyn| stays below [`RETURN_BAND`] (up to the next
    /// push or the end of the run) \[s\]; `None` if it does not come back.
    pub return_time: Option<f64>,
    /// Largest |spring torque| over the run [N·m].
    pub peak_spring_torque: f64,
}

/// Summarises a run; `settle` skips the start-up transient \[s\].
pub fn summarise(run: &RunTable, cols: &ExerciseColumns, settle: f64) -> Result<Vec<JointSummary>> {
    let t = run.time()?;
    if cols.pushes.len() != cols.joints.len() {
        bail!(
            "{} pushes for {} joints",
            cols.pushes.len(),
            cols.joints.len()
        );
    }
    let first_push = cols
        .pushes
        .iter()
        .map(|p| p.0)
        .fold(f64::INFINITY, f64::min);
    let mut out = Vec::new();
    for (j, (c, &(push, release))) in cols.joints.iter().zip(&cols.pushes).enumerate() {
        let target = run.column(&c.target)?;
        let actual = run.column(&c.actual)?;
        let err: Vec<f64> = actual.iter().zip(target).map(|(a, b)| a - b).collect();
        let before: Vec<f64> = t
            .iter()
            .zip(&err)
            .filter(|(t, _)| **t >= settle && **t < first_push)
            .map(|(_, e)| *e)
            .collect();
        if before.is_empty() {
            bail!(
                "joint {}: no samples between {settle} s and the first push",
                j + 1
            );
        }
        let rmse_before_push =
            (before.iter().map(|e| e * e).sum::<f64>() / before.len() as f64).sqrt();
        let peak_deviation = t
            .iter()
            .zip(&err)
            .filter(|(t, _)| **t >= push && **t <= release)
            .map(|(_, e)| e.abs())
            .fold(0.0, f64::max);
        // The window ends at the next push of any joint or at the end of the run.
        let window_end = cols
            .pushes
            .iter()
            .map(|p| p.0)
            .filter(|s| *s > release)
            .fold(*t.last().unwrap_or(&0.0), f64::min);
        // Back = the admittance's yield θ_dyn within the band: the joint then follows θ_ik
        // again up to the position loop's own tracking error (measured before the push).
        let theta_dyn = run.column(&c.theta_dyn)?;
        let window: Vec<(f64, f64)> = t
            .iter()
            .zip(theta_dyn)
            .filter(|(t, _)| **t >= release && **t <= window_end)
            .map(|(t, e)| (*t, e.abs()))
            .collect();
        // The last sample outside the band; back = the sample after it.
        let return_time = match window.iter().rposition(|(_, e)| *e >= RETURN_BAND) {
            None => Some(0.0),
            Some(i) if i + 1 < window.len() => Some(window[i + 1].0 - release),
            Some(_) => None,
        };
        let peak_spring_torque = run
            .column(&c.spring_torque)?
            .iter()
            .fold(0.0, |m: f64, x| m.max(x.abs()));
        out.push(JointSummary {
            rmse_before_push,
            peak_deviation,
            return_time,
            peak_spring_torque,
        });
    }
    Ok(out)
}

/// The summary as a text table (degrees at the edge), with the run's real-time factor.
pub fn format_summary(summary: &[JointSummary], real_time_factor: Option<f64>) -> String {
    let deg = 180.0 / std::f64::consts::PI;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "joint | tracking RMSE before push | peak deviation in push | θ_dyn back within 1° after release | peak spring torque"
    );
    let _ = writeln!(
        s,
        "------|---------------------------|------------------------|------------------------------------|-------------------"
    );
    for (j, r) in summary.iter().enumerate() {
        let back = match r.return_time {
            Some(x) => format!("{x:.2} s"),
            None => "not within the window".into(),
        };
        let _ = writeln!(
            s,
            "{:5} | {:>22.3} °  | {:>19.2} °  | {:>34} | {:>13.2} N·m",
            j + 1,
            r.rmse_before_push * deg,
            r.peak_deviation * deg,
            back,
            r.peak_spring_torque
        );
    }
    if let Some(f) = real_time_factor {
        let _ = writeln!(s, "real-time factor {f:.1}");
    }
    s
}

/// Writes the exercise's figures into `dir`: `<prefix>-joints.png` (target, command and
/// actual angle per joint, degrees), `<prefix>-torques.png` (user torque, θ_dyn, spring
/// torque), `<prefix>-end-effector.png` (the path in the workspace, three projections).
pub fn plots(
    run: &RunTable,
    cols: &ExerciseColumns,
    dir: &Path,
    prefix: &str,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let t = run.time()?;
    let deg = |name: &str| -> Result<Vec<f64>> {
        Ok(run.column(name)?.iter().map(|x| x.to_degrees()).collect())
    };
    let mut written = Vec::new();

    let mut angle_data = Vec::new();
    for c in &cols.joints {
        angle_data.push([deg(&c.target)?, deg(&c.command)?, deg(&c.actual)?]);
    }
    let panels: Vec<Panel> = angle_data
        .iter()
        .enumerate()
        .map(|(j, [target, command, actual])| Panel {
            label: format!("joint {} [deg]", j + 1),
            curves: vec![
                ("target θ_ik".into(), target.as_slice()),
                ("command θ_ctrl".into(), command.as_slice()),
                ("actual θ".into(), actual.as_slice()),
            ],
        })
        .collect();
    let path = dir.join(format!("{prefix}-joints.png"));
    plot::time_series(&path, "Joint angles: target, command, actual", t, &panels)?;
    written.push(path);

    let mut torque_data = Vec::new();
    for c in &cols.joints {
        torque_data.push((
            run.column(&c.user_torque)?.to_vec(),
            deg(&c.theta_dyn)?,
            run.column(&c.spring_torque)?.to_vec(),
        ));
    }
    let mut panels = Vec::new();
    let label = |j: usize| format!("joint {}", j + 1);
    panels.push(Panel {
        label: "user torque [N·m]".into(),
        curves: torque_data
            .iter()
            .enumerate()
            .map(|(j, d)| (label(j), d.0.as_slice()))
            .collect(),
    });
    panels.push(Panel {
        label: "θ_dyn [deg]".into(),
        curves: torque_data
            .iter()
            .enumerate()
            .map(|(j, d)| (label(j), d.1.as_slice()))
            .collect(),
    });
    panels.push(Panel {
        label: "spring torque [N·m]".into(),
        curves: torque_data
            .iter()
            .enumerate()
            .map(|(j, d)| (label(j), d.2.as_slice()))
            .collect(),
    });
    let path = dir.join(format!("{prefix}-torques.png"));
    plot::time_series(
        &path,
        "Admittance: user torque, θ_dyn, spring torque",
        t,
        &panels,
    )?;
    written.push(path);

    let mm = |name: &str| -> Result<Vec<f64>> {
        Ok(run.column(name)?.iter().map(|x| x * 1e3).collect())
    };
    let actual: Vec<Vec<f64>> = cols
        .end_effector
        .iter()
        .map(|c| mm(c))
        .collect::<Result<_>>()?;
    let target: Vec<Vec<f64>> = cols
        .end_effector_target
        .iter()
        .map(|c| mm(c))
        .collect::<Result<_>>()?;
    let path = dir.join(format!("{prefix}-end-effector.png"));
    xy_projections(
        &path,
        "End-effector path in the workspace [mm]",
        ["x", "y", "z"],
        &[("target", &target), ("actual", &actual)],
    )?;
    written.push(path);
    Ok(written)
}

/// Three side-by-side projections (x–y, x–z, y–z) of 3-D paths; `paths` are
/// `(legend, [x, y, z])`.
fn xy_projections(
    path: &Path,
    title: &str,
    axes: [&str; 3],
    paths: &[(&str, &[Vec<f64>])],
) -> Result<()> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| anyhow::anyhow!("plotting failed: {e}");
    let colors = [RGBColor(0, 90, 181), RGBColor(220, 50, 32)];
    let root = BitMapBackend::new(path, (1500, 540)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let text = plot::text_available();
    let root = if text {
        root.titled(title, ("sans-serif", 22))
            .map_err(|e| err(&e))?
    } else {
        root
    };
    let range = |i: usize| {
        let (lo, hi) = paths
            .iter()
            .flat_map(|(_, p)| p[i].iter().copied())
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if lo.is_finite() {
            let pad = ((hi - lo) * 0.05).max(1e-3);
            (lo - pad, hi + pad)
        } else {
            (-1.0, 1.0)
        }
    };
    for (area, (a, b)) in root
        .split_evenly((1, 3))
        .iter()
        .zip([(0usize, 1usize), (0, 2), (1, 2)])
    {
        let (xa, xb) = range(a);
        let (ya, yb) = range(b);
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(xa..xb, ya..yb)
            .map_err(|e| err(&e))?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_desc(axes[a]).y_desc(axes[b]);
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(|e| err(&e))?;
        for (k, (label, p)) in paths.iter().enumerate() {
            let color = colors[k % colors.len()];
            let stride = (p[a].len() / 2500).max(1);
            chart
                .draw_series(LineSeries::new(
                    p[a].iter()
                        .zip(&p[b])
                        .step_by(stride)
                        .map(|(x, y)| (*x, *y)),
                    color.stroke_width(2),
                ))
                .map_err(|e| err(&e))?
                .label(*label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn columns() -> ExerciseColumns {
        ExerciseColumns {
            joints: vec![JointColumns {
                target: "ik.q1".into(),
                command: "adm.theta_ctrl_1".into(),
                actual: "arm.q1".into(),
                user_torque: "adm.user_torque_1".into(),
                theta_dyn: "adm.theta_dyn_1".into(),
                spring_torque: "spring.torque".into(),
            }],
            end_effector: ["fk.x".into(), "fk.y".into(), "fk.z".into()],
            end_effector_target: ["tr.x".into(), "tr.y".into(), "tr.z".into()],
            pushes: vec![(2.0, 3.0)],
        }
    }

    /// A synthetic run with a known answer: 0.1° tracking error, a 10° push that decays
    /// exponentially with τ = 0.5 s after the release: back within 1° after 0.5·ln(10) s.
    #[test]
    fn summary_of_a_known_run() {
        let cols = columns();
        let names = [
            "time",
            "ik.q1",
            "adm.theta_ctrl_1",
            "arm.q1",
            "adm.user_torque_1",
            "adm.theta_dyn_1",
            "spring.torque",
        ];
        let mut run = RunTable::with_columns(&names);
        let h = 1e-3;
        for k in 0..=8000 {
            let t = k as f64 * h;
            let target = 0.3 * t;
            let dev = if t < 2.0 {
                0.1f64.to_radians() * (if k % 2 == 0 { 1.0 } else { -1.0 })
            } else if t <= 3.0 {
                10f64.to_radians() * (t - 2.0)
            } else {
                10f64.to_radians() * (-(t - 3.0) / 0.5).exp()
            };
            run.push_row(&[t, target, target, target + dev, 0.0, dev, 5.0 * (t - 4.0)]);
        }
        let s = summarise(&run, &cols, 0.5).unwrap();
        assert!((s[0].rmse_before_push - 0.1f64.to_radians()).abs() < 1e-9);
        assert!((s[0].peak_deviation - 10f64.to_radians()).abs() < 1e-9);
        let expected = 0.5 * 10f64.ln();
        let got = s[0].return_time.unwrap();
        assert!((got - expected).abs() < 2e-3, "{got} vs {expected}");
        assert!((s[0].peak_spring_torque - 20.0).abs() < 1e-9);
        let table = format_summary(&s, Some(250.0));
        assert!(table.contains("real-time factor 250.0"), "{table}");
    }

    #[test]
    fn a_missing_column_is_named() {
        let run = RunTable::with_columns(&["time", "ik.q1"]);
        let e = summarise(&run, &columns(), 0.0).unwrap_err().to_string();
        assert!(e.contains("arm.q1") || e.contains("no samples"), "{e}");
    }
}
