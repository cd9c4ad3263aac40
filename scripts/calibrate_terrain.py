"""Calibrates the TerrainCategorizer thresholds over every terrain kind of the world spec.

For each cell kind (open, small rubble, large rubble, chair, desk, hole, ramp, victim, decoy) a
3 x 3 room is generated with the kind in the four neighbours of the robot's cell; the robot scans
it (kinematically posed, the same RangeScanner / ScanAssembler / TerrainCategorizer code as a
mission) for several object layouts (world seeds), two headings and INS pose errors drawn at the
default INS noise. Every threshold is then put halfway between the feature ranges of the classes
it separates. Writes ``DIR/terrain_features.csv`` (one row per scanned cell) and
``DIR/terrain_thresholds.yaml`` (format version, the calibrated values and the defaults in
``systems/terrain_categorizer.py`` for comparison).

Usage:
    python scripts/calibrate_terrain.py --out DIR [--seeds 0-4]
"""

from __future__ import annotations

import csv
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import yaml
from tqdm import tqdm

from fileio import open_atomic, write_text
from diagrams.cli import REQUIRED, common, make_parser, user_errors
from diagrams.preflight import check_outputs
from systems.ins import InsConfig
from systems.kinematic_scan import KinematicScanRig, PoseError
from systems.terrain_categorizer import (
    CategorizerConfig,
    TerrainThresholds,
    categorize_scan,
)
from worlds.spec import CELL_KINDS, Terrain, parse_world_spec

FORMAT_VERSION = 1
# INS error of a calibration scan: the default INS random walk after this much motion.
TRAVEL_M = 10.0
TURN_RAD = 4 * math.pi
FEATURES = ("kind", "terrain", "seed", "heading", "n_points", "n_voxels", "slope_B", "tilt",
            "roughness", "mean_residual", "height_top", "height_median", "n_floor_rays",
            "drop_fraction", "classified")


def kind_world(char: str, cell_size: float = 0.6):
    """A 3 x 3 room with ``char`` in the four neighbours of the robot's centre cell."""
    return parse_world_spec(f"""name: kind_{CELL_KINDS[char][0]}
cell_size: {cell_size}
wall_height: 1.0
floor: |
  #######
  #. {char} .#
  #     #
  #{char} 1 {char}#
  #     #
  #. {char} .#
  #######
""")


def survey(seeds, *, thresholds: TerrainThresholds | None = None, rng_seed: int = 0,
           progress: bool = True) -> list[dict]:
    """Features of every neighbour cell of every calibration scan."""
    thresholds = thresholds or TerrainThresholds()
    ins = InsConfig()
    rng = np.random.default_rng(rng_seed)
    rows = []
    jobs = [(ch, seed) for ch in CELL_KINDS for seed in seeds]
    for ch, seed in tqdm(jobs, desc="calibration scans", disable=not progress):
        spec = kind_world(ch)
        rig = KinematicScanRig(spec, seed=seed)
        config = CategorizerConfig(cell_size=spec.cell_size, num_rows=spec.height)
        for heading in (0.0, math.pi):
            error = PoseError.draw(rng, distance=TRAVEL_M, rotation=TURN_RAD,
                                   sigma_position=ins.sigma_position,
                                   sigma_angle=ins.sigma_angle)
            scan = rig.scan(spec.starts[1], heading, error)
            _, features = categorize_scan(scan, rig.mounts, config, thresholds)
            for f in features:
                rows.append({
                    "kind": CELL_KINDS[ch][0], "terrain": int(CELL_KINDS[ch][1]), "seed": seed,
                    "heading": round(heading, 4), "n_points": f.n_points,
                    "n_voxels": f.n_voxels,
                    "slope_B": f.slope_B, "tilt": f.tilt, "roughness": f.roughness,
                    "mean_residual": f.mean_residual, "height_top": f.height_top,
                    "height_median": f.height_median, "n_floor_rays": f.n_floor_rays,
                    "drop_fraction": f.drop_fraction, "classified": f.terrain})
    return rows


