"""VictimSensor: a USARSim-style victim sensor (thesis section 3.1.3, item 3).

USARSim's VictSensor sends a fan of traces over a horizontal and a vertical field of view and
reports the victim parts they hit. Here the traces are the pixels of a low-resolution label +
depth image rendered by a Drake :class:`RgbdSensor` on the robot's ``camera`` frame, with the
robot's own self-blind renderer (:func:`systems.range_scanner.AddSensorRenderers`), so walls and
furniture occlude victims exactly as they occlude light. Every ``period`` seconds the sensor

1. renders the label images, and the depth image of a view only if its label image shows a
   victim or decoy part (only then: nothing renders between updates);
2. groups the pixels by the object they hit; geometry of a model named ``victim_r<row>_c<col>``
   (the worlds generator's naming, :func:`worlds.geometry_names.victim_part_of`) is a victim,
   ``decoy_...`` a decoy. :func:`LabelVictimParts` gives every victim and decoy *part* (head,
   torso, legs, ...) its own render label, so the sensor also reports how many parts it saw,
   as USARSim's sensor reports the parts its traces hit;
3. for every victim hit by at least ``min_hits`` traces within ``max_range``: a detection at the
   centroid of the hit points, moved into the world frame through the *INS* pose, plus Gaussian
   noise of standard deviation ``location_noise * distance`` per axis (noise grows with distance),
   with certainty ``1 - exp(-hits / hits_scale)`` scaled down linearly to
   ``1 - range_certainty_loss`` at ``max_range``;
4. for every decoy seen the same way: with probability ``false_alarm_rate`` per update, a false
   detection, located like a true one, with certainty drawn uniformly from
   ``false_alarm_certainty``; the Victim Identification subtask tells them apart only by
   thresholding certainty and by repeated looks.

Randomness is counter-based (``numpy.random.default_rng([seed, stream, update counter])``, the
counter in the Context), so the same seed gives the same detections.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common.value import Value
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    PerceptionProperties,
    RenderCameraCore,
    RenderLabel,
    Role,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, ImageLabel16I, RgbdSensor

from models.p3at import POSE_SIZE
from systems.fault_schedule import SENSOR_BLIND, SENSOR_NOISY
from systems.range_scanner import R_SCANNER_CAMERA, model_frame
from systems.scan_points import pose_to_matrix
from worlds.geometry_names import victim_part_of

DETECTION_FIELDS = ("x", "y", "z", "certainty", "range", "bearing", "parts")
# Ground-truth diagnostics per detection: the source cell and whether it is a real victim.
SOURCE_FIELDS = ("row", "col", "is_victim")
_KIND_VICTIM, _KIND_DECOY = 1, 2
# Render labels of victim and decoy parts start here (MultibodyPlant labels other geometry with
# its body index, far below).
PART_LABEL_BASE = 20000


def LabelVictimParts(plant: MultibodyPlant, scene_graph) -> dict[int, tuple]:
    """Gives every perception geometry of the victims and decoys its own render label
    (``PART_LABEL_BASE + k``); returns label -> (kind, row, col, part). Idempotent: labels
    already assigned are read back. Must run before the diagram's context is allocated."""
    inspector = scene_graph.model_inspector()
    out: dict[int, tuple] = {}
    todo = []
    for gid in inspector.GetAllGeometryIds(Role.kPerception):
        obj = victim_part_of(inspector.GetName(gid))
        if obj is None:
            continue
        props = inspector.GetPerceptionProperties(gid)
        value = int(props.GetPropertyOrDefault("label", "id", RenderLabel.kDontCare))
        if PART_LABEL_BASE <= value < int(RenderLabel.kMaxUnreserved):
            out[value] = obj
        else:
            todo.append((gid, obj))
    next_label = max(out, default=PART_LABEL_BASE - 1) + 1
    for gid, obj in sorted(todo, key=lambda g: inspector.GetName(g[0])):
        if next_label >= int(RenderLabel.kMaxUnreserved):
            raise ValueError("too many victim and decoy parts for the render labels "
                             f"(at most {int(RenderLabel.kMaxUnreserved) - PART_LABEL_BASE})")
        props = PerceptionProperties(inspector.GetPerceptionProperties(gid))
        props.UpdateProperty("label", "id", RenderLabel(next_label))
        # The plant registered (or, for anchored world geometry, re-registered) every object.
        scene_graph.RemoveRole(plant.get_source_id(), gid, Role.kPerception)
        scene_graph.AssignRole(plant.get_source_id(), gid, props)
        out[next_label] = obj
        next_label += 1
    return out


