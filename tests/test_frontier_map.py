"""FrontierMap: scans merged once, blocked edges as walls, visits from the INS, tags, team merge.

Fast: the system alone with fixed inputs (the physics runs are in test_mission_diagram.py)."""

import numpy as np
import pytest

from maxq.domains.usar.team_map import UNKNOWN, VICTIM_TAGGED, frontier_clusters, merge_grids
from systems.frontier_map import SUMMARY_FIELDS, FrontierMap, FrontierMapConfig, victim_tag
from systems.observations import encode_observations
from systems.terrain_categorizer import CellFeatures
from worlds.spec import NEIGHBOUR_STEPS, Terrain

CELL = 0.6
ROWS = 5
OPEN, CLIMB, NONC = int(Terrain.OPEN), int(Terrain.CLIMBABLE), int(Terrain.NON_CLIMBABLE)


def _features(robot_cell, classes, *, blocked=(False,) * 4, points=(200,) * 4,
              far=(False,) * 4):
    out = []
    for h in range(4):
        dr, dc = NEIGHBOUR_STEPS[h]
        out.append(CellFeatures(
            row=robot_cell[0] + dr, col=robot_cell[1] + dc, heading=h, n_points=points[h],
            slope_B=0.0, slope_A=0.0, tilt=0.0, roughness=0.0, mean_residual=0.0,
            height_top=0.0, height_median=0.0, n_floor_rays=50, drop_fraction=0.0,
            blocked=blocked[h], far_wall=far[h], terrain=classes[h]))
    return out


def _obs(serial, robot_cell, classes, **kw):
    return encode_observations(serial, robot_cell, _features(robot_cell, classes, **kw))


def _pose(cell):
    r, c = cell
    return np.array([(c + 0.5) * CELL, (ROWS - r - 0.5) * CELL, 0.11, 0.0, 0.0, 0.0])


class Rig:
    """A FrontierMap with fixed inputs; ``step`` runs its update once."""

    def __init__(self, robots=("robot1",), starts=((2, 2),), config=None):
        self.system = FrontierMap(list(robots), list(starts), cell_size=CELL, num_rows=ROWS,
                                  config=config)
        self.context = self.system.CreateDefaultContext()
        for name, start in zip(robots, starts):
            self.set(name, obs=np.zeros(len(_obs(0, (0, 0), (UNKNOWN,) * 4))), cell=start)

    def set(self, robot, *, obs=None, cell=None, tag=None):
        if obs is not None:
            self.system.observations_input(robot).FixValue(self.context, obs)
        if cell is not None:
            self.system.ins_pose_input(robot).FixValue(self.context, _pose(cell))
        if tag is not None:
            self.system.victim_tags_input(robot).FixValue(self.context, tag)

    def step(self):
        self.system.ExecuteForcedEvents(self.context)
        return self.state

    @property
    def state(self):
        return self.system.get_map_state(self.context)

    @property
    def merged(self):
        return self.state.team.merged


def test_scan_classes_and_visit_recorded():
    rig = Rig()
    rig.set("robot1", obs=_obs(1, (2, 2), (OPEN, CLIMB, NONC, UNKNOWN)))
    m = rig.step().team.merged
    assert m.class_at(2, 3) == OPEN and m.class_at(1, 2) == CLIMB and m.class_at(2, 1) == NONC
    assert m.class_at(3, 2) == UNKNOWN  # an unknown reading is not written
    assert m.is_visited(2, 2) and m.class_at(2, 2) == OPEN
    assert rig.state.scans_merged == 1 and rig.state.scan_serials == [1]


def test_each_scan_is_merged_once():
    rig = Rig()
    rig.set("robot1", obs=_obs(1, (2, 2), (OPEN,) * 4))
    rig.step()
    # Same serial, different content: ignored (the categorizer's output holds until a new scan).
    rig.set("robot1", obs=_obs(1, (2, 2), (CLIMB,) * 4))
    rig.step()
    assert rig.merged.class_at(2, 3) == OPEN and rig.state.scans_merged == 1
    # A new serial: the robot's latest reading wins in its own grid.
    rig.set("robot1", obs=_obs(2, (2, 2), (CLIMB,) * 4))
    rig.step()
    assert rig.merged.class_at(2, 3) == CLIMB and rig.state.scans_merged == 2


def test_blocked_edge_is_a_wall_not_the_cells_class():
    rig = Rig()
    # East: blocked with only 3 points (the categorizer's NON_CLIMBABLE fallback): a wall, the
    # cell stays unknown. North: blocked but 150 points behind (furniture flush with the edge):
    # the wall and the class. West: not blocked.
    rig.set("robot1", obs=_obs(1, (2, 2), (NONC, NONC, OPEN, UNKNOWN),
                               blocked=(True, True, False, False), points=(3, 150, 200, 0)))
    m = rig.step().team.merged
    assert m.wall_at(2, 2, 0) and m.wall_at(2, 3, 2)  # both sides of the edge
    assert m.class_at(2, 3) == UNKNOWN
    assert m.wall_at(2, 2, 1) and m.class_at(1, 2) == NONC
    assert not m.wall_at(2, 2, 2) and m.class_at(2, 1) == OPEN
    # The wall closes the frontier east: the unknown east cell is no frontier through it.
    frontier_cells = {c for f in frontier_clusters(m) for c in f.cells}
    assert (2, 3) not in frontier_cells
    assert (3, 2) in frontier_cells  # south is unknown and open to the robot's cell


