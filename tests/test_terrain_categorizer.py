"""TerrainCategorizer: Eq. (6)/(7) plane fit, the Figure 14 classes, thresholds as state."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from systems.kinematic_scan import KinematicScanRig, PoseError
from systems.observations import OBS_SIZE, UNKNOWN, decode_observations, encode_observations
from systems.plane_fit import MAX_SLOPE, PLANE_FITS, fit_plane, voxel_downsample
from systems.scan_points import pose_to_matrix
from systems.terrain_categorizer import (
    CategorizerConfig,
    CellFeatures,
    TerrainCategorizer,
    TerrainThresholds,
    categorize_scan,
    classify,
)
from worlds.spec import EAST, NORTH, SOUTH, WEST, Terrain, parse_world_spec

# Robot in the middle; east a hole, north open, west small rubble, south a ramp going down
# (it descends towards its walled south side).
MIXED = parse_world_spec("""name: mixed
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #. . .#
  #     #
  #r 1 h#
  #     #
  #. s .#
  #######
""")


@pytest.fixture(scope="module")
def rig():
    return KinematicScanRig(MIXED, seed=2)


def _config(spec):
    return CategorizerConfig(cell_size=spec.cell_size, num_rows=spec.height)


def test_fit_plane_recovers_a_known_plane_with_zero_roughness():
    rng = np.random.default_rng(0)
    xy = rng.uniform(-0.3, 0.3, size=(200, 2))
    z = 0.2 * xy[:, 0] - 0.5 * xy[:, 1] + 0.03
    fit = fit_plane(np.column_stack([xy, z]))
    assert (fit.A, fit.B, fit.C) == pytest.approx((0.2, -0.5, 0.03), abs=1e-9)
    assert fit.roughness == pytest.approx(0.0, abs=1e-9)
    assert fit.tilt == pytest.approx(math.atan(math.hypot(0.2, 0.5)))
    assert fit.n == 200


def test_roughness_is_the_sum_of_absolute_residuals():
    # Four corners of a square at z = +-d alternating: the best plane is z = 0, R = 4 d.
    d = 0.01
    pts = np.array([[1, 1, d], [-1, 1, -d], [-1, -1, d], [1, -1, -d]], dtype=float)
    fit = fit_plane(pts)
    assert (fit.A, fit.B, fit.C) == pytest.approx((0, 0, 0), abs=1e-12)
    assert fit.roughness == pytest.approx(4 * d)
    assert fit.mean_residual == pytest.approx(d)


def test_fit_plane_degenerate_inputs_do_not_raise():
    line = np.array([[0.0, y, 0.1 * y] for y in np.linspace(-1, 1, 10)])
    for method in PLANE_FITS:
        fit = fit_plane(line, method)  # x is constant: singular normal equations
        assert np.isfinite(fit.roughness) and fit.roughness == pytest.approx(0.0, abs=1e-9)
        empty = fit_plane(np.zeros((0, 3)), method)
        assert empty.n == 0 and math.isnan(empty.tilt)
    with pytest.raises(ValueError, match="principal, height"):
        fit_plane(line, "ransac")


def test_both_fits_agree_on_a_noisy_near_horizontal_surface():
    rng = np.random.default_rng(1)
    xy = rng.uniform(-0.25, 0.25, size=(400, 2))
    z = 0.05 * xy[:, 0] + 0.1 * xy[:, 1] + rng.normal(0.0, 0.005, size=400)
    principal = fit_plane(np.column_stack([xy, z]))
    height = fit_plane(np.column_stack([xy, z]), "height")
    assert principal.A == pytest.approx(height.A, abs=0.01)
    assert principal.B == pytest.approx(height.B, abs=0.01)
    assert principal.roughness == pytest.approx(height.roughness, rel=0.02)
    assert principal.mean_residual == pytest.approx(0.005 * math.sqrt(2 / math.pi), rel=0.15)


def test_a_vertical_face_is_a_steep_smooth_plane_not_a_height_field():
    """A wall 0.2 m ahead, 1 m tall, with 1 mm depth noise: the principal-axes fit finds the
    face (tilt 90 deg, R about n x 0.8 mm); Equation (6) as printed regresses height on a
    nearly constant y and its residuals are the wall's whole height spread."""
    rng = np.random.default_rng(2)
    n = 500
    face = np.column_stack([rng.uniform(-0.24, 0.24, n), 0.2 + rng.normal(0.0, 0.001, n),
                            rng.uniform(0.0, 1.0, n)])
    fit = fit_plane(face)
    assert math.degrees(fit.tilt) > 89.0 and abs(fit.B) > 50.0
    assert fit.mean_residual == pytest.approx(0.001 * math.sqrt(2 / math.pi), rel=0.2)
    assert fit.normal[1] == pytest.approx(-1.0, abs=1e-3) or fit.normal[1] == pytest.approx(
        1.0, abs=1e-3)
    regression = fit_plane(face, "height")
    assert regression.mean_residual > 0.2  # about 1/4 of the height range: no plane fits
    exact = np.column_stack([face[:, 0], np.full(n, 0.2), face[:, 2]])
    vertical = fit_plane(exact)  # exactly vertical: the slope is bounded, not infinite
    assert abs(vertical.B) == pytest.approx(MAX_SLOPE) and vertical.roughness < 1e-9


