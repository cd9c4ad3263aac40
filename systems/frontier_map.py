"""FrontierMap: the team's shared exploration map as abstract state (thesis section 2.2.3).

The map is the cell-level domain's :class:`maxq.domains.usar.team_map.TeamMap` (per-robot
occupancy grids, their cell-wise merge and the frontier extraction), the same code, not a copy,
kept in this system's Context and updated from the 3D robots' sensors:

* ``robotK.terrain_observations`` (the :class:`~systems.terrain_categorizer.TerrainCategorizer`
  vector, decoded with :func:`~systems.observations.decode_observations`): each new scan
  (a serial number larger than the last one merged for that robot) is merged once. The robot's
  cell of the scan is marked visited; for each neighbour E, N, W, S:

  - ``blocked`` (a tall surface stands on the shared edge) is an *edge*: a wall is recorded on
    that side of the robot's cell (both sides of the edge, as the cell-level domain's
    ``Observation.walls``), and the neighbour's class is *not* taken from the categorizer's
    blocked fallback (NON_CLIMBABLE with too few points to fit). Only when the neighbour holds
    at least ``min_points_beyond_edge`` points (furniture flush with the edge, seen over it) is
    its plane-fit class recorded as well;
  - ``far_wall`` (across an unblocked edge, a tall surface on the neighbour's far edge with
    nothing seen beyond it) is a wall on the neighbour's far side, as the cell-level domain's
    ``Observation.far_walls``;
  - otherwise a known class (not -1) is recorded for the neighbour cell
    (:meth:`TeamMap.record_class`: the robot's latest reading wins in its own grid, the team
    merge is by precedence).

* ``robotK.ins_pose``: the cell under the INS position is marked visited (what the robot stands
  on proves the cell traversable) once the position is well inside it: within
  ``visit_fraction`` of the half cell from its centre (Chebyshev), so a robot that only noses
  over an edge (a bump, a robot rearing up an obstacle) does not visit the cell beyond. The
  class recorded with the visit is the map's class there if it is traversable (open, climbable,
  downhill) or a drop (a robot that fell into it), else OPEN, as the cell-level task does.

* ``robotK.victim_tags`` (optional): ``[serial, row, col]`` (build it with :func:`victim_tag`);
  a serial larger than the last one seen is a new tag: the cell's victim state becomes TAGGED and
  its class VICTIM (:meth:`TeamMap.record_victim_state`), and the tag is appended to the tag log
  (the ``victim_tags`` output, which the :class:`~systems.mission_monitor.MissionMonitor` scores).

* ``robotK.comms`` (optional, from :class:`~systems.fault_schedule.FaultSchedule`): [1 or 0];
  while connected and 0 the robot's messages are lost: its new scans and tags are dropped (their
  serials are taken as seen, so they are not merged later) and its visits not marked (a
  person's operator tags, sent from the base, still arrive).

* ``robotK.untrusted_scan`` (optional, the ScanAssembler's ``untrusted_scan``): [serial]; the
  scan of that serial was captured with a faulted scanner (blind or noisy) and is not merged:
  the team map takes no data from a failed sensor.

* ``robotK.operator_victim_tags`` (optional): the same ``[serial, row, col]`` format from the
  person operating the robot (:class:`~systems.teleop.MeshcatTeleop` in a semi-autonomous
  mission, where the robot's executive holds ``robotK.victim_tags``), with its own serial count;
  merged exactly as the robot's own tags (same log, same scoring).

The map knows only the grid (cell size and number of rows, world origin at the plan's south-west
corner, row 0 north) and the robots' start cells (where the grids are first centred); never the
world's ground truth.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem

from maxq.domains.usar.team_map import (
    UNKNOWN,
    TRAVERSABLE,
    VICTIM_TAGGED,
    TeamMap,
    frontier_clusters,
    frontier_mask,
)
from models.p3at import POSE_SIZE
from systems.observations import OBS_SIZE, decode_observations
from worlds.grid import Grid
from worlds.spec import NEIGHBOUR_STEPS, Terrain

TAG_FIELDS = ("serial", "row", "col")
TAG_SIZE = len(TAG_FIELDS)
SUMMARY_FIELDS = ("known_cells", "visited_cells", "frontier_cells", "frontier_clusters",
                  "scans_merged", "tags")


def victim_tag(serial: int, row: int, col: int) -> np.ndarray:
    """The ``robotK.victim_tags`` input value of a tag of cell (row, col); ``serial`` >= 1 counts
    the robot's tags (serial 0 = no tag yet)."""
    if int(serial) != serial or serial < 0:
        raise ValueError(f"victim_tag: serial must be an integer >= 0, got {serial!r}")
    return np.array([float(serial), float(row), float(col)])


