"""One robot's senses wired into a diagram: :func:`AddRobotSenses`.

Adds the robot's four range scanners and their ScanAssembler (:func:`AddRotatingScan`), the
TerrainCategorizer reading the assembled scans, and the VictimSensor with its camera, connects
them to the robot's move controller and INS, and exports their ports under the robot's name
(:data:`SENSES_OUTPUTS`, :data:`SENSES_INPUTS`). :func:`diagrams.rescue.MakeRescueDiagram` calls
it for every robot when ``Scenario.senses`` is set.
"""

from __future__ import annotations

import dataclasses

from pydrake.systems.sensors import RgbdSensor

from systems.depth_scan import ScanConfig
from systems.range_scanner import scanner_mounts
from systems.scan_assembler import AddRotatingScan, ScanAssembler
from systems.terrain_categorizer import CategorizerConfig, TerrainCategorizer
from systems.victim_sensor import AddVictimSensor, VictimSensor


@dataclasses.dataclass
class RobotSenses:
    """Handles of one robot's sensing systems (see :func:`AddRobotSenses`)."""

    scanners: list  # [(RgbdSensor, RangeScanner)] front, left, back, right
    assembler: ScanAssembler
    categorizer: TerrainCategorizer
    victim_camera: RgbdSensor
    victim_sensor: VictimSensor


# Exported ports: diagram port suffix -> (RobotSenses attribute, port name).
SENSES_OUTPUTS = {
    "depth_scan": ("assembler", "depth_scan"),
    "scan_count": ("assembler", "scan_count"),
    "terrain_observations": ("categorizer", "observations"),
    "terrain_thresholds": ("categorizer", "thresholds"),
    "victim_detections": ("victim_sensor", "detections"),
    "ground_truth_victim_sources": ("victim_sensor", "ground_truth_sources"),
}
SENSES_INPUTS = {"terrain_thresholds_command": ("categorizer", "thresholds")}


def AddRobotSenses(*, builder, plant, scene_graph, name: str, model_instance, renderer_name: str,
                   scan_capture_port, ins_pose_port, cell_size: float, num_rows: int,
                   seed: int = 0, stream: int = 0, scanner=None, scan: ScanConfig | None = None,
                   categorizer=None, thresholds=None, victim=None, scanning_port=None,
                   victim_frames=None, export: bool = True,
                   teammate_pose_ports=()) -> RobotSenses:
    """Adds one robot's range scanners, ScanAssembler, TerrainCategorizer and VictimSensor.

    Call :func:`systems.range_scanner.AddSensorRenderers` once for all robots first and pass
    this robot's renderer. ``scan_capture_port`` / ``ins_pose_port``: the robot's move-controller
    and INS output ports. ``cell_size`` / ``num_rows``: the world's grid (``spec.cell_size``,
    ``spec.height``). With ``export``, the ports of :data:`SENSES_OUTPUTS` / :data:`SENSES_INPUTS`
    are exported as ``<name>.<signal>`` (``<name>.terrain_thresholds_command`` is optional:
    leave it unconnected to keep the calibrated thresholds). ``scanning_port`` (the move
    controller's ``scanning`` output), when given, enables the victim sensor during SCAN sweeps
    only; otherwise it runs all the time. ``victim_frames``: the model frames of the victim
    sensor's cameras (default: the single forward ``camera`` frame). ``teammate_pose_ports``:
    the other robots' INS ``ins_pose`` ports (the categorizer drops rays that end on them)."""
    pairs, assembler = AddRotatingScan(
        builder=builder, plant=plant, scene_graph=scene_graph, model_instance=model_instance,
        renderer_name=renderer_name, scan_capture_port=scan_capture_port,
        ins_pose_port=ins_pose_port, scanner=scanner, scan=scan, seed=seed, stream=stream,
        teammate_pose_ports=teammate_pose_ports)
    config = dataclasses.replace(categorizer) if categorizer else CategorizerConfig()
    config.cell_size, config.num_rows = float(cell_size), int(num_rows)
    terrain = builder.AddSystem(TerrainCategorizer(
        scanner_mounts(plant, model_instance), config, thresholds=thresholds, scanner=scanner,
        scan=scan))
    terrain.set_name(f"{name}.terrain_categorizer")
    builder.Connect(assembler.GetOutputPort("depth_scan"), terrain.GetInputPort("depth_scan"))
    camera, victim_sensor = AddVictimSensor(
        builder=builder, plant=plant, scene_graph=scene_graph, model_instance=model_instance,
        renderer_name=renderer_name, config=victim, seed=seed, stream=stream,
        frame_names=victim_frames)
    builder.Connect(ins_pose_port, victim_sensor.GetInputPort("ins_pose"))
    if scanning_port is not None:
        builder.Connect(scanning_port, victim_sensor.GetInputPort("enabled"))
    senses = RobotSenses(scanners=pairs, assembler=assembler, categorizer=terrain,
                         victim_camera=camera, victim_sensor=victim_sensor)
    if export:
        for signal, (attr, port) in SENSES_OUTPUTS.items():
            builder.ExportOutput(getattr(senses, attr).GetOutputPort(port), f"{name}.{signal}")
        for signal, (attr, port) in SENSES_INPUTS.items():
            builder.ExportInput(getattr(senses, attr).GetInputPort(port), f"{name}.{signal}")
    return senses