def test_voxel_grid_makes_roughness_independent_of_ray_density():
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(-0.24, 0.24, (300, 2)), rng.uniform(0.0, 0.03, 300)])
    voxels = voxel_downsample(pts, 0.04)
    # Three times the rays on the same surface (the same points, repeated): same voxels, same R.
    dense = voxel_downsample(np.concatenate([pts, pts, pts]), 0.04)
    np.testing.assert_allclose(dense, voxels)
    assert fit_plane(dense).roughness == pytest.approx(fit_plane(voxels).roughness)
    # Without the grid R triples; with it R does not change.
    assert fit_plane(np.concatenate([pts] * 3)).roughness == pytest.approx(
        3 * fit_plane(pts).roughness)
    # One point per voxel, the centroid; the order of the input does not matter.
    keys = np.floor(pts / 0.04 + 0.5)
    assert len(voxels) == len(np.unique(keys, axis=0))
    np.testing.assert_allclose(voxel_downsample(pts[::-1], 0.04), voxels)
    two = voxel_downsample(np.array([[0.001, 0, 0], [0.003, 0.002, 0.004], [0.5, 0, 0]]), 0.04)
    np.testing.assert_allclose(two, [[0.002, 0.001, 0.002], [0.5, 0.0, 0.0]])
    # A floor at z = 0 lies inside one layer of voxels, not split between two.
    floor = np.column_stack([rng.uniform(-0.2, 0.2, (200, 2)), rng.normal(0.0, 0.001, 200)])
    assert len(voxel_downsample(floor, 0.04)) <= 11 * 11
    np.testing.assert_array_equal(voxel_downsample(pts, 0.0), pts)


def test_categorizer_config_validation():
    with pytest.raises(ValueError, match="plane_fit 'ols'; expected one of principal, height"):
        CategorizerConfig(plane_fit="ols").validate()
    with pytest.raises(ValueError, match="voxel_size"):
        CategorizerConfig(voxel_size=-0.01).validate()
    with pytest.raises(ValueError, match="edge_margin"):
        CategorizerConfig(edge_margin=0.4).validate()


def test_pose_matrix_matches_drake():
    pose = [0.1, -0.2, 0.3, 0.2, -0.1, 2.5]
    X = RigidTransform(RollPitchYaw(pose[3:]), pose[:3]).GetAsMatrix4()
    np.testing.assert_allclose(pose_to_matrix(pose), X, atol=1e-12)


def test_drop_downhill_open_climbable_on_a_world_with_h_and_s(rig):
    scan = rig.scan((1, 1), 0.0)
    cell, features = categorize_scan(scan, rig.mounts, _config(MIXED), TerrainThresholds())
    assert cell == (1, 1)
    by = {f.heading: f for f in features}
    assert by[EAST].terrain == Terrain.DROP
    assert by[SOUTH].terrain == Terrain.DOWNHILL
    assert by[NORTH].terrain == Terrain.OPEN
    assert by[WEST].terrain == Terrain.CLIMBABLE
    # The hole's rays reach the pit bottom 0.40 m down; the ramp's plane tilts by its 14 deg
    # (0.15 m over 0.6 m) and descends away from the robot (negative slope B).
    assert by[EAST].height_median == pytest.approx(-0.40, abs=0.01)
    assert by[SOUTH].tilt == pytest.approx(math.atan2(0.15, 0.6), abs=math.radians(1.0))
    assert by[SOUTH].slope_B < 0
    assert by[NORTH].tilt < math.radians(1.0) and by[NORTH].mean_residual < 0.002
    assert (by[WEST].row, by[WEST].col) == (1, 0)


