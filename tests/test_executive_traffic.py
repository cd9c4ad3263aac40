"""The MaxqExecutive's team traffic rules and recovery, without physics: a robot pushed off its
cell, yielding to and waiting for teammates, backing off, re-centring, turning back to the task
heading, and stalls against a teammate."""

import math
from types import SimpleNamespace as NS

import numpy as np
import pytest

from maxq.domains.usar.experiments import make_learner
from maxq.domains.usar.interface import Outcome, Primitive as TaskPrimitive
from maxq.domains.usar.task_config import TaskConfig
from systems.executive import Detour, Lead, MaxqExecutive, MaxqExecutiveConfig, Phase, RobotRun
from systems.executive.traffic import TrafficRules
from systems.primitives import Primitive, Status
from systems.replay_interface import PrimitiveRecord, replay_team
from worlds.spec import parse_world_spec

from replay_worlds import ROOM


PAIR = parse_world_spec("""name: replay_pair
cell_size: 0.6
wall_height: 1.0
floor: |
  #########
  #1 . . .#
  #       #
  #. . . 2#
  #########
""")


@pytest.fixture(scope="module")
def pair():
    exe = MaxqExecutive(PAIR, ["robot1", "robot2"], make_learner("maxq"), cell_size=0.6,
                        num_rows=PAIR.height)
    return exe, exe.CreateDefaultContext()


def _centre(row, col, dx=0.0, dy=0.0):
    return np.array([(col + 0.5) * 0.6 + dx, (PAIR.height - row - 0.5) * 0.6 + dy, 0.11,
                     0.0, 0.0, 0.0])


def test_a_robot_pushed_well_into_another_cell_continues_from_there(pair):
    exe, _ = pair
    # A rotation that ended with the INS well inside the cell south of the task's: relocalized.
    assert exe.machine.parts.outcomes.task_pose((0, 1, 0), _centre(1, 1, dy=0.1), Primitive.ROTATE_LEFT)[:2] == (1, 1)
    # Just over the edge (within relocalize_depth): INS drift, the task's cell stands.
    assert exe.machine.parts.outcomes.task_pose((0, 1, 0), _centre(1, 1, dy=0.25), Primitive.SCAN)[:2] == (0, 1)
    # A move pushed sideways into a third cell ends there; a plain move ends ahead.
    assert exe.machine.parts.outcomes.task_pose((0, 1, 0), _centre(1, 2), Primitive.FORWARD)[:2] == (1, 2)
    assert exe.machine.parts.outcomes.task_pose((0, 1, 0), _centre(0, 2, dy=0.2), Primitive.FORWARD)[:2] == (0, 2)


def test_a_move_blocked_near_a_teammate_yields(pair):
    exe, context = pair
    exe.input("robot1", "ins_pose").FixValue(context, _centre(0, 0))
    exe.input("robot2", "ins_pose").FixValue(context, _centre(0, 1, dx=0.2))
    assert exe.machine.parts.traffic.teammate_blocking(exe.readings(context), 0, (0, 0, 0), Primitive.FORWARD)
    assert not exe.machine.parts.traffic.teammate_blocking(exe.readings(context), 0, (0, 0, 3), Primitive.FORWARD)  # south
    exe.input("robot2", "ins_pose").FixValue(context, _centre(1, 3))
    assert not exe.machine.parts.traffic.teammate_blocking(exe.readings(context), 0, (0, 0, 0), Primitive.FORWARD)
    # A teammate touching the robot (centres 0.5 m apart) blocks whatever the target.
    exe.input("robot2", "ins_pose").FixValue(context, _centre(0, 0, dx=0.5))
    assert exe.machine.parts.traffic.teammate_blocking(exe.readings(context), 0, (0, 0, 3), Primitive.FORWARD)


