"""The packaged drivetrain FMUs in fmpy, an independent FMI host.

- `fmpy validate` (XSD schemas plus fmpy's own model checks) finds no problems;
- simulated alone as Co-Simulation with input signals, each FMU gives the same outputs as
  its physics run directly in Rust (the reference written by the crate's `tests/reference.rs`);
- misuse through fmpy's low-level API returns the documented status, with a message in
  the host's log, and the process survives;
- FMU state save / restore / serialization round-trips through fmpy.
"""

import csv
import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import DRIVETRAIN_MODELS, KINEMATICS_MODELS, TARGET_DIR, VERSIONS, fmu_path


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return names, data


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", DRIVETRAIN_MODELS + KINEMATICS_MODELS)
def test_fmpy_validate_finds_no_problems(version, model):
    problems = validate_fmu(str(fmu_path(version, model)))
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", DRIVETRAIN_MODELS + KINEMATICS_MODELS)
def test_fmpy_simulation_matches_the_rust_model(version, model):
    ref = TARGET_DIR / "reference"
    in_names, inputs = read_csv(ref / f"{model}.inputs.csv")
    out_names, expected = read_csv(ref / f"{model}.expected.csv")
    signals = np.zeros(len(inputs), dtype=[(n, np.float64) for n in in_names])
    for i, n in enumerate(in_names):
        signals[n] = inputs[:, i]
    h = inputs[1, 0] - inputs[0, 0]
    stop = inputs[-1, 0]
    result = simulate_fmu(
        str(fmu_path(version, model)),
        fmi_type="CoSimulation",
        step_size=h,
        stop_time=stop,
        input=signals,
        output=out_names[1:],
    )
    assert len(result) == len(expected)
    worst = 0.0
    for i, name in enumerate(out_names[1:], start=1):
        got = result[name]
        want = expected[:, i]
        err = np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want)))
        worst = max(worst, err)
        assert err <= 1e-9, f"{model}.{name}: max scaled error {err:.3e}"
    print(f"{version} {model}: worst scaled error {worst:.2e} over {len(result)} points")


class Host:
    """A minimal host around fmpy's low-level classes that keeps the log."""

    def __init__(self, version, model):
        self.messages = []
        path = fmu_path(version, model)
        from fmpy import extract

        self.unzipped = extract(str(path))
        self.md = read_model_description(self.unzipped)
        cls = FMU2Slave if version == "fmi2" else FMU3Slave
        kwargs = dict(
            guid=self.md.guid,
            unzipDirectory=self.unzipped,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="probe",
        )
        self.fmu = cls(**kwargs)
        self.version = version

        def logger(*args):
            # FMI 2.0: (env, name, status, category, message); 3.0: (env, status, category, message)
            status, category, message = args[-3], args[-2], args[-1]
            self.messages.append((status, category.decode(), message.decode()))

        if version == "fmi2":
            from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
            from fmpy.logging import addLoggerProxy
            from ctypes import byref

            self.callbacks = fmi2CallbackFunctions()
            self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
            # fmpy's C proxy formats the variadic message with vsnprintf, as C hosts do.
            addLoggerProxy(byref(self.callbacks))
            self.fmu.instantiate(callbacks=self.callbacks)
        else:
            self.fmu.instantiate(logMessage=logger)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}

    def init(self):
        if self.version == "fmi2":
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()

    def set_real(self, name, value):
        if self.version == "fmi2":
            self.fmu.setReal([self.vr[name]], [value])
        else:
            self.fmu.setFloat64([self.vr[name]], [value])

    def get_real(self, name):
        if self.version == "fmi2":
            return self.fmu.getReal([self.vr[name]])[0]
        return self.fmu.getFloat64([self.vr[name]])[0]

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def last_message(self):
        return self.messages[-1][2] if self.messages else ""


@pytest.mark.parametrize("version", VERSIONS)
def test_wrong_state_call_is_an_error_with_a_message(version):
    host = Host(version, "Motor")
    with pytest.raises(FMICallException):
        host.step(0.0, 1e-3)
    assert "DoStep is not allowed in state Instantiated" in host.last_message()
    host.fmu.reset()
    host.init()
    host.step(0.0, 1e-3)
    host.fmu.terminate()
    host.fmu.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_nan_input_and_negative_stiffness_name_the_variable(version):
    host = Host(version, "Motor")
    host.init()
    with pytest.raises(FMICallException):
        host.set_real("current_command", math.nan)
    assert "`current_command` set to NaN" in host.last_message()
    host.fmu.freeInstance()

    host = Host(version, "Spring")
    if version == "fmi2":
        host.fmu.setupExperiment(startTime=0.0)
        host.fmu.enterInitializationMode()
    else:
        host.fmu.enterInitializationMode(startTime=0.0)
    host.set_real("stiffness", -5.0)
    with pytest.raises(FMICallException):
        host.fmu.exitInitializationMode()
    assert "stiffness" in host.last_message() and "> 0" in host.last_message()
    host.fmu.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_state_restore_and_serialization_rerun_identically(version):
    host = Host(version, "Motor")
    host.init()
    host.set_real("current_command", 2.0)
    h = 1e-3
    for k in range(100):
        host.step(k * h, h)
    if version == "fmi2":
        state = host.fmu.getFMUstate()
        blob = host.fmu.serializeFMUstate(state)
    else:
        state = host.fmu.getFMUState()
        blob = host.fmu.serializeFMUState(state)

    def run():
        out = []
        for k in range(100, 200):
            host.step(k * h, h)
            out.append(host.get_real("speed"))
        return out

    first = run()
    if version == "fmi2":
        host.fmu.setFMUstate(state)
    else:
        host.fmu.setFMUState(state)
    second = run()
    if version == "fmi2":
        restored = host.fmu.deSerializeFMUstate(blob)
        host.fmu.setFMUstate(restored)
    else:
        restored = host.fmu.deserializeFMUState(blob)
        host.fmu.setFMUState(restored)
    third = run()
    assert first == second == third
    assert first[-1] > first[0] > 0.0


