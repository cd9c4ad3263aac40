"""One mission of ``scripts/evaluate_3d.py``: a method on a world in 3D and, beside it, the
cell-level task on the same spec with the same seed; returns one metrics row.

:func:`run_pair` is a module-level function of picklable arguments (strings, numbers, None), so
:func:`diagrams.mission_batch.run_jobs` can run it in a process pool or as a remote task. It

1. runs the 3D mission (:func:`diagrams.mission_runner.run_mission`) of ``method`` on ``world``
   (``world1``..``world4``, a spec file, or a held-out scene ``scene:<seed>``,
   :mod:`worlds.scenes`) in the named scenario of the control mode (:data:`SCENARIOS`: Table 7's
   one-robot settings, the scripted operator when semi-autonomous) with ``robots`` robots, the
   random seed ``seed`` and the time limit ``max_sim_time``; with ``out`` it writes the mission's
   ``metrics.json``, ``timeseries.csv`` and ``explored.png`` into ``out/<mission_id>/``;
2. runs the cell-level mission (:func:`maxq.domains.usar.experiments.mission_team`) of the same
   method on the same spec with the same seed, from the same policy file;
3. returns a row (:func:`pair_row`): the mission's identity (:data:`ID_COLUMNS`), every metric of
   :data:`METRICS` for each domain (``<metric>_3d``, ``<metric>_cell``), the 3D extras
   (:data:`EXTRA_COLUMNS`: collisions by what was hit, whether it finished, wall time) and, for
   the JSON only (:data:`LIST_COLUMNS`), both coverage curves, the cells each left unexplored,
   what each final map got wrong (:func:`map_errors`), where each robot ended and whether its
   map had sealed it in (:func:`end_state`) and the 3D primitives' outcomes (the transfer
   diagnosis).

A metric a mission never reached (time to 90 %) is None. Reads the policy files and the world
spec; writes only under ``out``.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from pathlib import Path

from diagrams.mission_runner import MissionOptions, mission_scenario, run_mission
from diagrams.rescue import resolve_world
from diagrams.scenario import load_scenario
from maxq.domains.usar import experiments as E
from maxq.domains.usar.baselines import GreedyFrontier
from maxq.domains.usar.features import reachable_targets
from maxq.domains.usar.team_map import UNKNOWN, frontier_mask
from worlds.scenes import scene_seed
from worlds.sdf import parse_object_name
from worlds.spec import EAST, NORTH, Terrain, load_world_spec

METHODS = ("maxq", "frontier", "flat-q")
# The named scenario (diagrams/scenarios.yaml) of each control mode: Table 7's settings.
SCENARIOS = {"autonomous": "Table7_1auto", "semi-autonomous": "Table7_1semi"}
ID_COLUMNS = ("mission_id", "world", "scene", "method", "mode", "robots", "seed")
# Per-domain metrics: each a column <metric>_3d and <metric>_cell.
METRICS = ("explored_fraction", "victims_identified", "victims_found", "victims_total",
           "false_tags", "collisions", "incapacitations", "human_requests", "time_to_90_s",
           "time_to_thesis_coverage_s", "sim_time_s")
# What a 3D collision hit (the monitor's label of the other body): see collision_kind.
COLLISION_KINDS = ("walls", "robot", "victim", "decoy", "furniture", "large_rubble", "other")
COLLISION_METRICS = tuple(f"collisions_{k}" for k in COLLISION_KINDS)  # 3D only
EXTRA_COLUMNS = tuple(f"{k}_3d" for k in COLLISION_METRICS) + (
    "finished_3d", "stuck_at_end_3d", "wall_time_s_3d", "wall_time_s_cell")
LIST_COLUMNS = ("coverage_3d", "coverage_cell", "unexplored_3d", "unexplored_cell",
                "map_errors_3d", "map_errors_cell", "end_state_3d", "end_state_cell",
                "outcomes_3d")
COVERAGE_POINTS = 120  # samples kept of each coverage curve
# Thesis Table 7: teleoperated time (s) and explored fraction per world (each fraction one of
# diagrams.mission_runner.COVERAGE_MARKS, whose times every 3D mission reports).
THESIS_TELEOP = {"world1": (432.0, 1.0), "world2": (526.0, 1.0), "world3": (920.0, 0.938),
                 "world4": (1226.0, 0.925)}


def mission_id(world: str, method: str, mode: str, robots: int, seed: int) -> str:
    """The folder name of one mission's files (``scene_17_maxq_autonomous_1r_s17``)."""
    short = str(world).replace(":", "_").replace("/", "_").removesuffix(".yaml")
    return f"{short}_{method}_{mode}_{int(robots)}r_s{int(seed)}"


