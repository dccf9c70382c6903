"""Every packaged FMU's modelDescription as fmpy reads it (XSD schemas plus its model checks):

- it validates (`read_model_description(validate=True)`), Gateway included;
- Integer/Int32 ranges are declared where the model has them (fmu-export writes them as
  integers: `min="1.0"` is not an `xs:int`, and fmpy refuses the whole file);
- every Real/Float64 variable with a physical meaning has a unit, and every unit is a
  UnitDefinition with the SI base-unit exponents its name says. The variables without a unit
  are listed below, each with the reason it has none.
"""

import math

import pytest
from fmpy import read_model_description

from conftest import ROOT, VERSIONS, fmu_path

MODELS = sorted(p.stem for p in (ROOT / "modelDescriptions" / "fmi3").glob("*.xml"))

# Real variables without a unit, and why.
DIMENSIONLESS = {
    "Admittance": {"increments_per_revolution": "a count per revolution"},
    "AnfisIK": {f"r{i}2": "direction cosine" for i in (1, 2, 3)},
    "Kinematics": {f"r{i}2": "direction cosine" for i in (1, 2, 3)},
    "Trajectory": {f"r{i}2": "direction cosine" for i in (1, 2, 3)},
    "Drive": {
        "position_kp": "unit depends on `structure`: 1/s cascaded, A/rad as PID",
        "position_ki": "unit depends on `structure`: 1/s2 cascaded, A/(rad.s) as PID",
        "velocity_feedforward": "a factor (1 = target rate)",
        "increments_per_revolution": "a count per revolution",
        "gear_ratio": "a ratio",
    },
    "Gateway": {
        "drive_bus_load": "a fraction of the bitrate",
        "encoder_bus_load": "a fraction of the bitrate",
        "busload_threshold": "a fraction of the bitrate",
        "increments_per_rev": "a count per revolution",
    },
    "HarmonicDrive": {
        "efficiency": "a ratio",
        "ratio": "a ratio",
        "nominal_efficiency": "a ratio",
        "efficiency_correction": "a factor",
    },
    "InteractionTorque": {"gain": "a scale factor"},
    # The signal is whatever the input it drives is (A for the bench's current command).
    "SignalSource": {n: "the unit of the driven input" for n in
                     ("y", "amplitude", "offset", "initial_value", "final_value", "ramp_slope")},
}

# SI exponents (kg, m, s, A, K, mol, cd, rad) of the symbols the unit names are built from.
SYMBOLS = {
    "1": (0,) * 8, "bit": (0,) * 8,
    "kg": (1, 0, 0, 0, 0, 0, 0, 0), "m": (0, 1, 0, 0, 0, 0, 0, 0), "s": (0, 0, 1, 0, 0, 0, 0, 0),
    "A": (0, 0, 0, 1, 0, 0, 0, 0), "K": (0, 0, 0, 0, 1, 0, 0, 0), "rad": (0, 0, 0, 0, 0, 0, 0, 1),
    "Hz": (0, 0, -1, 0, 0, 0, 0, 0), "N": (1, 1, -2, 0, 0, 0, 0, 0), "J": (1, 2, -2, 0, 0, 0, 0, 0),
    "W": (1, 2, -3, 0, 0, 0, 0, 0), "V": (1, 2, -3, -1, 0, 0, 0, 0),
    "Ohm": (1, 2, -3, -2, 0, 0, 0, 0), "H": (1, 2, -2, -2, 0, 0, 0, 0),
}
BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def si_exponents(unit):
    """`N.m.s/rad` -> (1, 2, -1, 0, 0, 0, 0, -1)."""
    num, _, den = unit.partition("/")
    e = [0] * 8
    for part, sign in ((num, 1), (den, -1)):
        for factor in filter(None, part.split(".")):
            name = factor.rstrip("0123456789") or factor
            power = int(factor[len(name):] or 1)
            for i, x in enumerate(SYMBOLS[name]):
                e[i] += sign * power * x
    return tuple(e)


def _md(version, model):
    return read_model_description(str(fmu_path(version, model)), validate=True)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_every_real_with_a_physical_meaning_has_a_defined_si_unit(version, model):
    md = _md(version, model)
    units = {u.name: u for u in md.unitDefinitions}
    exempt = DIMENSIONLESS.get(model, {})
    names = {v.name for v in md.modelVariables}
    assert set(exempt) <= names, f"stale exemptions: {set(exempt) - names}"
    missing = [v.name for v in md.modelVariables
               if v.type in ("Real", "Float64") and v.unit is None and v.name not in exempt]
    assert missing == [], f"{model}: Real variables without a unit: {missing}"
    for v in md.modelVariables:
        if v.unit is not None:
            assert v.unit in units, (v.name, v.unit)
    for name, u in units.items():
        got = tuple(int(getattr(u.baseUnit, b) or 0) for b in BASE)
        assert got == si_exponents(name), f"unit {name}: BaseUnit {got}"
        assert float(u.baseUnit.factor or 1.0) == 1.0 and float(u.baseUnit.offset or 0.0) == 0.0


@pytest.mark.parametrize("version", VERSIONS)
def test_new_gain_units_are_declared_where_the_gains_are(version):
    expect = {
        ("Drive", "velocity_kp"): "A.s/rad", ("Drive", "position_kd"): "A.s/rad",
        ("Drive", "velocity_ki"): "A/rad", ("Drive", "acceleration_feedforward"): "A.s2/rad",
        ("InteractionTorque", "impulse_2"): "N.m.s", ("Gateway", "drive_bitrate"): "bit/s",
    }
    for (model, name), unit in expect.items():
        v = next(v for v in _md(version, model).modelVariables if v.name == name)
        assert v.unit == unit, (model, name, v.unit)


@pytest.mark.parametrize("version", VERSIONS)
def test_gateway_integer_parameters_carry_their_ranges(version):
    md = _md(version, "Gateway")
    by_name = {v.name: v for v in md.modelVariables}
    ranges = {"joints": (1, 3), "tpdo_missing_cycles": (1, 1000),
              "encoder_missing_cycles": (1, 1000), "rpdo_deadline_ms": (1, 60000),
              "heartbeat_ms": (1, 10000), "fault_code": (0, 65535),
              **{f"drive_state_{j}": (-1, 7) for j in (1, 2, 3)}}
    for name, (lo, hi) in ranges.items():
        v = by_name[name]
        assert v.type in ("Integer", "Int32"), (name, v.type)
        # Written as integers (the schema's xs:int), read back exactly.
        assert (v.min, v.max) == (str(lo), str(hi)), (name, v.min, v.max)
        if v.start is not None:
            assert lo <= int(v.start) <= hi, (name, v.start)
    bits = next(v for v in _md(version, "Spring").modelVariables if v.name == "encoder_bits")
    assert (bits.min, bits.max) == ("8", "24")
    rate = by_name["drive_bitrate"]
    assert math.isclose(float(rate.min), 10e3) and math.isclose(float(rate.max), 1e6)
