//! `cargo xtask <command>`: the project's build automation.
//!
//! - `fmus [--bless] [--only pkg,…]`: build every FMU crate (or the named packages) under `fmus/` in release mode and write
//!   `target/fmus/fmi2/<Model>.fmu` and `target/fmus/fmi3/<Model>.fmu`. The modelDescription
//!   inside each archive is read from the binary it ships with; it must equal the checked-in
//!   copy under `modelDescriptions/` (`--bless` rewrites the copies instead of failing).
//! - `test`: everything CI runs: formatting, FMUs, the Python venv with pinned fmpy, `cargo
//!   test --workspace --release`, and the pytest suite in `tests/python`.
//! - `demo`: package the FMUs, then run the default closed-loop system with `exocosim`.

mod exercise;
mod package;

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    if let Err(e) = run() {
        eprintln!("xtask: error: {e:#}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let ws = Workspace::discover()?;
    match args.first().map(String::as_str) {
        Some("fmus") => {
            let only: Vec<String> = args
                .iter()
                .skip_while(|a| *a != "--only")
                .nth(1)
                .map(|list| list.split(',').map(str::to_owned).collect())
                .unwrap_or_default();
            package::package_all(&ws, args.iter().any(|a| a == "--bless"), &only)?;
        }
        Some("test") => test(&ws)?,
        Some("demo") => demo(&ws)?,
        Some("exercise") => exercise::exercise(&ws)?,
        _ => bail!(
            "usage: cargo xtask fmus [--bless] [--only pkg,pkg] | test | demo | exercise\n\
             fmus  build and package every FMU (or only the named packages) into target/fmus/{{fmi2,fmi3}}/\n\
             test  run every test (Rust and Python), as CI does\n\
             demo  package the FMUs and run the default system\n\
             exercise  run the 3-dof viscous-elastic abduction exercise with pushes; CSV, MCAP, plots, summary"
        ),
    }
    Ok(())
}

/// Paths of the workspace, from `cargo metadata`.
pub struct Workspace {
    pub root: PathBuf,
    pub target: PathBuf,
    pub metadata: serde_json::Value,
}

impl Workspace {
    fn discover() -> Result<Workspace> {
        let out = Command::new(cargo())
            .args(["metadata", "--format-version", "1", "--no-deps"])
            .output()
            .context("running cargo metadata")?;
        if !out.status.success() {
            bail!(
                "cargo metadata failed: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let metadata: serde_json::Value = serde_json::from_slice(&out.stdout)?;
        let root = PathBuf::from(
            metadata["workspace_root"]
                .as_str()
                .context("workspace_root")?,
        );
        let target = PathBuf::from(
            metadata["target_directory"]
                .as_str()
                .context("target_directory")?,
        );
        Ok(Workspace {
            root,
            target,
            metadata,
        })
    }

    pub fn fmu_dir(&self) -> PathBuf {
        self.target.join("fmus")
    }
}

pub fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned())
}

/// Run a command in the workspace root; fail with the command line if it fails.
pub fn run_cmd(ws: &Workspace, cmd: &mut Command) -> Result<()> {
    cmd.current_dir(&ws.root);
    let shown = format!("{cmd:?}");
    eprintln!("xtask: {shown}");
    let status = cmd.status().with_context(|| format!("starting {shown}"))?;
    if !status.success() {
        bail!("{shown} failed with {status}");
    }
    Ok(())
}

/// Create (once per requirements file content) the test venv and return its python.
fn venv(ws: &Workspace) -> Result<PathBuf> {
    let dir = ws.target.join("venv");
    let python = if cfg!(windows) {
        dir.join("Scripts").join("python.exe")
    } else {
        dir.join("bin").join("python")
    };
    let requirements = ws.root.join("tests").join("requirements.txt");
    let wanted = std::fs::read_to_string(&requirements)
        .with_context(|| format!("reading {}", requirements.display()))?;
    let stamp = dir.join("requirements.installed");
    if python.exists() && std::fs::read_to_string(&stamp).ok().as_deref() == Some(&wanted) {
        return Ok(python);
    }
    let host_python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".to_owned());
    run_cmd(
        ws,
        Command::new(&host_python).args(["-m", "venv"]).arg(&dir),
    )?;
    run_cmd(
        ws,
        Command::new(&python)
            .args(["-m", "pip", "install", "--quiet", "-r"])
            .arg(&requirements),
    )?;
    std::fs::write(&stamp, wanted)?;
    Ok(python)
}

fn exocosim_bin(ws: &Workspace) -> PathBuf {
    ws.target
        .join("release")
        .join(format!("exocosim{}", std::env::consts::EXE_SUFFIX))
}

fn test(ws: &Workspace) -> Result<()> {
    let started = std::time::Instant::now();
    run_cmd(ws, Command::new(cargo()).args(["fmt", "--all", "--check"]))?;
    package::package_all(ws, false, &[])?;
    let python = venv(ws)?;
    run_cmd(
        ws,
        Command::new(cargo())
            .args(["test", "--workspace", "--release"])
            .env("EXOCOSIM_FMU_DIR", ws.fmu_dir())
            .env("EXOCOSIM_TARGET_DIR", &ws.target),
    )?;
    run_cmd(
        ws,
        // The CLI, the bench twin the gateway tests talk to, and the FMU host of `--isolate`.
        Command::new(cargo()).args([
            "build",
            "--release",
            "-p",
            "exocosim-cli",
            "-p",
            "hw-gateway",
            "--bins",
        ]),
    )?;
    run_cmd(
        ws,
        Command::new(&python)
            .args(["-m", "pytest", "-q", "tests/python"])
            .env("EXOCOSIM_FMU_DIR", ws.fmu_dir())
            .env("EXOCOSIM_BIN", exocosim_bin(ws))
            .env("EXOCOSIM_TARGET_DIR", &ws.target),
    )?;
    eprintln!(
        "xtask: all tests passed in {:.0} s",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn demo(ws: &Workspace) -> Result<()> {
    package::package_all(ws, false, &[])?;
    run_cmd(
        ws,
        Command::new(cargo()).args(["build", "--release", "-p", "exocosim-cli"]),
    )?;
    // The thesis's first experiment: EC45 + SPT1P on the wall, 120 s chirp at 1 ms.
    let out = ws.target.join("demo");
    std::fs::create_dir_all(&out)?;
    let system = ws
        .root
        .join("systems")
        .join("sea-wall-chirp-ec45-spt1p.ssd");
    let csv = out.join("wall-chirp-ec45-spt1p.csv");
    let mcap = out.join("wall-chirp-ec45-spt1p.mcap");
    let exocosim = exocosim_bin(ws);
    run_cmd(
        ws,
        Command::new(&exocosim)
            .arg("run")
            .arg(&system)
            .args(["--step-size", "1e-3", "--output"])
            .arg(&csv)
            .arg("--output")
            .arg(&mcap),
    )?;
    // Resonance of deflection/current and torque/current, and the figures.
    run_cmd(
        ws,
        Command::new(&exocosim).args(["analyse", "frf"]).arg(&csv),
    )?;
    run_cmd(
        ws,
        Command::new(&exocosim)
            .args(["analyse", "plot", "--bode", "--out-dir"])
            .arg(&out)
            .arg(&csv),
    )?;
    eprintln!(
        "xtask: results in {} (CSV, MCAP for Foxglove, PNG figures)",
        display(&out)
    );
    Ok(())
}

fn display(p: &Path) -> String {
    p.display().to_string()
}
