"""The Gamebots server in the diagram, end to end over loopback sockets with a plain client:
greeting, start poses, INIT in both forms, DRIVE forward and turning, the range scanner and the
victim sensor, two clients at once beside a misbehaving one, and a recorded session replayed to
the same trajectories. The simulator runs as fast as it can (no real time) one pump at a time;
between pumps the sockets are let settle (what was sent is in the receiving socket), so that
what each pump reads and what each client has received do not depend on the machine's load."""

import math
import time

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from diagrams.gamebots import GamebotsRunner, MakeGamebotsDiagram
from systems.gamebots.client import GamebotsClient
from systems.gamebots.protocol import parse_vector
from systems.gamebots.replay import RecordingLink, ReplayLink
from systems.gamebots.server import GamebotsListener
from systems.ins import Ins
from worlds.sdf import WALL_THICKNESS

# 9 x 3 cells of 0.6 m: robots 1 and 2 at the west end facing east, a victim three cells ahead
# of robot 1.
HALL = """name: gamebots_hall
cell_size: 0.6
wall_height: 0.5
floor: |
  ###################
  #1 . . . v . . . .#
  #                 #
  #. . . . . . . . .#
  #                 #
  #2 . . . . . . . .#
  ###################
"""
RADIUS = 0.11  # m, the P3AT's wheels
SETTLE_TIMEOUT = 10.0  # s of wall clock for loopback bytes to reach the other socket


@pytest.fixture(scope="module")
def hall(tmp_path_factory):
    path = tmp_path_factory.mktemp("gamebots") / "hall.yaml"
    path.write_text(HALL)
    return str(path)


class Session:
    """A diagram on a live listener, its runner, and helpers for the clients."""

    def __init__(self, world, *, pool=2):
        self.listener = GamebotsListener(0)
        self.link = RecordingLink(self.listener)
        self.gamebots = MakeGamebotsDiagram(world=world, link=self.link, pool_size=pool)
        self.runner = GamebotsRunner(self.gamebots, realtime_rate=0.0)
        self.clients = []

    def connect(self):
        client = GamebotsClient(self.listener.address)
        self.clients.append(client)
        return client

    def run(self, seconds):
        """Steps the runner for ``seconds`` of simulated time; before each pump the server's
        socket has what the clients sent, after it the clients read every reply."""
        steps = int(round(seconds / self.gamebots.server.config.pump_period))
        for _ in range(steps):
            for c in self.clients:
                assert c.wait_sent(SETTLE_TIMEOUT), "a client's lines did not reach the server"
            self.runner.step()
            self._receive_everything()

    def _receive_everything(self):
        end = time.monotonic() + SETTLE_TIMEOUT
        while self.listener.undelivered() and time.monotonic() < end:
            time.sleep(0.0005)
        assert self.listener.undelivered() == 0, "the server's replies did not reach the clients"
        for c in self.clients:
            c.receive()

    def close(self):
        for c in self.clients:
            c.close()
        self.link.close()


@pytest.fixture
def session(hall):
    s = Session(hall)
    yield s
    s.close()


def _truth(client):
    """(time, wire location, wire orientation) of the client's GroundTruth messages."""
    return [(float(m["Time"]), np.array(parse_vector(m["Location"], "L")),
             np.array(parse_vector(m["Orientation"], "O")))
            for m in client.messages("SEN", "GroundTruth")]


def test_greeting_start_poses_and_init_by_start_tag(session):
    c = session.connect()
    session.run(0.1)
    assert c.lines[0] == "NFO {Gametype BotDeathMatch} {Level gamebots_hall} {TimeLimit 0}"
    c.send("GETSTARTPOSES")
    session.run(0.1)
    poses = c.lines[1]
    assert poses.startswith("NFO {StartPoses 2} {Start1 0.300,-1.500,-0.112 0.0000,0.0000,"
                            "0.0000 Start2 0.300,-0.300,-0.112")
    c.send("INIT {ClassName USARBot.P3AT} {Start Start1}")
    session.run(0.5)
    (_, location, orientation), *_ = _truth(c)
    assert np.allclose(location[:2], [0.3, -1.5], atol=0.01)
    assert abs(orientation[2]) < 0.01
    ins = c.messages("SEN", "INS")
    assert ins and np.allclose(parse_vector(ins[0]["Location"], "L")[:2], [0.3, -1.5],
                               atol=0.01)
    sta = c.messages("STA", "GroundVehicle")
    assert sta == [] or int(sta[0]["Battery"]) > 0