@dataclasses.dataclass
class VictimSensorConfig:
    """Field of view, resolution, range, period and noise of the victim sensor."""

    # Horizontal field of view (in radians).
    hfov: float = math.radians(60.0)
    # Vertical field of view (in radians).
    vfov: float = math.radians(60.0)
    # Traces across and down (the label image's width and height, in pixels).
    traces_horizontal: int = 32
    traces_vertical: int = 32
    # Maximum detection range (in metres).
    max_range: float = 3.0
    # Update period (in seconds).
    period: float = 0.5
    # A victim (or decoy) must be hit by at least this many traces to be reported.
    min_hits: int = 3
    # Location noise: standard deviation per axis = location_noise * distance (m per m).
    location_noise: float = 0.05
    # Certainty = (1 - exp(-hits / hits_scale)) * (1 - range_certainty_loss * range / max_range).
    hits_scale: float = 20.0
    range_certainty_loss: float = 0.3
    # Probability per update that a decoy in view produces a false detection.
    false_alarm_rate: float = 0.2
    # Range of the certainty of a false detection.
    false_alarm_certainty: tuple[float, float] = (0.2, 0.6)
    # Maximum number of detections reported per update.
    max_detections: int = 4

    def validate(self) -> None:
        for name in ("hfov", "vfov"):
            value = getattr(self, name)
            if not 0 < value < math.pi:
                raise ValueError(f"VictimSensorConfig.{name} must be in (0, pi) radians, "
                                 f"got {value!r}")
        for name in ("traces_horizontal", "traces_vertical", "min_hits", "max_detections"):
            value = getattr(self, name)
            if int(value) != value or value < 1:
                raise ValueError(f"VictimSensorConfig.{name} must be a positive integer, "
                                 f"got {value!r}")
        for name in ("max_range", "period", "hits_scale"):
            if not getattr(self, name) > 0:
                raise ValueError(f"VictimSensorConfig.{name} must be > 0, "
                                 f"got {getattr(self, name)!r}")
        if not self.location_noise >= 0:
            raise ValueError(f"VictimSensorConfig.location_noise must be >= 0, "
                             f"got {self.location_noise!r}")
        for name in ("false_alarm_rate", "range_certainty_loss"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"VictimSensorConfig.{name} must be a probability in [0, 1], "
                                 f"got {getattr(self, name)!r}")
        lo, hi = self.false_alarm_certainty
        if not 0 <= lo <= hi <= 1:
            raise ValueError(f"VictimSensorConfig.false_alarm_certainty must be (lo, hi) with "
                             f"0 <= lo <= hi <= 1, got {self.false_alarm_certainty!r}")

    def camera_info(self) -> CameraInfo:
        w, h = self.traces_horizontal, self.traces_vertical
        fx = 0.5 * w / math.tan(self.hfov / 2)
        fy = 0.5 * h / math.tan(self.vfov / 2)
        return CameraInfo(w, h, fx, fy, 0.5 * w, 0.5 * h)


def detection_size(config: VictimSensorConfig) -> int:
    return 2 + config.max_detections * len(DETECTION_FIELDS)


