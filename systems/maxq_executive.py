"""MaxqExecutive: the trained USAR task hierarchy driving the 3D robots, learning online.

One system for the team (one set of ports per robot), because the team learns into one set of
MAXQ value tables (the thesis: robots learn from the other members' experience) and those
tables, like every other piece of the executive's state, must live in the Context: a system per
robot could share them only through a Python object outside the Context.

What it runs is the cell-level task itself, not a re-implementation: a
:class:`maxq.domains.usar.task.UsarTeam` (team map, features, Table 2 / Table 6 rewards), one
:class:`maxq.domains.usar.executor.StackExecutor` per robot over a shared
:class:`maxq.maxq_q.MaxqLearner` (the MAXQ-Q updates), and the team's sensing and acting through a
:class:`systems.replay_interface.ReplayRescue` (see there how a synchronous ``step`` runs over
primitives that take seconds of simulated time).

Every ``period`` seconds (an unrestricted update), per robot:

1. if the primitive it commanded has finished (the move controller's status carries its seq
   and DONE or STUCK; for a SCAN also the categorizer's observation of that scan has arrived),
   its outcome is recorded (:meth:`MaxqExecutive.outcome_of`) and the robot's step runs again;
2. when the step commits, its reward goes to the robot's StackExecutor (the MAXQ-Q updates of
   every subtask that ended), which then chooses the next action from the map; actions that need
   no primitive (tag, dismiss, ...) commit at once, so several may run in one update;
3. the first primitive whose outcome is unknown is commanded on ``<robot>.command``.

Outcomes from the robot's own sensors (never ground truth): a FORWARD/BACKWARD that ends with
the INS in a new cell is MOVED, or CLIMBED if the chassis tilted more than ``climb_tilt`` on the
way; one that ends in the same cell (the controller's stall protection gave up, or the robot
bumped back) is BLOCKED (a collision); a robot whose INS height fell by more than ``fall_drop``
or that tilted past ``flip_tilt`` has FELL. Rotations are ROTATED and a SCAN is SCANNED with the
categorizer's neighbour classes and the victim detections reported during the sweep.
A move blocked with a teammate (by the teammates' INS poses, which the team shares) near its
target cell or touching the robot was blocked by the teammate: the robot yields (stands still
``teammate_wait_s``) and tries again, ``teammate_retries`` times, before the task hears of a
collision, and then the task hears that a robot blocked it (the map learns no obstacle; the
same way blocked by a robot again within ``robot_block_memory`` is an ordinary block); one
blocked short of a cell the map holds traversable is re-commanded ``move_retries`` times, and
then (``back_off``) backs off into the cell on its other side and is told from there, again
with no obstacle mapped (a robot pushed off its cell's centre line presses a corner against a
door post whatever it retries; once per way within ``robot_block_memory``). A move commanded
while the INS yaw has left the task's heading by more than 45 deg (the move controller drives
along the grid heading nearest the yaw) is preceded by a rotation back to the task's heading;
a robot that cannot turn back is told its move was blocked, again with no obstacle mapped. A
robot whose map has nothing reachable left while a teammate still explores stands by (teammates
are passing obstacles, and the map they grow may open frontier again) and looks again every
``standby_poll_s``; its mission is over when no teammate explores any more. A robot does not
start a rotation or a SCAN while a teammate within ``rotation_clearance`` is turning or scanning
(two P3ATs turning side by side in 0.6 m cells push each other out of their cells), or has been
waiting for clearance longer (first come, first served). Likewise a robot does not start a
FORWARD/BACKWARD into the cell a teammate's move under way (or waiting longer) goes to: the
task decides from the cells teammates stand in, and two robots commanded into one free cell
within a second of each other (World 3 and 4's start office, whose north door two of the three
robots make for) wedged there for 40-90 s, one of them for the rest of the mission. When the
wait ends with a teammate in that cell the task is told the move was blocked by a robot,
without driving into it.
A new FORWARD/BACKWARD or SCAN of the task's by a robot that rubble, a door post or a teammate
has pushed off its cell's centre (``centre_offset``: across the move's line, or for a sweep
in any direction) is preceded by the move controller's CENTRE, which drives it back to the
centre: off its centre line a P3AT catches the post of the door ahead, and a sweep from off the
centre leaves cells beside it unseen.
A robot that cannot turn where it stands (a rotation finished STUCK twice in a row: a P3AT
skid-steering on a ramp or on rubble) drives out of its cell, backward and then forward (along
the grid heading it faces now) into a cell the map holds traversable (``recovery_moves``, a
navigation stack's recovery behaviour), and the task hears of the rotation from there, as failed
(``PrimitiveRecord.turn_failed``: the team's plans then avoid turning in that cell,
``TaskConfig.hard_turn_cost``). Semi-autonomously, a robot whose primitives finished
STUCK ``stuck_help_reports`` times in a row (the move controller's stuck detection; the
MissionMonitor's stuck run begins at two; a STUCK with a teammate in the way or within
``rotation_clearance`` of a turn does not count: the yield and clearance rules wait for it)
tells the task it is stuck: the hierarchy's Human Control asks for the operator (reason STUCK),
who frees it; autonomously it goes on trying by itself.

Ports (``<name>`` = robot1, robot2, ...):

* in ``<name>.status`` [state, seq, elapsed (s)] of the move controller
  (:mod:`systems.primitives`); ``<name>.ins_pose`` [x, y, z (m), roll, pitch, yaw (rad)];
  ``<name>.terrain_observations`` (:data:`systems.terrain_categorizer.OBS_SIZE`);
  ``<name>.victim_detections`` (:func:`systems.victim_sensor.decode_detections`);
  ``<name>.operator_status`` [served_serial, active] (optional; semi-autonomous only).
* out ``<name>.command`` [code, seq] for the move controller; ``<name>.victim_tags``
  [serial, row, col] for the FrontierMap; ``<name>.help_request`` [serial, reason] for an
  operator; ``summary``: per robot [done, decisions, primitives, return] (:data:`SUMMARY_FIELDS`);
  ``mission_done`` [1 when every robot's mission is over, else 0].
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem

from maxq.domains.usar.interface import Detection, Observation, Outcome, neighbour
from maxq.domains.usar.interface import Primitive as TaskPrimitive
from maxq.domains.usar.operator import ScriptedOperator
from maxq.domains.usar.team_map import TRAVERSABLE
from maxq.domains.usar.task import (
    ACTION_NAMES,
    CONTROL_MODES,
    TaskConfig,
    UsarTeam,
    mission_over,
)
from systems.command_arbiter import HelpReason
from systems.primitives import COMMAND_SIZE, STATUS_SIZE, Primitive, Status, primitive_by_name
from systems.replay_interface import (
    HAND_OVER,
    WAIT,
    NeedHandOver,
    NeedPrimitive,
    NeedWait,
    PrimitiveRecord,
    RemoteOperator,
    ReplayRescue,
    snap_pose,
)
from systems.observations import OBS_SIZE, decode_observations
from systems.victim_sensor import decode_detections
from worlds.grid import cell_of

POSE_SIZE = 6
SUMMARY_FIELDS = ("done", "decisions", "primitives", "return")
# Primitives that turn the robot in place (a SCAN sweeps +-10 deg; a CENTRE turns to face its
# cell's centre and back): the clearance rule.
_TURNING = (Primitive.ROTATE_FRONT, Primitive.ROTATE_LEFT, Primitive.ROTATE_BACK,
            Primitive.ROTATE_RIGHT, Primitive.SCAN, Primitive.CENTRE)
# Primitives that drive into a neighbour cell: the cell reservation rule.
_MOVES = (Primitive.FORWARD, Primitive.BACKWARD)
_ROTATIONS = _TURNING[:4]
_INIT = -1  # the pseudo action of a robot's first scan


@dataclasses.dataclass
class MaxqExecutiveConfig:
    """Timing, outcome thresholds and learning switches of the executive."""

    # Update period (in seconds): how often finished primitives are noticed.
    period: float = 0.1
    # "autonomous" or "semi-autonomous" (Human Control through the operator ports).
    control_mode: str = "autonomous"
    # Apply the MAXQ-Q updates online (False: the loaded tables stay as they are).
    learn: bool = True
    # Choose children by the learner's exploration policy instead of greedily.
    explore: bool = False
    # A move tilting the chassis by more than this (in radians) climbed something.
    climb_tilt: float = 0.12
    # The robot fell when its INS height dropped by more than this (in metres) ...
    fall_drop: float = 0.12
    # ... or it tilted by more than this (in radians).
    flip_tilt: float = 1.0
    # A detection at least this certain (mean over the sweep's reports) is "high certainty"
    # (Table 6). The victim sensor draws a decoy's false alarms' certainty from (0.2, 0.6)
    # (VictimSensorConfig.false_alarm_certainty) and a victim's from its hits and range (0.85
    # and more within two cells): at 0.6 no false alarm is of high certainty. (At 0.5 one false
    # alarm of a decoy next to the robot read "high" and was tagged, World 4 at 701 s.)
    high_certainty: float = 0.6
    # A cell counts as reported by a sweep when the victim sensor reported it in at least this
    # fraction of its updates during the sweep.
    repeat_fraction: float = 0.5
    # A primitive not finished after this long (in simulated seconds) is abandoned.
    primitive_timeout: float = 90.0
    # A SCAN's categorizer observation may arrive this long (in s) after the sweep ended.
    observation_timeout: float = 2.0
    # Categorizer points needed beyond a blocked edge to read the cell behind it (as the
    # FrontierMap's min_points_beyond_edge).
    min_points_beyond_edge: int = 12
    # A FORWARD/BACKWARD blocked short of a cell the map holds traversable is re-commanded
    # this many times before the task is told BLOCKED.
    move_retries: int = 1
    # A FORWARD/BACKWARD blocked with a teammate (by its INS position) within this distance (in
    # m) of the target cell's centre was blocked by the teammate, not the terrain: the robot
    # yields (waits ``teammate_wait_s``) and tries again, up to ``teammate_retries`` times,
    # before the task hears of the collision. (A bump the task hears of marks the edge as
    # impassable for good unless the teammate's cell is the target.)
    teammate_yield_distance: float = 0.75
    # ... or a teammate within this distance (in m) of the robot itself (touching it: 0.49 m
    # wide bodies), which pins or shoves it whatever the target.
    teammate_contact_distance: float = 0.65
    teammate_wait_s: float = 2.0
    teammate_retries: int = 3
    # A move into the same cell blocked by a teammate again within this long (in s) is told to
    # the task as an ordinary block (the map marks the edge, the planner goes around): two
    # robots that want each other's way would otherwise retry it for ever.
    robot_block_memory: float = 60.0
    # A robot does not start a rotation or a SCAN while a teammate closer than this (in m, INS
    # positions) is turning or scanning: a P3AT turning in place sweeps a circle of 0.36 m
    # radius, so two turning side by side in 0.6 m cells push each other out of their cells
    # (and a sweep's corners swing 5 cm, enough to jam it against a teammate next to it). It
    # waits at most rotation_wait_max (s).
    rotation_clearance: float = 0.8
    rotation_wait_max: float = 20.0
    # A robot with nothing reachable left while a teammate still explores stands by and looks
    # at the map again every this many seconds (see MaxqExecutive._stands_by).
    standby_poll_s: float = 5.0
    # A robot whose INS position is this far (in m) inside a cell other than the task's is in
    # that cell (see MaxqExecutive._task_pose).
    relocalize_depth: float = 0.12
    # Semi-autonomously, a robot whose primitives finished STUCK (the move controller's stall
    # protection) this many times in a row cannot go on by itself: the task hears that it is
    # stuck (disabled), so Human Control is asked for (reason STUCK) and the operator frees it.
    # Autonomously it keeps trying (the MissionMonitor judges whether it recovers). 0: never.
    stuck_help_reports: int = 3
    # A rotation that finished STUCK twice in a row (the robot cannot turn where it stands: a
    # P3AT skid-steering on a ramp or on rubble) is followed by a recovery drive, as a
    # navigation stack's recovery behaviours do: BACKWARD into the cell behind and FORWARD into
    # the cell ahead in turn (rocking), each if the map holds it traversable with no teammate
    # in it; the task hears of the rotation from where that left the robot. At most this many
    # in a row (until a primitive finishes DONE). With 1, World 3's robot 3 of three (seed 3)
    # sat on the rubble at (6, 7) from 107 s to the end: its one backward drive stalled, and
    # 57 turns after it did nothing.
    recovery_moves: int = 2
    # A move still blocked after its ``move_retries`` into a cell the map holds traversable
    # (a P3AT pushed off its cell's centre line or yawed by a teammate or rubble presses a
    # corner against a door post, and the same command fails the same way) first backs off
    # into the cell on the other side, if the map holds it traversable and free, and the task
    # hears of the block from there without an obstacle mapped (the move controller steers
    # from that cell's centre line next time). Once per target cell within
    # ``robot_block_memory``.
    back_off: bool = True
    # A FORWARD/BACKWARD of the task's whose robot stands farther than this (in m, by its INS)
    # from the line through its cell's centre along the move, or a SCAN farther than this from
    # the centre, first re-centres it (the move controller's CENTRE): a P3AT (0.49 m wide)
    # driving into a 0.6 m door off its centre line catches a post and stops half in the door,
    # and a sweep from there leaves cells beside it unseen. (World 4's robot 1 of three, seed
    # 0, began a move west 0.23 m south of its row's centre line; the sweep from where the post
    # stopped it left two cells of its sub-scene unseen, and it gave the sub-scene up.) None:
    # never.
    centre_offset: float | None = 0.12
    # A move commanded while the INS yaw is farther than 45 deg from the task's heading (the
    # controller would drive along another grid heading) turns back to it first; a re-command
    # of a blocked move (``move_retries``) already when it is farther than this (in rad: a
    # robot slewed 20-40 deg in a door by rubble or a post catches the post again).
    retry_align_yaw: float = math.radians(15.0)
    # Decisions without a primitive one robot may take in one update before it must wait.
    max_instant_decisions: int = 50

    def validate(self) -> None:
        if self.control_mode not in CONTROL_MODES:
            raise ValueError(f"MaxqExecutiveConfig.control_mode must be one of {CONTROL_MODES}, "
                             f"got {self.control_mode!r}")
        for name in ("period", "climb_tilt", "fall_drop", "flip_tilt", "primitive_timeout",
                     "observation_timeout", "teammate_yield_distance", "teammate_wait_s",
                     "teammate_contact_distance", "robot_block_memory",
                     "relocalize_depth", "standby_poll_s", "rotation_clearance",
                     "rotation_wait_max", "retry_align_yaw"):
            if not getattr(self, name) > 0:
                raise ValueError(f"MaxqExecutiveConfig.{name} must be > 0, "
                                 f"got {getattr(self, name)!r}")
        for name in ("move_retries", "teammate_retries", "stuck_help_reports",
                     "recovery_moves"):
            value = getattr(self, name)
            if int(value) != value or value < 0:
                raise ValueError(f"MaxqExecutiveConfig.{name} must be an integer >= 0, "
                                 f"got {value!r}")
        if self.centre_offset is not None and not self.centre_offset > 0:
            raise ValueError(f"MaxqExecutiveConfig.centre_offset must be > 0 or None, "
                             f"got {self.centre_offset!r}")
        if not 0 <= self.repeat_fraction <= 1:
            raise ValueError(f"MaxqExecutiveConfig.repeat_fraction must be in [0, 1], "
                             f"got {self.repeat_fraction!r}")
        if not 0 <= self.high_certainty <= 1:
            raise ValueError(f"MaxqExecutiveConfig.high_certainty must be in [0, 1], "
                             f"got {self.high_certainty!r}")


@dataclasses.dataclass
class RobotRun:
    """Per-robot bookkeeping of the executive (part of :class:`ExecutiveState`)."""

    action: int | None = None  # the action whose step is running (None: decide next)
    waiting: str = ""  # "", "primitive", "clearance", "wait", "yield", "standby", "hand_over"
    primitive: Primitive = Primitive.NONE  # last primitive commanded
    task_primitive: int = -1  # the same as the task's Primitive
    seq: int = 0  # its sequence number
    started: float = 0.0  # when the primitive / wait began (s)
    until: float = 0.0  # end of a wait (s)
    finished_at: float = -1.0  # when the controller reported the primitive finished (s)
    start_pose: tuple = ()  # INS pose when the primitive began
    max_tilt: float = 0.0  # largest |roll|, |pitch| seen during it (rad)
    obs_serial: int = 0  # the categorizer serial merged last
    detections: dict = dataclasses.field(default_factory=dict)  # cell -> (reports, sum certainty)
    detection_updates: int = 0  # victim-sensor updates seen during the current sweep
    detection_time: float = -1.0  # time of the last victim-sensor update used
    retries: int = 0  # re-commands of the current move after it was blocked
    stuck_reports: int = 0  # primitives in a row that finished STUCK
    recoveries: int = 0  # recovery drives since the robot last finished a primitive DONE
    recovering: bool = False  # the primitive running is a recovery drive after a rotation
    backing_off: bool = False  # the primitive running backs off from a blocked move
    aligning: bool = False  # the rotation running turns to the task's heading before a move
    centring: bool = False  # the CENTRE running re-centres the robot before a task primitive
    align_for: int = -1  # that move (the task's Primitive)
    yields: int = 0  # re-commands of the current move after a teammate blocked it
    clearance_retry: bool = False  # the rotation waiting for clearance is a re-command
    clearance_centre: bool = True  # ... and may be preceded by a CENTRE (not after one)
    robot_blocks: dict = dataclasses.field(default_factory=dict)  # cell -> last robot block (s)
    tag_serial: int = 0
    tag_cell: tuple = (0, 0)
    help_serial: int = 0
    help_reason: int = 0
    handover_scans: list = dataclasses.field(default_factory=list)
    yield_now: bool = False  # a tag was made: let the FrontierMap see it before the next one
    done: bool = False
    decisions: int = 0
    primitives: int = 0
    total_reward: float = 0.0
    # Per primitive name (and "wait", "hand_over"): [count, simulated seconds].
    time_by_primitive: dict = dataclasses.field(default_factory=dict)
    # Per action name: times chosen.
    actions: dict = dataclasses.field(default_factory=dict)
    # Per "<primitive>:<outcome>": how often.
    outcomes: dict = dataclasses.field(default_factory=dict)

    def tally(self, outcome: str) -> None:
        """Counts ``outcome`` of the current primitive (``outcomes["<primitive>:<outcome>"]``)."""
        key = f"{self.primitive.name}:{outcome}"
        self.outcomes[key] = self.outcomes.get(key, 0) + 1

    def spent(self, what: str, seconds: float) -> None:
        entry = self.time_by_primitive.setdefault(what, [0, 0.0])
        entry[0] += 1
        entry[1] += float(seconds)

    def __deepcopy__(self, memo):
        # Drake clones the executive's state, runs included, at every update: copy the lists
        # and dicts, share their immutable items (numbers, strings, tuples, frozen records).
        new = RobotRun.__new__(RobotRun)
        memo[id(self)] = new
        new.__dict__.update({k: v if type(v) in _VALUE_TYPES else _copy_value(v, memo)
                             for k, v in self.__dict__.items()})
        return new


# Immutable: shared by a copied RobotRun.
_VALUE_TYPES = frozenset({int, float, bool, str, type(None), np.float64, Primitive,
                          PrimitiveRecord})


def _copy_value(value, memo):
    """copy.deepcopy(value) for RobotRun's fields, fast for containers of immutable items."""
    kind = type(value)
    if kind in _VALUE_TYPES:
        return value
    if kind is tuple and all(type(v) in _VALUE_TYPES for v in value):
        return value
    if kind is list:
        return [v if type(v) in _VALUE_TYPES else _copy_value(v, memo) for v in value]
    if kind is dict:
        return {k: v if type(v) in _VALUE_TYPES else _copy_value(v, memo)
                for k, v in value.items()}
    return copy.deepcopy(value, memo)


