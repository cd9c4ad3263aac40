"""The faults a mission can be given on purpose: :class:`FaultConfig` and its compact text form.

A fault breaks one robot, from a trigger on, for an interval or for good. The kinds
(:data:`FAULT_KINDS`):

=================  ==========================================================================
kind               what breaks (``value``: its size, default in :data:`DEFAULT_VALUES`)
=================  ==========================================================================
``flip``           the robot is rolled onto its back by a torque about its heading through the
                   plant's applied-force port (a real flip in the physics; permanent)
``motor_dead``     the ``side`` wheel motors (``left``, ``right`` or ``both``) hold their
                   wheels at rest (an unpowered geared motor does not turn freely)
``motor_weak``     the ``side`` motors reach only ``value`` (0..1) of the commanded speed
``scanner_blind``  the four range scanners return no reading (NaN: neither a return nor a
                   miss), so the robot's scans hold nothing for the map
``scanner_noisy``  the range scanners' relative range noise is raised by ``value``
``victim_blind``   the victim sensor takes no reading (its detections keep the last update)
``victim_noisy``   the victim sensor's location noise becomes ``value`` (m per m of range)
``ins_drift``      the INS heading drifts by ``value`` rad per metre travelled
``comms_drop``     the robot's messages to the team map (scans, visits, victim tags) are lost
``kill``           the robot dies: motors dead, every sensor blind, no messages (permanent)
=================  ==========================================================================

Triggers (``trigger``, ``on=`` in the text form; :data:`FAULT_TRIGGERS`): ``time`` (at
simulated time ``at``), ``scan`` (when the robot's ``n``-th SCAN sweep begins), ``primitive``
(when its ``n``-th primitive ends, DONE or STUCK) and ``rubble`` (when its chassis first enters
a small-rubble cell; ground truth).
``duration`` (``for`` in the text form) is how long the fault lasts (s); None (left out) is
until the mission ends. ``flip`` and ``kill`` are permanent.

In a scenario (``Scenario.faults``)::

    faults:
      - {robot: 1, kind: scanner_blind, at: 30, duration: 20}
      - {robot: 2, kind: motor_weak, side: left, value: 0.3, trigger: scan, n: 2}

and on ``scripts/run_mission.py``'s command line (:func:`parse_fault`)::

    --fault "robot=1 kind=scanner_blind at=30 for=20" --fault "robot=2 kind=flip on=rubble"

Reads and writes nothing.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Optional

from fileio import UserError

FAULT_KINDS = ("flip", "motor_dead", "motor_weak", "scanner_blind", "scanner_noisy",
               "victim_blind", "victim_noisy", "ins_drift", "comms_drop", "kill")
FAULT_TRIGGERS = ("time", "scan", "primitive", "rubble")
SIDES = ("left", "right", "both")
PERMANENT_KINDS = ("flip", "kill")
MOTOR_KINDS = ("motor_dead", "motor_weak")
# kind -> (default value, lowest, highest, unit) of the kinds that take a value.
DEFAULT_VALUES = {
    "motor_weak": (0.3, 0.0, 1.0, "fraction of the commanded wheel speed"),
    "scanner_noisy": (0.03, 0.0, 1.0, "relative range noise added"),
    "victim_noisy": (0.3, 0.0, 10.0, "location noise, m per m of range"),
    "ins_drift": (0.05, -1.0, 1.0, "heading drift, rad per m travelled"),
}
# Text-form keys -> FaultConfig fields ("for" is a Python keyword, "on" YAML's true).
_TEXT_KEYS = {"robot": "robot", "kind": "kind", "at": "at", "for": "duration",
              "duration": "duration", "on": "trigger", "trigger": "trigger", "n": "n",
              "side": "side", "value": "value"}
_ALIASES = ("duration", "trigger")


@dataclasses.dataclass
class FaultConfig:
    """One fault of a mission (see the module docstring)."""

    # The robot's number (Scenario.robots[*].number).
    robot: int = 1
    # One of FAULT_KINDS.
    kind: str = "scanner_blind"
    # One of FAULT_TRIGGERS (``on=`` in the text form; not ``on`` in YAML, which reads it as
    # true).
    trigger: str = "time"
    # With trigger: time, the fault's start (in simulated seconds); other triggers leave it 0.
    at: float = 0.0
    # With trigger: scan or primitive, the count of the event that starts the fault (1 = first).
    n: int = 1
    # How long it lasts (in seconds); None: until the mission ends. None for flip and kill.
    duration: Optional[float] = None
    # Motor kinds: which side's motors (left, right, both).
    side: str = "both"
    # The fault's size for the kinds of DEFAULT_VALUES (None: the default there).
    value: Optional[float] = None

    @property
    def magnitude(self) -> float:
        """``value``, or the kind's default (0 for kinds without one)."""
        if self.value is not None:
            return float(self.value)
        return DEFAULT_VALUES[self.kind][0] if self.kind in DEFAULT_VALUES else 0.0

    def describe(self) -> str:
        """The fault in the text form of :func:`parse_fault`."""
        parts = [f"robot={self.robot}", f"kind={self.kind}"]
        parts.append(f"at={self.at:g}" if self.trigger == "time" else f"on={self.trigger}")
        if self.trigger in ("scan", "primitive"):
            parts.append(f"n={self.n}")
        if self.duration is not None:
            parts.append(f"for={self.duration:g}")
        if self.kind in MOTOR_KINDS:
            parts.append(f"side={self.side}")
        if self.kind in DEFAULT_VALUES:
            parts.append(f"value={self.magnitude:g}")
        return " ".join(parts)

    def validate(self, robots=None, where: str = "fault") -> None:
        """Raises ValueError naming ``where`` (e.g. ``Scenario.faults[0]``) and the field;
        ``robots``: the scenario's robot numbers, which ``robot`` must be one of."""
        def bad(msg):
            raise UserError(where, f"{msg}")

        if self.kind not in FAULT_KINDS:
            bad(f"kind {self.kind!r} is unknown; expected one of {', '.join(FAULT_KINDS)}")
        if self.trigger not in FAULT_TRIGGERS:
            bad(f"trigger (on) {self.trigger!r} is unknown; expected one of "
                f"{', '.join(FAULT_TRIGGERS)}")
        if int(self.robot) != self.robot or (robots is not None and self.robot not in robots):
            bad(f"robot {self.robot!r} is not a robot of the scenario"
                + (f" (robots {sorted(robots)})" if robots is not None else ""))
        if not (math.isfinite(self.at) and self.at >= 0):
            bad(f"at must be a time >= 0 (in seconds), got {self.at!r}")
        if self.trigger != "time" and self.at != 0:
            bad(f"at is the start time of trigger (on) time; with {self.trigger} leave it out")
        if int(self.n) != self.n or self.n < 1:
            bad(f"n must be an integer >= 1 (the n-th {self.trigger}), got {self.n!r}")
        if self.duration is not None:
            if self.kind in PERMANENT_KINDS:
                bad(f"a {self.kind} is permanent: leave duration (for) out")
            if not (math.isfinite(self.duration) and self.duration > 0):
                bad(f"duration (for) must be > 0 (in seconds), got {self.duration!r}")
        if self.side not in SIDES:
            bad(f"side {self.side!r} is unknown; expected one of {', '.join(SIDES)}")
        if self.side != "both" and self.kind not in MOTOR_KINDS:
            bad(f"side is for the motor kinds ({', '.join(MOTOR_KINDS)}), not {self.kind}")
        if self.value is not None:
            if self.kind not in DEFAULT_VALUES:
                bad(f"a {self.kind} takes no value (only {', '.join(DEFAULT_VALUES)} do)")
            _, lo, hi, unit = DEFAULT_VALUES[self.kind]
            if not (math.isfinite(self.value) and lo <= self.value <= hi):
                bad(f"value of a {self.kind} ({unit}) must be in [{lo:g}, {hi:g}], "
                    f"got {self.value!r}")


