"""The packaged AnfisIK FMU with its defaults, through fmpy's `simulate_fmu`, on random smooth
joint paths over the whole joint ranges, checked against forward kinematics computed here
independently of the Rust code: pinocchio for the 3-dof chain (built from the DH table of thesis
Table 2.13 and the base/tool transforms of §2.7.1), the closed form of §2.6.1 for the 2-dof
chains.

Targets (issue 10 §3): Cartesian error <= 0.01 mm RMSE per axis and <= 0.1 mm max, no output
step above twice the path's own largest step, `reachable` everywhere on the path; an unreachable
pose gives finite joint angles inside the limits with `reachable` false; the thesis-style setting
(pure ANFIS + 900-sample moving average, the old default) is shown to be far off on the same
path.
"""

import math

import numpy as np
import pinocchio as pin  # PyPI `pin`, pinned in tests/requirements.txt: a missing one fails
import pytest
from fmpy import simulate_fmu

from conftest import VERSIONS, fmu_path

H = 1e-3
DEG = math.pi / 180.0

# Joint limits [rad] (Tables 2.10, 2.12, 2.14) and the FMU's `chain` items.
CHAINS = {
    "spherical": dict(item=3, limits=[(-64.0, 46.0), (3.0, 173.0), (-50.0, 130.0)]),
    "case_study": dict(item=1, limits=[(85.0, 210.0), (-5.0, 185.0)],
                       a2=0.326, d1=0.21074, d2=0.10624),
    "test_bench": dict(item=2, limits=[(-15.0, 15.0), (-30.0, 5.0)],
                       a2=0.270, d1=0.21074, d2=0.04864),
}


