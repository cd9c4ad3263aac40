"""The P3AT as Gamebots describes it: the ``CONF`` and ``GEO`` replies, measured from the plant.

:func:`describe_p3at` reads one pool robot of a finalized plant (collision geometry, masses,
wheel joints, sensor frames, effort limits) and returns the :class:`VehicleDescription` whose
``conf`` / ``geo`` / ``names`` tables the session answers GETCONF / GETGEO from. Everything is
in the robot's frame (its chassis origin) and written in USARSim's wire frame.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.geometry import Box, Cylinder
from pydrake.math import RigidTransform

from systems.gamebots.protocol import (ANGLE_DECIMALS, LENGTH_DECIMALS, fmt, fmt_vector,
                                       message, to_wire_rpy, to_wire_xyz)
from systems.range_scanner import SCANNER_DIRECTIONS, RangeScannerConfig
from systems.victim_sensor import VictimSensorConfig
from systems.wheel_drive import wheel_actuators

VEHICLE_NAME = "P3AT"
# Wire names of the sensors (USARSim's {Name} of each SEN message).
GROUND_TRUTH_NAME = "GroundTruth"
INS_NAME = "INS"
VICTIM_SENSOR_NAME = "VictSensor"
SCANNER_NAMES = {d: f"Scanner{d.capitalize()}" for d in SCANNER_DIRECTIONS}


@dataclasses.dataclass(frozen=True)
class VehicleDescription:
    """GETCONF / GETGEO replies: upper-cased Type -> message, and Type -> names it answers to."""

    conf: dict
    geo: dict
    names: dict
    wheel_radius: float  # m
    max_wheel_speed: float  # rad/s


def _corners(shape) -> np.ndarray | None:
    if isinstance(shape, Box):
        h = np.array([shape.width(), shape.depth(), shape.height()]) / 2
    elif isinstance(shape, Cylinder):
        h = np.array([shape.radius(), shape.radius(), shape.length() / 2])
    else:
        return None
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return signs * h


def _geometry(plant, scene_graph, instance):
    """(bounding box min, max in the chassis frame, wheel radius) of the collision shapes."""
    context = plant.CreateDefaultContext()
    chassis = plant.GetBodyByName("chassis", instance).body_frame()
    inspector = scene_graph.model_inspector()
    points, radius = [], None
    for index in plant.GetBodyIndices(instance):
        body = plant.get_body(index)
        X_CB = plant.CalcRelativeTransform(context, chassis, body.body_frame())
        for gid in plant.GetCollisionGeometriesForBody(body):
            shape = inspector.GetShape(gid)
            corners = _corners(shape)
            if corners is None:
                continue
            if isinstance(shape, Cylinder) and "wheel" in body.name():
                radius = shape.radius()
            X_CG = X_CB @ inspector.GetPoseInFrame(gid)
            points.append(corners @ X_CG.rotation().matrix().T + X_CG.translation())
    points = np.concatenate(points)
    com_W = plant.CalcCenterOfMassPositionInWorld(context, [instance])
    com_C = plant.CalcRelativeTransform(context, chassis, plant.world_frame()) @ com_W
    return points.min(axis=0), points.max(axis=0), radius, com_C


def _mount(name, X) -> list[tuple[str, str]]:
    rpy = X.rotation().ToRollPitchYaw().vector()
    return [("Name", name),
            ("Location", fmt_vector(to_wire_xyz(X.translation()), LENGTH_DECIMALS)),
            ("Orientation", fmt_vector(to_wire_rpy(rpy), ANGLE_DECIMALS)), ("Mount", "HARD")]


def describe_p3at(plant, scene_graph, instance, *, max_wheel_speed: float,
                  scanner: RangeScannerConfig, victim: VictimSensorConfig,
                  victim_frame: str = "scanner_front") -> VehicleDescription:
    """The CONF / GEO replies of the P3AT ``instance`` of a finalized plant."""
    lo, hi, radius, com = _geometry(plant, scene_graph, instance)
    joints = [plant.GetJointByName(n, instance) for n, _ in wheel_actuators(plant, instance)]
    axles = np.array([j.frame_on_parent().GetFixedPoseInBodyFrame().translation()
                      for j in joints])
    base = float(axles[:, 0].max() - axles[:, 0].min())
    separation = float(axles[:, 1].max() - axles[:, 1].min())
    mass = sum(plant.get_body(i).default_mass() for i in plant.GetBodyIndices(instance))
    torque = min(plant.get_joint_actuator(i).effort_limit()
                 for i in plant.GetJointActuatorIndices(instance))

    def L(value):
        return fmt(value, LENGTH_DECIMALS)

    robot_geo = message("GEO", [
        ("Type", "GroundVehicle"), ("Name", VEHICLE_NAME),
        ("Dimensions", fmt_vector(hi - lo, LENGTH_DECIMALS)),
        ("COG", fmt_vector(to_wire_xyz(com), LENGTH_DECIMALS)),
        ("WheelRadius", L(radius)), ("WheelSeparation", L(separation)), ("WheelBase", L(base))])
    robot_conf = message("CONF", [
        ("Type", "GroundVehicle"), ("Name", VEHICLE_NAME), ("SteeringType", "SkidSteered"),
        ("Mass", fmt(mass, 2)), ("MaxSpeed", fmt(max_wheel_speed * radius, LENGTH_DECIMALS)),
        ("MaxTorque", fmt(torque, 2)), ("MaxFrontSteer", "0"), ("MaxRearSteer", "0")])

    def frame(name):
        return plant.GetFrameByName(name, instance).GetFixedPoseInBodyFrame()

    identity = RigidTransform()
    resolution = scanner.fov / (scanner.num_rays - 1)
    sensors = {
        "GROUNDTRUTH": [(GROUND_TRUTH_NAME, identity, [])],
        "INS": [(INS_NAME, identity, [])],
        "RANGESCANNER": [(SCANNER_NAMES[d], frame(f"scanner_{d}"), [
            ("MaxRange", L(scanner.max_range)), ("MinRange", L(scanner.min_range)),
            ("Resolution", fmt(resolution, ANGLE_DECIMALS)),
            ("Fov", fmt(scanner.fov, ANGLE_DECIMALS)), ("Panning", "False"),
            ("Tilting", "True")]) for d in SCANNER_DIRECTIONS],
        "VICTSENSOR": [(VICTIM_SENSOR_NAME, frame(victim_frame), [
            ("MaxRange", L(victim.max_range)),
            ("HorizontalFOV", fmt(2 * math.pi, ANGLE_DECIMALS)),
            ("VerticalFOV", fmt(victim.vfov, ANGLE_DECIMALS))])],
    }
    type_names = {"GROUNDTRUTH": "GroundTruth", "INS": "INS", "RANGESCANNER": "RangeScanner",
                  "VICTSENSOR": "VictSensor"}
    geo = {"ROBOT": robot_geo, "GROUNDVEHICLE": robot_geo,
           "ACTUATOR": message("GEO", [("Type", "Actuator")])}
    conf = {"ROBOT": robot_conf, "GROUNDVEHICLE": robot_conf,
            "ACTUATOR": message("CONF", [("Type", "Actuator")])}
    names = {"ROBOT": (VEHICLE_NAME,), "GROUNDVEHICLE": (VEHICLE_NAME,), "ACTUATOR": ()}
    # {Type Sensor}: every sensor (the UDK server's GETGEO/GETCONF {Type Sensor}).
    sensors["SENSOR"] = [item for items in list(sensors.values()) for item in items]
    type_names["SENSOR"] = "Sensor"
    for kind, items in sensors.items():
        head = [("Type", type_names[kind])]
        geo[kind] = message("GEO", head + [s for n, X, _ in items for s in _mount(n, X)])
        conf[kind] = message("CONF", head + [s for n, _, extra in items
                                             for s in [("Name", n)] + extra])
        names[kind] = tuple(n.upper() for n, _, _ in items)
    return VehicleDescription(conf=conf, geo=geo, names=names, wheel_radius=float(radius),
                              max_wheel_speed=float(max_wheel_speed))


__all__ = ["GROUND_TRUTH_NAME", "INS_NAME", "SCANNER_NAMES", "VEHICLE_NAME",
           "VICTIM_SENSOR_NAME", "VehicleDescription", "describe_p3at"]
