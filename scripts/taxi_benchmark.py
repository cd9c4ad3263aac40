"""Learning curves on Taxi (or fuel Taxi): MAXQ-Q with and without state abstraction, MAXQ-0,
and flat Q-learning, over several seeds, against the value-iteration optimum.

For each method and seed the learner trains for ``--steps`` primitive steps; every
``--eval-every`` steps its greedy policy (MAXQ: the hierarchical execution-stack policy) is run
from every start state and compared with V*. Writes:

* ``DIR/curves.csv``: method, seed, steps, greedy mean return, fraction of start states
  optimal, mean online (exploring) training return since the previous evaluation;
* ``DIR/learning_curves.png``: mean and min-max spread over seeds per method;
* ``DIR/summary.json``: per method, the primitive steps until the greedy policy was optimal on
  every start state (per seed, and their mean/median), the final greedy mean return against
  the optimum, learning speed; and the true average reward per step of an optimal policy next
  to the thesis's 0.92 claim.

Usage:
    python scripts/taxi_benchmark.py --out DIR [--fuel] [--seeds N] [--steps S] [--eval-every E]
"""

from __future__ import annotations

import csv
import io
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from fileio import atomic_path, write_text
from diagrams.cli import REQUIRED, common, make_parser, positive_int
from maxq.domains import taxi
from maxq.flat_q import FlatQLearner
from maxq.maxq_q import MaxqLearner
from maxq.planning import expected_episode_steps, policy_evaluation, value_iteration
from maxq.random_stream import RandomStream
from maxq.training import StartStateEvaluator, train

FORMAT_VERSION = 1
METHODS = ("maxq_q", "maxq_q_no_abstraction", "maxq_0", "flat_q")
LABELS = {"maxq_q": "MAXQ-Q, state abstraction", "maxq_q_no_abstraction": "MAXQ-Q, no abstraction",
          "maxq_0": "MAXQ-0, state abstraction", "flat_q": "flat Q-learning"}
THESIS_REWARD_PER_STEP = 0.92
DEFAULT_STEPS = {False: 400_000, True: 2_000_000}
DEFAULT_EVAL_EVERY = {False: 4_000, True: 50_000}


def make_learner(method: str, config: taxi.TaxiConfig, mdp):
    """The learner of one benchmark method, with the tuned Taxi settings."""
    if method == "flat_q":
        return FlatQLearner(mdp.info, exploration=taxi.flat_exploration(config),
                            learning_rate=taxi.flat_learning_rate(config))
    hierarchy = taxi.taxi_hierarchy(config, abstraction=method != "maxq_q_no_abstraction")
    return MaxqLearner(hierarchy, mdp.info, exploration=taxi.maxq_exploration(config),
                       learning_rate=taxi.maxq_learning_rate(config),
                       variant="maxq_0" if method == "maxq_0" else "maxq_q")


def optimal_reward_per_step(model, solution) -> dict:
    """Average reward per step of the VI-optimal policy over the start distribution."""
    policy = solution.greedy_policy()
    starts = model.start_states
    returns = policy_evaluation(model, policy, 1.0)[starts]
    steps = expected_episode_steps(model, policy)[starts]
    w = model.start_probability
    return {"mean_return": float(w @ returns), "mean_steps": float(w @ steps),
            "reward_per_step_renewal": float((w @ returns) / (w @ steps)),
            "reward_per_step_mean_of_episode_ratios": float(w @ (returns / steps)),
            "thesis_claim": THESIS_REWARD_PER_STEP}


def _online_means(curve) -> list[float]:
    """Mean training-episode return between consecutive evaluations (NaN if none ended)."""
    ends = np.asarray(curve.episode_steps)
    rets = np.asarray(curve.episode_returns)
    out = []
    prev = -1
    for s in curve.eval_steps:
        sel = (ends > prev) & (ends <= s)
        out.append(float(rets[sel].mean()) if sel.any() else float("nan"))
        prev = s
    return out


