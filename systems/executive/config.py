"""MaxqExecutiveConfig: the timing, outcome thresholds, traffic rules, recovery behaviours and
learning switches of :class:`systems.executive.system.MaxqExecutive`.

Use: ``MaxqExecutive(..., config=MaxqExecutiveConfig(control_mode="semi-autonomous"))``; the
executive validates it (:meth:`MaxqExecutiveConfig.validate`) and keeps its own copy. Why the
defaults are what they are: ``docs/decisions/``.
"""

from __future__ import annotations

import dataclasses
import math

from maxq.domains.usar.task_config import CONTROL_MODES


@dataclasses.dataclass
class MaxqExecutiveConfig:
    """Timing, outcome thresholds, traffic and recovery rules and learning switches."""

    # Update period (in seconds): how often finished primitives are noticed.
    period: float = 0.1
    # "autonomous" or "semi-autonomous" (Human Control through the operator ports).
    control_mode: str = "autonomous"
    # For a MAXQ learner given as the policy: apply the MAXQ-Q updates online (False: the loaded
    # tables stay as they are).
    learn: bool = True
    # For a MAXQ learner given as the policy: choose children by its exploration policy
    # instead of greedily.
    explore: bool = False
    # A move tilting the chassis by more than this (in radians) climbed something.
    climb_tilt: float = 0.12
    # The robot fell when its INS height dropped by more than this (in metres) ...
    fall_drop: float = 0.12
    # ... or it tilted by more than this (in radians).
    flip_tilt: float = 1.0
    # A sweep's victim report whose mean certainty (0-1) reaches this is of high certainty
    # (Table 6). See docs/decisions/victim-report-certainty.md.
    high_certainty: float = 0.6
    # A cell counts as reported by a sweep when the victim sensor reported it in at least this
    # fraction (0-1) of its updates during the sweep.
    repeat_fraction: float = 0.5
    # A primitive not finished after this long (in simulated seconds) is abandoned.
    primitive_timeout: float = 90.0
    # A SCAN's categorizer observation may arrive this long (in s) after the sweep ended.
    observation_timeout: float = 2.0
    # Categorizer points needed beyond a blocked edge to read the cell behind it (as the
    # FrontierMap's min_points_beyond_edge; a count).
    min_points_beyond_edge: int = 12
    # Re-commands (a count) of a FORWARD/BACKWARD blocked short of a cell the map holds
    # traversable before the task is told BLOCKED.
    move_retries: int = 1
    # A blocked move with a teammate (INS position) within this distance (in m) of the target
    # cell's centre was blocked by the teammate: the robot yields and tries again.
    teammate_yield_distance: float = 0.75
    # ... or with a teammate within this distance (in m) of the robot itself (touching it).
    teammate_contact_distance: float = 0.65
    # How long (in s) a robot blocked by a teammate stands still before it tries again.
    teammate_wait_s: float = 2.0
    # Tries again (a count) after a teammate blocked a move, before the task hears of it.
    teammate_retries: int = 3
    # A way blocked by a teammate (or backed off from) again within this long (in s) is told to
    # the task as an ordinary block.
    robot_block_memory: float = 60.0
    # A robot does not start a rotation or a SCAN while a teammate closer than this (in m, INS
    # positions) turns or scans (the turning clearance rule).
    rotation_clearance: float = 0.8
    # The longest a robot waits for turning clearance or a free target cell (in s).
    rotation_wait_max: float = 20.0
    # A robot with nothing reachable left while a teammate still explores looks at the map
    # again every this many seconds.
    standby_poll_s: float = 5.0
    # A robot whose INS position is this far (in m) inside a cell other than the task's is in
    # that cell.
    relocalize_depth: float = 0.12
    # Semi-autonomously, primitives in a row (a count) that finished STUCK after which the task
    # hears that the robot is stuck (so Human Control is asked for). 0: never.
    stuck_help_reports: int = 3
    # Recovery drives in a row (a count, until a primitive finishes DONE) of a robot whose
    # rotation finished STUCK twice in a row. See docs/decisions/recovery-rocking.md.
    recovery_moves: int = 2
    # A move still blocked after its retries into a cell the map holds traversable first
    # backs off into the cell on its other side (once per target cell within
    # robot_block_memory). See docs/decisions/back-off.md.
    back_off: bool = True
    # A task FORWARD/BACKWARD whose robot stands farther than this (in m, INS) from its cell's
    # centre line along the move, or a SCAN farther than this from the centre, is preceded by
    # a CENTRE. None: never. See docs/decisions/centre-before-move.md.
    centre_offset: float | None = 0.12
    # A re-command of a blocked move turns back to the task's heading first when the INS yaw
    # is farther than this (in rad) from it (a first command: farther than 45 deg).
    retry_align_yaw: float = math.radians(15.0)
    # Decisions without a primitive one robot may take in one update (a count).
    max_instant_decisions: int = 50

    def validate(self) -> None:
        """Raises ValueError naming the first setting out of range."""
        if self.control_mode not in CONTROL_MODES:
            raise ValueError(f"MaxqExecutiveConfig.control_mode must be one of {CONTROL_MODES}, "
                             f"got {self.control_mode!r}")
        for name in _POSITIVE:
            if not getattr(self, name) > 0:
                raise ValueError(f"MaxqExecutiveConfig.{name} must be > 0, "
                                 f"got {getattr(self, name)!r}")
        for name in _COUNTS:
            value = getattr(self, name)
            if int(value) != value or value < 0:
                raise ValueError(f"MaxqExecutiveConfig.{name} must be an integer >= 0, "
                                 f"got {value!r}")
        if self.centre_offset is not None and not self.centre_offset > 0:
            raise ValueError(f"MaxqExecutiveConfig.centre_offset must be > 0 or None, "
                             f"got {self.centre_offset!r}")
        for name in ("repeat_fraction", "high_certainty"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"MaxqExecutiveConfig.{name} must be in [0, 1], "
                                 f"got {getattr(self, name)!r}")


_POSITIVE = ("period", "climb_tilt", "fall_drop", "flip_tilt", "primitive_timeout",
             "observation_timeout", "teammate_yield_distance", "teammate_wait_s",
             "teammate_contact_distance", "robot_block_memory", "relocalize_depth",
             "standby_poll_s", "rotation_clearance", "rotation_wait_max", "retry_align_yaw")
_COUNTS = ("move_retries", "teammate_retries", "stuck_help_reports", "recovery_moves")

__all__ = ["MaxqExecutiveConfig"]
