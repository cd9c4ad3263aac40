"""Sensors benchmark: wall time of one full rotating scan (4 scanners x 20 steps) and friends.

* ``scan_render_wall_s``: one rotating scan in World 3 with the robot posed kinematically: 80
  depth-strip renders, range conversion and assembly (mean of ``repeats`` scans after a warm-up);
* ``categorize_wall_s``: the terrain categorization of that scan;
* ``victim_update_wall_s``: one victim-sensor update (label renders, and a depth render for each
  view showing a victim or decoy; 32 x 32 traces);
* ``scan_primitive_wall_s`` / ``scan_primitive_sim_s``: the whole SCAN primitive through the
  physics, renders included (one P3AT at World 3's robot-1 start, scripts/depth_profile.py's
  diagram), of which the sweep (``scan_sweep_sim_s``) is what the thesis timed at about 10 s.
"""

import math
import pathlib
import time

import numpy as np

from scripts import depth_profile
from systems.terrain_categorizer import CategorizerConfig, TerrainThresholds, categorize_scan
from systems.victim_sensor import AddVictimSensor

from ._compat import KinematicScanRig


def _add_victim_sensor(builder, plant, scene_graph, robot, renderer):
    return AddVictimSensor(builder=builder, plant=plant, scene_graph=scene_graph,
                           model_instance=robot, renderer_name=renderer)


def run(out_dir: pathlib.Path, *, repeats: int = 5) -> dict:
    rig = KinematicScanRig("world3", add_systems=_add_victim_sensor)
    spec = rig.spec
    start = spec.starts[1]
    rig.scan(start)  # warm-up (first render allocates the VTK pipeline)
    t0 = time.perf_counter()
    for k in range(repeats):
        scan = rig.scan(start, heading=k * math.pi / 2)
    scan_wall = (time.perf_counter() - t0) / repeats
    config = CategorizerConfig(cell_size=spec.cell_size, num_rows=spec.height)
    t0 = time.perf_counter()
    for _ in range(repeats):
        categorize_scan(scan, rig.mounts, config, TerrainThresholds())
    categorize_wall = (time.perf_counter() - t0) / repeats
    _, victim = rig.extra
    vctx = victim.GetMyMutableContextFromRoot(rig.context)
    victim.GetInputPort("ins_pose").FixValue(vctx, np.zeros(6))
    victim.ExecuteForcedEvents(vctx)
    t0 = time.perf_counter()
    for k in range(repeats):
        x, y = spec.cell_center(*start)
        rig.place(x, y, k * 0.3)
        victim.ExecuteForcedEvents(vctx)
    victim_wall = (time.perf_counter() - t0) / repeats

    diagram, handles = depth_profile.MakeScanDiagram(spec=spec, heading_yaw=0.0)
    physics_scan, status, primitive_wall = depth_profile.RunScan(diagram, handles)
    return {
        "world": spec.name,
        "scan_render_wall_s": round(scan_wall, 4),
        "strip_renders_per_scan": int(4 * scan.ranges.shape[1]),
        "categorize_wall_s": round(categorize_wall, 4),
        "victim_update_wall_s": round(victim_wall, 4),
        "scan_primitive_wall_s": round(primitive_wall, 3),
        "scan_primitive_sim_s": round(float(status[2]), 3),
        "scan_sweep_sim_s": round(float(physics_scan.duration), 3),
    }
