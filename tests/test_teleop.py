"""MeshcatTeleop without a browser: key handling through a fake click source, the Human Control
hand-over (the operator takes the robot, drives it, hands it back), and the arbiter routing the
robot's commands by source on the 3D P3AT."""

import math

import numpy as np
import pytest

from systems.command_arbiter import (OPERATOR, HelpReason, encode_seq, help_request,
                                     request_pending, request_served)
from systems.primitives import Primitive, Status
from systems.teleop import MeshcatTeleop
from systems.teleop_state import cell_ahead, rotation_for
from systems.victim_sensor import DETECTION_FIELDS
from worlds.grid import Grid
from worlds.spec import parse_world_spec

from teleop_rig import CELL, ROWS, TELEOP_WORLD, FakeClicks, Rig


def test_buttons_have_the_documented_keys():
    rig = Rig()
    keys = set(rig.fake.keys.values())
    assert {"ArrowUp", "ArrowDown", "ArrowLeft", "ArrowRight", "KeyT", "Digit1",
            "Digit2"} <= keys
    assert "Digit3" not in keys  # only robots that exist
    assert rig.fake.keys["Scan"] == "KeyS" and rig.fake.keys["Tag victim ahead"] == "KeyV"


def test_arrow_up_drives_the_selected_human_robot_forward():
    rig = Rig(initial_human=True)
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.NONE, 0])
    rig.press("forward")
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.FORWARD, 1])
    np.testing.assert_array_equal(rig.command("robot2"), [Primitive.NONE, 0])
    np.testing.assert_array_equal(rig.out("robot1.operator_status"), [0, 1])
    rig.finish("robot1")
    rig.press("backward")
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.BACKWARD, 2])


def test_keys_while_busy_queue_at_most_one():
    rig = Rig(initial_human=True)
    rig.press("forward")
    rig.set_status("robot1", Status.BUSY, encode_seq(1, OPERATOR))
    rig.press("forward")
    rig.press("scan")  # replaces the queued FORWARD
    rig.step()
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.FORWARD, 1])
    assert rig.teleop.get_teleop_state(rig.context).robots[0].queued == "scan"
    rig.finish("robot1")  # DONE: the queued key goes out, and only it
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.SCAN, 2])
    rig.finish("robot1")
    rig.step()
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.SCAN, 2])


def test_a_press_before_the_controller_accepted_the_last_command_queues():
    rig = Rig(initial_human=True)
    rig.fake.press(rig.teleop.button("forward"), 2)  # two presses within one poll
    rig.step()
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.FORWARD, 1])
    assert rig.teleop.get_teleop_state(rig.context).robots[0].queued == "forward"
    rig.finish("robot1", Status.STUCK)  # a STUCK primitive is finished too
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.FORWARD, 2])


@pytest.mark.parametrize("yaw, left, right", [
    (0.0, Primitive.ROTATE_LEFT, Primitive.ROTATE_RIGHT),
    (0.2, Primitive.ROTATE_LEFT, Primitive.ROTATE_RIGHT),
    (math.pi / 2 - 0.1, Primitive.ROTATE_BACK, Primitive.ROTATE_FRONT),
    (math.pi, Primitive.ROTATE_RIGHT, Primitive.ROTATE_LEFT),
    (-math.pi + 0.05, Primitive.ROTATE_RIGHT, Primitive.ROTATE_LEFT),
    (-math.pi / 2, Primitive.ROTATE_FRONT, Primitive.ROTATE_BACK),
], ids=["front", "front+", "left-", "back", "back-wrap", "right"])
def test_rotation_keys_turn_a_quarter_from_the_snapped_heading(yaw, left, right):
    assert rotation_for(yaw, +1) == left and rotation_for(yaw, -1) == right
    rig = Rig(initial_human=True)
    rig.set_pose("robot1", 0.3, 0.3, yaw)
    rig.press("left")
    assert rig.command("robot1")[0] == left
    rig.finish("robot1")
    rig.press("right")
    assert rig.command("robot1")[0] == right


