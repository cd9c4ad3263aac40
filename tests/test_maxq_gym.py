"""The Gymnasium adapter: MAXQ-Q on Gymnasium's Taxi-v3 (v4 where v3 is retired), flat Q on
slippery FrozenLake and rainy Taxi (stochastic)."""

import warnings

import numpy as np
import pytest

import gymnasium as gym

from maxq.domains import taxi
from maxq.exploration import EpsilonGreedy
from maxq.flat_q import FlatQLearner
from maxq.gym_adapter import (GymnasiumMDP, make_taxi, set_toy_text_state,
                              tabular_model_from_toy_text, taxi_hierarchy_for_gym)
from maxq.maxq_q import MaxqLearner
from maxq.mdp import TabularMDP
from maxq.planning import value_iteration
from maxq.policy_chain import ExactStartStateEvaluator
from maxq.random_stream import RandomStream
from maxq.schedules import STOCHASTIC_LEARNING_RATE, InverseDecay
from maxq.training import StartStateEvaluator, train


@pytest.fixture(scope="module")
def env():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the v3 -> v4 fallback notice
        e, made = make_taxi("v3")
    assert made in ("Taxi-v3", "Taxi-v4")
    yield e
    e.close()


def test_make_taxi_reports_what_it_made():
    registered = "Taxi-v3" in gym.registry
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        e, made = make_taxi("v3")
    e.close()
    notices = [str(w.message) for w in caught if "Taxi-v3 is not available" in str(w.message)]
    if registered:  # older gymnasium: v3 itself, no notice
        assert made == "Taxi-v3" and not notices
    else:  # gymnasium >= 1.4 retired v3
        assert made == "Taxi-v4" and len(notices) == 1


def test_gym_model_is_our_taxi_with_drop_rule(env):
    ours = taxi.taxi_model(taxi.TaxiConfig(wrong_putdown="drop"))
    theirs = tabular_model_from_toy_text(env)
    np.testing.assert_array_equal(theirs.next_state, ours.next_state)
    np.testing.assert_array_equal(theirs.reward, ours.reward)
    np.testing.assert_array_equal(theirs.terminated, ours.terminated)
    np.testing.assert_array_equal(theirs.start_states, ours.start_states)


def test_non_discrete_env_is_rejected():
    with pytest.raises(ValueError, match="observation space must be Discrete"):
        GymnasiumMDP(gym.make("CartPole-v1"), 1.0)


def test_maxq_q_on_gym_taxi_reaches_optimal_mean_return(env):
    mdp = GymnasiumMDP(env, 1.0, state_setter=set_toy_text_state)
    assert mdp.info.horizon == 200 and mdp.info.n_states == 500
    model = tabular_model_from_toy_text(env)
    solution = value_iteration(model, 1.0)
    optimum = float(solution.v[model.start_states].mean())
    assert optimum == pytest.approx(7.93, abs=1e-9)
    learner = MaxqLearner(taxi_hierarchy_for_gym(env), mdp.info,
                          exploration=taxi.maxq_exploration(), learning_rate=taxi.LEARNING_RATE)
    evaluator = StartStateEvaluator(TabularMDP(model, 1.0), solution.v)
    curve = train(learner, mdp, RandomStream(0), max_steps=150_000, evaluator=evaluator,
                  eval_every_steps=2_000, stop_when_optimal=True)
    assert curve.steps_to_optimal is not None
    # and through the Gymnasium env itself, from every one of its 300 start states
    stream = RandomStream(1)
    returns = [learner.run_episode(mdp, stream, learn=False, state=int(s)).total_reward
               for s in model.start_states]
    assert np.mean(returns) == pytest.approx(optimum, abs=1e-9)


def test_flat_q_on_slippery_frozen_lake_picks_visit_rate_and_reaches_optimum():
    """A stochastic Gymnasium env: the adapter says so (from the env's published model), the
    learner's default learning rate is the per-visit one, and its greedy policy's exact return
    reaches the value-iteration optimum."""
    env = gym.make("FrozenLake-v1", is_slippery=True)
    mdp = GymnasiumMDP(env, 0.95, state_setter=set_toy_text_state)
    assert mdp.info.deterministic is False
    assert GymnasiumMDP(gym.make("FrozenLake-v1", is_slippery=False), 0.95).info.deterministic
    model = tabular_model_from_toy_text(env)
    solution = value_iteration(model, 0.95)
    learner = FlatQLearner(mdp.info, exploration=EpsilonGreedy(InverseDecay(1.0, 500)))
    assert learner.learning_rate.default is STOCHASTIC_LEARNING_RATE
    evaluator = ExactStartStateEvaluator(TabularMDP(model, 0.95), solution.v, max_steps=100)
    train(learner, mdp, RandomStream(0), max_steps=FROZEN_LAKE_STEPS)
    got = evaluator(learner).mean_return
    optimum = float(solution.v[model.start_states].mean())
    # the 100-step cap costs the optimal policy < 0.001 here
    assert got == pytest.approx(optimum, abs=0.005), (got, optimum)
    env.close()


FROZEN_LAKE_STEPS = 160_000


@pytest.mark.slow  # stochastic Taxi without Gymnasium stays fast in test_maxq_stochastic
def test_maxq_q_on_rainy_gym_taxi_reaches_optimum_and_stays():
    """Gymnasium's rainy Taxi (Dietterich's stochastic Taxi, except that a blocked move does not
    slip; the same optimum 3.95): MAXQ-Q with abstraction and the default (per-visit) rate,
    through the adapter, is within 0.1 of the optimum from some evaluation on."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        env, _ = make_taxi("v3", is_rainy=True)
    mdp = GymnasiumMDP(env, 1.0, state_setter=set_toy_text_state)
    assert mdp.info.deterministic is False
    model = tabular_model_from_toy_text(env)
    solution = value_iteration(model, 1.0)
    optimum = float(solution.v[model.start_states].mean())
    assert optimum == pytest.approx(3.9546, abs=1e-4)
    learner = MaxqLearner(taxi_hierarchy_for_gym(env), mdp.info,
                          exploration=taxi.maxq_exploration())
    assert learner.learning_rate.default is STOCHASTIC_LEARNING_RATE
    curve = train(learner, mdp, RandomStream(0), max_steps=RAINY_STEPS, eval_every_steps=10_000,
                  evaluator=ExactStartStateEvaluator(TabularMDP(model, 1.0), solution.v))
    ok = np.abs(np.asarray(curve.eval_mean_returns) - optimum) < 0.1
    assert ok[len(ok) // 2:].all(), curve.eval_mean_returns
    env.close()


RAINY_STEPS = 200_000
