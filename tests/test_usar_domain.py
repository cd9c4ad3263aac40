"""Cell-level USAR domain, team map, frontiers, concave-boundary check, task rewards."""

import math

import numpy as np
import pytest

from maxq.domains.usar.actions import CLAIM_0, DISMISS, NAV_FORWARD, SCAN, TAG, nav_action
from maxq.domains.usar.baselines import GreedyFrontier, run_policy_mission
from maxq.domains.usar.domain import PERFECT_CONFUSION, DomainConfig, UsarDomain
from maxq.domains.usar.features import HIGH_CERTAINTY_BUCKET, VI_SCAN_BUCKETS
from maxq.domains.usar.interface import Outcome, Primitive
from maxq.domains.usar.obstacle_avoidance import Pocket, concave_pocket
from maxq.domains.usar.task_config import Rewards, TaskConfig
from maxq.domains.usar.team import UsarTeam
from maxq.domains.usar.team_map import (
    UNKNOWN,
    OccupancyGrid,
    TeamMap,
    frontier_clusters,
    merge_grids,
)
from worlds.spec import EAST, NORTH, SOUTH, Terrain, parse_world_spec

PERFECT = DomainConfig(confusion=PERFECT_CONFUSION, stuck_probability=0.0)


def spec(plan: str):
    body = "\n".join("  " + line for line in plan.strip("\n").split("\n"))
    return parse_world_spec(f"name: t\nfloor: |\n{body}\n")


ROW = spec("""
###########
#1 . r R h#
###########
""")


def test_outcomes_by_ground_truth_class():
    d = UsarDomain(ROW, config=PERFECT, seed=0)
    assert d.execute(0, Primitive.FORWARD) == Outcome.MOVED
    assert d.execute(0, Primitive.FORWARD) == Outcome.CLIMBED
    assert d.execute(0, Primitive.FORWARD) == Outcome.BLOCKED  # large rubble
    assert d.collisions == 1 and d.pose(0) == (0, 2, EAST)
    assert d.execute(0, Primitive.ROTATE_LEFT) == Outcome.ROTATED
    assert d.execute(0, Primitive.FORWARD) == Outcome.BLOCKED  # the north wall
    assert d.collisions == 2
    assert d.execute(0, Primitive.ROTATE_BACK) == Outcome.ROTATED
    assert d.execute(0, Primitive.BACKWARD) == Outcome.BLOCKED  # backing into large rubble


def test_a_move_into_a_teammate_is_blocked_by_a_robot():
    d = UsarDomain(spec("""
#######
#1 2 R#
#######
"""), num_robots=2, config=PERFECT, seed=0)
    assert d.execute(0, Primitive.FORWARD) == Outcome.BLOCKED
    assert d.blocked_by_robot(0)
    assert d.execute(1, Primitive.FORWARD) == Outcome.BLOCKED  # large rubble
    assert not d.blocked_by_robot(1)
    assert d.execute(1, Primitive.ROTATE_LEFT) == Outcome.ROTATED
    assert d.execute(1, Primitive.FORWARD) == Outcome.BLOCKED  # the wall
    assert not d.blocked_by_robot(1)


def test_drop_incapacitates_and_stuck_needs_teleop():
    d = UsarDomain(spec("""
#######
#1 h r#
#######
"""), config=PERFECT, seed=0)
    assert d.execute(0, Primitive.FORWARD) == Outcome.FELL
    assert d.is_disabled(0) and d.incapacitations == 1
    assert d.execute(0, Primitive.FORWARD) == Outcome.DISABLED
    assert not d.teleop_recover(0, 5.0)
    stuck = UsarDomain(ROW, config=DomainConfig(stuck_probability=1.0), seed=0)
    stuck.execute(0, Primitive.FORWARD)
    assert stuck.execute(0, Primitive.FORWARD) == Outcome.STUCK
    assert stuck.execute(0, Primitive.BACKWARD) == Outcome.DISABLED
    assert stuck.teleop_recover(0, 5.0) and not stuck.is_disabled(0)


