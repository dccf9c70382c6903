//! `cargo xtask exercise`: the suite's main job (issue 8).
//!
//! Builds what it needs (the FMUs of the exoskeleton system and the `exocosim` CLI), runs
//! the 3-dof viscous-elastic abduction exercise (`systems/exo-3dof-viscous-elastic.ssd`,
//! 10 s at 1 ms, the patient pushing and releasing each joint in turn), writes CSV, MCAP
//! and PNG figures to `target/exercise/`, and prints the summary table: tracking RMSE
//! before the push, peak deviation during it, time back within 1° after the release, peak
//! spring torque, and the run's real-time factor.

use crate::{Workspace, cargo, display, exocosim_bin, package, run_cmd};
use anyhow::{Context, Result, bail};
use sea_analysis::RunTable;
use sea_analysis::exercise::{format_summary, plots, summarise};
use sea_analysis::ssd::exoskeleton;
use std::process::Command;

/// The FMU packages the exoskeleton systems use.
pub const FMU_PACKAGES: &[&str] = &exoskeleton::FMU_PACKAGES;

/// Runs the main job.
pub fn exercise(ws: &Workspace) -> Result<()> {
    let only: Vec<String> = FMU_PACKAGES.iter().map(|s| s.to_string()).collect();
    package::package_all(ws, false, &only)?;
    run_cmd(
        ws,
        Command::new(cargo()).args(["build", "--release", "-p", "exocosim-cli"]),
    )?;
    let out = ws.target.join("exercise");
    std::fs::create_dir_all(&out)?;
    let spec = exoskeleton::main_exercise();
    let system = ws.root.join("systems").join(spec.file);
    let csv = out.join("exercise.csv");
    let mcap = out.join("exercise.mcap");
    let mut cmd = Command::new(exocosim_bin(ws));
    cmd.arg("run")
        .arg(&system)
        .args(["--step-size", &spec.step_size.to_string()])
        .args(["--stop-time", &spec.stop_time.to_string()])
        .arg("--output")
        .arg(&csv)
        .arg("--output")
        .arg(&mcap)
        // Link frames, arm bodies, joint states and controller signals for Foxglove.
        .arg("--view")
        .arg(
            ws.root
                .join("systems")
                .join("views")
                .join("exoskeleton-3dof.toml"),
        )
        .current_dir(&ws.root);
    eprintln!("xtask: {cmd:?}");
    let run = cmd.output().context("starting exocosim")?;
    let stderr = String::from_utf8_lossy(&run.stderr);
    if !run.status.success() {
        bail!("exocosim run {} failed:\n{stderr}", display(&system));
    }
    let rtf = real_time_factor(&stderr);
    let table = RunTable::read_csv(&csv)?;
    let summary = summarise(&table, &spec.columns, spec.settle)?;
    let figures = plots(&table, &spec.columns, &out, "exercise")?;
    println!(
        "{} — {} s at {} s, patient pushes each joint in turn",
        spec.file, spec.stop_time, spec.step_size
    );
    print!("{}", format_summary(&summary, rtf));
    println!(
        "results: {}, {}, {}",
        display(&csv),
        display(&mcap),
        figures
            .iter()
            .map(|p| display(p))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

/// The real-time factor from `exocosim run`'s report (`… real-time factor 53.5`).
fn real_time_factor(report: &str) -> Option<f64> {
    let rest = report.split("real-time factor").nth(1)?;
    rest.split_whitespace()
        .next()?
        .trim_end_matches(',')
        .parse()
        .ok()
}

#[cfg(test)]
mod tests {
    #[test]
    fn reads_the_real_time_factor_of_the_report() {
        let r = "simulated 0 s .. 1 s\nwall time 18.676 ms (initialization 62.8 µs), real-time factor 53.5\n";
        assert_eq!(super::real_time_factor(r), Some(53.5));
        assert_eq!(super::real_time_factor("no report"), None);
    }
}