def test_digit_keys_select_the_robot_that_moves():
    rig = Rig(initial_human=True)
    rig.press("robot2")
    np.testing.assert_array_equal(rig.out("selected"), [2])
    rig.press("forward")
    np.testing.assert_array_equal(rig.command("robot2"), [Primitive.FORWARD, 1])
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.NONE, 0])
    rig.press("robot1")
    np.testing.assert_array_equal(rig.out("selected"), [1])


def test_initial_robot_and_bad_configs():
    rig = Rig(initial_robot=2)
    np.testing.assert_array_equal(rig.out("selected"), [2])
    with pytest.raises(ValueError, match="initial_robot"):
        Rig(initial_robot=5)
    with pytest.raises(ValueError, match="distinct"):
        Rig(toggle_key="ArrowUp")
    with pytest.raises(ValueError, match="period"):
        Rig(period=0.0)
    with pytest.raises(ValueError, match="robot1..robot9"):
        MeshcatTeleop(FakeClicks(), ["scout"], cell_size=CELL, num_rows=ROWS)
    with pytest.raises(ValueError, match="unknown role"):
        Rig().teleop.button("jump")


def test_autonomous_robots_ignore_motion_keys_until_taken():
    rig = Rig(initial_human=False)
    rig.press("forward")
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.NONE, 0])
    np.testing.assert_array_equal(rig.out("robot1.operator_status"), [0, 0])
    rig.press("toggle")  # take it: the robot stops (NONE with a new seq)
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.NONE, 1])
    np.testing.assert_array_equal(rig.out("robot1.operator_status"), [0, 1])
    rig.finish("robot1")
    rig.press("forward")
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.FORWARD, 2])
    rig.finish("robot1")
    rig.press("toggle")  # hand back
    np.testing.assert_array_equal(rig.out("robot1.operator_status"), [0, 0])
    rig.press("forward")
    np.testing.assert_array_equal(rig.command("robot1"), [Primitive.FORWARD, 2])


def test_tag_marks_the_cell_in_front_of_the_selected_robot():
    spec = parse_world_spec(TELEOP_WORLD)
    rig = Rig()
    x, y = spec.cell_center(1, 1)
    for yaw, expected in ((0.05, (1, 2)), (math.pi / 2, (0, 1)), (-math.pi / 2, (2, 1)),
                          (math.pi, (1, 0))):
        assert cell_ahead([x, y, 0, 0, 0, yaw], Grid(CELL, ROWS)) == expected
        assert spec.cell_at(x + CELL * math.cos(yaw), y + CELL * math.sin(yaw)) == expected
    rig.set_pose("robot1", x + 0.04, y - 0.03, math.pi / 2 + 0.1)
    rig.press("tag")
    np.testing.assert_array_equal(rig.out("robot1.victim_tags"), [1, 0, 1])
    rig.press("tag")
    np.testing.assert_array_equal(rig.out("robot1.victim_tags"), [2, 0, 1])
    np.testing.assert_array_equal(rig.out("robot2.victim_tags"), [0, 0, 0])


def test_help_request_is_shown_taken_driven_and_handed_back():
    rig = Rig(initial_human=False)
    rig.set_request("robot1", 0, HelpReason.NONE)
    rig.set_request("robot2", 1, HelpReason.STUCK)
    rig.step()
    state = rig.teleop.get_teleop_state(rig.context)
    label = state.labels["help/robot2"]
    assert "robot2" in label and "STUCK" in label and label in rig.fake.clicks
    assert "help/robot1" not in state.labels
    assert any(m == "SetObject" and a[0] == "/teleop/help/robot2" for m, a in rig.fake.calls)
    request = help_request(1, HelpReason.STUCK)
    assert request_pending(request, rig.out("robot2.operator_status"))
    # The person selects robot 2 and takes it.
    rig.press("robot2")
    rig.press("toggle")
    status = rig.out("robot2.operator_status")
    np.testing.assert_array_equal(status, [1, 1])
    assert not request_pending(request, status) and not request_served(request, status)
    assert "help/robot2" not in rig.teleop.get_teleop_state(rig.context).labels
    assert label in rig.fake.deleted
    rig.finish("robot2")
    rig.press("forward")
    np.testing.assert_array_equal(rig.command("robot2"), [Primitive.FORWARD, 2])
    rig.finish("robot2")
    rig.press("toggle")  # hand back
    status = rig.out("robot2.operator_status")
    np.testing.assert_array_equal(status, [1, 0])
    assert request_served(request, status)
    # A second request from the same robot is pending again.
    rig.set_request("robot2", 2, HelpReason.NO_FRONTIER)
    rig.step()
    assert "NO_FRONTIER" in rig.teleop.get_teleop_state(rig.context).labels["help/robot2"]


