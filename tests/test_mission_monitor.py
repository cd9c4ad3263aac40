"""MissionMonitor: scoring, incapacitations (flips, falls, stuck runs that do or do not
recover), time series and files (fast, fixed inputs), and collisions counted from the plant's
contact results (a P3AT driven into a wall)."""

import json
import math

import numpy as np
import pytest
from pydrake.geometry import GeometryId
from pydrake.multibody.plant import ContactResults
from pydrake.systems.analysis import Simulator

from diagrams.driver import PrimitiveDriver
from diagrams.mission import MakeMissionDiagram
from diagrams.rescue import MakeRescueDiagram, MakeSimulator
from diagrams.scenario import RobotConfig, Scenario
from maxq.domains.usar.team_map import OccupancyGrid, TeamMap
from systems.frontier_map import VictimTag
from systems.mission_monitor import (
    FORMAT_VERSION,
    METRIC_FIELDS,
    MissionMonitor,
    MissionMonitorConfig,
    collision_labels,
    explored_fraction,
    read_timeseries,
    score_tags,
)
from systems.primitives import Primitive, Status
from worlds.spec import Terrain, parse_world_spec

# 4 x 2 cells, one void cell (7 real cells), a victim at (0, 3) and a decoy at (1, 2).
SPEC = parse_world_spec("""name: monitor_test
cell_size: 0.6
wall_height: 1.0
floor: |
  #########
  #1 . . v#
  #     ###
  #. . x# #
  #########
""")


def _tag(row, col):
    return VictimTag(time=0.0, robot="robot1", row=row, col=col)


def test_score_tags():
    assert score_tags([], SPEC.victims) == (0, 0)
    assert score_tags([_tag(0, 3)], SPEC.victims) == (1, 0)
    assert score_tags([_tag(1, 2)], SPEC.victims) == (1, 0)  # diagonal neighbour of the victim
    assert score_tags([_tag(1, 1), _tag(0, 3)], SPEC.victims) == (1, 1)  # the decoy's neighbour
    assert score_tags([_tag(0, 0), _tag(0, 3), _tag(0, 2)], SPEC.victims) == (1, 1)


def test_explored_fraction_counts_real_cells_only():
    assert SPEC.num_cells == 7
    grid = OccupancyGrid.around(0, 0, 3)
    assert explored_fraction(grid, SPEC) == 0.0
    grid.set_class(0, 0, int(Terrain.OPEN))
    grid.set_class(1, 3, int(Terrain.OPEN))  # the void cell: not part of the plan
    grid.set_class(-1, 0, int(Terrain.OPEN))  # outside the plan (INS error)
    assert explored_fraction(grid, SPEC) == pytest.approx(1 / 7)
    for r, c in SPEC.cells():
        grid.set_class(r, c, int(Terrain.CLIMBABLE))
    assert explored_fraction(grid, SPEC) == 1.0


class Rig:
    """A MissionMonitor alone, with fixed inputs, in its own Simulator."""

    def __init__(self, config=None):
        labels = {GeometryId.get_new_id(): "robot1", GeometryId.get_new_id(): "walls"}
        self.monitor = MissionMonitor(SPEC, ["robot1"], labels, config=config)
        self.simulator = Simulator(self.monitor)
        self.context = self.simulator.get_mutable_context()
        self.team = TeamMap(1, [(0, 0)])
        m = self.monitor
        m.GetInputPort("contact_results").FixValue(self.context, ContactResults())
        m.GetInputPort("team_map").FixValue(self.context, self.team)
        m.GetInputPort("victim_tags").FixValue(self.context, ())
        self.set(pose=[0.3, 0.9, 0.11, 0, 0, 0], status=[Status.IDLE, 0, 0])

    def set(self, *, pose=None, status=None, tags=None, team=False):
        """Fixes the given inputs; ``team``: the (copied) current ``self.team``."""
        m = self.monitor
        if team:
            m.GetInputPort("team_map").FixValue(self.context, self.team)
        if pose is not None:
            m.GetInputPort("robot1.ground_truth_pose").FixValue(self.context, np.array(pose, float))
            m.GetInputPort("robot1.ins_pose").FixValue(self.context,
                                                       np.array(pose, float) + 0.01)
        if status is not None:
            m.GetInputPort("robot1.status").FixValue(self.context, np.array(status, float))
        if tags is not None:
            m.GetInputPort("victim_tags").FixValue(self.context, tuple(tags))

    def advance(self, dt):
        self.simulator.AdvanceTo(self.context.get_time() + dt)
        return self.monitor.get_monitor_state(self.context)


