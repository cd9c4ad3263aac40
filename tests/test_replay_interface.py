"""ReplayRescue (the task's interface replayed over recorded 3D primitives) and the
MaxqExecutive's reading of the robot's sensors, without physics."""

import math

import numpy as np
import pytest

from maxq.domains.usar.experiments import make_learner
from maxq.domains.usar.interface import Observation, Outcome, Primitive as TaskPrimitive
from systems.executive import MaxqExecutive, MaxqExecutiveConfig, RobotRun
from systems.primitives import Primitive
from systems.replay_interface import (WAIT, NeedPrimitive, NeedWait, PrimitiveRecord, ReplayRescue,
                                      snap_pose)
from systems.observations import OBS_FIELDS, OBS_HEADER, OBS_SIZE
from worlds.grid import Grid

from replay_worlds import ROOM


def _rescue():
    iface = ReplayRescue(ROOM, [(0, 0, 0)])
    iface.begin_step(0)
    return iface


def test_a_step_replays_recorded_primitives_in_order_then_asks_for_the_next():
    iface = _rescue()
    iface.begin_pass(0)
    with pytest.raises(NeedPrimitive) as need:
        iface.execute(0, TaskPrimitive.FORWARD)
    assert need.value.primitive == TaskPrimitive.FORWARD
    iface.record(0, PrimitiveRecord(primitive=TaskPrimitive.FORWARD, outcome=Outcome.MOVED,
                                    pose=(0, 1, 0), clock=2.4))
    iface.begin_pass(0)
    assert iface.pose(0) == (0, 0, 0)  # every pass starts from the step's start
    assert iface.execute(0, TaskPrimitive.FORWARD) == Outcome.MOVED
    assert iface.pose(0) == (0, 1, 0) and iface.clock(0) == 2.4
    with pytest.raises(NeedPrimitive):
        iface.execute(0, TaskPrimitive.SCAN)
    with pytest.raises(NeedWait):
        iface.spend(0, 1.0)


def test_a_pass_that_asks_for_other_primitives_is_an_error():
    iface = _rescue()
    iface.record(0, PrimitiveRecord(primitive=TaskPrimitive.SCAN, outcome=Outcome.SCANNED,
                                    pose=(0, 0, 0), clock=8.0))
    iface.begin_pass(0)
    with pytest.raises(RuntimeError, match="same primitives on every pass"):
        iface.execute(0, TaskPrimitive.FORWARD)


def test_waits_and_scans_replay_with_their_readings():
    iface = _rescue()
    obs = Observation(classes=(0, -1, -1, 0), walls=(False, True, True, False))
    iface.record(0, PrimitiveRecord(primitive=WAIT, outcome=None, pose=(0, 0, 0), clock=1.0))
    iface.record(0, PrimitiveRecord(primitive=TaskPrimitive.SCAN, outcome=Outcome.SCANNED,
                                    pose=(0, 0, 0), clock=9.0, observation=obs))
    iface.begin_pass(0)
    iface.spend(0, 1.0)
    assert iface.execute(0, TaskPrimitive.SCAN) == Outcome.SCANNED
    assert iface.observe_neighbours(0) == obs


def test_tags_are_scored_against_the_victims():
    iface = _rescue()
    assert iface.tag(0, 1, 2) is False  # the decoy
    assert iface.false_tags() == 1 and iface.victims_found() == 0


def test_snap_pose_uses_the_world_spec_grid():
    grid = Grid(0.6, 2)
    assert snap_pose(0.3, 0.9, 0.0, grid=grid) == (0, 0, 0)
    assert snap_pose(1.5, 0.3, math.pi / 2 + 0.2, grid=grid) == (1, 2, 1)
    assert snap_pose(0.3, 0.3, -math.pi / 2, grid=grid)[2] == 3


@pytest.fixture(scope="module")
def executive():
    return MaxqExecutive(ROOM, ["robot1"], make_learner("maxq"), cell_size=0.6,
                         num_rows=ROOM.height)


def _obs_vector(cells):
    v = np.zeros(OBS_SIZE)
    v[0], v[1], v[2] = 1, 0, 0
    h = len(OBS_HEADER)
    for i, fields in enumerate(cells):
        for name, value in fields.items():
            v[h + i * len(OBS_FIELDS) + OBS_FIELDS.index(name)] = value
    return v


def test_blocked_edges_become_walls_unless_the_cell_behind_was_seen(executive):
    cells = [dict(row=0, col=1, terrain=0), dict(row=-1, col=0, terrain=2, blocked=1, n_points=3),
             dict(row=0, col=-1, terrain=2, blocked=1, n_points=40), dict(row=1, col=0, terrain=-1)]
    obs = executive.machine.parts.outcomes.observation_of(_obs_vector(cells))
    assert obs.walls == (False, True, False, False)
    assert obs.classes == (0, -1, 2, -1)
    assert obs.far_walls == (False,) * 4


def test_far_walls_are_read_across_unblocked_edges_only(executive):
    cells = [dict(row=0, col=1, terrain=0, far_wall=1),
             dict(row=-1, col=0, terrain=2, blocked=1, n_points=3, far_wall=1),
             dict(row=0, col=-1, terrain=0), dict(row=1, col=0, terrain=0, far_wall=1)]
    obs = executive.machine.parts.outcomes.observation_of(_obs_vector(cells))
    assert obs.far_walls == (True, False, False, True)


def test_outcomes_from_the_ins(executive):
    flat = np.zeros(6)
    moved = executive.machine.parts.outcomes.outcome_of(Primitive.FORWARD, flat, flat, 0.01, True)
    climbed = executive.machine.parts.outcomes.outcome_of(Primitive.FORWARD, flat, flat, 0.3, True)
    blocked = executive.machine.parts.outcomes.outcome_of(Primitive.BACKWARD, flat, flat, 0.0, False)
    fell = executive.machine.parts.outcomes.outcome_of(Primitive.FORWARD, flat, np.array([0, 0, -0.3, 0, 0.4, 0]),
                                0.4, True)
    assert (moved, climbed, blocked, fell) == (Outcome.MOVED, Outcome.CLIMBED, Outcome.BLOCKED,
                                               Outcome.FELL)
    assert executive.machine.parts.outcomes.outcome_of(Primitive.SCAN, flat, flat, 0.0, False) == Outcome.SCANNED
    assert executive.machine.parts.outcomes.outcome_of(Primitive.ROTATE_LEFT, flat, flat, 0.0, False) == \
        Outcome.ROTATED


def test_a_sweep_reports_cells_seen_in_half_of_its_updates(executive):
    run = RobotRun()
    run.detection_updates = 6
    run.detections = {(1, 1): (6, 6 * 0.8), (1, 2): (1, 0.55), (0, 2): (3, 3 * 0.3)}
    reports = {(d.row, d.col): d.high_certainty
               for d in run.reports(repeat_fraction=0.5, high_certainty=0.6, height=2, width=3)}
    assert reports == {(1, 1): True, (0, 2): False}


def test_bad_executive_settings_are_named():
    with pytest.raises(ValueError, match="control_mode"):
        MaxqExecutiveConfig(control_mode="manual").validate()
    with pytest.raises(ValueError, match="repeat_fraction"):
        MaxqExecutiveConfig(repeat_fraction=1.5).validate()
    with pytest.raises(ValueError, match="centre_offset"):
        MaxqExecutiveConfig(centre_offset=0.0).validate()
    with pytest.raises(ValueError, match="no start for robot"):
        MaxqExecutive(ROOM, ["robot2"], make_learner("maxq"), cell_size=0.6,
                      num_rows=ROOM.height)