@pytest.mark.parametrize("version", VERSIONS)
def test_two_instances_in_one_process_are_independent(version):
    a = Host(version, "Motor")
    b = Host(version, "Motor")
    a.init()
    b.init()
    a.set_real("current_command", 1.0)
    b.set_real("current_command", -1.0)
    for k in range(50):
        a.step(k * 1e-3, 1e-3)
        b.step(k * 1e-3, 1e-3)
    assert a.get_real("speed") == pytest.approx(-b.get_real("speed"), rel=1e-12)
    assert a.get_real("speed") > 1.0


def test_presets_and_overrides_reach_the_model():
    fmu = str(fmu_path("fmi3", "Motor"))
    md = read_model_description(fmu)
    start = {v.name: v.start for v in md.modelVariables}
    # Start values are the EC45 flat datasheet constants (thesis Table 2.1).
    assert float(start["torque_constant"]) == pytest.approx(0.0404)
    assert float(start["rotor_inertia"]) == pytest.approx(181e-7)
    signals = np.array([(0.0, 30.0, 0.0), (1.5, 30.0, 0.0)],
                       dtype=[("time", float), ("current_command", float), ("load_torque", float)])
    ec90 = simulate_fmu(fmu, fmi_type="CoSimulation", step_size=1e-3, stop_time=1.5,
                        input=signals, start_values={"preset": 2}, output=["speed"])
    # EC 90 flat free run with the 24 V supply: near the 3190 rpm datasheet no-load speed.
    rpm = ec90["speed"][-1] * 60 / (2 * math.pi)
    assert abs(rpm - 3190) / 3190 < 0.05, rpm


@pytest.mark.parametrize("version", VERSIONS)
def test_anfis_ik_names_a_missing_network_file_and_a_bad_mode(version):
    host = Host(version, "AnfisIK")
    if version == "fmi2":
        host.fmu.setupExperiment(startTime=0.0)
        host.fmu.enterInitializationMode()
    else:
        host.fmu.enterInitializationMode(startTime=0.0)
    host.fmu.setString([host.vr["network_file"]], ["no_such_network.json"])
    with pytest.raises(FMICallException):
        host.fmu.exitInitializationMode()
    msg = host.last_message()
    assert "network_file" in msg and "resources/no_such_network.json" in msg, msg
    host.fmu.freeInstance()

    host = Host(version, "AnfisIK")
    if version == "fmi2":
        host.fmu.setupExperiment(startTime=0.0)
        host.fmu.enterInitializationMode()
        host.fmu.setInteger([host.vr["mode"]], [2])
    else:
        host.fmu.enterInitializationMode(startTime=0.0)
        host.fmu.setInt64([host.vr["mode"]], [2])
    with pytest.raises(FMICallException):
        host.fmu.exitInitializationMode()
    assert "`mode`" in host.last_message() and "2-dof" in host.last_message()
    host.fmu.freeInstance()


