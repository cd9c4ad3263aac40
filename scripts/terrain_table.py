"""Table 5: plane-fit slope and roughness of five terrains, side by side with the thesis.

One scene per terrain of the thesis's Table 5 (flat plane, wall, small rubble, large rubble,
office chair): the robot stands at the centre of a cell facing east and scans (kinematically
posed; the same RangeScanner, ScanAssembler and TerrainCategorizer code as a mission); the
terrain fills the east neighbour cell. For the wall, a 1 m wall crosses that cell 0.1 m past its
near edge (a world spec of 0.1 m cells, categorized on the 0.6 m grid), so the cell is the wall
as in the thesis's scene; a wall on the shared edge would stand in the categorizer's edge margin
and leave the cell blocked with no plane to fit. Writes

* ``DIR/terrain_table.csv``: terrain, slope B (Eq. 6, along the view), slope (the plane's
  gradient magnitude sqrt(A^2 + B^2) = tan(tilt)), tilt angle (deg), roughness R (Eq. 7, m), mean
  residual (m per voxel), points, voxels, class;
* ``DIR/terrain_table_vs_thesis.csv`` and ``.md``: our slope and R next to the thesis's;

and prints whether the thesis's orderings hold (:func:`check_orderings`: roughness highest for
the rubble piles and lowest for the flat plane; slope lowest for the flat plane and highest for
the wall and the chair; classes flat = open, small rubble = climbable, wall and chair =
non-climbable). The slope orderings use the gradient magnitude: our chairs stand at a random yaw,
so their slope along the view, B, depends on how the chair happens to face the robot. With
``--seeds N`` every number is the mean over N object layouts (and range-noise seeds).

``--compare-fits`` also measures the table with Equation (6) solved as printed (height on
x, y) and without the voxel grid, and writes ``DIR/terrain_fit_comparison.csv``: the evidence for
the categorizer's choice (principal-axes plane of a 4 cm voxel grid; see
``systems/terrain_categorizer.py``).

What holds (``--seeds 5``): every class; roughness lowest for the flat plane and, as in the
thesis, low for the wall (its cell is one planar face: 0.17 m against the flat plane's 0.008 m
and the rubble's 0.8-1.1 m); the rubble piles rougher than the wall and the flat plane; slope
lowest for the flat plane and highest for the wall (tilt 89.8 deg) and the chair (87.1 deg).
That last one is narrow: the large rubble's cell is mostly the near face of its core block,
nearly vertical too (84.1 deg on average), and for single layouts it holds in 7 of seeds 0-7
(seed 7: block face 89.5 deg, chair 85.7 deg). Our wall's slope (tan of 89.8 deg, in the
hundreds) is far above the thesis's 4.54 (77.6 deg): its plane is the vertical face itself.
It is also weaker than it looks for the chair: the scan sees each cell through a wedge only
+-10 deg wide (the rotating scan), so a tall, non-planar point cloud spreads least *across* the
view, and the chair's principal-axes plane is that vertical sheet along the view (normal
|n_x| > 0.98 in the cell frame; |A| 13-57 against |B| 0.1-6.8 for seeds 0-4): its 87 deg tilt
is mostly the lateral slope A of the sheet, not the slope B the robot faces. A throwaway probe
that fits with the normal held in the vertical plane of the view (2-D total least squares in
(y, z)) gave the chair 79.8 deg on average, below the large rubble's block face (83.9 deg), so
with a fit that cannot choose the sheet this ordering would fail too. (Left as it is: the
classes do not depend on it; the chair is non-climbable by its height.)

What does not hold: roughness highest for the rubble piles. The chair's R is the highest (8.6 m
for seeds 0-4, 7.3-11.2 m for single seeds 0-7; small rubble 0.69-1.06 m, large rubble 0.47-1.77
m). Equation (7) is the misfit of one plane, and our chair (five-leg base, column, seat,
backrest up to 0.92 m) has surfaces decimetres away from any plane, while the rubble's
unevenness is centimetres. The candidate fixes, measured (seeds 0-4 unless said):

* Rougher small rubble. Real small rubble is many irregular pieces with decimetre relief, but
  it must stay climbable (top <= ``climb_height`` = 0.107 m; P3AT wheels r 0.11 m, 0.10 m
  clearance), and that caps R: the total-least-squares plane has a squared misfit no larger
  than the horizontal plane through the centroid's, so by Cauchy-Schwarz R <= sqrt(n sum
  (z_i - mean z)^2) <= n h / 2 for n voxels with heights in [0, h]. The pile's cell gives
  n = 57-69 voxels for seeds 0-7 (the wedge of floor the scan sees; 63-71 on average for the
  rougher piles below), so any climbable pile has R <= 3.0-3.8 m, below the chair's smallest R
  (7.3 m) by a factor of two. Measured with rubble generators swapped in by a probe (not
  shipped; the shipped pile gives 0.82 m): 6-8 bricks 0.06-0.20 x 0.05-0.12 x 0.03-0.07 m
  tilted up to 20 deg, top 0.06 m, R 1.24 m; 14-20 such bricks tilted up to 29 deg, top
  0.06 m, R 0.96 m; top 0.08 m, R 1.21 m; top 0.10 m (34 deg tilts), R 1.40 m (seed maximum
  1.46 m); 25-35 bricks, top 0.10 m, R 1.26 m, 68 voxels. So the rubble was left as it is.
* The chair. Ours has an office chair's proportions (seat top 0.49 m against about 0.45 m,
  back to 0.92 m against about 0.9 m; its base, 0.50 m across, is if anything small), and it
  stands inside the cell's fitted square (0.48 m after the 0.06 m edge margin) but for a
  centimetre or two of caster and backrest corner. Split by height (seeds 0-4, voxels and
  their share of R): floor seen between the legs 40-49 voxels / 1.7-3.3 m, base 33-46 /
  1.7-2.5 m, column 13 / 0.1-0.2 m, seat rim 49-56 / 2.6-3.2 m, backrest 0-48 / 0-1.8 m.
  Fitted alone, the part of the cell below 0.20 m (a "lower chair": only the
  legs, casters and the floor between them) still gives R 3.2-5.1 m (seeds 0-7), above the
  bound of any climbable pile, and the part below 0.50 m (no backrest) 6.8-8.5 m. No honest
  lower or partial chair brings it under the rubble; the thesis's 1.65 (with its flat plane at
  0.54 and small rubble at 2.72, ratios of 3 and 5) suggests its chair was seen far more
  smoothly than its geometry (we cannot tell how from the thesis).
* Like-for-like sums. Equation (7) sums over points, and the chair's cell holds 2.8 times the
  small rubble's voxels (171 against 61: its surfaces rise into the wedge, the rubble's lie on
  its floor footprint), but per voxel (the ``mean_residual`` column) the chair is still 3.8
  times rougher (0.050 against 0.013 m); with raw points it is 25.3 m against 3.7 m (620 against
  280 points), and with a 4 cm height field (the other reading of "the heights of the points in
  the voxel grid": one top height per column, Eq. 6 as printed; a probe) 11.0 m against 0.65
  m. None of the four fits of ``--compare-fits`` ranks the chair below the rubble either.

So the ordering is not forced. The categorizer does not need it: it classifies with the
heights above the floor, the tilt and the mean residual.

Usage:
    python scripts/terrain_table.py --out DIR [--seeds 1] [--compare-fits]
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import sys
from pathlib import Path

import numpy as np

from diagrams.cli import REQUIRED, common, make_parser
from systems.scan_assembler import KinematicScanRig
from systems.terrain_categorizer import (
    CategorizerConfig,
    TerrainThresholds,
    categorize_scan,
)
from worlds.spec import EAST, Terrain, parse_world_spec

# Table 5 of the thesis (slope B, roughness R; USARSim units, a left-handed frame).
THESIS = {
    "flat plane": (0.03, 0.54),
    "wall": (4.54, 0.62),
    "small rubble": (0.21, 2.72),
    "large rubble": (1.37, 2.42),
    "office chair": (3.75, 1.65),
}
FIELDS = ("terrain", "slope_B", "slope", "tilt_deg", "roughness_R", "mean_residual", "n_points",
          "n_voxels", "class")
NUMERIC = ("slope_B", "slope", "tilt_deg", "roughness_R", "mean_residual", "n_points",
           "n_voxels")
# --compare-fits: (name, plane_fit, voxel_size in m); the first is the categorizer's default.
FITS = (("principal axes, 4 cm voxels", "principal", CategorizerConfig().voxel_size),
        ("principal axes, raw points", "principal", 0.0),
        ("Eq. 6 as printed, 4 cm voxels", "height", CategorizerConfig().voxel_size),
        ("Eq. 6 as printed, raw points", "height", 0.0))


def _room(char: str, name: str) -> str:
    return f"""name: table5_{name}
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #1 {char} .#
  #######
