"""What each injected fault costs a mission: explored fraction and time, against the same mission
without the fault.

    python scripts/fault_costs.py --world world3 world4 --robots 1 3 --out out/faults \\
        --jobs 2 --report docs/results/faults.md

For every world and team size, runs the no-fault mission of the seed and one mission per fault of
:data:`FAULTS` (each on robot 1, from ``--fault-time``; the interval faults last
``--fault-duration``), the shipped MAXQ policy deciding, and tabulates per fault: the explored
fraction at the end and its change from the no-fault mission (percentage points), the time to
half and to 90 % coverage and their change (s; "never" when not reached within
``--max-sim-time``), the faulted robot's downtime and incapacity (``metrics.json``'s
``faults``, :mod:`systems.fault_report`), victims found and false tags. Each mission's files
are in ``--out/<world>_<K>robots_<fault>/``; the table is ``--out/fault_costs.csv`` and
``.md`` (rewritten as missions finish), and with ``--report`` the stamped Markdown.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

from diagrams.cli import REQUIRED, common, make_parser, positive_float, user_errors
from diagrams.mission_batch import run_jobs
from diagrams.mission_runner import DEFAULT_POLICY, MissionOptions, mission_scenario, run_mission
from diagrams.preflight import check_policy, writable_dir, writable_file
from diagrams.results_report import markdown_table, write_report
from fileio import UserError, write_csv, write_text
from systems.fault_config import FAULT_KINDS, parse_fault

# kind -> the fault's text form on robot 1 without its time ("{at}" and "{for}" filled in).
FAULTS = {
    "flip": "robot=1 kind=flip at={at}",
    "motor_dead": "robot=1 kind=motor_dead side=both at={at} for={for}",
    "motor_weak": "robot=1 kind=motor_weak side=left at={at} for={for}",
    "scanner_blind": "robot=1 kind=scanner_blind at={at} for={for}",
    "scanner_noisy": "robot=1 kind=scanner_noisy at={at} for={for}",
    "victim_blind": "robot=1 kind=victim_blind at={at} for={for}",
    "victim_noisy": "robot=1 kind=victim_noisy at={at} for={for}",
    "ins_drift": "robot=1 kind=ins_drift at={at} for={for}",
    "comms_drop": "robot=1 kind=comms_drop at={at} for={for}",
    "kill": "robot=1 kind=kill at={at}",
}
assert tuple(FAULTS) == FAULT_KINDS
NONE = "none"
COLUMNS = ("world", "robots", "fault", "explored_pct", "explored_change_pp", "t50_s",
           "t50_change_s", "t90_s", "t90_change_s", "downtime_s", "incapacitated",
           "victims_found", "false_tags", "sim_time_s")


def fault_text(kind: str, at: float, duration: float) -> str:
    """The text form of ``kind`` on robot 1 from ``at`` for ``duration`` (s)."""
    return FAULTS[kind].replace("{at}", f"{at:g}").replace("{for}", f"{duration:g}")


def run_one(world: str, robots: int, kind: str, text: str, seed: int, max_sim_time: float,
            policy: Path, out: Path) -> dict:
    """One mission (``kind`` :data:`NONE`: no fault); its metrics' row fields."""
    scenario = mission_scenario(world=world, robots=robots, seed=seed, max_sim_time=max_sim_time)
    if text:
        scenario = dataclasses.replace(scenario, faults=[parse_fault(text)])
        scenario.validate()
    folder = out / f"{world}_{robots}robots_{kind}"
    run_mission(MissionOptions(scenario=scenario, policy=policy, out=folder,
                                        progress=False))
    return {"world": world, "robots": robots, "fault": kind,
            "metrics": json.loads((folder / "metrics.json").read_text())}


def load_one(world: str, robots: int, kind: str, text: str, seed: int, max_sim_time: float,
             policy: Path, out: Path) -> dict | None:
    """:func:`run_one`'s result from the mission already under ``out`` (None if it is not
    there): for ``--summarize-only``."""
    path = out / f"{world}_{robots}robots_{kind}" / "metrics.json"
    if not path.is_file():
        return None
    return {"world": world, "robots": robots, "fault": kind,
            "metrics": json.loads(path.read_text())}


def _change(value, base):
    if value is None or base is None:
        return None
    return round(value - base, 1)