@dataclasses.dataclass
class FrontierMapConfig:
    """Update rate and merging rules of the FrontierMap."""

    # Period of the map update (in seconds); every new scan, visit and tag is merged at the next
    # update (a scan takes ~10 s, a move ~1-2 s, so 0.1 s loses nothing).
    period: float = 0.1
    # Share the merged map with every robot (False: each robot plans on its own grid only).
    share: bool = True
    # A neighbour behind a blocked edge is classified too when it holds at least this many
    # scan points (an object flush with the edge, seen over it); fewer: only the edge is known.
    min_points_beyond_edge: int = 12
    # Half size of each robot's initial grid around its start (in cells; grids grow as needed).
    grid_half: int = 4
    # The INS position visits a cell within this fraction of the half cell from its centre
    # (Chebyshev; 1 = anywhere in the cell; 0.6 of a 0.6 m cell = 0.18 m).
    visit_fraction: float = 0.6

    def validate(self) -> None:
        if not self.period > 0:
            raise ValueError(f"FrontierMapConfig.period must be > 0 (in seconds), "
                             f"got {self.period!r}")
        if not 0 < self.visit_fraction <= 1:
            raise ValueError(f"FrontierMapConfig.visit_fraction must be in (0, 1], "
                             f"got {self.visit_fraction!r}")
        for name in ("min_points_beyond_edge", "grid_half"):
            value = getattr(self, name)
            if int(value) != value or value < 0:
                raise ValueError(f"FrontierMapConfig.{name} must be an integer >= 0, "
                                 f"got {value!r}")


@dataclasses.dataclass(frozen=True)
class VictimTag:
    """One victim tag as the FrontierMap logged it."""

    time: float  # simulated time of the update that merged it (in seconds)
    robot: str  # the tagging robot's name
    row: int
    col: int


@dataclasses.dataclass
class MapState:
    """The FrontierMap's abstract state.

    Attributes:
        team: the team map (per-robot grids and their merge).
        scan_serials / tag_serials: per robot, the last observation / tag serial merged.
        operator_tag_serials: per robot, the last ``operator_victim_tags`` serial merged.
        tags: every tag merged so far, in order.
        scans_merged: number of scans merged (all robots).
    """

    team: TeamMap
    scan_serials: list[int]
    tag_serials: list[int]
    tags: list[VictimTag]
    scans_merged: int = 0
    operator_tag_serials: list[int] = dataclasses.field(default_factory=list)

    def __deepcopy__(self, memo):
        # Drake clones abstract state at every update (twice), and the team map changes only
        # when a scan, a visit or a tag is merged: a copy shares it copy-on-write (the update
        # calls own_team before changing it, so the shared map is never written); the rest is
        # small and always copied.
        new = MapState(team=self.team, scan_serials=list(self.scan_serials),
                       tag_serials=list(self.tag_serials), tags=list(self.tags),
                       scans_merged=self.scans_merged,
                       operator_tag_serials=list(self.operator_tag_serials))
        new._team_shared = self._team_shared = True
        return new

    def own_team(self) -> None:
        """Makes the team map this state's own (before changing it)."""
        if getattr(self, "_team_shared", False):
            self.team = copy.deepcopy(self.team)
            self._team_shared = False