def test_a_move_a_teammate_blocked_teaches_the_map_no_obstacle():
    team = replay_team(PAIR, [(0, 0, 0), (1, 3, 0)],
                       config=TaskConfig(bump_marks="edge"))  # as the executive sets it
    iface = team.iface
    for blocked_by_robot, wall in ((True, False), (False, True)):
        iface.begin_step(0)
        iface.begin_pass(0)
        iface.record(0, PrimitiveRecord(primitive=TaskPrimitive.FORWARD, outcome=Outcome.BLOCKED,
                                        pose=(0, 0, 0), clock=3.4,
                                        blocked_by_robot=blocked_by_robot))
        iface.begin_pass(0)
        s = team.refresh_state(0)
        team._move(0, s, 0, forward=True)
        assert iface.blocked_by_robot(0) == blocked_by_robot
        assert team.map.view(0).wall_at(0, 0, 0) == wall


def test_a_robot_with_nothing_reachable_stands_by_while_a_teammate_explores():
    def state(**kw):
        return NS(fallen=False, disabled=False, **kw)

    s = NS(team=NS(states=[state(), state()]), runs=[RobotRun(), RobotRun()])
    assert TrafficRules.stands_by(s, 0)  # robot 2 still explores
    s.runs[1].phase = Phase.STANDBY
    assert not TrafficRules.stands_by(s, 0)  # nobody explores: the mission is over
    s.runs[1].phase = Phase.DONE
    assert not TrafficRules.stands_by(s, 0)
    s.runs[1].phase = Phase.IDLE
    s.team.states[0].fallen = True
    assert not TrafficRules.stands_by(s, 0)  # a fallen robot does not wait


def test_a_rotation_waits_while_a_teammate_next_to_it_turns(pair):
    exe, context = pair
    exe.input("robot1", "ins_pose").FixValue(context, _centre(0, 0))
    exe.input("robot2", "ins_pose").FixValue(context, _centre(0, 1))
    s = NS(runs=[RobotRun(), RobotRun(phase=Phase.PRIMITIVE, primitive=Primitive.ROTATE_LEFT)])
    assert exe.machine.parts.traffic.rotation_blocked(exe.readings(context), s.runs, 0, 5.0)
    s.runs[1].primitive = Primitive.FORWARD  # a teammate driving by is no reason to wait
    assert not exe.machine.parts.traffic.rotation_blocked(exe.readings(context), s.runs, 0, 5.0)
    # First come, first served: a teammate waiting for clearance since before robot 1 looked
    # turns first; one that began waiting later waits for robot 1.
    s.runs[1] = RobotRun(phase=Phase.CLEARANCE, started=3.0, primitive=Primitive.ROTATE_LEFT)
    assert exe.machine.parts.traffic.rotation_blocked(exe.readings(context), s.runs, 0, 5.0)
    s.runs[0] = RobotRun(phase=Phase.CLEARANCE, started=2.0, primitive=Primitive.SCAN)
    assert not exe.machine.parts.traffic.rotation_blocked(exe.readings(context), s.runs, 0, 5.0)
    assert exe.machine.parts.traffic.rotation_blocked(exe.readings(context), s.runs, 1, 5.0)
    s.runs[0], s.runs[1] = RobotRun(), RobotRun(phase=Phase.PRIMITIVE,
                                                primitive=Primitive.ROTATE_BACK)
    exe.input("robot2", "ins_pose").FixValue(context, _centre(1, 1))  # diagonal: 0.85 m
    assert not exe.machine.parts.traffic.rotation_blocked(exe.readings(context), s.runs, 0, 5.0)


def test_the_same_way_blocked_by_a_teammate_twice_is_an_ordinary_block(pair):
    exe, _ = pair
    run = RobotRun()
    assert exe.machine.parts.traffic.first_block(run, (0, 1), 10.0)
    assert not exe.machine.parts.traffic.first_block(run, (0, 1), 30.0)  # again within 60 s: go around
    assert exe.machine.parts.traffic.first_block(run, (1, 0), 31.0)  # another way
    assert exe.machine.parts.traffic.first_block(run, (0, 1), 100.0)  # long after


def _single(mode="autonomous"):
    exe = MaxqExecutive(ROOM, ["robot1"], make_learner("maxq", control_mode=mode),
                        cell_size=0.6, num_rows=ROOM.height,
                        config=MaxqExecutiveConfig(control_mode=mode))
    context = exe.CreateDefaultContext()
    return exe, context, exe.get_state(context)


