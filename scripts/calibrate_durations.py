"""Measures the simulated duration of each primitive kind on the 3D P3AT (for the cell-level
domain's ``maxq.domains.usar.domain.Durations``).

Drives robot 1 of World 3 (its senses on, as in a mission) through: a half turn to the west wall
and a FORWARD into it (a blocked move), a half turn back, then the physics benchmark's route
(``scripts/benchmarks/physics.py``: flat moves, quarter turns, SCANs, and two moves onto the small
rubble at (4, 1) and (7, 1)), then a BACKWARD on flat floor. Every primitive is classified by
what happened on the ground-truth cells (moved onto flat floor / onto climbable rubble / stayed
put) and its duration (``PrimitiveResult.duration``, simulated seconds) goes into that kind.
Writes ``durations.json`` (per kind: n, mean, min, max, the samples) and prints the table.

    python scripts/calibrate_durations.py --out out/durations
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from diagrams.driver import PrimitiveDriver  # noqa: E402
from diagrams.rescue import MakeRescueDiagram, MakeSimulator  # noqa: E402
from diagrams.scenario import load_scenario  # noqa: E402
from scripts.benchmarks.physics import WORLD3_ROUTE  # noqa: E402
from systems.primitives import ROTATION_YAW, Primitive, Status  # noqa: E402
from worlds.spec import Terrain  # noqa: E402

FORMAT_VERSION = 1
ROUTE = ([Primitive.ROTATE_BACK, Primitive.FORWARD, Primitive.ROTATE_FRONT] + list(WORLD3_ROUTE)
         + [Primitive.BACKWARD])


def _quarter_turns(yaw_from: float, yaw_to: float) -> int:
    d = (yaw_to - yaw_from + math.pi) % (2 * math.pi) - math.pi
    return int(round(abs(d) / (math.pi / 2)))


def measure(world: str = "world3", senses: bool = True) -> dict:
    scenario = load_scenario(scenario_text=f"{{world: {world}, senses: {str(senses).lower()}}}")
    rescue = MakeRescueDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    driver = PrimitiveDriver(simulator, rescue, "robot1")
    spec = rescue.spec
    yaw = 0.0
    kinds: dict[str, list[float]] = {}
    log = []
    pose = driver._truth.Eval(simulator.get_context())
    cell = spec.cell_at(pose[0], pose[1])
    wall0 = time.perf_counter()
    for p in ROUTE:
        res = driver.run(p, timeout=90.0)
        new_cell = spec.cell_at(res.ground_truth_pose[0], res.ground_truth_pose[1])
        if p in ROTATION_YAW:
            turns = _quarter_turns(yaw, ROTATION_YAW[p])
            kind = {0: "rotate_0", 1: "rotate_90", 2: "rotate_180"}[turns]
            yaw = ROTATION_YAW[p]
        elif p == Primitive.SCAN:
            kind = "scan"
        elif new_cell == cell:
            kind = "blocked"
        else:
            t = spec.terrain(*new_cell)
            kind = ("climb" if t == Terrain.CLIMBABLE else "move") + (
                "_backward" if p == Primitive.BACKWARD else "")
        kinds.setdefault(kind, []).append(round(res.duration, 3))
        log.append({"primitive": p.name, "kind": kind, "status": Status(res.status).name,
                    "from": list(cell), "to": list(new_cell), "duration_s": round(res.duration, 3)})
        cell = new_cell
    summary = {k: {"n": len(v), "mean_s": round(sum(v) / len(v), 3), "min_s": min(v),
                   "max_s": max(v), "samples_s": v} for k, v in sorted(kinds.items())}
    return {"format_version": FORMAT_VERSION, "world": world, "senses": senses,
            "sim_time_s": round(simulator.get_context().get_time(), 3),
            "wall_time_s": round(time.perf_counter() - wall0, 3), "kinds": summary,
            "primitives": log}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=pathlib.Path, required=True)
    ap.add_argument("--world", default="world3")
    ap.add_argument("--no-senses", action="store_true", help="drive without the sensors")
    args = ap.parse_args(argv)
    result = measure(args.world, senses=not args.no_senses)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "durations.json"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(result, indent=2) + "\n")
    os.replace(tmp, path)
    for k, v in result["kinds"].items():
        print(f"{k:16s} n={v['n']:3d} mean {v['mean_s']:7.3f} s  min {v['min_s']:7.3f}  "
              f"max {v['max_s']:7.3f}")
    print(f"sim {result['sim_time_s']} s, wall {result['wall_time_s']} s -> {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