def summary(state: MapState) -> np.ndarray:
    """The :data:`SUMMARY_FIELDS` of a map state (the ``summary`` output)."""
    merged = state.team.merged
    return np.array([float((merged.cls != UNKNOWN).sum()), float(merged.visited.sum()),
                     float(frontier_mask(merged).sum()), float(len(frontier_clusters(merged))),
                     float(state.scans_merged), float(len(state.tags))])


class FrontierMap(LeafSystem):
    """The team map, updated from every robot's categorized scans, INS pose and victim tags.

    .. pydrake_system::

        name: FrontierMap
        input_ports:
        - robot1.terrain_observations
        - robot1.ins_pose
        - robot1.victim_tags (optional)
        - robot1.operator_victim_tags (optional)
        - robot1.comms (optional)
        - robot1.untrusted_scan (optional)
        - ...
        output_ports:
        - team_map
        - victim_tags
        - summary

    Per robot ``<name>`` (in the order given): ``<name>.terrain_observations``: the
    TerrainCategorizer's ``observations`` vector (serial, robot cell, per neighbour class, blocked
    flag ...; see :func:`~systems.observations.decode_observations`).
    ``<name>.ins_pose``: [x, y, z (m), roll, pitch, yaw (rad)], the INS estimate.
    ``<name>.victim_tags`` (optional, leave unconnected for none): [serial, row, col] of the
    robot's latest tag (:func:`victim_tag`). ``<name>.operator_victim_tags`` (optional): the
    same for the tags of a person operating the robot (its own serial count).
    ``<name>.comms`` (optional): [1 = the robot's messages arrive, 0 = they are lost].
    ``<name>.untrusted_scan`` (optional): [serial of a scan taken with a faulted scanner].

    ``team_map``: the :class:`~maxq.domains.usar.team_map.TeamMap` (abstract; read it, do not
    modify it). ``victim_tags``: the tuple of :class:`VictimTag` merged so far (abstract).
    ``summary``: :data:`SUMMARY_FIELDS` of the merged map (cells with a known class, visited
    cells, frontier cells, frontier clusters, scans merged, tags).

    State (abstract, one :class:`MapState`), changed only by a periodic unrestricted update every
    ``config.period`` s; no output depends on an input directly (no feedthrough), so executives
    can read the map and feed it in one loop.

    Args:
        robots: the robots' names (port prefixes), e.g. ``["robot1", "robot2"]``.
        starts: each robot's start cell (row, col) (where its grid is first centred).
        cell_size: the grid's cell edge (in metres).
        num_rows: the plan's number of cell rows (row 0 north; ``spec.height``).
        config: update period and merging rules.
    """

    def __init__(self, robots, starts, *, cell_size: float, num_rows: int,
                 config: FrontierMapConfig | None = None):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else FrontierMapConfig()
        config.validate()
        self._robots = [str(r) for r in robots]
        starts = [(int(r), int(c)) for r, c in starts]
        if not self._robots:
            raise ValueError("FrontierMap needs at least one robot name")
        if len(set(self._robots)) != len(self._robots):
            raise ValueError(f"FrontierMap: repeated robot name in {self._robots}")
        if len(starts) != len(self._robots):
            raise ValueError(f"FrontierMap: {len(self._robots)} robots "
                             f"({', '.join(self._robots)}) but {len(starts)} start cells")
        if not cell_size > 0:
            raise ValueError(f"FrontierMap: cell_size must be > 0 (in metres), got {cell_size!r}")
        if int(num_rows) != num_rows or num_rows < 1:
            raise ValueError(f"FrontierMap: num_rows must be a positive integer, got {num_rows!r}")
        self._grid = Grid(cell_size, num_rows)
        n = len(self._robots)
        initial = MapState(team=TeamMap(n, starts, share=config.share, half=config.grid_half),
                           scan_serials=[0] * n, tag_serials=[0] * n, tags=[],
                           operator_tag_serials=[0] * n)
        self._state_index = self.DeclareAbstractState(Value[object](initial))
        self._obs_inputs, self._pose_inputs, self._tag_inputs = [], [], []
        self._operator_tag_inputs, self._comms_inputs, self._untrusted_inputs = [], [], []
        for name in self._robots:
            self._obs_inputs.append(
                self.DeclareVectorInputPort(f"{name}.terrain_observations", OBS_SIZE))
            self._pose_inputs.append(self.DeclareVectorInputPort(f"{name}.ins_pose", POSE_SIZE))
            self._tag_inputs.append(self.DeclareVectorInputPort(f"{name}.victim_tags", TAG_SIZE))
            self._operator_tag_inputs.append(
                self.DeclareVectorInputPort(f"{name}.operator_victim_tags", TAG_SIZE))
            self._comms_inputs.append(self.DeclareVectorInputPort(f"{name}.comms", 1))
            self._untrusted_inputs.append(
                self.DeclareVectorInputPort(f"{name}.untrusted_scan", 1))
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.period, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)
        ticket = {self.abstract_state_ticket(self._state_index)}
        self.DeclareAbstractOutputPort(
            "team_map", lambda: Value[object](initial.team), self._calc_team_map,
            prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort(
            "victim_tags", lambda: Value[object](()), self._calc_tags,
            prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "summary", BasicVector(len(SUMMARY_FIELDS)), self._calc_summary,
            prerequisites_of_calc=ticket)

    @property
    def config(self) -> FrontierMapConfig:
        return dataclasses.replace(self._config)

    @property
    def robots(self) -> list[str]:
        return list(self._robots)

    def _robot_index(self, robot: str) -> int:
        if robot not in self._robots:
            raise ValueError(f"unknown robot {robot!r}; this FrontierMap has "
                             f"{', '.join(self._robots)}")
        return self._robots.index(robot)

    def observations_input(self, robot: str):
        return self._obs_inputs[self._robot_index(robot)]

    def ins_pose_input(self, robot: str):
        return self._pose_inputs[self._robot_index(robot)]

    def victim_tags_input(self, robot: str):
        return self._tag_inputs[self._robot_index(robot)]

    def operator_victim_tags_input(self, robot: str):
        return self._operator_tag_inputs[self._robot_index(robot)]

    def comms_input(self, robot: str):
        return self._comms_inputs[self._robot_index(robot)]

    def untrusted_scan_input(self, robot: str):
        return self._untrusted_inputs[self._robot_index(robot)]

    def get_map_state(self, context) -> MapState:
        """The map state in ``context`` (this system's context; read only)."""
        return context.get_abstract_state(self._state_index).get_value()

    # ---- the update ----------------------------------------------------------------------------
    def _update(self, context, state):
        s: MapState = state.get_mutable_abstract_state(self._state_index).get_value()
        for k in range(len(self._robots)):
            comms = self._comms_inputs[k]
            if comms.HasValue(context) and comms.Eval(context)[0] < 0.5:
                self._drop_messages(context, s, k)
                continue
            self._merge_scan(context, s, k)
            pose = np.asarray(self._pose_inputs[k].Eval(context), dtype=float)
            cell = self._visited_cell(pose[0], pose[1])
            if cell is not None:
                self._mark_visit(s, k, cell)
            port = self._tag_inputs[k]
            if port.HasValue(context):
                self._merge_tag(context, s, k, np.asarray(port.Eval(context), dtype=float),
                                s.tag_serials)
            port = self._operator_tag_inputs[k]
            if port.HasValue(context):
                self._merge_tag(context, s, k, np.asarray(port.Eval(context), dtype=float),
                                s.operator_tag_serials)

    def _drop_messages(self, context, s: MapState, k: int) -> None:
        """Robot k's messages are lost: its new scan and tags are taken as seen, unmerged."""
        s.scan_serials[k] = max(s.scan_serials[k],
                                int(self._obs_inputs[k].Eval(context)[0]))
        port = self._tag_inputs[k]
        if port.HasValue(context):
            s.tag_serials[k] = max(s.tag_serials[k], int(round(port.Eval(context)[0])))
        port = self._operator_tag_inputs[k]  # a person's tags come from the base, not the robot
        if port.HasValue(context):
            self._merge_tag(context, s, k, np.asarray(port.Eval(context), dtype=float),
                            s.operator_tag_serials)

    def _merge_scan(self, context, s: MapState, k: int) -> None:
        obs = np.asarray(self._obs_inputs[k].Eval(context), dtype=float)
        if int(obs[0]) <= s.scan_serials[k]:
            return
        untrusted = self._untrusted_inputs[k]
        if untrusted.HasValue(context) and int(untrusted.Eval(context)[0]) == int(obs[0]):
            s.scan_serials[k] = int(obs[0])  # taken with a faulted scanner: not merged
            return
        serial, (row, col), cells = decode_observations(obs)
        s.own_team()
        team = s.team
        self._mark_visit(s, k, (row, col))
        for heading, cell in enumerate(cells):
            dr, dc = NEIGHBOUR_STEPS[heading]
            assert (cell["row"], cell["col"]) == (row + dr, col + dc), "neighbour order E N W S"
            if cell["blocked"]:
                team.record_wall(k, row, col, heading)
                if cell["n_points"] < self._config.min_points_beyond_edge:
                    continue
            elif cell["far_wall"]:
                team.record_wall(k, cell["row"], cell["col"], heading)
            if cell["terrain"] != UNKNOWN:
                team.record_class(k, cell["row"], cell["col"], cell["terrain"])
        s.scan_serials[k] = serial
        s.scans_merged += 1

    def _visited_cell(self, x: float, y: float) -> tuple[int, int] | None:
        """The cell whose centre (x, y) is within visit_fraction of the half cell, or None."""
        return self._grid.cell_near_center(x, y, self._config.visit_fraction)

    @staticmethod
    def _mark_visit(s: MapState, k: int, cell: tuple[int, int]) -> None:
        own = s.team.robots[k]
        if own.is_visited(*cell):
            return
        here = s.team.view(k).class_at(*cell)
        felt = here if here in TRAVERSABLE or here == int(Terrain.DROP) else int(Terrain.OPEN)
        s.own_team()
        s.team.record_visit(k, cell[0], cell[1], felt)

    def _merge_tag(self, context, s: MapState, k: int, tag: np.ndarray,
                   serials: list[int]) -> None:
        """Merges ``tag`` of robot k if its serial is above ``serials[k]`` (the tag source's
        last serial merged: ``s.tag_serials`` or ``s.operator_tag_serials``)."""
        serial = int(round(tag[0]))
        if serial <= serials[k]:
            return
        row, col = int(round(tag[1])), int(round(tag[2]))
        s.own_team()
        s.team.record_victim_state(k, row, col, VICTIM_TAGGED)
        s.team.record_class(k, row, col, int(Terrain.VICTIM))
        s.tags.append(VictimTag(time=float(context.get_time()), robot=self._robots[k], row=row,
                                col=col))
        serials[k] = serial

    # ---- outputs -------------------------------------------------------------------------------
    def _calc_team_map(self, context, output):
        output.set_value(self.get_map_state(context).team)

    def _calc_tags(self, context, output):
        output.set_value(tuple(self.get_map_state(context).tags))

    def _calc_summary(self, context, output):
        output.SetFromVector(summary(self.get_map_state(context)))


__all__ = ["FrontierMap", "FrontierMapConfig", "MapState", "SUMMARY_FIELDS", "TAG_SIZE",
           "VictimTag", "summary", "victim_tag"]