def _finish(exe, context, s, primitive, state, seq, pose, t=4.0):
    """Robot 1's ``primitive`` (commanded with ``seq``) finished with ``state`` at ``pose``."""
    run = s.runs[0]
    run.primitive, run.task_primitive = primitive, int(TaskPrimitive[primitive.name])
    run.seq, run.started, run.finished_at, run.start_pose = seq, 0.0, -1.0, tuple(pose)
    exe.input("robot1", "ins_pose").FixValue(context, pose)
    exe.input("robot1", "status").FixValue(context, [float(state), float(seq), 1.0])
    return exe.machine.runner.poll(exe.readings(context), s, 0, t)


@pytest.mark.parametrize("mode", ["autonomous", "semi-autonomous"])
def test_a_robot_stuck_three_times_in_a_row_asks_for_help_only_semi_autonomously(mode):
    exe, context, s = _single(mode)
    pose = np.array([0.3, 0.9, 0.11, 0.0, 0.0, 0.0])  # cell (0, 0), facing east

    def finish(state, seq):
        return _finish(exe, context, s, Primitive.FORWARD, state, seq, pose)

    assert not finish(Status.STUCK, 1).stuck  # one stall is a bump
    assert not finish(Status.DONE, 2).stuck  # not in a row
    assert not finish(Status.STUCK, 3).stuck
    assert not finish(Status.STUCK, 4).stuck
    assert finish(Status.STUCK, 5).stuck == (mode == "semi-autonomous")
    assert s.runs[0].stuck_reports == 3


@pytest.mark.parametrize("yaw, drive, end", [
    (0.3, Primitive.FORWARD, (0.9, 0.9)),  # still facing east: forward into (0, 1)
    (0.9, Primitive.BACKWARD, (0.3, 0.3)),  # the turn stalled past 45 deg: backward into (1, 0)
])
def test_a_robot_that_cannot_turn_drives_out_of_its_cell(yaw, drive, end):
    # The recovery drive is judged from the heading the robot faces now (the move controller
    # drives along the grid heading nearest its yaw), and, no move of the task's, it is not
    # preceded by a turn back to the task's heading.

    exe, context, s = _single()
    s.team.map.record_class(0, 0, 1, 0)  # the map holds (0, 1), east, and (1, 0), south, open
    s.team.map.record_class(0, 1, 0, 0)
    pose = np.array([0.3, 0.9, 0.11, 0.0, 0.0, yaw])  # cell (0, 0), the task: facing east
    assert _finish(exe, context, s, Primitive.ROTATE_LEFT, Status.STUCK, 1, pose) is not None
    # Stuck turning twice in a row: a recovery drive (the other way is off the map), no record.
    assert _finish(exe, context, s, Primitive.ROTATE_LEFT, Status.STUCK, 2, pose) is None
    run = s.runs[0]
    assert run.primitive == drive and run.detour == Detour.RECOVERY
    assert run.task_primitive == int(TaskPrimitive.ROTATE_LEFT)
    # The drive ends in the next cell: the task hears of its rotation from there, failed.
    exe.input("robot1", "ins_pose").FixValue(context, np.array([*end, 0.11, 0, 0, yaw]))
    exe.input("robot1", "status").FixValue(context, [float(Status.DONE), float(run.seq), 2.5])
    rec = exe.machine.runner.poll(exe.readings(context), s, 0, 8.0)
    assert rec.primitive == TaskPrimitive.ROTATE_LEFT and rec.outcome == Outcome.ROTATED
    assert rec.pose == ((0, 1, 0) if yaw < 0.5 else (1, 0, 1))
    assert rec.turn_failed and not run.detour == Detour.RECOVERY
    # Without a traversable cell behind or ahead there is no recovery drive.
    exe, context, s = _single()
    _finish(exe, context, s, Primitive.ROTATE_LEFT, Status.STUCK, 1, pose)
    rec = _finish(exe, context, s, Primitive.ROTATE_LEFT, Status.STUCK, 2, pose)
    assert rec is not None and not rec.turn_failed