def test_getgeo_and_getconf_give_the_models_dimensions_and_sensor_mounts(session):
    c = session.connect()
    c.send("GETGEO {Type Robot}")
    c.send("INIT {ClassName P3AT} {Name Surveyor} {Start Start2}")
    for line in ("GETGEO {Type Robot} {Name Surveyor}", "GETCONF {Type Robot}",
                 "GETGEO {Type RangeScanner}", "GETGEO {Type Actuator}",
                 "GETCONF {Type VictSensor} {Name VictSensor}"):
        c.send(line)
    session.run(0.1)
    assert c.messages("ERR")[0]["Reason"].startswith("GETGEO before INIT")
    (geo,) = c.messages("GEO", "GroundVehicle")
    assert geo["Name"] == "P3AT" and float(geo["WheelRadius"]) == 0.11
    assert float(geo["WheelSeparation"]) == 0.394 and float(geo["WheelBase"]) == 0.27
    length, width, height = parse_vector(geo["Dimensions"], "D")
    assert 0.45 < length < 0.55 and 0.44 < width < 0.52 and 0.2 < height < 0.3
    (conf,) = c.messages("CONF", "GroundVehicle")
    assert conf["SteeringType"] == "SkidSteered" and float(conf["MaxSpeed"]) == 0.704
    assert 12 < float(conf["Mass"]) < 15
    scanners = next(line for line in c.lines if line.startswith("GEO {Type RangeScanner}"))
    # Four mounts 0.19 m above the chassis origin (wire z down), the left one turned -pi/2.
    assert scanners.count("{Mount HARD}") == 4 and scanners.count("-0.190}") == 4
    assert "{Name ScannerLeft} {Location 0.000,0.000,-0.190} {Orientation 0.0000,0.0000," \
           "-1.5708}" in scanners
    assert c.messages("GEO", "Actuator") == [{"Type": "Actuator"}]
    assert c.messages("CONF", "VictSensor")[0]["Name"] == "VictSensor"
    c.send("GETGEO {Type Sensor}")
    session.run(0.1)
    every = next(line for line in c.lines if line.startswith("GEO {Type Sensor}"))
    assert every.count("{Mount HARD}") == 7


def test_drive_forward_10_s_moves_along_the_start_heading(session):
    c = session.connect()
    c.send("INIT {ClassName USARBot.P3AT} {Name Mover} {Start Start2}")  # a clear row
    session.run(0.3)
    c.send("DRIVE {Left 3.0} {Right 3.0}")
    session.run(0.1)
    t0, p0, _ = _truth(c)[-1]
    session.run(10.0)
    t1, p1, o1 = _truth(c)[-1]
    expected = 3.0 * RADIUS * (t1 - t0)
    # Along the start heading (wire +x), within the plant's slip and the wheels' spin-up.
    assert 0.85 * expected < p1[0] - p0[0] < 1.02 * expected
    assert abs(p1[1] - p0[1]) < 0.1 and abs(o1[2]) < 0.1
    # Normalized speeds: 0 stops the robot; and the drive stays in effect until the next.
    c.send("DRIVE {Left 0} {Right 0} {Normalized true}")
    session.run(1.0)
    _, p2, _ = _truth(c)[-1]
    session.run(0.6)
    _, p3, _ = _truth(c)[-1]
    assert np.linalg.norm(p3 - p2) < 0.01


def test_turn_in_place_right_is_positive_wire_yaw(session):
    c = session.connect()
    c.send("INIT {ClassName P3AT} {Location 2.7,-0.9,-0.112} {Rotation 0,0,0}")
    session.run(0.3)
    _, p0, o0 = _truth(c)[-1]
    c.send("DRIVE {Left 2} {Right -2}")  # left wheels forward: a right (clockwise) turn
    session.run(1.5)
    _, p1, o1 = _truth(c)[-1]
    assert o1[2] - o0[2] > 0.3
    assert np.linalg.norm(p1[:2] - p0[:2]) < 0.1


def test_the_range_scanners_see_the_walls_where_the_spec_puts_them(session):
    spec = session.gamebots.spec
    c = session.connect()
    c.send("INIT {ClassName P3AT} {Start Start1}")
    session.run(0.6)
    _, location, _ = _truth(c)[-1]
    scans = {m["Name"]: m for m in c.messages("SEN", "RangeScanner")}
    assert set(scans) == {"ScannerFront", "ScannerLeft", "ScannerBack", "ScannerRight"}
    front = [float(v) for v in scans["ScannerFront"]["Range"].split(",")]
    back = [float(v) for v in scans["ScannerBack"]["Range"].split(",")]
    fov, resolution = float(scans["ScannerFront"]["FOV"]), float(
        scans["ScannerFront"]["Resolution"])
    assert len(front) <= round(fov / resolution) + 1
    # The middle rays are horizontal (to 0.6 deg): the east and west boundary walls.
    east = spec.width * spec.cell_size - WALL_THICKNESS / 2 - location[0]
    west = location[0] - WALL_THICKNESS / 2
    mid = len(front) // 2
    assert front[mid] == pytest.approx(east, abs=0.03)
    assert back[mid] == pytest.approx(west, abs=0.02)


