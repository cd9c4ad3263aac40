"""MoveController: the thesis's linear and rotational motion procedures (section 3.1.5), plus SCAN.

All targets are computed from the INS pose and the world's cell grid, never from the previous
target, so errors do not accumulate: a FORWARD from wherever the INS says the robot is goes to the
centre of the next cell along the nearest grid heading.

Linear motion (FORWARD / BACKWARD), thesis steps 1-3:
  1. drive both wheels at the profile's forward speed (slowing down over the last centimetres);
  2. deviation correction: the thesis rotates left when the robot deviates right and vice versa;
     here that correction is applied continuously: the wheel-speed difference steers the heading
     toward the line through the target cell centre (cross-track error through a look-ahead
     distance) and the cell heading;
  3. stop all wheels when the target cell centre is reached (along the cell heading), let the
     robot settle, report DONE.

Rotational motion (ROTATE_FRONT/LEFT/BACK/RIGHT): drive the two sides with opposite speeds
until the INS yaw is within tolerance of the absolute target, settle, report DONE.

Sign conventions (Drake, right-handed, z up): FRONT = 0, LEFT = +pi/2, BACK = pi,
RIGHT = -pi/2. The thesis lists RIGHT = +pi/2, LEFT = -pi/2 because USARSim is left-handed (yaw
grows clockwise seen from above). Table 4's "Rotate Right" row reads DRIVE {Left -0.3}
{Right 0.3}; a spin with the left side backward and the right side forward is counter-clockwise
seen from above, which in Drake's frame is a turn toward LEFT (+yaw). We keep the physics and the
table's speed magnitude: a rotation toward -yaw (RIGHT) drives {Left +w, Right -w}, toward +yaw
(LEFT) {Left -w, Right +w}, with w = 0.3 rad/s in the ``thesis`` profile.

SCAN (the depth-image sweep of thesis section 3.1.4): the thesis's "+-10 degrees ... scanning at
each degree ... 20x100" image has one column per 1 deg bin of the 20 deg field of view (k = 0..19,
bin centres at -9.5, -8.5, ..., +9.5 deg from the current cell heading). By default
(``scan_sweep``) the robot turns to -10 deg, then sweeps at a constant 10 deg/s (the capture rate
of a 10 Hz line scanner: one capture per degree), and ``scan_capture`` holds [k] for one update
when its INS yaw passes bin k's centre (else [-1]); each capture carries the INS pose of its own
instant (:mod:`systems.scan_assembler`), so the robot need not stop. Then it returns to the cell
heading and reports DONE: 3.2 s in all. With ``scan_sweep = False`` it stops at each bin centre
instead and holds [k] for ``capture_time`` seconds once settled (8 s; the thesis measured about
10 s for its stop-and-go sweep). The status's ``elapsed_s`` is the scan's simulated duration.

CENTRE (not one of the thesis's primitives: the executive re-centres a robot that rubble, a
door post or a teammate pushed off its cell's centre before it drives on): turn in place to
face the centre of the cell the INS is in (or to face away from it, whichever turns less), drive
straight to it (the linear motion above, forward or backward), then turn to the grid heading
nearest the yaw the robot started with. Within ``centre_tolerance`` of the centre it only turns.

Stuck: when the remaining distance (or angle) has not decreased by ``progress_distance``
(``progress_angle``) within ``stuck_timeout`` seconds, the wheels stop and the status is STUCK.
A turn creeping on rubble or a ramp (a P3AT skid-steering on broken ground turned 1 rad in 150 s
on World 4; a sweep jammed against a wall crept 20 deg in 70 s) is stuck too: a quarter turn
takes 3.25 s and a sweep turns 10 deg/s, so less than 2 deg in 3 s is no way to turn. A SCAN
that ends STUCK leaves the steps it captured (the assembler finishes a partial scan on the
``scan_capture`` = [``SCAN_END``] the controller holds for one update when any SCAN ends). A
sweep whose turn to its start (-10 deg) jams is not given up: it starts from where the robot got
to, capturing bin 0 there at once and leaving out the bins behind (a P3AT nose-up on rubble
turned 4 deg, then stalled; the sweep back across the heading worked, and 15 captures read
the neighbour cells that the task would otherwise have given up as unseen).

Stall protection (linear motion): the P3AT's firmware cuts motor power for a while ("stallwait")
when the drive pushes hard and the wheels fail to turn. Here the wheels can turn while the robot
gets nowhere: a front wheel pressed against another robot's wheel or a chair leg rolls up it, and
with the rear wheels still pushing the chassis rears up and goes over backwards (within ~2 s, before
the stuck timeout). So the stall is judged at the chassis: when the robot's speed toward the target
(from the INS, low-pass filtered over ``stall_filter_time``) stays below ``stall_speed_fraction``
of the commanded wheel-rim speed for ``stall_time`` seconds, or at once when the chassis pitches
up in the travel direction by more than ``stall_pitch``, the wheels are stopped for
``stall_wait`` seconds, then the motion resumes; while stopped, a chassis that has started to
climb (pitched up in the travel direction by more than ``stall_level_pitch``) backs down at
``stall_backoff_speed`` until it is level again. A robot that keeps stalling makes no progress and
ends STUCK as above. Rotations and SCAN are not affected.

The gains, tolerances and speeds are a :class:`systems.move_controller_config.MoveControllerConfig`.
"""