def collision_kind(label: str, robots) -> str:
    """The :data:`COLLISION_KINDS` entry of a collision's other body (``walls``, a robot's name,
    ``victim_r1_c4``, ``desk_r2_c3``, ...)."""
    if label == "walls":
        return "walls"
    if label in robots:
        return "robot"
    parsed = parse_object_name(label)
    kind = parsed[0] if parsed is not None else ""
    if kind in ("chair", "desk"):
        return "furniture"
    return kind if kind in ("victim", "decoy", "large_rubble") else "other"


def unexplored_cells(grid, spec) -> list[list]:
    """[row, col, kind] of every real cell of ``spec`` whose class ``grid`` (an
    :class:`~maxq.domains.usar.team_map.OccupancyGrid`) does not know."""
    return [[r, c, spec.kind(r, c)] for r, c in spec.cells() if grid.class_at(r, c) == UNKNOWN]


def map_errors(grid, spec) -> dict:
    """What ``grid`` (the final team map) got wrong against the plan of ``spec``: ``misread``
    ([row, col, true kind, map class name] of every known cell whose class differs from the
    ground truth; a victim cell still unresolved counts) and ``phantom_walls`` ([row, col,
    heading] of every wall in the map on an open edge of the plan, each edge once)."""
    misread = [[r, c, spec.kind(r, c), Terrain(grid.class_at(r, c)).name.lower()]
               for r, c in spec.cells()
               if grid.class_at(r, c) != UNKNOWN and grid.class_at(r, c) != spec.terrain(r, c)]
    phantom = [[r, c, h] for r, c in spec.cells() for h in (EAST, NORTH)
               if grid.wall_at(r, c, h) and not spec.wall_between(r, c, h)]
    return {"misread": misread, "phantom_walls": phantom}


def end_state(team, spec) -> list[dict]:
    """Per robot of a finished mission's :class:`~maxq.domains.usar.team.UsarTeam` (the 3D
    executive's or the cell-level one): its cell, the frontier cells left in its map view, how
    many targets it could still reach (none with frontier left: its map sealed it in), and the
    team's bump edges (walls learned from blocked moves) that lie on open edges of the plan."""
    bumps = sorted([r, c, h] for r, c, h in team.bumps.walls if not spec.wall_between(r, c, h))
    out = []
    for k in range(team.num_robots):
        view = team.plan_view(k)
        out.append({"robot": k + 1, "cell": [view.row, view.col],
                    "frontier_left": int(frontier_mask(view.grid).sum()),
                    "reachable_left": len(reachable_targets(view.grid, view.dm)),
                    "bump_walls_on_open_edges": bumps})
    return out


def thin(points, n: int = COVERAGE_POINTS) -> list[list[float]]:
    """At most ``n`` of ``points`` ((time, fraction) pairs), evenly spaced, the last kept."""
    points = [[round(float(t), 2), round(float(f), 4)] for t, f in points]
    if len(points) <= n:
        return points
    step = (len(points) - 1) / (n - 1)
    return [points[round(i * step)] for i in range(n)]


def _finite(x):
    return None if x is None or not math.isfinite(x) else float(x)


def thesis_coverage(world: str) -> tuple[float, float] | None:
    """(teleoperated time in s, explored fraction) of the thesis's Table 7 for world1..world4."""
    return THESIS_TELEOP.get(str(world))


def run_3d(method: str, mode: str, robots: int, world: str, seed: int, max_sim_time: float,
           policy: str | None, out: str | None) -> dict:
    """The 3D mission's part of the row (``<metric>_3d`` columns and the 3D lists)."""
    scenario = mission_scenario(load_scenario(scenario_name=SCENARIOS[mode]), world=world,
                                robots=robots, seed=seed, max_sim_time=max_sim_time)
    folder = None if out is None else Path(out) / mission_id(world, method, mode, robots, seed)
    result = run_mission(MissionOptions(scenario=scenario, policy=None if policy is None
                                        else Path(policy), out=folder, progress=False,
                                        method=method))
    m, mission = result.metrics, result.mission
    context = result.simulator.get_context()
    grid = mission.monitor.GetInputPort("team_map").Eval(mission.monitor_context(context))
    series = mission.monitor.series(mission.monitor_context(context))
    kinds = Counter(collision_kind(other, m["robots"]) for _, _, other in m["collision_log"])
    outcomes = Counter()
    for numbers in m["executive"].values():
        outcomes.update(numbers["outcomes"])
    cover = thesis_coverage(world)
    row = {"explored_fraction_3d": m["explored_fraction"],
           "victims_identified_3d": m["victims_found"] / max(1, m["victims_total"]),
           **{f"{k}_3d": m[k] for k in ("victims_found", "victims_total", "false_tags",
                                        "collisions", "incapacitations", "human_requests",
                                        "sim_time_s")},
           "time_to_90_s_3d": m["time_to_coverage_s"]["0.9"],
           "time_to_thesis_coverage_s_3d":
               None if cover is None else m["time_to_coverage_s"][f"{cover[1]:g}"],
           **{f"collisions_{k}_3d": kinds.get(k, 0) for k in COLLISION_KINDS},
           "finished_3d": bool(m["finished"]), "stuck_at_end_3d": m["stuck_at_end"],
           "wall_time_s_3d": m["wall_time_s"],
           "coverage_3d": thin(zip(series["time_s"], series["explored_fraction"])),
           "unexplored_3d": unexplored_cells(grid.merged, mission.spec),
           "map_errors_3d": map_errors(grid.merged, mission.spec),
           "end_state_3d": end_state(mission.executive.get_state(
               mission.executive.GetMyContextFromRoot(context)).team, mission.spec),
           "outcomes_3d": dict(sorted(outcomes.items()))}
    return row


