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

The Gateway runs one SYNC exchange at the end of initialization, so its outputs at t = 0 are
the twin's first encoder readings (checked against the AksIM-2 frames on the wire, decoded
here with python-can) rather than zeros: the comparisons start at t = 0, and in the
viscous-elastic HIL run the admittance's first step sees the same user torque as in the
simulated system (before the fix it saw q = 0, Δθ = 0: 0.49 / -0.12 / 0.00 N.m instead of
-5.39 / 3.42 / 3.82 N.m).
"""

import csv
import math
import re
import subprocess
import threading
import time

import can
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
TORQUE_SKIP_S = 0.2
# The viscous-elastic comparison runs up to the simulated system's first push.
FIRST_PUSH_S = 1.5
# Measured: max |theta_dyn| 0.29 / 0.19 / 0.27 deg before the first push (the simulated
# system's own: 0.31 / 0.54 / 0.67 deg); the t = 0 user torque equal to the simulation's
# within 0.01 N.m.
THETA_DYN_MAX_DEG = 0.6
USER_TORQUE_T0_NM = 0.1


def _abduction_start():
    """q1..q3 of the abduction path's first row [rad] (the systems' initial angles)."""
    with open(ROOT / "fmus" / "trajectory" / "resources" / "abduction.csv") as f:
        row = next(csv.DictReader(f))
    return [float(row[f"q{k}"]) for k in (1, 2, 3)]


def _position_kp(system="exo-3dof-tracking.ssd"):
    """The Drive `position_kp` a simulated system binds (the twin must match)."""
    text = (SYSTEMS / system).read_text()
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


def _start_twin(port, position_kp):
    if not TWIN.exists():
        pytest.fail(f"{TWIN} is missing: cargo build --release -p hw-gateway")
    drive, enc = f"udp:{GROUP}:{port}", f"udp:{GROUP}:{port + 1}"
    q0 = ",".join(repr(q) for q in _abduction_start())
    proc = subprocess.Popen([str(TWIN), "--bus", drive, "--encoder-bus", enc, "--initial-q", q0,
                             "--position-kp", position_kp, "--duration", "60"],
                            stderr=subprocess.PIPE)
    time.sleep(0.3)
    assert proc.poll() is None, proc.stderr.read().decode()
    return proc, drive, enc


@pytest.fixture
def hil_twin():
    """exocosim-twin on a UDP port pair of this test's own (parallel runs do not collide)."""
    proc, drive, enc = _start_twin(43513, _position_kp())
    yield drive, enc
    proc.terminate()
    proc.wait(timeout=5)


@pytest.fixture
def hil_twin_admittance():
    """The twin with the admittance systems' drive gain, on its own ports."""
    proc, drive, enc = _start_twin(43523, _position_kp("exo-3dof-viscous-elastic.ssd"))
    yield drive, enc, 43524
    proc.terminate()
    proc.wait(timeout=5)


class FirstEncoderFrames:
    """The first AksIM-2 frame of each CAN id on the encoder bus, read by python-can."""

    def __init__(self, port):
        self.bus = can.Bus(interface="udp_multicast", channel=GROUP, port=port)
        self.first = {}
        self.stop = False
        self.t = threading.Thread(target=self.run, daemon=True)
        self.t.start()

    def run(self):
        while not self.stop:
            m = self.bus.recv(0.05)
            if m is not None and m.arbitration_id not in self.first:
                self.first[m.arbitration_id] = bytes(m.data)

    def close(self):
        self.stop = True
        self.t.join()
        self.bus.shutdown()

    def angle(self, can_id, direction):
        """The default layout (hw-gateway/encoders.toml): bytes 0..2 the 20-bit position,
        little endian; link side specular (direction -1); wrapped to [-pi, pi)."""
        data = self.first[can_id]
        ticks = (data[0] | data[1] << 8 | data[2] << 16) & ((1 << 20) - 1)
        a = direction * ticks * 2 * math.pi / (1 << 20)
        return (a + math.pi) % (2 * math.pi) - math.pi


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
        # From t = 0: the Gateway's initial outputs are measured (before its initial SYNC
        # exchange they were 0, 20 / 40 deg off on joints 1 / 2).
        pairs = [(float(h["time"]), float(h[f"gateway.link_angle_{k}"]), float(s[f"arm.q{k}"]))
                 for h, s in zip(hil, sim)]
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


def test_hil_viscous_elastic_starts_from_measured_outputs(hil_twin_admittance, tmp_path):
    """The Gateway's outputs at t = 0 are the twin's first encoder readings, so the
    admittance's first step sees the real user torque and theta_dyn stays ~0 up to where the
    simulated system's patient first pushes (the HIL system has no patient model)."""
    drive, enc, enc_port = hil_twin_admittance
    frames = FirstEncoderFrames(enc_port)
    try:
        _run([str(SYSTEMS / "exo-3dof-hil-viscous-elastic.ssd"), "--real-time", "--stop-time",
              str(FIRST_PUSH_S), "-o", "hil.csv",
              "--start-value", f"gateway.drive_transport={drive}",
              "--start-value", f"gateway.encoder_transport={enc}"], tmp_path)
    finally:
        frames.close()
    _run([str(SYSTEMS / "exo-3dof-viscous-elastic.ssd"), "--stop-time", str(FIRST_PUSH_S),
          "-o", "sim.csv"], tmp_path)
    hil, sim = _rows(tmp_path / "hil.csv"), _rows(tmp_path / "sim.csv")
    assert len(hil) == len(sim) == round(FIRST_PUSH_S / 1e-3) + 1
    assert hil[-1]["gateway.fault"] in ("0", "false", "False"), hil[-1]["gateway.fault_code"]
    h0, s0 = hil[0], sim[0]
    assert float(h0["time"]) == 0.0
    for k, q0 in zip((1, 2, 3), _abduction_start()):
        gear = frames.angle(0x110 + 2 * (k - 1), 1)
        link = frames.angle(0x111 + 2 * (k - 1), -1)
        # Exactly the first frames on the wire (CSV values are printed round-trip exact).
        assert float(h0[f"gateway.gear_angle_{k}"]) == pytest.approx(gear, abs=1e-12), k
        assert float(h0[f"gateway.link_angle_{k}"]) == pytest.approx(link, abs=1e-12), k
        assert float(h0[f"gateway.delta_{k}"]) == pytest.approx(gear - link, abs=1e-12), k
        # The start pose, springs relaxed (one 1 ms SYNC period of sag: < 3e-5 rad).
        assert abs(link - q0) < 1e-4 and abs(gear - link) < 1e-4, (k, gear, link, q0)
        ut_hil, ut_sim = (float(r[f"admittance.user_torque_{k}"]) for r in (h0, s0))
        theta_dyn = max(abs(float(r[f"admittance.theta_dyn_{k}"])) for r in hil)
        err = max(abs(float(h[f"gateway.link_angle_{k}"]) - float(s[f"arm.q{k}"]))
                  for h, s in zip(hil, sim))
        print(f"joint {k}: t = 0 link {math.degrees(link):.4f} deg (start "
              f"{math.degrees(q0):.4f}), user torque {ut_hil:.3f} N.m (sim {ut_sim:.3f}); "
              f"max |theta_dyn| {math.degrees(theta_dyn):.3f} deg; |HIL - sim| max "
              f"{math.degrees(err):.3f} deg")
        assert abs(ut_hil - ut_sim) < USER_TORQUE_T0_NM, (k, ut_hil, ut_sim)
        assert math.degrees(theta_dyn) < THETA_DYN_MAX_DEG, k
