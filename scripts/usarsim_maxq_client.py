"""The MAXQ mission as a separate Gamebots client: the thesis's architecture (Figure 8) end to end.

    python scripts/usarsim_server.py --world world3 --lockstep 1 --rate 0 --pump-period 0.02 \\
        --ins-period 0.02 --sensor-period 0.04 --port 3000 &
    python scripts/usarsim_maxq_client.py --world world3 --port 3000 --out out/socket_mission

Connects to a running ``scripts/usarsim_server.py`` on 127.0.0.1, INITs each robot of the
scenario at its world start (one connection per robot, ``{Name robot<k>}``), and runs the
mission diagram (MaxqExecutive, FrontierMap, per robot MoveController, ScanAssembler,
TerrainCategorizer; the MissionMonitor) on the server's INS, RangeScanner and VictSensor
messages, sending the move controllers' wheel speeds as DRIVE (:mod:`diagrams.socket_client`).
The scenario flags are ``scripts/run_mission.py``'s (same defaults: World 3, one robot, the
shipped policy, seed 0, 1500 s); the server must serve the same world. It writes
``metrics.json``, ``timeseries.csv`` and ``explored.png`` into ``--out`` as run_mission.py does;
GroundTruth messages feed only those metrics, and no collisions reach the wire (0).

By default the client holds the server's clock (``SYNC``, our extension: start the server with
``--lockstep N`` for N robots); ``--no-lockstep`` follows a real-time server's stamps instead.
The server's sensor periods must fit the move controller: ``--pump-period 0.02 --ins-period
0.02`` (its 50 Hz loop) and ``--sensor-period 0.04`` (a scanner message per 0.4 deg of the 10
deg/s scan sweep). ``scripts/usarsim_maxq_mission.py`` runs both processes and compares.
"""

import json
import sys

from diagrams.cli import port_number, positive_float, user_errors
from diagrams.preflight import check_policy, writable_dir
from diagrams.socket_client import SocketMissionClient
from fileio import UserError
from scripts import run_mission


def parser():
    p = run_mission.parser(__doc__)
    p.add_argument("--port", type=port_number, default=3000, help="the server's TCP port on 127.0.0.1")
    p.add_argument("--no-lockstep", action="store_true",
                   help="do not hold the server's clock (a real-time server)")
    p.add_argument("--timeout", type=positive_float, default=120.0,
                   help="the longest wait for the server (s of wall clock)")
    return p


@user_errors
def main(argv=None) -> int:
    args = parser().parse_args(argv)
    options = run_mission.options_of(args)
    if options.html is not None or options.scenario.meshcat:
        raise UserError("--html / --meshcat", "the scene is in the server's process (run it "
                        "with --meshcat)")
    writable_dir(args.out, "--out")
    if options.method != "frontier":
        check_policy(options.policy, options.method, "--policy")
    try:
        client = SocketMissionClient(("127.0.0.1", args.port), options,
                                     lockstep=not args.no_lockstep, timeout=args.timeout)
        result = client.run()
    except (OSError, TimeoutError) as e:  # no server, or it went away
        raise UserError(f"127.0.0.1:{args.port}", f"the server: {e}") from e
    m = result.metrics
    print(json.dumps({k: m[k] for k in run_mission.PRINTED}, indent=2))
    for name, path in result.paths.items():
        print(f"wrote {name}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
