//! `analyse …` subcommands. [`Command`] is a clap `Subcommand` so the `exocosim` binary can
//! mount it as `exocosim analyse <frf|regress|plot|bench|figures>`; each `run_*` function
//! is usable on its own.

#![allow(
    rustdoc::broken_intra_doc_links,
    reason = "the doc comments here are clap help texts, where units read as [Hz], [s]"
)]

use crate::bench::{self, Actuator, LoadCase};
use crate::frf::{Frf, Peak, welch_h1};
use crate::plot::{self, Panel};
use crate::regress::{self, Hysteresis, LinearFit};
use crate::table::RunTable;
use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The analysis subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Frequency response (Welch H1) of outputs to the input current of a chirp run, and
    /// the resonant peak.
    Frf(FrfArgs),
    /// Linear regression τ ~ 1 + Δθ (Tables 3.2–3.8) and hysteresis (% full scale).
    Regress(RegressArgs),
    /// Time series, τ–Δθ scatter and (for chirp runs) Bode figures of one run.
    Plot(PlotArgs),
    /// Run the bench directly with sea-physics (no FMUs) and write a run CSV.
    Bench(BenchArgs),
    /// Every figure and table of docs/results.md from direct bench runs.
    Figures(FiguresArgs),
    /// Write (or check) the bench's SSP systems `systems/sea-*.ssd`.
    Systems(SystemsArgs),
}

/// Runs one subcommand.
pub fn execute(command: &Command) -> Result<()> {
    match command {
        Command::Frf(a) => run_frf(a),
        Command::Regress(a) => run_regress(a),
        Command::Plot(a) => run_plot(a),
        Command::Bench(a) => run_bench(a),
        Command::Figures(a) => run_figures(a),
        Command::Systems(a) => run_systems(a),
    }
}