def test_sensing_walls_and_confusion():
    d = UsarDomain(ROW, config=PERFECT, seed=0)
    with pytest.raises(RuntimeError, match="SCAN"):
        d.observe_neighbours(0)
    d.execute(0, Primitive.SCAN)
    obs = d.observe_neighbours(0)
    assert obs.walls == (False, True, True, True)
    assert obs.classes == (Terrain.OPEN, Terrain.NON_CLIMBABLE, Terrain.NON_CLIMBABLE,
                           Terrain.NON_CLIMBABLE)
    # A categorizer that reports everything as climbable.
    always = tuple(tuple(1.0 if j == Terrain.CLIMBABLE else 0.0 for j in range(6))
                   for _ in range(6))
    d2 = UsarDomain(ROW, config=DomainConfig(confusion=always), seed=0)
    d2.execute(0, Primitive.SCAN)
    assert d2.observe_neighbours(0).classes[EAST] == Terrain.CLIMBABLE


def test_far_walls_are_seen_across_a_neighbour_and_close_the_frontier_beyond():
    # Robot 1 at (1, 2): north and south the neighbours' far edges are the boundary, west an
    # inner wall stands between (1, 1) and (1, 0), east the row goes on.
    world = spec("""
###########
#. . . . .#
#         #
#.#. 1 . .#
#         #
#. . . . .#
###########
""")
    d = UsarDomain(world, config=PERFECT, seed=0)
    d.execute(0, Primitive.SCAN)
    obs = d.observe_neighbours(0)
    assert obs.walls == (False, False, False, False)
    assert obs.far_walls == (False, True, True, True)
    # Behind a non-climbable neighbour the far edge is hidden.
    hidden = UsarDomain(ROW, config=PERFECT, seed=0)
    hidden.execute(0, Primitive.SCAN)
    assert hidden.observe_neighbours(0).far_walls == (False,) * 4
    # The task writes them into the map (its first scan, at the start): no frontier north of
    # row 0, south of row 2 or west of (1, 1) is left; east of (1, 3) the row is a frontier.
    team = UsarTeam(world, domain_config=PERFECT, seed=0)
    grid = team.map.view(0)
    assert grid.wall_at(1, 1, 2) and grid.wall_at(0, 2, NORTH) and grid.wall_at(2, 2, SOUTH)
    frontier = {cell for cluster in frontier_clusters(grid) for cell in cluster.cells}
    assert (1, 4) in frontier
    assert not frontier & {(-1, 2), (3, 2), (1, 0)}


def test_victim_detection_rates_follow_distance_model():
    world = spec("""
#######
#1 v x#
#######
""")
    cfg = DomainConfig(detect_p1=0.8, false_alarm_p1=0.4)
    d = UsarDomain(world, config=cfg, seed=3)
    d.execute(0, Primitive.FORWARD)  # blocked by the victim: stays at (0, 0)
    hits = 0
    for _ in range(2000):
        d.execute(0, Primitive.SCAN)
        hits += any((x.row, x.col) == (0, 1) for x in d.detect_victims(0))
    assert hits / 2000 == pytest.approx(0.8, abs=0.03)
    assert not any((x.row, x.col) == (0, 2) for x in d.detect_victims(0))  # out of range


def test_invalid_config_names_the_field():
    with pytest.raises(ValueError, match="stuck_probability"):
        UsarDomain(ROW, config=DomainConfig(stuck_probability=1.5))
    with pytest.raises(ValueError, match="confusion"):
        UsarDomain(ROW, config=DomainConfig(confusion=((1.0,),)))
    with pytest.raises(ValueError, match="num_robots"):
        UsarDomain(ROW, num_robots=2)


def test_domain_is_deterministic_under_a_seed():
    def run(seed):
        d = UsarDomain(ROW, config=DomainConfig(stuck_probability=0.5), seed=seed)
        out = []
        for p in [Primitive.SCAN, Primitive.FORWARD, Primitive.SCAN, Primitive.FORWARD] * 3:
            out.append((d.execute(0, p), d.pose(0), d.clock(0)))
        return out
    assert run(4) == run(4)


def test_grid_grows_and_keeps_contents():
    g = OccupancyGrid.around(0, 0, half=1)
    g.set_class(0, 0, Terrain.OPEN)
    g.set_class(-7, 9, Terrain.CLIMBABLE)
    assert g.class_at(0, 0) == Terrain.OPEN and g.class_at(-7, 9) == Terrain.CLIMBABLE
    assert g.class_at(100, 100) == UNKNOWN
    g.set_wall(0, 0, NORTH)
    assert g.wall_at(0, 0, NORTH) and g.wall_at(-1, 0, SOUTH)


