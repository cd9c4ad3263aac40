"""Evaluate the methods in 3D on held-out random scenes (or Worlds 1-4), beside the cell level.

Usage:
    python scripts/evaluate_3d.py --scenes 0-39 --methods maxq frontier flat-q \
        --robots 1 3 --team-scenes 20 --jobs 2 --out out/eval3d --report docs/results/evaluate_3d.md
    python scripts/evaluate_3d.py --world world1 world2 world3 world4 --out out/eval3d_worlds

Runs every method of ``--methods`` in every control mode of ``--mode`` with every team size of
``--robots`` (flat Q with one robot only; team sizes above one on the first ``--team-scenes``
scenes) on the held-out scenes ``--scenes`` (``scene:<seed>``, :mod:`worlds.scenes`: 9 x 9 to
12 x 16 cells with rooms, doors, rubble, furniture, holes, a ramp, victims and decoys) or on the
worlds of ``--world``. Each mission runs in 3D (the mission diagram, at most ``--max-sim-time``
simulated s) and, beside it, as the cell-level task on the same spec with the same seed
(:func:`diagrams.scene_eval.run_pair`), ``--jobs`` at a time (:func:`diagrams.mission_batch.run_jobs`).
The mission seed is ``--seed`` * 10000 + the scene seed (``--seed`` itself on ``--world``).

Writes into ``--out``: ``missions/<mission>/`` (each 3D mission's ``metrics.json``,
``timeseries.csv``, ``explored.png``), ``missions.json`` (every row, with both coverage curves,
the cells left unexplored and the 3D primitives' outcomes; rewritten as missions finish, so a
batch cut short keeps what it measured), ``missions.csv`` (the rows without those lists),
``summary.json`` (per method, mode and team size the mean and standard error of every metric in
each domain; ``paired``: MAXQ minus frontier mission by mission; ``transfer``: 3D minus cell level
mission by mission; ``explored_misses``: missions whose 3D explored fraction is more than 3
points below the cell level's, with the kinds of the cells only 3D left unknown;
``outcomes``: the 3D primitives' outcomes per mission), ``coverage_<mode>_<robots>.png`` (mean
explored fraction over time per method, 3D solid, cell level dashed) and ``scatter_3d_cell.png``
(3D against cell level per mission). ``--report FILE.md`` writes the tables as stamped Markdown
(:mod:`diagrams.results_report`; no wall times). ``--summarize-only`` runs nothing and rebuilds
every output from ``missions.json``.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from diagrams import scene_stats as S
from diagrams.cli import (REQUIRED, common, make_parser, positive_float, positive_int, seed_items,
                          user_errors)
from diagrams.mission_batch import batch_options, run_jobs
from diagrams.mission_runner import DEFAULT_FLAT_POLICY, DEFAULT_POLICY
from diagrams.preflight import check_policy, check_worlds, writable_dir, writable_file
from diagrams.results_report import markdown_table, write_report
from diagrams.scene_eval import (COLLISION_METRICS, LIST_COLUMNS, METHODS, METRICS,
                                 THESIS_TELEOP, run_pair)
from diagrams.shipped_file import shipped
from fileio import UserError, atomic_path, open_atomic, write_text
from worlds.scenes import HEIGHTS, WIDTHS, scene_names

SEED_STRIDE = 10_000  # mission seed = --seed * SEED_STRIDE + scene seed
REPORTED = (("explored", "explored_fraction", ".3f"),
            ("victims identified", "victims_identified", ".3f"),
            ("false tags", "false_tags", ".2f"), ("collisions", "collisions", ".2f"),
            ("incapacitations", "incapacitations", ".2f"),
            ("time to 90 % (s)", "time_to_90_s", ".0f"))
SUCCESSES = ("MOVED", "ROTATED", "SCANNED", "DONE", "CLIMBED")  # outcomes of a primitive that
# did what it was asked
PAIRED = ("time_to_90_s", "explored_fraction", "victims_identified", "collisions")


def parser():
    """The command line of this script."""
    p = make_parser(__doc__, parents=[common(
        world=None, worlds=True, seed=0, robots=[1], teams=True,
        mode=["autonomous", "semi-autonomous"], modes=True, out=REQUIRED, quiet=True, jobs=2,
        batch=True, helps={"--seed": "mission seeds are SEED * 10000 + the scene seed",
               "--world": "worlds to run instead of --scenes (world1..world4: beside the "
                          "thesis's teleoperated times)"})])
    p.add_argument("--scenes", nargs="+", type=seed_items, default=None, metavar="SEED",
                   help="held-out scenes scene:<seed>: numbers and ranges A-B (default 0-9)")
    p.add_argument("--team-scenes", type=positive_int, default=None, metavar="N",
                   help="team sizes above one run on the first N scenes only (default all)")
    p.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS),
                   help="who drives (flat-q with one robot only)")
    p.add_argument("--policy", type=Path, default=DEFAULT_POLICY, help="MAXQ policy file")
    p.add_argument("--flat-policy", type=Path, default=DEFAULT_FLAT_POLICY,
                   help="flat-Q policy file")
    p.add_argument("--max-sim-time", type=positive_float, default=2500.0, metavar="T",
                   help="time limit of each 3D mission (simulated s)")
    p.add_argument("--summarize-only", action="store_true",
                   help="run nothing; rebuild the outputs from --out's missions.json")
    p.add_argument("--report", type=Path, help="also write the tables as stamped Markdown")
    return p


def mission_jobs(args) -> list[tuple]:
    """The :func:`run_pair` argument tuples of the batch: team size by team size, scene by
    scene, every mode and method of a scene together (so a batch cut short leaves complete
    pairs)."""
    scenes = list(dict.fromkeys(s for item in args.scenes or [range(10)] for s in item))
    worlds = [(w, args.seed) for w in args.world] if args.world else [
        (name, args.seed * SEED_STRIDE + s) for name, s in zip(scene_names(scenes), scenes)]
    policies = {"maxq": shipped(args.policy) if "maxq" in args.methods else None,
                "flat-q": shipped(args.flat_policy) if "flat-q" in args.methods else None,
                "frontier": None}  # the files' bytes travel with the jobs (any backend)
    out = str(args.out / "missions")
    jobs = []
    for robots in args.robots:
        some = worlds if robots == 1 or args.team_scenes is None else worlds[:args.team_scenes]
        for world, seed in some:
            jobs += [(method, mode, robots, world, seed, args.max_sim_time, policies[method], out)
                     for mode in args.mode for method in args.methods
                     if method != "flat-q" or robots == 1]
    return jobs


def write_rows(out: Path, rows: list[dict]) -> None:
    """``missions.json`` (every column) and ``missions.csv`` (all but the lists)."""
    write_text(out / "missions.json", json.dumps(rows, indent=1) + "\n")
    columns = [c for c in rows[0] if c not in LIST_COLUMNS] if rows else []
    with open_atomic(out / "missions.csv", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def summary_of(rows: list[dict]) -> dict:
    """What ``summary.json`` holds (see the module docstring)."""
    misses = {k: S.explored_misses(rs) for k, rs in S.groups(rows).items()}
    return {"format_version": 1, "missions": len(rows),
            "worlds": sorted({r["world"] for r in rows}),
            "summary": S.summarize(rows, METRICS + COLLISION_METRICS),
            "paired": S.paired(rows, PAIRED), "transfer": S.transfer(rows, METRICS),
            "explored_misses": misses,
            "outcomes": {k: S.outcome_rates(rs) for k, rs in S.groups(rows).items()}}


def _pm(stat: dict, fmt: str, signed: bool = False) -> str:
    if stat["mean"] is None:
        return "-"
    text = format(stat["mean"], ("+" if signed else "") + fmt)
    if stat["standard_error"] is not None:
        text += " ± " + format(stat["standard_error"], fmt)
    return text


def means_table(summary: dict, domain: str) -> str:
    """Per group the mean ± standard error of :data:`REPORTED` in ``domain``."""
    rows = []
    for key, s in summary["summary"].items():
        t90 = s[domain]["time_to_90_s"]
        rows.append(key.split("/") + [str(s["missions"])]
                    + [_pm(s[domain][m], f) for _, m, f in REPORTED] + [f"{t90['n']}"])
    header = ["method", "mode", "robots", "missions"] + [n for n, _, _ in REPORTED] + [
        "reaching 90 %"]
    return markdown_table(header, rows)


def paired_lines(summary: dict) -> list[str]:
    """The paired MAXQ - frontier differences, one line per mode, team size and domain."""
    lines = []
    for key, by_domain in summary["paired"].items():
        for d in S.DOMAINS:
            p = by_domain[d]
            lines.append(f"- {key}, {d}: time to 90 % {_pm(p['time_to_90_s'], '.1f', True)} s "
                         f"({p['time_to_90_s']['n']} missions both reach 90 %); explored "
                         f"{_pm(p['explored_fraction'], '.3f', True)}; victims identified "
                         f"{_pm(p['victims_identified'], '.3f', True)}; collisions "
                         f"{_pm(p['collisions'], '.2f', True)}")
    return lines


def transfer_table(summary: dict) -> str:
    """Per group the 3D minus cell-level gap of :data:`REPORTED`."""
    rows = [key.split("/") + [_pm(g[m], f, True) + f" ({g[m]['n']})" for _, m, f in REPORTED]
            for key, g in summary["transfer"].items()]
    return markdown_table(["method", "mode", "robots"] + [n for n, _, _ in REPORTED], rows)


def maxq_explored_lines(summary: dict) -> list[str]:
    """Per MAXQ group: is the 3D explored fraction within 3 points of the cell level's, and
    where not, which cells and which primitive outcomes."""
    lines = []
    for key, gaps in summary["transfer"].items():
        if not key.startswith("maxq/"):
            continue
        g = gaps["explored_fraction"]
        misses = summary["explored_misses"][key]
        verdict = "within" if g["mean"] is not None and abs(g["mean"]) <= 0.03 else "not within"
        lines.append(f"- {key}: 3D - cell explored {_pm(g, '.3f', True)}: {verdict} 3 points; "
                     f"{len(misses)}/{summary['summary'][key]['missions']} missions more than "
                     f"3 points below the cell level")
        if misses:
            early = sum(1 for m in misses if m["finished_3d"])
            lines.append(f"  - cells unknown in 3D only (kinds, over those missions): "
                         f"{_counts(misses, 'unexplored_only_3d')}; {early} of them ended "
                         "(every robot done) before the time limit")
            lines.append(f"  - their 3D maps misread {_counts(misses, 'misread_3d')}, and saw "
                         f"{sum(m['phantom_walls_3d'] for m in misses)} walls on open edges, "
                         f"{sum(m['bump_walls_on_open_edges_3d'] for m in misses)} of them bump "
                         "edges (a blocked FORWARD/BACKWARD learned as a wall); "
                         f"{sum(1 for m in misses if m['sealed_robots_3d'])} missions ended with "
                         "a robot sealed in (frontier in its map, none reachable)")
            rates = summary["outcomes"][key]
            failed = sorted(((k, v) for k, v in rates.items()
                             if k.split(":")[-1] not in SUCCESSES), key=lambda kv: -kv[1])
            lines.append("  - 3D primitives that did not succeed, per mission (all missions of "
                         "the group): " + (", ".join(f"{k} {v:.1f}" for k, v in failed)
                                           or "none"))
            lines += ["", misses_table(misses), ""]
    return lines


def misses_table(misses: list[dict]) -> str:
    """One line per mission more than 3 points below the cell level: how it ended and what its
    map held at the end."""
    rows = []
    for m in misses:
        kinds = ", ".join(f"{k} {v}" for k, v in list(m["unexplored_only_3d"].items())[:3])
        rows.append([m["mission_id"], f"{m['explored_3d']:.3f}", f"{m['explored_cell']:.3f}",
                     "every robot done" if m["finished_3d"] else "time limit",
                     str(m["incapacitations_3d"]), str(m["collisions_3d"]),
                     f"{m['phantom_walls_3d']} / {m['bump_walls_on_open_edges_3d']}",
                     f"{m['frontier_left_3d']} / {m['reachable_left_3d']}", kinds])
    return markdown_table(["mission", "3D explored", "cell explored", "ended", "incapacitations",
                           "collisions", "walls on open edges (all / bump)",
                           "frontier cells left / reachable", "cells unknown in 3D only"], rows)


def _counts(misses: list[dict], field: str) -> str:
    """The counts of ``field`` (a dict) summed over ``misses``, largest first."""
    total: dict[str, int] = {}
    for m in misses:
        for k, n in m[field].items():
            total[k] = total.get(k, 0) + n
    return ", ".join(f"{k} {v}" for k, v in sorted(total.items(), key=lambda x: -x[1])) or "none"


def collision_table(summary: dict) -> str:
    """Per group the 3D collisions per mission by what was hit, beside the cell level's."""
    rows = [key.split("/") + [_pm(s["3d"][k], ".2f") for k in COLLISION_METRICS]
            + [_pm(s["cell"]["collisions"], ".2f")] for key, s in summary["summary"].items()]
    return markdown_table(["method", "mode", "robots"]
                          + [k.removeprefix("collisions_") for k in COLLISION_METRICS]
                          + ["cell level"], rows)


