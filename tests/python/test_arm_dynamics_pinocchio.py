"""arm-dynamics against pinocchio: gravity torques, mass matrix and Coriolis torques at
random configurations, to 1e-9.

The Rust side (`cargo run --release -p arm-dynamics --example dynamics_json`) prints each
chain's DH rows, base/tool transforms, body parameters and gravity, and its own M(q), g(q),
C(q, qd)·qd. Here the same chain is rebuilt independently: the DH transforms with numpy from
the rows, the multibody model and its dynamics by pinocchio (PyPI `pin`).
"""

import json
import os
import subprocess

import numpy as np
import pinocchio as pin
import pytest

from conftest import ROOT, TARGET_DIR

TOL = 1e-9


def _dynamics_json():
    exe = os.environ.get("EXOCOSIM_DYNAMICS_JSON")
    if exe:
        out = subprocess.run([exe], check=True, capture_output=True, text=True).stdout
    else:
        out = subprocess.run(
            ["cargo", "run", "--release", "--quiet", "-p", "arm-dynamics", "--example", "dynamics_json"],
            cwd=ROOT,
            check=True,
            capture_output=True,
            text=True,
            env={**os.environ, "CARGO_TARGET_DIR": str(TARGET_DIR)},
        ).stdout
    return json.loads(out)["cases"]


CASES = _dynamics_json()


def rx(a):
    c, s = np.cos(a), np.sin(a)
    t = np.eye(4)
    t[1:3, 1:3] = [[c, -s], [s, c]]
    return t


def rz(a):
    c, s = np.cos(a), np.sin(a)
    t = np.eye(4)
    t[0:2, 0:2] = [[c, -s], [s, c]]
    return t


def tr(x, y, z):
    t = np.eye(4)
    t[:3, 3] = [x, y, z]
    return t


def se3(t):
    return pin.SE3(t[:3, :3].copy(), t[:3, 3].copy())


def build(case):
    """pinocchio model: one revolute-z joint per DH joint row; body i in DH frame i."""
    model = pin.Model()
    model.gravity.linear = np.array(case["gravity"], dtype=float)
    modified = case["convention"] == "modified"
    pending = np.array(case["base"], dtype=float)
    parent = 0
    bodies = iter(case["bodies"])
    for row in case["links"]:
        a, alpha, d, theta = row["a"], row["alpha"], row["d"], row["theta"]
        # Standard: Rz(θ)·Tz(d)·Tx(a)·Rx(α); modified (Craig): Rx(α)·Tx(a)·Rz(θ)·Tz(d).
        pre = rx(alpha) @ tr(a, 0, 0) if modified else np.eye(4)
        post = tr(0, 0, d) if modified else tr(a, 0, d) @ rx(alpha)
        if not row["joint"]:
            pending = pending @ pre @ rz(theta) @ post
            continue
        placement = pending @ pre @ rz(theta)
        jid = model.addJoint(parent, pin.JointModelRZ(), se3(placement), f"j{parent + 1}")
        b = next(bodies)
        ixx, iyy, izz, ixy, ixz, iyz = b["inertia"]
        inertia_com = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        body = pin.Inertia(b["mass"], np.array(b["com"], dtype=float), inertia_com)
        # The body frame is `post` in the rotating joint frame.
        model.appendBodyToJoint(jid, se3(post).act(body), pin.SE3.Identity())
        pending = post
        parent = jid
    return model


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_mass_matrix_gravity_and_coriolis_match_pinocchio(case):
    model = build(case)
    data = model.createData()
    assert model.nq == len(case["samples"][0]["q"])
    worst = {"M": 0.0, "g": 0.0, "c": 0.0}
    for s in case["samples"]:
        q = np.array(s["q"])
        qd = np.array(s["qd"])
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        g = pin.computeGeneralizedGravity(model, data, q)
        c = pin.rnea(model, data, q, qd, np.zeros(model.nv)) - g
        worst["M"] = max(worst["M"], np.abs(m - np.array(s["mass_matrix"])).max())
        worst["g"] = max(worst["g"], np.abs(g - np.array(s["gravity"])).max())
        worst["c"] = max(worst["c"], np.abs(c - np.array(s["coriolis"])).max())
    print(case["name"], {k: f"{v:.1e}" for k, v in worst.items()})
    assert worst["M"] < TOL and worst["g"] < TOL and worst["c"] < TOL, worst
    # Not vacuous: the gravity torques are of the order of the load's weight × lever.
    assert max(abs(x) for s in case["samples"] for x in s["gravity"]) > 0.5


def test_a_wrong_inertia_is_detected():
    """The comparison can fail: perturb one body's centre of mass by 1 mm."""
    case = json.loads(json.dumps(CASES[0]))
    case["bodies"][-1]["com"][0] += 1e-3
    model = build(case)
    data = model.createData()
    s = case["samples"][0]
    g = pin.computeGeneralizedGravity(model, data, np.array(s["q"]))
    assert np.abs(g - np.array(s["gravity"])).max() > TOL
