"""From a robot's sweep to its map: victim evidence, and whether another sweep can add anything.

:meth:`UsarTeam.sense <maxq.domains.usar.team.UsarTeam.sense>` runs a SCAN and writes the terrain
readings; the functions here are the rest of that path:

* :func:`evidence_model` turns one victim-sensor outcome into a victim : decoy log-likelihood
  ratio, from the sensor model the robot was calibrated with (``DomainConfig``);
* :func:`apply_detections` writes a sweep's victim reports, and the negative evidence of the
  open candidates next to the robot it did not report, into the team map;
* :func:`scan_informative` says whether a sweep at the robot's cell can add anything to its map
  (``TaskConfig.scan_after_move = "informative"``), from the sweeps recorded per cell
  (:func:`sweeps_seen_by`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from maxq.domains.usar.domain import DomainConfig
from maxq.domains.usar.features import in_sight, open_candidates
from maxq.domains.usar.interface import HEADING_STEPS
from maxq.domains.usar.team_map import UNKNOWN, OccupancyGrid, TeamMap
from maxq.domains.usar.team_records import RobotRecord
from worlds.spec import Terrain

# Readings a single sweep may get wrong in a way that closes the map (see scan_informative).
_OBSTACLE_READINGS = (int(Terrain.NON_CLIMBABLE), int(Terrain.DROP))

# llr(distance in cells, reported?, reported at high certainty?) of one victim-sensor outcome.
EvidenceModel = Callable[[float, bool, bool], float]


def evidence_model(cfg: DomainConfig) -> EvidenceModel:
    """Log-likelihood ratio victim vs decoy of one sensor outcome at distance d (in cells), from
    the sensor model the robot was calibrated with."""

    def llr(d: float, reported: bool, high: bool) -> float:
        decay = math.exp(-(d - 1.0) / cfg.detect_decay)
        pv, pd = cfg.detect_p1 * decay, cfg.false_alarm_p1 * decay
        eps = 1e-6
        if not reported:
            return math.log(max(1 - pv, eps) / max(1 - pd, eps))
        hv = cfg.victim_high_certainty if high else 1 - cfg.victim_high_certainty
        hd = cfg.decoy_high_certainty if high else 1 - cfg.decoy_high_certainty
        return math.log(max(pv * hv, eps) / max(pd * hd, eps))

    return llr


def apply_detections(team_map: TeamMap, robot: int, r: int, c: int, detections,
                     llr: EvidenceModel) -> None:
    """Writes the victim evidence of one sweep by ``robot`` at (r, c) into ``team_map``.

    Each report adds its evidence at the reported cell. Open candidates next to the robot
    (across an edge with no wall: certainly in view) that were not reported get negative
    evidence; farther candidates may be hidden behind something the map does not know, so
    silence about them is no evidence."""
    grid = team_map.view(robot)
    reported = set()
    for det in detections:
        d = math.hypot(det.row - r, det.col - c)
        team_map.record_victim_evidence(robot, det.row, det.col, llr(d, True, det.high_certainty))
        reported.add((det.row, det.col))
    for (cr, cc) in open_candidates(grid):
        if (cr, cc) in reported or abs(cr - r) + abs(cc - c) != 1:
            continue
        if in_sight(grid, r, c, cr, cc):
            team_map.record_victim_evidence(robot, cr, cc,
                                            llr(math.hypot(cr - r, cc - c), False, False))


def sweeps_seen_by(records: Sequence[RobotRecord], robot: int, share_map: bool) -> dict:
    """Sweeps per cell in ``robot``'s map: its own sweeps' end times, or with a shared map
    every robot's ((robot, end time) pairs when the team has several)."""
    if not share_map:
        return records[robot].swept
    if len(records) == 1:
        return records[0].swept
    out: dict[tuple[int, int], set] = {}
    for k, rec in enumerate(records):
        for cell, times in rec.swept.items():
            out.setdefault(cell, set()).update((k, t) for t in times)
    return out


def readings(grid: OccupancyGrid, swept: dict, cell) -> int:
    """Sweeps that read ``cell``: those at its 4-neighbours across edges with no known
    wall (a sweep on a later visit counts again: the robot's pose is a new one)."""
    r, c = cell
    return sum(len(swept.get((r + dr, c + dc), ())) for h, (dr, dc) in
               enumerate(HEADING_STEPS) if not grid.wall_at(r, c, h))


def scan_informative(grid: OccupancyGrid, r: int, c: int, swept: dict,
                     sensor_range: float) -> bool:
    """Whether a SCAN at (r, c) can add anything to the map ``grid`` (``swept``: the sweeps
    per cell, :func:`sweeps_seen_by`).

    It can when a 4-neighbour of unknown class lies behind no known wall (the terrain
    categorizer would read it), when no sweep has looked at an edge of the cell from either
    side (a wall there is not in the map yet), when a neighbour is mapped as an obstacle
    (non-climbable or drop) by one sweep only (a second, independent view of it: one misread
    can close the map; docs/decisions/second-sweep-of-obstacles.md), or when an open victim
    candidate is in sensor range and sight (the victim sensor would add evidence). Otherwise
    everything the sweep reads is already in the map."""
    here_swept = (r, c) in swept
    for h, (dr, dc) in enumerate(HEADING_STEPS):
        if grid.wall_at(r, c, h):
            continue
        n = (r + dr, c + dc)
        k = grid.class_at(*n)
        if k == UNKNOWN:
            return True
        if not here_swept and n not in swept:
            return True  # nobody swept either side of this edge: a wall may stand there
        if k in _OBSTACLE_READINGS and not grid.is_visited(*n) and \
                readings(grid, swept, n) < 2:
            return True  # an obstacle read by one sweep only
    return any(max(abs(cr - r), abs(cc - c)) <= sensor_range and in_sight(grid, r, c, cr, cc)
               for cr, cc in open_candidates(grid))