"""


def _wall_room(cell: float = 0.1, inset: float = 0.1) -> str:
    """A 1.8 x 0.6 m room (three 0.6 m cells in a row) drawn on a grid of ``cell`` m cells, with
    a 1 m wall across it ``inset`` m inside the middle 0.6 m cell: seen from the centre of the
    west cell, the scanned east cell *is* the wall (its face 0.085 m past the near edge, just
    beyond the categorizer's 0.06 m edge margin). A wall on the shared edge itself stands in
    the edge margin: the categorizer calls that cell blocked and fits no plane to it."""
    cols, rows = int(round(1.8 / cell)), int(round(0.6 / cell))
    wall = int(round((0.6 + inset) / cell))  # plan column of the wall line (in cells)
    lines = []
    for r in range(2 * rows + 1):
        line = []
        for c in range(2 * cols + 1):
            if r in (0, 2 * rows) or c in (0, 2 * cols, 2 * wall):
                line.append("#")
            elif r % 2 == 1 and c % 2 == 1:
                line.append("1" if (r, c) == (1, 1) else ".")
            else:
                line.append(" ")
        lines.append("".join(line))
    plan = "\n".join("  " + line for line in lines)
    return f"name: table5_wall\ncell_size: {cell}\nwall_height: 1.0\nfloor: |\n{plan}\n"


# Terrain -> (spec text, robot position (x, y) in m).
SCENES = {
    "flat plane": (_room(".", "flat"), (0.3, 0.3)),
    "wall": (_wall_room(), (0.3, 0.3)),
    "small rubble": (_room("r", "small_rubble"), (0.3, 0.3)),
    "large rubble": (_room("R", "large_rubble"), (0.3, 0.3)),
    "office chair": (_room("c", "chair"), (0.3, 0.3)),
}


def measure(seed: int = 0, thresholds: TerrainThresholds | None = None, *,
            config: CategorizerConfig | None = None) -> list[dict]:
    """One row per terrain: the features of the scanned east cell (one layout seed).
    ``config``: categorizer settings (its grid fields are set per scene)."""
    thresholds = thresholds or TerrainThresholds()
    rows = []
    for terrain, (text, (x, y)) in SCENES.items():
        spec = parse_world_spec(text, source=f"<Table 5 {terrain}>")
        rig = KinematicScanRig(spec, seed=seed)
        scan = rig.scan_at(x, y, 0.0)
        num_rows = int(round(spec.height * spec.cell_size / 0.6))
        cfg = dataclasses.replace(config or CategorizerConfig(), cell_size=0.6,
                                  num_rows=num_rows)
        _, features = categorize_scan(scan, rig.mounts, cfg, thresholds)
        f = features[EAST]
        rows.append({"terrain": terrain, "slope_B": f.slope_B,
                     "slope": math.hypot(f.slope_A, f.slope_B),
                     "tilt_deg": math.degrees(f.tilt), "roughness_R": f.roughness,
                     "mean_residual": f.mean_residual, "n_points": f.n_points,
                     "n_voxels": f.n_voxels,
                     "class": Terrain(f.terrain).name.lower() if f.terrain >= 0 else "unknown"})
    return rows


def measure_mean(seeds, thresholds: TerrainThresholds | None = None, *,
                 config: CategorizerConfig | None = None) -> list[dict]:
    """Like :func:`measure`, every number averaged over layout seeds 0..seeds-1, except the
    slope, tan(mean tilt) (a mean of tangents would be ruled by the most nearly vertical seed);
    the class is the most frequent one."""
    return mean_rows([measure(seed, thresholds, config=config) for seed in seeds])


def mean_rows(per_seed: list[list[dict]]) -> list[dict]:
    """The rows of several :func:`measure` runs averaged as :func:`measure_mean` says."""
    out = []
    for i, terrain in enumerate(SCENES):
        rows = [rs[i] for rs in per_seed]
        mean = {"terrain": terrain}
        for key in NUMERIC:
            mean[key] = float(np.mean([r[key] for r in rows]))
        mean["slope"] = math.tan(math.radians(mean["tilt_deg"]))
        classes = [r["class"] for r in rows]
        mean["class"] = max(set(classes), key=classes.count)
        out.append(mean)
    return out


def check_orderings(rows: list[dict]) -> list[tuple[str, bool]]:
    """The thesis's qualitative claims about Table 5, each with whether it holds here. Slopes
    are compared by the plane's gradient magnitude (``slope``), roughness by Eq. (7)'s R."""
    by = {r["terrain"]: r for r in rows}
    R = {t: by[t]["roughness_R"] for t in by}
    G = {t: by[t]["slope"] for t in by}
    rubble = ("small rubble", "large rubble")
    steep = ("wall", "office chair")
    return [
        ("roughness highest for the rubble piles",
         min(R[t] for t in rubble) > max(R[t] for t in by if t not in rubble)),
        ("roughness lowest for the flat plane",
         all(R["flat plane"] < R[t] for t in by if t != "flat plane")),
        ("slope lowest for the flat plane",
         all(G["flat plane"] < G[t] for t in by if t != "flat plane")),
        ("slope highest for the wall and the chair",
         min(G[t] for t in steep) > max(G[t] for t in by if t not in steep)),
        ("flat plane = open", by["flat plane"]["class"] == "open"),
        ("small rubble = climbable", by["small rubble"]["class"] == "climbable"),
        ("wall = non-climbable", by["wall"]["class"] == "non_climbable"),
        ("office chair = non-climbable", by["office chair"]["class"] == "non_climbable"),
    ]


def compare_fits(seeds) -> list[dict]:
    """Table 5 measured with every plane fit of :data:`FITS`: one row per (fit, terrain), with
    the number of the thesis's orderings (of :func:`check_orderings`) that hold for that fit."""
    out = []
    for name, plane_fit, voxel_size in FITS:
        config = CategorizerConfig(plane_fit=plane_fit, voxel_size=voxel_size)
        rows = measure_mean(seeds, config=config)
        holds = sum(ok for _, ok in check_orderings(rows))
        for r in rows:
            out.append({"fit": name, **{k: r[k] for k in FIELDS}, "orderings_hold": holds})
    return out


def _write_csv(path: Path, rows: list[dict], fields) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(fields))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})
    os.replace(tmp, path)


