"""Stochastic domains: per-visit learning rates, their automatic choice, stochastic Taxi, and
the exact evaluation of greedy policies."""

import numpy as np
import pytest

from maxq.domains import taxi
from maxq.exploration import EpsilonGreedy
from maxq.flat_q import FlatQLearner
from maxq.maxq_q import MaxqLearner
from maxq.mdp import MDPInfo
from maxq.planning import policy_evaluation, value_iteration
from maxq.policy_chain import ExactStartStateEvaluator
from maxq.random_stream import RandomStream
from maxq.schedules import (STOCHASTIC_LEARNING_RATE, VISIT_LOOKUP, Constant, InverseDecay,
                            PolynomialVisitDecay, VisitCount, default_learning_rate, is_per_visit,
                            visit_rate_lookup)
from maxq.training import StartStateEvaluator, train

STOCHASTIC = taxi.TaxiConfig(stochastic=True)


@pytest.fixture(scope="module")
def stochastic_taxi():
    mdp = taxi.taxi_mdp(STOCHASTIC)
    return mdp, value_iteration(mdp.model, 1.0)


@pytest.mark.parametrize("schedule", [VisitCount(1.0), VisitCount(10.0),
                                      PolynomialVisitDecay(0.8), PolynomialVisitDecay(1.0)],
                         ids=repr)
def test_visit_schedules_are_robbins_monro_and_vectorised(schedule):
    n = np.arange(200_000)
    rates = schedule.rates(n)
    assert schedule(0) == 1.0 and np.all(np.diff(rates) < 0)
    np.testing.assert_allclose(rates[:50], [schedule(int(k)) for k in range(50)])
    # sum of squares converges (bounded tail), the sum keeps growing like a (log) power
    assert np.sum(rates ** 2) < 200 and np.sum(rates) > 10
    assert np.sum(rates[100_000:]) > 0.01 * np.sum(rates[:100_000])
    assert is_per_visit(schedule) and len(visit_rate_lookup(schedule)) == VISIT_LOOKUP


@pytest.mark.parametrize("bad", [lambda: VisitCount(0.0), lambda: PolynomialVisitDecay(0.5),
                                 lambda: PolynomialVisitDecay(1.2)])
def test_bad_visit_schedules_are_clear_errors(bad):
    with pytest.raises(ValueError, match="must be"):
        bad()


def test_default_rate_follows_determinism():
    assert default_learning_rate(True) == Constant(1.0)
    assert default_learning_rate(False) is STOCHASTIC_LEARNING_RATE
    assert default_learning_rate(None) is STOCHASTIC_LEARNING_RATE  # unknown counts as stochastic
    assert not is_per_visit(Constant(1.0)) and not is_per_visit(InverseDecay(0.5, 2000))
    det = taxi.taxi_mdp()
    sto = taxi.taxi_mdp(STOCHASTIC)
    assert det.info.deterministic is True and sto.info.deterministic is False
    assert MDPInfo(n_actions=2, gamma=1.0).deterministic is None
    h = taxi.taxi_hierarchy()
    expl = taxi.maxq_exploration()
    assert MaxqLearner(h, det.info, exploration=expl).learning_rate.default == Constant(1.0)
    learner = MaxqLearner(h, sto.info, exploration=expl)
    assert learner.learning_rate.default is STOCHASTIC_LEARNING_RATE
    assert "visits/Root" in learner.tables() and "visits/north" in learner.tables()
    assert "visits/Root" not in MaxqLearner(h, det.info, exploration=expl).tables()
    flat = FlatQLearner(sto.info, exploration=EpsilonGreedy(0.1))
    assert flat.learning_rate.default is STOCHASTIC_LEARNING_RATE and "visits" in flat.tables()
    assert taxi.maxq_learning_rate(STOCHASTIC).default is STOCHASTIC_LEARNING_RATE
    assert taxi.flat_learning_rate(STOCHASTIC) is STOCHASTIC_LEARNING_RATE


