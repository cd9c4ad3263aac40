"""ReplayRescue: the cell-level task's :class:`~maxq.domains.usar.interface.RescueInterface`
over primitives that the 3D robots really ran.

The USAR task (:class:`maxq.domains.usar.team.UsarTeam`) is written for a synchronous interface:
``step(robot, action)`` calls ``iface.execute(robot, primitive)`` and expects the outcome at
once. In the Drake diagram a primitive takes seconds of simulated time, and the executive may
only act inside a discrete update. :class:`ReplayRescue` bridges the two without a second copy
of the task logic:

* the executive runs ``team.step(robot, action)``; the first ``execute`` whose result is not yet
  known raises :class:`NeedPrimitive` (or :class:`NeedWait` from ``spend``, :class:`NeedHandOver`
  from a Human Control request), and the executive commands it to the move controller;
* when the controller reports it finished, the executive appends a :class:`PrimitiveRecord`
  (outcome, the INS cell and heading after it, the categorizer's observation and the victim
  detections of a SCAN, the clock) to the robot's replay log and runs ``team.step`` again from
  the top: this time ``execute`` answers from the log, in order, and the step runs one primitive
  further. A step is committed (its reward returned) when it finishes without a ``Need...``.

Before each pass the robot's pose, clock and flags are reset to those at the step's start
(:meth:`ReplayRescue.begin_pass`), so every pass sees the same primitives in the same order.
A robot's primitives before its first step (:meth:`ReplayRescue.begin_step`) are not run: the
first scans that :class:`UsarTeam`'s constructor makes find the robot disabled and change
nothing, and run for real as each robot's first step. :func:`replay_team` builds a team that
way. Everything here is plain data (deep-copied with the executive's Context state).
"""

from __future__ import annotations

import dataclasses
import math

from maxq.domains.usar.interface import Detection, Observation, Outcome, Primitive
from maxq.domains.usar.task_config import TaskConfig
from maxq.domains.usar.team import UsarTeam
from worlds.grid import Grid
from worlds.spec import WorldSpec


class NeedPrimitive(Exception):
    """``execute`` reached a primitive whose outcome is not recorded yet."""

    def __init__(self, robot: int, primitive: Primitive):
        super().__init__(f"robot {robot}: {Primitive(primitive).name} not run yet")
        self.robot, self.primitive = robot, Primitive(primitive)


class NeedWait(Exception):
    """``spend`` reached a wait that has not passed yet."""

    def __init__(self, robot: int, duration_s: float):
        super().__init__(f"robot {robot}: wait {duration_s} s")
        self.robot, self.duration_s = robot, float(duration_s)


class NeedHandOver(Exception):
    """A Human Control request that the operator has not served yet."""

    def __init__(self, robot: int):
        super().__init__(f"robot {robot}: waiting for the operator")
        self.robot = robot


WAIT, HAND_OVER = "wait", "hand_over"


@dataclasses.dataclass(frozen=True)
class PrimitiveRecord:
    """What one primitive (or wait, or hand-over) did, as the robot's own sensors tell it.

    Attributes:
        primitive: the interface primitive, or ``WAIT`` / ``HAND_OVER``.
        outcome: its :class:`Outcome` (None for a wait or a hand-over).
        pose: (row, col, heading id) after it, from the INS snapped to the grid.
        clock: simulated time (s) when it finished.
        observation / detections: the categorizer's reading and the victim reports of a SCAN.
        stuck / fallen: the robot's flags after it.
        blocked_by_robot: a BLOCKED move was stopped by a teammate (the executive judges it from
            the teammates' INS poses), or the robot backed off from it (a post caught a corner
            of a robot off its cell's centre line), not by the terrain: the map learns nothing.
        turn_failed: a rotation that could not be made where the robot stood: the executive
            drove the robot off the cell instead (its rocking recovery), and ``pose`` is where
            that drive ended.
        scans: for a hand-over, the SCAN records the operator's driving produced, in order.
    """

    primitive: object
    outcome: Outcome | None
    pose: tuple[int, int, int]
    clock: float
    observation: Observation | None = None
    detections: tuple[Detection, ...] = ()
    stuck: bool = False
    fallen: bool = False
    blocked_by_robot: bool = False
    turn_failed: bool = False
    scans: tuple = ()


