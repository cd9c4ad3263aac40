"""MissionMonitor: the ground-truth metrics of a 3D mission (DESIGN.md "Metrics").

The monitor is the only system of a mission that reads the world's ground truth (the world spec,
the plant's contact results, the ground-truth poses); nothing reads its outputs back into the
robots. Every ``period`` seconds it

* scores the team map against the plan: ``explored_fraction`` = real cells of the plan whose
  class is known in the merged team map / all real cells (:func:`explored_fraction`);
* scores the victim tags (:func:`score_tags`): a victim is found when some tag lies within one
  cell (Chebyshev distance <= 1) of it, a tag is false when no victim lies within one cell;
* counts ``collisions`` from the plant's contact results: a collision is the *start* of a contact
  between a robot's body (chassis or wheel) and a non-climbable obstacle (a wall or post, large
  rubble, a chair, a desk, a decoy), a victim or another robot; a contact that lasts is counted
  once, and so is one that breaks and remakes within ``separation_time`` (a robot pushing
  against a wall chatters in and out of contact). The floor, the ramps and the small rubble
  are driven on, not collided with. Static world geometry is anchored on the world body
  (:mod:`diagrams.static_geometry`), so the contacts are resolved through their *geometry* ids
  (:func:`collision_labels`);
* counts ``incapacitations`` (thesis footnote 16: "stuck and unable to perform exploration, i.e.
  flipping over, stuck in rubble"; DESIGN.md: a robot flipped or stuck, *unable to go on*):

  - a robot whose ground-truth chassis z axis tilts more than ``flip_angle`` from the vertical
    (flipped), or whose chassis is ``fall_depth`` below the height it has on a flat floor (fell
    into a drop), is incapacitated at once;
  - a *stuck run* begins when the move controller reported STUCK on ``stuck_primitives``
    primitives in a row (one STUCK alone is a bump that the next primitive usually backs out
    of); the ground-truth cell of the robot then is the run's cell. The run *recovers* when a
    later primitive (the robot's own or an operator's) finishes with the robot's ground-truth
    position well inside another cell (within ``progress_fraction`` of the half cell from that
    cell's centre, Chebyshev, so a robot rocking on an edge does not "move"): it is then
    counted in ``stuck_recoveries`` (with its log), not as an incapacitation. A run that has
    not recovered within ``recovery_window`` seconds of simulated time is one incapacitation,
    logged at the time the run began. A run still open when the mission ends, its window not
    over, is not judged: :meth:`MissionMonitor.metrics` reports it as ``stuck_at_end`` (with
    its log), not as an incapacitation. (A robot with work left keeps its mission going, so a
    robot that cannot go on is judged within the window; a run open at the end is one whose
    mission was over, such as a robot that climbed onto rubble with two STUCK reports, swept
    its last cells from there and had nothing left to do, or a mission cut by its time limit);
  - each robot counts at most once per incapacity: while it is flipped, fallen or stuck no new
    incapacity begins (a flip during an open stuck run is the one incapacity, the flip); it is
    able again when righted, or (stuck) when a primitive moves it to another cell as above, and
    a later incapacity counts again;

and every ``sample_period`` seconds it appends a row to the time series (explored fraction,
victims, counters, each robot's ground-truth and INS pose; its ``incapacitations`` column counts
a stuck run once it is judged, i.e. ``recovery_window`` after it began).
:meth:`MissionMonitor.write` writes ``metrics.json`` (format :data:`FORMAT_VERSION`) and
``timeseries.csv``, each atomically.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
from pathlib import Path

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem

from maxq.domains.usar.team_map import UNKNOWN, OccupancyGrid
from fileio import write_text
from models.p3at import CHASSIS_HEIGHT, POSE_SIZE
from systems.primitives import STATUS_SIZE, Status
from worlds.sdf import parse_object_name
from worlds.spec import WorldSpec

# 2: incapacitations count stuck runs only when the robot does not go on (recovery_window);
#    stuck_recoveries and stuck_recovery_log added.
# 3: a stuck run still open at the end (not judged) is stuck_at_end (and stuck_at_end_log), no
#    longer an incapacitation.
FORMAT_VERSION = 3
# Object kinds (worlds.sdf.OBJECT_KINDS) a robot must not touch.
OBSTACLE_KINDS = ("large_rubble", "chair", "desk", "victim", "decoy")
# Bodies of the world structure a robot must not touch.
OBSTACLE_STRUCTURE_BODIES = ("walls",)
METRIC_FIELDS = ("explored_fraction", "victims_found", "victims_total", "false_tags",
                 "collisions", "incapacitations", "sim_time_s")
SERIES_FIELDS = ("time_s", "explored_fraction", "victims_found", "false_tags", "collisions",
                 "incapacitations")
POSE_COLUMNS = ("x", "y", "yaw")


@dataclasses.dataclass
class MissionMonitorConfig:
    """Polling rates and incapacitation thresholds of the MissionMonitor."""

    # Period of the contact / pose / status poll (in seconds).
    period: float = 0.05
    # Period of the time series (in seconds).
    sample_period: float = 1.0
    # Tilt of the chassis z axis from the vertical beyond which a robot is flipped (in radians;
    # 60 deg; a robot on its back is at 180 deg).
    flip_angle: float = math.radians(60.0)
    # A chassis this far below its flat-floor height fell into a drop (in metres; the pits are
    # 0.40 m deep, the ramps descend 0.15 m).
    fall_depth: float = 0.25
    # Consecutive STUCK primitives that begin a stuck run.
    stuck_primitives: int = 2
    # A stuck run with no primitive moving the robot to another cell within this time is an
    # incapacitation (in seconds of simulated time). 60 s: a SCAN takes 3-8 s and a move or a
    # rotation 1-3 s, so an executive backing out, turning, scanning and driving on needs well
    # under 30 s (World 3's recovered runs took 4-10 s); a Human Control hand-over (the scripted operator answers after 30 s, then
    # drives) about 35-45 s. A robot that has not left its cell for a minute is not exploring.
    recovery_window: float = 60.0
    # A primitive ends in another cell when the ground-truth position is within this fraction of
    # the half cell from that cell's centre (Chebyshev; 1 = anywhere in the cell).
    progress_fraction: float = 0.6
    # A contact that breaks and remakes within this time is the same collision (in seconds).
    separation_time: float = 0.5

    def validate(self) -> None:
        for name in ("period", "sample_period", "flip_angle", "fall_depth", "separation_time",
                     "recovery_window"):
            if not getattr(self, name) > 0:
                raise ValueError(f"MissionMonitorConfig.{name} must be > 0, "
                                 f"got {getattr(self, name)!r}")
        if not 0 < self.progress_fraction <= 1:
            raise ValueError(f"MissionMonitorConfig.progress_fraction must be in (0, 1], "
                             f"got {self.progress_fraction!r}")
        if int(self.stuck_primitives) != self.stuck_primitives or self.stuck_primitives < 1:
            raise ValueError(f"MissionMonitorConfig.stuck_primitives must be an integer >= 1, "
                             f"got {self.stuck_primitives!r}")


# ---- scoring (pure functions) ----------------------------------------------------------------
def explored_fraction(grid: OccupancyGrid, spec: WorldSpec, real: np.ndarray | None = None
                      ) -> float:
    """Real cells of ``spec`` whose class is known in ``grid`` / all real cells. ``real``: the
    (height, width) mask of real cells, if already computed (``spec.terrain_grid() != -1``)."""
    real = spec.terrain_grid() != -1 if real is None else real
    # The grid's window inside the world (the grid may extend beyond it, or lie partly outside).
    n, m = grid.cls.shape
    r0, c0 = max(grid.row0, 0), max(grid.col0, 0)
    r1, c1 = min(grid.row0 + n, spec.height), min(grid.col0 + m, spec.width)
    known = 0.0
    if r0 < r1 and c0 < c1:
        window = grid.cls[r0 - grid.row0:r1 - grid.row0, c0 - grid.col0:c1 - grid.col0]
        known = float(real[r0:r1, c0:c1][window != UNKNOWN].sum())
    return known / float(real.sum())


def score_tags(tags, victims) -> tuple[int, int]:
    """(victims found, false tags) of tags with ``row`` / ``col`` attributes against the victim
    cells ``victims`` ((row, col) pairs, ``spec.victims``): a victim is found when a tag lies
    within one cell of it; a tag is false when no victim lies within one cell."""

    def near(tag, v):
        return max(abs(tag.row - v[0]), abs(tag.col - v[1])) <= 1

    found = sum(1 for v in victims if any(near(t, v) for t in tags))
    false = sum(1 for t in tags if not any(near(t, v) for v in victims))
    return found, false


def collision_labels(rescue) -> dict:
    """Collision GeometryId -> label for the geometries a collision is counted against, from a
    :class:`diagrams.rescue.RescueDiagram`: a robot's geometries map to the robot's name, an
    obstacle's to its body name (``walls``, ``large_rubble_r2_c3``, ``victim_r1_c4``, ...).
    Geometries not in the map (the floor, ramps, small rubble) are ignored by the monitor."""
    inspector = rescue.scene_graph.model_inspector()
    robot_of_instance = {int(r.model_instance): name for name, r in rescue.robots.items()}
    structure = int(rescue.world.structure)
    out = {}
    for gid in inspector.GetAllGeometryIds():
        if inspector.GetProximityProperties(gid) is None:
            continue
        body = rescue.body_of_geometry(gid)
        instance = int(body.model_instance())
        if instance in robot_of_instance:
            out[gid] = robot_of_instance[instance]
        elif instance == structure:
            if body.name() in OBSTACLE_STRUCTURE_BODIES:
                out[gid] = body.name()
        else:
            parsed = parse_object_name(body.name())
            if parsed is not None and parsed[0] in OBSTACLE_KINDS:
                out[gid] = body.name()
    return out


# ---- the system ------------------------------------------------------------------------------
@dataclasses.dataclass
class MonitorState:
    """The MissionMonitor's abstract state (see the module docstring)."""

    contacts: dict = dataclasses.field(default_factory=dict)  # (robot, other) -> last seen (s)
    collisions: list = dataclasses.field(default_factory=list)  # (time, robot, other)
    incapacitations: list = dataclasses.field(default_factory=list)  # (time, robot, reason)
    incapacitated: dict = dataclasses.field(default_factory=dict)  # robot -> reason or ""
    stuck_run: dict = dataclasses.field(default_factory=dict)  # robot -> consecutive STUCKs
    # robot -> (start time, row, col) of its open stuck run (not yet recovered), or None
    stuck_since: dict = dataclasses.field(default_factory=dict)
    stuck_recoveries: list = dataclasses.field(default_factory=list)  # (start, end, robot)
    last_seq: dict = dataclasses.field(default_factory=dict)  # robot -> last finished seq
    explored_fraction: float = 0.0
    victims_found: int = 0
    false_tags: int = 0
    series: list = dataclasses.field(default_factory=list)  # rows (tuples) of series_columns()

    def __deepcopy__(self, memo):
        # Drake clones abstract state at every update: copy the containers, share their
        # immutable items (tuples, strings, numbers), so a long series costs little. (Every
        # field is a number or one of these dicts and lists.)
        new = MonitorState.__new__(MonitorState)
        new.__dict__.update({k: v.copy() if type(v) in (dict, list) else v
                             for k, v in self.__dict__.items()})
        return new


