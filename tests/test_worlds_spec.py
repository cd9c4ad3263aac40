"""The world-spec parser: accepted plans, round trips, and errors naming file, line and column."""

import re

import numpy as np
import pytest

from worlds.spec import (
    EAST,
    NORTH,
    SOUTH,
    WEST,
    Terrain,
    WorldSpec,
    WorldSpecError,
    load_world_spec,
    make_world_spec,
    parse_world_spec,
    world_path,
)

# The DESIGN.md example: 3 x 2 cells, a wall segment with its post splitting off the victim's
# cell (entered from the south), small rubble in the middle of the south row.
EXAMPLE = """\
name: example
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #1 .#v#
  #   # #
  #. r .#
  #######
"""


def spec_text(*plan: str, header: str = "name: t\n") -> str:
    """A spec file whose plan starts on line 3 (after the header line and 'floor: |'), col 3."""
    return header + "floor: |\n" + "".join(f"  {line}\n" for line in plan)


def error_of(text: str, source: str = "my_world.yaml") -> WorldSpecError:
    with pytest.raises(WorldSpecError) as info:
        parse_world_spec(text, source=source)
    return info.value


def test_example_parses_with_cells_walls_and_geometry():
    spec = parse_world_spec(EXAMPLE)
    assert (spec.width, spec.height, spec.num_cells) == (3, 2, 6)
    assert spec.starts == {1: (0, 0)}
    assert spec.victims == [(0, 2)]
    assert spec.kind(1, 1) == "small_rubble" and spec.terrain(1, 1) == Terrain.CLIMBABLE
    # The victim's cell is walled west (wall segment) and north/east (border), open south.
    assert spec.wall_between(0, 2, WEST) and spec.wall_between(0, 2, NORTH)
    assert spec.wall_between(0, 2, EAST) and not spec.wall_between(0, 2, SOUTH)
    assert not spec.wall_between(0, 0, EAST) and not spec.wall_between(0, 0, SOUTH)
    assert spec.cell_center(0, 0) == pytest.approx((0.3, 0.9))
    assert spec.cell_center(1, 2) == pytest.approx((1.5, 0.3))
    assert spec.cell_at(1.5, 0.3) == (1, 2) and spec.cell_at(-0.1, 0.3) is None
    grid = spec.terrain_grid()
    assert grid.tolist() == [[Terrain.OPEN, Terrain.OPEN, Terrain.VICTIM],
                             [Terrain.OPEN, Terrain.CLIMBABLE, Terrain.OPEN]]


def test_round_trip_through_to_yaml():
    spec = parse_world_spec(EXAMPLE, source="a.yaml")
    again = parse_world_spec(spec.to_yaml(), source="a.yaml")
    assert again == spec
    assert spec.to_yaml() == EXAMPLE


def test_round_trip_of_plan_with_void_north_west_corner(tmp_path):
    # An L-shaped building: the first plan line starts with spaces, which needs YAML's '|2'.
    plan = ("    ###",
            "    #1#",
            "  ### #",
            "  #. .#",
            "  #####")
    plan = tuple(line[2:] for line in plan)
    spec = make_world_spec(plan, name="ell")
    assert spec.num_cells == 3 and not spec.is_cell(0, 0)
    assert "floor: |2\n" in spec.to_yaml()
    path = tmp_path / "ell.yaml"
    spec.save(path)
    again = load_world_spec(path)
    assert again.plan == spec.plan and again.name == "ell"


def test_unindented_first_line_trap_is_reported():
    # Without '|2' PyYAML takes the block's indentation from the first (more indented) line
    # and silently drops the rest; the parser must say so instead of "the plan has 2 lines".
    text = "name: ell\nfloor: |\n    ###\n    #1#\n  ### #\n  #. .#\n  #####\n"
    err = error_of(text)
    assert (err.line, err.column) == (5, 1)
    assert "floor: |2" in str(err)


def test_bad_cell_character_names_file_line_and_column():
    err = error_of(spec_text("#####", "#1 q#", "#####"))
    assert (err.source, err.line, err.column) == ("my_world.yaml", 4, 6)
    assert str(err).startswith("my_world.yaml:4:6: bad cell character 'q'")
    for char in ".rRcdhsvx":
        assert repr(char)[1] in str(err)  # lists the valid characters


def test_ragged_rows():
    err = error_of(spec_text("#####", "#1 .#", "####"))
    assert err.line == 5 and "ragged" in str(err) and "4 characters" in str(err)


