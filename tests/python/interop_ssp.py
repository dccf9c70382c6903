"""Packaging our SSP systems for the other open masters and reading their results.

Shared by `test_interop.py` and `benches/peers_vs_exocosim.py`:

- [`portable_ssd`]: a generated `systems/*.ssd` with its enumerations in integer form and
  FMU sources under `resources/` — ecos 0.7.2 throws on `ssv:Enumeration` values and
  libcosim 0.0.6 aborts on `ssc:Enumeration` connectors; both accept `ssv:Integer` /
  `ssc:Integer` (FMI 2 enumerations are integers on the wire). The item values come from
  the file's own `ssd:Enumerations`.
- [`flatten_ssd`]: nested systems (the exoskeleton's `joint<i>` plants) flattened into
  `<subsystem>_<component>` components; neither peer reads an `ssd:System` in `ssd:Elements`.
- [`bind_enumeration_equivalents`]: the parameters an enumeration binding sets, bound
  explicitly (neither peer sets FMI enumeration variables), read back from the FMU by fmpy.
- [`pack`]: the `.ssp` archive (`SystemStructure.ssd` + `resources/<Model>.fmu`) of
  [`portable_archive_ssd`].
- [`settled_inputs`]: the inputs' settled values for the peers' first step (neither peer
  settles them in its initialization).
- `ECOS`, `LIBCOSIM`: runner scripts for a subprocess (libcosim aborts the process on input it
  cannot handle), printing the in-process simulation time; [`run_peer`].
- readers for the CSV files of exocosim, ecos and libcosim.
"""

import csv
import functools
import glob
import json
import pathlib
import re
import subprocess
import sys
import tempfile
import zipfile
import xml.etree.ElementTree as ET

import numpy as np


def portable_ssd(text):
    """The SSD with enumerations as integers and sources under `resources/`."""
    items = {}
    for name, body in re.findall(
            r'<ssc:Enumeration name="([^"]+)">(.*?)</ssc:Enumeration>', text, re.S):
        items[name] = dict(re.findall(r'<ssc:Item name="([^"]+)" value="(-?\d+)"/>', body))
    assert items, "the generated SSD declares its enumerations in ssd:Enumerations"
    text = re.sub(r"\s*<ssd:Enumerations>.*?</ssd:Enumerations>", "", text, flags=re.S)

    # Each enumeration binding is resolved through its connector's declared type.
    out, component_types = [], {}
    for line in text.splitlines(keepends=True):
        m = re.search(r'<ssd:Connector name="([^"]+)" kind="[^"]+"><ssc:Enumeration name="([^"]+)"/>', line)
        if m:
            component_types[m.group(1)] = m.group(2)
            line = line.replace(f'<ssc:Enumeration name="{m.group(2)}"/>', "<ssc:Integer/>")
        m = re.search(r'<ssv:Parameter name="([^"]+)"><ssv:Enumeration value="([^"]+)"/>', line)
        if m:
            value = items[component_types[m.group(1)]][m.group(2)]
            line = line.replace(f'<ssv:Enumeration value="{m.group(2)}"/>',
                                f'<ssv:Integer value="{value}"/>')
        if "<ssd:Component " in line:
            component_types = {}
        out.append(line)
    text = "".join(out)
    assert "Enumeration" not in text
    return re.sub(r'source="\.\./target/fmus/fmi3/(\w+)\.fmu"', r'source="resources/\1.fmu"', text)



SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
_NAMESPACES = {"ssd": SSD, "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
               "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
for _prefix, _uri in _NAMESPACES.items():
    ET.register_namespace(_prefix, _uri)


def _q(tag):
    return f"{{{SSD}}}{tag}"


def _parse(text):
    """The SSD's element tree, comments kept (they name what the peers cannot apply)."""
    return ET.fromstring(text, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True)))


