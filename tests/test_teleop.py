"""MeshcatTeleop without a browser: key handling through a fake click source, the Human Control
hand-over (the operator takes the robot, drives it, hands it back), and the arbiter routing the
robot's commands by source on the 3D P3AT."""

import importlib.util
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from diagrams.mission_runner import load_mission_learner
from diagrams.scenario import RobotConfig, Scenario, with_control_mode
from diagrams.teleop import MakeTeleopDiagram, MakeTeleopSimulator
from systems.command_arbiter import (
    AUTONOMY,
    OPERATOR,
    HelpReason,
    decode_seq,
    encode_seq,
    help_request,
    request_pending,
    request_served,
)
from systems.frontier_map import VictimTag
from systems.map_visualizer import Tile
from systems.mission_monitor import read_timeseries
from systems.primitives import Primitive, Status, command
from systems.teleop import MeshcatTeleop, TeleopConfig, cell_ahead, rotation_for
from systems.victim_sensor import DETECTION_FIELDS
from worlds.grid import Grid
from worlds.spec import Terrain, parse_world_spec


class FakeClicks:
    """A stand-in for Meshcat: buttons whose clicks the test makes; drawing calls are recorded."""

    def __init__(self):
        self.clicks, self.keys, self.calls, self.deleted = {}, {}, [], []

    def AddButton(self, name, keycode=""):
        if name in self.clicks:
            raise RuntimeError(f"button {name!r} exists")
        self.clicks[name], self.keys[name] = 0, keycode

    def GetButtonClicks(self, name):
        return self.clicks[name]

    def DeleteButton(self, name):
        del self.clicks[name]
        self.deleted.append(name)

    def press(self, name, times=1):
        self.clicks[name] += times

    def __getattr__(self, method):  # SetObject, SetTransform, Delete, SetCameraPose
        return lambda *args, **kwargs: self.calls.append((method, args))


CELL, ROWS = 0.6, 4


class Rig:
    """A MeshcatTeleop alone, its inputs fixed by the test (no physics)."""

    def __init__(self, robots=("robot1", "robot2"), detection_size=None, **config):
        self.fake = FakeClicks()
        self.teleop = MeshcatTeleop(self.fake, list(robots), cell_size=CELL, num_rows=ROWS,
                                    config=TeleopConfig(**config),
                                    detection_size=detection_size)
        self.simulator = Simulator(self.teleop)
        self.context = self.simulator.get_mutable_context()
        for name in robots:
            self.set_status(name, Status.IDLE, 0)
            self.set_pose(name, 0.3, 0.3, 0.0)
            if detection_size is not None:
                self.teleop.victim_detections_input(name).FixValue(
                    self.context, np.zeros(detection_size))
        self.simulator.Initialize()

    def set_status(self, robot, state, encoded_seq):
        self.teleop.status_input(robot).FixValue(self.context, [float(state), encoded_seq, 0.0])

    def set_pose(self, robot, x, y, yaw):
        self.teleop.ins_pose_input(robot).FixValue(self.context, [x, y, 0.1, 0, 0, yaw])

    def set_request(self, robot, serial, reason):
        self.teleop.help_request_input(robot).FixValue(self.context,
                                                       help_request(serial, reason))

    def press(self, role, times=1):
        self.fake.press(self.teleop.button(role), times)
        self.step()

    def step(self):
        self.simulator.AdvanceTo(self.context.get_time() + self.teleop.config.period)

    def out(self, port):
        return np.array(self.teleop.GetOutputPort(port).Eval(self.context))

    def command(self, robot):
        return self.out(f"{robot}.operator_command")

    def finish(self, robot, state=Status.DONE):
        """The controller finished the operator's last primitive on ``robot``."""
        _, seq = self.command(robot)
        self.set_status(robot, state, encode_seq(int(seq), OPERATOR))
        self.step()


def _executive_kwargs(mode: str) -> dict:
    """MakeTeleopDiagram arguments of ``mode``: none for pure teleoperation; semi-autonomously
    an untrained MaxqExecutive that the person serves as its operator (the scenario must be in
    that mode: :func:`_in_mode`)."""
    if mode != "semi-autonomous":
        return {}
    return dict(learner=load_mission_learner(None, mode))