import dataclasses
import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from models.p3at import POSE_SIZE, WHEEL_RADIUS
from systems.ins import wrap_angle_scalar, wrap_angle
from systems.move_controller_config import MoveControllerConfig
from systems.primitives import (
    COMMAND_SIZE,
    ROTATION_YAW,
    SCAN_END,
    STATUS_SIZE,
    Primitive,
    Status,
)
from systems.wheel_drive import DRIVE_SIZE
from worlds.grid import Grid

# Discrete state layout.
# Stall protection: _PREV_REM = remaining distance at the previous update (NaN: none yet),
# _V_FILT = filtered chassis speed toward the target (m/s), _STALL_T0 = time the stall began
# (NaN: not stalled), _CUT_UNTIL = the wheels stay stopped until this time (s), _STALLS = stalls
# in the current primitive, _CUT = 1 while stopped by the stall protection. CENTRE:
# _STEP = one of _AIM, _DRIVE, _TURN_BACK, _AIM_YAW = the yaw it drives along (rad).
_MODE, _STATUS, _SEQ, _T_START, _TX, _TY, _TYAW, _DIR, _PHASE, _PHASE_T0, _SCAN_K, _BEST, \
    _T_BEST, _LEFT, _RIGHT, _CAPTURE, _ELAPSED, _PREV_REM, _V_FILT, _STALL_T0, _CUT_UNTIL, \
    _STALLS, _CUT, _STEP, _AIM_YAW = range(25)
_STATE_SIZE = 25
# Modes, phases and the steps of CENTRE.
_IDLE, _LINEAR, _ROTATE, _SCAN, _CENTRE = range(5)
_MOVING, _SETTLING, _CAPTURING, _SWEEPING = range(4)
_AIM, _DRIVE, _TURN_BACK = range(3)


def snap_heading(yaw: float) -> float:
    """The grid heading (a multiple of pi/2, in (-pi, pi]) nearest to ``yaw``."""
    h = round(yaw / (math.pi / 2)) * (math.pi / 2)
    return float(-wrap_angle(-h))


