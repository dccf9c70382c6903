"""Hostile inputs through the `exocosim` command line (issue 12): every case must end
with exit status 1 and one clear error line, quickly, without a crash (status 134 is the
stack-overflow abort this corpus used to trigger) and without leaving `exocosim-*`
unpack directories behind. The library-level half of the corpus is
`master/tests/hostile.rs`.

Big inputs are generated here; nothing large is checked in.
"""

import os
import subprocess
import zipfile

import pytest

from conftest import EXOCOSIM_BIN, ROOT

TIMEOUT = 20  # seconds; every case below finishes in well under one


def run_cli(args, tmp_path):
    """Runs exocosim with a private TMPDIR so leftovers can be counted."""
    tmpdir = tmp_path / "tmpdir"
    tmpdir.mkdir(exist_ok=True)
    env = dict(os.environ, TMPDIR=str(tmpdir))
    r = subprocess.run([str(EXOCOSIM_BIN), *map(str, args)], capture_output=True,
                       text=True, timeout=TIMEOUT, env=env)
    leftovers = [p.name for p in tmpdir.iterdir() if p.name.startswith("exocosim-")]
    return r, leftovers


def assert_clear_error(r, *needles):
    assert r.returncode == 1, (r.returncode, r.stderr)
    for n in needles:
        assert n in r.stderr, (n, r.stderr)


