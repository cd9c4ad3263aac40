"""Regenerates the checked-in SDF of the named worlds (``worlds/world1.sdf`` .. ``world4.sdf``).

Run it after editing a ``worlds/world*.yaml`` spec or the generator ``worlds/sdf.py``;
``tests/test_worlds_sdf.py`` fails while a checked-in file differs from a fresh generation.

Usage:
    python scripts/generate_worlds.py [--check] [world1 world2 ...]
"""

from __future__ import annotations

import sys

from diagrams.cli import common, make_parser, user_errors
from worlds.sdf import WorldSdf, checked_in_sdf_path, write_world_sdf
from worlds.spec import NAMED_WORLDS, load_world_spec


@user_errors
def main(argv: list[str] | None = None) -> int:
    parser = make_parser(__doc__, parents=[common(
        world=list(NAMED_WORLDS), worlds=True,
        helps={"--world": "named worlds to regenerate"})])
    parser.add_argument("--check", action="store_true",
                        help="write nothing; exit 1 if a checked-in SDF is out of date")
    args = parser.parse_args(argv)
    unknown = [w for w in args.world if w not in NAMED_WORLDS]
    if unknown:
        parser.error(f"unknown world(s) {unknown}; valid: {', '.join(NAMED_WORLDS)}")
    stale = []
    for name in args.world:
        spec = load_world_spec(name)
        path = checked_in_sdf_path(name)
        text = WorldSdf(spec, seed=0)
        current = path.read_text() if path.exists() else None
        if current == text:
            print(f"{path}: up to date")
        elif args.check:
            stale.append(name)
            print(f"{path}: OUT OF DATE")
        else:
            write_world_sdf(spec, path, seed=0)
            print(f"{path}: written ({spec.width} x {spec.height} cells, {len(text)} bytes)")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