def test_a_move_blocked_twice_backs_off_and_maps_nothing_once_per_way():

    exe, context, s = _single()
    for cell in ((0, 0), (0, 1), (0, 2)):
        s.team.map.record_class(0, *cell, 0)
    s.team.iface._views[0].pose = (0, 1, 0)  # the task has robot 1 in (0, 1), facing east
    pose = np.array([0.9, 0.78, 0.11, 0.0, 0.0, -0.2])  # off the centre line, yawed 11 deg
    assert _finish(exe, context, s, Primitive.FORWARD, Status.STUCK, 1, pose) is None  # retry
    assert _finish(exe, context, s, Primitive.FORWARD, Status.STUCK, 2, pose) is None
    run = s.runs[0]
    assert run.primitive == Primitive.BACKWARD and run.detour == Detour.BACK_OFF
    assert run.task_primitive == int(TaskPrimitive.FORWARD)
    # It backs off into (0, 0): the task hears its FORWARD blocked, from there, no obstacle.
    exe.input("robot1", "ins_pose").FixValue(context, np.array([0.3, 0.9, 0.11, 0, 0, 0.0]))
    exe.input("robot1", "status").FixValue(context, [float(Status.DONE), float(run.seq), 2.5])
    rec = exe.machine.runner.poll(exe.readings(context), s, 0, 8.0)
    assert rec.primitive == TaskPrimitive.FORWARD and rec.outcome == Outcome.BLOCKED
    assert rec.pose[:2] == (0, 0) and rec.blocked_by_robot and not run.detour == Detour.BACK_OFF
    # The same way blocked again soon after: an ordinary block (the map will learn it).
    s.team.iface._views[0].pose = (0, 1, 0)
    run.retries = 0  # (a new command)
    assert _finish(exe, context, s, Primitive.FORWARD, Status.STUCK, 4, pose, 20.0) is None
    rec = _finish(exe, context, s, Primitive.FORWARD, Status.STUCK, 5, pose, 24.0)
    assert rec.outcome == Outcome.BLOCKED and rec.pose[:2] == (0, 1)
    assert not rec.blocked_by_robot


def test_a_robot_off_its_cell_centre_re_centres_before_a_move_or_a_sweep():

    exe, context, s = _single()
    run = s.runs[0]
    s.team.iface._views[0].pose = (0, 0, 0)  # the task has robot 1 in (0, 0), facing east

    def command(task_primitive, x, y, t=1.0):
        exe.input("robot1", "ins_pose").FixValue(context, np.array([x, y, 0.11, 0, 0, 0.0]))
        exe.machine.runner.command(exe.readings(context), s, run, 0, task_primitive, t)
        return run.primitive

    # 0.15 m south of the row's centre line: CENTRE first, then the FORWARD.
    assert command(TaskPrimitive.FORWARD, 0.3, 0.75) == Primitive.CENTRE and run.lead == Lead.CENTRE
    assert run.task_primitive == int(TaskPrimitive.FORWARD)
    exe.input("robot1", "ins_pose").FixValue(context, np.array([0.3, 0.9, 0.11, 0, 0, 0.0]))
    exe.input("robot1", "status").FixValue(context, [float(Status.DONE), float(run.seq), 5.0])
    assert exe.machine.runner.poll(exe.readings(context), s, 0, 6.0) is None
    assert run.primitive == Primitive.FORWARD and not run.lead == Lead.CENTRE
    assert run.outcomes == {"CENTRE:DONE": 1}
    # A CENTRE that ended STUCK is not a stuck report; the move follows all the same.
    command(TaskPrimitive.BACKWARD, 0.3, 1.05)
    assert run.primitive == Primitive.CENTRE
    exe.input("robot1", "status").FixValue(context, [float(Status.STUCK), float(run.seq), 5.0])
    assert exe.machine.runner.poll(exe.readings(context), s, 0, 7.0) is None
    assert run.primitive == Primitive.BACKWARD and run.stuck_reports == 0
    # Off-centre along the move only: no CENTRE (the move's target is the next cell's
    # centre); a sweep from there re-centres; near the centre nothing does.
    assert command(TaskPrimitive.FORWARD, 0.45, 0.9) == Primitive.FORWARD
    assert command(TaskPrimitive.SCAN, 0.45, 0.9) == Primitive.CENTRE
    assert command(TaskPrimitive.SCAN, 0.38, 0.85) == Primitive.SCAN
    # Over the cell's edge by the INS (the task's cell and the INS's differ): no CENTRE,
    # which would drive to the other cell's centre.
    assert command(TaskPrimitive.SCAN, 0.64, 0.9) == Primitive.SCAN


