"""The 3-dof hardware-in-the-loop system against the bench twin, compared with its simulated
counterpart (issue 9, "Bench twin" and the last test bullet).

`systems/exo-3dof-hil-tracking.ssd` is `systems/exo-3dof-tracking.ssd` with the three
`joint<i>` plants and the ArmDynamics replaced by one Gateway component. Here the Gateway
drives `exocosim-twin` over the UDP multicast CAN buses in real time (`--real-time`), and the
twin simulates the EPOS4 drives, drivetrains, AksIM-2 encoders and the same 3-dof arm
(`arm-dynamics` with the ArmDynamics FMU's defaults: gravity, 3 kg tip load, friction,
stops) as the simulated system. Both runs follow the abduction path through AnfisIK for 5 s
(the path's fast part: joint 2 sweeps 40 -> 130 deg, joint 3 0 -> 90 deg).

Tolerances, from measurement on the shared 2-core VM (max |HIL - sim| 0.05 / 0.70 / 0.74
deg on joints 1 / 2 / 3, RMS 0.03 / 0.41 / 0.44 deg; sensed torque max difference 0.25 /
0.55 / 0.58 N.m; the same to 0.001 deg in runs with 138 and 776 real-time deadline misses):
the physics is the same, but the HIL loop is not the same co-simulation. The Gateway's
targets go through its rate limiter and the CANopen cycle (RPDO applied at the SYNC,
position actual and encoder angles one cycle old when the master sees them), the encoders
quantize to 18/20 bits, and on a loaded host the master and the twin are descheduled for
milliseconds, so some cycles' outputs are stale. The difference grows with joint speed
(largest at 2.5 s, where joints 2 and 3 move at ~50 deg/s: 0.7 deg is ~14 ms of motion).
Allowed: max 1.5 deg (2x the measured, room for a stale sample at 50 deg/s after a 10 ms
stall), RMS 0.6 deg (1.4x; the RMS barely moves with stalls), and 1.0 N.m on the sensed
torque after the first 0.2 s. A twin without the arm (`--no-arm`) gives max 0.66 / 0.91 /
1.13 deg, RMS 0.26 / 0.58 / 0.73 deg and torque differences of 7.9 / 5.7 / 7.1 N.m (no
gravity load on the springs): it fails the RMS and the torque checks.
"""

import csv
import math
import re
import subprocess
import time

import pytest

from conftest import EXOCOSIM_BIN, ROOT, TARGET_DIR

TWIN = TARGET_DIR / "release" / "exocosim-twin"
GROUP = "239.74.163.2"
SYSTEMS = ROOT / "systems"
STOP_TIME = 5.0
# Per-joint tolerances [deg] and on the sensed torque [N.m] (see the module docstring).
MAX_ANGLE_DEG = 1.5
RMS_ANGLE_DEG = 0.6
MAX_TORQUE_NM = 1.0
# The first cycles: the Gateway's outputs are those of the boot (no encoder frame yet).
SKIP_S = 0.002
TORQUE_SKIP_S = 0.2


def _abduction_start():
    """q1..q3 of the abduction path's first row [rad] (the systems' initial angles)."""
    with open(ROOT / "fmus" / "trajectory" / "resources" / "abduction.csv") as f:
        row = next(csv.DictReader(f))
    return [float(row[f"q{k}"]) for k in (1, 2, 3)]


def _tracking_position_kp():
    """The Drive `position_kp` the simulated tracking system binds (the twin must match)."""
    text = (SYSTEMS / "exo-3dof-tracking.ssd").read_text()
    values = set(re.findall(r'<ssv:Parameter name="position_kp"><ssv:Real value="([^"]+)"/>', text))
    assert len(values) == 1, values
    return values.pop()


def _run(args, cwd):
    r = subprocess.run([str(EXOCOSIM_BIN), "run", *args], cwd=cwd, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout + r.stderr


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.fixture
def hil_twin():
    """exocosim-twin on a UDP port pair of this test's own (parallel runs do not collide)."""
    if not TWIN.exists():
        pytest.fail(f"{TWIN} is missing: cargo build --release -p hw-gateway")
    port = 43513
    drive, enc = f"udp:{GROUP}:{port}", f"udp:{GROUP}:{port + 1}"
    q0 = ",".join(repr(q) for q in _abduction_start())
    proc = subprocess.Popen([str(TWIN), "--bus", drive, "--encoder-bus", enc, "--initial-q", q0,
                             "--position-kp", _tracking_position_kp(), "--duration", "60"],
                            stderr=subprocess.PIPE)
    time.sleep(0.3)
    assert proc.poll() is None, proc.stderr.read().decode()
    yield drive, enc
    proc.terminate()
    proc.wait(timeout=5)


def test_hil_tracking_against_the_twin_agrees_with_the_simulated_system(hil_twin, tmp_path):
    drive, enc = hil_twin
    log = _run([str(SYSTEMS / "exo-3dof-hil-tracking.ssd"), "--real-time", "--stop-time",
                str(STOP_TIME), "-o", "hil.csv",
                "--start-value", f"gateway.drive_transport={drive}",
                "--start-value", f"gateway.encoder_transport={enc}"], tmp_path)
    lateness = [line for line in log.splitlines() if "lateness" in line]
    assert lateness, log
    print(lateness[0].strip())
    _run([str(SYSTEMS / "exo-3dof-tracking.ssd"), "--stop-time", str(STOP_TIME), "-o", "sim.csv"],
         tmp_path)
    hil, sim = _rows(tmp_path / "hil.csv"), _rows(tmp_path / "sim.csv")
    assert len(hil) == len(sim) == round(STOP_TIME / 1e-3) + 1
    last = hil[-1]
    assert last["gateway.fault"] in ("0", "false", "False"), last["gateway.fault_code"]
    print(f"gateway: {last['gateway.missed_deadlines']} cycles with frames missing by the deadline")
    for k in (1, 2, 3):
        assert last[f"gateway.drive_state_{k}"] == "4"  # Operation Enabled to the end
        pairs = [(float(h["time"]), float(h[f"gateway.link_angle_{k}"]), float(s[f"arm.q{k}"]))
                 for h, s in zip(hil, sim) if float(h["time"]) >= SKIP_S]
        err = [abs(a - b) for _, a, b in pairs]
        worst = max(range(len(err)), key=err.__getitem__)
        rms = math.sqrt(sum(e * e for e in err) / len(err))
        sweep = max(b for _, _, b in pairs) - min(b for _, _, b in pairs)
        torque = [abs(float(h[f"gateway.sensed_torque_{k}"]) - float(s[f"joint{k}.spring.sensed_torque"]))
                  for h, s in zip(hil, sim) if float(h["time"]) >= TORQUE_SKIP_S]
        print(f"joint {k}: sweep {math.degrees(sweep):.1f} deg, |HIL - sim| max "
              f"{math.degrees(err[worst]):.3f} deg at {pairs[worst][0]:.3f} s, RMS "
              f"{math.degrees(rms):.3f} deg; sensed torque max diff {max(torque):.3f} N.m")
        assert math.degrees(err[worst]) < MAX_ANGLE_DEG, (k, pairs[worst])
        assert math.degrees(rms) < RMS_ANGLE_DEG, k
        assert max(torque) < MAX_TORQUE_NM, k
