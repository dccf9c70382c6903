"""Hardware-in-the-loop gateway against independent CAN/CANopen stacks.

- python-can (udp_multicast) exchanges raw frames with the bench twin (`exocosim-twin`),
  IPv4 and IPv6: our msgpack datagrams must be exactly what python-can reads and writes;
- python-canopen as a CANopen master reads and writes the twin's SDOs (expedited,
  segmented, aborts) and brings a twin drive to Operation Enabled through CiA 402;
- the Gateway FMU (fmpy) drives the twin; a python-can listener decodes its frames;
- the Gateway FMU boots a drive emulated with python-canopen's LocalNode (not our twin).
"""

import os
import struct
import subprocess
import threading
import time

import can
import canopen
import pytest
from canopen.objectdictionary import ODArray, ODRecord, ODVariable, ObjectDictionary
from canopen.objectdictionary import datatypes as dt

from conftest import TARGET_DIR, fmu_path

TWIN = TARGET_DIR / "release" / "exocosim-twin"
GROUP = "239.74.163.2"
GROUP6 = "ff15:7079:7468:6f6e:6465:6d6f:6d63:6173"


@pytest.fixture
def twin(request):
    """Start exocosim-twin on the ports given by the test's `ports` marker."""
    port, extra = request.param
    if not TWIN.exists():
        pytest.fail(f"{TWIN} is missing: cargo build --release -p hw-gateway")
    group = GROUP6 if "ipv6" in extra else GROUP
    bus = f"udp:[{group}]:{port}" if ":" in group else f"udp:{group}:{port}"
    enc = f"udp:{GROUP}:{port + 1}"
    proc = subprocess.Popen([str(TWIN), "--bus", bus, "--encoder-bus", enc, "--duration", "60"],
                            stderr=subprocess.PIPE)
    time.sleep(0.3)
    assert proc.poll() is None, proc.stderr.read().decode()
    yield group, port
    proc.terminate()
    proc.wait(timeout=5)


def sdo_upload_raw(bus, node, index, sub, timeout=1.0):
    bus.send(can.Message(arbitration_id=0x600 + node, is_extended_id=False,
                         data=[0x40, index & 0xFF, index >> 8, sub, 0, 0, 0, 0]))
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = bus.recv(0.1)
        if m is not None and m.arbitration_id == 0x580 + node:
            return m
    raise AssertionError("no SDO response")


@pytest.mark.parametrize("twin", [(43313, "")], indirect=True)
def test_python_can_raw_sdo_ipv4(twin):
    group, port = twin
    with can.Bus(interface="udp_multicast", channel=group, port=port) as bus:
        m = sdo_upload_raw(bus, 1, 0x1000, 0)
        # A standard id (our datagram says is_extended_id = False explicitly).
        assert not m.is_extended_id and m.dlc == 8
        assert bytes(m.data) == bytes([0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00])


@pytest.mark.parametrize("twin", [(43343, "ipv6")], indirect=True)
def test_python_can_raw_sdo_ipv6(twin):
    group, port = twin
    with can.Bus(interface="udp_multicast", channel=group, port=port) as bus:
        m = sdo_upload_raw(bus, 2, 0x1018, 1)
        assert bytes(m.data[:4]) == bytes([0x43, 0x18, 0x10, 0x01])
        assert struct.unpack_from("<I", bytes(m.data), 4)[0] == 0xFB


def _od_402():
    od = ObjectDictionary()
    for index, name, t in [(0x1000, "Device type", dt.UNSIGNED32),
                           (0x1008, "Device name", dt.VISIBLE_STRING),
                           (0x1017, "Producer heartbeat time", dt.UNSIGNED16),
                           (0x6040, "Controlword", dt.UNSIGNED16),
                           (0x6041, "Statusword", dt.UNSIGNED16),
                           (0x6060, "Modes of operation", dt.INTEGER8),
                           (0x6061, "Modes of operation display", dt.INTEGER8),
                           (0x6064, "Position actual value", dt.INTEGER32),
                           (0x607A, "Target position", dt.INTEGER32),
                           (0x2222, "Missing", dt.UNSIGNED32)]:
        v = ODVariable(name, index, 0)
        v.data_type = t
        od.add_object(v)
    return od


