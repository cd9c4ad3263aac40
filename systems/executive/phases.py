"""PhaseMachine: the executive's update, one handler per robot :class:`~systems.executive.run.Phase`.

Every ``period`` seconds, per robot that is not DONE, the handler of its phase runs:

* ``PRIMITIVE``: when the primitive has finished and the task is to hear of it
  (:meth:`systems.executive.commands.PrimitiveRunner.poll`), its record goes to the robot's
  replay log and the robot's step runs again (IDLE);
* ``CLEARANCE``: when the wait for turning clearance or a free cell is over, the primitive is
  commanded, or, when the cell it goes to is now taken by a teammate, the task hears that a
  robot blocked it;
* ``WAIT`` / ``YIELD`` / ``STANDBY``: at the end of the wait, the step runs again, the yielded
  move is commanded again, or the robot looks at its map again;
* ``HAND_OVER``: while the operator drives, the scans it makes are kept; when it hands the robot
  back, the step runs again;
* ``IDLE``: the step runs (:meth:`PhaseMachine.advance`): the task's ``step`` (over
  :class:`systems.replay_interface.ReplayRescue`) until it needs a primitive, a wait or the
  operator, and, when it commits, its reward goes to the policy, which chooses the next action
  (:class:`systems.executive.policy.TeamPolicy`); actions that need no primitive commit at once,
  so several may run in one update.

A robot whose map has nothing reachable left while a teammate still explores stands by
(``STANDBY``) and looks again every ``standby_poll_s``; its mission is over when no teammate
explores any more.
"""

from __future__ import annotations

import dataclasses

from maxq.domains.usar.interface import Outcome
from maxq.domains.usar.interface import Primitive as TaskPrimitive
from maxq.domains.usar.actions import ACTION_NAMES
from maxq.domains.usar.features import mission_over
from systems.command_arbiter import HelpReason
from systems.executive.commands import PrimitiveRunner
from systems.executive.config import MaxqExecutiveConfig
from systems.executive.geometry import ExecutiveGrid, move_target
from systems.executive.outcomes import MOVES, OutcomeReader
from systems.executive.recovery import Recovery
from systems.executive.run import INIT_ACTION, Phase, RobotRun
from systems.executive.traffic import TrafficRules
from systems.replay_interface import (
    HAND_OVER,
    WAIT,
    NeedHandOver,
    NeedPrimitive,
    NeedWait,
    PrimitiveRecord,
)


@dataclasses.dataclass(frozen=True)
class ExecutiveParts:
    """The executive's fixed parts (no state): settings, grid, rules and readers."""

    config: MaxqExecutiveConfig
    grid: ExecutiveGrid
    traffic: TrafficRules
    recovery: Recovery
    outcomes: OutcomeReader
    status_seq: object  # command seq -> the seq the controller's status reports for it

    @classmethod
    def make(cls, config: MaxqExecutiveConfig, grid: ExecutiveGrid, num_robots: int,
             status_seq) -> ExecutiveParts:
        return cls(config=config, grid=grid, traffic=TrafficRules(config, grid, num_robots),
                   recovery=Recovery(config, grid, num_robots),
                   outcomes=OutcomeReader(config, grid), status_seq=status_seq)