class MissionMonitor(LeafSystem):
    """Ground-truth mission metrics and their time series.

    .. pydrake_system::

        name: MissionMonitor
        input_ports:
        - contact_results
        - team_map
        - victim_tags
        - robot1.ground_truth_pose
        - robot1.ins_pose
        - robot1.status
        - ...
        output_ports:
        - metrics

    ``contact_results``: the plant's ContactResults (abstract). ``team_map``: the FrontierMap's
    TeamMap (abstract). ``victim_tags``: the FrontierMap's tuple of VictimTag (abstract).
    Per robot: ``<name>.ground_truth_pose`` [x, y, z (m), roll, pitch, yaw (rad)] (GROUND
    TRUTH), ``<name>.ins_pose`` (same layout, the INS estimate, for the time series only),
    ``<name>.status`` [state, seq, ...] of the move controller. ``metrics``: the
    :data:`METRIC_FIELDS` at the last poll (``sim_time_s`` = that poll's time; an open stuck run
    counts as an incapacitation there, as if the mission ended at that poll).

    State (abstract, one :class:`MonitorState`), updated by periodic unrestricted events; no
    output depends on an input directly.

    Args:
        spec: the world spec (GROUND TRUTH: cells, victims).
        robots: the robots' names (port prefixes).
        labels: collision GeometryId -> label (:func:`collision_labels`).
        config: rates and thresholds.
    """

    def __init__(self, spec: WorldSpec, robots, labels: dict,
                 config: MissionMonitorConfig | None = None):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else MissionMonitorConfig()
        config.validate()
        self._spec = spec
        self._grid = spec.grid
        self._real = spec.terrain_grid() != -1
        self._victims = tuple(spec.victims)
        self._robots = [str(r) for r in robots]
        if not self._robots:
            raise ValueError("MissionMonitor needs at least one robot name")
        self._labels = dict(labels)
        labelled = set(self._labels.values())
        missing = [r for r in self._robots if r not in labelled]
        if missing:
            raise ValueError(f"MissionMonitor: robots {missing} have no collision geometry in "
                             "labels (see collision_labels)")
        initial = MonitorState(incapacitated={r: "" for r in self._robots},
                               stuck_run={r: 0 for r in self._robots},
                               stuck_since={r: None for r in self._robots},
                               last_seq={r: 0 for r in self._robots})
        self._state_index = self.DeclareAbstractState(Value[object](initial))
        self._contact_input = self.DeclareAbstractInputPort(
            "contact_results", Value[ContactResults](ContactResults()))
        self._map_input = self.DeclareAbstractInputPort("team_map", Value[object](None))
        self._tags_input = self.DeclareAbstractInputPort("victim_tags", Value[object](()))
        self._truth_inputs, self._ins_inputs, self._status_inputs = [], [], []
        for name in self._robots:
            self._truth_inputs.append(
                self.DeclareVectorInputPort(f"{name}.ground_truth_pose", POSE_SIZE))
            self._ins_inputs.append(self.DeclareVectorInputPort(f"{name}.ins_pose", POSE_SIZE))
            self._status_inputs.append(
                self.DeclareVectorInputPort(f"{name}.status", STATUS_SIZE))
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.period, 0.0, self._poll)
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.sample_period, 0.0, self._sample)
        self.DeclareVectorOutputPort(
            "metrics", BasicVector(len(METRIC_FIELDS)), self._calc_metrics,
            prerequisites_of_calc={self.abstract_state_ticket(self._state_index)})

    @property
    def config(self) -> MissionMonitorConfig:
        return dataclasses.replace(self._config)

    @property
    def robots(self) -> list[str]:
        return list(self._robots)

    def get_monitor_state(self, context) -> MonitorState:
        """The monitor's state in its ``context`` (read only)."""
        return context.get_abstract_state(self._state_index).get_value()

    # ---- updates -------------------------------------------------------------------------------
    def _current_contacts(self, context) -> frozenset:
        results: ContactResults = self._contact_input.Eval(context)
        pairs = set()
        pairs_ab = [results.point_pair_contact_info(i).point_pair()
                    for i in range(results.num_point_pair_contacts())]
        ids = [(pair.id_A, pair.id_B) for pair in pairs_ab]
        for i in range(results.num_hydroelastic_contacts()):
            surface = results.hydroelastic_contact_info(i).contact_surface()
            ids.append((surface.id_M(), surface.id_N()))
        robots = set(self._robots)
        for a, b in ids:
            la, lb = self._labels.get(a), self._labels.get(b)
            if la is None or lb is None or la == lb:
                continue
            if la in robots and lb in robots:
                pairs.add(tuple(sorted((la, lb))))
            elif la in robots:
                pairs.add((la, lb))
            elif lb in robots:
                pairs.add((lb, la))
        return frozenset(pairs)

    def _poll(self, context, state):
        t = float(context.get_time())
        s: MonitorState = state.get_mutable_abstract_state(self._state_index).get_value()
        for pair in sorted(self._current_contacts(context)):
            last = s.contacts.get(pair)
            if last is None or t - last > self._config.separation_time:
                s.collisions.append((t, pair[0], pair[1]))
            s.contacts[pair] = t
        for k, name in enumerate(self._robots):
            self._judge_incapacity(context, s, k, name, t)
        grid = self._map_input.Eval(context)
        if grid is not None:
            s.explored_fraction = explored_fraction(grid.merged, self._spec, self._real)
        s.victims_found, s.false_tags = score_tags(self._tags_input.Eval(context), self._victims)

    def _judge_incapacity(self, context, s: MonitorState, k: int, name: str, t: float) -> None:
        """Flips, falls and stuck runs of robot k at this poll (see the module docstring)."""
        cfg = self._config
        pose = np.asarray(self._truth_inputs[k].Eval(context), dtype=float)
        # The chassis z axis against the world's: cos(roll) cos(pitch) (any RPY representation).
        physical = ""
        if math.cos(pose[3]) * math.cos(pose[4]) < math.cos(cfg.flip_angle):
            physical = "flipped"
        elif pose[2] < CHASSIS_HEIGHT - cfg.fall_depth:
            physical = "fell"
        state, seq = np.asarray(self._status_inputs[k].Eval(context), dtype=float)[:2]
        state, seq = int(state), int(seq)
        finished = seq != s.last_seq[name] and state in (Status.DONE, Status.STUCK)
        if finished:
            s.last_seq[name] = seq
            s.stuck_run[name] = s.stuck_run[name] + 1 if state == Status.STUCK else 0
        if physical:
            if not s.incapacitated[name]:
                s.incapacitations.append((t, name, physical))
            s.incapacitated[name] = physical
            s.stuck_since[name] = None  # the flip or fall is this incapacity
            return
        if s.incapacitated[name] in ("flipped", "fell"):
            s.incapacitated[name] = ""  # righted (an operator): able again
        since = s.stuck_since[name]
        if finished and since is not None:
            cell = self._cell_well_inside(pose[0], pose[1])
            if cell is not None and cell != since[1:]:
                # A primitive moved the robot on: the stuck run is over.
                if s.incapacitated[name] == "stuck":
                    s.incapacitated[name] = ""  # counted already; able again
                else:
                    s.stuck_recoveries.append((since[0], t, name))
                s.stuck_since[name] = since = None
                s.stuck_run[name] = 0
        if since is None and not s.incapacitated[name] and \
                s.stuck_run[name] >= cfg.stuck_primitives:
            row, col = self._grid.cell_of(pose[0], pose[1])
            s.stuck_since[name] = since = (t, row, col)
        if since is not None and not s.incapacitated[name] and \
                t - since[0] >= cfg.recovery_window - 1e-9:
            s.incapacitations.append((since[0], name, "stuck"))
            s.incapacitated[name] = "stuck"

    def _cell_well_inside(self, x: float, y: float) -> tuple[int, int] | None:
        """The cell whose centre (x, y) is within progress_fraction of the half cell, or None."""
        return self._grid.cell_near_center(x, y, self._config.progress_fraction)

    @staticmethod
    def _open_runs(s: MonitorState) -> list:
        """(start time, robot) of every stuck run not judged yet (neither recovered nor past its
        window), in time order."""
        return sorted((since[0], name) for name, since in s.stuck_since.items()
                      if since is not None and s.incapacitated.get(name) != "stuck")

    def _sample(self, context, state):
        s: MonitorState = state.get_mutable_abstract_state(self._state_index).get_value()
        row = [float(context.get_time()), s.explored_fraction, s.victims_found, s.false_tags,
               len(s.collisions), len(s.incapacitations)]
        for k in range(len(self._robots)):
            truth = np.asarray(self._truth_inputs[k].Eval(context), dtype=float)
            ins = np.asarray(self._ins_inputs[k].Eval(context), dtype=float)
            row += [truth[0], truth[1], truth[5], ins[0], ins[1], ins[5]]
        s.series.append(tuple(float(x) for x in row))

    # ---- outputs and files ---------------------------------------------------------------------
    def _calc_metrics(self, context, output):
        s = self.get_monitor_state(context)
        output.SetFromVector([s.explored_fraction, s.victims_found, len(self._victims),
                              s.false_tags, len(s.collisions),
                              len(s.incapacitations), context.get_time()])

    def series_columns(self) -> list[str]:
        """Column names of the time series."""
        cols = list(SERIES_FIELDS)
        for name in self._robots:
            for src in ("truth", "ins"):
                cols += [f"{name}.{src}_{c}" for c in POSE_COLUMNS]
        return cols

    def metrics(self, context, *, wall_time_s: float = float("nan"),
                control_mode: str = "autonomous", human_requests=(0, 0)) -> dict:
        """The DESIGN.md metrics at the last poll of the monitor's ``context``.

        ``wall_time_s``, ``control_mode`` and ``human_requests`` (necessary, unnecessary) come
        from the caller (the mission runner and the operator model know them); an unknown
        wall time is written as null. A stuck run still open (not recovered, its recovery window
        not over) is not judged: it is counted in ``stuck_at_end``, not as an incapacitation."""
        s = self.get_monitor_state(context)
        incapacitations = sorted(s.incapacitations)
        open_runs = self._open_runs(s)
        necessary, unnecessary = (int(x) for x in human_requests)
        return {
            "explored_fraction": float(s.explored_fraction),
            "victims_found": int(s.victims_found),
            "victims_total": len(self._victims),
            "false_tags": int(s.false_tags),
            "collisions": len(s.collisions),
            "incapacitations": len(incapacitations),
            "stuck_recoveries": len(s.stuck_recoveries),
            "stuck_at_end": len(open_runs),
            "human_requests": necessary + unnecessary,
            "human_requests_necessary": necessary,
            "human_requests_unnecessary": unnecessary,
            "sim_time_s": float(context.get_time()),
            "wall_time_s": float(wall_time_s) if math.isfinite(wall_time_s) else None,
            "control_mode": str(control_mode),
            "world": self._spec.name,
            "robots": list(self._robots),
            "collision_log": [[t, a, b] for t, a, b in s.collisions],
            "incapacitation_log": [[t, r, why] for t, r, why in incapacitations],
            "stuck_recovery_log": [[t0, t1, r] for t0, t1, r in s.stuck_recoveries],
            "stuck_at_end_log": [[t, r] for t, r in open_runs],
            "tag_log": self._tag_log(context),
        }

    def _tag_log(self, context) -> list:
        """[time (s), robot, row, col, true] of every victim tag (true: within one cell of a
        victim, as :func:`score_tags` scores it)."""
        if not self._tags_input.HasValue(context):
            return []
        return [[float(t.time), str(t.robot), int(t.row), int(t.col),
                 score_tags([t], self._victims)[1] == 0]
                for t in self._tags_input.Eval(context)]

    def series(self, context) -> dict[str, np.ndarray]:
        """The time series so far as column name -> array (what ``timeseries.csv`` holds)."""
        cols = self.series_columns()
        body = np.array(self.get_monitor_state(context).series, dtype=float).reshape(-1, len(cols))
        return {name: body[:, i] for i, name in enumerate(cols)}

    def write(self, context, out_dir, *, extra: dict | None = None,
              **metrics_kwargs) -> tuple[Path, Path]:
        """Writes ``metrics.json`` and ``timeseries.csv`` into ``out_dir`` (created), each
        atomically (:mod:`fileio`); returns both paths. ``metrics_kwargs`` go to :meth:`metrics`;
        ``extra`` entries (the caller's own numbers) are added to ``metrics.json``."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        data = {"format_version": FORMAT_VERSION, **self.metrics(context, **metrics_kwargs),
                **(extra or {})}
        metrics_path = write_text(out / "metrics.json", json.dumps(data, indent=2) + "\n")
        text = io.StringIO()
        writer = csv.writer(text, lineterminator="\n")
        writer.writerow(self.series_columns())
        for row in self.get_monitor_state(context).series:
            writer.writerow([f"{x:.9g}" for x in row])
        series_path = write_text(out / "timeseries.csv", text.getvalue())
        return metrics_path, series_path


def read_timeseries(path) -> dict[str, np.ndarray]:
    """A ``timeseries.csv`` as column name -> float array."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    return {name: body[:, i] for i, name in enumerate(header)}


__all__ = ["FORMAT_VERSION", "METRIC_FIELDS", "MissionMonitor", "MissionMonitorConfig",
           "MonitorState", "collision_labels", "explored_fraction", "read_timeseries",
           "score_tags"]
