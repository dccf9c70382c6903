"""The wall-chirp systems and the closed-loop exoskeleton in the other open SSP masters
(issue 10 §1, issue 8).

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

The exoskeleton (`exo-3dof-tracking`, `exo-3dof-viscous-elastic`: Trajectory → AnfisIK →
Admittance → three nested `joint<i>` plants Drive → Motor → HarmonicDrive → Spring →
ArmDynamics, the patient's push-and-release) needs more than the integer enumerations
(`interop_ssp.portable_archive_ssd`, `interop_ssp.settled_inputs`):

- *nested systems*: ecos 0.7.2 ("No element named: ik") and libcosim 0.0.6 ("No such node
  (<xmlattr>.source)") reject an `ssd:System` inside `ssd:Elements`; the archive flattens
  the joints into `joint<i>_drive`, `joint<i>_motor`, … with every connection resolved
  through the subsystem connectors, and exocosim runs the nested and the flat form with
  identical rows (Jacobi and Gauss–Seidel);
- *enumerations*: neither peer sets an FMI enumeration variable at all, so the Drive's
  `joint = spherical_2/3` would leave joints 2 and 3 with joint 1's stops (−64 .. 46°);
  the archive binds the stops it implies, read back from the FMU through fmpy. The
  Admittance's `structure_compensation = gravity_model` has no such equivalent: the peers
  run the viscous-elastic system with the constant-offset compensation (asserted);
- *initialization*: neither peer settles its inputs before the first step (each spring
  sees `gear_angle` = 0, a 315 N·m pull on joint 1; under the admittance the drives fault
  in that step); the runners set the settled values after the peer's initialization,
  for the first step only;
- *step*: Jacobi (the peers' coupling) at 1 ms is unstable for the closed loop
  (exocosim latches every drive fault within 1 s); at 0.5 ms all three masters run it.

With that, from the first step on every peer agrees with exocosim's Jacobi run of the
same archive to its print precision over 3 s at 0.5 ms: joint angles, motor angles, θ_dyn
and spring torques. The string parameters (AnfisIK's `network_file`, Trajectory's
`path_file`) stay at their defaults, the networks and paths in each FMU's `resources/`,
which both peers pass correctly (the IK and the path agree to the print precision too).
"""

import concurrent.futures
import json
import re
import subprocess
import time
import zipfile

import numpy as np
import pytest

from conftest import EXOCOSIM_BIN, FMU_DIR, ROOT, TARGET_DIR
from interop_ssp import (ECOS, LIBCOSIM, flatten_ssd, portable_ssd, read_ecos,
                         read_exocosim, read_libcosim, settled_inputs)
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


def run_exocosim(ssp, out, step=STEP, stop=STOP, algorithm="jacobi", start_values=()):
    if not EXOCOSIM_BIN.exists():
        pytest.fail(f"{EXOCOSIM_BIN} is missing: run `cargo build --release -p exocosim-cli`")
    extra = [a for sv in start_values for a in ("--start-value", sv)]
    r = subprocess.run([str(EXOCOSIM_BIN), "run", str(ssp), "--algorithm", algorithm,
                        "--step-size", str(step), "--stop-time", str(stop), "-o", str(out)]
                       + extra, capture_output=True, text=True, timeout=300)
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
    """Runs every (system, engine, FMI version) once for the tests below, two runs at a
    time (2 cores; the peers' own simulation times are therefore contended figures —
    `benches/peers_vs_exocosim.py` measures speed)."""
    d = tmp_path_factory.mktemp("interop")
    jobs = {}
    for system in SYSTEMS:
        for version in ("fmi2", "fmi3"):
            ssp = pack(system, version, d / f"{system}-{version}.ssp")
            jobs[system, "exocosim", version] = ("exocosim", ssp, d / f"{system}-{version}-exo.csv")
            jobs[system, "ecos", version] = ("ecos", ssp, d / f"{system}-{version}-ecos.csv")
        jobs[system, "libcosim", "fmi2"] = ("libcosim", d / f"{system}-fmi2.ssp",
                                            d / f"{system}-libcosim")

    def run(job):
        engine, ssp, out = job
        if engine == "exocosim":
            return run_exocosim(ssp, out), None
        if engine == "libcosim":
            out.mkdir()
            wall = run_peer(LIBCOSIM, ssp, out)
            return read_libcosim(out), wall
        wall = run_peer(ECOS, ssp, out)
        return read_ecos(out), wall

    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        done = dict(zip(jobs, pool.map(run, jobs.values())))
    runs = {}
    for key, (result, wall) in done.items():
        runs[key] = result
        if wall is not None:
            RESULTS[key] = {"wall_s": wall}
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



