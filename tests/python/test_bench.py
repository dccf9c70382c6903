"""The single-actuator bench (issue 4) in fmpy and through exocosim.

- `fmpy validate` finds no problems in the Load and SignalSource FMUs;
- simulated alone in fmpy with the start values of each scenario, the FMUs give the
  outputs of `sea_physics` run directly (references written by `fmus/load/tests/reference.rs`
  and `fmus/signal-source/tests/reference.rs`);
- the table waveform interpolates the CSV shipped in the FMU's resources (checked against
  numpy, independently of the Rust code);
- `exocosim run systems/sea-wall-chirp-ec90-sta.ssd` reproduces the direct sea-physics
  bench run (`crates/sea-analysis/tests/bench_targets.rs`) up to the exchange order.
"""

import csv
import re
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import EXOCOSIM_BIN, FMU_DIR, ROOT, TARGET_DIR, VERSIONS, fmu_path
from test_fmus import Host

BENCH_MODELS = ["Load", "SignalSource"]

# (reference name, model, start values) — the start values are the ones
# named in the doc comment of each Rust reference test.
SCENARIOS = [
    ("Load_pendulum", "Load", {"mode": 2}),
    ("Load_constant_torque", "Load", {"mode": 4, "resistive_torque": 25.0}),
    ("Load_compliant_wall", "Load", {"fixture_stiffness": 2500.0, "fixture_damping": 2.0}),
    ("SignalSource_chirp", "SignalSource", {"duration": 4.0, "f0": 0.5, "amplitude": 1.5}),
    ("SignalSource_ramp", "SignalSource", {"waveform": 5}),
]


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    # A source's reference inputs file has only `time` (its rows end in an empty cell).
    names = [n for n in rows[0] if n != ""]
    conv = {"true": 1.0, "false": 0.0}
    data = np.array([[conv[x] if x in conv else float(x) for x in r if x != ""] for r in rows[1:]])
    return names, data


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", BENCH_MODELS)
def test_fmpy_validate_finds_no_problems(version, model):
    problems = validate_fmu(str(fmu_path(version, model)))
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name,model,start", SCENARIOS, ids=[s[0] for s in SCENARIOS])
def test_fmpy_simulation_matches_the_rust_model(version, name, model, start):
    ref = TARGET_DIR / "reference"
    in_names, inputs = read_csv(ref / f"{name}.inputs.csv")
    out_names, expected = read_csv(ref / f"{name}.expected.csv")
    kwargs = {}
    if len(in_names) > 1:
        signals = np.zeros(len(inputs), dtype=[(n, np.float64) for n in in_names])
        for i, n in enumerate(in_names):
            signals[n] = inputs[:, i]
        kwargs["input"] = signals
    h = inputs[1, 0] - inputs[0, 0]
    result = simulate_fmu(
        str(fmu_path(version, model)),
        fmi_type="CoSimulation",
        step_size=h,
        output_interval=h,
        stop_time=inputs[-1, 0],
        start_values=start,
        output=out_names[1:],
        **kwargs,
    )
    assert len(result) == len(expected)
    for i, out in enumerate(out_names[1:], start=1):
        got = result[out]
        want = expected[:, i]
        err = np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want)))
        assert err <= 1e-9, f"{name}.{out}: max scaled error {err:.3e}"
    # The scenario is not trivial: the first output moves.
    assert np.ptp(expected[:, 1]) > 1e-3


@pytest.mark.parametrize("version", VERSIONS)
def test_table_waveform_interpolates_the_shipped_csv(version):
    table = np.loadtxt(
        ROOT / "fmus" / "signal-source" / "resources" / "ramp_-4A_4A.csv",
        delimiter=",",
        skiprows=1,
    )
    h = 0.05
    result = simulate_fmu(
        str(fmu_path(version, "SignalSource")),
        fmi_type="CoSimulation",
        step_size=h,
        output_interval=h,
        stop_time=50.0,
        start_values={"waveform": 6},
        output=["y"],
    )
    want = np.interp(result["time"], table[:, 0], table[:, 1])
    assert np.max(np.abs(result["y"] - want)) < 1e-9
    assert result["y"].min() == -4.0 and result["y"].max() == 4.0


@pytest.mark.parametrize("version", VERSIONS)
def test_bad_ramp_string_names_the_parameter(version):
    host = Host(version, "SignalSource")
    if version == "fmi2":
        host.fmu.setupExperiment(startTime=0.0)
        host.fmu.enterInitializationMode()
        host.fmu.setInteger([host.vr["waveform"]], [5])
        host.fmu.setString([host.vr["ramp_steps"]], ["1:2;0.5:1"])
    else:
        host.fmu.enterInitializationMode(startTime=0.0)
        host.fmu.setInt64([host.vr["waveform"]], [5])  # FMI 3.0 enumerations are Int64
        host.fmu.setString([host.vr["ramp_steps"]], ["1:2;0.5:1"])
    with pytest.raises(FMICallException):
        host.fmu.exitInitializationMode()
    assert "ramp_steps" in host.last_message() and "non-decreasing" in host.last_message()
    host.fmu.freeInstance()


def test_exocosim_wall_chirp_reproduces_the_direct_bench_run(tmp_path):
    if not EXOCOSIM_BIN.exists():
        pytest.fail(f"{EXOCOSIM_BIN} is missing: build the exocosim binary (cargo xtask test)")
    ssd = (ROOT / "systems" / "sea-wall-chirp-ec90-sta.ssd").read_text()
    # Point the FMU sources at this build's FMU directory.
    ssd = re.sub(r'source="[^"]*/fmi3/', f'source="{(FMU_DIR / "fmi3").as_posix()}/', ssd)
    system = tmp_path / "sea-wall-chirp-ec90-sta.ssd"
    system.write_text(ssd)
    out = tmp_path / "run.csv"
    subprocess.run(
        [
            str(EXOCOSIM_BIN), "run", str(system), "--stop-time", "20", "--step-size", "1e-3",
            "--start-value", "source.duration=20", "-q", "-o", str(out),
        ],
        check=True,
    )
    names, cosim = read_csv(out)
    ref_names, direct = read_csv(TARGET_DIR / "reference" / "Bench_wall_chirp_ec90_sta.csv")
    assert len(cosim) == len(direct)
    col = lambda n, ns, d: d[:, ns.index(n)]
    np.testing.assert_allclose(col("source.y", names, cosim), col("source.y", ref_names, direct), atol=1e-12)
    # The master steps load before spring (Drivetrain: spring before load), so the traces
    # differ by the exchange order: measured ≈ 4 % RMS; a wiring or sign error is O(100 %).
    for n in ["spring.torque", "spring.sensed_deflection", "motor.speed"]:
        a, b = col(n, names, cosim), col(n, ref_names, direct)
        rel = np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2))
        assert rel < 0.1, f"{n}: {rel:.3f} RMS relative difference"
