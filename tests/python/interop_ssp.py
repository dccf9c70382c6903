"""Packaging our SSP systems for the other open masters and reading their results.

Shared by `test_interop.py` and `benches/peers_vs_exocosim.py`:

- [`portable_ssd`]: a generated `systems/*.ssd` with its enumerations in integer form and
  FMU sources under `resources/` — ecos 0.7.2 throws on `ssv:Enumeration` values and
  libcosim 0.0.6 aborts on `ssc:Enumeration` connectors; both accept `ssv:Integer` /
  `ssc:Integer` (FMI 2 enumerations are integers on the wire). The item values come from
  the file's own `ssd:Enumerations`.
- [`pack`]: the `.ssp` archive (`SystemStructure.ssd` + `resources/<Model>.fmu`).
- `ECOS`, `LIBCOSIM`: runner scripts for a subprocess (libcosim aborts the process on input it
  cannot handle), printing the in-process simulation time.
- readers for the CSV files of exocosim, ecos and libcosim.
"""

import csv
import glob
import re
import subprocess
import sys
import zipfile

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


def pack(ssd_path, fmu_dir, version, out):
    """Writes the `.ssp` of `ssd_path` with the FMUs of `fmu_dir/version` to `out`."""
    text = ssd_path.read_text()
    ssd = portable_ssd(text)
    models = sorted(set(re.findall(r'source="resources/(\w+)\.fmu"', ssd)))
    assert models, ssd
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        for m in models:
            fmu = fmu_dir / version / f"{m}.fmu"
            if not fmu.exists():
                raise FileNotFoundError(f"{fmu} is missing: run `cargo xtask fmus`")
            z.write(fmu, f"resources/{m}.fmu")
    return out


ECOS = """
import sys, time
from ecospy import EcosSimulation, EcosLib
EcosLib.set_log_level("err")
ssp, h, stop, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
with EcosSimulation(step_size=h, ssp_path=ssp) as sim:
    sim.add_csv_writer(out)
    sim.init(parameter_set="default")  # the generator's common ParameterSet name
    t0 = time.perf_counter()
    sim.step_until(stop)
    print(time.perf_counter() - t0)
    sim.terminate()
"""

LIBCOSIM = """
import sys, time
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimLogging import log_output_level, CosimLogLevel
log_output_level(CosimLogLevel.ERROR)
ssp, h, stop, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
ex = CosimExecution.from_ssp_file(ssp, step_size=int(round(h * 1e9)))
ex.add_observer(CosimObserver.create_to_dir(out))
t0 = time.perf_counter()
assert ex.simulate_until(int(round(stop * 1e9)))
print(time.perf_counter() - t0)
"""


def run_peer(script, ssp, step, stop, out):
    """Runs a peer in a subprocess; returns its in-process simulation time [s]."""
    r = subprocess.run([sys.executable, "-c", script, str(ssp), str(step), str(stop), str(out)],
                       capture_output=True, text=True, timeout=300)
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


