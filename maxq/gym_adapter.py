"""Run the learners on a Gymnasium environment with discrete observation and action spaces.

:class:`GymnasiumMDP` exposes a Gymnasium env as a :class:`maxq.mdp.MDP` (the learners never
see the env object). Each ``reset`` seeds the env from the run's :class:`RandomStream`, so a
seeded run is reproducible. Any hierarchy whose predicates and abstractions are written for the
env's integer observations can be used; :func:`taxi_hierarchy_for_gym` is the Taxi one (our
Taxi encoding is Gymnasium's, which it checks).

Toy-text envs (Taxi, FrozenLake, CliffWalking) also publish their model as ``env.P``;
:func:`tabular_model_from_toy_text` turns it into a :class:`~maxq.mdp.TabularModel` for value
iteration, and :func:`set_toy_text_state` lets evaluation start from any state.

Gymnasium 1.x no longer registers ``Taxi-v3`` (``make`` raises ``DeprecatedEnv`` and asks for
``Taxi-v4``, same map and rewards); :func:`make_taxi` asks for v3 as the issue does and falls
back to v4, reporting which one it made.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from maxq.domains import taxi
from maxq.hierarchy import Hierarchy
from maxq.mdp import MDPInfo, TabularModel
from maxq.random_stream import RandomStream


class GymnasiumMDP:
    """A Gymnasium env with ``Discrete`` spaces as an MDP.

    Args:
        env: the environment (wrappers included; a ``TimeLimit`` becomes truncation).
        gamma: the discount factor to learn with.
        state_setter: optional ``(env, state) -> None`` that puts the env in a given state after
            a reset (for ``reset(stream, state=...)``), e.g. :func:`set_toy_text_state`.
    """

    def __init__(self, env: gym.Env, gamma: float, *,
                 state_setter: Callable[[gym.Env, int], None] | None = None):
        if not isinstance(env.observation_space, spaces.Discrete):
            raise ValueError(f"GymnasiumMDP: observation space must be Discrete, got "
                             f"{env.observation_space}")
        if not isinstance(env.action_space, spaces.Discrete):
            raise ValueError(f"GymnasiumMDP: action space must be Discrete, got {env.action_space}")
        horizon = env.spec.max_episode_steps if env.spec is not None else None
        self.env = env
        self.info = MDPInfo(n_actions=int(env.action_space.n), gamma=float(gamma),
                            n_states=int(env.observation_space.n), horizon=horizon,
                            deterministic=_published_determinism(env))
        self._setter = state_setter

    def reset(self, stream: RandomStream, state: int | None = None) -> int:
        obs, _ = self.env.reset(seed=stream.seed_for_child())
        if state is not None:
            if self._setter is None:
                raise ValueError("GymnasiumMDP.reset: choosing the start state needs a state_setter")
            self._setter(self.env, int(state))
            obs = int(state)
        return int(obs)

    def step(self, action: int) -> tuple[int, float, bool, bool]:
        obs, reward, terminated, truncated, _ = self.env.step(action)
        return int(obs), float(reward), bool(terminated), bool(truncated)


def _published_determinism(env: gym.Env) -> bool | None:
    """Whether a toy-text env's published model ``P`` has one outcome per (state, action);
    None for envs that publish none (the learners then treat them as stochastic)."""
    model = getattr(env.unwrapped, "P", None)
    if not isinstance(model, dict):
        return None
    return all(len(outs) == 1 for row in model.values() for outs in row.values())


def set_toy_text_state(env: gym.Env, state: int) -> None:
    """Put a toy-text env (which keeps its state in ``unwrapped.s``) into ``state``."""
    env.unwrapped.s = state


def tabular_model_from_toy_text(env: gym.Env) -> TabularModel:
    """The model ``env.unwrapped.P`` (and ``initial_state_distrib``) as a TabularModel."""
    base = env.unwrapped
    if not hasattr(base, "P") or not hasattr(base, "initial_state_distrib"):
        raise ValueError(f"{type(base).__name__} does not publish P and initial_state_distrib")
    n_s = int(env.observation_space.n)
    n_a = int(env.action_space.n)
    outcomes = [[list(base.P[s][a]) for a in range(n_a)] for s in range(n_s)]
    dist = np.asarray(base.initial_state_distrib, dtype=float)
    starts = np.flatnonzero(dist > 0)
    return TabularModel.from_outcomes(outcomes, starts, dist[starts] / dist[starts].sum())


def make_taxi(version: str = "v3", **kwargs) -> tuple[gym.Env, str]:
    """``gym.make(f"Taxi-{version}")``, falling back to Taxi-v4 when that version is
    deprecated (Gymnasium >= 1.4 for v3). Returns ``(env, id actually made)``."""
    env_id = f"Taxi-{version}"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            return gym.make(env_id, **kwargs), env_id
    except (gym.error.DeprecatedEnv, gym.error.VersionNotFound):
        fallback = "Taxi-v4"
        warnings.warn(f"{env_id} is not available in gymnasium {gym.__version__}; using "
                      f"{fallback} (same map, actions and rewards)", stacklevel=2)
        return gym.make(fallback, **kwargs), fallback


def taxi_hierarchy_for_gym(env: gym.Env, *, abstraction: bool = True) -> Hierarchy:
    """The Taxi MAXQ graph for Gymnasium's Taxi (its putdown at a wrong depot drops the
    passenger there). Checks that the env's ``encode`` is our encoding first."""
    cfg = taxi.TaxiConfig(wrong_putdown="drop")
    enc = taxi.encoding(cfg)
    base = env.unwrapped
    if int(env.observation_space.n) != enc.size or int(env.action_space.n) != 6:
        raise ValueError(f"taxi_hierarchy_for_gym: expected a 500-state, 6-action Taxi, got "
                         f"{env.observation_space} / {env.action_space}")
    for digits in ((0, 0, 0, 0), (1, 2, 3, 1), (4, 4, 4, 3), (2, 3, 1, 2)):
        if int(base.encode(*digits)) != enc.encode(*digits):
            raise ValueError("taxi_hierarchy_for_gym: the env's state encoding differs from "
                             "maxq.domains.taxi.encoding")
    return taxi.taxi_hierarchy(cfg, abstraction=abstraction)
