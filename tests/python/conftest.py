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
