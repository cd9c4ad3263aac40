"""The USAR task's structure: one concern per module, no import cycle (the operator depends on
the team contract, not the team), short modules and functions, no import inside a function;
one record per robot; the features a pure function of the survey, the claim rules the only
writers."""

import ast
import copy
import dataclasses
import math
from pathlib import Path

import pytest

from maxq.domains.usar import claims, features
from maxq.domains.usar.domain import PERFECT_CONFUSION, DomainConfig
from maxq.domains.usar.task_config import TaskConfig
from maxq.domains.usar.team import UsarTeam
from maxq.domains.usar.team_contract import TeamAccess
from maxq.domains.usar.team_records import BumpMemory, RobotRecord
from worlds.spec import parse_world_spec

PACKAGE = Path(__file__).resolve().parents[1] / "maxq" / "domains" / "usar"
PERFECT = DomainConfig(confusion=PERFECT_CONFUSION, stuck_probability=0.0)


ROOMS = parse_world_spec("""name: rooms
floor: |
  ###################
  #1 . . . . . . . .#
  #                 #
  #. . . . . . . . .#
  #                 #
  #. . . . . . . . 2#
  ###################
""")


def _trees():
    return {p.stem: ast.parse(p.read_text()) for p in sorted(PACKAGE.glob("*.py"))}


def _usar_imports(tree) -> set[str]:
    """The package's modules a module imports at its top level."""
    out = set()
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.module:
            parts = node.module.split(".")
            if parts[:3] == ["maxq", "domains", "usar"]:
                out |= {parts[3]} if len(parts) > 3 else {a.name for a in node.names}
    return out


def test_no_import_cycle_in_the_usar_package():
    graph = {name: _usar_imports(tree) for name, tree in _trees().items()}

    def reaches(start, goal, seen):
        for nxt in graph.get(start, ()):
            if nxt == goal or (nxt not in seen and (seen.add(nxt) or reaches(nxt, goal, seen))):
                return True
        return False

    cyclic = [name for name in graph if reaches(name, name, set())]
    assert cyclic == []
    assert "team" not in graph["operator"] and "team_contract" in graph["operator"]


def test_modules_and_functions_are_short_and_import_at_the_top():
    for path in sorted(PACKAGE.glob("*.py")):
        assert len(path.read_text().splitlines()) <= 500, path.name
    for name, tree in _trees().items():
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                assert node.end_lineno - node.lineno + 1 <= 80, (name, node.name)
                inner = [n for n in ast.walk(node) if isinstance(n, (ast.Import, ast.ImportFrom))]
                assert inner == [], (name, node.name)


def test_the_team_keeps_one_record_per_robot_and_meets_the_contract():
    team = UsarTeam(ROOMS, num_robots=2, domain_config=PERFECT, seed=0)
    assert [type(r) for r in team.robots] == [RobotRecord, RobotRecord]
    assert team.robots[0].stalled is not team.robots[1].stalled  # no shared containers
    assert isinstance(team.bumps, BumpMemory)
    for name in TeamAccess.__annotations__:
        assert hasattr(team, name), name
    for name in ("plan_view", "refresh_state", "sense", "spend"):
        assert callable(getattr(team, name)), name


def _fields(state):
    return dataclasses.astuple(state)


def test_robot_state_is_a_pure_function_of_the_survey():
    team = UsarTeam(ROOMS, domain_config=PERFECT, seed=0)
    survey = claims.settle(team, 0)
    records, bumps = copy.deepcopy(team.robots), copy.deepcopy(team.bumps)
    known = team.map.known_cells()
    kw = dict(robot=0, step=0, disabled=False, fallen=False, served=False, moved=False,
              sensor_range=team.domain_config.detection_range, candidate_scans={})
    a, b = features.robot_state(survey, **kw), features.robot_state(survey, **kw)
    assert a is not b and _fields(a) == _fields(b)
    assert team.robots == records and team.bumps == bumps and team.map.known_cells() == known
    assert a.claim == survey.claim and a.frontier_cells == len(survey.frontier)


def test_refresh_state_stores_what_it_returns_and_matches_settle_then_features():
    team = UsarTeam(ROOMS, domain_config=PERFECT, seed=0)
    twin = copy.deepcopy(team)
    s = team.refresh_state(0)
    assert team.states[0] is s
    survey = claims.settle(twin, 0)
    t = features.robot_state(
        survey, robot=0, step=0, disabled=False, fallen=False, served=False, moved=False,
        sensor_range=twin.domain_config.detection_range, candidate_scans={},
        clock_s=float(twin.iface.clock(0)))
    assert _fields(s) == _fields(t)


def test_a_survey_reads_without_writing():
    team = UsarTeam(ROOMS, domain_config=PERFECT, seed=0)
    team.robots[0].blacklist.update({(0, 8), (1, 8)})
    records = copy.deepcopy(team.robots)
    view = team.plan_view(0)
    targets = features.reachable_targets(view.grid, view.dm)
    tiles = features.tiles_of(targets, team.config.subscene_size)
    features.claim_slots(features.ranked_tiles(tiles, set()))
    assert team.robots == records
    assert all(math.isfinite(d) for d, _ in targets.values())


def test_the_claim_rules_write_only_the_record_they_are_given():
    rec = RobotRecord(claim=(0, 2), stalled={0, 1, 2, 3})
    tiles = {(0, 2): [(4.0, (0, 7), (0, 6))], (0, 0): [(1.0, (0, 1), (0, 0))]}
    cones, targets = claims.claim_cones(tiles, rec.claim, 0, 0, rec.stalled)
    assert cones == [math.inf] * 4  # every direction stalled
    claims.give_up_if_stalled(rec, tiles, cones, targets, dm=None)
    assert rec.claim is None and rec.claim_end == "given_up" and rec.blacklist == {(0, 7)}
    mover = RobotRecord(claim=(0, 2), stalled={1})
    ranked = features.ranked_tiles(tiles, set())
    claims.reclaim(mover, tiles, ranked, features.claim_slots(ranked), margin=0.0)
    assert mover.claim == (0, 0) and mover.stalled == set()
    keeper = RobotRecord(claim=(0, 2))
    claims.reclaim(keeper, tiles, ranked, features.claim_slots(ranked), margin=None)
    assert keeper.claim == (0, 2)


@pytest.mark.parametrize("margin", [None, 0.0])
def test_a_team_settles_the_same_twice(margin):
    team = UsarTeam(ROOMS, config=TaskConfig(reclaim_margin=margin), domain_config=PERFECT,
                    seed=0)
    a = _fields(team.refresh_state(0))
    assert _fields(team.refresh_state(0)) == a  # settled: a second pass changes nothing
