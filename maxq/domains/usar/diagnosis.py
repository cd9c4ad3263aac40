"""Diagnosis of the cell-level USAR evaluation: why victims are missed, and where the time goes.

Usage (``scripts/usar_misses.py``):
    python scripts/usar_misses.py --policy policies/usar_maxq.npz --maps 100 \
        --seed 0 --mode semi-autonomous --out out/usar_misses

Runs the held-out missions of ``scripts/evaluate.py`` (same maps, same mission seeds) for
``maxq`` and ``frontier`` through a recording domain (every primitive's kind, outcome and
duration; who acted: the robot or the scripted operator) and writes ``misses.json``:

* per missed victim (not tagged within one cell at the mission's end) one cause, checked in
  this order: ``enclosed`` (not observable from the start in the ground truth),
  ``incapacitated`` (the robot fell, or is stuck at the end), ``truncated`` (the mission hit
  ``max_primitives``), ``dismissed`` (the map holds the candidate as dismissed),
  ``candidate_open`` (reported but neither tagged nor dismissed), ``seen_not_reported`` (its
  cell's class is known, no victim report), ``frontier_left`` (its cell or a cell on the way is
  still a frontier of the robot's map: the mission ended with it left, e.g. blacklisted when a
  sub-scene was given up), ``misread_closed``
  (the map's reachable region is closed by a cell the ground truth can drive through but the
  map holds as an obstacle or drop), ``other``;
* per method, means per mission of the time and count of each primitive kind up to the time
  of 90 % coverage and to the end, cells driven, revisits, sub-scene claims.
"""

from __future__ import annotations

import contextlib
import math
from collections import Counter, deque
from pathlib import Path

import numpy as np

from maxq.domains.usar import domain as D
from maxq.domains.usar import experiments as E
from maxq.domains.usar import operator as O
from maxq.domains.usar import team as Tm
from maxq.domains.usar.interface import HEADING_STEPS, Outcome, Primitive
from maxq.domains.usar.planning import distance_map
from maxq.domains.usar.team_map import TRAVERSABLE, UNKNOWN, VICTIM_DISMISSED, frontier_mask
from worlds.reachability import PASSABLE, observable_cells, reachable_cells