class PhaseMachine:
    """Runs the robots' phases over an :class:`~systems.executive.state.ExecutiveState`."""

    def __init__(self, parts: ExecutiveParts):
        self.parts = parts
        self.runner = PrimitiveRunner(parts)
        self._handlers = {Phase.IDLE: self._on_idle, Phase.PRIMITIVE: self._on_primitive,
                          Phase.CLEARANCE: self._on_clearance, Phase.WAIT: self._on_wait,
                          Phase.YIELD: self._on_yield, Phase.STANDBY: self._on_standby,
                          Phase.HAND_OVER: self._on_hand_over}

    def update(self, readings, s, t: float) -> None:
        """One update at time ``t`` (s) of every robot in state ``s`` (changed in place; its
        shared decision part is copied before its first change: ``s.own``)."""
        ticket = object()
        for k, run in enumerate(s.runs):
            if run.done:
                continue
            if self._handlers[run.phase](readings, s, k, t, ticket):
                s.own(ticket)
                self.advance(readings, s, k, t)

    # ---- the handlers: True when the robot's step is to run now --------------------------------
    @staticmethod
    def _on_idle(readings, s, k, t, ticket) -> bool:
        return True

    def _on_primitive(self, readings, s, k, t, ticket) -> bool:
        rec = self.runner.poll(readings, s, k, t)
        if rec is None:
            return False
        s.own(ticket)
        s.team.iface.record(k, rec)
        s.runs[k].phase = Phase.IDLE
        return True

    def _on_standby(self, readings, s, k, t, ticket) -> bool:
        if not self._end_wait(s, s.runs[k], t, ticket):
            return False
        s.runs[k].phase = Phase.IDLE
        return True

    def _on_wait(self, readings, s, k, t, ticket) -> bool:
        if not self._end_wait(s, s.runs[k], t, ticket):
            return False
        s.team.iface.record(k, self._plain_record(s, k, WAIT, t))
        s.runs[k].phase = Phase.IDLE
        return True

    def _on_yield(self, readings, s, k, t, ticket) -> bool:
        run = s.runs[k]
        if self._end_wait(s, run, t, ticket):
            self.runner.command(readings, s, run, k, TaskPrimitive(run.task_primitive), t,
                                retry=True)
        return False

    def _on_clearance(self, readings, s, k, t, ticket) -> bool:
        run, cfg = s.runs[k], self.parts.config
        if self.parts.traffic.must_wait(readings, s, k, t) and \
                t - run.started < cfg.rotation_wait_max:
            return False
        s.own(ticket)
        target = move_target(s.team.iface.view(k).pose, run.primitive)[1] \
            if run.primitive in MOVES else None
        if target is None or not self.parts.traffic.teammate_within(
                readings, k, self.parts.grid.centre(target), cfg.teammate_yield_distance):
            self.runner.command(readings, s, run, k, TaskPrimitive(run.task_primitive), t,
                                retry=run.clearance_retry, centre=run.clearance_centre)
            return False
        # The teammate got there first: blocked by a robot, not driven into it.
        run.spent("clearance", t - run.started)
        run.tally("BLOCKED")
        s.team.iface.record(k, dataclasses.replace(
            self._plain_record(s, k, TaskPrimitive(run.task_primitive), t),
            outcome=Outcome.BLOCKED,
            blocked_by_robot=self.parts.traffic.first_block(run, target, t)))
        run.primitives += 1
        run.phase = Phase.IDLE
        return True

    def _on_hand_over(self, readings, s, k, t, ticket) -> bool:
        rec = self._poll_hand_over(readings, s, k, t)
        if rec is None:
            return False
        run = s.runs[k]
        run.spent("hand_over", t - run.started)
        s.own(ticket)
        s.team.iface.record(k, rec)
        run.phase = Phase.IDLE
        return True

    # ---- helpers -------------------------------------------------------------------------------
    @staticmethod
    def _end_wait(s, run: RobotRun, t: float, ticket) -> bool:
        """False while the robot's timed wait (standby, yield, wait) runs; at its end, books its
        time under its name and returns True."""
        if t + 1e-9 < run.until:
            return False
        s.own(ticket)
        run.spent(run.phase.name.lower(), t - run.started)
        return True

    @staticmethod
    def _plain_record(s, k: int, what, t: float) -> PrimitiveRecord:
        view = s.team.iface.view(k)
        return PrimitiveRecord(primitive=what, outcome=None, pose=view.pose, clock=t,
                               stuck=view.stuck, fallen=view.fallen)

    def _poll_hand_over(self, readings, s, k: int, t: float) -> PrimitiveRecord | None:
        """The hand-over's record once the operator handed the robot back; meanwhile the
        scans the operator's driving makes are kept, as the robot's own readings."""
        run, grid = s.runs[k], self.parts.grid
        served, active = readings.operator_status(k)
        if int(served) >= run.help_serial and int(active):
            run.collect(readings.detections(k), run.started, grid)
            observation = self.parts.outcomes.new_observation(run, readings.observations(k))
            if observation is not None:
                run.handover_scans.append(PrimitiveRecord(
                    primitive=TaskPrimitive.SCAN, outcome=Outcome.SCANNED,
                    pose=grid.snapped(readings.pose(k)), clock=t, observation=observation,
                    detections=self.runner.sweep_reports(s, run)))
                run.clear_votes()
            return None
        if int(served) < run.help_serial:
            return None
        run.stuck_reports = 0  # the operator has freed it (or found nothing to free)
        rec = PrimitiveRecord(primitive=HAND_OVER, outcome=None,
                              pose=grid.snapped(readings.pose(k)), clock=t, stuck=False,
                              fallen=s.team.iface.view(k).fallen,
                              scans=tuple(run.handover_scans))
        run.handover_scans = []
        return rec

    # ---- the task's step -----------------------------------------------------------------------
    def advance(self, readings, s, k: int, t: float) -> None:
        """Runs robot k's task until it needs something that takes time, or its mission ends."""
        team, run, iface = s.team, s.runs[k], s.team.iface
        for _ in range(self.parts.config.max_instant_decisions):
            if run.action is None and not self._decide(s, k, t):
                return
            iface.begin_pass(k)
            try:
                if run.action == INIT_ACTION:
                    team.sense(k)
                    team.refresh_state(k)
                    reward, term, trunc = None, False, False
                else:
                    reward, term, trunc = team.step(k, run.action)
            except NeedPrimitive as need:
                self.runner.command(readings, s, run, k, need.primitive, t)
                return
            except NeedWait as need:
                run.phase, run.started, run.until = Phase.WAIT, t, t + need.duration_s
                return
            except NeedHandOver:
                self._ask_for_help(s, run, k, t)
                return
            # The step is committed.
            if s.operator is not None:
                s.operator.forget(k)
            run.action = None
            if reward is not None:
                run.total_reward += reward
                s.policy.observe(team, k, reward, term, trunc)
                if term and self.parts.traffic.stands_by(s, k):
                    # Its episode ended (a learner learned it so); a new one starts from Root
                    # if the map opens up again.
                    self._stand_by(run, t)
                    return
                if term or trunc:
                    run.phase = Phase.DONE
                    return
            if self._new_tag(iface, k, run):
                return  # one tag per update, so the FrontierMap merges every one

    def _decide(self, s, k: int, t: float) -> bool:
        """Robot k's next action from the policy (True), or its mission is over or it stands by
        (False)."""
        team, run = s.team, s.runs[k]
        team.refresh_state(k)  # teammates changed the map meanwhile
        if mission_over(team.states[k], self.parts.config.control_mode):
            if self.parts.traffic.stands_by(s, k):
                self._stand_by(run, t)
                return False
            s.policy.end(team, k)
            run.phase = Phase.DONE
            return False
        run.action = int(s.policy.act(team, k))
        team.iface.begin_step(k)
        run.count_action(ACTION_NAMES[run.action])
        return True

    @staticmethod
    def _ask_for_help(s, run: RobotRun, k: int, t: float) -> None:
        """Human Control: a new help request (its reason from the task's state)."""
        run.help_serial += 1
        run.help_reason = int(HelpReason.STUCK if s.team.states[k].disabled
                              else HelpReason.NO_FRONTIER)
        run.phase, run.started = Phase.HAND_OVER, t
        run.handover_scans = []
        run.clear_votes()

    def _stand_by(self, run: RobotRun, t: float) -> None:
        run.phase, run.started = Phase.STANDBY, t
        run.until = t + self.parts.config.standby_poll_s

    @staticmethod
    def _new_tag(iface, k: int, run: RobotRun) -> bool:
        mine = [tag for tag in iface.tags if tag[0] == k]
        if len(mine) > run.tag_serial:
            run.tag_serial = len(mine)
            run.tag_cell = (mine[-1][1], mine[-1][2])
            return True
        return False


__all__ = ["ExecutiveParts", "PhaseMachine"]
