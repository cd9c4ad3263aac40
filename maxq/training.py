"""The one loop that owns the interaction: train a learner for a budget, evaluating its greedy
policy on every start state of a finite domain as it goes.

:func:`train` runs episodes of any learner with ``run_episode(mdp, stream, ...)`` (MAXQ-Q,
MAXQ-0, flat Q) until an episode or primitive-step budget is spent, and every
``eval_every_steps`` primitive steps evaluates the greedy policy with a
:class:`StartStateEvaluator`. The result, a :class:`LearningCurve`, holds both the online
training returns and the greedy evaluations, and the first step count at which the greedy
policy was optimal on every start state.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np
from tqdm import tqdm

from maxq.execution import run_polling_episode
from maxq.mdp import MDP, TabularMDP
from maxq.random_stream import RandomStream

GREEDY_MODES = ("hierarchical", "polling")


@dataclasses.dataclass(frozen=True)
class Evaluation:
    """The greedy policy's returns on every start state.

    Attributes:
        returns: return from each start state (in ``StartStateEvaluator.start_states`` order).
        optimal: per start state, whether it matched the optimum within the tolerance.
    """

    returns: np.ndarray
    optimal: np.ndarray

    @property
    def mean_return(self) -> float:
        return float(np.mean(self.returns))

    @property
    def all_optimal(self) -> bool:
        return bool(np.all(self.optimal))


class StartStateEvaluator:
    """Runs a learner's greedy policy from every start state of a tabular MDP and compares the
    returns with value-iteration optima.

    For deterministic models one rollout per start state gives the exact return; for stochastic
    ones the return is the mean of ``rollouts_per_start`` rollouts (a Monte-Carlo estimate,
    compared with ``tolerance``).

    Args:
        mdp: the tabular MDP (a fresh copy is used so training state is not disturbed).
        optimal_values: V* per state (e.g. ``value_iteration(model, gamma).v``).
        mode: ``"hierarchical"`` (MAXQ: the execution stack, each node greedy in its own
            values; flat Q: greedy) or ``"polling"`` (MAXQ only: re-evaluate from the root
            every step).
        max_steps: rollout cap (a policy stuck in a loop gets the partial return).
        tolerance: |return - V*| below which a start state counts as optimal.
        rollouts_per_start: rollouts per start state for stochastic models.
        seed: seed of the evaluation stream (stochastic models).
    """

    def __init__(self, mdp: TabularMDP, optimal_values: np.ndarray, *, mode: str = "hierarchical",
                 max_steps: int = 200, tolerance: float = 1e-6, rollouts_per_start: int = 20,
                 seed: int = 12345):
        if mode not in GREEDY_MODES:
            raise ValueError(f"StartStateEvaluator: unknown mode {mode!r}; valid: {list(GREEDY_MODES)}")
        self.mdp = TabularMDP(mdp.model, mdp.info.gamma)
        self.start_states = mdp.model.start_states.tolist()
        self.optimal = np.asarray(optimal_values)[mdp.model.start_states]
        self.mode = mode
        self.max_steps = max_steps
        self.tolerance = tolerance
        self.rollouts = 1 if mdp.model.deterministic else int(rollouts_per_start)
        self.seed = seed

    def __call__(self, learner) -> Evaluation:
        stream = RandomStream(self.seed)
        gamma = self.mdp.info.gamma
        out = np.empty(len(self.start_states))
        for k, s in enumerate(self.start_states):
            acc = 0.0
            for _ in range(self.rollouts):
                if self.mode == "polling":
                    acc += _discounted_polling(learner, self.mdp, stream, s, self.max_steps, gamma)
                else:
                    acc += _discounted_rollout(learner, self.mdp, stream, s, self.max_steps, gamma)
            out[k] = acc / self.rollouts
        return Evaluation(out, np.abs(out - self.optimal) <= self.tolerance)


def _discounted_rollout(learner, mdp, stream, s, max_steps, gamma) -> float:
    if gamma == 1.0:
        return learner.run_episode(mdp, stream, learn=False, state=s, max_steps=max_steps).total_reward
    rewards = _RewardRecorder(mdp)
    learner.run_episode(rewards, stream, learn=False, state=s, max_steps=max_steps)
    return rewards.discounted(gamma)


def _discounted_polling(learner, mdp, stream, s, max_steps, gamma) -> float:
    rewards = _RewardRecorder(mdp)
    run_polling_episode(learner, rewards, stream, state=s, max_steps=max_steps)
    return rewards.discounted(gamma)


class _RewardRecorder:
    """Wraps an MDP and records rewards (for discounted returns of greedy rollouts)."""

    def __init__(self, mdp):
        self._mdp = mdp
        self.info = mdp.info
        self.rewards: list[float] = []

    def reset(self, stream, state=None):
        self.rewards = []
        return self._mdp.reset(stream, state)

    def step(self, action):
        out = self._mdp.step(action)
        self.rewards.append(out[1])
        return out

    def discounted(self, gamma: float) -> float:
        total = 0.0
        for r in reversed(self.rewards):
            total = r + gamma * total
        return total


@dataclasses.dataclass
class LearningCurve:
    """What :func:`train` measured.

    Attributes:
        episode_steps: cumulative primitive steps at the end of each training episode.
        episode_returns: undiscounted return of each training episode (with exploration).
        eval_steps: cumulative primitive steps at each greedy evaluation.
        eval_mean_returns: mean greedy return over the start states at each evaluation.
        eval_fraction_optimal: fraction of start states where the greedy policy was optimal.
        steps_to_optimal: cumulative steps at the first evaluation with every start state
            optimal (None if never).
        wall_time_s: seconds spent in training episodes (evaluation excluded).
    """

    episode_steps: list[int] = dataclasses.field(default_factory=list)
    episode_returns: list[float] = dataclasses.field(default_factory=list)
    eval_steps: list[int] = dataclasses.field(default_factory=list)
    eval_mean_returns: list[float] = dataclasses.field(default_factory=list)
    eval_fraction_optimal: list[float] = dataclasses.field(default_factory=list)
    steps_to_optimal: int | None = None
    wall_time_s: float = 0.0

    @property
    def steps_per_second(self) -> float:
        steps = self.episode_steps[-1] if self.episode_steps else 0
        return steps / self.wall_time_s if self.wall_time_s > 0 else float("nan")


def train(learner, mdp: MDP, stream: RandomStream, *, max_steps: int | None = None,
          max_episodes: int | None = None, max_episode_steps: int = 1000,
          evaluator: Callable | None = None, eval_every_steps: int = 5000,
          stop_when_optimal: bool = False, progress: bool = False,
          label: str = "train") -> LearningCurve:
    """Train ``learner`` on ``mdp`` until ``max_steps`` primitive steps or ``max_episodes``.

    Args:
        learner: a MaxqLearner or FlatQLearner (anything with ``run_episode``).
        mdp: the MDP to learn in.
        stream: the run's random stream.
        max_steps: primitive-step budget (checked between episodes).
        max_episodes: episode budget.
        max_episode_steps: truncate a training episode after this many steps.
        evaluator: e.g. a :class:`StartStateEvaluator`, called every ``eval_every_steps``.
        eval_every_steps: evaluation period in primitive steps.
        stop_when_optimal: stop at the first evaluation with every start state optimal.
        progress: show a tqdm bar over primitive steps (or episodes).
        label: the bar's label.
    """
    if max_steps is None and max_episodes is None:
        raise ValueError("train: give max_steps or max_episodes")
    curve = LearningCurve()
    start_steps = learner.total_steps
    next_eval = start_steps
    bar = None
    if progress:
        bar = tqdm(total=max_steps if max_steps is not None else max_episodes, desc=label,
                   unit="step" if max_steps is not None else "ep", leave=False,
                   disable=None, mininterval=1.0)
    episodes = 0
    busy = 0.0
    while True:
        done_steps = learner.total_steps - start_steps
        if evaluator is not None and learner.total_steps >= next_eval:
            ev = evaluator(learner)
            curve.eval_steps.append(done_steps)
            curve.eval_mean_returns.append(ev.mean_return)
            curve.eval_fraction_optimal.append(float(np.mean(ev.optimal)))
            if ev.all_optimal and curve.steps_to_optimal is None:
                curve.steps_to_optimal = done_steps
                if stop_when_optimal:
                    break
            while next_eval <= learner.total_steps:
                next_eval += eval_every_steps
        if max_steps is not None and done_steps >= max_steps:
            break
        if max_episodes is not None and episodes >= max_episodes:
            break
        t0 = time.perf_counter()
        result = learner.run_episode(mdp, stream, max_steps=max_episode_steps)
        busy += time.perf_counter() - t0
        episodes += 1
        curve.episode_steps.append(learner.total_steps - start_steps)
        curve.episode_returns.append(result.total_reward)
        if bar is not None:
            bar.update(result.steps if max_steps is not None else 1)
    if bar is not None:
        bar.close()
    curve.wall_time_s = busy
    return curve
