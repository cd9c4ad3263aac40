"""Figure 11: the depth image of a rotating scan in front of a pillar-like obstacle.

Builds the mission physics for one P3AT (MultibodyPlant + SceneGraph, the world's SDF, the
robot's GroundTruth/Ins/MoveController/WheelDrive from ``diagrams.robot``, its four range
scanners and ScanAssembler), commands the move controller's SCAN primitive and simulates until it
is done. The default world is a 3 m room of 0.2 m cells with a free-standing 0.2 m square pillar
(a walled void cell) 1.2 m ahead of robot 1; ``--world`` takes any world spec (robot 1 scans at
its start, facing ``--heading``). Writes to DIR:

* ``depth_image.csv``: the 100 x 20 range image of the chosen scanner (row 0 = top ray, column 0
  = the -9.5 deg step; ``inf`` = no return within the maximum range);
* ``depth_image.png``: the image coloured like the thesis's Figure 11b (near = red, far and no
  return = blue);
* ``point_cloud.csv``: every return of all four scanners as world-frame points through the INS
  pose of its capture (x, y, z in m, scanner, step, ray);
* ``depth_profile.json``: the scan's simulated duration, the capture poses, settings.

Usage:
    python scripts/depth_profile.py --out DIR [--world W] [--heading east] [--direction front]
"""

from __future__ import annotations

import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from diagrams.cli import REQUIRED, common, make_parser, user_errors
from diagrams.preflight import check_outputs
from diagrams.rescue import resolve_world
from diagrams.robot import AddP3at, AddRobotSystems
from diagrams.static_geometry import AnchorStaticGeometry
from fileio import atomic_path, open_atomic, write_text
from models import PACKAGE_XML
from models.p3at import SCANNER_DIRECTIONS
from systems.ins import InsConfig
from systems.move_controller_config import MoveControllerConfig
from systems.primitives import Primitive, Status, command
from systems.range_scanner import AddSensorRenderers, RangeScannerConfig, scanner_mounts
from systems.scan_assembler import AddRotatingScan
from systems.scan_points import scan_points
from systems.wheel_sensors import WheelSensorsConfig
from worlds.headings import HEADINGS
from worlds.sdf import AddWorld
from worlds.spec import WorldSpec, load_world_spec, parse_world_spec

FORMAT_VERSION = 1


def pillar_world(cell_size: float = 0.2, width: int = 15, height: int = 7,
                 pillar: tuple[int, int] = (3, 8), start: tuple[int, int] = (3, 2)) -> WorldSpec:
    """A closed room with one walled void cell (a free-standing square pillar)."""
    W, H = 2 * width + 1, 2 * height + 1
    grid = [[" "] * W for _ in range(H)]
    for r in range(H):
        for c in range(W):
            if r in (0, H - 1) or c in (0, W - 1):
                grid[r][c] = "#"
            elif r % 2 == 1 and c % 2 == 1:
                grid[r][c] = "."
    pr, pc = 2 * pillar[0] + 1, 2 * pillar[1] + 1
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            grid[pr + dr][pc + dc] = "#"
    grid[pr][pc] = " "
    grid[2 * start[0] + 1][2 * start[1] + 1] = "1"
    plan = "\n".join("  " + "".join(row) for row in grid)
    return parse_world_spec(f"name: pillar_room\ncell_size: {cell_size}\nwall_height: 1.0\n"
                            f"floor: |\n{plan}\n", source="<pillar world>")


