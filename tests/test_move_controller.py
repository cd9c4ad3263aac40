"""MoveController: primitive encoding, sign conventions (Table 4), targets, stuck, SCAN."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from diagrams.driver import PrimitiveDriver
from diagrams.rescue import MakeRescueDiagram, MakeSimulator
from diagrams.scenario import load_scenario
from systems.move_controller import MoveController, snap_heading
from systems.move_controller_config import SPEED_PROFILES, MoveControllerConfig, speed_profile
from systems.primitives import SCAN_END, Primitive, Status, command, primitive_by_name
from worlds.spec import parse_world_spec

ROOM = """name: room
cell_size: 0.6
wall_height: 0.5
floor: |
  ###########
  #. . . . .#
  #         #
  #. 1 . . .#
  #         #
  #. . . . .#
  ###########
"""


# ---- without physics ---------------------------------------------------------------------------
def _controller(profile="thesis", pose=(0.9, 0.9, 0.11, 0, 0, 0.0)):
    ctrl = MoveController(MoveControllerConfig(speed_profile=profile), cell_size=0.6)
    context = ctrl.CreateDefaultContext()
    ctrl.GetInputPort("ins_pose").FixValue(context, np.array(pose, dtype=float))
    return ctrl, context


def _step(ctrl, context, cmd, t=0.0):
    ctrl.GetInputPort("command").FixValue(context, cmd)
    context.SetTime(t)
    context.SetDiscreteState(ctrl.EvalUniquePeriodicDiscreteUpdate(context).value())
    return (ctrl.GetOutputPort("drive").Eval(context).copy(),
            ctrl.GetOutputPort("status").Eval(context).copy())


@pytest.mark.parametrize("primitive,expected", [
    (Primitive.FORWARD, (0.3, 0.3)),
    (Primitive.BACKWARD, (-0.3, -0.3)),
    # Table 4 lists "Rotate Right" as {Left -0.3, Right 0.3} in USARSim's left-handed frame;
    # in Drake a turn toward RIGHT (-pi/2) spins the left side forward.
    (Primitive.ROTATE_RIGHT, (0.3, -0.3)),
    (Primitive.ROTATE_LEFT, (-0.3, 0.3)),
], ids=lambda v: getattr(v, "name", str(v)))
def test_thesis_profile_wheel_speeds_and_signs(primitive, expected):
    ctrl, context = _controller("thesis")
    drive, status = _step(ctrl, context, command(primitive, 1))
    np.testing.assert_allclose(drive, expected)
    assert status[0] == Status.BUSY and status[1] == 1


def test_same_seq_is_one_command_and_a_new_seq_another():
    ctrl, context = _controller("default")
    _, status = _step(ctrl, context, command(Primitive.ROTATE_LEFT, 1), t=0.0)
    assert status[0] == Status.BUSY
    # At the target heading: DONE after the settle time.
    ctrl.GetInputPort("ins_pose").FixValue(context, np.array([0.9, 0.9, 0.11, 0, 0,
                                                              math.pi / 2]))
    for k in range(1, 10):
        drive, status = _step(ctrl, context, command(Primitive.ROTATE_LEFT, 1), t=0.02 * k)
    assert status[0] == Status.DONE and np.all(drive == 0)
    # The same command again is not a new primitive ...
    _, status = _step(ctrl, context, command(Primitive.ROTATE_LEFT, 1), t=0.3)
    assert status[0] == Status.DONE
    # ... the next sequence number is (and targets the next cell north, from the INS pose).
    _, status = _step(ctrl, context, command(Primitive.FORWARD, 2), t=0.32)
    assert status[0] == Status.BUSY and status[1] == 2
    np.testing.assert_allclose(ctrl.GetOutputPort("target").Eval(context),
                               [0.9, 1.5, math.pi / 2], atol=1e-12)


def test_centre_aims_the_short_way_drives_to_the_cell_centre_and_turns_back():
    # 0.1 m east and 0.15 m south of (0.9, 0.9), facing east: the centre is 124 deg to the
    # left, so the robot turns 56 deg right to face away from it and backs up to it.
    ctrl, context = _controller("default", pose=(1.0, 0.75, 0.11, 0, 0, 0.0))
    pose = ctrl.GetInputPort("ins_pose")
    cmd = command(Primitive.CENTRE, 1)
    drive, status = _step(ctrl, context, cmd)
    assert status[0] == Status.BUSY and drive[0] > 0 > drive[1]  # a right (clockwise) turn
    aim = math.atan2(0.15, -0.1) - math.pi
    pose.FixValue(context, np.array([1.0, 0.75, 0.11, 0, 0, aim]))
    _step(ctrl, context, cmd, t=0.02)  # aimed
    drive, _ = _step(ctrl, context, cmd, t=0.04)
    assert drive[0] < 0 and drive[1] < 0  # backward, along the aim line
    pose.FixValue(context, np.array([0.9, 0.9, 0.11, 0, 0, aim]))
    for k in range(3, 12):
        drive, status = _step(ctrl, context, cmd, t=0.02 * k)
    assert status[0] == Status.BUSY and drive[0] < 0 < drive[1]  # at the centre: back to 0
    pose.FixValue(context, np.array([0.9, 0.9, 0.11, 0, 0, 0.001]))
    for k in range(12, 22):
        drive, status = _step(ctrl, context, cmd, t=0.02 * k)
    assert status[0] == Status.DONE and np.all(drive == 0)
    np.testing.assert_allclose(ctrl.GetOutputPort("target").Eval(context), [0.9, 0.9, 0.0])
    # Near the centre it only turns to the grid heading nearest its yaw (here north).
    pose.FixValue(context, np.array([0.91, 0.9, 0.11, 0, 0, 1.4]))
    drive, status = _step(ctrl, context, command(Primitive.CENTRE, 2), t=1.0)
    assert drive[0] < 0 < drive[1] and status[0] == Status.BUSY
    assert ctrl.GetOutputPort("target").Eval(context)[2] == pytest.approx(math.pi / 2)


def test_unknown_primitive_code_is_a_clear_error():
    ctrl, context = _controller()
    with pytest.raises(ValueError, match="unknown primitive code"):
        _step(ctrl, context, np.array([42.0, 1.0]))
    with pytest.raises(ValueError, match="FORWARD=1"):
        command(99, 1)
    with pytest.raises(ValueError, match="seq"):
        command(Primitive.FORWARD, -1)
    with pytest.raises(ValueError, match="SCAN"):
        primitive_by_name("jump")
    assert primitive_by_name("rotate_left") == Primitive.ROTATE_LEFT


def test_speed_profiles_and_errors():
    assert SPEED_PROFILES["thesis"].forward == 0.3 and SPEED_PROFILES["thesis"].rotate == 0.3
    assert MoveControllerConfig(forward_speed=1.25).speeds().forward == 1.25
    with pytest.raises(ValueError, match="thesis, default, fast"):
        speed_profile("turbo")
    with pytest.raises(ValueError, match="wheel speeds must be > 0"):
        MoveController(MoveControllerConfig(rotate_speed=0.0), cell_size=0.6)
    with pytest.raises(ValueError, match="cell_size"):
        MoveController(cell_size=0.0)


def test_snapping_agrees_with_the_world_spec_grid():
    spec = parse_world_spec(ROOM)
    rng = np.random.default_rng(0)
    for _ in range(200):
        x, y = rng.uniform(0, 3.0), rng.uniform(0, 1.8)
        assert spec.grid.snap(x, y) == pytest.approx(spec.cell_center(*spec.cell_at(x, y)))
    assert snap_heading(0.7) == 0.0
    assert snap_heading(0.9) == pytest.approx(math.pi / 2)
    assert snap_heading(-3.0) == pytest.approx(math.pi)  # BACK is +pi, not -pi
    assert snap_heading(-1.7) == pytest.approx(-math.pi / 2)


# ---- with physics --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def room(tmp_path_factory):
    path = tmp_path_factory.mktemp("worlds") / "room.yaml"
    path.write_text(ROOM)
    scenario = load_scenario(scenario_text=f"{{world: {path}, random_seed: 3}}")
    rescue = MakeRescueDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    return rescue, simulator, PrimitiveDriver(simulator, rescue, "robot1")


def test_rotations_reach_each_heading_in_place(room):
    rescue, simulator, driver = room
    centre = np.array(rescue.spec.cell_center(1, 1))
    for primitive, yaw in [(Primitive.ROTATE_LEFT, math.pi / 2), (Primitive.ROTATE_BACK, math.pi),
                           (Primitive.ROTATE_RIGHT, -math.pi / 2),
                           (Primitive.ROTATE_FRONT, 0.0)]:
        result = driver.run(primitive, timeout=20)
        assert result.status == Status.DONE, primitive.name
        assert abs(math.remainder(result.ground_truth_pose[5] - yaw, 2 * math.pi)) < 0.015
        assert np.linalg.norm(result.ground_truth_pose[:2] - centre) < 0.03
        assert result.target[2] == pytest.approx(yaw)


def test_rotations_in_a_corner_cell_reach_each_heading(tmp_path):
    # In a corner the turning P3AT (wheel corners sweep a 0.34 m circle, the walls are 0.3 m
    # away) scrapes both walls and is pushed ~8 cm off the centre, the same with 12 N m wheels;
    # the 5 N m wheels still turn it, and the stall protection (linear motion only) stays out.
    path = tmp_path / "corner.yaml"
    corner = ROOM.replace("#. . . . .#\n  #         #\n  #. 1", "#1 . . . .#\n  #         #\n  #. .")
    path.write_text(corner)
    scenario = load_scenario(scenario_text=f"{{world: {path}}}")
    rescue = MakeRescueDiagram(scenario=scenario)
    driver = PrimitiveDriver(MakeSimulator(rescue=rescue, scenario=scenario), rescue, "robot1")
    assert rescue.spec.starts[1] == (0, 0)
    centre = np.array(rescue.spec.cell_center(0, 0))
    for primitive, yaw in [(Primitive.ROTATE_LEFT, math.pi / 2), (Primitive.ROTATE_BACK, math.pi),
                           (Primitive.ROTATE_RIGHT, -math.pi / 2),
                           (Primitive.ROTATE_FRONT, 0.0)]:
        result = driver.run(primitive, timeout=20)
        assert result.status == Status.DONE, primitive.name
        assert abs(math.remainder(result.ground_truth_pose[5] - yaw, 2 * math.pi)) < 0.015
        assert rescue.spec.cell_at(*result.ground_truth_pose[:2]) == (0, 0)
        assert np.linalg.norm(result.ground_truth_pose[:2] - centre) < 0.1
        assert abs(result.ground_truth_pose[3]) < 0.05 and abs(result.ground_truth_pose[4]) < 0.05


@pytest.mark.parametrize("dx, dy, yaw", [(0.1, -0.15, 0.1), (-0.12, 0.08, 1.4)])
def test_centre_brings_a_robot_pushed_off_its_cell_back_to_the_centre(tmp_path, dx, dy, yaw):
    path = tmp_path / "room.yaml"
    path.write_text(ROOM)
    scenario = load_scenario(scenario_text=f"{{world: {path}}}")
    rescue = MakeRescueDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    plant = rescue.plant
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    chassis = plant.GetBodyByName("chassis")
    centre = np.array(rescue.spec.cell_center(1, 1))
    z = plant.EvalBodyPoseInWorld(plant_context, chassis).translation()[2]
    # Pushed off the centre before the start (the INS integrates the ground truth's motion,
    # so it starts there too).
    plant.SetFreeBodyPose(plant_context, chassis,
                          RigidTransform(RollPitchYaw(0, 0, yaw), [centre[0] + dx,
                                                                   centre[1] + dy, z]))
    driver = PrimitiveDriver(simulator, rescue, "robot1")
    result = driver.run(Primitive.CENTRE, timeout=20)
    heading = round(yaw / (math.pi / 2)) * math.pi / 2
    assert result.status == Status.DONE and result.duration < 8.0
    assert np.linalg.norm(result.ground_truth_pose[:2] - centre) < 0.02
    assert abs(math.remainder(result.ground_truth_pose[5] - heading, 2 * math.pi)) < 0.015
    np.testing.assert_allclose(result.target, [*centre, heading], atol=1e-9)


def test_forward_backward_reach_cell_centres_then_stuck_at_the_wall(room):
    rescue, simulator, driver = room
    spec = rescue.spec
    result = driver.run(Primitive.BACKWARD, timeout=20)  # facing east: back to (1, 0)
    assert result.status == Status.DONE
    assert np.linalg.norm(result.ground_truth_pose[:2] - spec.cell_center(1, 0)) < 0.01
    assert abs(result.ground_truth_pose[5]) < 0.02
    for col in range(1, 5):
        result = driver.run(Primitive.FORWARD, timeout=20)
        assert result.status == Status.DONE
        np.testing.assert_allclose(result.target[:2], spec.cell_center(1, col))
        assert np.linalg.norm(result.ground_truth_pose[:2] - spec.cell_center(1, col)) < 0.01
    # The east wall: no progress for stuck_timeout seconds -> STUCK, wheels stopped.
    config = rescue.robots["robot1"].move_controller.config
    result = driver.run(Primitive.FORWARD, timeout=30)
    assert result.status == Status.STUCK
    assert result.duration >= config.stuck_timeout
    context = simulator.get_context()
    assert np.all(rescue.diagram.GetOutputPort("robot1.drive").Eval(context) == 0)
    assert spec.cell_at(*result.ground_truth_pose[:2]) == (1, 4)


@pytest.mark.parametrize("sweep, duration_range", [(True, (2.5, 4.5)), (False, (5.0, 20.0))])
def test_scan_captures_every_degree_and_returns_to_the_heading(tmp_path, sweep, duration_range):
    """Both SCAN modes capture the twenty bin centres in order and return to the heading: the
    continuous sweep (default; 10 deg/s, 3.2 s) and the stop-and-go steps (the thesis measured
    about 10 s)."""
    path = tmp_path / "room.yaml"
    path.write_text(ROOM)
    scenario = load_scenario(
        scenario_text=f"{{world: {path}, move: {{scan_sweep: {str(sweep).lower()}}}}}")
    rescue = MakeRescueDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    PrimitiveDriver(simulator, rescue, "robot1")  # initializes
    diagram, context = rescue.diagram, simulator.get_mutable_context()
    diagram.GetInputPort("robot1.command").FixValue(context, command(Primitive.SCAN, 1))
    config = rescue.robots["robot1"].move_controller.config
    captures, yaws = [], []
    while context.get_time() < 40:
        simulator.AdvanceTo(context.get_time() + config.period)
        k = int(diagram.GetOutputPort("robot1.scan_capture").Eval(context)[0])
        if k >= 0 and (not captures or captures[-1] != k):
            captures.append(k)
            yaws.append(diagram.GetOutputPort("robot1.ground_truth_pose").Eval(context)[5])
        status = diagram.GetOutputPort("robot1.status").Eval(context)
        if status[0] != Status.BUSY:
            break
    assert status[0] == Status.DONE
    assert captures == list(range(20)) == list(range(config.scan_captures))
    np.testing.assert_allclose(np.degrees(yaws), np.arange(-9.5, 10.0, 1.0), atol=0.5)
    # Duration as reported in the status.
    assert duration_range[0] < status[2] < duration_range[1]
    final_yaw = diagram.GetOutputPort("robot1.ground_truth_pose").Eval(context)[5]
    assert abs(final_yaw) < 0.015


# ---- stall protection (without physics) ----------------------------------------------------------
def _run(ctrl, context, cmd, t0, t1, pose=None):
    """Steps the controller from t0 to t1 (s) with a fixed INS pose; returns (t, drive, stall)."""
    if pose is not None:
        ctrl.GetInputPort("ins_pose").FixValue(context, np.array(pose, dtype=float))
    period = ctrl.config.period
    out = []
    for k in range(round((t1 - t0) / period)):
        t = t0 + k * period
        drive, _ = _step(ctrl, context, cmd, t=t)
        out.append((t, drive, ctrl.GetOutputPort("stall").Eval(context).copy()))
    return out


def test_stall_protection_stops_a_robot_that_gets_nowhere_then_retries():
    ctrl, context = _controller("default")  # the INS pose never moves: a robot against a wall
    config = ctrl.config
    run = _run(ctrl, context, command(Primitive.FORWARD, 1), 0.0, 2.0)
    cuts = [t for (t, d, s), (_, d0, _) in zip(run[1:], run) if np.all(d == 0) and d0[0] > 0]
    # Full speed first; stopped once the chassis has stood still for stall_time (counted from
    # the first update that can measure a speed, one period in) ...
    np.testing.assert_allclose(run[0][1], [3.0, 3.0])
    assert cuts[0] == pytest.approx(config.period + config.stall_time, abs=1e-9)
    # ... for stall_wait, then it pushes again: the cycle repeats, each cut counted.
    assert cuts[1] - cuts[0] == pytest.approx(config.stall_wait + config.period
                                              + config.stall_time, abs=config.period + 1e-9)
    for t, drive, stall in run:
        cutting = any(c <= t < c + config.stall_wait - 1e-9 for c in cuts)
        assert stall[0] == float(cutting), t
        assert np.all(drive == 0) == cutting, t
    assert run[-1][2][1] == len(cuts) >= 2
    # The stuck timeout still ends it: STUCK after stuck_timeout without progress.
    _, status = _step(ctrl, context, command(Primitive.FORWARD, 1), t=config.stuck_timeout + 0.1)
    assert status[0] == Status.STUCK


def test_stall_protection_leaves_a_moving_robot_alone_and_can_be_off():
    ctrl, context = _controller("default")
    period, speed = ctrl.config.period, 3.0 * 0.11  # m/s at the commanded wheel speed
    for k in range(60):  # INS moving at half the commanded speed: never a cut
        pose = [0.9 + 0.5 * speed * k * period, 0.9, 0.11, 0, 0, 0]
        (t, drive, stall), = _run(ctrl, context, command(Primitive.FORWARD, 1), k * period,
                                  (k + 1) * period, pose)
        assert stall[0] == 0 and drive[0] > 0, t
    assert stall[1] == 0
    off = MoveController(MoveControllerConfig(stall_protection=False), cell_size=0.6)
    off_context = off.CreateDefaultContext()
    off.GetInputPort("ins_pose").FixValue(off_context, np.array([0.9, 0.9, 0.11, 0, 0, 0.0]))
    run = _run(off, off_context, command(Primitive.FORWARD, 1), 0.0, 2.0)
    assert all(d[0] > 0 and s[1] == 0 for _, d, s in run)


@pytest.mark.parametrize("primitive, pitch, backoff", [
    (Primitive.FORWARD, -0.30, -1.0),  # nose up while driving forward: reverse down
    (Primitive.BACKWARD, 0.30, 1.0),  # tail up while backing: drive forward down
    (Primitive.FORWARD, 0.30, None),  # nose down (a ramp): no stall
], ids=["forward-nose-up", "backward-tail-up", "forward-nose-down"])
def test_a_chassis_pitched_up_in_the_travel_direction_stalls_at_once_and_backs_down(
        primitive, pitch, backoff):
    ctrl, context = _controller("default")
    config = ctrl.config
    s = 1.0 if primitive == Primitive.FORWARD else -1.0
    run = _run(ctrl, context, command(primitive, 1), 0.0, 0.1)  # level: full speed
    np.testing.assert_allclose(run[-1][1], [3.0 * s, 3.0 * s])
    # Pitched (moving at the commanded speed, so only the pitch can trigger the stall).
    for k in range(5, 10):
        pose = [0.9 + s * 0.33 * k * config.period, 0.9, 0.11, 0, pitch, 0]
        (t, drive, stall), = _run(ctrl, context, command(primitive, 1), k * config.period,
                                  (k + 1) * config.period, pose)
        if backoff is None:
            assert stall[0] == 0 and drive[0] == pytest.approx(3.0 * s, abs=0.2)
        else:
            assert stall[0] == 1 and stall[1] == 1  # one stall, at once, lasting
            np.testing.assert_allclose(drive, [backoff * config.stall_backoff_speed] * 2)
    if backoff is not None:  # level again: stopped for the rest of the wait
        (t, drive, stall), = _run(ctrl, context, command(primitive, 1), 10 * config.period,
                                  11 * config.period, [0.9, 0.9, 0.11, 0, 0, 0])
        assert stall[0] == 1 and np.all(drive == 0)


def test_stall_protection_config_errors():
    for field, value in [("stall_speed_fraction", 1.5), ("stall_time", 0.0),
                         ("stall_wait", -1.0), ("stall_pitch", 0.0),
                         ("stall_backoff_speed", -0.5)]:
        with pytest.raises(ValueError, match=field):
            MoveController(MoveControllerConfig(**{field: value}), cell_size=0.6)


@pytest.mark.parametrize("rate_deg_s,stuck", [(0.4, True), (5.0, False)])
def test_a_turn_creeping_on_rubble_is_stuck(rate_deg_s, stuck):
    """A ROTATE whose yaw creeps (0.4 deg/s, as a P3AT skid-steering on broken ground) ends
    STUCK after the stuck timeout; a slow but real turn (5 deg/s) goes on."""
    ctrl, context = _controller("default")
    period = ctrl.config.period
    cmd = command(Primitive.ROTATE_LEFT, 1)
    status = None
    for k in range(round(6.0 / period)):
        t = k * period
        yaw = math.radians(rate_deg_s) * t
        ctrl.GetInputPort("ins_pose").FixValue(context, np.array([0.9, 0.9, 0.11, 0, 0, yaw]))
        _, status = _step(ctrl, context, cmd, t=t)
        if status[0] != Status.BUSY:
            break
    assert (status[0] == Status.STUCK) == stuck
    if stuck:
        assert ctrl.config.stuck_timeout < status[2] < ctrl.config.stuck_timeout + 2.5


def test_a_scan_that_cannot_turn_ends_stuck_and_signals_its_end():
    ctrl, context = _controller("default")  # the INS yaw never moves: the sweep is jammed
    period = ctrl.config.period
    captures, status = [], None
    for k in range(round(8.0 / period)):
        _, status = _step(ctrl, context, command(Primitive.SCAN, 1), t=k * period)
        captures.append(int(ctrl.GetOutputPort("scan_capture").Eval(context)[0]))
        if status[0] != Status.BUSY:
            break
    assert status[0] == Status.STUCK
    assert captures[-1] == SCAN_END and SCAN_END not in captures[:-1]
    _step(ctrl, context, command(Primitive.SCAN, 1), t=len(captures) * period)
    assert int(ctrl.GetOutputPort("scan_capture").Eval(context)[0]) == -1  # for one update


def test_a_scan_whose_turn_to_the_start_jams_sweeps_from_there():
    """A P3AT nose-up on rubble turned 4 of the 10 deg to the sweep's start, then stalled (World 3,
    robot 1 at (7, 1)): after the stuck timeout the sweep starts from there, bin 0 captured at
    once (its pose says where), bins 1-5 behind it left out, 6-19 swept; the SCAN ends DONE back
    at the heading, so the categorizer gets 15 captures instead of none."""
    ctrl, context = _controller("default")
    period = ctrl.config.period
    yaw, jam = 0.0, math.radians(-4.0)
    captures, status, t = [], None, 0.0
    for k in range(round(12.0 / period)):
        t = k * period
        ctrl.GetInputPort("ins_pose").FixValue(context, np.array([0.9, 0.9, 0.11, 0, 0, yaw]))
        drive, status = _step(ctrl, context, command(Primitive.SCAN, 1), t=t)
        c = int(ctrl.GetOutputPort("scan_capture").Eval(context)[0])
        if c >= 0:
            captures.append(c)
        if status[0] != Status.BUSY:
            break
        # Skid-steer kinematics (yaw rate from the side speeds), jammed below -4 deg.
        yaw = max(jam, yaw + 0.4 * (drive[1] - drive[0]) * period)
    assert status[0] == Status.DONE
    assert captures == [0] + list(range(6, 20))
    assert abs(yaw) <= ctrl.config.heading_tolerance + 1e-9
    assert ctrl.config.stuck_timeout < t < ctrl.config.stuck_timeout + 6.0
