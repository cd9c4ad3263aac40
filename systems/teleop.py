"""MeshcatTeleop: a person operating any number of robots by keyboard in Meshcat (thesis section
3.1.2's requirements: control any robot, through its autonomous functions or by teleoperation,
with real-time sensor feedback).

Keys (Meshcat buttons with keycodes; a key press in the browser clicks its button):

* ``ArrowUp`` FORWARD, ``ArrowDown`` BACKWARD: one cell along the robot's snapped heading;
* ``ArrowLeft`` / ``ArrowRight``: rotate by +90 / -90 deg, i.e. to the absolute heading
  (ROTATE_FRONT/LEFT/BACK/RIGHT, :mod:`systems.primitives`) left / right of the robot's current
  snapped INS heading;
* ``Digit1``..``Digit9``: select robot 1..9 (robots that exist);
* ``KeyT`` (:attr:`TeleopConfig.toggle_key`): toggle the selected robot between autonomous and
  human control. Taking a robot serves its pending help request, if any, and sends NONE (the
  robot stops); toggling again hands it back to its executive;
* the buttons "Scan" (``KeyS``) and "Tag victim ahead" (``KeyV``): a SCAN primitive, and a
  victim tag ``[serial, row, col]`` of the cell in front of the selected robot (from its INS
  pose) on ``robotK.victim_tags`` for the FrontierMap.

Motion keys act only on a robot under human control. A motion key pressed while the robot's
primitive is still running is queued; the queue holds one key (a later press replaces it), and
it is sent when the primitive is DONE or STUCK; rotations are resolved against the heading the
robot has then.

Feedback drawn in Meshcat under :attr:`TeleopConfig.prefix`: a marker over the selected robot at
its INS pose, the selected robot's victim detections (world points, through its INS), a red
marker over every robot with a pending help request, and labels in the controls panel (Meshcat
has no text object, so labels are buttons): the selected robot (control mode, INS cell and
heading, primitive state, detections) and one label per pending help request ("HELP robot2:
STUCK"); clicking a help label selects that robot and takes it. With
:attr:`TeleopConfig.follow_camera` the camera follows the selected robot from behind.

The protocol with the robots' executives is :mod:`systems.command_arbiter`'s: per robot the
teleop outputs ``operator_command`` and ``operator_status`` for a :class:`CommandArbiter`, and
reads the executive's ``help_request``.

Everything the teleop remembers (click counts seen, the selected robot, each robot's control
mode, seq, queued key, served request, tag serial, the labels shown) is abstract state in the
Context, updated by a periodic unrestricted update that polls Meshcat every
:attr:`TeleopConfig.period` seconds. The ``meshcat`` may be any object with Meshcat's
``AddButton`` / ``GetButtonClicks`` / ``DeleteButton`` / ``SetObject`` / ``SetTransform`` /
``Delete`` / ``SetCameraPose`` (the tests use a fake click source). A teleop run gives it a
:class:`systems.teleop_proxy.AuthorisedControls`, so only the page the run printed drives the
robots (a per-run token in its URL and an ``Origin`` check; other clients are refused, logged).
"""

from __future__ import annotations

import copy
import dataclasses
import math

from pydrake.common.value import Value
from pydrake.geometry import Cylinder, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem

from systems.command_arbiter import (OPERATOR, OPERATOR_STATUS_SIZE, REQUEST_SIZE, HelpReason,
                                     decode_seq, encode_seq)
from systems.frontier_map import TAG_SIZE
from models.p3at import POSE_SIZE
from systems.primitives import COMMAND_SIZE, STATUS_SIZE, Primitive, Status
from systems.teleop_state import (ACTIONS, BACKWARD, FORWARD, LEFT, RIGHT, SCAN, RobotTeleop,
                                  TeleopConfig, TeleopState, cell_ahead, heading_name,
                                  rotation_for)
from systems.victim_sensor import DETECTION_FIELDS
from worlds.grid import Grid

PLACE_STEP = 0.005  # m: markers are placed on this grid, and moved only when their point changes


