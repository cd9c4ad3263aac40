"""What the Meshcat teleop is set with and remembers, and its key -> primitive rules.

:class:`TeleopConfig` holds the keys, rates and drawing of :class:`systems.teleop.MeshcatTeleop`;
:class:`TeleopState` (one :class:`RobotTeleop` per robot) is its abstract state.
:func:`rotation_for` turns an arrow key into the absolute rotation primitive, and
:func:`cell_ahead` gives the cell a "Tag victim ahead" names; both read only an INS pose / yaw.
"""

from __future__ import annotations

import dataclasses
import math

from systems.move_controller import snap_heading
from systems.primitives import ROTATION_YAW, Primitive
from worlds.grid import Grid

# Actions of the motion keys, in the order they are handled within one poll.
FORWARD, BACKWARD, LEFT, RIGHT, SCAN = "forward", "backward", "left", "right", "scan"
ACTIONS = (FORWARD, BACKWARD, LEFT, RIGHT, SCAN)
HEADING_NAMES = {Primitive.ROTATE_FRONT: "FRONT", Primitive.ROTATE_LEFT: "LEFT",
                 Primitive.ROTATE_BACK: "BACK", Primitive.ROTATE_RIGHT: "RIGHT"}


@dataclasses.dataclass
class TeleopConfig:
    """Keys, rates and drawing of the :class:`MeshcatTeleop`."""

    # How often Meshcat is polled and the drawing updated (in seconds).
    period: float = 0.05
    # Whether the robots start under human control (True: a teleoperated mission with no
    # executive) or autonomous (False: they wait for the person to take them).
    initial_human: bool = False
    # The robot selected at the start (its number); 0 = the first robot.
    initial_robot: int = 0
    # Key codes (JavaScript KeyboardEvent.code) of the buttons.
    forward_key: str = "ArrowUp"
    backward_key: str = "ArrowDown"
    left_key: str = "ArrowLeft"
    right_key: str = "ArrowRight"
    toggle_key: str = "KeyT"
    scan_key: str = "KeyS"
    tag_key: str = "KeyV"
    # Meshcat path under which the teleop draws its markers.
    prefix: str = "/teleop"
    # Whether the camera follows the selected robot (from behind and above).
    follow_camera: bool = True
    # Camera distance behind the selected robot and height above the floor (in metres).
    camera_distance: float = 2.5
    camera_height: float = 2.5
    # The most detections of the selected robot drawn.
    max_detections_drawn: int = 8

    def validate(self) -> None:
        if not self.period > 0:
            raise ValueError(f"TeleopConfig.period must be > 0 (in s), got {self.period!r}")
        if not self.prefix.startswith("/"):
            raise ValueError(f"TeleopConfig.prefix must be an absolute Meshcat path (starting "
                             f"with '/'), got {self.prefix!r}")
        keys = [self.forward_key, self.backward_key, self.left_key, self.right_key,
                self.toggle_key, self.scan_key, self.tag_key]
        if len(set(keys)) != len(keys) or any(k.startswith("Digit") for k in keys):
            raise ValueError(f"TeleopConfig: the key codes must be distinct and not Digit1-9 "
                             f"(robot selection), got {keys}")
        if self.camera_distance < 0 or self.camera_height <= 0:
            raise ValueError("TeleopConfig.camera_distance must be >= 0 and camera_height > 0 "
                             f"(in m), got {self.camera_distance!r}, {self.camera_height!r}")
        if self.max_detections_drawn < 0:
            raise ValueError(f"TeleopConfig.max_detections_drawn must be >= 0, got "
                             f"{self.max_detections_drawn!r}")


@dataclasses.dataclass
class RobotTeleop:
    """What the teleop holds for one robot."""

    human: bool  # under human control (the operator holds the robot)
    seq: int = 0  # the operator's last command seq (0 = none yet)
    code: int = int(Primitive.NONE)  # the operator's last command code
    queued: str | None = None  # a motion action waiting for the running primitive
    served_serial: int = 0  # the help request last taken
    tag_serial: int = 0  # victim tags sent
    tag_row: int = 0
    tag_col: int = 0
    sent: int = 0  # motion primitives sent (NONE of a take-over not counted)


@dataclasses.dataclass
class TeleopState:
    """The teleop's abstract state."""

    robots: list  # of RobotTeleop, in the order of the robot names
    selected: int = 0  # index of the selected robot
    clicks: dict = dataclasses.field(default_factory=dict)  # button name -> clicks seen
    labels: dict = dataclasses.field(default_factory=dict)  # label role -> button shown
    camera_target: tuple | None = None  # last camera target set (x, y)
    drawn: dict = dataclasses.field(default_factory=dict)  # Meshcat path -> what it shows
    placed: dict = dataclasses.field(default_factory=dict)  # Meshcat path -> grid point sent
    log: list = dataclasses.field(default_factory=list)  # (time, robot, event) of the session

    def __deepcopy__(self, memo):
        return TeleopState(robots=[dataclasses.replace(r) for r in self.robots],
                           selected=self.selected, clicks=dict(self.clicks),
                           labels=dict(self.labels), camera_target=self.camera_target,
                           drawn=dict(self.drawn), placed=dict(self.placed),
                           log=list(self.log))


def rotation_for(yaw: float, turn: int) -> Primitive:
    """The absolute rotation primitive a quarter turn ``turn`` (+1 left, -1 right) from the grid
    heading nearest to ``yaw`` (in rad)."""
    target = snap_heading(yaw) + turn * math.pi / 2
    return min(ROTATION_YAW, key=lambda p: abs(math.remainder(target - ROTATION_YAW[p],
                                                               2 * math.pi)))


def cell_ahead(pose, grid: Grid) -> tuple[int, int]:
    """(row, col) of the cell of ``grid`` in front of a robot at ``pose`` [x, y, z, roll, pitch,
    yaw] along its grid heading (one cell edge ahead of it)."""
    h = snap_heading(float(pose[5]))
    x = float(pose[0]) + grid.cell_size * math.cos(h)
    y = float(pose[1]) + grid.cell_size * math.sin(h)
    return grid.cell_of(x, y)


def heading_name(yaw: float) -> str:
    """FRONT / LEFT / BACK / RIGHT: the name of the grid heading nearest to ``yaw`` (in rad)."""
    return HEADING_NAMES[rotation_for(yaw, 0)]
