"""Learning curves on Taxi (or fuel Taxi, or Dietterich's stochastic Taxi): MAXQ-Q with and
without state abstraction, MAXQ-0, and flat Q-learning, over several seeds, against the
value-iteration optimum.

With ``--stochastic`` (moves succeed with probability 0.8, else slip sideways) the greedy
policy's return is computed exactly (:class:`maxq.policy_chain.ExactStartStateEvaluator`), the
methods learn with the library's stochastic-domain settings (per-visit learning rates), and
``maxq_q_rate_1`` (MAXQ-Q with the deterministic domain's rate 1) runs beside them; each method
is scored by the steps after which its greedy mean return is within 0.1 of the optimum at that
and every later evaluation.

For each method and seed the learner trains for ``--steps`` primitive steps; every
``--eval-every`` steps its greedy policy (MAXQ: the hierarchical execution-stack policy) is run
from every start state and compared with V*. Writes:

* ``DIR/curves.csv``: method, seed, steps, greedy mean return, fraction of start states
  optimal, mean online (exploring) training return since the previous evaluation;
* ``DIR/learning_curves.png``: mean and min-max spread over seeds per method;
* ``DIR/summary.json``: per method, the primitive steps until the greedy policy was optimal on
  every start state (per seed, and their mean/median), the final greedy mean return against
  the optimum, the steps until it is within 0.1 of the optimum for good, learning speed; and the
  true average reward per step of an optimal policy next to the thesis's 0.92 claim;
* with ``--report FILE.md``, the per-method table as stamped Markdown
  (:mod:`diagrams.results_report`), as ``docs/results/taxi_stochastic.md`` is.

Usage:
    python scripts/taxi_benchmark.py --out DIR [--fuel] [--stochastic] [--seeds N] [--steps S]
        [--eval-every E] [--methods M,...] [--report FILE.md]
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from diagrams.cli import REQUIRED, common, make_parser, positive_int, user_errors
from diagrams.preflight import check_outputs
from diagrams.results_report import markdown_table, write_report
from fileio import atomic_path, write_text
from maxq.domains import taxi
from maxq.flat_q import FlatQLearner
from maxq.maxq_q import MaxqLearner
from maxq.planning import expected_episode_steps, policy_evaluation, value_iteration
from maxq.policy_chain import ExactStartStateEvaluator
from maxq.random_stream import RandomStream
from maxq.training import StartStateEvaluator, train

FORMAT_VERSION = 1
METHODS = ("maxq_q", "maxq_q_no_abstraction", "maxq_0", "flat_q")
RATE_1 = "maxq_q_rate_1"  # MAXQ-Q with abstraction and learning rate 1 (stochastic runs' reference)
LABELS = {"maxq_q": "MAXQ-Q, state abstraction", "maxq_q_no_abstraction": "MAXQ-Q, no abstraction",
          "maxq_0": "MAXQ-0, state abstraction", "flat_q": "flat Q-learning",
          RATE_1: "MAXQ-Q, state abstraction, learning rate 1"}
THESIS_REWARD_PER_STEP = 0.92
DEFAULT_STEPS = {False: 400_000, True: 2_000_000}
DEFAULT_EVAL_EVERY = {False: 4_000, True: 50_000}
ALL_METHODS = METHODS + (RATE_1,)
STAY_TOLERANCE = 0.1  # "within 0.1 of the optimum at every later evaluation"


def make_learner(method: str, config: taxi.TaxiConfig, mdp):
    """The learner of one benchmark method, with the tuned Taxi settings."""
    if method == "flat_q":
        return FlatQLearner(mdp.info, exploration=taxi.flat_exploration(config),
                            learning_rate=taxi.flat_learning_rate(config))
    hierarchy = taxi.taxi_hierarchy(config, abstraction=method != "maxq_q_no_abstraction")
    rate = 1.0 if method == RATE_1 else taxi.maxq_learning_rate(config)
    return MaxqLearner(hierarchy, mdp.info, exploration=taxi.maxq_exploration(config),
                       learning_rate=rate,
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


def steps_to_stay_within(curve, optimum: float, tolerance: float = STAY_TOLERANCE) -> int | None:
    """Steps at the first evaluation from which the greedy mean return stays within
    ``tolerance`` of ``optimum`` at every later evaluation (None if the last one is not)."""
    first = None
    for steps, value in zip(curve.eval_steps, curve.eval_mean_returns):
        if abs(value - optimum) < tolerance:
            first = steps if first is None else first
        else:
            first = None
    return first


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
    fig = Figure(figsize=(12, 4.5))
    axes = fig.subplots(1, 2)
    for method in ALL_METHODS:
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
    return path


def _parse(argv: list[str] | None) -> argparse.Namespace:
    parser = make_parser(__doc__, parents=[common(out=REQUIRED, seeds=list(range(5)),
                                                  quiet=True)])
    parser.add_argument("--fuel", action="store_true", help="the fuel Taxi (section 2.2.2)")
    parser.add_argument("--stochastic", action="store_true",
                        help="Dietterich's stochastic Taxi (moves succeed with probability 0.8)")
    parser.add_argument("--steps", type=positive_int, default=None,
                        help="primitive steps per run (default: by --fuel)")
    parser.add_argument("--eval-every", type=positive_int, default=None,
                        help="evaluation period in steps (default: by --fuel and --stochastic)")
    parser.add_argument("--methods", default=None,
                        help=f"comma-separated subset of {','.join(ALL_METHODS)} (default: the "
                             f"four methods, and {RATE_1} with --stochastic)")
    parser.add_argument("--report", type=Path, default=None,
                        help="also write the per-method table as stamped Markdown here")
    args = parser.parse_args(argv)
    check_outputs(args)
    args.argv = sys.argv[1:] if argv is None else list(argv)
    default = METHODS + ((RATE_1,) if args.stochastic else ())
    args.methods = [m for m in (args.methods or ",".join(default)).split(",") if m]
    bad = sorted(set(args.methods) - set(ALL_METHODS))
    if bad:
        parser.error(f"unknown method(s) {bad}; valid: {', '.join(ALL_METHODS)}")
    return args


def _run_method(method: str, config, mdp, evaluator, optimum: float, steps: int, every: int,
                seeds: list[int], rows: list[dict], progress: bool = True) -> dict:
    """Trains ``method`` on every seed (appending its curve rows); its summary entry."""
    per_seed = []
    for seed in seeds:
        learner = make_learner(method, config, mdp)
        curve = train(learner, mdp, RandomStream(seed), max_steps=steps, evaluator=evaluator,
                      eval_every_steps=every, progress=progress, label=f"{method} seed {seed}")
        online = _online_means(curve)
        for k, s in enumerate(curve.eval_steps):
            rows.append({"method": method, "seed": seed, "eval_index": k, "steps": s,
                         "greedy_mean_return": curve.eval_mean_returns[k],
                         "fraction_optimal": curve.eval_fraction_optimal[k],
                         "online_mean_return": online[k]})
        stay = steps_to_stay_within(curve, optimum)
        per_seed.append({"seed": seed, "steps_to_optimal": curve.steps_to_optimal,
                         "steps_to_stay_within_tolerance": stay,
                         "final_greedy_mean_return": curve.eval_mean_returns[-1],
                         "final_fraction_optimal": curve.eval_fraction_optimal[-1],
                         "learning_steps_per_second": round(curve.steps_per_second)})
        print(f"{method:24s} seed {seed}: optimal on every start after "
              f"{curve.steps_to_optimal} steps; within {STAY_TOLERANCE} for good after {stay}; "
              f"final greedy mean return {curve.eval_mean_returns[-1]:.3f} (optimum "
              f"{optimum:.3f}); {curve.steps_per_second:,.0f} steps/s", flush=True)
    reached = [p["steps_to_optimal"] for p in per_seed if p["steps_to_optimal"] is not None]
    stayed = [p["steps_to_stay_within_tolerance"] for p in per_seed
              if p["steps_to_stay_within_tolerance"] is not None]
    finals = [p["final_greedy_mean_return"] for p in per_seed]
    return {
        "label": LABELS[method],
        "seeds_reaching_optimal": len(reached),
        "steps_to_optimal_mean": float(np.mean(reached)) if reached else None,
        "steps_to_optimal_median": float(np.median(reached)) if reached else None,
        "steps_to_optimal_max": int(max(reached)) if reached else None,
        "stay_tolerance": STAY_TOLERANCE,
        "seeds_staying_within_tolerance": len(stayed),
        "steps_to_stay_within_tolerance_mean": float(np.mean(stayed)) if stayed else None,
        "final_greedy_mean_return_mean": float(np.mean(finals)),
        "final_gap_to_optimum_mean": float(optimum - np.mean(finals)),
        "learning_steps_per_second_mean": float(np.mean(
            [p["learning_steps_per_second"] for p in per_seed])),
        "per_seed": per_seed,
    }


def report_table(summary: dict) -> str:
    """The Markdown body of ``--report``: one row per method (no wall times)."""
    rows = []
    for m in summary["methods"].values():
        stays = [p["steps_to_stay_within_tolerance"] for p in m["per_seed"]]
        rows.append([m["label"], f"{m['seeds_staying_within_tolerance']}/{len(stays)}",
                     ", ".join("never" if x is None else f"{x:,}" for x in stays),
                     "" if m["steps_to_stay_within_tolerance_mean"] is None
                     else f"{m['steps_to_stay_within_tolerance_mean']:,.0f}",
                     f"{m['final_greedy_mean_return_mean']:.3f}"])
    head = (f"{summary['domain']}: optimum (value iteration) {summary['optimal_mean_return']:.3f}"
            f" mean over {summary['n_start_states']} start states; {summary['steps_per_run']:,}"
            f" primitive steps per run, greedy policy evaluated every "
            f"{summary['eval_every_steps']:,} steps ({summary['evaluation']}).\n\n")
    table = markdown_table(
        ["method", f"seeds within {STAY_TOLERANCE} for good",
         f"steps until within {STAY_TOLERANCE} at every later evaluation (per seed)", "mean",
         "final greedy mean return (mean of seeds)"], rows)
    return head + table + "\n"


def _domain_name(args) -> str:
    return ("stochastic_" if args.stochastic else "") + ("fuel_taxi" if args.fuel else "taxi")


@user_errors
def main(argv: list[str] | None = None) -> int:
    args = _parse(argv)
    steps = args.steps or DEFAULT_STEPS[args.fuel]
    every = args.eval_every or DEFAULT_EVAL_EVERY[args.fuel] * (2 if args.stochastic else 1)
    args.out.mkdir(parents=True, exist_ok=True)

    config = taxi.TaxiConfig(fuel=args.fuel, stochastic=args.stochastic)
    mdp = taxi.taxi_mdp(config)
    solution = value_iteration(mdp.model, 1.0)
    optimum = float(mdp.model.start_probability @ solution.v[mdp.model.start_states])
    if args.stochastic:
        evaluator = ExactStartStateEvaluator(mdp, solution.v, tolerance=STAY_TOLERANCE)
    else:
        evaluator = StartStateEvaluator(mdp, solution.v)
    rows: list[dict] = []
    summary: dict = {
        "format_version": FORMAT_VERSION,
        "domain": _domain_name(args),
        "config": {k: (list(v) if isinstance(v, tuple) else v)
                   for k, v in vars(config).items()},
        "n_start_states": len(mdp.model.start_states),
        "steps_per_run": steps, "eval_every_steps": every, "seeds": args.seeds,
        "evaluation": ("exact expected return of the greedy policy, 200-step cap" if args.stochastic
                       else "one greedy rollout per start state"),
        "optimal_mean_return": optimum,
        "optimal_policy": optimal_reward_per_step(mdp.model, solution),
        "methods": {},
    }
    t_start = time.perf_counter()
    for method in args.methods:
        summary["methods"][method] = _run_method(method, config, mdp, evaluator, optimum, steps,
                                                 every, args.seeds, rows, not args.quiet)
    summary["wall_time_s"] = round(time.perf_counter() - t_start, 1)
    _write_outputs(args, summary, rows, optimum)
    return 0


def _write_outputs(args, summary: dict, rows: list[dict], optimum: float) -> None:
    buf = io.StringIO()
    fields = ["method", "seed", "eval_index", "steps", "greedy_mean_return", "fraction_optimal",
              "online_mean_return"]
    writer = csv.DictWriter(buf, fieldnames=fields)
    writer.writeheader()
    writer.writerows(rows)
    write_text(args.out / "curves.csv", buf.getvalue())
    write_text(args.out / "summary.json", json.dumps(summary, indent=2) + "\n")
    title = _domain_name(args).replace("_", " ").capitalize()
    png = plot(args.out, rows, optimum, title)
    opt = summary["optimal_policy"]
    print(f"optimal policy: mean return {opt['mean_return']:.3f} over {opt['mean_steps']:.2f} "
          f"steps = {opt['reward_per_step_renewal']:.3f} reward/step "
          f"(thesis claims {THESIS_REWARD_PER_STEP})")
    print(f"wrote {args.out / 'summary.json'}, {args.out / 'curves.csv'}, {png}")
    if args.report is not None:
        path = write_report(args.report, title=f"{title}: learning to within {STAY_TOLERANCE} "
                            f"of the optimum", body=report_table(summary), script=__file__,
                            argv=args.argv)
        print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())
