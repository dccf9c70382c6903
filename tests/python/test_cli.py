"""The exocosim CLI against independent readers: fmpy (same trajectory for a single FMU),
the `mcap` Python library (MCAP results, also of a run killed midway) and Python's csv.
"""

import csv
import os
import signal
import subprocess
import time

import numpy as np
import pytest
from fmpy import simulate_fmu
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from conftest import EXOCOSIM_BIN, ROOT, TARGET_DIR, fmu_path
from mcap_messages import read_messages

SEA_WALL = ROOT / "systems" / "sea_wall.ssd"
STEP = ROOT / "systems" / "current_step.yaml"


def exocosim(*args, check=True):
    if not EXOCOSIM_BIN.exists():
        pytest.fail(f"{EXOCOSIM_BIN} is missing: run `cargo build --release -p exocosim-cli`")
    r = subprocess.run([str(EXOCOSIM_BIN), *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        pytest.fail(f"exocosim {' '.join(map(str, args))} failed:\n{r.stderr}")
    return r


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_check_accepts_the_example_system():
    r = exocosim("check", SEA_WALL)
    assert "ok" in r.stdout + r.stderr


def test_bad_system_fails_with_one_line(tmp_path):
    text = SEA_WALL.read_text().replace('endConnector="motor_angle"', 'endConnector="no_such_input"')
    # Sources are relative to the file: point them at the real FMUs and parameter file.
    text = text.replace("../target/", str(TARGET_DIR) + "/")
    text = text.replace('source="spring_spt1p.ssv"', f'source="{ROOT / "systems" / "spring_spt1p.ssv"}"')
    bad = tmp_path / "bad.ssd"
    bad.write_text(text)
    r = exocosim("check", bad, check=False)
    assert r.returncode != 0
    # `check` lists every problem, then ends with the one-line reason.
    last = [l for l in r.stderr.splitlines() if l.strip()][-1]
    assert last.startswith("exocosim: error: "), r.stderr
    line = next(i for i, l in enumerate(text.splitlines(), 1) if "no_such_input" in l)
    assert f"bad.ssd:{line}" in last and "has no variable 'no_such_input'" in last, last


@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
def test_single_fmu_run_matches_fmpy(tmp_path, version):
    """Motor alone, driven from a CSV input, in exocosim and in fmpy: same trajectory."""
    ref = TARGET_DIR / "reference"
    with open(ref / "Motor.inputs.csv") as f:
        lines = f.read().splitlines()
    header = lines[0].split(",")
    (tmp_path / "in.csv").write_text(
        ",".join(["time"] + [f"Motor.{n}" for n in header[1:]]) + "\n" + "\n".join(lines[1:]) + "\n"
    )
    data = np.array([[float(x) for x in l.split(",")] for l in lines[1:]])
    signals = np.zeros(len(data), dtype=[(n, float) for n in header])
    for i, n in enumerate(header):
        signals[n] = data[:, i]
    h = data[1, 0] - data[0, 0]
    stop = data[-1, 0]
    fmu = fmu_path(version, "Motor")
    out = tmp_path / "exo.csv"
    exocosim("run", fmu, "--step-size", h, "--stop-time", stop, "--input", tmp_path / "in.csv", "-o", out)
    names, rows = read_rows(out)
    exo = np.array([[float(x) for x in r] for r in rows])
    outputs = ["angle", "speed", "torque", "current", "terminal_voltage"]
    fm = simulate_fmu(str(fmu), fmi_type="CoSimulation", step_size=h, stop_time=stop,
                      input=signals, output=outputs)
    assert len(fm) == len(exo)
    assert np.allclose(exo[:, 0], fm["time"], atol=1e-12)
    for n in outputs:
        col = exo[:, names.index(f"Motor.{n}")]
        err = np.max(np.abs(col - fm[n]) / np.maximum(1.0, np.abs(fm[n])))
        # 1e-11, not 1e-12: the Motor chooses per step between its exact solution and RK4
        # near standstill from the input values, and fmpy's inputs (interpolated at its own
        # float times) differ from the CSV grid values in the last bits; measured 2.0e-12.
        assert err <= 1e-11, f"{n}: {err:.2e}"


def test_mcap_is_readable_by_the_mcap_library_and_agrees_with_csv(tmp_path):
    csv_out, mcap_out = tmp_path / "run.csv", tmp_path / "run.mcap"
    exocosim("run", SEA_WALL, "--step-size", "1e-3", "--stop-time", "1", "--scenario", STEP,
             "--output-interval", "0.01", "-o", csv_out, "-o", mcap_out)
    names, rows = read_rows(csv_out)
    assert names[0] == "time" and len(rows) == 101
    msgs, summary = read_messages(mcap_out)
    topics = {c.topic for c in summary.channels.values()}
    assert {"motor", "gear", "spring"} <= {t.strip("/") for t in topics}, topics
    for schema in summary.schemas.values():
        assert schema.encoding == "ros2msg"
    for channel in summary.channels.values():
        assert channel.message_encoding == "cdr"
    by_topic = {}
    for topic, log_time, m in msgs:
        by_topic.setdefault(topic.strip("/"), []).append((log_time, m))
    spring = by_topic["spring"]
    assert len(spring) == len(rows)
    col = names.index("spring.torque")
    for (log_time, msg), row in zip(spring, rows):
        assert log_time == round(float(row[0]) * 1e9)
        assert msg["torque"] == pytest.approx(float(row[col]), rel=1e-12, abs=1e-15)
    # The 1 A step produces the SEA's torque: K * (k_t * i * N) / K-ish, a few N.m.
    peak = max(abs(float(r[col])) for r in rows)
    assert 1.0 < peak < 20.0, peak


def test_a_killed_run_leaves_readable_csv_and_mcap(tmp_path):
    csv_out, mcap_out = tmp_path / "run.csv", tmp_path / "run.mcap"
    proc = subprocess.Popen([str(EXOCOSIM_BIN), "run", str(SEA_WALL), "--step-size", "1e-3",
                             "--stop-time", "60", "--real-time", "-o", str(csv_out), "-o", str(mcap_out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(3.0)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    # A run writes into <name>.partial.<ext> and renames on success: a killed run leaves
    # the partial files (test_results.py recovers the MCAP one).
    csv_out, mcap_out = tmp_path / "run.partial.csv", tmp_path / "run.partial.mcap"
    names, rows = read_rows(csv_out)
    assert len(rows) > 500, len(rows)
    assert all(len(r) == len(names) for r in rows), "a partial row was left"
    messages = 0
    with open(mcap_out, "rb") as f:
        try:
            for record in StreamReader(f).records:
                if type(record).__name__ == "Message":
                    messages += 1
        except Exception:
            pass  # the file ends mid-record: everything before it was read
    assert messages > 500, messages


def test_drivetrain_on_the_wall_behaves_like_the_bench(tmp_path):
    """Motor -> HarmonicDrive -> Spring on the wall, 10 s at 1 ms: a 1 A current step winds
    the spring up to the stall torque k_t * N * i (EC45: 0.0404 N.m/A * 100 * 1 A) within the
    current loop's lag, without overshoot (the gear's losses damp the motion); when the
    current goes away the spring unwinds back through the gear."""
    scenario = tmp_path / "step.yaml"
    scenario.write_text(
        "events:\n"
        "  - {time: 1.0, variable: motor.current_command, action: override, value: 1.0}\n"
        "  - {time: 6.0, variable: motor.current_command, action: reset}\n"
    )
    out = tmp_path / "run.csv"
    exocosim("run", SEA_WALL, "--step-size", "1e-3", "--stop-time", "10", "--scenario", scenario,
             "--output-interval", "0.001", "-o", out, "-q")
    names, rows = read_rows(out)
    data = np.array([[float(x) for x in r] for r in rows])
    assert len(data) == 10001 and np.all(np.isfinite(data))
    t = data[:, 0]
    torque = data[:, names.index("spring.torque")]
    stall = 0.0404 * 100 * 1.0
    assert np.max(np.abs(torque[t < 1.0])) < 1e-12, "nothing moves before the step"
    held = torque[(t > 5.0) & (t < 6.0)]
    assert np.all(np.abs(held - stall) < 0.02 * stall), (held.min(), held.max())
    rise = t[np.argmax(torque > 0.9 * stall)] - 1.0
    assert 0.005 < rise < 0.2, rise
    assert np.max(torque) < 1.01 * stall
    assert abs(torque[-1]) < 0.01 * stall, torque[-1]


def _result(tmp_path, stem, ext):
    """The finished result file, or the partial one a failed run keeps beside it."""
    for name in (f"{stem}.{ext}", f"{stem}.partial.{ext}"):
        if (tmp_path / name).exists():
            return tmp_path / name
    pytest.fail(f"no {stem}.{ext} result in {sorted(p.name for p in tmp_path.iterdir())}")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_ends_the_run_after_its_step_with_closed_files(tmp_path, sig, code):
    """SIGINT/SIGTERM: the run finishes its macro step, closes CSV and MCAP (the MCAP with
    its summary, so the indexed reader reads it) and exits with 128 + the signal."""
    csv_out, mcap_out = tmp_path / "run.csv", tmp_path / "run.mcap"
    proc = subprocess.Popen([str(EXOCOSIM_BIN), "run", str(SEA_WALL), "--step-size", "1e-3",
                             "--stop-time", "60", "--real-time", "-o", str(csv_out), "-o", str(mcap_out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(1.5)
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == code, stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("exocosim: error: interrupted at t = "), stderr
    names, rows = read_rows(_result(tmp_path, "run", "csv"))
    assert len(rows) > 500 and all(len(r) == len(names) for r in rows), len(rows)
    with open(_result(tmp_path, "run", "mcap"), "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None, "the MCAP was not closed"
        messages = sum(1 for _ in reader.iter_messages())
    # One message per component per row; the CSV's last row is the step the run ended at.
    assert messages >= len(rows), (messages, len(rows))
    assert float(rows[-1][0]) == pytest.approx(float(last.split("t = ")[1].split()[0]))


@pytest.mark.parametrize("args, says", [
    (["--stop-time", "inf"], "stop time inf (given) is not finite"),
    (["--step-size", "1e-300"], "more than the limit of 1000000000"),
    (["--stop-time", "100", "--step-size", "1e-3", "--max-steps", "1000"], "takes 1e5 macro steps"),
])
def test_absurd_times_are_refused_before_the_run(args, says):
    r = exocosim("run", SEA_WALL, *args, check=False)
    assert r.returncode == 1, r.stderr
    assert says in r.stderr, r.stderr


def test_a_run_says_how_many_steps_it_takes():
    r = exocosim("run", SEA_WALL, "--stop-time", "0.05", "--step-size", "1e-3")
    assert "running 50 macro steps of 0.001 s" in r.stderr, r.stderr


def test_check_warns_about_an_undeclared_connector_and_accepts_it(tmp_path):
    """SSP 1.0 connections refer to declared connectors (ecos and libcosim reject others);
    exocosim accepts a connection to a real variable that the SSD does not declare, and says
    so in `check`."""
    text = SEA_WALL.read_text().replace("../target/", str(TARGET_DIR) + "/")
    text = text.replace('source="spring_spt1p.ssv"', f'source="{ROOT / "systems" / "spring_spt1p.ssv"}"')
    start = text.index('<ssd:Connector name="motor_angle"')
    end = text.index("</ssd:Connector>", start) + len("</ssd:Connector>")
    undeclared = tmp_path / "undeclared.ssd"
    undeclared.write_text(text[:start] + text[end:])
    r = exocosim("check", undeclared)
    assert "warning:" in r.stderr and "undeclared connectors 'motor_angle'" in r.stderr, r.stderr
