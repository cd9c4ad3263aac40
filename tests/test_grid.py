"""worlds/grid.py: cell <-> world round trips, edges, bounds, snapping, and the old formulas."""

import math

import numpy as np
import pytest

from worlds.grid import Grid
from worlds.spec import parse_world_spec

GRID = Grid(0.6, num_rows=4, num_cols=7)


def _old_cell_of(x, y, cs, rows):  # the formula the grid replaced, as it was written
    return int(math.floor(rows - y / cs)), int(math.floor(x / cs))


def _old_center(row, col, cs, rows):
    return ((col + 0.5) * cs, (rows - row - 0.5) * cs)


def _old_snap(x, y, cs):
    return ((math.floor(x / cs) + 0.5) * cs, (math.floor(y / cs) + 0.5) * cs)


def test_every_cell_centre_round_trips_and_lies_inside_its_bounds():
    for row in range(GRID.num_rows):
        for col in range(GRID.num_cols):
            x, y = GRID.center(row, col)
            assert GRID.cell_of(x, y) == (row, col) == GRID.cell_at(x, y)
            x0, x1, y0, y1 = GRID.bounds(row, col)
            assert x0 < x < x1 and y0 < y < y1
            assert x1 - x0 == pytest.approx(0.6) and y1 - y0 == pytest.approx(0.6)
            assert GRID.snap(x, y) == (x, y)


def test_row_zero_is_north_and_column_zero_west():
    assert GRID.center(0, 0) == pytest.approx((0.3, 2.1))
    assert GRID.center(3, 6) == pytest.approx((3.9, 0.3))
    assert GRID.extent == pytest.approx((4.2, 2.4))


def test_points_on_edges_belong_to_the_cell_east_or_south():
    x0, x1, y0, y1 = GRID.bounds(1, 2)
    assert GRID.cell_of(x0, 0.5 * (y0 + y1)) == (1, 2)  # west edge: this cell
    assert GRID.cell_of(x1, 0.5 * (y0 + y1)) == (1, 3)  # east edge: the cell east
    assert GRID.cell_of(0.5 * (x0 + x1), y1) == (1, 2)  # north edge: this cell
    assert GRID.cell_of(0.5 * (x0 + x1), y0) == (2, 2)  # south edge: the cell south


def test_out_of_bounds_points_have_a_cell_but_no_cell_at():
    for x, y in [(-0.01, 1.0), (4.21, 1.0), (1.0, 2.41), (1.0, -0.01)]:
        assert GRID.cell_at(x, y) is None
        assert not GRID.in_bounds(*GRID.cell_of(x, y))
    assert GRID.cell_of(-0.01, 1.0) == (2, -1)
    unbounded = Grid(0.6, num_rows=4)
    assert unbounded.in_bounds(0, 1000) and not unbounded.in_bounds(0, -1)
    with pytest.raises(ValueError, match="num_cols"):
        unbounded.extent


def test_snapping_moves_a_point_to_its_cell_centre():
    assert GRID.snap(0.01, 0.59) == pytest.approx((0.3, 0.3))
    assert GRID.snap(1.19, 1.21) == pytest.approx((0.9, 1.5))
    rng = np.random.default_rng(3)
    for x, y in rng.uniform(0.0, 2.4, size=(500, 2)):
        assert GRID.snap(x, y) == pytest.approx(GRID.center(*GRID.cell_of(x, y)))


def test_near_centre_accepts_a_square_around_the_centre():
    x, y = GRID.center(2, 3)
    assert GRID.cell_near_center(x + 0.14, y - 0.14, 0.5) == (2, 3)  # within 0.15 m
    assert GRID.cell_near_center(x + 0.16, y, 0.5) is None
    assert GRID.cell_near_center(x, y, 0.0) == (2, 3)


def test_plan_points_are_cell_centres_edges_and_posts():
    assert GRID.plan_point(1, 1) == pytest.approx(GRID.center(0, 0))
    assert GRID.plan_point(2 * 2 + 1, 2 * 3 + 1) == pytest.approx(GRID.center(2, 3))
    assert GRID.plan_point(0, 0) == pytest.approx((0.0, 2.4))  # the north-west post
    # The centre of the block of rows 1-2, columns 0-2.
    assert GRID.plan_point(1 + 3, 0 + 3) == pytest.approx((0.9, 1.2))


def test_an_origin_shifts_every_conversion():
    moved = Grid(0.5, num_rows=2, num_cols=2, origin=(10.0, -3.0))
    assert moved.center(1, 0) == pytest.approx((10.25, -2.75))
    assert moved.cell_of(10.25, -2.75) == (1, 0)
    assert moved.bounds(0, 1) == pytest.approx((10.5, 11.0, -2.5, -2.0))
    assert moved.snap(10.9, -2.1) == pytest.approx((10.75, -2.25))


def test_the_grid_reproduces_the_old_formulas_to_the_last_bit():
    rng = np.random.default_rng(0)
    for cs, rows in [(0.6, 4), (0.2, 7), (0.35, 13), (1.0, 1)]:
        grid = Grid(cs, rows)
        pts = rng.uniform(-1.0, rows * cs + 1.0, size=(2000, 2))
        # Points exactly on and one ulp around the edges, where rounding differs first.
        edges = np.arange(-1, rows + 2) * cs
        pts = np.concatenate([pts, np.stack([np.nextafter(edges, np.inf), edges], axis=1),
                              np.stack([edges, np.nextafter(edges, -np.inf)], axis=1)])
        for x, y in pts:
            assert grid.cell_of(x, y) == _old_cell_of(x, y, cs, rows)
            assert grid.snap(x, y) == _old_snap(x, y, cs)
        for row in range(-1, rows + 1):
            for col in range(-1, 5):
                assert grid.center(row, col) == _old_center(row, col, cs, rows)


def test_the_world_spec_uses_its_grid():
    spec = parse_world_spec("name: g\ncell_size: 0.5\nwall_height: 1.0\nfloor: |\n"
                            "  #####\n  #1 .#\n  #   #\n  #. .#\n  #####\n")
    assert spec.grid == Grid(0.5, num_rows=2, num_cols=2)
    assert spec.cell_center(0, 1) == spec.grid.center(0, 1) == (0.75, 0.75)
    assert spec.cell_at(0.75, 0.75) == (0, 1)
    assert spec.cell_at(1.01, 0.75) is None
    assert spec.extent == (1.0, 1.0)


@pytest.mark.parametrize("kwargs", [dict(cell_size=0.0, num_rows=2),
                                    dict(cell_size=0.6, num_rows=0),
                                    dict(cell_size=0.6, num_rows=2.5),
                                    dict(cell_size=0.6, num_rows=2, num_cols=0)],
                         ids=["cell_size", "num_rows", "fractional-rows", "num_cols"])
def test_invalid_grids_are_rejected(kwargs):
    with pytest.raises(ValueError, match="Grid"):
        Grid(**kwargs)
