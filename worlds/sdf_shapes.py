"""The pieces of a generated world's SDF: shapes as text, and the objects standing in cells.

:class:`Shape` is one piece of geometry (collision and visual of the same shape) with its pose,
colour and friction; :func:`box`, :func:`cylinder` and :func:`sphere` make them, printing every
number with a fixed number of decimals (:func:`fmt_float`) so the SDF text is deterministic.
:func:`object_shapes` draws the shapes of one object (small or large rubble, a chair, a desk, a
victim, a decoy) from a random generator, in the object's own frame, with its horizontal sizes
scaled by ``s`` = cell_size / 0.6. :mod:`worlds.sdf` assembles them into a world.

Pure Python and numpy; reads and writes nothing.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

# ---- object sizes (in metres) ------------------------------------------------------------------
SMALL_RUBBLE_MAX_HEIGHT = 0.06  # m
SMALL_RUBBLE_SINK = 0.01  # m
LARGE_RUBBLE_MIN_HEIGHT = 0.32  # m
LARGE_RUBBLE_MAX_HEIGHT = 0.50  # m
DESK_HEIGHT = 0.72  # m

# ---- surface friction (Drake combines mu_a, mu_b as 2 mu_a mu_b / (mu_a + mu_b)) -------------
# Drivable surfaces grip (mu = 1, rubber on concrete); the faces of walls and non-climbable
# objects are slippery, so a wheel pressed against them by the drive cannot climb them (with mu = 1
# on a vertical face the P3AT's front wheels climb a wall and the robot flips over backwards).
FLOOR_MU = 1.0
SMALL_RUBBLE_MU = 1.0
LARGE_RUBBLE_MU = 0.1
WALL_MU = 0.1
FURNITURE_MU = 0.1
BODY_MU = 0.1

# ---- colours (RGBA) of the objects ----------------------------------------------------------
_RUBBLE_RGBA = ((0.58, 0.57, 0.55, 1.0), (0.50, 0.48, 0.46, 1.0), (0.66, 0.62, 0.56, 1.0))
_CHAIR_RGBA = (0.08, 0.08, 0.10, 1.0)
_CHAIR_CLOTH_RGBA = (0.15, 0.25, 0.55, 1.0)
_WOOD_RGBA = (0.55, 0.38, 0.22, 1.0)
_DRAWER_RGBA = (0.45, 0.30, 0.18, 1.0)
_SKIN_RGBA = (0.87, 0.68, 0.55, 1.0)
_SHIRT_RGBA = (0.80, 0.30, 0.10, 1.0)
_TROUSERS_RGBA = (0.15, 0.20, 0.35, 1.0)
_CARPET_RGBA = (0.45, 0.10, 0.12, 1.0)
_CARDBOARD_RGBA = (0.72, 0.56, 0.36, 1.0)


# ---- text and shapes -------------------------------------------------------------------------
def fmt_float(x: float) -> str:
    """Stable float text: 5 decimals, no negative zero."""
    s = f"{x:.5f}"
    return "0.00000" if s == "-0.00000" else s


def fmt_vector(*xs: float) -> str:
    return " ".join(fmt_float(x) for x in xs)


def fmt_rgba(c: tuple[float, ...]) -> str:
    return " ".join(f"{x:.2f}" for x in c)


@dataclasses.dataclass(frozen=True)
class Shape:
    """One piece of geometry: collision + visual of the same shape."""

    name: str
    geometry: str  # the inner XML of <geometry>
    pose: tuple[float, float, float, float, float, float]
    rgba: tuple[float, ...]
    mu: float
    collision: bool = True
    visual: bool = True


def box(name, size, pose, rgba, mu, **kw) -> Shape:
    return Shape(name, f"<box><size>{fmt_vector(*size)}</size></box>", tuple(pose), rgba, mu, **kw)


def cylinder(name, radius, length, pose, rgba, mu) -> Shape:
    geometry = f"<cylinder><radius>{fmt_float(radius)}</radius><length>{fmt_float(length)}</length></cylinder>"
    return Shape(name, geometry, tuple(pose), rgba, mu)


def sphere(name, radius, pose, rgba, mu) -> Shape:
    return Shape(name, f"<sphere><radius>{fmt_float(radius)}</radius></sphere>", tuple(pose), rgba, mu)


def _half_height(half_extents, roll: float, pitch: float) -> float:
    """Vertical half-extent of a box rotated by SDF roll-pitch-yaw (independent of yaw)."""
    a, b, c = half_extents
    return (abs(math.sin(pitch)) * a + abs(math.cos(pitch) * math.sin(roll)) * b
            + abs(math.cos(pitch) * math.cos(roll)) * c)


def _small_rubble(rng: np.random.Generator, s: float) -> list[Shape]:
    shapes = []
    for k in range(int(rng.integers(6, 9))):
        half = np.array([rng.uniform(0.10, 0.22) * s, rng.uniform(0.08, 0.18) * s,
                         rng.uniform(0.02, 0.04)]) / 2
        roll, pitch = rng.uniform(-0.35, 0.35, size=2)
        yaw = rng.uniform(-math.pi, math.pi)
        hz = _half_height(half, roll, pitch)
        limit = (SMALL_RUBBLE_MAX_HEIGHT + SMALL_RUBBLE_SINK) / 2
        if hz > limit:  # flatten the tilt until the piece's top is below the height limit
            roll, pitch = roll * limit / hz, pitch * limit / hz
            hz = _half_height(half, roll, pitch)
            while hz > limit:  # (terminates: untilted, every piece is low enough)
                roll, pitch = 0.9 * roll, 0.9 * pitch
                hz = _half_height(half, roll, pitch)
        x, y = rng.uniform(-0.14 * s, 0.14 * s, size=2)
        z = hz - SMALL_RUBBLE_SINK
        shapes.append(box(f"piece{k}", 2 * half, (x, y, z, roll, pitch, yaw),
                           _RUBBLE_RGBA[k % 3], SMALL_RUBBLE_MU))
    return shapes


def _large_rubble(rng: np.random.Generator, s: float) -> list[Shape]:
    side = rng.uniform(0.30, 0.40, size=2) * s
    height = rng.uniform(LARGE_RUBBLE_MIN_HEIGHT, LARGE_RUBBLE_MAX_HEIGHT - 0.05)
    roll, pitch = rng.uniform(-0.14, 0.14, size=2)
    yaw = rng.uniform(-math.pi, math.pi)
    half = np.array([side[0], side[1], height]) / 2
    hz = _half_height(half, roll, pitch)
    if 2 * hz - 0.02 > LARGE_RUBBLE_MAX_HEIGHT:
        half[2] -= (2 * hz - 0.02 - LARGE_RUBBLE_MAX_HEIGHT) / 2
        hz = _half_height(half, roll, pitch)
    shapes = [box("core", 2 * half, (0, 0, hz - 0.02, roll, pitch, yaw), _RUBBLE_RGBA[1],
                   LARGE_RUBBLE_MU)]
    n = int(rng.integers(4, 6))
    for k in range(n):
        bearing = 2 * math.pi * (k + rng.uniform(-0.2, 0.2)) / n
        r = rng.uniform(0.12, 0.16) * s
        w = rng.uniform(0.10, 0.16) * s
        hh = rng.uniform(0.16, 0.28)
        cr, cp = rng.uniform(-0.17, 0.17, size=2)
        chalf = np.array([w, rng.uniform(0.08, 0.14) * s, hh]) / 2
        chz = _half_height(chalf, cr, cp)
        shapes.append(box(f"chunk{k}", 2 * chalf,
                           (r * math.cos(bearing), r * math.sin(bearing), chz - 0.02, cr, cp,
                            rng.uniform(-math.pi, math.pi)),
                           _RUBBLE_RGBA[k % 3], LARGE_RUBBLE_MU))
    return shapes


def _chair(rng: np.random.Generator, s: float) -> list[Shape]:
    yaw = rng.uniform(-math.pi, math.pi)
    shapes = []
    leg_len = 0.25 * s
    for k in range(5):
        a = yaw + 2 * math.pi * k / 5
        # Legs 0.09-0.15 high on upright caster cylinders: vertical faces reaching above a
        # wheel's axle (0.11), so no wheel rolls onto them, and into the chassis' way (0.10 m
        # clearance) between them.
        shapes.append(box(f"leg{k}", (leg_len, 0.04, 0.06),
                           (leg_len / 2 * math.cos(a), leg_len / 2 * math.sin(a), 0.12, 0, 0, a),
                           _CHAIR_RGBA, FURNITURE_MU))
        shapes.append(cylinder(f"caster{k}", 0.03, 0.09,
                                ((leg_len - 0.03) * math.cos(a), (leg_len - 0.03) * math.sin(a),
                                 0.045, 0, 0, 0), _CHAIR_RGBA, FURNITURE_MU))
    shapes.append(cylinder("column", 0.025, 0.42 - 0.15, (0, 0, (0.42 + 0.15) / 2, 0, 0, 0),
                            _CHAIR_RGBA, FURNITURE_MU))
    shapes.append(cylinder("seat", 0.22 * s, 0.07, (0, 0, 0.455, 0, 0, 0), _CHAIR_CLOTH_RGBA,
                            FURNITURE_MU))
    back = 0.18 * s
    shapes.append(box("backrest", (0.05, 0.34 * s, 0.40),
                       (-back * math.cos(yaw), -back * math.sin(yaw), 0.72, 0, 0, yaw),
                       _CHAIR_CLOTH_RGBA, FURNITURE_MU))
    return shapes


def _desk(rng: np.random.Generator, s: float) -> tuple[list[Shape], float]:
    """A collapsed desk built along +x (pedestal at +x); returns the shapes and the model yaw."""
    yaw = float(rng.integers(4)) * math.pi / 2
    ped_w, ped_d, ped_h = 0.20 * s, 0.50 * s, 0.70
    ped_x = 0.28 * s - ped_w / 2
    drawer_w, drawer_h = 0.25 * s, 0.16
    drawer_x = -0.28 * s + drawer_w / 2
    shapes = [
        box("pedestal", (ped_w, ped_d, ped_h), (ped_x, 0, ped_h / 2, 0, 0, 0), _WOOD_RGBA,
             FURNITURE_MU),
        box("drawers", (drawer_w, 0.50 * s, drawer_h), (drawer_x, 0, drawer_h / 2, 0, 0, 0),
             _DRAWER_RGBA, FURNITURE_MU),
    ]
    # The broken top leans from the pedestal's top edge down onto the fallen drawer unit.
    t = 0.03
    x_hi, z_hi = 0.255 * s, DESK_HEIGHT
    x_lo, z_lo = -0.24 * s, drawer_h + t
    angle = math.atan2(z_hi - z_lo, x_hi - x_lo)
    length = math.hypot(x_hi - x_lo, z_hi - z_lo)
    cx = (x_hi + x_lo) / 2 + math.sin(angle) * t / 2
    cz = (z_hi + z_lo) / 2 - math.cos(angle) * t / 2
    shapes.append(box("top", (length, 0.50 * s, t), (cx, 0, cz, 0, -angle, 0), _WOOD_RGBA,
                       FURNITURE_MU))
    return shapes, yaw


def _victim(rng: np.random.Generator, s: float) -> tuple[list[Shape], float]:
    """A person lying on the back along +x (head at +x)."""
    yaw = float(rng.integers(4)) * math.pi / 2
    shapes = [
        # The head is an upright cylinder: a sphere's lower half would be a wedge that lifts
        # the chassis of a robot driving into it.
        cylinder("head", 0.075, 0.15, (0.185 * s, 0, 0.075, 0, 0, 0), _SKIN_RGBA, BODY_MU),
        box("torso", (0.24 * s, 0.22 * s, 0.16), (0.0, 0, 0.08, 0, 0, 0), _SHIRT_RGBA, BODY_MU),
    ]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        shapes.append(box(f"{side}_leg", (0.16 * s, 0.09 * s, 0.12),
                           (-0.19 * s, sign * 0.05 * s, 0.06, 0, 0, 0), _TROUSERS_RGBA, BODY_MU))
        shapes.append(box(f"{side}_arm", (0.20 * s, 0.055 * s, 0.08),
                           (0.0, sign * 0.1375 * s, 0.04, 0, 0, 0), _SHIRT_RGBA, BODY_MU))
        shapes.append(sphere(f"{side}_hand", 0.035, (0.12 * s, sign * 0.1375 * s, 0.035, 0,
                                                          0, 0), _SKIN_RGBA, BODY_MU))
    return shapes, yaw


def _decoy(rng: np.random.Generator, s: float) -> tuple[list[Shape], float]:
    """A rolled-up carpet and a crate along +x: victim-sized, not a person."""
    yaw = float(rng.integers(4)) * math.pi / 2
    return [
        cylinder("carpet_roll", 0.09, 0.36 * s, (-0.09 * s, 0, 0.09, 0, math.pi / 2, 0),
                  _CARPET_RGBA, BODY_MU),
        box("crate", (0.16 * s, 0.24 * s, 0.20), (0.18 * s, 0, 0.10, 0, 0, 0), _CARDBOARD_RGBA,
             BODY_MU),
    ], yaw


def object_shapes(kind: str, rng: np.random.Generator, s: float) -> tuple[list[Shape], float]:
    """The shapes of an object in its cell frame and the yaw of that frame."""
    if kind == "small_rubble":
        return _small_rubble(rng, s), 0.0
    if kind == "large_rubble":
        return _large_rubble(rng, s), 0.0
    if kind == "chair":
        return _chair(rng, s), 0.0
    if kind == "desk":
        return _desk(rng, s)
    if kind == "victim":
        return _victim(rng, s)
    assert kind == "decoy", kind
    return _decoy(rng, s)


# ---- the world --------------------------------------------------------------------------------
