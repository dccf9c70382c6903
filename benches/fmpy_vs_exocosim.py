"""End-to-end comparison: one FMU, same step, same stop time, fmpy vs exocosim.

    target/venv/bin/python benches/fmpy_vs_exocosim.py [--fmu target/fmus/fmi2/Motor.fmu]
        [--step 1e-3] [--stop 10] [--repeat 3]

Both record every output variable at every step to a CSV file, so both do the same work:
instantiate, initialize, N doSteps, N result rows. Prints the best-of-`repeat` wall times and
their ratio. Run it after `cargo xtask fmus` and `cargo build --release -p exocosim-cli`.
"""

import argparse
import os
import pathlib
import subprocess
import tempfile
import time

from fmpy import simulate_fmu
from fmpy.util import write_csv

ROOT = pathlib.Path(__file__).resolve().parents[1]
TARGET = pathlib.Path(os.environ.get("EXOCOSIM_TARGET_DIR", ROOT / "target"))


def best(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fmu", default=str(TARGET / "fmus" / "fmi2" / "Motor.fmu"))
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--exocosim", default=str(TARGET / "release" / "exocosim"))
    a = ap.parse_args()
    out = pathlib.Path(tempfile.mkdtemp())

    def run_fmpy():
        r = simulate_fmu(a.fmu, fmi_type="CoSimulation", step_size=a.step, stop_time=a.stop,
                         output_interval=a.step)
        write_csv(str(out / "fmpy.csv"), r)

    def run_exocosim():
        subprocess.run([a.exocosim, "run", a.fmu, "--step-size", str(a.step), "--stop-time",
                        str(a.stop), "--output", str(out / "exocosim.csv")],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    t_fmpy = best(run_fmpy, a.repeat)
    t_exo = best(run_exocosim, a.repeat)
    steps = round(a.stop / a.step)
    print(f"{pathlib.Path(a.fmu).name}: {steps} steps of {a.step} s")
    print(f"  fmpy simulate_fmu + write_csv: {t_fmpy * 1e3:9.1f} ms  ({t_fmpy / steps * 1e6:.2f} us/step)")
    print(f"  exocosim run (whole process) : {t_exo * 1e3:9.1f} ms  ({t_exo / steps * 1e6:.2f} us/step)")
    print(f"  ratio fmpy / exocosim        : {t_fmpy / t_exo:9.1f}x")


if __name__ == "__main__":
    main()