def worlds_table(rows: list[dict]) -> str:
    """Worlds 1-4: time to the thesis's coverage per mission, beside the teleoperated time."""
    out = []
    for r in rows:
        if r["world"] not in THESIS_TELEOP:
            continue
        t, f = THESIS_TELEOP[r["world"]]
        t3 = r["time_to_thesis_coverage_s_3d"]
        out.append([r["world"], r["method"], r["mode"], str(r["robots"]),
                    f"{100 * r['explored_fraction_3d']:.1f}", "-" if t3 is None else f"{t3:.0f}",
                    "-" if r["time_to_thesis_coverage_s_cell"] is None
                    else f"{r['time_to_thesis_coverage_s_cell']:.0f}",
                    f"{t:.0f} ({100 * f:.1f} %)", "yes" if t3 is not None and t3 < t else "no"])
    return markdown_table(["world", "method", "mode", "robots", "explored 3D (%)",
                           "3D time to thesis coverage (s)", "cell-level time (s)",
                           "thesis teleop (s, coverage)", "3D beats teleop"], out)


def report_body(rows: list[dict], summary: dict, args, planned: int) -> str:
    """The ``--report`` Markdown (no wall times); ``planned``: the missions the command asks
    for (a batch cut short says how many of them it holds)."""
    scenes = [r["scene"] for r in rows if r["scene"] is not None]
    what = (f"{len(set(scenes))} held-out scenes (scene:<seed>, {WIDTHS[0]}x{HEIGHTS[0]} to "
            f"{WIDTHS[1]}x{HEIGHTS[1]} cells)" if scenes else ", ".join(summary["worlds"]))
    held = "" if planned == len(rows) else (
        f" (the {len(rows)} of the command's {planned} that finished before the batch was cut "
        "short)")
    parts = [f"{summary['missions']} missions{held} on {what}; 3D time limit "
             f"{args.max_sim_time:g} "
             "simulated s; each 3D mission beside the cell-level task on the same spec and "
             "seed. Means ± standard errors per mission; time to 90 % over the missions "
             "reaching it.", "", "## 3D", "", means_table(summary, "3d"), "", "## Cell level",
             "", means_table(summary, "cell"), "",
             "## Paired, MAXQ minus frontier, mission by mission", "", *paired_lines(summary),
             "", "## Transfer gap, 3D minus cell level, mission by mission (missions)", "",
             transfer_table(summary), "", "## MAXQ: 3D explored fraction against the cell level",
             "", *maxq_explored_lines(summary), "", "## 3D collisions by what was hit", "",
             collision_table(summary)]
    if any(r["world"] in THESIS_TELEOP for r in rows):
        parts += ["", "## Worlds 1-4 beside the thesis's teleoperated times", "",
                  worlds_table(rows)]
    return "\n".join(parts) + "\n"