def main(argv=None) -> int:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED, seeds=[0])])
    parser.add_argument("--compare-fits", action="store_true",
                        help="also measure the table with the other plane fits of FITS")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    per_seed = [measure(seed) for seed in args.seeds]
    rows = mean_rows(per_seed)
    _write_csv(args.out / "terrain_table.csv", rows, FIELDS)
    side = [{"terrain": r["terrain"], "slope_B": r["slope_B"], "slope": r["slope"],
             "thesis_slope": THESIS[r["terrain"]][0], "tilt_deg": r["tilt_deg"],
             "roughness_R": r["roughness_R"], "thesis_roughness": THESIS[r["terrain"]][1],
             "mean_residual": r["mean_residual"], "class": r["class"]} for r in rows]
    _write_csv(args.out / "terrain_table_vs_thesis.csv", side, side[0].keys())
    lines = ["| terrain | slope B | slope | thesis slope | tilt (deg) | roughness R (m) "
             "| thesis roughness | mean residual (m) | class |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in side:
        lines.append(f"| {r['terrain']} | {r['slope_B']:.3f} | {r['slope']:.3f} | "
                     f"{r['thesis_slope']:.2f} | {r['tilt_deg']:.1f} | {r['roughness_R']:.3f} | "
                     f"{r['thesis_roughness']:.2f} | {r['mean_residual']:.4f} | {r['class']} |")
    checks = check_orderings(rows)
    seed_checks = [dict(check_orderings(r)) for r in per_seed]
    lines += ["", f"Thesis orderings (mean of {len(args.seeds)} layout seeds; in brackets, for how "
              f"many single seeds):"]
    lines += [f"- {'holds' if ok else 'FAILS'}: {name} "
              f"[{sum(c[name] for c in seed_checks)}/{len(args.seeds)}]" for name, ok in checks]
    if args.compare_fits:
        comparison = compare_fits(args.seeds)
        _write_csv(args.out / "terrain_fit_comparison.csv", comparison, comparison[0].keys())
        lines += ["", "Plane fits compared (slope = gradient magnitude, R = Eq. 7):", "",
                  "| fit | terrain | slope | tilt (deg) | roughness R (m) | orderings hold |",
                  "|---|---|---|---|---|---|"]
        lines += [f"| {r['fit']} | {r['terrain']} | {r['slope']:.2f} | {r['tilt_deg']:.1f} | "
                  f"{r['roughness_R']:.3f} | {r['orderings_hold']}/{len(checks)} |"
                  for r in comparison]
    tmp = args.out / "terrain_table_vs_thesis.md.tmp"
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, args.out / "terrain_table_vs_thesis.md")
    print("\n".join(lines))
    print(f"wrote {args.out / 'terrain_table.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
