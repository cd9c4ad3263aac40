"""Exact expected returns of a learner's greedy policy on a stochastic tabular MDP.

On a stochastic model, :class:`maxq.training.StartStateEvaluator` estimates the greedy
policy's return from rollouts, whose noise (about 0.05 on stochastic Taxi with 20 rollouts per
start) is as large as the gaps worth measuring there. :class:`ExactStartStateEvaluator` computes
it instead: the greedy policy together with the model is a Markov chain, over states for flat Q
and over (state, execution stack) for MAXQ's hierarchical policy (Appendix A.2.1: what a node
chooses depends on the subtasks still running), so the expected return within ``max_steps``
steps (the rollout cap of the sampling evaluator; a policy that loops earns its partial
return) is ``max_steps`` backups over the chain's reachable part.

Usage::

    evaluator = ExactStartStateEvaluator(mdp, value_iteration(mdp.model, 1.0).v)
    train(learner, mdp, stream, max_steps=..., evaluator=evaluator)

It reads the learner's tables through its greedy decisions only (``descend`` and
``finish_step(learn=False)`` for :class:`~maxq.maxq_q.MaxqLearner`, ``greedy_action`` for
:class:`~maxq.flat_q.FlatQLearner`) and writes nothing.
"""

from __future__ import annotations

import numpy as np

from maxq.mdp import TabularMDP
from maxq.training import Evaluation


def _maxq_decisions(learner):
    """``decide(key, s) -> (action, after)`` for the hierarchical greedy policy, where key is
    the execution stack (node indices) and ``after(s2, r, term) -> next key`` (None: ended)."""
    kids = learner._kids

    def decide(key, s):
        f_node = list(key)
        f_child = [kids[a].index(b) for a, b in zip(key, key[1:])] + [-1]
        f_seq = [[] for _ in key]
        j = learner.descend(f_node, f_child, f_seq, s, False, None)

        def after(s2, r, term):
            nodes, child, seq = f_node[:], f_child[:], [[] for _ in f_node]
            learner.finish_step(nodes, child, seq, s, j, r, s2, term, learn=False)
            return tuple(nodes) if nodes else None

        return learner._act[j], after

    return decide, (learner.hierarchy.root,)


def _flat_decisions(learner):
    def decide(key, s):
        return learner.greedy_action(s), lambda s2, r, term: None if term else ()
    return decide, ()


class ExactStartStateEvaluator:
    """The greedy policy's exact expected return (undiscounted or discounted, within
    ``max_steps`` steps) from every start state of a tabular MDP, against V*.

    Args:
        mdp: the tabular MDP (its model is read, never run).
        optimal_values: V* per state.
        max_steps: the step cap, as :class:`~maxq.training.StartStateEvaluator`'s.
        tolerance: |return - V*| below which a start state counts as optimal.
    """

    def __init__(self, mdp: TabularMDP, optimal_values: np.ndarray, *, max_steps: int = 200,
                 tolerance: float = 1e-6):
        self.model = mdp.model
        self.gamma = float(mdp.info.gamma)
        self.start_states = mdp.model.start_states.tolist()
        self.optimal = np.asarray(optimal_values)[mdp.model.start_states]
        self.max_steps = int(max_steps)
        self.tolerance = tolerance

    def __call__(self, learner) -> Evaluation:
        returns = self.returns(learner)
        return Evaluation(returns, np.abs(returns - self.optimal) < self.tolerance)

    def returns(self, learner) -> np.ndarray:
        """Expected return from each start state (``start_states`` order)."""
        decide, top = (_maxq_decisions(learner) if hasattr(learner, "descend")
                       else _flat_decisions(learner))
        m = self.model
        index: dict = {}
        keys: list = []
        edges: list = []  # per chain node: [(probability, reward, next chain node or -1)]

        def node(key, s) -> int:
            k = (key, s)
            if k not in index:
                index[k] = len(keys)
                keys.append(k)
            return index[k]

        starts = [node(top, s) for s in self.start_states]
        done = 0
        while done < len(keys):
            key, s = keys[done]
            a, after = decide(key, s)
            out = []
            for p, s2, r, term in zip(m.probability[s, a], m.next_state[s, a], m.reward[s, a],
                                      m.terminated[s, a]):
                if p > 0:
                    nxt = after(int(s2), float(r), bool(term))
                    out.append((float(p), float(r), -1 if nxt is None else node(nxt, int(s2))))
            edges.append(out)
            done += 1
        rows, cols, probs = [], [], []
        expected_r = np.zeros(len(keys))
        for k, out in enumerate(edges):
            for p, r, nxt in out:
                expected_r[k] += p * r
                if nxt >= 0:
                    rows.append(k)
                    cols.append(nxt)
                    probs.append(p * self.gamma)
        rows_a, cols_a, probs_a = np.array(rows, int), np.array(cols, int), np.array(probs)
        v = np.zeros(len(keys))
        for _ in range(self.max_steps):
            v = expected_r + np.bincount(rows_a, probs_a * v[cols_a], minlength=len(keys))
        return v[starts]
