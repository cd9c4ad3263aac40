"""A USARSim Gamebots server on a world: USARSim-era clients drive the Drake P3ATs over TCP.

    python scripts/usarsim_server.py --world world3                 # port 3000, real time
    python scripts/usarsim_server.py --world world3 --port 3001 --rate 4 --meshcat
    python scripts/usarsim_server.py --world world3 --record out/session.jsonl
    python scripts/usarsim_server.py --world world3 --replay out/session.jsonl --rate 0
    python scripts/usarsim_server.py --world world3 --lockstep 1 --rate 0 --pump-period 0.02 \
        --sensor-period 0.04 --ins-period 0.02      # what scripts/usarsim_maxq_client.py needs

Builds :func:`diagrams.gamebots.MakeGamebotsDiagram` (the world, a pool of ``--pool`` P3ATs
parked off the world, their sensors, the :class:`systems.gamebots.system.GamebotsServer`),
listens on 127.0.0.1 only and prints the address, then runs in real time (``--rate`` is the
real-time factor; 0 runs as fast as possible) until Ctrl-C, SIGTERM or ``--max-sim-time``. A
client connects, reads the ``NFO`` greeting, sends ``INIT {ClassName USARBot.P3AT} {Start Start1}`` and
``DRIVE {Left l} {Right r}``; see ``docs/usarsim_protocol.md``. ``--record`` writes every
received event with its simulated time; ``--replay`` runs such a log instead of the socket (and
prints what the server sent), giving the same trajectories. ``--lockstep N`` (our protocol
extension, ``docs/usarsim_protocol.md``) waits for N clients to opt in with ``SYNC`` and then
advances only as fast as they answer its ``SYNC`` at every pump: a reproducible session.
``--pump-period`` and the ``--*-period`` flags set how often commands are read and sensor
messages sent (simulated seconds; USARSim's ``ScanInterval`` of each sensor).
"""

import argparse
import dataclasses
import signal
import sys
from pathlib import Path

from diagrams.cli import (common, make_parser, non_negative_float, port_number, team_size,
                          user_errors)
from diagrams.preflight import writable_file
from fileio import UserError
from diagrams.gamebots import GamebotsRunner, MakeGamebotsDiagram
from diagrams.scenario import load_scenario
from systems.gamebots.lockstep import LockstepLink
from systems.gamebots.replay import RecordingLink, ReplayLink, load_log
from systems.gamebots.server import GamebotsListener
from systems.gamebots.system import GamebotsConfig


def _parser() -> argparse.ArgumentParser:
    p = make_parser(__doc__, parents=[common(world="world3", seed=0)])
    p.add_argument("--port", type=port_number, default=3000, help="TCP port on 127.0.0.1")
    p.add_argument("--rate", type=non_negative_float, default=1.0,
                   help="target real-time rate (1 = wall clock, 0 = as fast as possible)")
    p.add_argument("--pool", type=team_size, default=4, help="P3ATs available to INIT (1..9)")
    p.add_argument("--max-sim-time", type=non_negative_float, default=0.0,
                   help="stop after this many simulated seconds (0 = until Ctrl-C)")
    p.add_argument("--meshcat", action="store_true", help="draw the robots in Meshcat")
    p.add_argument("--record", type=Path, help="write the received events (JSON lines) here")
    p.add_argument("--replay", type=Path, help="replay a recorded log instead of listening")
    p.add_argument("--lockstep", type=int, default=0, metavar="N",
                   help="wait for N clients to opt in with SYNC, then step only as they answer "
                        "(0 = off)")
    defaults = GamebotsConfig()
    for flag, field in (("--pump-period", "pump_period"), ("--ins-period", "ins_period"),
                        ("--ground-truth-period", "ground_truth_period"),
                        ("--sensor-period", "range_scanner_period"),
                        ("--victim-period", "victim_sensor_period"),
                        ("--status-period", "status_period")):
        p.add_argument(flag, dest=field, type=float, default=getattr(defaults, field),
                       help=f"simulated s (default {getattr(defaults, field):g})")
    return p


def _config(args) -> GamebotsConfig:
    return GamebotsConfig(**{f.name: getattr(args, f.name)
                             for f in dataclasses.fields(GamebotsConfig)})


def _stop(signum, frame):
    raise KeyboardInterrupt  # SIGTERM stops the server as Ctrl-C does


@user_errors
def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.replay is not None and not args.replay.is_file():
        raise UserError("--replay", f"{args.replay}: no such session log")
    if args.record is not None:
        writable_file(args.record, "--record")
    scenario = load_scenario(scenario_text=f"{{random_seed: {int(args.seed)}}}")
    if args.replay is not None:
        link = ReplayLink(load_log(args.replay))
    else:
        try:
            link = GamebotsListener(args.port)
        except OSError as e:
            print(f"usarsim_server.py: error: cannot listen on 127.0.0.1:{args.port}: {e}",
                  file=sys.stderr)
            return 2
        if args.lockstep > 0:
            link = LockstepLink(link, first_clients=args.lockstep)
        if args.record is not None:
            args.record.parent.mkdir(parents=True, exist_ok=True)
            link = RecordingLink(link, args.record)
    try:
        gamebots = MakeGamebotsDiagram(world=args.world, link=link, pool_size=args.pool,
                                       scenario=scenario, config=_config(args),
                                       use_meshcat=args.meshcat)
    except ValueError as e:
        link.close()
        print(f"usarsim_server.py: error: {e}", file=sys.stderr)
        return 2
    runner = GamebotsRunner(gamebots, realtime_rate=args.rate)
    if args.replay is None:
        host, port = link.address
        print(f"Gamebots server for {gamebots.spec.name} listening on {host}:{port} "
              f"({args.pool} P3ATs; starts "
              f"{', '.join(tag for tag, _, _ in gamebots.info.starts)})", flush=True)
    if gamebots.meshcat is not None:
        print(f"Meshcat: {gamebots.meshcat.web_url()}", flush=True)
    limit = args.max_sim_time if args.max_sim_time > 0 else float("inf")
    stop = (lambda: link.done) if args.replay is not None and limit == float("inf") else None
    signal.signal(signal.SIGTERM, _stop)
    try:
        while runner.context.get_time() < limit and not (stop is not None and stop()):
            runner.step()
    except KeyboardInterrupt:
        pass
    finally:
        link.close()
    if args.replay is not None:
        for client, text in link.sent:
            print(f"{client} {text}", end="")
    print(f"stopped at simulated time {runner.context.get_time():.3f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
