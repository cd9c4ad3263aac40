"""A MAXQ-driven P3AT team exploring a world in 3D: the mission diagram end to end.

    python scripts/run_mission.py                      # World 3, one robot, the shipped policy
    python scripts/run_mission.py --world world4 --robots 3 --out out/w4_team
    python scripts/run_mission.py --mode semi-autonomous --html out/mission/replay.html

Builds the mission diagram (P3AT plant on the world's SDF; per robot INS, move controller,
rotating scanners, terrain categorizer, victim sensor; the team's FrontierMap; the
MaxqExecutive running the trained USAR hierarchy and learning online; the MissionMonitor), runs
it until every robot's mission is over or ``--max-sim-time`` passes, prints a progress bar in
simulated time and the metrics, and writes ``metrics.json``, ``timeseries.csv`` and
``explored.png`` (Figure 18 style) into ``--out``. ``--meshcat`` serves the scene on
localhost while it runs; ``--html FILE`` saves a self-contained replay.

The shipped policy ``policies/usar_maxq.npz`` is made by ``python scripts/train_maxq.py
--maps 100 --trials 500 --robots 1 --seed 0 --out policies/usar_maxq.npz``.
"""

import argparse
import json
import sys
from pathlib import Path

from diagrams.mission_runner import DEFAULT_POLICY, MissionOptions, run_mission

PRINTED = ("explored_fraction", "victims_found", "victims_total", "false_tags", "collisions",
           "incapacitations", "stuck_at_end", "human_requests", "sim_time_s", "wall_time_s",
           "real_time_factor", "finished")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--world", default="world3", help="world1..world4 or a world-spec file")
    p.add_argument("--robots", type=int, default=1)
    p.add_argument("--mode", default="autonomous", choices=("autonomous", "semi-autonomous"))
    p.add_argument("--policy", type=Path, default=DEFAULT_POLICY,
                   help="policy file of scripts/train_maxq.py")
    p.add_argument("--untrained", action="store_true", help="start from empty tables")
    p.add_argument("--no-learn", action="store_true", help="no online MAXQ-Q updates")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--max-sim-time", type=float, default=1500.0, help="simulated seconds")
    p.add_argument("--meshcat", action="store_true", help="draw in a localhost Meshcat")
    p.add_argument("--html", type=Path, help="save a self-contained Meshcat replay here")
    p.add_argument("--out", type=Path, default=Path("out/mission"))
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    options = MissionOptions(
        world=args.world, robots=args.robots, mode=args.mode,
        policy=None if args.untrained else args.policy, seed=args.seed,
        max_sim_time=args.max_sim_time, learn=not args.no_learn, out=args.out,
        meshcat=args.meshcat, html=args.html, progress=not args.quiet)
    try:
        result = run_mission(options)
    except (ValueError, FileNotFoundError) as e:
        print(f"run_mission.py: error: {e}", file=sys.stderr)
        return 2
    m = result.metrics
    print(json.dumps({k: m[k] for k in PRINTED}, indent=2))
    for name, path in result.paths.items():
        print(f"wrote {name}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
