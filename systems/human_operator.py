"""HumanOperator: the scripted operator of Human Control behind the operator ports, so
semi-autonomous 3D missions run unattended.

It is the cell-level task's :class:`maxq.domains.usar.operator.ScriptedOperator` (the same
planning code, not a copy) facing the diagram: on a help request of an executive
(``<robot>.help_request`` [serial, reason], :mod:`systems.command_arbiter`) it waits
``delay_s`` (the operator reading the request), takes the robot (``operator_status`` =
[serial, 1]), plans on the ground-truth world and the team map (``team_map``, the FrontierMap's)
the shortest drive to a cell from which something the team map does not know can be seen, and
drives at most ``max_steps`` cells of it through the robot's move controller
(``operator_command``, routed by the robot's :class:`~systems.command_arbiter.CommandArbiter`):
per cell a rotation if needed, FORWARD, and a SCAN, as the robot's own moves are followed by
scans. Then it hands the robot back (``operator_status`` = [serial, 0]). With nothing left to
see (an unnecessary request) it hands back right after the delay. A FORWARD that ends in the
same cell (a bump) ends the drive. A robot that asked because it is stuck (reason
:attr:`~systems.command_arbiter.HelpReason.STUCK`) is first driven free, the way a
teleoperator rocks a robot off what it is caught on: backed out into the cell behind it, else
driven on into the cell ahead, else turned and driven into the cell to its left or right (the
neighbours the ground truth says are open, then those that are climbable, with no wall between
and no teammate in it; straight drives first, as a P3AT caught on rubble seldom turns: World
3's robot on the rubble at (7, 1) stalled its turns and its backward drive, and came off the way
it had come). Each way is tried until one ends with the robot in another cell; the drive
towards unseen cells is then planned from where it got to.

Ports (``<name>`` per robot, in the order given):

* in ``team_map`` (abstract :class:`~maxq.domains.usar.team_map.TeamMap`, robots in this
  order); ``<name>.help_request`` [serial, reason]; ``<name>.status`` [state, seq, elapsed (s)]
  of the move controller (the seq as the arbiter encoded it); ``<name>.ground_truth_pose``
  [x, y, z (m), roll, pitch, yaw (rad)] (the operator sees the robot's camera, so it knows
  where the robot is).
* out ``<name>.operator_command`` [code, seq]; ``<name>.operator_status``
  [served_serial, active].
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem

from maxq.domains.usar.interface import rotate_to
from maxq.domains.usar.operator import ScriptedOperator
from models.p3at import POSE_SIZE
from systems.command_arbiter import (
    OPERATOR,
    HelpReason,
    OPERATOR_STATUS_SIZE,
    REQUEST_SIZE,
    encode_seq,
)
from systems.primitives import COMMAND_SIZE, STATUS_SIZE, Primitive, Status, primitive_by_name
from systems.replay_interface import snap_pose
from worlds.reachability import PASSABLE
from worlds.spec import Terrain


@dataclasses.dataclass
class HumanOperatorConfig:
    """The scripted operator's answer delay, drive length and update period."""

    # Seconds between a request and the operator taking the robot.
    delay_s: float = 30.0
    # Cells driven per request.
    max_steps: int = 6
    # Update period (in seconds).
    period: float = 0.1
    # A primitive not finished after this long (in s) ends the drive.
    primitive_timeout: float = 90.0

    def validate(self) -> None:
        if self.delay_s < 0 or not self.period > 0 or int(self.max_steps) != self.max_steps \
                or self.max_steps < 0:
            raise ValueError("HumanOperatorConfig: delay_s >= 0, period > 0 and an integer "
                             f"max_steps >= 0 expected, got {self}")


