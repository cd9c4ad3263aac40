"""The Gamebots client side: what the wire carries back into the in-diagram sensors' formats,
the lockstep extension (SYNC), and the MAXQ mission as a client process of a server process.

The last test runs ``usarsim_server.py`` and ``usarsim_maxq_client.py`` as two processes on a
two-row hall, twice (about 15 s of CPU: marked slow); the others are fast.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from scripts import usarsim_maxq_mission as mission
from systems.gamebots.lockstep import LockstepLink, is_sync, sync_message
from systems.gamebots.protocol import (fmt_vector, message, parse_line, pose_segments,
                                       range_values, to_wire_rpy, to_wire_xyz)
from systems.gamebots.server import CLOSE, CONNECT, LINE, LinkEvent
from systems.gamebots.socket_sensors import DriveSink, SocketSensors, drive_line
from systems.gamebots.wire_readings import (geo_mounts, message_pose, parse_ranges,
                                            victim_detections)
from systems.scan_points import pose_to_matrix
from systems.victim_sensor import decode_detections

POSE = np.array([2.1, -0.3, 0.112, 0.01, -0.02, 1.2])  # Drake frame


def _line(text: str) -> str:
    return text.removesuffix("\r\n")


def test_a_wire_pose_reads_back_as_the_drake_pose_to_the_written_decimals():
    line = message("SEN", [("Time", "1.000"), ("Type", "INS"), ("Name", "INS")]
                   + pose_segments(POSE[:3], POSE[3:]))
    np.testing.assert_allclose(message_pose(parse_line(_line(line))), POSE, atol=6e-4)


def test_wire_ranges_read_back_with_no_return_and_too_close_as_infinities():
    ranges = np.array([np.inf, 3.14159, 0.001, 6.2, 1.0])
    text = range_values(ranges, min_range=0.02, max_range=6.0)
    back = parse_ranges(text, num_rays=5, min_range=0.02, max_range=6.0)
    assert back[0] == math.inf and back[3] == math.inf and back[2] == -math.inf
    np.testing.assert_allclose(back[[1, 4]], [3.14, 1.0])
    with pytest.raises(ValueError, match="readings"):
        parse_ranges(text, num_rays=100, min_range=0.02, max_range=6.0)


def test_a_victsensor_message_reads_back_as_the_world_point_the_server_saw():
    mount = np.array([0.05, 0.0, 0.08])
    p_W = np.array([3.0, 0.2, 0.15])
    X = pose_to_matrix(POSE)
    p_S = X[:3, :3].T @ (p_W - POSE[:3]) - mount  # what GamebotsServer._victims writes
    line = message("SEN", [("Time", "4.050"), ("Type", "VictSensor"), ("Name", "VictSensor"),
                           ("PartName", "Victim"),
                           ("Location", fmt_vector(to_wire_xyz(p_S), 3)),
                           ("Orientation", "0,0,0"), ("Certainty", "0.70")])
    det = victim_detections(parse_line(_line(line)), POSE, mount_xyz=mount, size=2 + 7 * 4)
    when, found = decode_detections(det)
    assert when == pytest.approx(4.05) and len(found) == 1
    np.testing.assert_allclose([found[0][k] for k in "xyz"], p_W, atol=2e-3)
    assert found[0]["certainty"] == pytest.approx(0.7)
    assert found[0]["range"] == pytest.approx(np.linalg.norm(p_S), abs=2e-3)


def test_geo_mounts_give_the_scanner_frames_in_drake_axes():
    X = pose_to_matrix([0.1, 0.05, 0.19, 0.0, 0.0, math.pi / 2])  # a left-looking scanner
    rpy = to_wire_rpy([0.0, 0.0, math.pi / 2])
    line = message("GEO", [("Type", "RangeScanner"), ("Name", "ScannerLeft"),
                           ("Location", fmt_vector(to_wire_xyz(X[:3, 3]), 3)),
                           ("Orientation", fmt_vector(rpy, 4)), ("Mount", "HARD")])
    mounts = geo_mounts(parse_line(_line(line)))
    np.testing.assert_allclose(mounts["ScannerLeft"], X, atol=1e-4)


def test_socket_sensors_output_what_was_pushed_in_the_sensor_formats():
    sensors = SocketSensors(["robot1"], detection_size=30)
    context = sensors.CreateDefaultContext()
    head = [("Time", "0.040")]
    ranges = ",".join(["6.00"] * 99 + ["0.35"])
    lines = [message("SEN", head + [("Type", "INS"), ("Name", "INS")]
                     + pose_segments(POSE[:3], POSE[3:])),
             message("SEN", head + [("Type", "RangeScanner"), ("Name", "ScannerBack"),
                                    ("Resolution", "0.0212"), ("FOV", "2.0944"),
                                    ("Range", ranges)]),
             message("STA", head + [("Type", "GroundVehicle"), ("Battery", "100")]),
             "not a {message"]
    assert sensors.push(context, "robot1", [_line(x) for x in lines]) == 2
    np.testing.assert_allclose(sensors.GetOutputPort("robot1.ins_pose").Eval(context), POSE,
                               atol=6e-4)
    np.testing.assert_allclose(sensors.GetOutputPort("robot1.scan_pose").Eval(context), POSE,
                               atol=6e-4)
    back = sensors.GetOutputPort("robot1.ranges_back").Eval(context)
    assert np.isinf(back[:99]).all() and back[99] == pytest.approx(0.35)
    assert np.isinf(sensors.GetOutputPort("robot1.ranges_front").Eval(context)).all()


def test_the_drive_sink_sends_each_robots_wheel_speeds_as_drive():
    sent = []
    sink = DriveSink(["robot1", "robot2"], lambda robot, line: sent.append((robot, line)))
    context = sink.CreateDefaultContext()
    sink.GetInputPort("robot1.drive").FixValue(context, [1.5, -1.5])
    sink.GetInputPort("robot2.drive").FixValue(context, [0.0, 0.25])
    sink.ForcedPublish(context)
    assert sent == [("robot1", drive_line([1.5, -1.5])), ("robot2", drive_line([0.0, 0.25]))]
    assert sent[0][1] == "DRIVE {Left 1.5000} {Right -1.5000}\r\n"


class _ScriptedLink:
    """A link whose polls return scripted batches of events; records what was sent."""

    def __init__(self, batches):
        self.batches, self.sent = list(batches), []

    def poll(self, time):
        return self.batches.pop(0) if self.batches else []

    def wait_readable(self, timeout):
        pass

    def send(self, client, text):
        self.sent.append((client, text))


def test_lockstep_waits_for_the_opt_in_then_for_each_answer_and_hides_sync():
    inner = _ScriptedLink([
        [LinkEvent(CONNECT, 1)], [],
        [LinkEvent(LINE, 1, "INIT {ClassName P3AT} {Start Start1}"),
         LinkEvent(LINE, 1, "SYNC {Time 0}")],          # pump 0 returns here
        [LinkEvent(LINE, 1, "DRIVE {Left 1} {Right 1}")], [],
        [LinkEvent(LINE, 1, "sync {Time 0.02}")],       # pump 0.02 returns here
        [LinkEvent(CLOSE, 1, "closed")]])               # pump 0.04: the client left
    link = LockstepLink(inner, first_clients=1, timeout=5.0)
    first = link.poll(0.0)
    assert [e.kind for e in first] == [CONNECT, LINE] and link.synced == [1]
    assert inner.sent == []  # not synced before its opt-in
    second = link.poll(0.02)
    assert inner.sent == [(1, sync_message(0.02))] == [(1, "SYNC {Time 0.020}\r\n")]
    assert [e.text for e in second] == ["DRIVE {Left 1} {Right 1}"]
    third = link.poll(0.04)
    assert [e.kind for e in third] == [CLOSE] and link.synced == []
    assert link.poll(0.06) == []  # nobody holds the clock: the server runs on
    assert is_sync("SYNC") and not is_sync("SYNCHRONIZE {Time 1}")


def test_a_lockstep_client_that_does_not_answer_leaves_lockstep():
    inner = _ScriptedLink([[LinkEvent(CONNECT, 1), LinkEvent(LINE, 1, "SYNC")]])
    link = LockstepLink(inner, first_clients=1, timeout=0.05)
    link.poll(0.0)
    assert link.poll(0.02) == [] and link.synced == []


HALL = """name: socket_hall
cell_size: 0.6
wall_height: 0.5
floor: |
  ###########
  #1 . . . .#
  #         #
  #. . . . .#
  ###########
