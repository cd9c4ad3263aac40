"""A MAXQ-driven P3AT team exploring a world in 3D: the mission diagram end to end.

    python scripts/run_mission.py                      # World 3, one robot, the shipped policy
    python scripts/run_mission.py --world world4 --robots 3 --out out/w4_team
    python scripts/run_mission.py --mode semi-autonomous --html out/mission/replay.html
    python scripts/run_mission.py --method frontier      # the greedy frontier baseline drives
    python scripts/run_mission.py --fault "robot=1 kind=scanner_blind at=30 for=20"

Builds the mission diagram (P3AT plant on the world's SDF; per robot INS, move controller,
rotating scanners, terrain categorizer, victim sensor; the team's FrontierMap; the
MaxqExecutive running the trained USAR hierarchy and learning online; the MissionMonitor), runs
it until every robot's mission is over or ``--max-sim-time`` passes, prints a progress bar in
simulated time and the metrics, and writes ``metrics.json``, ``timeseries.csv`` and
``explored.png`` (Figure 18 style) into ``--out``, as one set: a killed run leaves the previous
run's files, never some of each (``fileio.output_set``), and a file that cannot be written (a
figure, an ``--html`` path) is reported with exit status 1 while the others are still written.
``--meshcat`` serves the scene on localhost while it runs; ``--html FILE`` saves a
self-contained replay (a member of the set). Every input (the scenario, the world, the policy) is checked and ``--out`` / ``--html`` are
proved writable before the mission is built; a mistake is an error naming the file or flag
(exit status 2).

The shipped policy ``policies/usar_maxq.npz`` is made by ``python scripts/train_maxq.py
--maps 100 --trials 500 --robots 1 --seed 0 --out policies``.
"""

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from diagrams.cli import common, make_parser, positive_float, user_errors
from diagrams.mission_runner import (DEFAULT_FLAT_POLICY, DEFAULT_POLICY, DEFAULT_SCENARIO,
                                     METHODS, MissionOptions, mission_scenario, run_mission)
from diagrams.preflight import check_policy, writable_dir, writable_file
from diagrams.scenario import SCENARIOS_FILE, load_scenario
from systems.fault_config import FAULT_KINDS, FAULT_TRIGGERS, parse_fault
from fileio import UserError
from worlds.headings import HEADINGS

PRINTED = ("explored_fraction", "victims_found", "victims_total", "false_tags", "collisions",
           "incapacitations", "stuck_at_end", "human_requests", "sim_time_s", "wall_time_s",
           "real_time_factor", "finished")
GIVEN = argparse.SUPPRESS  # a scenario shorthand: overrides the scenario only when given


def parser(doc: str = __doc__) -> argparse.ArgumentParser:
    """The command line: a scenario (file and name, YAML overrides) and its shorthand flags
    (``doc``: the description, for a script that extends this command line)."""
    p = make_parser(doc, parents=[common(world=GIVEN, robots=GIVEN, mode=GIVEN, seed=GIVEN,
                                             out=Path("out/mission"), quiet=True,
                                             allow_unreachable=True)])
    p.epilog = ("--world, --robots, --heading, --mode, --seed, --max-sim-time, --no-learn and "
                "--meshcat are shorthand for fields of the scenario: given, they override it.")
    p.add_argument("--scenario", type=Path, default=SCENARIOS_FILE, metavar="FILE",
                   help="scenario file (YAML; see diagrams/scenario.py)")
    p.add_argument("--name", default=DEFAULT_SCENARIO,
                   help="the scenario of --scenario to run (a top-level key of the file)")
    p.add_argument("--scenario-text", default="{}", metavar="YAML",
                   help="YAML overrides of the scenario, e.g. '{executive: {learn: false}}'")
    p.add_argument("--heading", default=GIVEN, choices=HEADINGS,
                   help="every robot's start heading (overrides the scenario)")
    p.add_argument("--max-sim-time", type=positive_float, default=GIVEN, metavar="T",
                   help="time limit in simulated seconds (the scenario's "
                        "simulation_duration)")
    p.add_argument("--no-learn", action="store_true", default=GIVEN,
                   help="no online MAXQ-Q updates (the scenario's executive.learn)")
    p.add_argument("--meshcat", action="store_true", default=GIVEN,
                   help="draw in a localhost Meshcat (the scenario's meshcat)")
    p.add_argument("--method", choices=METHODS, default="maxq",
                   help="who decides: the MAXQ hierarchy (learning online), the greedy "
                        "nearest-frontier baseline, or flat Q's greedy policy")
    p.add_argument("--policy", type=Path, default=None,
                   help=f"policy file of scripts/train_maxq.py (default {DEFAULT_POLICY} for "
                        f"maxq, {DEFAULT_FLAT_POLICY} for flat-q)")
    p.add_argument("--untrained", action="store_true", help="start from empty tables")
    p.add_argument("--html", type=Path, metavar="FILE",
                   help="save a self-contained Meshcat replay here")
    p.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help="inject a fault (repeatable; added to the scenario's faults), e.g. "
                        "'robot=1 kind=scanner_blind at=30 for=20' or 'robot=2 kind=flip "
                        "on=rubble'; kinds: " + ", ".join(FAULT_KINDS) + "; triggers (on=): "
                        + ", ".join(FAULT_TRIGGERS) + " (see systems/fault_config.py)")
    return p


def options_of(args) -> MissionOptions:
    """The MissionOptions of parsed ``args``: the named scenario of the file, the YAML
    overrides, then every shorthand flag given; raises UserError on a bad scenario."""
    base = load_scenario(filename=args.scenario, scenario_name=args.name,
                         scenario_text=args.scenario_text, text_source="--scenario-text")
    if args.allow_unreachable:
        base = dataclasses.replace(base, allow_unreachable=True)
    given = vars(args)
    scenario = mission_scenario(
        base, world=given.get("world"), robots=given.get("robots"),
        heading=given.get("heading"), mode=given.get("mode"), seed=given.get("seed"),
        max_sim_time=given.get("max_sim_time"),
        learn=False if given.get("no_learn") else None, meshcat=given.get("meshcat"))
    if args.fault:
        numbers = [r.number for r in scenario.robots]
        added = [parse_fault(text, numbers, f"--fault {text!r}") for text in args.fault]
        scenario = dataclasses.replace(scenario, faults=[*scenario.faults, *added])
        scenario.validate()
    defaults = {"maxq": DEFAULT_POLICY, "flat-q": DEFAULT_FLAT_POLICY}
    policy = args.policy or defaults.get(args.method)
    if args.untrained:
        if args.method != "maxq":
            raise UserError("--untrained", "only for --method maxq")
        policy = None
    return MissionOptions(scenario=scenario, policy=policy, out=args.out, html=args.html,
                          progress=not args.quiet, method=args.method)


@user_errors
def main(argv=None) -> int:
    p = parser()
    args = p.parse_args(argv)
    options = options_of(args)
    writable_dir(args.out, "--out")
    if args.html is not None:
        writable_file(args.html, "--html")
    if options.method != "frontier":
        check_policy(options.policy, options.method, "--policy")
    result = run_mission(options)
    m = result.metrics
    print(json.dumps({k: m[k] for k in PRINTED}, indent=2))
    for name, path in result.paths.items():
        print(f"wrote {name}: {path}")
    for path, why in result.failures.items():
        print(f"run_mission.py: error: could not write {path} ({why}); the other files are "
              "written", file=sys.stderr)
    return 1 if result.failures else 0


if __name__ == "__main__":
    sys.exit(main())