@dataclasses.dataclass
class OperatorRun:
    """Per-robot state of the operator."""

    served: int = 0  # the request serial last taken
    active: bool = False  # holding the robot
    answering_until: float = -1.0  # the delay of a pending request ends then (s); -1 none
    plan: list = dataclasses.field(default_factory=list)  # primitives still to send
    code: int = int(Primitive.NONE)
    seq: int = 0
    busy: bool = False
    started: float = 0.0
    start_cell: tuple = ()
    cells_driven: int = 0
    replan: bool = False  # a freeing drive runs: plan the drive to unseen cells after it
    free_ways: list = dataclasses.field(default_factory=list)  # freeing drives not tried yet
    stuck_cell: tuple = ()  # the cell a stuck robot is driven out of


class _TeamView:
    """What ScriptedOperator reads of a team: the spec, robot poses, the team map."""

    def __init__(self, spec, poses, team_map):
        self.spec = spec
        self.num_robots = len(poses)
        self.map = team_map
        self.iface = self
        self._poses = poses

    def pose(self, robot: int):
        return self._poses[robot]


class HumanOperator(LeafSystem):
    """The scripted Human Control operator (see the module docstring).

    Args:
        spec: the world (ground truth: the operator sees the scene through the camera).
        robots: the robots' names (port prefixes), in the FrontierMap's order.
        config: :class:`HumanOperatorConfig`.
    """

    def __init__(self, spec, robots, config: HumanOperatorConfig | None = None):
        super().__init__()
        self._config = cfg = dataclasses.replace(config) if config else HumanOperatorConfig()
        cfg.validate()
        self._spec = spec
        self._grid = spec.grid
        self._robots = [str(r) for r in robots]
        self._rule = ScriptedOperator(delay_s=cfg.delay_s, max_steps=cfg.max_steps)
        self._state_index = self.DeclareAbstractState(
            Value[object]([OperatorRun() for _ in self._robots]))
        self._map_input = self.DeclareAbstractInputPort("team_map", Value[object]())
        self._inputs = []
        for name in self._robots:
            self._inputs.append(dict(
                request=self.DeclareVectorInputPort(f"{name}.help_request", REQUEST_SIZE),
                status=self.DeclareVectorInputPort(f"{name}.status", STATUS_SIZE),
                pose=self.DeclareVectorInputPort(f"{name}.ground_truth_pose", POSE_SIZE)))
        ticket = {self.abstract_state_ticket(self._state_index)}
        for k, name in enumerate(self._robots):
            self.DeclareVectorOutputPort(
                f"{name}.operator_command", BasicVector(COMMAND_SIZE),
                lambda context, out, k=k: out.SetFromVector(self._command(context, k)),
                prerequisites_of_calc=ticket)
            self.DeclareVectorOutputPort(
                f"{name}.operator_status", BasicVector(OPERATOR_STATUS_SIZE),
                lambda context, out, k=k: out.SetFromVector(self._status(context, k)),
                prerequisites_of_calc=ticket)
        self.DeclarePeriodicUnrestrictedUpdateEvent(cfg.period, 0.0, self._update)

    @property
    def config(self) -> HumanOperatorConfig:
        return dataclasses.replace(self._config)

    def get_runs(self, context) -> list[OperatorRun]:
        return context.get_abstract_state(self._state_index).get_value()

    def _command(self, context, k):
        run = self.get_runs(context)[k]
        return np.array([float(run.code), float(run.seq)])

    def _status(self, context, k):
        run = self.get_runs(context)[k]
        return np.array([float(run.served), float(run.active)])

    def _cell(self, context, k):
        pose = self._inputs[k]["pose"].Eval(context)
        return snap_pose(pose[0], pose[1], pose[5], grid=self._grid)

    def _update(self, context, state):
        runs = state.get_mutable_abstract_state(self._state_index).get_value()
        t = float(context.get_time())
        for k, run in enumerate(runs):
            serial = int(round(self._inputs[k]["request"].Eval(context)[0]))
            if not run.active:
                if serial > run.served and run.answering_until < 0:
                    run.answering_until = t + self._config.delay_s
                if run.answering_until >= 0 and t + 1e-9 >= run.answering_until:
                    run.answering_until = -1.0
                    run.served, run.active = serial, True
                    reason = int(round(self._inputs[k]["request"].Eval(context)[1]))
                    run.replan = reason == HelpReason.STUCK
                    if run.replan:
                        run.free_ways = self._free_plans(context, k)
                        run.stuck_cell = self._cell(context, k)[:2]
                        run.plan = run.free_ways.pop(0) if run.free_ways else []
                    else:
                        run.free_ways, run.plan = [], self._plan(context, k)
                    run.busy, run.cells_driven = False, 0
                continue
            if run.busy and not self._finished(context, k, run, t):
                continue
            run.busy = False
            if not run.plan and run.replan:
                run.replan = False
                run.plan = self._plan(context, k)
            if not run.plan:
                run.active = False  # hand the robot back
                continue
            run.code = int(run.plan.pop(0))
            run.seq += 1
            run.busy, run.started = True, t
            run.start_cell = self._cell(context, k)[:2]

    def _finished(self, context, k, run: OperatorRun, t: float) -> bool:
        state, seq, _ = self._inputs[k]["status"].Eval(context)
        done = int(seq) == encode_seq(run.seq, OPERATOR) and int(state) in (Status.DONE,
                                                                            Status.STUCK)
        if not done and t - run.started < self._config.primitive_timeout:
            return False
        if run.replan:
            # A freeing drive (replan holds until the drive to unseen cells is planned): when
            # its move left the robot in the cell it was stuck in, the next way is tried; once
            # one got it out, the others are dropped.
            if run.code in (Primitive.FORWARD, Primitive.BACKWARD):
                if self._cell(context, k)[:2] != run.stuck_cell:
                    run.free_ways = []
                elif run.free_ways:
                    run.plan = run.free_ways.pop(0)
            elif int(state) == Status.STUCK and run.free_ways:
                run.plan = run.free_ways.pop(0)  # the turn of this way stalled: the next one
            return True
        if run.code == Primitive.FORWARD:
            if self._cell(context, k)[:2] == run.start_cell or not done:
                run.plan, run.replan = [], False  # a bump (or a timeout): the drive ends here
            else:
                run.cells_driven += 1
        return True

    def _free_plans(self, context, k) -> list[list[Primitive]]:
        """The drives that may free a stuck robot, in the order they are tried: into the
        neighbour behind (BACKWARD), ahead (FORWARD), left, right (a turn and FORWARD), first
        those the ground truth says are open, then the climbable ones, each with no wall
        between and no teammate in it. Empty if there is none."""
        spec = self._spec
        r, c, heading = self._cell(context, k)
        others = {self._cell(context, j)[:2] for j in range(len(self._robots)) if j != k}
        order = [(heading + q) % 4 for q in (2, 0, 1, 3)]
        ways = []
        for drivable in ({Terrain.OPEN}, PASSABLE - {Terrain.OPEN}):
            for h in order:
                q = spec.neighbour(r, c, h)
                if not spec.in_bounds(*q) or spec.wall_between(r, c, h) or q in others or \
                        spec.terrain(*q) not in drivable:
                    continue
                if h == (heading + 2) % 4:
                    ways.append([Primitive.BACKWARD])
                else:
                    turn = [] if h == heading else [primitive_by_name(rotate_to(h).name)]
                    ways.append(turn + [Primitive.FORWARD])
        return ways

    def _plan(self, context, k) -> list[Primitive]:
        """Rotations, FORWARDs and SCANs of the drive towards unseen cells (may be empty)."""
        team_map = self._map_input.Eval(context)
        poses = [self._cell(context, j) for j in range(len(self._robots))]
        team = _TeamView(self._spec, poses, team_map)
        goal = self._rule.unknown_observable(team, k)
        if not goal:
            return []
        heading = poses[k][2]
        plan = []
        for h in self._rule._path_to_view(team, k, goal)[: self._config.max_steps]:
            if h != heading:
                plan.append(primitive_by_name(rotate_to(h).name))
                heading = h
            plan += [Primitive.FORWARD, Primitive.SCAN]
        return plan


__all__ = ["HumanOperator", "HumanOperatorConfig", "OperatorRun"]
