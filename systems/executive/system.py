"""MaxqExecutive: the LeafSystem by which a team policy (the trained USAR MAXQ hierarchy,
learning online, by default) drives the 3D robots.

One system for the team (one set of ports per robot), because the team learns into one set of
value tables (the thesis: robots learn from the other members' experience) and those tables,
like every other piece of the executive's state, must live in the Context.

What it runs is the cell-level task itself, not a re-implementation: a
:class:`maxq.domains.usar.team.UsarTeam` (team map, features, Table 2 / Table 6 rewards) over a
:class:`systems.replay_interface.ReplayRescue` (see there how a synchronous ``step`` runs over
primitives that take seconds of simulated time), deciding by a
:class:`systems.executive.policy.TeamPolicy`. The update is a phase machine per robot
(:mod:`systems.executive.phases`); outcomes come from the robot's own sensors
(:mod:`systems.executive.outcomes`, :mod:`systems.executive.votes`); teammates share the floor
by :mod:`systems.executive.traffic`'s rules; :mod:`systems.executive.recovery` frees robots
that cannot turn or are caught on a post. Semi-autonomously, Human Control requests go out on
``help_request`` to an operator (the scripted HumanOperator, or a person at Meshcat).

Use (as :func:`diagrams.mission.MakeMissionDiagram` does)::

    exe = builder.AddSystem(MaxqExecutive(spec, ["robot1"], learner, cell_size=spec.cell_size,
                                          num_rows=spec.height))
    builder.Connect(scanner_status, exe.input("robot1", "status"))  # ... every input
    state = exe.get_state(exe.GetMyContextFromRoot(root_context))   # read only
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem

from maxq.domains.usar.operator import ScriptedOperator
from maxq.domains.usar.task_config import TaskConfig
from models.p3at import POSE_SIZE
from systems.executive.config import MaxqExecutiveConfig
from systems.executive.geometry import ExecutiveGrid
from systems.executive.phases import ExecutiveParts, PhaseMachine
from systems.executive.policy import as_team_policy
from systems.executive.readings import Readings, RobotInputs
from systems.executive.run import INIT_ACTION, Phase, RobotRun
from systems.executive.state import Decision, ExecutiveState
from systems.executive.statistics import SUMMARY_FIELDS, summary_row
from systems.observations import OBS_SIZE
from systems.primitives import COMMAND_SIZE, STATUS_SIZE, Primitive
from systems.replay_interface import RemoteOperator, replay_team

from systems.victim_sensor import VictimSensorConfig, detection_size



class MaxqExecutive(LeafSystem):
    """A team policy commanding a team of 3D robots (see the module docstring).

    .. pydrake_system::

        name: MaxqExecutive
        input_ports:
        - robot1.status
        - robot1.ins_pose
        - robot1.terrain_observations
        - robot1.victim_detections
        - robot1.operator_status (optional)
        - ...
        output_ports:
        - robot1.command
        - robot1.victim_tags
        - robot1.help_request
        - ...
        - summary
        - mission_done

    Per robot ``<name>`` (robot1, robot2, ...): in ``status`` [state, seq, elapsed (s)] of the
    move controller (:mod:`systems.primitives`); ``ins_pose`` [x, y, z (m), roll, pitch, yaw
    (rad)]; ``terrain_observations`` (:data:`systems.terrain_categorizer.OBS_SIZE`);
    ``victim_detections`` (:func:`systems.victim_sensor.decode_detections`);
    ``operator_status`` [served_serial, active] (semi-autonomous only). Out ``command``
    [code, seq] for the move controller; ``victim_tags`` [serial, row, col] for the
    FrontierMap; ``help_request`` [serial, reason] for an operator. For the team: ``summary``,
    per robot [done, decisions, primitives, return] (:data:`SUMMARY_FIELDS`), and
    ``mission_done`` [1 when every robot's mission is over, else 0]. The handles are in
    ``robot_inputs`` (a :class:`~systems.executive.readings.RobotInputs` per robot),
    ``command_outputs``, ``victim_tags_outputs``, ``help_request_outputs``, ``summary_output``
    and ``mission_done_output``.

    Args:
        spec: the world (its ground truth enters only the rewards and the necessity check of
            Human Control requests, as in the cell-level task).
        robots: the robots' names (port prefixes), robot1..robotN.
        policy: a :class:`~systems.executive.policy.TeamPolicy`, or a
            :class:`maxq.maxq_q.MaxqLearner` (wrapped in a MaxqPolicy with ``config.learn``,
            ``config.explore`` and ``seed``); it is copied into the Context.
        cell_size / num_rows: the grid (spec.cell_size in m, spec.height).
        config: :class:`MaxqExecutiveConfig`.
        task_config: the task's settings (its control_mode is set from ``config``).
        seed: seeds a MAXQ policy's exploration streams.
        status_seq: maps a command seq to the seq the controller's status reports for it
            (identity; a :class:`~systems.command_arbiter.CommandArbiter` between the two
            re-encodes it).
    """

    def __init__(self, spec, robots, policy, *, cell_size: float, num_rows: int,
                 config: MaxqExecutiveConfig | None = None,
                 task_config: TaskConfig | None = None, seed: int = 0, status_seq=None):
        super().__init__()
        self._config = cfg = dataclasses.replace(config) if config else MaxqExecutiveConfig()
        cfg.validate()
        self._robots = self._checked_names(spec, robots)
        n = len(self._robots)
        grid = ExecutiveGrid(float(cell_size), int(num_rows))
        self._machine = PhaseMachine(ExecutiveParts.make(
            cfg, grid, n, status_seq or (lambda seq: seq)))
        initial = self._initial_state(spec, policy, task_config, seed)
        self._state_index = self.DeclareAbstractState(Value[object](initial))
        self.robot_inputs = [RobotInputs(
            status=self.DeclareVectorInputPort(f"{name}.status", STATUS_SIZE),
            ins_pose=self.DeclareVectorInputPort(f"{name}.ins_pose", POSE_SIZE),
            terrain_observations=self.DeclareVectorInputPort(f"{name}.terrain_observations",
                                                             OBS_SIZE),
            victim_detections=self.DeclareVectorInputPort(
                f"{name}.victim_detections", detection_size(VictimSensorConfig())),
            operator_status=self.DeclareVectorInputPort(f"{name}.operator_status", 2))
            for name in self._robots]
        self.DeclarePeriodicUnrestrictedUpdateEvent(cfg.period, 0.0, self._update)
        self._declare_outputs()

    # ---- construction helpers ------------------------------------------------------------------
    @staticmethod
    def _checked_names(spec, robots) -> list[str]:
        names = [str(r) for r in robots]
        if not names or len(set(names)) != len(names):
            raise ValueError(f"MaxqExecutive: robot names must be distinct and at least one, "
                             f"got {names}")
        numbers = [int(name.removeprefix("robot")) for name in names]
        missing = [n for n in numbers if n not in spec.starts]
        if missing:
            raise ValueError(f"MaxqExecutive: world {spec.name!r} has no start for robot(s) "
                             f"{missing}")
        if numbers != list(range(1, len(names) + 1)):
            raise ValueError(f"MaxqExecutive: the team's robots must be robot1..robot"
                             f"{len(names)} (UsarTeam numbers them from the spec's starts "
                             f"1..n), got {names}")
        return names

    def _initial_state(self, spec, policy, task_config, seed) -> ExecutiveState:
        cfg, n = self._config, len(self._robots)
        # A blocked 3D move marks the edge, not the cell (see TaskConfig.bump_marks).
        task_config = dataclasses.replace(task_config or TaskConfig(),
                                          control_mode=cfg.control_mode, bump_marks="edge")
        starts = [(int(spec.starts[k][0]), int(spec.starts[k][1]), 0) for k in range(1, n + 1)]
        team = replay_team(spec, starts, config=task_config)
        operator = None
        if cfg.control_mode == "semi-autonomous":
            operator = RemoteOperator(ScriptedOperator(delay_s=task_config.operator_delay_s,
                                                       max_steps=task_config.operator_steps))
            team.operator = operator
        policy = copy.deepcopy(as_team_policy(policy, num_robots=n, seed=seed, learn=cfg.learn,
                                              explore=cfg.explore))
        return ExecutiveState(Decision(team=team, policy=policy, operator=operator),
                              runs=[RobotRun(action=INIT_ACTION) for _ in range(n)])

    def _declare_outputs(self) -> None:
        ticket = {self.abstract_state_ticket(self._state_index)}
        self.command_outputs, self.victim_tags_outputs, self.help_request_outputs = [], [], []
        for k, name in enumerate(self._robots):
            self.command_outputs.append(self.DeclareVectorOutputPort(
                f"{name}.command", BasicVector(COMMAND_SIZE),
                lambda context, out, k=k: out.SetFromVector(self._calc_command(context, k)),
                prerequisites_of_calc=ticket))
            self.victim_tags_outputs.append(self.DeclareVectorOutputPort(
                f"{name}.victim_tags", BasicVector(3),
                lambda context, out, k=k: out.SetFromVector(self._calc_tag(context, k)),
                prerequisites_of_calc=ticket))
            self.help_request_outputs.append(self.DeclareVectorOutputPort(
                f"{name}.help_request", BasicVector(2),
                lambda context, out, k=k: out.SetFromVector(self._calc_help(context, k)),
                prerequisites_of_calc=ticket))
        self.summary_output = self.DeclareVectorOutputPort(
            "summary", BasicVector(len(self._robots) * len(SUMMARY_FIELDS)),
            self._calc_summary, prerequisites_of_calc=ticket)
        self.mission_done_output = self.DeclareVectorOutputPort(
            "mission_done", BasicVector(1), self._calc_done, prerequisites_of_calc=ticket)

    # ---- accessors -----------------------------------------------------------------------------
    @property
    def config(self) -> MaxqExecutiveConfig:
        return dataclasses.replace(self._config)

    @property
    def robots(self) -> list[str]:
        return list(self._robots)

    @property
    def machine(self) -> PhaseMachine:
        """The phase machine the update runs (its parts: rules, readers, settings)."""
        return self._machine

    def get_state(self, context) -> ExecutiveState:
        """The executive's state in ``context`` (read only)."""
        return context.get_abstract_state(self._state_index).get_value()

    def readings(self, context) -> Readings:
        """The inputs in ``context``, as the update reads them."""
        return Readings(context, self.robot_inputs)

    def input(self, robot: str, signal: str):
        """The input port ``<robot>.<signal>``."""
        return self.GetInputPort(f"{robot}.{signal}")

    # ---- outputs -------------------------------------------------------------------------------
    def _calc_command(self, context, k):
        run = self.get_state(context).runs[k]
        code = run.primitive if run.phase == Phase.PRIMITIVE else Primitive.NONE
        return np.array([float(code), float(run.seq)])

    def _calc_tag(self, context, k):
        run = self.get_state(context).runs[k]
        return np.array([float(run.tag_serial), float(run.tag_cell[0]), float(run.tag_cell[1])])

    def _calc_help(self, context, k):
        run = self.get_state(context).runs[k]
        return np.array([float(run.help_serial), float(run.help_reason)])

    def _calc_summary(self, context, output):
        out = []
        for run in self.get_state(context).runs:
            out += summary_row(run, run.done)
        output.SetFromVector(out)

    def _calc_done(self, context, output):
        output.SetFromVector([float(all(r.done for r in self.get_state(context).runs))])

    # ---- the update ----------------------------------------------------------------------------
    def _update(self, context, state):
        s: ExecutiveState = state.get_mutable_abstract_state(self._state_index).get_value()
        self._machine.update(self.readings(context), s, float(context.get_time()))


__all__ = ["MaxqExecutive", "POSE_SIZE"]
