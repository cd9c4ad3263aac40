"""A Gymnasium wrapper of the single-robot cell-level USAR domain.

Description:
    One robot explores a random scene (or given specs) with the team map of
    :mod:`maxq.domains.usar.team`; the high-level choices (sub-scene claims) follow the
    nearest-sub-scene rule, as for the flat-Q baseline.

Action space:
    ``Discrete(8)`` (autonomous) or ``Discrete(9)`` (semi-autonomous): turn left, turn back,
    turn right, forward, backward (the Navigate primitives towards the nearest frontier), tag,
    scan, dismiss, and request_human.

Observation space:
    ``Discrete(baselines.FLAT_N_STATES)``: the Navigate state (heading in the D_E frame, front /
    left / right cell classes), the victim-identification state and the disabled bit, encoded as
    ``baselines.flat_index``.

Starting state:
    A scene drawn with the reset seed; the robot on its start cell after one scan.

Rewards:
    Table 2 / Table 6 (:class:`maxq.domains.usar.task_config.Rewards`).

Episode end:
    terminated: mission complete, or the robot is out; truncated: ``max_primitives``.

Arguments:
    ``scenes`` (list of WorldSpec; default 20 random scenes), ``control_mode``,
    ``domain_config``.
"""

from __future__ import annotations

import gymnasium as gym
from gymnasium import spaces

from maxq.domains.usar import baselines as B
from maxq.domains.usar.task_config import TaskConfig
from maxq.random_stream import RandomStream
from worlds.random_scene import random_world_spec


class UsarGymEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, scenes=None, *, control_mode: str = "autonomous", domain_config=None):
        if scenes is None:
            scenes = [random_world_spec(k) for k in range(20)]
        self._mdp = B.FlatUsarMDP(scenes, config=TaskConfig(control_mode=control_mode),
                                  domain_config=domain_config)
        n = len(self._mdp.info.valid_actions(0))
        self.action_space = spaces.Discrete(n)
        self.observation_space = spaces.Discrete(B.FLAT_N_STATES)
        self._started = False

    def reset(self, *, seed: int | None = None, options=None):
        super().reset(seed=seed)
        stream_seed = int(self.np_random.integers(2**31 - 1))
        state = self._mdp.reset(RandomStream(stream_seed))
        self._started = True
        return int(state), self._info()

    def step(self, action):
        if not self._started:
            raise RuntimeError("UsarGymEnv: call reset() before step()")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be in 0..{self.action_space.n - 1} "
                             f"({', '.join(B.FLAT_ACTION_NAMES[:self.action_space.n])}), got "
                             f"{action!r}")
        state, reward, terminated, truncated = self._mdp.step(int(action))
        return int(state), float(reward), bool(terminated), bool(truncated), self._info()

    def _info(self) -> dict:
        team = self._mdp.team
        return {"explored_fraction": team.explored_fraction(),
                "collisions": team.iface.collisions}
