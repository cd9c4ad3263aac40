"""Soak test: many short missions in a row in one process, checking that nothing accumulates.

Usage:
    python scripts/soak.py                                   # 200 World 1 missions of 4 s
    python scripts/soak.py --missions 5 --out out/soak_try   # a quick estimate first
    python scripts/soak.py --report docs/results/soak.md

Runs ``--missions`` N missions (``diagrams.mission_runner.run_mission``: ``--world``, one
robot, the shipped policy, ``--max-sim-time`` simulated seconds each), every one writing its
output set into the same folder ``--out``/mission (so the set's commit runs N times too), and
measures after the first mission (the baseline: the first builds the caches every later one
reuses) and at a few points up to the last:

* the resident memory (``VmRSS`` of ``/proc/self/status``, after a garbage collection);
* the open file descriptors (``/proc/self/fd``);
* files left in a private temporary folder (``TMPDIR`` and ``tempfile.tempdir`` point there for
  the run) and stray files in the output folder (anything but the set and its lock and
  manifest: a staging or commit folder, a ``.tmp`` file);
* whether every mission's metrics equal the first one's (timings aside): the same mission must
  give the same result however many ran before it.

It states its bounds - memory growth from the baseline to the end at most ``--rss-bound-mb``
per mission after the first (pydrake never frees a diagram holding Python systems, so each
mission's diagram stays: the bound is that leak, not zero), no more open descriptors than at the baseline, no temporary or stray file, identical metrics -
prints a table, and exits with status 1 if any is broken. ``--report FILE.md`` writes the
table as stamped Markdown (:mod:`diagrams.results_report`); its memory numbers are
measurements and change a little from run to run.

Linux only (``/proc``). Writes ``--out`` (the mission's files) and the report.
"""

from __future__ import annotations

import gc
import json
import os
import sys
import tempfile
from pathlib import Path

from diagrams.cli import common, make_parser, positive_float, positive_int, user_errors
from diagrams.mission_runner import MISSION_FILES, MissionOptions, mission_scenario, run_mission
from diagrams.preflight import writable_dir, writable_file
from diagrams.results_report import markdown_table, write_report

TIMING = ("wall_time_s", "real_time_factor")
# Resident memory growth allowed per mission after the first (MB). Every mission's Drake diagram
# stays in memory (pydrake keeps a Diagram holding a Python LeafSystem alive; measured about
# 10 MB a mission here): docs/decisions/output-sets.md, "The soak".
DEFAULT_RSS_BOUND_MB = 16.0
SET_FILES = set(MISSION_FILES) | {".mission.lock", ".mission.set.json"}


def rss_mb() -> float:
    """This process's resident memory in MB (``VmRSS``), after a garbage collection."""
    gc.collect()
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise OSError("no VmRSS in /proc/self/status")


def open_fds() -> int:
    """The number of this process's open file descriptors."""
    return len(os.listdir("/proc/self/fd"))


def leftovers(tmp: Path, out: Path) -> list[str]:
    """Files left in the private temporary folder ``tmp`` and stray files in the mission's
    output folder ``out`` (anything but the set, its lock and its manifest)."""
    left = [f"tmp: {p.relative_to(tmp)}" for p in sorted(tmp.rglob("*"))]
    if out.is_dir():
        left += [f"out: {p.name}" for p in sorted(out.iterdir()) if p.name not in SET_FILES]
    return left


def pinned(metrics: dict) -> dict:
    """``metrics`` without its timings (what two runs of one mission must share)."""
    return {k: v for k, v in metrics.items() if k not in TIMING}


def checkpoints(n: int) -> list[int]:
    """The missions after which to measure: the first, about every quarter, the last."""
    return sorted({1, *(max(1, round(n * q / 4)) for q in (1, 2, 3)), n})