def test_a_move_after_a_centre_waits_for_clearance_without_centring_again():

    exe, context, s = _single()
    run = s.runs[0]
    s.team.iface._views[0].pose = (0, 0, 0)
    off_centre = np.array([0.3, 0.75, 0.11, 0, 0, 0.0])  # 0.15 m south of the row's line
    exe.input("robot1", "ins_pose").FixValue(context, off_centre)
    wait = [False]
    exe.machine.parts.traffic.must_wait = lambda *args: wait[0]

    def update(t):
        context.SetTime(t)
        exe.machine.update(exe.readings(context), exe.get_state(context), t)

    # The CENTRE ends STUCK where it began; its FORWARD must wait for turning clearance.
    exe.machine.runner.command(exe.readings(context), s, run, 0, TaskPrimitive.FORWARD, 1.0)
    assert run.primitive == Primitive.CENTRE
    exe.input("robot1", "status").FixValue(context, [float(Status.STUCK), float(run.seq), 5.0])
    wait[0] = True
    assert exe.machine.runner.poll(exe.readings(context), s, 0, 6.0) is None
    assert run.phase == Phase.CLEARANCE and run.primitive == Primitive.FORWARD
    # Cleared: the FORWARD itself, not a second CENTRE from the same spot.
    wait[0] = False
    update(7.0)
    assert run.phase == Phase.PRIMITIVE and run.primitive == Primitive.FORWARD
    assert run.task_primitive == int(TaskPrimitive.FORWARD)
    # A CENTRE that waited for clearance itself is still a CENTRE once cleared.
    wait[0] = True
    exe.machine.runner.command(exe.readings(context), s, run, 0, TaskPrimitive.SCAN, 8.0)
    assert run.phase == Phase.CLEARANCE and run.primitive == Primitive.CENTRE
    wait[0] = False
    update(9.0)
    assert run.phase == Phase.PRIMITIVE and run.primitive == Primitive.CENTRE and run.lead == Lead.CENTRE


def test_a_move_of_a_robot_yawed_off_the_task_heading_turns_back_first():

    exe, context, s = _single()
    run = s.runs[0]
    yawed = np.array([0.3, 0.9, 0.11, 0.0, 0.0, -1.0])  # the task has it facing east
    exe.input("robot1", "ins_pose").FixValue(context, yawed)
    exe.machine.runner.command(exe.readings(context), s, run, 0, TaskPrimitive.FORWARD, 1.0)
    assert run.primitive == Primitive.ROTATE_FRONT and run.lead == Lead.ALIGN
    # Turned back: the FORWARD follows.
    exe.input("robot1", "ins_pose").FixValue(context, np.array([0.3, 0.9, 0.11, 0, 0, 0.02]))
    exe.input("robot1", "status").FixValue(context, [float(Status.DONE), float(run.seq), 3.0])
    assert exe.machine.runner.poll(exe.readings(context), s, 0, 4.0) is None
    assert run.primitive == Primitive.FORWARD and not run.lead == Lead.ALIGN
    # A robot that cannot turn back hears its move was blocked, with nothing mapped.
    exe.input("robot1", "ins_pose").FixValue(context, yawed)
    exe.machine.runner.command(exe.readings(context), s, run, 0, TaskPrimitive.FORWARD, 6.0)
    assert run.primitive == Primitive.ROTATE_FRONT
    exe.input("robot1", "status").FixValue(context, [float(Status.STUCK), float(run.seq), 3.0])
    rec = exe.machine.runner.poll(exe.readings(context), s, 0, 9.0)
    assert rec.primitive == TaskPrimitive.FORWARD and rec.outcome == Outcome.BLOCKED
    assert rec.blocked_by_robot and rec.pose[:2] == (0, 0)
    # A blocked move's re-command turns back already from 25 deg off (a post caught it).
    run.retries = 0
    slewed = np.array([0.3, 0.9, 0.11, 0.0, 0.0, math.radians(25.0)])
    s.team.map.record_class(0, 0, 1, 0)
    assert _finish(exe, context, s, Primitive.FORWARD, Status.STUCK, 20, slewed, 12.0) is None
    assert run.primitive == Primitive.ROTATE_FRONT and run.lead == Lead.ALIGN
    # Aligned already: no rotation first.
    exe.input("robot1", "ins_pose").FixValue(context, np.array([0.3, 0.9, 0.11, 0, 0, 0.5]))
    exe.machine.runner.command(exe.readings(context), s, run, 0, TaskPrimitive.FORWARD, 10.0)
    assert run.primitive == Primitive.FORWARD and not run.lead == Lead.ALIGN


