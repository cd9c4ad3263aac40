"""The over-the-socket MAXQ mission beside the in-diagram one: server and client as two processes.

    python scripts/usarsim_maxq_mission.py --world world3 --seed 0 --out out/usarsim_maxq \\
        --report docs/results/usarsim_maxq.md

Runs the same mission twice and writes both ``metrics.json`` side by side in a table:

1. in this process, the in-diagram mission (``scripts/run_mission.py``'s
   :func:`diagrams.mission_runner.run_mission`: World 3, the shipped policy, the seed) into
   ``OUT/in_diagram``;
2. a ``scripts/usarsim_server.py`` process on the world (``--lockstep N --rate 0``, the seed for
   its sensor noise, the sensor periods :data:`SERVER_RATES`) and a
   ``scripts/usarsim_maxq_client.py`` process driving it over 127.0.0.1 with the same scenario,
   into ``OUT/socket`` (the server's port is picked free and read off its first line).

``--report FILE.md`` writes the table (simulated numbers only: no wall time) as stamped Markdown
(:mod:`diagrams.results_report`). ``--max-sim-time`` shortens both missions (the scenario's
1500 s by default; both end when the executive's mission is done). ``--summarize-only``
rebuilds the table from the two ``metrics.json`` already under ``--out``, running nothing.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

from diagrams.cli import common, make_parser, positive_float, user_errors
from diagrams.mission_runner import DEFAULT_POLICY, MissionOptions, mission_scenario, run_mission
from diagrams.preflight import check_policy, writable_dir, writable_file
from diagrams.results_report import markdown_table, write_report

REPO = Path(__file__).resolve().parents[1]
# The server's rates for the client's loops: commands and INS at the move controller's 50 Hz,
# a scanner message per 0.04 s (0.4 deg of the 10 deg/s scan sweep), the victim sensor's 1 s.
SERVER_RATES = ("--pump-period", "0.02", "--ins-period", "0.02", "--sensor-period", "0.04",
                "--victim-period", "1.0")


def _env() -> dict:
    return dict(os.environ, PYTHONPATH=str(REPO))


def start_server(world: str, *, seed: int, robots: int, extra=()) -> tuple:
    """A lockstep ``usarsim_server.py`` process on ``world`` (a free port); returns (process,
    port) once it listens. The caller stops it (:func:`stop_server`)."""
    proc = subprocess.Popen(
        [sys.executable, str(REPO / "scripts" / "usarsim_server.py"), "--world", world,
         "--seed", str(seed), "--port", "0", "--rate", "0", "--lockstep", str(robots),
         "--pool", str(max(robots, 1)), *SERVER_RATES, *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(), cwd=REPO)
    line = proc.stdout.readline()
    match = re.search(r"listening on 127\.0\.0\.1:(\d+)", line)
    if not match:
        proc.kill()
        raise RuntimeError(f"usarsim_server.py did not start: {line!r} {proc.stderr.read()}")
    return proc, int(match.group(1))


def stop_server(proc, timeout: float = 60.0) -> int:
    """Stops a server process (SIGTERM, its orderly stop; then kill); returns its exit
    code."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def run_client(port: int, out: Path, *, world: str, seed: int, robots: int,
               max_sim_time: float | None, policy: Path, timeout: float = 3600.0) -> dict:
    """Runs ``usarsim_maxq_client.py`` against the server on ``port``; returns its
    metrics.json (RuntimeError with its stderr when it fails)."""
    args = [sys.executable, str(REPO / "scripts" / "usarsim_maxq_client.py"), "--world", world,
            "--seed", str(seed), "--robots", str(robots), "--port", str(port), "--out",
            str(out), "--policy", str(policy), "--quiet"]
    if max_sim_time is not None:
        args += ["--max-sim-time", str(max_sim_time)]
    done = subprocess.run(args, capture_output=True, text=True, env=_env(), cwd=REPO,
                          timeout=timeout)
    if done.returncode != 0:
        raise RuntimeError(f"usarsim_maxq_client.py failed ({done.returncode}): "
                           f"{done.stderr[-2000:]}")
    return json.loads((Path(out) / "metrics.json").read_text())


def socket_mission(out: Path, *, world: str, seed: int, robots: int,
                   max_sim_time: float | None, policy: Path) -> dict:
    """Server and client as two processes; the client's metrics."""
    server, port = start_server(world, seed=seed, robots=robots)
    try:
        return run_client(port, out, world=world, seed=seed, robots=robots,
                          max_sim_time=max_sim_time, policy=policy)
    finally:
        stop_server(server)


# ---- the table -------------------------------------------------------------------------------
def _executive_totals(metrics: dict) -> dict:
    totals = {"decisions": 0, "primitives": 0, "scans": 0}
    for run in metrics["executive"].values():
        totals["decisions"] += int(run["decisions"])
        totals["primitives"] += int(run["primitives"])
        totals["scans"] += int(run["time_by_primitive"].get("SCAN", [0])[0])
    return totals


