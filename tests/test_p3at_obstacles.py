"""The P3AT does not rear up and go over when it pushes against something it cannot climb.

Two parts of the model keep it upright (see models/p3at.sdf and systems/move_controller.py):
the 5 N m wheel torque limit (four stalled wheels pushing at axle height barely reach gravity's
moment about the rear axle, where the former 12 N m had 2.7 times it; two front wheels can still
lift the front axle load up a step) and the move controller's stall protection (a robot pushing
on without getting anywhere stops; one that has started to climb, e.g. a front wheel rolling up
another robot's tyre, stops at once and backs down). Every obstacle is driven into FORWARD
through the project's stack (MoveController -> WheelDrive -> PD wheel servos), as an executive
would, and must end STUCK, upright, in the cell before it.
"""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from diagrams.driver import PrimitiveDriver
from diagrams.rescue import MakeRescueDiagram, MakeSimulator
from diagrams.robot import AddP3at
from diagrams.scenario import load_scenario
from systems.primitives import Primitive, Status, command
from worlds.spec import make_world_spec

_spec = importlib.util.spec_from_file_location(
    "world_physics", Path(__file__).resolve().parents[1] / "scripts" / "world_physics.py")
world_physics = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(world_physics)

UPRIGHT_DEG = 20.0  # the chassis z axis stays within this of vertical
G = 9.81


def _tilt_deg(pose) -> float:
    """Angle between the chassis z axis and the vertical (in degrees)."""
    return math.degrees(math.acos(min(1.0, math.cos(pose[3]) * math.cos(pose[4]))))


def _obstacle_world(kind: str):
    """(spec, robots YAML, forward moves before the one into the obstacle, cell before it)."""
    if kind == "wall":
        spec = make_world_spec(["#######", "#1 . .#", "#######"], name="wall_run")
        return spec, "[{number: 1}]", 2, (0, 2)
    if kind == "robot":  # robot 2 parked facing robot 1: tyre meets tyre
        spec = make_world_spec(["#########", "#1 . 2 .#", "#########"], name="robot_run")
        return spec, "[{number: 1}, {number: 2, heading: west}]", 1, (0, 1)
    return world_physics.probe_spec(kind), "[{number: 1}]", 1, (1, 1)


def _drive_into(tmp_path, kind: str, *, world_seed: int = 0, move: str = "{}"):
    """Drives robot 1 FORWARD into the obstacle; returns (result, highest tilt during the push
    (deg), spec, cell before the obstacle, robot 1's stall output at the end)."""
    spec, robots, moves, before = _obstacle_world(kind)
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / f"{spec.name}.yaml"
    spec.save(path)
    scenario = load_scenario(scenario_text=f"{{world: {path}, world_seed: {world_seed}, "
                                           f"robots: {robots}, move: {move}}}")
    rescue = MakeRescueDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    driver = PrimitiveDriver(simulator, rescue, "robot1")
    context = simulator.get_mutable_context()
    if "robot2" in rescue.robots:
        rescue.diagram.GetInputPort("robot2.command").FixValue(context,
                                                               command(Primitive.NONE, 0))
    for _ in range(moves):
        assert driver.run(Primitive.FORWARD, timeout=20).status == Status.DONE
    truth = rescue.diagram.GetOutputPort("robot1.ground_truth_pose")
    status = rescue.diagram.GetOutputPort("robot1.status")
    seq, start, max_tilt = driver.start(Primitive.FORWARD), context.get_time(), 0.0
    while context.get_time() < start + 30.0:
        simulator.AdvanceTo(context.get_time() + 0.02)
        max_tilt = max(max_tilt, _tilt_deg(truth.Eval(context)))
        state, s, _ = status.Eval(context)
        if s == seq and state != Status.BUSY:
            break
    result = driver.wait(timeout=0.0)
    move_controller = rescue.robots["robot1"].move_controller
    stall = move_controller.GetOutputPort("stall").Eval(
        move_controller.GetMyContextFromRoot(context))
    return result, max_tilt, spec, before, stall