def test_frontier_clusters_respect_walls_and_are_8_connected():
    g = OccupancyGrid.around(0, 0, half=3)
    for c in range(3):
        g.mark_visited(0, c, Terrain.OPEN)
    g.set_class(1, 0, Terrain.NON_CLIMBABLE)
    g.set_wall(0, 1, SOUTH)
    g.set_class(1, 2, Terrain.NON_CLIMBABLE)
    clusters = frontier_clusters(g)
    cells = sorted(x for f in clusters for x in f.cells)
    # North of the row and both ends; not (1, 1) behind the wall, not past the obstacles.
    assert cells == [(-1, 0), (-1, 1), (-1, 2), (0, -1), (0, 3)]
    g.set_class(1, 2, Terrain.OPEN)  # now (1, 1) is seen from (1, 2), across no wall
    assert (1, 1) in {x for f in frontier_clusters(g) for x in f.cells}
    north = next(f for f in clusters if (-1, 0) in f.cells)
    assert (0, -1) in north.cells  # diagonal neighbour: same 8-connected cluster


def test_merge_precedence_and_visited_override():
    a, b = OccupancyGrid.around(0, 0), OccupancyGrid.around(5, 5)
    a.set_class(1, 1, Terrain.OPEN)
    b.set_class(1, 1, Terrain.NON_CLIMBABLE)
    a.set_class(2, 2, Terrain.NON_CLIMBABLE)
    b.mark_visited(2, 2, Terrain.CLIMBABLE)  # b stood there: it is traversable
    b.set_class(9, 9, Terrain.DROP)
    m = merge_grids([a, b])
    assert m.class_at(1, 1) == Terrain.NON_CLIMBABLE
    assert m.class_at(2, 2) == Terrain.CLIMBABLE and m.is_visited(2, 2)
    assert m.class_at(9, 9) == Terrain.DROP and m.class_at(3, 3) == UNKNOWN


def test_team_map_incremental_merge_matches_batch_merge():
    rng = np.random.default_rng(0)
    tm = TeamMap(2, [(0, 0), (4, 4)])
    for _ in range(300):
        k = int(rng.integers(2))
        r, c = (int(x) for x in rng.integers(-3, 8, size=2))
        if rng.random() < 0.2:
            tm.record_visit(k, r, c, int(rng.choice([0, 1, 4])))
        else:
            tm.record_class(k, r, c, int(rng.integers(6)))
    batch = merge_grids(tm.robots)
    for r in range(-4, 9):
        for c in range(-4, 9):
            assert tm.merged.class_at(r, c) == batch.class_at(r, c), (r, c)


@pytest.mark.parametrize("rows, expected", [
    # U-shaped pocket ahead (east), fully known: skip it.
    ([". # # #", ". . . #", ". # # #"], Pocket.DEAD_END),
    # Same pocket with an unknown cell inside: explore it.
    ([". # # #", ". . ? #", ". # # #"], Pocket.UNEXPLORED),
    # A gap in the far row: open space in between, not concave.
    ([". # # #", ". . . .", ". # # #"], Pocket.NONE),
    # An obstacle right ahead is not a pocket.
    ([". # # #", ". # . #", ". # # #"], Pocket.NONE),
], ids=["dead_end", "unexplored", "gap", "obstacle_ahead"])
def test_concave_boundary_cases(rows, expected):
    g = OccupancyGrid.around(0, 0, half=5)
    sym = {".": Terrain.OPEN, "#": Terrain.NON_CLIMBABLE}
    for r, line in enumerate(rows):
        for c, ch in enumerate(line.split(" ")):
            if ch in sym:
                g.set_class(r, c, sym[ch])
    for r in range(3):
        g.set_class(r, 4, Terrain.NON_CLIMBABLE) if rows[r].split(" ")[-1] == "#" else None
    assert concave_pocket(g, 1, 0, EAST, depth=4, half_width=1) == expected


# ---- task rewards ----------------------------------------------------------------------------
OPEN3 = spec("""
#######
#. . .#
#     #
#. 1 .#
#     #
#. v .#
#######
""")


def team_on(world, **kw):
    cfg = kw.pop("config", TaskConfig())
    return UsarTeam(world, config=cfg, domain_config=kw.pop("domain_config", PERFECT), seed=0)


