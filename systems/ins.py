"""Ins: the USARSim inertial navigation sensor (thesis section 3.1.3, item 2).

USARSim's INS integrates the ground-truth motion of each time step and adds noise to the distance
travelled and to the angular motion. This system does the same at a fixed period: each update takes
the ground-truth increments since the last update (translation, and roll/pitch/yaw changes),
re-expresses the translation through the *estimated* heading (so a heading error turns into a
position error, as in a real strapdown INS), and adds zero-mean Gaussian noise whose variance is
proportional to the motion:

* translation: each axis gets noise of standard deviation ``sigma_position * sqrt(d)`` for a step
  of length ``d`` metres, so after travelling ``L`` metres the position error has standard
  deviation ``sigma_position * sqrt(L)`` per axis, whatever the update period;
* rotation: each angle gets noise of standard deviation ``sigma_angle * sqrt(|a|)`` for a change of
  ``a`` radians;
* drift: an optional per-run heading bias, ``drift_rad_per_m`` radians of yaw per metre
  travelled, drawn once per run from N(0, ``drift_sigma``).

Randomness is counter-based (:mod:`systems.noise`): update ``k`` of the INS draws sample ``k`` of
the stream (seed, robot); the counter lives in the Context, so the same seed gives bit-identical
output and nothing depends on Python-side state.
"""


import dataclasses
import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from models.p3at import POSE_SIZE
from systems.noise import standard_normals

_EST = slice(0, 6)
_LAST = slice(6, 12)
_COUNTER = 12
_DRIFT = 13
_STATE_SIZE = 14
_DRIFT_STREAM = 0x1D21F7
_NOISE_STREAM = 0x1125


@dataclasses.dataclass
class InsConfig:
    """Noise and rate of the INS model."""

    # Position random walk: per-axis error standard deviation after 1 m of travel
    # (in m / sqrt(m)).
    sigma_position: float = 0.001
    # Angle random walk: per-angle error standard deviation after 1 rad of rotation
    # (in rad / sqrt(rad)).
    sigma_angle: float = 0.0005
    # Standard deviation of the per-run heading drift bias (in rad per metre travelled);
    # 0 disables the drift.
    drift_sigma: float = 0.0
    # Update period (in seconds).
    period: float = 0.02

    def validate(self) -> None:
        for name in ("sigma_position", "sigma_angle", "drift_sigma"):
            value = getattr(self, name)
            if not value >= 0:
                raise ValueError(f"InsConfig.{name} must be >= 0, got {value!r}")
        if not self.period > 0:
            raise ValueError(f"InsConfig.period must be > 0 (in seconds), got {self.period!r}")


def wrap_angle(a):
    """Wraps an angle (or array of angles) to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def wrap_angle_scalar(a: float) -> float:
    """Scalar :func:`wrap_angle`."""
    return (a + math.pi) % (2 * math.pi) - math.pi


class Ins(LeafSystem):
    """The INS pose estimate of one robot, integrated from ground-truth increments plus noise.

    .. pydrake_system::

        name: Ins
        input_ports:
        - ground_truth_pose
        - drift (optional)
        output_ports:
        - ins_pose

    ``ground_truth_pose`` = [x, y, z (m), roll, pitch, yaw (rad)] from :class:`GroundTruth`.
    ``ins_pose`` = the estimate in the same layout and world frame. At initialization the
    estimate equals the ground truth (the INS is started at the robot's known start pose); it is
    then updated every ``config.period`` seconds. ``drift`` (optional, from
    :class:`~systems.fault_schedule.FaultSchedule`): [rad per m], when connected an extra
    heading drift added to the per-run bias (a faulted gyro). Discrete state: the estimate,
    the ground truth at the last update, the update counter and the per-run drift bias.

    Args:
        config: noise and period.
        seed: the scenario's random seed.
        stream: distinguishes the INS of several robots sharing one seed (e.g. robot number).
    """

    def __init__(self, config: InsConfig = None, *, seed: int = 0, stream: int = 0):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else InsConfig()
        config.validate()
        self._seed = int(seed)
        self._stream = int(stream)
        drift = 0.0
        if config.drift_sigma > 0:
            drift = float(np.random.default_rng([self._seed, self._stream, _DRIFT_STREAM])
                          .normal(0.0, config.drift_sigma))
        initial = np.zeros(_STATE_SIZE)
        initial[_DRIFT] = drift
        self._state_index = self.DeclareDiscreteState(initial)
        self._truth_input = self.DeclareVectorInputPort("ground_truth_pose", POSE_SIZE)
        self._drift_input = self.DeclareVectorInputPort("drift", 1)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "ins_pose", BasicVector(POSE_SIZE), self._calc_pose,
            prerequisites_of_calc={self.discrete_state_ticket(self._state_index)})

    @property
    def config(self) -> InsConfig:
        return dataclasses.replace(self._config)

    def reset_estimate(self, context, pose) -> None:
        """Restarts the estimate at ``pose`` ([x, y, z, roll, pitch, yaw], in m and rad) in this
        system's mutable ``context``, as at initialization: for a robot moved by hand between
        two steps (a Gamebots spawn), whose move is no motion for the INS to integrate."""
        x = context.get_discrete_state(self._state_index).get_value().copy()
        x[_EST] = pose
        x[_LAST] = pose
        context.get_mutable_discrete_state(self._state_index).SetFromVector(x)

    def _initialize(self, context, discrete_state):
        x = context.get_discrete_state(self._state_index).get_value().copy()
        truth = self._truth_input.Eval(context)
        x[_EST] = truth
        x[_LAST] = truth
        x[_COUNTER] = 0.0
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)

    def _update(self, context, discrete_state):
        cfg = self._config
        x = context.get_discrete_state(self._state_index).get_value().copy()
        truth = self._truth_input.Eval(context)
        tx, ty, tz, troll, tpitch, tyaw = truth
        lx, ly, lz, lroll, lpitch, lyaw = x[_LAST]
        ex, ey, ez, eroll, epitch, eyaw = x[_EST]
        dx, dy, dz = tx - lx, ty - ly, tz - lz
        distance = math.sqrt(dx * dx + dy * dy + dz * dz)
        noise = standard_normals(self._seed, self._stream, _NOISE_STREAM, int(x[_COUNTER]), 6)
        # Re-express the true translation through the estimated heading.
        c, s = math.cos(eyaw - lyaw), math.sin(eyaw - lyaw)
        sp = cfg.sigma_position * math.sqrt(distance)
        x[0] = ex + c * dx - s * dy + sp * noise[0]
        x[1] = ey + s * dx + c * dy + sp * noise[1]
        x[2] = ez + dz + sp * noise[2]
        for i, (e, t, last) in enumerate(((eroll, troll, lroll), (epitch, tpitch, lpitch),
                                          (eyaw, tyaw, lyaw))):
            d = wrap_angle_scalar(t - last)
            e += d + cfg.sigma_angle * math.sqrt(abs(d)) * noise[3 + i]
            if i == 2:
                e += x[_DRIFT] * distance
                if self._drift_input.HasValue(context):
                    e += float(self._drift_input.Eval(context)[0]) * distance
            x[3 + i] = wrap_angle_scalar(e)
        x[_LAST] = truth
        x[_COUNTER] += 1.0
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)

    def _calc_pose(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state_index).get_value()[_EST])
