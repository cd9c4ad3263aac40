"""The fast copies of Context state (Drake clones abstract state at every update): a copy is
independent of its original (changing one never changes the other) and behaves the same.

Fast: no physics."""

import copy
from types import SimpleNamespace as NS

import numpy as np
import pytest

from maxq.domains import taxi
from maxq.domains.usar.executor import StackExecutor
from maxq.domains.usar.team_map import UNKNOWN, OccupancyGrid, TeamMap
from maxq.maxq_q import MaxqLearner
from maxq.random_stream import RandomStream
from systems.executive import RobotRun
from systems.mission_monitor import MonitorState, explored_fraction
from worlds.spec import Terrain

from test_frontier_map import OPEN, Rig, _obs


def _taxi_learner(variant="maxq_q"):
    mdp = taxi.taxi_mdp()
    learner = MaxqLearner(taxi.taxi_hierarchy(), mdp.info, exploration=taxi.maxq_exploration(),
                          learning_rate=taxi.LEARNING_RATE, variant=variant)
    return mdp, learner


def _train(learner, mdp, seed, episodes=5):
    stream = RandomStream(seed)
    return [learner.run_episode(mdp, stream, max_steps=300).steps for _ in range(episodes)]


def _same_tables(a, b):
    ta, tb = a.tables(), b.tables()
    assert ta.keys() == tb.keys()
    return all(np.array_equal(ta[k], tb[k]) for k in ta)


@pytest.mark.parametrize("variant", ["maxq_q", "maxq_0"])
def test_a_learner_copy_learns_apart_from_its_original(variant):
    mdp, learner = _taxi_learner(variant)
    _train(learner, mdp, seed=1)
    before = {k: v.copy() for k, v in learner.tables().items()}
    twin = copy.deepcopy(learner)
    _train(twin, mdp, seed=2)
    assert all(np.array_equal(learner.tables()[k], v) for k, v in before.items())
    assert not _same_tables(twin, learner)
    # ... and the other way round: training the original leaves the copy alone.
    frozen = {k: v.copy() for k, v in twin.tables().items()}
    _train(learner, mdp, seed=3)
    assert all(np.array_equal(twin.tables()[k], v) for k, v in frozen.items())
    # A copy of a copy, trained: neither ancestor changes.
    third = copy.deepcopy(twin)
    _train(third, mdp, seed=4)
    assert all(np.array_equal(twin.tables()[k], v) for k, v in frozen.items())


def test_a_learner_copy_learns_exactly_as_the_original_would():
    mdp, a = _taxi_learner()
    _, b = _taxi_learner()
    _train(a, mdp, seed=5)
    _train(b, mdp, seed=5)
    for _ in range(3):  # copy at every stage, as Drake does, and go on with the copy
        b = copy.deepcopy(b)
        copy.deepcopy(b)  # a second copy shares the tables too
        assert _train(a, mdp, seed=6, episodes=2) == _train(b, mdp, seed=6, episodes=2)
    assert _same_tables(a, b)


def test_a_copied_stack_executor_has_its_own_stack_and_stream():
    _, learner = _taxi_learner()
    ex = StackExecutor(learner, seed=3, learn=True, explore=True)
    ex._node, ex._child, ex._seq = [0, 1], [1, -1], [[object()], []]
    twin = copy.deepcopy(ex)
    assert twin.learner is not ex.learner and twin._stream is not ex._stream
    twin._node.append(2)
    twin._seq[0].append(object())
    twin._seq[1].append(object())
    assert ex._node == [0, 1] and len(ex._seq[0]) == 1 and ex._seq[1] == []
    assert twin._seq[0][0] is ex._seq[0][0]  # the states themselves are shared values
    assert [twin._stream.uniform() for _ in range(3)] == [ex._stream.uniform() for _ in range(3)]