class MoveController(LeafSystem):
    """Executes primitive commands (FORWARD, BACKWARD, ROTATE_*, SCAN, CENTRE) on INS feedback.

    .. pydrake_system::

        name: MoveController
        input_ports:
        - command
        - ins_pose
        output_ports:
        - drive
        - status
        - scan_capture
        - target
        - stall
        - scanning

    ``command`` = [code, seq] (see :mod:`systems.primitives`); a new ``seq`` starts a new
    primitive, preempting the current one. ``ins_pose`` = [x, y, z (m), roll, pitch, yaw (rad)].
    ``drive`` = [left, right] wheel speeds (in rad/s) for :class:`WheelDrive`. ``status`` =
    [state, seq, elapsed_s] (see :class:`Status`). ``scan_capture`` = [k] while settled at scan
    step k (sweeping: for the update its yaw passes bin k's centre), [``SCAN_END``] for the update a
    SCAN ends, else [-1]. ``target`` = [x (m), y (m), yaw (rad)] of the current primitive's target
    (cell centre and heading). ``stall`` = [stopped by the stall protection now (0 or 1), stalls
    in the current primitive]. ``scanning`` = [1 while a SCAN sweep runs, else 0] (the victim
    sensor of a robot runs only then, see :func:`diagrams.senses.AddRobotSenses`). All
    outputs come from the discrete state, updated every ``period``
    seconds: no direct feedthrough.

    Args:
        config: speeds, gains and tolerances.
        cell_size: the world's cell edge (in m).
    """

    def __init__(self, config: MoveControllerConfig = None, *, cell_size: float):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else MoveControllerConfig()
        config.validate()
        if not cell_size > 0:
            raise ValueError(f"cell_size must be > 0 (in m), got {cell_size!r}")
        self._cell_size = float(cell_size)
        self._grid = Grid(cell_size, num_rows=1)  # snap() needs the cell size only
        self._speeds = config.speeds()
        self._command_input = self.DeclareVectorInputPort("command", COMMAND_SIZE)
        self._pose_input = self.DeclareVectorInputPort("ins_pose", POSE_SIZE)
        initial = np.zeros(_STATE_SIZE)
        initial[_CAPTURE] = -1.0
        initial[_PREV_REM] = initial[_STALL_T0] = math.nan
        self._state_index = self.DeclareDiscreteState(initial)
        self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0, self._update)
        xd = {self.discrete_state_ticket(self._state_index)}
        self.DeclareVectorOutputPort("drive", BasicVector(DRIVE_SIZE), self._calc_drive,
                                     prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("status", BasicVector(STATUS_SIZE), self._calc_status,
                                     prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("scan_capture", BasicVector(1), self._calc_capture,
                                     prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("target", BasicVector(3), self._calc_target,
                                     prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort(
            "scanning", BasicVector(1),
            lambda context, out: out.SetFromVector([float(self._state(context)[_MODE] == _SCAN)]),
            prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("stall", BasicVector(2), self._calc_stall,
                                     prerequisites_of_calc=xd)

    @property
    def config(self) -> MoveControllerConfig:
        return dataclasses.replace(self._config)

    # ---- primitive start -----------------------------------------------------------------------
    def _start(self, x, code: Primitive, seq: float, t: float, pose) -> None:
        cs = self._cell_size
        cx, cy = self._grid.snap(pose[0], pose[1])
        h = snap_heading(pose[5])
        x[_SEQ], x[_T_START], x[_ELAPSED] = seq, t, 0.0
        x[_STATUS] = Status.BUSY
        x[_PHASE], x[_PHASE_T0], x[_SCAN_K], x[_CAPTURE] = _MOVING, t, 0.0, -1.0
        x[_BEST], x[_T_BEST] = math.inf, t
        x[_PREV_REM], x[_V_FILT], x[_STALL_T0], x[_CUT_UNTIL], x[_STALLS] = \
            math.nan, 0.0, math.nan, -math.inf, 0.0
        x[_TX], x[_TY], x[_TYAW], x[_DIR] = cx, cy, h, 1.0
        if code in (Primitive.FORWARD, Primitive.BACKWARD):
            s = 1.0 if code == Primitive.FORWARD else -1.0
            x[_MODE], x[_DIR] = _LINEAR, s
            x[_TX], x[_TY] = cx + s * cs * math.cos(h), cy + s * cs * math.sin(h)
        elif code in ROTATION_YAW:
            x[_MODE], x[_TYAW] = _ROTATE, ROTATION_YAW[code]
        elif code == Primitive.SCAN:
            x[_MODE] = _SCAN
        elif code == Primitive.CENTRE:
            x[_MODE], x[_STEP] = _CENTRE, _TURN_BACK
            dx, dy = cx - pose[0], cy - pose[1]
            if math.hypot(dx, dy) > self._config.centre_tolerance:
                bearing = math.atan2(dy, dx)
                s = 1.0 if abs(wrap_angle_scalar(bearing - pose[5])) <= math.pi / 2 else -1.0
                x[_STEP], x[_DIR] = _AIM, s
                x[_AIM_YAW] = bearing if s > 0 else wrap_angle_scalar(bearing + math.pi)
        else:  # NONE: stop
            x[_MODE], x[_STATUS] = _IDLE, Status.DONE

    def _scan_target(self, x) -> float:
        cfg = self._config
        k = int(x[_SCAN_K])
        if k >= cfg.scan_captures:
            return x[_TYAW]
        return x[_TYAW] + math.radians(-cfg.scan_half_angle_deg + (k + 0.5) * cfg.scan_step_deg)

    # ---- update --------------------------------------------------------------------------------
    def _update(self, context, discrete_state):
        cfg = self._config
        t = context.get_time()
        x = context.get_discrete_state(self._state_index).get_value().copy()
        code, seq = self._command_input.Eval(context)
        pose = self._pose_input.Eval(context)
        if seq != x[_SEQ] and seq >= 1:
            try:
                primitive = Primitive(int(code))
            except ValueError:
                raise ValueError(f"MoveController: unknown primitive code {code!r} in command "
                                 f"seq {seq!r}; expected one of "
                                 f"{', '.join(f'{p.name}={p.value}' for p in Primitive)}"
                                 ) from None
            self._start(x, primitive, seq, t, pose)
        left = right = 0.0
        mode = int(x[_MODE])
        x[_CAPTURE], x[_CUT] = -1.0, 0.0
        if mode == _LINEAR:
            left, right = self._linear(x, t, pose)
        elif mode == _ROTATE:
            left, right = self._rotate(x, t, pose, x[_TYAW], cfg.heading_tolerance,
                                       self._finish)
        elif mode == _SCAN:
            left, right = self._scan(x, t, pose)
        elif mode == _CENTRE:
            left, right = self._centre(x, t, pose)
        if x[_STATUS] == Status.BUSY:
            x[_ELAPSED] = t - x[_T_START]
        x[_LEFT], x[_RIGHT] = left, right
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)

    def _finish(self, x, t, status=Status.DONE):
        if x[_MODE] == _SCAN:
            x[_CAPTURE] = SCAN_END  # for this update: the assembler finishes the scan
        x[_MODE], x[_STATUS], x[_ELAPSED] = _IDLE, status, t - x[_T_START]

    def _jammed(self, x, t, to_go: float, eps: float) -> bool:
        """No progress by ``eps`` on ``to_go`` for longer than the stuck timeout."""
        return to_go >= x[_BEST] - eps and t - x[_T_BEST] > self._config.stuck_timeout

    def _progress(self, x, t, to_go: float, eps: float) -> bool:
        """Records progress; returns False (and marks STUCK) after the stuck timeout."""
        if to_go < x[_BEST] - eps:
            x[_BEST], x[_T_BEST] = to_go, t
        elif self._jammed(x, t, to_go, eps):
            self._finish(x, t, Status.STUCK)
            return False
        return True

    def _settle(self, x, t, on_settled, settle_time=None) -> tuple[float, float]:
        if x[_PHASE] != _SETTLING:
            x[_PHASE], x[_PHASE_T0] = _SETTLING, t
        wait = self._config.settle_time if settle_time is None else settle_time
        if t - x[_PHASE_T0] >= wait - 1e-9:
            on_settled(x, t)
        return 0.0, 0.0

    def _linear(self, x, t, pose, heading=None, on_done=None) -> tuple[float, float]:
        """Drives along (``_DIR`` = 1) or against (-1) ``heading`` (default: ``_TYAW``) to the
        target point, then settles and calls ``on_done`` (default: the primitive is DONE)."""
        cfg = self._config
        s, h = x[_DIR], x[_TYAW] if heading is None else heading
        on_done = on_done or self._finish
        if x[_PHASE] == _SETTLING:
            return self._settle(x, t, on_done)
        ux, uy = math.cos(h), math.sin(h)
        dx, dy = pose[0] - x[_TX], pose[1] - x[_TY]
        remaining = -s * (dx * ux + dy * uy)
        lateral = -dx * uy + dy * ux  # offset to the left of the target line (m)
        if remaining <= cfg.position_tolerance:
            return self._settle(x, t, on_done)
        if not self._progress(x, t, remaining, cfg.progress_distance):
            return 0.0, 0.0
        if cfg.stall_protection and self._stalled(x, t, remaining, -s * pose[4]):
            # Stopped; if the chassis has started to climb (nose up in the travel direction:
            # Drake's pitch is negative nose-up), back down first.
            if -s * pose[4] > cfg.stall_level_pitch:
                return -s * cfg.stall_backoff_speed, -s * cfg.stall_backoff_speed
            return 0.0, 0.0
        v = min(self._speeds.forward, max(cfg.min_forward_speed, cfg.slow_down_linear * remaining))
        yaw_error = wrap_angle_scalar(pose[5] - h)
        desired = -s * math.atan2(lateral, cfg.lookahead)
        desired = min(cfg.max_correction, max(-cfg.max_correction, desired))
        dw = cfg.steering_gain * (desired - yaw_error)
        dw = min(0.5 * v, max(-0.5 * v, dw))
        return s * v - dw, s * v + dw

    def _stalled(self, x, t, remaining: float, climb: float) -> bool:
        """Stall protection of linear motion: True while the wheels are to stay stopped.
        ``climb`` is the chassis pitch up in the travel direction (in rad)."""
        cfg = self._config
        previous, x[_PREV_REM] = x[_PREV_REM], remaining
        if t < x[_CUT_UNTIL] - 1e-9:
            x[_CUT] = 1.0
            return True
        if math.isnan(previous):  # first update of the primitive
            return False
        speed = (previous - remaining) / cfg.period  # toward the target (m/s)
        alpha = cfg.period / (cfg.stall_filter_time + cfg.period)
        x[_V_FILT] += alpha * (speed - x[_V_FILT])
        # The wheel-rim speed commanded over the last period (zero right after a cut).
        commanded = WHEEL_RADIUS * 0.5 * (abs(x[_LEFT]) + abs(x[_RIGHT]))
        stalled = False
        if commanded > 0 and x[_V_FILT] < cfg.stall_speed_fraction * commanded:
            if math.isnan(x[_STALL_T0]):
                x[_STALL_T0] = t
            stalled = t - x[_STALL_T0] >= cfg.stall_time - 1e-9
        else:
            x[_STALL_T0] = math.nan
        if stalled or climb > cfg.stall_pitch:
            x[_CUT_UNTIL], x[_STALL_T0], x[_V_FILT] = t + cfg.stall_wait, math.nan, 0.0
            x[_STALLS] += 1
            x[_CUT] = 1.0
            return True
        return False

    def _rotate(self, x, t, pose, target_yaw, tolerance, on_settled, *, min_speed=None,
                settle_time=None) -> tuple[float, float]:
        cfg = self._config
        if x[_PHASE] == _SETTLING:
            return self._settle(x, t, on_settled, settle_time)
        error = wrap_angle_scalar(target_yaw - pose[5])
        if abs(error) <= tolerance:
            return self._settle(x, t, on_settled, settle_time)
        if not self._progress(x, t, abs(error), cfg.progress_angle):
            return 0.0, 0.0
        w_min = cfg.min_rotate_speed if min_speed is None else min_speed
        w = min(self._speeds.rotate, max(w_min, cfg.slow_down_rotate * abs(error)))
        w = math.copysign(w, error)  # +yaw (counter-clockwise): left back, right forward
        return -w, w

    def _centre(self, x, t, pose) -> tuple[float, float]:
        """CENTRE: aim at the cell's centre, drive to it, turn to the grid heading."""
        cfg = self._config

        def next_step(step):
            def begin(x, t):
                x[_STEP], x[_PHASE], x[_BEST], x[_T_BEST] = step, _MOVING, math.inf, t
                x[_PREV_REM], x[_V_FILT], x[_STALL_T0] = math.nan, 0.0, math.nan
            return begin

        if x[_STEP] == _AIM:
            return self._rotate(x, t, pose, x[_AIM_YAW], cfg.centre_aim_tolerance,
                                next_step(_DRIVE), settle_time=0.0)
        if x[_STEP] == _DRIVE:
            return self._linear(x, t, pose, heading=x[_AIM_YAW], on_done=next_step(_TURN_BACK))
        return self._rotate(x, t, pose, x[_TYAW], cfg.heading_tolerance, self._finish)

    def _scan(self, x, t, pose) -> tuple[float, float]:
        if self._config.scan_sweep:
            return self._sweep(x, t, pose)
        cfg = self._config
        k = int(x[_SCAN_K])
        if x[_PHASE] == _CAPTURING:
            if t - x[_PHASE_T0] >= cfg.capture_time - 1e-9:
                x[_SCAN_K] = k + 1
                x[_PHASE], x[_PHASE_T0], x[_BEST], x[_T_BEST] = _MOVING, t, math.inf, t
            else:
                x[_CAPTURE] = k
                return 0.0, 0.0
            k += 1
        if k >= cfg.scan_captures:
            return self._rotate(x, t, pose, x[_TYAW], cfg.heading_tolerance, self._finish)

        def captured(x, t):
            x[_PHASE], x[_PHASE_T0], x[_CAPTURE] = _CAPTURING, t, k

        return self._rotate(x, t, pose, self._scan_target(x), cfg.scan_tolerance, captured,
                            min_speed=cfg.scan_min_rotate_speed,
                            settle_time=cfg.scan_settle_time)

    def _sweep(self, x, t, pose) -> tuple[float, float]:
        """SCAN as one continuous sweep: turn to the first bin's edge (-half angle), then turn
        on along a yaw ramp of ``scan_sweep_rate``, outputting ``scan_capture`` = [k] at the
        update where the INS yaw has passed bin k's centre; then back to the cell heading."""
        cfg = self._config
        k = int(x[_SCAN_K])
        if k >= cfg.scan_captures:
            return self._rotate(x, t, pose, x[_TYAW], cfg.heading_tolerance, self._finish)
        half = math.radians(cfg.scan_half_angle_deg)
        offset = wrap_angle_scalar(pose[5] - x[_TYAW])
        if x[_PHASE] != _SWEEPING:
            # Turn to the sweep's start (no settling: the sweep starts from there at once).
            def start(x, t):
                x[_PHASE], x[_PHASE_T0], x[_BEST], x[_T_BEST] = _SWEEPING, t, math.inf, t

            to_go = offset + half
            if offset <= -half + math.radians(0.25):
                start(x, t)
            elif self._jammed(x, t, to_go, cfg.progress_angle):
                # The turn to the sweep's start has jammed (a P3AT nose-up on rubble turned 4
                # deg of the 10, then stalled): rather than end STUCK with no capture, the sweep
                # starts from here. Bin 0 is captured at once, at this yaw (each capture carries
                # its pose, so the categorizer places its rays right), the bins behind are left
                # out, and the sweep turns on through the rest.
                start(x, t)
                x[_PHASE_T0] = t - to_go / cfg.scan_sweep_rate  # the yaw ramp starts here
                step = math.radians(cfg.scan_step_deg)
                ahead = math.floor(to_go / step - 0.5) + 1  # the first bin centre ahead
                x[_CAPTURE], x[_SCAN_K] = 0, min(cfg.scan_captures, max(1, ahead))
                return 0.0, 0.0
            else:
                return self._rotate(x, t, pose, x[_TYAW] - half, math.radians(0.25), start,
                                    settle_time=0.0)
        centre = self._scan_target(x) - x[_TYAW]  # bin k's centre, from the cell heading
        # The capture is read at the assembler's next poll, about one update later: trigger
        # that much early so the captures straddle the bin centres instead of trailing them.
        if offset >= centre - cfg.scan_sweep_rate * cfg.period:
            x[_CAPTURE], x[_SCAN_K] = k, k + 1
            if k + 1 >= cfg.scan_captures:
                x[_PHASE], x[_BEST], x[_T_BEST] = _MOVING, math.inf, t
                return 0.0, 0.0
        if not self._progress(x, t, half - offset, cfg.progress_angle):
            return 0.0, 0.0
        reference = min(half, -half + cfg.scan_sweep_rate * (t - x[_PHASE_T0]))
        w = cfg.scan_sweep_gain * wrap_angle_scalar(reference - offset)
        w = min(self._speeds.rotate, max(-self._speeds.rotate, w))
        return -w, w

    # ---- outputs -------------------------------------------------------------------------------
    def _state(self, context):
        return context.get_discrete_state(self._state_index).get_value()

    def _calc_drive(self, context, output):
        x = self._state(context)
        output.SetFromVector([x[_LEFT], x[_RIGHT]])

    def _calc_status(self, context, output):
        x = self._state(context)
        output.SetFromVector([x[_STATUS], x[_SEQ], x[_ELAPSED]])

    def _calc_capture(self, context, output):
        output.SetFromVector([self._state(context)[_CAPTURE]])

    def _calc_stall(self, context, output):
        x = self._state(context)
        output.SetFromVector([x[_CUT], x[_STALLS]])

    def _calc_target(self, context, output):
        x = self._state(context)
        if x[_MODE] == _SCAN:
            yaw = self._scan_target(x)
        else:
            yaw = x[_TYAW]
        output.SetFromVector([x[_TX], x[_TY], float(-wrap_angle(-yaw))])
