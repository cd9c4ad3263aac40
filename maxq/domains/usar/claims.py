"""Sub-scene claims, the blacklist and bump edges: the part of a decision that changes team state.

Before a robot's features are computed (:func:`maxq.domains.usar.features.robot_state`),
:func:`settle` brings its claim up to date with its map, in this order:

1. the blacklist is retried when nothing else is reachable (:func:`retry_blacklist`), and bump
   edges are reopened when nothing at all is (:func:`forgive_bumps`; the map is surveyed
   again then);
2. a claim whose sub-scene has no reachable target left ends ("explored"), and a claim that
   crossed an earlier teammate's claim of the same tile yields ("yielded", :func:`end_claim`);
3. a claim the robot has drifted away from moves to the nearest free tile (:func:`reclaim`,
   ``TaskConfig.reclaim_margin``);
4. a claim whose every exploration direction is stalled or unplannable is given up, its targets
   blacklisted ("given_up", :func:`give_up_if_stalled`), as explore_lite does with goals it
   cannot reach.

Reads and writes the team through :class:`~maxq.domains.usar.team_contract.TeamAccess`: the
robot's :class:`~maxq.domains.usar.team_records.RobotRecord` (claim, claim_end, stalled,
blacklist, retry_known), the team's :class:`~maxq.domains.usar.team_records.BumpMemory` and the
walls of the team map.
"""

from __future__ import annotations

import math

from maxq.domains.usar.features import (
    Survey,
    Targets,
    Tiles,
    claim_cones,
    claim_slots,
    ranked_tiles,
    reachable_targets,
    tile_cost,
    tiles_of,
)
from maxq.domains.usar.planning import DistanceMap
from maxq.domains.usar.team_contract import TeamAccess
from maxq.domains.usar.team_map import TeamMap
from maxq.domains.usar.team_records import BumpMemory, RobotRecord


def settle(team: TeamAccess, robot: int) -> Survey:
    """Settles ``robot``'s claim against its map (steps 1-4 of the module docstring) and
    returns the survey its features are computed from."""
    rec = team.robots[robot]
    while True:
        view = team.plan_view(robot)
        frontier = retry_blacklist(rec, reachable_targets(view.grid, view.dm), team.map)
        if frontier or not forgive_bumps(team.bumps, team.map):
            break
    tiles = tiles_of(frontier, team.config.subscene_size)
    end_claim(team.robots, robot, tiles)
    ranked = ranked_tiles(tiles, {other.claim for k, other in enumerate(team.robots)
                                  if k != robot})
    slots = claim_slots(ranked)
    reclaim(rec, tiles, ranked, slots, team.config.reclaim_margin)
    cones, cone_target = claim_cones(tiles, rec.claim, view.row, view.col, rec.stalled)
    give_up_if_stalled(rec, tiles, cones, cone_target, view.dm)
    return Survey(view=view, frontier=frontier, tiles=tiles, slots=slots, claim=rec.claim,
                  cones=tuple(cones), cone_target=tuple(cone_target))


def retry_blacklist(rec: RobotRecord, frontier: Targets, team_map: TeamMap) -> Targets:
    """The reachable ``frontier`` without the robot's blacklisted cells.

    When nothing else is left but blacklisted cells are still reachable, and the team map has
    grown since the last such retry, the blacklist (and the stalled directions) are cleared and
    they are tried again: a sub-scene given up early (a stalled direction, a detour not known
    yet) is often reachable once the rest is mapped, and a mission must not end while its own
    map holds a reachable frontier. Each retry needs a bigger map than the last one, so the
    retries end. Writes ``rec.blacklist``, ``rec.stalled`` and ``rec.retry_known``."""
    kept = {cell: v for cell, v in frontier.items() if cell not in rec.blacklist}
    if kept or not frontier:
        return kept
    known = team_map.known_cells()
    if known == rec.retry_known:
        return kept
    rec.retry_known = known
    rec.blacklist.clear()
    rec.stalled.clear()
    return frontier


def forgive_bumps(bumps: BumpMemory, team_map: TeamMap) -> bool:
    """Reopens the bump edges in ``team_map`` when the map has grown since they were last
    reopened (or some edge was not reopened at this map size yet); returns whether it did.

    Called when nothing is reachable: a 3D robot is stopped by a teammate that pinned it, a
    door post or a sideways tilt as well as by a wall, so the edges its bumps closed may be
    open (docs/decisions/bump-edges.md). A real wall stops the next move again, or a sweep
    maps it. Each edge is reopened once while the map stays the same size, so the retries
    end. Writes ``bumps`` and the walls of ``team_map``."""
    if not bumps.walls:
        return False
    known = team_map.known_cells()
    if known != bumps.forgiven_known:
        bumps.forgiven_known = known
        bumps.forgiven = set()
    if bumps.walls <= bumps.forgiven:
        return False
    for edge in bumps.walls:
        team_map.forget_wall(*edge)
    bumps.forgiven |= bumps.walls
    bumps.walls.clear()
    return True


def claimed_before(records: list[RobotRecord], robot: int, tile) -> bool:
    """A teammate claimed ``tile`` before ``robot`` did (by their clocks; the lower number
    first on a tie)."""
    mine = (records[robot].claim_time, robot)
    return any(k != robot and rec.claim == tile and (rec.claim_time, k) < mine
               for k, rec in enumerate(records))


def end_claim(records: list[RobotRecord], robot: int, tiles: Tiles) -> None:
    """Ends ``robot``'s claim when its tile has no reachable target left (``"explored"``, the
    exit of SearchSubscene), or when a teammate claimed the same tile earlier (the two claims
    crossed on the radio: each robot looked before the other's message came) and a free tile
    is left to choose instead (``"yielded"``). Writes its ``claim`` and ``claim_end``."""
    rec = records[robot]
    claim = rec.claim
    claims = [other.claim for other in records]
    if claim is not None and claim not in tiles:
        claim = None
        rec.claim_end = "explored"
    if claim is not None and claimed_before(records, robot, claim) and \
            any(t != claim and t not in claims for t in tiles):
        claim = None
        rec.claim_end = "yielded"
    rec.claim = claim


def reclaim(rec: RobotRecord, tiles: Tiles, ranked: list, slots: tuple,
            margin: float | None) -> None:
    """Moves a held claim to the nearest free tile (slot 0) when the robot has drifted away
    from its own: its nearest target is farther than slot 0's by more than ``margin``
    (``TaskConfig.reclaim_margin``; None: never). The rest of the old tile stays a target
    for later, or for a teammate. Writes ``rec.claim`` and clears ``rec.stalled``."""
    claim = rec.claim
    if claim is not None and margin is not None and slots[0] not in (None, claim) and \
            tile_cost(tiles, claim) > ranked[0][0] + margin:
        rec.claim = slots[0]
        rec.stalled.clear()


def give_up_if_stalled(rec: RobotRecord, tiles: Tiles, cones, cone_target,
                       dm: DistanceMap) -> None:
    """Gives the claimed tile up when no exploration direction is left in it (every one
    stalled, or no planned path to any cone's target): its targets are blacklisted for this
    robot. Writes ``rec.claim``, ``rec.claim_end`` and ``rec.blacklist``."""
    if rec.claim is None:
        return
    if not any(math.isfinite(x) for x in cones) or all(
            not dm.path_to(*ct[1]) for ct in cone_target if ct is not None):
        for _, cell, _ in tiles[rec.claim]:
            rec.blacklist.add(cell)
        rec.claim = None
        rec.claim_end = "given_up"
