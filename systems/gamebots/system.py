"""GamebotsServer: the USARSim Gamebots server as a LeafSystem of the diagram.

From a periodic unrestricted update it pumps its link (the loopback socket,
:class:`systems.gamebots.server.GamebotsListener`, or a replayed log) and applies every event to
the session (:func:`systems.gamebots.session.handle_event`), answering the client at once; the
session is the system's abstract state. It outputs each pool robot's wheel speeds (the last
DRIVE, zero unless the robot is ACTIVE) for its :class:`systems.wheel_drive.WheelDrive`, and from
periodic publish events sends the ACTIVE robots' sensors to their clients: ``SEN`` GroundTruth,
INS, RangeScanner (one message per scanner), VictSensor, and ``STA`` with the battery.

Spawning and parking (moving a robot into or out of the world) change the plant's state, which
no event of another system may write: the runner in :mod:`diagrams.gamebots` does it between two
pumps, then marks the robot ACTIVE or PARKED with :meth:`GamebotsServer.set_session`.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
from pydrake.common.value import Value
from pydrake.math import RollPitchYaw
from pydrake.systems.framework import BasicVector, LeafSystem

from systems.gamebots.protocol import (ANGLE_DECIMALS, TIME_DECIMALS, fmt, fmt_vector, message,
                                       pose_segments, range_values, to_wire_rpy, to_wire_xyz)
from systems.gamebots.session import Phase, RobotSlot, SessionInfo, SessionState, handle_event
from systems.gamebots.vehicle import (GROUND_TRUTH_NAME, INS_NAME, SCANNER_NAMES,
                                      VICTIM_SENSOR_NAME)
from systems.ground_truth import POSE_SIZE
from systems.range_scanner import SCANNER_DIRECTIONS, RangeScannerConfig
from systems.victim_sensor import decode_detections
from systems.wheel_drive import BATTERY_SIZE, DRIVE_SIZE


@dataclasses.dataclass
class GamebotsConfig:
    """Rates of the Gamebots server (all in simulated seconds)."""

    # How often the link is read and commands applied (and the runner spawns robots).
    pump_period: float = 0.05
    # Periods of the SEN messages of each sensor and of the STA message.
    ground_truth_period: float = 0.2
    ins_period: float = 0.2
    range_scanner_period: float = 0.2
    victim_sensor_period: float = 1.0
    status_period: float = 1.0

    def validate(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not value > 0:
                raise ValueError(f"GamebotsConfig.{field.name} must be > 0 (in s), "
                                 f"got {value!r}")


# Per-robot input port suffixes (sizes: a pose, the battery, the detections, a scan).
ROBOT_INPUTS = ("ground_truth_pose", "ins_pose", "battery", "victim_detections") + tuple(
    f"ranges_{d}" for d in SCANNER_DIRECTIONS)


class GamebotsServer(LeafSystem):
    """The Gamebots server of a pool of P3ATs.

    .. pydrake_system::

        name: GamebotsServer
        input_ports:
        - <robot>.ground_truth_pose
        - <robot>.ins_pose
        - <robot>.battery
        - <robot>.victim_detections
        - <robot>.ranges_front
        - <robot>.ranges_left
        - <robot>.ranges_back
        - <robot>.ranges_right
        output_ports:
        - <robot>.drive
        - <robot>.active

    One group of ports per pool robot ``<robot>`` (its model instance name). Inputs: the
    robot's GroundTruth and INS poses ([x, y, z, roll, pitch, yaw], Drake world frame), its
    battery ([charge (J), fraction]), its VictimSensor detections and its four RangeScanners'
    ranges (read only while it is ACTIVE, when a message is due: a scanner renders only then).
    Outputs: ``drive`` = [left, right] wheel speeds (in rad/s) for its WheelDrive, ``active`` =
    [1] while it is ACTIVE, else [0] (enables its victim sensor). Abstract state: the
    :class:`systems.gamebots.session.SessionState`.

    Args:
        link: the server's link (``poll(time)``, ``send(client, text)``).
        info: the world and the vehicle as the session answers them.
        robots: the pool's model instance names, in slot order.
        config: the rates.
        scanner: the range scanners' configuration (FOV, rays, range limits).
        detection_size: the size of a VictimSensor's ``detections`` port.
        idle_power: the robot's power draw at rest (in W), the floor of the battery estimate.
        victim_mount: the victim sensor's origin in the robot's (chassis) frame, Drake axes (in
            m); VictSensor locations are relative to it, as USARSim's are to its sensor.
    """

    def __init__(self, link, info: SessionInfo, robots, *, config: GamebotsConfig | None = None,
                 scanner: RangeScannerConfig, detection_size: int, idle_power: float,
                 victim_mount=(0.0, 0.0, 0.0)):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else GamebotsConfig()
        config.validate()
        self._link, self._info, self._robots = link, info, list(robots)
        self._scanner, self._idle = dataclasses.replace(scanner), float(idle_power)
        self._victim_mount = np.array(victim_mount, dtype=float)
        sizes = {"ground_truth_pose": POSE_SIZE, "ins_pose": POSE_SIZE,
                 "battery": BATTERY_SIZE, "victim_detections": detection_size}
        self._inputs = [{s: self.DeclareVectorInputPort(f"{name}.{s}",
                                                        sizes.get(s, scanner.num_rays))
                         for s in ROBOT_INPUTS} for name in self._robots]
        initial = SessionState(robots=[RobotSlot(model=name) for name in self._robots])
        self._state_index = self.DeclareAbstractState(Value[object](initial))
        ticket = {self.abstract_state_ticket(self._state_index)}
        outputs = (("drive", DRIVE_SIZE, self._drive), ("active", 1, self._active))
        for k, name in enumerate(self._robots):
            for signal, size, calc in outputs:
                self.DeclareVectorOutputPort(
                    f"{name}.{signal}", BasicVector(size),
                    lambda context, out, k=k, calc=calc: out.SetFromVector(calc(context, k)),
                    prerequisites_of_calc=ticket)
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.pump_period, 0.0, self._pump)
        # Sensor messages go out a pump after the updates of their time, so that a message
        # reads the sensors updated at its period rather than the period before.
        offset = config.pump_period
        for period, build in ((config.ground_truth_period, self._ground_truth),
                              (config.ins_period, self._ins),
                              (config.range_scanner_period, self._ranges),
                              (config.victim_sensor_period, self._victims),
                              (config.status_period, self._status)):
            self.DeclarePeriodicPublishEvent(
                period, offset, lambda context, build=build: self._publish(context, build))

    @property
    def robots(self) -> list[str]:
        return list(self._robots)

    @property
    def config(self) -> GamebotsConfig:
        return dataclasses.replace(self._config)

    def session(self, context) -> SessionState:
        """The session in this system's ``context``."""
        return context.get_abstract_state(self._state_index).get_value()

    def set_session(self, context, state: SessionState) -> None:
        """Replaces the session in this system's (mutable) ``context``: the runner's hook after
        it moved robots in or out of the world."""
        context.get_mutable_abstract_state(self._state_index).set_value(copy.deepcopy(state))

    def _drive(self, context, k: int) -> np.ndarray:
        slot = self.session(context).robots[k]
        if slot.phase != Phase.ACTIVE:
            return np.zeros(DRIVE_SIZE)
        return np.array([slot.left, slot.right])

    def _active(self, context, k: int) -> np.ndarray:
        return np.array([float(self.session(context).robots[k].phase == Phase.ACTIVE)])

    def _pump(self, context, state):
        s = copy.deepcopy(self.session(context))
        positions = {k: self._inputs[k]["ground_truth_pose"].Eval(context)[:3]
                     for k, slot in enumerate(s.robots) if slot.phase == Phase.ACTIVE}
        for event in self._link.poll(context.get_time()):
            for client, text in handle_event(s, event, self._info, positions):
                self._link.send(client, text)
        state.get_mutable_abstract_state(self._state_index).set_value(s)

    # ---- the sensor messages -------------------------------------------------------------------
    def _publish(self, context, build):
        head = [("Time", fmt(context.get_time(), TIME_DECIMALS))]
        for k, slot in enumerate(self.session(context).robots):
            if slot.phase == Phase.ACTIVE:
                for text in build(context, k, slot, head):
                    self._link.send(slot.client, text)

    def _ground_truth(self, context, k, slot, head):
        pose = self._inputs[k]["ground_truth_pose"].Eval(context)
        return [message("SEN", head + [("Type", "GroundTruth"), ("Name", GROUND_TRUTH_NAME)]
                        + pose_segments(pose[:3], pose[3:]))]

    def _ins(self, context, k, slot, head):
        pose = self._inputs[k]["ins_pose"].Eval(context)
        return [message("SEN", head + [("Type", "INS"), ("Name", INS_NAME)]
                        + pose_segments(pose[:3], pose[3:]))]

    def _ranges(self, context, k, slot, head):
        cfg = self._scanner
        resolution = fmt(cfg.fov / (cfg.num_rays - 1), ANGLE_DECIMALS)
        out = []
        for d in SCANNER_DIRECTIONS:
            ranges = self._inputs[k][f"ranges_{d}"].Eval(context)
            out.append(message("SEN", head + [
                ("Type", "RangeScanner"), ("Name", SCANNER_NAMES[d]),
                ("Resolution", resolution), ("FOV", fmt(cfg.fov, ANGLE_DECIMALS)),
                ("Range", range_values(ranges, min_range=cfg.min_range,
                                       max_range=cfg.max_range))]))
        return out

    def _victims(self, context, k, slot, head):
        when, found = decode_detections(self._inputs[k]["victim_detections"].Eval(context))
        segments = head + [("Type", "VictSensor"), ("Name", VICTIM_SENSOR_NAME)]
        if when < slot.spawn_time or not found:
            return [message("SEN", segments + [("Status", "NoVictims")])]
        ins = self._inputs[k]["ins_pose"].Eval(context)
        R_WB = RollPitchYaw(ins[3:]).ToRotationMatrix().matrix()
        for d in found:
            p_S = R_WB.T @ (np.array([d["x"], d["y"], d["z"]]) - ins[:3]) - self._victim_mount
            bearing = math.atan2(p_S[1], p_S[0])
            elevation = math.atan2(p_S[2], math.hypot(p_S[0], p_S[1]))
            segments += [("PartName", "Victim"),
                         ("Location", fmt_vector(to_wire_xyz(p_S), 3)),
                         ("Orientation", fmt_vector(to_wire_rpy((0.0, -elevation, bearing)),
                                                    ANGLE_DECIMALS)),
                         ("Certainty", fmt(d["certainty"], 2))]
        return [message("SEN", segments)]

    def _status(self, context, k, slot, head):
        charge = float(self._inputs[k]["battery"].Eval(context)[0])
        elapsed = context.get_time() - slot.spawn_time
        power = self._idle
        if elapsed > 0:
            power = max(power, (slot.spawn_charge - charge) / elapsed)
        seconds = int(charge / power) if power > 0 else 0
        return [message("STA", head + [("Type", "GroundVehicle"), ("LightToggle", "False"),
                                       ("LightIntensity", "0"), ("Battery", str(seconds))])]


__all__ = ["GamebotsConfig", "GamebotsServer", "ROBOT_INPUTS"]
