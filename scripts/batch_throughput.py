"""Wall time and missions per core-hour of a small batch on each backend, and whether the
backends' results are the same.

    python scripts/batch_throughput.py --out out/throughput                   # table7, world1 s0-3
    python scripts/batch_throughput.py --batch evaluate --out out/throughput  # 20 cell-level maps

Runs one batch command (``--batch``: ``table7`` is ``scripts/table7.py --world world1 --configs
1-auto --seeds 0-3``, four 3D missions; ``evaluate`` is ``scripts/evaluate.py --maps 20`` with
both shipped policies, 160 cell-level missions) once per backend of ``--runs`` (``local`` with
``--jobs`` processes, ``ray`` on a local cluster of ``--jobs`` CPUs started by the command, and
``ray@ADDR`` on a running cluster), each as a child process into ``DIR/<run>/``. Per run it
measures the wall time, the CPU time of the child's process tree (``tree_cpu_s``: what the kernel
accounts to reaped descendants, which leaves out Ray's workers) and the CPU seconds the missions
took on their workers (``mission_cpu_s``, summed from the batch state file: the same measure on
every backend), and gives missions per core-hour (missions over wall hours times ``--jobs``
cores) and per mission CPU-hour. Every run's mission files and tables, wall-time
figures removed (:func:`untimed_files`), must equal the first run's: ``"same_as_first"``.

Writes ``DIR/throughput.json`` and, with ``--report FILE.md``, the table as Markdown. Every
number but the missions and ``same_as_first`` is a timing: it changes from run to run and with
the machine's load (the load average is recorded), so the report is not repeatable.
"""

from __future__ import annotations

import csv
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

from diagrams.cli import REQUIRED, common, make_parser, user_errors
from diagrams.preflight import writable_dir, writable_file
from diagrams.results_report import markdown_table, write_report
from fileio import UserError, write_text

REPO = Path(__file__).resolve().parents[1]
UNTIMED = ("wall_time_s", "real_time_factor")
BATCHES = {
    "table7": (["scripts/table7.py", "--world", "world1", "--configs", "1-auto", "--seeds",
                "0-3"], 4),
    "evaluate": (["scripts/evaluate.py", "--maps", "20", "--seed", "0", "--policy",
                  "policies/usar_maxq.npz", "--flat-policy", "policies/usar_flat_q.npz"], 160),
}


def untimed_files(folder: Path) -> dict:
    """Every output under ``folder`` (relative path -> content) without its wall-time figures:
    JSON files without :data:`UNTIMED` keys (at any depth), CSV files as rows without those
    columns, other files as bytes; the batch state file and Markdown tables (which show the
    real-time factor) left out."""
    def strip(v):
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items() if k not in UNTIMED}
        return [strip(x) for x in v] if isinstance(v, list) else v

    files = {}
    for path in sorted(Path(folder).rglob("*")):
        rel = path.relative_to(folder).as_posix()
        if not path.is_file() or path.name.startswith("batch_state") or path.suffix == ".md":
            continue
        if path.suffix == ".json":
            files[rel] = strip(json.loads(path.read_text()))
        elif path.suffix == ".csv":
            with open(path, newline="") as f:
                files[rel] = [strip(r) for r in csv.DictReader(f)]
        else:
            files[rel] = path.read_bytes()
    return files


def backend_flags(run: str, jobs: int) -> list[str]:
    """The batch flags of a ``--runs`` item."""
    if run == "local":
        return ["--backend", "local", "--jobs", str(jobs)]
    if run == "ray":
        return ["--backend", "ray", "--jobs", str(jobs)]
    if run.startswith("ray@"):
        return ["--backend", "ray", "--ray-address", run[4:], "--jobs", str(jobs)]
    raise ValueError(f"--runs item {run!r}: expected local, ray or ray@ADDRESS")


def measure(command: list[str], out: Path) -> dict:
    """Runs ``command`` (a script and its arguments) with ``--out out --quiet`` as a child
    process: its wall, process-tree CPU and missions' CPU seconds (see the module docstring)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([sys.executable, *command, "--out", str(out), "--quiet"], cwd=REPO,
                   check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    states = [json.loads(p.read_text()) for p in Path(out).glob("batch_state*.json")]
    mission_cpu = sum(j.get("cpu_s") or 0.0 for s in states for j in s["jobs"].values())
    return {"wall_s": round(wall, 1), "tree_cpu_s": round(cpu, 1),
            "mission_cpu_s": round(mission_cpu, 1)}


@user_errors
def main(argv=None) -> int:
    p = make_parser(__doc__, parents=[common(out=REQUIRED, jobs=2)])
    p.add_argument("--batch", choices=list(BATCHES), default="table7", help="the batch to time")
    p.add_argument("--runs", nargs="+", default=["local", "ray"], metavar="RUN",
                   help="backends to time: local, ray (a local cluster) or ray@ADDRESS")
    p.add_argument("--report", type=Path, help="also write the table as Markdown")
    args = p.parse_args(argv)
    bad = [r for r in args.runs if r not in ("local", "ray") and not r.startswith("ray@")]
    if bad:
        raise UserError("--runs", f"{bad[0]!r}: expected local, ray or ray@ADDRESS")
    writable_dir(args.out, "--out")
    if args.report is not None:
        writable_file(args.report, "--report")
    command, missions = BATCHES[args.batch]
    rows, first = [], None
    for run in args.runs:
        folder = args.out / run.replace("@", "_").replace(":", "_")
        load = os.getloadavg()[0]
        row = {"run": run, "jobs": args.jobs, "missions": missions, "load_before": round(load, 1),
               **measure(command + backend_flags(run, args.jobs), folder)}
        files = untimed_files(folder)
        first = files if first is None else first
        row["same_as_first"] = files == first
        row["missions_per_core_hour"] = round(missions / (row["wall_s"] / 3600 * args.jobs), 1)
        row["missions_per_mission_cpu_hour"] = round(missions / (row["mission_cpu_s"] / 3600), 1)
        rows.append(row)
        print(json.dumps(row))
    write_text(args.out / "throughput.json", json.dumps({"batch": args.batch, "command": command,
                                                         "rows": rows}, indent=2) + "\n")
    if args.report:
        header = list(rows[0])
        body = (f"`python {' '.join(command)}` ({missions} missions) per backend, on "
                f"{os.cpu_count()} cores; timings depend on the machine's load.\n\n"
                + markdown_table(header, [[r[h] for h in header] for r in rows]) + "\n")
        write_report(args.report, title=f"Batch throughput: {args.batch}", body=body,
                     script=__file__, argv=argv)
    return 0 if all(r["same_as_first"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
