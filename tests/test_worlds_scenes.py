"""Held-out 3D scenes named by a seed: deterministic specs in the stated size range with every
object kind, the ``scene:<seed>`` world name resolved to a cached spec file, and the SDF made at
run time deterministic and loadable into a plant."""

from collections import Counter

import pytest
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from diagrams.cli import world_name
from diagrams.rescue import resolve_world
from worlds.scenes import (HEIGHTS, SCENE_ROBOTS, WIDTHS, scene_names, scene_seed, scene_spec,
                           scene_spec_path)
from worlds.sdf import AddWorld, WorldSdf, world_sdf_path
from worlds.spec import load_world_spec

SEEDS = range(40)


@pytest.fixture(scope="module")
def specs():
    return [scene_spec(s) for s in SEEDS]


def test_scenes_are_deterministic_and_distinct(specs):
    assert scene_spec(7) == specs[7] and scene_spec(7).to_yaml() == specs[7].to_yaml()
    assert len({s.plan for s in specs}) == len(specs)
    assert [s.name for s in specs[:2]] == ["scene_0", "scene_1"]


def test_scenes_span_the_sizes_and_hold_every_kind(specs):
    sizes = {(s.width, s.height) for s in specs}
    assert all(WIDTHS[0] <= w <= WIDTHS[1] and HEIGHTS[0] <= h <= HEIGHTS[1] for w, h in sizes)
    assert {w for w, _ in sizes} == set(range(WIDTHS[0], WIDTHS[1] + 1))
    assert len({h for _, h in sizes}) >= 6
    for s in specs:
        kinds = Counter(s.kind(r, c) for r, c in s.cells())
        assert len(s.starts) == SCENE_ROBOTS
        assert kinds["victim"] >= 2 and kinds["decoy"] >= 1 and kinds["ramp"] == 1
        for kind in ("small_rubble", "large_rubble", "chair", "desk", "hole"):
            assert kinds[kind] >= 1, (s.name, kind)
        interior_walls = len(s.wall_edges()) - 2 * (s.width + s.height)
        assert interior_walls > 0  # rooms with doors, not one hall
    # Bigger scenes have more victims.
    big = max(specs, key=lambda s: s.num_cells)
    small = min(specs, key=lambda s: s.num_cells)
    assert len(big.victims) > len(small.victims)


def test_scene_world_name_resolves_to_a_cached_spec(tmp_path, monkeypatch):
    monkeypatch.setenv("USAR_CACHE_DIR", str(tmp_path))
    path = resolve_world("scene:5")
    assert path == scene_spec_path(5) and path.parent == tmp_path / "scenes"
    assert load_world_spec(path).to_yaml() == scene_spec(5).to_yaml()
    assert world_name("scene:5") == "scene:5"
    assert scene_seed("scene:12") == 12 and scene_seed("world3") is None
    assert scene_names([0, 3]) == ["scene:0", "scene:3"]
    for bad in ("scene:x", "scene:-1", "scene:"):
        with pytest.raises(ValueError, match="scene:<seed>"):
            scene_seed(bad)
    with pytest.raises(ValueError, match="non-negative"):
        scene_spec(-2)


def test_scene_sdf_is_deterministic_and_loads(tmp_path, monkeypatch):
    monkeypatch.setenv("USAR_CACHE_DIR", str(tmp_path))
    spec = scene_spec(3)
    assert WorldSdf(spec) == WorldSdf(scene_spec(3))
    sdf = world_sdf_path(resolve_world("scene:3"))
    assert sdf.read_text() == WorldSdf(spec)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.01)
    models = AddWorld(plant, resolve_world("scene:3"))
    plant.Finalize()
    assert sorted(models.victims) == spec.victims and sorted(models.decoys) == spec.decoys
    assert len(models.objects) == sum(1 for r, c in spec.cells()
                                      if spec.kind(r, c) not in ("open", "hole", "ramp"))
