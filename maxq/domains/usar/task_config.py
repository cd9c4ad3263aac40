"""Settings and transition rewards of the USAR task (:class:`TaskConfig`, :class:`Rewards`).

Rewards (exactly Table 2, with Table 6's finer Navigate and tagging cases):
    mission completed +100; sub-scene explored +50 (SearchSubscene exit) and +10 (Navigate to
    Unvisited Regions exit into standby); tag correct +10 / false -10, with +2 / -2 for a tag at
    high / low certainty; dismissing a real victim -10; Navigate: move into an unvisited cell in
    the desired direction +15, into another unvisited cell +5, into a visited open cell along
    the planned path to the nearest frontier of the sub-scene +1 ("move to open space"), any
    other revisit -1, avoid an obstacle +10 (entering an unvisited cell around a blocked cell
    towards D_E), collide (obstacle, wall, victim, robot) -20, drop -20, stuck -10, climb +2
    (onto rubble not visited before; avoid and climb pay only on unvisited cells, so no cycle
    of moves gains reward); human control necessary +10 / unnecessary -10; giving up a
    sub-scene with accessible unknown cells -10. Every other action costs -1 (time). The -10
    exits with accessible unknown cells are also the non-goal pseudo-rewards of the hierarchy.

Use: ``TaskConfig(control_mode="semi-autonomous")`` and pass it to
:class:`~maxq.domains.usar.team.UsarTeam`, which calls :meth:`TaskConfig.validate`.
"""

from __future__ import annotations

import dataclasses

CONTROL_MODES = ("autonomous", "semi-autonomous")
SCAN_RULES = ("informative", "always")
BUMP_MARKS = ("cell", "edge")