def test_clicking_a_help_label_selects_and_takes_the_robot():
    rig = Rig(initial_human=False)
    rig.set_request("robot2", 3, HelpReason.OTHER)
    rig.step()
    label = rig.teleop.get_teleop_state(rig.context).labels["help/robot2"]
    rig.fake.press(label)
    rig.step()
    np.testing.assert_array_equal(rig.out("selected"), [2])
    np.testing.assert_array_equal(rig.out("robot2.operator_status"), [3, 1])


def test_selected_robot_feedback_is_drawn():
    """The INS marker, the detections, the label and the following camera."""
    size = 2 + 3 * len(DETECTION_FIELDS)
    rig = Rig(initial_human=True, detection_size=size)
    rig.set_pose("robot1", 0.9, 1.5, math.pi / 2)
    detections = np.zeros(size)
    detections[:2] = [2, 0.0]
    detections[2:5] = [0.9, 2.1, 0.2]
    detections[2 + len(DETECTION_FIELDS): 5 + len(DETECTION_FIELDS)] = [1.2, 2.4, 0.1]
    rig.teleop.victim_detections_input("robot1").FixValue(rig.context, detections)
    rig.fake.calls.clear()
    rig.step()
    calls = rig.fake.calls

    def transform(path):
        return [a[1].translation() for m, a in calls if m == "SetTransform" and a[0] == path]

    np.testing.assert_allclose(transform("/teleop/selected")[-1], [0.9, 1.5, 0.6])
    np.testing.assert_allclose(transform("/teleop/detections/0")[-1], [0.9, 2.1, 0.2])
    np.testing.assert_allclose(transform("/teleop/detections/1")[-1], [1.2, 2.4, 0.1])
    assert not transform("/teleop/detections/2")
    camera = [a for m, a in calls if m == "SetCameraPose"][-1]
    d, h = rig.teleop.config.camera_distance, rig.teleop.config.camera_height
    np.testing.assert_allclose(camera[0], [0.9, 1.5 - d, h], atol=1e-9)  # behind, facing north
    np.testing.assert_allclose(camera[1], [0.9, 1.5, 0.2])
    label = rig.teleop.get_teleop_state(rig.context).labels["selected"]
    # Row 1 of a 4-row world holds y in [1.2, 1.8); column 1 holds x in [0.6, 1.2).
    assert label.startswith("robot1: HUMAN, INS cell (1, 1) facing LEFT")
    assert "2 victim detections" in label
    # A standing robot does not move the camera again; fewer detections delete the rest.
    detections[0] = 1
    rig.teleop.victim_detections_input("robot1").FixValue(rig.context, detections)
    calls.clear()
    rig.step()
    assert not [m for m, _ in calls if m == "SetCameraPose"]
    assert ("Delete", ("/teleop/detections/1",)) in calls


def test_state_lives_in_the_context():
    """Two contexts of one teleop do not share clicks seen, selection or seqs."""
    rig = Rig(initial_human=True)
    rig.press("robot2")
    rig.press("forward")
    fresh = rig.teleop.CreateDefaultContext()
    s = rig.teleop.get_teleop_state(fresh)
    assert s.selected == 0 and s.clicks == {} and all(r.seq == 0 for r in s.robots)
    assert rig.teleop.get_teleop_state(rig.context).robots[1].seq == 1


# ---- on the 3D P3AT ------------------------------------------------------------------------------
