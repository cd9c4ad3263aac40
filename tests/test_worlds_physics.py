"""The cell kinds do what their class says for the P3AT (models/p3at.sdf) in Drake: it drives over
small rubble, is stopped by large rubble, furniture, victims and decoys, and drives down a ramp.

Climbing and the ramp are driven open loop (all four wheels servoed to 4 rad/s, about 0.44 m/s,
5 ms steps, lagged contact approximation) from the west cell of a 3-row room towards the object
in the middle row; obstacles through the project's move controller, which gives up (STUCK) when
the robot makes no progress. (Driven open loop into an obstacle for seconds, with nothing to stop
it, the P3AT can rear up and go over backwards: with the former 12 N m wheel effort limit 17 of
42 runs of ``scripts/world_physics.py --seeds 0-5`` did (desks, large rubble, the ramp's end wall),
with the model's 5 N m 3 of 42 (one chair, victim and decoy); through the move controller its
stall protection stops it, see tests/test_p3at_obstacles.py.)"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from diagrams.driver import PrimitiveDriver
from diagrams.rescue import MakeRescueDiagram, MakeSimulator
from diagrams.scenario import load_scenario
from models.p3at import CHASSIS_HEIGHT
from systems.move_controller import Status
from systems.primitives import Primitive

_spec = importlib.util.spec_from_file_location(
    "world_physics", Path(__file__).resolve().parents[1] / "scripts" / "world_physics.py")
world_physics = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(world_physics)

room_with = world_physics.probe_spec
drive = world_physics.drive


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_small_rubble_is_climbed(seed):
    spec = room_with("r")
    rows = drive(spec, seed=seed, wheel_speed=4.0, duration=6.0)
    far_edge = 3 * spec.cell_size
    assert rows[-1, 1] > far_edge + 0.25  # the whole robot is past the pile
    pitch = np.degrees(np.abs(rows[:, 5])).max()
    # It really climbed (pitched up) and did not rear over: 24 seeds measured 6-35 deg with the
    # 12 N m wheels (1-13 deg at 4 N m, 5-13 deg over 6 seeds at the model's 5 N m; DESIGN.md's
    # prototype ~13 deg).
    assert 3.0 < pitch < world_physics.OVER_DEG
    assert rows[:, 3].max() < CHASSIS_HEIGHT + 0.08


@pytest.mark.parametrize("char", ["R", "c", "d", "v", "x"])
@pytest.mark.parametrize("seed", [0, 1])
def test_non_climbable_cells_stop_the_move_controller(char, seed, tmp_path):
    """Through the project's stack (MoveController, WheelDrive): a FORWARD into the obstacle
    ends STUCK with the robot still in the cell before it."""
    spec = room_with(char)
    path = tmp_path / "probe.yaml"
    spec.save(path)
    scenario = load_scenario(scenario_text=f"{{world: {path}, world_seed: {seed}}}")
    rescue = MakeRescueDiagram(scenario=scenario)
    driver = PrimitiveDriver(MakeSimulator(rescue=rescue, scenario=scenario), rescue, "robot1")
    assert driver.run(Primitive.FORWARD, timeout=20).status == Status.DONE  # to (1, 1)
    result = driver.run(Primitive.FORWARD, timeout=30)  # into the obstacle at (1, 2)
    assert result.status == Status.STUCK
    assert spec.cell_at(*result.ground_truth_pose[:2]) == (1, 1)


def test_ramp_is_driven_down_to_its_wall():
    spec = room_with("s")
    rows = drive(spec, duration=5.0)
    i = np.argmin(rows[:, 3])
    # The chassis is 0.15 m x (position along the ramp) lower, pitched nose-down ~14 deg.
    assert rows[i, 3] == pytest.approx(CHASSIS_HEIGHT - 0.08, abs=0.03)
    assert np.degrees(rows[i, 5]) == pytest.approx(14.0, abs=2.0)
    assert spec.cell_at(rows[i, 1], rows[i, 2]) == (0, 3)


def test_script_tabulates_a_sweep(tmp_path, capsys):
    assert world_physics.main(["--out", str(tmp_path), "--seeds", "0", "--kinds", "rR",
                               "--duration", "4", "--effort", "4"]) == 0
    lines = (tmp_path / "world_physics.csv").read_text().splitlines()
    assert lines[0].startswith("# world_physics format 1; effort 4.0 N m")
    assert lines[1].startswith("kind,seed,max_x_m") and len(lines) == 4
    rubble, large = lines[2].split(","), lines[3].split(",")
    assert rubble[0] == "r" and int(rubble[4]) >= 3  # past the pile (final_col)
    assert large[0] == "R" and int(large[4]) == 1 and large[-1] == "0"  # stopped, upright
    assert "wrote" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        world_physics.main(["--out", str(tmp_path), "--kinds", "q"])
