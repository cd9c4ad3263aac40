"""The action ids of the USAR task, the primitive actions of the MAXQ hierarchy.

Action space (``N_ACTIONS`` = 26):
    5 d + q (d = 0..3 the global exploration direction EAST / NORTH / WEST / SOUTH, q = 0..4):
          the Navigate primitives of Navigate(d) (d only selects which desired direction D_E the
          step is rewarded against: the planned path to the nearest reachable frontier of the
          claimed sub-scene inside the 90-degree cone around d): q = 0, 1, 2 rotate by theta =
          LEFT (+pi/2), BACK (pi), RIGHT (-pi/2) (the interface's rotate-to-heading with the
          heading current + theta; theta = FRONT would do nothing and is left out), 3 FORWARD,
          4 BACKWARD;
    20    TAG the nearest victim candidate in sensor range;
    21    SCAN again (victim identification);
    22    DISMISS the nearest candidate (not a victim);
    23    REQUEST_HUMAN (semi-autonomous only);
    24-25 CLAIM sub-scene slot 0 / 1 (the nearest / second-nearest unclaimed sub-scene with a
          reachable frontier; claims are team state, teammates skip claimed sub-scenes). A claim
          takes ``TaskConfig.claim_s`` (a radio message to the teammates; a robot alone
          sends none).

Use :func:`nav_action` for a Navigate primitive's id and ``ACTION_NAMES[a]`` for a readable name.
:meth:`maxq.domains.usar.team.UsarTeam.step` runs an action.
"""

from __future__ import annotations

NAV_TURN_LEFT, NAV_TURN_BACK, NAV_TURN_RIGHT, NAV_FORWARD, NAV_BACKWARD = range(5)
NAV_PRIMITIVES = 5
DIRECTIONS = ("East", "North", "West", "South")
TAG, SCAN, DISMISS, REQUEST_HUMAN = 20, 21, 22, 23
CLAIM_0, CLAIM_1 = 24, 25
N_ACTIONS = 26
NAV_ACTIONS = tuple(range(4 * NAV_PRIMITIVES))
VI_ACTIONS = (TAG, SCAN, DISMISS)
CLAIM_ACTIONS = (CLAIM_0, CLAIM_1)
_NAV_NAMES = ("turn_left", "turn_back", "turn_right", "forward", "backward")
ACTION_NAMES = tuple(f"{n}({d})" for d in DIRECTIONS for n in _NAV_NAMES) + (
    "tag", "scan", "dismiss", "request_human", "claim_0", "claim_1")


def nav_action(direction: int, q: int) -> int:
    """The action id of Navigate primitive ``q`` (0..4) of Navigate(direction)."""
    return direction * NAV_PRIMITIVES + q
