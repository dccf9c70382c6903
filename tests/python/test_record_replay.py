"""Record and replay (thesis §4.4) through exocosim.

1. Record: `systems/exo-3dof-transparency.ssd` holds the abduction start pose under the
   viscous admittance with K = 0, β = 5 N·m·s/rad and J = 1 kg·m²; the patient pushes each
   joint in turn (1 N·m for 1 s). The drives never fault, and each joint moves by what the
   viscous admittance predicts: the user-torque estimate K_s·Δθ − g(q) sees the patient's
   torque minus the arm's viscous joint friction b·q̇ (ArmDynamics' default b = 0.5
   N·m·s/rad) and its inertial torque (zero net over a push from rest to rest), so
   Δq = impulse / (β + b), 9 % below impulse/β; asserted to 3 %.
2. Convert: the run's `time, arm.q1..q3` (the link-side joint angles) become the Trajectory
   FMU's path CSV `time,q1,q2,q3` [s, rad] (`to_trajectory_csv`; the Rust twin is
   `sea_analysis::ssd::exoskeleton::replay::recording_to_path_csv`).
3. Replay: `systems/exo-3dof-replay.ssd` plays that file (`trajectory.path_file`) as θ_ik
   through the viscous-elastic admittance. The arm follows the recording (joint RMSE below
   1°), and a push on joint 2 at 9 s (after the recording ends) deflects the arm as the
   admittance J s² + (β + b) s + K predicts, and the arm returns.

Also: the transparency run with the Admittance's default J = 0.2 kg·m² and β = 2 (the
first attempt) is unstable at the 10 Hz spring–arm resonance and latches the drives'
following-error fault; the fault stays latched to the end of the run.
"""

import csv
import subprocess

import numpy as np
import pytest

from conftest import EXOCOSIM_BIN, FMU_DIR, ROOT, run_system

STEP = 1e-3
DEG = np.pi / 180
# Transparency admittance (sea_analysis::ssd::exoskeleton::replay) and the arm's friction.
BETA_TRANSPARENCY = 5.0
ARM_FRICTION = 0.5  # ArmDynamics' default friction_i [N·m·s/rad]
# Viscous-elastic preset, joint 2, and the Admittance FMU's default inertia.
BETA_2, K_2, J_DEFAULT = 15.0, 15.0, 0.2


def run(system, tmp_path, stop, start_values=(), name=None):
    return run_system(system, tmp_path, stop, STEP, start_values, name)


def to_trajectory_csv(run_csv, path_csv):
    """An exocosim run's CSV → the Trajectory FMU's joint path: a `time` column [s] and
    columns named after its outputs q1..q3 [rad], here the arm's link-side angles."""
    with open(run_csv, newline="") as f, open(path_csv, "w", newline="") as g:
        rd = csv.DictReader(f)
        w = csv.writer(g)
        w.writerow(["time", "q1", "q2", "q3"])
        for row in rd:
            w.writerow([row["time"], row["arm.q1"], row["arm.q2"], row["arm.q3"]])


def push_window(d, k):
    on = np.nonzero(np.abs(d[f"patient.interaction_torque_{k}"]) > 1e-9)[0]
    assert on.size, f"joint {k}: no push"
    return on[0], on[-1]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("record")
    out, d = run("exo-3dof-transparency", tmp, stop=8.0)
    path = tmp / "recorded_path.csv"
    to_trajectory_csv(out, path)
    return d, path


@pytest.fixture(scope="module")
def replayed(recorded, tmp_path_factory):
    _, path = recorded
    tmp = tmp_path_factory.mktemp("replay")
    _, d = run("exo-3dof-replay", tmp, stop=13.0, start_values=[f"trajectory.path_file={path}"])
    return d


def test_transparency_run_never_faults_and_moves_by_impulse_over_damping(recorded):
    d, _ = recorded
    t = d["time"]
    for k in (1, 2, 3):
        assert d[f"joint{k}.drive.fault"].max() == 0, f"joint {k}: drive fault"
        i0, i1 = push_window(d, k)
        impulse = np.trapezoid(d[f"patient.interaction_torque_{k}"][i0:i1 + 1], t[i0:i1 + 1])
        assert impulse == pytest.approx(0.8, rel=1e-3)
        predicted = impulse / (BETA_TRANSPARENCY + ARM_FRICTION)
        # from just before the push to 1 s after its release (5 time constants J/β)
        j = min(i1 + int(1.0 / STEP), len(t) - 1)
        moved = d[f"arm.q{k}"][j] - d[f"arm.q{k}"][i0 - 1]
        assert abs(moved - predicted) < 0.03 * predicted, \
            f"joint {k}: arm moved {moved / DEG:.3f}°, impulse/(β+b) = {predicted / DEG:.3f}°"
        # still at rest there: the viscous admittance holds where the patient left it
        assert abs(d[f"arm.qd{k}"][j]) < 0.01, f"joint {k}: still moving {d[f'arm.qd{k}'][j]:.4f} rad/s"
    # the path the patient drove is in the recording: every joint moved ~8°
    for k in (1, 2, 3):
        assert np.ptp(d[f"arm.q{k}"]) > 7 * DEG


