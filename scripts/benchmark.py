"""Speed benchmarks of the project, measured in one run and written to ``DIR/benchmark.json``.

Each section is a module ``scripts/benchmarks/<name>.py`` with ``run(out_dir) -> dict``; this
script runs the requested sections (all by default), prints their numbers and merges them into
one JSON file (written atomically, with a format version). Machines are noisy: compare the
ratios printed within one run, not absolute numbers across machines.

``--report FILE.md`` also writes the numbers as stamped Markdown (:mod:`diagrams.results_report`);
unlike the other reports it cannot repeat exactly: every number in it is a timing.

Usage:
    python scripts/benchmark.py --out DIR [--only physics,sensors,maxq,usar,mission]
        [--report FILE.md]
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

from diagrams.results_report import markdown_table, write_report
from fileio import write_text
from diagrams.cli import REQUIRED, common, make_parser, user_errors
from diagrams.preflight import check_outputs

HERE = Path(__file__).resolve().parent
FORMAT_VERSION = 1


def available_sections() -> list[str]:
    return sorted(m.name for m in pkgutil.iter_modules([str(HERE / "benchmarks")]))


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


def report_markdown(results: dict) -> str:
    """The ``--report`` body: the machine, then one table per section of ``benchmark.json``.
    Unlike the other reports these numbers are timings: a rerun differs in every one of them."""
    m = results["machine"]
    lines = [f"Timings: a rerun gives other numbers. Machine: {m['cpus']} cpus, python "
             f"{m['python']}, python_reference_s {m['python_reference_s']} (a fixed "
             "pure-Python loop; lower is faster)."]
    for name, numbers in results["sections"].items():
        lines += ["", f"## {name}", "", markdown_table(("quantity", "value"),
                                                        list(numbers.items()))]
    return "\n".join(lines) + "\n"


@user_errors
def main(argv: list[str] | None = None) -> int:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED)])
    parser.add_argument("--only", default="", help="comma-separated sections (empty: all of "
                        + ", ".join(available_sections()) + ")")
    parser.add_argument("--report", type=Path,
                        help="also write the numbers as stamped Markdown (docs/results/NAME.md)")
    args = parser.parse_args(argv)
    check_outputs(args)
    sections = available_sections()
    chosen = [s for s in args.only.split(",") if s] or sections
    unknown = sorted(set(chosen) - set(sections))
    if unknown:
        parser.error(f"unknown section(s) {unknown}; valid: {', '.join(sections)}")
    args.out.mkdir(parents=True, exist_ok=True)
    sys.path.insert(0, str(HERE))
    results: dict = {
        "format_version": FORMAT_VERSION,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "platform": platform.platform(),
                    "python_reference_s": python_reference_s()},
        "sections": {},
    }
    print(f"machine: python_reference_s {results['machine']['python_reference_s']} "
          "(a fixed pure-Python loop; lower is faster)")
    for name in chosen:
        module = importlib.import_module(f"benchmarks.{name}")
        print(f"== {name}")
        start = time.perf_counter()
        numbers = module.run(args.out)
        numbers["section_wall_time_s"] = round(time.perf_counter() - start, 3)
        results["sections"][name] = numbers
        for key, value in numbers.items():
            print(f"   {key}: {value}")
    path = args.out / "benchmark.json"
    write_text(path, json.dumps(results, indent=2) + "\n")
    if args.report:
        write_report(args.report, title="Speed benchmarks", body=report_markdown(results),
                     script=__file__, argv=argv)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
