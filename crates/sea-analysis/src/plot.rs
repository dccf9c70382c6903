//! PNG figures with plotters: Bode magnitude, stacked time series, τ–Δθ scatter with the
//! fitted line, residuals. Text uses the system's sans-serif font through fontconfig
//! (plotters' `ttf` feature; on Debian the `fonts-dejavu-core` and `libfontconfig1`
//! packages, `libfontconfig1-dev` to build). Without a usable font the figures are drawn
//! unlabelled instead of failing.

use crate::frf::Frf;
use crate::regress::LinearFit;
use anyhow::{Result, anyhow};
use plotters::prelude::*;
use std::path::Path;

const PALETTE: [RGBColor; 4] = [
    RGBColor(0, 90, 181),
    RGBColor(220, 50, 32),
    RGBColor(26, 133, 55),
    RGBColor(140, 80, 160),
];

/// Whether a sans-serif font can be rendered (checked once).
pub fn text_available() -> bool {
    static AVAILABLE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *AVAILABLE.get_or_init(|| ("sans-serif", 12).into_font().box_size("Hz").is_ok())
}

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e}")
}

fn range_of(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-12 + lo.abs() * 1e-6);
    (lo - pad, hi + pad)
}

type LinearChart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A captioned chart with labelled axes over the given ranges (unlabelled without a font).
fn labelled_chart<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
    x_desc: &str,
    y_desc: &str,
) -> Result<LinearChart<'a, 'b>> {
    labelled_chart_ticks(root, title, x, y, (x_desc, y_desc), None)
}

/// As [`labelled_chart`], with `ticks` = (labels per axis, decimals) for narrow panels.
fn labelled_chart_ticks<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
    (x_desc, y_desc): (&str, &str),
    ticks: Option<(usize, usize)>,
) -> Result<LinearChart<'a, 'b>> {
    let mut builder = ChartBuilder::on(root);
    if text_available() {
        builder.caption(title, ("sans-serif", 20));
    }
    let mut chart = builder
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    let format = |v: &f64| format!("{v:.*}", ticks.map_or(1, |t| t.1));
    if text_available() {
        mesh.x_desc(x_desc).y_desc(y_desc);
        if let Some((n, _)) = ticks {
            mesh.x_labels(n)
                .y_labels(n)
                .x_label_formatter(&format)
                .y_label_formatter(&format);
        }
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(err)?;
    Ok(chart)
}

/// Up to ~20 000 translucent sample dots (more only blur the figure and slow it down),
/// with a legend entry when `label` is given.
fn draw_samples(
    chart: &mut LinearChart<'_, '_>,
    x: &[f64],
    y: &[f64],
    label: Option<&str>,
) -> Result<()> {
    let stride = (x.len() / 20_000).max(1);
    let anno = chart
        .draw_series(
            x.iter()
                .zip(y)
                .step_by(stride)
                .map(|(a, b)| Circle::new((*a, *b), 1, PALETTE[0].mix(0.35).filled())),
        )
        .map_err(err)?;
    if let Some(label) = label {
        anno.label(label)
            .legend(|(x, y)| Circle::new((x + 10, y), 3, PALETTE[0].filled()));
    }
    Ok(())
}

/// Bode magnitude (dB of |H|) of one or more responses between `f_min` and `f_max`, with
/// an optional vertical marker per series (e.g. the thesis's measured resonance).
pub fn bode_magnitude(
    path: &Path,
    title: &str,
    y_label: &str,
    series: &[(String, &Frf, Option<f64>)],
    f_min: f64,
    f_max: f64,
) -> Result<()> {
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let points: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|(_, frf, _)| {
            frf.frequency
                .iter()
                .zip(frf.magnitude())
                .filter(|(f, m)| **f >= f_min && **f <= f_max && *m > 0.0)
                .map(|(f, m)| (*f, 20.0 * m.log10()))
                .collect()
        })
        .collect();
    let (lo, hi) = range_of(points.iter().flatten().map(|p| p.1));
    let mut builder = ChartBuilder::on(&root);
    if text_available() {
        builder.caption(title, ("sans-serif", 22));
    }
    let mut chart = builder
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((f_min..f_max).log_scale(), lo..hi)
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    if text_available() {
        mesh.x_desc("frequency [Hz]").y_desc(y_label);
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(err)?;
    for (i, ((label, _, marker), pts)) in series.iter().zip(&points).enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
            .map_err(err)?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        if let Some(f) = marker {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(*f, lo), (*f, hi)],
                    6,
                    4,
                    color.stroke_width(1),
                ))
                .map_err(err)?;
        }
    }
    if text_available() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// One panel of a stacked time-series figure.
