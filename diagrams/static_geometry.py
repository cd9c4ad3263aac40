"""Anchoring the geometry of the static world structure (a 2-4x speed-up on large worlds).

Drake registers the geometry of a ``<static>`` SDF model on its links' frames, which SceneGraph
treats as *dynamic*: every plant step re-poses all of them (visual tiles included) and
self-collides them in the broadphase. Measured here, one robot on the Figure 13 corridor
(~400 wall boxes, ~300 floor tiles) ran at a real-time factor of ~8 at a 5 ms step; anchored,
~30. :func:`AnchorStaticGeometry` moves every geometry of the given world-welded bodies onto the
world body (anchored geometry: same shape, pose in the world, name ``anchored::<original name>``
and the same proximity, illustration and perception properties, render labels included) and
removes the original. The bodies themselves stay in the plant (without geometry).

Rendering: the range scanners and the victim sensor render 1 x 100 and 32 x 32 images, whose
cost is per geometry, not per pixel (a World 4 scan: 0.29 s with its 403 perception geometries,
0.07 s in an empty room with 34). So the *perception* role of the anchored boxes (walls, floor
tiles, rubble, furniture: not the victims and decoys, whose parts the victim sensor tells apart
by render label) goes to one triangle mesh per set of renderers that see it, written once as an
OBJ file into the per-user cache folder, named by its content (``merge_perception``,
:mod:`worlds.cache`); the boxes keep their proximity and illustration roles, so contact and
Meshcat are unchanged. The depth images are the same (a box is 12 triangles either way).

Consequence for contact queries: a contact with a wall or the floor reports the *world* body; the
returned map (anchored GeometryId -> original BodyIndex, kept as
``RescueDiagram.anchored_geometry_bodies``) says which world body the geometry belonged to.
Objects (rubble, furniture, victims, decoys) are left on their own bodies by the builder.
"""

from pathlib import Path

import numpy as np
from pydrake.geometry import Box, GeometryInstance, Mesh, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant

from worlds.cache import FileCache
from worlds.geometry_names import victim_part_of

ANCHORED_PREFIX = "anchored::"
MERGED_PERCEPTION_NAME = ANCHORED_PREFIX + "merged_perception_{}"
# The merged perception meshes (worlds.cache: the per-user cache folder's "meshes").
MESH_CACHE = FileCache("meshes", suffix=".obj")
# Corners of the unit box (signs) and its 12 triangles, counter-clockwise seen from outside.
_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
_TRIANGLES = ((0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
              (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3))


def _perception_key(props) -> tuple:
    """What decides which renderers see a geometry (its label and colour do not matter to the
    depth images, and the victim sensor ignores every label but the victims' and decoys')."""
    if props.HasProperty("renderer", "accepting"):
        return tuple(sorted(props.GetProperty("renderer", "accepting")))
    return ()


def boxes_obj(boxes) -> str:
    """OBJ text of the boxes [(X_WG, size)] as one triangle mesh in the world frame."""
    lines, base, nbase = ["# merged perception boxes (diagrams.static_geometry)"], 1, 1
    for X_WG, size in boxes:
        corners = X_WG.multiply((_CORNERS * (np.asarray(size) / 2)).T).T
        lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in corners]
        for t, (a, b, c) in enumerate(_TRIANGLES):  # one flat normal per triangle
            n = np.cross(corners[b] - corners[a], corners[c] - corners[a])
            n = n / max(float(np.linalg.norm(n)), 1e-12)
            lines.append(f"vn {n[0]:.6g} {n[1]:.6g} {n[2]:.6g}")
            i = nbase + t
            lines.append(f"f {a + base}//{i} {b + base}//{i} {c + base}//{i}")
        base += 8
        nbase += len(_TRIANGLES)
    return "\n".join(lines) + "\n"