@pytest.mark.parametrize("pose, reason", [
    ([0.3, 0.9, 0.11, math.radians(70), 0, 0], "flipped"),
    ([0.3, 0.9, 0.11, 0, math.radians(-65), 0], "flipped"),
    ([0.3, 0.9, -0.29, 0, 0, 0], "fell"),
], ids=["roll", "pitch", "drop"])
def test_flipped_or_fallen_is_one_incapacitation(pose, reason):
    rig = Rig()
    assert rig.advance(1.0).incapacitations == []
    rig.set(pose=pose)
    s = rig.advance(2.0)
    assert [(r, why) for _, r, why in s.incapacitations] == [("robot1", reason)]
    assert 1.0 <= s.incapacitations[0][0] <= 1.0 + rig.monitor.config.period + 1e-9
    rig.set(pose=[0.3, 0.9, 0.11, 0, 0, 0])  # righted (the operator): able again
    assert rig.advance(1.0).incapacitated["robot1"] == ""
    rig.set(pose=pose)
    assert len(rig.advance(1.0).incapacitations) == 2


# The Rig's robot stands in cell (0, 0); (0, 1) is the next cell east.
CELL_00 = [0.3, 0.9, 0.11, 0, 0, 0]
CELL_01 = [0.9, 0.9, 0.11, 0, 0, 0]


def _stuck_run(rig, seq=1):
    """Two STUCK primitives in a row (seqs ``seq``, ``seq + 1``): a stuck run begins."""
    rig.set(status=[Status.STUCK, seq, 0])
    rig.advance(0.5)
    rig.set(status=[Status.BUSY, seq + 1, 0])
    rig.advance(0.5)
    rig.set(status=[Status.STUCK, seq + 1, 0])
    return rig.advance(0.5)


def _metrics(rig):
    return rig.monitor.metrics(rig.context)


def test_stuck_run_needs_consecutive_stuck_primitives():
    rig = Rig()
    rig.set(status=[Status.STUCK, 1, 0])  # one bump: no stuck run
    assert rig.advance(0.5).stuck_since["robot1"] is None
    rig.set(status=[Status.DONE, 2, 0])  # backed out
    rig.advance(0.5)
    rig.set(status=[Status.STUCK, 3, 0])
    assert rig.advance(0.5).stuck_since["robot1"] is None
    rig.set(status=[Status.BUSY, 4, 0])
    rig.advance(0.5)
    rig.set(status=[Status.STUCK, 4, 0])  # second STUCK in a row
    s = rig.advance(0.5)
    assert s.stuck_run["robot1"] == 2
    t0, row, col = s.stuck_since["robot1"]
    assert (row, col) == (0, 0) and 2.0 <= t0 <= 2.0 + rig.monitor.config.period + 1e-9
    assert s.incapacitations == []  # not yet judged


def test_a_stuck_run_that_recovers_is_not_an_incapacitation():
    """The robot backs out and explores on (a 3D World 3 mission does so several times)."""
    rig = Rig(MissionMonitorConfig(recovery_window=5.0))
    s = _stuck_run(rig)
    t0 = s.stuck_since["robot1"][0]
    rig.set(status=[Status.DONE, 3, 0])  # a rotation in its cell: no progress yet
    assert rig.advance(0.5).stuck_since["robot1"] is not None
    rig.set(pose=[0.61, 0.9, 0.11, 0, 0, 0], status=[Status.DONE, 4, 0])  # on the edge
    assert rig.advance(0.5).stuck_since["robot1"] is not None
    rig.set(pose=CELL_01, status=[Status.DONE, 5, 0])  # into the next cell
    s = rig.advance(0.5)
    assert s.stuck_since["robot1"] is None and s.incapacitated["robot1"] == ""
    assert [(a, r) for a, _, r in s.stuck_recoveries] == [(t0, "robot1")]
    s = rig.advance(10.0)  # past the window: nothing more
    assert s.incapacitations == []
    m = _metrics(rig)
    assert (m["incapacitations"], m["stuck_recoveries"]) == (0, 1)
    assert m["stuck_recovery_log"][0][0] == t0 and m["stuck_recovery_log"][0][2] == "robot1"
    assert t0 < m["stuck_recovery_log"][0][1] <= t0 + 2.0