def test_stochastic_flag_is_dietterichs_noisy_taxi(stochastic_taxi):
    mdp, solution = stochastic_taxi
    assert STOCHASTIC.move_success_probability == taxi.STOCHASTIC_MOVE_SUCCESS == 0.8
    assert STOCHASTIC == taxi.TaxiConfig(move_success_probability=0.8)
    assert taxi.TaxiConfig(move_success_probability=0.9).stochastic
    model = mdp.model
    enc = taxi.encoding(STOCHASTIC)
    # every move: 0.8 where intended, 0.1 to each side (Dietterich 2000, section 7.1)
    for s in range(model.n_states):
        r, c, p, d = enc.decode(s)
        for a in taxi.MOVES:
            got: dict = {}
            for q, s2 in zip(model.probability[s, a], model.next_state[s, a]):
                got[int(s2)] = got.get(int(s2), 0.0) + q
            want: dict = {}
            left, right = taxi.SLIPS[a]
            for q, m in ((0.8, a), (0.1, left), (0.1, right)):
                s2 = enc.encode(*taxi._move(r, c, m), p, d)
                want[s2] = want.get(s2, 0.0) + q
            assert got == pytest.approx(want), (s, a)
    optimum = solution.v[model.start_states].mean()
    assert optimum == pytest.approx(3.9546, abs=1e-4)
    fuel = taxi.taxi_model(taxi.TaxiConfig(fuel=True, stochastic=True))
    assert not fuel.deterministic
    assert value_iteration(fuel, 1.0).v[fuel.start_states].mean() == pytest.approx(-2.0537, abs=1e-4)


def test_exact_evaluator_agrees_with_policy_evaluation_and_rollouts(stochastic_taxi):
    mdp, solution = stochastic_taxi
    learner = FlatQLearner(mdp.info, exploration=EpsilonGreedy(0.1))
    learner.set_tables({"Q": solution.q, "cooling_counts": np.array([0]),
                        "visits": np.zeros_like(solution.q, dtype=np.int64)})
    exact = ExactStartStateEvaluator(mdp, solution.v, max_steps=400)
    v = policy_evaluation(mdp.model, learner.greedy_policy(), 1.0)
    np.testing.assert_allclose(exact.returns(learner), v[mdp.model.start_states], atol=1e-6)
    # the hierarchical policy of a partly trained MAXQ-Q learner: exact vs 60 rollouts a start
    maxq = MaxqLearner(taxi.taxi_hierarchy(), mdp.info, exploration=taxi.maxq_exploration())
    train(maxq, mdp, RandomStream(3), max_steps=20_000)
    mc = StartStateEvaluator(mdp, solution.v, rollouts_per_start=60)(maxq).mean_return
    assert ExactStartStateEvaluator(mdp, solution.v)(maxq).mean_return == pytest.approx(mc, abs=0.1)


def _stay_within(curve, optimum, tolerance=0.1):
    values = np.asarray(curve.eval_mean_returns)
    ok = np.abs(values - optimum) < tolerance
    later = [bool(ok[k:].all()) for k in range(len(ok))]
    return curve.eval_steps[later.index(True)] if any(later) else None


@pytest.mark.parametrize("rate,reaches", [(None, True), (1.0, False)], ids=["default", "rate_1"])
def test_maxq_q_on_stochastic_taxi_reaches_optimum_and_stays_only_with_visit_rates(
        stochastic_taxi, rate, reaches):
    """The library default (a per-visit rate) gets within 0.1 of the optimum and stays there;
    the deterministic domain's rate 1 does not."""
    mdp, solution = stochastic_taxi
    optimum = solution.v[mdp.model.start_states].mean()
    learner = MaxqLearner(taxi.taxi_hierarchy(STOCHASTIC), mdp.info,
                          exploration=taxi.maxq_exploration(STOCHASTIC),
                          learning_rate=taxi.maxq_learning_rate(STOCHASTIC) if rate is None
                          else rate)
    curve = train(learner, mdp, RandomStream(0), max_steps=STAY_BUDGET,
                  evaluator=ExactStartStateEvaluator(mdp, solution.v), eval_every_steps=10_000)
    stay = _stay_within(curve, optimum)
    assert (stay is not None and stay <= STAY_BUDGET // 2) == reaches, curve.eval_mean_returns


STAY_BUDGET = 150_000
