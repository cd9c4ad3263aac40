"""RangeScanner: one vertical USARSim-style range scanner rendered as a Drake depth strip.

Thesis section 3.1.4: four range scanners at the chassis centre, 0.30 m above the floor, facing
FRONT, LEFT, BACK and RIGHT, each scanning a *vertical* plane with a field of view of 2*pi/3 and
100 points, so that the lowest ray meets the floor 0.17 m ahead of the robot's centre.

Each scanner is a Drake :class:`RgbdSensor` with a 1 x 100 depth image (``RenderEngineVtk``,
headless) plus a :class:`RangeScanner` system converting the rendered z-depth to the range along
each ray. The strip is a pinhole camera with explicit intrinsics ``CameraInfo(1, 100, f, f, 0.5,
50)`` (Drake's pixel centres are at index + 0.5): pixel row ``v`` (0 = top) looks along the
direction ``(1, 0, -(v + 0.5 - 50) / f)`` of the scanner frame (x forward, z up), with the
focal length ``f`` chosen so that the outermost rays are exactly at +-fov/2. The ray elevations
are therefore ``atan(-(v - 49.5) / f)``: spaced about 2 deg near the horizon and 0.6 deg at the
ends, not uniformly as a spinning laser would be (:func:`ray_elevations` gives them; every
consumer uses them, so the geometry stays exact).

Out-of-range rays (no surface closer than ``max_range``) are reported as ``+inf``, rays that hit
something closer than ``min_range`` as ``-inf``; never as 0.

A robot's scanners must not see the robot itself (USARSim's scanners ignore their own robot; here
the lowest rays would otherwise hit the top plate). :func:`AddSensorRenderers` gives every robot
its own render engine from which that robot's geometry is excluded.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
from pydrake.common.value import Value
from pydrake.geometry import (
    ClippingRange,
    DepthRange,
    DepthRenderCamera,
    MakeRenderEngineVtk,
    PerceptionProperties,
    RenderCameraCore,
    RenderEngineVtkParams,
    Role,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import (
    BasicVector,
    DiagramBuilder,
    LeafSystem,
    NumericParameterIndex,
)
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, RgbdSensor

from models.p3at import SCANNER_DIRECTIONS
from systems.fault_schedule import SENSOR_BLIND, SENSOR_NOISY

# Rotation from a scanner frame (x forward, z up) to Drake's camera frame (z forward, x right,
# y down): the camera's axes expressed in the scanner frame are its columns.
R_SCANNER_CAMERA = RotationMatrix(np.array([[0.0, 0.0, 1.0],
                                            [-1.0, 0.0, 0.0],
                                            [0.0, -1.0, 0.0]]))

RENDERER_PREFIX = "senses:"
_FAULT_STREAM = 0xFA17  # the noise stream of a noisy-scanner fault


@dataclasses.dataclass
class RangeScannerConfig:
    """Geometry and noise of one vertical range scanner (USARSim defaults where it has them)."""

    # Vertical field of view (in radians), split evenly above and below the horizon.
    fov: float = 2 * math.pi / 3
    # Number of rays (pixels of the depth strip).
    num_rays: int = 100
    # Maximum range (in metres); farther surfaces are reported as +inf.
    max_range: float = 6.0
    # Minimum range (in metres); nearer surfaces are reported as -inf.
    min_range: float = 0.02
    # Relative range noise: each range gets zero-mean Gaussian noise of standard deviation
    # range_noise * range (USARSim's default 0.001).
    range_noise: float = 0.001

    def validate(self) -> None:
        if not 0 < self.fov < math.pi:
            raise ValueError(f"RangeScannerConfig.fov must be in (0, pi) radians, got {self.fov!r}")
        if int(self.num_rays) != self.num_rays or self.num_rays < 2:
            raise ValueError(f"RangeScannerConfig.num_rays must be an integer >= 2, "
                             f"got {self.num_rays!r}")
        if not 0 < self.min_range < self.max_range:
            raise ValueError(f"RangeScannerConfig needs 0 < min_range < max_range (in metres), "
                             f"got min_range={self.min_range!r}, max_range={self.max_range!r}")
        if not self.range_noise >= 0:
            raise ValueError(f"RangeScannerConfig.range_noise must be >= 0 (relative), "
                             f"got {self.range_noise!r}")

    @property
    def focal(self) -> float:
        """Focal length (in pixels) that puts the outermost ray centres at +-fov/2."""
        return 0.5 * (self.num_rays - 1) / math.tan(self.fov / 2)


def ray_elevations(config: RangeScannerConfig) -> np.ndarray:
    """Elevation of each ray above the scanner's horizontal plane (in radians), row 0 = top."""
    v = np.arange(config.num_rays) - 0.5 * (config.num_rays - 1)
    return np.arctan(-v / config.focal)


