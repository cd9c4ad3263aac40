"""The Gamebots protocol and session without Drake or sockets: parsing, formatting, the frame
conversion both ways, and what each command does to the session. Fast."""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from systems.gamebots.protocol import (EOL, ProtocolError, error_message, fmt, from_wire_rpy,
                                       from_wire_xyz, greeting, parse_line, parse_vector,
                                       range_values, start_poses, to_wire_rpy, to_wire_xyz)
from systems.gamebots.replay import RecordingLink, ReplayLink
from systems.gamebots.server import CLOSE, CONNECT, LINE, OVERLONG, LinkEvent
from systems.gamebots.session import (Phase, RobotSlot, SessionInfo, SessionState,
                                      handle_event)

P = np.diag([1.0, -1.0, -1.0])
INFO = SessionInfo(level="hall", starts=(("Start1", (0.3, 0.9, 0.112), (0.0, 0.0, 0.0)),
                                         ("Start2", (0.3, 0.3, 0.112), (0.0, 0.0, math.pi / 2))),
                   max_wheel_speed=6.4, conf={"ROBOT": "CONF {Type GroundVehicle}\r\n"},
                   geo={"ROBOT": "GEO {Type GroundVehicle}\r\n", "ACTUATOR": "GEO {Type Actuator}"
                        "\r\n"}, names={"ROBOT": ("P3AT",), "ACTUATOR": ()})


def test_parse_line_keys_values_and_spaces_in_values():
    c = parse_line("INIT {ClassName USARBot.P3AT} {Location 1.0, 2.5, -0.1} {Name  Bot one}")
    assert c.name == "INIT"
    assert c.get("classname") == "USARBot.P3AT"
    assert parse_vector(c.get("Location"), "Location") == (1.0, 2.5, -0.1)
    assert c.get("Name") == "Bot one"
    assert parse_line("drive{Left 1}{Right 2}").args == (("Left", "1"), ("Right", "2"))
    assert parse_line("GETSTARTPOSES").args == ()


@pytest.mark.parametrize("line", ["", "   ", "DRIVE {}", "DRIVE {Left 1", "DRIVE Left 1}",
                                  "DRIVE {Left {1}}", "{Left 1}", "DRIVE {Left 1} junk",
                                  "DRIVE {Left 1}}"],
                         ids=["empty", "blank", "empty-braces", "unclosed", "no-open",
                              "nested", "no-command", "text-outside", "extra-close"])
def test_malformed_lines_raise_protocol_errors(line):
    with pytest.raises(ProtocolError):
        parse_line(line)


@pytest.mark.parametrize("text", ["1,2", "1,2,3,4", "a,b,c", "1;2;3", "nan,0,0", "1,2,inf", ""])
def test_bad_vectors_are_refused(text):
    with pytest.raises(ProtocolError):
        parse_vector(text, "Location")


def test_numbers_use_a_dot_and_messages_end_in_crlf():
    assert fmt(-0.0001, 3) == "0.000" and fmt(1.23456, 2) == "1.23" and fmt(-2.5, 1) == "-2.5"
    line = greeting("world3")
    assert line == "NFO {Gametype BotDeathMatch} {Level world3} {TimeLimit 0}" + EOL
    assert start_poses(INFO.starts) == ("NFO {StartPoses 2} {Start1 0.300,-0.900,-0.112 "
                                        "0.0000,0.0000,0.0000 Start2 0.300,-0.300,-0.112 "
                                        "0.0000,0.0000,-1.5708}" + EOL)
    assert start_poses(()) == "NFO {StartPoses 0}" + EOL
    assert range_values([1.234, math.inf, -math.inf, 9.0], min_range=0.02, max_range=6.0) == \
        "1.23,6.00,0.02,6.00"
    err = error_message("bad {thing}", "DRIVE")
    assert err.startswith("ERR {Command DRIVE} {Reason bad (thing)}") and err.endswith(EOL)
    parse_line(err.strip())  # the answer itself parses


