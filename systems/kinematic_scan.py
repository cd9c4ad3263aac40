"""The rotating scan with the robot posed kinematically: :class:`KinematicScanRig`.

Tables, calibration and accuracy runs need many scans of many cells; simulating the SCAN
primitive's physics for each would take minutes. The rig builds a world, one P3AT (a floating
body, no dynamics) and its four range scanners with a ScanAssembler, and scans by posing the
chassis at each of the sweep's yaw steps: the same RangeScanner and ScanAssembler code as a
mission. :class:`PoseError` applies an INS error to every capture of such a scan.

Use::

    rig = KinematicScanRig("world3", seed=0)
    scan = rig.scan(rig.spec.starts[1], heading=0.0, error=PoseError(dx=0.02))

Reads the world's spec and SDF (``worlds/``) and the P3AT model (``models/``); writes nothing.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from diagrams.static_geometry import AnchorStaticGeometry
from models import PACKAGE_XML
from models.p3at import CHASSIS_HEIGHT, POSE_SIZE
from systems.depth_scan import DepthScan, ScanConfig, scan_step_yaws
from systems.range_scanner import AddSensorRenderers, scanner_mounts
from systems.scan_assembler import AddRotatingScan
from worlds.sdf import AddWorld


@dataclasses.dataclass
class PoseError:
    """An INS error applied to every capture of a kinematic scan (in metres and radians)."""

    dx: float = 0.0
    dy: float = 0.0
    dz: float = 0.0
    dyaw: float = 0.0

    @staticmethod
    def draw(rng: np.random.Generator, *, distance: float, rotation: float,
             sigma_position: float, sigma_angle: float) -> "PoseError":
        """An error as the INS random walk has it after ``distance`` metres of travel and
        ``rotation`` radians of turning (see :class:`systems.ins.Ins`)."""
        sp = sigma_position * math.sqrt(max(distance, 0.0))
        sa = sigma_angle * math.sqrt(max(rotation, 0.0))
        dx, dy, dz = rng.normal(0.0, sp, size=3)
        return PoseError(float(dx), float(dy), float(dz), float(rng.normal(0.0, sa)))


class KinematicScanRig:
    """A world, one P3AT and its four scanners + ScanAssembler, scanned with the robot posed
    directly (no dynamics): the same RangeScanner and ScanAssembler code as a mission, for
    tables, calibration and accuracy runs that need many scans. The world's static geometry is
    anchored and its boxes render as merged meshes, as a mission's scanners see them
    (:mod:`diagrams.static_geometry`).

    The chassis is a floating body; :meth:`scan` poses it at a cell centre at each of the 20 yaw
    steps, fixes ``scan_capture`` = k and the ``ins_pose`` input (ground truth plus a
    :class:`PoseError`), and runs the assembler's forced poll, which renders the strips.

    Args:
        world: a named world, spec file or :class:`~worlds.spec.WorldSpec`.
        seed: world layout seed and range-noise seed.
        scanner: RangeScanner config.
        scan: ScanAssembler config.
        add_systems: optional callback ``f(builder, plant, scene_graph, robot, renderer)`` adding
            more sensors before the diagram is built (e.g. the victim sensor).
    """

    def __init__(self, world, *, seed: int = 0, scanner=None, scan: ScanConfig | None = None,
                 add_systems=None):
        self.scan_config = scan = dataclasses.replace(scan) if scan else ScanConfig()
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        parser = Parser(plant)
        parser.package_map().AddPackageXml(str(PACKAGE_XML))
        self.world = AddWorld(plant, world, seed=seed, parser=parser)
        # As in a mission (diagrams.rescue): the static world anchored, its boxes rendered as
        # merged meshes (4x faster scans than box by box; docs/decisions/speed.md).
        AnchorStaticGeometry(plant, scene_graph,
                             [self.world.structure, *self.world.objects.values()])
        (self.robot,) = parser.AddModels(url="package://usar/p3at.sdf")
        plant.Finalize()
        (renderer,) = AddSensorRenderers(plant=plant, scene_graph=scene_graph, robots=[self.robot])
        pairs, self.assembler = AddRotatingScan(
            builder=builder, plant=plant, scene_graph=scene_graph, model_instance=self.robot,
            renderer_name=renderer, scan_capture_port=None, ins_pose_port=None, scanner=scanner,
            scan=scan, seed=seed)
        self.extra = add_systems(builder, plant, scene_graph, self.robot, renderer) \
            if add_systems else None
        self.plant, self.scene_graph = plant, scene_graph
        self.scanners = [s for _, s in pairs]
        self.mounts = scanner_mounts(plant, self.robot)
        self.chassis = plant.GetBodyByName("chassis", self.robot)
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.assembler_context = self.assembler.GetMyMutableContextFromRoot(self.context)
        # Idle until scan() drives the inputs (so the rig's diagram can also be simulated).
        self.assembler.GetInputPort("scan_capture").FixValue(self.assembler_context, [-1.0])
        self.assembler.GetInputPort("ins_pose").FixValue(self.assembler_context,
                                                         np.zeros(POSE_SIZE))
        self._clock = 0.0

    @property
    def spec(self):
        return self.world.spec

    def place(self, x: float, y: float, yaw: float, z: float | None = None):
        """Poses the chassis (flat, on the floor unless ``z`` is given)."""
        z = CHASSIS_HEIGHT if z is None else z
        self.plant.SetFreeBodyPose(self.plant_context, self.chassis,
                                   RigidTransform(RollPitchYaw(0, 0, yaw), [x, y, z]))
        return np.array([x, y, z, 0.0, 0.0, yaw])

    def scan(self, cell: tuple[int, int], heading: float = 0.0,
             error: PoseError | None = None, *, step_time: float = 0.5) -> DepthScan:
        """One rotating scan at the centre of ``cell`` around ``heading`` (yaw, in radians).

        ``step_time``: simulated time between captures (the range-noise counter advances with
        it; a physical SCAN takes about 0.5 s per step)."""
        x, y = self.spec.cell_center(*cell)
        return self.scan_at(x, y, heading, error, step_time=step_time)

    def scan_at(self, x: float, y: float, heading: float = 0.0,
                error: PoseError | None = None, *, step_time: float = 0.5) -> DepthScan:
        """One rotating scan with the chassis over floor point (x, y) (in metres)."""
        error = error or PoseError()
        capture = self.assembler.GetInputPort("scan_capture")
        pose_port = self.assembler.GetInputPort("ins_pose")
        capture.FixValue(self.assembler_context, [-1.0])
        self.assembler.ExecuteForcedEvents(self.assembler_context)
        for k, dyaw in enumerate(scan_step_yaws(self.scan_config.num_steps)):
            self._clock += step_time
            self.context.SetTime(self._clock)
            truth = self.place(x, y, heading + dyaw)
            ins = truth + np.array([error.dx, error.dy, error.dz, 0.0, 0.0, error.dyaw])
            capture.FixValue(self.assembler_context, [float(k)])
            pose_port.FixValue(self.assembler_context, ins)
            self.assembler.ExecuteForcedEvents(self.assembler_context)
        return self.assembler.get_output_port(0).Eval(self.assembler_context)
