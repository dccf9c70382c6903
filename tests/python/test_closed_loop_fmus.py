"""The closed-loop FMUs (Drive, ArmDynamics, Admittance, Trajectory, InteractionTorque) in
fmpy, an independent FMI host: `fmpy validate` finds no problems, and each FMU simulated alone
in FMI 2.0 and 3.0 gives the physics it documents."""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import VERSIONS, fmu_path

MODELS = ["Drive", "ArmDynamics", "Admittance", "Trajectory", "InteractionTorque"]


def inputs(**columns):
    """A constant-input signal table for fmpy."""
    names = ["time"] + list(columns)
    dtype = [(n, np.float64) for n in names]
    rows = [(0.0, *columns.values()), (100.0, *columns.values())]
    return np.array(rows, dtype=dtype)


def sim(version, model, stop, **kw):
    return simulate_fmu(str(fmu_path(version, model)), fmi_type="CoSimulation",
                        step_size=1e-3, output_interval=1e-3, stop_time=stop, **kw)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validate_finds_no_problems(version, model):
    problems = validate_fmu(str(fmu_path(version, model)))
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("version", VERSIONS)
def test_drive_saturates_against_a_blocked_motor_and_latches_its_fault(version):
    # Motor held at the joint angle 0 (inside spherical_1's -64..46 deg), target 1 deg above:
    # the loop pushes up to the current limit; 10 deg above, beyond the 5 deg window, it faults.
    near = sim(version, "Drive", 1.0, input=inputs(target_position=math.radians(1.0)),
               output=["current_command", "following_error", "fault", "position_actual_increments"])
    assert near["current_command"][-1] == pytest.approx(8.0)
    assert not near["fault"].any()
    assert near["following_error"][-1] == pytest.approx(math.radians(1.0), abs=1e-5)
    # Increments count from the lower stop (-64 deg): the motor at joint angle 0 is 64 deg up.
    assert near["position_actual_increments"][-1] == round(64 / 360 * 819200)
    far = sim(version, "Drive", 0.1, input=inputs(target_position=math.radians(10.0)),
              output=["current_command", "fault"])
    assert far["fault"][-1] and far["current_command"][-1] == 0.0


@pytest.mark.parametrize("version", VERSIONS)
def test_arm_free_swing_conserves_its_energy_balance(version):
    out = ["q1", "q2", "q3", "kinetic_energy", "potential_energy", "energy_balance", "friction_loss"]
    r = sim(version, "ArmDynamics", 2.0, output=out,
            start_values={"stop_stiffness": 0.0, "stop_damping": 0.0})
    assert max(np.ptp(r[n]) for n in ["q1", "q2", "q3"]) > 0.1, "the arm did not swing"
    swing = r["kinetic_energy"].max()
    assert swing > 0.5
    assert np.abs(r["energy_balance"] - r["energy_balance"][0]).max() < 1e-7 * swing
    assert r["friction_loss"][-1] > 0.0


def test_arm_fmi2_and_fmi3_give_the_same_trajectory():
    a = sim("fmi2", "ArmDynamics", 0.5, output=["q1", "q2", "q3"])
    b = sim("fmi3", "ArmDynamics", 0.5, output=["q1", "q2", "q3"])
    for n in ["q1", "q2", "q3"]:
        assert np.array_equal(a[n], b[n])


@pytest.mark.parametrize("version", VERSIONS)
def test_admittance_integrates_a_constant_push_as_the_filter_predicts(version):
    # Viscous (beta = 20) with J = 0.2: a constant user torque tau from rest gives
    # theta = tau/beta * (t - J/beta * (1 - exp(-beta t / J))).
    k_spring, delta = 988.0, -0.005
    tau = -k_spring * delta
    r = sim(version, "Admittance", 1.0, start_values={"preset": 1},
            input=inputs(sensed_deflection_1=delta),
            output=["theta_dyn_1", "theta_ctrl_1", "user_torque_1", "theta_ctrl_increments_1"])
    t = r["time"][-1]
    beta, j = 20.0, 0.2
    expected = tau / beta * (t - j / beta * (1 - math.exp(-beta * t / j)))
    assert r["user_torque_1"][-1] == pytest.approx(tau, rel=1e-12)
    assert r["theta_dyn_1"][-1] == pytest.approx(expected, rel=1e-9)
    assert r["theta_ctrl_1"][-1] == pytest.approx(expected, rel=1e-9)  # theta_ik = 0
    lower = math.radians(-64.0)
    assert r["theta_ctrl_increments_1"][-1] == round((expected - lower) * 819200 / (2 * math.pi))


@pytest.mark.parametrize("version", VERSIONS)
def test_admittance_clamps_theta_dyn_at_20_degrees(version):
    r = sim(version, "Admittance", 5.0, start_values={"preset": 1},
            input=inputs(sensed_deflection_1=-0.05, sensed_deflection_2=0.05,
                         theta_ik_2=math.radians(90.0)),
            output=["theta_dyn_1", "theta_dyn_2", "clamped_1"])
    lim = math.radians(20.0)
    assert r["theta_dyn_1"][-1] == pytest.approx(lim, abs=1e-12)
    assert r["theta_dyn_2"][-1] == pytest.approx(-lim, abs=1e-12)
    assert r["clamped_1"][-1]
    assert np.abs(r["theta_dyn_1"]).max() <= lim + 1e-12


@pytest.mark.parametrize("version", VERSIONS)
def test_trajectory_plays_the_abduction_path_and_holds_at_the_end(version):
    r = sim(version, "Trajectory", 12.0, output=["q1", "q2", "q3", "x", "finished"])
    t = r["time"]
    at = lambda s: int(np.argmin(np.abs(t - s)))  # noqa: E731
    assert math.degrees(r["q1"][0]) == pytest.approx(-20.0, abs=1e-9)
    assert math.degrees(r["q1"][at(5.0)]) == pytest.approx(20.0, abs=1e-6)
    assert math.degrees(r["q2"][at(5.0)]) == pytest.approx(130.0, abs=1e-6)
    assert math.degrees(r["q1"][-1]) == pytest.approx(-20.0, abs=1e-9)
    assert not r["finished"][at(9.0)] and r["finished"][-1]
    assert np.ptp(r["x"]) > 0.1


@pytest.mark.parametrize("version", VERSIONS)
def test_interaction_torque_impulse_matches_its_integral(version):
    r = sim(version, "InteractionTorque", 10.0,
            output=["interaction_torque_1", "interaction_torque_2", "interaction_torque_3", "impulse_1"])
    for n in ["interaction_torque_1", "interaction_torque_2", "interaction_torque_3"]:
        # Trapezoid rule on the 1 ms samples.
        assert np.trapezoid(r[n], r["time"]) == pytest.approx(r["impulse_1"][-1], rel=1e-5)
        assert r[n].max() == pytest.approx(5.0)