def test_frame_conversion_points_both_ways():
    # Drake (x east, y north, z up) -> wire (x, y right/south, z down), and back.
    assert to_wire_xyz((1.0, 2.0, 0.5)) == (1.0, -2.0, -0.5)
    assert from_wire_xyz((1.0, -2.0, -0.5)) == (1.0, 2.0, 0.5)
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = rng.normal(size=3)
        assert np.allclose(from_wire_xyz(to_wire_xyz(p)), p)
        assert np.allclose(to_wire_xyz(from_wire_xyz(p)), p)


def test_frame_conversion_rotations_both_ways_match_the_frame_change():
    rng = np.random.default_rng(1)
    for _ in range(20):
        rpy = rng.uniform([-1.0, -1.2, -3.0], [1.0, 1.2, 3.0])
        wire = to_wire_rpy(rpy)
        R_drake = RotationMatrix(RollPitchYaw(rpy)).matrix()
        # The wire angles, read with the same Rz Ry Rx convention, are P R P.
        assert np.allclose(RotationMatrix(RollPitchYaw(wire)).matrix(), P @ R_drake @ P)
        assert np.allclose(from_wire_rpy(wire), rpy)
    # A right turn (clockwise seen from above) is negative Drake yaw, positive wire yaw; nose
    # up is negative Drake pitch, positive wire pitch.
    assert to_wire_rpy((0.0, 0.0, -0.5))[2] == 0.5
    assert to_wire_rpy((0.0, -0.2, 0.0))[1] == 0.2


def _session(pool=2):
    return SessionState(robots=[RobotSlot(model=f"robot{k + 1}") for k in range(pool)])


def _send(state, client, line, positions=None):
    replies = handle_event(state, LinkEvent(LINE, client, line), INFO, positions)
    return [text for c, text in replies if c == client]


def _connect(state, client):
    return [t for _, t in handle_event(state, LinkEvent(CONNECT, client), INFO)]


def test_init_by_start_tag_and_by_location_with_and_without_name():
    s = _session(3)
    for c in (1, 2, 3):
        assert _connect(s, c)[0].startswith("NFO {Gametype BotDeathMatch} {Level hall}")
    assert _send(s, 1, "INIT {ClassName USARBot.P3AT} {Start Start2}") == []
    slot = s.robots[0]
    assert slot.phase == Phase.SPAWNING and slot.client == 1 and slot.name == "P3AT1"
    assert np.allclose(slot.spawn_rpy, (0, 0, math.pi / 2))
    assert _send(s, 2, "INIT {ClassName P3AT} {Name Scout} {Location 2.0,-1.5,-0.2} "
                       "{Rotation 0,0,1.5708}") == []
    slot = s.robots[1]
    assert slot.name == "Scout" and np.allclose(slot.spawn_xyz, (2.0, 1.5, 0.2))
    assert np.isclose(slot.spawn_rpy[2], -1.5708)  # a right turn in the wire = -yaw in Drake
    # Location without Rotation faces yaw 0.
    assert _send(s, 3, "INIT {ClassName P3AT} {Location 4,-1,0}") == []
    assert s.robots[2].spawn_rpy == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("line,reason", [
    ("INIT {ClassName USARBot.ATRVJr} {Start Start1}", "unsupported ClassName"),
    ("INIT {ClassName P3AT}", "needs {Start"),
    ("INIT {ClassName P3AT} {Start Nowhere}", "unknown start"),
    ("INIT {ClassName P3AT} {Location}", "has no value"),
    ("INIT {ClassName P3AT} {Location 1,x,2}", "not a number"),
    ("INIT {Start Start1}", "needs {ClassName"),
    ("DRIVE {Left 1} {Right 1}", "before INIT"),
    ("SET {Type Camera} {Opcode Zoom}", "not supported"),
    ("MISPKG {Name Arm}", "not supported"),
    ("FLY {Up 1}", "unknown command"),
    ("INIT {}", "empty braces"),
])
def test_bad_commands_get_err_and_change_nothing(line, reason):
    s = _session()
    _connect(s, 1)
    (reply,) = _send(s, 1, line)
    assert reply.startswith("ERR ") and reason.replace("{", "(") in reply
    assert all(r.phase == Phase.PARKED for r in s.robots)


def test_blank_lines_are_ignored():
    s = _session()
    _connect(s, 1)
    assert _send(s, 1, "") == [] and _send(s, 1, " \t ") == []


