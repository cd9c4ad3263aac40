"""Per-class accuracy of the terrain categorizer (+ victim sensor) on a world with every class.

The test world holds every cell class of the world spec (open, climbable ``r``, non-climbable
``R c d x``, drop ``h``, downhill ``s``, victim ``v``). At every open cell the robot scans (posed
kinematically at the cell centre; the same RangeScanner / ScanAssembler / TerrainCategorizer code
as a mission) with an INS pose error drawn from the default INS noise model after ``--travel``
metres and ``--turn`` radians of motion, then looks at its four neighbours with the victim
sensor. Each scanned neighbour cell (a real cell not behind a wall) gets the categorizer's class,
or VICTIM when a victim detection with certainty >= ``--victim-certainty`` falls in it. Writes
``DIR/categorize_accuracy.json`` (per-class counts and accuracy, the confusion matrix, the
settings) and prints the table.

With ``--physics`` every scan is instead the move controller's SCAN primitive through the
mission physics (one P3AT spawned at the cell, real INS at its default noise, about 3 s of wall
time per scan); victims are then not looked for, so a victim cell counts as correct when it is
categorized NON_CLIMBABLE (the terrain class of a lying person).

Usage:
    python scripts/categorize_accuracy.py --out DIR [--seeds 0-2] [--travel 20] [--physics]
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np
from tqdm import tqdm

from diagrams.cli import REQUIRED, common, make_parser, user_errors
from diagrams.preflight import check_outputs
from fileio import write_text
from scripts import depth_profile
from systems.ins import InsConfig
from systems.kinematic_scan import KinematicScanRig, PoseError
from systems.observations import UNKNOWN
from systems.terrain_categorizer import CategorizerConfig, TerrainThresholds, categorize_scan
from systems.victim_sensor import AddVictimSensor, decode_detections
from worlds.spec import Terrain, parse_world_spec

FORMAT_VERSION = 1
ACCURACY_WORLD = """name: accuracy_world
cell_size: 0.6
wall_height: 1.0
floor: |
  ###############
  #. r . R . c .#
  #             #
  #h . 1 . d . v#
  #             #
  #. x . . . h .#
  #             #
  #v . r . c . R#
  #             #
  #. s . . s . .#
  ###############