def _in_mode(scenario, mode: str):
    """``scenario`` with its executive and task in ``mode`` (unchanged when teleoperated)."""
    return scenario if mode != "semi-autonomous" else with_control_mode(scenario, mode)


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
TELEOP_WORLD = """name: teleop_corridor
cell_size: 0.6
wall_height: 1.0
floor: |
  #########
  #. . . .#
  #       #
  #1 . . .#
  #       #
  #. . . .#
  #       #
  #. . . .#
  #########
"""


def test_hand_over_on_the_p3at_routes_commands_by_source(tmp_path):
    """An executive stand-in (the exported ``robot1.command``) moves the robot, asks for help;
    the person takes it, drives it by key, hands it back; the controller's status tells each
    side's primitives apart by the encoded seq."""
    spec = parse_world_spec(TELEOP_WORLD)
    path = tmp_path / f"{spec.name}.yaml"
    path.write_text(TELEOP_WORLD)
    scenario = Scenario(world=str(path), robots=[RobotConfig(number=1, heading="east")])
    fake = FakeClicks()
    teleop = MakeTeleopDiagram(scenario=scenario, click_source=fake,
                               teleop=TeleopConfig(initial_human=False))
    simulator = MakeTeleopSimulator(teleop=teleop, scenario=scenario)
    simulator.Initialize()
    diagram, context = teleop.diagram, simulator.get_mutable_context()
    autonomy = diagram.GetInputPort("robot1.command")
    request = diagram.GetInputPort("robot1.help_request")
    status_port = diagram.GetOutputPort("robot1.status")
    truth = diagram.GetOutputPort("robot1.ground_truth_pose")
    source = diagram.GetOutputPort("robot1.command_source")
    op_status = teleop.teleop.GetOutputPort("robot1.operator_status")

    def cell():
        return spec.cell_at(*truth.Eval(context)[:2])

    def wait(seq, src, timeout=20.0):
        end = context.get_time() + timeout
        while context.get_time() < end:
            simulator.AdvanceTo(context.get_time() + 0.05)
            state, s, _ = status_port.Eval(context)
            if int(s) == encode_seq(seq, src) and int(state) in (Status.DONE, Status.STUCK):
                return Status(int(state))
        raise AssertionError(f"seq {seq} of source {src} did not finish within {timeout} s")

    assert cell() == (1, 0)
    # Autonomy drives: FORWARD, seq 1.
    autonomy.FixValue(context, command(Primitive.FORWARD, 1))
    assert wait(1, AUTONOMY) == Status.DONE and cell() == (1, 1)
    assert source.Eval(context)[0] == AUTONOMY
    # The executive asks for help and idles (a NONE with a new seq, harmless to re-run).
    autonomy.FixValue(context, command(Primitive.NONE, 2))
    request.FixValue(context, help_request(1, HelpReason.STUCK))
    assert wait(2, AUTONOMY) == Status.DONE
    assert request_pending([1, 1], op_status.Eval(teleop.teleop.GetMyContextFromRoot(context)))
    # The person takes it (T), turns it left and drives one cell north.
    fake.press(teleop.teleop.button("toggle"))
    assert wait(1, OPERATOR) == Status.DONE  # the take-over's NONE
    assert source.Eval(context)[0] == OPERATOR
    fake.press(teleop.teleop.button("left"))
    assert wait(2, OPERATOR) == Status.DONE
    assert abs(math.remainder(truth.Eval(context)[5] - math.pi / 2, 2 * math.pi)) < 0.1
    fake.press(teleop.teleop.button("forward"))
    assert wait(3, OPERATOR) == Status.DONE and cell() == (0, 1)
    # While the operator holds the robot, the executive's commands do not reach it.
    autonomy.FixValue(context, command(Primitive.BACKWARD, 3))
    simulator.AdvanceTo(context.get_time() + 1.0)
    assert decode_seq(status_port.Eval(context)[1]) == (3, OPERATOR) and cell() == (0, 1)
    autonomy.FixValue(context, command(Primitive.NONE, 3))
    # Hand back (T): the request is served and the executive's command runs again.
    fake.press(teleop.teleop.button("toggle"))
    assert wait(3, AUTONOMY) == Status.DONE
    served = op_status.Eval(teleop.teleop.GetMyContextFromRoot(context))
    assert request_served([1, 1], served) and source.Eval(context)[0] == AUTONOMY
    autonomy.FixValue(context, command(Primitive.BACKWARD, 4))  # facing north: back south
    assert wait(4, AUTONOMY) == Status.DONE and cell() == (1, 1)
    metrics = teleop.write_metrics(context, tmp_path / "out", wall_time_s=1.0,
                                   control_mode="teleoperated")
    assert all(p.exists() for p in metrics)


