"""FaultSchedule: the faults of a mission (:mod:`systems.fault_config`) as signals the robots'
systems read.

One system for the whole team. It watches each faulted robot's triggers (its SCAN sweeps, its
finished primitives, the ground-truth cell it stands in), records the time each fault began in
its discrete state, and from that state and the time writes per robot what is broken now. The
consumers read these on optional inputs that change nothing when left unconnected:

* ``robotK.motor_gains`` -> :class:`~systems.wheel_drive.WheelDrive` ``motor_gains``;
* ``robotK.scanner_fault`` -> each :class:`~systems.range_scanner.RangeScanner` ``fault``;
* ``robotK.victim_fault`` -> :class:`~systems.victim_sensor.VictimSensor` ``fault``;
* ``robotK.ins_drift`` -> :class:`~systems.ins.Ins` ``drift``;
* ``robotK.comms`` -> :class:`~systems.frontier_map.FrontierMap` ``robotK.comms``;
* ``spatial_forces`` -> the plant's ``applied_spatial_force`` input (the flips).

:func:`diagrams.faults.AddFaultSchedule` adds and wires it; :mod:`systems.fault_report` turns
its state into the ``faults`` list of ``metrics.json``.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RollPitchYaw
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce_
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from models.p3at import POSE_SIZE
from systems.fault_config import FaultConfig
from systems.primitives import STATUS_SIZE, Status

# Scanner / victim-sensor fault modes (first element of their fault vectors).
SENSOR_OK, SENSOR_BLIND, SENSOR_NOISY = 0.0, 1.0, 2.0
SENSOR_FAULT_SIZE = 2  # [mode, noise]
# The flip: a roll torque about the chassis' forward axis (N m), applied from the fault's start
# until the chassis is this far over (its z axis from the vertical; gravity then lays it on its
# back) or for at most FLIP_PUSH_S; once over, never again (the robot must not roll on).
FLIP_TORQUE = 60.0
FLIP_UNTIL_TILT = math.radians(100.0)
FLIP_PUSH_S = 3.0
# Per fault in the state vector: start time (NaN: not yet), events counted, the last event
# input seen (scanning flag or primitive seq); a flip's count is 1 once it is over.
_START, _COUNT, _LAST = 0, 1, 2
_PER_FAULT = 3


def _tilt_cos(pose) -> float:
    """cos of the chassis z axis' angle from the vertical, from [.., roll, pitch, yaw]."""
    return math.cos(pose[3]) * math.cos(pose[4])


def _active_until(fault: FaultConfig, start: float) -> float:
    return math.inf if fault.duration is None else start + fault.duration


