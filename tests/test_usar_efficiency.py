"""Time efficiency of the cell-level USAR missions: calibrated durations, informative SCANs,
turn-aware planning, the Navigate progress measure, the Turn subtask."""

import math
from types import SimpleNamespace

import pytest

from maxq.domains.usar.actions import CLAIM_0, NAV_BACKWARD, NAV_FORWARD, NAV_TURN_LEFT, nav_action
from maxq.domains.usar.baselines import GreedyFrontier
from maxq.domains.usar.domain import PERFECT_CONFUSION, DomainConfig, Durations, UsarDomain
from maxq.domains.usar.features import HIGH_CERTAINTY_LLR, VI_SCAN_BUCKETS, evidence_bucket
from maxq.domains.usar.hierarchy import build_hierarchy, dismiss_supported, off_axis, tag_supported
from maxq.domains.usar.interface import Primitive
from maxq.domains.usar.planning import distance_map
from maxq.domains.usar.task_config import TaskConfig
from maxq.domains.usar.team import UsarTeam
from maxq.domains.usar.team_map import OccupancyGrid
from scripts.calibrate_durations import measure
from worlds.spec import EAST, NORTH, SOUTH, WEST, Terrain, parse_world_spec

PERFECT = DomainConfig(confusion=PERFECT_CONFUSION, stuck_probability=0.0)


def spec(plan: str):
    body = "\n".join("  " + line for line in plan.strip("\n").split("\n"))
    return parse_world_spec(f"name: t\nfloor: |\n{body}\n")


CORRIDOR = spec("""
#################
#1 . . . . . . .#
#################
""")


def count_scans(team):
    """Wraps the team's interface so every SCAN it runs is counted."""
    counter = {"scans": 0}
    execute = team.iface.execute

    def counted(robot, primitive):
        if primitive == Primitive.SCAN:
            counter["scans"] += 1
        return execute(robot, primitive)

    team.iface.execute = counted
    return counter


def test_rotation_durations_by_quarter_turns():
    d = UsarDomain(CORRIDOR, config=PERFECT, seed=0)
    dur = PERFECT.durations
    for target, expected in ((Primitive.ROTATE_RIGHT, dur.rotate_90_s),  # -90 deg: one quarter
                             (Primitive.ROTATE_LEFT, dur.rotate_180_s),
                             (Primitive.ROTATE_LEFT, dur.idle_s),
                             (Primitive.ROTATE_FRONT, dur.rotate_90_s)):
        t0 = d.clock(0)
        d.execute(0, target)
        assert d.clock(0) - t0 == pytest.approx(expected)


def test_durations_are_the_3d_calibration():
    # The values measured by scripts/calibrate_durations.py (see the Durations docstring); the
    # slow test below re-measures them on the diagram.
    d = Durations()
    assert (d.move_s, d.climb_s, d.rotate_90_s, d.rotate_180_s, d.scan_s, d.bump_s) == \
        (2.45, 2.4, 3.25, 6.24, 3.18, 3.4)


@pytest.mark.slow
def test_durations_match_the_3d_robot():
    kinds = measure("world3", senses=True)["kinds"]
    d = Durations()
    for kind, value in (("move", d.move_s), ("climb", d.climb_s), ("rotate_90", d.rotate_90_s),
                        ("rotate_180", d.rotate_180_s), ("scan", d.scan_s),
                        ("blocked", d.bump_s)):
        assert kinds[kind]["mean_s"] == pytest.approx(value, rel=0.1), kind


def test_no_scan_after_a_move_onto_a_cell_whose_neighbours_are_all_known():
    team = UsarTeam(CORRIDOR, domain_config=PERFECT, seed=0)
    scans = count_scans(team)
    fwd, back = nav_action(0, NAV_FORWARD), nav_action(0, NAV_BACKWARD)
    team.step(0, fwd)  # onto (0, 1): (0, 2) is unknown -> SCAN
    assert scans["scans"] == 1
    team.step(0, fwd)  # onto (0, 2): (0, 3) unknown -> SCAN
    assert scans["scans"] == 2
    team.step(0, back)  # back onto (0, 1): its four edges and neighbours are known
    assert team.iface.pose(0)[:2] == (0, 1)
    assert scans["scans"] == 2
    # The old rule scans after every move.
    always = UsarTeam(CORRIDOR, config=TaskConfig(scan_after_move="always"),
                      domain_config=PERFECT, seed=0)
    scans = count_scans(always)
    for a in (fwd, fwd, back):
        always.step(0, a)
    assert scans["scans"] == 3


