"""The learners' speed-ups change no number: digests of learned tables, training curves and
turn-aware distance maps equal the ones recorded from the code before them (issue 22).

The digests were made by running these same functions on that code (MAXQ-Q on deterministic
and stochastic Taxi, USAR MAXQ training with one and two robots, and 40 random occupancy
grids' turn-aware distances and every cell's path). A change meant to keep behaviour keeps
them; one meant to alter it re-records them and says so.
"""

import copy
import hashlib
import json

import numpy as np
import pytest

from maxq.domains import taxi
from maxq.domains.usar import experiments as E
from maxq.domains.usar.planning import distance_map
from maxq.domains.usar.team_map import OccupancyGrid
from maxq.maxq_q import MaxqLearner
from maxq.random_stream import RandomStream
from maxq.training import train


def _tables_digest(learner, extra=()) -> str:
    h = hashlib.sha256()
    tables = learner.tables()
    for key in sorted(tables):
        h.update(key.encode())
        h.update(np.ascontiguousarray(tables[key]).tobytes())
    h.update(json.dumps(list(extra)).encode())
    return h.hexdigest()[:16]


def _taxi_digest(config: taxi.TaxiConfig, steps: int) -> str:
    mdp = taxi.taxi_mdp(config)
    learner = MaxqLearner(taxi.taxi_hierarchy(config), mdp.info,
                          exploration=taxi.maxq_exploration(config),
                          learning_rate=taxi.maxq_learning_rate(config))
    curve = train(learner, mdp, RandomStream(3), max_steps=steps)
    return _tables_digest(learner, curve.episode_returns)


@pytest.mark.parametrize("config, steps, digest", [
    (taxi.TaxiConfig(), 30_000, "aaab43552ef93135"),
    (taxi.TaxiConfig(stochastic=True), 20_000, "c8859352b2d5b949"),
])
def test_maxq_q_on_taxi_learns_the_recorded_tables(config, steps, digest):
    assert _taxi_digest(config, steps) == digest


@pytest.mark.parametrize("robots, digest", [(1, "931690918d0d7b0d"), (2, "d0d57a6dbd7d31ad")])
def test_usar_training_learns_the_recorded_tables(robots, digest):
    result = E.train("maxq", maps=2, trials=3, robots=robots, seed=0,
                     control_mode="semi-autonomous", progress=False)
    assert _tables_digest(result.learner, [result.steps, [c["explored_fraction"]
                                                          for c in result.curve]]) == digest


def test_turn_aware_distances_and_paths_are_the_recorded_ones():
    rng = np.random.default_rng(0)
    h = hashlib.sha256()
    for _ in range(40):
        n, m = (int(v) for v in rng.integers(3, 20, 2))
        g = OccupancyGrid((int(rng.integers(-5, 5)), int(rng.integers(-5, 5))), (n, m))
        g.cls[:] = rng.choice([-1, 0, 0, 0, 1, 2, 3, 4, 5], size=(n, m))
        g.wall[:] = rng.random((n, m, 4)) < 0.15
        start = (g.row0 + int(rng.integers(0, n)), g.col0 + int(rng.integers(0, m)))
        dm = distance_map(g, start, climb_cost=3.0, blocked={(g.row0 + 1, g.col0 + 1)},
                          turn_cost=float(rng.choice([0.0, 1.3])),
                          heading=int(rng.integers(0, 4)), hard_turns={(g.row0 + 2, g.col0 + 2)},
                          hard_turn_cost=2.0)
        h.update(dm.dist.tobytes())
        h.update(json.dumps([dm.path_to(g.row0 + i, g.col0 + j)
                             for i in range(n) for j in range(m)]).encode())
    assert h.hexdigest()[:16] == "a8861346356bb256"


def test_a_copy_learns_on_without_the_originals_memoised_values():
    """A deep copy (a Drake Context clone) starts with an empty value memo, and after the
    original and the copy learn from different steps both evaluate what fresh learners with
    the same tables evaluate."""
    mdp = taxi.taxi_mdp()
    make = lambda: MaxqLearner(taxi.taxi_hierarchy(), mdp.info,  # noqa: E731
                               exploration=taxi.maxq_exploration(), learning_rate=1.0)
    learner = make()
    train(learner, mdp, RandomStream(0), max_steps=5_000)
    twin = copy.deepcopy(learner)
    assert twin._memo == {} and twin._memo is not learner._memo
    train(learner, mdp, RandomStream(1), max_steps=2_000)
    train(twin, mdp, RandomStream(2), max_steps=2_000)
    for trained in (learner, twin):
        fresh = make()
        fresh.set_tables(trained.tables())
        for s in range(0, 500, 7):
            assert trained.evaluate(0, s) == fresh.evaluate(0, s)
