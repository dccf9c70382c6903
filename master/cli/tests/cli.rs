//! The command line on mock models: flags reach the execution, errors are one line.

use std::path::Path;
use std::process::Command as Process;
use std::time::Duration;

use clap::Parser;
use exocosim::system::mock::{MockLoader, real_parameters, ssd_document, write_temp_ssd};
use exocosim_cli::{self as cli, Cli};

/// Two first-order lags in a loop, and a counter: `system.ssd` in the returned directory.
fn two_first_order() -> tempfile::TempDir {
    let body = format!(
        r#"<ssd:Elements>
  <ssd:Component name="a" source="first_order.fmu">{}</ssd:Component>
  <ssd:Component name="b" source="first_order.fmu">{}</ssd:Component>
  <ssd:Component name="n" source="counter.fmu"/>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
  <ssd:Connection startElement="b" startConnector="y" endElement="a" endConnector="u"/>
</ssd:Connections>"#,
        real_parameters(&[("k", 0.5), ("tau", 0.3), ("x0", 1.0)]),
        real_parameters(&[("k", -1.0), ("tau", 0.7)]),
    );
    let (dir, _path) = write_temp_ssd(&ssd_document(&body));
    dir
}

fn cli_run(args: &[&str]) -> anyhow::Result<()> {
    let cli = Cli::try_parse_from(args).map_err(|e| anyhow::anyhow!("{e}"))?;
    cli::execute(cli.command, &mut MockLoader::standard())
}

#[test]
fn cli_run_with_start_values_scenario_outputs_and_real_time() {
    let dir = two_first_order();
    let ssd = dir.path().join("system.ssd");
    let scen = dir.path().join("s.json");
    std::fs::write(
        &scen,
        r#"{"events": [{"time": 0.02, "variable": "n.u", "action": "override", "value": 7}]}"#,
    )
    .unwrap();
    let csv = dir.path().join("r.csv");
    let mcap_file = dir.path().join("r.mcap");
    let start = std::time::Instant::now();
    cli_run(&[
        "exocosim",
        "run",
        ssd.to_str().unwrap(),
        "--stop-time",
        "0.1",
        "--step-size",
        "0.01",
        "--start-value",
        "a.x0=2",
        "--algorithm",
        "jacobi",
        "--output",
        csv.to_str().unwrap(),
        "--output",
        mcap_file.to_str().unwrap(),
        "--scenario",
        scen.to_str().unwrap(),
        "--real-time",
        "--quiet",
        "--log-inputs",
    ])
    .unwrap();
    assert!(
        start.elapsed() >= Duration::from_millis(95),
        "paced at real time"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 12);
    assert!(
        lines[1].starts_with("0.0,2.0,"),
        "x0 from --start-value: {}",
        lines[1]
    );
    assert!(lines[0].contains("n.u"), "{}", lines[0]);
    assert!(
        lines[4].ends_with(",7.0") || lines[4].contains(",7.0,"),
        "{}",
        lines[4]
    );
    assert!(Path::new(&mcap_file).exists());

    let err = cli_run(&[
        "exocosim",
        "run",
        ssd.to_str().unwrap(),
        "--start-value",
        "a.y=1",
    ])
    .unwrap_err();
    assert!(err.to_string().contains("only parameters, inputs"), "{err}");
    let err = cli_run(&[
        "exocosim",
        "run",
        ssd.to_str().unwrap(),
        "--output",
        "x.txt",
    ])
    .unwrap_err();
    assert!(err.to_string().contains("unknown result format"), "{err}");
}

#[test]
fn binary_exits_non_zero_with_one_line_reason() {
    let exe = env!("CARGO_BIN_EXE_exocosim");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data");
    let out = Process::new(exe)
        .arg("check")
        .arg(data.join("missing_fmu.ssd"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let last = stderr.lines().last().unwrap();
    assert!(last.starts_with("exocosim: error: "), "{stderr}");
    assert!(last.contains("FMU file not found"), "{stderr}");

    let out = Process::new(exe)
        .arg("run")
        .arg(data.join("nonexistent.ssd"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("nonexistent.ssd"), "{stderr}");
}

#[test]
fn run_refuses_non_finite_times_and_absurd_step_counts() {
    let dir = two_first_order();
    let ssd = dir.path().join("system.ssd");
    let ssd = ssd.to_str().unwrap();
    for (flag, value, says) in [
        ("--stop-time", "inf", "stop time inf (given) is not finite"),
        ("--stop-time", "NaN", "stop time NaN (given) is not finite"),
        (
            "--step-size",
            "inf",
            "step size inf is not positive and finite",
        ),
        (
            "--step-size",
            "1e-300",
            "macro steps, more than the limit of 1000000000",
        ),
    ] {
        let err = cli_run(&["exocosim", "run", ssd, flag, value]).unwrap_err();
        assert!(err.to_string().contains(says), "{flag} {value}: {err}");
    }
    // 1e308 s at 1 ms is more steps than f64 holds: refused.
    let err = cli_run(&[
        "exocosim",
        "run",
        ssd,
        "--stop-time",
        "1e308",
        "--step-size",
        "1e-3",
    ])
    .unwrap_err();
    assert!(err.to_string().contains("takes inf macro steps"), "{err}");
    // The limit is a flag: 100 steps are refused under --max-steps 99, run under 100.
    let args = [
        "exocosim",
        "run",
        ssd,
        "--stop-time",
        "1",
        "--step-size",
        "0.01",
        "-q",
    ];
    let err = cli_run(&[&args[..], &["--max-steps", "99"]].concat()).unwrap_err();
    assert!(err.to_string().contains("takes 1e2 macro steps"), "{err}");
    cli_run(&[&args[..], &["--max-steps", "100"]].concat()).unwrap();
}

#[test]
fn run_help_explains_the_default_algorithm() {
    let err = Cli::try_parse_from(["exocosim", "run", "--help"]).unwrap_err();
    let help = err
        .to_string()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    assert!(help.contains("Jacobi"), "{help}");
    assert!(help.contains("unstable at 1 ms"), "{help}");
    assert!(help.contains("--max-steps"), "{help}");
}

#[test]
fn workspace_writes_a_plotters_figure_beside_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = Process::new(env!("CARGO_BIN_EXE_exocosim"))
        .args([
            "workspace",
            "--chain",
            "3dof",
            "--step-deg",
            "30",
            "--panel",
            "150",
        ])
        .arg("--out-dir")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for ext in ["csv", "ply", "json", "png"] {
        assert!(
            dir.path().join(format!("3dof-workspace.{ext}")).exists(),
            "{ext}"
        );
    }
    // Three views of 150 px side by side, and the title row.
    let png = std::fs::read(dir.path().join("3dof-workspace.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
    let be = |i: usize| u32::from_be_bytes(png[i..i + 4].try_into().unwrap());
    assert_eq!((be(16), be(20)), (450, 190));
}
