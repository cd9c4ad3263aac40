"""The registered USAR Gymnasium envs: made by id with a TimeLimit, passing Gymnasium's checker
without a warning, and drawing the team map as text (``render_mode="ansi"``)."""

import subprocess
import sys
import warnings

import gymnasium
import pytest
from gymnasium.utils.env_checker import check_env

from maxq.domains.usar import GYM_IDS, GYM_MAX_EPISODE_STEPS
from maxq.domains.usar.gym_env import UsarGymEnv
from maxq.domains.usar.map_tiles import TEXT_LEGEND, map_text
from maxq.domains.usar.team_map import OccupancyGrid
from worlds.spec import SOUTH, Terrain, parse_world_spec

ROOM = """name: gym_room
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #1 . .#
  #     #
  #. . .#
  #######
"""


def test_importing_the_package_registers_both_control_modes():
    code = ("import gymnasium; ids = %r; assert not any(i in gymnasium.registry for i in ids); "
            "import maxq.domains.usar; assert all(i in gymnasium.registry for i in ids)"
            % list(GYM_IDS.values()))
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
    assert set(GYM_IDS) == {"autonomous", "semi-autonomous"}


@pytest.mark.parametrize("mode", sorted(GYM_IDS))
@pytest.mark.parametrize("render_mode", [None, "ansi"])
def test_each_registered_env_passes_the_checker_without_a_warning(mode, render_mode):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make(GYM_IDS[mode], render_mode=render_mode)
        assert env.spec.max_episode_steps == GYM_MAX_EPISODE_STEPS
        check_env(env.unwrapped)
    base = env.unwrapped
    assert base.action_space.n == (9 if mode == "semi-autonomous" else 8)
    base.reset(seed=0)
    # The TimeLimit is the task's own truncation in the default scenes.
    assert base._mdp.team.max_primitives == GYM_MAX_EPISODE_STEPS


def test_ansi_render_draws_the_team_map_and_the_robot():
    spec = parse_world_spec(ROOM)
    env = UsarGymEnv([spec], render_mode="ansi")
    with pytest.raises(RuntimeError, match="reset"):
        env.render()
    env.reset(seed=0)
    text = env.render()
    head, *plan, legend, end = text.split("\n")
    assert head.startswith("step ") and "explored" in head and "robot 1 at row 0, col 0" in head
    assert len(plan) == 2 * spec.height + 1 and legend == TEXT_LEGEND and end == ""
    assert plan[1][1] == "1"
    assert UsarGymEnv([spec]).render() is None
    with pytest.raises(ValueError, match="ansi"):
        UsarGymEnv([spec], render_mode="human")


def test_map_text_writes_classes_walls_frontiers_and_robots_in_the_plan_layout():
    known = {(0, 1): Terrain.NON_CLIMBABLE, (1, 0): Terrain.OPEN}
    grid = OccupancyGrid.around(0, 0, 2)
    for (row, col), cls in known.items():
        grid.set_class(row, col, int(cls))
    grid.mark_visited(0, 0, int(Terrain.OPEN))
    grid.set_wall(0, 0, SOUTH)  # between (0, 0) and the robot's cell (1, 0)
    lines = map_text(grid, parse_world_spec(ROOM), robots=[(1, 0)]).split("\n")
    assert lines == ["",
                     " : X ~",
                     " #",
                     " 1 ? ~",
                     ""]