def test_a_victim_ahead_is_reported(session):
    c = session.connect()
    c.send("INIT {ClassName P3AT} {Start Start1}")
    session.run(3.0)
    found = [m for m in c.messages("SEN", "VictSensor") if "PartName" in m]
    assert found, c.messages("SEN", "VictSensor")
    x, y, z = parse_vector(found[-1]["Location"], "L")
    assert 1.2 < x < 2.4 and abs(y) < 0.4 and 0.0 < z < 0.35  # 1.8 m ahead, below the sensor
    assert "Orientation" in found[-1]


def _two_clients_and_a_rogue(s):
    a, b, rogue = s.connect(), s.connect(), s.connect()
    a.send("INIT {ClassName USARBot.P3AT} {Name A} {Start Start1}")
    b.send("INIT {ClassName USARBot.P3AT} {Name B} {Location 3.9,-0.3,-0.112} {Rotation 0,0,"
           f"{-math.pi / 2}}}")  # facing north: wire -y
    s.run(0.3)
    a.send("DRIVE {Left 3} {Right 3}")
    b.send("DRIVE {Left 30} {Right 30} {Normalized true}")
    for line in ("DRIVE {}", "INIT {ClassName P3AT} {Location}", "INIT {ClassName P3AT} "
                 "{Location a,b,c}", "HELLO", "GETGEO {Type Robot}"):
        rogue.send(line)
    rogue.send_raw(b"X" * (1 << 20) + b"\r\n")
    s.run(0.3)
    rogue.send_raw(b"INIT {ClassName P3AT} {Sta")
    rogue.close()
    s.clients.remove(rogue)
    s.run(1.5)
    return a, b, rogue


def test_two_clients_drive_two_robots_while_a_third_misbehaves(hall):
    s = Session(hall, pool=3)
    try:
        a, b, rogue = _two_clients_and_a_rogue(s)
        errors = [line for line in rogue.lines if line.startswith("ERR")]
        assert len(errors) == 6, rogue.lines
        (_, pa0, _), *_, (_, pa1, _) = _truth(a)
        (_, pb0, _), *_, (_, pb1, _) = _truth(b)
        assert pa1[0] - pa0[0] > 0.3 and abs(pa1[1] - pa0[1]) < 0.05  # east: wire +x
        assert pb0[1] - pb1[1] > 0.25 and abs(pb1[0] - pb0[0]) < 0.05  # north: wire -y
        assert s.gamebots.server.session(
            s.gamebots.server.GetMyContextFromRoot(s.runner.context)).robots[2].phase == 0
        # Replaying the recorded session gives the same trajectories, bit for bit.
        entries = list(s.link.entries)
        end = s.runner.context.get_time()
        live = {n: s.runner.pose(n) for n in ("robot1", "robot2")}
    finally:
        s.close()
    replay = ReplayLink(entries)
    g = MakeGamebotsDiagram(world=hall, link=replay, pool_size=3)
    runner = GamebotsRunner(g, realtime_rate=0.0)
    runner.run(duration=end)
    for name, pose in live.items():
        assert np.array_equal(runner.pose(name), pose)
    assert any(text.startswith("SEN {Time") for _, text in replay.sent)


def test_ins_reset_estimate_restarts_the_estimate_where_the_robot_was_put():
    ins = Ins()
    simulator = Simulator(ins)
    context = simulator.get_mutable_context()
    ins.get_input_port(0).FixValue(context, np.zeros(6))
    simulator.AdvanceTo(0.1)
    far = np.array([5.0, -20.0, 0.11, 0.0, 0.0, 1.0])  # the robot moved by hand
    ins.get_input_port(0).FixValue(context, far)
    ins.reset_estimate(context, far)
    simulator.AdvanceTo(0.2)
    # No motion since the reset: the estimate stays exactly there (integrating the jump would
    # add noise of 1 mm per sqrt(m) to it).
    assert np.array_equal(ins.get_output_port(0).Eval(context), far)