def test_a_copied_robot_run_is_independent():
    run = RobotRun(start_pose=(1.0, 2.0, 0.1, 0.0, 0.0, 0.5), detections={(1, 2): (3, 2.1)},
                   robot_blocks={(0, 1): 5.0}, actions={"Scan": 2}, outcomes={"SCAN:SCANNED": 2})
    run.spent("scan", 4.0)
    twin = copy.deepcopy(run)
    assert twin == run
    twin.spent("scan", 1.0)
    twin.spent("wait", 2.0)
    twin.detections[(1, 2)] = (4, 3.0)
    twin.robot_blocks[(2, 2)] = 7.0
    twin.actions["Scan"] += 1
    twin.handover_scans.append("record")
    assert run.time_by_primitive == {"scan": [1, 4.0]}
    assert run.detections == {(1, 2): (3, 2.1)} and run.robot_blocks == {(0, 1): 5.0}
    assert run.actions == {"Scan": 2} and run.handover_scans == []


def test_a_copied_team_map_is_independent():
    team = TeamMap(1, [(2, 2)])
    team.record_visit(0, 2, 2, int(Terrain.OPEN))
    twin = copy.deepcopy(team)
    twin.record_class(0, 2, 3, int(Terrain.CLIMBABLE))
    twin.record_class(0, 9, 9, int(Terrain.OPEN))  # grows the copy's grids
    assert team.merged.class_at(2, 3) == UNKNOWN and not team.merged.contains(9, 9)
    assert twin.merged.class_at(2, 3) == int(Terrain.CLIMBABLE)
    assert twin.robots[0] is not team.robots[0]


def test_a_copied_monitor_state_is_independent():
    s = MonitorState(contacts={("robot1", "walls"): 1.0}, collisions=[(1.0, "robot1", "walls")],
                     stuck_run={"robot1": 0}, series=[(0.0, 0.1)])
    twin = copy.deepcopy(s)
    assert twin == s
    twin.contacts[("robot1", "walls")] = 2.0
    twin.collisions.append((2.0, "robot1", "walls"))
    twin.stuck_run["robot1"] = 1
    twin.series.append((1.0, 0.2))
    twin.explored_fraction = 0.5
    assert s == MonitorState(contacts={("robot1", "walls"): 1.0},
                             collisions=[(1.0, "robot1", "walls")], stuck_run={"robot1": 0},
                             series=[(0.0, 0.1)])


def test_a_copied_map_state_shares_its_team_map_until_the_update_changes_it():
    rig = Rig()
    rig.set("robot1", obs=_obs(1, (2, 2), (OPEN,) * 4))
    rig.step()
    kept = copy.deepcopy(rig.state)
    assert kept.team is rig.state.team  # nothing changed since
    rig.step()  # nothing new: still shared
    assert kept.team is rig.state.team
    rig.set("robot1", obs=_obs(2, (2, 2), (int(Terrain.CLIMBABLE),) * 4), cell=(2, 3))
    rig.step()
    assert kept.team is not rig.state.team
    assert kept.team.merged.class_at(2, 3) == OPEN and not kept.team.merged.is_visited(2, 3)
    assert kept.scans_merged == 1 and kept.scan_serials == [1]
    assert rig.merged.is_visited(2, 3) and rig.state.scans_merged == 2


def _explored_fraction_reference(grid, spec, real):
    rows, cols = np.nonzero(grid.cls != UNKNOWN)
    rows, cols = rows + grid.row0, cols + grid.col0
    inside = (rows >= 0) & (rows < spec.height) & (cols >= 0) & (cols < spec.width)
    return float(real[rows[inside], cols[inside]].sum()) / float(real.sum())


def test_explored_fraction_counts_the_known_real_cells_of_any_window():
    rng = np.random.default_rng(0)
    spec = NS(height=6, width=7)
    real = rng.random((6, 7)) < 0.8
    for origin in [(0, 0), (-3, -2), (2, 4), (-9, 0), (5, -4), (7, 7), (-2, 5)]:
        grid = OccupancyGrid(origin, (5, 6))
        grid.cls[rng.random((5, 6)) < 0.6] = int(Terrain.OPEN)
        assert explored_fraction(grid, spec, real) == \
            _explored_fraction_reference(grid, spec, real)