def test_scan_after_a_move_when_a_victim_candidate_is_in_range():
    team = UsarTeam(CORRIDOR, domain_config=PERFECT, seed=0)
    fwd, back = nav_action(0, NAV_FORWARD), nav_action(0, NAV_BACKWARD)
    team.step(0, fwd)
    team.step(0, fwd)
    # Weak evidence of a victim at (0, 3) (known open here, but the sensor may know better).
    team.map.record_victim_evidence(0, 0, 3, 0.5)
    scans = count_scans(team)
    team.step(0, back)  # (0, 1): all neighbours known, but the candidate is 2 cells away
    assert scans["scans"] == 1


def test_scan_rule_is_validated():
    with pytest.raises(ValueError, match="scan_after_move"):
        TaskConfig(scan_after_move="sometimes").validate()


def open_grid(n: int = 4) -> OccupancyGrid:
    g = OccupancyGrid()
    for r in range(n):
        for c in range(n):
            g.set_class(r, c, int(Terrain.OPEN))
    return g


def test_turn_aware_paths_keep_the_robot_on_its_axis_and_reverse_for_free():
    g = open_grid()
    east = distance_map(g, (0, 0), climb_cost=8.0, turn_cost=2.0, heading=EAST)
    assert east.path_to(2, 2)[:2] == [(0, 1), (0, 2)]  # along the current axis first
    assert east.distance(2, 2) == pytest.approx(4 + 2.0)  # one quarter turn
    south = distance_map(g, (0, 0), climb_cost=8.0, turn_cost=2.0, heading=SOUTH)
    assert south.path_to(2, 2)[:2] == [(1, 0), (2, 0)]
    # Facing east, a cell to the west is reached backward: no turn.
    west = distance_map(g, (0, 3), climb_cost=8.0, turn_cost=2.0, heading=EAST)
    assert west.distance(0, 0) == pytest.approx(3.0)
    assert west.first_heading(0, 0) == WEST
    # Turn-blind planning counts cells only.
    blind = distance_map(g, (0, 0), climb_cost=8.0)
    assert blind.distance(2, 2) == pytest.approx(4.0)
    assert math.isinf(east.distance(9, 9))


def test_a_route_through_a_hard_turn_cell_arrives_along_the_axis_it_leaves_on():
    g = open_grid()
    # Facing south in (0, 1), to (1, 3): the cheapest route turns east at (1, 1).
    south = distance_map(g, (0, 1), climb_cost=8.0, turn_cost=2.0, heading=SOUTH)
    assert south.path_to(1, 3) == [(1, 1), (1, 2), (1, 3)]
    # A robot could not turn at (1, 1): the route turns in (0, 1) and at (0, 3) instead.
    hard = distance_map(g, (0, 1), climb_cost=8.0, turn_cost=2.0, heading=SOUTH,
                        hard_turns={(1, 1)}, hard_turn_cost=20.0)
    assert hard.path_to(1, 3) == [(0, 2), (0, 3), (1, 3)]
    assert hard.distance(1, 3) == pytest.approx(3 + 2 * 2.0)
    # Through (1, 1) along one axis costs nothing more; only turning there does.
    assert hard.distance(2, 1) == south.distance(2, 1) == pytest.approx(2.0)
    # The cost is finite: a target behind the hard turn alone is still reachable.
    corridor = OccupancyGrid()
    for cell in ((0, 0), (1, 0), (1, 1)):
        corridor.set_class(*cell, int(Terrain.OPEN))
    only = distance_map(corridor, (0, 0), climb_cost=8.0, turn_cost=2.0, heading=SOUTH,
                        hard_turns={(1, 0)}, hard_turn_cost=20.0)
    assert only.distance(1, 1) == pytest.approx(2 + 2.0 + 20.0)