class MeshcatTeleop(LeafSystem):
    """A human operator for any number of robots, at the keyboard of a Meshcat page.

    .. pydrake_system::

        name: MeshcatTeleop
        input_ports:
        - robot1.status
        - robot1.ins_pose
        - robot1.help_request (optional)
        - robot1.victim_detections (optional, with detection_size)
        - ...
        output_ports:
        - robot1.operator_command
        - robot1.operator_status
        - robot1.victim_tags
        - ...
        - selected

    Per robot: ``status`` = the move controller's [state, seq (encoded by the
    CommandArbiter), elapsed_s]; ``ins_pose`` = [x, y, z (m), roll, pitch, yaw (rad)];
    ``help_request`` = the executive's [serial, reason] (leave unconnected for none);
    ``victim_detections`` = the VictimSensor's detections (see
    :func:`systems.victim_sensor.decode_detections`). ``operator_command`` = [code, seq];
    ``operator_status`` = [served_serial, active]; ``victim_tags`` = [serial, row, col] of the
    latest tag (:func:`systems.frontier_map.victim_tag`). ``selected`` = [number of the
    selected robot]. All outputs come from the abstract state (no direct feedthrough).

    Args:
        meshcat: the Meshcat (or a stand-in with its methods) to read keys from and draw in.
        robots: the robots' names (``robotK``, K = 1..9).
        cell_size: the world's cell edge (in m), for the tagged cell.
        num_rows: the world's number of cell rows, for the tagged cell's row.
        config: keys, rate and drawing.
        detection_size: size of the ``victim_detections`` inputs; None: no such inputs.
    """

    def __init__(self, meshcat, robots, *, cell_size: float, num_rows: int,
                 config: TeleopConfig | None = None, detection_size: int | None = None):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else TeleopConfig()
        config.validate()
        self._meshcat = meshcat
        self._robots = [str(r) for r in robots]
        if not self._robots:
            raise ValueError("MeshcatTeleop: robots is empty")
        self._numbers = []
        for name in self._robots:
            number = name.removeprefix("robot")
            if not (name.startswith("robot") and number.isdigit() and 1 <= int(number) <= 9):
                raise ValueError(f"MeshcatTeleop: robot names must be robot1..robot9 (keys "
                                 f"Digit1-9 select them), got {name!r}")
            self._numbers.append(int(number))
        if not cell_size > 0:
            raise ValueError(f"MeshcatTeleop: cell_size must be > 0 (in m), got {cell_size!r}")
        self._grid = Grid(cell_size, num_rows)
        if config.initial_robot and config.initial_robot not in self._numbers:
            raise ValueError(f"TeleopConfig.initial_robot {config.initial_robot} is not one of "
                             f"the robots {self._numbers}")
        selected = self._numbers.index(config.initial_robot) if config.initial_robot else 0
        initial = TeleopState(robots=[RobotTeleop(human=config.initial_human)
                                      for _ in self._robots], selected=selected)
        self._state_index = self.DeclareAbstractState(Value[object](initial))
        self._status_inputs, self._pose_inputs, self._request_inputs = [], [], []
        self._detection_inputs = []
        for name in self._robots:
            self._status_inputs.append(self.DeclareVectorInputPort(f"{name}.status",
                                                                   STATUS_SIZE))
            self._pose_inputs.append(self.DeclareVectorInputPort(f"{name}.ins_pose", POSE_SIZE))
            self._request_inputs.append(self.DeclareVectorInputPort(f"{name}.help_request",
                                                                    REQUEST_SIZE))
            if detection_size is not None:
                self._detection_inputs.append(self.DeclareVectorInputPort(
                    f"{name}.victim_detections", int(detection_size)))
        ticket = {self.abstract_state_ticket(self._state_index)}
        for k, name in enumerate(self._robots):
            self.DeclareVectorOutputPort(
                f"{name}.operator_command", BasicVector(COMMAND_SIZE),
                lambda context, output, k=k: self._calc_command(context, output, k),
                prerequisites_of_calc=ticket)
            self.DeclareVectorOutputPort(
                f"{name}.operator_status", BasicVector(OPERATOR_STATUS_SIZE),
                lambda context, output, k=k: self._calc_status(context, output, k),
                prerequisites_of_calc=ticket)
            self.DeclareVectorOutputPort(
                f"{name}.victim_tags", BasicVector(TAG_SIZE),
                lambda context, output, k=k: self._calc_tag(context, output, k),
                prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("selected", BasicVector(1), self._calc_selected,
                                     prerequisites_of_calc=ticket)
        # Buttons: name -> keycode. Names are the labels shown in the controls panel.
        c = config
        self._action_buttons = {
            FORWARD: f"Forward ({c.forward_key})", BACKWARD: f"Backward ({c.backward_key})",
            LEFT: f"Rotate left ({c.left_key})", RIGHT: f"Rotate right ({c.right_key})",
            SCAN: "Scan"}
        self._toggle_button = f"Human/autonomous ({c.toggle_key})"
        self._tag_button = "Tag victim ahead"
        self._select_buttons = {f"Select robot{n} (Digit{n})": k
                                for k, n in enumerate(self._numbers)}
        keys = {self._action_buttons[FORWARD]: c.forward_key,
                self._action_buttons[BACKWARD]: c.backward_key,
                self._action_buttons[LEFT]: c.left_key,
                self._action_buttons[RIGHT]: c.right_key,
                self._action_buttons[SCAN]: c.scan_key,
                self._toggle_button: c.toggle_key, self._tag_button: c.tag_key}
        keys.update({name: f"Digit{n}" for name, n in zip(self._select_buttons, self._numbers)})
        self._keys = keys
        for name, key in keys.items():
            meshcat.AddButton(name, key)
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.period, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)

    # ---- accessors -----------------------------------------------------------------------------
    @property
    def config(self) -> TeleopConfig:
        return dataclasses.replace(self._config)

    @property
    def robots(self) -> list[str]:
        return list(self._robots)

    @property
    def buttons(self) -> dict[str, str]:
        """Button name -> key code of every key the teleop listens to."""
        return dict(self._keys)

    def button(self, role: str) -> str:
        """The button name of a role: an action (:data:`ACTIONS`), ``"toggle"``, ``"tag"``, or
        ``"robotK"`` (its selection key)."""
        if role in self._action_buttons:
            return self._action_buttons[role]
        if role == "toggle":
            return self._toggle_button
        if role == "tag":
            return self._tag_button
        for name, k in self._select_buttons.items():
            if self._robots[k] == role:
                return name
        raise ValueError(f"MeshcatTeleop.button: unknown role {role!r}; expected one of "
                         f"{', '.join([*ACTIONS, 'toggle', 'tag', *self._robots])}")

    def get_teleop_state(self, context) -> TeleopState:
        return context.get_abstract_state(self._state_index).get_value()

    def _index(self, robot: str) -> int:
        try:
            return self._robots.index(robot)
        except ValueError:
            raise ValueError(f"unknown robot {robot!r}; the teleop has "
                             f"{', '.join(self._robots)}") from None

    def status_input(self, robot: str):
        return self._status_inputs[self._index(robot)]

    def ins_pose_input(self, robot: str):
        return self._pose_inputs[self._index(robot)]

    def help_request_input(self, robot: str):
        return self._request_inputs[self._index(robot)]

    def victim_detections_input(self, robot: str):
        if not self._detection_inputs:
            raise ValueError("MeshcatTeleop was built without detection_size: no "
                             "victim_detections inputs")
        return self._detection_inputs[self._index(robot)]

    # ---- update --------------------------------------------------------------------------------
    def _request(self, context, k) -> tuple[int, int]:
        port = self._request_inputs[k]
        if not port.HasValue(context):
            return 0, int(HelpReason.NONE)
        serial, reason = port.Eval(context)
        return int(serial), int(reason)

    def _pending(self, context, s: TeleopState, k) -> tuple[int, int] | None:
        serial, reason = self._request(context, k)
        if serial > 0 and serial != s.robots[k].served_serial:
            return serial, reason
        return None

    def _busy(self, context, r: RobotTeleop, k) -> bool:
        """True while the operator's last primitive has not finished (or not yet started)."""
        if r.seq == 0:
            return False
        state, seq, _ = self._status_inputs[k].Eval(context)
        if int(round(seq)) != encode_seq(r.seq, OPERATOR):
            return True
        return int(state) not in (Status.DONE, Status.STUCK)

    def _send(self, context, s: TeleopState, k, code: Primitive, t: float, what: str) -> None:
        r = s.robots[k]
        r.seq += 1
        r.code = int(code)
        s.log.append((t, self._robots[k], what))

    def _primitive_of(self, context, k, action: str) -> Primitive:
        if action == FORWARD:
            return Primitive.FORWARD
        if action == BACKWARD:
            return Primitive.BACKWARD
        if action == SCAN:
            return Primitive.SCAN
        yaw = float(self._pose_inputs[k].Eval(context)[5])
        return rotation_for(yaw, +1 if action == LEFT else -1)

    def _take(self, context, s: TeleopState, k, t: float) -> None:
        r = s.robots[k]
        pending = self._pending(context, s, k)
        if pending is not None:
            r.served_serial = pending[0]
        r.human, r.queued = True, None
        self._send(context, s, k, Primitive.NONE, t, "take")

    def _hand_back(self, s: TeleopState, k, t: float) -> None:
        r = s.robots[k]
        r.human, r.queued = False, None
        s.log.append((t, self._robots[k], "hand back"))

    def _new_clicks(self, s: TeleopState, name: str) -> int:
        n = int(self._meshcat.GetButtonClicks(name))
        seen = s.clicks.get(name, 0)
        s.clicks[name] = n
        return max(0, n - seen)

    def _update(self, context, state):
        s = copy.deepcopy(self.get_teleop_state(context))
        t = context.get_time()
        # Robot selection: the digit keys, then the help labels (clicking one takes that robot).
        for name, k in self._select_buttons.items():
            if self._new_clicks(s, name):
                s.selected = k
        for role, label in list(s.labels.items()):
            if role.startswith("help/") and self._new_clicks(s, label):
                k = self._robots.index(role.removeprefix("help/"))
                s.selected = k
                if not s.robots[k].human:
                    self._take(context, s, k, t)
        k = s.selected
        for _ in range(self._new_clicks(s, self._toggle_button)):
            if s.robots[k].human:
                self._hand_back(s, k, t)
            else:
                self._take(context, s, k, t)
        for action in ACTIONS:
            for _ in range(self._new_clicks(s, self._action_buttons[action])):
                r = s.robots[k]
                if not r.human:
                    s.log.append((t, self._robots[k], f"ignored {action}: autonomous"))
                elif self._busy(context, r, k):
                    r.queued = action
                else:
                    self._send(context, s, k, self._primitive_of(context, k, action), t, action)
                    r.sent += 1
        for _ in range(self._new_clicks(s, self._tag_button)):
            r = s.robots[k]
            r.tag_row, r.tag_col = cell_ahead(self._pose_inputs[k].Eval(context), self._grid)
            r.tag_serial += 1
            s.log.append((t, self._robots[k], f"tag ({r.tag_row}, {r.tag_col})"))
        for j, r in enumerate(s.robots):
            if r.human and r.queued is not None and not self._busy(context, r, j):
                action, r.queued = r.queued, None
                self._send(context, s, j, self._primitive_of(context, j, action), t, action)
                r.sent += 1
        self._draw(context, s)
        state.get_mutable_abstract_state(self._state_index).set_value(s)

    # ---- drawing -------------------------------------------------------------------------------
    def _set_label(self, s: TeleopState, role: str, text: str | None) -> None:
        old = s.labels.get(role)
        if old == text:
            return
        if old is not None:
            self._meshcat.DeleteButton(old)
            s.clicks.pop(old, None)
            del s.labels[role]
        if text is not None:
            if text in self._keys or text in s.labels.values():
                text += " "  # button names must be unique
            self._meshcat.AddButton(text)
            s.labels[role] = text
            s.clicks[text] = 0

    def _set_object(self, s: TeleopState, path: str, what: str | None, shape=None,
                    rgba=None) -> None:
        """Shows ``shape`` at ``path`` (sent only when ``what`` changes); None deletes it."""
        if s.drawn.get(path) == what:
            return
        if what is None:
            self._meshcat.Delete(path)
            del s.drawn[path]
            s.placed.pop(path, None)  # Delete removes the path's transform too
        else:
            self._meshcat.SetObject(path, shape, rgba)
            s.drawn[path] = what

    def _place(self, s: TeleopState, path: str, xyz) -> None:
        """Moves ``path`` to ``xyz`` (in m) on a grid of ``PLACE_STEP``, sent only when the grid
        point changes: the page is not sent a message per update for a marker at rest."""
        xyz = tuple(round(float(v) / PLACE_STEP) for v in xyz)
        if s.placed.get(path) != xyz:
            self._meshcat.SetTransform(path, RigidTransform([v * PLACE_STEP for v in xyz]))
            s.placed[path] = xyz

    def _selected_label(self, context, s: TeleopState) -> str:
        k = s.selected
        r, name = s.robots[k], self._robots[k]
        pose = self._pose_inputs[k].Eval(context)
        row, col = self._grid.cell_of(pose[0], pose[1])
        state, seq, _ = self._status_inputs[k].Eval(context)
        seq, source = decode_seq(max(0.0, seq))
        who = "human" if source == OPERATOR else "autonomy"
        text = (f"{name}: {'HUMAN' if r.human else 'AUTONOMOUS'}, INS cell ({row}, {col}) "
                f"facing {heading_name(float(pose[5]))}, {Status(int(state)).name} "
                f"({who} #{seq})")
        if r.queued:
            text += f", queued {r.queued}"
        if self._detection_inputs:
            n = int(self._detection_inputs[k].Eval(context)[0])
            text += f", {n} victim detection{'s' if n != 1 else ''}"
        return text

    def _draw(self, context, s: TeleopState) -> None:
        mc, cfg = self._meshcat, self._config
        p = cfg.prefix
        k = s.selected
        pose = self._pose_inputs[k].Eval(context)
        x, y, yaw = float(pose[0]), float(pose[1]), float(pose[5])
        self._set_label(s, "selected", self._selected_label(context, s))
        # Pending help requests: a label each and a red marker over the robot.
        for j, name in enumerate(self._robots):
            pending = self._pending(context, s, j)
            role = f"help/{name}"
            if pending is None:
                self._set_label(s, role, None)
                self._set_object(s, f"{p}/help/{name}", None)
                continue
            try:
                why = HelpReason(pending[1]).name
            except ValueError:
                why = f"reason {pending[1]}"
            self._set_object(s, f"{p}/help/{name}", "help", Sphere(0.12),
                             Rgba(0.9, 0.05, 0.05, 0.9))
            self._set_label(s, role, f"HELP {name}: {why} (click, or "
                                     f"Digit{self._numbers[j]} then {cfg.toggle_key})")
            jp = self._pose_inputs[j].Eval(context)
            self._place(s, f"{p}/help/{name}", (jp[0], jp[1], 0.9))
        # The selected robot: a marker at its INS pose and its detections.
        if s.robots[k].human:
            self._set_object(s, f"{p}/selected", "human", Cylinder(0.05, 0.3),
                             Rgba(0.1, 0.8, 0.2, 0.8))
        else:
            self._set_object(s, f"{p}/selected", "autonomous", Cylinder(0.05, 0.3),
                             Rgba(0.2, 0.4, 0.95, 0.8))
        self._place(s, f"{p}/selected", (x, y, 0.6))
        if self._detection_inputs and cfg.max_detections_drawn:
            v = self._detection_inputs[k].Eval(context)
            n = int(v[0])
            fields = len(DETECTION_FIELDS)
            for i in range(cfg.max_detections_drawn):
                path = f"{p}/detections/{i}"
                if i < n:
                    dx, dy, dz = v[2 + i * fields: 5 + i * fields]
                    self._set_object(s, path, "detection", Sphere(0.06),
                                     Rgba(1.0, 0.85, 0.0, 0.9))
                    self._place(s, path, (dx, dy, dz))
                else:
                    self._set_object(s, path, None)
        if cfg.follow_camera:
            target = (round(x, 2), round(y, 2), round(yaw, 1))
            if target != s.camera_target:
                d = cfg.camera_distance
                mc.SetCameraPose([x - d * math.cos(yaw), y - d * math.sin(yaw),
                                  cfg.camera_height], [x, y, 0.2])
                s.camera_target = target

    # ---- outputs -------------------------------------------------------------------------------
    def _calc_command(self, context, output, k):
        r = self.get_teleop_state(context).robots[k]
        output.SetFromVector([float(r.code), float(r.seq)])

    def _calc_status(self, context, output, k):
        r = self.get_teleop_state(context).robots[k]
        output.SetFromVector([float(r.served_serial), 1.0 if r.human else 0.0])

    def _calc_tag(self, context, output, k):
        r = self.get_teleop_state(context).robots[k]
        output.SetFromVector([float(r.tag_serial), float(r.tag_row), float(r.tag_col)])

    def _calc_selected(self, context, output):
        output.SetFromVector([float(self._numbers[self.get_teleop_state(context).selected])])


__all__ = ["ACTIONS", "MeshcatTeleop", "RobotTeleop", "TeleopConfig", "TeleopState",
           "cell_ahead", "rotation_for"]