def test_classes_do_not_depend_on_which_scanner_looks(rig):
    for heading in (math.pi / 2, math.pi, -math.pi / 2):
        _, features = categorize_scan(rig.scan((1, 1), heading), rig.mounts, _config(MIXED),
                                      TerrainThresholds())
        assert [f.terrain for f in features] == [Terrain.DROP, Terrain.OPEN, Terrain.CLIMBABLE,
                                                 Terrain.DOWNHILL]


def test_ins_error_moves_the_points(rig):
    ok = rig.scan((1, 1), 0.0)
    shifted = rig.scan((1, 1), 0.0, PoseError(dx=0.35))
    _, f_ok = categorize_scan(ok, rig.mounts, _config(MIXED), TerrainThresholds())
    _, f_bad = categorize_scan(shifted, rig.mounts, _config(MIXED), TerrainThresholds())
    # A 0.35 m INS error puts the robot in the next cell east: the scanned "neighbours" change.
    assert f_ok[EAST].terrain == Terrain.DROP
    assert (f_bad[EAST].row, f_bad[EAST].col) != (f_ok[EAST].row, f_ok[EAST].col)


def _scan_features(name: str, plan: str, cell):
    """The categorized neighbours of ``cell`` in the world ``plan``, scanned facing east."""
    body = "\n".join("  " + line for line in plan.strip("\n").split("\n"))
    spec = parse_world_spec(f"name: {name}\ncell_size: 0.6\nwall_height: 1.0\nfloor: |\n"
                            f"{body}\n")
    rig = KinematicScanRig(spec)
    return categorize_scan(rig.scan(cell, 0.0), rig.mounts, _config(spec),
                           TerrainThresholds())[1]


def test_walled_neighbour_is_blocked():
    features = _scan_features("walled", """
#####
#1#.#
#####
""", (0, 0))
    east = features[EAST]
    assert east.blocked and east.n_points < TerrainThresholds().min_points
    assert east.terrain == Terrain.NON_CLIMBABLE


def test_far_wall_is_seen_across_a_neighbour():
    # Robot at (1, 2): the north and south neighbours' far edges are the boundary, an inner
    # wall stands beyond the west neighbour, and east the row goes on.
    features = _scan_features("far", """
###########
#. . . . .#
#         #
#.#. 1 . .#
#         #
#. . . . .#
###########
""", (1, 2))
    assert [f.far_wall for f in features] == [False, True, True, True]
    assert not any(f.blocked for f in features)
    assert all(f.terrain == Terrain.OPEN for f in features)
    serial, _, cells = decode_observations(encode_observations(3, (1, 2), features))
    assert [c["far_wall"] for c in cells] == [False, True, True, True]


def _features(**kw):
    base = dict(row=0, col=0, heading=0, n_points=200, slope_B=0.0, slope_A=0.0, tilt=0.0,
                roughness=0.04, mean_residual=0.0002, height_top=0.001, height_median=0.0,
                n_floor_rays=200, drop_fraction=0.0, blocked=False)
    base.update(kw)
    return CellFeatures(**base)


@pytest.mark.parametrize("kw, expected", [
    ({}, Terrain.OPEN),
    ({"drop_fraction": 0.5}, Terrain.DROP),
    ({"n_points": 2}, UNKNOWN),
    ({"n_points": 2, "blocked": True}, Terrain.NON_CLIMBABLE),
    ({"height_top": 0.3}, Terrain.NON_CLIMBABLE),
    ({"tilt": 0.6, "height_top": 0.05}, Terrain.NON_CLIMBABLE),
    ({"height_top": 0.05, "mean_residual": 0.015, "tilt": 0.1}, Terrain.CLIMBABLE),
    ({"height_median": -0.05, "height_top": -0.01, "tilt": 0.25}, Terrain.DOWNHILL),
], ids=["open", "drop", "unseen", "blocked", "tall", "steep", "rubble", "ramp"])
def test_classify_logic(kw, expected):
    assert classify(_features(**kw), TerrainThresholds()) == expected