def _row_values(m: dict) -> list:
    t = _executive_totals(m)
    cover = m.get("time_to_coverage_s", {})
    full = cover.get("1")
    if full is None and m["explored_fraction"] >= 1.0 - 1e-9:
        full = f"<= {m['sim_time_s']:.1f}"  # reached after the last 1 s sample of the series
    return [f"{100 * m['explored_fraction']:.1f}", f"{m['victims_found']}/{m['victims_total']}",
            m["false_tags"], f"{m['sim_time_s']:.1f}", m["finished"], cover.get("0.9"), full,
            t["decisions"], t["primitives"], t["scans"], m["incapacitations"], m["collisions"]]


HEADER = ("mission", "explored %", "victims", "false tags", "mission time (s)", "finished",
          "time to 90 % (s)", "time to 100 % (s)", "decisions", "primitives", "scans",
          "incapacitations", "collisions")


def report_markdown(in_diagram: dict, socket: dict, *, world: str, seed: int,
                    robots: int) -> str:
    """The report body: the two missions' metrics in one table, and what differs and why."""
    table = markdown_table(HEADER, [["in-diagram", *_row_values(in_diagram)],
                                    ["over the socket", *_row_values(socket)]])
    a, b = _executive_totals(in_diagram), _executive_totals(socket)
    delta = socket["sim_time_s"] - in_diagram["sim_time_s"]
    return f"""{world}, {robots} robot(s), seed {seed}, the shipped MAXQ policy learning online.

{table}

Over the socket minus in the diagram: {delta:+.1f} s of mission time,
{b['decisions'] - a['decisions']:+d} decisions, {b['primitives'] - a['primitives']:+d} primitives,
{b['scans'] - a['scans']:+d} scans.
A time to 100 % of "<= t" was reached after the last sample of the 1 s time series, by the
mission's end t.

The socket mission's server runs the plant and the sensors:

    python scripts/usarsim_server.py --world {world} --seed {seed} --lockstep {robots} --rate 0 \\
        {' '.join(SERVER_RATES)}

and the client process (`scripts/usarsim_maxq_client.py`) runs the executive, the FrontierMap,
the move controllers, the scan assemblers and the categorizers on its INS, RangeScanner and
VictSensor messages (GroundTruth only for the metrics) and answers with DRIVE. In lockstep the
same command gives the same numbers. Why they differ from the in-diagram mission:

- **collisions**: no contact reaches the wire (USARSim's Touch sensor is not served), so the
  client counts none; the robots still touch walls in the server's plant (the in-diagram count
  is the one to read).
- **noise streams**: the server's INS restarts at the spawn pose (at its first pump after the
  INIT, 0.02 s) and its scanners and victim sensor render on the server's schedule (every
  0.04 s and 1 s while the robot is in the world, not only during sweeps), so their noise draws
  differ from the in-diagram mission's.
- **what the wire rounds**: ranges to 1 cm (USARSim's two decimals; +-0.5 cm on a plane fit's
  points), INS positions to 1 mm and angles to 1e-4 rad, victim positions to 1 mm and
  certainties to 0.01.
- **latency**: a scan capture takes the scanners' last message (up to 0.04 s, 0.4 deg of the
  sweep, old) tagged with the INS pose of its instant; DRIVE takes effect at the next pump
  (0.02 s), as the move controller's 50 Hz update does in the diagram. The client's clock
  starts at the robots' first INS message, 0.04 s after the server's.
"""


def _parser():
    p = make_parser(__doc__, parents=[common(world="world3", seed=0, robots=1,
                                             out=Path("out/usarsim_maxq"), quiet=True)])
    p.add_argument("--max-sim-time", type=positive_float, default=None, metavar="T",
                   help="time limit of both missions (simulated s; default the scenario's)")
    p.add_argument("--policy", type=Path, default=DEFAULT_POLICY, help="MAXQ policy file")
    p.add_argument("--report", type=Path, metavar="FILE.md",
                   help="also write the table as stamped Markdown")
    p.add_argument("--summarize-only", action="store_true",
                   help="rebuild the table from the missions under --out, running nothing")
    return p


@user_errors
def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    out = writable_dir(args.out, "--out")
    if args.report is not None:
        writable_file(args.report, "--report")
    if not args.summarize_only:
        check_policy(args.policy, "maxq", "--policy")
    scenario = mission_scenario(world=args.world, robots=args.robots, seed=args.seed,
                                max_sim_time=args.max_sim_time)
    if not args.summarize_only:
        run_mission(MissionOptions(scenario=scenario, policy=args.policy,
                                   out=out / "in_diagram", progress=not args.quiet))
        socket_mission(out / "socket", world=args.world, seed=args.seed, robots=args.robots,
                       max_sim_time=args.max_sim_time, policy=args.policy)
    metrics = [json.loads((out / part / "metrics.json").read_text())
               for part in ("in_diagram", "socket")]
    body = report_markdown(*metrics, world=args.world, seed=args.seed, robots=args.robots)
    print(body)
    if args.report is not None:
        write_report(args.report, title="The MAXQ mission over the Gamebots socket beside the "
                     "in-diagram mission", body=body, script=__file__, argv=argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
