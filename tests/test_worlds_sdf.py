"""The SDF generator: checked-in files up to date, worlds load into a plant, and the geometry of
each cell kind (measured through Drake's parser and SceneGraph, not read back from our text)."""

import math

import numpy as np
import pytest
from pydrake.geometry import Box, Cylinder, Role, Sphere
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

import worlds.sdf as sdf_module
from models import PACKAGE_XML
from worlds.cache import FileCache
from worlds.random_scene import random_world_spec
from worlds.sdf import (
    OBJECT_KINDS,
    AddWorld,
    WorldSdf,
    checked_in_sdf_path,
    object_model_name,
    parse_object_name,
    ramp_heading,
    world_sdf_path,
    write_world_sdf,
)
from worlds.spec import EAST, NAMED_WORLDS, SOUTH, WEST, load_world_spec, make_world_spec

# One cell of every kind in a 2-row room (row 0: objects, row 1: open floor), and a ramp.
GALLERY = make_world_spec(
    ["#################",
     "#1 r R c d v x h#",
     "#               #",
     "#. . . . . . . s#",
     "#################"],
    name="gallery")


def build(world, *, seed=0):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.005)
    models = AddWorld(plant, world, seed=seed)
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    return plant, scene_graph, models, diagram, context


def query_object(scene_graph, diagram, context):
    return scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))


def geometry_extent_z(inspector, query, geometry_id) -> tuple[float, float]:
    """(lowest, highest) world z of a box/cylinder/sphere geometry, from SceneGraph's pose."""
    shape = inspector.GetShape(geometry_id)
    X = query.GetPoseInWorld(geometry_id)
    R = X.rotation().matrix()
    if isinstance(shape, Box):
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
        hz = np.abs(R[2]) @ half
    elif isinstance(shape, Cylinder):
        axis = R[:, 2]
        hz = abs(axis[2]) * shape.length() / 2 + math.hypot(axis[0], axis[1]) * shape.radius()
    else:
        assert isinstance(shape, Sphere)
        hz = shape.radius()
    z = X.translation()[2]
    return z - hz, z + hz


def collision_ids(plant, scene_graph, model):
    inspector = scene_graph.model_inspector()
    out = []
    for body_index in plant.GetBodyIndices(model):
        out += plant.GetCollisionGeometriesForBody(plant.get_body(body_index))
    return inspector, out


# ---- checked-in files -------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMED_WORLDS)
def test_checked_in_sdf_equals_fresh_generation(name):
    """If this fails, run `python scripts/generate_worlds.py` and commit the SDF."""
    assert checked_in_sdf_path(name).read_text() == WorldSdf(load_world_spec(name), seed=0)


def test_generation_is_deterministic_and_seeded():
    spec = load_world_spec("world3")
    assert WorldSdf(spec, seed=5) == WorldSdf(spec, seed=5)
    a, b = WorldSdf(spec, seed=0), WorldSdf(spec, seed=1)
    assert a != b
    # Only the seeded objects differ: the structure model (floor, walls) is identical.
    structure = lambda text: text[text.index("<world"):text.index("</model>")]  # noqa
    assert structure(a) == structure(b)


def test_editing_one_cell_leaves_the_other_objects_unchanged():
    spec = load_world_spec("world3")
    assert spec.kind(0, 1) == "chair"
    plan = list(spec.plan)
    plan[1] = plan[1][:3] + "." + plan[1][4:]  # the chair at (0, 1) becomes open floor
    edited = spec.with_plan(plan)
    assert edited.kind(0, 1) == "open"
    a, b = WorldSdf(spec), WorldSdf(edited)
    block = lambda text, name: text[text.index(f'<model name="{name}">'):][:4000]  # noqa
    assert block(a, "small_rubble_r1_c4") == block(b, "small_rubble_r1_c4")
    assert 'name="chair_r0_c1"' in a and 'name="chair_r0_c1"' not in b


def test_bad_seed_is_a_clear_error():
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        WorldSdf(GALLERY, seed=-1)
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        world_sdf_path("world1", seed=1.5)