def soak(n: int, *, world: str, seconds: float, out: Path, tmp: Path,
         progress: bool) -> dict:
    """Runs the ``n`` missions; returns the measurements (``rows``: mission, RSS, descriptors,
    leftovers), ``start`` (before the first), ``differing`` (missions whose metrics differ from
    the first's) and ``failures`` (output files that could not be written)."""
    options = MissionOptions(scenario=mission_scenario(world=world, robots=1,
                                                       max_sim_time=seconds),
                             out=out / "mission", progress=False)
    start = {"rss_mb": rss_mb(), "fds": open_fds()}
    rows, first, differing, failures = [], None, [], {}
    marks = checkpoints(n)
    for k in range(1, n + 1):
        result = run_mission(options)
        metrics = pinned(json.loads((out / "mission" / "metrics.json").read_text()))
        failures.update({f"mission {k}: {p}": why for p, why in result.failures.items()})
        first = metrics if first is None else first
        if metrics != first:
            differing.append(k)
        del result
        if k in marks:
            rows.append({"mission": k, "rss_mb": rss_mb(), "fds": open_fds(),
                         "leftovers": leftovers(tmp, out / "mission")})
            if progress:
                print(f"mission {k}/{n}: rss {rows[-1]['rss_mb']:.1f} MB, "
                      f"{rows[-1]['fds']} open fds", flush=True)
    return {"start": start, "rows": rows, "differing": differing, "failures": failures}


def verdicts(result: dict, bound_mb: float) -> list[tuple[str, bool, str]]:
    """(check, passed, what was measured) of each stated bound."""
    base, last = result["rows"][0], result["rows"][-1]
    growth = last["rss_mb"] - base["rss_mb"]
    after_first = last["mission"] - base["mission"]
    per_mission = growth / after_first if after_first else 0.0
    return [
        (f"memory growth per mission after the first <= {bound_mb:g} MB",
         per_mission <= bound_mb, f"{per_mission:.2f} MB a mission: {growth:+.1f} MB over "
         f"{after_first} ({base['rss_mb']:.1f} -> {last['rss_mb']:.1f})"),
        ("open descriptors not above the first mission's", last["fds"] <= base["fds"],
         f"{base['fds']} -> {last['fds']}"),
        ("no temporary or stray file left", not last["leftovers"],
         ", ".join(last["leftovers"]) or "none"),
        ("every mission's metrics equal the first's (timings aside)", not result["differing"],
         f"{len(result['differing'])} differ"),
        ("every output file written", not result["failures"],
         f"{len(result['failures'])} failed"),
    ]


def report_body(result: dict, checks, n: int, args) -> str:
    """The report: the run, the measurements table and the checks."""
    start = result["start"]
    rows = [("before the first", f"{start['rss_mb']:.1f}", start["fds"], "")]
    rows += [(r["mission"], f"{r['rss_mb']:.1f}", r["fds"], len(r["leftovers"]))
             for r in result["rows"]]
    lines = [f"{n} missions in a row in one process: {args.world}, one robot, the shipped "
             f"policy, {args.max_sim_time:g} simulated s each, every one writing its output "
             "set into the same folder. Memory is measured, so it differs a little from run "
             "to run.", "",
             markdown_table(("after mission", "RSS (MB)", "open fds", "leftover files"), rows),
             "", markdown_table(("check", "passed", "measured"),
                                [(c, "yes" if ok else "**no**", m) for c, ok, m in checks])]
    return "\n".join(lines)


def parser():
    """The command line (the shared ``--world``, ``--out``, ``--quiet``, plus the soak's own)."""
    p = make_parser(__doc__, parents=[common(world="world1", out=Path("out/soak"),
                                             quiet=True)])
    p.add_argument("--missions", type=positive_int, default=200, help="missions to run")
    p.add_argument("--max-sim-time", type=positive_float, default=4.0, metavar="T",
                   help="simulated seconds per mission")
    p.add_argument("--rss-bound-mb", type=positive_float, default=DEFAULT_RSS_BOUND_MB,
                   help="allowed memory growth per mission after the first (MB)")
    p.add_argument("--report", type=Path, metavar="FILE.md",
                   help="also write the table as stamped Markdown")
    return p


@user_errors
def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    writable_dir(args.out, "--out")
    if args.report is not None:
        writable_file(args.report, "--report")
    with tempfile.TemporaryDirectory(prefix="soak-tmp-") as tmp:
        saved = os.environ.get("TMPDIR"), tempfile.tempdir
        os.environ["TMPDIR"], tempfile.tempdir = tmp, tmp
        try:
            result = soak(args.missions, world=args.world, seconds=args.max_sim_time,
                          out=args.out, tmp=Path(tmp), progress=not args.quiet)
        finally:
            tempfile.tempdir = saved[1]
            if saved[0] is None:
                os.environ.pop("TMPDIR", None)
            else:
                os.environ["TMPDIR"] = saved[0]
    checks = verdicts(result, args.rss_bound_mb)
    body = report_body(result, checks, args.missions, args)
    print(body)
    if args.report:
        write_report(args.report, title="Soak: short missions in a row in one process",
                     body=body, script=__file__, argv=argv)
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
