"""Test helpers of the Meshcat teleop: a fake click source for Meshcat, a MeshcatTeleop alone
with fixed inputs (:class:`Rig`), and a small corridor world."""

import numpy as np
from pydrake.systems.analysis import Simulator

from systems.command_arbiter import OPERATOR, encode_seq, help_request
from systems.primitives import Status
from systems.teleop import MeshcatTeleop
from systems.teleop_state import TeleopConfig


class FakeClicks:
    """A stand-in for Meshcat: buttons whose clicks the test makes; drawing calls are recorded."""

    def __init__(self):
        self.clicks, self.keys, self.calls, self.deleted = {}, {}, [], []

    def AddButton(self, name, keycode=""):
        if name in self.clicks:
            raise RuntimeError(f"button {name!r} exists")
        self.clicks[name], self.keys[name] = 0, keycode

    def GetButtonClicks(self, name):
        return self.clicks[name]

    def DeleteButton(self, name):
        del self.clicks[name]
        self.deleted.append(name)

    def press(self, name, times=1):
        self.clicks[name] += times

    def __getattr__(self, method):  # SetObject, SetTransform, Delete, SetCameraPose
        return lambda *args, **kwargs: self.calls.append((method, args))


CELL, ROWS = 0.6, 4


class Rig:
    """A MeshcatTeleop alone, its inputs fixed by the test (no physics)."""

    def __init__(self, robots=("robot1", "robot2"), detection_size=None, **config):
        self.fake = FakeClicks()
        self.teleop = MeshcatTeleop(self.fake, list(robots), cell_size=CELL, num_rows=ROWS,
                                    config=TeleopConfig(**config),
                                    detection_size=detection_size)
        self.simulator = Simulator(self.teleop)
        self.context = self.simulator.get_mutable_context()
        for name in robots:
            self.set_status(name, Status.IDLE, 0)
            self.set_pose(name, 0.3, 0.3, 0.0)
            if detection_size is not None:
                self.teleop.victim_detections_input(name).FixValue(
                    self.context, np.zeros(detection_size))
        self.simulator.Initialize()

    def set_status(self, robot, state, encoded_seq):
        self.teleop.status_input(robot).FixValue(self.context, [float(state), encoded_seq, 0.0])

    def set_pose(self, robot, x, y, yaw):
        self.teleop.ins_pose_input(robot).FixValue(self.context, [x, y, 0.1, 0, 0, yaw])

    def set_request(self, robot, serial, reason):
        self.teleop.help_request_input(robot).FixValue(self.context,
                                                       help_request(serial, reason))

    def press(self, role, times=1):
        self.fake.press(self.teleop.button(role), times)
        self.step()

    def step(self):
        self.simulator.AdvanceTo(self.context.get_time() + self.teleop.config.period)

    def out(self, port):
        return np.array(self.teleop.GetOutputPort(port).Eval(self.context))

    def command(self, robot):
        return self.out(f"{robot}.operator_command")

    def finish(self, robot, state=Status.DONE):
        """The controller finished the operator's last primitive on ``robot``."""
        _, seq = self.command(robot)
        self.set_status(robot, state, encode_seq(int(seq), OPERATOR))
        self.step()


TELEOP_WORLD = """name: teleop_corridor
cell_size: 0.6
wall_height: 1.0
floor: |
  #########
  #. . . .#
  #       #
  #1 . . .#
  #       #
  #. . . .#
  #       #
  #. . . .#
  #########
"""
