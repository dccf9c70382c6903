"""The wall-chirp systems in the other open SSP masters (issue 10 §1).

The three `systems/sea-wall-chirp-*.ssd` are packaged as `.ssp` archives
(`SystemStructure.ssd` + `resources/<Model>.fmu`, sources rewritten) and run, unchanged
apart from the packaging, in

- **ecos** (PyPI `ecospy` 0.7.2; FMI 2 and FMI 3 FMUs),
- **libcosim** (PyPI `libcosimpy` 0.0.6; FMI 2 only — libcosim has no FMI 3 import),
- **exocosim** with `--algorithm jacobi` (the peers' algorithm) on the same archive.

Each peer runs in a subprocess (libcosim aborts the process on input it cannot handle).

What is checked:

1. *The parameters are applied* in each peer, proven from the peer's own outputs: the
   spring stiffness regressed from `spring.torque` against `spring.deflection` and its rate
   is the actuator's (988 / 1073 / 385 N·m/rad), and `motor.torque / motor.current` is the
   motor's torque constant (EC45 0.0404, EC90 0.0705 N·m/A). Both peers ignore the
   `preset` enumerations (libcosim does not expose FMI enumerations at all), so this holds
   only because the generator binds every actuator constant explicitly.
2. *They agree with exocosim* at the same step to the precision the peer writes: libcosim
   prints 6 significant digits (|Δ| ≤ 5e-6·|x|), ecos 6 decimals (|Δ| ≤ 5e-7; both plus a
   round-off allowance of 1e-12 and 1e-9). ecos samples its CSV after it has set the next
   inputs, so its direct-feedthrough outputs (gear, spring) show in row k what exocosim
   writes in row k + 1; state outputs (motor, load) are compared row
   by row, and the spring deflection one row shifted.

Step 0.5 ms, 20 s of the 120 s chirp (CI time). At 1 ms the Jacobi coupling of these stiff
systems is unstable in all three masters (the issue measured divergence at about 20 s;
exocosim stops on a non-finite spring output at 10.5 s for EC45-SPT1P and 9.5 s for
EC90-STA), which is why exocosim defaults to Gauss–Seidel and the comparison uses 0.5 ms.

Packaging: ecos 0.7.2 throws on an `ssv:Enumeration` value ("Unknown XML node in
ssv:Parameter") and libcosim 0.0.6 aborts on an `ssc:Enumeration` connector ("Don't know
how to handle Enumeration type!"), so the archives carry the enumerations in their integer
form (`ssv:Integer` item values, `ssc:Integer` connectors, no `ssd:Enumerations`) — what
`sea_analysis::ssd::EnumerationBinding::Integer` writes. The values come from the
file's own `ssd:Enumerations`.
"""

import json
import re
import subprocess

import numpy as np
import pytest

from conftest import EXOCOSIM_BIN, FMU_DIR, ROOT, TARGET_DIR
from interop_ssp import (ECOS, LIBCOSIM, portable_ssd, read_ecos, read_exocosim,
                         read_libcosim)
from interop_ssp import pack as pack_ssp
from interop_ssp import run_peer as _run_peer

STEP = 5e-4
STOP = 20.0

# system → (spring stiffness [N·m/rad], motor torque constant [N·m/A]) of the actuator
SYSTEMS = {
    "sea-wall-chirp-ec45-spt1p": (988.0, 0.0404),
    "sea-wall-chirp-ec90-sta": (1073.0, 0.0705),
    "sea-wall-chirp-ec90-spt2p": (385.0, 0.0705),
}

# Outputs compared: states (not direct feedthrough) and, for ecos shifted, the spring's
# deflection (a function of the inputs only).
STATE_OUTPUTS = ["motor.angle", "motor.speed", "motor.current", "motor.torque",
                 "load.angle", "load.speed"]
FEEDTHROUGH_OUTPUTS = ["spring.deflection", "gear.output_angle"]


def pack(system, version, out):
    return pack_ssp(ROOT / "systems" / f"{system}.ssd", FMU_DIR, version, out)


def run_peer(script, ssp, out):
    return _run_peer(script, ssp, STEP, STOP, out)