def test_missing_border():
    err = error_of(spec_text("#####", "#1 . ", "#####"))
    assert (err.line, err.column) == (4, 7)
    assert "missing border" in str(err) and "east edge of cell (row 0, col 1)" in str(err)
    err = error_of(spec_text("### #", "#1 .#", "#####"))
    assert (err.line, err.column) == (3, 6) and "north edge of cell (row 0, col 1)" in str(err)
    # A space on a post is fine: posts do not close anything.
    assert parse_world_spec(spec_text("## ##", "#1 .#", "#####")).num_cells == 2


def test_void_cell_next_to_open_edge_is_a_missing_border():
    err = error_of(spec_text("#####", "#1   ", "#####"))
    assert "missing border" in str(err) and (err.line, err.column) == (4, 5)


def test_no_start():
    err = error_of(spec_text("#####", "#. .#", "#####"))
    assert "no robot start" in str(err) and err.line is None
    assert str(err).startswith("my_world.yaml: ")


def test_two_starts_for_one_robot_names_both_places():
    err = error_of(spec_text("#######", "#1 . 1#", "#######"))
    assert (err.line, err.column) == (4, 8)
    assert "robot 1 has two starts" in str(err) and "line 4, column 4" in str(err)


def test_gap_in_robot_numbers():
    err = error_of(spec_text("#######", "#1 . 3#", "#######"))
    assert "without gaps" in str(err) and "missing 2" in str(err)


def test_even_line_counts():
    err = error_of(spec_text("#####", "#1 .#"))
    assert "2 lines" in str(err) and "odd number" in str(err)
    err = error_of(spec_text("####", "#1.#", "####"))
    assert err.line == 3 and "4 characters" in str(err)


@pytest.mark.parametrize("key,value", [("cell_size", "-0.6"), ("cell_size", "big"),
                                       ("wall_height", "0"), ("wall_height", "true")])
def test_bad_numbers(key, value):
    text = spec_text("###", "#1#", "###", header=f"name: t\n{key}: {value}\n")
    err = error_of(text)
    assert (err.line, err.column) == (2, len(key) + 3)
    assert f"{key} must be a finite number in" in str(err)


def test_unknown_and_duplicate_keys():
    err = error_of(spec_text("###", "#1#", "###", header="name: t\ncell_sise: 0.6\n"))
    assert (err.line, err.column) == (2, 1) and "unknown key 'cell_sise'" in str(err)
    err = error_of(spec_text("###", "#1#", "###", header="name: t\nname: u\n"))
    assert (err.line, err.column) == (2, 1) and "duplicate key 'name' (first at line 1)" in str(err)


def test_missing_keys_and_wrong_types():
    assert "missing key 'floor'" in str(error_of("name: t\n"))
    assert "missing key 'name'" in str(error_of("floor: |\n  ###\n  #1#\n  ###\n"))
    assert "expected a YAML mapping" in str(error_of("- 1\n- 2\n"))
    err = error_of("name: t\nfloor: 3\n")
    assert err.line == 2 and "literal block" in str(err)
    err = error_of("name: t\nfloor: [1\n")
    assert "invalid YAML" in str(err)


@pytest.mark.parametrize("name", ["two words", "a::b", "9lives", "", "x/y"])
def test_bad_names(name):
    err = error_of(spec_text("###", "#1#", "###", header=f"name: '{name}'\n"))
    assert err.line == 1 and "bad world name" in str(err)


def test_make_world_spec_validates_like_the_parser():
    spec = make_world_spec(["#####", "#1 v#", "#####"], name="mini", cell_size=0.5)
    assert spec.cell_size == 0.5 and spec.victims == [(0, 1)]
    with pytest.raises(WorldSpecError, match=r"<generated>:2:4: bad cell"):
        make_world_spec(["#####", "#1 ?#", "#####"], name="mini")
    with pytest.raises(WorldSpecError, match="cell_size must be a finite number"):
        make_world_spec(["###", "#1#", "###"], name="mini", cell_size=0)
    with pytest.raises(WorldSpecError, match="bad world name"):
        make_world_spec(["###", "#1#", "###"], name="a b")
    assert spec.with_plan(["###", "#1#", "###"]).num_cells == 1


def test_world_path_lists_valid_names():
    with pytest.raises(ValueError, match=re.escape("world1, world2, world3, world4")):
        world_path("world5")
    assert world_path("world3").name == "world3.yaml"


def test_spec_is_immutable_value():
    spec = parse_world_spec(EXAMPLE)
    with pytest.raises(AttributeError):
        spec.name = "other"
    assert isinstance(spec, WorldSpec) and isinstance(spec.terrain_grid(), np.ndarray)