CASES = [("wall", 0), ("robot", 0)] + [(kind, seed) for kind in "Rcdvx" for seed in (2, 3)]


@pytest.mark.parametrize("kind, world_seed", CASES, ids=[f"{k}-seed{s}" for k, s in CASES])
def test_forward_into_an_obstacle_ends_stuck_and_upright(tmp_path, kind, world_seed):
    result, max_tilt, spec, before, _ = _drive_into(tmp_path, kind, world_seed=world_seed)
    assert result.status == Status.STUCK
    assert max_tilt < UPRIGHT_DEG
    assert _tilt_deg(result.ground_truth_pose) < UPRIGHT_DEG
    assert spec.cell_at(*result.ground_truth_pose[:2]) == before


def test_the_stall_protection_is_what_stops_a_robot_climbing_another_robot(tmp_path):
    # With the protection: the front wheels start up the other robot's tyres, the chassis
    # stalls, backs down, retries, and ends STUCK upright after several stalls.
    result, max_tilt, _, _, stall = _drive_into(tmp_path / "on", "robot")
    assert result.status == Status.STUCK and max_tilt < UPRIGHT_DEG
    assert stall[1] >= 2
    # Without it the same push rolls robot 1 up robot 2 and over onto its back.
    result, max_tilt, _, _, stall = _drive_into(tmp_path / "off", "robot",
                                                move="{stall_protection: false}")
    assert max_tilt > 60.0
    assert stall[1] == 0


def test_wheel_torque_limit_against_the_p3at_geometry():
    """The torque limit against the P3AT's geometry (from the parsed model): the two front
    wheels together can lift the front axle load (m g / 2) up a step face (mu = 1), as a P3AT
    climbing its ~10 cm step must; on a 35 % grade the four wheels pull more than twice the
    weight's component down the slope; and four stalled wheels pushing at axle height put a
    pitch-up moment of 4 tau on the chassis about the rear contact line that exceeds gravity's
    restoring moment m g x_rear by less than 20 % (12 N m wheels: 2.7 times)."""
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.005,
                                                      discrete_contact_approximation="lagged"),
                                 DiagramBuilder())
    instance = AddP3at(plant, name="robot1", x=0.0, y=0.0, yaw=0.0)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    mass = plant.CalcTotalMass(context, [instance])
    com_x = plant.CalcCenterOfMassPositionInWorld(context, [instance])[0]
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(instance)]
    tau = {a.effort_limit() for a in actuators}
    assert len(tau) == 1
    tau = tau.pop()
    wheel_x = sorted(plant.EvalBodyPoseInWorld(context, a.joint().child_body()).translation()[0]
                     for a in actuators)
    rear_to_com = com_x - wheel_x[0]
    radius = 0.11
    assert 2 * tau / radius > mass * G / 2  # can lift the front axle up a step face
    assert 4 * tau / radius > 2 * mass * G * math.sin(math.atan(0.35))  # 35 % grade, 2x margin
    assert 4 * tau < 1.2 * mass * G * rear_to_com  # a push hardly lifts the front
    # The numbers: 13.6 kg, 0.135 m, tau = 5 N m -> 20 N m vs 18 N m; 91 N vs 67 N.
    assert mass == pytest.approx(13.6) and rear_to_com == pytest.approx(0.135, abs=1e-3)
    assert tau == 5.0


@pytest.mark.parametrize("world_seed", [2, 3])
def test_open_loop_push_into_large_rubble_stays_upright(world_seed):
    # No controller at all (all wheels servoed to 4 rad/s for 4 s): the torque limit alone keeps
    # the robot on its wheels against a block it cannot climb (with 12 N m wheels it went over
    # backwards at both of these piles, pitch 85-89 deg).
    spec = world_physics.probe_spec("R")
    rows = world_physics.drive(spec, seed=world_seed, wheel_speed=4.0, duration=4.0)
    assert np.degrees(np.abs(rows[:, 4:6])).max() < UPRIGHT_DEG
    assert spec.cell_at(rows[-1, 1], rows[-1, 2]) == (1, 1)
