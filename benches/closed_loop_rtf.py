"""Real-time factor of the 3-dof closed loop (issue 8, Performance).

    target/venv/bin/python benches/closed_loop_rtf.py [--system exo-3dof-viscous-elastic]
        [--step 1e-3] [--stop 10] [--repeat 3]

Runs `exocosim run systems/<system>.ssd` at 1 ms on one core (`taskset -c 0` when
available) without output, and with CSV + MCAP of every output at every step, and prints
the best-of-`repeat` real-time factor of each (runs with `--no-profile`, so no clock is read
around each doStep), then one profiled run without output: exocosim's own per-component
report (doStep time per component and the master's share; the profiling adds two counter
reads per FMU step, so its total is a little above the unprofiled run's). Targets: ≥ 300×
without output, ≥ 100× with CSV + MCAP. Run it after `cargo xtask fmus` and `cargo build
--release -p exocosim-cli`, on an otherwise idle machine.
"""

import argparse
import os
import pathlib
import re
import shutil
import subprocess
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
TARGET = pathlib.Path(os.environ.get("EXOCOSIM_TARGET_DIR", ROOT / "target"))


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True, check=True)
    m = re.search(r"real-time factor ([0-9.]+)", r.stderr)
    if not m:
        raise RuntimeError(f"no real-time factor in the report:\n{r.stderr}")
    return float(m.group(1)), r.stderr


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--system", default="exo-3dof-viscous-elastic")
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--exocosim", default=str(TARGET / "release" / "exocosim"))
    a = ap.parse_args()
    out = pathlib.Path(tempfile.mkdtemp())
    pin = ["taskset", "-c", "0"] if shutil.which("taskset") else []
    base = [*pin, a.exocosim, "run", str(ROOT / "systems" / f"{a.system}.ssd"),
            "--step-size", str(a.step), "--stop-time", str(a.stop)]
    outputs = ["-o", str(out / "run.csv"), "-o", str(out / "run.mcap")]
    cases = {
        "no output": [*base, "--no-profile"],
        "CSV only": [*base, "--no-profile", outputs[0], outputs[1]],
        "MCAP only": [*base, "--no-profile", outputs[2], outputs[3]],
        "CSV + MCAP of every step": [*base, "--no-profile", *outputs],
    }
    print(f"{a.system}: {round(a.stop / a.step)} steps of {a.step} s, one core, best of {a.repeat}")
    rtf = {}
    for name, cmd in cases.items():
        rtf[name] = max(run(cmd)[0] for _ in range(a.repeat))
        us = a.step / rtf[name] * 1e6
        print(f"  {name:26s} real-time factor {rtf[name]:8.1f}   ({us:6.2f} µs per step)")
    _, report = max((run(base) for _ in range(a.repeat)), key=lambda r: r[0])
    print("  share per component (profiled run, no output):")
    for line in report.splitlines():
        if "doStep" in line or "master" in line or "real-time" in line:
            print(f"      {line.strip()}")


if __name__ == "__main__":
    main()
