"""Plane fits of a cell's points (thesis Equations 6 and 7) and the voxel grid they are fitted to.

:func:`fit_plane` returns a :class:`PlaneFit`: the plane ``z = A x + B y + C`` and the roughness
``R``, solved in the points' principal axes (the categorizer's default) or by Equation (6)'s
normal equations as printed (:func:`fit_height_plane`, for comparison; see the categorizer's
module docstring for why). :func:`voxel_downsample` keeps one point per occupied voxel, so a
surface counts by its area, not by the scanner's ray density.

Pure numpy; reads and writes nothing.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

MAX_SLOPE = 1e6  # |A|, |B| of an exactly vertical plane (dimensionless)


@dataclasses.dataclass
class PlaneFit:
    """Equation (6) plane z = A x + B y + C and Equation (7) roughness of n points."""

    A: float
    B: float
    C: float
    roughness: float  # R = sum of the distances to the plane (in metres)
    n: int
    # Unit normal of the plane, z component >= 0 (NaN when there are no points).
    normal: tuple[float, float, float] = (float("nan"),) * 3

    @property
    def tilt(self) -> float:
        """Angle between the plane and the horizontal (in radians; NaN without points)."""
        nz = abs(self.normal[2])
        return math.acos(min(1.0, nz)) if math.isfinite(nz) else float("nan")

    @property
    def mean_residual(self) -> float:
        """R / n (in metres)."""
        return self.roughness / self.n if self.n else float("nan")


def fit_plane(points: np.ndarray, method: str = "principal") -> PlaneFit:
    """The least-squares plane through (n, 3) points and its roughness (Equations 6 and 7).

    ``method`` = "principal" (the categorizer's): solved in the points' principal-axes frame
    (total least squares): the plane passes through
    the centroid c and its normal is the right singular vector of the smallest singular value of
    the centred points, which minimizes the sum of squared distances to the plane. This is
    Equation (6)'s plane for points on a plane and close to it for near-horizontal surfaces, and
    it stays well-posed for vertical ones (see the module docstring). Returned in Equation (6)'s
    form, A = -n_x / n_z, B = -n_y / n_z, C = c_z - A c_x - B c_y (|A|, |B| bounded by
    :data:`MAX_SLOPE`), with R = sum |n . (p_i - c)| (Equation 7 along the plane's normal).
    Degenerate inputs (collinear or coincident points) get one of the planes containing them.

    ``method`` = "height": :func:`fit_height_plane`, Equation (6)'s normal equations as printed,
    kept for comparison (``scripts/terrain_table.py --compare-fits``)."""
    if method not in PLANE_FITS:
        raise ValueError(f"unknown plane fit {method!r}; expected one of {', '.join(PLANE_FITS)}")
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    n = len(P)
    if n == 0:
        return PlaneFit(float("nan"), float("nan"), float("nan"), float("nan"), 0)
    if method == "height":
        return fit_height_plane(P)
    c = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - c, full_matrices=True)
    normal = vt[-1] if vt[-1][2] >= 0 else -vt[-1]
    nz = max(float(normal[2]), 1.0 / MAX_SLOPE)
    A, B = -normal[0] / nz, -normal[1] / nz
    C = c[2] - A * c[0] - B * c[1]
    R = float(np.abs((P - c) @ normal).sum())
    return PlaneFit(float(A), float(B), float(C), R, n, tuple(float(v) for v in normal))


def fit_height_plane(points: np.ndarray) -> PlaneFit:
    """Equation (6) as printed: the normal equations of z = A x + B y + C, solved directly (a
    pseudo-inverse when they are singular, e.g. collinear points), and Equation (7),
    R = sum |z_i - (A x_i + B y_i + C)|. Ill-posed for near-vertical surfaces."""
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    n = len(P)
    if n == 0:
        return PlaneFit(float("nan"), float("nan"), float("nan"), float("nan"), 0)
    x, y, z = P[:, 0], P[:, 1], P[:, 2]
    M = np.array([[x @ x, x @ y, x.sum()],
                  [x @ y, y @ y, y.sum()],
                  [x.sum(), y.sum(), float(n)]])
    rhs = np.array([x @ z, y @ z, z.sum()])
    if np.linalg.cond(M) < 1e12:
        A, B, C = np.linalg.solve(M, rhs)
    else:
        A, B, C = np.linalg.pinv(M) @ rhs
    R = float(np.abs(z - (A * x + B * y + C)).sum())
    normal = np.array([-A, -B, 1.0]) / math.sqrt(A * A + B * B + 1.0)
    return PlaneFit(float(A), float(B), float(C), R, n, tuple(float(v) for v in normal))


#: The ways :func:`fit_plane` solves Equation (6).
PLANE_FITS = ("principal", "height")


def voxel_downsample(points: np.ndarray, size: float) -> np.ndarray:
    """One point per occupied cube of a grid of edge ``size`` (in metres), one cube centred on
    the frame's origin (so a floor at z = 0 lies mid-voxel, not on a voxel boundary): the centroid
    of the points in it. Rows are sorted by voxel index, so the result does not depend on the
    order of the input points. ``size`` = 0 returns the points unchanged."""
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(P) == 0 or size == 0:
        return P.copy()
    keys = np.floor(P / size + 0.5).astype(np.int64)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, inverse, P)
    return sums / counts[:, None]