@dataclasses.dataclass
class _RobotView:
    pose: tuple[int, int, int]
    clock: float = 0.0
    stuck: bool = False
    fallen: bool = False
    blocked_by_robot: bool = False
    turn_failed: bool = False
    observation: Observation | None = None
    detections: tuple[Detection, ...] = ()


class ReplayRescue:
    """A RescueInterface whose primitives are answered from per-robot replay logs.

    Args:
        spec: the world (GROUND TRUTH: only for :meth:`tag`'s reward, the scripted operator's
            necessity check and :meth:`ground_truth`, as the interface documents).
        starts: each robot's (row, col, heading id) at the start.
    """

    def __init__(self, spec: WorldSpec, starts):
        self.spec = spec
        self.num_robots = len(starts)
        self._views = [_RobotView(pose=tuple(int(v) for v in p)) for p in starts]
        self._log: list[list[PrimitiveRecord]] = [[] for _ in starts]
        self._cursor = [0] * self.num_robots
        self._start: list[_RobotView | None] = [None] * self.num_robots
        self._handover_scans: list[list[PrimitiveRecord]] = [[] for _ in starts]
        self.tags: list[tuple[int, int, int, bool]] = []  # (robot, row, col, correct)
        # Per robot: its first step has begun (before it, execute() and spend() do nothing).
        self._begun = [False] * self.num_robots

    # ---- executive side ------------------------------------------------------------------------
    def begin_step(self, robot: int) -> None:
        """A new step of ``robot`` starts from its current view with an empty log."""
        self._start[robot] = dataclasses.replace(self._views[robot])
        self._log[robot] = []
        self._begun[robot] = True

    def begin_pass(self, robot: int) -> None:
        """Rewinds ``robot`` to the start of its step (before re-running it)."""
        self._views[robot] = dataclasses.replace(self._start[robot])
        self._cursor[robot] = 0

    def record(self, robot: int, rec: PrimitiveRecord) -> None:
        self._log[robot].append(rec)

    def view(self, robot: int) -> _RobotView:
        """The robot's current replay view (pose, clock, flags, last readings); read only."""
        return self._views[robot]

    # ---- RescueInterface -----------------------------------------------------------------------
    def pose(self, robot: int) -> tuple[int, int, int]:
        return self._views[robot].pose

    def clock(self, robot: int) -> float:
        return self._views[robot].clock

    def is_disabled(self, robot: int) -> bool:
        v = self._views[robot]
        return v.stuck or v.fallen

    @property
    def fallen(self) -> list[bool]:
        return [v.fallen for v in self._views]

    def _next(self, robot: int, what) -> PrimitiveRecord | None:
        k = self._cursor[robot]
        if k >= len(self._log[robot]):
            return None
        rec = self._log[robot][k]
        if rec.primitive != what:
            raise RuntimeError(
                f"robot {robot}: the replayed step asked for {getattr(what, 'name', what)} where "
                f"the recorded primitive {k} was {getattr(rec.primitive, 'name', rec.primitive)}; "
                "UsarTeam.step must issue the same primitives on every pass")
        self._cursor[robot] = k + 1
        v = self._views[robot]
        v.pose, v.clock, v.stuck, v.fallen = rec.pose, rec.clock, rec.stuck, rec.fallen
        v.blocked_by_robot, v.turn_failed = rec.blocked_by_robot, rec.turn_failed
        if rec.observation is not None:
            v.observation, v.detections = rec.observation, tuple(rec.detections)
        elif rec.primitive != Primitive.SCAN and rec.outcome != Outcome.ROTATED:
            v.observation, v.detections = None, ()
        return rec

    def execute(self, robot: int, primitive: Primitive) -> Outcome:
        primitive = Primitive(primitive)
        if not self._begun[robot]:
            return Outcome.DISABLED
        if self._handover_scans[robot]:  # the operator's scans, merged after a hand-over
            if primitive != Primitive.SCAN:
                raise RuntimeError(f"robot {robot}: only SCANs replay a hand-over")
            rec = self._handover_scans[robot].pop(0)
            v = self._views[robot]
            v.pose, v.observation, v.detections = rec.pose, rec.observation, tuple(rec.detections)
            return Outcome.SCANNED
        if self._views[robot].stuck or self._views[robot].fallen:
            return Outcome.DISABLED  # the cell-level domain's rule: nothing happens
        rec = self._next(robot, primitive)
        if rec is None:
            raise NeedPrimitive(robot, primitive)
        return rec.outcome

    def blocked_by_robot(self, robot: int) -> bool:
        return self._views[robot].blocked_by_robot

    def turn_failed(self, robot: int) -> bool:
        return self._views[robot].turn_failed

    def observe_neighbours(self, robot: int) -> Observation:
        obs = self._views[robot].observation
        if obs is None:
            return Observation(classes=(-1, -1, -1, -1), walls=(False,) * 4)
        return obs

    def detect_victims(self, robot: int) -> list[Detection]:
        return list(self._views[robot].detections)

    def tag(self, robot: int, row: int, col: int) -> bool:
        correct = any(max(abs(v[0] - row), abs(v[1] - col)) <= 1 for v in self.spec.victims)
        self.tags.append((robot, int(row), int(col), correct))
        return correct

    def teleop_recover(self, robot: int, duration_s: float) -> bool:
        # In 3D only the operator's hand-over recovers a robot (see hand_over).
        return not self._views[robot].fallen

    def ground_truth(self) -> WorldSpec:
        return self.spec

    def spend(self, robot: int, duration_s: float) -> None:
        if not self._begun[robot] or duration_s <= 0:
            return
        if self._next(robot, WAIT) is None:
            raise NeedWait(robot, duration_s)

    def hand_over(self, robot: int) -> int:
        """Human Control: waits for the operator to serve the request; afterwards the scans
        the operator's driving produced replay through ``execute(SCAN)`` (see
        :class:`RemoteOperator`). Returns their number."""
        rec = self._next(robot, HAND_OVER)
        if rec is None:
            raise NeedHandOver(robot)
        self._handover_scans[robot] = list(rec.scans)
        return len(rec.scans)

    # ---- unused by the executive: the mission monitor scores the 3D run ------------------------
    collisions = 0
    incapacitations = 0

    def victims_found(self) -> int:
        return len({(r, c) for _, r, c, ok in self.tags if ok})

    def false_tags(self) -> int:
        return sum(1 for *_, ok in self.tags if not ok)


