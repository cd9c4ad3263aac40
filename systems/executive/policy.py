"""TeamPolicy: what decides each robot's next task action, behind one narrow method.

The executive (:class:`systems.executive.system.MaxqExecutive`) holds one TeamPolicy for the
team and calls, for robot ``k`` of the cell-level team ``team``
(:class:`maxq.domains.usar.team.UsarTeam`, whose ``states[k]`` is the robot's
:class:`~maxq.domains.usar.features.RobotState`):

* ``act(team, k) -> action``: the task action (:data:`maxq.domains.usar.actions.ACTION_NAMES`)
  robot k runs next (the one method a policy must have, like stable-baselines3's ``predict``);
* ``observe(team, k, reward, terminated, truncated)``: the reward of robot k's last action once
  its step committed (a learner learns from it; the default does nothing);
* ``end(team, k)``: robot k's mission ended without another decision (default: nothing).

It never learns which kind it holds. Adapters here:

* :class:`MaxqPolicy`: the MAXQ hierarchy of a :class:`maxq.maxq_q.MaxqLearner`, one
  :class:`~maxq.domains.usar.executor.StackExecutor` per robot over the shared tables, learning
  online (MAXQ-Q) unless ``learn=False``; what a mission runs by default;
* :class:`FrontierPolicy`: the greedy nearest-frontier baseline
  (:class:`maxq.domains.usar.baselines.GreedyFrontier`), one per robot;
* :class:`FlatQPolicy`: a :class:`maxq.flat_q.FlatQLearner`'s greedy flat policy on the task's
  features (:class:`maxq.domains.usar.baselines.FlatUsarMDP`), with its claims made by the
  nearest-sub-scene rule as in training.

Plugging in another policy: subclass :class:`TeamPolicy` and implement ``act`` (and
``observe`` / ``end`` if it learns); keep all its state in plain attributes (the executive
deep-copies it into the Drake Context, and copies it again before each change); pass it where a
learner is taken: ``MaxqExecutive(spec, robots, MyPolicy(), ...)``, ``MakeMissionDiagram(...,
learner=MyPolicy())`` or ``diagrams.mission_runner.run_mission(options, learner=MyPolicy())``.
A MaxqLearner given there is wrapped in a :class:`MaxqPolicy` (:func:`as_team_policy`).
"""

from __future__ import annotations

import abc
import dataclasses

from maxq.domains.usar.actions import CLAIM_0
from maxq.domains.usar.baselines import GreedyFrontier, flat_index, flat_to_task_action
from maxq.domains.usar.executor import StackExecutor
from maxq.domains.usar.team import UsarTeam


class TeamPolicy(abc.ABC):
    """Decides the next task action of each robot of a team (see the module docstring)."""

    @abc.abstractmethod
    def act(self, team: UsarTeam, robot: int) -> int:
        """The task action robot ``robot`` of ``team`` runs next, in ``team.states[robot]``."""

    def observe(self, team: UsarTeam, robot: int, reward: float, terminated: bool,
                truncated: bool) -> None:
        """The reward of the robot's last action (its step committed)."""

    def end(self, team: UsarTeam, robot: int) -> None:
        """The robot's mission ended without another decision."""


class MaxqPolicy(TeamPolicy):
    """The MAXQ hierarchy of ``learner`` for ``num_robots`` robots (learning into its tables).

    Args:
        learner: a :class:`maxq.maxq_q.MaxqLearner` (its tables are read and, with ``learn``,
            updated in place: the executive works on its own copy).
        num_robots: team size.
        seed: robot k's exploration stream is seeded ``seed * 1000 + k``.
        learn: apply the MAXQ-Q updates online.
        explore: choose children by the learner's exploration policy instead of greedily.
    """

    def __init__(self, learner, *, num_robots: int, seed: int = 0, learn: bool = True,
                 explore: bool = False):
        self.learner = learner
        self.executors = [StackExecutor(learner, seed=seed * 1000 + k, learn=learn,
                                        explore=explore) for k in range(num_robots)]

    def act(self, team, robot):
        return self.executors[robot].act(team, robot)

    def observe(self, team, robot, reward, terminated, truncated):
        self.executors[robot].observe(team, robot, reward, terminated, truncated)

    def end(self, team, robot):
        self.executors[robot].end(team, robot)


class FrontierPolicy(TeamPolicy):
    """The greedy nearest-frontier baseline, one copy of ``template`` (default
    ``GreedyFrontier()``) per robot, for ``num_robots`` robots."""

    def __init__(self, *, num_robots: int, template: GreedyFrontier | None = None):
        template = template if template is not None else GreedyFrontier()
        self.robots = [dataclasses.replace(template) for _ in range(num_robots)]

    def act(self, team, robot):
        return self.robots[robot].act(team, robot)


class FlatQPolicy(TeamPolicy):
    """The greedy policy of a trained :class:`maxq.flat_q.FlatQLearner` (``learner``, e.g. from
    :func:`maxq.domains.usar.experiments.load_policy` with ``"flat-q"``): a robot that may claim
    a sub-scene claims the nearest one (CLAIM_0, as :class:`FlatUsarMDP` does for the learner in
    training), otherwise it takes the flat action of the highest Q. (All flat actions are
    available in every state, as in training: the shipped policy, like its cell-level
    evaluation, comes to repeat ``dismiss`` without a candidate until the step limit.)"""

    def __init__(self, learner):
        self.learner = learner

    def act(self, team, robot):
        s = team.states[robot]
        if not (s.mission_done or s.disabled or s.candidate is not None or
                s.claim is not None or s.claim_slots[0] is None):
            return CLAIM_0
        return flat_to_task_action(s, self.learner.greedy_action(flat_index(s)))


def as_team_policy(decider, *, num_robots: int, seed: int = 0, learn: bool = True,
                   explore: bool = False) -> TeamPolicy:
    """``decider`` itself if it is a :class:`TeamPolicy`, else (a MaxqLearner) a
    :class:`MaxqPolicy` over it with ``num_robots``, ``seed``, ``learn`` and ``explore``."""
    if isinstance(decider, TeamPolicy):
        return decider
    return MaxqPolicy(decider, num_robots=num_robots, seed=seed, learn=learn, explore=explore)


__all__ = ["FlatQPolicy", "FrontierPolicy", "MaxqPolicy", "TeamPolicy", "as_team_policy"]