# ---- loading into a plant ---------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMED_WORLDS)
def test_named_world_loads_into_a_plant_and_finalizes(name):
    plant, scene_graph, models, _, _ = build(name)
    spec = load_world_spec(name)
    assert models.sdf_path == checked_in_sdf_path(name)
    assert plant.num_positions() == 0  # everything welded
    assert plant.GetModelInstanceName(models.structure) == name
    assert len(models.objects) == sum(spec.kind(*cell) in OBJECT_KINDS for cell in spec.cells())
    for (row, col), model in models.objects.items():
        name_ = plant.GetModelInstanceName(model)
        assert parse_object_name(name_) == (spec.kind(row, col), row, col)
        (body_index,) = plant.GetBodyIndices(model)
        assert plant.get_body(body_index).name() == name_
    # Every object is seen by the cameras (perception role, with a diffuse colour) exactly
    # where it collides: one visual per collision shape.
    inspector = scene_graph.model_inspector()
    for model in models.objects.values():
        (body_index,) = plant.GetBodyIndices(model)
        frame = plant.GetBodyFrameIdOrThrow(body_index)
        visual = inspector.GetGeometries(frame, Role.kPerception)
        collision = inspector.GetGeometries(frame, Role.kProximity)
        assert len(visual) == len(collision) > 0
        for g in visual:
            assert inspector.GetPerceptionProperties(g).HasProperty("phong", "diffuse")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_scene_loads_into_a_plant(seed):
    spec = random_world_spec(seed, n_robots=2)
    plant, _, models, _, _ = build(spec)
    assert models.sdf_path.exists() and models.spec == spec
    assert len(models.victims) == len(spec.victims) == 2
    assert len(models.decoys) == len(spec.decoys) == 1


def test_add_world_with_a_shared_parser_next_to_the_p3at():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.005)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    models = AddWorld(plant, "world3", parser=parser)
    robot = parser.AddModels(url="package://usar/p3at.sdf")[0]
    plant.Finalize()
    assert plant.num_positions(robot) > 0 and plant.num_positions(models.structure) == 0
    assert sorted(models.victims) == load_world_spec("world3").victims


def test_world_sdf_path_generates_once_into_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("USAR_CACHE_DIR", str(tmp_path))
    spec_file = tmp_path / "mine.yaml"
    GALLERY.save(spec_file)
    path = world_sdf_path(spec_file)
    assert path.parent == tmp_path / "worlds" and path.read_text() == WorldSdf(GALLERY)
    inode = path.stat().st_ino  # os.replace makes a new inode: the same one = not rewritten
    assert world_sdf_path(GALLERY) == path and path.stat().st_ino == inode
    assert world_sdf_path(GALLERY, seed=3) != path
    assert world_sdf_path("world2", seed=1).parent == tmp_path / "worlds"
    with pytest.raises(ValueError, match="expected one of world1, world2, world3, world4"):
        world_sdf_path("no_such_world")


