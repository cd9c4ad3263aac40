"""GroundTruth, WheelSensors (tachometer, encoders, battery) and WheelDrive on a P3AT."""


import numpy as np
import pytest
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from diagrams.driver import PrimitiveDriver
from diagrams.rescue import MakeRescueDiagram, MakeSimulator
from diagrams.robot import AddP3at
from diagrams.scenario import load_scenario
from systems.ground_truth import quaternion_to_rpy
from diagrams.typed_yaml import load_typed
from systems.primitives import Primitive, Status
from systems.wheel_drive import WheelDrive
from systems.wheel_sensors import WheelSensors, WheelSensorsConfig

HALL = """name: hall
cell_size: 0.6
wall_height: 0.5
floor: |
  #################
  #. . . . . . . .#
  #               #
  #1 . . . . . . .#
  #               #
  #. . . . . . . .#
  #################
"""


def _build(tmp_path, text="{}"):
    path = tmp_path / "hall.yaml"
    path.write_text(HALL)
    scenario = load_typed(load_scenario(scenario_text=f"{{world: {path}}}"), data=text)
    rescue = MakeRescueDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    return rescue, simulator, PrimitiveDriver(simulator, rescue, "robot1")


def test_ground_truth_tachometer_and_encoders(tmp_path):
    rescue, simulator, driver = _build(tmp_path)
    diagram, context = rescue.diagram, simulator.get_mutable_context()
    out = lambda name: diagram.GetOutputPort(f"robot1.{name}").Eval(context).copy()  # noqa: E731
    np.testing.assert_allclose(out("ground_truth_pose")[:2], rescue.spec.cell_center(1, 0))
    driver.start(Primitive.FORWARD)
    simulator.AdvanceTo(0.6)
    plant = rescue.plant
    plant_context = plant.GetMyContextFromRoot(context)
    chassis = plant.GetBodyByName("chassis", rescue.robots["robot1"].model_instance)
    X_WB = plant.EvalBodyPoseInWorld(plant_context, chassis)
    np.testing.assert_allclose(out("ground_truth_pose")[:3], X_WB.translation())
    v = out("ground_truth_velocity")
    np.testing.assert_allclose(
        v[:3], plant.EvalBodySpatialVelocityInWorld(plant_context, chassis).translational())
    speeds = out("wheel_speeds")
    np.testing.assert_allclose(speeds, 3.0, rtol=0.05)  # the default profile's 3 rad/s
    assert np.hypot(v[0], v[1]) == pytest.approx(speeds.mean() * 0.11, rel=0.05)
    driver.wait(timeout=10)
    # Standing still: encoder readings scatter around the true angle with sigma 0.005 rad.
    q_true = plant.GetPositions(plant_context, rescue.robots["robot1"].model_instance)[7:]
    samples = []
    period = WheelSensorsConfig().period
    t0 = round(context.get_time() / period) * period + period / 2  # sample mid-period
    for k in range(200):
        simulator.AdvanceTo(t0 + k * period)
        samples.append(out("wheel_angles") - q_true)
    samples = np.array(samples)
    assert np.std(samples) == pytest.approx(0.005, rel=0.1)
    assert abs(samples.mean()) < 0.001
    assert len(np.unique(samples[:, 0])) == len(samples)  # a new noise draw per sample


def test_battery_drains_with_motor_power():
    config = WheelSensorsConfig()

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.01), builder)
    instance = AddP3at(plant, name="robot1", x=0, y=0, yaw=0)
    plant.Finalize()
    sensors = WheelSensors(plant, instance, config)
    idle = sensors.motor_power(np.zeros(4), np.zeros(4))
    assert idle == config.idle_power
    tau, w = np.array([2.0, -2.0, 1.0, 0.5]), np.array([3.0, 3.0, -3.0, 3.0])
    expected = (config.idle_power + np.sum(np.abs(tau * w)) / config.drive_efficiency
                + config.copper_loss * np.sum(tau ** 2))
    assert sensors.motor_power(tau, w) == pytest.approx(expected)
    with pytest.raises(ValueError, match="drive_efficiency"):
        WheelSensorsConfig(drive_efficiency=0).validate()


def test_an_empty_battery_stops_the_robot(tmp_path):
    # 150 J: the electronics alone (15 W) empty it in 10 s; driving empties it sooner.
    rescue, simulator, driver = _build(
        tmp_path, "{wheel_sensors: {battery_capacity: 150.0, idle_power: 15.0}, "
                  "move: {stuck_timeout: 2.0}}")
    diagram, context = rescue.diagram, simulator.get_mutable_context()
    battery = diagram.GetOutputPort("robot1.battery")
    truth = diagram.GetOutputPort("robot1.ground_truth_pose")
    results, charges = [], []
    for _ in range(7):
        results.append(driver.run(Primitive.FORWARD, timeout=10))
        charges.append(battery.Eval(context).copy())
    charges = np.array(charges)
    assert np.all(np.diff(charges[:, 0]) <= 0)
    assert charges[-1, 0] == 0 and charges[-1, 1] == 0
    assert results[0].status == Status.DONE
    # Moving costs more than idling: the first move drained more than 15 W x its duration.
    assert 150.0 - charges[0, 0] > 15.0 * results[0].duration * 1.1
    # Once empty the robot stops short of its targets and reports STUCK.
    assert results[-1].status == Status.STUCK
    x_before = truth.Eval(context)[0]
    simulator.AdvanceTo(context.get_time() + 2.0)
    assert abs(truth.Eval(context)[0] - x_before) < 1e-3
    assert rescue.spec.cell_at(*truth.Eval(context)[:2])[1] < 7


def test_wheel_drive_maps_sides_clamps_and_stops_on_empty_battery(tmp_path):
    rescue, _, _ = _build(tmp_path)
    plant = rescue.plant
    drive = WheelDrive(plant, rescue.robots["robot1"].model_instance, max_wheel_speed=6.4)
    context = drive.CreateDefaultContext()
    drive.GetInputPort("drive").FixValue(context, [1.5, -9.0])
    out = drive.GetOutputPort("desired_state")
    # Actuator order: front-left, front-right, back-left, back-right; q_desired first.
    np.testing.assert_allclose(out.Eval(context), [0, 0, 0, 0, 1.5, -6.4, 1.5, -6.4])
    drive.GetInputPort("battery").FixValue(context, [100.0, 0.5])
    np.testing.assert_allclose(out.Eval(context)[4:], [1.5, -6.4, 1.5, -6.4])
    drive.GetInputPort("battery").FixValue(context, [0.0, 0.0])
    np.testing.assert_allclose(out.Eval(context), np.zeros(8))
    with pytest.raises(ValueError, match="max_wheel_speed"):
        WheelDrive(plant, rescue.robots["robot1"].model_instance, max_wheel_speed=0)


def test_quaternion_to_rpy_matches_drake():
    rng = np.random.default_rng(0)
    for _ in range(500):
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        expected = RollPitchYaw(RotationMatrix(Quaternion(q))).vector()
        np.testing.assert_allclose(quaternion_to_rpy(*q), expected, atol=1e-9)
