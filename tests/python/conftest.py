"""Shared fixtures for the Python-side tests.

`cargo xtask test` sets EXOCOSIM_FMU_DIR (packaged FMUs), EXOCOSIM_TARGET_DIR (cargo's
target directory, where the Rust tests leave reference trajectories) and EXOCOSIM_BIN
(the exocosim CLI), after building and running the Rust side.
"""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _path(var, default):
    return pathlib.Path(os.environ.get(var, str(default)))


TARGET_DIR = _path("EXOCOSIM_TARGET_DIR", ROOT / "target")
FMU_DIR = _path("EXOCOSIM_FMU_DIR", TARGET_DIR / "fmus")
EXOCOSIM_BIN = _path("EXOCOSIM_BIN", TARGET_DIR / "release" / "exocosim")

DRIVETRAIN_MODELS = ["Motor", "HarmonicDrive", "Spring"]
# Kinematics FMUs (issue 5); AnfisIK loads its networks from the FMU's resources/.
KINEMATICS_MODELS = ["Kinematics", "AnfisIK"]
VERSIONS = ["fmi2", "fmi3"]


def fmu_path(version, model):
    path = FMU_DIR / version / f"{model}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: run `cargo xtask fmus` (or `cargo xtask test`)")
    return path


def run_system(system, tmp_path, stop, step=1e-3, start_values=(), name=None):
    """Runs `systems/<system>.ssd` with the exocosim CLI (its FMU sources pointed at
    FMU_DIR) and returns the CSV's path and its columns as float arrays (Booleans as 0/1)."""
    import csv
    import subprocess

    import numpy as np

    if not EXOCOSIM_BIN.exists():
        pytest.fail(f"{EXOCOSIM_BIN} is missing: run `cargo build --release -p exocosim-cli`")
    name = name or system
    ssd = tmp_path / f"{name}.ssd"
    text = (ROOT / "systems" / f"{system}.ssd").read_text()
    ssd.write_text(text.replace("../target/fmus/fmi3", str(FMU_DIR / "fmi3")))
    out = tmp_path / f"{name}.csv"
    args = [str(EXOCOSIM_BIN), "run", str(ssd), "--step-size", str(step), "--stop-time", str(stop),
            "-o", str(out)]
    for sv in start_values:
        args += ["--start-value", sv]
    r = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    booleans = {"true": 1.0, "false": 0.0}

    def num(x):
        try:
            return float(x)
        except ValueError:
            return booleans.get(x, np.nan)
    data = np.array([[num(x) for x in row] for row in rows[1:]])
    return out, {n: data[:, i] for i, n in enumerate(rows[0])}