def test_a_permanent_stuck_run_is_one_incapacitation():
    rig = Rig(MissionMonitorConfig(recovery_window=5.0, sample_period=0.5))
    s = _stuck_run(rig)
    t0 = s.stuck_since["robot1"][0]
    s = rig.advance(3.0)  # within the window: a mission ending now has it stuck, not judged
    assert s.incapacitations == []
    m = _metrics(rig)
    assert (m["incapacitations"], m["incapacitation_log"]) == (0, [])
    assert (m["stuck_at_end"], m["stuck_at_end_log"]) == (1, [[t0, "robot1"]])
    # More STUCK primitives in the same cell and the window running out: counted once, at t0.
    for seq in (3, 4, 5):
        rig.set(status=[Status.STUCK, seq, 0])
        s = rig.advance(1.0)
    s = rig.advance(20.0)
    assert s.incapacitations == [(t0, "robot1", "stuck")]
    assert s.incapacitated["robot1"] == "stuck"
    m = _metrics(rig)
    assert (m["incapacitations"], m["stuck_recoveries"], m["stuck_at_end"]) == (1, 0, 0)
    assert m["incapacitation_log"] == [[t0, "robot1", "stuck"]]
    series = rig.monitor.series(rig.context)
    assert series["incapacitations"][-1] == 1
    # The series counts the run once judged, `recovery_window` after it began.
    judged = series["time_s"][series["incapacitations"] > 0][0]
    assert t0 + 5.0 <= judged <= t0 + 5.0 + 0.5 + 1e-9
    out = dict(zip(METRIC_FIELDS, rig.monitor.GetOutputPort("metrics").Eval(rig.context)))
    assert out["incapacitations"] == 1


def test_freed_after_the_window_then_stuck_again_counts_twice():
    """At most once per incapacity: freed (an operator drove it out) the robot is able again,
    and a later permanent stuck run is a second incapacity."""
    rig = Rig(MissionMonitorConfig(recovery_window=2.0))
    _stuck_run(rig)
    rig.advance(3.0)
    rig.set(pose=CELL_01, status=[Status.DONE, 3, 0])
    s = rig.advance(0.5)
    assert len(s.incapacitations) == 1 and s.incapacitated["robot1"] == ""
    assert s.stuck_recoveries == []  # it did not recover within the window
    _stuck_run(rig, seq=4)
    s = rig.advance(3.0)
    assert [why for _, _, why in s.incapacitations] == ["stuck", "stuck"]


def test_a_flip_during_a_stuck_run_is_the_one_incapacity():
    rig = Rig(MissionMonitorConfig(recovery_window=5.0))
    _stuck_run(rig)
    rig.set(pose=[0.3, 0.9, 0.11, math.radians(120), 0, 0])
    s = rig.advance(10.0)
    assert [why for _, _, why in s.incapacitations] == ["flipped"]
    assert s.stuck_since["robot1"] is None
    assert _metrics(rig)["incapacitations"] == 1


def test_metrics_output_and_files(tmp_path):
    rig = Rig(MissionMonitorConfig(sample_period=0.5))
    rig.team.record_visit(0, 0, 0, int(Terrain.OPEN))
    rig.team.record_class(0, 0, 1, int(Terrain.OPEN))
    rig.set(team=True)
    rig.advance(1.2)
    rig.team.record_class(0, 0, 2, int(Terrain.OPEN))
    rig.set(tags=[_tag(0, 3), _tag(1, 0)], team=True)
    rig.advance(1.0)
    metrics = dict(zip(METRIC_FIELDS, rig.monitor.GetOutputPort("metrics").Eval(rig.context)))
    assert metrics["explored_fraction"] == pytest.approx(3 / 7)
    assert (metrics["victims_found"], metrics["victims_total"], metrics["false_tags"]) == (1, 1, 1)
    assert metrics["sim_time_s"] == pytest.approx(2.2)
    paths = rig.monitor.write(rig.context, tmp_path / "run", wall_time_s=0.5,
                              control_mode="semi-autonomous", human_requests=(2, 1))
    data = json.loads(paths[0].read_text())
    assert data["format_version"] == FORMAT_VERSION
    for name in ("explored_fraction", "victims_found", "victims_total", "false_tags",
                 "collisions", "incapacitations", "human_requests", "sim_time_s",
                 "wall_time_s", "control_mode"):
        assert name in data
    assert data["human_requests"] == 3 and data["control_mode"] == "semi-autonomous"
    assert data["explored_fraction"] == pytest.approx(3 / 7)
    assert not list((tmp_path / "run").glob("*.tmp"))
    series = read_timeseries(paths[1])
    np.testing.assert_allclose(series["time_s"], [0.0, 0.5, 1.0, 1.5, 2.0])
    # The fraction rises when the map grows (sampled from the last poll before each sample).
    assert series["explored_fraction"][0] == pytest.approx(2 / 7)
    assert series["explored_fraction"][-1] == pytest.approx(3 / 7)
    assert series["victims_found"][-1] == 1 and series["false_tags"][-1] == 1
    np.testing.assert_allclose(series["robot1.truth_x"], 0.3)
    np.testing.assert_allclose(series["robot1.ins_x"], 0.31)
    # Unknown wall time -> null (valid JSON).
    rig.monitor.write(rig.context, tmp_path / "run2")
    assert json.loads((tmp_path / "run2" / "metrics.json").read_text())["wall_time_s"] is None