# ---------------------------------------------------------------------------------------
# The closed-loop exoskeleton (issue 8) in the peers.

EXO_SYSTEMS = ["exo-3dof-tracking", "exo-3dof-viscous-elastic"]
# Jacobi at 1 ms is unstable for the closed loop in every master (asserted below for
# exocosim; the peers follow exocosim's Jacobi run to their print precision); at 0.5 ms
# all three run it.
EXO_STEP = 5e-4
EXO_STOP = 3.0  # joint 1's push (1.5 .. 2.5 s) and its release in the viscous-elastic system
EXO_PEERS = [("ecos", "fmi2"), ("ecos", "fmi3"), ("libcosim", "fmi2")]
EXO_CASES = [(s, e, v) for s in EXO_SYSTEMS for e, v in EXO_PEERS]
EXO_IDS = ["-".join(c) for c in EXO_CASES]
JOINTS = (1, 2, 3)
# Joint angles, motor angles and θ_dyn are state outputs (row by row in every file); the
# spring torques are direct feedthrough (ecos shows them one row early).
EXO_STATES = ([f"arm.q{i}" for i in JOINTS] + [f"joint{i}_motor.angle" for i in JOINTS]
              + [f"admittance.theta_dyn_{i}" for i in JOINTS]
              + [f"trajectory.q{i}" for i in JOINTS])
EXO_TORQUES = [f"joint{i}_spring.torque" for i in JOINTS]
# Direct feedthrough: the springs' torques and the IK's joint angles (θ_ik).
EXO_FEEDTHROUGH = EXO_TORQUES + [f"ik.q{i}" for i in JOINTS]
# The peers print 6 decimals (ecos) and 6 significant digits (libcosim); (rel, abs).
PRINT = {"ecos": (0.0, 5e-7 + 1e-9), "libcosim": (5e-6, 1e-12)}


def _archive_ssd(ssp):
    return zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()


def _bound(ssd, component, name):
    m = re.search(rf'<ssd:Component name="{component}" .*?<ssv:Parameter name="{name}">\s*'
                  r'<ssv:\w+ value="([^"]+)"', ssd, re.S)
    return float(m.group(1))


@pytest.fixture(scope="module")
def exo_matrix(tmp_path_factory):
    """Packs each exoskeleton system (flattened; enumerations as integers and, where the
    FMU shows their effect, as parameters) and runs it in exocosim (Jacobi, same archive)
    and in each peer with the settled inputs for its first step, two runs at a time."""
    d = tmp_path_factory.mktemp("interop-exo")
    archives, jobs = {}, {}
    for system in EXO_SYSTEMS:
        for version in ("fmi2", "fmi3"):
            ssp = pack_ssp(ROOT / "systems" / f"{system}.ssd", FMU_DIR, version,
                           d / f"{system}-{version}.ssp")
            archives[system, version] = ssp
            jobs[system, "exocosim", version] = ("exocosim", ssp, d / f"{system}-{version}.csv", ())
            settle = settled_inputs(ssp, EXOCOSIM_BIN, EXO_STEP)
            for engine, v in EXO_PEERS:
                if v == version:
                    jobs[system, engine, v] = (engine, ssp, d / f"{system}-{engine}-{v}", settle)
        if "admittance" in _archive_ssd(archives[system, "fmi2"]):
            # What the peers can express: structure_compensation at its default, `offset`.
            jobs[system, "exocosim-offset", "fmi2"] = (
                "exocosim", archives[system, "fmi2"], d / f"{system}-offset.csv",
                ("admittance.structure_compensation=1",))

    def run(job):
        engine, ssp, out, extra = job
        t0 = time.perf_counter()
        if engine == "exocosim":
            result = run_exocosim(ssp, out, EXO_STEP, EXO_STOP, start_values=extra)
            return result, time.perf_counter() - t0, None
        if engine == "libcosim":
            out.mkdir()
            inner = _run_peer(LIBCOSIM, ssp, EXO_STEP, EXO_STOP, out, extra)
            result = read_libcosim(out)
        else:
            out = out.with_suffix(".csv")
            inner = _run_peer(ECOS, ssp, EXO_STEP, EXO_STOP, out, extra)
            result = read_ecos(out)
        return result, time.perf_counter() - t0, inner

    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        done = dict(zip(jobs, pool.map(run, jobs.values())))
    runs = {}
    for key, (result, wall, inner) in done.items():
        runs[key] = result
        RESULTS.setdefault(key, {}).update({"process_s": wall, "simulation_s": inner})
    runs["archives"] = archives
    return runs


