"""USAR task rules that keep the learner from cycling and missions from ending early: the climb
reward pays once per rubble cell, Navigate's moves off the planned path go only into unvisited
open floor, a blacklisted frontier is retried before a mission ends, open victim candidates
keep it open, a semi-autonomous mission ends when the operator hands straight back, and a
robot with nothing left in its map stands by while a teammate explores."""

import math
from types import SimpleNamespace

import pytest

from maxq.domains.usar.actions import (
    CLAIM_0,
    DISMISS,
    NAV_BACKWARD,
    NAV_FORWARD,
    REQUEST_HUMAN,
    SCAN,
    TAG,
    nav_action,
)
from maxq.domains.usar.baselines import GreedyFrontier, run_policy_mission
from maxq.domains.usar.domain import PERFECT_CONFUSION, DomainConfig
from maxq.domains.usar.experiments import paired_difference
from maxq.domains.usar.features import BLOCKED, FREE_NEW, FREE_SEEN, NAV_SIZE, RISKY, mission_over
from maxq.domains.usar.hierarchy import backward_offered, build_hierarchy, forward_offered
from maxq.domains.usar.robot_mdp import UsarRobotMDP
from maxq.domains.usar.task_config import TaskConfig
from maxq.domains.usar.team import UsarTeam
from maxq.domains.usar.team_map import frontier_mask
from maxq.random_stream import RandomStream
from worlds.spec import NORTH, Terrain, parse_world_spec

PERFECT = DomainConfig(confusion=PERFECT_CONFUSION, stuck_probability=0.0)
STRIDE = NAV_SIZE // 4


def spec(plan: str):
    body = "\n".join("  " + line for line in plan.strip("\n").split("\n"))
    return parse_world_spec(f"name: t\nfloor: |\n{body}\n")


def nav_state(rel: int, ahead: int, behind: int):
    """Navigate(East) has a target; the robot's heading in its D_E frame is ``rel``."""
    return SimpleNamespace(nav=(rel * STRIDE + 5, -1, -1, -1), ahead=ahead, behind=(behind,) * 4)


@pytest.mark.parametrize("rel,ahead,behind,fwd,back", [
    (0, FREE_SEEN, FREE_SEEN, True, False),  # facing the path: F follows it
    (0, FREE_NEW, FREE_NEW, True, True),  # B into an unvisited cell explores
    (2, FREE_SEEN, FREE_SEEN, False, True),  # facing away: B follows the path
    (1, FREE_SEEN, FREE_SEEN, False, False),  # across the axis: revisits off the path
    (3, FREE_NEW, RISKY, True, False),  # rubble off the path: the planner weighs it
    (1, BLOCKED, FREE_SEEN, True, False),  # a bump stays the learner's choice (-20)
], ids=["front-seen", "front-new", "back-seen", "left-seen", "right-new", "left-blocked"])
def test_moves_are_offered_along_the_path_or_into_unvisited_cells(rel, ahead, behind, fwd, back):
    s = nav_state(rel, ahead, behind)
    assert forward_offered(s, 0) is fwd
    assert backward_offered(s, 0) is back


def test_no_move_without_a_target_and_navigate_always_has_a_child():
    s = SimpleNamespace(nav=(-1, -1, -1, -1), ahead=FREE_NEW, behind=(FREE_NEW,) * 4)
    assert not forward_offered(s, 0) and not backward_offered(s, 0)
    names = {n.name: n for n in build_hierarchy("autonomous").nodes}
    turn = names["Turn(East)"].available
    for rel in range(4):  # worst case: both neighbours along the axis visited
        s = nav_state(rel, FREE_SEEN, FREE_SEEN)
        assert forward_offered(s, 0) or backward_offered(s, 0) or turn(s)


def test_climb_pays_only_onto_rubble_not_visited_before():
    world = spec("""
#################
#1 r . . . . . .#
#################
""")
    team = UsarTeam(world, domain_config=PERFECT, seed=0)
    rw = team.config.rewards
    team.step(0, CLAIM_0)
    fwd, back = nav_action(0, NAV_FORWARD), nav_action(0, NAV_BACKWARD)
    first, _, _ = team.step(0, fwd)  # onto the rubble, new, along the path
    assert first == rw.move_unvisited_desired + rw.climb
    team.step(0, back)  # back to the start
    again, _, _ = team.step(0, fwd)  # onto the same rubble: a revisit along the path
    assert again == rw.move_open_desired


