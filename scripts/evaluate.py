"""Evaluate the USAR methods side by side on held-out random maps or world specs.

Usage:
    python scripts/evaluate.py --policy policies/usar_maxq.npz \
        --flat-policy policies/usar_flat_q.npz --maps 100 --seed 0 --out out/eval
    python scripts/evaluate.py --policy policies/usar_maxq.npz --world world3 world4 \
        --robots 1 2 3 --methods maxq frontier --out out/teams

Methods: maxq (greedy, online updates within each mission, as the thesis runs it),
maxq-frozen (greedy, no updates), flat-q, frontier (explore_lite-style). Control modes:
autonomous and semi-autonomous (scripted operator). Writes ``missions.csv`` (one row per
mission), ``summary.json`` (means per method, control mode and team size, with the metric
names of DESIGN.md; ``paired`` holds maxq minus frontier, mission by mission, for the time to 90 %
and the explored fraction) and coverage plots (explored fraction against mission time, and
against team primitive steps). ``--frontier-tag-llr`` sets the frontier baseline's evidence for
a tag (default the hierarchy's high certainty, 3; see :mod:`maxq.domains.usar.baselines`).
``--report FILE.md`` also writes the summary's means and paired differences (no wall time) as
stamped Markdown (:mod:`diagrams.results_report`), as ``docs/results/usar_evaluation.md`` is.
Every input (the policies, the worlds, the curves, the team sizes) is checked and the outputs
proved writable before the first mission; a combination that runs no mission is an error.
``summary.json`` is always valid JSON (a mean over no finite value is ``null``).

Each mission (a method, control mode and team size on one map) is one job of
:func:`diagrams.mission_batch.run_jobs`: ``--jobs`` at a time here (default 1, in this process),
or as Ray tasks (``--backend ray [--ray-address ADDR]``), with the policy files shipped as bytes;
the results are the same either way. ``--timeout``, ``--resume`` (``DIR/batch_state.json``) and
``--shard K/N`` as there; a shard holds whole maps (every method of a map), so the paired
differences, which pair missions by map, stay whole. A failed mission is left out of the means.

The maxq methods run with the configuration their policy file records (``train_maxq.py
--config``: its rewards for the online updates, its discounting; :mod:`maxq.domains.usar.presets`;
files without one: ``reference``), named in the report.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from diagrams.cli import (REQUIRED, common, finite_float, make_parser, positive_int, probability,
                          user_errors)
from diagrams.preflight import check_explorable, check_policy, writable_dir, writable_file
from diagrams.mission_batch import batch_options, run_jobs
from diagrams.rescue import resolve_world
from fileio import UserError
from diagrams.results_report import markdown_table, write_report
from diagrams.shipped_file import shipped
from maxq.domains.usar import experiments as E
from maxq.domains.usar.baselines import GreedyFrontier
from maxq.domains.usar.domain import DomainConfig
from worlds.spec import load_world_spec


def plot_learning_curves(path: Path, files: list[Path], k: int = 25) -> None:
    """Explored fraction and victims found against training trials, one pair per file."""
    fig = Figure(figsize=(10, 4))  # no pyplot: no backend, no global figure registry
    axes = fig.subplots(1, 2)
    for f in files:
        rows = list(csv.DictReader(open(f)))
        trials = np.array([int(r["trial"]) for r in rows])
        k = max(1, min(k, len(rows)))
        ef = np.array([float(r["explored_fraction"]) for r in rows])
        vf = np.array([int(r["victims_found"]) / max(1, int(r["victims_total"])) for r in rows])
        label = f.name.replace(".curve.csv", "")
        for ax, y in zip(axes, (ef, vf)):
            ax.plot(trials[k - 1:], np.convolve(y, np.ones(k) / k, mode="valid"), label=label)
    for ax, name in zip(axes, ("explored fraction", "victims found / total")):
        ax.set_xlabel("training trial")
        ax.set_ylabel(name)
        ax.set_ylim(0, 1.02)
        ax.legend()
    fig.suptitle(f"learning curves ({k}-trial means of the exploring policy)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


REPORT_COLUMNS = (("explored", "explored_fraction", ".3f"),
                  ("victims identified", "victims_identified", ".3f"),
                  ("false tags", "false_tags", ".2f"), ("collisions", "collisions", ".2f"),
                  ("incapacitations", "incapacitations", ".2f"),
                  ("human requests", "human_requests", ".2f"),
                  ("time to 90 % (s)", "time_to_90_s", ".0f"),
                  ("mission (s)", "sim_time_s", ".0f"))


def summary_markdown(summary: dict) -> str:
    """The ``--report`` body: per method, control mode and team size the means of
    ``summary.json`` (no wall times), then the paired maxq - frontier differences."""
    rows = []
    for key, s in summary["results"].items():
        method, mode, robots = key.split("/")
        rows.append([method, mode, robots] + [format(s[k], f) for _, k, f in REPORT_COLUMNS]
                    + [f"{s['missions_reaching_90']}/{s['missions']}"])
    header = ["method", "control mode", "robots"] + [n for n, _, _ in REPORT_COLUMNS] + [
        "missions reaching 90 %"]
    config = (summary.get("maxq_policy") or {}).get("config")
    lines = [f"{summary['scenes']} scenes ({summary['worlds']}), stuck probability "
             f"{summary['stuck_probability']:g}, frontier tag llr "
             f"{summary['frontier_tag_llr']:g}"
             + (f", MAXQ configuration `{config}`" if config else "") + "; means per mission.",
             "",
             markdown_table(header, rows)]
    if summary["paired"]:
        lines += ["", "Paired, maxq minus frontier mission by mission (mean +- standard error, "
                  "over the missions where both reach 90 %):", ""]
    for key, pair in summary["paired"].items():
        t, f = pair["time_to_90_s"], pair["explored_fraction"]
        lines.append(f"- {key}: time to 90 % {t['mean']:+.1f} +- {t['standard_error']:.1f} s "
                     f"({t['missions']} missions); explored {f['mean']:+.4f} +- "
                     f"{f['standard_error']:.4f}")
    return "\n".join(lines) + "\n"


def parser():
    """The command line of this script."""
    p = make_parser(__doc__, parents=[common(
        world=None, worlds=True, seed=0, robots=[1], teams=True,
        helps={"--seed": "seed of the held-out maps and of the missions"},
        mode=["semi-autonomous", "autonomous"], modes=True, out=REQUIRED, quiet=True, jobs=1,
        allow_unreachable=True, batch=True)])
    p.add_argument("--policy", type=Path, help="MAXQ policy file (for maxq, maxq-frozen)")
    p.add_argument("--flat-policy", type=Path, help="flat-Q policy file (for flat-q)")
    p.add_argument("--maps", type=positive_int, default=100,
                   help="held-out random maps (made from --seed), unless --world is given")
    p.add_argument("--methods", nargs="+", default=None, choices=E.METHODS,
                   help="methods to compare (default: those whose policy files are given, and "
                        "frontier)")
    p.add_argument("--repeats", type=positive_int, default=1, help="missions per --world spec")
    p.add_argument("--stuck-probability", type=probability,
                   default=DomainConfig().stuck_probability,
                   help="chance that a move leaves the robot stuck (cell-level domain)")
    p.add_argument("--frontier-tag-llr", type=finite_float, default=GreedyFrontier().tag_llr,
                   help="log-likelihood ratio from which the frontier baseline tags a candidate")
    p.add_argument("--curves", nargs="*", type=Path, default=[],
                   help="training curves (<policy>.curve.csv) to plot side by side")
    p.add_argument("--report", type=Path,
                   help="also write the summary as stamped Markdown (docs/results/NAME.md)")
    return p


def check_inputs(p, args) -> tuple[list[str], list]:
    """The methods and the scenes of parsed ``args``, once every input is usable and every
    output writable (a UserError or a parser error naming the flag or file otherwise)."""
    methods = args.methods or [m for m in E.METHODS
                               if (m.startswith("maxq") and args.policy)
                               or (m == "flat-q" and args.flat_policy) or m == "frontier"]
    if any(m.startswith("maxq") for m in methods) and not args.policy:
        p.error("--policy is needed for maxq methods")
    if "flat-q" in methods and not args.flat_policy:
        p.error("--flat-policy is needed for flat-q")
    if not [m for m in methods for r in args.robots if m != "flat-q" or r == 1]:
        raise UserError("--robots", "flat-q runs one robot only, so these methods and team "
                                    "sizes run no mission; add --robots 1 or another method")
    if any(m.startswith("maxq") for m in methods):
        check_policy(args.policy, "maxq", "--policy")
    if "flat-q" in methods:
        check_policy(args.flat_policy, "flat-q", "--flat-policy")
    for curve in args.curves:
        if not curve.is_file():
            raise UserError("--curves", f"{curve}: no such training curve file")
    if args.world:
        scenes = [load_world_spec(resolve_world(w)) for w in args.world
                  for _ in range(args.repeats)]
        for spec in scenes[::args.repeats]:
            if max(args.robots) > len(spec.starts):
                raise UserError("--robots", f"world {spec.name!r} ({spec.source}) has "
                                            f"{len(spec.starts)} start cells, fewer than "
                                            f"--robots {max(args.robots)}")
            check_explorable(spec, allow=args.allow_unreachable)
    else:
        scenes = E.held_out_scenes(args.maps, args.seed, robots=max(args.robots))
    writable_dir(args.out, "--out")
    if args.report:
        writable_file(args.report, "--report")
    return methods, scenes


@user_errors
def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    methods, scenes = check_inputs(p, args)
    summary = {"format_version": 1, "scenes": len(scenes),
               "worlds": args.world or "held-out random maps",
               "stuck_probability": args.stuck_probability,
               "frontier_tag_llr": args.frontier_tag_llr, "results": {}, "paired": {}}
    cells = [(mode, robots, m) for mode in args.mode for robots in args.robots for m in methods
             if not (m == "flat-q" and robots > 1)]
    for mode in args.mode:  # what each mode's policies are (the missions load their own)
        _policy_notes(args, mode, methods, summary)
    files = {"maxq": shipped(args.policy), "flat-q": shipped(args.flat_policy)}
    domain = (DomainConfig(stuck_probability=args.stuck_probability),
              GreedyFrontier(tag_llr=args.frontier_tag_llr))
    jobs = [(m, mode, robots, spec, args.seed * 7919 + k, *domain,
             files["flat-q" if m == "flat-q" else "maxq"] if m != "frontier" else None)
            for k, spec in enumerate(scenes) for mode, robots, m in cells]
    results = run_jobs(run_cell, jobs, jobs=args.jobs, desc="evaluate", progress=not args.quiet,
                       batch=batch_options(args, args.out),
                       keys=[f"{j[0]}/{j[1]}/{j[2]}/map{k // len(cells)}"
                             for k, j in enumerate(jobs)],
                       groups=[k // len(cells) for k in range(len(jobs))])
    by_cell = {c: [results[k * len(cells) + n] for k in range(len(scenes))]
               for n, c in enumerate(cells)}
    rows, logs = [], {}
    for mode in args.mode:
        _summarize_mode(args, mode, methods, scenes, by_cell, summary, rows, logs)
    E._write_csv(args.out / "missions.csv", rows)
    E.write_json(args.out / "summary.json", summary)
    if args.report:
        write_report(args.report, title="USAR evaluation: MAXQ against the baselines",
                     body=summary_markdown(summary), script=__file__, argv=argv)
    _plot_coverage(args, methods, logs, len(scenes))
    if args.curves:
        plot_learning_curves(args.out / "learning_curves.png", args.curves)
    print(f"wrote {args.out / 'summary.json'}")
    return 0


def run_cell(method: str, mode: str, robots: int, spec, seed: int, dc: DomainConfig,
             frontier: GreedyFrontier, policy) -> dict:
    """One cell-level mission (a job of :func:`main`'s batch): ``method`` in control ``mode``
    with ``robots`` on ``spec``, the learner loaded from the ``policy`` file (a
    :class:`~diagrams.shipped_file.ShippedFile`; None for frontier). Returns ``{"metrics",
    "coverage"}`` (of :func:`maxq.domains.usar.experiments.run_mission`)."""
    learner = tables = None
    config = E.REFERENCE
    if method != "frontier":
        learner, meta = E.load_policy(Path(policy), "flat-q" if method == "flat-q" else "maxq",
                                      mode)
        tables = learner.tables() if method.startswith("maxq") else None
        if method.startswith("maxq"):
            config = E.policy_config(meta)  # its rewards and discounting (train_maxq --config)
    metrics, cov = E.run_mission(method, spec, robots=robots, seed=seed, control_mode=mode,
                                 domain_config=dc, learner=learner, trained_tables=tables,
                                 frontier=frontier, config=config)
    return {"metrics": metrics, "coverage": cov}


def _policy_notes(args, mode: str, methods, summary: dict) -> None:
    """How the policies of ``methods`` were made (their files' metadata), into ``summary``."""
    if any(m.startswith("maxq") for m in methods):
        summary["maxq_policy"] = E.load_policy(args.policy, "maxq", mode)[1].get(
            "extra", {}).get("how")
    if "flat-q" in methods:
        summary["flat_q_policy"] = E.load_policy(args.flat_policy, "flat-q", mode)[1].get(
            "extra", {}).get("how")


def _summarize_mode(args, mode: str, methods, scenes, by_cell: dict, summary: dict,
                    rows: list, logs: dict) -> None:
    """Every method and team size in control ``mode``: appends the missions of ``by_cell``
    ((mode, robots, method) -> a result per scene, None where it failed or lies in another
    shard) to ``rows`` and their coverage logs to ``logs``, the summaries to ``summary``."""
    for robots in args.robots:
        batches = {}
        for m in methods:
            if (mode, robots, m) not in by_cell:
                continue
            key = f"{m}/{mode}/{robots}"
            batch = batches[m] = {}
            for k, (spec, res) in enumerate(zip(scenes, by_cell[(mode, robots, m)])):
                if res is None:
                    continue
                rows.append({"method": m, "robots": robots, "map": k, "world": spec.name,
                             **res["metrics"]})
                batch[k] = res["metrics"]
                logs.setdefault(key, []).append(res["coverage"])
            if not batch:
                continue
            s = summary["results"][key] = E.summarize(list(batch.values()))
            print(f"{key:32s} explored {s['explored_fraction']:.3f} victims "
                  f"{s['victims_identified']:.3f} collisions {s['collisions']:.2f} "
                  f"t90 {s['time_to_90_s']:.0f} s ({s['missions_reaching_90']}/{s['missions']}) "
                  f"sim {s['sim_time_s']:.0f} s human {s['human_requests']:.2f}")
        both = sorted(set(batches.get("maxq", {})) & set(batches.get("frontier", {})))
        if both:
            a, b = [batches["maxq"][k] for k in both], [batches["frontier"][k] for k in both]
            pair = {k: E.paired_difference(a, b, k) for k in ("time_to_90_s",
                                                              "explored_fraction")}
            summary["paired"][f"maxq-frontier/{mode}/{robots}"] = pair
            t = pair["time_to_90_s"]
            print(f"maxq - frontier, {mode}, {robots} robot(s): time to 90 % "
                  f"{t['mean']:+.1f} +- {t['standard_error']:.1f} s (standard error, "
                  f"{t['missions']} missions both reach 90 %)")


def _plot_coverage(args, methods, logs: dict, missions: int) -> None:
    """Coverage plots: per control mode and team size all methods, and per method the team
    sizes (when several were run)."""
    for mode in args.mode:
        for robots in args.robots:
            keys = [k for k in logs if k.endswith(f"/{mode}/{robots}")]
            if not keys:
                continue
            t_max = max(p[1] for k in keys for log in logs[k] for p in log)
            grid = np.linspace(0, t_max, 200)
            curves = {k.split("/")[0]: list(zip(grid, E.mean_coverage(logs[k], grid)))
                      for k in keys}
            E.plot_coverage(args.out / f"coverage_time_{mode}_{robots}.png", curves,
                            xlabel="mission time (s)",
                            title=f"{mode}, {robots} robot(s), {missions} missions")
    if len(args.robots) > 1:
        for mode in args.mode:
            for m in methods:
                keys = [f"{m}/{mode}/{r}" for r in args.robots if f"{m}/{mode}/{r}" in logs]
                if len(keys) < 2:
                    continue
                t_max = max(p[1] for k in keys for log in logs[k] for p in log)
                grid = np.linspace(0, t_max, 200)
                curves = {f"{k.split('/')[2]} robot(s)": list(zip(grid, E.mean_coverage(
                    logs[k], grid))) for k in keys}
                E.plot_coverage(args.out / f"team_coverage_{m}_{mode}.png", curves,
                                xlabel="mission time (s)", title=f"{m}, {mode}: team size")


if __name__ == "__main__":
    sys.exit(main())