@dataclasses.dataclass(frozen=True)
class Rewards:
    """Transition rewards (Table 2 values; Table 6 signs with the magnitudes chosen here).

    ``per_second`` / ``per_new_cell`` are not the thesis's: they price every action by its
    seconds and pay for the cells it reveals (:meth:`priced`; 0 by default, set by the
    ``time-aware`` preset of :mod:`maxq.domains.usar.presets`)."""

    mission_complete: float = 100.0
    subscene_explored: float = 50.0
    subscene_left_unexplored: float = -10.0
    unvisited_regions_explored: float = 10.0
    unvisited_regions_left: float = -10.0
    tag_correct: float = 10.0
    tag_false: float = -10.0
    tag_high_certainty: float = 2.0
    tag_low_certainty: float = -2.0
    dismiss_victim: float = -10.0
    move_unvisited_desired: float = 15.0
    move_unvisited_other: float = 5.0
    move_open_desired: float = 1.0
    avoid_obstacle: float = 10.0
    collision: float = -20.0
    drop: float = -20.0
    stuck: float = -10.0
    climb: float = 2.0
    revisit: float = -1.0
    human_necessary: float = 10.0
    human_unnecessary: float = -10.0
    step: float = -1.0
    per_second: float = 0.0
    per_new_cell: float = 0.0

    def priced(self, seconds: float, new_cells: int) -> float:
        """The time-aware terms of one action (0 in the reference table): ``per_second`` times
        the seconds it took on the robot's clock (its primitive's ``Durations``, a claim's radio
        message, the operator's drive) plus ``per_new_cell`` times the cells it made known in
        the team map."""
        return self.per_second * seconds + self.per_new_cell * new_cells


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    """Settings of the task (not of the world; see
    :class:`~maxq.domains.usar.domain.DomainConfig` for that).

    Attributes:
        control_mode: ``"autonomous"`` or ``"semi-autonomous"`` (Human Control available).
        subscene_size: edge of a square sub-scene (in cells).
        lookahead: the waypoint of D_E is this many cells along the planned path (in cells).
        climb_cost: planning cost of entering climbable rubble (in flat moves; a flat cell
            costs 1).
        navigate_budget: Navigate primitives without progress (a new known cell, or a step
            along the planned path from nearer the target than ever since the map last grew)
            before that direction is stalled (not offered again until something new is seen).
        claim_s: duration of a CLAIM in a team (in seconds; the radio message telling the
            teammates; a robot alone claims without one).
        max_primitives: truncation per robot and mission (in primitives; None: 6 per cell of
            the plan + 50).
        share_map: robots plan on the merged team map (True) or on their own map.
        operator_delay_s: the scripted operator's answer delay (in seconds).
        operator_steps: the cells the scripted operator drives a robot per request (see
            :mod:`maxq.domains.usar.operator`).
        scan_after_move: ``"informative"`` (SCAN after a move only when the sweep can add to
            the map: :func:`maxq.domains.usar.sensing.scan_informative`) or ``"always"``.
        turn_aware: plan paths that count quarter turns (``Durations.rotate_90_s`` over
            ``move_s`` flat moves each; reversing is free, the robot drives backward; see
            :mod:`maxq.domains.usar.planning`) instead of cells only.
        hard_turn_cost: with ``turn_aware``, the extra planning cost (in flat moves) of a
            quarter turn at a cell where a robot of the team could not turn
            (``RescueInterface.turn_failed``); plans then reach such a cell along the axis
            they leave it on (docs/decisions/hard-turns.md).
        reclaim_margin: a held claim moves to the nearest free sub-scene (claim slot 0) when
            that one's nearest target is nearer than the claimed one's by more than this (in
            planning cost: flat moves, see ``climb_cost`` and ``turn_aware``); None: a claim
            is kept until its sub-scene is explored or given up
            (docs/decisions/reclaim-to-nearest.md).
        standby_s: in a team, how long a robot whose map has nothing reachable left while a
            teammate still explores stands by before it looks again (in seconds;
            :meth:`UsarTeam.stand_by`).
        rewards: the reward table.
        bump_marks: what a blocked move teaches the map: ``"cell"`` (the cell beyond is an
            obstacle) or ``"edge"`` (the edge cannot be crossed; the cell may still be reached
            from another side; docs/decisions/bump-edges.md).
    """

    control_mode: str = "autonomous"
    subscene_size: int = 3
    lookahead: int = 2
    climb_cost: float = 8.0
    navigate_budget: int = 15
    claim_s: float = 1.0
    max_primitives: int | None = None
    share_map: bool = True
    operator_delay_s: float = 30.0
    operator_steps: int = 6
    scan_after_move: str = "informative"
    turn_aware: bool = True
    hard_turn_cost: float = 20.0
    reclaim_margin: float | None = 0.0
    standby_s: float = 5.0
    rewards: Rewards = dataclasses.field(default_factory=Rewards)
    bump_marks: str = "cell"

    def validate(self) -> None:
        """Raises ValueError naming the first field out of range (and the valid options)."""
        if self.control_mode not in CONTROL_MODES:
            raise ValueError(f"TaskConfig.control_mode must be one of {CONTROL_MODES}, got "
                             f"{self.control_mode!r}")
        for name in ("subscene_size", "lookahead", "navigate_budget", "operator_steps"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"TaskConfig.{name} must be >= 1, got {getattr(self, name)!r}")
        if self.scan_after_move not in SCAN_RULES:
            raise ValueError(f"TaskConfig.scan_after_move must be one of {SCAN_RULES}, got "
                             f"{self.scan_after_move!r}")
        if self.bump_marks not in BUMP_MARKS:
            raise ValueError(f"TaskConfig.bump_marks must be 'cell' or 'edge', "
                             f"got {self.bump_marks!r}")
        if self.reclaim_margin is not None and self.reclaim_margin < 0:
            raise ValueError(f"TaskConfig.reclaim_margin must be >= 0 or None, got "
                             f"{self.reclaim_margin!r}")
        if not self.standby_s > 0:
            raise ValueError(f"TaskConfig.standby_s must be > 0, got {self.standby_s!r}")
        if self.hard_turn_cost < 0:
            raise ValueError(f"TaskConfig.hard_turn_cost must be >= 0, got "
                             f"{self.hard_turn_cost!r}")
        if self.climb_cost < 1:
            raise ValueError(f"TaskConfig.climb_cost must be >= 1, got {self.climb_cost!r}")
