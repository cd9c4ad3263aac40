"""The rotating scan as data: its shape (:class:`ScanConfig`), one scan (:class:`DepthScan`) and
the codec between a scan and the ScanAssembler's discrete state vector.

A :class:`DepthScan` holds, for each of the four scanners (``models.p3at.SCANNER_DIRECTIONS``)
and each capture step of the sweep, a range profile, with the INS pose of that capture and the
teammates' poses. The :class:`~systems.scan_assembler.ScanAssembler` writes it, the
:class:`~systems.terrain_categorizer.TerrainCategorizer` and the map visualizer read it; this
module lets them share the type without importing one another.

State vector layout (:func:`state_layout`): the ranges (direction, step, ray), the poses (step,
6), the captured flags (step), the teammates' poses (step, teammate, 6), then ``meta`` =
[scans completed, capturing, last step seen, first and last capture time] (indices
:data:`COMPLETED` ... :data:`T_END`). :func:`decode_scan_state` turns such a vector into a
:class:`DepthScan`.

Drake-free (numpy); reads and writes nothing.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from models.p3at import POSE_SIZE, SCANNER_DIRECTIONS

NUM_DIRECTIONS = len(SCANNER_DIRECTIONS)


@dataclasses.dataclass
class ScanConfig:
    """Shape and polling of the rotating scan."""

    # Number of capture steps of one scan (the 1 deg bins of -10 deg .. +10 deg = 20).
    num_steps: int = 20
    # Rays per scanner (must match the RangeScanner).
    num_rays: int = 100
    # Period at which scan_capture is polled (in seconds); shorter than the controller's settle
    # hold at each step.
    poll_period: float = 0.01

    def validate(self) -> None:
        for name in ("num_steps", "num_rays"):
            value = getattr(self, name)
            if int(value) != value or value < 1:
                raise ValueError(f"ScanConfig.{name} must be a positive integer, got {value!r}")
        if not self.poll_period > 0:
            raise ValueError(f"ScanConfig.poll_period must be > 0 (in seconds), "
                             f"got {self.poll_period!r}")


@dataclasses.dataclass
class DepthScan:
    """One rotating scan.

    Attributes:
        ranges: (4, num_steps, num_rays) ranges in metres, [direction, step, ray]; directions in
            :data:`SCANNER_DIRECTIONS` order, ray 0 = top; +inf = no return, -inf = too close,
            NaN = step not captured.
        poses: (num_steps, 6) INS pose [x, y, z, roll, pitch, yaw] of the chassis at each capture
            (NaN where not captured).
        captured: (num_steps,) bool.
        serial: number of scans finished up to this one (1 for the first; 0 while this one is
            being captured or was never finished).
        t_start, t_end: simulated times of the first and last capture (in seconds).
        teammates: (num_steps, M, 6) INS poses of the robot's M teammates at each capture (what
            the team radio reported; M = 0 for a robot alone). The categorizer drops the rays
            that end on them.
    """

    ranges: np.ndarray
    poses: np.ndarray
    captured: np.ndarray
    serial: int = 0
    t_start: float = float("nan")
    t_end: float = float("nan")
    teammates: np.ndarray = dataclasses.field(
        default_factory=lambda: np.zeros((0, 0, POSE_SIZE)))

    @property
    def complete(self) -> bool:
        return bool(np.all(self.captured))

    @property
    def duration(self) -> float:
        """Simulated time from the first to the last capture (in seconds)."""
        return self.t_end - self.t_start

    def depth_image(self, direction: str) -> np.ndarray:
        """The (num_rays, num_steps) depth image of one direction as Figure 11 shows it: row 0 =
        top ray, column 0 = the -9.5 deg step."""
        if direction not in SCANNER_DIRECTIONS:
            raise ValueError(f"unknown scanner direction {direction!r}; expected one of "
                             f"{', '.join(SCANNER_DIRECTIONS)}")
        return self.ranges[SCANNER_DIRECTIONS.index(direction)].T.copy()

    @staticmethod
    def empty(config: ScanConfig, num_teammates: int = 0) -> "DepthScan":
        return DepthScan(
            ranges=np.full((NUM_DIRECTIONS, config.num_steps, config.num_rays), np.nan),
            poses=np.full((config.num_steps, POSE_SIZE), np.nan),
            captured=np.zeros(config.num_steps, dtype=bool),
            teammates=np.full((config.num_steps, num_teammates, POSE_SIZE), np.nan))


def scan_step_yaws(num_steps: int = 20, step_deg: float = 1.0) -> np.ndarray:
    """Yaw offsets of the capture steps (in radians), symmetric about 0: the centres of
    ``num_steps`` bins of ``step_deg`` degrees (-9.5 deg .. +9.5 deg by 1 deg by default, as the
    move controller's SCAN)."""
    half = (num_steps - 1) / 2
    return np.deg2rad((np.arange(num_steps) - half) * step_deg)


# ---- the state-vector codec ------------------------------------------------------------------

#: Indices into the ``meta`` slice of the state vector.
COMPLETED, CAPTURING, LAST_K, T_START, T_END = range(5)
META_SIZE = 5


def state_layout(config: ScanConfig, num_teammates: int = 0) -> dict[str, slice]:
    """Slices of the state vector: ``ranges``, ``poses``, ``captured``, ``teammates``, ``meta``
    and ``size`` (the whole vector)."""
    n_img = NUM_DIRECTIONS * config.num_steps * config.num_rays
    n_pose = config.num_steps * POSE_SIZE
    s = config.num_steps
    o = 0
    out = {}
    for name, size in (("ranges", n_img), ("poses", n_pose), ("captured", s),
                       ("teammates", n_pose * num_teammates), ("meta", META_SIZE)):
        out[name] = slice(o, o + size)
        o += size
    out["size"] = slice(0, o)
    return out


def initial_scan_state(config: ScanConfig, num_teammates: int = 0) -> np.ndarray:
    """The state vector of an assembler that has captured nothing yet."""
    lay = state_layout(config, num_teammates)
    initial = np.zeros(lay["size"].stop)
    initial[lay["ranges"]] = np.nan
    initial[lay["poses"]] = np.nan
    initial[lay["teammates"]] = np.nan
    meta = lay["meta"].start
    initial[meta + LAST_K] = -1.0
    initial[meta + T_START] = np.nan
    initial[meta + T_END] = np.nan
    return initial


def decode_scan_state(x: np.ndarray, config: ScanConfig, num_teammates: int = 0) -> DepthScan:
    """The :class:`DepthScan` a state vector of :func:`state_layout` holds (copies)."""
    lay = state_layout(config, num_teammates)
    meta = x[lay["meta"]]
    captured = x[lay["captured"]] > 0
    return DepthScan(
        ranges=x[lay["ranges"]].reshape(NUM_DIRECTIONS, config.num_steps,
                                        config.num_rays).copy(),
        poses=x[lay["poses"]].reshape(config.num_steps, POSE_SIZE).copy(),
        captured=captured,
        serial=int(meta[COMPLETED]) if captured.any() and not meta[CAPTURING] else 0,
        t_start=float(meta[T_START]), t_end=float(meta[T_END]),
        teammates=x[lay["teammates"]].reshape(config.num_steps, num_teammates,
                                              POSE_SIZE).copy())
