"""RobotRun: one robot's record in the executive's state, and the phases it goes through.

Each robot is in one :class:`Phase` at a time; the executive's update runs one handler per
phase (:class:`systems.executive.phases.PhaseMachine`):

* ``IDLE``: between two primitives; the task's step runs (again) at this update.
* ``PRIMITIVE``: a primitive is commanded; the update polls the move controller for its end.
* ``CLEARANCE``: a primitive waits for turning clearance or for its target cell to be free
  (:mod:`systems.executive.traffic`).
* ``WAIT``: the task's own wait (``spend``) runs until ``until``.
* ``YIELD``: a move a teammate blocked waits until ``until``, then is commanded again.
* ``STANDBY``: nothing reachable is left but a teammate still explores; looks again at
  ``until``.
* ``HAND_OVER``: Human Control; the operator has the robot.
* ``DONE``: the robot's mission is over.

What the commanded primitive is for, beside the task's primitive itself: a :class:`Lead` the
executive runs first (a CENTRE, a turn back to the task's heading), or a :class:`Detour` it
drives instead (a recovery drive, a back-off), whose end the task hears as its own primitive's.
"""

from __future__ import annotations

import dataclasses
import enum

from systems.executive.copying import copy_fields
from systems.executive.statistics import RunStatistics
from systems.executive.votes import VictimVotes
from systems.primitives import Primitive


class Phase(enum.IntEnum):
    """What a robot is doing (see the module docstring)."""

    IDLE = 0
    PRIMITIVE = 1
    CLEARANCE = 2
    WAIT = 3
    YIELD = 4
    STANDBY = 5
    HAND_OVER = 6
    DONE = 7


class Lead(enum.IntEnum):
    """A primitive run before the task's own: NONE, CENTRE (back to the cell's centre) or ALIGN
    (a rotation back to the task's heading before its move ``RobotRun.align_for``)."""

    NONE = 0
    CENTRE = 1
    ALIGN = 2


class Detour(enum.IntEnum):
    """A drive in place of the task's primitive, which the task does not see: NONE, RECOVERY
    (a robot that cannot turn drives off its cell) or BACK_OFF (from a blocked move)."""

    NONE = 0
    RECOVERY = 1
    BACK_OFF = 2


INIT_ACTION = -1  # the pseudo action of a robot's first scan


@dataclasses.dataclass(eq=True)
class RobotRun(RunStatistics, VictimVotes):
    """One robot's bookkeeping (part of :class:`~systems.executive.state.ExecutiveState`)."""

    phase: Phase = Phase.IDLE
    lead: Lead = Lead.NONE
    detour: Detour = Detour.NONE
    action: int | None = None  # the action whose step is running (None: decide next)
    primitive: Primitive = Primitive.NONE  # last primitive commanded
    task_primitive: int = -1  # the task's Primitive it stands for
    align_for: int = -1  # Lead.ALIGN: the task's move (its Primitive) that follows
    seq: int = 0  # the command's sequence number
    started: float = 0.0  # when the primitive / wait began (s)
    until: float = 0.0  # end of a timed wait (s)
    finished_at: float = -1.0  # when the controller reported a SCAN finished (s)
    start_pose: tuple = ()  # INS pose when the primitive began
    max_tilt: float = 0.0  # largest |roll|, |pitch| seen during it (rad)
    obs_serial: int = 0  # the categorizer serial read last
    retries: int = 0  # re-commands of the current move after it was blocked
    yields: int = 0  # re-commands of the current move after a teammate blocked it
    stuck_reports: int = 0  # primitives in a row that finished STUCK
    recoveries: int = 0  # recovery drives since the robot last finished a primitive DONE
    clearance_retry: bool = False  # CLEARANCE: the primitive waiting is a re-command
    clearance_centre: bool = True  # CLEARANCE: ... and may be preceded by a CENTRE
    robot_blocks: dict = dataclasses.field(default_factory=dict)  # cell -> last robot block (s)
    tag_serial: int = 0  # tags made (the victim_tags output's serial)
    tag_cell: tuple = (0, 0)  # the last tag's cell
    help_serial: int = 0  # Human Control requests made
    help_reason: int = 0  # the last one's HelpReason
    handover_scans: list = dataclasses.field(default_factory=list)  # HAND_OVER: the operator's

    @property
    def done(self) -> bool:
        """The robot's mission is over."""
        return self.phase == Phase.DONE

    def tally(self, outcome: str) -> None:
        """Counts ``outcome`` of the current primitive (``outcomes["<primitive>:<outcome>"]``)."""
        self.count_outcome(self.primitive.name, outcome)

    def __deepcopy__(self, memo):
        return copy_fields(self, memo)


__all__ = ["Detour", "INIT_ACTION", "Lead", "Phase", "RobotRun"]
