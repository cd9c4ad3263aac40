"""The execution stack (A.2.1), EvaluateMaxNode over all children (A.2.3), polling, projection."""

import numpy as np
import pytest

from maxq.execution import flat_q_projection, highest_terminated, run_polling_episode
from maxq.exploration import EpsilonGreedy
from maxq.hierarchy import Abstraction, Hierarchy, MaxNode
from maxq.maxq_q import HierarchyError, MaxqLearner
from maxq.mdp import TabularModel, TabularMDP
from maxq.random_stream import RandomStream

N = 7  # a corridor 0..6; 6 is absorbing
RIGHT, LEFT = 0, 1


def corridor_mdp() -> TabularMDP:
    outcomes = []
    for s in range(N):
        outcomes.append([[(1.0, min(s + 1, N - 1), -1.0, s + 1 >= N - 1)],
                         [(1.0, max(s - 1, 0), -1.0, False)]])
    return TabularMDP(TabularModel.from_outcomes(outcomes, [0]), 1.0)


def corridor_hierarchy() -> Hierarchy:
    """Root -> A, C; A (ends at s >= 3) -> B; B (ends at s >= 5) -> right; C -> right."""
    ident = Abstraction.identity(N)
    s = np.arange(N)
    return Hierarchy([
        MaxNode.composite("Root", children=("A", "C"), terminated=np.zeros(N, bool), abstraction=ident),
        MaxNode.composite("A", children=("B",), terminated=s >= 3, abstraction=ident),
        MaxNode.composite("B", children=("right",), terminated=s >= 5, abstraction=ident),
        MaxNode.composite("C", children=("right",), terminated=np.zeros(N, bool), abstraction=ident),
        MaxNode.primitive("right", action=RIGHT, abstraction=Abstraction.constant()),
    ], root="Root", n_actions=2)


def test_highest_terminated_rule():
    term = [lambda s: s >= 9, lambda s: s >= 3, lambda s: s >= 1]
    assert highest_terminated([0, 1, 2], term, 0, False) is None
    assert highest_terminated([0, 1, 2], term, 1, False) == 2
    assert highest_terminated([0, 1, 2], term, 4, False) == 1  # pops 1 and 2 (above it)
    assert highest_terminated([0, 1, 2], term, 0, True) == 0   # absorbing: everything


def test_terminated_ancestor_pops_everything_below_it():
    mdp = corridor_mdp()
    learner = MaxqLearner(corridor_hierarchy(), mdp.info, exploration=EpsilonGreedy(0.0),
                          learning_rate=1.0)
    trace = []
    result = learner.run_episode(mdp, RandomStream(0), trace=trace)
    assert result.terminated and result.steps == 6
    stacks = [t[0] for t in trace]
    # B would run until s = 5, but A terminates at s = 3: A and B end together there.
    assert stacks[:3] == [("Root", "A", "B", "right")] * 3
    assert stacks[3:] == [("Root", "C", "right")] * 3
    assert [t[2] for t in trace] == [1, 2, 3, 4, 5, 6]
    stream = RandomStream(1)
    for _ in range(5):
        learner.run_episode(mdp, stream)
    tables = learner.tables()
    # B was interrupted (its own goal s >= 5 never held): A's completion of B is not updated...
    assert np.all(tables["C/A"] == 0.0)
    # ... while A did complete, so Root's completion for A converges to C's cost from s = 3.
    np.testing.assert_allclose(tables["C/Root"][:3, 0], -3.0)
    np.testing.assert_allclose(tables["C/C"][3:6, 0], [-2.0, -1.0, 0.0])
    np.testing.assert_allclose(tables["V/right"], [-1.0])


def bandit():
    """One state, three terminal actions worth 1, 5, 2."""
    outcomes = [[[(1.0, 0, r, True)] for r in (1.0, 5.0, 2.0)]]
    mdp = TabularMDP(TabularModel.from_outcomes(outcomes, [0]), 1.0)
    c = Abstraction.constant()
    h = Hierarchy([MaxNode.composite("Root", children=("a", "b", "c"), terminated=np.zeros(1, bool),
                                     abstraction=c)] +
                  [MaxNode.primitive(n, action=k, abstraction=c) for k, n in enumerate("abc")],
                  root="Root", n_actions=3)
    return mdp, h


def test_evaluate_max_node_takes_the_best_of_all_children():
    """A.2.3 as printed returns inside its loop (always the first child); it must not."""
    mdp, h = bandit()
    learner = MaxqLearner(h, mdp.info, exploration=EpsilonGreedy(1.0), learning_rate=1.0)
    stream = RandomStream(3)
    for _ in range(30):
        learner.run_episode(mdp, stream)
    value, action = learner.evaluate(h.root, 0)
    assert (value, action) == (5.0, 1)
    assert learner.greedy_action(0) == 1
    assert learner.q_values(h.root, 0) == {"a": 1.0, "b": 5.0, "c": 2.0}
    assert run_polling_episode(learner, mdp, stream) == (5.0, 1, True)
    q = flat_q_projection(learner, 1)
    np.testing.assert_allclose(q, [[1.0, 5.0, 2.0]])


def test_composite_with_no_runnable_child_is_a_clear_error():
    mdp = corridor_mdp()
    s = np.arange(N)
    ident = Abstraction.identity(N)
    h = Hierarchy([
        MaxNode.composite("Root", children=("A",), terminated=np.zeros(N, bool), abstraction=ident),
        MaxNode.composite("A", children=("right",), terminated=s >= 0, abstraction=ident),
        MaxNode.primitive("right", action=RIGHT, abstraction=Abstraction.constant())],
        root="Root", n_actions=2)
    learner = MaxqLearner(h, mdp.info, exploration=EpsilonGreedy(0.0), learning_rate=1.0)
    with pytest.raises(HierarchyError, match="'Root' is not terminated in state 0"):
        learner.run_episode(mdp, RandomStream(0))