def run_exocosim(ssp, out):
    if not EXOCOSIM_BIN.exists():
        pytest.fail(f"{EXOCOSIM_BIN} is missing: run `cargo build --release -p exocosim-cli`")
    r = subprocess.run([str(EXOCOSIM_BIN), "run", str(ssp), "--algorithm", "jacobi",
                        "--step-size", str(STEP), "--stop-time", str(STOP), "-o", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return read_exocosim(out)


def assert_parameters_applied(run, system, peer):
    stiffness, kt = SYSTEMS[system]
    tau, d = run["spring.torque"], run["spring.deflection"]
    rate = run["spring.deflection_rate"]
    a = np.column_stack([d, rate, np.ones_like(d)])
    k_fit = np.linalg.lstsq(a, tau, rcond=None)[0][0]
    assert abs(k_fit - stiffness) < 0.03 * stiffness, \
        f"{peer} {system}: regressed stiffness {k_fit:.1f} N·m/rad, actuator's {stiffness}"
    i = run["motor.current"]
    big = np.abs(i) > 0.2
    kt_fit = np.median(run["motor.torque"][big] / i[big])
    assert abs(kt_fit - kt) < 0.01 * kt, f"{peer} {system}: k_t {kt_fit:.4f} N·m/A, motor's {kt}"
    return k_fit


def aligned(peer, ref, shift):
    """Peer row k against reference row k + shift."""
    n = min(len(peer), len(ref)) - shift
    return peer[:n], ref[shift:shift + n]


def max_excess(peer, ref, rel, abs_tol, shift=0):
    """Largest |peer − ref| beyond the peer's print precision (≤ 0 means agreement)."""
    p, r = aligned(peer, ref, shift)
    return float(np.max(np.abs(p - r) - (rel * np.abs(r) + abs_tol)))


RESULTS = {}


@pytest.fixture(scope="module")
def matrix(tmp_path_factory):
    """Runs every (system, engine, FMI version) once for the tests below."""
    d = tmp_path_factory.mktemp("interop")
    runs = {}
    for system in SYSTEMS:
        for version in ("fmi2", "fmi3"):
            ssp = pack(system, version, d / f"{system}-{version}.ssp")
            runs[system, "exocosim", version] = run_exocosim(ssp, d / f"{system}-{version}-exo.csv")
            out = d / f"{system}-{version}-ecos.csv"
            wall = run_peer(ECOS, ssp, out)
            runs[system, "ecos", version] = read_ecos(out)
            RESULTS[system, "ecos", version] = {"wall_s": wall}
        out = d / f"{system}-libcosim"
        out.mkdir()
        wall = run_peer(LIBCOSIM, d / f"{system}-fmi2.ssp", out)
        runs[system, "libcosim", "fmi2"] = read_libcosim(out)
        RESULTS[system, "libcosim", "fmi2"] = {"wall_s": wall}
    return runs


CASES = [(s, e, v) for s in SYSTEMS for e, v in
         [("ecos", "fmi2"), ("ecos", "fmi3"), ("libcosim", "fmi2")]]


@pytest.mark.parametrize("system,engine,version", CASES, ids=["-".join(c) for c in CASES])
def test_peer_runs_the_system_with_its_parameters(matrix, system, engine, version):
    run = matrix[system, engine, version]
    n = int(round(STOP / STEP)) + 1
    assert len(run["time"]) == n and abs(run["time"][-1] - STOP) < 1e-9
    assert np.all(np.isfinite(run["spring.torque"]))
    assert np.ptp(run["spring.torque"]) > 5.0, "the chirp drives the spring"
    k = assert_parameters_applied(run, system, engine)
    RESULTS[system, engine, version]["stiffness_fit"] = k


@pytest.mark.parametrize("system,engine,version", CASES, ids=["-".join(c) for c in CASES])
def test_peer_agrees_with_exocosim_jacobi(matrix, system, engine, version):
    peer, exo = matrix[system, engine, version], matrix[system, "exocosim", version]
    if engine == "libcosim":
        rel, abs_tol, shifts = 5e-6, 1e-12, {v: 0 for v in STATE_OUTPUTS + FEEDTHROUGH_OUTPUTS}
    else:
        rel, abs_tol = 0.0, 5e-7 + 1e-9
        shifts = {**{v: 0 for v in STATE_OUTPUTS}, **{v: 1 for v in FEEDTHROUGH_OUTPUTS}}
    worst = {}
    for var, shift in shifts.items():
        worst[var] = max_excess(peer[var], exo[var], rel, abs_tol, shift)
        p, r = aligned(peer[var], exo[var], shift)
        diff = np.max(np.abs(p - r))
        RESULTS[system, engine, version].setdefault("max_abs_diff", {})[var] = float(diff)
    bad = {v: e for v, e in worst.items() if e > 0}
    assert not bad, f"{engine}/{version} {system}: beyond the CSV precision by {bad}"


def test_exocosim_fmi2_and_fmi3_agree(matrix):
    """The same system with the FMI 2 and the FMI 3 build of the FMUs: identical runs."""
    for system in SYSTEMS:
        a, b = matrix[system, "exocosim", "fmi2"], matrix[system, "exocosim", "fmi3"]
        for var in STATE_OUTPUTS + FEEDTHROUGH_OUTPUTS:
            assert np.array_equal(a[var], b[var]), f"{system}: {var}"


def test_exocosim_runs_the_standard_and_the_portable_form_identically(matrix, tmp_path):
    """exocosim reads `ssv:Enumeration` item names (the checked-in form) and the integer
    form of the archives: both give the same run."""
    system = "sea-wall-chirp-ec90-sta"
    standard = tmp_path / f"{system}.ssd"
    text = (ROOT / "systems" / f"{system}.ssd").read_text()
    assert '<ssv:Enumeration value="EC90flat"/>' in text
    standard.write_text(text.replace("../target/fmus/fmi3", str(FMU_DIR / "fmi3")))
    run = run_exocosim(standard, tmp_path / "standard.csv")
    ref = matrix[system, "exocosim", "fmi3"]
    for var in STATE_OUTPUTS + FEEDTHROUGH_OUTPUTS:
        assert np.array_equal(run[var], ref[var]), var


def test_portable_form_keeps_every_binding():
    """The integer form changes the enumerations' spelling only: same parameters, same
    values (checked on the item values the modelDescription declares)."""
    text = (ROOT / "systems" / "sea-wall-chirp-ec90-sta.ssd").read_text()
    portable = portable_ssd(text)
    names = re.findall(r'<ssv:Parameter name="([^"]+)">', text)
    assert names == re.findall(r'<ssv:Parameter name="([^"]+)">', portable)
    assert '<ssv:Parameter name="preset"><ssv:Integer value="2"/>' in portable  # EC90flat
    assert '<ssv:Parameter name="preset"><ssv:Integer value="1"/>' in portable  # STA
    assert '<ssv:Parameter name="mode"><ssv:Integer value="1"/>' in portable  # wall


def teardown_module(module):
    out = TARGET_DIR / "interop.json"
    try:
        out.write_text(json.dumps({"|".join(k): v for k, v in RESULTS.items()}, indent=1))
    except OSError:
        pass
