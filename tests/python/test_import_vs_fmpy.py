"""Compare exocosim's import layer with fmpy on the C test FMUs of tests/c-fmus.

How it runs (pytest, from the repository root; fmpy==0.3.32 from tests/requirements.txt):

    python -m pytest tests/python/test_import_vs_fmpy.py

1. The test FMUs are built by the Rust example `master/examples/run_single.rs`:
       cargo run --release -p exocosim --example run_single -- --build-test-fmus target/test-fmus
   which compiles tests/c-fmus with the system C compiler and writes
   target/test-fmus/{fmi2,fmi3}/<Name>.fmu (Name = TypesAll, Counter, Discarder).
   (`cargo test --release` builds the example already, so under `cargo xtask test` this
   reuses the release build.)
2. Each FMU is run alone with a fixed step twice: by exocosim (same example:
       run_single FMU --step H --stop T [--set NAME=VALUE] --vars a,b,c
   prints CSV, "time" first, to stdout) and by fmpy.simulate_fmu(fmi_type='CoSimulation').
   Times and every column must agree to 1e-12.

Environment overrides:
    EXOCOSIM_RUN_SINGLE  path of an already built run_single binary (skips `cargo run`)
    EXOCOSIM_TARGET_DIR  cargo's target directory (set by `cargo xtask test`); its
                         release/examples/run_single is used when present
    EXOCOSIM_TEST_FMUS   directory for the built FMUs (default <target>/test-fmus)
"""

import csv
import io
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

REPO = Path(__file__).resolve().parents[2]
TARGET = Path(os.environ.get("EXOCOSIM_TARGET_DIR", REPO / "target"))
FMU_DIR = Path(os.environ.get("EXOCOSIM_TEST_FMUS", TARGET / "test-fmus"))
EXE = ".exe" if os.name == "nt" else ""


def run_single(*args):
    binary = os.environ.get("EXOCOSIM_RUN_SINGLE")
    built = TARGET / "release" / "examples" / f"run_single{EXE}"
    env = dict(os.environ)
    if not binary and "EXOCOSIM_TARGET_DIR" in os.environ and built.is_file():
        binary = str(built)
    if binary:
        cmd = [binary, *args]
    else:
        cmd = ["cargo", "run", "--quiet", "--release", "-p", "exocosim", "--example",
               "run_single", "--", *args]
        if "EXOCOSIM_TARGET_DIR" in os.environ:
            env["CARGO_TARGET_DIR"] = str(TARGET)
    done = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, f"{cmd} failed:\n{done.stderr}"
    return done.stdout


@pytest.fixture(scope="module")
def fmus():
    built = run_single("--build-test-fmus", str(FMU_DIR)).split()
    assert len(built) >= 6, built
    return FMU_DIR


CASES = [
    # (version, model, step, stop, start values, columns)
    ("fmi2", "TypesAll", 0.1, 1.0, {"r_in": 1.25, "i_in": -3, "b_in": 1, "e_in": 3},
     ["r_out", "i_out", "b_out", "e_out"]),
    ("fmi2", "Counter", 0.1, 1.0, {}, ["counter", "x", "below", "event_time"]),
    ("fmi2", "Counter", 0.05, 2.0, {"threshold": 0.2}, ["counter", "x", "below", "event_time"]),
    ("fmi2", "Discarder", 0.05, 1.0, {"u": 2.5}, ["y", "steps"]),
    ("fmi3", "TypesAll", 0.1, 1.0, {"f64_in": -2.5, "i16_in": -300, "u32_in": 4000000000},
     ["f32_out", "f64_out", "i8_out", "u8_out", "i16_out", "u16_out", "i32_out", "u32_out",
      "i64_out", "u64_out", "b_out", "e_out"]),
    ("fmi3", "Counter", 0.1, 1.0, {}, ["counter", "x", "below", "event_time"]),
    ("fmi3", "Counter", 0.05, 2.0, {"threshold": 0.2}, ["counter", "x", "below", "event_time"]),
    ("fmi3", "Discarder", 0.05, 1.0, {"u": 2.5}, ["y", "steps"]),
]


def read_rust_csv(text):
    rows = list(csv.reader(io.StringIO(text)))
    header, data = rows[0], rows[1:]
    return header, np.array([[float(x) for x in r] for r in data])


@pytest.mark.parametrize("version,model,step,stop,start_values,columns", CASES,
                         ids=[f"{c[0]}-{c[1]}-{c[2]}" for c in CASES])
def test_same_results_as_fmpy(fmus, version, model, step, stop, start_values, columns):
    fmu = str(fmus / version / f"{model}.fmu")
    args = [fmu, "--step", repr(step), "--stop", repr(stop), "--vars", ",".join(columns)]
    for name, value in start_values.items():
        args += ["--set", f"{name}={value}"]
    header, ours = read_rust_csv(run_single(*args))
    assert header == ["time", *columns]

    theirs = simulate_fmu(fmu, fmi_type="CoSimulation", start_time=0.0, stop_time=stop,
                          step_size=step, output_interval=step, output=columns,
                          start_values=start_values)

    assert ours.shape[0] == len(theirs), (ours.shape, len(theirs))
    np.testing.assert_allclose(ours[:, 0], theirs["time"], rtol=0, atol=1e-12)
    for k, name in enumerate(columns, start=1):
        np.testing.assert_allclose(ours[:, k], theirs[name].astype(float), rtol=1e-12,
                                   atol=1e-12, err_msg=f"{version} {model}: column {name}")
    # The comparison must see the models move (not two runs of constant output).
    if model == "Counter":
        assert ours[-1, 1] == round(stop / step)
        assert ours[-1, 3] == 1.0  # below flipped