def decode_detections(v) -> tuple[float, list[dict]]:
    """``detections`` port -> (time of the update, list of dicts with :data:`DETECTION_FIELDS`)."""
    v = np.asarray(v, dtype=float)
    n = int(v[0])
    out = []
    k = len(DETECTION_FIELDS)
    for i in range(n):
        out.append(dict(zip(DETECTION_FIELDS, v[2 + i * k: 2 + (i + 1) * k].tolist())))
    return float(v[1]), out


class VictimSensor(LeafSystem):
    """Victim detections from a low-resolution label + depth image.

    .. pydrake_system::

        name: VictimSensor
        input_ports:
        - label_image
        - depth_image
        - ins_pose
        - enabled (optional)
        - fault (optional)
        output_ports:
        - detections
        - ground_truth_sources

    ``label_image`` / ``depth_image``: the camera RgbdSensor's ``label_image`` and
    ``depth_image_32f`` (traces_horizontal x traces_vertical; depth in m). ``ins_pose``: [x, y,
    z (m), roll, pitch, yaw (rad)] of the chassis (INS estimate). ``detections``: [count, time of
    the update (s)] then ``max_detections`` x [x, y, z (m, world frame, through the INS), certainty
    (0..1), range (m), bearing (rad, left positive), parts seen], strongest first; decode with
    :func:`decode_detections`. ``ground_truth_sources``: per detection [row, col, is_victim] of
    the object that caused it, for metrics and tests only (never for the executive).
    ``enabled`` (optional): [0 or 1]; while connected and 0 the sensor neither renders nor
    updates (the outputs keep the last update). The rescue diagram enables it during its robot's
    SCAN sweeps only (the sweep is when the robot looks around; rendering the label image every
    period all mission long cost a third of a mission's wall time). ``fault`` (optional, from
    :class:`~systems.fault_schedule.FaultSchedule`): [mode, noise]; while connected and blind
    the sensor takes no reading (as when disabled: no detection, and no update whose silence
    could count as evidence), while noisy its location noise is ``noise`` (m per m) instead of
    ``location_noise``.

    State (discrete): the detection vector, the sources and the update counter.

    Args:
        part_labels: render label -> (kind, row, col, part) of the victim and decoy parts, from
            :func:`LabelVictimParts`.
        X_BC: pose of the camera (z forward) in the INS body frame, as a RigidTransform.
        config: field of view, range, noise.
        seed: the scenario's seed; stream: the robot number.
    """

    def __init__(self, part_labels: dict[int, tuple], X_BC,
                 config: VictimSensorConfig | None = None, *, seed: int = 0, stream: int = 0):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else VictimSensorConfig()
        config.validate()
        self._seed, self._stream = int(seed), int(stream)
        views = list(X_BC) if isinstance(X_BC, (list, tuple)) else [X_BC]
        if not views:
            raise ValueError("VictimSensor needs at least one camera pose X_BC")
        self._X_BC = [X.GetAsMatrix4() for X in views]
        # Render label -> (kind code, row, col, part name) (see LabelVictimParts).
        self._parts = {int(label): (_KIND_VICTIM if kind == "victim" else _KIND_DECOY, row, col,
                                    part)
                       for label, (kind, row, col, part) in part_labels.items()}
        w, h = config.traces_horizontal, config.traces_vertical
        info = config.camera_info()
        u = (np.arange(w) + 0.5 - info.center_x()) / info.focal_x()
        v = (np.arange(h) + 0.5 - info.center_y()) / info.focal_y()
        self._ray_x, self._ray_y = np.meshgrid(u, v)  # camera-frame x/z, y/z per pixel
        n = config.max_detections
        self._det_index = self.DeclareDiscreteState(np.zeros(detection_size(config)))
        self._src_index = self.DeclareDiscreteState(np.full(n * len(SOURCE_FIELDS), -1.0))
        self._counter_index = self.DeclareDiscreteState(np.zeros(1))
        self._label_inputs, self._depth_inputs = [], []
        for v in range(len(views)):
            suffix = "" if v == 0 else f"_{v}"
            self._label_inputs.append(self.DeclareAbstractInputPort(
                f"label_image{suffix}", Value[ImageLabel16I](ImageLabel16I(w, h))))
            self._depth_inputs.append(self.DeclareAbstractInputPort(
                f"depth_image{suffix}", Value[ImageDepth32F](ImageDepth32F(w, h))))
        self._pose_input = self.DeclareVectorInputPort("ins_pose", POSE_SIZE)
        self._enabled_input = self.DeclareVectorInputPort("enabled", 1)
        self._fault_input = self.DeclareVectorInputPort("fault", 2)
        self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0, self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)
        self.DeclareStateOutputPort("detections", self._det_index)
        self.DeclareStateOutputPort("ground_truth_sources", self._src_index)

    @property
    def config(self) -> VictimSensorConfig:
        return dataclasses.replace(self._config)

    def _update(self, context, discrete_state):
        cfg = self._config
        if self._enabled_input.HasValue(context) and self._enabled_input.Eval(context)[0] < 0.5:
            return
        location_noise = cfg.location_noise
        if self._fault_input.HasValue(context):
            mode, noise = self._fault_input.Eval(context)
            if mode == SENSOR_BLIND:
                return
            if mode == SENSOR_NOISY:
                location_noise = float(noise)
        counter = int(context.get_discrete_state(self._counter_index).get_value()[0])
        rng = np.random.default_rng([self._seed, self._stream, counter])
        X_WB = pose_to_matrix(np.asarray(self._pose_input.Eval(context)))
        # Per object: its hit points in the body frame and the part labels hit, over all views.
        objects: dict[tuple, tuple[list, set]] = {}
        for v, X_BC in enumerate(self._X_BC):
            labels = np.asarray(self._label_inputs[v].Eval(context).data)[:, :, 0]
            seen = [label for label in np.unique(labels) if int(label) in self._parts]
            if not seen:
                continue  # no victim or decoy in view: its depth image is never rendered
            depth = np.asarray(self._depth_inputs[v].Eval(context).data)[:, :, 0].astype(float)
            valid = np.isfinite(depth) & (depth > 0)
            for label in seen:
                part = self._parts[int(label)]
                mask = valid & (labels == label)
                P_C = np.stack([self._ray_x[mask] * depth[mask],
                                self._ray_y[mask] * depth[mask], depth[mask]], axis=1)
                keep = np.linalg.norm(P_C, axis=1) <= cfg.max_range
                if not keep.any():
                    continue
                P_B = P_C[keep] @ X_BC[:3, :3].T + X_BC[:3, 3]
                points, parts = objects.setdefault(part[:3], ([], set()))
                points.append(P_B)
                parts.add(int(label))
        found = []  # (certainty, point_W, range, bearing, row, col, is_victim, parts)
        origin_B = self._X_BC[0][:3, 3]  # the cameras share the sensor head's position
        for (kind, row, col), (points, parts) in sorted(objects.items()):
            P_B = np.concatenate(points)
            hits = len(P_B)
            if hits < cfg.min_hits:
                continue
            parts_seen = len(parts)
            centroid_B = P_B.mean(axis=0)
            offset = centroid_B - origin_B
            distance = float(np.linalg.norm(offset))
            point_W = (X_WB @ np.append(centroid_B, 1.0))[:3]
            point_W = point_W + rng.normal(0.0, location_noise * distance, size=3)
            bearing = math.atan2(offset[1], offset[0])
            draw = rng.random()  # always drawn, so decoys do not shift the victims' noise
            if kind == _KIND_VICTIM:
                certainty = (1.0 - math.exp(-hits / cfg.hits_scale)) * \
                    (1.0 - cfg.range_certainty_loss * min(distance / cfg.max_range, 1.0))
            else:
                if draw >= cfg.false_alarm_rate:
                    continue
                lo, hi = cfg.false_alarm_certainty
                certainty = float(rng.uniform(lo, hi))
            found.append((certainty, point_W, distance, bearing, row, col,
                          1.0 if kind == _KIND_VICTIM else 0.0, parts_seen))
        found.sort(key=lambda f: -f[0])
        found = found[:cfg.max_detections]
        det = np.zeros(detection_size(cfg))
        det[0], det[1] = len(found), context.get_time()
        src = np.full(cfg.max_detections * len(SOURCE_FIELDS), -1.0)
        k = len(DETECTION_FIELDS)
        for i, (c, p, r, b, row, col, is_victim, parts) in enumerate(found):
            det[2 + i * k: 2 + (i + 1) * k] = [p[0], p[1], p[2], c, r, b, parts]
            src[i * 3: i * 3 + 3] = [row, col, is_victim]
        discrete_state.get_mutable_vector(self._det_index).SetFromVector(det)
        discrete_state.get_mutable_vector(self._src_index).SetFromVector(src)
        discrete_state.get_mutable_vector(self._counter_index).SetAtIndex(0, counter + 1.0)