def _mean_curve(curves: list, grid: np.ndarray) -> np.ndarray:
    """Mean over missions of step curves [[t, f], ...] at times ``grid`` (a curve keeps its
    last value after it ends, 0 before it starts)."""
    out = np.zeros_like(grid, dtype=float)
    for pts in curves:
        if not pts:
            continue
        t = np.array([p[0] for p in pts], dtype=float)
        f = np.array([p[1] for p in pts], dtype=float)
        i = np.searchsorted(t, grid, side="right") - 1
        out += np.where(i >= 0, f[np.clip(i, 0, None)], 0.0)
    return out / max(1, len(curves))


def plot_coverage(out: Path, rows: list[dict]) -> list[Path]:
    """``coverage_<mode>_<robots>.png``: mean explored fraction over time per method, 3D solid
    and cell level dashed, one figure per control mode and team size."""
    paths = []
    by_setting: dict[tuple, dict] = {}
    for key, rs in S.groups(rows).items():
        method, mode, robots = key.split("/")
        by_setting.setdefault((mode, robots), {})[method] = rs
    for (mode, robots), methods in by_setting.items():
        t_max = max([p[0] for rs in methods.values() for r in rs
                     for d in ("coverage_3d", "coverage_cell") for p in r[d] or []] + [1.0])
        grid = np.linspace(0, t_max, 200)
        fig = Figure(figsize=(7, 4))
        ax = fig.subplots()
        for k, (method, rs) in enumerate(methods.items()):
            colour = f"C{k}"
            ax.plot(grid, _mean_curve([r["coverage_3d"] for r in rs], grid), color=colour,
                    label=f"{method}, 3D")
            ax.plot(grid, _mean_curve([r["coverage_cell"] for r in rs], grid), color=colour,
                    ls="--", label=f"{method}, cell level")
        ax.axhline(0.9, color="grey", lw=0.8, ls=":")
        ax.set_xlabel("mission time (s)")
        ax.set_ylabel("explored fraction (mean)")
        ax.set_ylim(0, 1.02)
        ax.set_title(f"{mode}, {robots} robot(s), {len(next(iter(methods.values())))} missions")
        ax.legend(fontsize=8)
        fig.tight_layout()
        paths.append(_save(fig, out / f"coverage_{mode}_{robots}.png"))
    return paths