"""
CLASSES = [t for t in Terrain]


def _add_victim_sensor(builder, plant, scene_graph, robot, renderer):
    return AddVictimSensor(builder=builder, plant=plant, scene_graph=scene_graph,
                           model_instance=robot, renderer_name=renderer, seed=0, stream=1)


def evaluate(*, seeds=(0, 1, 2), travel: float = 20.0, turn: float = 4 * math.pi,
             victim_certainty: float = 0.7, spec_text: str = ACCURACY_WORLD,
             progress: bool = True) -> dict:
    """Scans every open cell of the world for each layout seed; returns counts and accuracy."""
    spec = parse_world_spec(spec_text, source="<accuracy world>")
    ins = InsConfig()
    config = CategorizerConfig(cell_size=spec.cell_size, num_rows=spec.height)
    thresholds = TerrainThresholds()
    confusion = np.zeros((len(CLASSES), len(CLASSES) + 1), dtype=int)  # last column: unknown
    positions = [c for c in spec.cells() if spec.terrain(*c) == Terrain.OPEN]
    jobs = [(seed, cell) for seed in seeds for cell in positions]
    rigs = {}
    for seed, cell in tqdm(jobs, desc="scans", disable=not progress):
        if seed not in rigs:
            rigs.clear()
            rigs[seed] = KinematicScanRig(spec, seed=seed, add_systems=_add_victim_sensor)
        rig = rigs[seed]
        rng = np.random.default_rng([seed, cell[0], cell[1]])
        error = PoseError.draw(rng, distance=travel, rotation=turn,
                               sigma_position=ins.sigma_position, sigma_angle=ins.sigma_angle)
        heading = float(rng.integers(4)) * math.pi / 2
        scan = rig.scan(cell, heading, error)
        _, features = categorize_scan(scan, rig.mounts, config, thresholds)
        victims = _victim_cells(rig, cell, error, victim_certainty)
        for f in features:
            if not spec.is_cell(f.row, f.col) or spec.wall_between(*cell, f.heading):
                continue
            truth = spec.terrain(f.row, f.col)
            label = Terrain.VICTIM if (f.row, f.col) in victims else f.terrain
            confusion[int(truth), len(CLASSES) if label == UNKNOWN else int(label)] += 1
    result = _summary(confusion, seeds=list(seeds), travel_m=travel, turn_rad=turn,
                      victim_certainty=victim_certainty, scan_positions=len(jobs))
    result["mode"] = "kinematic"
    return result


def evaluate_physics(*, seeds=(0,), spec_text: str = ACCURACY_WORLD,
                     progress: bool = True) -> dict:
    """Like :func:`evaluate`, each scan through the physics SCAN primitive and the real INS."""
    spec = parse_world_spec(spec_text, source="<accuracy world>")
    config = CategorizerConfig(cell_size=spec.cell_size, num_rows=spec.height)
    thresholds = TerrainThresholds()
    confusion = np.zeros((len(CLASSES), len(CLASSES) + 1), dtype=int)
    positions = [c for c in spec.cells() if spec.terrain(*c) == Terrain.OPEN]
    jobs = [(seed, cell) for seed in seeds for cell in positions]
    durations = []
    for seed, cell in tqdm(jobs, desc="physics scans", disable=not progress):
        rng = np.random.default_rng([seed, cell[0], cell[1]])
        heading = float(rng.integers(4)) * math.pi / 2
        heading = math.atan2(math.sin(heading), math.cos(heading))
        diagram, handles = depth_profile.MakeScanDiagram(spec=spec, heading_yaw=heading,
                                                         seed=seed, cell=cell)
        scan, _, _ = depth_profile.RunScan(diagram, handles)
        durations.append(scan.duration)
        _, features = categorize_scan(scan, handles["mounts"], config, thresholds)
        for f in features:
            if not spec.is_cell(f.row, f.col) or spec.wall_between(*cell, f.heading):
                continue
            truth = spec.terrain(f.row, f.col)
            label = f.terrain
            if truth == Terrain.VICTIM and label == Terrain.NON_CLIMBABLE:
                label = Terrain.VICTIM  # terrain only: a lying person is non-climbable
            confusion[int(truth), len(CLASSES) if label == UNKNOWN else int(label)] += 1
    result = _summary(confusion, seeds=list(seeds), scan_positions=len(jobs))
    result.update({"mode": "physics", "mean_scan_sweep_s": float(np.mean(durations))})
    return result


def _summary(confusion: np.ndarray, **settings) -> dict:
    per_class = {}
    for t in CLASSES:
        n = int(confusion[int(t)].sum())
        per_class[t.name.lower()] = {"cells": n, "correct": int(confusion[int(t), int(t)]),
                                     "accuracy": float(confusion[int(t), int(t)] / n) if n else
                                     float("nan")}
    total = int(confusion.sum())
    return {"format_version": FORMAT_VERSION, **settings, "scanned_cells": total,
            "overall_accuracy": float(np.trace(confusion[:, :len(CLASSES)]) / total),
            "per_class": per_class,
            "confusion": {"rows_truth": [t.name.lower() for t in CLASSES],
                          "cols_label": [t.name.lower() for t in CLASSES] + ["unknown"],
                          "counts": confusion.tolist()}}


def _victim_cells(rig, cell, error: PoseError, certainty: float) -> set:
    """Cells holding a victim detection of at least ``certainty`` when the robot looks at each
    of its four neighbours."""
    _, sensor = rig.extra
    context = sensor.GetMyMutableContextFromRoot(rig.context)
    x, y = rig.spec.cell_center(*cell)
    out = set()
    for k in range(4):
        truth = rig.place(x, y, k * math.pi / 2)
        ins = truth + np.array([error.dx, error.dy, error.dz, 0.0, 0.0, error.dyaw])
        sensor.GetInputPort("ins_pose").FixValue(context, ins)
        sensor.ExecuteForcedEvents(context)
        _, detections = decode_detections(sensor.GetOutputPort("detections").Eval(context))
        for d in detections:
            where = rig.spec.cell_at(d["x"], d["y"])
            if d["certainty"] >= certainty and where is not None:
                out.add(where)
    return out


@user_errors
def main(argv=None) -> int:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED, seeds=list(range(3)), quiet=True)])
    parser.add_argument("--travel", type=float, default=20.0,
                        help="metres travelled before each scan (sets the INS error)")
    parser.add_argument("--turn", type=float, default=4 * math.pi,
                        help="radians turned before each scan (sets the INS heading error)")
    parser.add_argument("--victim-certainty", type=float, default=0.7,
                        help="victim detections at least this certain label a cell VICTIM")
    parser.add_argument("--physics", action="store_true",
                        help="scan through the physics SCAN primitive and the real INS")
    args = parser.parse_args(argv)
    check_outputs(args)
    if args.travel < 0 or args.turn < 0:
        parser.error("--travel and --turn must be >= 0")
    args.out.mkdir(parents=True, exist_ok=True)
    if args.physics:
        result = evaluate_physics(seeds=args.seeds, progress=not args.quiet)
    else:
        result = evaluate(seeds=args.seeds, progress=not args.quiet, travel=args.travel,
                          turn=args.turn, victim_certainty=args.victim_certainty)
    path = args.out / ("categorize_accuracy_physics.json" if args.physics
                       else "categorize_accuracy.json")
    write_text(path, json.dumps(result, indent=2) + "\n")
    print(f"{'class':15s} {'cells':>6s} {'correct':>8s} {'accuracy':>9s}")
    for name, r in result["per_class"].items():
        print(f"{name:15s} {r['cells']:6d} {r['correct']:8d} {100 * r['accuracy']:8.1f}%")
    print(f"overall: {100 * result['overall_accuracy']:.1f}% of {result['scanned_cells']} scanned "
          f"neighbour cells from {result['scan_positions']} scans")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