def test_thresholds_round_trip_and_validation():
    t = TerrainThresholds()
    assert TerrainThresholds.from_vector(t.to_vector()) == t
    with pytest.raises(ValueError, match="entries"):
        TerrainThresholds.from_vector([1.0, 2.0])
    with pytest.raises(ValueError, match="drop_fraction"):
        TerrainThresholds(drop_fraction=1.5).validate()
    with pytest.raises(ValueError, match="climb_height"):
        TerrainThresholds(climb_height=-1.0).validate()


def test_observation_vector_round_trip():
    features = [_features(row=r, col=c, heading=h, terrain=int(t))
                for h, (r, c, t) in enumerate([(1, 2, Terrain.DROP), (0, 1, Terrain.OPEN),
                                               (1, 0, Terrain.CLIMBABLE), (2, 1, UNKNOWN)])]
    v = encode_observations(7, (1, 1), features)
    assert v.shape == (OBS_SIZE,)
    serial, cell, cells = decode_observations(v)
    assert serial == 7 and cell == (1, 1)
    assert [c["terrain"] for c in cells] == [Terrain.DROP, Terrain.OPEN, Terrain.CLIMBABLE,
                                             UNKNOWN]
    assert [(c["row"], c["col"]) for c in cells] == [(1, 2), (0, 1), (1, 0), (2, 1)]


def test_categorizer_system_thresholds_are_state_and_adaptable(rig):
    """The Navigate subtask lowers climb_height through the input port: rubble becomes
    non-climbable at the next poll; NaN entries keep the state's value."""
    system = TerrainCategorizer(rig.mounts, _config(MIXED))
    context = system.CreateDefaultContext()
    scan = rig.scan((1, 1), 0.0)
    system.GetInputPort("depth_scan").FixValue(context, scan)
    system.ExecuteForcedEvents(context)
    serial, _, cells = decode_observations(system.GetOutputPort("observations").Eval(context))
    assert serial == scan.serial
    assert cells[WEST]["terrain"] == Terrain.CLIMBABLE
    # Same scan again: not re-categorized (serial unchanged) until thresholds change.
    new = np.full(len(TerrainThresholds.names()), np.nan)
    new[TerrainThresholds.names().index("climb_height")] = 0.02
    system.GetInputPort("thresholds").FixValue(context, new)
    system.ExecuteForcedEvents(context)
    assert system.get_thresholds(context).climb_height == 0.02
    assert system.get_thresholds(context).open_tilt == TerrainThresholds().open_tilt
    scan2 = rig.scan((1, 1), 0.0)
    system.GetInputPort("depth_scan").FixValue(context, scan2)
    system.ExecuteForcedEvents(context)
    _, _, cells = decode_observations(system.GetOutputPort("observations").Eval(context))
    assert cells[WEST]["terrain"] == Terrain.NON_CLIMBABLE
    np.testing.assert_allclose(system.GetOutputPort("thresholds").Eval(context),
                               system.get_thresholds(context).to_vector())
    bad = np.full(len(TerrainThresholds.names()), np.nan)
    bad[TerrainThresholds.names().index("drop_fraction")] = 2.0
    system.GetInputPort("thresholds").FixValue(context, bad)
    with pytest.raises(ValueError, match="drop_fraction"):
        system.ExecuteForcedEvents(context)


def test_categorization_is_deterministic_under_a_seed():
    a = KinematicScanRig(MIXED, seed=9).scan((1, 1), 0.3)
    b = KinematicScanRig(MIXED, seed=9).scan((1, 1), 0.3)
    fa = categorize_scan(a, KinematicScanRig(MIXED).mounts, _config(MIXED), TerrainThresholds())
    fb = categorize_scan(b, KinematicScanRig(MIXED).mounts, _config(MIXED), TerrainThresholds())
    assert fa == fb


def test_config_validation():
    with pytest.raises(ValueError, match="edge_margin"):
        CategorizerConfig(edge_margin=0.5).validate()
    with pytest.raises(ValueError, match="num_rows"):
        CategorizerConfig(num_rows=0).validate()