@pytest.mark.parametrize("twin", [(43353, "")], indirect=True)
def test_python_canopen_master_drives_a_twin_node(twin):
    group, port = twin
    net = canopen.Network()
    net.connect(interface="udp_multicast", channel=group, port=port)
    try:
        node = canopen.BaseNode402(3, _od_402())
        net.add_node(node)
        assert node.sdo[0x1000].raw == 0x00020192
        assert node.sdo[0x1008].raw == "EPOS4 twin (exocosim)"  # segmented upload
        with pytest.raises(canopen.SdoAbortedError) as e:
            node.sdo[0x6041].raw = 0
        assert e.value.code == 0x06010002
        with pytest.raises(canopen.SdoAbortedError) as e:
            node.sdo[0x2222].raw
        assert e.value.code == 0x06020000
        node.sdo[0x6060].raw = 8
        assert node.sdo[0x6061].raw == 8
        node.sdo[0x1017].raw = 50
        node.nmt.send_command(0x01)
        node.nmt.wait_for_heartbeat(timeout=1.0)
        assert node.nmt.state == "OPERATIONAL"
        actual = node.sdo[0x6064].raw
        node.sdo[0x607A].raw = actual
        node.state = "OPERATION ENABLED"
        assert node.state == "OPERATION ENABLED"
        assert node.sdo[0x6041].raw & 0x1000  # CSP: drive follows the command value
        # TPDO1 synchronous (transmission type 1): a SYNC makes the twin publish it.
        node.sdo.download(0x1800, 2, b"\x01")
        seen = []
        net.subscribe(0x183, lambda cid, data, ts: seen.append(bytes(data)))
        net.sync.transmit()
        time.sleep(0.2)
        assert seen and struct.unpack("<Hi", seen[0])[0] & 0x6F == 0x27
        node.state = "QUICK STOP ACTIVE"
        assert node.state == "QUICK STOP ACTIVE"
    finally:
        net.disconnect()


class Listener:
    """Collects every frame of a python-can bus in a thread."""

    def __init__(self, group, port):
        self.bus = can.Bus(interface="udp_multicast", channel=group, port=port)
        self.frames = []
        self.stop = False
        self.t = threading.Thread(target=self.run, daemon=True)
        self.t.start()

    def run(self):
        while not self.stop:
            m = self.bus.recv(0.05)
            if m is not None:
                self.frames.append(m)

    def close(self):
        self.stop = True
        self.t.join()
        self.bus.shutdown()


def _simulate_gateway(version, drive, enc, stop_time, step, extra=None):
    from fmpy import simulate_fmu
    start = {"drive_transport": drive, "encoder_transport": enc}
    start.update(extra or {})
    outputs = ["fault", "fault_code", "drive_state_1", "drive_state_2", "drive_state_3",
               "target_position_1", "target_position_2", "target_position_3",
               "position_actual_1", "position_actual_2", "link_angle_2", "sensed_torque_1",
               "missed_deadlines", "drive_bus_load", "encoder_bus_load"]
    if (extra or {}).get("joints") == 1:
        outputs = ["fault", "fault_code", "drive_state_1", "target_position_1",
                   "position_actual_1", "gear_angle_1", "link_angle_1", "frames_rx"]
    return simulate_fmu(str(fmu_path(version, "Gateway")), start_time=0.0, stop_time=stop_time,
                        step_size=step, output_interval=step, start_values=start, output=outputs)


