"""Side by side with the other open SSP masters: ecos and libcosim vs exocosim.

    target/venv/bin/python benches/peers_vs_exocosim.py [--system sea-wall-chirp-ec45-spt1p]
        [--step 5e-4] [--stop 120] [--repeat 3] [--version fmi2]

The same `.ssp` archive (the generated `systems/<system>.ssd`, enumerations in integer form,
the same FMI 2 FMUs under `resources/`; `tests/python/interop_ssp.py`) runs in

- ecos (PyPI `ecospy` 0.7.2; CSV writer of every variable at every step),
- libcosim (PyPI `libcosimpy` 0.0.6; file observer: one CSV per instance, every step),
- exocosim `run` with `-o out.csv` (every output at every step), Gauss–Seidel (its
  default) and Jacobi (the peers' algorithm).

Each is timed as a whole process (start-up, unpacking, instantiation, the run, the CSV),
best of `repeat`; the peers' own in-process simulation time is printed too. The ratio is
the faster peer's whole-process time over exocosim's. Run it after `cargo xtask fmus` and
`cargo build --release -p exocosim-cli`, on an otherwise idle machine.

The exoskeleton systems run too (`--system exo-3dof-viscous-elastic --step 5e-4 --stop 10`):
their archive is flattened and the peers get the settled inputs for their first step
(`interop_ssp.settled_inputs`; `tests/python/test_interop.py` says why). Jacobi needs
0.5 ms there; at 1 ms the closed loop is unstable in every master.
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
TARGET = pathlib.Path(os.environ.get("EXOCOSIM_TARGET_DIR", ROOT / "target"))
sys.path.insert(0, str(ROOT / "tests" / "python"))

from interop_ssp import ECOS, LIBCOSIM, pack, run_peer, settled_inputs  # noqa: E402


def best(f, repeat):
    results = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        inner = f()
        results.append((time.perf_counter() - t0, inner))
    return min(results, key=lambda r: r[0])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--system", default="sea-wall-chirp-ec45-spt1p")
    ap.add_argument("--step", type=float, default=5e-4)
    ap.add_argument("--stop", type=float, default=120.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--version", default="fmi2", choices=["fmi2", "fmi3"])
    ap.add_argument("--exocosim", default=str(TARGET / "release" / "exocosim"))
    a = ap.parse_args()
    out = pathlib.Path(tempfile.mkdtemp())
    ssp = pack(ROOT / "systems" / f"{a.system}.ssd", TARGET / "fmus", a.version,
               out / f"{a.system}.ssp")
    # Systems whose start is not all zeros need the settled inputs in the peers.
    settle = settled_inputs(ssp, a.exocosim, a.step) if a.system.startswith("exo-") else None

    def peer(script, name):
        def run():
            target = out / name
            if name == "libcosim":
                target.mkdir(exist_ok=True)
                for f in target.iterdir():
                    f.unlink()
            return run_peer(script, ssp, a.step, a.stop, target, settle, timeout=None)
        return run

    def exocosim(algorithm):
        def run():
            subprocess.run([a.exocosim, "run", str(ssp), "--algorithm", algorithm,
                            "--step-size", str(a.step), "--stop-time", str(a.stop),
                            "-o", str(out / f"exocosim-{algorithm}.csv")],
                           check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return run

    steps = round(a.stop / a.step)
    rows = {}
    runs = []
    if a.version == "fmi2":
        runs.append(("libcosim 0.0.6 (libcosimpy)", peer(LIBCOSIM, "libcosim")))
    runs += [("ecos 0.7.2 (ecospy)", peer(ECOS, "ecos.csv")),
             ("exocosim gauss-seidel", exocosim("gauss-seidel")),
             ("exocosim jacobi", exocosim("jacobi"))]
    for name, f in runs:
        rows[name] = best(f, a.repeat)
    print(f"{a.system} ({a.version}): {steps} steps of {a.step} s, CSV of every step, best of {a.repeat}")
    for name, (wall, inner) in rows.items():
        extra = f"  (simulation alone {inner:.3f} s)" if inner is not None else ""
        print(f"  {name:30s} {wall:8.3f} s  {wall / steps * 1e6:6.2f} us/step{extra}")
    peers = [v[0] for k, v in rows.items() if not k.startswith("exocosim")]
    for algorithm in ("gauss-seidel", "jacobi"):
        exo = rows[f"exocosim {algorithm}"][0]
        print(f"  faster peer / exocosim {algorithm}: {min(peers) / exo:.1f}x")


if __name__ == "__main__":
    main()
