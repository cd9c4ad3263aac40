"""Scripted primitive execution: send a list of primitives to one robot and wait for each.

Used by the Figure 13 experiment, the physics benchmark and the tests, where no executive is in
the loop. :func:`RunPrimitive` fixes the robot's exported ``<robot>.command`` input to
``[code, seq]`` and advances the simulator until the robot's status reports that primitive DONE
or STUCK (checked after every controller period), or a timeout.
"""

import dataclasses

import numpy as np
from pydrake.systems.analysis import Simulator

from systems.primitives import Primitive, Status, command


@dataclasses.dataclass
class PrimitiveResult:
    """The outcome of one primitive."""

    primitive: Primitive
    seq: int
    status: Status  # DONE, STUCK, or BUSY when the timeout expired
    start_time: float  # s
    end_time: float  # s
    target: np.ndarray  # [x (m), y (m), yaw (rad)] the controller aimed at
    ground_truth_pose: np.ndarray  # [x, y, z, roll, pitch, yaw] at the end
    ins_pose: np.ndarray  # same layout, the INS estimate at the end

    @property
    def duration(self) -> float:
        return self.end_time - self.start_time


class PrimitiveDriver:
    """Runs primitives on one robot of a built RescueDiagram.

    Args:
        simulator: a Simulator of ``rescue.diagram`` (see ``diagrams.rescue.MakeSimulator``).
        rescue: the RescueDiagram.
        robot: the robot's name (``robot1``), kept as ``robot``.

    The constructor fixes the command to idle and initializes the simulator.
    """

    def __init__(self, simulator: Simulator, rescue, robot: str = "robot1"):
        if robot not in rescue.robots:
            raise ValueError(f"unknown robot {robot!r}; the diagram has "
                             f"{', '.join(rescue.robots)}")
        self.robot = robot
        self._simulator = simulator
        diagram = rescue.diagram
        self._command = diagram.GetInputPort(f"{robot}.command")
        self._status = diagram.GetOutputPort(f"{robot}.status")
        self._target = diagram.GetOutputPort(f"{robot}.target")
        self._truth = diagram.GetOutputPort(f"{robot}.ground_truth_pose")
        self._ins = diagram.GetOutputPort(f"{robot}.ins_pose")
        self._seq = 0
        self._period = rescue.robots[robot].move_controller.config.period
        # The robot's command must have a value before Initialize evaluates anything.
        self._command.FixValue(simulator.get_mutable_context(), command(Primitive.NONE, 0))
        simulator.Initialize()

    def ground_truth_pose(self) -> np.ndarray:
        """The robot's ground-truth pose now: [x, y, z, roll, pitch, yaw] (m, rad)."""
        return np.array(self._truth.Eval(self._simulator.get_context()))

    def start(self, primitive: Primitive) -> int:
        """Sends ``primitive`` with the next sequence number (returned) without waiting."""
        self._seq += 1
        context = self._simulator.get_mutable_context()
        self._command.FixValue(context, command(primitive, self._seq))
        self._primitive, self._start_time = Primitive(primitive), context.get_time()
        return self._seq

    def wait(self, *, timeout: float = 60.0) -> PrimitiveResult:
        """Advances until the last started primitive is DONE or STUCK, or ``timeout`` simulated
        seconds after it started; returns its result."""
        simulator, seq = self._simulator, self._seq
        context = simulator.get_mutable_context()
        end = self._start_time + timeout
        # Advance one controller period at a time (the status changes only at its updates).
        while True:
            state, s, _ = self._status.Eval(context)
            if (s == seq and state in (Status.DONE, Status.STUCK)) or context.get_time() >= end:
                break
            simulator.AdvanceTo(min(end, context.get_time() + self._period))
        status = Status(int(state)) if s == seq else Status.BUSY
        return PrimitiveResult(
            primitive=self._primitive, seq=seq, status=status, start_time=self._start_time,
            end_time=context.get_time(), target=np.array(self._target.Eval(context)),
            ground_truth_pose=np.array(self._truth.Eval(context)),
            ins_pose=np.array(self._ins.Eval(context)))

    def run(self, primitive: Primitive, *, timeout: float = 60.0) -> PrimitiveResult:
        """Executes one primitive (:meth:`start` then :meth:`wait`); ``timeout`` in simulated
        seconds."""
        self.start(primitive)
        return self.wait(timeout=timeout)
