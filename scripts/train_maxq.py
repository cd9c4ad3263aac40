"""Train the USAR MAXQ hierarchy (or the flat-Q baseline) on random maps.

Usage:
    python scripts/train_maxq.py --maps 100 --trials 500 --robots 1 --seed 0 \
        --out policies
    python scripts/train_maxq.py --method flat-q --maps 100 --trials 500 --seed 0 \
        --out policies/usar_flat_q.npz
    python scripts/train_maxq.py --config time-aware --maps 100 --trials 500 --out out/ta

``--config`` names the preset of rewards and learning settings (``reference``, the thesis's, by
default; ``time-aware`` and the steps towards it: :mod:`maxq.domains.usar.presets`); the
policy file records it and the command line, and ``evaluate.py`` reads it from there.

Writes the policy file (tables + how it was made, with a format version), the learning curve
``<out>.curve.csv`` and its plot ``<out>.curve.png`` (explored fraction and victims found against
training trials) as one output set (``fileio.output_set``: a killed run leaves the previous
three files, never some of each), a checkpoint next to them every ``--checkpoint-every`` trials
and after the last, and prints steps per second. ``--resume`` continues from the checkpoint
bit-identically (the curve and the step count cover the whole run); it refuses a checkpoint made
with other arguments (naming the flags that differ) and says so when there is none and it starts
fresh. The arguments are
checked and ``--out`` proved writable before training starts.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from diagrams.cli import REQUIRED, common, make_parser, positive_int, probability, user_errors
from diagrams.preflight import writable_dir, writable_file
from fileio import OutputFolderError, UserError, output_set
from maxq.domains.usar import experiments as E
from maxq.domains.usar.domain import DomainConfig
from maxq.domains.usar.presets import PRESETS, REFERENCE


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


# The command-line flag of each training argument a checkpoint may disagree on.
FLAGS = {"method": "--method", "maps": "--maps", "trials": "--trials", "robots": "--robots",
         "seed": "--seed", "control_mode": "--mode", "config": "--config",
         "domain.stuck_probability": "--stuck-probability"}


def parser():
    """The command line (the shared options plus the training ones)."""
    p = make_parser(__doc__, parents=[common(
        robots=1, seed=0, mode="semi-autonomous", out=REQUIRED, quiet=True,
        helps={"--robots": "team size while training", "--seed": "seed of the training maps "
               "and of the learner's exploration", "--out": "output directory of the policy "
               "file DIR/usar_METHOD.npz (flat-q: usar_flat_q.npz), its checkpoint and curve"})])
    p.add_argument("--method", default="maxq", choices=E.TRAINABLE, help="what to train")
    p.add_argument("--config", default=REFERENCE, choices=sorted(PRESETS),
                   help="preset of rewards and learning settings (maxq; flat-q: reference)")
    p.add_argument("--maps", type=positive_int, default=100,
                   help="number of random training maps")
    p.add_argument("--trials", type=positive_int, default=500, help="training missions")
    p.add_argument("--stuck-probability", type=probability,
                   default=DomainConfig().stuck_probability,
                   help="chance that a move leaves the robot stuck (cell-level domain)")
    p.add_argument("--checkpoint-every", type=positive_int, default=100,
                   help="trials between checkpoints")
    p.add_argument("--resume", action="store_true",
                   help="continue from the checkpoint DIR/usar_METHOD.ckpt.npz (made with the "
                        "same arguments; with none, start fresh)")
    return p


def mismatch_message(e: E.CheckpointMismatch) -> str:
    """The error of a checkpoint made with other arguments, naming the flags that differ."""
    parts = [f"{FLAGS.get(k, k)} {a} (this run {b})" for k, (a, b) in e.differences.items()]
    return (f"the checkpoint {e.path} was made with " + ", ".join(parts) +
            "; rerun with its arguments, or without --resume to start fresh (the checkpoint "
            "is then replaced)")


def write_outputs(stage, policy: Path, result: E.TrainingResult, args, argv) -> None:
    """The policy file (recording the command line ``argv`` that makes it: without
    ``--resume``, whose result is the uninterrupted run's), the curve CSV and the curve plot
    into the output set ``stage``."""
    command = " ".join(["python scripts/train_maxq.py"] + [
        a for a in (sys.argv[1:] if argv is None else argv) if a != "--resume"])
    with stage.member(policy.name):
        E.save_policy(stage.path(policy.name), result, method=args.method, maps=args.maps,
                      trials=args.trials, robots=args.robots, seed=args.seed,
                      control_mode=args.mode, config=args.config, command=command)
    curve = policy.with_suffix(".curve.csv").name
    with stage.member(curve):
        E.write_curve(stage.path(curve), result.curve)
    plot = policy.with_suffix(".curve.png").name
    with stage.member(plot):
        plot_curve(stage.path(plot), result.curve, args.method)


@user_errors
def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if args.method == "flat-q" and args.config != REFERENCE:
        p.error(f"--config {args.config} is a maxq configuration; flat-q trains the reference")
    writable_dir(args.out, "--out")
    policy = policy_path(args.out, args.method)
    ckpt = policy.with_suffix(".ckpt.npz")
    for path in (policy, ckpt, policy.with_suffix(".curve.csv"), policy.with_suffix(".curve.png")):
        writable_file(path, "--out")
    files = [policy.name, policy.with_suffix(".curve.csv").name,
             policy.with_suffix(".curve.png").name]
    try:
        with output_set(args.out, policy.stem, members=files) as stage:
            if args.resume and not ckpt.exists():
                print(f"--resume: no checkpoint at {ckpt}; starting fresh", file=sys.stderr)
            result = E.train(args.method, maps=args.maps, trials=args.trials,
                             robots=args.robots, seed=args.seed, control_mode=args.mode,
                             domain_config=DomainConfig(stuck_probability=args.stuck_probability),
                             checkpoint=ckpt, checkpoint_every=args.checkpoint_every,
                             resume=args.resume, progress=not args.quiet, config=args.config)
            write_outputs(stage, policy, result, args, argv)
    except E.CheckpointMismatch as e:
        raise UserError("--resume", mismatch_message(e)) from e
    except OutputFolderError as e:  # another run holds the folder
        raise UserError("--out", str(e)) from e
    last = result.curve[-100:]
    print(f"{args.method}: {len(result.curve)} trials on {args.maps} maps, "
          f"{result.steps} primitive steps ({result.steps_this_run} in "
          f"{result.wall_time_s:.1f} s this run, {result.steps_per_s:.0f} steps/s)")
    print(f"last 100 training trials (exploring): explored fraction "
          f"{np.mean([c['explored_fraction'] for c in last]):.3f}, victims found "
          f"{sum(c['victims_found'] for c in last) / max(1, sum(c['victims_total'] for c in last)):.3f}")
    for path, why in stage.failures.items():
        print(f"train_maxq.py: error: could not write {path} ({why})", file=sys.stderr)
    for path in stage.paths.values():
        print(f"wrote {path}")
    return 1 if stage.failures else 0


if __name__ == "__main__":
    sys.exit(main())