class ExecutiveState:
    """The executive's abstract state: the task, the learner, the stacks (the "decision" part)
    and the per-robot bookkeeping (``runs``).

    Drake clones a system's abstract state at each of its updates (twice), and the decision part
    (the value tables above all) is large while it changes only when a primitive finishes, every
    few seconds. So a copy shares the decision part copy-on-write: :meth:`own` gives this copy
    its own deep copy before anything in it is changed (the update calls it first), and the
    shared original is never written. ``runs`` (small, changed every update) is always copied.
    """

    def __init__(self, team: UsarTeam, learner, executors: list,
                 operator: RemoteOperator | None, runs: list[RobotRun]):
        self._decision = (team, learner, executors, operator)
        self._shared = False
        self.runs = runs

    @property
    def team(self) -> UsarTeam:
        return self._decision[0]

    @property
    def learner(self):
        return self._decision[1]

    @property
    def executors(self) -> list:
        return self._decision[2]

    @property
    def operator(self) -> RemoteOperator | None:
        return self._decision[3]

    def own(self) -> None:
        """Makes the decision part this copy's own (before changing it)."""
        if self._shared:
            self._decision = copy.deepcopy(self._decision)
            self._shared = False

    def __deepcopy__(self, memo):
        new = ExecutiveState.__new__(ExecutiveState)
        new._decision = self._decision
        new._shared = self._shared = True
        new.runs = copy.deepcopy(self.runs, memo)
        return new


