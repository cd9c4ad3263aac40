"""The Meshcat teleop in whole missions: the hand-over on the 3D P3AT with the arbiter routing
commands by source, the teleop script, a person as the operator of the MAXQ executive, tags reaching
the team map, and the map tiles and depth scan drawn."""

import dataclasses
import json
import math

import numpy as np
import pytest

from diagrams.mission_runner import load_mission_learner
from diagrams.scenario import RobotConfig, Scenario, with_control_mode
from diagrams.teleop import MakeTeleopDiagram, MakeTeleopSimulator
from scripts import teleop as teleop_script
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
from systems.teleop_state import TeleopConfig
from worlds.spec import Terrain, parse_world_spec

from teleop_rig import TELEOP_WORLD, FakeClicks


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


def _semi_autonomous_teleop(world_path):
    """(fake clicks, teleop, initialized simulator) of robot 1 on the world file ``world_path``
    facing east, driven by an untrained MaxqExecutive whose operator is the person."""
    scenario = Scenario(world=str(world_path), robots=[RobotConfig(number=1, heading="east")])
    scenario = _in_mode(scenario, "semi-autonomous")
    fake = FakeClicks()
    teleop = MakeTeleopDiagram(
        scenario=scenario, click_source=fake, teleop=TeleopConfig(initial_human=False),
        **_executive_kwargs("semi-autonomous"))
    simulator = MakeTeleopSimulator(teleop=teleop, scenario=scenario)
    simulator.Initialize()
    return fake, teleop, simulator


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


def test_teleop_script_writes_mission_metrics_at_the_time_limit(tmp_path, capsys):
    world = tmp_path / "teleop_corridor.yaml"
    world.write_text(TELEOP_WORLD)
    out = tmp_path / "run"
    metrics = teleop_script.main(["--world", str(world), "--robots", "1", "--max-sim-time", "0.5",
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
        teleop_script.main(["--world", str(world), "--robots", "2", "--no-wait", "--out", str(out)])
    assert "no start cell for robot(s) [2]" in capsys.readouterr().err


def test_person_is_the_operator_of_the_maxq_executive(tmp_path):
    """With the mission's MaxqExecutive, the teleop reads its help requests and the person takes
    a robot from it and hands it back through the mission's own arbiters."""
    spec = parse_world_spec(TELEOP_WORLD)
    path = tmp_path / f"{spec.name}.yaml"
    path.write_text(TELEOP_WORLD)
    fake, teleop, simulator = _semi_autonomous_teleop(path)
    assert not teleop.arbiters and not teleop.diagram.HasInputPort("robot1.command")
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
    metrics = teleop_script.main([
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
    fake, teleop, simulator = _semi_autonomous_teleop(path)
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