def test_drive_in_rad_per_s_and_normalized_and_errors_keep_the_last_drive():
    s = _session()
    _connect(s, 1)
    _send(s, 1, "INIT {ClassName P3AT} {Start Start1}")
    assert _send(s, 1, "DRIVE {Left 1.5} {Right -2} {Light true} {Flip false}") == []
    assert (s.robots[0].left, s.robots[0].right) == (1.5, -2.0)
    assert _send(s, 1, "DRIVE {Left 50} {Right -150} {Normalized true}") == []
    assert np.allclose((s.robots[0].left, s.robots[0].right), (3.2, -6.4))
    for bad in ("DRIVE {Left} {Right 1}", "DRIVE {Right 1}", "DRIVE {Left a} {Right 1}",
                "DRIVE {Left 1} {Right 1} {Normalized maybe}"):
        assert _send(s, 1, bad)[0].startswith("ERR {Command DRIVE}")
    assert np.allclose((s.robots[0].left, s.robots[0].right), (3.2, -6.4))


def test_one_robot_per_connection_names_pool_and_spawn_distance():
    s = _session(2)
    for c in (1, 2, 3):
        _connect(s, c)
    _send(s, 1, "INIT {ClassName P3AT} {Name A} {Start Start1}")
    assert "already drives A" in _send(s, 1, "INIT {ClassName P3AT} {Start Start2}")[0]
    assert "in use" in _send(s, 2, "INIT {ClassName P3AT} {Name a} {Start Start2}")[0]
    assert "occupied by A" in _send(s, 2, "INIT {ClassName P3AT} {Location 0.4,-0.9,0}")[0]
    # An active robot is checked at its position now, not where it spawned.
    s.robots[0].phase = Phase.ACTIVE
    assert _send(s, 2, "INIT {ClassName P3AT} {Location 0.4,-0.9,0}",
                 positions={0: (3.0, 3.0, 0.1)}) == []
    assert "all 2 robots" in _send(s, 3, "INIT {ClassName P3AT} {Start Start2}")[0]
    # Closing a connection parks its robot and frees it; the other client is not affected.
    handle_event(s, LinkEvent(CLOSE, 1, "closed"), INFO)
    assert s.robots[0].phase == Phase.PARKING and s.robots[0].client == 0
    assert s.robots[1].phase == Phase.SPAWNING and s.robots[1].client == 2


def test_getgeo_getconf_types_and_names_and_overlong_lines():
    s = _session()
    _connect(s, 1)
    _send(s, 1, "INIT {ClassName P3AT} {Name Rover} {Start Start1}")
    assert _send(s, 1, "GETGEO {Type Robot}") == ["GEO {Type GroundVehicle}\r\n"]
    assert _send(s, 1, "GETGEO {Type Robot} {Name Rover}") == ["GEO {Type GroundVehicle}\r\n"]
    assert _send(s, 1, "GETGEO {Type Actuator}") == ["GEO {Type Actuator}\r\n"]
    assert _send(s, 1, "GETCONF {Type Robot}") == ["CONF {Type GroundVehicle}\r\n"]
    assert _send(s, 1, "GETGEO {Type Robot} {Name Other}")[0].startswith("ERR")
    assert _send(s, 1, "GETGEO {Type Teapot}")[0].startswith("ERR")
    assert _send(s, 1, "GETGEO")[0].startswith("ERR")
    (reply,) = [t for _, t in handle_event(s, LinkEvent(OVERLONG, 1), INFO)]
    assert reply.startswith("ERR") and "length bound" in reply


def test_a_recorded_session_replays_event_for_event():
    class FakeLink:
        def __init__(self):
            self.queue = [[LinkEvent(CONNECT, 1)], [], [LinkEvent(LINE, 1, "GETSTARTPOSES")]]

        def poll(self, time):
            return self.queue.pop(0) if self.queue else []

        def send(self, client, text):
            pass

        def close(self):
            pass

    recorder = RecordingLink(FakeLink())
    live = [recorder.poll(t) for t in (0.0, 0.05, 0.1)]
    replay = ReplayLink(recorder.entries)
    assert [replay.poll(t) for t in (0.0, 0.05, 0.1)] == live
    assert replay.done
