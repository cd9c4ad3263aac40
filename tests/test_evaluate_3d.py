"""scripts/evaluate_3d.py: one tiny 3D batch writes every output with the right columns, and
the arithmetic of its summary (means and standard errors, paired differences, the transfer gap,
the explored-fraction diagnosis) on hand-made rows."""

import csv
import json
import math

import pytest

from diagrams import scene_stats as S
from diagrams.scene_eval import (COLLISION_METRICS, EXTRA_COLUMNS, ID_COLUMNS, LIST_COLUMNS,
                                 METRICS, collision_kind, map_errors, mission_id, thin,
                                 unexplored_cells)
from maxq.domains.usar.team_map import OccupancyGrid
from scripts import evaluate_3d
from worlds.spec import EAST, Terrain, make_world_spec


def row(method, world, seed, *, mode="autonomous", robots=1, **metrics):
    """A hand-made mission row: every metric None unless given as <metric>_3d / _cell."""
    r = {"mission_id": mission_id(world, method, mode, robots, seed), "world": world,
         "scene": None, "method": method, "mode": mode, "robots": robots, "seed": seed}
    for m in METRICS:
        for d in ("3d", "cell"):
            r[f"{m}_{d}"] = metrics.get(f"{m}_{d}")
    return r


def test_mean_se():
    s = S.mean_se([1.0, 2.0, None, 3.0, float("nan")])
    assert s["mean"] == 2.0 and s["n"] == 3
    assert s["standard_error"] == pytest.approx(1.0 / math.sqrt(3))
    assert S.mean_se([None]) == {"mean": None, "standard_error": None, "n": 0}
    assert S.mean_se([4]) == {"mean": 4.0, "standard_error": None, "n": 1}


def test_paired_differences_match_missions_by_world_and_seed():
    rows = [row("maxq", "scene:0", 0, time_to_90_s_3d=500.0, time_to_90_s_cell=400.0),
            row("maxq", "scene:1", 1, time_to_90_s_3d=700.0, time_to_90_s_cell=450.0),
            row("maxq", "scene:2", 2, time_to_90_s_3d=None, time_to_90_s_cell=410.0),
            # frontier listed in another order: pairs go by (world, seed), not position
            row("frontier", "scene:1", 1, time_to_90_s_3d=600.0, time_to_90_s_cell=470.0),
            row("frontier", "scene:0", 0, time_to_90_s_3d=540.0, time_to_90_s_cell=420.0),
            row("frontier", "scene:2", 2, time_to_90_s_3d=800.0, time_to_90_s_cell=400.0)]
    p = S.paired(rows, ["time_to_90_s"])
    assert list(p) == ["autonomous/1"]
    d3 = p["autonomous/1"]["3d"]["time_to_90_s"]  # 500-540, 700-600; scene 2 dropped (None)
    assert d3["n"] == 2 and d3["mean"] == pytest.approx(30.0)
    assert d3["standard_error"] == pytest.approx(math.sqrt(((-40 - 30) ** 2 + (100 - 30) ** 2)
                                                           / 1 / 2))
    dc = p["autonomous/1"]["cell"]["time_to_90_s"]  # -20, -20, +10
    assert dc["n"] == 3 and dc["mean"] == pytest.approx(-10.0)


def test_transfer_gap_and_explored_misses():
    rows = [row("maxq", "scene:0", 0, explored_fraction_3d=0.90, explored_fraction_cell=1.0,
                collisions_3d=5, collisions_cell=1),
            row("maxq", "scene:1", 1, explored_fraction_3d=0.99, explored_fraction_cell=1.0,
                collisions_3d=3, collisions_cell=0)]
    rows[0]["unexplored_3d"] = [[0, 1, "open"], [2, 2, "small_rubble"], [3, 3, "open"]]
    rows[0]["unexplored_cell"] = [[3, 3, "open"]]
    rows[0]["finished_3d"] = True
    rows[0]["end_state_3d"] = [{"robot": 1, "cell": [0, 0], "frontier_left": 3, "reachable_left": 0,
                                "bump_walls_on_open_edges": [[2, 3, 2]]}]
    rows[0]["map_errors_3d"] = {"misread": [[1, 1, "open", "non_climbable"]],
                                "phantom_walls": [[1, 1, 0], [2, 2, 1]]}
    g = S.transfer(rows, ["explored_fraction", "collisions", "time_to_90_s"])["maxq/autonomous/1"]
    assert g["explored_fraction"]["mean"] == pytest.approx(-0.055)
    assert g["collisions"]["mean"] == pytest.approx(3.5) and g["collisions"]["n"] == 2
    assert g["time_to_90_s"]["n"] == 0
    misses = S.explored_misses(rows)
    assert [m["mission_id"] for m in misses] == [rows[0]["mission_id"]]
    assert misses[0]["unexplored_only_3d"] == {"open": 1, "small_rubble": 1}
    assert misses[0]["gap"] == pytest.approx(-0.10) and misses[0]["finished_3d"] is True
    assert misses[0]["misread_3d"] == {"open as non_climbable": 1}
    assert misses[0]["phantom_walls_3d"] == 2
    assert misses[0]["sealed_robots_3d"] == 1 and misses[0]["bump_walls_on_open_edges_3d"] == 1
    assert misses[0]["frontier_left_3d"] == 3 and misses[0]["reachable_left_3d"] == 0
    s = S.summarize(rows, ["collisions"])["maxq/autonomous/1"]
    assert s["missions"] == 2 and s["3d"]["collisions"]["mean"] == 4.0


