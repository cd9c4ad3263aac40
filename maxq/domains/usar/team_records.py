"""What a :class:`~maxq.domains.usar.team.UsarTeam` remembers between decisions, as plain data.

:class:`RobotRecord` is one robot's task memory (its claim, its stalled directions and
blacklist, its Navigate progress, its sweeps, its counters and flags); the team holds one per
robot in ``UsarTeam.robots``. :class:`BumpMemory` is the team's memory of edges closed by
blocked moves, :class:`MissionLog` its record of the mission for the metrics. The rules that
change them live in :mod:`maxq.domains.usar.claims` (claims, blacklist, bump edges) and
:mod:`maxq.domains.usar.team` (steps, progress, flags).
"""

from __future__ import annotations

import dataclasses

Cell = tuple[int, int]
Edge = tuple[int, int, int]  # (row, col, heading) of a cell's side


@dataclasses.dataclass
class RobotRecord:
    """One robot's task memory.

    Attributes:
        claim: the claimed sub-scene tile, or None.
        claim_time: the robot's clock when the claim was made (in seconds).
        claim_end: why the last claim ended: "explored", "given_up" or "yielded" (to an earlier
            claim of the same tile); "" before any ended.
        stalled: exploration directions (headings) not offered again until something new is
            seen.
        blacklist: target cells the robot does not head for (sub-scenes given up, goals the
            baseline could not reach).
        retry_known: known cells of the team map at the last blacklist retry (-1: none yet).
        since_progress: Navigate primitives since the last progress.
        closest: per target cell, the nearest planned cost from which a step along the plan
            started since the map last grew (the Navigate progress measure).
        swept: per cell, the end times of this robot's terrain sweeps there (in seconds).
        steps: primitives this robot has executed.
        served: the last action was REQUEST_HUMAN and the operator handed it straight back.
        moved: the last action was a FORWARD/BACKWARD attempt.
        standing_by: the robot is standing by (``UsarTeam.stand_by``).
    """

    claim: Cell | None = None
    claim_time: float = 0.0
    claim_end: str = ""
    stalled: set[int] = dataclasses.field(default_factory=set)
    blacklist: set[Cell] = dataclasses.field(default_factory=set)
    retry_known: int = -1
    since_progress: int = 0
    closest: dict = dataclasses.field(default_factory=dict)
    swept: dict[Cell, set[float]] = dataclasses.field(default_factory=dict)
    steps: int = 0
    served: bool = False
    moved: bool = False
    standing_by: bool = False


@dataclasses.dataclass
class BumpMemory:
    """Edges marked impassable by blocked moves (``TaskConfig.bump_marks = "edge"``).

    Attributes:
        walls: the bump edges now closed in the team map.
        forgiven_known: the team map's known cells when bump edges were last reopened (-1:
            never).
        forgiven: the edges reopened while the map had ``forgiven_known`` known cells.
    """

    walls: set[Edge] = dataclasses.field(default_factory=set)
    forgiven_known: int = -1
    forgiven: set[Edge] = dataclasses.field(default_factory=set)


@dataclasses.dataclass
class MissionLog:
    """Per-mission records the monitor turns into metrics.

    Attributes:
        coverage: (primitives of the team, latest robot clock in seconds, explored fraction)
            after the start and after every step.
        human_necessary / human_unnecessary: Human Control requests judged so.
        rewards: the sum of the transition rewards paid.
    """

    coverage: list[tuple[int, float, float]] = dataclasses.field(default_factory=list)
    human_necessary: int = 0
    human_unnecessary: int = 0
    rewards: float = 0.0