def ray_directions(config: RangeScannerConfig) -> np.ndarray:
    """Unit ray directions in the scanner frame (x forward, z up), shape (num_rays, 3)."""
    el = ray_elevations(config)
    return np.stack([np.cos(el), np.zeros_like(el), np.sin(el)], axis=1)


def depth_to_range(depth: np.ndarray, config: RangeScannerConfig) -> np.ndarray:
    """Converts rendered z-depths of the strip (shape (num_rays,)) to ranges along each ray.

    Drake reports depth beyond the camera's maximum as +inf and nearer than its minimum as 0;
    ranges beyond ``max_range`` become +inf and nearer than ``min_range`` (or depth 0) -inf."""
    depth = np.asarray(depth, dtype=float).reshape(-1)
    cos_el = np.cos(ray_elevations(config))
    with np.errstate(invalid="ignore"):
        rng = depth / cos_el
    out = rng.copy()
    out[~np.isfinite(rng) | (rng > config.max_range)] = np.inf
    out[(depth <= 0.0) | (rng < config.min_range)] = -np.inf
    return out


def scanner_depth_camera(config: RangeScannerConfig, renderer_name: str) -> DepthRenderCamera:
    """The 1 x num_rays depth camera of one scanner (explicit intrinsics: Drake's fov_y
    constructor rejects width 1)."""
    f = config.focal
    # Drake puts pixel centres at index + 0.5, so the principal point of a symmetric strip is
    # (0.5, num_rays / 2) (DESIGN.md's 49.5 for 100 rows would tilt it by half a pixel).
    info = CameraInfo(1, config.num_rays, f, f, 0.5, 0.5 * config.num_rays)
    # The depth camera measures z-depth, which is <= range: render out to max_range, clip later.
    near = 0.5 * config.min_range
    core = RenderCameraCore(renderer_name, info, ClippingRange(near, config.max_range + 0.1),
                            RigidTransform())
    return DepthRenderCamera(core, DepthRange(config.min_range * 0.75, config.max_range))


class RangeScanner(LeafSystem):
    """Ranges of one vertical scanner, from the depth strip of its :class:`RgbdSensor`.

    .. pydrake_system::

        name: RangeScanner
        input_ports:
        - depth_image
        - fault (optional)
        output_ports:
        - ranges

    ``depth_image``: the RgbdSensor's ``depth_image_32f`` (1 x num_rays, z-depth in metres).
    ``fault`` (optional, from :class:`~systems.fault_schedule.FaultSchedule`): [mode, noise];
    when connected and the mode is blind every range is NaN (no reading: neither a return nor a
    miss, so nothing downstream reads it as free or occupied; the strip is not rendered), when
    noisy the finite ranges get a further relative Gaussian noise of standard deviation
    ``noise`` (its own stream, so the sound noise stays the same).
    ``ranges``: num_rays ranges along the rays (in metres), row 0 = top ray (elevation +fov/2);
    +inf = no return within ``max_range``, -inf = closer than ``min_range``; finite ranges carry
    Gaussian noise of standard deviation ``range_noise * range``.

    The noise is counter-based and lives in the Context: it is drawn from
    ``numpy.random.default_rng([seed, stream, index, round(t * 1e6)])`` where ``seed`` is a numeric
    parameter (default from the constructor) and ``t`` the context time, so the same context gives
    the same ranges and the same seed the same mission. The output is evaluated lazily: nothing is
    rendered unless a consumer (the :class:`ScanAssembler` at a capture) asks for the ranges.

    Args:
        config: geometry and noise.
        seed: the scenario's random seed.
        stream: distinguishes robots sharing one seed (e.g. the robot number).
        index: the scanner's direction index (0..3 = front, left, back, right).
    """

    def __init__(self, config: RangeScannerConfig | None = None, *, seed: int = 0,
                 stream: int = 0, index: int = 0):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else RangeScannerConfig()
        config.validate()
        self._stream = int(stream)
        self._index = int(index)
        self._seed_param = self.DeclareNumericParameter(BasicVector([float(seed)]))
        self._depth_input = self.DeclareAbstractInputPort(
            "depth_image", Value[ImageDepth32F](ImageDepth32F(1, config.num_rays)))
        self._fault_input = self.DeclareVectorInputPort("fault", 2)
        self.DeclareVectorOutputPort(
            "ranges", BasicVector(config.num_rays), self._calc_ranges,
            prerequisites_of_calc={
                self._depth_input.ticket(), self.time_ticket(), self._fault_input.ticket(),
                self.numeric_parameter_ticket(NumericParameterIndex(self._seed_param))})

    @property
    def config(self) -> RangeScannerConfig:
        return dataclasses.replace(self._config)

    def _calc_ranges(self, context, output):
        fault = self._fault_input.Eval(context) if self._fault_input.HasValue(context) else None
        if fault is not None and fault[0] == SENSOR_BLIND:
            output.SetFromVector(np.full(self._config.num_rays, np.nan))
            return
        image = self._depth_input.Eval(context)
        ranges = depth_to_range(np.asarray(image.data).reshape(-1), self._config)
        if self._config.range_noise > 0:
            seed = int(context.get_numeric_parameter(self._seed_param).GetAtIndex(0))
            tick = int(round(context.get_time() * 1e6))
            rng = np.random.default_rng([seed, self._stream, self._index, tick])
            noise = rng.standard_normal(ranges.shape)
            finite = np.isfinite(ranges)
            ranges[finite] *= 1.0 + self._config.range_noise * noise[finite]
        if fault is not None and fault[0] == SENSOR_NOISY:
            seed = int(context.get_numeric_parameter(self._seed_param).GetAtIndex(0))
            tick = int(round(context.get_time() * 1e6))
            rng = np.random.default_rng([seed, self._stream, self._index, tick, _FAULT_STREAM])
            noise = rng.standard_normal(ranges.shape)
            finite = np.isfinite(ranges)
            ranges[finite] *= 1.0 + float(fault[1]) * noise[finite]
        output.SetFromVector(ranges)


