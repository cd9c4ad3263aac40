"""Readings: what the executive's update reads from its input ports, robot by robot.

The phase handlers, traffic rules and recovery behaviours take a Readings instead of a Drake
Context, so they can be driven by a test's fixed values as well as by the diagram. Each port is
evaluated when asked for (a port that is not read costs nothing).
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class RobotInputs:
    """One robot's input ports of the executive (see :mod:`systems.executive.system`)."""

    status: object
    ins_pose: object
    terrain_observations: object
    victim_detections: object
    operator_status: object


class Readings:
    """The inputs of every robot in ``context``; ``inputs``: a :class:`RobotInputs` per robot."""

    def __init__(self, context, inputs: list[RobotInputs]):
        self._context, self._inputs = context, inputs

    def pose(self, k: int) -> np.ndarray:
        """Robot k's INS pose [x, y, z (m), roll, pitch, yaw (rad)]."""
        return np.asarray(self._inputs[k].ins_pose.Eval(self._context), dtype=float)

    def status(self, k: int):
        """Robot k's move-controller status [state, seq, elapsed (s)]."""
        return self._inputs[k].status.Eval(self._context)

    def observations(self, k: int):
        """Robot k's terrain categorizer observation vector."""
        return self._inputs[k].terrain_observations.Eval(self._context)

    def detections(self, k: int):
        """Robot k's victim-sensor detection vector."""
        return self._inputs[k].victim_detections.Eval(self._context)

    def operator_status(self, k: int):
        """Robot k's operator status [served_serial, active]."""
        return self._inputs[k].operator_status.Eval(self._context)


__all__ = ["Readings", "RobotInputs"]
