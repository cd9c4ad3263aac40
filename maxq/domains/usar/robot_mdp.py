"""One robot's view of a USAR team as a :class:`maxq.mdp.MDP` (:class:`UsarRobotMDP`).

Use: ``UsarRobotMDP(scenes, num_robots=..., config=TaskConfig(...))`` and learn it with a
:mod:`maxq` learner; ``reset`` draws a scene and builds a
:class:`~maxq.domains.usar.team.UsarTeam`, ``step(action)`` runs one action of
:mod:`maxq.domains.usar.actions` for robot 0 and returns its
:class:`~maxq.domains.usar.features.RobotState`, the transition reward of Table 2 / Table 6
(:mod:`maxq.domains.usar.task_config`) and the episode's end (the team module's docstring).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from maxq.domains.usar.actions import ACTION_NAMES, N_ACTIONS
from maxq.domains.usar.domain import DomainConfig
from maxq.domains.usar.features import RobotState, mission_over
from maxq.domains.usar.task_config import TaskConfig
from maxq.domains.usar.team import UsarTeam
from maxq.mdp import MDPInfo
from maxq.random_stream import RandomStream
from worlds.spec import WorldSpec


class UsarRobotMDP:
    """Robot 0's view of a :class:`UsarTeam` as a :class:`maxq.mdp.MDP`.

    ``reset`` builds a new team on a scene drawn uniformly from ``scenes``. With a team of
    several robots, each teammate acts through a policy made by ``teammates(seed)`` (called once
    per teammate and mission with a seed drawn from the reset stream; ``policy(team, robot) ->
    action``) between robot 0's steps, in clock order (the robot with the earliest clock acts
    next), so the team shares one map and, when the policies read the learner's tables, the
    value tables robot 0 is learning. A policy with ``observe(team, robot, reward, terminated,
    truncated)`` is told each outcome, and ``end(team, robot)`` when its mission ends without
    another decision (:class:`~maxq.domains.usar.executor.StackExecutor` learns from them).
    """

    def __init__(self, scenes: Sequence[WorldSpec], *, num_robots: int = 1,
                 config: TaskConfig | None = None, domain_config: DomainConfig | None = None,
                 gamma: float = 1.0, valid: Sequence[int] | None = None,
                 teammates: Callable[[], Callable] | None = None):
        if num_robots > 1 and teammates is None:
            raise ValueError("UsarRobotMDP: a team of several robots needs teammates=, a "
                             "factory of teammate policies")
        self.teammates = teammates
        self._policies: list = []
        self._done: list[bool] = []
        if not scenes:
            raise ValueError("UsarRobotMDP needs at least one scene")
        self.scenes = list(scenes)
        self.num_robots = num_robots
        self.config = config or TaskConfig()
        self.domain_config = domain_config
        allowed = tuple(valid) if valid is not None else tuple(range(N_ACTIONS))
        self.info = MDPInfo(n_actions=N_ACTIONS, gamma=gamma, horizon=None,
                            valid_actions=lambda _s, a=allowed: a, action_names=ACTION_NAMES)
        self.team: UsarTeam | None = None
        self.robot = 0
        self.scene_index = -1

    def reset(self, stream: RandomStream, state=None) -> RobotState:
        """A new mission on a scene drawn from ``stream``. A draw whose start is already a
        finished mission (the first scan sees no frontier, e.g. misread walls all around) is
        redrawn: it holds no decision to learn from. (In a team, robot 0 boxed in by teammates
        at the start stands by until they make way.)"""
        for _ in range(100):
            self.scene_index = stream.integer(len(self.scenes))
            self.team = UsarTeam(self.scenes[self.scene_index], num_robots=self.num_robots,
                                 config=self.config, domain_config=self.domain_config,
                                 seed=stream.seed_for_child())
            if not self.team.states[self.robot].mission_done or self.num_robots > 1:
                break  # (in a team, teammates may open it: robot 0 stands by)
        self._policies = [None] + [self.teammates(stream.seed_for_child())
                                   for _ in range(1, self.num_robots)]
        self._done = [False] * self.num_robots
        if self.num_robots > 1 and mission_over(self.team.states[self.robot],
                                                self.config.control_mode):
            self._team_moves_on(True, False)  # boxed in by teammates at the start
        return self.team.states[self.robot]

    def step(self, action: int) -> tuple[RobotState, float, bool, bool]:
        """Runs ``action`` for robot 0, then lets the teammates act until robot 0 decides
        again; returns (robot 0's state, its reward, terminated, truncated)."""
        team = self.team
        reward, term, trunc = team.step(self.robot, int(action))
        if self.num_robots == 1:
            self._done[0] = term or trunc
        else:
            term = self._team_moves_on(term, trunc)
        return team.states[self.robot], reward, term, trunc

    def _team_moves_on(self, term: bool, trunc: bool) -> bool:
        """The teammates act until robot 0 decides again; returns whether robot 0's episode is
        over. A robot 0 with nothing left in its map stands by while a teammate explores (this
        returns once it has something to do again)."""
        team = self.team
        while True:
            if trunc or (term and not team.stand_by(self.robot, self._done)):
                self._done[0] = True
                self._teammates_act()  # the teammates go on to the ends of their missions
                return term
            self._teammates_act()
            team.refresh_state(self.robot)  # teammates changed the map
            term = mission_over(team.states[self.robot], self.config.control_mode)
            if not term:
                return False

    def _teammates_act(self) -> None:
        """Teammates act until robot 0 has the earliest clock again (all of them to the end of
        their missions once robot 0's is over)."""
        team = self.team
        while True:
            waiting = [(team.iface.clock(k), k) for k in range(1, self.num_robots)
                       if not self._done[k]]
            if not waiting:
                break
            t, k = min(waiting)
            if t > team.iface.clock(self.robot) and not self._done[0]:
                break
            if team.states[k] is None or team.states[k].step != team.robots[k].steps or \
                    team.robots[k].standing_by:
                team.refresh_state(k)
            policy = self._policies[k]
            if mission_over(team.states[k], self.config.control_mode):
                if team.stand_by(k, self._done):
                    continue  # e.g. boxed in by teammates at the start: it looks again later
                self._done[k] = True
                end = getattr(policy, "end", None)
                if end is not None:
                    end(team, k)
                continue
            r_k, t_k, tr_k = team.step(k, policy(team, k))
            observe = getattr(policy, "observe", None)
            if observe is not None:
                observe(team, k, r_k, t_k, tr_k)
            # (A teammate whose episode ended, the tables learned it so, stands by while
            # another explores; its policy starts again from Root if the map opens up.)
            self._done[k] = tr_k or (t_k and not team.stand_by(k, self._done))