def counter_like_fmu(path, md_text, extra=()):
    """An FMU archive with the given modelDescription and extra (name, bytes) entries."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", md_text)
        for name, data in extra:
            z.writestr(name, data)


def motor_md():
    """The checked-in Motor modelDescription: a real one, no build needed."""
    return (ROOT / "modelDescriptions" / "fmi2" / "Motor.xml").read_text()


@pytest.mark.parametrize("command", ["info", "check", "run"])
def test_a_fifo_is_refused_without_blocking(tmp_path, command):
    for name in ["pipe.fmu", "pipe.ssd", "pipe.ssp"]:
        fifo = tmp_path / name
        os.mkfifo(fifo)
        r, _ = run_cli([command, fifo], tmp_path)
        assert_clear_error(r, "FIFO")


def test_dev_zero_is_refused(tmp_path):
    r, _ = run_cli(["info", "/dev/zero"], tmp_path)
    assert_clear_error(r, "character device")


def test_deep_xml_is_an_error_not_an_abort(tmp_path):
    md = motor_md().replace("<ModelVariables>",
                            "<VendorAnnotations>" + "<a>" * 30000 + "</a>" * 30000
                            + "</VendorAnnotations>\n<ModelVariables>", 1)
    fmu = tmp_path / "Deep.fmu"
    counter_like_fmu(fmu, md)
    for command in ["info", "run"]:
        r, leftovers = run_cli([command, fmu], tmp_path)
        assert_clear_error(r, "Deep.fmu/modelDescription.xml:", "deeper than 256")
        assert leftovers == []


def test_a_zip_bomb_is_refused_quickly_even_by_info(tmp_path):
    # 1 GiB of zeros compresses to ~1 MB; the entry is refused from the central directory.
    fmu = tmp_path / "Bomb.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", motor_md())
        with z.open("resources/zeros.bin", "w", force_zip64=True) as f:
            block = bytes(16 << 20)
            for _ in range(64):
                f.write(block)
    assert fmu.stat().st_size < 8 << 20
    for command in ["info", "run"]:
        r, leftovers = run_cli([command, fmu], tmp_path)
        assert_clear_error(r, "resources/zeros.bin", "decompression bomb")
        assert leftovers == []


def test_symlink_entries_are_refused_and_nothing_is_left_behind(tmp_path):
    fmu = tmp_path / "Link.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("resources/ok.txt", "fine")
        link = zipfile.ZipInfo("modelDescription.xml")
        link.external_attr = (0o120777 << 16)
        z.writestr(link, "/etc/passwd")
    for command in ["info", "run"]:
        r, leftovers = run_cli([command, fmu], tmp_path)
        assert_clear_error(r, "modelDescription.xml", "symbolic link")
        assert leftovers == []


@pytest.mark.parametrize("identifier", ["/abs/path/evil", "../../x"])
def test_a_model_identifier_with_a_path_is_refused(tmp_path, identifier):
    md = motor_md()
    ident = md.split('modelIdentifier="', 1)[1].split('"', 1)[0]
    fmu = tmp_path / "Evil.fmu"
    counter_like_fmu(fmu, md.replace(f'modelIdentifier="{ident}"',
                                     f'modelIdentifier="{identifier}"'))
    r, leftovers = run_cli(["info", fmu], tmp_path)
    assert_clear_error(r, f'modelIdentifier="{identifier}" is not allowed')
    assert leftovers == []


def test_an_undefined_unit_fails_check(tmp_path):
    md = motor_md().replace('unit="A"', 'unit="furlong"', 1)
    assert 'unit="furlong"' in md
    fmu = tmp_path / "Furlong.fmu"
    counter_like_fmu(fmu, md)
    r, _ = run_cli(["info", fmu], tmp_path)
    assert_clear_error(r, 'unit "furlong" is not defined')


# --- A crashing or hanging FMU through the command line (`run --isolate`) -----------------

def build_crasher(tmp_path):
    """Crasher.fmu (FMI 2.0, tests/hostile/c-fmus): misbehaves in fmi2DoStep from
    `crash_time` on, as its `mode` parameter says (1 segfault, 2 abort, 3 exit(3), 4 loop)."""
    c_fmus = ROOT / "tests" / "c-fmus"
    lib = tmp_path / "Crasher.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-std=c99", "-O1",
                    "-I", str(c_fmus / "include"), "-I", str(c_fmus / "fmi2"),
                    str(ROOT / "tests" / "hostile" / "c-fmus" / "Crasher.c"),
                    "-o", str(lib), "-lm"], check=True)
    fmu = tmp_path / "Crasher.fmu"
    counter_like_fmu(fmu, (ROOT / "tests" / "hostile" / "c-fmus" / "Crasher.xml").read_text(),
                     [("binaries/linux64/Crasher.so", lib.read_bytes())])
    return fmu


@pytest.mark.parametrize("mode,needle", [(1, "SIGSEGV"), (2, "SIGABRT"), (3, "exit"),
                                         (4, "--call-timeout")])
def test_an_isolated_crash_is_an_error_and_keeps_the_rows(tmp_path, mode, needle):
    fmu = build_crasher(tmp_path)
    out = tmp_path / "out.csv"
    r, leftovers = run_cli(["run", fmu, "--isolate", "--call-timeout", "2",
                            "--start-value", f"mode={mode}", "-o", out], tmp_path)
    assert_clear_error(r, "fmi2DoStep", needle)
    assert leftovers == []
    # The target was never written; the partial file holds every row before the crash.
    assert not out.exists()
    partial = tmp_path / "out.partial.csv"
    rows = partial.read_text().splitlines()
    assert rows[0].startswith("time")
    times = [float(line.split(",")[0]) for line in rows[1:]]
    assert times[0] == 0.0 and 0.45 <= times[-1] < 0.5 + 1e-9, times[-3:]


def test_the_same_crasher_without_a_crash_runs_identically_isolated(tmp_path):
    fmu = build_crasher(tmp_path)
    results = []
    for extra in [[], ["--isolate"]]:
        out = tmp_path / f"out{len(results)}.csv"
        r, _ = run_cli(["run", fmu, *extra, "-o", out], tmp_path)
        assert r.returncode == 0, r.stderr
        results.append(out.read_text())
    assert results[0] == results[1]


def test_pack_writes_an_ssp_that_runs_like_the_ssd(tmp_path):
    ssd = ROOT / "systems" / "sea_wall.ssd"
    ssp = tmp_path / "sea_wall.ssp"
    r, _ = run_cli(["pack", ssd, "-o", ssp], tmp_path)
    assert r.returncode == 0, r.stderr
    with zipfile.ZipFile(ssp) as z:
        names = z.namelist()
    assert "SystemStructure.ssd" in names
    assert any(n.startswith("resources/") and n.endswith(".fmu") for n in names), names
    r, _ = run_cli(["pack", ssd, "-o", ssp], tmp_path)
    assert_clear_error(r, "--force")
    rows = []
    for system in [ssd, ssp]:
        out = tmp_path / f"{system.suffix[1:]}.csv"
        r, _ = run_cli(["run", system, "--stop-time", "0.2", "-o", out], tmp_path)
        assert r.returncode == 0, r.stderr
        rows.append(out.read_text())
    assert rows[0] == rows[1]


def test_twin_is_mounted_and_names_a_bad_option(tmp_path):
    r, _ = run_cli(["twin", "--no-such-option"], tmp_path)
    assert_clear_error(r, "twin:", "--no-such-option")