def test_collision_kinds_and_thinning():
    robots = ["robot1", "robot2"]
    assert [collision_kind(x, robots) for x in ("walls", "robot2", "victim_r1_c4",
                                                 "decoy_r0_c0", "desk_r2_c3", "chair_r1_c1",
                                                 "large_rubble_r2_c3", "thing")] == [
        "walls", "robot", "victim", "decoy", "furniture", "furniture", "large_rubble", "other"]
    pts = thin([(t, t / 1000) for t in range(1000)], 50)
    assert len(pts) == 50 and pts[0] == [0, 0] and pts[-1] == [999, 0.999]


def test_a_tiny_batch_writes_every_output(tmp_path, monkeypatch):
    monkeypatch.setenv("USAR_CACHE_DIR", str(tmp_path / "cache"))
    out, report = tmp_path / "eval", tmp_path / "report.md"
    argv = ["--scenes", "4", "--methods", "maxq", "frontier", "--mode", "autonomous",
            "--max-sim-time", "3", "--jobs", "1", "--quiet", "--out", str(out),
            "--report", str(report)]
    assert evaluate_3d.main(argv) == 0
    rows = json.loads((out / "missions.json").read_text())
    assert [(r["method"], r["world"], r["seed"]) for r in rows] == [
        ("maxq", "scene:4", 4), ("frontier", "scene:4", 4)]
    expected = [*ID_COLUMNS, *(f"{m}_{d}" for m in METRICS for d in ("3d", "cell")),
                *EXTRA_COLUMNS]
    assert list(rows[0]) == expected + list(LIST_COLUMNS)
    with open(out / "missions.csv") as f:
        assert next(csv.reader(f)) == expected
    r = rows[0]
    assert r["sim_time_s_3d"] == pytest.approx(3.0, abs=0.6) and r["finished_3d"] is False
    assert r["explored_fraction_3d"] < r["explored_fraction_cell"]  # 3 s against a full mission
    assert r["collisions_3d"] == sum(r[f"{k}_3d"] for k in COLLISION_METRICS)
    assert (out / "missions" / r["mission_id"] / "metrics.json").is_file()
    assert [e["robot"] for e in r["end_state_3d"]] == [1]
    assert [e["robot"] for e in r["end_state_cell"]] == [1]
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) >= {"summary", "paired", "transfer", "explored_misses", "outcomes"}
    assert list(summary["paired"]) == ["autonomous/1"]
    gap = summary["transfer"]["maxq/autonomous/1"]["explored_fraction"]["mean"]
    assert gap == pytest.approx(r["explored_fraction_3d"] - r["explored_fraction_cell"])
    for name in ("coverage_autonomous_1.png", "scatter_3d_cell.png"):
        assert (out / name).stat().st_size > 0
    text = report.read_text()
    for heading in ("## 3D", "## Cell level", "## Paired", "## Transfer gap", "## MAXQ",
                    "## 3D collisions"):
        assert heading in text
    assert "wall time" not in text and "wall_time" not in text  # no wall times in a report
    # --summarize-only rebuilds the same summary from missions.json.
    assert evaluate_3d.main(argv + ["--summarize-only"]) == 0
    assert json.loads((out / "summary.json").read_text()) == summary


def test_map_errors_and_unexplored_cells_against_the_plan():
    spec = make_world_spec(["#######",
                            "#1 . .#",
                            "#     #",
                            "#. r .#",
                            "#######"], name="tiny")
    grid = OccupancyGrid.around(0, 0)
    for r, c in spec.cells():
        if (r, c) != (1, 2):
            grid.set_class(r, c, int(spec.terrain(r, c)))
    grid.set_class(0, 1, int(Terrain.NON_CLIMBABLE))  # an open cell read as an obstacle
    grid.set_wall(0, 0, EAST)  # a wall on an open edge
    grid.set_wall(0, 2, EAST)  # the boundary wall: not an error
    assert unexplored_cells(grid, spec) == [[1, 2, "open"]]
    errors = map_errors(grid, spec)
    assert errors["misread"] == [[0, 1, "open", "non_climbable"]]
    assert errors["phantom_walls"] == [[0, 0, EAST]]