def test_far_wall_is_a_wall_on_the_neighbours_far_side():
    # East: open, with a wall seen on its far edge; north: open, nothing beyond seen; west:
    # blocked (the far flag of a blocked edge means nothing).
    rig = Rig()
    rig.set("robot1", obs=_obs(1, (2, 2), (OPEN, OPEN, NONC, OPEN),
                               blocked=(False, False, True, False), points=(200, 200, 3, 200),
                               far=(True, False, True, False)))
    m = rig.step().team.merged
    assert m.wall_at(2, 3, 0) and m.wall_at(2, 4, 2) and m.class_at(2, 3) == OPEN
    assert not m.wall_at(1, 2, 1)
    assert m.wall_at(2, 2, 2) and not m.wall_at(2, 1, 2)
    frontier_cells = {c for f in frontier_clusters(m) for c in f.cells}
    assert (2, 4) not in frontier_cells and (0, 2) in frontier_cells


def test_min_points_beyond_edge_is_configurable():
    rig = Rig(config=FrontierMapConfig(min_points_beyond_edge=2))
    rig.set("robot1", obs=_obs(1, (2, 2), (NONC, UNKNOWN, UNKNOWN, UNKNOWN),
                               blocked=(True, False, False, False), points=(3, 0, 0, 0)))
    m = rig.step().team.merged
    assert m.wall_at(2, 2, 0) and m.class_at(2, 3) == NONC


def test_visits_follow_the_ins_cell():
    rig = Rig()
    rig.step()
    assert rig.merged.is_visited(2, 2)
    rig.set("robot1", obs=_obs(1, (2, 2), (CLIMB, OPEN, OPEN, OPEN)))
    rig.step()
    rig.set("robot1", cell=(2, 3))
    rig.step()
    m = rig.merged
    assert m.is_visited(2, 3) and m.class_at(2, 3) == CLIMB  # the class it was seen with
    rig.set("robot1", cell=(1, 3))  # never classified: visited as OPEN
    rig.step()
    assert rig.merged.is_visited(1, 3) and rig.merged.class_at(1, 3) == OPEN
    assert int(rig.merged.visited.sum()) == 3


def test_a_visit_needs_the_ins_well_inside_the_cell():
    rig = Rig()
    rig.step()
    x0, y0 = _pose((2, 2))[:2]
    for dx in (0.31, 0.35, 0.40):  # 1, 5, 10 cm into the east cell: not yet visited
        rig.system.ins_pose_input("robot1").FixValue(
            rig.context, np.array([x0 + dx, y0, 0.11, 0, 0, 0]))
        rig.step()
        assert not rig.merged.is_visited(2, 3), dx
    rig.system.ins_pose_input("robot1").FixValue(
        rig.context, np.array([x0 + 0.5, y0 + 0.1, 0.11, 0, 0, 0]))  # 10 cm from its centre
    rig.step()
    assert rig.merged.is_visited(2, 3)


def test_visit_of_a_cell_seen_as_non_climbable_is_open():
    rig = Rig()
    rig.set("robot1", obs=_obs(1, (2, 2), (NONC, OPEN, OPEN, OPEN)))
    rig.step()
    rig.set("robot1", cell=(2, 3))
    rig.step()
    assert rig.merged.class_at(2, 3) == OPEN  # standing on it proves it traversable


def test_tags_are_logged_once_per_serial():
    rig = Rig()
    assert not rig.system.victim_tags_input("robot1").HasValue(rig.context)
    rig.step()  # an unconnected tag input is no tag
    assert rig.state.tags == []
    rig.set("robot1", tag=victim_tag(1, 1, 3))
    rig.context.SetTime(4.5)
    rig.step()
    rig.step()
    tags = rig.system.GetOutputPort("victim_tags").Eval(rig.context)
    assert len(tags) == 1 and (tags[0].robot, tags[0].row, tags[0].col) == ("robot1", 1, 3)
    assert tags[0].time == 4.5
    m = rig.merged
    assert m.victim_state[m.index(1, 3)] == VICTIM_TAGGED
    assert m.class_at(1, 3) == int(Terrain.VICTIM)
    rig.set("robot1", tag=victim_tag(2, 0, 0))
    rig.step()
    assert len(rig.state.tags) == 2
    with pytest.raises(ValueError, match="serial"):
        victim_tag(-1, 0, 0)


