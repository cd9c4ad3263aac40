"""The Gamebots session: what each client's commands do, as a pure state machine (no Drake, no
socket).

:class:`SessionState` is the server's whole memory (it lives in the diagram's Context as
abstract state): the pool of robots (:class:`RobotSlot`, one per P3AT in the plant) and which
client drives which. :func:`handle_event` applies one :class:`systems.gamebots.server.LinkEvent`
to a state and returns the replies ``[(client, text)]``; it never raises on client input (a
malformed line gets an ``ERR``), so a client cannot stop the server or disturb another client.

Robot life cycle (:class:`Phase`): PARKED (in the pool, out of the world) -> INIT -> SPAWNING
(the runner moves it in between two steps, see :mod:`diagrams.gamebots`) -> ACTIVE (DRIVE
commands reach its wheels, its sensors are published) -> the client disconnects -> PARKING (the
runner moves it back) -> PARKED. One robot per connection, as in USARSim.
"""

from __future__ import annotations

import dataclasses
import enum
import math

from systems.gamebots.protocol import (Command, ProtocolError, error_message, from_wire_rpy,
                                       from_wire_xyz, greeting, parse_bool, parse_line,
                                       parse_number, parse_vector, start_poses)
from systems.gamebots.server import CLOSE, CONNECT, LINE, OVERLONG, LinkEvent

ROBOT_CLASSES = ("P3AT", "USARBOT.P3AT")
UNSUPPORTED = ("SET", "ACT", "MISPKG", "CAMERA", "SENSOR", "EFFECTOR", "TRACE", "POSALL",
               "PAUSE", "CONTROL", "TURN", "TEST", "FACTORY", "SETBALL")
NORMALIZED_MAX = 100.0  # DRIVE {Normalized true} speeds run -100..100


class Phase(enum.IntEnum):
    """Where a pool robot is in its life cycle."""

    PARKED = 0
    SPAWNING = 1
    ACTIVE = 2
    PARKING = 3


@dataclasses.dataclass
class RobotSlot:
    """One P3AT of the pool."""

    model: str  # its model instance name in the plant (robot1, robot2, ...)
    phase: Phase = Phase.PARKED
    client: int = 0  # the client driving it (0 = none)
    name: str = ""  # the client's {Name} for it
    left: float = 0.0  # commanded wheel speeds (in rad/s)
    right: float = 0.0
    spawn_xyz: tuple = (0.0, 0.0, 0.0)  # Drake world frame (in m)
    spawn_rpy: tuple = (0.0, 0.0, 0.0)  # Drake RollPitchYaw (in rad)
    spawn_time: float = 0.0  # when it entered the world (in s)
    spawn_charge: float = 0.0  # its battery then (in J)


@dataclasses.dataclass
class SessionState:
    """The server's abstract state: the pool and the connected clients (client -> slot index
    or -1)."""

    robots: list
    clients: dict = dataclasses.field(default_factory=dict)

    def __deepcopy__(self, memo):
        return SessionState(robots=[dataclasses.replace(r) for r in self.robots],
                            clients=dict(self.clients))

    def slot_of(self, client: int) -> int:
        return self.clients.get(client, -1)


@dataclasses.dataclass(frozen=True)
class SessionInfo:
    """What the session knows of the world and the robot (fixed for a server)."""

    level: str  # the world's name, sent in the greeting
    # (tag, Drake xyz, Drake rpy) of every start pose.
    starts: tuple
    max_wheel_speed: float  # rad/s, what {Normalized true} 100 means
    # Replies to GETCONF / GETGEO: upper-cased type -> message (CRLF-terminated); and the
    # names each type answers to ({Name N} filter), upper-cased.
    conf: dict
    geo: dict
    names: dict
    min_spawn_distance: float = 0.55  # m: an INIT this close to another robot is refused


def handle_event(state: SessionState, event: LinkEvent, info: SessionInfo,
                 positions: dict | None = None) -> list[tuple[int, str]]:
    """Applies ``event`` to ``state`` (mutated) and returns the replies. ``positions``: slot
    index -> Drake (x, y, z) of the robots in the world now (for the spawn-distance check)."""
    if event.kind == CONNECT:
        state.clients[event.client] = -1
        return [(event.client, greeting(info.level))]
    if event.kind == CLOSE:
        k = state.clients.pop(event.client, -1)
        if k >= 0:
            slot = state.robots[k]
            slot.phase = Phase.PARKING if slot.phase == Phase.ACTIVE else Phase.PARKED
            slot.client, slot.left, slot.right = 0, 0.0, 0.0
        return []
    if event.client not in state.clients:
        return []
    if event.kind == OVERLONG:
        return [(event.client, error_message("line over the length bound, dropped"))]
    if event.kind != LINE or not event.text.strip():
        return []  # blank lines are ignored, as USARSim's parser skips them
    name = None
    try:
        command = parse_line(event.text)
        name = command.name
        text = _dispatch(state, event.client, command, info, positions or {})
    except ProtocolError as e:
        text = error_message(str(e), name)
    return [(event.client, text)] if text else []