def test_default_inertia_with_low_damping_is_unstable_and_the_fault_latches(tmp_path):
    """Why the transparency run raises J: with J = 0.2 kg·m² and β = 2 the loop
    admittance → drive → spring → arm → Δθ rings up at the spring–arm resonance before the
    patient even pushes (the first push starts at 1 s), and the fault stays latched."""
    sv = [f"admittance.{p}_{k}={v}" for k in (1, 2, 3) for p, v in (("inertia", 0.2), ("damping", 2.0))]
    _, d = run("exo-3dof-transparency", tmp_path, stop=3.0, start_values=sv, name="unstable")
    t = d["time"]
    for k in (1, 2, 3):
        fault = d[f"joint{k}.drive.fault"]
        first = np.nonzero(fault > 0)[0]
        assert first.size, f"joint {k}: expected the following-error fault"
        assert t[first[0]] < 1.0, f"joint {k}: fault at {t[first[0]]:.3f} s, after the first push"
        assert fault[first[0]:].min() == 1, f"joint {k}: the fault did not stay latched"


def test_replay_follows_the_recording(recorded, replayed):
    rec, _ = recorded
    d = replayed
    t = d["time"]
    # the whole recording, before the replay's push at 9 s
    window = t < 8.9
    for k in (1, 2, 3):
        assert d[f"joint{k}.drive.fault"].max() == 0, f"joint {k}: drive fault"
        target = np.interp(t, rec["time"], rec[f"arm.q{k}"])
        # the Trajectory plays the file: its output is the recording
        played = d[f"trajectory.q{k}"][window] - target[window]
        assert np.abs(played).max() < 1e-9, f"joint {k}: Trajectory plays {np.abs(played).max()} rad off"
        err = d[f"arm.q{k}"][window] - target[window]
        rmse = np.sqrt(np.mean(err ** 2))
        assert rmse < 1.0 * DEG, f"joint {k}: replay RMSE {rmse / DEG:.3f}°"
        assert np.abs(err).max() < 2.0 * DEG, f"joint {k}: largest replay error {np.abs(err).max() / DEG:.3f}°"


def test_a_push_during_replay_deflects_the_arm_and_it_returns(replayed):
    d = replayed
    t = d["time"]
    i0, i1 = push_window(d, 2)
    for k in (1, 3):
        assert np.abs(d[f"patient.interaction_torque_{k}"]).max() == 0
    # the admittance's prediction for θ_dyn: J x'' + (β + b) x' + K x = τ_patient
    tau = d["patient.interaction_torque_2"]
    x = v = 0.0
    model = np.empty_like(t)
    h = STEP / 10
    for i in range(len(t)):
        for _ in range(10):
            a = (tau[i] - (BETA_2 + ARM_FRICTION) * v - K_2 * x) / J_DEFAULT
            v += a * h
            x += v * h
        model[i] = x
    peak_model = model.max()
    theta_dyn = d["admittance.theta_dyn_2"]
    rise = theta_dyn[i0:i1 + 1].max() - theta_dyn[i0 - 1]
    assert abs(rise - peak_model) < 0.10 * peak_model, \
        f"θ_dyn rose {rise / DEG:.3f}°, admittance predicts {peak_model / DEG:.3f}°"
    q = d["arm.q2"]
    rest = q[i0 - 500:i0].mean()
    deflection = q[i0:i1 + 1].max() - rest
    assert deflection > 0.8 * peak_model, f"arm deflected {deflection / DEG:.3f}° only"
    # it returns: within 1° of where it was 2 s after the release, and keeps closing in
    back = i1 + int(2.0 / STEP)
    assert abs(q[back] - rest) < 1.0 * DEG, f"2 s after release still {(q[back] - rest) / DEG:.3f}° off"
    assert abs(q[-1] - rest) < abs(q[back] - rest) + 0.05 * DEG
    # the other joints hold their replayed pose
    for k in (1, 3):
        qk = d[f"arm.q{k}"]
        dev = np.abs(qk[i0:] - qk[i0 - 500:i0].mean()).max()
        assert dev < 0.5 * DEG, f"joint {k} moved {dev / DEG:.3f}° under the push on joint 2"


def test_replay_without_a_recording_names_the_missing_path_file(tmp_path):
    ssd = tmp_path / "replay.ssd"
    text = (ROOT / "systems" / "exo-3dof-replay.ssd").read_text()
    ssd.write_text(text.replace("../target/fmus/fmi3", str(FMU_DIR / "fmi3")))
    r = subprocess.run([str(EXOCOSIM_BIN), "run", str(ssd), "--step-size", str(STEP), "--stop-time", "0.1",
                        "-o", str(tmp_path / "x.csv")], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    assert "path_file is empty" in r.stderr, r.stderr[-2000:]
