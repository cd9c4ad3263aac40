"""The Pioneer 3-AT's facts, named once: its dimensions and the pose layout every port uses.

``models/p3at.sdf`` is the robot itself; the numbers here are the ones code needs without
parsing it (the move controller's wheel radius, the monitor's floor height, the categorizer's
scanner height, the teammate box, the world generator's clearances). ``tests/test_p3at_model.py``
checks them against the SDF, so the two cannot drift apart.

Use::

    from models.p3at import CHASSIS_HEIGHT, POSE_SIZE, WHEEL_RADIUS

Drake-free; reads and writes nothing.
"""

from __future__ import annotations

import math

# ---- the pose layout ---------------------------------------------------------------------------

#: The slots of a pose vector, as the ground truth and the INS output it: x, y, z (in metres),
#: roll, pitch, yaw (in radians; Drake's RollPitchYaw).
POSE_FIELDS = ("x", "y", "z", "roll", "pitch", "yaw")
POSE_SIZE = len(POSE_FIELDS)

# ---- wheels and chassis --------------------------------------------------------------------------

WHEEL_RADIUS = 0.11  # m: the four wheels' radius
WHEEL_WIDTH = 0.075  # m: the wheels' width
WHEEL_X = 0.135  # m: the axles ahead of and behind the chassis frame
WHEEL_Y = 0.197  # m: the wheels left and right of the chassis frame (half the track)
TRACK_WIDTH = 2 * WHEEL_Y  # m: between the left and right wheels' centres
#: m: the chassis frame above a flat floor (it sits on the axles, so: the wheel radius).
CHASSIS_HEIGHT = WHEEL_RADIUS
#: m: length and width of the robot's footprint (the real P3AT's 508 x 497 mm; the model's
#: wheels and top plate lie inside it).
FOOTPRINT = (0.508, 0.497)

# ---- sensors -------------------------------------------------------------------------------------

#: The range scanners, in the order used everywhere (images, state vectors), and their yaw in the
#: chassis frame (Drake: +pi/2 = LEFT). Their frames are ``scanner_<direction>`` in the SDF.
SCANNER_DIRECTIONS = ("front", "left", "back", "right")
SCANNER_YAWS = (0.0, math.pi / 2, math.pi, -math.pi / 2)
SCANNER_MOUNT_Z = 0.19  # m: the scanner frames above the chassis frame
SCANNER_HEIGHT = 0.30  # m: the scanner frames above a flat floor (CHASSIS_HEIGHT + mount)
#: m: the victim camera frame ``camera`` ahead of and above the chassis frame.
CAMERA_MOUNT = (0.22, 0.0, 0.22)