def test_world_sdf_path_never_uses_a_planted_or_stale_file(tmp_path, monkeypatch):
    """A file under the cache's name with other bytes (planted before the first use, or changed
    after it) is replaced by the generated SDF before Drake would parse it."""
    monkeypatch.setenv("USAR_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(sdf_module, "SDF_CACHE", FileCache("worlds", suffix=".sdf"))
    path = world_sdf_path(GALLERY, seed=4)
    good = WorldSdf(GALLERY, seed=4)
    path.write_text("<sdf><!-- planted --></sdf>")  # changed after the first use
    assert world_sdf_path(GALLERY, seed=4) == path and path.read_text() == good
    # A new process (no memory of what it made) with a file planted before its first use.
    monkeypatch.setattr(sdf_module, "SDF_CACHE", FileCache("worlds", suffix=".sdf"))
    path.write_text("<sdf><!-- planted --></sdf>")
    assert world_sdf_path(GALLERY, seed=4) == path and path.read_text() == good


def test_write_world_sdf_is_atomic_and_complete(tmp_path):
    path = write_world_sdf(GALLERY, tmp_path / "g.sdf", seed=2)
    assert path.read_text() == WorldSdf(GALLERY, seed=2)
    assert [p.name for p in tmp_path.iterdir()] == ["g.sdf"]


def test_object_names_round_trip_and_reject_others():
    assert object_model_name("victim", 3, 4) == "victim_r3_c4"
    assert parse_object_name("decoy_r5_c1::crate") == ("decoy", 5, 1)
    assert parse_object_name("small_rubble_r12_c0") == ("small_rubble", 12, 0)
    assert parse_object_name("world3") is None and parse_object_name("robot1::chassis") is None
    assert parse_object_name("open_r1_c1") is None
    with pytest.raises(ValueError, match="expected one of small_rubble, large_rubble"):
        object_model_name("sofa", 0, 0)


# ---- geometry of each cell kind ---------------------------------------------------------------
@pytest.fixture(scope="module")
def gallery():
    plant, scene_graph, models, diagram, context = build(GALLERY, seed=0)
    return plant, scene_graph, models, query_object(scene_graph, diagram, context)


def object_heights(gallery, kind):
    plant, scene_graph, models, query = gallery
    (cell,) = models.objects_of_kind(kind)
    inspector, ids = collision_ids(plant, scene_graph, models.objects[cell])
    extents = np.array([geometry_extent_z(inspector, query, g) for g in ids])
    return cell, ids, extents


def test_small_rubble_is_a_low_pile_of_tilted_boxes(gallery):
    _, ids, extents = object_heights(gallery, "small_rubble")
    assert 6 <= len(ids) <= 8
    assert extents[:, 1].max() <= 0.06 + 1e-4  # climbable: below the 0.10 m chassis clearance
    assert extents[:, 1].max() >= 0.03
    assert extents[:, 0].min() < 0  # sunk into the floor: no gaps under the pieces


def test_large_rubble_is_too_high_to_climb(gallery):
    _, ids, extents = object_heights(gallery, "large_rubble")
    assert 0.30 <= extents[:, 1].max() <= 0.50 + 1e-4
    # Every piece is taller than the P3AT's wheel radius (0.11 m): no step a wheel rolls onto.
    assert (extents[:, 1] > 0.14).all()


@pytest.mark.parametrize("kind,low,high", [("chair", 0.85, 0.95), ("desk", 0.70, 0.75),
                                           ("victim", 0.15, 0.17), ("decoy", 0.17, 0.21)])
def test_furniture_and_figure_heights(gallery, kind, low, high):
    _, _, extents = object_heights(gallery, kind)
    assert low <= extents[:, 1].max() <= high
    assert extents[:, 0].min() >= -1e-6  # standing on the floor, not sunk into it


@pytest.mark.parametrize("kind", ["small_rubble", "large_rubble", "chair", "desk", "victim",
                                  "decoy"])
def test_objects_stay_inside_their_cell(gallery, kind):
    plant, scene_graph, models, query = gallery
    (cell,) = models.objects_of_kind(kind)
    inspector, ids = collision_ids(plant, scene_graph, models.objects[cell])
    cx, cy = GALLERY.cell_center(*cell)
    half = GALLERY.cell_size / 2 - 0.015  # inside the walls
    for g in ids:
        shape, X = inspector.GetShape(g), query.GetPoseInWorld(g)
        if isinstance(shape, Box):
            corners = np.array([[sx * shape.width(), sy * shape.depth(), sz * shape.height()]
                                for sx in (-.5, .5) for sy in (-.5, .5) for sz in (-.5, .5)])
            points = (X.rotation().matrix() @ corners.T).T + X.translation()
        else:
            r = shape.radius()
            points = X.translation()[None, :] + np.array([[r, r, 0], [-r, -r, 0]])
        assert (np.abs(points[:, 0] - cx) <= half + 1e-6).all(), inspector.GetName(g)
        assert (np.abs(points[:, 1] - cy) <= half + 1e-6).all(), inspector.GetName(g)


def signed_distance(query, inspector, xyz, prefix):
    """Signed distance from a point to the nearest collision geometry whose name has prefix."""
    results = query.ComputeSignedDistanceToPoint(np.asarray(xyz, float), threshold=1.0)
    values = [r.distance for r in results if inspector.GetName(r.id_G).startswith(prefix)]
    return min(values) if values else math.inf


def test_floor_has_tiles_except_at_holes_and_a_pit_below(gallery):
    plant, scene_graph, models, query = gallery
    inspector = scene_graph.model_inspector()
    x, y = GALLERY.cell_center(0, 0)
    assert signed_distance(query, inspector, (x, y, 0.01), "gallery::floor_") == \
        pytest.approx(0.01, abs=1e-9)
    hx, hy = GALLERY.cell_center(*GALLERY.cells_of_kind("hole")[0])
    # Inside the hole, 0.1 m down: no tile there; the nearest floor is the side of a neighbour tile
    # (0.3 m away) or the walls; the pit bottom is 0.3 m below.
    assert signed_distance(query, inspector, (hx, hy, -0.1), "gallery::floor_") > 0.29
    assert signed_distance(query, inspector, (hx, hy, -0.1), "gallery::pit_bottom") == \
        pytest.approx(0.30, abs=1e-9)


def test_ramp_descends_into_its_walled_side(gallery):
    plant, scene_graph, models, query = gallery
    inspector = scene_graph.model_inspector()
    (ramp,) = GALLERY.cells_of_kind("ramp")
    assert ramp_heading(GALLERY, *ramp) == EAST  # east wall; the open west side is the top
    x, y = GALLERY.cell_center(*ramp)
    cs = GALLERY.cell_size
    name = f"gallery::ramp_r{ramp[0]}_c{ramp[1]}"
    slope = 0.15 / cs
    for dx in (-0.2, 0.0, 0.2):
        surface = -0.075 - slope * dx
        above = signed_distance(query, inspector, (x + dx, y, surface + 0.02), name)
        assert above == pytest.approx(0.02 * math.cos(math.atan(slope)), abs=1e-4)
        assert signed_distance(query, inspector, (x + dx, y, surface - 0.01), name) < 0


def test_ramp_heading_rules():
    spec = make_world_spec(["#####", "#1 s#", "#   #", "#. s#", "#####"], name="ramps")
    assert ramp_heading(spec, 0, 1) == EAST  # walls east and north; west is open -> east
    assert ramp_heading(spec, 1, 1) == EAST  # walls east and south; west is open -> east
    spec = make_world_spec(["#####", "#1 .#", "#   #", "#s .#", "#####"], name="ramps")
    assert ramp_heading(spec, 1, 0) == WEST  # walls west and south; east is open -> west
    spec = make_world_spec(["#####", "#1 .#", "#   #", "#. s#", "### #", "#. .#", "#####"],
                           name="ramps")
    assert ramp_heading(spec, 1, 1) == EAST  # the first walled side with an open opposite
    spec = make_world_spec(["###", "#1#", "# #", "#s#", "###"], name="ramps")
    assert ramp_heading(spec, 1, 0) == SOUTH  # east and west walled opposite each other


def test_walls_posts_and_friction(gallery):
    plant, scene_graph, models, query = gallery
    inspector = scene_graph.model_inspector()
    mu = {}
    for g in inspector.GetAllGeometryIds(Role.kProximity):
        name = inspector.GetName(g)
        friction = inspector.GetProximityProperties(g).GetProperty("material", "coulomb_friction")
        mu[name] = friction.dynamic_friction()
    floors = [v for k, v in mu.items() if k.startswith(("gallery::floor_", "gallery::ramp_"))]
    assert len(floors) >= 2 and all(v == 1.0 for v in floors)
    assert all(v == 0.1 for k, v in mu.items() if k.startswith(("gallery::wall_", "gallery::post_")))
    assert all(v == 1.0 for k, v in mu.items() if k.startswith("small_rubble_"))
    assert all(v == 0.1 for k, v in mu.items()
               if k.startswith(("large_rubble_", "chair_", "desk_", "victim_", "decoy_")))
    # A wall stands between cells (0, 0) and the border: a point just inside the west wall.
    x0 = 0.0
    assert signed_distance(query, inspector, (x0, 0.9, 0.5), "gallery::wall_") < 0
    # The door-less room interior at mid height is free.
    x, y = GALLERY.cell_center(1, 3)
    assert signed_distance(query, inspector, (x, y, 0.5), "gallery::wall_") > 0.25


@pytest.mark.parametrize("char,low,high", [("r", 0.03, 0.06), ("R", 0.30, 0.50)])
def test_rubble_heights_hold_for_many_piles(char, low, high):
    """40 piles of one kind (40 independent draws) in one plant: every pile within its bounds."""
    rows = ["#" * 21] + sum(([f"#1 {' '.join(char * 9)}#" if r == 0 else
                              f"#{' '.join(char * 10)}#", "#" + " " * 19 + "#"]
                             for r in range(4)), [])[:-1] + ["#" * 21]
    spec = make_world_spec(rows, name="piles")
    plant, scene_graph, models, diagram, context = build(spec, seed=11)
    query = query_object(scene_graph, diagram, context)
    assert len(models.objects) == 39
    for model in models.objects.values():
        inspector, ids = collision_ids(plant, scene_graph, model)
        top = max(geometry_extent_z(inspector, query, g)[1] for g in ids)
        assert low <= top <= high + 1e-4, plant.GetModelInstanceName(model)