def test_a_stall_against_a_teammate_is_not_counted_as_stuck():
    exe = MaxqExecutive(PAIR, ["robot1", "robot2"], make_learner("maxq"), cell_size=0.6,
                        num_rows=PAIR.height,
                        config=MaxqExecutiveConfig(control_mode="semi-autonomous"))
    context = exe.CreateDefaultContext()
    s = exe.get_state(context)
    run = s.runs[0]
    exe.input("robot2", "ins_pose").FixValue(context, _centre(0, 1, dx=0.1))  # in the way
    for seq in (1, 2, 3, 4):
        rec = _finish(exe, context, s, Primitive.FORWARD, Status.STUCK, seq, _centre(0, 0))
        if rec is not None:
            assert not rec.stuck
    assert run.stuck_reports == 0
    exe.input("robot2", "ins_pose").FixValue(context, _centre(1, 3))  # gone
    for seq in (5, 6, 7):
        rec = _finish(exe, context, s, Primitive.FORWARD, Status.STUCK, seq, _centre(0, 0))
    assert run.stuck_reports == 3 and rec.stuck


def test_a_move_waits_while_a_teammate_drives_into_the_same_cell(pair):
    """Robots 1 and 2 of World 3 seed 0 were commanded into one free cell half a second apart
    and wedged there; a move into the cell a teammate's move goes to waits for it."""
    exe, context = pair
    # Robot 1 in (1, 0) facing north (heading 1), robot 2 in (0, 1) facing west (heading 2):
    # both FORWARDs go to (0, 0).
    views = [NS(pose=(1, 0, 1)), NS(pose=(0, 1, 2))]
    s = NS(team=NS(iface=NS(view=lambda k: views[k])),
           runs=[RobotRun(primitive=Primitive.FORWARD),
                 RobotRun(phase=Phase.PRIMITIVE, primitive=Primitive.FORWARD)])
    assert exe.machine.parts.traffic.move_contested(s, 0, 5.0) and exe.machine.parts.traffic.must_wait(exe.readings(context), s, 0, 5.0)
    s.runs[1].primitive = Primitive.BACKWARD  # robot 2 backs into (0, 2): no conflict
    assert not exe.machine.parts.traffic.move_contested(s, 0, 5.0)
    s.runs[1] = RobotRun(phase=Phase.YIELD, primitive=Primitive.FORWARD)  # retrying it soon
    assert exe.machine.parts.traffic.move_contested(s, 0, 5.0)
    # First come, first served between two waiting for the cell.
    s.runs = [RobotRun(phase=Phase.CLEARANCE, started=2.0, primitive=Primitive.FORWARD),
              RobotRun(phase=Phase.CLEARANCE, started=3.0, primitive=Primitive.FORWARD)]
    assert not exe.machine.parts.traffic.move_contested(s, 0, 5.0)
    assert exe.machine.parts.traffic.move_contested(s, 1, 5.0)
    s.runs[1].phase = Phase.DONE
    assert not exe.machine.parts.traffic.move_contested(s, 0, 5.0) and not exe.machine.parts.traffic.move_contested(
        NS(team=s.team, runs=[RobotRun(primitive=Primitive.FORWARD), s.runs[1]]), 0,
        5.0)