/// `analyse frf`.
#[derive(Debug, Args)]
pub struct FrfArgs {
    /// Run CSV (`time` + `component.variable` columns).
    pub run: PathBuf,
    /// Input column (the current command).
    #[arg(long, default_value = "source.y")]
    pub input: String,
    /// Output columns (repeatable).
    #[arg(long = "output", default_values_t = ["spring.sensed_deflection".to_string(), "spring.torque".to_string()])]
    pub outputs: Vec<String>,
    /// Welch segment length [samples].
    #[arg(long, default_value_t = 16384)]
    pub segment: usize,
    /// Lowest frequency of the peak search and the plot [Hz].
    #[arg(long, default_value_t = 0.3)]
    pub f_min: f64,
    /// Highest frequency [Hz].
    #[arg(long, default_value_t = 20.0)]
    pub f_max: f64,
    /// Write the magnitudes as CSV (frequency + one column per output).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write a Bode magnitude PNG per output next to this path stem.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// One output's response and peak.
#[derive(Debug, Clone)]
pub struct FrfResult {
    /// Output column.
    pub output: String,
    /// Estimate.
    pub frf: Frf,
    /// Resonant peak.
    pub peak: Peak,
}

/// Computes the responses of `args.outputs` to `args.input`.
pub fn frf_of(table: &RunTable, args: &FrfArgs) -> Result<Vec<FrfResult>> {
    let dt = table.sample_interval()?;
    let x = table.column(&args.input)?;
    let segment = args.segment.min(x.len().next_power_of_two() / 2).max(16);
    args.outputs
        .iter()
        .map(|name| {
            let y = table.column(name)?;
            let frf = welch_h1(x, y, dt, segment)?;
            let peak = frf.peak(args.f_min, args.f_max)?;
            Ok(FrfResult {
                output: name.clone(),
                frf,
                peak,
            })
        })
        .collect()
}

/// `analyse frf`: prints the peaks, optionally writes CSV and PNG.
pub fn run_frf(args: &FrfArgs) -> Result<()> {
    let table = RunTable::read_csv(&args.run)?;
    let results = frf_of(&table, args)?;
    for r in &results {
        println!(
            "{}/{}: resonance {:.3} Hz, |H| = {:.4e}, peak {:.1} dB over |H({:.2} Hz)| ({} segments)",
            r.output,
            args.input,
            r.peak.frequency,
            r.peak.magnitude,
            r.peak.peak_db,
            args.f_min,
            r.frf.segments
        );
    }
    if let Some(path) = &args.csv {
        let mut names = vec!["frequency".to_string()];
        names.extend(
            results
                .iter()
                .map(|r| format!("|{}/{}|", r.output, args.input)),
        );
        let mut out = RunTable {
            names,
            columns: vec![results[0].frf.frequency.clone()],
        };
        for r in &results {
            out.columns.push(r.frf.magnitude());
        }
        out.write_csv(path)?;
    }
    if let Some(stem) = &args.plot {
        for r in &results {
            let path = with_suffix(stem, &sanitize(&r.output));
            plot::bode_magnitude(
                &path,
                &format!("{} / {}", r.output, args.input),
                "magnitude [dB]",
                &[(r.output.clone(), &r.frf, Some(r.peak.frequency))],
                args.f_min,
                args.f_max,
            )?;
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}

/// `analyse regress`.
#[derive(Debug, Args)]
pub struct RegressArgs {
    /// Run CSV.
    pub run: PathBuf,
    /// Deflection column (the encoders' Δθ).
    #[arg(long, default_value = "spring.sensed_deflection")]
    pub deflection: String,
    /// Torque column (the torsiometer).
    #[arg(long, default_value = "spring.torque")]
    pub torque: String,
    /// Use samples from this time on [s].
    #[arg(long)]
    pub t_start: Option<f64>,
    /// Use samples up to this time [s].
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Deflection bins of the hysteresis estimate.
    #[arg(long, default_value_t = 40)]
    pub bins: usize,
    /// Write the τ–Δθ scatter with the fitted line as PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Fit and hysteresis of a run.
pub fn regress_of(table: &RunTable, args: &RegressArgs) -> Result<(LinearFit, Hysteresis)> {
    let table = table.window(
        args.t_start.unwrap_or(f64::NEG_INFINITY),
        args.t_end.unwrap_or(f64::INFINITY),
    )?;
    let x = table.column(&args.deflection)?;
    let y = table.column(&args.torque)?;
    Ok((regress::fit(x, y)?, regress::hysteresis(x, y, args.bins)?))
}

/// `analyse regress`: prints the thesis-style table and the hysteresis.
pub fn run_regress(args: &RegressArgs) -> Result<()> {
    let table = RunTable::read_csv(&args.run)?;
    let (fit, hyst) = regress_of(&table, args)?;
    println!(
        "{}",
        fit.markdown(&format!("{} ~ 1 + {}", args.torque, args.deflection))
    );
    println!(
        "hysteresis: {:.4} N·m over a full scale of {:.3} N·m = {:.2} % FS",
        hyst.width, hyst.full_scale, hyst.percent_full_scale
    );
    if let Some(path) = &args.plot {
        let t = table.window(
            args.t_start.unwrap_or(f64::NEG_INFINITY),
            args.t_end.unwrap_or(f64::INFINITY),
        )?;
        plot::scatter_with_fit(
            path,
            &format!("{} vs {}", args.torque, args.deflection),
            t.column(&args.deflection)?,
            t.column(&args.torque)?,
            &fit,
        )?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// `analyse plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Run CSV.
    pub run: PathBuf,
    /// Directory for the PNGs.
    #[arg(long)]
    pub out_dir: PathBuf,
    /// File name prefix (default: the run's file stem).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Current command column.
    #[arg(long, default_value = "source.y")]
    pub command: String,
    /// Measured current column.
    #[arg(long, default_value = "motor.current")]
    pub current: String,
    /// Speed column.
    #[arg(long, default_value = "motor.speed")]
    pub speed: String,
    /// Deflection column.
    #[arg(long, default_value = "spring.sensed_deflection")]
    pub deflection: String,
    /// Torque column.
    #[arg(long, default_value = "spring.torque")]
    pub torque: String,
    /// Also draw the Bode magnitudes (for chirp runs).
    #[arg(long)]
    pub bode: bool,
}

/// `analyse plot`: `<prefix>-timeseries.png`, `<prefix>-scatter.png`,
/// `<prefix>-residual.png` and with `--bode` `<prefix>-bode.png`.
pub fn run_plot(args: &PlotArgs) -> Result<()> {
    let table = RunTable::read_csv(&args.run)?;
    let prefix = args.prefix.clone().unwrap_or_else(|| {
        args.run
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into())
    });
    std::fs::create_dir_all(&args.out_dir)?;
    let written = plot_run(&table, args, &prefix, &prefix)?;
    for p in written {
        println!("wrote {}", p.display());
    }
    Ok(())
}

fn plot_run(table: &RunTable, args: &PlotArgs, prefix: &str, title: &str) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let time = table.time()?;
    let path = args.out_dir.join(format!("{prefix}-timeseries.png"));
    plot::time_series(
        &path,
        title,
        time,
        &[
            Panel {
                label: "current [A]".into(),
                curves: vec![
                    ("command".into(), table.column(&args.command)?),
                    ("motor".into(), table.column(&args.current)?),
                ],
            },
            Panel {
                label: "motor speed [rad/s]".into(),
                curves: vec![("speed".into(), table.column(&args.speed)?)],
            },
            Panel {
                label: "Δθ [rad]".into(),
                curves: vec![("sensed".into(), table.column(&args.deflection)?)],
            },
            Panel {
                label: "torque [N·m]".into(),
                curves: vec![("spring".into(), table.column(&args.torque)?)],
            },
        ],
    )?;
    written.push(path);
    let x = table.column(&args.deflection)?;
    let y = table.column(&args.torque)?;
    let fit = regress::fit(x, y)?;
    let path = args.out_dir.join(format!("{prefix}-scatter.png"));
    plot::scatter_with_fit(&path, &format!("{title}: τ vs Δθ"), x, y, &fit)?;
    written.push(path);
    let path = args.out_dir.join(format!("{prefix}-residual.png"));
    plot::residuals(
        &path,
        &format!("{title}: residuals (hysteresis)"),
        x,
        y,
        &fit,
    )?;
    written.push(path);
    if args.bode {
        let fargs = FrfArgs {
            run: args.run.clone(),
            input: args.command.clone(),
            outputs: vec![args.deflection.clone()],
            segment: 16384,
            f_min: 0.3,
            f_max: 20.0,
            csv: None,
            plot: None,
        };
        let r = frf_of(table, &fargs)?;
        let path = args.out_dir.join(format!("{prefix}-bode.png"));
        plot::bode_magnitude(
            &path,
            &format!("{title}: Δθ / current"),
            "|Δθ/i| [dB rad/A]",
            &[(
                args.deflection.clone(),
                &r[0].frf,
                Some(r[0].peak.frequency),
            )],
            0.3,
            20.0,
        )?;
        written.push(path);
    }
    Ok(written)
}

/// Which bench experiment to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Experiment {
    /// Wall, logarithmic bidirectional chirp 0.1–20 Hz, 1.5 A.
    WallChirp,
    /// 3 kg on the 0.6 m rod, ramped steps −4 A ↔ 4 A.
    PendulumRamp,
    /// Table 3.1 load case (0.25 N·m at the motor).
    LoadCase,
}

/// `analyse bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Experiment.
    #[arg(long, value_enum)]
    pub experiment: Experiment,
    /// Actuator.
    #[arg(long, value_enum, default_value_t = Actuator::Ec90Sta)]
    pub actuator: Actuator,
    /// Load case (for `load-case`).
    #[arg(long, value_enum, default_value_t = LoadCase::FreeRun)]
    pub case: LoadCase,
    /// Duration [s] (chirp: the bidirectional sweep's length; default 120 s, 44 s, 3 s).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Output CSV.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Runs one bench experiment directly.
pub fn bench_run(args: &BenchArgs) -> Result<RunTable> {
    match args.experiment {
        Experiment::WallChirp => bench::wall_chirp(args.actuator, args.duration.unwrap_or(120.0)),
        Experiment::PendulumRamp => {
            if args.duration.is_some_and(|d| d != 44.0) {
                bail!("the ramp profile is fixed at 44 s");
            }
            bench::pendulum_ramp(args.actuator)
        }
        Experiment::LoadCase => {
            bench::load_case(args.actuator, args.case, args.duration.unwrap_or(3.0))
        }
    }
}

/// `analyse bench`.
pub fn run_bench(args: &BenchArgs) -> Result<()> {
    let start = std::time::Instant::now();
    let table = bench_run(args)?;
    let elapsed = start.elapsed();
    table.write_csv(&args.output)?;
    println!(
        "{} samples in {:.3} s wall time → {}",
        table.len(),
        elapsed.as_secs_f64(),
        args.output.display()
    );
    Ok(())
}

/// `analyse figures`.
#[derive(Debug, Args)]
pub struct FiguresArgs {
    /// Directory for the PNGs and `summary.md`.
    #[arg(long, default_value = "docs/img/results")]
    pub out_dir: PathBuf,
    /// Chirp length [s] (the thesis's records are 120 s).
    #[arg(long, default_value_t = 120.0)]
    pub chirp_duration: f64,
}

/// Everything docs/results.md shows: Bode (Fig. 3.6/3.7), τ–Δθ with fits (Figs 3.9,
/// 3.11, 3.12 and Tables 3.2–3.4), the finite-load ramp (Fig. 3.14) and Table 3.1's
/// cases (Figs 3.1–3.4); the numbers go to `<out-dir>/summary.md`.
pub fn run_figures(args: &FiguresArgs) -> Result<()> {
    let out = &args.out_dir;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut summary = String::new();
    writeln!(
        summary,
        "# Bench figures (generated by `analyse figures`)\n"
    )?;
    writeln!(
        summary,
        "| actuator | f_res thesis [Hz] | f_res sim [Hz] | error | undamped model [Hz] | K regressed [N·m/rad] | K configured | RMSE sim [N·m] | RMSE thesis | hysteresis [% FS] | chirp wall time [s] |\n|---|---|---|---|---|---|---|---|---|---|---|"
    )?;
    let mut frfs = Vec::new();
    let mut torque_frfs = Vec::new();
    let mut regressions = String::new();
    for actuator in Actuator::ALL {
        let start = std::time::Instant::now();
        let table = bench::wall_chirp(actuator, args.chirp_duration)?;
        let wall_time = start.elapsed().as_secs_f64();
        let fargs = FrfArgs {
            run: PathBuf::new(),
            input: "source.y".into(),
            outputs: vec!["spring.sensed_deflection".into(), "spring.torque".into()],
            segment: 16384,
            f_min: 0.3,
            f_max: 20.0,
            csv: None,
            plot: None,
        };
        let r = frf_of(&table, &fargs)?;
        let rargs = RegressArgs {
            run: PathBuf::new(),
            deflection: "spring.sensed_deflection".into(),
            torque: "spring.torque".into(),
            t_start: None,
            t_end: None,
            bins: 40,
            plot: None,
        };
        let (fit, hyst) = regress_of(&table, &rargs)?;
        let p = actuator.params(bench::bench_wall());
        let f_thesis = actuator.thesis_resonance();
        let (_, rmse_thesis) = actuator.thesis_regression();
        writeln!(
            summary,
            "| {} | {:.2} | {:.2} | {:+.1} % | {:.2} | {:.2} | {:.0} | {:.3} | {:.3} | {:.2} | {:.2} |",
            actuator.name(),
            f_thesis,
            r[0].peak.frequency,
            100.0 * (r[0].peak.frequency / f_thesis - 1.0),
            p.natural_frequency(),
            fit.slope.estimate,
            p.spring.configured_stiffness,
            fit.rmse,
            rmse_thesis,
            hyst.percent_full_scale,
            wall_time
        )?;
        regressions += &fit.markdown(&format!("{} (wall chirp)", actuator.name()));
        regressions += "\n";
        let slug = actuator.name().to_lowercase();
        let pargs = PlotArgs {
            run: PathBuf::new(),
            out_dir: out.clone(),
            prefix: None,
            command: "source.y".into(),
            current: "motor.current".into(),
            speed: "motor.speed".into(),
            deflection: "spring.sensed_deflection".into(),
            torque: "spring.torque".into(),
            bode: false,
        };
        plot_run(
            &table,
            &pargs,
            &format!("wall-chirp-{slug}"),
            &format!("{} on the wall, chirp", actuator.name()),
        )?;
        let [d, t] = <[FrfResult; 2]>::try_from(r).expect("two outputs");
        frfs.push((actuator, d));
        torque_frfs.push((actuator, t));
    }
    let series: Vec<(String, &Frf, Option<f64>)> = frfs
        .iter()
        .map(|(a, r)| (a.name().to_string(), &r.frf, Some(a.thesis_resonance())))
        .collect();
    plot::bode_magnitude(
        &out.join("bode-deflection.png"),
        "Δθ / current on the wall (dashed: thesis's measured resonances)",
        "|Δθ/i| [dB rad/A]",
        &series,
        0.3,
        20.0,
    )?;
    let series: Vec<(String, &Frf, Option<f64>)> = torque_frfs
        .iter()
        .map(|(a, r)| (a.name().to_string(), &r.frf, Some(a.thesis_resonance())))
        .collect();
    plot::bode_magnitude(
        &out.join("bode-torque.png"),
        "τ / current on the wall",
        "|τ/i| [dB N·m/A]",
        &series,
        0.3,
        20.0,
    )?;
    writeln!(
        summary,
        "\n## Regressions on the wall chirp\n\n{regressions}"
    )?;

    writeln!(
        summary,
        "## Finite load (3 kg at 0.6 m), ramp −4 A ↔ 4 A\n\n| actuator | K regressed [N·m/rad] | K configured | RMSE [N·m] | R² | hysteresis [% FS] |\n|---|---|---|---|---|---|"
    )?;
    for actuator in Actuator::ALL {
        let table = bench::pendulum_ramp(actuator)?;
        let rargs = RegressArgs {
            run: PathBuf::new(),
            deflection: "spring.sensed_deflection".into(),
            torque: "spring.torque".into(),
            t_start: None,
            t_end: None,
            bins: 40,
            plot: None,
        };
        let (fit, hyst) = regress_of(&table, &rargs)?;
        let p = actuator.params(sea_physics::LoadParams::bench_pendulum());
        writeln!(
            summary,
            "| {} | {:.2} | {:.0} | {:.3} | {:.5} | {:.2} |",
            actuator.name(),
            fit.slope.estimate,
            p.spring.configured_stiffness,
            fit.rmse,
            fit.r_squared,
            hyst.percent_full_scale
        )?;
        let slug = actuator.name().to_lowercase();
        let pargs = PlotArgs {
            run: PathBuf::new(),
            out_dir: out.clone(),
            prefix: None,
            command: "source.y".into(),
            current: "motor.current".into(),
            speed: "motor.speed".into(),
            deflection: "spring.sensed_deflection".into(),
            torque: "spring.torque".into(),
            bode: false,
        };
        plot_run(
            &table,
            &pargs,
            &format!("pendulum-ramp-{slug}"),
            &format!("{} with 3 kg at 0.6 m, ramp", actuator.name()),
        )?;
    }

    writeln!(
        summary,
        "\n## Table 3.1 load cases (EC90-STA, 0.25 N·m at the motor)\n\n| case | load [N·m] | output speed at 0.5 s [rad/s] | at 3 s [rad/s] | max |speed| over 2–3 s [rad/s] |\n|---|---|---|---|---|"
    )?;
    let mut case_tables = Vec::new();
    for case in LoadCase::ALL {
        let table = bench::load_case(Actuator::Ec90Sta, case, 3.0)?;
        let t = table.time()?;
        let w = table.column("gear.output_speed")?;
        let at = |time: f64| {
            let i = t
                .iter()
                .position(|&x| x >= time - 1e-9)
                .unwrap_or(t.len() - 1);
            w[i]
        };
        let late = t
            .iter()
            .zip(w)
            .filter(|(x, _)| **x >= 2.0)
            .map(|(_, v)| v.abs())
            .fold(0.0, f64::max);
        writeln!(
            summary,
            "| {} | {} | {:.4} | {:.4} | {:.2e} |",
            case.name(),
            case.load_torque(),
            at(0.5),
            at(3.0),
            late
        )?;
        case_tables.push((case, table));
    }
    let time = case_tables[0].1.time()?.to_vec();
    let speeds: Vec<(String, &[f64])> = case_tables
        .iter()
        .map(|(c, t)| {
            Ok((
                format!("{} ({} N·m)", c.name(), c.load_torque()),
                t.column("gear.output_speed")?,
            ))
        })
        .collect::<Result<_>>()?;
    let torques: Vec<(String, &[f64])> = case_tables
        .iter()
        .map(|(c, t)| Ok((c.name().to_string(), t.column("spring.torque")?)))
        .collect::<Result<_>>()?;
    plot::time_series(
        &out.join("table-3-1-load-cases.png"),
        "Table 3.1 load cases, EC90-STA, 0.25 N·m at the motor",
        &time,
        &[
            Panel {
                label: "output speed [rad/s]".into(),
                curves: speeds,
            },
            Panel {
                label: "spring torque [N·m]".into(),
                curves: torques,
            },
        ],
    )?;
    std::fs::write(out.join("summary.md"), &summary)?;
    print!("{summary}");
    Ok(())
}

/// `analyse systems`.
#[derive(Debug, Args)]
pub struct SystemsArgs {
    /// Directory of the systems.
    #[arg(long, default_value = "systems")]
    pub dir: PathBuf,
    /// Only check that the files are up to date (exit with an error otherwise).
    #[arg(long)]
    pub check: bool,
}

/// Writes every [`crate::ssd::all_systems`] file, or with `--check` lists stale ones.
pub fn run_systems(args: &SystemsArgs) -> Result<()> {
    let mut stale = Vec::new();
    for (file, text) in crate::ssd::all_systems() {
        let path = args.dir.join(&file);
        let current = std::fs::read_to_string(&path).unwrap_or_default();
        if current == text {
            continue;
        }
        if args.check {
            stale.push(path.display().to_string());
        } else {
            std::fs::create_dir_all(&args.dir)?;
            std::fs::write(&path, text)?;
            println!("wrote {}", path.display());
        }
    }
    if !stale.is_empty() {
        bail!("out of date (run `analyse systems`): {}", stale.join(", "));
    }
    Ok(())
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let name = stem
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "frf".into());
    stem.with_file_name(format!("{name}-{suffix}.png"))
}
