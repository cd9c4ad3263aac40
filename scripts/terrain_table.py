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
* with ``--report FILE.md``, that Markdown and the orderings, stamped with the command and the
  commit (:mod:`diagrams.results_report`);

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

Every class and every ordering of the thesis holds except "roughness highest for the rubble
piles": our office chair's Equation (7) roughness is the highest, and no climbable rubble pile
can reach it (``docs/decisions/table5-roughness-ordering.md``). The measured table:
``docs/results/table5.md``, written by ``--report``.

Usage:
    python scripts/terrain_table.py --out DIR [--seeds 0] [--compare-fits] [--report FILE.md]
"""

from __future__ import annotations

import csv
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from diagrams.results_report import write_report
from fileio import open_atomic, write_text
from systems.kinematic_scan import KinematicScanRig
from diagrams.cli import REQUIRED, common, make_parser, user_errors
from diagrams.preflight import check_outputs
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
    with open_atomic(path, newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(fields))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})


@user_errors
def main(argv=None) -> int:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED, seeds=[0])])
    parser.add_argument("--compare-fits", action="store_true",
                        help="also measure the table with the other plane fits of FITS")
    parser.add_argument("--report", type=Path,
                        help="also write the table as stamped Markdown (docs/results/NAME.md)")
    args = parser.parse_args(argv)
    check_outputs(args)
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
    write_text(args.out / "terrain_table_vs_thesis.md", "\n".join(lines) + "\n")
    if args.report:
        write_report(args.report, title="Table 5: plane-fit slope and roughness per terrain",
                     body="\n".join(lines), script=__file__, argv=argv)
    print("\n".join(lines))
    print(f"wrote {args.out / 'terrain_table.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
