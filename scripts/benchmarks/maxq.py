"""Benchmark section ``maxq``: primitive steps per second of learning on Taxi.

MAXQ-Q (state abstraction, the tuned Taxi settings) and flat Q-learning each learn from scratch
for a fixed number of primitive steps (no evaluation in the timed part); MAXQ-Q is also timed
for a further stretch after it has converged (short episodes: more subtask invocations and
EvaluateMaxNode calls per step), and once through the Gymnasium adapter (Taxi-v3/v4).
Each timing is the best of ``REPEATS`` identical seeded runs (the machine is shared; the best
run is the one least disturbed).
"""

from __future__ import annotations

import pathlib
import time
import warnings

from maxq.domains import taxi
from maxq.flat_q import FlatQLearner
from maxq.gym_adapter import GymnasiumMDP, make_taxi, taxi_hierarchy_for_gym
from maxq.maxq_q import MaxqLearner
from maxq.random_stream import RandomStream
from maxq.training import train

LEARN_STEPS = 200_000
CONVERGED_STEPS = 100_000
GYM_STEPS = 30_000
REPEATS = 3


def _rate(learner, mdp, stream, steps: int) -> float:
    start = learner.total_steps
    t0 = time.perf_counter()
    train(learner, mdp, stream, max_steps=steps)
    return (learner.total_steps - start) / (time.perf_counter() - t0)


def _maxq_rates() -> tuple[float, float]:
    mdp = taxi.taxi_mdp()
    maxq = MaxqLearner(taxi.taxi_hierarchy(), mdp.info, exploration=taxi.maxq_exploration(),
                       learning_rate=taxi.LEARNING_RATE)
    stream = RandomStream(0)
    return _rate(maxq, mdp, stream, LEARN_STEPS), _rate(maxq, mdp, stream, CONVERGED_STEPS)


def _flat_rate() -> float:
    mdp = taxi.taxi_mdp()
    flat = FlatQLearner(mdp.info, exploration=taxi.flat_exploration(),
                        learning_rate=taxi.LEARNING_RATE)
    return _rate(flat, mdp, RandomStream(0), LEARN_STEPS)


def _gym_rate() -> tuple[float, str]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        env, env_id = make_taxi("v3")
    gym_mdp = GymnasiumMDP(env, 1.0)
    learner = MaxqLearner(taxi_hierarchy_for_gym(env), gym_mdp.info,
                          exploration=taxi.maxq_exploration(), learning_rate=taxi.LEARNING_RATE)
    rate = _rate(learner, gym_mdp, RandomStream(0), GYM_STEPS)
    env.close()
    return rate, env_id


def run(out_dir: pathlib.Path) -> dict:
    maxq = [_maxq_rates() for _ in range(REPEATS)]
    maxq_rate = max(m[0] for m in maxq)
    maxq_converged = max(m[1] for m in maxq)
    flat_rate = max(_flat_rate() for _ in range(REPEATS))
    gym = [_gym_rate() for _ in range(REPEATS)]
    gym_rate = max(g[0] for g in gym)
    return {
        "maxq_q_taxi_learning_steps_per_s": round(maxq_rate),
        "maxq_q_taxi_converged_steps_per_s": round(maxq_converged),
        "flat_q_taxi_learning_steps_per_s": round(flat_rate),
        "flat_over_maxq_speed_ratio": round(flat_rate / maxq_rate, 2),
        "maxq_q_gymnasium_steps_per_s": round(gym_rate),
        "gymnasium_env": gym[0][1],
        "learn_steps": LEARN_STEPS,
        "repeats_best_of": REPEATS,
        "target_maxq_steps_per_s": 150_000,  # issue 22
        "target_gymnasium_steps_per_s": 60_000,
    }
