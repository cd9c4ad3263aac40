"""Speed benchmarks of the project, measured in one run and written to ``DIR/benchmark.json``.

Each section is a module ``scripts/benchmarks/<name>.py`` with ``run(out_dir) -> dict`` (modules
whose name starts with ``_`` are helpers); this script runs the requested sections (all by
default), prints their numbers and merges them into one JSON file (written atomically, with a
format version). Machines are noisy: compare the ratios printed within one run, not absolute
numbers across machines.

``--baseline DIR`` (a second checkout, e.g. ``git worktree add ../base f5d0d36``, the code of
issue 22's start) runs every section twice, each in a process of its own: this tree's section
code with this tree's packages, then with ``DIR``'s (``benchmarks/_compat.py`` bridges the calls
whose spelling changed), one after the other, and prints each figure beside the baseline's with
the speed-up (rates: this / baseline; wall times: baseline / this).

``--profile`` also runs the World 4 single-robot mission under py-spy (this tree; the baseline's
too with ``--profile-baseline``) and prints the share of its wall time per system
(``benchmarks/_profile.py``; py-spy's raw samples are kept in ``DIR``).

``--report FILE.md`` also writes the numbers as stamped Markdown (:mod:`diagrams.results_report`);
unlike the other reports it cannot repeat exactly: every number in it is a timing.

Usage:
    python scripts/benchmark.py --out DIR [--only physics,sensors,maxq,usar,mission]
        [--baseline DIR] [--profile [--profile-baseline]] [--report FILE.md]
"""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))  # the sections: benchmarks.<name>

from benchmarks._profile import have_py_spy, profile_target, run_child  # noqa: E402
from diagrams.cli import REQUIRED, common, make_parser, user_errors  # noqa: E402
from diagrams.preflight import check_outputs  # noqa: E402
from diagrams.results_report import commit_stamp, markdown_table, write_report  # noqa: E402
from fileio import write_text  # noqa: E402

FORMAT_VERSION = 2
# What --profile runs: the World 4 single-robot mission (benchmarks.mission.one_robot).
PROFILE_TARGET = "mission:one_robot"


def available_sections() -> list[str]:
    return sorted(m.name for m in pkgutil.iter_modules([str(HERE / "benchmarks")])
                  if not m.name.startswith("_"))


