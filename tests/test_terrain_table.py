"""Table 5 (scripts/terrain_table.py): the thesis's orderings and classes, measured.

Every ordering of the thesis's Table 5 is asserted except "roughness highest for the rubble
piles": the office chair's Equation (7) roughness exceeds the rubble's (see the script's
docstring); what of that claim holds (the rubble rougher than the wall and the flat plane) is
asserted instead, with why no climbable rubble pile can close the gap (the bound of
:func:`test_no_climbable_pile_reaches_the_chairs_roughness`).
"""

import importlib.util
import math
from pathlib import Path

import pytest

from systems.terrain_categorizer import CategorizerConfig, TerrainThresholds

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "terrain_table.py"
SEEDS = 3  # object layouts averaged, as ``--seeds 0-2``


@pytest.fixture(scope="module")
def module():
    spec = importlib.util.spec_from_file_location("terrain_table", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def per_seed(module):
    """One :func:`measure` per layout seed 0..SEEDS-1, each a dict terrain -> row."""
    return [{r["terrain"]: r for r in module.measure(seed)} for seed in range(SEEDS)]


@pytest.fixture(scope="module")
def rows(module, per_seed):
    """The rows averaged over the seeds (as ``measure_mean(SEEDS)``)."""
    return {r["terrain"]: r for r in module.mean_rows([list(p.values()) for p in per_seed])}


def test_classes_match_the_thesis(rows):
    assert rows["flat plane"]["class"] == "open"
    assert rows["small rubble"]["class"] == "climbable"
    assert rows["wall"]["class"] == "non_climbable"
    assert rows["office chair"]["class"] == "non_climbable"
    assert rows["large rubble"]["class"] == "non_climbable"


def test_the_thesis_orderings_that_hold(module, rows):
    checks = dict(module.check_orderings(list(rows.values())))
    assert list(checks) == [
        "roughness highest for the rubble piles", "roughness lowest for the flat plane",
        "slope lowest for the flat plane", "slope highest for the wall and the chair",
        "flat plane = open", "small rubble = climbable", "wall = non-climbable",
        "office chair = non-climbable"]
    failing = {name for name, ok in checks.items() if not ok}
    assert failing <= {"roughness highest for the rubble piles"}, failing
    # What holds of the failing claim: both rubble piles are rougher than the wall and the
    # flat plane, by a wide margin.
    R = {t: r["roughness_R"] for t, r in rows.items()}
    for rubble in ("small rubble", "large rubble"):
        assert R[rubble] > 2.0 * R["wall"] > 2.0 * R["flat plane"]


def test_no_climbable_pile_reaches_the_chairs_roughness(per_seed):
    """Why the rubble was not made rougher to pass: Eq. (7)'s R of n voxels with heights in
    [0, h] is at most n h / 2 (the principal-axes plane misfits no more, in squares, than the
    horizontal plane through the centroid; Cauchy-Schwarz), so a pile still climbable (top
    below ``climb_height``) over the small rubble's scanned footprint stays far below the
    chair's R, for every layout."""
    h = TerrainThresholds().climb_height
    for seed, by in enumerate(per_seed):
        rubble, chair = by["small rubble"], by["office chair"]
        bound = rubble["n_voxels"] * h / 2
        assert rubble["class"] == "climbable" and rubble["roughness_R"] < bound, seed
        assert chair["roughness_R"] > 1.5 * bound, (seed, chair["roughness_R"], bound)
        # Like for like, per voxel, the chair is still the rougher.
        assert chair["mean_residual"] > 2.0 * rubble["mean_residual"], seed


def test_chairs_plane_is_the_scans_lateral_sheet(per_seed):
    """The rotating scan sees a cell through a +-10 deg wedge, so the chair's principal-axes
    plane is the vertical sheet along the view: its gradient is lateral (A), not the slope B
    the robot faces (the script's docstring: the chair's slope ordering is weaker than it
    looks). The wall's plane is its face, across the view."""
    for seed, by in enumerate(per_seed):
        chair, wall = by["office chair"], by["wall"]
        lateral = math.sqrt(max(chair["slope"] ** 2 - chair["slope_B"] ** 2, 0.0))
        assert lateral > 3.0 * abs(chair["slope_B"]), (seed, lateral, chair["slope_B"])
        wall_lateral = math.sqrt(max(wall["slope"] ** 2 - wall["slope_B"] ** 2, 0.0))
        assert abs(wall["slope_B"]) > 100.0 * wall_lateral, seed


def test_wall_is_steep_and_smooth_flat_plane_level_and_smooth(rows):
    wall, flat = rows["wall"], rows["flat plane"]
    # The cell is the wall's face: a vertical plane with millimetre residuals (the thesis's
    # "relatively high slope and low roughness").
    assert wall["tilt_deg"] > 89.0 and wall["slope"] > 50.0
    assert wall["mean_residual"] < 0.003
    assert flat["tilt_deg"] < 0.5 and abs(flat["slope_B"]) < 0.01
    assert flat["mean_residual"] < 0.0005
    # Small rubble: a low, uneven plane (centimetre residuals), well below the climbable tilt.
    rubble = rows["small rubble"]
    assert 1.0 < rubble["tilt_deg"] < 20.0 and rubble["mean_residual"] > 20 * flat["mean_residual"]
    # The chair's and the wall's planes are steeper than the large rubble's block faces.
    assert min(wall["tilt_deg"], rows["office chair"]["tilt_deg"]) > \
        rows["large rubble"]["tilt_deg"] + 1.0


def test_equation_6_as_printed_misfits_the_wall(module, per_seed):
    """The evidence for the principal-axes fit: regressing height on x, y (Eq. 6 as printed)
    leaves the wall's residuals tens of centimetres per voxel instead of about a millimetre."""
    principal = per_seed[0]  # module.measure(0) with the default (principal-axes) fit
    height = {r["terrain"]: r for r in module.measure(0, config=CategorizerConfig(
        plane_fit="height"))}
    assert height["wall"]["mean_residual"] > 0.1 > 30 * principal["wall"]["mean_residual"]
    assert height["wall"]["roughness_R"] > 10 * height["small rubble"]["roughness_R"]
    # On the near-horizontal terrains the two fits agree.
    assert height["flat plane"]["tilt_deg"] == pytest.approx(0.0, abs=0.1)
    assert principal["flat plane"]["tilt_deg"] == pytest.approx(0.0, abs=0.1)
    assert height["small rubble"]["tilt_deg"] == pytest.approx(
        principal["small rubble"]["tilt_deg"], abs=1.5)
    assert height["small rubble"]["roughness_R"] == pytest.approx(
        principal["small rubble"]["roughness_R"], rel=0.2)


def test_script_writes_the_tables(module, tmp_path):
    assert module.main(["--out", str(tmp_path), "--report", str(tmp_path / "t5.md")]) == 0
    report = (tmp_path / "t5.md").read_text()
    assert f"- command: `python scripts/terrain_table.py --out {tmp_path} --report " \
           f"{tmp_path / 't5.md'}`" in report
    assert "holds: slope highest for the wall and the chair [1/1]" in report
    lines = (tmp_path / "terrain_table.csv").read_text().splitlines()
    assert lines[0].split(",") == list(module.FIELDS)
    assert len(lines) == 1 + len(module.SCENES)
    md = (tmp_path / "terrain_table_vs_thesis.md").read_text()
    assert "holds: slope highest for the wall and the chair [1/1]" in md
    wall = next(line for line in lines if line.startswith("wall,")).split(",")
    assert math.isfinite(float(wall[1])) and wall[-1] == "non_climbable"
