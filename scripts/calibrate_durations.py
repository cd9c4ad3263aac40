"""Measures the simulated duration of each primitive kind on the 3D P3AT (for the cell-level
domain's ``maxq.domains.usar.domain.Durations``).

Drives robot 1 of World 3 (its senses on, as in a mission) through: a half turn to the west wall
and a FORWARD into it (a blocked move), a half turn back, then the physics benchmark's route
(``scripts/benchmarks/physics.py``: flat moves, quarter turns, SCANs, and two moves onto the small
rubble at (4, 1) and (7, 1)), then a BACKWARD on flat floor. Every primitive is classified by
what happened on the ground-truth cells (moved onto flat floor / onto climbable rubble / stayed
put) and its duration (``PrimitiveResult.duration``, simulated seconds) goes into that kind.
Then each of the world's robot starts in turn faces each heading and drives FORWARD until a
move is blocked (``BUMP_HEADINGS``), so that the blocked kind has more than one sample.
Writes ``durations.json`` (per kind: n, mean, min, max, the samples) and prints the table.

    python scripts/calibrate_durations.py --out out/durations
"""

from __future__ import annotations

import json
import math
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from diagrams.cli import REQUIRED, common, make_parser, user_errors  # noqa: E402
from diagrams.preflight import check_outputs  # noqa: E402
from diagrams.driver import PrimitiveDriver  # noqa: E402
from diagrams.rescue import MakeRescueDiagram, MakeSimulator  # noqa: E402
from diagrams.scenario import load_scenario  # noqa: E402
from fileio import write_text  # noqa: E402
from scripts.benchmarks.physics import WORLD3_ROUTE  # noqa: E402
from systems.primitives import ROTATION_YAW, Primitive, Status  # noqa: E402
from worlds.spec import Terrain  # noqa: E402

FORMAT_VERSION = 2
ROUTE = ([Primitive.ROTATE_BACK, Primitive.FORWARD, Primitive.ROTATE_FRONT] + list(WORLD3_ROUTE)
         + [Primitive.BACKWARD])


def _quarter_turns(yaw_from: float, yaw_to: float) -> int:
    d = (yaw_to - yaw_from + math.pi) % (2 * math.pi) - math.pi
    return int(round(abs(d) / (math.pi / 2)))


# After the route, every robot start of the world in turn (each in a fresh diagram) faces each
# heading and drives FORWARD until a move is blocked: more blocked moves than the route's one,
# whose duration depends on how the robot meets that wall (World 3, robot 1's west wall: 3.40 s
# at the 5 ms plant step, 3.98 s at 10 ms; the others 3.18-3.22 s at both).
BUMP_HEADINGS = (Primitive.ROTATE_FRONT, Primitive.ROTATE_LEFT, Primitive.ROTATE_BACK,
                 Primitive.ROTATE_RIGHT)
BUMP_MAX_MOVES = 6


class _Recorder:
    """One robot of ``world`` in a diagram of its own: runs primitives, classifies each by what
    happened on the ground-truth cells and records its duration under that kind."""

    def __init__(self, world: str, senses: bool, number: int):
        scenario = load_scenario(scenario_text=f"{{world: {world}, senses: {str(senses).lower()}, "
                                               f"robots: [{{number: {number}}}]}}")
        rescue = MakeRescueDiagram(scenario=scenario)
        self.simulator = MakeSimulator(rescue=rescue, scenario=scenario)
        self.spec = rescue.spec
        self.driver = PrimitiveDriver(self.simulator, rescue, f"robot{number}")
        self.kinds: dict[str, list[float]] = {}
        self.log: list[dict] = []
        pose = self.driver.ground_truth_pose()
        self.cell = self.spec.cell_at(pose[0], pose[1])
        self.yaw = float(pose[5])

    @property
    def sim_time(self) -> float:
        return self.simulator.get_context().get_time()

    def run(self, p: Primitive):
        res = self.driver.run(p, timeout=90.0)
        spec, cell = self.spec, self.cell
        new_cell = spec.cell_at(res.ground_truth_pose[0], res.ground_truth_pose[1])
        if p in ROTATION_YAW:
            turns = _quarter_turns(self.yaw, ROTATION_YAW[p])
            kind = {0: "rotate_0", 1: "rotate_90", 2: "rotate_180"}[turns]
            self.yaw = ROTATION_YAW[p]
        elif p == Primitive.SCAN:
            kind = "scan"
        elif new_cell == cell:
            kind = "blocked"
        else:
            t = spec.terrain(*new_cell)
            kind = ("climb" if t == Terrain.CLIMBABLE else "move") + (
                "_backward" if p == Primitive.BACKWARD else "")
        self.kinds.setdefault(kind, []).append(round(res.duration, 3))
        self.log.append({"robot": self.driver.robot, "primitive": p.name, "kind": kind,
                         "status": Status(res.status).name, "from": list(cell),
                         "to": list(new_cell), "duration_s": round(res.duration, 3)})
        self.cell = new_cell
        return res

    def bump_walls(self) -> None:
        """Faces each of ``BUMP_HEADINGS`` and drives FORWARD until a move is blocked."""
        for heading in BUMP_HEADINGS:
            self.run(heading)
            for _ in range(BUMP_MAX_MOVES):
                if self.run(Primitive.FORWARD).status == Status.STUCK:
                    break


def measure(world: str = "world3", senses: bool = True) -> dict:
    wall0 = time.perf_counter()
    first = _Recorder(world, senses, 1)
    for p in ROUTE:
        first.run(p)
    first.bump_walls()
    recorders = [first]
    for number in sorted(first.spec.starts):
        if number != 1:
            recorders.append(_Recorder(world, senses, number))
            recorders[-1].bump_walls()
    kinds: dict[str, list[float]] = {}
    for recorder in recorders:
        for k, v in recorder.kinds.items():
            kinds.setdefault(k, []).extend(v)
    summary = {k: {"n": len(v), "mean_s": round(sum(v) / len(v), 3), "min_s": min(v),
                   "max_s": max(v), "samples_s": v} for k, v in sorted(kinds.items())}
    return {"format_version": FORMAT_VERSION, "world": world, "senses": senses,
            "sim_time_s": round(sum(r.sim_time for r in recorders), 3),
            "wall_time_s": round(time.perf_counter() - wall0, 3), "kinds": summary,
            "primitives": [entry for r in recorders for entry in r.log]}


@user_errors
def main(argv=None) -> int:
    ap = make_parser(__doc__, parents=[common(out=REQUIRED, world="world3")])
    ap.add_argument("--no-senses", action="store_true", help="drive without the sensors")
    args = ap.parse_args(argv)
    check_outputs(args)
    result = measure(args.world, senses=not args.no_senses)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "durations.json"
    write_text(path, json.dumps(result, indent=2) + "\n")
    for k, v in result["kinds"].items():
        print(f"{k:16s} n={v['n']:3d} mean {v['mean_s']:7.3f} s  min {v['min_s']:7.3f}  "
              f"max {v['max_s']:7.3f}")
    print(f"sim {result['sim_time_s']} s, wall {result['wall_time_s']} s -> {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