class RemoteOperator:
    """The Human Control operator of a 3D mission, as :class:`UsarTeam` sees it: a request goes
    to an operator system behind the executive's ``help_request`` port (the scripted
    :class:`~systems.human_operator.HumanOperator`, or a person at Meshcat) and the robot waits
    until it is handed back. Whether the request was necessary is decided when it is made, by
    the scripted operator's rule (:meth:`ScriptedOperator.is_necessary`, ground truth), and kept
    for every later pass of the same step."""

    def __init__(self, rule):
        self._rule = rule
        self._decided: dict[int, bool] = {}

    def is_necessary(self, team, robot: int) -> bool:
        if robot not in self._decided:
            self._decided[robot] = bool(self._rule.is_necessary(team, robot))
        return self._decided[robot]

    def forget(self, robot: int) -> None:
        """The step is over: the next request is judged anew."""
        self._decided.pop(robot, None)

    def take_control(self, team, robot: int) -> int:
        n = team.iface.hand_over(robot)
        for _ in range(n):
            team.sense(robot)
        return n


def snap_pose(x: float, y: float, yaw: float, *, grid: Grid):
    """(row, col, heading id) of a metric pose: the cell of ``grid`` under (x, y), the nearest
    quarter turn."""
    row, col = grid.cell_of(x, y)
    heading = int(round(yaw / (math.pi / 2))) % 4
    return row, col, heading


def replay_team(spec: WorldSpec, starts, *, config: TaskConfig) -> UsarTeam:
    """A :class:`UsarTeam` on ``spec`` over a new :class:`ReplayRescue` (``starts``: each
    robot's (row, col, heading id)), with ``config``; every robot's first step has begun (its
    first scan, which the constructor could not run, is the step's first primitive). The
    interface is ``team.iface``."""
    iface = ReplayRescue(spec, starts)
    team = UsarTeam(spec, num_robots=len(starts), config=config, interface=iface)
    for k in range(len(starts)):
        iface.begin_step(k)
    return team


__all__ = ["HAND_OVER", "NeedHandOver", "NeedPrimitive", "NeedWait", "PrimitiveRecord",
           "RemoteOperator", "ReplayRescue", "WAIT", "replay_team", "snap_pose"]