def plot_scatter(out: Path, rows: list[dict]) -> Path:
    """``scatter_3d_cell.png``: per mission the 3D value against the cell-level one (explored
    fraction, time to 90 %, collisions), one colour per method, the diagonal drawn."""
    fig = Figure(figsize=(13, 4))
    axes = fig.subplots(1, 3)
    methods = list(dict.fromkeys(r["method"] for r in rows))
    for ax, (name, m) in zip(axes, (("explored fraction", "explored_fraction"),
                                    ("time to 90 % (s)", "time_to_90_s"),
                                    ("collisions", "collisions"))):
        top = 0.0
        for k, method in enumerate(methods):
            pts = [(r[f"{m}_cell"], r[f"{m}_3d"]) for r in rows if r["method"] == method
                   and r[f"{m}_cell"] is not None and r[f"{m}_3d"] is not None]
            if pts:
                x, y = zip(*pts)
                ax.scatter(x, y, s=14, color=f"C{k}", label=method, alpha=0.7)
                top = max(top, *x, *y)
        ax.plot([0, top or 1], [0, top or 1], color="grey", lw=0.8)
        ax.set_xlabel(f"cell level: {name}")
        ax.set_ylabel(f"3D: {name}")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, out / "scatter_3d_cell.png")


def _save(fig, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path


def write_outputs(args, rows: list[dict], argv) -> dict:
    """Every output of the batch's ``rows`` (see the module docstring); returns the summary."""
    write_rows(args.out, rows)
    summary = summary_of(rows)
    write_text(args.out / "summary.json", json.dumps(summary, indent=1) + "\n")
    plot_coverage(args.out, rows)
    plot_scatter(args.out, rows)
    if args.report:
        write_report(args.report, title="3D evaluation: the methods on held-out scenes, beside "
                                        "the cell level",
                     body=report_body(rows, summary, args, len(mission_jobs(args))),
                     script=__file__, argv=argv)
    return summary


@user_errors
def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    writable_dir(args.out, "--out")
    if args.report is not None:
        writable_file(args.report, "--report")
    if args.summarize_only:
        path = args.out / "missions.json"
        if not path.is_file():
            raise UserError("--summarize-only", f"{path} does not exist (run the batch first)")
        rows = json.loads(path.read_text())
    else:
        rows = run_batch(args)
    summary = write_outputs(args, rows, argv)
    summary = write_outputs(args, rows, argv)
    for key, s in summary["summary"].items():
        d, c = s["3d"], s["cell"]
        print(f"{key:32s} explored 3D {_pm(d['explored_fraction'], '.3f')} cell "
              f"{_pm(c['explored_fraction'], '.3f')}; t90 3D {_pm(d['time_to_90_s'], '.0f')} "
              f"cell {_pm(c['time_to_90_s'], '.0f')}; collisions 3D "
              f"{_pm(d['collisions'], '.2f')}")
    print(f"wrote {args.out / 'summary.json'}")
    return 0


def run_batch(args) -> list[dict]:
    """Checks the policies and worlds, then runs :func:`mission_jobs` as one batch
    (:func:`diagrams.mission_batch.run_jobs`: ``--backend``, ``--resume``, ``--shard`` by scene,
    so the paired rows of a scene stay in one shard); returns the rows of the missions that
    finished, in job order, rewriting ``missions.json`` as each one ends."""
    if "maxq" in args.methods:
        check_policy(args.policy, "maxq", "--policy")
    if "flat-q" in args.methods:
        check_policy(args.flat_policy, "flat-q", "--flat-policy")
    if args.world:
        check_worlds(args.world, robots=max(args.robots))
    jobs = mission_jobs(args)
    done: dict[int, dict] = {}

    def keep(i: int, row: dict) -> None:
        done[i] = row
        write_rows(args.out, [done[k] for k in sorted(done)])

    scene_of = {w: n for n, w in enumerate(dict.fromkeys(j[3] for j in jobs))}
    rows = run_jobs(run_pair, jobs, jobs=args.jobs, desc="3D + cell missions",
                    progress=not args.quiet, on_result=keep,
                    batch=batch_options(args, args.out), out_arg=7,
                    keys=[f"{j[0]}/{j[1]}/{j[2]}/{j[3]}/{j[4]}" for j in jobs],
                    groups=[scene_of[j[3]] for j in jobs])
    return [r for r in rows if r is not None]


if __name__ == "__main__":
    sys.exit(main())
