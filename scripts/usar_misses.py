"""Why victims are missed and where the time goes (see :mod:`maxq.domains.usar.diagnosis`).

Usage:
    python scripts/usar_misses.py --policy policies/usar_maxq.npz --maps 100 --seed 0 \
        --mode semi-autonomous --out out/usar_misses
"""

from __future__ import annotations

import sys
from pathlib import Path

from diagrams.cli import REQUIRED, common, make_parser, positive_int, user_errors
from diagrams.preflight import check_outputs
from maxq.domains.usar import experiments as E
from maxq.domains.usar.diagnosis import diagnose


@user_errors
def main(argv=None) -> int:
    p = make_parser(__doc__, parents=[common(
        seed=0, mode="semi-autonomous", out=REQUIRED,
        helps={"--seed": "seed of the held-out maps"})])
    p.add_argument("--policy", type=Path, required=True, help="MAXQ policy file")
    p.add_argument("--maps", type=positive_int, default=100, help="held-out random maps")
    args = p.parse_args(argv)
    check_outputs(args)
    res = diagnose(args.policy, args.maps, args.seed, args.mode)
    args.out.mkdir(parents=True, exist_ok=True)
    E.write_json(args.out / "misses.json", res)
    for m, r in res["methods"].items():
        print(f"{m}: missed {r['missed_victims']}/{r['victims_total']} {r['causes']}; "
              f"t90 {r['mean_t90_reaching']:.0f} s over {r['breakdown']['to90']['missions']}")
        for label in ("to90", "all"):
            b = r["breakdown"][label]
            parts = ", ".join(f"{k} {b['count'][k]:.1f}x {b['seconds'][k]:.0f}s"
                              for k in sorted(b["seconds"], key=lambda k: -b["seconds"][k]))
            print(f"  {label}: cells {b['cells']:.1f} revisits {b['revisits']:.1f}; {parts}")
    print(f"wrote {args.out / 'misses.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
