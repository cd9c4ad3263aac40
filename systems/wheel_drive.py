"""WheelDrive: the USARSim ``DRIVE {Left l} {Right r}`` command to the P3AT's wheel servos.

The P3AT's wheel joints carry Drake PD-controlled actuators (``p = 0``, ``d > 0`` in
``models/p3at.sdf``), so the plant applies ``tau = d * (v_desired - v)`` clamped to each
actuator's effort limit, implicitly in its discrete step. This system turns the two side speeds
into the plant's desired-state input for one robot; torques therefore always honour the effort
limits of the SDF.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

DRIVE_SIZE = 2  # left, right wheel speed (rad/s)
BATTERY_SIZE = 2  # charge (J), charge fraction (1)


def wheel_actuators(plant: MultibodyPlant, model_instance) -> list[tuple[str, str]]:
    """(joint name, side) of the robot's actuators in the plant's actuator order, side being
    ``"left"`` or ``"right"`` (from the joint name). Raises ValueError for a joint whose name
    says neither."""
    out = []
    for index in plant.GetJointActuatorIndices(model_instance):
        joint = plant.get_joint_actuator(index).joint()
        name = joint.name()
        if "left" in name:
            side = "left"
        elif "right" in name:
            side = "right"
        else:
            raise ValueError(f"actuated joint {name!r} of model instance "
                             f"{plant.GetModelInstanceName(model_instance)!r} is neither a left "
                             "nor a right wheel (its name must contain 'left' or 'right')")
        out.append((name, side))
    return out


class WheelDrive(LeafSystem):
    """DRIVE {Left, Right} wheel speeds to the desired state of one robot's PD wheel servos.

    .. pydrake_system::

        name: WheelDrive
        input_ports:
        - drive
        - battery (optional)
        - motor_gains (optional)
        output_ports:
        - desired_state

    ``drive`` = [left, right] wheel speeds (in rad/s, positive drives forward), clamped to
    +-``max_wheel_speed``. ``battery`` = [charge (J), fraction] from :class:`WheelSensors`; when
    connected and the charge is <= 0 the robot is stopped (all wheel speeds 0). ``motor_gains``
    = [left, right] (from :class:`~systems.fault_schedule.FaultSchedule`): when connected, each
    side's clamped speed is scaled by its gain (1 = a sound motor, 0 = a dead one, whose servo
    holds the wheels at rest). ``desired_state``
    = [q_desired (rad), v_desired (rad/s)] for the robot's actuated joints in the plant's actuator
    order, to connect to ``plant.get_desired_state_input_port(model_instance)``. Wheel position
    targets are 0 and ignored (the servos have zero position gain). No state.

    Args:
        plant: the finalized plant holding the robot.
        model_instance: the robot's model instance.
        max_wheel_speed: the motors' no-load wheel speed limit (in rad/s).
    """

    def __init__(self, plant: MultibodyPlant, model_instance, *, max_wheel_speed: float = 6.4):
        super().__init__()
        if not max_wheel_speed > 0:
            raise ValueError(f"max_wheel_speed must be > 0 (in rad/s), got {max_wheel_speed!r}")
        sides = wheel_actuators(plant, model_instance)
        self._left = np.array([s == "left" for _, s in sides])
        self._n = len(sides)
        self._max = float(max_wheel_speed)
        self._buffer = np.zeros(2 * self._n)  # scratch space only (q_desired stays 0)
        self._drive_input = self.DeclareVectorInputPort("drive", DRIVE_SIZE)
        self._battery_input = self.DeclareVectorInputPort("battery", BATTERY_SIZE)
        self._gains_input = self.DeclareVectorInputPort("motor_gains", 2)
        self.DeclareVectorOutputPort(
            "desired_state", BasicVector(2 * self._n), self._calc_desired_state,
            prerequisites_of_calc={self._drive_input.ticket(), self._battery_input.ticket(),
                                   self._gains_input.ticket()})

    def _calc_desired_state(self, context, output):
        left, right = self._drive_input.Eval(context)
        m = self._max
        left, right = min(m, max(-m, left)), min(m, max(-m, right))
        if self._battery_input.HasValue(context) and self._battery_input.Eval(context)[0] <= 0:
            left = right = 0.0
        if self._gains_input.HasValue(context):
            gain_left, gain_right = self._gains_input.Eval(context)
            left, right = left * gain_left, right * gain_right
        self._buffer[self._n:] = np.where(self._left, left, right)
        output.SetFromVector(self._buffer)