def _number(key: str, text: str, kind: type, where: str):
    try:
        return kind(text)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise UserError(where, f"{key}={text!r} is not {what}") from None


def parse_fault(text: str, robots=None, where: str = "--fault") -> FaultConfig:
    """A :class:`FaultConfig` from its compact text form: space-separated ``key=value`` pairs
    with keys robot, kind, at, for (or duration), on (or trigger), n, side, value, e.g. ``"robot=1
    kind=scanner_blind at=30 for=20"``; validated (``robots``: the scenario's robot numbers).
    Raises ValueError naming ``where`` and the bad pair."""
    fields: dict = {}
    for item in text.split():
        key, sep, raw = item.partition("=")
        if not sep or not raw:
            raise UserError(where, f"{item!r} is not key=value (e.g. robot=1 kind=flip at=30)")
        if key not in _TEXT_KEYS:
            raise UserError(where, f"unknown key {key!r}; expected one of "
                             f"{', '.join(k for k in _TEXT_KEYS if k not in _ALIASES)}")
        name = _TEXT_KEYS[key]
        if name in fields:
            raise UserError(where, f"{key} is given twice")
        if name in ("robot", "n"):
            fields[name] = _number(key, raw, int, where)
        elif name in ("at", "duration", "value"):
            fields[name] = _number(key, raw, float, where)
        else:
            fields[name] = raw
    if "kind" not in fields:
        raise UserError(where, f"kind=... is missing; expected one of {', '.join(FAULT_KINDS)}")
    if "at" in fields and "trigger" not in fields:
        fields["trigger"] = "time"
    fault = FaultConfig(**fields)
    fault.validate(robots, where)
    return fault


__all__ = ["DEFAULT_VALUES", "FAULT_KINDS", "FAULT_TRIGGERS", "FaultConfig", "MOTOR_KINDS",
           "PERMANENT_KINDS", "SIDES", "parse_fault"]
