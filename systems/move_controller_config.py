"""The motion primitives' settings: speed profiles and :class:`MoveControllerConfig`.

:class:`systems.move_controller.MoveController` reads a :class:`MoveControllerConfig` (gains,
tolerances, speeds, the SCAN sweep); ``speed_profile(name)`` gives the wheel speeds of a named
profile. A Scenario's ``move_controller`` field (:mod:`diagrams.scenario`) holds one.
"""

import dataclasses
import math
from typing import Optional

SCAN_CAPTURES = 20  # the centres of the 1 deg bins of +-10 deg: -9.5..+9.5 deg


@dataclasses.dataclass(frozen=True)
class SpeedProfile:
    """Wheel speeds of the motion primitives (in rad/s)."""

    forward: float
    rotate: float


# Named speed profiles. ``thesis`` = Table 4 (all 0.3 rad/s); ``default`` is faster (0.33 m/s
# straight), chosen from the error-vs-speed table of scripts/error_convergence.py.
SPEED_PROFILES = {
    "thesis": SpeedProfile(forward=0.3, rotate=0.3),
    "default": SpeedProfile(forward=3.0, rotate=1.5),
    "fast": SpeedProfile(forward=6.0, rotate=3.0),
}


def speed_profile(name: str) -> SpeedProfile:
    """The named speed profile; raises ValueError listing the valid names."""
    try:
        return SPEED_PROFILES[name]
    except KeyError:
        raise ValueError(f"unknown speed_profile {name!r}; expected one of "
                         f"{', '.join(SPEED_PROFILES)}") from None