def AddVictimSensor(*, builder: DiagramBuilder, plant: MultibodyPlant, scene_graph,
                    model_instance, renderer_name: str,
                    config: VictimSensorConfig | None = None, seed: int = 0, stream: int = 0,
                    frame_name: str = "camera", body_name: str = "chassis",
                    frame_names=None):
    """Adds the victim sensor of one robot: an RgbdSensor (label + depth) on the model's
    ``frame_name`` frame (x forward, z up) rendered by ``renderer_name`` and a
    :class:`VictimSensor` reading it. With ``frame_names`` (e.g. the four scanner frames), one
    camera per frame, all read by the one sensor (their traces pooled, as one USARSim sensor
    with a wider field of view). Returns (rgbd_sensor, victim_sensor) (the first camera; the
    others are named ``<model>.victim_camera_<k>``); the victim sensor's ``ins_pose`` input is
    left for the caller."""
    config = dataclasses.replace(config) if config else VictimSensorConfig()
    config.validate()
    if not scene_graph.HasRenderer(renderer_name):
        raise ValueError(f"renderer {renderer_name!r} is not registered with the SceneGraph; "
                         "call systems.range_scanner.AddSensorRenderers first")
    model_name = plant.GetModelInstanceName(model_instance)
    body = plant.GetBodyByName(body_name, model_instance)
    poses = []
    for name in (list(frame_names) if frame_names else [frame_name]):
        frame = model_frame(plant, model_instance, name, "victim sensor")
        if frame.body().index() != body.index():
            raise ValueError(f"frame {name!r} is not attached to the INS body {body_name!r}")
        poses.append(frame.GetFixedPoseInBodyFrame() @ RigidTransform(R_SCANNER_CAMERA))
    core = RenderCameraCore(renderer_name, config.camera_info(),
                            ClippingRange(0.01, config.max_range + 0.5), RigidTransform())
    color = ColorRenderCamera(core, False)
    depth = DepthRenderCamera(core, DepthRange(0.02, config.max_range + 0.4))
    victim = builder.AddSystem(VictimSensor(LabelVictimParts(plant, scene_graph), poses, config,
                                            seed=seed, stream=stream))
    victim.set_name(f"{model_name}.victim_sensor")
    cameras = []
    for v, X_BC in enumerate(poses):
        sensor = builder.AddSystem(RgbdSensor(plant.GetBodyFrameIdOrThrow(body.index()), X_BC,
                                              color, depth))
        sensor.set_name(f"{model_name}.victim_camera" + (f"_{v}" if v else ""))
        builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
        suffix = "" if v == 0 else f"_{v}"
        builder.Connect(sensor.label_image_output_port(),
                        victim.GetInputPort(f"label_image{suffix}"))
        builder.Connect(sensor.depth_image_32F_output_port(),
                        victim.GetInputPort(f"depth_image{suffix}"))
        cameras.append(sensor)
    return cameras[0], victim