# ---- renderers that do not see their own robot ---------------------------------------------------

def renderer_name_for(plant: MultibodyPlant, model_instance) -> str:
    """Name of the robot's own sensor renderer (``senses:<model instance name>``)."""
    return RENDERER_PREFIX + plant.GetModelInstanceName(model_instance)


def _accepting_properties(renderer_names: Sequence[str]) -> PerceptionProperties:
    """PerceptionProperties whose ('renderer', 'accepting') is the C++ set of names.

    pydrake cannot build a ``std::set<std::string>`` property from Python, but the SDF parser
    builds exactly that from ``<drake:accepting_renderer>`` tags; parse a one-box model into a
    scratch plant and copy its properties."""
    scratch_plant = MultibodyPlant(0.0)
    scratch_graph = SceneGraph()
    scratch_plant.RegisterAsSourceForSceneGraph(scratch_graph)
    tags = "".join(f"<drake:accepting_renderer>{n}</drake:accepting_renderer>"
                   for n in renderer_names)
    Parser(scratch_plant).AddModelsFromString(
        '<?xml version="1.0"?><sdf version="1.7"><model name="m"><link name="l">'
        '<visual name="v"><geometry><box><size>1 1 1</size></box></geometry>'
        f'{tags}</visual></link></model></sdf>', "sdf")
    inspector = scratch_graph.model_inspector()
    gid = inspector.GetAllGeometryIds()[0]
    return PerceptionProperties(inspector.GetPerceptionProperties(gid))


