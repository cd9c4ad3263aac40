"""What a learner may see of a problem: the MDP interface, and finite MDPs given as tables.

The learners (:mod:`maxq.maxq_q`, :mod:`maxq.flat_q`) see only an :class:`MDP`: its
:class:`MDPInfo` (number of actions, number of states if finite, discount, horizon) and the two
calls ``reset(stream)`` and ``step(action)``; never the environment object behind it
(mushroom-rl's habit). ``step`` returns ``(next_state, reward, terminated, truncated)`` with
Gymnasium's meaning: *terminated* is an absorbing state (no bootstrapping past it), *truncated*
ends the episode without saying anything about the value of the state (time limits, or the rooms
example's "stop when the goal room is reached" while the goal keeps its value).

A state is whatever the domain uses: an ``int`` for finite domains (so per-node lookup arrays can
map it to abstract indices), or any hashable object for large domains.

:class:`TabularModel` holds a finite MDP as arrays (every state, every action, up to K outcomes);
:class:`TabularMDP` runs it. Value iteration (:mod:`maxq.planning`) reads the same model, so the
learners and the ground truth can never disagree about the dynamics.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Hashable, Sequence
from typing import Protocol

import numpy as np

from maxq.random_stream import RandomStream

State = Hashable


@dataclasses.dataclass(frozen=True)
class MDPInfo:
    """The public description of an MDP.

    Attributes:
        n_actions: number of primitive actions (ids ``0 .. n_actions-1``).
        gamma: discount factor in [0, 1].
        n_states: number of states for finite domains (states are ``0 .. n_states-1``), else None.
        horizon: episode step limit (truncation), or None for none.
        valid_actions: optional ``state -> sequence of allowed action ids``; None = all allowed.
        action_names: optional names of the actions, for display.
        deterministic: True when every (state, action) has one outcome, False when not, None
            when the MDP does not say; learners pick their default learning rate from it
            (:func:`maxq.schedules.default_learning_rate`; None counts as stochastic).
    """

    n_actions: int
    gamma: float
    n_states: int | None = None
    horizon: int | None = None
    valid_actions: Callable[[State], Sequence[int]] | None = None
    action_names: tuple[str, ...] | None = None
    deterministic: bool | None = None

    def __post_init__(self):
        if not isinstance(self.n_actions, int) or self.n_actions <= 0:
            raise ValueError(f"MDPInfo.n_actions must be a positive int, got {self.n_actions!r}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"MDPInfo.gamma must be in [0, 1], got {self.gamma}")
        if self.n_states is not None and (not isinstance(self.n_states, int) or self.n_states <= 0):
            raise ValueError(f"MDPInfo.n_states must be a positive int or None, got {self.n_states!r}")
        if self.horizon is not None and self.horizon <= 0:
            raise ValueError(f"MDPInfo.horizon must be positive or None, got {self.horizon}")
        if self.action_names is not None and len(self.action_names) != self.n_actions:
            raise ValueError(f"MDPInfo.action_names has {len(self.action_names)} names for "
                             f"{self.n_actions} actions")


class MDP(Protocol):
    """The interface every learner interacts through."""

    info: MDPInfo

    def reset(self, stream: RandomStream, state: State | None = None) -> State:
        """Start an episode (in ``state`` if given and supported) and return the first state."""

    def step(self, action: int) -> tuple[State, float, bool, bool]:
        """Apply ``action``; return ``(next_state, reward, terminated, truncated)``."""


@dataclasses.dataclass(frozen=True)
class TabularModel:
    """A finite MDP as arrays over every state and action, with up to K outcomes each.

    Attributes:
        next_state: int array [S, A, K], the outcome states.
        probability: float array [S, A, K], outcome probabilities (each [s, a] row sums to 1;
            unused outcome slots have probability 0).
        reward: float array [S, A, K], the reward of each outcome.
        terminated: bool array [S, A, K], True when the outcome is absorbing.
        start_states: int array of the possible initial states.
        start_probability: float array, the initial distribution over ``start_states``.
        action_mask: optional bool array [S, A] of allowed actions (None = all allowed).
        truncate_at: optional bool array [S]; entering such a state ends the episode without
            making it absorbing (the rooms example's goal room).
    """

    next_state: np.ndarray
    probability: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    start_states: np.ndarray
    start_probability: np.ndarray
    action_mask: np.ndarray | None = None
    truncate_at: np.ndarray | None = None

    def __post_init__(self):
        shape = self.next_state.shape
        if len(shape) != 3:
            raise ValueError(f"TabularModel.next_state must be [S, A, K], got shape {shape}")
        for name in ("probability", "reward", "terminated"):
            if getattr(self, name).shape != shape:
                raise ValueError(f"TabularModel.{name} has shape {getattr(self, name).shape}, "
                                 f"expected {shape} like next_state")
        sums = self.probability.sum(axis=2)
        if not np.allclose(sums, 1.0, atol=1e-9):
            s, a = np.argwhere(~np.isclose(sums, 1.0, atol=1e-9))[0]
            raise ValueError(f"TabularModel.probability[{s}, {a}] sums to {sums[s, a]}, expected 1")
        if self.next_state.min() < 0 or self.next_state.max() >= shape[0]:
            raise ValueError("TabularModel.next_state holds an index outside [0, S)")
        if not np.isclose(self.start_probability.sum(), 1.0):
            raise ValueError("TabularModel.start_probability must sum to 1")
        if self.action_mask is not None and self.action_mask.shape != shape[:2]:
            raise ValueError(f"TabularModel.action_mask must be [S, A] = {shape[:2]}")

    @property
    def n_states(self) -> int:
        return self.next_state.shape[0]

    @property
    def n_actions(self) -> int:
        return self.next_state.shape[1]

    @property
    def deterministic(self) -> bool:
        """True when every (state, action) has a single outcome."""
        return bool(np.all(self.probability.max(axis=2) == 1.0))

    @staticmethod
    def from_outcomes(outcomes: Sequence[Sequence[Sequence[tuple[float, int, float, bool]]]],
                      start_states: Sequence[int], start_probability: Sequence[float] | None = None,
                      **kwargs) -> "TabularModel":
        """Build from ``outcomes[s][a] = [(probability, next_state, reward, terminated), ...]``.

        This is Gymnasium's ``env.P`` layout (as lists); extra keyword arguments go to the
        constructor (``action_mask``, ``truncate_at``).
        """
        n_s = len(outcomes)
        n_a = len(outcomes[0])
        k = max(len(o) for row in outcomes for o in row)
        nxt = np.zeros((n_s, n_a, k), dtype=np.int64)
        prob = np.zeros((n_s, n_a, k))
        rew = np.zeros((n_s, n_a, k))
        term = np.zeros((n_s, n_a, k), dtype=bool)
        for s, row in enumerate(outcomes):
            if len(row) != n_a:
                raise ValueError(f"from_outcomes: state {s} has {len(row)} actions, expected {n_a}")
            for a, outs in enumerate(row):
                if not outs:
                    raise ValueError(f"from_outcomes: state {s} action {a} has no outcome")
                for j, (p, s2, r, t) in enumerate(outs):
                    prob[s, a, j], nxt[s, a, j], rew[s, a, j], term[s, a, j] = p, s2, r, t
                nxt[s, a, len(outs):] = nxt[s, a, 0]
        starts = np.asarray(start_states, dtype=np.int64)
        if start_probability is None:
            start_p = np.full(len(starts), 1.0 / len(starts))
        else:
            start_p = np.asarray(start_probability, dtype=float)
        return TabularModel(nxt, prob, rew, term, starts, start_p, **kwargs)


class TabularMDP:
    """Runs a :class:`TabularModel` as an :class:`MDP`.

    Deterministic models step by three list look-ups (about 0.3 us); stochastic ones draw the
    outcome from the stream handed to :meth:`reset`.

    Args:
        model: the tables.
        gamma: discount factor.
        horizon: optional step limit per episode (truncation).
        action_names: optional action names for :class:`MDPInfo`.
    """

    def __init__(self, model: TabularModel, gamma: float, *, horizon: int | None = None,
                 action_names: Sequence[str] | None = None):
        self.model = model
        valid = None
        if model.action_mask is not None:
            allowed = [tuple(int(a) for a in np.flatnonzero(row)) for row in model.action_mask]
            valid = allowed.__getitem__
        self.info = MDPInfo(n_actions=model.n_actions, gamma=float(gamma), n_states=model.n_states,
                            horizon=horizon, valid_actions=valid,
                            action_names=tuple(action_names) if action_names else None,
                            deterministic=model.deterministic)
        n_a = model.n_actions
        self._n_a = n_a
        self._det = model.deterministic
        flat = model.next_state.shape[0] * n_a
        k = model.next_state.shape[2]
        self._next = model.next_state.reshape(flat, k).tolist()
        self._reward = model.reward.reshape(flat, k).tolist()
        self._term = model.terminated.reshape(flat, k).tolist()
        self._next0 = [row[0] for row in self._next]
        self._reward0 = [row[0] for row in self._reward]
        self._term0 = [row[0] for row in self._term]
        self._cum = np.cumsum(model.probability.reshape(flat, k), axis=1).tolist()
        self._trunc = (model.truncate_at.tolist() if model.truncate_at is not None
                       else [False] * model.n_states)
        self._starts = model.start_states.tolist()
        self._start_cum = np.cumsum(model.start_probability).tolist()
        self._horizon = horizon if horizon is not None else -1
        self._stream: RandomStream | None = None
        self._s = -1
        self._t = 0

    def reset(self, stream: RandomStream, state: int | None = None) -> int:
        self._stream = stream
        if state is None:
            state = self._starts[stream.categorical(self._start_cum)]
        elif not 0 <= state < self.model.n_states:
            raise ValueError(f"reset: state must be in [0, {self.model.n_states}), got {state}")
        self._s = int(state)
        self._t = 0
        return self._s

    def step(self, action: int) -> tuple[int, float, bool, bool]:
        k = self._s * self._n_a + action
        if self._det:
            s2, r, term = self._next0[k], self._reward0[k], self._term0[k]
        else:
            j = self._stream.categorical(self._cum[k])
            s2, r, term = self._next[k][j], self._reward[k][j], self._term[k][j]
        self._s = s2
        self._t += 1
        trunc = self._trunc[s2] or self._t == self._horizon
        return s2, r, term, trunc and not term
