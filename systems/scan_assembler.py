"""ScanAssembler: the rotating scan's depth images (thesis section 3.1.4).

The P3AT has no pan-tilt unit, so the move controller's SCAN primitive rotates the whole robot
through the +-10 deg field of view, sweeping past (or, stop-and-go, holding still at) the centre
of each of its twenty 1 deg bins (-9.5, -8.5, ..., +9.5 deg; step ``k`` = 0..19) as it outputs
``scan_capture = [k]`` (``[-1]`` otherwise). At the first poll that sees a step not yet
captured, this system reads the four :class:`~systems.range_scanner.RangeScanner` outputs and the
INS pose and stores them in its discrete state. Only then are the depth strips rendered: a mission
renders 4 x 20 strips per scan, not every simulation step.

The thesis writes "+-10 degrees ... scanning at each degree ... 20 x 100": one column per degree
of the 20 deg field of view, so the images here are 20 x 100 (``ScanConfig.num_steps``), the
columns sampled at the bin centres (symmetric about the heading). Column ``k`` of the image of
direction ``d`` (row of the stored array) is the range profile of scanner ``d`` at step ``k``,
tagged with the INS pose of that capture.

A scan starts when ``scan_capture`` changes to 0 from anything else and is complete when every
step has been captured. A SCAN that ends before (the sweep stopped by a wall, a teammate or
rubble: the move controller's stuck detection) finishes the scan with the steps captured so far
when the controller signals the end (``scan_capture`` = [``SCAN_END``]): it gets its serial like
a complete one, with ``complete = False``, and the categorizer reads the cells those steps saw.
A SCAN preempted by another command leaves an unfinished scan (serial 0).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from systems.primitives import SCAN_END
from systems.range_scanner import SCANNER_DIRECTIONS

POSE_SIZE = 6  # x, y, z (m), roll, pitch, yaw (rad), as the INS outputs
NUM_DIRECTIONS = len(SCANNER_DIRECTIONS)


@dataclasses.dataclass
class ScanConfig:
    """Shape and polling of the rotating scan."""

    # Number of capture steps of one scan (the 1 deg bins of -10 deg .. +10 deg = 20).
    num_steps: int = 20
    # Rays per scanner (must match the RangeScanner).
    num_rays: int = 100
    # Period at which scan_capture is polled (in seconds); shorter than the controller's settle
    # hold at each step.
    poll_period: float = 0.01

    def validate(self) -> None:
        for name in ("num_steps", "num_rays"):
            value = getattr(self, name)
            if int(value) != value or value < 1:
                raise ValueError(f"ScanConfig.{name} must be a positive integer, got {value!r}")
        if not self.poll_period > 0:
            raise ValueError(f"ScanConfig.poll_period must be > 0 (in seconds), "
                             f"got {self.poll_period!r}")


@dataclasses.dataclass
class DepthScan:
    """One rotating scan.

    Attributes:
        ranges: (4, num_steps, num_rays) ranges in metres, [direction, step, ray]; directions in
            :data:`SCANNER_DIRECTIONS` order, ray 0 = top; +inf = no return, -inf = too close,
            NaN = step not captured.
        poses: (num_steps, 6) INS pose [x, y, z, roll, pitch, yaw] of the chassis at each capture
            (NaN where not captured).
        captured: (num_steps,) bool.
        serial: number of scans finished up to this one (1 for the first; 0 while this one is
            being captured or was never finished).
        t_start, t_end: simulated times of the first and last capture (in seconds).
        teammates: (num_steps, M, 6) INS poses of the robot's M teammates at each capture (what
            the team radio reported; M = 0 for a robot alone). The categorizer drops the rays
            that end on them.
    """

    ranges: np.ndarray
    poses: np.ndarray
    captured: np.ndarray
    serial: int = 0
    t_start: float = float("nan")
    t_end: float = float("nan")
    teammates: np.ndarray = dataclasses.field(
        default_factory=lambda: np.zeros((0, 0, POSE_SIZE)))

    @property
    def complete(self) -> bool:
        return bool(np.all(self.captured))

    @property
    def duration(self) -> float:
        """Simulated time from the first to the last capture (in seconds)."""
        return self.t_end - self.t_start

    def depth_image(self, direction: str) -> np.ndarray:
        """The (num_rays, num_steps) depth image of one direction as Figure 11 shows it: row 0 =
        top ray, column 0 = the -9.5 deg step."""
        if direction not in SCANNER_DIRECTIONS:
            raise ValueError(f"unknown scanner direction {direction!r}; expected one of "
                             f"{', '.join(SCANNER_DIRECTIONS)}")
        return self.ranges[SCANNER_DIRECTIONS.index(direction)].T.copy()

    @staticmethod
    def empty(config: ScanConfig, num_teammates: int = 0) -> "DepthScan":
        return DepthScan(
            ranges=np.full((NUM_DIRECTIONS, config.num_steps, config.num_rays), np.nan),
            poses=np.full((config.num_steps, POSE_SIZE), np.nan),
            captured=np.zeros(config.num_steps, dtype=bool),
            teammates=np.full((config.num_steps, num_teammates, POSE_SIZE), np.nan))


# Layout of the discrete state vector.
def _layout(config: ScanConfig, num_teammates: int = 0) -> dict[str, slice]:
    n_img = NUM_DIRECTIONS * config.num_steps * config.num_rays
    n_pose = config.num_steps * POSE_SIZE
    s = config.num_steps
    o = 0
    out = {}
    for name, size in (("ranges", n_img), ("poses", n_pose), ("captured", s),
                       ("teammates", n_pose * num_teammates), ("meta", 5)):
        out[name] = slice(o, o + size)
        o += size
    out["size"] = slice(0, o)
    return out


# meta = [scans_completed, capturing, last_k, t_start, t_end]
_COMPLETED, _CAPTURING, _LAST_K, _T_START, _T_END = range(5)


class ScanAssembler(LeafSystem):
    """Collects the four scanners at each capture step of a SCAN into per-direction depth images.

    .. pydrake_system::

        name: ScanAssembler
        input_ports:
        - scan_capture
        - ins_pose
        - ranges_front
        - ranges_left
        - ranges_back
        - ranges_right
        - teammate_poses (when num_teammates > 0)
        output_ports:
        - depth_scan
        - scan_count

    ``scan_capture``: [k], the capture step the move controller is settled at (0..num_steps-1),
    [``SCAN_END``] when a SCAN ends, or [-1]. ``ins_pose``: [x, y, z (m), roll, pitch, yaw (rad)] of the chassis (the INS
    estimate). ``ranges_<direction>``: num_rays ranges (m) from the RangeScanners.
    ``teammate_poses``: [x, y, z (m), roll, pitch, yaw (rad)] of each of the ``num_teammates``
    other robots (their INS estimates, as the team radio shares them), stored with each capture
    (:attr:`DepthScan.teammates`). ``depth_scan``: the latest :class:`DepthScan` (abstract; the
    one being captured while a SCAN runs). ``scan_count``: [number of finished scans] (complete, or
    ended early with some steps captured).

    State (discrete, one vector): the ranges and poses of every step, the captured flags and
    [scans completed, capturing, last step seen, first and last capture time]. The ranges inputs
    are evaluated (and the strips rendered) only inside the poll update at a new capture step.
    A forced discrete update runs the same poll (used by kinematic scans, see
    :func:`capture_kinematic_scan`).
    """

    def __init__(self, config: ScanConfig | None = None, *, num_teammates: int = 0):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else ScanConfig()
        config.validate()
        if int(num_teammates) != num_teammates or num_teammates < 0:
            raise ValueError(f"ScanAssembler: num_teammates must be an integer >= 0, "
                             f"got {num_teammates!r}")
        self._num_teammates = int(num_teammates)
        self._layout = _layout(config, self._num_teammates)
        initial = np.zeros(self._layout["size"].stop)
        initial[self._layout["ranges"]] = np.nan
        initial[self._layout["poses"]] = np.nan
        initial[self._layout["teammates"]] = np.nan
        meta = self._layout["meta"].start
        initial[meta + _LAST_K] = -1.0
        initial[meta + _T_START] = np.nan
        initial[meta + _T_END] = np.nan
        self._state_index = self.DeclareDiscreteState(initial)
        self._capture_input = self.DeclareVectorInputPort("scan_capture", 1)
        self._pose_input = self.DeclareVectorInputPort("ins_pose", POSE_SIZE)
        self._ranges_inputs = [
            self.DeclareVectorInputPort(f"ranges_{d}", config.num_rays)
            for d in SCANNER_DIRECTIONS]
        self._teammates_input = self.DeclareVectorInputPort(
            "teammate_poses", POSE_SIZE * self._num_teammates) if self._num_teammates else None
        self.DeclarePeriodicDiscreteUpdateEvent(config.poll_period, 0.0, self._poll)
        self.DeclareForcedDiscreteUpdateEvent(self._poll)
        state_ticket = {self.discrete_state_ticket(self._state_index)}
        self.DeclareAbstractOutputPort(
            "depth_scan", lambda: Value[object](DepthScan.empty(config, self._num_teammates)),
            self._calc_scan,
            prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort(
            "scan_count", BasicVector(1), self._calc_count, prerequisites_of_calc=state_ticket)

    @property
    def config(self) -> ScanConfig:
        return dataclasses.replace(self._config)

    def ranges_input(self, direction: str):
        """The ``ranges_<direction>`` input port."""
        return self._ranges_inputs[SCANNER_DIRECTIONS.index(direction)]

    def _poll(self, context, discrete_state):
        cfg, lay = self._config, self._layout
        k = int(round(float(self._capture_input.Eval(context)[0])))
        current = context.get_discrete_state(self._state_index).get_value()
        if k == SCAN_END:
            m = lay["meta"].start
            if current[m + _CAPTURING] and np.any(current[lay["captured"]] > 0):
                x = current.copy()  # the SCAN ended early: finish it with what it captured
                x[m + _COMPLETED] += 1.0
                x[m + _CAPTURING] = 0.0
                x[m + _LAST_K] = -1.0
                discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)
                return EventStatus.Succeeded()
            return EventStatus.DidNothing()
        if k < 0 and current[lay["meta"].start + _LAST_K] < 0:
            # Idle: nothing changes. (DidNothing lets the Simulator skip copying the state
            # and invalidating what depends on it, when no other update is due then.)
            return EventStatus.DidNothing()
        x = current.copy()
        meta = x[lay["meta"]]
        if k >= cfg.num_steps:
            raise ValueError(f"scan_capture step {k} is out of range; this ScanAssembler has "
                             f"num_steps = {cfg.num_steps} (steps 0..{cfg.num_steps - 1})")
        last_k = int(meta[_LAST_K])
        captured = x[lay["captured"]]
        if k == 0 and last_k != 0:  # a new scan begins
            captured[:] = 0.0
            x[lay["ranges"]] = np.nan
            x[lay["poses"]] = np.nan
            x[lay["teammates"]] = np.nan
            meta[_CAPTURING] = 1.0
            meta[_T_START] = context.get_time()
            meta[_T_END] = np.nan
        if meta[_CAPTURING] and k >= 0 and not captured[k]:
            ranges = x[lay["ranges"]].reshape(NUM_DIRECTIONS, cfg.num_steps, cfg.num_rays)
            for d, port in enumerate(self._ranges_inputs):
                ranges[d, k] = port.Eval(context)
            x[lay["ranges"]] = ranges.reshape(-1)
            poses = x[lay["poses"]].reshape(cfg.num_steps, POSE_SIZE)
            poses[k] = self._pose_input.Eval(context)
            x[lay["poses"]] = poses.reshape(-1)
            if self._teammates_input is not None:
                mates = x[lay["teammates"]].reshape(cfg.num_steps, -1)
                mates[k] = self._teammates_input.Eval(context)
                x[lay["teammates"]] = mates.reshape(-1)
            captured[k] = 1.0
            meta[_T_END] = context.get_time()
            if np.all(captured > 0):
                meta[_COMPLETED] += 1.0
                meta[_CAPTURING] = 0.0
        meta[_LAST_K] = k
        x[lay["captured"]] = captured
        x[lay["meta"]] = meta
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)
        return EventStatus.Succeeded()

    def _calc_scan(self, context, output):
        output.set_value(self.scan_from_state(
            context.get_discrete_state(self._state_index).get_value()))

    def scan_from_state(self, x: np.ndarray) -> DepthScan:
        """Decodes this system's discrete state vector into a :class:`DepthScan`."""
        cfg, lay = self._config, self._layout
        meta = x[lay["meta"]]
        captured = x[lay["captured"]] > 0
        return DepthScan(
            ranges=x[lay["ranges"]].reshape(NUM_DIRECTIONS, cfg.num_steps, cfg.num_rays).copy(),
            poses=x[lay["poses"]].reshape(cfg.num_steps, POSE_SIZE).copy(),
            captured=captured,
            serial=int(meta[_COMPLETED]) if captured.any() and not meta[_CAPTURING] else 0,
            t_start=float(meta[_T_START]), t_end=float(meta[_T_END]),
            teammates=x[lay["teammates"]].reshape(cfg.num_steps, self._num_teammates,
                                                  POSE_SIZE).copy())

    def _calc_count(self, context, output):
        x = context.get_discrete_state(self._state_index).get_value()
        output.SetAtIndex(0, x[self._layout["meta"].start + _COMPLETED])


