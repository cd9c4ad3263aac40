"""PrimitiveRunner: commands a robot's primitives to its move controller and reads their ends.

:meth:`PrimitiveRunner.command` puts a task primitive on the robot's ``command`` output (phase
``PRIMITIVE``), after a :class:`~systems.executive.run.Lead` when one is due (a CENTRE for a
robot off its cell's centre, a rotation back to the task's heading for a yawed robot), or makes
it wait (phase ``CLEARANCE``) under the traffic rules. :meth:`PrimitiveRunner.poll` notices the
primitive's end (the controller's status carries its seq and DONE or STUCK; for a SCAN also the
categorizer's observation has arrived) and returns the :class:`PrimitiveRecord` the task hears
of, or None when the executive goes on by itself: the primitive a lead preceded, a yield, a
retry, a recovery drive or a back-off (a :class:`~systems.executive.run.Detour`).

What the task is told of a move that could not turn back first, or was backed off from: BLOCKED,
with nothing for the map to learn (``blocked_by_robot``) if it did not turn, or if the back-off
got where it went. A robot's recovery drive is told as its rotation, ROTATED and
``turn_failed``. Semi-autonomously, ``stuck_help_reports`` STUCK ends in a row (not counting one
with a teammate in the way) are told as the robot stuck, so Human Control is asked for.
"""

from __future__ import annotations

import dataclasses
import math

from maxq.domains.usar.interface import Outcome
from maxq.domains.usar.interface import Primitive as TaskPrimitive
from systems.executive.geometry import move_target
from systems.executive.outcomes import MOVES
from systems.executive.recovery import yaw_off
from systems.executive.run import Detour, Lead, Phase, RobotRun
from systems.executive.traffic import ROTATIONS
from systems.primitives import Primitive, Status, primitive_by_name
from systems.replay_interface import PrimitiveRecord


@dataclasses.dataclass(frozen=True)
class _End:
    """A finished primitive as :meth:`PrimitiveRunner.poll` reads it."""

    pose: object  # the INS pose now
    view: object  # the task's view of the robot (its pose before the primitive)
    task_pose: tuple  # where the task continues from
    finished: bool  # the controller reported it DONE or STUCK (else: it timed out)


