"""Result files against the standard `mcap` Python reader: compressed MCAP of a run killed
with SIGKILL at random points, made whole by `exocosim recover`; results never destroyed
(partial files, inputs refused, paths checked before the run); the Foxglove view's link
frames against the Kinematics FMU's own forward kinematics.
"""

import csv
import math
import random
import signal
import subprocess
import time

import numpy as np
import pytest
from conftest import EXOCOSIM_BIN, ROOT, fmu_path
from mcap_messages import read_messages

CHIRP = ROOT / "systems" / "sea-wall-chirp-ec45-spt1p.ssd"
SEA_WALL = ROOT / "systems" / "sea_wall.ssd"
ARM_VIEW = ROOT / "systems" / "views" / "arm-3dof.toml"


def exocosim(*args, check=True):
    if not EXOCOSIM_BIN.exists():
        pytest.fail(f"{EXOCOSIM_BIN} is missing: build the exocosim CLI first")
    r = subprocess.run([str(EXOCOSIM_BIN), *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        pytest.fail(f"exocosim {' '.join(map(str, args))} failed:\n{r.stderr}")
    return r


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def indexed_messages(path):
    """Every message through the standard reader (summary, chunk indexes, time order),
    CDR decoded by mcap-ros2-support (see mcap_messages.py)."""
    return read_messages(path)


def test_mcap_of_the_chirp_is_lz4_compressed_and_agrees_with_csv(tmp_path):
    csv_out, mcap_out = tmp_path / "chirp.csv", tmp_path / "chirp.mcap"
    exocosim("run", CHIRP, "--stop-time", "5", "-o", csv_out, "-o", mcap_out, "--quiet")
    names, rows = read_csv(csv_out)
    msgs, summary = indexed_messages(mcap_out)
    # lz4 frames, decompressed by the reader through the `lz4` package.
    assert {c.compression for c in summary.chunk_indexes} == {"lz4"}
    for ch in summary.channels.values():
        assert ch.message_encoding == "cdr", ch.topic
        assert summary.schemas[ch.schema_id].encoding == "ros2msg"
        assert summary.schemas[ch.schema_id].name.startswith("exocosim_msgs/msg/")
    by_topic = {}
    for topic, log_time, m in msgs:
        by_topic.setdefault(topic, []).append((log_time, m))
    assert set(by_topic) == {n.split(".", 1)[0] for n in names[1:]}
    # Every message, decoded by mcap-ros2-support, equals its CSV row bit for bit.
    data = np.array(rows, dtype=float)
    for topic, ms in by_topic.items():
        assert len(ms) == len(rows), topic
        cols = [(i, n.split(".", 1)[1]) for i, n in enumerate(names) if n.startswith(topic + ".")]
        assert len(ms[0][1]) == len(cols) + 1, (topic, sorted(ms[0][1]))
        for k, (log_time, m) in enumerate(ms):
            assert m["time"] == data[k, 0] and log_time == round(data[k, 0] * 1e9)
            got = [float(m[var]) for _, var in cols]
            assert got == [data[k, i] for i, _ in cols], (topic, k)
        booleans = [var for _, var in cols if isinstance(ms[0][1][var], bool)]
        for k in (0, len(rows) - 1):
            for i, var in cols:
                if var in booleans:
                    assert ms[k][1][var] == (rows[k][i] in ("1", "true"))
    # Compressed MCAP is smaller than the CSV of the same rows (it was 2.3x larger before).
    assert mcap_out.stat().st_size < csv_out.stat().st_size


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_a_run_killed_at_a_random_point_is_recovered_and_read_by_the_standard_reader(tmp_path, seed):
    delay = random.Random(seed).uniform(0.2, 3.0)
    csv_out, mcap_out = tmp_path / "run.csv", tmp_path / "run.mcap"
    proc = subprocess.Popen([str(EXOCOSIM_BIN), "run", str(SEA_WALL), "--step-size", "1e-3",
                             "--stop-time", "600", "--real-time", "20",
                             "-o", str(csv_out), "-o", str(mcap_out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(delay)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    # The targets were never created; the results so far are in the partial files.
    assert not csv_out.exists() and not mcap_out.exists()
    partial_csv, partial_mcap = tmp_path / "run.partial.csv", tmp_path / "run.partial.mcap"
    assert partial_mcap.exists() and partial_csv.exists()
    if partial_mcap.stat().st_size == 0:
        pytest.skip(f"killed after {delay:.2f} s, before the MCAP file was started")
    r = exocosim("recover", partial_mcap)
    assert "recovered" in r.stdout, r.stdout
    msgs, summary = indexed_messages(partial_mcap)
    assert summary.statistics.message_count == len(msgs)
    names, rows = read_csv(partial_csv)
    assert all(len(row) == len(names) for row in rows), "a partial CSV row"
    # Same rows in both files wherever both have them, in time order per channel.
    csv_by_time = {float(row[0]): row for row in rows}
    topics = {t for t, _, _ in msgs}
    assert topics == {n.split(".", 1)[0] for n in names[1:]}
    checked = 0
    for topic in topics:
        ms = [m for t, _, m in msgs if t == topic]
        times = [m["time"] for m in ms]
        assert times == sorted(times) and len(set(times)) == len(times)
        assert times[:3] == [0.0, 0.001, 0.002][: len(times[:3])]
        cols = [(i, n.split(".", 1)[1]) for i, n in enumerate(names) if n.startswith(topic + ".")]
        for m in ms[:: max(1, len(ms) // 50)]:
            row = csv_by_time.get(m["time"])
            if row is None:
                continue
            for i, var in cols:
                v = m[var]
                if not isinstance(v, bool):
                    assert v == float(row[i]), (topic, var, m["time"])
                    checked += 1
    # The run lived `delay` s at 20x real time with 1 ms steps: the files lag by at most
    # the one-second flush interval (20 000 rows), so they hold most of what was simulated.
    simulated_rows = delay * 20 * 1000
    mcap_rows = len([1 for t, _, _ in msgs if t == "motor"])
    assert mcap_rows >= simulated_rows - 20_000 - 4000, (mcap_rows, simulated_rows)
    if delay > 1.5:
        assert mcap_rows > 0 and checked > 0


def test_recover_refuses_a_file_that_is_not_mcap(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file")
    r = exocosim("recover", junk, check=False)
    assert r.returncode == 1
    assert "junk.mcap" in r.stderr and "not an MCAP" in r.stderr
    assert junk.read_bytes() == b"not an mcap file"


def test_an_output_that_is_an_input_of_the_run_is_refused(tmp_path):
    signals = tmp_path / "signals.csv"
    signals.write_text("time,motor.current_command\n0,0\n0.5,1\n")
    before = signals.read_bytes()
    r = exocosim("run", SEA_WALL, "--stop-time", "0.1", "--input", signals, "-o", signals,
                 check=False)
    assert r.returncode == 1
    assert "input of this run" in r.stderr, r.stderr
    assert signals.read_bytes() == before
    r = exocosim("run", SEA_WALL, "--stop-time", "0.1", "-o", SEA_WALL.with_suffix(".csv"),
                 "-o", tmp_path / "a.csv", "-o", tmp_path / "./a.csv", check=False)
    assert r.returncode == 1 and "same file" in r.stderr, r.stderr


def test_an_unwritable_output_is_found_before_the_run_and_touches_nothing(tmp_path):
    first = tmp_path / "first.csv"
    first.write_text("earlier result\n")
    r = exocosim("run", SEA_WALL, "--stop-time", "0.1", "-o", first,
                 "-o", tmp_path / "missing-dir" / "b.mcap", check=False)
    assert r.returncode == 1
    assert "missing-dir" in r.stderr, r.stderr
    assert first.read_text() == "earlier result\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["first.csv"]


def test_a_failing_run_keeps_the_earlier_result_and_says_where_the_partial_one_is(tmp_path):
    out = tmp_path / "out.csv"
    exocosim("run", SEA_WALL, "--stop-time", "0.2", "-o", out, "--quiet")
    earlier = out.read_bytes()
    # A NaN driven into the motor at 0.1 s is refused by the FMU: an error mid-run.
    bad = tmp_path / "bad.csv"
    bad.write_text("time,motor.current_command\n0,0.5\n0.1,0.5\n0.1005,nan\n")
    r = exocosim("run", SEA_WALL, "--stop-time", "0.2", "--input", bad,
                 "--input-interpolation", "hold", "-o", out, "-o", tmp_path / "out.mcap",
                 check=False)
    assert r.returncode == 1, r.stderr
    assert out.read_bytes() == earlier, "the earlier result was replaced"
    assert not (tmp_path / "out.mcap").exists()
    partial = tmp_path / "out.partial.csv"
    assert str(partial) in r.stderr, r.stderr
    names, rows = read_csv(partial)
    assert 50 < len(rows) < 150, len(rows)
    # The partial MCAP was closed properly: summary and footer, readable as it is.
    msgs, _ = indexed_messages(tmp_path / "out.partial.mcap")
    assert len([1 for t, _, _ in msgs if t == "motor"]) == len(rows)


def test_existing_results_are_replaced_by_default_and_refused_with_no_overwrite(tmp_path):
    out = tmp_path / "out.csv"
    out.write_text("old\n")
    r = exocosim("run", SEA_WALL, "--stop-time", "0.1", "-o", out, "--no-overwrite", check=False)
    assert r.returncode == 1 and "exists" in r.stderr, r.stderr
    assert out.read_text() == "old\n"
    exocosim("run", SEA_WALL, "--stop-time", "0.1", "-o", out, "--quiet")
    names, rows = read_csv(out)
    assert names[0] == "time" and len(rows) == 101
    assert not (tmp_path / "out.partial.csv").exists()


def test_a_nan_time_row_in_an_input_csv_is_refused_naming_file_and_line(tmp_path):
    bad = tmp_path / "nan-time.csv"
    bad.write_text("time,motor.current_command\n0,0\nnan,1\n0.2,1\n")
    r = exocosim("run", SEA_WALL, "--stop-time", "0.1", "--input", bad, check=False)
    assert r.returncode == 1
    assert "nan-time.csv" in r.stderr and "line 3" in r.stderr, r.stderr


def quat_rotate(q, v):
    x, y, z, w = q
    u = np.array([x, y, z])
    v = np.asarray(v, dtype=float)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def test_the_arm_view_frames_agree_with_the_kinematics_fmu(tmp_path):
    """The view spec's hand frame, composed from the /tf messages as Foxglove does, lands
    where the Kinematics FMU (crates/kinematics chain FK) puts the end effector."""
    fmu = fmu_path("fmi2", "Kinematics")
    signals = tmp_path / "q.csv"
    ts = np.linspace(0.0, 1.0, 11)
    with open(signals, "w") as f:
        f.write("time,Kinematics.q1,Kinematics.q2,Kinematics.q3\n")
        for t in ts:
            f.write(f"{t},{-0.5 + 0.8 * t},{0.4 + 1.5 * t},{-0.3 + 1.2 * t}\n")
    out = tmp_path / "arm.mcap"
    exocosim("run", fmu, "--stop-time", "1", "--step-size", "0.01", "--input", signals,
             "--start-value", "Kinematics.chain=3", "--log-inputs", "--view", ARM_VIEW,
             "-o", out, "--quiet")
    msgs, summary = indexed_messages(out)
    schemas = {ch.topic: summary.schemas[ch.schema_id].name for ch in summary.channels.values()}
    assert schemas["/tf"] == "foxglove.FrameTransforms"
    assert schemas["/scene"] == "foxglove.SceneUpdate"
    tf = [m for t, _, m in msgs if t == "/tf"]
    kin = [m for t, _, m in msgs if t == "Kinematics"]
    assert len(tf) == len(kin) == 101
    worst = 0.0
    for frames, k in zip(tf, kin):
        world = {"world": ((0.0, 0.0, 0.0, 1.0), np.zeros(3))}
        for tr in frames["transforms"]:
            q0, p0 = world[tr["parent_frame_id"]]
            r = tr["rotation"]
            q = (r["x"], r["y"], r["z"], r["w"])
            p = np.array([tr["translation"][c] for c in "xyz"])
            world[tr["child_frame_id"]] = (quat_mul(q0, q), p0 + quat_rotate(q0, p))
        hand = world["hand"][1]
        worst = max(worst, float(np.max(np.abs(hand - [k["x"], k["y"], k["z"]]))))
    assert worst < 1e-9, worst
    scene = [m for t, _, m in msgs if t == "/scene"]
    assert len(scene) == 3  # every 0.5 s of simulation time: at 0, 0.5 and 1
    assert {e["frame_id"] for e in scene[0]["entities"]} >= {"link1", "upper_arm", "hand"}
    js = [m for t, _, m in msgs if t == "/arm/joint_states"]
    assert js[50]["name"] == ["q1", "q2", "q3"]
    for k in (0, 50, 100):
        assert js[k]["position"] == [kin[k]["q1"], kin[k]["q2"], kin[k]["q3"]]
        assert js[k]["velocity"] == []  # no joint maps one: empty, as ROS leaves it
    assert summary.schemas[[c for c in summary.channels.values()
                            if c.topic == "/arm/joint_states"][0].schema_id].name \
        == "sensor_msgs/msg/JointState"
    # The recorded joint angles follow the input table (the row at t shows the value the
    # FMU stepped with, i.e. the table's value at t - h).
    assert math.isclose(js[50]["position"][0], -0.5 + 0.8 * 0.49, abs_tol=1e-12)


def test_the_exoskeleton_view_moves_with_the_closed_loop_arm(tmp_path):
    """The main job's view (systems/views/exoskeleton-3dof.toml) on the closed 3-dof loop:
    the hand frame composed from /tf lands on ArmDynamics' own end-effector position, and
    the controller signals are typed messages on their own topics."""
    out = tmp_path / "exo.mcap"
    exocosim("run", ROOT / "systems" / "exo-3dof-viscous-elastic.ssd", "--stop-time", "0.3",
             "--view", ROOT / "systems" / "views" / "exoskeleton-3dof.toml", "-o", out,
             "--quiet")
    msgs, summary = indexed_messages(out)
    topics = {ch.topic for ch in summary.channels.values()}
    assert {"/tf", "/scene", "/arm/joint_states", "/admittance/theta_dyn",
            "/admittance/user_torque"} <= topics
    tf = [(lt, m) for t, lt, m in msgs if t == "/tf"]
    arm = [m for t, _, m in msgs if t == "arm"]
    arm_at = {lt: m for t, lt, m in msgs if t == "arm"}
    # Every output at every 1 ms row; the frames every 10 ms (frame_period's default).
    assert len(arm) == 301 and len(tf) == 31
    assert [lt for lt, _ in tf] == [k * 10_000_000 for k in range(31)]
    worst = 0.0
    for lt, frames in tf:
        a = arm_at[lt]
        world = {"world": ((0.0, 0.0, 0.0, 1.0), np.zeros(3))}
        for tr in frames["transforms"]:
            q0, p0 = world[tr["parent_frame_id"]]
            r = tr["rotation"]
            q = (r["x"], r["y"], r["z"], r["w"])
            p = np.array([tr["translation"][c] for c in "xyz"])
            world[tr["child_frame_id"]] = (quat_mul(q0, q), p0 + quat_rotate(q0, p))
        worst = max(worst, float(np.max(np.abs(world["hand"][1] - [a["x"], a["y"], a["z"]]))))
    assert worst < 1e-9, worst
    js = [m for t, _, m in msgs if t == "/arm/joint_states"]
    assert len(js) == len(arm)
    assert js[-1]["velocity"] == [arm[-1]["qd1"], arm[-1]["qd2"], arm[-1]["qd3"]]
    stamp = js[-1]["header"]["stamp"]
    assert stamp["sec"] * 1_000_000_000 + stamp["nanosec"] == 300_000_000
    theta = [m for t, _, m in msgs if t == "/admittance/theta_dyn"]
    adm = [m for t, _, m in msgs if t == "admittance"]
    assert [m["q2"] for m in theta] == [m["theta_dyn_2"] for m in adm]
