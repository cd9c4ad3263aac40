"""Held-out 3D scenes named by a seed: ``scene:17`` is a random rescue scene any script can run.

:func:`scene_spec` turns a scene seed into a :class:`~worlds.spec.WorldSpec` of
:func:`worlds.random_scene.random_world_spec`: its size is drawn from the seed (``W`` in
:data:`WIDTHS`, ``H`` in :data:`HEIGHTS`, so 9 x 9 to 12 x 16 cells), its victims and decoys
grow with its area (about World 3's and World 4's share), and it has rooms with doors, small and
large rubble, chairs, desks, holes and a ramp at the generator's default densities, and
:data:`SCENE_ROBOTS` starts (so one robot and a team of three run on the same scene, robot 1 on
the same start cell). The plan seeds (:data:`SEED_BASE` + seed) are disjoint from the training
maps' (0, 1, ...) and from the cell-level held-out maps' (``experiments.HELD_OUT_SEED`` on).

A world name ``scene:<seed>`` (:func:`scene_seed` parses it) is accepted wherever a world is
(``--world scene:17``; :func:`diagrams.rescue.resolve_world`): :func:`scene_spec_path` writes the
spec's YAML into the per-user cache (:class:`worlds.cache.FileCache`, folder ``scenes``, named by
its content hash) and the SDF is generated from it at run time like any spec file's
(:func:`worlds.sdf.world_sdf_path`). Generation is deterministic: the same seed gives the same
bytes on every machine, so a worker of a cluster regenerates the file it needs.

    spec = scene_spec(17)                   # a WorldSpec named scene_17
    path = scene_spec_path(17)              # its YAML in the cache (load_world_spec(path) == spec)
    scene_names([0, 1, 2])                  # ["scene:0", "scene:1", "scene:2"]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from worlds.cache import FileCache
from worlds.random_scene import random_world_spec
from worlds.spec import WorldSpec

SCENE_PREFIX = "scene:"
SEED_BASE = 2_000_000  # plan seed of scene 0 (training maps use 0.., cell-level held-out 1e6..)
WIDTHS = (9, 12)  # cells, inclusive range of a scene's width W
HEIGHTS = (9, 16)  # cells, inclusive range of a scene's height H
SCENE_ROBOTS = 3  # robot starts of every scene
CELLS_PER_VICTIM = 36  # World 3: 81 cells, 3 victims; World 4: 108 cells, 3 victims
CELLS_PER_DECOY = 72
SCENE_CACHE = FileCache("scenes", suffix=".yaml")


def scene_seed(world: str) -> int | None:
    """The seed of a world name ``scene:<seed>`` (a non-negative integer), None for any other
    name; ValueError for a ``scene:`` name whose seed is not one."""
    text = str(world)
    if not text.startswith(SCENE_PREFIX):
        return None
    seed = text[len(SCENE_PREFIX):]
    if not seed.isdigit():
        raise ValueError(f"bad scene name {text!r}: expected {SCENE_PREFIX}<seed>, the seed a "
                         "non-negative integer (e.g. scene:17)")
    return int(seed)


def scene_size(seed: int) -> tuple[int, int]:
    """(width, height) in cells of scene ``seed``."""
    rng = np.random.default_rng([SEED_BASE, int(seed)])
    return (int(rng.integers(WIDTHS[0], WIDTHS[1] + 1)),
            int(rng.integers(HEIGHTS[0], HEIGHTS[1] + 1)))


def scene_spec(seed: int) -> WorldSpec:
    """The spec of scene ``seed`` (see the module docstring), named ``scene_<seed>``."""
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"a scene seed must be a non-negative integer, got {seed!r}")
    width, height = scene_size(seed)
    cells = width * height
    return random_world_spec(SEED_BASE + int(seed), width=width, height=height,
                             n_robots=SCENE_ROBOTS,
                             victims=max(2, round(cells / CELLS_PER_VICTIM)),
                             decoys=max(1, round(cells / CELLS_PER_DECOY)),
                             name=f"scene_{int(seed)}")


def scene_spec_path(seed: int) -> Path:
    """The YAML file of scene ``seed`` in the cache (written when missing or changed)."""
    spec = scene_spec(seed)
    return SCENE_CACHE.path_for(spec.name, spec.to_yaml())


def scene_names(seeds) -> list[str]:
    """The world names ``scene:<seed>`` of ``seeds``."""
    return [f"{SCENE_PREFIX}{int(s)}" for s in seeds]


__all__ = ["HEIGHTS", "SCENE_PREFIX", "SCENE_ROBOTS", "SEED_BASE", "WIDTHS", "scene_names",
           "scene_seed", "scene_size", "scene_spec", "scene_spec_path"]
