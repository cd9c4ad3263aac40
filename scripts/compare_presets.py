"""MAXQ policies of several configurations against greedy frontier, paired, on held-out maps.

Usage:
    python scripts/compare_presets.py --policies out/ta/reference/usar_maxq.npz \
        out/ta/time-aware/usar_maxq.npz --maps 100 --seed 0 --out out/presets \
        --report docs/results/usar_time_aware.md

For every policy file (each runs with the configuration it records,
:mod:`maxq.domains.usar.presets`) and control mode: the ``maxq`` method (greedy, online
updates, as ``evaluate.py`` runs it) on the held-out maps and mission seeds of ``evaluate.py
--maps N --seed S``, beside ``frontier`` on the same missions (run once per mode). Writes
``summary.json`` (per policy and mode: means, the paired maxq - frontier time to 90 % with its
standard error, absolute and as a fraction of frontier's mean over the same missions) and, with
``--report FILE.md``, the table as stamped Markdown. Also reports each policy's learning curve
(``<policy>.curve.csv`` next to it, if there): the exploring policy's explored fraction and
return over the last 20 % of trials against the 20 % before (flat if the change is within two
standard errors).
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np

from diagrams.cli import REQUIRED, common, make_parser, positive_int, user_errors
from diagrams.preflight import check_policy, writable_dir, writable_file
from diagrams.results_report import markdown_table, write_report
from maxq.domains.usar import experiments as E


def curve_tail(path: Path) -> dict | None:
    """Explored fraction and return of a training curve: means over the last 20 % of trials,
    the 20 % before, their difference and its standard error (None without the file)."""
    if not path.is_file():
        return None
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    n = max(1, len(rows) // 5)
    out = {"trials": len(rows)}
    for key in ("explored_fraction", "return"):
        v = np.array([float(r[key]) for r in rows])
        last, before = v[-n:], v[-2 * n:-n]
        se = math.sqrt(last.var(ddof=1) / len(last) + before.var(ddof=1) / len(before)) \
            if len(before) > 1 and len(last) > 1 else float("nan")
        out[key] = {"last": float(last.mean()), "before": float(before.mean()) if len(before)
                    else float("nan"), "change": float(last.mean() - before.mean())
                    if len(before) else float("nan"), "standard_error": se}
    return out


def _runs(method: str, scenes, seed: int, mode: str, learner=None, config="reference"):
    """The missions of ``method`` on ``scenes`` (evaluate.py's mission seeds)."""
    tables = learner.tables() if learner is not None else None
    return [E.run_mission(method, spec, seed=seed * 7919 + k, control_mode=mode,
                          learner=learner, trained_tables=tables, config=config)[0]
            for k, spec in enumerate(scenes)]


def compare(policies: list[Path], maps: int, seed: int, modes: list[str]) -> dict:
    """The comparison of ``summary.json`` (see the module docstring)."""
    scenes = E.held_out_scenes(maps, seed)
    out = {"maps": maps, "seed": seed, "frontier": {}, "policies": {}}
    for mode in modes:
        base = _runs("frontier", scenes, seed, mode)
        out["frontier"][mode] = E.summarize(base)
        for path in policies:
            learner, meta = E.load_policy(path, "maxq", mode)
            config = E.policy_config(meta)
            rows = _runs("maxq", scenes, seed, mode, learner, config)
            pair = E.paired_difference(rows, base)
            both = [b["time_to_90_s"] for a, b in zip(rows, base)
                    if math.isfinite(a["time_to_90_s"]) and math.isfinite(b["time_to_90_s"])]
            ref = float(np.mean(both)) if both else float("nan")
            entry = out["policies"].setdefault(str(path), {
                "config": config, "how": meta.get("extra", {}).get("how"),
                "curve": curve_tail(path.with_suffix(".curve.csv")), "modes": {}})
            entry["modes"][mode] = {"summary": E.summarize(rows), "paired_t90": pair,
                                    "frontier_t90_paired": ref,
                                    "relative": pair["mean"] / ref if ref else float("nan")}
            print(f"{config:12s} {mode:15s} maxq - frontier {pair['mean']:+.1f} +- "
                  f"{pair['standard_error']:.1f} s ({100 * pair['mean'] / ref:+.1f} %)")
    return out


def report_markdown(res: dict) -> str:
    """The report body: one row per policy and mode, then the learning curves."""
    rows = []
    for path, p in res["policies"].items():
        for mode, m in p["modes"].items():
            s, f, d = m["summary"], res["frontier"][mode], m["paired_t90"]
            rows.append([p["config"], mode, f"{s['time_to_90_s']:.0f}", f"{f['time_to_90_s']:.0f}",
                         f"{d['mean']:+.1f} +- {d['standard_error']:.1f} ({d['missions']})",
                         f"{100 * m['relative']:+.1f} +- "
                         f"{100 * d['standard_error'] / m['frontier_t90_paired']:.1f}",
                         f"{s['explored_fraction']:.3f}", f"{s['victims_identified']:.3f}",
                         f"{s['false_tags']:.2f}", f"{f['explored_fraction']:.3f}"])
    header = ["configuration", "mode", "maxq t90 (s)", "frontier t90 (s)",
              "paired maxq - frontier (s, missions)", "as % of frontier", "maxq explored",
              "maxq victims identified", "maxq false tags", "frontier explored"]
    lines = [f"{res['maps']} held-out maps (seed {res['seed']}, evaluate.py's missions); t90: "
             "mean time to 90 % explored over the missions reaching it; the paired difference "
             "over the missions where both reach 90 %.", "", markdown_table(header, rows), "",
             "Learning curves (exploring policy; last 20 % of trials against the 20 % before):",
             ""]
    for path, p in res["policies"].items():
        c = p["curve"]
        if c is None:
            continue
        parts = [f"{k} {c[k]['last']:.3f} (change {c[k]['change']:+.3f} +- "
                 f"{c[k]['standard_error']:.3f})" for k in ("explored_fraction", "return")]
        lines.append(f"- {p['config']} ({c['trials']} trials, `{(p['how'] or {}).get('command', '')}`"
                     f"): " + "; ".join(parts))
    return "\n".join(lines) + "\n"


@user_errors
def main(argv: list[str] | None = None) -> int:
    p = make_parser(__doc__, parents=[common(
        seed=0, mode=["semi-autonomous", "autonomous"], modes=True, out=REQUIRED,
        helps={"--seed": "seed of the held-out maps and of the missions"})])
    p.add_argument("--policies", type=Path, nargs="+", required=True, help="MAXQ policy files")
    p.add_argument("--maps", type=positive_int, default=100, help="held-out random maps")
    p.add_argument("--report", type=Path, help="also write the table as stamped Markdown")
    args = p.parse_args(argv)
    for path in args.policies:
        check_policy(path, "maxq", "--policies")
    writable_dir(args.out, "--out")
    if args.report:
        writable_file(args.report, "--report")
    res = compare(args.policies, args.maps, args.seed, args.mode)
    E.write_json(args.out / "summary.json", res)
    if args.report:
        write_report(args.report, title="Time-aware MAXQ: configurations against greedy "
                     "frontier", body=report_markdown(res), script=__file__, argv=argv)
    print(f"wrote {args.out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