def random_smooth_path(limits_deg, seconds, seed):
    """Per joint q = lower + span (1 - cos u(t))/2 with a random, never-reversing phase u:
    every joint sweeps its whole range and lingers near both stops (the 3-dof chain's
    near-singular band sits next to the theta2 stops)."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(seconds / H)) + 1) * H
    cols = []
    for lo, hi in limits_deg:
        u = rng.uniform(0, 2 * np.pi) + 2 * np.pi * rng.uniform(0.05, 0.2) * t
        for _ in range(3):
            u += rng.uniform(0.2, 1.0) * np.sin(2 * np.pi * rng.uniform(0.02, 0.1) * t
                                                + rng.uniform(0, 2 * np.pi))
        lo, hi = lo * DEG, hi * DEG
        cols.append(lo + (hi - lo) * 0.5 * (1 - np.cos(u)))
    return t, np.stack(cols, axis=1)


def _se3(rot=None, axis=None, angle=0.0, trans=(0.0, 0.0, 0.0)):
    r = np.eye(3)
    if axis is not None:
        c, s = math.cos(angle), math.sin(angle)
        if axis == "x":
            r = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        else:
            r = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return pin.SE3(r, np.array(trans, dtype=float))


def three_dof_model():
    """Modified DH rows (a_{i-1}, alpha_{i-1}, d_i): each joint frame is Rx(alpha) Tx(a) Tz(d)
    from the previous one, then the revolute joint about its z; base Ty(-950.186 mm)
    Rz(20 deg) Rx(90 deg); fixed link 4 Rx(-90 deg) Tz(229.93 mm); tool Ty(-107.8 mm)."""
    model = pin.Model()
    placement = (_se3(trans=(0, -0.950186, 0)) * _se3(axis="z", angle=20 * DEG)
                 * _se3(axis="x", angle=90 * DEG))
    parent = 0
    for i, (a, alpha, d) in enumerate([(0.0, 0.0, -0.72102), (0.0, -120.0, 0.0),
                                       (0.0, -60.0, 0.0)]):
        m = placement * _se3(axis="x", angle=alpha * DEG) * _se3(trans=(a, 0, 0)) \
            * _se3(trans=(0, 0, d))
        parent = model.addJoint(parent, pin.JointModelRZ(), m, f"q{i + 1}")
        placement = pin.SE3.Identity()
    tool = _se3(axis="x", angle=-90 * DEG) * _se3(trans=(0, 0, 0.22993)) \
        * _se3(trans=(0, -0.1078, 0))
    frame = model.addFrame(pin.Frame("tool", parent, tool, pin.FrameType.OP_FRAME))
    return model, frame


class Fk:
    def __init__(self, chain):
        self.chain = chain
        if chain == "spherical":
            self.model, self.frame = three_dof_model()
            self.data = self.model.createData()

    def __call__(self, q):
        """Position and rotation matrix of the end effector in the base frame."""
        if self.chain == "spherical":
            pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
            m = self.data.oMf[self.frame]
            return m.translation.copy(), m.rotation.copy()
        c = CHAINS[self.chain]
        s1, c1, s2, c2 = math.sin(q[0]), math.cos(q[0]), math.sin(q[1]), math.cos(q[1])
        p = np.array([c["a2"] * c2 * c1 - c["d2"] * s1,
                      c["a2"] * c2 * s1 + c["d2"] * c1,
                      c["a2"] * s2 + c["d1"]])
        # Only the y axis (-s1, c1, 0) is an input; the rest completes a rotation.
        y = np.array([-s1, c1, 0.0])
        z = np.array([c1 * s2, s1 * s2, -c2])
        return p, np.stack([np.cross(y, z), y, z], axis=1)


def pose_inputs(fk, t, path):
    names = ["x", "y", "z", "roll", "pitch", "yaw", "r12", "r22", "r32"]
    rows = []
    for q in path:
        p, r = fk(q)
        roll = math.atan2(r[1, 0], r[0, 0])
        pitch = math.atan2(-r[2, 0], math.hypot(r[2, 1], r[2, 2]))
        yaw = math.atan2(r[2, 1], r[2, 2])
        rows.append((*p, roll, pitch, yaw, r[0, 1], r[1, 1], r[2, 1]))
    signals = np.zeros(len(t), dtype=[("time", float)] + [(n, float) for n in names])
    signals["time"] = t
    for i, n in enumerate(names):
        signals[n] = [row[i] for row in rows]
    return signals


def run(version, chain, signals, start_values):
    dof = len(CHAINS[chain]["limits"])
    outputs = [f"q{j + 1}" for j in range(dof)] + ["reachable", "position_residual",
                                                   "axis_residual"]
    result = simulate_fmu(str(fmu_path(version, "AnfisIK")), fmi_type="CoSimulation",
                          step_size=H, output_interval=H, stop_time=signals["time"][-1],
                          input=signals, output=outputs,
                          start_values={"chain": CHAINS[chain]["item"], **start_values})
    assert len(result) == len(signals)
    q = np.stack([result[f"q{j + 1}"] for j in range(dof)], axis=1)
    return q, result


def errors(fk, path, q):
    """fmpy records after each step with the inputs of that step still applied: output row
    k (k >= 1) answers input row k - 1, row 0 answers row 0."""
    answered = np.concatenate([path[:1], path[:-1]])
    d = np.array([fk(a)[0] - fk(b)[0] for a, b in zip(q, answered)])
    rmse = np.sqrt(np.mean(d ** 2, axis=0))
    worst = np.max(np.linalg.norm(d, axis=1))
    ratio = np.max(np.abs(np.diff(q, axis=0)), axis=0) / np.max(np.abs(np.diff(path, axis=0)),
                                                                axis=0)
    return rmse, worst, ratio


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("chain,seed", [("spherical", 7), ("spherical", 8),
                                        ("case_study", 9), ("test_bench", 10)])
def test_defaults_reach_random_paths_to_a_hundredth_of_a_millimetre(version, chain, seed):
    fk = Fk(chain)
    t, path = random_smooth_path(CHAINS[chain]["limits"], 8.0, seed)
    signals = pose_inputs(fk, t, path)
    q, result = run(version, chain, signals, {})
    assert np.all(np.isfinite(q))
    rmse, worst, ratio = errors(fk, path, q)
    print(f"{version} {chain} seed {seed}: RMSE {rmse * 1e3} mm, max {worst * 1e3:.2e} mm, "
          f"step ratio {ratio}")
    assert np.all(rmse <= 1e-5), rmse
    assert worst <= 1e-4, worst
    assert np.all(ratio <= 2.0), ratio
    assert np.all(result["reachable"]), "every pose of the path is reachable"
    assert np.max(result["position_residual"]) < 1e-9
    if chain == "spherical":
        # The path spends a good share inside the near-singular band (theta2 within ~16 deg
        # of a stop, sigma < 0.2), where the networks alone are off by centimetres.
        band = np.mean((path[:, 1] < 19 * DEG) | (path[:, 1] > 157 * DEG))
        assert band > 0.2, band


@pytest.mark.parametrize("version", VERSIONS)
def test_the_thesis_style_setting_is_far_off_on_the_same_path(version):
    fk = Fk("spherical")
    t, path = random_smooth_path(CHAINS["spherical"]["limits"], 8.0, 7)
    signals = pose_inputs(fk, t, path)
    q, result = run(version, "spherical", signals, {"mode": 1, "moving_average_window": 900})
    rmse, worst, _ = errors(fk, path, q)
    assert np.all(rmse > 1e-3) and worst > 1e-2, (rmse, worst)
    assert not np.all(result["reachable"])


@pytest.mark.parametrize("version", VERSIONS)
def test_an_unreachable_pose_gives_the_nearest_configuration_and_no_nan(version):
    fk = Fk("spherical")
    q0 = [0.1, 1.2, 0.4]
    t = np.arange(201) * H
    path = np.tile(q0, (len(t), 1))
    signals = pose_inputs(fk, t, path)
    # From 0.1 s on, the target jumps 2 m along x: out of the chain's reach.
    signals["x"][t >= 0.1] += 2.0
    q, result = run(version, "spherical", signals, {})
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(result["position_residual"]))
    lim = np.array(CHAINS["spherical"]["limits"]) * DEG
    assert np.all((q >= lim[:, 0] - 1e-12) & (q <= lim[:, 1] + 1e-12))
    before, after = t <= 0.1, t > 0.11
    assert np.all(result["reachable"][before]) and not np.any(result["reachable"][after])
    assert np.max(np.abs(q[before] - q0)) < 1e-9
    # Nearest: the residual is about the distance from the target to the sphere the tool moves
    # on (centre and radius of docs/kinematics.md), a little more for the orientation term.
    p0, _ = fk(q0)
    target = p0 + np.array([2.0, 0.0, 0.0])
    to_sphere = np.linalg.norm(target - np.array([-0.24660, -0.27265, 0.0])) - 0.25395
    residual = result["position_residual"][after]
    assert np.all(residual >= to_sphere - 1e-4) and np.all(residual < to_sphere + 0.05), \
        (residual.min(), residual.max(), to_sphere)