def plot(out: Path, rows: list[dict], optimum: float, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for method in METHODS:
        mine = [r for r in rows if r["method"] == method]
        if not mine:
            continue
        seeds = sorted({r["seed"] for r in mine})
        grid = sorted({r["eval_index"] for r in mine})
        for ax, key in zip(axes, ("greedy_mean_return", "online_mean_return")):
            table = np.full((len(seeds), len(grid)), np.nan)
            steps = np.full((len(seeds), len(grid)), np.nan)
            for r in mine:
                table[seeds.index(r["seed"]), grid.index(r["eval_index"])] = r[key]
                steps[seeds.index(r["seed"]), grid.index(r["eval_index"])] = r["steps"]
            x = np.nanmean(steps, axis=0)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns (no episode)
                mean = np.nanmean(table, axis=0)
                lo, hi = np.nanmin(table, axis=0), np.nanmax(table, axis=0)
            line, = ax.plot(x, mean, label=LABELS[method])
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2)
    for ax, name in zip(axes, ("greedy policy, mean return over all start states",
                               "training episodes (exploring), mean return")):
        ax.axhline(optimum, color="k", ls="--", lw=1, label=f"optimum (VI) {optimum:.3f}")
        ax.set_xlabel("primitive steps")
        ax.set_ylabel("return per episode")
        ax.set_title(name, fontsize=10)
        ax.set_ylim(max(-60.0, ax.get_ylim()[0]), optimum + 3)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower right")
    fig.suptitle(f"{title}: mean and min-max over seeds")
    fig.tight_layout()
    path = out / "learning_curves.png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def _run_method(method: str, args, problem, steps: int, every: int, optimum: float,
                rows: list) -> dict:
    """Trains ``method`` once per seed of ``args.seeds`` on ``problem`` (config, MDP, start
    state evaluator); appends its learning curves to ``rows``; returns its summary."""
    config, mdp, evaluator = problem
    per_seed = []
    for seed in args.seeds:
        learner = make_learner(method, config, mdp)
        curve = train(learner, mdp, RandomStream(seed), max_steps=steps, evaluator=evaluator,
                      eval_every_steps=every, progress=not args.quiet,
                      label=f"{method} seed {seed}")
        online = _online_means(curve)
        for k, s in enumerate(curve.eval_steps):
            rows.append({"method": method, "seed": seed, "eval_index": k, "steps": s,
                         "greedy_mean_return": curve.eval_mean_returns[k],
                         "fraction_optimal": curve.eval_fraction_optimal[k],
                         "online_mean_return": online[k]})
        per_seed.append({"seed": seed, "steps_to_optimal": curve.steps_to_optimal,
                         "final_greedy_mean_return": curve.eval_mean_returns[-1],
                         "final_fraction_optimal": curve.eval_fraction_optimal[-1],
                         "learning_steps_per_second": round(curve.steps_per_second)})
        print(f"{method:24s} seed {seed}: optimal on every start after "
              f"{curve.steps_to_optimal} steps; final greedy mean return "
              f"{curve.eval_mean_returns[-1]:.3f} (optimum {optimum:.3f}); "
              f"{curve.steps_per_second:,.0f} steps/s", flush=True)
    reached = [p["steps_to_optimal"] for p in per_seed if p["steps_to_optimal"] is not None]
    finals = [p["final_greedy_mean_return"] for p in per_seed]
    return {
        "label": LABELS[method],
        "seeds_reaching_optimal": len(reached),
        "steps_to_optimal_mean": float(np.mean(reached)) if reached else None,
        "steps_to_optimal_median": float(np.median(reached)) if reached else None,
        "steps_to_optimal_max": int(max(reached)) if reached else None,
        "final_greedy_mean_return_mean": float(np.mean(finals)),
        "final_gap_to_optimum_mean": float(optimum - np.mean(finals)),
        "learning_steps_per_second_mean": float(np.mean(
            [p["learning_steps_per_second"] for p in per_seed])),
        "per_seed": per_seed,
    }


def main(argv: list[str] | None = None) -> int:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED, seeds=list(range(5)),
                                                  quiet=True)])
    parser.add_argument("--fuel", action="store_true", help="the fuel Taxi (section 2.2.2)")
    parser.add_argument("--steps", type=positive_int, default=None,
                        help="primitive steps per run (default: by --fuel)")
    parser.add_argument("--eval-every", type=positive_int, default=None,
                        help="evaluation period in steps (default: by --fuel)")
    parser.add_argument("--methods", default=",".join(METHODS),
                        help=f"comma-separated subset of {','.join(METHODS)}")
    args = parser.parse_args(argv)
    methods = [m for m in args.methods.split(",") if m]
    bad = sorted(set(methods) - set(METHODS))
    if bad:
        parser.error(f"unknown method(s) {bad}; valid: {', '.join(METHODS)}")
    steps = args.steps or DEFAULT_STEPS[args.fuel]
    every = args.eval_every or DEFAULT_EVAL_EVERY[args.fuel]
    args.out.mkdir(parents=True, exist_ok=True)

    config = taxi.TaxiConfig(fuel=args.fuel)
    mdp = taxi.taxi_mdp(config)
    solution = value_iteration(mdp.model, 1.0)
    optimum = float(mdp.model.start_probability @ solution.v[mdp.model.start_states])
    evaluator = StartStateEvaluator(mdp, solution.v)
    rows: list[dict] = []
    summary: dict = {
        "format_version": FORMAT_VERSION,
        "domain": "fuel_taxi" if args.fuel else "taxi",
        "config": {k: (list(v) if isinstance(v, tuple) else v)
                   for k, v in vars(config).items()},
        "n_start_states": len(mdp.model.start_states),
        "steps_per_run": steps, "eval_every_steps": every, "seeds": args.seeds,
        "optimal_mean_return": optimum,
        "optimal_policy": optimal_reward_per_step(mdp.model, solution),
        "methods": {},
    }
    t_start = time.perf_counter()
    for method in methods:
        summary["methods"][method] = _run_method(method, args, (config, mdp, evaluator),
                                                 steps, every, optimum, rows)
    summary["wall_time_s"] = round(time.perf_counter() - t_start, 1)

    buf = io.StringIO()
    fields = ["method", "seed", "eval_index", "steps", "greedy_mean_return", "fraction_optimal",
              "online_mean_return"]
    writer = csv.DictWriter(buf, fieldnames=fields)
    writer.writeheader()
    writer.writerows(rows)
    write_text(args.out / "curves.csv", buf.getvalue())
    write_text(args.out / "summary.json", json.dumps(summary, indent=2) + "\n")
    png = plot(args.out, rows, optimum, "Fuel Taxi" if args.fuel else "Taxi")
    opt = summary["optimal_policy"]
    print(f"optimal policy: mean return {opt['mean_return']:.3f} over {opt['mean_steps']:.2f} "
          f"steps = {opt['reward_per_step_renewal']:.3f} reward/step "
          f"(thesis claims {THESIS_REWARD_PER_STEP})")
    print(f"wrote {args.out / 'summary.json'}, {args.out / 'curves.csv'}, {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
