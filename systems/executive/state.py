"""ExecutiveState: the executive's abstract state, a value a copy never changes.

Two parts:

* the **decision part** (:class:`Decision`: the cell-level team over its replay interface, the
  team's policy with its tables, the remote operator): large, changed only when a robot's step
  runs, every few seconds;
* ``runs``: one :class:`~systems.executive.run.RobotRun` per robot, small, changed at every
  update.

Drake clones a system's abstract state at each of its updates (twice). A copy copies ``runs``
and shares the decision part, which is treated as immutable once it is in a state: an update
that is about to change it first makes this state's own deep copy (:meth:`ExecutiveState.own`,
once per update, recognised by the update's ``ticket``). So a copy and its original never see
each other's changes, and copying reads the original only.
"""

from __future__ import annotations

import copy
import dataclasses


@dataclasses.dataclass(frozen=True)
class Decision:
    """The decision part: ``team`` (:class:`maxq.domains.usar.team.UsarTeam`), ``policy``
    (:class:`systems.executive.policy.TeamPolicy`) and ``operator``
    (:class:`systems.replay_interface.RemoteOperator`, or None autonomously)."""

    team: object
    policy: object
    operator: object | None


class ExecutiveState:
    """The executive's state (see the module docstring).

    Args:
        decision: the decision part.
        runs: a RobotRun per robot.
    """

    def __init__(self, decision: Decision, runs: list):
        self._decision = decision
        self._ticket = None  # the update whose own copy the decision part is
        self.runs = runs

    @property
    def team(self):
        return self._decision.team

    @property
    def policy(self):
        return self._decision.policy

    @property
    def operator(self):
        return self._decision.operator

    @property
    def learner(self):
        """The policy's learner (None for a policy without one)."""
        return getattr(self._decision.policy, "learner", None)

    def own(self, ticket: object) -> None:
        """Makes the decision part this state's own before the update ``ticket`` (any object
        unique to that update) changes it; later calls with the same ticket do nothing."""
        if self._ticket is not ticket:
            self._decision = copy.deepcopy(self._decision)
            self._ticket = ticket

    def __deepcopy__(self, memo):
        new = ExecutiveState.__new__(ExecutiveState)
        memo[id(self)] = new
        new._decision = self._decision
        new._ticket = None
        new.runs = copy.deepcopy(self.runs, memo)
        return new


__all__ = ["Decision", "ExecutiveState"]