class FaultSchedule(LeafSystem):
    """What is broken on each robot, when (see the module docstring).

    .. pydrake_system::

        name: FaultSchedule
        input_ports:
        - robot1.ground_truth_pose
        - robot1.status
        - robot1.scanning
        - ...
        output_ports:
        - robot1.motor_gains
        - robot1.scanner_fault
        - robot1.victim_fault
        - robot1.ins_drift
        - robot1.comms
        - ...
        - spatial_forces

    Inputs per robot: ``ground_truth_pose`` [x, y, z (m), roll, pitch, yaw (rad)] (GROUND TRUTH:
    the rubble trigger and the flip's torque axis), ``status`` [state, seq, ...] of the move
    controller (the primitive trigger), ``scanning`` [0 or 1] (the scan trigger). Outputs per
    robot: ``motor_gains`` [left, right] (1 = sound, 0 = dead); ``scanner_fault`` and
    ``victim_fault`` [mode (:data:`SENSOR_OK`, :data:`SENSOR_BLIND`, :data:`SENSOR_NOISY`),
    noise]; ``ins_drift`` [rad per m]; ``comms`` [1 = messages reach the team map, 0 = lost].
    ``spatial_forces``: the list of ExternallyAppliedSpatialForce of the flips under way.

    State (discrete): per fault its start time (NaN until triggered; a time trigger's is set
    from the start), its event count and the last event input seen, updated every ``period``
    s. Outputs depend on that state and the time only (``spatial_forces`` also on the poses).

    Args:
        robots: the robots' names (port prefixes), in order.
        faults: (robot name, :class:`FaultConfig`) pairs.
        grid: the world's :class:`~worlds.grid.Grid` (the rubble trigger's cells).
        rubble_cells: the (row, col) of small-rubble cells (GROUND TRUTH).
        chassis_bodies: robot name -> its chassis BodyIndex (the flip's body).
        period: the trigger poll's period (in seconds).
    """

    def __init__(self, robots, faults, *, grid, rubble_cells=(), chassis_bodies=None,
                 period: float = 0.05):
        super().__init__()
        self._robots = [str(r) for r in robots]
        self._faults = [(str(name), fault) for name, fault in faults]
        for name, fault in self._faults:
            if name not in self._robots:
                raise ValueError(f"FaultSchedule: fault {fault.describe()!r} names robot "
                                 f"{name!r}, not one of {', '.join(self._robots)}")
            fault.validate(where=f"FaultSchedule fault {fault.describe()!r}")
        if not period > 0:
            raise ValueError(f"FaultSchedule: period must be > 0 (in seconds), got {period!r}")
        self._grid, self._rubble = grid, frozenset(tuple(c) for c in rubble_cells)
        self._chassis = dict(chassis_bodies or {})
        missing = [n for n, f in self._faults if f.kind == "flip" and n not in self._chassis]
        if missing:
            raise ValueError(f"FaultSchedule: flips of {missing} need chassis_bodies")
        initial = np.zeros(_PER_FAULT * len(self._faults))
        for i, (_, fault) in enumerate(self._faults):
            initial[i * _PER_FAULT + _START] = fault.at if fault.trigger == "time" else math.nan
            initial[i * _PER_FAULT + _LAST] = 0.0
        self._state_index = self.DeclareDiscreteState(initial)
        self._pose, self._status, self._scanning = {}, {}, {}
        for name in self._robots:
            self._pose[name] = self.DeclareVectorInputPort(f"{name}.ground_truth_pose", POSE_SIZE)
            self._status[name] = self.DeclareVectorInputPort(f"{name}.status", STATUS_SIZE)
            self._scanning[name] = self.DeclareVectorInputPort(f"{name}.scanning", 1)
        if any(f.trigger != "time" or f.kind == "flip" for _, f in self._faults):
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._poll)
        ticket = {self.discrete_state_ticket(self._state_index), self.time_ticket()}
        for name in self._robots:
            for signal, size, calc in (("motor_gains", 2, self._calc_motor),
                                       ("scanner_fault", SENSOR_FAULT_SIZE, self._calc_scanner),
                                       ("victim_fault", SENSOR_FAULT_SIZE, self._calc_victim),
                                       ("ins_drift", 1, self._calc_drift),
                                       ("comms", 1, self._calc_comms)):
                self.DeclareVectorOutputPort(
                    f"{name}.{signal}", BasicVector(size),
                    lambda context, out, name=name, calc=calc: out.SetFromVector(
                        calc(self._active(context, name))),
                    prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce_[float]()]),
            self._calc_forces,
            prerequisites_of_calc=ticket | {self._pose[n].ticket() for n in self._robots})

    @property
    def faults(self) -> list[tuple[str, FaultConfig]]:
        """The (robot name, fault) pairs, in the order of :meth:`starts`."""
        return list(self._faults)

    def starts(self, context) -> list[float | None]:
        """Each fault's start time (s) in this system's ``context``; None if not triggered (a
        time trigger counts from its time on)."""
        x = context.get_discrete_state(self._state_index).get_value()
        t = context.get_time()
        out = []
        for i, (_, fault) in enumerate(self._faults):
            start = float(x[i * _PER_FAULT + _START])
            out.append(None if math.isnan(start) or start > t + 1e-9 else start)
        return out

    # ---- triggers ------------------------------------------------------------------------------
    def _poll(self, context, discrete_state):
        x = context.get_discrete_state(self._state_index).get_value().copy()
        t = context.get_time()
        changed = False
        for i, (name, fault) in enumerate(self._faults):
            j = i * _PER_FAULT
            if fault.kind == "flip" and x[j + _START] <= t and not x[j + _COUNT] and \
                    _tilt_cos(self._pose[name].Eval(context)) < math.cos(FLIP_UNTIL_TILT):
                x[j + _COUNT] = 1.0  # over: the push is done
                changed = True
            if fault.trigger == "time" or not math.isnan(x[j + _START]):
                continue
            if fault.trigger == "scan":
                flag = float(self._scanning[name].Eval(context)[0] > 0.5)
                if flag and not x[j + _LAST]:
                    x[j + _COUNT] += 1
                changed |= flag != x[j + _LAST]
                x[j + _LAST] = flag
                hit = x[j + _COUNT] >= fault.n
            elif fault.trigger == "primitive":
                state, seq = self._status[name].Eval(context)[:2]
                if seq != x[j + _LAST] and int(state) in (Status.DONE, Status.STUCK):
                    x[j + _COUNT] += 1
                    x[j + _LAST] = seq
                    changed = True
                hit = x[j + _COUNT] >= fault.n
            else:  # rubble
                pose = self._pose[name].Eval(context)
                hit = self._grid.cell_of(pose[0], pose[1]) in self._rubble
            if hit:
                x[j + _START] = t
                changed = True
        if not changed:
            return EventStatus.DidNothing()
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)
        return EventStatus.Succeeded()

    def _active(self, context, name: str) -> list[FaultConfig]:
        """The faults of robot ``name`` active at the context's time."""
        x = context.get_discrete_state(self._state_index).get_value()
        t = context.get_time()
        out = []
        for i, (robot, fault) in enumerate(self._faults):
            start = x[i * _PER_FAULT + _START]
            if robot == name and start <= t < _active_until(fault, start):
                out.append(fault)
        return out

    # ---- outputs -------------------------------------------------------------------------------
    @staticmethod
    def _calc_motor(active) -> list[float]:
        gains = [1.0, 1.0]
        for f in active:
            if f.kind in ("motor_dead", "motor_weak", "kill"):
                g = f.magnitude if f.kind == "motor_weak" else 0.0
                for k, side in enumerate(("left", "right")):
                    if f.kind == "kill" or f.side in (side, "both"):
                        gains[k] *= g
        return gains

    @staticmethod
    def _sensor(active, blind: str, noisy: str) -> list[float]:
        if any(f.kind in (blind, "kill") for f in active):
            return [SENSOR_BLIND, 0.0]
        noise = [f.magnitude for f in active if f.kind == noisy]
        return [SENSOR_NOISY, max(noise)] if noise else [SENSOR_OK, 0.0]

    def _calc_scanner(self, active):
        return self._sensor(active, "scanner_blind", "scanner_noisy")

    def _calc_victim(self, active):
        return self._sensor(active, "victim_blind", "victim_noisy")

    @staticmethod
    def _calc_drift(active):
        return [sum(f.magnitude for f in active if f.kind == "ins_drift")]

    @staticmethod
    def _calc_comms(active):
        return [0.0 if any(f.kind in ("comms_drop", "kill") for f in active) else 1.0]

    def _calc_forces(self, context, output):
        x = context.get_discrete_state(self._state_index).get_value()
        t = context.get_time()
        forces = []
        for i, (name, fault) in enumerate(self._faults):
            start = x[i * _PER_FAULT + _START]
            if fault.kind != "flip" or not start <= t < start + FLIP_PUSH_S or \
                    x[i * _PER_FAULT + _COUNT]:
                continue
            pose = self._pose[name].Eval(context)
            if _tilt_cos(pose) < math.cos(FLIP_UNTIL_TILT):
                continue  # over far enough: gravity finishes the roll
            roll, pitch, yaw = pose[3:6]
            axis = RollPitchYaw(roll, pitch, yaw).ToRotationMatrix().matrix()[:, 0]
            force = ExternallyAppliedSpatialForce_[float]()
            force.body_index = self._chassis[name]
            force.p_BoBq_B = np.zeros(3)
            force.F_Bq_W = SpatialForce(FLIP_TORQUE * axis, np.zeros(3))
            forces.append(force)
        output.set_value(forces)


__all__ = ["FLIP_TORQUE", "FaultSchedule", "SENSOR_BLIND", "SENSOR_FAULT_SIZE", "SENSOR_NOISY",
           "SENSOR_OK"]