def scan_step_yaws(num_steps: int = 20, step_deg: float = 1.0) -> np.ndarray:
    """Yaw offsets of the capture steps (in radians), symmetric about 0: the centres of
    ``num_steps`` bins of ``step_deg`` degrees (-9.5 deg .. +9.5 deg by 1 deg by default, as the
    move controller's SCAN)."""
    half = (num_steps - 1) / 2
    return np.deg2rad((np.arange(num_steps) - half) * step_deg)


def AddRotatingScan(*, builder, plant, scene_graph, model_instance, renderer_name: str,
                    scan_capture_port, ins_pose_port, scanner=None, scan: ScanConfig | None = None,
                    seed: int = 0, stream: int = 0, teammate_pose_ports=()):
    """Adds one robot's four range scanners and its ScanAssembler, connected to the move
    controller's ``scan_capture`` output port and the INS ``ins_pose`` output port, and (through
    a Multiplexer) to the teammates' ``ins_pose`` ports ``teammate_pose_ports``.

    Returns (list of (RgbdSensor, RangeScanner) front/left/back/right, ScanAssembler). The robot's
    renderer must come from :func:`systems.range_scanner.AddSensorRenderers`."""
    from systems.range_scanner import AddRangeScanners

    pairs = AddRangeScanners(builder=builder, plant=plant, scene_graph=scene_graph,
                             model_instance=model_instance, renderer_name=renderer_name,
                             config=scanner, seed=seed, stream=stream)
    teammate_pose_ports = list(teammate_pose_ports)
    assembler = builder.AddSystem(ScanAssembler(scan, num_teammates=len(teammate_pose_ports)))
    name = plant.GetModelInstanceName(model_instance)
    assembler.set_name(f"{name}.scan_assembler")
    if teammate_pose_ports:
        from pydrake.systems.primitives import Multiplexer

        mux = builder.AddSystem(Multiplexer([POSE_SIZE] * len(teammate_pose_ports)))
        mux.set_name(f"{name}.teammate_poses")
        for i, port in enumerate(teammate_pose_ports):
            builder.Connect(port, mux.get_input_port(i))
        builder.Connect(mux.get_output_port(0), assembler.GetInputPort("teammate_poses"))
    for (_, scanner_system), direction in zip(pairs, SCANNER_DIRECTIONS):
        builder.Connect(scanner_system.get_output_port(0), assembler.ranges_input(direction))
    if scan_capture_port is not None:
        builder.Connect(scan_capture_port, assembler.GetInputPort("scan_capture"))
    if ins_pose_port is not None:
        builder.Connect(ins_pose_port, assembler.GetInputPort("ins_pose"))
    return pairs, assembler


