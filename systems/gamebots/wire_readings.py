"""What a Gamebots client reads off the wire, in the in-diagram sensors' formats.

The inverse of the server's messages (:mod:`systems.gamebots.system`), for a client that runs
our own systems on what the socket carries (:mod:`systems.gamebots.socket_sensors`):

* :func:`message_pose`: a ``SEN`` GroundTruth or INS message's ``{Location} {Orientation}`` as a
  Drake pose [x, y, z, roll, pitch, yaw] (the INS's ``ins_pose`` layout);
* :func:`parse_ranges`: a RangeScanner's ``{Range d1,d2,...}`` as a RangeScanner output
  (+inf where nothing returned within the maximum range, -inf nearer than the minimum);
* :func:`victim_detections`: a VictSensor message as a VictimSensor ``detections`` vector
  (world-frame positions through the INS pose of the same instant);
* :func:`geo_mounts`: a ``GEO`` reply's sensor mounts as 4 x 4 poses in the robot's (Drake)
  body frame, e.g. the four scanners' ``X_BS`` for the TerrainCategorizer.

Every message's ``{Time}`` is :func:`message_time`. Functions of the parsed line only (no
system, no socket); they read and write nothing.
"""

from __future__ import annotations

import math

import numpy as np

from systems.gamebots.protocol import (Command, RANGE_DECIMALS, from_wire_rpy, from_wire_xyz,
                                       parse_number, parse_vector)
from systems.scan_points import pose_to_matrix
from systems.victim_sensor import DETECTION_FIELDS

# A wire range within this of the maximum (minimum) range is "no return" ("too close"): the
# server writes those as the limits, rounded to RANGE_DECIMALS.
RANGE_SLACK = 0.5 * 10.0 ** -RANGE_DECIMALS


def message_time(command: Command) -> float:
    """The message's ``{Time}`` (in s); NaN when it has none."""
    value = command.get("Time")
    return parse_number(value, "Time") if value else math.nan


def message_pose(command: Command) -> np.ndarray:
    """[x, y, z, roll, pitch, yaw] in Drake's world frame of a message's Location and
    Orientation (wire frame)."""
    xyz = from_wire_xyz(parse_vector(command.require("Location"), "Location"))
    rpy = from_wire_rpy(parse_vector(command.require("Orientation"), "Orientation"))
    return np.array([*xyz, *rpy], dtype=float)


def parse_ranges(text: str, *, num_rays: int, min_range: float, max_range: float
                 ) -> np.ndarray:
    """A ``{Range ...}`` value as ``num_rays`` ranges (in m; +inf = no return, -inf = too
    close). ValueError when the count differs (another scanner than the one configured)."""
    values = np.array([parse_number(v, "Range") for v in text.split(",")], dtype=float)
    if values.size != num_rays:
        raise ValueError(f"a RangeScanner message has {values.size} readings, this client's "
                         f"scanner {num_rays}")
    values[values >= max_range - RANGE_SLACK] = math.inf
    values[values <= min_range + RANGE_SLACK] = -math.inf
    return values


def _mount_matrix(location: str, orientation: str) -> np.ndarray:
    xyz = from_wire_xyz(parse_vector(location, "Location"))
    rpy = from_wire_rpy(parse_vector(orientation, "Orientation"))
    return pose_to_matrix(np.array([*xyz, *rpy]))


def geo_mounts(command: Command) -> dict[str, np.ndarray]:
    """Sensor name -> its mount X_BS (4 x 4, Drake axes, in the chassis frame) of a GEO reply
    (``{Name N} {Location ...} {Orientation ...} ...`` per sensor)."""
    out, name, location = {}, None, None
    for key, value in command.args:
        k = key.lower()
        if k == "name":
            name, location = value, None
        elif k == "location":
            location = value
        elif k == "orientation" and name is not None and location is not None:
            out[name] = _mount_matrix(location, value)
    return out


def victim_detections(command: Command, ins_pose, *, mount_xyz, size: int) -> np.ndarray:
    """A VictSensor message as a ``detections`` vector of ``size`` entries ([count, time] then
    :data:`systems.victim_sensor.DETECTION_FIELDS` per victim): each ``{Location}`` (relative to
    the sensor, whose origin is ``mount_xyz`` in the chassis frame, Drake axes) moved into the
    world through ``ins_pose`` (the INS pose of the message's instant). ``parts`` is not on the
    wire (0)."""
    k = len(DETECTION_FIELDS)
    out = np.zeros(size)
    out[1] = message_time(command)
    X_WB = pose_to_matrix(np.asarray(ins_pose, dtype=float))
    mount = np.asarray(mount_xyz, dtype=float)
    found, location = 0, None
    for key, value in command.args:
        if key.lower() == "location":
            location = np.array(from_wire_xyz(parse_vector(value, "Location")))
        elif key.lower() == "certainty" and location is not None:
            if 2 + (found + 1) * k > size:
                break
            point_W = X_WB[:3, :3] @ (location + mount) + X_WB[:3, 3]
            out[2 + found * k: 2 + (found + 1) * k] = [
                *point_W, parse_number(value, "Certainty"), float(np.linalg.norm(location)),
                math.atan2(location[1], location[0]), 0.0]
            found, location = found + 1, None
    out[0] = found
    return out


__all__ = ["RANGE_SLACK", "geo_mounts", "message_pose", "message_time", "parse_ranges",
           "victim_detections"]
