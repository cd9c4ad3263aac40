"""GroundTruth: the simulator's true chassis pose and velocity (USARSim's GroundTruth sensor).

This is a virtual sensor for evaluation and metrics; controllers must use the INS instead
(the ports are named ``ground_truth_*`` so that nobody wires them to a controller by mistake).
"""

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from models.p3at import POSE_SIZE

VELOCITY_SIZE = 6  # vx, vy, vz (m/s), wx, wy, wz (rad/s)


def quaternion_to_rpy(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """Drake's RollPitchYaw (extrinsic X-Y-Z, R = Rz(yaw) Ry(pitch) Rx(roll)) of a unit
    quaternion, in radians; pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi].

    Kept by hand rather than ``RollPitchYaw(Quaternion(...))``: Drake's conversion takes another
    route and differs in the last bits for most poses, which would change every mission."""
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


class GroundTruth(LeafSystem):
    """The true pose and spatial velocity of a robot's floating base body (its chassis), in the
    world frame.

    .. pydrake_system::

        name: GroundTruth
        input_ports:
        - robot_state
        output_ports:
        - ground_truth_pose
        - ground_truth_velocity

    ``robot_state`` is the plant's state output port of the robot's model instance
    (``plant.get_state_output_port(model_instance)``). ``ground_truth_pose`` = [x, y, z (in m),
    roll, pitch, yaw (in rad)] of the body frame in the world (Drake's RollPitchYaw).
    ``ground_truth_velocity`` = [vx, vy, vz (in m/s), wx, wy, wz (in rad/s)], the body origin's
    translational and angular velocity expressed in the world frame. No state: a read-out.

    Args:
        plant: the finalized plant.
        body_name: the floating base body of ``model_instance`` (the P3AT's ``chassis``).
        model_instance: the robot's model instance.
    """

    def __init__(self, plant: MultibodyPlant, body_name: str = "chassis", *, model_instance):
        super().__init__()
        body = plant.GetBodyByName(body_name, model_instance)
        if not body.is_floating_base_body():
            raise ValueError(f"body {body.scoped_name()} is not a floating base body; "
                             "GroundTruth reads the pose of a free robot's base")
        nq = plant.num_positions(model_instance)
        # Offsets of the body's floating coordinates inside the model instance's state, found by
        # marking its entries in a full state vector and selecting the instance.
        marker = np.zeros(plant.num_multibody_states())
        q0, v0 = body.floating_positions_start(), body.floating_velocities_start_in_v()
        marker[q0:q0 + 7] = np.arange(1, 8)
        marker[plant.num_positions() + v0:plant.num_positions() + v0 + 6] = np.arange(11, 17)
        local = np.concatenate([plant.GetPositionsFromArray(model_instance,
                                                            marker[:plant.num_positions()]),
                                plant.GetVelocitiesFromArray(model_instance,
                                                             marker[plant.num_positions():])])
        self._q = [int(np.flatnonzero(local == k)[0]) for k in range(1, 8)]
        self._v = [int(np.flatnonzero(local == k)[0]) for k in range(11, 17)]
        assert all(i < nq for i in self._q) and all(i >= nq for i in self._v)
        self._state_input = self.DeclareVectorInputPort(
            "robot_state", plant.num_multibody_states(model_instance))
        self.DeclareVectorOutputPort(
            "ground_truth_pose", BasicVector(POSE_SIZE), self._calc_pose,
            prerequisites_of_calc={self._state_input.ticket()})
        self.DeclareVectorOutputPort(
            "ground_truth_velocity", BasicVector(VELOCITY_SIZE), self._calc_velocity,
            prerequisites_of_calc={self._state_input.ticket()})

    def _calc_pose(self, context, output):
        s = self._state_input.Eval(context)
        qw, qx, qy, qz, x, y, z = (s[i] for i in self._q)
        norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        roll, pitch, yaw = quaternion_to_rpy(qw / norm, qx / norm, qy / norm, qz / norm)
        output.SetFromVector([x, y, z, roll, pitch, yaw])

    def _calc_velocity(self, context, output):
        # Floating-base velocities are [w_WB, v_WB], both expressed in the world frame.
        s = self._state_input.Eval(context)
        wx, wy, wz, vx, vy, vz = (s[i] for i in self._v)
        output.SetFromVector([vx, vy, vz, wx, wy, wz])