def test_a_blacklisted_frontier_is_retried_once_per_map_growth():
    world = spec("""
#################
#1 . . . . . . .#
#################
""")
    team = UsarTeam(world, domain_config=PERFECT, seed=0)
    s = team.states[0]
    assert s.frontier_cells > 0
    cells = set()
    grid = team.map.view(0)
    for r in range(-2, 3):
        for c in range(-2, 10):
            if grid.contains(r, c) and frontier_mask(grid)[grid.index(r, c)]:
                cells.add((r, c))
    team.robots[0].blacklist.update(cells)
    s = team.refresh_state(0)  # nothing else left: the given-up frontier is tried again
    assert s.frontier_cells == len(cells) and not s.mission_done and not team.robots[0].blacklist
    team.robots[0].blacklist.update(cells)
    s = team.refresh_state(0)  # the map has not grown since that retry: the mission may end
    assert s.frontier_cells == 0 and s.mission_done
    team.map.record_class(0, 0, 2, 0)  # the map grows (a cell is read)
    s = team.refresh_state(0)
    assert s.frontier_cells > 0 and not s.mission_done


def closed_corridor(config=None):
    """A 3-cell corridor fully mapped (walls all round), the robot on its west end."""
    world = spec("""
#######
#1 . .#
#######
""")
    team = UsarTeam(world, config=config, domain_config=PERFECT, seed=0)
    for c in range(3):
        team.map.record_class(0, 0, c, 0)
        for h in (1, 3):
            team.map.record_wall(0, 0, c, h)
    team.map.record_wall(0, 0, 0, 2)
    team.map.record_wall(0, 0, 2, 0)
    return team


def test_an_open_victim_candidate_out_of_reach_keeps_the_mission_open():
    team = closed_corridor()
    assert team.refresh_state(0).mission_done
    team.map.record_victim_evidence(0, 0, 2, 1.0)  # a weak report two cells away
    s = team.refresh_state(0)
    assert s.candidate is None  # not identifiable from here: the robot must go next to it
    assert not s.mission_done and s.frontier_cells == 1
    team.map.record_victim_state(0, 0, 2, 2)  # dismissed
    assert team.refresh_state(0).mission_done


def test_greedy_frontier_drives_to_an_open_candidate_when_nothing_else_is_left():
    team = closed_corridor()
    team.map.record_victim_evidence(0, 0, 2, 1.0)
    team.refresh_state(0)
    assert GreedyFrontier().act(team, 0) == nav_action(0, NAV_FORWARD)  # facing east


@pytest.mark.parametrize("llr,action", [(2.75, SCAN), (3.2, TAG), (-2.5, DISMISS)],
                         ids=["one-false-alarm-scans", "high-certainty-tags", "dismisses"])
def test_greedy_frontier_tags_only_on_the_hierarchys_high_certainty(llr, action):
    team = closed_corridor()
    team.map.record_victim_evidence(0, 0, 1, llr)
    team.refresh_state(0)
    assert team.states[0].candidate == (0, 1)
    assert GreedyFrontier().act(team, 0) == action


def test_paired_difference_counts_only_missions_both_finished():
    a = [{"t": 10.0}, {"t": 20.0}, {"t": math.inf}, {"t": 7.0}]
    b = [{"t": 12.0}, {"t": 16.0}, {"t": 5.0}, {"t": math.inf}]
    d = paired_difference(a, b, "t")
    assert d["missions"] == 2 and d["mean"] == pytest.approx(1.0)
    assert d["standard_error"] == pytest.approx(3.0)  # std(-2, 4) = 4.24 / sqrt(2)
    with pytest.raises(ValueError, match="missions"):
        paired_difference(a, b[:3], "t")


class StubOperator:
    def __init__(self, driven):
        self.driven = driven

    def is_necessary(self, team, robot):
        return True

    def take_control(self, team, robot):
        return self.driven


@pytest.mark.parametrize("driven,over", [(0, True), (3, False)], ids=["handed-back", "drove"])
def test_semi_autonomous_mission_ends_only_when_the_operator_hands_straight_back(driven, over):
    team = closed_corridor(TaskConfig(control_mode="semi-autonomous"))
    team.refresh_state(0)
    assert team.states[0].mission_done
    team.operator = StubOperator(driven)
    _, terminated, _ = team.step(0, REQUEST_HUMAN)
    assert terminated is over