def test_no_direct_feedthrough_and_config_errors():
    rig = Rig()
    m = rig.monitor
    for i in range(m.num_input_ports()):
        assert not m.HasDirectFeedthrough(i, 0)
    with pytest.raises(ValueError, match="sample_period"):
        MissionMonitorConfig(sample_period=0).validate()
    with pytest.raises(ValueError, match="stuck_primitives"):
        MissionMonitorConfig(stuck_primitives=0).validate()
    with pytest.raises(ValueError, match="recovery_window"):
        MissionMonitorConfig(recovery_window=0).validate()
    with pytest.raises(ValueError, match="progress_fraction"):
        MissionMonitorConfig(progress_fraction=1.5).validate()
    with pytest.raises(ValueError, match="robot2.*collision_labels"):
        MissionMonitor(SPEC, ["robot2"], {GeometryId.get_new_id(): "robot1"})


# ---- collisions from the plant's contact results ---------------------------------------------
CORRIDOR = """name: corridor3
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #1 . .#
  #######
"""


@pytest.fixture(scope="module")
def wall_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("worlds") / "corridor3.yaml"
    path.write_text(CORRIDOR)
    scenario = Scenario(world=str(path), robots=[RobotConfig(number=1, heading="east")])
    mission = MakeMissionDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=mission, scenario=scenario)
    driver = PrimitiveDriver(simulator, mission, "robot1")
    context = simulator.get_context()
    counts, results = [], []
    for primitive in (Primitive.FORWARD, Primitive.FORWARD, Primitive.FORWARD):
        results.append(driver.run(primitive, timeout=20.0))
        simulator.AdvanceTo(context.get_time() + 0.2)
        counts.append(len(mission.monitor.get_monitor_state(
            mission.monitor_context(context)).collisions))
    return mission, context, counts, results


def test_collision_counted_when_driving_into_a_wall(wall_run):
    mission, context, counts, results = wall_run
    assert [r.status for r in results[:2]] == [Status.DONE, Status.DONE]
    assert counts[:2] == [0, 0]  # driving along the open corridor touches nothing
    assert results[2].status == Status.STUCK  # the third cell east is the wall
    assert counts[2] == 1  # pushing for the whole stuck timeout is one collision
    s = mission.monitor.get_monitor_state(mission.monitor_context(context))
    assert [(robot, other) for _, robot, other in s.collisions] == [("robot1", "walls")]
    assert results[2].start_time <= s.collisions[0][0] <= results[2].end_time
    # The robot stays on its wheels against the wall (5 N m wheels, stall protection; with the
    # former 12 N m it reared up the wall onto its back), and one STUCK alone is a bump, not an
    # incapacitation.
    pose = results[2].ground_truth_pose
    tilt = math.degrees(math.acos(math.cos(pose[3]) * math.cos(pose[4])))
    assert tilt < 20.0
    assert [why for _, _, why in s.incapacitations] == []


def test_collision_labels_name_obstacles_robots_and_skip_what_is_driven_on(tmp_path):
    text = """name: labels
cell_size: 0.6
wall_height: 1.0
floor: |
  #############
  #1 r R c v 2#
  #           #
  #x d h s . .#
  #############
"""
    path = tmp_path / "labels.yaml"
    path.write_text(text)
    rescue = MakeRescueDiagram(scenario=Scenario(
        world=str(path), robots=[RobotConfig(number=1), RobotConfig(number=2)]))
    labels = set(collision_labels(rescue).values())
    assert labels == {"robot1", "robot2", "walls", "large_rubble_r0_c2", "chair_r0_c3",
                      "victim_r0_c4", "decoy_r1_c0", "desk_r1_c1"}
    # The floor, the small rubble, the hole's pit and the ramp are driven on: not labelled.
    assert not any(name.startswith(("small_rubble", "floor")) for name in labels)
