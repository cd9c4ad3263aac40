"""Draw the USAR MAXQ graph (Max nodes triangles, Q nodes ovals) with pydot.

Usage:
    python scripts/draw_hierarchy.py --out out/usar_hierarchy.png [--control-mode autonomous]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from maxq.domains.usar.hierarchy import build_hierarchy, draw_hierarchy
from maxq.domains.usar.task_config import CONTROL_MODES


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True, help=".png, .svg or .dot")
    p.add_argument("--control-mode", default="semi-autonomous", choices=CONTROL_MODES)
    args = p.parse_args(argv)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    h = build_hierarchy(args.control_mode)
    draw_hierarchy(h, args.out)
    print(h.describe())
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