# ---- the same scan, with the robot posed kinematically -----------------------------------------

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
    tables, calibration and accuracy runs that need many scans.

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

    CHASSIS_HEIGHT = 0.11  # m; chassis frame above a flat floor (the wheel radius)

    def __init__(self, world, *, seed: int = 0, scanner=None, scan: ScanConfig | None = None,
                 add_systems=None):
        from pydrake.multibody.parsing import Parser
        from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
        from pydrake.systems.framework import DiagramBuilder

        from models import PACKAGE_XML
        from systems.range_scanner import AddSensorRenderers, scanner_mounts
        from worlds.sdf import AddWorld

        self.scan_config = scan = dataclasses.replace(scan) if scan else ScanConfig()
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        parser = Parser(plant)
        parser.package_map().AddPackageXml(str(PACKAGE_XML))
        self.world = AddWorld(plant, world, seed=seed, parser=parser)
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
        from pydrake.math import RigidTransform, RollPitchYaw

        z = self.CHASSIS_HEIGHT if z is None else z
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


# ---- all senses of one robot in a mission diagram -------------------------------------------

@dataclasses.dataclass
class RobotSenses:
    """Handles of one robot's sensing systems (see :func:`AddRobotSenses`)."""

    scanners: list  # [(RgbdSensor, RangeScanner)] front, left, back, right
    assembler: "ScanAssembler"
    categorizer: object  # TerrainCategorizer
    victim_camera: object  # RgbdSensor
    victim_sensor: object  # VictimSensor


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
    from systems.range_scanner import scanner_mounts
    from systems.terrain_categorizer import CategorizerConfig, TerrainCategorizer
    from systems.victim_sensor import AddVictimSensor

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