def AddSensorRenderers(*, plant: MultibodyPlant, scene_graph: SceneGraph,
                       robots: Sequence, other_renderers: Sequence[str] = ()) -> list[str]:
    """Adds one headless ``RenderEngineVtk`` per robot, each blind to that robot's own geometry.

    Call once, after all robots are parsed and before the diagram's context is allocated, with
    every robot model instance. ``other_renderers``: names of renderers that exist (or will) and
    must keep seeing every robot (e.g. an operator camera's renderer); a robot's geometry is only
    accepted by the renderers listed here and the other robots' sensor renderers.

    Returns the renderer name of each robot, in order."""
    names = [renderer_name_for(plant, m) for m in robots]
    for name in names:
        if not scene_graph.HasRenderer(name):
            scene_graph.AddRenderer(name, MakeRenderEngineVtk(RenderEngineVtkParams()))
    inspector = scene_graph.model_inspector()
    source_id = plant.get_source_id()
    for model, own in zip(robots, names):
        accepted = [n for n in names if n != own] + list(other_renderers)
        template = _accepting_properties(accepted) if accepted else None
        for body_index in plant.GetBodyIndices(model):
            frame_id = plant.GetBodyFrameIdIfExists(body_index)
            if frame_id is None:
                continue
            for gid in inspector.GetGeometries(frame_id, Role.kPerception):
                old = inspector.GetPerceptionProperties(gid)
                scene_graph.RemoveRole(source_id, gid, Role.kPerception)
                if template is None:
                    continue  # a lone robot with no other renderer: nobody needs to see it
                props = PerceptionProperties(template)
                for group in old.GetGroupNames():
                    if group == "renderer":
                        continue
                    for prop in old.GetPropertiesInGroup(group):
                        props.UpdateProperty(group, prop, old.GetProperty(group, prop))
                scene_graph.AssignRole(source_id, gid, props)
    return names


def model_frame(plant, model_instance, name: str, purpose: str):
    """The frame ``name`` of ``model_instance``; a ValueError naming the model, the frame, what
    it is for (``purpose``) and the model's frames if there is none."""
    if not plant.HasFrameNamed(name, model_instance):
        valid = sorted(plant.get_frame(i).name() for i in plant.GetFrameIndices(model_instance))
        raise ValueError(f"model {plant.GetModelInstanceName(model_instance)!r} has no frame "
                         f"{name!r} for the {purpose}; its frames are: {', '.join(valid)}")
    return plant.GetFrameByName(name, model_instance)


def AddRangeScanners(*, builder: DiagramBuilder, plant: MultibodyPlant, scene_graph: SceneGraph,
                     model_instance, renderer_name: str,
                     config: RangeScannerConfig | None = None, seed: int = 0, stream: int = 0,
                     frame_prefix: str = "scanner_") -> list[tuple[RgbdSensor, RangeScanner]]:
    """Adds the four scanners of one robot: per direction an RgbdSensor on the model's frame
    ``<frame_prefix><direction>`` and a RangeScanner reading its depth strip.

    Returns [(sensor, scanner)] in :data:`SCANNER_DIRECTIONS` order. The RangeScanner's
    ``ranges`` ports are left unconnected for the caller (normally a :class:`ScanAssembler`)."""
    config = dataclasses.replace(config) if config else RangeScannerConfig()
    config.validate()
    if not scene_graph.HasRenderer(renderer_name):
        raise ValueError(f"renderer {renderer_name!r} is not registered with the SceneGraph; "
                         "call AddSensorRenderers first")
    camera = scanner_depth_camera(config, renderer_name)
    model_name = plant.GetModelInstanceName(model_instance)
    out = []
    for index, direction in enumerate(SCANNER_DIRECTIONS):
        frame = model_frame(plant, model_instance, frame_prefix + direction,
                            f"{direction} range scanner")
        X_BS = frame.GetFixedPoseInBodyFrame()
        parent = plant.GetBodyFrameIdOrThrow(frame.body().index())
        sensor = builder.AddSystem(RgbdSensor(parent, X_BS @ RigidTransform(R_SCANNER_CAMERA),
                                              camera))
        sensor.set_name(f"{model_name}.range_sensor_{direction}")
        builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
        scanner = builder.AddSystem(RangeScanner(config, seed=seed, stream=stream, index=index))
        scanner.set_name(f"{model_name}.range_scanner_{direction}")
        builder.Connect(sensor.depth_image_32F_output_port(), scanner.get_input_port(0))
        out.append((sensor, scanner))
    return out


def scanner_mounts(plant: MultibodyPlant, model_instance, *, body_name: str = "chassis",
                   frame_prefix: str = "scanner_") -> np.ndarray:
    """Poses X_BS of the four scanner frames in the body frame B that the INS pose refers to,
    as 4 x 4 x 4 homogeneous matrices (front, left, back, right)."""
    body = plant.GetBodyByName(body_name, model_instance)
    out = []
    for direction in SCANNER_DIRECTIONS:
        frame = plant.GetFrameByName(frame_prefix + direction, model_instance)
        if frame.body().index() != body.index():
            raise ValueError(f"frame {frame.name()!r} is attached to {frame.body().name()!r}, "
                             f"not to the INS body {body_name!r}")
        out.append(frame.GetFixedPoseInBodyFrame().GetAsMatrix4())
    return np.array(out)