def _flatten_system(system, prefix=""):
    """Components of `system` (recursively, names prefixed `<subsystem>_`) and its
    connections, each as (start element or None, start connector, end element or None,
    end connector, the connection element); None is a connector of `system` itself."""
    components, connections = [], []
    # subsystem name → {connector: [(element, connector), …]} for inputs; output → source
    inputs, outputs = {}, {}
    elements = system.find(_q("Elements"))
    for e in (elements if elements is not None else []):
        name = e.get("name")
        if e.tag == _q("Component"):
            e.set("name", prefix + name)
            components.append(e)
        elif e.tag == _q("System"):
            for child in e:
                if child.tag not in (_q("Connectors"), _q("Elements"), _q("Connections")):
                    raise ValueError(f"subsystem {prefix + name}: cannot flatten its "
                                     f"{child.tag.split('}')[1]}")
            sub_components, sub_connections = _flatten_system(e, f"{prefix}{name}_")
            components += sub_components
            ins, outs = inputs.setdefault(name, {}), outputs.setdefault(name, {})
            for a, ac, b, bc, c in sub_connections:
                if a is None and b is None:
                    raise ValueError(f"subsystem {prefix + name}: {ac} → {bc} passes through")
                if (a is None or b is None) and len(c):
                    raise ValueError(f"subsystem {prefix + name}: the connection {ac} → {bc} "
                                     "on its boundary carries a transformation")
                if a is None:
                    ins.setdefault(ac, []).append((b, bc))
                elif b is None:
                    if bc in outs:
                        raise ValueError(f"subsystem {prefix + name}: output {bc} has two sources")
                    outs[bc] = (a, ac)
                else:
                    connections.append((a, ac, b, bc, c))
        else:
            raise ValueError(f"{prefix}{name}: unknown element {e.tag}")
    block = system.find(_q("Connections"))
    for c in (block if block is not None else []):
        a, ac = c.get("startElement"), c.get("startConnector")
        b, bc = c.get("endElement"), c.get("endConnector")
        if a in outputs:
            if ac not in outputs[a]:
                raise ValueError(f"{prefix}{a}.{ac} is connected but has no source inside")
            a, ac = outputs[a][ac]
        elif a is not None:
            a = prefix + a
        ends = [(b, bc)]
        if b in inputs:
            ends = inputs[b].get(bc, [])  # an input nothing inside reads
        elif b is not None:
            ends = [(prefix + b, bc)]
        connections += [(a, ac, b2, bc2, c) for b2, bc2 in ends]
    return components, connections


def flatten_ssd(text):
    """The SSD with every nested `ssd:System` replaced by its components, named
    `<subsystem>_<component>`, and every connection through a subsystem connector resolved
    to the component variables at its ends (a subsystem input read by several components
    becomes several connections; unread inputs and unconnected outputs vanish).

    ecos 0.7.2 ("No element named: ik") and libcosim 0.0.6 ("No such node
    (<xmlattr>.source)") reject an `ssd:System` inside `ssd:Elements`."""
    root = ET.fromstring(text)
    system = root.find(_q("System"))
    components, connections = _flatten_system(system)
    for a, ac, b, bc, _ in connections:
        if a is None or b is None:
            raise ValueError(f"the top-level system's own connector in {a}.{ac} → {b}.{bc}")
    elements = system.find(_q("Elements"))
    for e in list(elements):
        elements.remove(e)
    elements.extend(components)
    block = system.find(_q("Connections"))
    for c in list(block):
        block.remove(c)
    for a, ac, b, bc, c in connections:
        new = ET.SubElement(block, _q("Connection"), {"startElement": a, "startConnector": ac,
                                                      "endElement": b, "endConnector": bc})
        new.extend(list(c))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


_SSV = _NAMESPACES["ssv"]
_SSC = _NAMESPACES["ssc"]


@functools.lru_cache(maxsize=None)
def _unpacked(fmu):
    from fmpy import extract, read_model_description
    return read_model_description(fmu), extract(fmu)