def _dispatch(state, client, command: Command, info, positions) -> str:
    name = command.name
    if name == "GETSTARTPOSES":
        return start_poses(info.starts)
    if name == "INIT":
        return _init(state, client, command, info, positions)
    if name in ("DRIVE", "GETCONF", "GETGEO"):
        k = state.slot_of(client)
        if k < 0:
            raise ProtocolError(f"{name} before INIT: this connection has no robot yet")
        if name == "DRIVE":
            return _drive(state.robots[k], command, info)
        return _describe(command, info, state.robots[k].name, info.conf if name == "GETCONF"
                         else info.geo)
    if name in UNSUPPORTED:
        raise ProtocolError(f"{name} is not supported by this server (see "
                            "docs/usarsim_protocol.md)")
    raise ProtocolError(f"unknown command {name[:40]}")


def _spawn_pose(command: Command, info: SessionInfo):
    start = command.get("Start")
    if start is not None:
        for tag, xyz, rpy in info.starts:
            if tag.lower() == start.lower():
                return tuple(xyz), tuple(rpy)
        raise ProtocolError(f"unknown start {start[:40]!r}; the starts are "
                            f"{', '.join(t for t, _, _ in info.starts)}")
    xyz = from_wire_xyz(parse_vector(command.require("Location"), "Location"))
    rotation = command.get("Rotation")
    rpy = from_wire_rpy(parse_vector(rotation, "Rotation")) if rotation else (0.0, 0.0, 0.0)
    return xyz, rpy


def _init(state: SessionState, client, command: Command, info, positions) -> str:
    k = state.slot_of(client)
    if k >= 0:
        raise ProtocolError(f"this connection already drives {state.robots[k].name}; open "
                            "another connection for another robot")
    cls = command.require("ClassName")
    if cls.upper() not in ROBOT_CLASSES:
        raise ProtocolError(f"unsupported ClassName {cls[:40]}; this server has "
                            "USARBot.P3AT (or P3AT)")
    if command.get("Start") is None and command.get("Location") is None:
        raise ProtocolError("INIT needs {Start tag} or {Location x,y,z}")
    xyz, rpy = _spawn_pose(command, info)
    free = [i for i, r in enumerate(state.robots) if r.phase == Phase.PARKED]
    if not free:
        raise ProtocolError(f"all {len(state.robots)} robots of the pool are in use")
    label = command.get("Name") or ""
    taken = {r.name.lower() for r in state.robots if r.phase != Phase.PARKED}
    if not label:
        label = next(f"P3AT{i}" for i in range(1, len(state.robots) + 2)
                     if f"p3at{i}" not in taken)
    elif label.lower() in taken or " " in label:
        raise ProtocolError(f"robot name {label[:40]!r} is in use or has a space")
    for i, r in enumerate(state.robots):
        where = r.spawn_xyz if r.phase == Phase.SPAWNING else positions.get(i)
        if r.phase in (Phase.SPAWNING, Phase.ACTIVE) and where is not None and \
                math.hypot(where[0] - xyz[0], where[1] - xyz[1]) < info.min_spawn_distance:
            raise ProtocolError(f"the spawn point is occupied by {r.name}")
    slot = state.robots[free[0]]
    slot.phase, slot.client, slot.name = Phase.SPAWNING, client, label
    slot.left = slot.right = 0.0
    slot.spawn_xyz, slot.spawn_rpy = tuple(map(float, xyz)), tuple(map(float, rpy))
    state.clients[client] = free[0]
    return ""


def _drive(slot: RobotSlot, command: Command, info: SessionInfo) -> str:
    left = parse_number(command.require("Left"), "Left")
    right = parse_number(command.require("Right"), "Right")
    normalized = command.get("Normalized")
    if normalized is not None and parse_bool(normalized, "Normalized"):
        scale = info.max_wheel_speed / NORMALIZED_MAX
        left = max(-NORMALIZED_MAX, min(NORMALIZED_MAX, left)) * scale
        right = max(-NORMALIZED_MAX, min(NORMALIZED_MAX, right)) * scale
    slot.left, slot.right = left, right
    return ""


def _describe(command: Command, info: SessionInfo, robot_name: str, table: dict) -> str:
    kind = command.require("Type").upper()
    if kind not in table:
        raise ProtocolError(f"unknown Type {kind[:40]}; known: {', '.join(sorted(table))}")
    wanted = command.get("Name")
    if wanted:
        names = set(info.names.get(kind, ())) | ({robot_name.upper()} if kind == "ROBOT"
                                                  else set())
        if wanted.upper() not in names:
            raise ProtocolError(f"no {kind} named {wanted[:40]}")
    return table[kind]


__all__ = ["Phase", "RobotSlot", "SessionInfo", "SessionState", "handle_event"]