"""


@pytest.mark.slow
def test_the_maxq_client_process_explores_over_the_socket_the_same_way_twice(tmp_path):
    world = tmp_path / "hall.yaml"
    world.write_text(HALL)
    runs = []
    for k in range(2):
        out = tmp_path / f"socket{k}"
        metrics = mission.socket_mission(out, world=str(world), seed=0, robots=1,
                                         max_sim_time=6.0, policy=mission.DEFAULT_POLICY)
        runs.append((metrics, (out / "timeseries.csv").read_text()))
    metrics, series = runs[0]
    assert metrics["explored_fraction"] > 0.2
    run = metrics["executive"]["robot1"]
    assert run["outcomes"].get("SCAN:SCANNED", 0) >= 1
    assert run["outcomes"].get("FORWARD:MOVED", 0) >= 1  # it drove a cell over DRIVE
    assert metrics["sim_time_s"] == pytest.approx(6.05, abs=0.03)
    assert metrics["collisions"] == 0  # no contact reaches the wire
    # Lockstep: the same session twice, the same mission (time series and all).
    assert series == runs[1][1]
    assert json.dumps(metrics["executive"]) == json.dumps(runs[1][0]["executive"])
    rows = [line.split(",") for line in series.splitlines()[1:]]
    xs = [float(r[6]) for r in rows]  # robot1.truth_x: the server's ground truth
    assert max(xs) - min(xs) > 0.4
    assert Path(out / "metrics.json").exists()
