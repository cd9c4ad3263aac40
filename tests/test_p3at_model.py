"""models/p3at.sdf: dimensions, actuators, frames; driving, climbing small rubble but not large."""

import math

import numpy as np
import pytest
from pydrake.geometry import Cylinder, Role
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from diagrams.driver import PrimitiveDriver
from diagrams.rescue import MakeRescueDiagram, MakeSimulator
from diagrams.robot import AddP3at
from diagrams.scenario import load_scenario
from models.p3at import (
    CAMERA_MOUNT,
    CHASSIS_HEIGHT,
    FOOTPRINT,
    SCANNER_DIRECTIONS,
    SCANNER_HEIGHT,
    SCANNER_MOUNT_Z,
    SCANNER_YAWS,
    TRACK_WIDTH,
    WHEEL_RADIUS,
    WHEEL_WIDTH,
    WHEEL_X,
    WHEEL_Y,
)
from systems.primitives import Primitive, Status


@pytest.fixture(scope="module")
def p3at():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.01, discrete_contact_approximation="lagged"), builder)
    instance = AddP3at(plant, name="robot1", x=1.0, y=2.0, yaw=0.5)
    plant.Finalize()
    return plant, scene_graph, instance


def test_mass_wheels_and_actuators(p3at):
    plant, scene_graph, instance = p3at
    context = plant.CreateDefaultContext()
    assert 12.0 <= plant.CalcTotalMass(context, [instance]) <= 14.0
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(instance)]
    assert [a.joint().name() for a in actuators] == [
        "front_left_wheel_joint", "front_right_wheel_joint", "back_left_wheel_joint",
        "back_right_wheel_joint"]
    for a in actuators:
        assert a.has_controller() and a.effort_limit() == 5.0
        assert a.get_controller_gains().p == 0 and a.get_controller_gains().d > 0
    inspector = scene_graph.model_inspector()
    for a in actuators:
        wheel = a.joint().child_body()
        (gid,) = plant.GetCollisionGeometriesForBody(wheel)
        shape = inspector.GetShape(gid)
        assert isinstance(shape, Cylinder)
        assert shape.radius() == WHEEL_RADIUS and shape.length() == WHEEL_WIDTH
        p = plant.CalcRelativeTransform(context, plant.GetFrameByName("chassis", instance),
                                        wheel.body_frame()).translation()
        assert abs(p[0]) == pytest.approx(WHEEL_X) and 2 * abs(p[1]) == pytest.approx(TRACK_WIDTH)
        assert p[2] == pytest.approx(0.0)  # the chassis frame is at axle height: CHASSIS_HEIGHT
    # Box chassis + four cylinder wheels: the contact-robust, fast collision model.
    assert inspector.NumGeometriesWithRole(Role.kProximity) == 5


def test_scanner_and_camera_frames(p3at):
    plant, _, instance = p3at
    context = plant.CreateDefaultContext()
    X_WC = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("chassis", instance))
    floor_z = X_WC.translation()[2] - CHASSIS_HEIGHT  # the chassis frame is at axle height
    assert CHASSIS_HEIGHT == WHEEL_RADIUS
    assert CHASSIS_HEIGHT + SCANNER_MOUNT_Z == pytest.approx(SCANNER_HEIGHT)
    for direction, yaw in zip(SCANNER_DIRECTIONS, SCANNER_YAWS):
        X_WS = plant.GetFrameByName(f"scanner_{direction}", instance).CalcPoseInWorld(context)
        np.testing.assert_allclose(X_WS.translation()[:2], X_WC.translation()[:2], atol=1e-12)
        assert X_WS.translation()[2] - X_WC.translation()[2] == pytest.approx(SCANNER_MOUNT_Z)
        assert X_WS.translation()[2] - floor_z == pytest.approx(SCANNER_HEIGHT)
        relative = X_WC.rotation().inverse() @ X_WS.rotation()
        assert math.remainder(math.atan2(relative.matrix()[1, 0], relative.matrix()[0, 0])
                              - yaw, 2 * math.pi) == pytest.approx(0, abs=1e-12)
    X_CK = plant.CalcRelativeTransform(context, plant.GetFrameByName("chassis", instance),
                                       plant.GetFrameByName("camera", instance))
    np.testing.assert_allclose(X_CK.translation(), CAMERA_MOUNT, atol=1e-12)
    # The footprint holds the wheels.
    assert 2 * (WHEEL_X + WHEEL_RADIUS) <= FOOTPRINT[0]
    assert 2 * WHEEL_Y + WHEEL_WIDTH <= FOOTPRINT[1]


RUBBLE = """name: rubble_test
cell_size: 0.6
wall_height: 0.5
floor: |
  #############
  #1 . r . . .#
  #           #
  #. 2 . . R .#
  #############
"""


def test_drives_at_wheel_speed_times_radius_and_climbs_small_rubble(tmp_path):
    path = tmp_path / "rubble.yaml"
    path.write_text(RUBBLE)
    scenario = load_scenario(scenario_text=f"{{world: {path}, move: {{forward_speed: 3.0}}}}")
    rescue = MakeRescueDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    driver = PrimitiveDriver(simulator, rescue, "robot1")
    diagram, context = rescue.diagram, simulator.get_mutable_context()
    # Mid-move cruise: chassis speed = wheel speed x radius (skid-steer, no slip straight).
    driver.start(Primitive.FORWARD)
    simulator.AdvanceTo(context.get_time() + 0.6)
    v = diagram.GetOutputPort("robot1.ground_truth_velocity").Eval(context)
    assert np.hypot(v[0], v[1]) == pytest.approx(3.0 * 0.11, rel=0.05)
    torques = rescue.plant.get_net_actuation_output_port().Eval(
        rescue.plant.GetMyContextFromRoot(context))
    assert np.all(np.abs(torques) <= 12.0 + 1e-9)
    assert driver.wait(timeout=20).status == Status.DONE
    # Over the rubble at (0, 2) and on to (0, 4).
    poses = []
    for col in (2, 3, 4):
        result = driver.run(Primitive.FORWARD, timeout=20)
        assert result.status == Status.DONE
        assert rescue.spec.cell_at(*result.ground_truth_pose[:2]) == (0, col)
        poses.append(result.ground_truth_pose)
    # Parked on the pile: lifted onto it (measured: +3 cm, 1-6 deg of tilt), not tipped ...
    on_pile = poses[0]
    assert on_pile[2] > 0.11 + 0.015
    assert max(abs(on_pile[3]), abs(on_pile[4])) < math.radians(25)
    # ... and back on the flat floor after it.
    assert abs(poses[-1][2] - 0.11) < 0.005 and abs(poses[-1][4]) < 0.01


def test_large_rubble_is_not_climbable(tmp_path):
    path = tmp_path / "rubble.yaml"
    path.write_text(RUBBLE)
    scenario = load_scenario(scenario_text=f"{{world: {path}, robots: [{{number: 2}}]}}")
    rescue = MakeRescueDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    driver = PrimitiveDriver(simulator, rescue, "robot2")
    for col in (2, 3):
        assert driver.run(Primitive.FORWARD, timeout=20).status == Status.DONE
    result = driver.run(Primitive.FORWARD, timeout=30)  # into the large pile at (1, 4)
    assert result.status == Status.STUCK
    assert rescue.spec.cell_at(*result.ground_truth_pose[:2]) == (1, 3)
    assert result.ground_truth_pose[2] < 0.11 + 0.03  # still on the floor