def run_cell(method: str, mode: str, robots: int, world: str, seed: int,
             policy: str | None) -> dict:
    """The cell-level mission's part of the row (``<metric>_cell`` columns and lists)."""
    spec = load_world_spec(resolve_world(world))
    learner = tables = None
    if method in ("maxq", "flat-q"):
        learner, _ = E.load_policy(Path(policy), method, mode)
        tables = learner.tables() if method == "maxq" else None
    start = time.perf_counter()
    team = E.mission_team(method, spec, robots=robots, seed=seed, control_mode=mode,
                          learner=learner, trained_tables=tables, frontier=GreedyFrontier())
    m = team.metrics(wall_time_s=time.perf_counter() - start)
    cover = thesis_coverage(world)
    return {"explored_fraction_cell": m["explored_fraction"],
            "victims_identified_cell": m["victims_found"] / max(1, m["victims_total"]),
            **{f"{k}_cell": m[k] for k in ("victims_found", "victims_total", "false_tags",
                                           "collisions", "incapacitations", "human_requests",
                                           "sim_time_s")},
            "time_to_90_s_cell": _finite(m["time_to_90_s"]),
            "time_to_thesis_coverage_s_cell":
                None if cover is None else _finite(team.time_to_coverage(cover[1])),
            "wall_time_s_cell": m["wall_time_s"],
            "coverage_cell": thin((t, f) for _, t, f in team.log.coverage),
            "unexplored_cell": unexplored_cells(team.map.merged, spec),
            "map_errors_cell": map_errors(team.map.merged, spec),
            "end_state_cell": end_state(team, spec)}


def run_pair(method: str, mode: str, robots: int, world: str, seed: int, max_sim_time: float,
             policy: str | None, out: str | None = None) -> dict:
    """One row: ``method`` in control ``mode`` with ``robots`` robots on ``world`` with ``seed``,
    in 3D (at most ``max_sim_time`` simulated s) and at the cell level (see the module
    docstring). ``policy``: the method's policy file (MAXQ or flat Q; None for frontier)."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    if mode not in SCENARIOS:
        raise ValueError(f"unknown mode {mode!r}; expected one of {', '.join(SCENARIOS)}")
    head = {"mission_id": mission_id(world, method, mode, robots, seed), "world": str(world),
            "scene": scene_seed(world), "method": method, "mode": mode, "robots": int(robots),
            "seed": int(seed)}
    three_d = run_3d(method, mode, robots, world, seed, max_sim_time, policy, out)
    cell = run_cell(method, mode, robots, world, seed, policy)
    return pair_row(head, three_d, cell)


def pair_row(head: dict, three_d: dict, cell: dict) -> dict:
    """The row in column order: :data:`ID_COLUMNS`, the metrics of both domains, the extras,
    the lists."""
    both = {**three_d, **cell}
    order = [*ID_COLUMNS, *(f"{k}_{d}" for k in METRICS for d in ("3d", "cell")),
             *EXTRA_COLUMNS, *LIST_COLUMNS]
    return {k: head[k] if k in head else both.get(k) for k in order}


__all__ = ["COLLISION_KINDS", "COLLISION_METRICS", "EXTRA_COLUMNS", "ID_COLUMNS", "LIST_COLUMNS", "METHODS",
           "METRICS", "SCENARIOS", "THESIS_TELEOP", "collision_kind", "end_state", "map_errors",
           "mission_id",
           "pair_row",
           "run_cell", "run_3d", "run_pair", "thesis_coverage", "unexplored_cells"]
