"""The closed-loop exoskeleton systems (issue 8) run through exocosim, checked against the
physics the controllers are designed for.

- Position tracking through AnfisIK (no moving average, no admittance) of the shipped
  abduction and flexion paths: joint RMSE below 1° after a 0.5 s start-up.
- Viscous admittance (K = 0): a push leaves the joint displaced by the push impulse
  divided by β within 5 %, and the arm follows it within 5 %.
- Viscous-elastic admittance: after the release θ_dyn returns with the time constant of the
  slow root of J s² + β s + K (within 10 %).
- Drives disabled, friction off: arm + springs + rotors + what the gears and springs
  dissipate keep their energy to 1 % of the energy exchanged over 10 s.

Each run is 10 s at 1 ms of the generated `systems/exo-3dof-*.ssd` (about 20 FMU instances).
"""


import numpy as np
import pytest

from conftest import run_system

STEP = 1e-3
DEG = np.pi / 180


def run(system, tmp_path, stop=10.0, start_values=()):
    return run_system(system, tmp_path, stop, STEP, start_values)[1]


@pytest.mark.parametrize("path", ["abduction", "flexion"])
def test_position_tracking_through_anfis_ik_below_one_degree(tmp_path, path):
    d = run({"abduction": "exo-3dof-tracking", "flexion": "exo-3dof-tracking-flexion"}[path], tmp_path)
    t = d["time"]
    settled = t >= 0.5
    assert max(np.ptp(d[f"trajectory.q{k}"]) for k in (1, 2, 3)) > 40 * DEG, "the path moves"
    for k in (1, 2, 3):
        assert d[f"joint{k}.drive.fault"].max() == 0, f"joint {k}: drive fault"
        # against the path's own joint angles: the IK and the position loop together
        err = d[f"arm.q{k}"] - d[f"trajectory.q{k}"]
        rmse = np.sqrt(np.mean(err[settled] ** 2))
        assert rmse < 1.0 * DEG, f"{path}: joint {k} RMSE {rmse / DEG:.3f}°"


def push_window(d, k):
    p = d[f"patient.interaction_torque_{k}"]
    on = np.nonzero(np.abs(p) > 1e-9)[0]
    assert on.size, f"joint {k}: no push"
    return on[0], on[-1]


# The admittance experiments of the thesis (§3.4) push the arm at rest: the target pose is
# held (the Trajectory FMU holds its first sample until `start_time`), so the user-torque
# estimate sees only the patient (and the arm's own inertia).
HOLD = ["trajectory.start_time=100"]


def test_viscous_push_displacement_is_impulse_over_beta(tmp_path):
    d = run("exo-3dof-viscous", tmp_path, start_values=HOLD)
    t = d["time"]
    beta = 20.0  # the thesis's viscous preset, every joint
    for k in (1, 2, 3):
        i0, i1 = push_window(d, k)
        impulse = np.trapezoid(d[f"patient.interaction_torque_{k}"][i0:i1 + 1], t[i0:i1 + 1])
        # θ_dyn before the push and 0.5 s after its release (the viscous filter holds it)
        before = d[f"admittance.theta_dyn_{k}"][i0 - 1]
        j = min(i1 + int(0.5 / STEP), len(t) - 1)
        after = d[f"admittance.theta_dyn_{k}"][j]
        moved = after - before
        assert abs(moved - impulse / beta) < 0.05 * abs(impulse / beta), \
            f"joint {k}: θ_dyn moved {moved / DEG:.3f}°, impulse/β = {impulse / beta / DEG:.3f}°"
        # and the arm went with it, through the position loop and the spring
        arm = d[f"arm.q{k}"][j] - d[f"arm.q{k}"][i0 - 1]
        assert abs(arm - moved) < 0.05 * abs(moved), f"joint {k}: arm moved {arm / DEG:.3f}°"
        # other joints stay (within the coupling through the arm's dynamics)


def test_viscous_elastic_return_time_constant(tmp_path):
    d = run("exo-3dof-viscous-elastic", tmp_path, start_values=HOLD)
    t = d["time"]
    # preset: β = 15, 15, 10 N·m·s/rad; K = 10, 15, 16 N·m/rad; J = the FMU's default inertia
    beta, stiffness = [15.0, 15.0, 10.0], [10.0, 15.0, 16.0]
    inertia = 0.2  # the Admittance FMU's default `inertia_i` [kg·m²]
    for k in (1, 2, 3):
        b, kk = beta[k - 1], stiffness[k - 1]
        slow = (-b + np.sqrt(b * b - 4 * inertia * kk)) / (2 * inertia)
        tau = -1.0 / slow
        _, i1 = push_window(d, k)
        x = d[f"admittance.theta_dyn_{k}"]
        # fit ln|θ_dyn| from 0.1 s after the release over one time constant
        a, b_ = i1 + int(0.1 / STEP), i1 + int((0.1 + tau) / STEP)
        slope = np.polyfit(t[a:b_], np.log(np.abs(x[a:b_])), 1)[0]
        assert abs(-1.0 / slope - tau) < 0.10 * tau, \
            f"joint {k}: return time constant {-1 / slope:.3f} s, predicted {tau:.3f} s"


def cumulative(values, t):
    return np.concatenate([[0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * np.diff(t))])


def test_energy_is_conserved_with_the_drives_disabled_and_friction_off(tmp_path):
    """Drives disabled (no current), arm and motor friction off: the arm falls under gravity
    from its start pose and drags the springs, gears and rotors. Stored energy (arm kinetic,
    potential and stop energy; springs; rotors) plus what the gears' efficiency and the
    springs' damping dissipate must stay constant: the residual is what the Gauss–Seidel
    coupling at 1 ms loses or creates. Measured 0.005 J for 2.7 J exchanged over 10 s."""
    sv = ["trajectory.start_time=100"]
    for k in (1, 2, 3):
        sv += [f"joint{k}.drive.enable=false", f"arm.friction_{k}=0",
               f"joint{k}.motor.coulomb_friction_torque=0", f"joint{k}.motor.viscous_friction=0"]
    d = run("exo-3dof-tracking", tmp_path, start_values=sv)
    t = d["time"]
    stored = d["arm.kinetic_energy"] + d["arm.potential_energy"] + d["arm.stop_energy"]
    lost = d["arm.friction_loss"] + d["arm.stop_loss"]
    for k in (1, 2, 3):
        assert np.abs(d[f"joint{k}.motor.current"]).max() == 0.0, "the drive is disabled"
        stored = stored + d[f"joint{k}.spring.potential_energy"] + d[f"joint{k}.motor.kinetic_energy"]
        lost = lost + d[f"joint{k}.spring.dissipated_energy"] + d[f"joint{k}.motor.friction_loss"] \
            + cumulative(d[f"joint{k}.gear.power_loss"], t)
    exchanged = stored[0] - stored.min()
    assert exchanged > 1.0, f"the arm moves: {exchanged:.3f} J exchanged"
    residual = stored + lost - (stored[0] + lost[0])
    assert np.abs(residual).max() < 0.01 * exchanged, \
        f"energy residual {np.abs(residual).max():.4f} J of {exchanged:.3f} J exchanged"
