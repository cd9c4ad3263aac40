"""CommandArbiter: the hand-over switch between a robot's autonomy and a person, and the Human
Control protocol between an executive and an operator.

Commands (see :mod:`systems.primitives`) are ``[code, seq]``; each side counts its own ``seq``.
The arbiter passes on the command of the side that holds the robot and encodes the side in the
sequence number, ``2 * seq + source`` (source :data:`AUTONOMY` = 0, :data:`OPERATOR` = 1), so
that the two sides' sequence numbers never collide at the move controller (which starts a
primitive whenever the ``seq`` it reads changes). The controller's status then carries the
encoded ``seq``; :func:`decode_seq` recovers ``(seq, source)`` and :func:`encode_seq` gives
the value a side waits for.

A hand-over changes the encoded ``seq``, so the controller (re)starts the current command of the
side that receives the robot: the interrupted primitive of an executive runs again (from where
the robot now is) when the operator hands the robot back, and an operator takes a robot by
sending a fresh command (:class:`systems.teleop.MeshcatTeleop` sends NONE, which stops the
robot). An executive that asks for help should therefore leave a command whose re-execution is
harmless (NONE, or the primitive it wants to resume) on its output while it waits.

Human Control (thesis section 2.2.3 / Table 2), the help request and the operator's answer:

* the executive outputs ``robotK.help_request`` = ``[serial, reason]`` (:data:`REQUEST_FIELDS`):
  ``serial`` counts its requests (0 = none yet), ``reason`` is one of :class:`HelpReason`;
* the operator outputs ``operator_status`` = ``[served_serial, active]``
  (:data:`STATUS_FIELDS`): when it takes the robot it sets ``active`` = 1 and ``served_serial`` =
  the request's serial, drives the robot through ``operator_command``, and hands it back with
  ``active`` = 0 (``served_serial`` stays). An operator may also take a robot that did not ask
  (``served_serial`` is then left unchanged);
* the executive waits until :func:`request_served` (``served_serial`` == its serial and
  ``active`` == 0).
"""

from __future__ import annotations

import enum

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from systems.primitives import COMMAND_SIZE

AUTONOMY = 0  # command source: the robot's executive
OPERATOR = 1  # command source: the human operator

REQUEST_FIELDS = ("serial", "reason")  # robotK.help_request
STATUS_FIELDS = ("served_serial", "active")  # operator_status
REQUEST_SIZE = len(REQUEST_FIELDS)
OPERATOR_STATUS_SIZE = len(STATUS_FIELDS)


class HelpReason(enum.IntEnum):
    """Why an executive asks for Human Control (the ``reason`` of a help request)."""

    NONE = 0  # no request
    STUCK = 1  # the robot is stuck or incapacitated
    NO_FRONTIER = 2  # no reachable frontier is left for the robot
    OTHER = 3


def encode_seq(seq: int, source: int) -> int:
    """The sequence number the move controller sees for ``seq`` of ``source`` (0 or 1)."""
    if source not in (AUTONOMY, OPERATOR):
        raise ValueError(f"encode_seq: source must be {AUTONOMY} (autonomy) or {OPERATOR} "
                         f"(operator), got {source!r}")
    if int(seq) != seq or seq < 0:
        raise ValueError(f"encode_seq: seq must be an integer >= 0, got {seq!r}")
    return 2 * int(seq) + int(source)


def decode_seq(encoded) -> tuple[int, int]:
    """``(seq, source)`` of an encoded sequence number (e.g. the move controller's status seq)."""
    e = int(round(float(encoded)))
    if e < 0:
        raise ValueError(f"decode_seq: encoded seq must be >= 0, got {encoded!r}")
    return e // 2, e % 2


def help_request(serial: int, reason: HelpReason | int) -> np.ndarray:
    """The ``help_request`` value ``[serial, reason]``; raises ValueError for bad values."""
    try:
        reason = HelpReason(int(reason))
    except ValueError:
        raise ValueError(f"unknown help reason {reason!r}; expected one of "
                         f"{', '.join(f'{r.name}={r.value}' for r in HelpReason)}") from None
    if int(serial) != serial or serial < 0:
        raise ValueError(f"help_request: serial must be an integer >= 0, got {serial!r}")
    return np.array([float(serial), float(reason)])


def operator_status(served_serial: int, active: bool) -> np.ndarray:
    """The ``operator_status`` value ``[served_serial, active]``."""
    return np.array([float(served_serial), 1.0 if active else 0.0])


def request_pending(request, status) -> bool:
    """True while ``request`` ([serial, reason]) has not been taken by the operator
    (``status`` = [served_serial, active])."""
    serial = int(request[0])
    return serial > 0 and int(status[0]) != serial


def request_served(request, status) -> bool:
    """True once the operator took the request and handed the robot back."""
    serial = int(request[0])
    return serial > 0 and int(status[0]) == serial and not status[1] > 0.5


class CommandArbiter(LeafSystem):
    """Routes one robot's command from its autonomy or from the operator holding it.

    .. pydrake_system::

        name: CommandArbiter
        input_ports:
        - autonomy_command
        - operator_command
        - operator_status
        output_ports:
        - command
        - source

    ``autonomy_command`` and ``operator_command`` = [code, seq] (:mod:`systems.primitives`),
    each side counting its own seq. ``operator_status`` = [served_serial, active]
    (:data:`STATUS_FIELDS`); the operator holds the robot while ``active`` > 0.5.
    ``command`` = [code, :func:`encode_seq` (seq, source)] of the side holding the robot, for
    the move controller; ``source`` = [:data:`AUTONOMY` (0) or :data:`OPERATOR` (1)].
    Stateless; both outputs are direct feedthrough of the inputs. An unconnected (and unfixed)
    ``operator_status`` is an error when evaluated, as for any Drake input.
    """

    def __init__(self):
        super().__init__()
        self._autonomy_input = self.DeclareVectorInputPort("autonomy_command", COMMAND_SIZE)
        self._operator_input = self.DeclareVectorInputPort("operator_command", COMMAND_SIZE)
        self._status_input = self.DeclareVectorInputPort("operator_status",
                                                         OPERATOR_STATUS_SIZE)
        # A function of the inputs only: recomputed when one of them changes, not at every step.
        self.DeclareVectorOutputPort("command", BasicVector(COMMAND_SIZE), self._calc_command,
                                     prerequisites_of_calc={
                                         self._autonomy_input.ticket(),
                                         self._operator_input.ticket(),
                                         self._status_input.ticket()})
        self.DeclareVectorOutputPort("source", BasicVector(1), self._calc_source,
                                     prerequisites_of_calc={
                                         self._status_input.ticket()})

    def _source(self, context) -> int:
        return OPERATOR if self._status_input.Eval(context)[1] > 0.5 else AUTONOMY

    def _calc_command(self, context, output):
        source = self._source(context)
        port = self._operator_input if source == OPERATOR else self._autonomy_input
        code, seq = port.Eval(context)
        output.SetFromVector([code, encode_seq(int(round(seq)), source)])

    def _calc_source(self, context, output):
        output.SetFromVector([float(self._source(context))])


__all__ = ["AUTONOMY", "OPERATOR", "REQUEST_FIELDS", "STATUS_FIELDS", "REQUEST_SIZE",
           "OPERATOR_STATUS_SIZE", "HelpReason", "CommandArbiter", "encode_seq", "decode_seq",
           "help_request", "operator_status", "request_pending", "request_served"]