@pytest.mark.parametrize("twin", [(43323, "")], indirect=True)
@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
def test_gateway_fmu_drives_the_twin_and_python_can_decodes_its_frames(twin, version):
    group, port = twin
    lis = Listener(group, port)
    try:
        # The twin is another process on a shared 2-core host: it can be descheduled for a
        # few ms, so this run tolerates 50 missing cycles and 200 ms without RPDOs (the
        # default reactions are tested in hw-gateway/tests/gateway_twin_udp.rs).
        r = _simulate_gateway(version, f"udp:{group}:{port}", f"udp:{group}:{port + 1}", 1.5, 1e-3,
                              {"tpdo_missing_cycles": 50, "encoder_missing_cycles": 50,
                               "rpdo_deadline_ms": 200, "heartbeat_ms": 100})
        time.sleep(0.3)  # let the listener read the last datagrams (FreeInstance's stop)
    finally:
        lis.close()
    assert not r["fault"][-1], r["fault_code"][-1]
    for j in (1, 2, 3):
        assert r[f"drive_state_{j}"][-1] == 4  # operation enabled
    # theta_ctrl = 0 for every joint: joint 2's stops are 3..173 deg, so its target walks
    # from 88 deg at the rate limit (1.5 rad/s) to the lower stop + 2 deg margin, 5 deg.
    import math
    assert abs(r["target_position_2"][-1] - math.radians(5.0)) < 1e-9
    assert min(r["target_position_2"]) >= math.radians(3.0)
    assert abs(r["position_actual_2"][-1] - math.radians(5.0)) < math.radians(1.0)
    # 78.8 %: the 79.8 % budget of the default 20 ms heartbeats, with 100 ms ones (4 × 65
    # bits every 100 ms instead of every 20 ms).
    assert 0.785 < r["drive_bus_load"][-1] < 0.79 and 0.56 < r["encoder_bus_load"][-1] < 0.58
    # What the gateway put on the bus, decoded by python-can.
    ids = {m.arbitration_id for m in lis.frames}
    assert {0x000, 0x080, 0x601, 0x602, 0x603, 0x201, 0x202, 0x203, 0x77E} <= ids
    assert all(not m.is_extended_id for m in lis.frames)
    nmt = [bytes(m.data) for m in lis.frames if m.arbitration_id == 0]
    assert nmt[0] == b"\x82\x00" and b"\x01\x01" in nmt
    sdo = [bytes(m.data) for m in lis.frames if m.arbitration_id == 0x602]
    assert bytes([0x2F, 0x60, 0x60, 0x00, 0x08, 0, 0, 0]) in sdo  # 0x6060 = 8 (CSP)
    assert bytes([0x23, 0x06, 0x10, 0x00]) + struct.pack("<I", 1000) in sdo  # 0x1006 = 1 ms
    lo, hi = (round(math.radians(a) * 819200 / (2 * math.pi)) for a in (3.0, 173.0))
    assert bytes([0x23, 0x7D, 0x60, 0x01]) + struct.pack("<i", lo) in sdo
    rpdo = [struct.unpack("<Hi", bytes(m.data)) for m in lis.frames if m.arbitration_id == 0x202]
    cws = [c for c, _ in rpdo]
    # Walk-up 0x0006 -> 0x0007 -> 0x000F, then CSP cycles.
    walk = [c for i, c in enumerate(cws[:20]) if i == 0 or c != cws[i - 1]]
    assert walk[walk.index(0x0006):walk.index(0x0006) + 3] == [0x0006, 0x0007, 0x000F], walk
    assert cws.count(0x000F) > 1000
    assert all(lo <= t <= hi for _, t in rpdo)  # never a target outside the stops
    assert all(m.dlc == 0 for m in lis.frames if m.arbitration_id == 0x080)


def _local_drive_od(node_id):
    """An object dictionary with every object the gateway configures."""
    od = ObjectDictionary()

    def var(index, sub, name, t, value):
        v = ODVariable(name, index, sub)
        v.data_type = t
        v.default = value
        v.value = value
        return v

    simple = [(0x1000, dt.UNSIGNED32, 0x00020192), (0x1006, dt.UNSIGNED32, 0),
              (0x1017, dt.UNSIGNED16, 0), (0x6040, dt.UNSIGNED16, 0), (0x6041, dt.UNSIGNED16, 0x0250),
              (0x605A, dt.INTEGER16, 0), (0x6060, dt.INTEGER8, 0), (0x6061, dt.INTEGER8, 0),
              (0x6064, dt.INTEGER32, 0), (0x6065, dt.UNSIGNED32, 0), (0x607A, dt.INTEGER32, 0)]
    for index, t, v in simple:
        od.add_object(var(index, 0, f"obj{index:04X}", t, v))
    records = {
        0x1016: [(1, dt.UNSIGNED32)],
        0x607D: [(1, dt.INTEGER32), (2, dt.INTEGER32)],
        0x60C2: [(1, dt.UNSIGNED8), (2, dt.INTEGER8)],
        0x1400: [(1, dt.UNSIGNED32), (2, dt.UNSIGNED8), (5, dt.UNSIGNED16)],
        0x1800: [(1, dt.UNSIGNED32), (2, dt.UNSIGNED8)],
        0x1801: [(1, dt.UNSIGNED32), (2, dt.UNSIGNED8)],
        0x1600: [(0, dt.UNSIGNED8), (1, dt.UNSIGNED32), (2, dt.UNSIGNED32)],
        0x1A00: [(0, dt.UNSIGNED8), (1, dt.UNSIGNED32), (2, dt.UNSIGNED32)],
        0x1A01: [(0, dt.UNSIGNED8), (1, dt.UNSIGNED32), (2, dt.UNSIGNED32), (3, dt.UNSIGNED32)],
    }
    for index, subs in records.items():
        rec = ODRecord(f"rec{index:04X}", index)
        if 0 not in [s for s, _ in subs]:
            rec.add_member(var(index, 0, "count", dt.UNSIGNED8, max(s for s, _ in subs)))
        for s, t in subs:
            rec.add_member(var(index, s, f"sub{s}", t, 0))
        od.add_object(rec)
    return od


