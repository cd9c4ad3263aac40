"""The terrain observation vector: what the TerrainCategorizer tells the map and the executive.

One vector per categorized scan: :data:`OBS_HEADER` (the scan's serial and the robot's cell),
then for each neighbour cell E, N, W, S the fields :data:`OBS_FIELDS` (its row and column, its
class (a ``worlds.spec.Terrain`` value, :data:`UNKNOWN` when not seen), slope B, tilt (rad),
roughness R (m), mean residual (m), points, drop fraction, top and median height above the
floor (m), blocked flag, far-wall flag); serial 0 = no scan categorized yet.
:func:`encode_observations` writes it (the categorizer); :func:`decode_observations` reads it
(the FrontierMap, the executive, the replay).

Drake-free (numpy); reads and writes nothing.
"""

from __future__ import annotations

import numpy as np

UNKNOWN = -1  # class of a neighbour cell that was not scanned

OBS_FIELDS = ("row", "col", "terrain", "slope_B", "tilt", "roughness", "mean_residual",
              "n_points", "drop_fraction", "height_top", "height_median", "blocked",
              "far_wall")
OBS_HEADER = ("serial", "robot_row", "robot_col")
OBS_SIZE = len(OBS_HEADER) + 4 * len(OBS_FIELDS)


def encode_observations(serial: int, robot_cell, features) -> np.ndarray:
    """The ``observations`` vector of scan ``serial`` taken in ``robot_cell`` (row, col), from
    the four neighbours' features E, N, W, S (objects with the attributes :data:`OBS_FIELDS`,
    such as :class:`~systems.terrain_categorizer.CellFeatures`)."""
    out = [float(serial), float(robot_cell[0]), float(robot_cell[1])]
    for f in features:
        out += [float(getattr(f, name)) for name in OBS_FIELDS]
    return np.array(out)


def decode_observations(v) -> tuple[int, tuple[int, int], list[dict]]:
    """Inverse of the ``observations`` port layout: (serial, robot cell, one dict per neighbour
    E, N, W, S with the keys of :data:`OBS_FIELDS`)."""
    v = np.asarray(v, dtype=float)
    if v.size != OBS_SIZE:
        raise ValueError(f"an observation vector has {OBS_SIZE} entries, got {v.size}")
    h = len(OBS_HEADER)
    cells = []
    for i in range(4):
        chunk = v[h + i * len(OBS_FIELDS): h + (i + 1) * len(OBS_FIELDS)]
        d = dict(zip(OBS_FIELDS, chunk.tolist()))
        for key in ("row", "col", "terrain", "n_points"):
            d[key] = int(d[key])
        d["blocked"] = bool(d["blocked"])
        d["far_wall"] = bool(d["far_wall"])
        cells.append(d)
    return int(v[0]), (int(v[1]), int(v[2])), cells