def _teleop_script():
    path = Path(__file__).resolve().parents[1] / "scripts" / "teleop.py"
    spec = importlib.util.spec_from_file_location("teleop_script", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_teleop_script_writes_mission_metrics_at_the_time_limit(tmp_path, capsys):
    world = tmp_path / "teleop_corridor.yaml"
    world.write_text(TELEOP_WORLD)
    out = tmp_path / "run"
    script = _teleop_script()
    metrics = script.main(["--world", str(world), "--robots", "1", "--max-sim-time", "0.5",
                           "--no-wait", "--realtime-rate", "0", "--out", str(out)])
    printed = capsys.readouterr().out
    assert "Teleop page: http://127.0.0.1:" in printed and "/?token=" in printed
    assert "time limit" in printed
    data = json.loads((out / "metrics.json").read_text())
    assert data == metrics
    assert data["control_mode"] == "teleoperated" and data["robots"] == ["robot1"]
    assert data["sim_time_s"] == pytest.approx(0.5, abs=0.06) and "format_version" in data
    series = read_timeseries(out / "timeseries.csv")
    assert "explored_fraction" in series and len(series["explored_fraction"]) >= 1
    # Recorded as missions are (diagrams.mission_runner): the figure and the runner's numbers.
    assert (out / "explored.png").stat().st_size > 0
    assert set(data["time_to_coverage_s"]) == {"0.5", "0.9", "0.925", "0.938", "1"}
    assert data["finished"] is False and data["end_reason"] == "time limit"
    assert data["seed"] == 0 and data["policy"] is None
    assert data["operator"] == {"robot1": {"primitives_sent": 0, "tags": 0}}
    assert data["real_time_factor"] > 0
    with pytest.raises(SystemExit):
        script.main(["--world", str(world), "--robots", "2", "--no-wait", "--out", str(out)])
    assert "no start cell for robot(s) [2]" in capsys.readouterr().err


def test_person_is_the_operator_of_the_maxq_executive(tmp_path):
    """With the mission's MaxqExecutive, the teleop reads its help requests and the person takes
    a robot from it and hands it back through the mission's own arbiters."""
    spec = parse_world_spec(TELEOP_WORLD)
    path = tmp_path / f"{spec.name}.yaml"
    path.write_text(TELEOP_WORLD)
    scenario = Scenario(world=str(path), robots=[RobotConfig(number=1, heading="east")])
    scenario = _in_mode(scenario, "semi-autonomous")
    fake = FakeClicks()
    teleop = MakeTeleopDiagram(
        scenario=scenario, click_source=fake, teleop=TeleopConfig(initial_human=False),
        **_executive_kwargs("semi-autonomous"))
    assert not teleop.arbiters and not teleop.diagram.HasInputPort("robot1.command")
    simulator = MakeTeleopSimulator(teleop=teleop, scenario=scenario)
    simulator.Initialize()
    diagram, context = teleop.diagram, simulator.get_mutable_context()
    status = diagram.GetOutputPort("robot1.status")
    op_context = teleop.teleop.GetMyContextFromRoot(context)
    simulator.AdvanceTo(12.0)
    # The executive drives the robot.
    assert decode_seq(status.Eval(context)[1])[1] == AUTONOMY
    assert decode_seq(status.Eval(context)[1])[0] >= 1
    np.testing.assert_array_equal(teleop.teleop.help_request_input("robot1").Eval(op_context),
                                  diagram.GetOutputPort("robot1.help_request").Eval(context))
    fake.press(teleop.teleop.button("toggle"))
    simulator.AdvanceTo(context.get_time() + 1.0)
    assert decode_seq(status.Eval(context)[1]) == (1, OPERATOR)  # the take-over's NONE
    fake.press(teleop.teleop.button("right"))
    simulator.AdvanceTo(context.get_time() + 6.0)
    assert decode_seq(status.Eval(context)[1]) == (2, OPERATOR)
    assert status.Eval(context)[0] == Status.DONE
    fake.press(teleop.teleop.button("toggle"))
    simulator.AdvanceTo(context.get_time() + 1.0)
    assert decode_seq(status.Eval(context)[1])[1] == AUTONOMY


def test_teleop_script_semi_autonomous_with_a_person(tmp_path, capsys):
    world = tmp_path / "teleop_corridor.yaml"
    world.write_text(TELEOP_WORLD)
    metrics = _teleop_script().main([
        "--world", str(world), "--mode", "semi-autonomous", "--untrained", "--max-sim-time",
        "1.0", "--no-wait", "--realtime-rate", "0", "--no-point-clouds", "--out",
        str(tmp_path / "run")])
    assert metrics["control_mode"] == "semi-autonomous (person)"
    assert metrics["sim_time_s"] == pytest.approx(1.0, abs=0.06)  # + the final monitor poll
    assert metrics["policy"] is None and metrics["end_reason"] == "time limit"
    assert (tmp_path / "run" / "explored.png").exists()
    assert metrics["human_requests"] == (metrics["human_requests_necessary"]
                                         + metrics["human_requests_unnecessary"])


TAG_WORLD = """name: teleop_tags
cell_size: 0.6
wall_height: 1.0
floor: |
  ###########
  #. 1 v . .#
  #         #
  #. . . 2 .#
  ###########
"""


@pytest.mark.parametrize("mode", ["teleoperated", "semi-autonomous"])
def test_a_persons_tags_reach_the_team_map_and_are_scored(tmp_path, mode):
    """"Tag victim ahead" (V) puts a tag on the team map, which the MissionMonitor scores, with
    no executive (the teleop drives robotK.victim_tags) and with the MaxqExecutive driving (the
    person's tags go to robotK.operator_victim_tags beside the executive's own): robot 1 faces
    the victim (a true tag), robot 2 an open cell two cells from it (a false tag)."""
    path = tmp_path / "teleop_tags.yaml"
    path.write_text(TAG_WORLD)
    scenario = Scenario(world=str(path), robots=[RobotConfig(number=1, heading="east"),
                                                 RobotConfig(number=2, heading="east")])
    scenario = _in_mode(scenario, mode)
    fake = FakeClicks()
    kwargs = _executive_kwargs(mode)
    teleop = MakeTeleopDiagram(scenario=scenario, click_source=fake,
                               teleop=TeleopConfig(initial_human=mode == "teleoperated"),
                               **kwargs)
    assert (teleop.mission.executive is not None) == (mode == "semi-autonomous")
    simulator = MakeTeleopSimulator(teleop=teleop, scenario=scenario)
    simulator.Initialize()
    context = simulator.get_mutable_context()
    op = teleop.teleop
    fake.press(op.button("tag"))  # robot 1 is selected
    simulator.AdvanceTo(0.1)
    fake.press(op.button("robot2"))
    fake.press(op.button("tag"))
    simulator.AdvanceTo(0.4)
    tags = teleop.diagram.GetOutputPort("victim_tags").Eval(context)
    assert [(t.robot, t.row, t.col) for t in tags] == [("robot1", 0, 2), ("robot2", 1, 4)]
    assert all(isinstance(t, VictimTag) for t in tags)
    if mode == "semi-autonomous":
        # The executive tagged nothing itself: both tags are the person's.
        exe = teleop.mission.executive
        for name in ("robot1", "robot2"):
            assert exe.GetOutputPort(f"{name}.victim_tags").Eval(
                exe.GetMyContextFromRoot(context))[0] == 0
        # The team map holds the tagged cells.
        team = teleop.diagram.GetOutputPort("team_map").Eval(context)
        assert team.merged.class_at(0, 2) == int(Terrain.VICTIM)
    metrics = teleop.write_metrics(context, tmp_path / "out", control_mode=mode)
    data = json.loads(metrics[0].read_text())
    assert (data["victims_found"], data["victims_total"], data["false_tags"]) == (1, 1, 1)
    # A repeated tag of the same robot is a new tag (a new serial), not lost.
    fake.press(op.button("tag"))
    simulator.AdvanceTo(0.7)
    assert len(teleop.diagram.GetOutputPort("victim_tags").Eval(context)) == 3
    # Robot selection picks the robot the person drives, in both modes: robot 2 (selected) is
    # taken (semi-autonomous: T) and driven; robot 1 stays with its executive / stands.
    if mode == "semi-autonomous":
        fake.press(op.button("toggle"))
        simulator.AdvanceTo(1.0)
    fake.press(op.button("forward"))
    simulator.AdvanceTo(1.5)
    seq2 = decode_seq(teleop.diagram.GetOutputPort("robot2.status").Eval(context)[1])
    seq1 = decode_seq(teleop.diagram.GetOutputPort("robot1.status").Eval(context)[1])
    assert seq2 == ((2, OPERATOR) if mode == "semi-autonomous" else (1, OPERATOR))
    if mode == "semi-autonomous":
        assert seq1[1] == AUTONOMY  # still the executive's
    else:
        assert seq1 == (0, OPERATOR)  # held by the person, nothing sent to it


ROOM_1X2 = """name: teleop_room2
cell_size: 0.6
wall_height: 1.0
floor: |
  #####
  #1 .#
  #####
"""


def test_a_help_request_of_the_executive_is_served_by_the_person_and_learned_from(tmp_path):
    """Issue 7 item 2 in the semi-autonomous teleop diagram: the MaxqExecutive's help request
    (a two-cell room is soon fully known: NO_FRONTIER) shows in Meshcat with robot and reason;
    the robot waits for the person, who takes it (T), drives it and hands it back (T); the
    request is counted (necessary or not by Table 2's rule) and the RequestHuman value table
    learns its reward; the run's metrics carry the count as scripts/teleop.py writes them."""
    path = tmp_path / "teleop_room2.yaml"
    path.write_text(ROOM_1X2)
    scenario = Scenario(world=str(path), robots=[RobotConfig(number=1, heading="east")])
    scenario = _in_mode(scenario, "semi-autonomous")
    fake = FakeClicks()
    teleop = MakeTeleopDiagram(
        scenario=scenario, click_source=fake, teleop=TeleopConfig(initial_human=False),
        **_executive_kwargs("semi-autonomous"))
    simulator = MakeTeleopSimulator(teleop=teleop, scenario=scenario)
    simulator.Initialize()
    diagram, context = teleop.diagram, simulator.get_mutable_context()
    request_port = diagram.GetOutputPort("robot1.help_request")
    status = diagram.GetOutputPort("robot1.status")
    exe = teleop.mission.executive

    def exe_state():
        return exe.get_state(exe.GetMyContextFromRoot(context))

    while request_port.Eval(context)[0] < 1:
        assert context.get_time() < 60.0, "the executive never asked for help"
        simulator.AdvanceTo(context.get_time() + 0.5)
    request = np.array(request_port.Eval(context))
    assert request[1] == HelpReason.NO_FRONTIER
    simulator.AdvanceTo(context.get_time() + 0.2)
    label = teleop.teleop_state(context).labels["help/robot1"]
    assert "HELP robot1: NO_FRONTIER" in label and label in fake.clicks
    before = exe_state().learner.tables()["V/RequestHuman"].copy()
    log = exe_state().team.log
    assert (log.human_necessary, log.human_unnecessary) == (0, 0)
    # The robot waits: no new primitive of the executive, its mission not over.
    waiting = decode_seq(status.Eval(context)[1])
    simulator.AdvanceTo(context.get_time() + 10.0)
    assert decode_seq(status.Eval(context)[1]) == waiting
    assert diagram.GetOutputPort("mission_done").Eval(context)[0] == 0
    # The person takes it (T), turns it (a key) and hands it back (T).
    fake.press(teleop.teleop.button("toggle"))
    simulator.AdvanceTo(context.get_time() + 1.0)
    assert decode_seq(status.Eval(context)[1]) == (1, OPERATOR)
    assert "help/robot1" not in teleop.teleop_state(context).labels and label in fake.deleted
    fake.press(teleop.teleop.button("left"))
    simulator.AdvanceTo(context.get_time() + 6.0)
    assert decode_seq(status.Eval(context)[1]) == (2, OPERATOR)
    assert status.Eval(context)[0] in (Status.DONE, Status.STUCK)  # a tight room: may bump
    assert (log.human_necessary, log.human_unnecessary) == (0, 0)  # not yet handed back
    fake.press(teleop.teleop.button("toggle"))
    simulator.AdvanceTo(context.get_time() + 2.0)
    assert request_served(request, teleop.teleop.GetOutputPort("robot1.operator_status").Eval(
        teleop.teleop.GetMyContextFromRoot(context)))
    log = exe_state().team.log
    # Nothing was left to see in the room: Table 2 counts the request unnecessary.
    assert (log.human_necessary, log.human_unnecessary) == (0, 1)
    after = exe_state().learner.tables()["V/RequestHuman"]
    assert not np.array_equal(before, after)  # the MAXQ table learned from the outcome
    # scripts/teleop.py records the count as missions do.
    paths = teleop.write_metrics(context, tmp_path / "out",
                                 control_mode="semi-autonomous (person)",
                                 human_requests=(log.human_necessary, log.human_unnecessary))
    data = json.loads(paths[0].read_text())
    assert (data["human_requests"], data["human_requests_unnecessary"]) == (1, 1)


@pytest.mark.parametrize("mode", ["teleoperated", "semi-autonomous"])
def test_map_tiles_grow_and_the_depth_scan_is_drawn(tmp_path, mode):
    """Issue 7 item 1's feedback in both modes: a SCAN (the person's S key; the executive's own
    first scan) grows the team map, whose tiles are drawn in the teleop's Meshcat, and the
    robot's latest depth points are drawn as a cloud; the selected robot's label shows its INS
    cell and the camera follows it."""
    spec = parse_world_spec(TELEOP_WORLD)
    path = tmp_path / f"{spec.name}.yaml"
    path.write_text(TELEOP_WORLD)
    scenario = Scenario(world=str(path), robots=[RobotConfig(number=1, heading="east")])
    scenario = dataclasses.replace(_in_mode(scenario, mode), point_clouds=True)
    fake = FakeClicks()
    kwargs = _executive_kwargs(mode)
    teleop = MakeTeleopDiagram(scenario=scenario, click_source=fake,
                               teleop=TeleopConfig(initial_human=mode == "teleoperated"),
                               **kwargs)
    simulator = MakeTeleopSimulator(teleop=teleop, scenario=scenario)
    simulator.Initialize()
    context = simulator.get_mutable_context()
    vis, meshcat = teleop.mission.visualizer, teleop.meshcat
    summary = teleop.diagram.GetOutputPort("map_summary")
    simulator.AdvanceTo(0.6)
    known0 = summary.Eval(context)[0]
    assert not meshcat.HasPath(vis.cloud_path("robot1"))
    if mode == "teleoperated":
        fake.press(teleop.teleop.button("scan"))
    simulator.AdvanceTo(14.0)  # a SCAN takes ~8 s
    assert summary.Eval(context)[0] > known0
    codes = vis.get_drawn_state(vis.GetMyContextFromRoot(context)).codes
    row, col = spec.starts[1]
    assert codes[row][col + 1] != Tile.UNKNOWN  # the cell east of the start is drawn
    assert meshcat.HasPath(vis.tile_path(row, col + 1))
    assert meshcat.HasPath(vis.cloud_path("robot1"))
    label = teleop.teleop_state(context).labels["selected"]
    assert label.startswith("robot1: ") and "INS cell (" in label
    assert any(m == "SetCameraPose" for m, _ in fake.calls)