def test_a_claim_takes_radio_time_only_in_a_team():
    world = spec("""
#########
#1 . . 2#
#########
""")
    alone = UsarTeam(world, domain_config=PERFECT, seed=0)
    t0 = alone.iface.clock(0)
    alone.step(0, CLAIM_0)
    assert alone.iface.clock(0) == t0
    team = UsarTeam(world, num_robots=2, domain_config=PERFECT, seed=0)
    t0 = team.iface.clock(0)
    team.step(0, CLAIM_0)
    assert team.iface.clock(0) == pytest.approx(t0 + team.config.claim_s)


def test_a_claim_moves_to_a_much_nearer_free_subscene():
    width = 18
    world = spec("#" * (2 * width + 1) + "\n#1" + " ." * (width - 1) + "#\n"
                 + "#" * (2 * width + 1))
    for margin, moves in ((8.0, True), (None, False)):
        team = UsarTeam(world, config=TaskConfig(reclaim_margin=margin),
                        domain_config=PERFECT, seed=0)
        # The map knows the corridor up to cell 15, so (0, 16) is the claimed sub-scene's
        # target 15 moves away; the south wall of cell 2 is not known, so (1, 2) is a target
        # of the free sub-scene (0, 0), 2 moves away.
        for c in range(0, 16):
            team.map.record_class(0, 0, c, 0)
            team.map.record_wall(0, 0, c, 1)
            if c != 2:
                team.map.record_wall(0, 0, c, 3)
        team.map.record_wall(0, 0, 0, 2)
        team.robots[0].claim = team.tile_of(0, 16)
        s = team.refresh_state(0)
        assert s.claim == (team.tile_of(1, 2) if moves else team.tile_of(0, 16))
    with pytest.raises(ValueError, match="reclaim_margin"):
        UsarTeam(world, config=TaskConfig(reclaim_margin=-1.0))


# Robot 0 starts boxed in: a wall south, robot 1 east; robot 1 can go east or south.
BOXED_IN = """
###########
#1 2 . . .#
### #######
#. . . . .#
###########
"""


def test_a_robot_boxed_in_by_a_teammate_stands_by_and_then_explores():
    world = spec(BOXED_IN)
    team = UsarTeam(world, num_robots=2, domain_config=PERFECT, seed=0)
    assert team.states[0].mission_done and not team.states[1].mission_done
    t0 = team.iface.clock(0)
    assert team.stand_by(0, [False, False])  # robot 1 explores: robot 0 waits and looks again
    assert team.iface.clock(0) == pytest.approx(t0 + team.config.standby_s)
    assert not team.stand_by(0, [False, True])  # nobody explores any more: its mission is over
    alone = UsarTeam(world, domain_config=PERFECT, seed=0)
    assert not alone.stand_by(0, [False])
    # As robot 0 of the learning MDP: the reset returns once robot 1 has made way.
    mdp = UsarRobotMDP([world], num_robots=2, domain_config=PERFECT,
                       teammates=lambda seed: GreedyFrontier().act)
    s = mdp.reset(RandomStream(0))
    assert not mission_over(s, "autonomous") and mdp.team.robots[1].steps >= 1
    assert mdp.team.iface.clock(0) >= team.config.standby_s
    greedy, term, trunc = GreedyFrontier(), False, False
    while not (term or trunc):
        s, _, term, trunc = mdp.step(greedy.act(mdp.team, 0))
    assert mdp.team.explored_fraction() == 1.0 and mdp.team.robots[0].steps >= 3


def test_a_greedy_team_waits_for_a_boxed_in_teammate():
    # The same world with the robots swapped: robot 1 is the boxed-in one.
    world = spec(BOXED_IN.replace("1 2", "2 1"))
    team = UsarTeam(world, num_robots=2, domain_config=PERFECT, seed=0)
    assert team.states[1].mission_done
    team.iface.spend(0, 3.0)  # robot 1 decides first, boxed in
    m = run_policy_mission(team, [GreedyFrontier().act, GreedyFrontier().act])
    assert m["explored_fraction"] == 1.0
    assert team.robots[1].steps >= 3  # it left its start cell once robot 0 made way
    with pytest.raises(ValueError, match="standby_s"):
        UsarTeam(world, config=TaskConfig(standby_s=0.0))


