"""Random scenes: determinism, explorability (checked by the independent BFS of
worlds.reachability), exact counts, option validation and speed."""

from collections import Counter

import pytest

from worlds.random_scene import main, random_world_spec
from worlds.reachability import observable_cells, reachable_cells, unexplorable_cells
from worlds.sdf import ramp_heading
from worlds.spec import NEIGHBOUR_STEPS, parse_world_spec

SEEDS = range(200)


@pytest.fixture(scope="module")
def scenes():
    return [random_world_spec(seed, n_robots=3) for seed in SEEDS]


def test_same_seed_same_scene_other_seed_other_scene():
    assert random_world_spec(7, width=10, height=8) == random_world_spec(7, width=10, height=8)
    plans = {random_world_spec(seed).plan for seed in range(30)}
    assert len(plans) == 30


def test_every_scene_is_explorable(scenes):
    for spec in scenes:
        assert unexplorable_cells(spec) == [], "\n".join(spec.plan)
        # Every start is reachable from robot 1's, and each robot reaches the same cells.
        reached = reachable_cells(spec)
        assert set(spec.starts.values()) <= reached
        assert reachable_cells(spec, spec.starts[3]) == reached


def test_counts_and_sizes(scenes):
    kinds = Counter()
    for spec in scenes:
        assert (spec.width, spec.height, spec.num_cells) == (9, 9, 81)
        assert sorted(spec.starts) == [1, 2, 3]
        assert len(spec.victims) == 2 and len(spec.decoys) == 1
        assert len(spec.cells_of_kind("ramp")) == 1
        kinds.update(spec.kind(*cell) for cell in spec.cells())
    per_scene = {k: v / len(scenes) for k, v in kinds.items()}
    # Densities are targets (a cell that would cut others off is dropped): round(0.03 * 81) = 2
    # holes, 3 large rubble piles, 2 chairs, 2 desks, 6 small rubble piles.
    assert per_scene["hole"] == pytest.approx(2, abs=0.2)
    assert per_scene["large_rubble"] == pytest.approx(3, abs=0.3)
    assert per_scene["chair"] == pytest.approx(2, abs=0.2)
    assert per_scene["desk"] == pytest.approx(2, abs=0.2)
    assert per_scene["small_rubble"] == pytest.approx(6, abs=0.01)


def test_ramps_are_entered_from_a_drivable_cell(scenes):
    for spec in scenes:
        for r, c in spec.cells_of_kind("ramp"):
            heading = ramp_heading(spec, r, c)
            assert spec.wall_between(r, c, heading)
            dr, dc = NEIGHBOUR_STEPS[(heading + 2) % 4]
            top = (r + dr, c + dc)
            assert not spec.wall_between(r, c, (heading + 2) % 4)
            assert spec.kind(*top) in ("open", "small_rubble") and top in reachable_cells(spec)


def test_rooms_have_walls_and_doors(scenes):
    interior_walls = [len(spec.wall_edges()) - 2 * (spec.width + spec.height) for spec in scenes]
    assert min(interior_walls) > 0  # rooms: walls inside the border
    # An open hall when rooms may be as big as the plan.
    hall = random_world_spec(1, room_size=9, victims=0, decoys=0, ramps=0)
    assert len(hall.wall_edges()) == 2 * (9 + 9)


def test_round_trip_through_yaml(scenes, tmp_path):
    for spec in scenes[:20]:
        again = parse_world_spec(spec.to_yaml(), source=spec.source)
        assert again == spec
    path = tmp_path / "scene.yaml"
    scenes[0].save(path)
    assert parse_world_spec(path.read_text(), source=scenes[0].source) == scenes[0]


def test_sizes_and_robot_counts():
    spec = random_world_spec(3, width=12, height=5, n_robots=9, victims=4, decoys=2)
    assert (spec.width, spec.height) == (12, 5) and sorted(spec.starts) == list(range(1, 10))
    assert len(spec.victims) == 4 and len(spec.decoys) == 2
    assert unexplorable_cells(spec) == []
    tiny = random_world_spec(0, width=2, height=2, victims=0, decoys=0, ramps=0, holes=0,
                             large_rubble=0, chairs=0, desks=0, small_rubble=0)
    assert tiny.num_cells == 4 and observable_cells(tiny) == set(tiny.cells())


@pytest.mark.parametrize("kwargs,message", [
    ({"width": 1}, "width must be an integer in [2, 64]"),
    ({"height": 3.5}, "height must be an integer in [2, 64]"),
    ({"n_robots": 0}, "n_robots must be an integer in [1, 9]"),
    ({"n_robots": 2, "width": 2, "height": 2}, "n_robots must be an integer in [1, 1]"),
    ({"room_size": 1}, "room_size must be an integer in [2, 64]"),
    ({"extra_doors": 1.5}, "extra_doors must be a number in [0, 1]"),
    ({"holes": -0.1}, "holes must be a number in [0, 1]"),
    ({"victims": -1}, "victims must be an integer"),
    ({"large_rubble": 0.4, "chairs": 0.3}, "exceeds 0.6"),
    ({"name": "bad name"}, "name must be a letter"),
    ({"cell_size": 0}, "cell_size must be a finite number"),
])
def test_options_are_validated_with_clear_errors(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        random_world_spec(0, **kwargs)


def test_seed_must_be_a_non_negative_integer():
    with pytest.raises(ValueError, match="seed must be an integer"):
        random_world_spec(-1)
    with pytest.raises(ValueError, match="seed must be an integer"):
        random_world_spec(1.0)


def test_impossible_count_is_an_error():
    # In 2 x 2 cells only two ramps can have a drivable top cell next to the start.
    for seed in range(5):
        with pytest.raises(ValueError, match="could not place 3 ramps"):
            random_world_spec(seed, width=2, height=2, victims=0, decoys=0, ramps=3)


def test_command_line_writes_the_spec(tmp_path, capsys):
    out = tmp_path / "s.yaml"
    assert main(["--seed", "4", "--robots", "2", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    spec = random_world_spec(4, n_robots=2)
    assert "\n".join(spec.plan) in printed
    assert parse_world_spec(out.read_text(), source=spec.source) == spec
