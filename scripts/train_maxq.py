"""Train the USAR MAXQ hierarchy (or the flat-Q baseline) on random maps.

Usage:
    python scripts/train_maxq.py --maps 100 --trials 500 --robots 1 --seed 0 \
        --out policies/usar_maxq.npz
    python scripts/train_maxq.py --method flat-q --maps 100 --trials 500 --seed 0 \
        --out policies/usar_flat_q.npz

Writes the policy file (tables + how it was made; atomic, with a format version), a
checkpoint next to it every ``--checkpoint-every`` trials (``--resume`` continues from it
bit-identically), the learning curve ``<out>.curve.csv`` and its plot ``<out>.curve.png``
(explored fraction and victims found against training trials), and prints steps per second.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from maxq.domains.usar import experiments as E
from maxq.domains.usar.domain import DomainConfig
from maxq.domains.usar.task_config import CONTROL_MODES


def plot_curve(path: Path, curve: list[dict], label: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    trials = np.array([c["trial"] for c in curve])
    k = max(1, min(25, len(curve)))
    smooth = lambda v: np.convolve(v, np.ones(k) / k, mode="valid")  # noqa: E731
    ef = np.array([c["explored_fraction"] for c in curve])
    vf = np.array([c["victims_found"] / max(1, c["victims_total"]) for c in curve])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(trials[k - 1:], smooth(ef), label="explored fraction")
    ax.plot(trials[k - 1:], smooth(vf), label="victims found / total")
    ax.set_xlabel("training trial")
    ax.set_ylim(0, 1.02)
    ax.set_title(f"{label}: learning curve ({k}-trial mean, exploring policy)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--method", default="maxq", choices=E.TRAINABLE)
    p.add_argument("--maps", type=int, default=100, help="number of random training maps")
    p.add_argument("--trials", type=int, default=500, help="training missions")
    p.add_argument("--robots", type=int, default=1, help="team size while training")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--control-mode", default="semi-autonomous", choices=CONTROL_MODES)
    p.add_argument("--stuck-probability", type=float, default=DomainConfig().stuck_probability)
    p.add_argument("--out", type=Path, required=True, help="policy file (.npz)")
    p.add_argument("--checkpoint-every", type=int, default=100)
    p.add_argument("--resume", action="store_true", help="continue from <out>.ckpt.npz")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    if args.out.suffix != ".npz":
        p.error(f"--out must end in .npz, got {args.out}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    ckpt = args.out.with_suffix(".ckpt.npz")
    result = E.train(args.method, maps=args.maps, trials=args.trials, robots=args.robots,
                     seed=args.seed, control_mode=args.control_mode,
                     domain_config=DomainConfig(stuck_probability=args.stuck_probability),
                     checkpoint=ckpt, checkpoint_every=args.checkpoint_every,
                     resume=args.resume, progress=not args.no_progress, out=args.out)
    E.write_curve(args.out.with_suffix(".curve.csv"), result.curve)
    plot_curve(args.out.with_suffix(".curve.png"), result.curve, args.method)
    last = result.curve[-100:]
    print(f"{args.method}: {len(result.curve)} trials on {args.maps} maps, "
          f"{result.steps} primitive steps in {result.wall_time_s:.1f} s "
          f"({result.steps_per_s:.0f} steps/s this run)")
    print(f"last 100 training trials (exploring): explored fraction "
          f"{np.mean([c['explored_fraction'] for c in last]):.3f}, victims found "
          f"{sum(c['victims_found'] for c in last) / max(1, sum(c['victims_total'] for c in last)):.3f}")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