@dataclasses.dataclass
class MoveControllerConfig:
    """Gains, tolerances and speeds of the motion primitives."""

    # Name of the speed profile (see SPEED_PROFILES): thesis, default, fast.
    speed_profile: str = "default"
    # Overrides of the profile's straight and rotation wheel speeds (in rad/s); None = profile.
    forward_speed: Optional[float] = None
    rotate_speed: Optional[float] = None
    # Update period of the controller (in seconds).
    period: float = 0.02
    # Linear motion ends when the remaining distance is below this (in m).
    position_tolerance: float = 0.003
    # Rotation ends when the yaw error is below this (in rad).
    heading_tolerance: float = 0.005
    # Time at rest after reaching a target before DONE (in seconds).
    settle_time: float = 0.1
    # Deceleration: wheel speed (rad/s) per metre of remaining distance / per rad of yaw error.
    slow_down_linear: float = 30.0
    slow_down_rotate: float = 16.0
    # Minimum wheel speeds while moving (in rad/s).
    min_forward_speed: float = 0.5
    min_rotate_speed: float = 0.4
    # Deviation correction: look-ahead distance of the cross-track term (in m), its maximum
    # heading correction (in rad) and the steering gain (wheel rad/s per rad of heading error).
    lookahead: float = 0.4
    max_correction: float = 0.35
    steering_gain: float = 8.0
    # CENTRE: within this distance (in m) of the cell's centre the robot only turns to the grid
    # heading; it aims at the centre to within centre_aim_tolerance (rad) before driving.
    centre_tolerance: float = 0.03
    centre_aim_tolerance: float = 0.05
    # Stuck detection: time without progress (in s) and the progress that counts (m, rad).
    stuck_timeout: float = 3.0
    progress_distance: float = 0.01
    progress_angle: float = 0.035
    # Stall protection of linear motion (see the module docstring): off when False; the fraction
    # of the commanded wheel-rim speed below which the chassis counts as stalled (1), the time
    # constant of the chassis speed filter (s), how long a stall lasts before the wheels are
    # stopped (s) and how long they stay stopped (s); while stopped, a chassis pitched up in the
    # travel direction by more than stall_level_pitch (rad) backs down at stall_backoff_speed
    # (wheel rad/s). A chassis pitched up in the travel direction by more than stall_pitch (rad)
    # stalls at once, whatever its speed: 15 deg is steeper than any small rubble pile or ramp
    # of the worlds makes it (<= 12.5 deg measured, ramps 14 deg down), so it is climbing
    # something it cannot, e.g. another robot's tyre.
    stall_protection: bool = True
    stall_speed_fraction: float = 0.1
    stall_filter_time: float = 0.06
    stall_time: float = 0.5
    stall_wait: float = 0.5
    stall_level_pitch: float = 0.05
    stall_pitch: float = 0.26
    stall_backoff_speed: float = 1.0
    # SCAN: half-width of the field of view and width of one bin (in degrees; one capture at the
    # centre of each bin), step tolerance (rad), capture time (s).
    scan_half_angle_deg: int = 10
    scan_step_deg: int = 1
    scan_tolerance: float = 0.003
    capture_time: float = 0.04
    # SCAN steps: time at rest before a capture (s) and the least wheel speed of a 1-degree step
    # (rad/s). Measured on World 3 (scripts/run_mission.py): 0.03 s and 0.3 rad/s sweep in 7.4 s
    # with the same categorized cells as 0.1 s and 0.15 rad/s in 13.4 s (the thesis: ~10 s); the
    # scan is two thirds of a mission's time.
    scan_settle_time: float = 0.03
    scan_min_rotate_speed: float = 0.3
    # SCAN as a continuous sweep (True, the default) or stop-and-go steps (False, as above).
    # Sweeping, the robot turns to -10 deg, then turns on at ``scan_sweep_rate`` (rad/s of yaw)
    # and captures on the fly as its INS yaw passes each bin centre; each capture is tagged with
    # the INS pose of its own instant, so nothing is lost by not stopping. 10 deg/s is one
    # capture per 0.1 s: the rate of a 10 Hz line scanner (Hokuyo URG-04LX, SICK LMS-1xx at its
    # slowest), the rate a real robot could capture at. ``scan_sweep_gain`` (wheel rad/s per
    # rad) makes the yaw track the sweep's ramp.
    scan_sweep: bool = True
    scan_sweep_rate: float = math.radians(10.0)
    scan_sweep_gain: float = 40.0

    def speeds(self) -> SpeedProfile:
        """The profile with the overrides applied."""
        profile = speed_profile(self.speed_profile)
        return SpeedProfile(
            forward=profile.forward if self.forward_speed is None else self.forward_speed,
            rotate=profile.rotate if self.rotate_speed is None else self.rotate_speed)

    def validate(self) -> None:
        speeds = self.speeds()
        if not speeds.forward > 0 or not speeds.rotate > 0:
            raise ValueError(f"MoveControllerConfig: wheel speeds must be > 0 rad/s, got "
                             f"forward={speeds.forward!r}, rotate={speeds.rotate!r}")
        for name in ("period", "position_tolerance", "heading_tolerance", "stuck_timeout",
                     "lookahead", "scan_tolerance", "capture_time", "stall_filter_time",
                     "stall_time", "stall_wait", "stall_level_pitch", "stall_pitch",
                     "scan_min_rotate_speed", "scan_sweep_rate", "scan_sweep_gain",
                     "progress_distance", "progress_angle", "centre_tolerance",
                     "centre_aim_tolerance"):
            if not getattr(self, name) > 0:
                raise ValueError(f"MoveControllerConfig.{name} must be > 0, got "
                                 f"{getattr(self, name)!r}")
        if not self.stall_backoff_speed >= 0:
            raise ValueError("MoveControllerConfig.stall_backoff_speed must be >= 0 (in rad/s), "
                             f"got {self.stall_backoff_speed!r}")
        if not 0 < self.stall_speed_fraction < 1:
            raise ValueError("MoveControllerConfig.stall_speed_fraction must be in (0, 1), got "
                             f"{self.stall_speed_fraction!r}")
        if not self.scan_settle_time >= 0:
            raise ValueError(f"MoveControllerConfig.scan_settle_time must be >= 0 (in seconds), "
                             f"got {self.scan_settle_time!r}")
        if self.capture_time < self.period:
            raise ValueError("MoveControllerConfig.capture_time must be >= period so that every "
                             "capture is visible for at least one controller update")

    @property
    def scan_captures(self) -> int:
        return 2 * self.scan_half_angle_deg // self.scan_step_deg