pub struct Panel<'a> {
    /// Y-axis label (with unit).
    pub label: String,
    /// Curves: (legend, values).
    pub curves: Vec<(String, &'a [f64])>,
}

/// Stacked time series sharing the time axis.
pub fn time_series(path: &Path, title: &str, time: &[f64], panels: &[Panel]) -> Result<()> {
    let height = 60 + 220 * panels.len() as u32;
    let root = BitMapBackend::new(path, (1000, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root = if text_available() {
        root.titled(title, ("sans-serif", 22)).map_err(err)?
    } else {
        root
    };
    let areas = root.split_evenly((panels.len(), 1));
    let (t0, t1) = (*time.first().unwrap_or(&0.0), *time.last().unwrap_or(&1.0));
    // At most ~2500 points per curve keeps the PNG quick to draw and small.
    let stride = (time.len() / 2500).max(1);
    for (area, panel) in areas.iter().zip(panels) {
        let (lo, hi) = range_of(panel.curves.iter().flat_map(|(_, v)| v.iter().copied()));
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(35)
            .y_label_area_size(80)
            .build_cartesian_2d(t0..t1.max(t0 + 1e-9), lo..hi)
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        if text_available() {
            mesh.x_desc("time [s]").y_desc(panel.label.as_str());
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(err)?;
        for (i, (label, values)) in panel.curves.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    time.iter()
                        .zip(values.iter())
                        .step_by(stride)
                        .map(|(t, v)| (*t, *v)),
                    color.stroke_width(1),
                ))
                .map_err(err)?
                .label(label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        if panel.curves.len() > 1 && text_available() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// A point cloud and overlaid paths in three orthographic views — x–y (top), x–z
/// (front), y–z (side) — side by side with one common scale, axes in mm and a legend
/// (the kinematics' workspace and trajectory figures). Points are in metres.
pub fn three_views(
    path: &Path,
    title: &str,
    cloud: (&str, &[[f64; 3]]),
    paths: &[(&str, &[[f64; 3]])],
    panel: u32,
) -> Result<()> {
    let panel = panel.max(120);
    let root = BitMapBackend::new(path, (3 * panel, panel + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root = if text_available() {
        root.titled(title, ("sans-serif", 20)).map_err(err)?
    } else {
        root
    };
    let mm = |p: &[f64; 3], k: usize| p[k] * 1e3;
    let all = || {
        cloud
            .1
            .iter()
            .chain(paths.iter().flat_map(|(_, p)| p.iter()))
    };
    // One scale for all three views: every axis spans the largest extent.
    let ranges: Vec<(f64, f64)> = (0..3).map(|k| range_of(all().map(|p| mm(p, k)))).collect();
    let half = ranges.iter().map(|(lo, hi)| hi - lo).fold(1e-9, f64::max) / 2.0;
    let span = |k: usize| {
        let c = 0.5 * (ranges[k].0 + ranges[k].1);
        (c - half, c + half)
    };
    let areas = root.split_evenly((1, 3));
    for (area, (h, v)) in areas.iter().zip([(0usize, 1usize), (0, 2), (1, 2)]) {
        let names = ["x [mm]", "y [mm]", "z [mm]"];
        let view = format!("{} – {}", &names[h][..1], &names[v][..1]);
        let axes = (names[h], names[v]);
        let mut chart = labelled_chart_ticks(area, &view, span(h), span(v), axes, Some((6, 0)))?;
        let cloud_series = chart
            .draw_series(
                cloud
                    .1
                    .iter()
                    .map(|p| Circle::new((mm(p, h), mm(p, v)), 1, PALETTE[0].mix(0.25).filled())),
            )
            .map_err(err)?;
        if !cloud.1.is_empty() {
            cloud_series
                .label(cloud.0)
                .legend(|(x, y)| Circle::new((x + 10, y), 3, PALETTE[0].filled()));
        }
        for (i, (label, points)) in paths.iter().enumerate() {
            let color = PALETTE[(i + 1) % PALETTE.len()];
            // The first path (the target) is drawn wider so one drawn over it stays visible.
            let width = if i == 0 { 3 } else { 1 };
            chart
                .draw_series(LineSeries::new(
                    points.iter().map(|p| (mm(p, h), mm(p, v))),
                    color.stroke_width(width),
                ))
                .map_err(err)?
                .label(*label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        if text_available() && (!cloud.1.is_empty() || !paths.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// τ–Δθ scatter with the fitted line (Figs 3.9, 3.12).
pub fn scatter_with_fit(
    path: &Path,
    title: &str,
    deflection: &[f64],
    torque: &[f64],
    fit: &LinearFit,
) -> Result<()> {
    let root = BitMapBackend::new(path, (800, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (xlo, xhi) = range_of(deflection.iter().copied());
    let y = range_of(torque.iter().copied());
    let mut chart = labelled_chart(
        &root,
        title,
        (xlo, xhi),
        y,
        "sensed deflection Δθ [rad]",
        "torque τ [N·m]",
    )?;
    draw_samples(&mut chart, deflection, torque, Some("samples"))?;
    let line = |x: f64| fit.intercept.estimate + fit.slope.estimate * x;
    chart
        .draw_series(LineSeries::new(
            vec![(xlo, line(xlo)), (xhi, line(xhi))],
            PALETTE[1].stroke_width(2),
        ))
        .map_err(err)?
        .label(format!(
            "fit: τ = {:.3} + {:.2}·Δθ  (RMSE {:.3} N·m)",
            fit.intercept.estimate, fit.slope.estimate, fit.rmse
        ))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], PALETTE[1]));
    if text_available() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Residuals of the fit against the deflection (Figs 3.9 and 3.11: the loop of the
/// loading and unloading branches is the hysteresis).
pub fn residuals(
    path: &Path,
    title: &str,
    deflection: &[f64],
    torque: &[f64],
    fit: &LinearFit,
) -> Result<()> {
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let r: Vec<f64> = deflection
        .iter()
        .zip(torque)
        .map(|(x, y)| y - fit.intercept.estimate - fit.slope.estimate * x)
        .collect();
    let mut chart = labelled_chart(
        &root,
        title,
        range_of(deflection.iter().copied()),
        range_of(r.iter().copied()),
        "sensed deflection Δθ [rad]",
        "residual τ − fit [N·m]",
    )?;
    draw_samples(&mut chart, deflection, &r, None)?;
    root.present().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frf::welch_h1;
    use crate::regress::fit;

    fn is_png(path: &Path) -> bool {
        let bytes = std::fs::read(path).unwrap();
        bytes.len() > 1000 && bytes.starts_with(b"\x89PNG\r\n\x1a\n")
    }

    #[test]
    fn every_figure_kind_writes_a_png() {
        let dir = tempfile::tempdir().unwrap();
        let dt = 1e-3;
        let time: Vec<f64> = (0..4096).map(|i| i as f64 * dt).collect();
        let x: Vec<f64> = time
            .iter()
            .map(|t| (40.0 * t + 30.0 * t * t).sin())
            .collect();
        let y: Vec<f64> = x.iter().map(|v| 0.01 * v).collect();
        let frf = welch_h1(&x, &y, dt, 1024).unwrap();
        let p = dir.path().join("bode.png");
        bode_magnitude(&p, "t", "dB", &[("a".into(), &frf, Some(2.0))], 0.5, 20.0).unwrap();
        assert!(is_png(&p));
        let p = dir.path().join("ts.png");
        let panels = [Panel {
            label: "x".into(),
            curves: vec![("x".into(), &x[..]), ("y".into(), &y[..])],
        }];
        time_series(&p, "t", &time, &panels).unwrap();
        assert!(is_png(&p));
        let f = fit(&y, &x).unwrap();
        let p = dir.path().join("scatter.png");
        scatter_with_fit(&p, "t", &y, &x, &f).unwrap();
        assert!(is_png(&p));
        let p = dir.path().join("residual.png");
        residuals(&p, "t", &y, &x, &f).unwrap();
        assert!(is_png(&p));
        // Three views: 3 panels of 200 px side by side, plus the title row.
        let p = dir.path().join("views.png");
        let cloud: Vec<[f64; 3]> = (0..500).map(|i| [0.001 * i as f64, 0.2, -0.1]).collect();
        let path: Vec<[f64; 3]> = (0..50).map(|i| [0.01 * i as f64, 0.1, 0.0]).collect();
        three_views(&p, "t", ("workspace", &cloud), &[("target", &path)], 200).unwrap();
        assert!(is_png(&p));
        let bytes = std::fs::read(&p).unwrap();
        let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
        assert_eq!((be(16), be(20)), (600, 240), "IHDR width and height");
    }
}
