"""What the modules around a USAR team may read and write of it (:class:`TeamAccess`).

The team (:class:`maxq.domains.usar.team.UsarTeam`) builds a scripted operator and settles its
claims with :mod:`maxq.domains.usar.claims`; the operator and the claim rules in turn read and
write the team. This protocol is that shared contract, so that those modules depend on it and
not on the team's module (no import cycle). ``UsarTeam`` satisfies it.
"""

from __future__ import annotations

from typing import Protocol

from maxq.domains.usar.features import PlanView, RobotState
from maxq.domains.usar.interface import RescueInterface
from maxq.domains.usar.task_config import TaskConfig
from maxq.domains.usar.team_map import TeamMap
from maxq.domains.usar.team_records import BumpMemory, RobotRecord
from worlds.spec import WorldSpec


class TeamAccess(Protocol):
    """A team on one scene, as the operator and the claim rules see it.

    Attributes:
        spec: the world (ground truth: for the operator, rewards and metrics only).
        iface: the robots' interface (cell-level domain or 3D adapter).
        map: the team map (each robot's view and the merged one).
        num_robots: team size.
        config: the task settings.
        robots: one :class:`RobotRecord` per robot.
        bumps: the edges closed by blocked moves.
        states: each robot's features at its last decision point (None before the first).
    """

    spec: WorldSpec
    iface: RescueInterface
    map: TeamMap
    num_robots: int
    config: TaskConfig
    robots: list[RobotRecord]
    bumps: BumpMemory
    states: list[RobotState | None]

    def plan_view(self, robot: int) -> PlanView:
        """The robot's map view, pose, teammates' cells and planning costs (no writes)."""

    def refresh_state(self, robot: int) -> RobotState:
        """Settles the robot's claim, recomputes its features, stores them in ``states``."""

    def sense(self, robot: int, terrain: bool = True) -> int:
        """SCANs and writes the readings into the robot's map; returns the cells learned."""

    def spend(self, robot: int, duration_s: float) -> None:
        """Advances the robot's clock by ``duration_s`` (in seconds) without acting."""