def MakeScanDiagram(*, spec: WorldSpec, heading_yaw: float, seed: int = 0,
                    scanner: RangeScannerConfig | None = None, plant_time_step: float = 0.005,
                    cell: tuple[int, int] | None = None):
    """One P3AT at the centre of ``cell`` (default: robot 1's start) with the mission physics,
    controller and the rotating scan.

    Returns (diagram, handles) with handles ``plant``, ``robot`` (RobotSystems), ``assembler``,
    ``mounts``."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=plant_time_step, discrete_contact_approximation="lagged"),
        builder)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    world = AddWorld(plant, spec, seed=seed, parser=parser)
    # As the mission builder does: the static world on the world body (a 2-4x physics speed-up).
    AnchorStaticGeometry(plant, scene_graph, [world.structure, *world.objects.values()])
    x, y = spec.cell_center(*(spec.starts[1] if cell is None else cell))
    instance = AddP3at(plant, name="robot1", x=x, y=y, yaw=heading_yaw, parser=parser)
    plant.Finalize()
    robot = AddRobotSystems(builder, plant, name="robot1", model_instance=instance,
                            cell_size=spec.cell_size, seed=seed, stream=1,
                            ins_config=InsConfig(), wheel_sensors_config=WheelSensorsConfig(),
                            move_config=MoveControllerConfig(), export=False)
    (renderer,) = AddSensorRenderers(plant=plant, scene_graph=scene_graph, robots=[instance])
    _, assembler = AddRotatingScan(
        builder=builder, plant=plant, scene_graph=scene_graph, model_instance=instance,
        renderer_name=renderer, scan_capture_port=robot.move_controller.GetOutputPort(
            "scan_capture"), ins_pose_port=robot.ins.GetOutputPort("ins_pose"),
        scanner=scanner, seed=seed, stream=1)
    diagram = builder.Build()
    return diagram, {"plant": plant, "robot": robot, "assembler": assembler,
                     "mounts": scanner_mounts(plant, instance)}


def RunScan(diagram, handles, *, timeout: float = 60.0):
    """Simulates a SCAN primitive to completion; returns (DepthScan, status, wall time)."""
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    move = handles["robot"].move_controller
    move_context = move.GetMyMutableContextFromRoot(context)
    move.GetInputPort("command").FixValue(move_context, command(Primitive.SCAN, 1))
    status_port = move.GetOutputPort("status")
    start = time.perf_counter()
    simulator.AdvanceTo(1.0)
    while status_port.Eval(move_context)[0] == Status.BUSY and context.get_time() < timeout:
        simulator.AdvanceTo(context.get_time() + 0.5)
    status = np.array(status_port.Eval(move_context))
    if status[0] != Status.DONE:
        raise RuntimeError(f"the SCAN primitive did not finish within {timeout} s of simulated "
                           f"time (status {status})")
    simulator.AdvanceTo(context.get_time() + 0.05)
    assembler = handles["assembler"]
    scan = assembler.GetOutputPort("depth_scan").Eval(assembler.GetMyContextFromRoot(context))
    return scan, status, time.perf_counter() - start


def write_png(path: Path, image: np.ndarray, max_range: float, title: str) -> None:
    shown = np.where(np.isfinite(image) & (image > 0), image, max_range)
    fig = Figure(figsize=(4.0, 6.0))  # no pyplot: no backend, no global figure registry
    ax = fig.subplots()
    im = ax.imshow(shown, cmap="jet_r", vmin=0.0, vmax=max_range, aspect="auto",
                   interpolation="nearest", extent=(-10.0, 10.0, 100, 0))
    ax.set_xlabel("scan step (deg from the cell heading)")
    ax.set_ylabel("ray (0 = top, +60 deg; 99 = bottom, -60 deg)")
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, label="range (m); no return = max range")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)


@user_errors
def main(argv=None) -> int:
    parser = make_parser(__doc__, parents=[common(
        out=REQUIRED, world=None, seed=0,
        helps={"--world": "world name or world-spec file (default: the pillar room)",
               "--seed": "noise and layout seed"})])
    parser.add_argument("--heading", default="east", choices=HEADINGS,
                        help="direction robot 1 faces while scanning")
    parser.add_argument("--direction", default="front", choices=SCANNER_DIRECTIONS,
                        help="scanner whose image is written")
    args = parser.parse_args(argv)
    check_outputs(args)
    spec = pillar_world() if args.world is None else load_world_spec(resolve_world(args.world))
    yaw = HEADINGS.index(args.heading) * math.pi / 2
    yaw = math.atan2(math.sin(yaw), math.cos(yaw))
    args.out.mkdir(parents=True, exist_ok=True)
    scanner = RangeScannerConfig()
    diagram, handles = MakeScanDiagram(spec=spec, heading_yaw=yaw, seed=args.seed,
                                       scanner=scanner)
    scan, status, wall = RunScan(diagram, handles)
    image = scan.depth_image(args.direction)
    with atomic_path(args.out / "depth_image.csv") as tmp:
        np.savetxt(tmp, image, delimiter=",", fmt="%.5f")
    write_png(args.out / "depth_image.png", image, scanner.max_range,
              f"{spec.name}: {args.direction} scanner, {scan.ranges.shape[1]} steps x "
              f"{scan.ranges.shape[2]} rays")
    pts = scan_points(scan, handles["mounts"], scanner=scanner)
    P, ok = pts.points, pts.finite
    with open_atomic(args.out / "point_cloud.csv", newline="") as f:
        w = csv.writer(f)
        w.writerow(["x", "y", "z", "scanner", "step", "ray"])
        rays = np.tile(np.arange(scanner.num_rays), len(P) // scanner.num_rays)
        for i in np.flatnonzero(ok):
            w.writerow([f"{P[i, 0]:.4f}", f"{P[i, 1]:.4f}", f"{P[i, 2]:.4f}",
                        SCANNER_DIRECTIONS[pts.direction_index[i]], int(pts.step[i]),
                        int(rays[i])])
    summary = {"format_version": FORMAT_VERSION, "world": spec.name, "heading": args.heading,
               "direction": args.direction, "seed": args.seed,
               "scan_sweep_duration_s": scan.duration,
               "scan_primitive_duration_s": float(status[2]),
               "wall_time_s": wall, "points": int(ok.sum()),
               "capture_poses": scan.poses.tolist()}
    write_text(args.out / "depth_profile.json", json.dumps(summary, indent=2) + "\n")
    print(f"SCAN: sweep {scan.duration:.2f} s simulated (primitive {status[2]:.2f} s), "
          f"{wall:.2f} s wall; {int(ok.sum())} points")
    print(f"wrote {args.out}/depth_image.csv, depth_image.png, point_cloud.csv, "
          "depth_profile.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