class LocalDrive:
    """A CiA 402 CSP drive written here on python-canopen's LocalNode (not our twin)."""

    def __init__(self, net, enc_bus, node_id, angle):
        self.net, self.enc, self.id = net, enc_bus, node_id
        self.node = canopen.LocalNode(node_id, _local_drive_od(node_id))
        net.add_node(self.node)
        self.state = 0x0250  # switch on disabled
        self.position = round(angle * 819200 / (2 * 3.141592653589793))
        self.target = self.position
        self.pending = None
        self.syncs = 0
        net.subscribe(0x000, self.on_nmt)
        net.subscribe(0x080, self.on_sync)
        net.subscribe(0x200 + node_id, self.on_rpdo)
        self.node.add_read_callback(self.on_read)

    def on_read(self, index, subindex, od):
        if index == 0x6041:
            return self.state
        if index == 0x6064:
            return self.position
        if index == 0x6061:
            return self.node.sdo[0x6060].raw

    def on_nmt(self, cid, data, ts):
        cmd, target = data[0], data[1]
        if target in (0, self.id) and cmd in (0x81, 0x82):
            self.node.nmt.send_command(0x82)  # -> initialising: boot-up message
            self.node.nmt.send_command(0x80)  # -> pre-operational

    def on_rpdo(self, cid, data, ts):
        self.pending = struct.unpack("<Hi", bytes(data))

    def apply(self, cw):
        s = self.state & 0x6F
        if (self.state & 0x4F) == 0x40 and (cw & 0x87) == 0x06:
            self.state = 0x0231
        elif s == 0x21 and (cw & 0x8F) == 0x07:
            self.state = 0x0233
        elif s in (0x21, 0x23) and (cw & 0x8F) == 0x0F:
            self.state = 0x1237
        elif s == 0x27 and (cw & 0x86) == 0x02:
            self.state = 0x0217

    def on_sync(self, cid, data, ts):
        if self.node.nmt.state != "OPERATIONAL":
            return
        self.syncs += 1
        if self.pending:
            cw, target = self.pending
            self.apply(cw)
            if self.state & 0x6F == 0x27:
                self.target = target
        self.position = self.target  # an ideal position loop
        self.net.send_message(0x180 + self.id, struct.pack("<Hi", self.state, self.position))
        if self.syncs % max(1, self.node.sdo[0x1801][2].raw) == 0:
            self.net.send_message(0x280 + self.id, struct.pack("<ihh", 0, 0, 0))
        ticks = round(self.position / 819200 * (1 << 20)) % (1 << 20)
        self.enc.send(can.Message(arbitration_id=0x110, is_extended_id=False,
                                  data=struct.pack("<I", ticks)[:3] + b"\x03"))
        self.enc.send(can.Message(arbitration_id=0x111, is_extended_id=False,
                                  data=struct.pack("<I", (-ticks) % (1 << 20))[:3] + b"\x03"))


@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
def test_gateway_fmu_boots_a_python_canopen_local_node_drive(version):
    port = 43333 if version == "fmi2" else 43363
    net = canopen.Network()
    net.connect(interface="udp_multicast", channel=GROUP, port=port)
    enc = can.Bus(interface="udp_multicast", channel=GROUP, port=port + 1)
    try:
        drive = LocalDrive(net, enc, 5, 0.1)
        # 10 ms cycle: the Python emulation usually answers in well under 8 ms; on a loaded
        # CI host its threads can stall for tens of ms, so the missing-frame watchdogs get
        # 20 cycles here (their N = 3 reaction is tested in Rust against the twin).
        r = _simulate_gateway(version, f"udp:{GROUP}:{port}", f"udp:{GROUP}:{port + 1}", 0.5, 0.01,
                              {"joints": 1, "node_ids": "5", "cycle": 0.01, "theta_ctrl_1": 0.2,
                               "tpdo_missing_cycles": 20, "encoder_missing_cycles": 20})
    finally:
        net.disconnect()
        enc.shutdown()
    od = drive.node.sdo
    assert od[0x6060].raw == 8 and od[0x1006].raw == 10000
    assert od[0x60C2][1].raw == 10 and od[0x60C2][2].raw == -3
    assert od[0x1A00][1].raw == 0x60410010 and od[0x1A00][2].raw == 0x60640020
    assert od[0x1600][2].raw == 0x607A0020 and od[0x1400][1].raw == 0x205
    assert od[0x1016][1].raw == (0x7E << 16) | 60
    assert not r["fault"][-1], r["fault_code"][-1]
    assert r["drive_state_1"][-1] == 4
    # From 0.1 rad towards theta_ctrl = 0.2 rad at 1.5 rad/s: reached within 0.1 s.
    assert abs(r["target_position_1"][-1] - 0.2) < 1e-9
    assert abs(r["gear_angle_1"][-1] - 0.2) < 1e-4 and abs(r["link_angle_1"][-1] - 0.2) < 1e-4