def test_reward_move_into_unvisited_in_desired_direction_and_collision():
    team = team_on(OPEN3)
    rw = team.config.rewards
    team.step(0, CLAIM_0)
    s = team.states[0]
    assert s.claim is not None
    d = int(np.argmin(s.cones))
    assert s.nav[d] >= 0 and s.desired_heading[d] >= 0
    turn = (s.desired_heading[d] - team.iface.pose(0)[2]) % 4
    if turn:
        reward, _, _ = team.step(0, nav_action(d, turn - 1))  # rotate: a step cost
        assert reward == rw.step
    reward, _, _ = team.step(0, nav_action(d, NAV_FORWARD))
    assert reward == rw.move_unvisited_desired
    # Collide: face the victim (south of the start) and drive.
    team2 = team_on(OPEN3)
    team2.iface.execute(0, Primitive.ROTATE_RIGHT)
    team2.refresh_state(0)
    reward, _, _ = team2.step(0, nav_action(0, NAV_FORWARD))
    assert reward == rw.collision


def test_reward_tags_and_dismissals():
    world = spec("""
#######
#1 v x#
#######
""")
    rw = Rewards()
    team = team_on(world, domain_config=DomainConfig(confusion=PERFECT_CONFUSION, detect_p1=1.0,
                                                     victim_high_certainty=1.0))
    s = team.states[0]
    assert s.candidate == (0, 1)
    team.step(0, SCAN)  # a second high-certainty report: the evidence is high
    reward, terminated, _ = team.step(0, TAG)
    # Tagging the last candidate with nothing left to explore also completes the mission.
    assert terminated
    assert reward == rw.tag_correct + rw.tag_high_certainty + rw.mission_complete
    assert team.iface.victims_found() == 1 and team.iface.false_tags() == 0
    team2 = team_on(world, domain_config=DomainConfig(confusion=PERFECT_CONFUSION, detect_p1=1.0))
    reward, _, _ = team2.step(0, DISMISS)
    assert reward == rw.dismiss_victim + rw.mission_complete


def test_mission_completion_reward_and_termination():
    tiny = spec("""
#####
#1 .#
#####
""")
    team = team_on(tiny)
    rw = team.config.rewards
    # Both cells are known, but the edges around the east cell are not: it is a frontier spot.
    assert team.explored_fraction() == 1.0 and not team.states[0].mission_done
    team.step(0, CLAIM_0)
    s = team.states[0]
    d = int(np.argmin(s.cones))
    assert (s.desired_heading[d] - team.iface.pose(0)[2]) % 4 == 0  # already facing east
    reward, terminated, truncated = team.step(0, nav_action(d, NAV_FORWARD))
    assert terminated and not truncated and team.states[0].mission_done
    assert reward == (rw.move_unvisited_desired + rw.subscene_explored
                      + rw.unvisited_regions_explored + rw.mission_complete)


def test_greedy_frontier_explores_a_hand_made_scene():
    world = spec("""
#############
#1 . .#. . .#
#     #     #
#. r . . . .#
#     #     #
#. . v#. R .#
#############
""")
    team = UsarTeam(world, domain_config=PERFECT, seed=0)
    g = GreedyFrontier()
    m = run_policy_mission(team, [g.act])
    assert m["explored_fraction"] == 1.0
    assert m["victims_found"] == 1 and m["false_tags"] == 0
    assert m["collisions"] == 0
    assert math.isfinite(m["time_to_90_s"]) and m["time_to_90_s"] <= m["sim_time_s"]


def test_weak_report_from_afar_waits_until_the_robot_is_next_to_the_candidate():
    # A victim two cells east: one low-certainty report is not a candidate to identify yet (a
    # re-scan from there is nearly uninformative); next to it, it is.
    world = spec("""
#########
#1 . v .#
#########
""")
    team = team_on(world, domain_config=DomainConfig(confusion=PERFECT_CONFUSION, detect_p1=1.0,
                                                     detect_decay=100.0,
                                                     victim_high_certainty=0.0))
    grid = team.map.view(0)
    assert float(grid.victim_llr[grid.index(0, 2)]) > 0  # reported, weakly
    assert team.states[0].candidate is None and team.states[0].vi == -1
    team.step(0, nav_action(0, NAV_FORWARD))
    s = team.states[0]
    assert team.iface.pose(0)[:2] == (0, 1)
    assert s.candidate == (0, 2) and s.vi >= 0
    # High-certainty evidence from afar is a candidate at once.
    far = team_on(world, domain_config=DomainConfig(confusion=PERFECT_CONFUSION, detect_p1=1.0,
                                                    detect_decay=100.0,
                                                    victim_high_certainty=1.0))
    far.step(0, SCAN)
    assert far.states[0].candidate == (0, 2)
    assert far.states[0].vi // VI_SCAN_BUCKETS >= HIGH_CERTAINTY_BUCKET
