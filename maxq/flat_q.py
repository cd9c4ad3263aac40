"""Flat (non-hierarchical) Q-learning: the baseline MAXQ is compared against.

:class:`FlatQLearner` is incremental one-step Q-learning (Watkins 1989; Sutton & Barto 2018,
section 6.5) with a learning rate:

    Q(s, a) <- (1 - alpha) Q(s, a) + alpha [r + gamma max_a' Q(s', a')]   (no max term if s'
    is absorbing)

With ``alpha = 1`` and uniformly random exploration it is the thesis's Appendix A.1 /
Equation (1) rule, ``Q(s, a) = R(s, a) + gamma max Q(s', .)``, used for the rooms example.
The Q table is kept as nested Python lists while learning (see :mod:`maxq.maxq_q` on speed) and
exported with :meth:`tables`. Exploration and learning-rate schedules cool once per episode,
except a per-visit learning rate (:class:`~maxq.schedules.VisitCount`,
:class:`~maxq.schedules.PolynomialVisitDecay`), which is indexed by n(s, a), the updates the
entry Q(s, a) has had (kept in a visit-count table): the Robbins-Monro rate under which
Q-learning converges on a stochastic MDP (Watkins & Dayan 1992).
"""

from __future__ import annotations

import numpy as np

from maxq.exploration import Exploration, greedy_index
from maxq.maxq_q import EpisodeResult
from maxq.mdp import MDP, MDPInfo
from maxq.random_stream import RandomStream
from maxq.schedules import PerNode, Schedule, as_per_node, default_learning_rate, visit_rate_lookup

ROOT = "Q"  # the single "node" name used for schedules and saved tables


class FlatQLearner:
    """Tabular Q-learning on a finite MDP.

    Args:
        info: the MDP's description (``n_states`` must be set).
        exploration: epsilon-greedy or Boltzmann (its schedule is indexed by episodes).
        learning_rate: alpha, a number or schedule (indexed by episodes; a per-visit schedule
            by n(s, a)). None (default): rate 1 if ``info`` says the MDP is deterministic, else
            the per-visit :data:`~maxq.schedules.STOCHASTIC_LEARNING_RATE`.
        initial_value: the initial Q of every entry.
    """

    def __init__(self, info: MDPInfo, *, exploration: Exploration,
                 learning_rate: "Schedule | PerNode | float | None" = None,
                 initial_value: float = 0.0):
        if info.n_states is None:
            raise ValueError("FlatQLearner needs a finite MDP (MDPInfo.n_states is None)")
        self.info = info
        self.gamma = float(info.gamma)
        self.exploration = exploration
        self.learning_rate = as_per_node(default_learning_rate(info.deterministic)
                                         if learning_rate is None else learning_rate)
        self._explore_sched = exploration.schedules.for_node(ROOT)
        self._rate_sched = self.learning_rate.for_node(ROOT)
        self._lookup = visit_rate_lookup(self._rate_sched)
        self.initial_value = float(initial_value)
        n_a = info.n_actions
        if info.valid_actions is not None:
            self._valid = [tuple(info.valid_actions(s)) for s in range(info.n_states)]
        else:
            self._valid = None
        self._all = tuple(range(n_a))
        self.reset_tables()

    def reset_tables(self) -> None:
        self._q = [[self.initial_value] * self.info.n_actions for _ in range(self.info.n_states)]
        self._visits = (None if self._lookup is None else
                        [[0] * self.info.n_actions for _ in range(self.info.n_states)])
        self.episodes = 0
        self.total_steps = 0
        self._eps = self._explore_sched(0)
        self._alpha = self._rate_sched(0)

    def tables(self) -> dict[str, np.ndarray]:
        """``Q`` [S, A], ``cooling_counts`` [1] (episodes) and, with a per-visit learning rate,
        ``visits`` [S, A] (updates of each entry)."""
        out = {"Q": np.array(self._q, dtype=float),
               "cooling_counts": np.array([self.episodes], dtype=np.int64)}
        if self._visits is not None:
            out["visits"] = np.array(self._visits, dtype=np.int64)
        return out

    def set_tables(self, arrays: dict[str, np.ndarray]) -> None:
        q = arrays["Q"]
        if q.shape != (self.info.n_states, self.info.n_actions):
            raise ValueError(f"set_tables: Q has shape {q.shape}, expected "
                             f"{(self.info.n_states, self.info.n_actions)}")
        self._q = q.astype(float).tolist()
        if self._visits is not None:
            if arrays.get("visits", np.empty(0)).shape != q.shape:
                raise ValueError("set_tables: a per-visit learning rate needs visits [S, A]")
            self._visits = arrays["visits"].astype(np.int64).tolist()
        self.episodes = int(arrays["cooling_counts"][0])
        self._eps = self._explore_sched(self.episodes)
        self._alpha = self._rate_sched(self.episodes)

    @property
    def q(self) -> np.ndarray:
        """The Q table [S, A] (masked actions keep their initial value)."""
        return np.array(self._q, dtype=float)

    def greedy_policy(self) -> np.ndarray:
        """The ordered greedy policy [S] over the valid actions."""
        pol = np.empty(self.info.n_states, dtype=np.int64)
        for s, row in enumerate(self._q):
            acts = self._valid[s] if self._valid is not None else self._all
            pol[s] = acts[greedy_index([row[a] for a in acts])]
        return pol

    def greedy_action(self, s: int) -> int:
        acts = self._valid[s] if self._valid is not None else self._all
        row = self._q[s]
        return acts[greedy_index([row[a] for a in acts])]

    def run_episode(self, mdp: MDP, stream: RandomStream, *, learn: bool = True,
                    explore: bool | None = None, state=None,
                    max_steps: int | None = None) -> EpisodeResult:
        """One episode; learns unless ``learn=False`` (then greedy unless ``explore``)."""
        explore = learn if explore is None else explore
        q = self._q
        valid = self._valid
        gamma = self.gamma
        alpha = self._alpha
        visits = self._visits
        lookup = self._lookup
        n_lookup = len(lookup) if lookup is not None else 0
        eps = self._eps
        select = self.exploration.select
        limit = max_steps if max_steps is not None else -1
        s = mdp.reset(stream, state)
        total = 0.0
        steps = 0
        terminated = False
        while True:
            row = q[s]
            if valid is None:
                a = select(row, eps, stream) if explore else greedy_index(row)
            else:
                acts = valid[s]
                vals = [row[b] for b in acts]
                a = acts[select(vals, eps, stream) if explore else greedy_index(vals)]
            s2, r, term, trunc = mdp.step(a)
            total += r
            steps += 1
            if learn:
                if term:
                    target = r
                elif valid is None:
                    target = r + gamma * max(q[s2])
                else:
                    nrow = q[s2]
                    target = r + gamma * max(nrow[b] for b in valid[s2])
                if visits is not None:
                    counts = visits[s]
                    n = counts[a]
                    counts[a] = n + 1
                    alpha = lookup[n] if n < n_lookup else self._rate_sched(n)
                row[a] += alpha * (target - row[a])
            s = s2
            if term:
                terminated = True
                break
            if trunc or steps == limit:
                break
        if learn:
            self.episodes += 1
            self.total_steps += steps
            self._eps = self._explore_sched(self.episodes)
            self._alpha = self._rate_sched(self.episodes)
        return EpisodeResult(total, steps, terminated)