def test_operator_tags_have_their_own_serials_and_share_the_log():
    """robotK.operator_victim_tags (a person operating the robot) beside the robot's own tags:
    each input counts its own serials, both land in the one tag log and the map."""
    rig = Rig()
    assert not rig.system.operator_victim_tags_input("robot1").HasValue(rig.context)
    rig.set("robot1", tag=victim_tag(1, 1, 3))
    rig.system.operator_victim_tags_input("robot1").FixValue(rig.context, victim_tag(1, 0, 0))
    rig.step()
    rig.step()  # the same serials again: nothing new
    assert [(t.robot, t.row, t.col) for t in rig.state.tags] == [("robot1", 1, 3),
                                                                  ("robot1", 0, 0)]
    assert rig.state.tag_serials == [1] and rig.state.operator_tag_serials == [1]
    assert rig.merged.class_at(0, 0) == int(Terrain.VICTIM)
    rig.system.operator_victim_tags_input("robot1").FixValue(rig.context, victim_tag(2, 3, 1))
    rig.step()
    assert len(rig.state.tags) == 3 and rig.state.tag_serials == [1]


def test_two_robots_merge_into_one_team_map():
    rig = Rig(robots=("robot1", "robot2"), starts=((1, 1), (3, 4)))
    rig.set("robot1", obs=_obs(1, (1, 1), (OPEN, UNKNOWN, UNKNOWN, CLIMB)))
    rig.set("robot2", obs=_obs(1, (3, 4), (UNKNOWN, NONC, OPEN, UNKNOWN)))
    s = rig.step()
    m = s.team.merged
    assert {(1, 2), (2, 1), (2, 4), (3, 3), (1, 1), (3, 4)} == set(m.known_cells())
    own1, own2 = s.team.robots
    assert own1.class_at(2, 4) == UNKNOWN and own2.class_at(1, 2) == UNKNOWN
    # Same rules as the cell-level domain's merge.
    ref = merge_grids(s.team.robots)
    for cell in m.known_cells() + ref.known_cells():
        assert m.class_at(*cell) == ref.class_at(*cell)
        assert m.is_visited(*cell) == ref.is_visited(*cell)
    # Conflicts resolve by precedence: robot2 reports (1, 2) as non-climbable.
    rig.set("robot2", obs=_obs(2, (2, 2), (UNKNOWN, NONC, UNKNOWN, UNKNOWN)), cell=(2, 2))
    rig.step()
    assert rig.merged.class_at(1, 2) == NONC and rig.state.team.robots[0].class_at(1, 2) == OPEN


def test_summary_output():
    rig = Rig()
    rig.set("robot1", obs=_obs(1, (2, 2), (OPEN, OPEN, NONC, UNKNOWN)))
    rig.step()
    summary = dict(zip(SUMMARY_FIELDS, rig.system.GetOutputPort("summary").Eval(rig.context)))
    # Known: robot cell + 3; frontiers: unknown cells next to the open ones and the robot cell.
    m = rig.merged
    assert summary["known_cells"] == 4 and summary["visited_cells"] == 1
    assert summary["scans_merged"] == 1 and summary["tags"] == 0
    expected = {(2, 4), (1, 3), (3, 3), (0, 2), (1, 1), (1, 3), (3, 2)}
    assert summary["frontier_cells"] == len(expected)
    assert summary["frontier_clusters"] == len(frontier_clusters(m))


def test_no_direct_feedthrough():
    system = FrontierMap(["robot1", "robot2"], [(0, 0), (1, 1)], cell_size=CELL, num_rows=ROWS)
    for i in range(system.num_input_ports()):
        for o in range(system.num_output_ports()):
            assert not system.HasDirectFeedthrough(i, o)


@pytest.mark.parametrize("kwargs, match", [
    (dict(robots=[], starts=[]), "at least one robot"),
    (dict(robots=["robot1", "robot1"], starts=[(0, 0), (0, 1)]), "repeated"),
    (dict(robots=["robot1"], starts=[]), "start cells"),
    (dict(robots=["robot1"], starts=[(0, 0)], cell_size=0.0), "cell_size"),
    (dict(robots=["robot1"], starts=[(0, 0)], num_rows=0), "num_rows"),
    (dict(robots=["robot1"], starts=[(0, 0)], config=FrontierMapConfig(period=0)), "period"),
    (dict(robots=["robot1"], starts=[(0, 0)],
          config=FrontierMapConfig(min_points_beyond_edge=-1)), "min_points_beyond_edge"),
    (dict(robots=["robot1"], starts=[(0, 0)], config=FrontierMapConfig(visit_fraction=0)),
     "visit_fraction"),
], ids=["no-robots", "repeated", "starts", "cell_size", "num_rows", "period", "min_points",
        "visit_fraction"])
def test_bad_arguments_raise_value_error(kwargs, match):
    args = dict(cell_size=CELL, num_rows=ROWS)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        FrontierMap(args.pop("robots"), args.pop("starts"), **args)


def test_unknown_robot_port_lists_robots():
    system = FrontierMap(["robot1"], [(0, 0)], cell_size=CELL, num_rows=ROWS)
    with pytest.raises(ValueError, match="robot7.*robot1"):
        system.ins_pose_input("robot7")