class PrimitiveRunner:
    """Commands and polls primitives; ``parts``: the executive's
    :class:`~systems.executive.phases.ExecutiveParts` (config, grid, rules, readers)."""

    def __init__(self, parts):
        self._p = parts

    # ---- commanding ----------------------------------------------------------------------------
    def command(self, readings, s, run: RobotRun, k: int, primitive, t: float, *,
                retry: bool = False, align: bool = True, align_within: float = math.pi / 4,
                centre: bool = True) -> None:
        """Commands ``primitive`` (the task's) to robot k's move controller, or makes it wait
        for clearance. ``align``: a move is preceded by a rotation back to the task's heading
        when the INS yaw is farther than ``align_within`` (rad) from it (not for the detours,
        which the task does not see); ``centre``: a new move or SCAN of a robot off its cell's
        centre is preceded by a CENTRE; ``retry``: a re-command of the same primitive."""
        run.primitive = primitive_by_name(TaskPrimitive(primitive).name)
        run.task_primitive = int(primitive)
        if centre and align and not retry and \
                self._p.recovery.off_centre(readings, s, k, run.primitive):
            run.lead = Lead.CENTRE
            run.primitive = Primitive.CENTRE
        elif run.primitive in MOVES:
            heading = s.team.iface.view(k).pose[2]
            if align and yaw_off(readings.pose(k)[5], heading) > align_within:
                # The controller drives along the grid heading nearest the INS yaw: a robot
                # yawed past it would drive into another cell than the task chose.
                run.lead, run.align_for = Lead.ALIGN, int(primitive)
                run.primitive = ROTATIONS[heading]
                run.task_primitive = int(TaskPrimitive[run.primitive.name])
            elif run.lead == Lead.ALIGN:
                run.lead = Lead.NONE
        if self._p.traffic.must_wait(readings, s, k, t):
            if run.phase != Phase.CLEARANCE:
                run.phase, run.started = Phase.CLEARANCE, t
                run.clearance_retry, run.clearance_centre = retry, centre
            if t - run.started < self._p.config.rotation_wait_max:
                return  # commanded when cleared (PhaseMachine._on_clearance)
            run.spent("clearance", t - run.started)
        elif run.phase == Phase.CLEARANCE:
            run.spent("clearance", t - run.started)
        run.seq += 1
        run.phase, run.started = Phase.PRIMITIVE, t
        if not retry:
            run.start_pose = tuple(readings.pose(k))
            run.max_tilt = 0.0
            run.retries = run.yields = 0
        run.clear_votes()
        run.finished_at = -1.0

    def drive_instead(self, readings, s, run: RobotRun, k: int, drive, t: float,
                      detour: Detour, label: str) -> None:
        """Commands ``drive`` (a ``detour``, which the task does not see) after the primitive
        that just finished, counted as ``<primitive>:<label>``; the drive's record will report
        the task's primitive."""
        run.spent(run.primitive.name, t - run.started)
        run.tally(label)
        task_primitive = run.task_primitive
        self.command(readings, s, run, k, drive, t, retry=True, align=False)
        run.task_primitive = task_primitive
        run.detour = detour

    # ---- polling -------------------------------------------------------------------------------
    def poll(self, readings, s, k: int, t: float) -> PrimitiveRecord | None:
        """Robot k's primitive's record once it has finished and the task is to hear of it;
        None while it runs, or when the executive goes on by itself."""
        cfg, run = self._p.config, s.runs[k]
        pose = readings.pose(k)
        run.max_tilt = max(run.max_tilt, abs(pose[3]), abs(pose[4]))
        if run.primitive == Primitive.SCAN:
            run.collect(readings.detections(k), run.started, self._p.grid)
        state, seq, _ = readings.status(k)
        finished = int(seq) == self._p.status_seq(run.seq) and int(state) in (Status.DONE,
                                                                               Status.STUCK)
        if not (finished or t - run.started > cfg.primitive_timeout):
            return None
        view = s.team.iface.view(k)
        if run.lead == Lead.CENTRE:
            # Re-centred (or as near as it got): the task's primitive follows. (A CENTRE that
            # ended STUCK is not counted as stuck: the primitive itself will tell.)
            run.lead = Lead.NONE
            run.spent(run.primitive.name, t - run.started)
            run.tally("DONE" if finished and int(state) == Status.DONE else "STUCK")
            self.command(readings, s, run, k, TaskPrimitive(run.task_primitive), t, centre=False)
            return None
        end = _End(pose=pose, view=view, finished=finished,
                   task_pose=self._p.outcomes.task_pose(view.pose, pose, run.primitive))
        if finished and run.finished_at < 0:  # (a SCAN is polled until its observation came)
            if int(state) != Status.STUCK:
                run.stuck_reports = run.recoveries = 0
            elif not self._p.traffic.pinned_by_teammate(readings, k, view.pose, run.primitive):
                # (A robot jammed against a teammate is not stuck: the yield and clearance
                # rules wait for the teammate to move.)
                run.stuck_reports += 1
        unaligned = False
        if run.lead == Lead.ALIGN:
            run.lead = Lead.NONE
            if self._aligned(readings, s, run, k, t, end):
                return None
            unaligned = True
        detour, run.detour = run.detour, Detour.NONE
        if self._recovering(readings, s, run, k, t, end):
            return None
        return self._finish(readings, s, run, k, t, end, detour, unaligned)

    def _aligned(self, readings, s, run: RobotRun, k: int, t: float, end: _End) -> bool:
        """A rotation back to the task's heading ended: the move follows if the robot now faces
        the task's heading (True); otherwise the move is told from here (False)."""
        run.spent(run.primitive.name, t - run.started)
        if self._p.grid.snapped(end.pose)[2] == end.view.pose[2]:
            self.command(readings, s, run, k, TaskPrimitive(run.align_for), t, retry=True,
                         align=False)
            return True
        run.primitive = primitive_by_name(TaskPrimitive(run.align_for).name)
        run.task_primitive = run.align_for
        run.started = t
        return False

    def _recovering(self, readings, s, run: RobotRun, k: int, t: float, end: _End) -> bool:
        """A rotation stalled twice in a row: a recovery drive instead, if there is one."""
        if not (run.primitive in ROTATIONS and end.finished and run.stuck_reports >= 2 and
                run.recoveries < self._p.config.recovery_moves):
            return False
        # (From the heading the robot faces now: the move controller drives along the grid
        # heading nearest its yaw, and a stalled turn may have got past 45 deg.)
        move = self._p.recovery.recovery_move(
            s, k, (*end.view.pose[:2], self._p.grid.snapped(end.pose)[2]), run.recoveries)
        if move is None:
            return False
        run.recoveries += 1
        self.drive_instead(readings, s, run, k, move, t, Detour.RECOVERY, "RECOVERY")
        return True

    def _finish(self, readings, s, run: RobotRun, k: int, t: float, end: _End,
                detour: Detour, unaligned: bool) -> PrimitiveRecord | None:
        """The record of a finished primitive, once a SCAN's observation is in; None when a
        blocked move is yielded, retried or backed off instead."""
        cfg = self._p.config
        observation = None
        if run.primitive == Primitive.SCAN:
            if run.finished_at < 0:
                run.finished_at = t
            serial = run.obs_serial
            observation = self._p.outcomes.new_observation(run, readings.observations(k),
                                                           cell=end.task_pose[:2])
            if run.obs_serial == serial and t - run.finished_at < cfg.observation_timeout:
                return None  # the categorizer is still on it
        run.finished_at = -1.0
        run.spent(run.primitive.name, t - run.started)
        moved = end.task_pose[:2] != end.view.pose[:2]
        outcome = self._p.outcomes.outcome_of(run.primitive, run.start_pose, end.pose,
                                              run.max_tilt, moved)
        if detour == Detour.RECOVERY and outcome != Outcome.FELL:
            outcome = Outcome.ROTATED  # the task's rotation, told from where the drive ended
        told = unaligned or detour == Detour.BACK_OFF
        transient = False
        if told and outcome != Outcome.FELL:
            transient = unaligned or outcome in (Outcome.MOVED, Outcome.CLIMBED)
            outcome = Outcome.BLOCKED
        by_robot = outcome == Outcome.BLOCKED and not told and \
            self._p.traffic.teammate_blocking(readings, k, end.view.pose, run.primitive)
        if outcome == Outcome.BLOCKED and not told and \
                self._instead_of_block(readings, s, run, k, t, end, by_robot):
            return None
        if by_robot:
            by_robot = self._p.traffic.first_block(
                run, move_target(end.view.pose, run.primitive)[1], t)
        run.tally(outcome.name)
        stuck = end.view.stuck or (cfg.control_mode == "semi-autonomous" and
                                   0 < cfg.stuck_help_reports <= run.stuck_reports)
        rec = PrimitiveRecord(
            primitive=TaskPrimitive(run.task_primitive), outcome=outcome, pose=end.task_pose,
            clock=t, observation=observation,
            detections=self.sweep_reports(s, run) if run.primitive == Primitive.SCAN else (),
            stuck=stuck, fallen=end.view.fallen or outcome == Outcome.FELL,
            blocked_by_robot=by_robot or transient,
            turn_failed=detour == Detour.RECOVERY and outcome == Outcome.ROTATED)
        run.primitives += 1
        return rec

    def _instead_of_block(self, readings, s, run: RobotRun, k: int, t: float, end: _End,
                          by_robot: bool) -> bool:
        """A blocked move (not told as it is) yields to a teammate, is retried or backs off
        instead of being told (True)."""
        cfg = self._p.config
        if by_robot and run.yields < cfg.teammate_retries:
            run.yields += 1
            run.tally("YIELDED")
            run.phase, run.started, run.until = Phase.YIELD, t, t + cfg.teammate_wait_s
            return True
        ahead = self._p.recovery.ahead_traversable(s, k, end.view.pose, run.primitive)
        if run.retries < cfg.move_retries and ahead:
            # The scans say the cell is open or climbable: a P3AT that scraped a door post or
            # a rubble chunk tries again before the task hears of a collision.
            run.retries += 1
            run.tally("RETRIED")
            self.command(readings, s, run, k, TaskPrimitive(run.task_primitive), t,
                         retry=True, align_within=cfg.retry_align_yaw)
            return True
        if by_robot or not (cfg.back_off and ahead):
            return False
        way = self._p.recovery.back_off(s, k, end.view.pose, run.primitive)
        if way is not None and self._p.traffic.first_block(
                run, move_target(end.view.pose, run.primitive)[1], t):
            self.drive_instead(readings, s, run, k, way, t, Detour.BACK_OFF, "BACKED_OFF")
            return True
        return False

    def sweep_reports(self, s, run: RobotRun):
        """The victim reports of robot run ``run``'s sweep (:meth:`VictimVotes.reports`)."""
        cfg, spec = self._p.config, s.team.spec
        return run.reports(repeat_fraction=cfg.repeat_fraction,
                           high_certainty=cfg.high_certainty, height=spec.height,
                           width=spec.width)


__all__ = ["PrimitiveRunner"]
