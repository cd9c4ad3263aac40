"""SocketSensors and DriveSink: a Gamebots client's diagram ends, the socket's two sides.

:class:`SocketSensors` is the source: it holds, per robot, the latest readings its server sent
(``SEN`` INS, GroundTruth, RangeScanner, VictSensor) and outputs them under the names and in
the formats of the in-diagram sensors (the INS's ``ins_pose``, the RangeScanners' ranges for a
:class:`systems.scan_assembler.ScanAssembler`, the VictimSensor's ``detections``), so the
executive, the move controller, the scan assembler and the categorizer run unchanged on what
the socket carries. The client loop (:mod:`diagrams.socket_client`) hands it every line it
received with :meth:`SocketSensors.push` before advancing the simulator, as the Gamebots
runner sets the server's session between steps; nothing inside reads a socket.

:class:`DriveSink` is the other end: each robot's wheel speeds (a MoveController's ``drive``)
as a ``DRIVE {Left l} {Right r}`` line, sent by its forced publish event (the client loop calls
:meth:`DriveSink.ForcedPublish` once per server step) through a ``send(robot, line)`` callable.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem

from models.p3at import POSE_SIZE, SCANNER_DIRECTIONS
from systems.gamebots.protocol import ProtocolError, fmt, message, parse_line
from systems.gamebots.vehicle import SCANNER_NAMES
from systems.gamebots.wire_readings import (message_pose, message_time, parse_ranges,
                                            victim_detections)
from systems.range_scanner import RangeScannerConfig
from systems.wheel_drive import DRIVE_SIZE

SCANNER_DIRECTION_OF = {name.upper(): d for d, name in SCANNER_NAMES.items()}


@dataclasses.dataclass
class RobotReadings:
    """One robot's latest readings off the wire (Drake frame, in m, rad, s)."""

    ins_pose: np.ndarray
    ins_time: float
    ground_truth_pose: np.ndarray
    ranges: dict  # direction -> ranges (+inf no return, -inf too close)
    scan_pose: np.ndarray  # the INS pose of the latest RangeScanner message's instant
    victim_detections: np.ndarray
    messages: int = 0  # sensor messages taken in

    def __deepcopy__(self, memo):
        return RobotReadings(self.ins_pose.copy(), self.ins_time, self.ground_truth_pose.copy(),
                             {d: r.copy() for d, r in self.ranges.items()},
                             self.scan_pose.copy(), self.victim_detections.copy(),
                             self.messages)


