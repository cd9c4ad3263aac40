"""The scripted HumanOperator without physics: a robot that asked because it is stuck is driven
free first (backed out, else driven on, else turned into another open neighbour, each way tried
until one gets it out), then towards unseen cells."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from maxq.domains.usar.team_map import TeamMap
from systems.command_arbiter import OPERATOR, HelpReason, encode_seq
from systems.human_operator import HumanOperator, HumanOperatorConfig
from systems.primitives import Primitive, Status
from worlds.spec import parse_world_spec

CORRIDOR = parse_world_spec("""name: operator_corridor
cell_size: 0.6
wall_height: 1.0
floor: |
  #########
  #. 1 . r#
  #########
""")


def _pose(row, col, yaw=0.0):
    return np.array([(col + 0.5) * 0.6, (CORRIDOR.height - row - 0.5) * 0.6, 0.11, 0, 0, yaw])


def _operator(pose):
    op = HumanOperator(CORRIDOR, ["robot1"], HumanOperatorConfig(delay_s=1.0))
    context = op.CreateDefaultContext()
    op.GetInputPort("team_map").FixValue(context, TeamMap(1, [(0, 1)]))
    op.GetInputPort("robot1.ground_truth_pose").FixValue(context, pose)
    op.GetInputPort("robot1.status").FixValue(context, [float(Status.IDLE), 0.0, 0.0])
    return op, context


@pytest.mark.parametrize("cell,yaw,plan", [
    ((0, 1), 0.0, [Primitive.BACKWARD]),  # facing east: back out west into (0, 0)
    ((0, 1), np.pi, [Primitive.BACKWARD]),  # facing west: back out east into (0, 2)
    # Facing south: behind (north) is the wall; left of south is east, (0, 2): turn to face
    # east (the rotations are to absolute headings: ROTATE_FRONT faces east) and drive.
    ((0, 1), -np.pi / 2, [Primitive.ROTATE_FRONT, Primitive.FORWARD]),
    ((0, 0), 0.0, [Primitive.FORWARD]),  # walls behind and beside: only ahead is free
    # At (0, 2) facing west: behind (0, 3) is rubble, ahead (0, 1) open floor comes first.
    ((0, 2), np.pi, [Primitive.FORWARD]),
], ids=["back-west", "back-east", "turn-left", "ahead", "open-before-rubble"])
def test_a_stuck_robot_is_driven_into_a_free_neighbour(cell, yaw, plan):
    op, context = _operator(_pose(*cell, yaw))
    assert op._free_plans(context, 0)[0] == plan


def test_a_stuck_request_starts_with_the_freeing_drive_then_plans_from_there():
    op, context = _operator(_pose(0, 1, 0.0))
    op.GetInputPort("robot1.help_request").FixValue(context, [1.0, float(HelpReason.STUCK)])
    sim = Simulator(op, context)
    sim.AdvanceTo(1.25)
    assert op.GetOutputPort("robot1.operator_status").Eval(context)[1] == 1.0  # took it
    code, seq = op.GetOutputPort("robot1.operator_command").Eval(context)
    assert Primitive(int(code)) == Primitive.BACKWARD
    # The robot backed into (0, 0); the drive towards unseen cells is planned from there.
    op.GetInputPort("robot1.ground_truth_pose").FixValue(context, _pose(0, 0, 0.0))
    op.GetInputPort("robot1.status").FixValue(
        context, [float(Status.DONE), float(encode_seq(int(seq), OPERATOR)), 2.0])
    sim.AdvanceTo(1.45)
    code, _ = op.GetOutputPort("robot1.operator_command").Eval(context)
    assert Primitive(int(code)) != Primitive.BACKWARD
    assert op.get_runs(context)[0].active


def test_a_request_for_no_frontier_is_not_a_freeing_drive():
    op, context = _operator(_pose(0, 1, 0.0))
    op.GetInputPort("robot1.help_request").FixValue(context, [1.0, float(HelpReason.NO_FRONTIER)])
    sim = Simulator(op, context)
    sim.AdvanceTo(1.25)
    code, _ = op.GetOutputPort("robot1.operator_command").Eval(context)
    assert Primitive(int(code)) != Primitive.BACKWARD


def test_the_freeing_ways_go_straight_first_then_turn_open_floor_before_rubble():
    # At (0, 2) facing east: behind (0, 1) open, ahead (0, 3) rubble; walls north and south.
    op, context = _operator(_pose(0, 2, 0.0))
    assert op._free_plans(context, 0) == [[Primitive.BACKWARD], [Primitive.FORWARD]]


def _finish(op, context, sim, pose, state, until):
    _, seq = op.GetOutputPort("robot1.operator_command").Eval(context)
    op.GetInputPort("robot1.ground_truth_pose").FixValue(context, pose)
    op.GetInputPort("robot1.status").FixValue(
        context, [float(state), float(encode_seq(int(seq), OPERATOR)), 3.0])
    sim.AdvanceTo(until)
    return Primitive(int(op.GetOutputPort("robot1.operator_command").Eval(context)[0]))


def test_a_way_that_leaves_the_robot_where_it_was_stuck_is_followed_by_the_next_one():
    op, context = _operator(_pose(0, 2, 0.0))
    op.GetInputPort("robot1.help_request").FixValue(context, [1.0, float(HelpReason.STUCK)])
    sim = Simulator(op, context)
    sim.AdvanceTo(1.25)
    assert Primitive(int(op.GetOutputPort("robot1.operator_command").Eval(context)[0])) == \
        Primitive.BACKWARD
    # The backward drive stalled on the rubble: the operator drives it on instead.
    assert _finish(op, context, sim, _pose(0, 2, 0.0), Status.STUCK, 1.45) == Primitive.FORWARD
    # That got it out into (0, 3): no more freeing; the drive towards unseen cells follows.
    _finish(op, context, sim, _pose(0, 3, 0.0), Status.DONE, 1.65)
    run = op.get_runs(context)[0]
    assert run.free_ways == [] and not run.replan  # replan is cleared when the drive is planned