def _between(low_values, high_values) -> float:
    """Halfway between the largest of ``low_values`` and the smallest of ``high_values``;
    raises when the two ranges overlap (the feature cannot separate them)."""
    lo, hi = float(np.nanmax(low_values)), float(np.nanmin(high_values))
    if lo >= hi:
        raise RuntimeError(f"feature ranges overlap: max {lo:.4f} >= min {hi:.4f}")
    return 0.5 * (lo + hi)


def calibrate(rows: list[dict]) -> TerrainThresholds:
    """Thresholds halfway between the classes (the logic of TerrainCategorizer.classify)."""
    def of(kinds, key):
        return np.array([r[key] for r in rows if r["kind"] in kinds], dtype=float)

    flat = ("open",)
    rubble = ("small_rubble",)
    climbable_or_less = ("open", "small_rubble", "ramp")
    tall = ("large_rubble", "chair", "desk", "victim", "decoy")
    defaults = TerrainThresholds()
    return dataclasses.replace(
        defaults,
        drop_fraction=_between(of(tuple(k for k, _ in CELL_KINDS.values() if k != "hole"),
                                  "drop_fraction"), of(("hole",), "drop_fraction")),
        climb_height=_between(of(climbable_or_less, "height_top"), of(tall, "height_top")),
        downhill_depth=_between(-of(flat + rubble, "height_median"),
                                -of(("ramp",), "height_median")),
        downhill_tilt_min=_between(of(flat, "tilt"), of(("ramp",), "tilt")),
        downhill_residual=_between(of(("ramp",), "mean_residual"), of(rubble, "mean_residual")),
        open_residual=_between(of(flat, "mean_residual"), of(rubble, "mean_residual")),
        open_height=_between(of(flat, "height_top"), of(rubble, "height_top")),
        open_tilt=_between(of(flat, "tilt"), of(("ramp",), "tilt")),
    )


def write_yaml(path: Path, data: dict) -> None:
    write_text(path, yaml.safe_dump(data, sort_keys=False))


def write_csv(path: Path, rows: list[dict], fields) -> None:
    with open_atomic(path, newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(fields))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


@user_errors
def main(argv=None) -> int:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED, seeds=list(range(5)), quiet=True)])
    args = parser.parse_args(argv)
    check_outputs(args)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = survey(args.seeds, progress=not args.quiet)
    write_csv(args.out / "terrain_features.csv", rows, FEATURES)
    print(f"{'kind':14s} {'n':>4s} {'tilt deg':>17s} {'mean res mm':>15s} {'top mm':>17s} "
          f"{'median mm':>17s} {'drop frac':>11s}")
    for kind, _ in CELL_KINDS.values():
        sel = [r for r in rows if r["kind"] == kind]
        def rng(key, scale=1.0):
            v = np.array([r[key] for r in sel], dtype=float) * scale
            return f"{np.nanmin(v):7.1f}..{np.nanmax(v):7.1f}"
        print(f"{kind:14s} {len(sel):4d} {rng('tilt', 180 / math.pi):>17s} "
              f"{rng('mean_residual', 1000):>15s} {rng('height_top', 1000):>17s} "
              f"{rng('height_median', 1000):>17s} "
              f"{min(r['drop_fraction'] for r in sel):4.2f}.."
              f"{max(r['drop_fraction'] for r in sel):4.2f}")
    calibrated = calibrate(rows)
    defaults = TerrainThresholds()
    data = {"format_version": FORMAT_VERSION, "seeds": args.seeds,
            "calibrated": {k: float(v) for k, v in dataclasses.asdict(calibrated).items()},
            "defaults": {k: float(v) for k, v in dataclasses.asdict(defaults).items()}}
    write_yaml(args.out / "terrain_thresholds.yaml", data)
    print(f"{'threshold':18s} {'calibrated':>12s} {'default':>12s}")
    for name in TerrainThresholds.names():
        print(f"{name:18s} {getattr(calibrated, name):12.5f} {getattr(defaults, name):12.5f}")
    correct = sum(r["classified"] == r["terrain"] or
                  (r["terrain"] == Terrain.VICTIM and r["classified"] == Terrain.NON_CLIMBABLE)
                  for r in rows)
    print(f"with the defaults: {correct}/{len(rows)} calibration cells classified as their kind")
    print(f"wrote {args.out / 'terrain_features.csv'} and {args.out / 'terrain_thresholds.yaml'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