def rows_of(results: list[dict]) -> list[dict]:
    """The table rows: each mission against the no-fault mission of its world and team."""
    base = {(r["world"], r["robots"]): r["metrics"] for r in results if r["fault"] == NONE}
    rows = []
    for r in results:
        m, b = r["metrics"], base.get((r["world"], r["robots"]))
        cover = m["time_to_coverage_s"]
        record = (m.get("faults") or [{}])[0]
        row = {"world": r["world"], "robots": r["robots"], "fault": r["fault"],
               "explored_pct": round(100 * m["explored_fraction"], 1),
               "explored_change_pp": None if b is None else
               round(100 * (m["explored_fraction"] - b["explored_fraction"]), 1),
               "t50_s": cover["0.5"], "t90_s": cover["0.9"],
               "t50_change_s": None if b is None else _change(cover["0.5"],
                                                              b["time_to_coverage_s"]["0.5"]),
               "t90_change_s": None if b is None else _change(cover["0.9"],
                                                              b["time_to_coverage_s"]["0.9"]),
               "downtime_s": None if record.get("start_s") is None
               else round(record["downtime_s"], 1),
               "incapacitated": record.get("incapacitated") or "",
               "victims_found": f"{m['victims_found']}/{m['victims_total']}",
               "false_tags": m["false_tags"], "sim_time_s": round(m["sim_time_s"], 1)}
        rows.append(row)
    return rows


def _cell(value) -> str:
    return "never" if value is None else str(value)


def table_markdown(rows: list[dict]) -> str:
    """The rows as a Markdown table (None shown as "never", or "-" for the no-fault rows)."""
    unchanged = ("explored_change_pp", "t50_change_s", "t90_change_s", "downtime_s")
    return markdown_table(COLUMNS, [["-" if row["fault"] == NONE and c in unchanged
                                     else _cell(row[c]) for c in COLUMNS] for row in rows]) + "\n"


def write_tables(rows: list[dict], out: Path) -> None:
    write_csv(out / "fault_costs.csv", rows, COLUMNS)
    write_text(out / "fault_costs.md", table_markdown(rows))


def report_body(rows: list[dict], args) -> str:
    faults = args.faults
    lines = [f"Seed {args.seed}; each fault on robot 1 from t = {args.fault_time:g} s (the "
             f"interval faults for {args.fault_duration:g} s); missions of at most "
             f"{args.max_sim_time:g} simulated s; the shipped MAXQ policy. Changes are against the "
             "no-fault mission of the same world, team and seed (pp: percentage points of the "
             "explored fraction; s: time to that coverage, \"never\": not reached). downtime: "
             "from the fault until robot 1 was a cell from where it stood "
             "(systems/fault_report.py). Faults: "
             + ", ".join(f"`{fault_text(k, args.fault_time, args.fault_duration)}`"
                         for k in faults) + ".", "", table_markdown(rows)]
    return "\n".join(lines)


@user_errors
def main(argv=None) -> int:
    p = make_parser(__doc__, parents=[common(world=["world3", "world4"], worlds=True,
                                             robots=[1, 3], teams=True, seed=0, out=REQUIRED,
                                             quiet=True, jobs=2)])
    p.add_argument("--faults", nargs="+", default=list(FAULTS), choices=list(FAULTS),
                   metavar="KIND", help="fault kinds to run (" + ", ".join(FAULTS) + ")")
    p.add_argument("--fault-time", type=positive_float, default=60.0, metavar="T",
                   help="when each fault begins (simulated s)")
    p.add_argument("--fault-duration", type=positive_float, default=120.0, metavar="D",
                   help="how long the interval faults last (s)")
    p.add_argument("--max-sim-time", type=positive_float, default=600.0, metavar="T",
                   help="time limit per mission (simulated seconds)")
    p.add_argument("--policy", type=Path, default=DEFAULT_POLICY,
                   help="policy file of scripts/train_maxq.py")
    p.add_argument("--report", type=Path,
                   help="also write the table as stamped Markdown (docs/results/NAME.md)")
    p.add_argument("--summarize-only", action="store_true",
                   help="run nothing; rebuild the table from the missions under --out")
    args = p.parse_args(argv)
    writable_dir(args.out, "--out")
    if args.report is not None:
        writable_file(args.report, "--report")
    check_policy(args.policy, "maxq", "--policy")
    jobs = [(w, k, kind, fault_text(kind, args.fault_time, args.fault_duration)
             if kind != NONE else "", args.seed, args.max_sim_time, args.policy, args.out)
            for w in args.world for k in args.robots for kind in (NONE, *args.faults)]
    done = {}

    def partial(i, result):  # a batch cut short keeps the rows it measured
        done[i] = result
        write_tables(rows_of([done[j] for j in sorted(done)]), args.out)

    if args.summarize_only:
        results = [r for r in (load_one(*j) for j in jobs) if r is not None]
        if not results:
            raise UserError("--summarize-only", f"no missions under {args.out} (run them first)")
    else:
        results = run_jobs(run_one, jobs, jobs=args.jobs, desc="fault costs",
                           progress=not args.quiet, on_result=partial)
    rows = rows_of(results)
    write_tables(rows, args.out)
    if args.report:
        write_report(args.report, title="What each injected fault costs a mission",
                     body=report_body(rows, args), script=__file__, argv=argv)
    print((args.out / "fault_costs.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
