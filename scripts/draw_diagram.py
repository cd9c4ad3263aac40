"""Draws a system graph: ``DIR/diagram.svg`` and ``DIR/diagram.png``.

Usage:
    python scripts/draw_diagram.py --out DIR [--max-depth N] [--scenario NAME]
        [--scenario-text YAML] [--mission [--mode MODE] | --teleop] [--exported-outputs]

Without ``--mission`` or ``--teleop`` it draws the rescue diagram (``MakeRescueDiagram``: plant,
scene graph, each robot's systems). ``--mission`` draws the mission diagram exactly as
``scripts/run_mission.py`` builds and runs it (``run_mission`` of the scenario's world, robot
count and seed, for a tenth of a simulated second, nothing written): the rescue diagram as one box at depth 1, the MAXQ executive, the
frontier map, the mission monitor, each robot's command arbiter and, in ``--mode
semi-autonomous`` (the default), the scripted human operator. ``--teleop`` draws the
teleoperation diagram of ``scripts/teleop.py`` (the mission diagram, the Meshcat teleop, the
arbiters; it starts a localhost Meshcat, which it never draws in). ``--max-depth 1`` shows the
top-level systems; larger depths expand nested diagrams. The mission and teleop graphs leave
out the root diagram's exported outputs (pass-throughs of the boxes' own outputs, whose names the
boxes already list) unless ``--exported-outputs`` is given.

Needs Graphviz's ``dot`` (Debian package ``graphviz``); without it the script says so in one line
and exits with status 1.
"""

import shutil
import sys
from pathlib import Path

import pydot

from diagrams.cli import REQUIRED, common, make_parser, user_errors
from diagrams.preflight import check_outputs
from diagrams.mission_runner import MissionOptions, mission_scenario, run_mission
from diagrams.rescue import MakeRescueDiagram
from diagrams.scenario import load_scenario
from diagrams.teleop import MakeTeleopDiagram
from fileio import write_bytes
from systems.teleop_state import TeleopConfig

NO_DOT = ("draw_diagram: Graphviz's 'dot' is not on PATH; install it (Debian: apt-get install "
          "graphviz, or bash scripts/install_system_deps.sh)")


def without_exported_outputs(dot: str) -> str:
    """Drake's Graphviz text ``dot`` without the root diagram's output-port node and the edges
    into it."""
    root = dot.split("subgraph cluster", 1)[1].split("diagram", 1)[0]
    kept, skipping = [], False
    for line in dot.splitlines():
        if line.startswith(f"subgraph clusters{root}out "):
            skipping = True
        elif skipping:
            skipping = line != "}"
        elif f"-> s{root}out:" not in line:
            kept.append(line)
    return "\n".join(kept) + "\n"


def draw(diagram, out_dir: Path, *, max_depth: int = 1, exported_outputs: bool = True,
         options: dict | None = None) -> tuple[Path, Path]:
    """Writes diagram.svg and diagram.png (atomically) and returns their paths. ``options``:
    Drake's Graphviz options (``{"rescue/split": "I/O"}`` draws the subsystem ``rescue`` as an
    inputs node and an outputs node)."""
    if shutil.which("dot") is None:
        raise RuntimeError(NO_DOT)
    out_dir.mkdir(parents=True, exist_ok=True)
    dot = diagram.GetGraphvizString(max_depth=max_depth, options=options or {})
    if not exported_outputs:
        dot = without_exported_outputs(dot)
    (graph,) = pydot.graph_from_dot_data(dot)
    paths = []
    for fmt in ("svg", "png"):
        path = out_dir / f"diagram.{fmt}"
        write_bytes(path, graph.create(format=fmt))
        paths.append(path)
    return tuple(paths)


def build(args):
    """The diagram the command line asks for, and its Graphviz options: the nested diagram that
    feeds the others and is fed back (``rescue`` in the mission, ``mission`` in the teleop) is
    split into its inputs and its outputs, so the graph reads left to right without loops."""
    scenario = load_scenario(scenario_name=args.scenario, scenario_text=args.scenario_text,
                             text_source="--scenario-text")
    if args.mission:
        robots = len(scenario.robots) or 1
        options = MissionOptions(
            scenario=mission_scenario(world=scenario.world, robots=robots, mode=args.mode,
                                      seed=scenario.random_seed, max_sim_time=0.1, learn=False),
            progress=False)
        return run_mission(options).mission.diagram, {"rescue/split": "I/O"}
    if args.teleop:
        teleop = MakeTeleopDiagram(scenario=scenario, teleop=TeleopConfig(initial_human=True))
        return teleop.diagram, {"mission/split": "I/O"}
    return MakeRescueDiagram(scenario=scenario).diagram, {}


@user_errors
def main(argv=None) -> int:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED)])
    parser.add_argument("--max-depth", type=int, default=1,
                        help="depth of nested diagrams to expand")
    parser.add_argument("--scenario", default="Defaults",
                        help="scenario name in diagrams/scenarios.yaml")
    parser.add_argument("--scenario-text", default="{}", help="YAML overrides of the scenario")
    kind = parser.add_mutually_exclusive_group()
    kind.add_argument("--mission", action="store_true",
                      help="draw the mission diagram of scripts/run_mission.py")
    kind.add_argument("--teleop", action="store_true",
                      help="draw the teleoperation diagram of scripts/teleop.py")
    parser.add_argument("--mode", default="semi-autonomous",
                        choices=("autonomous", "semi-autonomous"),
                        help="--mission: the control mode (semi-autonomous adds the scripted "
                             "operator; default semi-autonomous)")
    parser.add_argument("--exported-outputs", action="store_true",
                        help="--mission / --teleop: also draw the root diagram's exported outputs")
    args = parser.parse_args(argv)
    check_outputs(args)
    if args.max_depth < 0:
        parser.error("--max-depth must be >= 0")
    if shutil.which("dot") is None:
        print(NO_DOT, file=sys.stderr)
        return 1
    diagram, options = build(args)
    exported = args.exported_outputs or not (args.mission or args.teleop)
    svg, png = draw(diagram, args.out, max_depth=args.max_depth, exported_outputs=exported,
                    options=options)
    print(f"wrote {svg} and {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