def _ssd(exo_matrix, system, version="fmi2"):
    return _archive_ssd(exo_matrix["archives"][system, version])


@pytest.mark.parametrize("system", EXO_SYSTEMS)
@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_exocosim_runs_the_nested_and_the_portable_exoskeleton_identically(
        exo_matrix, tmp_path, system, algorithm):
    """The checked-in system (nested `joint<i>` subsystems, `ssv:Enumeration` bindings) and
    the peers' archive (flattened into `joint<i>_<component>`, enumerations as integers and
    as the parameters they set): the same rows in every column."""
    nested = tmp_path / f"{system}.ssd"
    text = (ROOT / "systems" / f"{system}.ssd").read_text()
    assert '<ssd:System name="joint1">' in text
    nested.write_text(text.replace("../target/fmus/fmi3", str(FMU_DIR / "fmi3")))
    a = run_exocosim(nested, tmp_path / "nested.csv", 1e-3, 1.0, algorithm)
    b = run_exocosim(exo_matrix["archives"][system, "fmi3"], tmp_path / "flat.csv", 1e-3, 1.0,
                     algorithm)
    a = {re.sub(r"^(joint\d)\.", r"\1_", k): v for k, v in a.items()}
    assert sorted(a) == sorted(b)
    assert len(a) > 150
    differ = [k for k in a if not np.array_equal(a[k], b[k], equal_nan=True)]
    assert not differ, f"{system} ({algorithm}): the flattened archive differs in {differ}"


@pytest.mark.parametrize("system", EXO_SYSTEMS)
def test_portable_exoskeleton_keeps_every_component_and_binding(exo_matrix, system):
    """Flattening keeps every component and every binding of the nested system; the
    Drive's `joint` reaches the peers as its stops, read back from the FMU (Table 2.14);
    what cannot reach them is named in the archive."""
    text = (ROOT / "systems" / f"{system}.ssd").read_text()
    ssd = _ssd(exo_matrix, system)
    assert ssd.count("<ssd:System ") == 1
    nested = re.findall(r'<ssd:Component name="([^"]+)"', text)
    flat = re.findall(r'<ssd:Component name="([^"]+)"', ssd)
    assert len(flat) == len(nested) == len(set(flat))
    plants = ("drive", "motor", "gear", "spring")
    assert {f"joint{i}_{c}" for i in JOINTS for c in plants} <= set(flat)
    stops = 4  # lower_stop, upper_stop of joints 2 and 3 (joint 1's are the default's)
    bindings = re.compile(r"<ssv:Parameter ")
    assert len(bindings.findall(ssd)) == len(bindings.findall(text)) + stops
    assert _bound(ssd, "joint2_drive", "lower_stop") == pytest.approx(np.radians(3), abs=1e-15)
    assert _bound(ssd, "joint2_drive", "upper_stop") == pytest.approx(np.radians(173), abs=1e-15)
    assert _bound(ssd, "joint3_drive", "lower_stop") == pytest.approx(np.radians(-50), abs=1e-15)
    assert _bound(ssd, "joint3_drive", "upper_stop") == pytest.approx(np.radians(130), abs=1e-15)
    ignored = re.findall(r"do not apply: (.*?) -->", ssd)
    assert ignored == (["admittance.structure_compensation = 2"] if "admittance" in flat else [])



def _nested(subsystem_extra="", inner_connection=""):
    ns = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
          'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"')
    comp = '<ssd:Component name="{0}" source="resources/M.fmu"><ssd:Connectors/></ssd:Component>'
    return f"""<ssd:SystemStructureDescription {ns} version="1.0" name="t">
<ssd:System name="top"><ssd:Elements>{comp.format("a")}{comp.format("b")}
<ssd:System name="s">{subsystem_extra}<ssd:Connectors/>
<ssd:Elements>{comp.format("p")}{comp.format("q")}</ssd:Elements><ssd:Connections>
<ssd:Connection startConnector="u" endElement="p" endConnector="x"/>
<ssd:Connection startConnector="u" endElement="q" endConnector="x"/>
<ssd:Connection startElement="p" startConnector="y" endElement="q" endConnector="z"/>
<ssd:Connection startElement="q" startConnector="y" endConnector="out"/>{inner_connection}
</ssd:Connections></ssd:System></ssd:Elements><ssd:Connections>
<ssd:Connection startElement="a" startConnector="y" endElement="s" endConnector="u"/>
<ssd:Connection startElement="s" startConnector="out" endElement="b" endConnector="x">
<ssc:LinearTransformation factor="2"/></ssd:Connection>
</ssd:Connections></ssd:System></ssd:SystemStructureDescription>"""