def test_bump_edges_are_opened_again_when_nothing_else_is_reachable():
    world = spec("""
###########
#1 . . . .#
###########
""")
    team = UsarTeam(world, config=TaskConfig(bump_marks="edge"), domain_config=PERFECT,
                    seed=0)
    assert not team.refresh_state(0).mission_done
    # A blocked move east marked the edge (a teammate or a door post stopped the 3D robot).
    team.map.record_wall(0, 0, 0, 0)
    team.bumps.walls.add((0, 0, 0))
    s = team.refresh_state(0)
    assert not s.mission_done and not team.map.view(0).wall_at(0, 0, 0)  # opened again
    # Blocked again with no new cell known since: the edge stays closed, the mission is over.
    team.map.record_wall(0, 0, 0, 0)
    team.bumps.walls.add((0, 0, 0))
    assert team.refresh_state(0).mission_done and team.map.view(0).wall_at(0, 0, 0)
    # A wall a sweep saw is not forgiven.
    scanned = UsarTeam(world, config=TaskConfig(bump_marks="edge"), domain_config=PERFECT,
                       seed=0)
    scanned.map.record_wall(0, 0, 0, 0)
    assert scanned.refresh_state(0).mission_done


def test_a_new_bump_edge_is_forgiven_though_the_map_has_not_grown():
    world = spec("""
###########
#1 . . . .#
#         #
#. . . . .#
###########
""")
    team = UsarTeam(world, config=TaskConfig(bump_marks="edge"), domain_config=PERFECT,
                    seed=0)

    def bump(*edges):
        for edge in edges:
            team.map.record_wall(0, *edge)
            team.bumps.walls.add(edge)
        return team.refresh_state(0), team.map.view(0)

    east, south, elsewhere = (0, 0, 0), (0, 0, 3), (0, 1, 3)
    s, grid = bump(east, south)  # both ways out closed by blocked moves: opened again
    assert not s.mission_done and not grid.wall_at(*east) and not grid.wall_at(*south)
    s, grid = bump(east, south)  # again, at the same map size: not forgiven twice
    assert s.mission_done and grid.wall_at(*east) and grid.wall_at(*south)
    # A blocked move on another edge since (a door post) is forgiven, and the others with it.
    s, grid = bump(elsewhere)
    assert not s.mission_done and not grid.wall_at(*east) and not grid.wall_at(*elsewhere)
    s, grid = bump(east, south, elsewhere)
    assert s.mission_done


def test_a_failed_turn_makes_the_plan_avoid_turning_in_that_cell():
    # A 3D robot that could not turn on rubble is driven off the cell by the executive, and
    # the task hears the rotation failed (RescueInterface.turn_failed): from then on the plans
    # of the whole team reach that cell along the axis they leave it on.
    world = spec("""
#########
#. . . .#
#       #
#1 . . .#
#       #
#. . . .#
#########
""")
    team = UsarTeam(world, domain_config=PERFECT, seed=0)
    iface = team.iface
    for r in range(3):
        for c in range(4):
            team.map.record_class(0, r, c, int(Terrain.OPEN))
    failed = []
    iface.turn_failed = lambda robot: bool(failed)
    team.step(0, nav_action(0, 0))  # a quarter turn left, to north; the domain's succeed
    assert team.hard_turns == set() and iface.pose(0) == (1, 0, NORTH)

    def first_cell(target):
        return team.distance_map(0, team.map.view(0), set()).path_to(*target)[0]

    assert first_cell((1, 2)) == (1, 1)  # turn east where it stands
    failed.append(True)
    team.step(0, nav_action(0, 0))  # (the domain turns it west; the 3D robot could not)
    assert team.hard_turns == {(1, 0)}
    team.step(0, nav_action(0, 2))  # back to north, failed again: nothing new
    assert team.hard_turns == {(1, 0)} and iface.pose(0) == (1, 0, NORTH)
    assert first_cell((1, 2)) in ((0, 0), (2, 0))  # turn in the next cell instead
    with pytest.raises(ValueError, match="hard_turn_cost"):
        TaskConfig(hard_turn_cost=-1).validate()
