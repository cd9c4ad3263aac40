"""Train the USAR MAXQ hierarchy (or the flat-Q baseline) on random maps.

Usage:
    python scripts/train_maxq.py --maps 100 --trials 500 --robots 1 --seed 0 \
        --out policies
    python scripts/train_maxq.py --method flat-q --maps 100 --trials 500 --seed 0 \
        --out policies/usar_flat_q.npz

Writes the policy file (tables + how it was made; atomic, with a format version), a
checkpoint next to it every ``--checkpoint-every`` trials (``--resume`` continues from it
bit-identically), the learning curve ``<out>.curve.csv`` and its plot ``<out>.curve.png``
(explored fraction and victims found against training trials), and prints steps per second.
The arguments are checked and ``--out`` proved writable before training starts.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from diagrams.cli import REQUIRED, common, make_parser, positive_int, probability, user_errors
from diagrams.preflight import writable_dir, writable_file
from maxq.domains.usar import experiments as E
from maxq.domains.usar.domain import DomainConfig


def plot_curve(path: Path, curve: list[dict], label: str) -> None:
    trials = np.array([c["trial"] for c in curve])
    k = max(1, min(25, len(curve)))
    smooth = lambda v: np.convolve(v, np.ones(k) / k, mode="valid")  # noqa: E731
    ef = np.array([c["explored_fraction"] for c in curve])
    vf = np.array([c["victims_found"] / max(1, c["victims_total"]) for c in curve])
    fig = Figure(figsize=(6, 4))  # no pyplot: no backend, no global figure registry
    ax = fig.subplots()
    ax.plot(trials[k - 1:], smooth(ef), label="explored fraction")
    ax.plot(trials[k - 1:], smooth(vf), label="victims found / total")
    ax.set_xlabel("training trial")
    ax.set_ylim(0, 1.02)
    ax.set_title(f"{label}: learning curve ({k}-trial mean, exploring policy)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def policy_path(out: Path, method: str) -> Path:
    """The policy file of ``method`` in directory ``out``: ``usar_maxq.npz``, ``usar_flat_q.npz``
    (the names of the shipped policies in ``policies/``)."""
    return Path(out) / f"usar_{method.replace('-', '_')}.npz"


@user_errors
def main(argv: list[str] | None = None) -> int:
    p = make_parser(__doc__, parents=[common(
        robots=1, seed=0, mode="semi-autonomous", out=REQUIRED, quiet=True,
        helps={"--robots": "team size while training", "--seed": "seed of the training maps "
               "and of the learner's exploration", "--out": "output directory of the policy "
               "file DIR/usar_METHOD.npz (flat-q: usar_flat_q.npz), its checkpoint and curve"})])
    p.add_argument("--method", default="maxq", choices=E.TRAINABLE, help="what to train")
    p.add_argument("--maps", type=positive_int, default=100,
                   help="number of random training maps")
    p.add_argument("--trials", type=positive_int, default=500, help="training missions")
    p.add_argument("--stuck-probability", type=probability,
                   default=DomainConfig().stuck_probability,
                   help="chance that a move leaves the robot stuck (cell-level domain)")
    p.add_argument("--checkpoint-every", type=positive_int, default=100,
                   help="trials between checkpoints")
    p.add_argument("--resume", action="store_true",
                   help="continue from the checkpoint DIR/usar_METHOD.ckpt.npz")
    args = p.parse_args(argv)
    writable_dir(args.out, "--out")
    policy = policy_path(args.out, args.method)
    ckpt = policy.with_suffix(".ckpt.npz")
    for path in (policy, ckpt, policy.with_suffix(".curve.csv"), policy.with_suffix(".curve.png")):
        writable_file(path, "--out")
    result = E.train(args.method, maps=args.maps, trials=args.trials, robots=args.robots,
                     seed=args.seed, control_mode=args.mode,
                     domain_config=DomainConfig(stuck_probability=args.stuck_probability),
                     checkpoint=ckpt, checkpoint_every=args.checkpoint_every,
                     resume=args.resume, progress=not args.quiet, out=policy)
    E.write_curve(policy.with_suffix(".curve.csv"), result.curve)
    plot_curve(policy.with_suffix(".curve.png"), result.curve, args.method)
    last = result.curve[-100:]
    print(f"{args.method}: {len(result.curve)} trials on {args.maps} maps, "
          f"{result.steps} primitive steps in {result.wall_time_s:.1f} s "
          f"({result.steps_per_s:.0f} steps/s this run)")
    print(f"last 100 training trials (exploring): explored fraction "
          f"{np.mean([c['explored_fraction'] for c in last]):.3f}, victims found "
          f"{sum(c['victims_found'] for c in last) / max(1, sum(c['victims_total'] for c in last)):.3f}")
    print(f"wrote {policy}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
