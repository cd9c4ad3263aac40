"""A rotating scan's rays as points in the world frame: :func:`scan_points`.

Every range of a :class:`~systems.depth_scan.DepthScan` becomes a ray from its scanner's origin
through the INS pose of its capture (so INS error shows up exactly as it would on the robot),
with where it would meet the robot's floor plane (:class:`ScanPoints`).
:func:`drop_teammate_rays` removes the rays that end on a teammate. The categorizer classifies
cells from these points; the map visualizer draws them.

Reads nothing from disk; writes nothing.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from models.p3at import SCANNER_HEIGHT
from systems.depth_scan import DepthScan
from systems.range_scanner import RangeScannerConfig, ray_directions


def pose_to_matrix(pose) -> np.ndarray:
    """[x, y, z, roll, pitch, yaw] (``models.p3at.POSE_FIELDS``) -> 4 x 4 homogeneous transform
    (Drake's RollPitchYaw convention, R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pose = np.asarray(pose, dtype=float)
    return RigidTransform(RollPitchYaw(pose[3:6]), pose[:3]).GetAsMatrix4()


@dataclasses.dataclass
class ScanPoints:
    """Every ray of a scan in the world frame (flattened over direction, step and ray).

    Attributes:
        origins: (M, 3) scanner origins; directions: (M, 3) unit ray directions;
        ranges: (M,) measured ranges (+inf no return, -inf too close);
        floor_z: (M,) height of the robot's floor plane at that capture (INS estimate);
        floor_hits: (M, 3) where the ray would meet that floor plane (NaN for rays not going
            down);
        direction_index, step: (M,) which scanner and which capture step.
    """

    origins: np.ndarray
    directions: np.ndarray
    ranges: np.ndarray
    floor_z: np.ndarray
    floor_hits: np.ndarray
    direction_index: np.ndarray
    step: np.ndarray

    @property
    def finite(self) -> np.ndarray:
        return np.isfinite(self.ranges) & (self.ranges > 0)

    @property
    def points(self) -> np.ndarray:
        """(M, 3) hit points (NaN where there is no finite return)."""
        r = np.where(self.finite, self.ranges, np.nan)
        return self.origins + r[:, None] * self.directions


def scan_points(scan: DepthScan, mounts: np.ndarray, *, scanner: RangeScannerConfig | None = None,
                scanner_height: float = SCANNER_HEIGHT) -> ScanPoints:
    """The rays of the captured steps of ``scan`` in the world frame, through the INS poses.

    ``mounts``: (4, 4, 4) poses X_BS of the scanner frames in the INS body frame
    (:func:`systems.range_scanner.scanner_mounts`)."""
    scanner = scanner or RangeScannerConfig()
    dirs_S = ray_directions(scanner)  # (N, 3)
    num_rays = dirs_S.shape[0]
    origins, dirs, ranges, floor_z, dir_idx, steps = [], [], [], [], [], []
    for k in np.flatnonzero(scan.captured):
        X_WB = pose_to_matrix(scan.poses[k])
        for d in range(mounts.shape[0]):
            X_WS = X_WB @ mounts[d]
            R, o = X_WS[:3, :3], X_WS[:3, 3]
            origins.append(np.broadcast_to(o, (num_rays, 3)))
            dirs.append(dirs_S @ R.T)
            ranges.append(scan.ranges[d, k])
            fz = (X_WS @ np.array([0.0, 0.0, -scanner_height, 1.0]))[2]
            floor_z.append(np.full(num_rays, fz))
            dir_idx.append(np.full(num_rays, d))
            steps.append(np.full(num_rays, k))
    if not origins:
        empty = np.zeros((0, 3))
        return ScanPoints(empty, empty, np.zeros(0), np.zeros(0), empty, np.zeros(0, int),
                          np.zeros(0, int))
    origins = np.concatenate(origins)
    dirs = np.concatenate(dirs)
    ranges = np.concatenate(ranges).astype(float)
    floor_z = np.concatenate(floor_z)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (floor_z - origins[:, 2]) / dirs[:, 2]
    down = dirs[:, 2] < -1e-6
    floor_hits = np.where(down[:, None], origins + t[:, None] * dirs, np.nan)
    return ScanPoints(origins, dirs, ranges, floor_z, floor_hits, np.concatenate(dir_idx),
                      np.concatenate(steps))


def drop_teammate_rays(pts: ScanPoints, teammates: np.ndarray, *,
                       half_extents: tuple[float, float],
                       z_range: tuple[float, float]) -> ScanPoints:
    """``pts`` without the rays that end on a teammate: a finite hit point inside a teammate's
    footprint box (``half_extents`` (half length, half width, in m) around its INS x, y, along
    its INS yaw; ``z_range`` (bottom, top, in m) around its INS z) at the ray's capture step.
    ``teammates``: (num_steps, M, 6) INS poses per capture step (NaN rows: unknown). A dropped
    ray has no range (NaN: not a point, not a missing return) and no floor hit (it is no floor
    ray of any cell)."""
    teammates = np.asarray(teammates, dtype=float)
    if teammates.size == 0 or len(pts.ranges) == 0:
        return pts
    hl, hw = half_extents
    lo, hi = z_range
    P = pts.points
    on = np.zeros(len(pts.ranges), dtype=bool)
    poses = teammates[pts.step]  # (M_rays, M, 6)
    for j in range(poses.shape[1]):
        q = poses[:, j]
        dx, dy = P[:, 0] - q[:, 0], P[:, 1] - q[:, 1]
        c, s = np.cos(q[:, 5]), np.sin(q[:, 5])
        with np.errstate(invalid="ignore"):
            inside = (np.abs(c * dx + s * dy) <= hl) & (np.abs(-s * dx + c * dy) <= hw) & \
                (P[:, 2] >= q[:, 2] + lo) & (P[:, 2] <= q[:, 2] + hi)
        on |= inside & pts.finite
    if not on.any():
        return pts
    return dataclasses.replace(pts, ranges=np.where(on, np.nan, pts.ranges),
                               floor_hits=np.where(on[:, None], np.nan, pts.floor_hits))