def test_flatten_resolves_subsystem_connectors_and_refuses_what_it_cannot_express():
    """A subsystem input read by two components becomes two connections, an output is
    traced to its source, an outer transformation is kept; a subsystem with its own
    parameter bindings or an output with two sources is refused, naming it."""
    flat = flatten_ssd(_nested())
    connections = re.findall(r'<ssd:Connection startElement="(\w+)" startConnector="(\w+)" '
                             r'endElement="(\w+)" endConnector="(\w+)"', flat)
    assert sorted(connections) == sorted([("a", "y", "s_p", "x"), ("a", "y", "s_q", "x"),
                                          ("s_p", "y", "s_q", "z"), ("s_q", "y", "b", "x")])
    assert re.findall(r'<ssd:Component name="(\w+)"', flat) == ["a", "b", "s_p", "s_q"]
    assert 'factor="2"' in flat and flat.count("<ssd:System ") == 1
    with pytest.raises(ValueError, match="subsystem s: cannot flatten its ParameterBindings"):
        flatten_ssd(_nested(subsystem_extra="<ssd:ParameterBindings/>"))
    with pytest.raises(ValueError, match="subsystem s: output out has two sources"):
        flatten_ssd(_nested(inner_connection='<ssd:Connection startElement="p" '
                                             'startConnector="y" endConnector="out"/>'))

@pytest.mark.parametrize("system,engine,version", EXO_CASES, ids=EXO_IDS)
def test_peer_initialization_leaves_the_springs_unsettled(exo_matrix, system, engine, version):
    """The peer's own sample after its initialization (row 0, before the runner's settled
    first step): each spring's `gear_angle` still 0, so it pulls −K·q₀ on the link —
    314.7 N·m on joint 1, −585.0 N·m on joint 2, 0 on joint 3 (q₀ = 0) — where exocosim's
    settled start has 0 (`interop_ssp.settled_inputs`). Asserted so that a peer release
    that settles its inputs makes this fail and the runners' workaround go."""
    peer, exo = exo_matrix[system, engine, version], exo_matrix[system, "exocosim", version]
    ssd = _ssd(exo_matrix, system, version)
    for i in JOINTS:
        k = _bound(ssd, f"joint{i}_spring", "stiffness")
        q0 = _bound(ssd, "arm", f"initial_q{i}")
        assert exo[f"joint{i}_spring.torque"][0] == 0.0
        assert peer[f"joint{i}_spring.torque"][0] == pytest.approx(-k * q0, rel=1e-5, abs=1e-6)
        assert peer[f"arm.q{i}"][0] == pytest.approx(q0, abs=1e-6)
    RESULTS.setdefault((system, engine, version), {})["row0_spring_torque"] = [
        float(peer[v][0]) for v in EXO_TORQUES]