def test_a_back_and_forth_cycle_stalls_the_direction():
    team = UsarTeam(CORRIDOR, domain_config=PERFECT, seed=0)
    team.step(0, CLAIM_0)
    fwd, back = nav_action(0, NAV_FORWARD), nav_action(0, NAV_BACKWARD)
    team.step(0, fwd)  # new cells: progress
    for k in range(2 * team.config.navigate_budget + 4):
        if k % 2 == 1:
            assert team.states[0].desired_heading[EAST] == EAST  # FORWARD follows the plan
        team.step(0, back if k % 2 == 0 else fwd)
        if EAST in team.robots[0].stalled:
            break
    # Each FORWARD is along the plan but starts as far from the frontier as the last one: no
    # progress, so the budget runs out (the old rule reset it on every step along the plan).
    assert EAST in team.robots[0].stalled
    assert team.states[0].nav[EAST] < 0


def test_turn_is_offered_only_across_the_planned_axis_and_there_is_no_half_turn():
    h = build_hierarchy("autonomous")
    names = {n.name: n for n in h.nodes}
    assert names["Navigate(East)"].children == ("Turn(East)", "Forward(East)", "Backward(East)")
    assert names["Forward(East)"].children == ("F(East)",)
    assert names["Backward(East)"].children == ("B(East)",)
    assert names["Turn(East)"].children == ("RotateLeft(East)", "RotateRight(East)")
    assert "RotateBack(East)" not in names
    team = UsarTeam(CORRIDOR, domain_config=PERFECT, seed=0)
    team.step(0, CLAIM_0)
    s = team.states[0]
    assert s.nav[EAST] >= 0 and not off_axis(s, EAST)  # facing east along the corridor
    team.step(0, nav_action(EAST, NAV_TURN_LEFT))  # now facing north, across the axis
    assert team.iface.pose(0)[2] == NORTH
    assert off_axis(team.states[0], EAST)


def test_victim_identification_never_acts_against_its_evidence():
    def state(llr, scans):
        bucket = evidence_bucket(llr)
        return SimpleNamespace(vi=bucket * VI_SCAN_BUCKETS + min(scans, VI_SCAN_BUCKETS - 1),
                               candidate_llr=llr)

    # One high-certainty report (what a decoy's false alarm gives too) is not enough to tag.
    single_high = math.log(0.98 * 0.8 / (0.2 * 0.25))
    assert not tag_supported(state(single_high, 1)) and not dismiss_supported(
        state(single_high, 1))
    assert tag_supported(state(3.5, 1)) and not dismiss_supported(state(3.5, 1))
    assert dismiss_supported(state(-3.7, 1)) and not tag_supported(state(-3.7, 1))
    assert not tag_supported(state(0.3, 1)) and not dismiss_supported(state(0.3, 1))
    # After three scans the sign decides.
    assert tag_supported(state(0.3, 3)) and not dismiss_supported(state(0.3, 3))
    assert dismiss_supported(state(-0.3, 3)) and not tag_supported(state(-0.3, 3))
    assert not tag_supported(SimpleNamespace(vi=-1, candidate_llr=0.0))
    # The frontier baseline tags from the same evidence: not on one false alarm either.
    assert GreedyFrontier().tag_llr == HIGH_CERTAINTY_LLR == 3.0
    assert single_high < GreedyFrontier().tag_llr <= 3.5
    names = {n.name: n for n in build_hierarchy("autonomous").nodes}
    assert names["VictimIdentification"].children == ("TagCandidate", "Scan",
                                                      "DismissCandidate")


def test_an_obstacle_read_by_one_sweep_gets_a_second_look():
    world = spec("""
#########
#1 . R .#
#########
""")
    team = UsarTeam(world, domain_config=PERFECT, seed=0)
    scans = count_scans(team)
    fwd, back = nav_action(0, NAV_FORWARD), nav_action(0, NAV_BACKWARD)
    team.step(0, fwd)  # onto (0, 1): (0, 2) unknown -> SCAN, it reads large rubble
    assert team.map.merged.class_at(0, 2) == Terrain.NON_CLIMBABLE and scans["scans"] == 1
    team.step(0, back)  # (0, 0): swept, nothing new -> no SCAN
    assert scans["scans"] == 1
    team.step(0, fwd)  # (0, 1) again: the obstacle was read once -> a second look
    assert scans["scans"] == 2
    team.step(0, back)
    team.step(0, fwd)  # read twice now: no third look
    assert scans["scans"] == 2
