"""Draws the rescue diagram's system graph: ``DIR/diagram.svg`` and ``DIR/diagram.png``.

Usage:
    python scripts/draw_diagram.py --out DIR [--max-depth N] [--scenario NAME]
        [--scenario-text YAML]

``--max-depth 1`` shows the top-level systems (plant, scene graph, each robot's systems);
larger depths expand nested diagrams. Needs Graphviz's ``dot`` (Debian package ``graphviz``).
"""

import shutil
import sys
from pathlib import Path

import pydot

from diagrams.cli import REQUIRED, common, make_parser
from diagrams.rescue import MakeRescueDiagram
from diagrams.scenario import load_scenario
from fileio import write_bytes


def draw(diagram, out_dir: Path, *, max_depth: int = 1) -> tuple[Path, Path]:
    """Writes diagram.svg and diagram.png (atomically) and returns their paths."""
    if shutil.which("dot") is None:
        raise RuntimeError("Graphviz 'dot' is not installed (apt-get install graphviz)")
    out_dir.mkdir(parents=True, exist_ok=True)
    (graph,) = pydot.graph_from_dot_data(diagram.GetGraphvizString(max_depth=max_depth))
    paths = []
    for fmt in ("svg", "png"):
        path = out_dir / f"diagram.{fmt}"
        write_bytes(path, graph.create(format=fmt))
        paths.append(path)
    return tuple(paths)


def main(argv=None) -> int:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED)])
    parser.add_argument("--max-depth", type=int, default=1,
                        help="depth of nested diagrams to expand")
    parser.add_argument("--scenario", default="Defaults",
                        help="scenario name in diagrams/scenarios.yaml")
    parser.add_argument("--scenario-text", default="{}", help="YAML overrides of the scenario")
    args = parser.parse_args(argv)
    if args.max_depth < 0:
        parser.error("--max-depth must be >= 0")
    scenario = load_scenario(scenario_name=args.scenario, scenario_text=args.scenario_text)
    rescue = MakeRescueDiagram(scenario=scenario)
    svg, png = draw(rescue.diagram, args.out, max_depth=args.max_depth)
    print(f"wrote {svg} and {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