@pytest.mark.parametrize("system,engine,version", EXO_CASES, ids=EXO_IDS)
def test_peer_agrees_with_exocosim_jacobi_on_the_exoskeleton(exo_matrix, system, engine, version):
    """From the first step on (row 1), the peer's joint angles, motor angles, θ_dyn,
    spring torques, path and IK angles are exocosim's Jacobi run of the same archive to
    the peer's print precision (ecos 6 decimals, libcosim 6 significant digits; ecos shows
    the feedthrough outputs one row early), over 3 s at 0.5 ms: both peers step
    Jacobi-like, the patient's push on joint 1 and its release included. For the
    viscous-elastic system the reference is exocosim with `structure_compensation = offset`,
    what the peers apply (see the next test)."""
    peer = exo_matrix[system, engine, version]
    if (system, "exocosim-offset", "fmi2") in exo_matrix:
        exo = exo_matrix[system, "exocosim-offset", "fmi2"]
    else:
        exo = exo_matrix[system, "exocosim", version]
    n = int(round(EXO_STOP / EXO_STEP)) + 1
    assert len(peer["time"]) >= n - 1 and len(exo["time"]) == n  # ecos stops one step short
    assert not any(np.any(peer[f"joint{i}_drive.fault"] > 0.5) for i in JOINTS)
    rel, abs_tol = PRINT[engine]
    worst, diffs = {}, {}
    for var in [v for v in EXO_STATES if v in exo] + EXO_FEEDTHROUGH:
        shift = 1 if (engine == "ecos" and var in EXO_FEEDTHROUGH) else 0
        p, r = aligned(peer[var], exo[var], shift)
        p, r = p[1:], r[1:]
        diffs[var] = float(np.max(np.abs(p - r)))
        worst[var] = float(np.max(np.abs(p - r) - (rel * np.abs(r) + abs_tol)))
    RESULTS.setdefault((system, engine, version), {})["max_abs_diff_from_row_1"] = diffs
    assert np.ptp(exo["arm.q2"]) > 0.05, "the path moves the arm"
    if "patient.interaction_torque_1" in peer:  # the push (2 N·m, 1.5 .. 2.5 s) and release
        push = peer["patient.interaction_torque_1"]
        assert np.max(push) == pytest.approx(2.0) and push[-1] == 0.0
    bad = {v: e for v, e in worst.items() if e > 0}
    assert not bad, f"{engine}/{version} {system}: beyond the print precision by {bad}"


@pytest.mark.parametrize("engine,version", EXO_PEERS, ids=["-".join(p) for p in EXO_PEERS])
def test_gravity_model_compensation_does_not_reach_the_peers(exo_matrix, engine, version):
    """exo-3dof-viscous-elastic binds the Admittance's `structure_compensation =
    gravity_model`; an enumeration that changes no parameter the FMU shows, so no
    non-enumeration binding can carry it, and neither peer sets enumerations (ecos 0.7.2:
    "No variable named 'structure_compensation' of type int registered for instance
    'admittance'"; libcosim 0.0.6 exposes no enumeration variable). The peers subtract the
    default constant offset 0 instead of g(q): the arm's weight reads as the patient's
    push and θ_dyn departs from exocosim's by up to 17.5° (0.306 rad) within 3 s — the system
    does not run as intended in them."""
    system = "exo-3dof-viscous-elastic"
    peer = exo_matrix[system, engine, version]
    exo = exo_matrix[system, "exocosim", version]
    for i in JOINTS:
        assert np.all(peer[f"admittance.structure_torque_{i}"] == 0.0)
    assert np.min(np.abs(exo["admittance.structure_torque_1"])) > 1.0  # g(q) of joint 1
    shift = max(abs(np.max(np.abs(peer[f"admittance.theta_dyn_{i}"][:-1]
                                  - exo[f"admittance.theta_dyn_{i}"][:len(peer["time"]) - 1])))
                for i in JOINTS)
    RESULTS.setdefault((system, engine, version), {})["theta_dyn_shift_no_gravity_model"] = shift
    assert shift > np.radians(1.0)


def test_exocosim_jacobi_at_1ms_is_unstable_on_the_exoskeleton(exo_matrix, tmp_path):
    """Why the comparison runs at 0.5 ms: Jacobi at 1 ms (the peers' coupling) sets the
    closed loop oscillating (the one-step delay on both sides of the stiff springs and in
    the drives' position loops) — every drive's following-error fault latches within 1 s;
    Gauss–Seidel (exocosim's default) at 1 ms and Jacobi at 0.5 ms run without a fault."""
    ssp = exo_matrix["archives"]["exo-3dof-tracking", "fmi2"]
    jacobi = run_exocosim(ssp, tmp_path / "j.csv", 1e-3, 1.0, "jacobi")
    seidel = run_exocosim(ssp, tmp_path / "gs.csv", 1e-3, 1.0, "gauss-seidel")
    half = exo_matrix["exo-3dof-tracking", "exocosim", "fmi2"]
    for i in JOINTS:
        assert jacobi[f"joint{i}_drive.fault"][-1] == 1.0
        assert np.max(np.abs(jacobi[f"joint{i}_spring.torque"])) > 100.0
        for run in (seidel, half):
            assert not np.any(run[f"joint{i}_drive.fault"] > 0.5)
            assert np.max(np.abs(run[f"joint{i}_spring.torque"])) < 15.0


def teardown_module(module):
    out = TARGET_DIR / "interop.json"
    try:
        out.write_text(json.dumps({"|".join(k): v for k, v in RESULTS.items()}, indent=1))
    except OSError:
        pass