@functools.lru_cache(maxsize=None)
def _probe(fmu, bindings):
    """The FMU run through fmpy with `bindings` ((name, value) pairs) set before
    initialization: its non-enumeration parameters as read back after initialization
    (name → (type, value)), and its behaviour — every output after initialization and
    after each of five 1 ms steps under a fixed pattern of small input values."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    md, directory = _unpacked(fmu)
    by_name = {v.name: v for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=directory,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="probe")
    getters = {"Real": slave.getReal, "Integer": slave.getInteger, "Boolean": slave.getBoolean}
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type in getters]
    inputs = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]

    def read():
        return tuple(getters[v.type]([v.valueReference])[0] for v in outputs)

    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        for name, value in bindings:
            v = by_name[name]
            setter = {"Real": slave.setReal, "Integer": slave.setInteger,
                      "Enumeration": slave.setInteger, "Boolean": slave.setBoolean,
                      "String": slave.setString}[v.type]
            setter([v.valueReference], [value])
        try:
            slave.enterInitializationMode()
            slave.exitInitializationMode()
        except FMICallException as e:  # e.g. a path file that only the run supplies
            return None, (f"error: {e}",)
        parameters = {v.name: (v.type, getters[v.type]([v.valueReference])[0])
                      for v in md.modelVariables
                      if v.causality == "parameter" and v.type in getters}
        behaviour = [read()]
        try:
            for k in range(5):
                for j, v in enumerate(inputs):
                    slave.setReal([v.valueReference], [0.2 * np.sin(1.7 * k + 0.9 * j)])
                slave.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
                behaviour.append(read())
            slave.terminate()
        except FMICallException as e:  # e.g. a chain's bodies on another chain
            behaviour.append(f"error: {e}")
        return parameters, tuple(behaviour)
    finally:
        slave.freeInstance()


def _binding_value(parameter):
    (value,) = list(parameter)
    kind = value.tag.split("}")[1]
    x = value.get("value")
    return {"Real": float, "Integer": int, "Boolean": lambda b: b == "true",
            "String": str}[kind](x)


def bind_enumeration_equivalents(text, fmu_dir):
    """Neither peer can set an FMI enumeration variable: ecos 0.7.2 does not list them
    (`set_integer("joint2_drive::joint", 3)`: "No int property joint2_drive::joint found!")
    and libcosim 0.0.6 does not expose them (`integer_initial_value` on the variable's value
    reference returns False); ecos logs a warning ("No variable named 'joint' of type int
    registered for instance 'joint2_drive'"), libcosim nothing. So, for every enumeration
    bound to a value other than the FMU's default, this binds explicitly the
    non-enumeration parameters whose values that enumeration changes, read back from the
    FMU itself through fmpy with the component's other bindings applied (the Drive's
    `joint` gives `lower_stop`/`upper_stop`; the Admittance's `preset` its `inertia_i`,
    `damping_i`, `stiffness_i`) — if, and only if, the FMU with those parameters and
    without the enumeration behaves exactly as with it (every output, five steps under the
    same inputs). A binding whose effect the generator's explicit bindings already carry
    (the Spring's and the Motor's `preset`) needs none. Returns the SSD and the bindings
    that remain beyond the peers ("component.parameter = value", e.g. the Admittance's
    `structure_compensation`, the ArmDynamics' `chain`, the Trajectory's `path`), also
    named in a comment of the SSD."""
    root = _parse(text)
    ignored = []
    for component in root.iter(_q("Component")):
        source = component.get("source")
        model = re.fullmatch(r"resources/(\w+)\.fmu", source).group(1)
        fmu = str(fmu_dir / "fmi2" / f"{model}.fmu")
        md, _ = _unpacked(fmu)
        variables = {v.name: v for v in md.modelVariables}
        parameters = component.find(f".//{{{_SSV}}}Parameters")
        if parameters is None:
            continue
        bindings = [(p.get("name"), _binding_value(p)) for p in parameters]
        enums = [(n, x) for n, x in bindings if variables[n].type == "Enumeration"
                 and x != int(variables[n].start)]
        for name, value in enums:
            others = tuple((n, x) for n, x in bindings if n != name)
            intended = others + ((name, value),)
            base, _ = _probe(fmu, others)
            bound, behaviour = _probe(fmu, intended)
            if base is None or bound is None:  # cannot initialize on its own: not checked
                ignored.append(f"{component.get('name')}.{name} = {value}")
                continue
            names = {n for n, _ in bindings}
            changed = {n: tv for n, tv in bound.items() if base[n] != tv and n not in names}
            carried = others + tuple((n, x) for n, (_, x) in changed.items())
            if _probe(fmu, carried)[1] != behaviour:
                ignored.append(f"{component.get('name')}.{name} = {value}")
                continue
            connectors = component.find(_q("Connectors"))
            for n, (kind, x) in changed.items():
                connector = ET.SubElement(connectors, _q("Connector"),
                                          {"name": n, "kind": "parameter"})
                ET.SubElement(connector, f"{{{_SSC}}}{kind}")
                p = ET.SubElement(parameters, f"{{{_SSV}}}Parameter", {"name": n})
                literal = repr(float(x)) if kind == "Real" else (
                    str(bool(x)).lower() if kind == "Boolean" else str(int(x)))
                ET.SubElement(p, f"{{{_SSV}}}{kind}", {"value": literal})
    if ignored:
        root.insert(0, ET.Comment(" enumeration bindings no parameter carries, which ecos 0.7.2 "
                                  "and libcosim 0.0.6 do not apply: " + "; ".join(ignored) + " "))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n", ignored


def portable_archive_ssd(text, fmu_dir):
    """`SystemStructure.ssd` for the peers: enumerations as integers ([`portable_ssd`]), nested
    systems flattened ([`flatten_ssd`]), enumeration settings carried by explicit parameters
    ([`bind_enumeration_equivalents`]). Returns the SSD and the bindings the peers ignore."""
    ssd = portable_ssd(text)
    if text.count("<ssd:System ") > 1:
        ssd = flatten_ssd(ssd)
    return bind_enumeration_equivalents(ssd, fmu_dir)


def initial_outputs(ssp, exocosim, step=1e-3):
    """Every output at t = 0 as exocosim initializes the archive `ssp` (row 0 of a one-step
    run): its initialization settles every input to the output connected to it, through the
    direct-feedthrough chains (motor → gear → spring → arm, the drive's current), before the
    first step."""
    with tempfile.TemporaryDirectory() as d:
        out = pathlib.Path(d) / "t0.csv"
        r = subprocess.run([str(exocosim), "run", str(ssp), "--step-size", str(step),
                            "--stop-time", str(step), "-o", str(out)],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        with open(out, newline="") as f:
            header, row = list(csv.reader(f))[:2]
    return dict(zip(header, row))


def settled_inputs(ssp, exocosim, step=1e-3):
    """Every connected input of the archive `ssp` with the value exocosim settles it to
    before the first step ("instance.variable" → value).

    Neither peer settles its inputs: ecos 0.7.2 and libcosim 0.0.6 hand each output on
    once during initialization, computed from its component's inputs as they stood before
    (their start values, 0), and overwrite any bound start value with it. Their first step
    of the exoskeleton thus sees every spring's `gear_angle` at 0 instead of the gear's
    q₀, so the spring pulls −K·q₀ on the link (314.7 N·m on joint 1), and under the
    admittance the drives of joints 1 and 2 latch their following-error fault in that
    first step. The runners below therefore set these values after the peer's
    initialization, for its first step only (ecos `set_real`, libcosim an override
    manipulator reset after one step); every later step takes its inputs from the peer's
    own connections."""
    values = initial_outputs(ssp, exocosim, step)
    ssd = zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()
    root = _parse(ssd)
    system = root.find(_q("System"))
    components = {c.get("name"): c for c in system.iter(_q("Component"))}
    out = {}
    for c in system.find(_q("Connections")):
        source = f"{c.get('startElement')}.{c.get('startConnector')}"
        target, name = c.get("endElement"), c.get("endConnector")
        connector = next(k for k in components[target].find(_q("Connectors"))
                         if k.get("name") == name)
        kind = list(connector)[0].tag.split("}")[1]
        if kind != "Real" or len(c):
            raise ValueError(f"{source} → {target}.{name}: the runners settle Real inputs "
                             f"without a transformation only (this one: {kind}"
                             f"{', transformed' if len(c) else ''})")
        out[f"{target}.{name}"] = float(values[source])
    return out


def _write_archive(out, ssd, fmu_dir, version):
    models = sorted(set(re.findall(r'source="resources/(\w+)\.fmu"', ssd)))
    assert models, ssd
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        for m in models:
            fmu = fmu_dir / version / f"{m}.fmu"
            if not fmu.exists():
                raise FileNotFoundError(f"{fmu} is missing: run `cargo xtask fmus`")
            z.write(fmu, f"resources/{m}.fmu")


def pack(ssd_path, fmu_dir, version, out):
    """Writes the `.ssp` of `ssd_path` with the FMUs of `fmu_dir/version` to `out`
    ([`portable_archive_ssd`])."""
    ssd, _ = portable_archive_ssd(ssd_path.read_text(), fmu_dir)
    _write_archive(out, ssd, fmu_dir, version)
    return out


ECOS = """
import json, sys, time
from ecospy import EcosSimulation, EcosLib
EcosLib.set_log_level("err")
ssp, h, stop, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
settle = json.load(open(sys.argv[5])) if len(sys.argv) > 5 else {}
with EcosSimulation(step_size=h, ssp_path=ssp) as sim:
    sim.add_csv_writer(out)
    sim.init(parameter_set="default")  # the generator's common ParameterSet name
    for name, value in settle.items():  # applied before the first step (settled_inputs)
        instance, variable = name.split(".", 1)
        sim.set_real(f"{instance}::{variable}", value)
    t0 = time.perf_counter()
    sim.step_until(stop)
    print(time.perf_counter() - t0)
    sim.terminate()
"""

LIBCOSIM = """
import json, sys, time
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimLogging import log_output_level, CosimLogLevel
log_output_level(CosimLogLevel.ERROR)
ssp, h, stop, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
settle = json.load(open(sys.argv[5])) if len(sys.argv) > 5 else {}
ex = CosimExecution.from_ssp_file(ssp, step_size=int(round(h * 1e9)))
ex.add_observer(CosimObserver.create_to_dir(out))
t0 = time.perf_counter()
if settle:  # the first step with the settled inputs, then the connections (settled_inputs)
    override = CosimManipulator.create_override()
    assert ex.add_manipulator(override)
    refs = {}
    for name, value in settle.items():
        instance, variable = name.split(".", 1)
        i = ex.slave_index_from_instance_name(instance)
        vr = next(v.reference for v in ex.slave_variables(i) if v.name.decode() == variable)
        assert override.slave_real_values(i, [vr], [value]), name
        refs.setdefault(i, []).append(vr)
    assert ex.step(1)
    for i, vrs in refs.items():
        assert override.reset_variables(i, CosimVariableType.REAL, vrs)
assert ex.simulate_until(int(round(stop * 1e9)))
print(time.perf_counter() - t0)
"""


def run_peer(script, ssp, step, stop, out, settle=None, timeout=300):
    """Runs a peer in a subprocess, with `settle` (as [`settled_inputs`] gives it) applied
    for its first step; returns its in-process simulation time [s]."""
    args = [sys.executable, "-c", script, str(ssp), str(step), str(stop), str(out)]
    with tempfile.NamedTemporaryFile("w", suffix=".json") as f:
        if settle:
            json.dump(settle, f)
            f.flush()
            args.append(f.name)
        r = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{ssp.name}: exit {r.returncode}\n{r.stdout}\n{r.stderr[-3000:]}"
    return float(r.stdout.strip().splitlines()[-1])


def _table(header, rows):
    def num(x):
        x = x.strip()
        return {"true": 1.0, "false": 0.0}.get(x) if x in ("true", "false") else _float(x)
    return {name: np.array([num(r[i]) for r in rows]) for i, name in enumerate(header)}


def _float(x):
    try:
        return float(x)
    except ValueError:
        return np.nan  # string columns (ramp_steps, table_file)


def read_exocosim(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return _table(rows[0], rows[1:])


def read_ecos(path):
    """ecos: `iterations, time, comp::var[TYPE], …`."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = [h.strip().split("[")[0].replace("::", ".") for h in rows[0]]
    return _table(header, rows[1:])


def read_libcosim(directory):
    """libcosim: one `<instance>_<timestamp>.csv` per instance, `Time,StepCount,var,…`."""
    out = {}
    for path in glob.glob(f"{directory}/*.csv"):
        instance = re.match(r"(.+)_\d{8}_\d{6}_\d+\.csv", path.split("/")[-1]).group(1)
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        t = _table(rows[0], rows[1:])
        out["time"] = t["Time"]
        out.update({f"{instance}.{k}": v for k, v in t.items() if k not in ("Time", "StepCount")})
    return out