class RecordingDomain(D.UsarDomain):
    """A :class:`UsarDomain` that records (robot, kind, outcome, seconds, clock after) of every
    primitive and wait; ``actor`` and ``scan_kind`` are set by the patched callers."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.records: list[tuple] = []
        self.actor = "robot"
        self.scan_kind = "map"

    def execute(self, robot, primitive):
        t0 = self._clock[robot]
        h0 = self.heading[robot]
        out = super().execute(robot, primitive)
        p = int(primitive)
        if self.actor == "operator":
            kind = "operator"
        elif p <= 3:
            kind = {0: "rotate_idle", 1: "rotate_90", 2: "rotate_180", 3: "rotate_90"}[
                (p - h0) % 4]
        elif p == Primitive.SCAN:
            kind = "scan_" + self.scan_kind
        elif out == Outcome.BLOCKED:
            kind = "bump"
        else:
            kind = "move"
        self.records.append((robot, kind, int(out), self._clock[robot] - t0, self._clock[robot],
                             (self.row[robot], self.col[robot])))
        return out

    def spend(self, robot, duration_s):
        t0 = self._clock[robot]
        super().spend(robot, duration_s)
        kind = "operator" if self.actor == "operator" else "claim"
        self.records.append((robot, kind, -1, self._clock[robot] - t0, self._clock[robot],
                             (self.row[robot], self.col[robot])))

    def teleop_recover(self, robot, duration_s):
        t0 = self._clock[robot]
        ok = super().teleop_recover(robot, duration_s)
        self.records.append((robot, "operator", -1, self._clock[robot] - t0, self._clock[robot],
                             (self.row[robot], self.col[robot])))
        return ok


@contextlib.contextmanager
def recording():
    """Patches the task to build :class:`RecordingDomain` and tag operator / VI-scan work."""
    orig_domain, orig_take, orig_sense = Tm.UsarDomain, O.ScriptedOperator.take_control, \
        Tm.UsarTeam.sense

    def take_control(self, team, robot):
        iface = team.iface
        iface.actor = "operator"
        try:
            return orig_take(self, team, robot)
        finally:
            iface.actor = "robot"

    def sense(self, robot, terrain=True):
        prev = getattr(self.iface, "scan_kind", None)
        if prev is not None:
            self.iface.scan_kind = "map" if terrain else "vi"
        try:
            return orig_sense(self, robot, terrain)
        finally:
            if prev is not None:
                self.iface.scan_kind = "map"

    Tm.UsarDomain, O.ScriptedOperator.take_control, Tm.UsarTeam.sense = \
        RecordingDomain, take_control, sense
    try:
        yield
    finally:
        Tm.UsarDomain, O.ScriptedOperator.take_control, Tm.UsarTeam.sense = \
            orig_domain, orig_take, orig_sense


def _gt_path_cells(spec, start, goal_cells) -> list[tuple[int, int]]:
    """Ground-truth shortest drive (over PASSABLE cells) from start to a cell observing a goal."""
    grid = spec.terrain_grid()
    parent = {start: None}
    q = deque([start])
    while q:
        cell = q.popleft()
        r, c = cell
        if any((r + dr, c + dc) in goal_cells and not spec.wall_between(r, c, h)
               for h, (dr, dc) in enumerate(HEADING_STEPS)):
            out = []
            while cell is not None:
                out.append(cell)
                cell = parent[cell]
            return out[::-1]
        for h, (dr, dc) in enumerate(HEADING_STEPS):
            n = (r + dr, c + dc)
            if n in parent or spec.wall_between(r, c, h) or grid[n] not in PASSABLE:
                continue
            parent[n] = cell
            q.append(n)
    return []


def classify_miss(team: Tm.UsarTeam, victim, robot: int = 0) -> str:
    spec = team.spec
    iface = team.iface
    start = spec.starts[1]
    if victim not in observable_cells(spec, reachable_cells(spec, start)):
        return "enclosed"
    if getattr(iface, "fallen", [False])[robot] or iface.is_disabled(robot):
        return "incapacitated"
    if team.robots[robot].steps >= team.max_primitives:
        return "truncated"
    grid = team.map.view(robot)
    vr, vc = victim
    if grid.contains(vr, vc):
        state = int(grid.victim_state[grid.index(vr, vc)])
        llr = float(grid.victim_llr[grid.index(vr, vc)])
        if state == VICTIM_DISMISSED:
            return "dismissed"
        if llr != 0.0:
            return "candidate_open"
        if grid.class_at(vr, vc) != UNKNOWN:
            return "seen_not_reported"
    # Never observed: walk the ground-truth route to a cell observing the victim; the first
    # cell of it the robot's map does not hold as reachable-traversable tells why.
    r, c, h = iface.pose(robot)
    dm = distance_map(grid, (r, c), climb_cost=team.config.climb_cost)
    fmask = frontier_mask(grid)
    path = _gt_path_cells(spec, (r, c), {victim})
    for cell in path + [victim]:
        if math.isfinite(dm.distance(*cell)):
            continue
        k = grid.class_at(*cell)
        if k == UNKNOWN:
            if grid.contains(*cell) and fmask[grid.index(*cell)]:
                return "frontier_left"
            return "other"
        if k not in TRAVERSABLE:
            return "misread_closed"
        return "other"
    return "other"


def time_breakdown(team: Tm.UsarTeam, robot: int = 0) -> dict:
    """Per kind: count and seconds up to 90 % coverage and to the end; cells driven, revisits."""
    t90 = team.time_to_coverage(0.9)
    out: dict = {"t90": t90}
    for label, limit in (("to90", t90), ("all", math.inf)):
        n, secs = Counter(), Counter()
        visited = {team.spec.starts[1]}
        revisits = 0
        for rob, kind, outc, dt, t, cell in team.iface.records:
            if rob != robot or t > limit + 1e-9:
                continue
            n[kind] += 1
            secs[kind] += dt
            if kind in ("move", "operator") and outc in (int(Outcome.MOVED),
                                                          int(Outcome.CLIMBED),
                                                          int(Outcome.STUCK)):
                if cell in visited:
                    revisits += 1
                visited.add(cell)
        out[label] = {"count": dict(n), "seconds": dict(secs), "cells": len(visited),
                      "revisits": revisits}
    return out


def diagnose(policy: Path, maps: int = 100, seed: int = 0, mode: str = "semi-autonomous",
             methods=("maxq", "frontier")) -> dict:
    scenes = E.held_out_scenes(maps, seed)
    learner, meta = E.load_policy(policy, "maxq", mode)
    tables = learner.tables()
    config = E.policy_config(meta)
    result = {"maps": maps, "seed": seed, "mode": mode, "config": config, "methods": {}}
    with recording():
        for m in methods:
            causes: Counter = Counter()
            per_mission = []
            for k, spec in enumerate(scenes):
                team = E.mission_team(m, spec, seed=seed * 7919 + k, control_mode=mode,
                                      learner=learner if m.startswith("maxq") else None,
                                      trained_tables=tables if m.startswith("maxq") else None,
                                      config=config)
                missed = [v for v in spec.victims
                          if not any(max(abs(v[0] - r), abs(v[1] - c)) <= 1
                                     for _, r, c in team.iface.tags)]
                why = [classify_miss(team, v) for v in missed]
                causes.update(why)
                tb = time_breakdown(team)
                per_mission.append({"map": k, "missed": why, "explored":
                                    team.explored_fraction(), "sim_time_s":
                                    max(team.iface.clock(j) for j in range(team.num_robots)),
                                    "claims": int(sum(1 for x in team.iface.records
                                                      if x[1] == "claim")), **tb})
            reach = [p for p in per_mission if math.isfinite(p["t90"])]
            agg = {}
            for label in ("to90", "all"):
                pool = reach if label == "to90" else per_mission
                kinds = sorted({kk for p in pool for kk in p[label]["seconds"]})
                agg[label] = {
                    "missions": len(pool),
                    "seconds": {kk: float(np.mean([p[label]["seconds"].get(kk, 0.0)
                                                   for p in pool])) for kk in kinds},
                    "count": {kk: float(np.mean([p[label]["count"].get(kk, 0) for p in pool]))
                              for kk in kinds},
                    "cells": float(np.mean([p[label]["cells"] for p in pool])),
                    "revisits": float(np.mean([p[label]["revisits"] for p in pool])),
                }
            result["methods"][m] = {
                "missed_victims": sum(causes.values()),
                "victims_total": sum(len(s.victims) for s in scenes),
                "causes": dict(causes),
                "mean_t90_reaching": float(np.mean([p["t90"] for p in reach])) if reach else None,
                "breakdown": agg, "missions": per_mission}
    return result