class MaxqExecutive(LeafSystem):
    """The USAR MAXQ hierarchy commanding a team of 3D robots (see the module docstring).

    Args:
        spec: the world (its ground truth enters only the rewards and the necessity check of
            Human Control requests, as in the cell-level task).
        robots: the robots' names (port prefixes), in the order of the spec's robot numbers.
        learner: a :class:`maxq.maxq_q.MaxqLearner` (e.g. from
            :func:`maxq.domains.usar.experiments.load_policy`); it is copied into the Context.
        cell_size / num_rows: the grid (spec.cell_size, spec.height).
        config: :class:`MaxqExecutiveConfig`.
        task_config: the task's settings (its control_mode is set from ``config``).
        seed: seeds the executors' exploration streams.
        status_seq: maps a command seq to the seq the controller's status reports for it
            (identity; a :class:`~systems.command_arbiter.CommandArbiter` between the two
            re-encodes it).
    """

    def __init__(self, spec, robots, learner, *, cell_size: float, num_rows: int,
                 config: MaxqExecutiveConfig | None = None,
                 task_config: TaskConfig | None = None, seed: int = 0, status_seq=None):
        super().__init__()
        from maxq.domains.usar.executor import StackExecutor

        self._config = cfg = dataclasses.replace(config) if config else MaxqExecutiveConfig()
        cfg.validate()
        self._robots = [str(r) for r in robots]
        if not self._robots or len(set(self._robots)) != len(self._robots):
            raise ValueError(f"MaxqExecutive: robot names must be distinct and at least one, "
                             f"got {self._robots}")
        numbers = [int(name.removeprefix("robot")) for name in self._robots]
        missing = [n for n in numbers if n not in spec.starts]
        if missing:
            raise ValueError(f"MaxqExecutive: world {spec.name!r} has no start for robot(s) "
                             f"{missing}")
        self._spec = spec
        self._cell_size, self._num_rows = float(cell_size), int(num_rows)
        self._status_seq = status_seq or (lambda seq: seq)
        # A blocked 3D move marks the edge, not the cell (see TaskConfig.bump_marks).
        task_config = dataclasses.replace(task_config or TaskConfig(),
                                          control_mode=cfg.control_mode, bump_marks="edge")
        n = len(self._robots)
        starts = [self._start_pose(number) for number in numbers]
        iface = ReplayRescue(spec, starts)
        iface.bootstrapping = True  # the first scans run for real, as each robot's first step
        if numbers != list(range(1, n + 1)):
            raise ValueError(f"MaxqExecutive: the team's robots must be robot1..robot{n} "
                             f"(UsarTeam numbers them from the spec's starts 1..n), got "
                             f"{self._robots}")
        team = UsarTeam(spec, num_robots=n, config=task_config,
                        interface=iface)
        iface.bootstrapping = False
        for k in range(n):
            iface.begin_step(k)
        operator = None
        if cfg.control_mode == "semi-autonomous":
            operator = RemoteOperator(ScriptedOperator(delay_s=task_config.operator_delay_s,
                                                       max_steps=task_config.operator_steps))
            team.operator = operator
        learner = copy.deepcopy(learner)
        executors = [StackExecutor(learner, seed=seed * 1000 + k, learn=cfg.learn,
                                   explore=cfg.explore) for k in range(n)]
        runs = [RobotRun(action=_INIT) for _ in range(n)]
        initial = ExecutiveState(team=team, learner=learner, executors=executors,
                                 operator=operator, runs=runs)
        self._state_index = self.DeclareAbstractState(Value[object](initial))
        self._inputs = []
        for name in self._robots:
            self._inputs.append(dict(
                status=self.DeclareVectorInputPort(f"{name}.status", STATUS_SIZE),
                ins_pose=self.DeclareVectorInputPort(f"{name}.ins_pose", POSE_SIZE),
                observations=self.DeclareVectorInputPort(f"{name}.terrain_observations",
                                                         OBS_SIZE),
                detections=self.DeclareVectorInputPort(f"{name}.victim_detections",
                                                       self._detection_size()),
                operator_status=self.DeclareVectorInputPort(f"{name}.operator_status", 2)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(cfg.period, 0.0, self._update)
        ticket = {self.abstract_state_ticket(self._state_index)}
        for k, name in enumerate(self._robots):
            self.DeclareVectorOutputPort(
                f"{name}.command", BasicVector(COMMAND_SIZE),
                lambda context, out, k=k: out.SetFromVector(self._command(context, k)),
                prerequisites_of_calc=ticket)
            self.DeclareVectorOutputPort(
                f"{name}.victim_tags", BasicVector(3),
                lambda context, out, k=k: out.SetFromVector(self._tag(context, k)),
                prerequisites_of_calc=ticket)
            self.DeclareVectorOutputPort(
                f"{name}.help_request", BasicVector(2),
                lambda context, out, k=k: out.SetFromVector(self._help(context, k)),
                prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("summary", BasicVector(n * len(SUMMARY_FIELDS)),
                                     self._calc_summary, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("mission_done", BasicVector(1), self._calc_done,
                                     prerequisites_of_calc=ticket)

    # ---- construction helpers ------------------------------------------------------------------
    def _start_pose(self, number: int) -> tuple[int, int, int]:
        r, c = self._spec.starts[number]
        return int(r), int(c), 0

    @staticmethod
    def _detection_size() -> int:
        from systems.victim_sensor import VictimSensorConfig, detection_size

        return detection_size(VictimSensorConfig())

    # ---- accessors -----------------------------------------------------------------------------
    @property
    def config(self) -> MaxqExecutiveConfig:
        return dataclasses.replace(self._config)

    @property
    def robots(self) -> list[str]:
        return list(self._robots)

    def get_state(self, context) -> ExecutiveState:
        """The executive's state in ``context`` (read only)."""
        return context.get_abstract_state(self._state_index).get_value()

    def input(self, robot: str, signal: str):
        """The input port ``<robot>.<signal>``."""
        return self.GetInputPort(f"{robot}.{signal}")

    # ---- outputs -------------------------------------------------------------------------------
    def _command(self, context, k):
        run = self.get_state(context).runs[k]
        code = run.primitive if run.waiting == "primitive" else Primitive.NONE
        return np.array([float(code), float(run.seq)])

    def _tag(self, context, k):
        run = self.get_state(context).runs[k]
        return np.array([float(run.tag_serial), float(run.tag_cell[0]), float(run.tag_cell[1])])

    def _help(self, context, k):
        run = self.get_state(context).runs[k]
        return np.array([float(run.help_serial), float(run.help_reason)])

    def _calc_summary(self, context, output):
        out = []
        for run in self.get_state(context).runs:
            out += [float(run.done), float(run.decisions), float(run.primitives),
                    run.total_reward]
        output.SetFromVector(out)

    def _calc_done(self, context, output):
        output.SetFromVector([float(all(r.done for r in self.get_state(context).runs))])

    # ---- the update ----------------------------------------------------------------------------
    def _update(self, context, state):
        s: ExecutiveState = state.get_mutable_abstract_state(self._state_index).get_value()
        t = float(context.get_time())
        for k in range(len(self._robots)):
            run = s.runs[k]
            if run.done:
                continue
            if run.waiting == "primitive":
                rec = self._poll_primitive(context, s, k, t)
                if rec is None:
                    continue
                s.own()
                s.team.iface.record(k, rec)
                run.waiting = ""
            elif run.waiting == "standby":
                if not self._end_wait(s, run, t):
                    continue
                run.waiting = ""
            elif run.waiting == "clearance":
                if self._must_wait(context, s, k, t) and \
                        t - run.started < self._config.rotation_wait_max:
                    continue
                s.own()
                view = s.team.iface.view(k)
                target = self._move_target(view.pose, run.primitive)[1] \
                    if run.primitive in _MOVES else None
                if target is not None and self._teammate_within(
                        context, k, self._centre(target), self._config.teammate_yield_distance):
                    # The teammate got there first: blocked by a robot, not driven into it.
                    run.spent("clearance", t - run.started)
                    run.tally("BLOCKED")
                    s.team.iface.record(k, dataclasses.replace(
                        self._plain_record(context, s, k, TaskPrimitive(run.task_primitive), t),
                        outcome=Outcome.BLOCKED,
                        blocked_by_robot=self._first_block(run, target, t)))
                    run.primitives += 1
                    run.waiting = ""
                else:
                    self._command_primitive(context, s, run, k,
                                            TaskPrimitive(run.task_primitive), t,
                                            retry=run.clearance_retry,
                                            centre=run.clearance_centre)
                    continue
            elif run.waiting == "yield":
                if not self._end_wait(s, run, t):
                    continue
                self._command_primitive(context, s, run, k, TaskPrimitive(run.task_primitive), t,
                                        retry=True)
                continue
            elif run.waiting == "wait":
                if not self._end_wait(s, run, t):
                    continue
                s.team.iface.record(k, self._plain_record(context, s, k, WAIT, t))
                run.waiting = ""
            elif run.waiting == "hand_over":
                rec = self._poll_hand_over(context, s, k, t)
                if rec is None:
                    continue
                run.spent("hand_over", t - run.started)
                s.own()
                s.team.iface.record(k, rec)
                run.waiting = ""
            s.own()
            self._advance(context, s, k, t)

    @staticmethod
    def _end_wait(s: ExecutiveState, run: RobotRun, t: float) -> bool:
        """False while the robot's timed wait (standby, yield, wait) runs; at its end, books its
        time under its name and returns True."""
        if t + 1e-9 < run.until:
            return False
        s.own()
        run.spent(run.waiting, t - run.started)
        return True

    def _pose(self, context, k) -> np.ndarray:
        return np.asarray(self._inputs[k]["ins_pose"].Eval(context), dtype=float)

    def _snapped(self, pose) -> tuple[int, int, int]:
        return snap_pose(pose[0], pose[1], pose[5], cell_size=self._cell_size,
                         num_rows=self._num_rows)

    def _plain_record(self, context, s, k, what, t) -> PrimitiveRecord:
        view = s.team.iface.view(k)
        return PrimitiveRecord(primitive=what, outcome=None, pose=view.pose, clock=t,
                               stuck=view.stuck, fallen=view.fallen)

    def _collect_detections(self, context, run: RobotRun, k) -> None:
        t_det, dets = decode_detections(self._inputs[k]["detections"].Eval(context))
        if t_det <= run.detection_time or t_det < run.started:
            return
        run.detection_time = t_det
        run.detection_updates += 1
        strongest: dict = {}
        for d in dets:
            cell = cell_of(d["x"], d["y"], self._cell_size, self._num_rows)
            strongest[cell] = max(strongest.get(cell, 0.0), float(d["certainty"]))
        for cell, cert in strongest.items():
            count, total = run.detections.get(cell, (0, 0.0))
            run.detections[cell] = (count + 1, total + cert)

    def _new_observation(self, context, run: RobotRun, k, cell=None):
        """The categorizer's new observation (None if there is none since the last one). With
        ``cell``, one made from another cell (the categorizer's, from the INS) is dropped: its
        E/N/W/S neighbours are not ``cell``'s."""
        obs = np.asarray(self._inputs[k]["observations"].Eval(context), dtype=float)
        if int(obs[0]) <= run.obs_serial:
            return None
        run.obs_serial = int(obs[0])
        if cell is not None and (int(obs[1]), int(obs[2])) != tuple(cell):
            return None
        return self.observation_of(obs)

    def observation_of(self, obs_vector) -> Observation:
        """The task's :class:`Observation` of a categorizer ``observations`` vector: a blocked
        edge is a wall (the cell behind stays unknown unless enough points were seen over it,
        as the FrontierMap reads it); otherwise the neighbour's class (-1 unknown), and a wall
        on the neighbour's far edge where the categorizer saw one across it."""
        _, _, cells = decode_observations(obs_vector)
        classes, walls, far = [], [], []
        for cell in cells:
            blocked = bool(cell["blocked"])
            beyond = cell["n_points"] >= self._config.min_points_beyond_edge
            walls.append(blocked and not beyond)
            far.append(cell["far_wall"] and not blocked)
            classes.append(int(cell["terrain"]) if (not blocked or beyond) else -1)
        return Observation(classes=tuple(classes), walls=tuple(walls), far_walls=tuple(far))

    def _detections(self, run: RobotRun) -> tuple[Detection, ...]:
        """The sweep's victim reports: a cell reported in at least ``repeat_fraction`` of the
        victim-sensor updates during the sweep (a victim in view is reported at every update, a
        decoy's false alarm at random ones), at high certainty if its mean certainty reaches
        ``high_certainty``."""
        cfg = self._config
        need = max(1.0, cfg.repeat_fraction * run.detection_updates)
        return tuple(Detection(row=r, col=c, high_certainty=total / count >= cfg.high_certainty)
                     for (r, c), (count, total) in sorted(run.detections.items())
                     if count >= need - 1e-9 and
                     0 <= r < self._spec.height and 0 <= c < self._spec.width)

    def outcome_of(self, primitive: Primitive, start_pose, end_pose, max_tilt: float,
                   moved: bool) -> Outcome:
        """The outcome of a finished primitive from the INS (see the module docstring);
        ``moved``: a FORWARD/BACKWARD ended in the next cell (:meth:`_task_pose`)."""
        cfg = self._config
        fell = (end_pose[2] < start_pose[2] - cfg.fall_drop or
                max(abs(end_pose[3]), abs(end_pose[4])) > cfg.flip_tilt)
        if primitive in (Primitive.FORWARD, Primitive.BACKWARD):
            if fell:
                return Outcome.FELL
            if not moved:
                return Outcome.BLOCKED
            return Outcome.CLIMBED if max_tilt > cfg.climb_tilt else Outcome.MOVED
        if fell:
            return Outcome.FELL
        return Outcome.SCANNED if primitive == Primitive.SCAN else Outcome.ROTATED

    def _poll_primitive(self, context, s, k, t) -> PrimitiveRecord | None:
        cfg, run = self._config, s.runs[k]
        pose = self._pose(context, k)
        run.max_tilt = max(run.max_tilt, abs(pose[3]), abs(pose[4]))
        if run.primitive == Primitive.SCAN:
            self._collect_detections(context, run, k)
        state, seq, _ = self._inputs[k]["status"].Eval(context)
        finished = int(seq) == self._status_seq(run.seq) and int(state) in (Status.DONE,
                                                                             Status.STUCK)
        timed_out = t - run.started > cfg.primitive_timeout
        if not (finished or timed_out):
            return None
        view = s.team.iface.view(k)
        if run.centring:
            # Re-centred (or as near as it got): the task's primitive follows. (A CENTRE that
            # ended STUCK is not counted as stuck: the primitive itself will tell.)
            run.centring = False
            run.spent(run.primitive.name, t - run.started)
            run.tally("DONE" if finished and int(state) == Status.DONE else "STUCK")
            self._command_primitive(context, s, run, k, TaskPrimitive(run.task_primitive), t,
                                    centre=False)
            return None
        task_pose = self._task_pose(view.pose, pose, run.primitive)
        if finished and run.finished_at < 0:  # (a SCAN is polled until its observation came)
            if int(state) != Status.STUCK:
                run.stuck_reports = run.recoveries = 0
            elif not self._pinned_by_teammate(context, k, view.pose, run.primitive):
                # (A robot jammed against a teammate is not stuck: the yield and clearance
                # rules wait for the teammate to move.)
                run.stuck_reports += 1
        aligning, run.aligning = run.aligning, False
        unaligned = False
        if aligning:
            run.spent(run.primitive.name, t - run.started)
            if self._snapped(pose)[2] == view.pose[2]:
                self._command_primitive(context, s, run, k, TaskPrimitive(run.align_for), t,
                                        retry=True, align=False)
                return None
            # It could not turn to the task's heading: the move is told blocked from here.
            run.primitive = primitive_by_name(TaskPrimitive(run.align_for).name)
            run.task_primitive, unaligned = run.align_for, True
            run.started = t
        recovering, run.recovering = run.recovering, False
        backing, run.backing_off = run.backing_off, False
        if run.primitive in _ROTATIONS and finished and run.stuck_reports >= 2 and \
                run.recoveries < cfg.recovery_moves:
            # (From the heading the robot faces now: the move controller drives along the
            # grid heading nearest its yaw, and a stalled turn may have got past 45 deg.)
            move = self._recovery_move(s, k, (*view.pose[:2], self._snapped(pose)[2]),
                                       run.recoveries)
            if move is not None:
                run.recoveries += 1
                self._drive_instead(context, s, run, k, move, t, "RECOVERY")
                run.recovering = True
                return None
        observation = None
        if run.primitive == Primitive.SCAN:
            if run.finished_at < 0:
                run.finished_at = t
            serial = run.obs_serial
            observation = self._new_observation(context, run, k, cell=task_pose[:2])
            if run.obs_serial == serial and t - run.finished_at < cfg.observation_timeout:
                return None  # the categorizer is still on it
        run.finished_at = -1.0
        run.spent(run.primitive.name, t - run.started)
        moved = task_pose[:2] != view.pose[:2]
        outcome = self.outcome_of(run.primitive, run.start_pose, pose, run.max_tilt, moved)
        if recovering and outcome != Outcome.FELL:
            outcome = Outcome.ROTATED  # the task's rotation, told from where the drive ended
        # A move that could not turn back first, or was backed off from, is told as it is (no
        # yield, retry or back-off): blocked, with nothing for the map to learn if it did not
        # turn, or if the back-off got where it went.
        told = unaligned or backing
        transient = False
        if told and outcome != Outcome.FELL:
            transient = unaligned or outcome in (Outcome.MOVED, Outcome.CLIMBED)
            outcome = Outcome.BLOCKED
        by_robot = outcome == Outcome.BLOCKED and not told and \
            self._teammate_blocking(context, k, view.pose, run.primitive)
        if by_robot and run.yields < cfg.teammate_retries:
            run.yields += 1
            run.tally("YIELDED")
            run.waiting, run.started, run.until = "yield", t, t + cfg.teammate_wait_s
            return None
        if outcome == Outcome.BLOCKED and not told and run.retries < cfg.move_retries and \
                self._ahead_traversable(s, k, view.pose, run.primitive):
            # The scans say the cell is open or climbable: a P3AT (0.49 m wide) that scraped a
            # door post or a rubble chunk in a 0.6 m cell tries once more before the task hears
            # of a collision (which maps the cell as an obstacle for good).
            run.retries += 1
            run.tally("RETRIED")
            self._command_primitive(context, s, run, k, TaskPrimitive(run.task_primitive), t,
                                    retry=True, align_within=cfg.retry_align_yaw)
            return None
        if outcome == Outcome.BLOCKED and not (told or by_robot) and cfg.back_off and \
                self._ahead_traversable(s, k, view.pose, run.primitive):
            way = self._back_off(s, k, view.pose, run.primitive)
            if way is not None and self._first_block(
                    run, self._move_target(view.pose, run.primitive)[1], t):
                self._drive_instead(context, s, run, k, way, t, "BACKED_OFF")
                run.backing_off = True
                return None
        if by_robot:
            by_robot = self._first_block(run, self._move_target(view.pose,
                                                                      run.primitive)[1], t)
        by_robot = by_robot or transient
        run.tally(outcome.name)
        fallen = view.fallen or outcome == Outcome.FELL
        stuck = view.stuck or (cfg.control_mode == "semi-autonomous" and
                               0 < cfg.stuck_help_reports <= run.stuck_reports)
        rec = PrimitiveRecord(
            primitive=TaskPrimitive(run.task_primitive), outcome=outcome, pose=task_pose,
            clock=t, observation=observation,
            detections=self._detections(run) if run.primitive == Primitive.SCAN else (),
            stuck=stuck, fallen=fallen, blocked_by_robot=by_robot,
            turn_failed=recovering and outcome == Outcome.ROTATED)
        run.primitives += 1
        return rec

    def _drive_instead(self, context, s, run: RobotRun, k, drive, t, label: str) -> None:
        """Commands ``drive`` (a recovery or back-off drive, which the task does not see) after
        the primitive that just finished, counted as ``<primitive>:<label>``; the record of the
        drive will report the task's primitive."""
        run.spent(run.primitive.name, t - run.started)
        run.tally(label)
        task_primitive = run.task_primitive
        self._command_primitive(context, s, run, k, drive, t, retry=True, align=False)
        run.task_primitive = task_primitive

    def _off_centre(self, context, s, k, primitive: Primitive) -> bool:
        """Robot k, in its task cell by the INS, stands farther than ``centre_offset`` from the
        line through the cell's centre along the move ``primitive`` would make (a SCAN: from the
        centre)."""
        offset = self._config.centre_offset
        if offset is None or primitive not in _MOVES + (Primitive.SCAN,):
            return False
        pose, task = self._pose(context, k), s.team.iface.view(k).pose
        if self._snapped(pose)[:2] != tuple(task[:2]):
            return False
        dx, dy = np.asarray(pose[:2]) - self._centre(task[:2])
        if primitive == Primitive.SCAN:
            return math.hypot(dx, dy) > offset
        along = task[2] * math.pi / 2
        return abs(-dx * math.sin(along) + dy * math.cos(along)) > offset

    @staticmethod
    def _move_target(before, primitive: Primitive) -> tuple[int, tuple[int, int]]:
        """(heading id, cell) a FORWARD/BACKWARD from task pose ``before`` goes to."""
        move_h = before[2] if primitive == Primitive.FORWARD else (before[2] + 2) % 4
        return move_h, neighbour(before[0], before[1], move_h)

    def _first_block(self, run: RobotRun, target, t: float) -> bool:
        """Records that a teammate (or a post the robot backed off from) blocked the way into
        ``target`` at ``t``; False if one did within ``robot_block_memory`` before (then the
        block is told as an ordinary one, so the planner goes around instead of two robots
        retrying each other's way, or one robot the same door, for ever)."""
        last = run.robot_blocks.get(tuple(target), -math.inf)
        run.robot_blocks[tuple(target)] = t
        return t - last >= self._config.robot_block_memory

    def _teammate_blocking(self, context, k, before, primitive: Primitive) -> bool:
        """A teammate (by its INS position) is within ``teammate_yield_distance`` of the centre
        of the cell robot k's move from task pose ``before`` goes to, or within
        ``teammate_contact_distance`` of robot k."""
        cfg = self._config
        target = self._centre(self._move_target(before, primitive)[1])
        return self._teammate_within(context, k, target, cfg.teammate_yield_distance) or \
            self._teammate_within(context, k, self._pose(context, k)[:2],
                                  cfg.teammate_contact_distance)

    def _pinned_by_teammate(self, context, k, before, primitive: Primitive) -> bool:
        """A move's way is blocked by a teammate (:meth:`_teammate_blocking`), or a teammate
        is within ``rotation_clearance`` of a robot turning or sweeping."""
        if primitive in (Primitive.FORWARD, Primitive.BACKWARD):
            return self._teammate_blocking(context, k, before, primitive)
        return self._teammate_within(context, k, self._pose(context, k)[:2],
                                     self._config.rotation_clearance)

    def _teammate_within(self, context, k, xy, distance: float) -> bool:
        """A teammate of robot k (by its INS position) is within ``distance`` (m) of ``xy``."""
        return any(math.hypot(*(self._pose(context, j)[:2] - np.asarray(xy))) <= distance
                   for j in range(len(self._robots)) if j != k)

    def _centre(self, cell) -> np.ndarray:
        """World (x, y) of the centre of ``cell`` = (row, col) (in metres)."""
        return np.array([(cell[1] + 0.5) * self._cell_size,
                         (self._num_rows - cell[0] - 0.5) * self._cell_size])

    def _recovery_move(self, s, k, pose, attempt: int = 0) -> TaskPrimitive | None:
        """The ``attempt``-th recovery drive from task pose ``pose``: BACKWARD and FORWARD in
        turn (rocking), each only into a cell the robot's map holds traversable with no known
        wall between and no teammate in it; None if neither is."""
        ways = self._free_drives(s, k, pose, (Primitive.BACKWARD, Primitive.FORWARD))
        return ways[attempt % len(ways)] if ways else None

    def _free_drives(self, s, k, pose, primitives) -> list[TaskPrimitive]:
        """Those of the drives ``primitives`` from task pose ``pose`` that go into a cell the
        robot's map holds traversable, with no known wall between and no teammate in it."""
        grid = s.team.map.view(k)
        mates = {s.team.iface.pose(j)[:2] for j in range(len(self._robots)) if j != k}
        ways = []
        for primitive in primitives:
            move_h, cell = self._move_target(pose, primitive)
            if not grid.wall_at(pose[0], pose[1], move_h) and cell not in mates and \
                    grid.class_at(*cell) in TRAVERSABLE:
                ways.append(TaskPrimitive[primitive.name])
        return ways

    def _back_off(self, s, k, pose, primitive: Primitive) -> TaskPrimitive | None:
        """The drive away from a blocked ``primitive`` (FORWARD <-> BACKWARD) from task pose
        ``pose`` (:meth:`_free_drives`); None if there is none."""
        away = Primitive.BACKWARD if primitive == Primitive.FORWARD else Primitive.FORWARD
        ways = self._free_drives(s, k, pose, (away,))
        return ways[0] if ways else None

    def _ahead_traversable(self, s, k, before, primitive: Primitive) -> bool:
        move_h, ahead = self._move_target(before, primitive)
        grid = s.team.map.view(k)
        return not grid.wall_at(before[0], before[1], move_h) and \
            grid.class_at(*ahead) in TRAVERSABLE

    def _task_pose(self, before, pose, primitive: Primitive):
        """The (row, col, heading) the task continues from. The task reasons in cells: a
        rotation or a scan leaves the robot in its cell (whatever the INS drifted over an edge),
        a move ends in the cell ahead (or behind) or in its start cell, whichever the INS
        position is nearer to (the start cell: the move was blocked). But a robot whose INS is
        well inside another cell (``relocalize_depth`` past its edges: pushed there by a
        teammate, or slid off rubble) is in that cell: the task continues from there."""
        snapped = self._snapped(pose)
        heading, ins_cell = snapped[2], snapped[:2]
        cx, cy = self._centre(ins_cell)
        well_inside = max(abs(pose[0] - cx), abs(pose[1] - cy)) <= \
            self._cell_size / 2 - self._config.relocalize_depth
        if primitive not in (Primitive.FORWARD, Primitive.BACKWARD):
            cell = ins_cell if well_inside else before[:2]
            return cell[0], cell[1], heading
        _, ahead = self._move_target(before, primitive)

        def dist(cell):
            return math.hypot(*(np.asarray(pose[:2]) - self._centre(cell)))

        cell = ahead if dist(ahead) <= dist(before[:2]) else before[:2]
        if well_inside and ins_cell not in (ahead, tuple(before[:2])):
            cell = ins_cell
        return cell[0], cell[1], heading

    def _poll_hand_over(self, context, s, k, t) -> PrimitiveRecord | None:
        run = s.runs[k]
        served, active = self._inputs[k]["operator_status"].Eval(context)
        if int(served) >= run.help_serial and int(active):
            # The operator drives: keep what its scans see, as the robot's own readings.
            self._collect_detections(context, run, k)
            observation = self._new_observation(context, run, k)
            if observation is not None:
                run.handover_scans.append(PrimitiveRecord(
                    primitive=TaskPrimitive.SCAN, outcome=Outcome.SCANNED,
                    pose=self._snapped(self._pose(context, k)), clock=t,
                    observation=observation, detections=self._detections(run)))
                run.detections, run.detection_updates = {}, 0
            return None
        if int(served) < run.help_serial:
            return None
        pose = self._pose(context, k)
        view = s.team.iface.view(k)
        run.stuck_reports = 0  # the operator has freed it (or found nothing to free)
        rec = PrimitiveRecord(primitive=HAND_OVER, outcome=None, pose=self._snapped(pose),
                              clock=t, stuck=False, fallen=view.fallen,
                              scans=tuple(run.handover_scans))
        run.handover_scans = []
        return rec

    def _advance(self, context, s: ExecutiveState, k: int, t: float) -> None:
        """Runs robot k's task until it needs something that takes time, or its mission ends."""
        team, run, iface = s.team, s.runs[k], s.team.iface
        for _ in range(self._config.max_instant_decisions):
            if run.action is None:
                team.states[k] = team.analyse(k)  # teammates changed the map meanwhile
                if mission_over(team.states[k], self._config.control_mode):
                    if self._stands_by(s, k):
                        self._stand_by(run, t)
                        return
                    s.executors[k].end(team, k)
                    run.done = True
                    return
                run.action = int(s.executors[k].act(team, k))
                iface.begin_step(k)
                run.decisions += 1
                name = ACTION_NAMES[run.action]
                run.actions[name] = run.actions.get(name, 0) + 1
            iface.begin_pass(k)
            try:
                if run.action == _INIT:
                    team._sense(k)
                    team.states[k] = team.analyse(k)
                    reward, term, trunc = None, False, False
                else:
                    reward, term, trunc = team.step(k, run.action)
            except NeedPrimitive as need:
                self._command_primitive(context, s, run, k, need.primitive, t)
                return
            except NeedWait as need:
                run.waiting, run.started, run.until = "wait", t, t + need.duration_s
                return
            except NeedHandOver:
                run.help_serial += 1
                r_state = team.states[k]
                run.help_reason = int(HelpReason.STUCK if r_state.disabled
                                      else HelpReason.NO_FRONTIER)
                run.waiting, run.started = "hand_over", t
                run.handover_scans, run.detections, run.detection_updates = [], {}, 0
                return
            # The step is committed.
            if s.operator is not None:
                s.operator.forget(k)
            run.action = None
            if reward is not None:
                run.total_reward += reward
                s.executors[k].observe(team, k, reward, term, trunc)
                if term and self._stands_by(s, k):
                    # Its episode ended (the tables learned it so); a new one starts from Root
                    # if the map opens up again.
                    self._stand_by(run, t)
                    return
                if term or trunc:
                    run.done = True
                    return
            if self._new_tag(iface, k, run):
                return  # one tag per update, so the FrontierMap merges every one

    def _stand_by(self, run: RobotRun, t: float) -> None:
        run.waiting, run.started, run.until = "standby", t, t + self._config.standby_poll_s

    @staticmethod
    def _stands_by(s: ExecutiveState, k: int) -> bool:
        """Robot k, able to go on but with nothing reachable left in its map, stands by while a
        teammate still explores: the cells the teammates stand in are not passable now, and the
        map they grow may open frontier again. (A robot that fell or is stuck does not.)"""
        state = s.team.states[k]
        if state.fallen or state.disabled:
            return False
        return any(not run.done and run.waiting != "standby"
                   for j, run in enumerate(s.runs) if j != k)

    def _new_tag(self, iface, k, run) -> bool:
        mine = [tag for tag in iface.tags if tag[0] == k]
        if len(mine) > run.tag_serial:
            run.tag_serial = len(mine)
            run.tag_cell = (mine[-1][1], mine[-1][2])
            return True
        return False

    def _rotation_blocked(self, context, s: ExecutiveState, k: int, t: float) -> bool:
        """A teammate within ``rotation_clearance`` of robot k (INS positions) is turning or
        scanning, or has waited for clearance longer than robot k (first come, first served:
        the middle one of three robots side by side would otherwise wait for ever while its
        two neighbours take turns)."""
        here = self._pose(context, k)
        mine = (s.runs[k].started if s.runs[k].waiting == "clearance" else t, k)
        return any((run.waiting == "primitive" and run.primitive in _TURNING or
                    run.waiting == "clearance" and (run.started, j) < mine) and
                   math.hypot(*(self._pose(context, j)[:2] - here[:2])) <
                   self._config.rotation_clearance
                   for j, run in enumerate(s.runs) if j != k and not run.done)

    def _move_contested(self, context, s: ExecutiveState, k: int, t: float) -> bool:
        """Robot k's FORWARD/BACKWARD goes to the cell that a teammate's move under way goes
        to, or that a teammate waiting longer for clearance wants to move into."""
        run = s.runs[k]
        target = self._move_target(s.team.iface.view(k).pose, run.primitive)[1]
        mine = (run.started if run.waiting == "clearance" else t, k)
        for j, other in enumerate(s.runs):
            if j == k or other.done or other.primitive not in _MOVES:
                continue
            if other.waiting in ("primitive", "yield") or (other.waiting == "clearance"
                                                           and (other.started, j) < mine):
                if self._move_target(s.team.iface.view(j).pose, other.primitive)[1] == target:
                    return True
        return False

    def _must_wait(self, context, s: ExecutiveState, k: int, t: float) -> bool:
        """Robot k's commanded primitive waits for clearance (:meth:`_rotation_blocked` for a
        turn or a sweep, :meth:`_move_contested` for a move)."""
        primitive = s.runs[k].primitive
        if primitive in _TURNING:
            return self._rotation_blocked(context, s, k, t)
        return primitive in _MOVES and self._move_contested(context, s, k, t)

    def _command_primitive(self, context, s: ExecutiveState, run: RobotRun, k, primitive, t, *,
                           retry: bool = False, align: bool = True,
                           align_within: float = math.pi / 4, centre: bool = True) -> None:
        """Commands ``primitive`` (the task's) to robot k's move controller, or makes it wait
        for turning clearance; ``align``: a move of the task's is preceded by a rotation back
        to the task's heading when the INS yaw is farther than ``align_within`` (rad) from it
        (not for the recovery and back-off drives, which the task does not see); ``centre``: a
        new move or SCAN of the task's by a robot off its cell's centre (``centre_offset``) is
        preceded by a CENTRE."""
        run.primitive = primitive_by_name(TaskPrimitive(primitive).name)
        run.task_primitive = int(primitive)
        if centre and align and not retry and self._off_centre(context, s, k, run.primitive):
            run.centring, run.aligning = True, False
            run.primitive = Primitive.CENTRE
        elif run.primitive in (Primitive.FORWARD, Primitive.BACKWARD):
            heading = s.team.iface.view(k).pose[2]
            yaw_off = abs(math.remainder(self._pose(context, k)[5] - heading * math.pi / 2,
                                         2 * math.pi))
            run.aligning = align and yaw_off > align_within
            if run.aligning:
                # The controller drives along the grid heading nearest the INS yaw: a robot
                # yawed past 45 deg from the task's heading (a shove, a slide on rubble) would
                # drive into another cell than the task chose (a hole next to it, say). It
                # turns back first.
                run.align_for = int(primitive)
                run.primitive = _ROTATIONS[heading]
                run.task_primitive = int(TaskPrimitive[run.primitive.name])
        if self._must_wait(context, s, k, t):
            if run.waiting != "clearance":
                run.waiting, run.started = "clearance", t
                run.clearance_retry, run.clearance_centre = retry, centre
            if t - run.started < self._config.rotation_wait_max:
                return  # turns when the teammate has turned (see _update)
            run.spent("clearance", t - run.started)
        elif run.waiting == "clearance":
            run.spent("clearance", t - run.started)
        run.seq += 1
        run.waiting, run.started = "primitive", t
        if not retry:
            run.start_pose = tuple(self._pose(context, k))
            run.max_tilt = 0.0
            run.retries = run.yields = 0
        run.detections, run.detection_updates = {}, 0
        run.finished_at = -1.0


__all__ = ["ExecutiveState", "MaxqExecutive", "MaxqExecutiveConfig",
           "RobotRun", "SUMMARY_FIELDS"]