def test_kinematics_feeds_anfis_ik_on_the_test_bench():
    """Kinematics -> AnfisIK in one process, 2-dof test bench, all three IK modes, no filter."""
    kin = Host("fmi3", "Kinematics")
    kin.fmu.enterInitializationMode(startTime=0.0)
    kin.fmu.setInt64([kin.vr["chain"]], [2])
    kin.fmu.exitInitializationMode()
    iks = {}
    for mode in (1, 2, 3):
        ik = Host("fmi3", "AnfisIK")
        ik.fmu.enterInitializationMode(startTime=0.0)
        ik.fmu.setInt64([ik.vr["chain"], ik.vr["mode"]], [2, mode])
        ik.fmu.setInt32([ik.vr["moving_average_window"]], [0])
        iks[mode] = ik
    names = ["x", "y", "z", "roll", "pitch", "yaw", "r12", "r22", "r32"]
    h = 1e-3
    worst = {m: 0.0 for m in iks}
    for k in range(2000):
        t = k * h
        q = [math.radians(12 * math.sin(2 * math.pi * t / 2.0)),
             math.radians(-12.5 + 15 * math.sin(2 * math.pi * t / 1.25))]
        kin.fmu.setFloat64([kin.vr["q1"], kin.vr["q2"]], q)
        pose = kin.fmu.getFloat64([kin.vr[n] for n in names])
        for mode, ik in iks.items():
            ik.fmu.setFloat64([ik.vr[n] for n in names], pose)
            if k == 0:
                ik.fmu.exitInitializationMode()
            got = ik.fmu.getFloat64([ik.vr["q1"], ik.vr["q2"]])
            worst[mode] = max(worst[mode], max(abs(a - b) for a, b in zip(got, q)))
            ik.step(t, h)
        kin.step(t, h)
    # anfis (bench network) ~1e-6 rad, analytic exact, open-loop differential drifts slowly.
    assert worst[1] < 1e-5 and worst[2] < 1e-9 and worst[3] < 1e-3, worst


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("preset", [1, 2])
def test_motor_terminal_voltage_and_speed_respect_the_supply(version, preset):
    # Issue 10 §2: a 30 A command used to reach 30.1 V on the 24 V supply and the EC45
    # free run 5818 rpm, above V/k_e = 5664 rpm.
    fmu = str(fmu_path(version, "Motor"))
    md = read_model_description(fmu)
    start = {v.name: v.start for v in md.modelVariables}
    supply = float(start["supply_voltage"])
    signals = np.array([(0.0, 30.0, 0.0), (1.5, 30.0, 0.0)],
                       dtype=[("time", float), ("current_command", float), ("load_torque", float)])
    result = simulate_fmu(fmu, fmi_type="CoSimulation", step_size=1e-3, stop_time=1.5,
                          input=signals, start_values={"preset": preset},
                          output=["terminal_voltage", "speed", "current", "back_emf_constant"])
    v_max = np.max(np.abs(result["terminal_voltage"]))
    w_max = np.max(np.abs(result["speed"]))
    k_e = result["back_emf_constant"][-1]
    assert v_max <= supply, v_max
    assert v_max > 0.999 * supply, "the free run ends on the supply"
    assert w_max < supply / k_e, (w_max * 30 / math.pi, supply / k_e * 30 / math.pi)
    # Under load the speed stays lower still; reversing, the voltage stays within -supply.
    signals = np.array([(0.0, -30.0, -0.2), (1.0, -30.0, -0.2)],
                       dtype=[("time", float), ("current_command", float), ("load_torque", float)])
    result = simulate_fmu(fmu, fmi_type="CoSimulation", step_size=1e-3, stop_time=1.0,
                          input=signals, start_values={"preset": preset},
                          output=["terminal_voltage", "speed"])
    assert np.min(result["terminal_voltage"]) >= -supply
    assert np.max(np.abs(result["speed"])) < supply / k_e


@pytest.mark.parametrize("version", VERSIONS)
def test_extreme_inputs_are_refused_naming_the_declared_range(version):
    # Issue 12: load_torque = 1e300 gave inf energies with status OK.
    for model, name, value in [("Motor", "load_torque", 1e300), ("Motor", "load_torque", -1e300),
                               ("Motor", "current_command", 1.7e308),
                               ("Spring", "gear_angle", 1e300), ("Spring", "load_speed", -1e300)]:
        host = Host(version, model)
        host.init()
        with pytest.raises(FMICallException):
            host.set_real(name, value)
        msg = host.last_message()
        assert f"`{name}`" in msg and "is outside its allowed range" in msg, msg
        host.fmu.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_a_huge_communication_step_is_an_error_not_a_hang(version):
    # Issue 12: doStep(h = 1e6 s) ran 1e10 internal steps.
    host = Host(version, "Motor")
    host.init()
    host.set_real("current_command", 1.0)
    with pytest.raises(FMICallException):
        host.step(0.0, 1e6)
    msg = host.last_message()
    assert "internal steps" in msg and "1e6" in msg, msg
    host.fmu.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_no_single_bit_flip_of_a_serialized_motor_state_is_accepted(version):
    # Issue 12: 252-296 of 300 flips were accepted, one of them hung the next step.
    host = Host(version, "Motor")
    host.init()
    host.set_real("current_command", 3.0)
    for k in range(20):
        host.step(k * 1e-3, 1e-3)
    if version == "fmi2":
        blob = bytes(host.fmu.serializeFMUstate(host.fmu.getFMUstate()))
        deserialize = host.fmu.deSerializeFMUstate
    else:
        blob = bytes(host.fmu.serializeFMUState(host.fmu.getFMUState()))
        deserialize = host.fmu.deserializeFMUState
    deserialize(blob)  # the untouched state is accepted
    accepted = []
    for i in range(len(blob)):
        for bit in range(8):
            bad = bytearray(blob)
            bad[i] ^= 1 << bit
            try:
                deserialize(bytes(bad))
                accepted.append((i, bit))
            except FMICallException:
                pass
    assert accepted == [], f"{len(accepted)} of {8 * len(blob)} flips accepted"
    assert "checksum" in host.last_message() or "FMU state" in host.last_message()
