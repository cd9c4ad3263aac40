"""One P3AT in a plant, and the per-robot systems wired around it.

:func:`AddP3at` parses ``models/p3at.sdf`` as model instance ``robot<k>`` at a pose;
:func:`AddRobotSystems` adds the robot's GroundTruth, Ins, WheelSensors, WheelDrive and
MoveController to a builder (after the plant is finalized), connects them and exports the robot's
ports as ``<robot>.<signal>``. Other per-robot systems (range scanners, victim sensor, executive)
are added the same way: take the :class:`RobotSystems` handles, connect to their ports, export
under the robot's prefix.
"""

from __future__ import annotations

import dataclasses

from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from models import PACKAGE_XML
from models.p3at import CHASSIS_HEIGHT
from systems.ground_truth import GroundTruth
from systems.ins import Ins, InsConfig
from systems.move_controller import MoveController
from systems.move_controller_config import MoveControllerConfig
from systems.wheel_drive import WheelDrive
from systems.wheel_sensors import WheelSensors, WheelSensorsConfig

P3AT_URL = "package://usar/p3at.sdf"
AXLE_HEIGHT = CHASSIS_HEIGHT  # m: the chassis frame above flat floor (the wheel radius)
DROP_CLEARANCE = 0.002  # m: robots start this far above the floor


def AddP3at(plant: MultibodyPlant, *, name: str, x: float, y: float, yaw: float,
            z: float = 0.0, parser: Parser | None = None):
    """Adds a P3AT named ``name`` with its chassis over floor point (x, y, z) (in m) facing
    ``yaw`` (in rad); returns its ModelInstanceIndex. The plant must not be finalized."""
    if parser is None:
        parser = Parser(plant)
        parser.package_map().AddPackageXml(str(PACKAGE_XML))
    if plant.HasModelInstanceNamed(name):
        raise ValueError(f"a model instance named {name!r} already exists in the plant")
    (instance,) = parser.AddModels(url=P3AT_URL)
    plant.RenameModelInstance(instance, name)
    chassis = plant.GetBodyByName("chassis", instance)
    plant.SetDefaultFloatingBaseBodyPose(chassis, RigidTransform(
        RollPitchYaw(0.0, 0.0, yaw), [x, y, z + AXLE_HEIGHT + DROP_CLEARANCE]))
    return instance


@dataclasses.dataclass
class RobotSystems:
    """Handles of one robot's systems (to connect further systems to)."""

    name: str
    model_instance: object
    ground_truth: GroundTruth
    ins: Ins
    wheel_sensors: WheelSensors
    wheel_drive: WheelDrive
    move_controller: MoveController | None

    def port_name(self, signal: str) -> str:
        """The exported diagram port name of a signal, e.g. ``robot1.ins_pose``."""
        return f"{self.name}.{signal}"


# Exported ports of a robot: diagram port suffix -> (system attribute, system port name).
EXPORTED_OUTPUTS = {
    "ground_truth_pose": ("ground_truth", "ground_truth_pose"),
    "ground_truth_velocity": ("ground_truth", "ground_truth_velocity"),
    "ins_pose": ("ins", "ins_pose"),
    "wheel_speeds": ("wheel_sensors", "wheel_speeds"),
    "wheel_angles": ("wheel_sensors", "wheel_angles"),
    "battery": ("wheel_sensors", "battery"),
    "drive": ("move_controller", "drive"),
    "status": ("move_controller", "status"),
    "scan_capture": ("move_controller", "scan_capture"),
    "target": ("move_controller", "target"),
}
EXPORTED_INPUTS = {"command": ("move_controller", "command")}


def AddRobotSystems(builder: DiagramBuilder, plant: MultibodyPlant, *, name: str,
                    model_instance, cell_size: float, seed: int, stream: int,
                    ins_config: InsConfig, wheel_sensors_config: WheelSensorsConfig,
                    move_config: MoveControllerConfig, max_wheel_speed: float = 6.4,
                    export: bool = True, move_controller: bool = True) -> RobotSystems:
    """Adds and connects one robot's sensors and controllers; the plant must be finalized.

    Args:
        builder: the builder holding ``plant``.
        plant: the finalized plant.
        name: the robot's name (its model instance name and port prefix).
        model_instance: the robot's model instance.
        cell_size: the world's cell edge (in m), for the move controller's targets.
        seed, stream: the scenario's random seed and this robot's noise stream (its number).
        ins_config, wheel_sensors_config, move_config: the systems' configurations.
        max_wheel_speed: the motors' wheel speed limit (in rad/s).
        export: export the robot's ports (see EXPORTED_INPUTS / EXPORTED_OUTPUTS) as
            ``<name>.<signal>``.
        move_controller: add the MoveController; without it the WheelDrive's ``drive`` input
            is left for the caller (``RobotSystems.move_controller`` is None and its ports are
            not exported).
    """
    gt = builder.AddNamedSystem(f"{name}.ground_truth", GroundTruth(
        plant, "chassis", model_instance=model_instance))
    ins = builder.AddNamedSystem(f"{name}.ins", Ins(ins_config, seed=seed, stream=stream))
    sensors = builder.AddNamedSystem(f"{name}.wheel_sensors", WheelSensors(
        plant, model_instance, wheel_sensors_config, seed=seed, stream=stream))
    drive = builder.AddNamedSystem(f"{name}.wheel_drive", WheelDrive(
        plant, model_instance, max_wheel_speed=max_wheel_speed))
    move = builder.AddNamedSystem(f"{name}.move_controller", MoveController(
        move_config, cell_size=cell_size)) if move_controller else None
    builder.Connect(plant.get_state_output_port(model_instance), gt.GetInputPort("robot_state"))
    builder.Connect(gt.GetOutputPort("ground_truth_pose"), ins.GetInputPort("ground_truth_pose"))
    builder.Connect(plant.get_state_output_port(), sensors.GetInputPort("plant_state"))
    builder.Connect(plant.get_net_actuation_output_port(model_instance),
                    sensors.GetInputPort("net_actuation"))
    if move is not None:
        builder.Connect(ins.GetOutputPort("ins_pose"), move.GetInputPort("ins_pose"))
        builder.Connect(move.GetOutputPort("drive"), drive.GetInputPort("drive"))
    builder.Connect(sensors.GetOutputPort("battery"), drive.GetInputPort("battery"))
    builder.Connect(drive.GetOutputPort("desired_state"),
                    plant.get_desired_state_input_port(model_instance))
    robot = RobotSystems(name=name, model_instance=model_instance, ground_truth=gt, ins=ins,
                         wheel_sensors=sensors, wheel_drive=drive, move_controller=move)
    if export:
        for signal, (attr, port) in EXPORTED_INPUTS.items():
            if getattr(robot, attr) is not None:
                builder.ExportInput(getattr(robot, attr).GetInputPort(port),
                                    robot.port_name(signal))
        for signal, (attr, port) in EXPORTED_OUTPUTS.items():
            if getattr(robot, attr) is not None:
                builder.ExportOutput(getattr(robot, attr).GetOutputPort(port),
                                     robot.port_name(signal))
    return robot


