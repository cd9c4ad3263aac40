"""Draw the USAR MAXQ graph (Max nodes triangles, Q nodes ovals) with pydot.

Usage:
    python scripts/draw_hierarchy.py --out out [--mode autonomous]   # writes out/usar_hierarchy.png
"""

from __future__ import annotations

import sys

from diagrams.cli import REQUIRED, common, make_parser, user_errors
from diagrams.preflight import check_outputs
from maxq.domains.usar.hierarchy import build_hierarchy, draw_hierarchy


@user_errors
def main(argv: list[str] | None = None) -> int:
    p = make_parser(__doc__, parents=[common(mode="semi-autonomous", out=REQUIRED)])
    p.add_argument("--format", default="png", choices=("png", "svg", "dot"),
                   help="file format of DIR/usar_hierarchy.FORMAT")
    args = p.parse_args(argv)
    check_outputs(args)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"usar_hierarchy.{args.format}"
    h = build_hierarchy(args.mode)
    draw_hierarchy(h, path)
    print(h.describe())
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