def python_reference_s(repeats: int = 3) -> float:
    """Best of ``repeats`` timings of a fixed pure-Python loop (3 million additions), in
    seconds: the machine's speed, printed beside every run so that real-time factors measured
    on different machines can be related (the mission is mostly Python and single-threaded;
    ``docs/results/recorded/benchmark_mission.md`` relates a few)."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        total = 0
        for i in range(3_000_000):
            total += i
        best = min(best, time.perf_counter() - start)
    return round(best, 3)


def speed_up(key: str, this, base) -> float | None:
    """How many times faster this code is on figure ``key``: this / baseline for rates (steps
    per s, real-time factors), baseline / this for wall times; None for other figures."""
    if "target" in key or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                  and v > 0 for v in (this, base)):
        return None  # a target is no measurement
    if "real_time_factor" in key or key.endswith("per_s"):
        return round(this / base, 2)
    if key.endswith("wall_s") or key.endswith("wall_time_s"):
        return round(base / this, 2)
    return None


def comparison_rows(this: dict, base: dict | None) -> list[tuple]:
    """(figure, this code, baseline, speed-up) for every figure of a section."""
    if base is None:
        return [(k, v) for k, v in this.items()]
    keys = list(this) + [k for k in base if k not in this]
    return [(k, this.get(k), base.get(k), speed_up(k, this.get(k), base.get(k)))
            for k in keys]


def profile_rows(this: dict, base: dict | None) -> list[tuple]:
    """(category, % of this code's samples, % of the baseline's) for a profile table."""
    keys = list(this) + [k for k in (base or {}) if k not in this]
    return [(k, _percent(this.get(k)), *(() if base is None else (_percent(base.get(k)),)))
            for k in keys]


def _percent(share) -> str:
    return "" if share is None else f"{100 * share:.1f} %"


def report_markdown(results: dict) -> str:
    """The ``--report`` body: the machine, then one table per section of ``benchmark.json``
    (beside the baseline's figures with ``--baseline``), then the profile tables. Unlike the
    other reports these numbers are timings: a rerun differs in every one of them."""
    m = results["machine"]
    base = results.get("baseline")
    lines = [f"Timings: a rerun gives other numbers. Machine: {m['cpus']} cpus, python "
             f"{m['python']}, python_reference_s {m['python_reference_s']} (a fixed "
             "pure-Python loop; lower is faster)."]
    if base:
        lines.append(f"Baseline: {base['commit']} (`{base['dir']}`), each section run right "
                     "after this code's, the same section code against its packages.")
    header = ("quantity", "value") if not base else ("quantity", "this code", "baseline",
                                                      "speed-up")
    for name, numbers in results["sections"].items():
        rows = comparison_rows(numbers, base["sections"].get(name) if base else None)
        lines += ["", f"## {name}", "", markdown_table(header, rows)]
    for name, profile in results.get("profiles", {}).items():
        rows = profile_rows(profile["this"], profile.get("baseline"))
        lines += ["", f"## profile: {name}", "", "Share of py-spy's samples per system "
                  "(the innermost frame it recognises).", "",
                  markdown_table(("system", "this code", "baseline")[:len(rows[0])], rows)]
    return "\n".join(lines) + "\n"


def _print_rows(rows: list[tuple]) -> None:
    for row in rows:
        print("   " + " | ".join("" if c is None else str(c) for c in row))


def _run_sections(chosen, args, results) -> None:
    """Runs the chosen sections (this tree in-process, or both trees in processes of their own
    with ``--baseline``) into ``results`` and prints them."""
    for name in chosen:
        print(f"== {name}" + (" (figure | this code | baseline | speed-up)"
                              if args.baseline else ""))
        start = time.perf_counter()
        if args.baseline:
            numbers = run_child(REPO, name, args.out)
            results["baseline"]["sections"][name] = run_child(args.baseline, name, args.out)
        else:
            numbers = importlib.import_module(f"benchmarks.{name}").run(args.out)
        numbers["section_wall_time_s"] = round(time.perf_counter() - start, 3)
        results["sections"][name] = numbers
        _print_rows(comparison_rows(numbers, results["baseline"]["sections"].get(name)
                                    if args.baseline else None))


def _run_profiles(args, results) -> None:
    """The per-system profile of :data:`PROFILE_TARGET` for this tree (and the baseline)."""
    if not have_py_spy():
        raise SystemExit("--profile needs py-spy (pip install py-spy)")
    target = PROFILE_TARGET
    trees = {"this": REPO, **({"baseline": args.baseline} if args.profile_baseline else {})}
    profile = {}
    for label, tree in trees.items():
        numbers, table = profile_target(tree, target, args.out)
        profile[label] = table
        profile[f"{label}_numbers"] = numbers
    results["profiles"][target] = profile
    print(f"== profile: {target} (system | this code" + (" | baseline)" if "baseline" in trees
                                                         else ")"))
    _print_rows(profile_rows(profile["this"], profile.get("baseline")))


@user_errors
def main(argv: list[str] | None = None) -> int:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED)])
    parser.add_argument("--only", default="", help="comma-separated sections (empty: all of "
                        + ", ".join(available_sections()) + ")")
    parser.add_argument("--baseline", type=Path, metavar="DIR",
                        help="a second checkout to measure beside this one, in the same run")
    parser.add_argument("--profile", action="store_true",
                        help="also profile the World 4 one-robot mission per system (py-spy)")
    parser.add_argument("--profile-baseline", action="store_true",
                        help="with --profile and --baseline: profile the baseline's mission too")
    parser.add_argument("--report", type=Path,
                        help="also write the numbers as stamped Markdown (docs/results/NAME.md)")
    args = parser.parse_args(argv)
    check_outputs(args)
    sections = available_sections()
    chosen = [s for s in args.only.split(",") if s] or sections
    unknown = sorted(set(chosen) - set(sections))
    if unknown:
        parser.error(f"unknown section(s) {unknown}; valid: {', '.join(sections)}")
    if args.baseline and not (args.baseline / "diagrams").is_dir():
        parser.error(f"--baseline {args.baseline}: not a checkout of this project")
    args.out.mkdir(parents=True, exist_ok=True)
    results: dict = {
        "format_version": FORMAT_VERSION,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "platform": platform.platform(),
                    "python_reference_s": python_reference_s()},
        "sections": {}, "profiles": {},
    }
    if args.baseline:
        args.baseline = args.baseline.resolve()
        results["baseline"] = {"dir": str(args.baseline),
                               "commit": commit_stamp(args.baseline), "sections": {}}
    print(f"machine: python_reference_s {results['machine']['python_reference_s']} "
          "(a fixed pure-Python loop; lower is faster)")
    _run_sections(chosen, args, results)
    if args.profile:
        _run_profiles(args, results)
    path = args.out / "benchmark.json"
    write_text(path, json.dumps(results, indent=2) + "\n")
    if args.report:
        write_report(args.report, title="Speed benchmarks", body=report_markdown(results),
                     script=__file__, argv=argv)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