class SocketSensors(LeafSystem):
    """The readings a Gamebots server sent, as the in-diagram sensors' output ports.

    .. pydrake_system::

        name: SocketSensors
        output_ports:
        - <robot>.ins_pose
        - <robot>.scan_pose
        - <robot>.ground_truth_pose
        - <robot>.ranges_front
        - <robot>.ranges_left
        - <robot>.ranges_back
        - <robot>.ranges_right
        - <robot>.victim_detections

    Per robot: ``ins_pose`` [x, y, z (m), roll, pitch, yaw (rad)] of the last ``SEN {Type
    INS}`` (the server's INS, with its noise); ``scan_pose`` the INS pose of the instant of the
    last RangeScanner message (the pose to tag those ranges with); ``ground_truth_pose`` the
    last GroundTruth (for metrics only, never for the robots); ``ranges_<d>`` the last
    ``Scanner<D>`` ranges (in m; +inf no return within the maximum range, -inf nearer than the
    minimum); ``victim_detections`` the last VictSensor message as a VictimSensor detection
    vector ([count, message time] then per victim x, y, z (world, through the INS),
    certainty, range, bearing, parts = 0). Abstract state: robot -> :class:`RobotReadings`,
    written only by :meth:`push`.

    Args:
        robots: the robots' names (port prefixes), one server connection each.
        scanner: the range scanners' configuration (rays, range limits), as the server's.
        detection_size: the size of a ``detections`` vector
            (:func:`systems.victim_sensor.detection_size`).
        victim_mount: the victim sensor's origin in the chassis frame, Drake axes (in m), from
            the server's ``GETGEO {Type VictSensor}``.
    """

    def __init__(self, robots, *, scanner: RangeScannerConfig | None = None,
                 detection_size: int, victim_mount=(0.0, 0.0, 0.0)):
        super().__init__()
        self._robots = [str(r) for r in robots]
        self._scanner = dataclasses.replace(scanner) if scanner else RangeScannerConfig()
        self._size, self._mount = int(detection_size), np.array(victim_mount, dtype=float)
        n = self._scanner.num_rays
        initial = {name: RobotReadings(
            ins_pose=np.zeros(POSE_SIZE), ins_time=float("nan"),
            ground_truth_pose=np.zeros(POSE_SIZE),
            ranges={d: np.full(n, np.inf) for d in SCANNER_DIRECTIONS},
            scan_pose=np.zeros(POSE_SIZE), victim_detections=np.zeros(self._size))
            for name in self._robots}
        self._index = self.DeclareAbstractState(Value[object](initial))
        ticket = {self.abstract_state_ticket(self._index)}
        signals = [("ins_pose", POSE_SIZE, lambda r: r.ins_pose),
                   ("scan_pose", POSE_SIZE, lambda r: r.scan_pose),
                   ("ground_truth_pose", POSE_SIZE, lambda r: r.ground_truth_pose)]
        signals += [(f"ranges_{d}", n, lambda r, d=d: r.ranges[d]) for d in SCANNER_DIRECTIONS]
        signals += [("victim_detections", self._size, lambda r: r.victim_detections)]
        for name in self._robots:
            for signal, size, get in signals:
                self.DeclareVectorOutputPort(
                    f"{name}.{signal}", BasicVector(size),
                    lambda context, out, name=name, get=get: out.SetFromVector(
                        get(self.readings(context)[name])),
                    prerequisites_of_calc=ticket)

    @property
    def robots(self) -> list[str]:
        return list(self._robots)

    def readings(self, context) -> dict:
        """Robot -> :class:`RobotReadings` in this system's ``context`` (read only)."""
        return context.get_abstract_state(self._index).get_value()

    def push(self, context, robot: str, lines) -> int:
        """Takes in the server's ``lines`` (without CRLF) for ``robot`` (in order) into this
        system's mutable ``context``; returns how many were sensor messages. Other messages
        (NFO, GEO, STA, SYNC, ERR) and lines that do not parse are skipped."""
        state = copy.deepcopy(self.readings(context))
        r, taken = state[robot], 0
        for line in lines:
            try:
                command = parse_line(line)
            except ProtocolError:
                continue
            if command.name == "SEN" and self._take(r, command):
                taken += 1
        r.messages += taken
        context.get_mutable_abstract_state(self._index).set_value(state)
        return taken

    def _take(self, r: RobotReadings, command) -> bool:
        kind = (command.get("Type") or "").upper()
        if kind == "INS":
            r.ins_pose, r.ins_time = message_pose(command), message_time(command)
        elif kind == "GROUNDTRUTH":
            r.ground_truth_pose = message_pose(command)
        elif kind == "RANGESCANNER":
            d = SCANNER_DIRECTION_OF.get((command.get("Name") or "").upper())
            if d is None:
                return False
            cfg = self._scanner
            r.ranges[d] = parse_ranges(command.require("Range"), num_rays=cfg.num_rays,
                                       min_range=cfg.min_range, max_range=cfg.max_range)
            r.scan_pose = r.ins_pose.copy()
        elif kind == "VICTSENSOR":
            r.victim_detections = victim_detections(command, r.ins_pose,
                                                    mount_xyz=self._mount, size=self._size)
        else:
            return False
        return True


def drive_line(drive) -> str:
    """``DRIVE {Left l} {Right r}`` (CRLF-terminated) of [left, right] wheel speeds (rad/s)."""
    left, right = (float(v) for v in drive)
    return message("DRIVE", [("Left", fmt(left, 4)), ("Right", fmt(right, 4))])


class DriveSink(LeafSystem):
    """Each robot's wheel speeds as DRIVE commands to its server connection.

    .. pydrake_system::

        name: DriveSink
        input_ports:
        - <robot>.drive

    ``<robot>.drive``: [left, right] wheel speeds (in rad/s), a MoveController's ``drive``.
    Its forced publish event sends every robot's ``DRIVE`` line through ``send(robot, line)``
    (the client loop publishes it once per server step; a DRIVE stays in effect until the
    next, so each step's line is the wheel speeds from then on).
    """

    def __init__(self, robots, send):
        super().__init__()
        self._robots, self._send = [str(r) for r in robots], send
        self._inputs = {name: self.DeclareVectorInputPort(f"{name}.drive", DRIVE_SIZE)
                        for name in self._robots}
        self.DeclareForcedPublishEvent(self._publish)

    def _publish(self, context):
        for name, port in self._inputs.items():
            self._send(name, drive_line(port.Eval(context)))


__all__ = ["DriveSink", "RobotReadings", "SocketSensors", "drive_line"]