def _cached_obj(text: str) -> Path:
    """The OBJ file holding ``text`` in the mesh cache (:data:`MESH_CACHE`: named by content
    hash, checked on every use, written atomically, size-bounded)."""
    return MESH_CACHE.path_for("merged_perception", text)


def _welded_pose(plant: MultibodyPlant, body) -> RigidTransform:
    """X_WB of a body welded directly to the world (before Finalize)."""
    for index in plant.GetJointIndices(body.model_instance()):
        joint = plant.get_joint(index)
        if joint.child_body().index() == body.index() and joint.type_name() == "weld" \
                and joint.parent_body().index() == plant.world_body().index():
            X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
            X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
            return X_PF @ joint.X_FM() @ X_CM.inverse()
    raise ValueError(f"body {body.scoped_name()} is not welded directly to the world; only "
                     "static world geometry can be anchored")


def AnchorStaticGeometry(plant: MultibodyPlant, scene_graph: SceneGraph,
                         model_instances, *, merge_perception: bool = True) -> dict:
    """Moves every geometry of the (world-welded) bodies of ``model_instances`` to the world
    body, with the perception role of its boxes (victims and decoys aside) in merged meshes
    unless ``merge_perception`` is False (see the module docstring). Call before
    ``plant.Finalize()``. Returns {anchored collision GeometryId: original BodyIndex}."""
    if plant.is_finalized():
        raise ValueError("AnchorStaticGeometry must be called before plant.Finalize()")
    inspector = scene_graph.model_inspector()
    source_id = plant.get_source_id()
    world = plant.world_body()
    out = {}
    merged: dict[tuple, tuple] = {}  # perception key -> (properties, [(X_WG, size)])
    for instance in model_instances:
        for body_index in plant.GetBodyIndices(instance):
            body = plant.get_body(body_index)
            frame_id = plant.GetBodyFrameIdIfExists(body_index)
            if frame_id is None:
                continue
            geometries = inspector.GetGeometries(frame_id)
            if not geometries:
                continue
            X_WB = _welded_pose(plant, body)
            for gid in geometries:
                X_WG = X_WB @ inspector.GetPoseInFrame(gid)
                shape, name = inspector.GetShape(gid), ANCHORED_PREFIX + inspector.GetName(gid)
                proximity = inspector.GetProximityProperties(gid)
                illustration = inspector.GetIllustrationProperties(gid)
                perception = inspector.GetPerceptionProperties(gid)
                if merge_perception and perception is not None and isinstance(shape, Box) \
                        and victim_part_of(name) is None:
                    key = _perception_key(perception)
                    merged.setdefault(key, (type(perception)(perception), []))[1].append(
                        (X_WG, np.array(shape.size(), dtype=float)))  # (a copy: the shape
                    # is freed with its geometry below)
                    perception = None
                if proximity is not None:
                    new_id = plant.RegisterCollisionGeometry(world, X_WG, shape, name,
                                                             type(proximity)(proximity))
                    out[new_id] = body_index
                if illustration is not None or perception is not None:
                    instance_g = GeometryInstance(X_WG, shape, name + "::visual"
                                                  if proximity is not None else name)
                    if illustration is not None:
                        instance_g.set_illustration_properties(type(illustration)(illustration))
                    if perception is not None:
                        instance_g.set_perception_properties(type(perception)(perception))
                    plant.RegisterVisualGeometry(world, instance_g)
                scene_graph.RemoveGeometry(source_id, gid)
    for k, (perception, boxes) in enumerate(merged.values()):
        mesh = Mesh(str(_cached_obj(boxes_obj(boxes))))
        instance_g = GeometryInstance(RigidTransform(), mesh, MERGED_PERCEPTION_NAME.format(k))
        instance_g.set_perception_properties(perception)
        plant.RegisterVisualGeometry(world, instance_g)
    return out


__all__ = ["ANCHORED_PREFIX", "AnchorStaticGeometry", "MERGED_PERCEPTION_NAME", "boxes_obj"]
