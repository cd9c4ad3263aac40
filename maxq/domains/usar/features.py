"""The features one robot decides on (:class:`RobotState`), a pure function of the team state.

Observation (built from the team map only, never from ground truth):
    Navigate features ``nav`` (192 values per direction): the robot's heading in the D_E frame
    (FRONT = the heading of the first move of the planned path to the target frontier), the class
    of the front cell (free-unvisited / free-visited / climbable-or-ramp) and of the left and right
    cells (the same or blocked: a wall, an obstacle, a drop, a victim, a teammate, or a dead-end
    pocket of section 4.3); plus the small features of the higher subtasks (:class:`RobotState`).

Use: :func:`maxq.domains.usar.claims.settle` surveys a robot's map and settles its claim (the
part that changes team state) and returns a :class:`Survey`; :func:`robot_state` turns that
survey into the :class:`RobotState`. The other functions here are the pure map queries both
use (reachable targets, sub-scene tiles and slots, exploration cones, victim candidates).
:func:`mission_over` says when a robot's episode ends.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from maxq.domains.usar.interface import HEADING_STEPS
from maxq.domains.usar.obstacle_avoidance import Pocket, concave_pocket
from maxq.domains.usar.planning import DistanceMap
from maxq.domains.usar.team_map import TRAVERSABLE, VICTIM_NONE, OccupancyGrid, frontier_mask
from worlds.spec import Terrain

# Neighbour codes of the Navigate features.
FREE_NEW, FREE_SEEN, RISKY, BLOCKED = 0, 1, 2, 3
NAV_SIZE = 4 * 3 * 4 * 4  # heading in the D_E frame x front x left x right codes
NTU_SIZE = 3 ** 4  # per cone: absent / holds the nearest frontier / farther
ROOT_SLOT_VALUES = 7  # absent, or distance bucket (3) x frontier-size bucket (2)
ROOT_SIZE = 2 * 2 * ROOT_SLOT_VALUES ** 2  # claim? x disabled? x two slots
SS_SIZE = 2 * 2  # candidate in range? x disabled?
EVIDENCE_EDGES = (-3.0, -1.0, 1.0, 3.0, 5.0)  # log-likelihood-ratio bucket edges (victim : decoy)
HIGH_CERTAINTY_BUCKET = 4  # buckets >= this one are "high certainty" (llr >= 3)
HIGH_CERTAINTY_LLR = EVIDENCE_EDGES[HIGH_CERTAINTY_BUCKET - 1]  # 3.0: its lower edge
VI_SCAN_BUCKETS = 4  # scans of the candidate: 0, 1, 2, 3+
VI_SIZE = (len(EVIDENCE_EDGES) + 1) * VI_SCAN_BUCKETS  # evidence bucket x scans bucket

Cell = tuple[int, int]
# Reachable target cell -> (planning cost of its best observation spot, that spot).
Targets = dict[Cell, tuple[float, Cell]]
# Sub-scene tile -> [(cost, target cell, observation spot), ...] of its reachable targets.
Tiles = dict[Cell, list]


@dataclasses.dataclass
class RobotState:
    """What one robot knows at a decision point (hashable by identity; fresh after every step).

    Attributes:
        robot: robot id.
        step: primitives this robot has executed.
        disabled / fallen: stuck or fallen (fallen is permanent).
        nav: per direction d, the Navigate(d) feature index in [0, NAV_SIZE), or -1 when
            Navigate(d) has nothing to do (no reachable frontier of the claimed sub-scene in the
            cone of d, or d is stalled).
        nav_rotation: per direction, the quarter turns of the D_E frame (its FRONT heading).
        desired_heading: per direction, heading id of the first move of the planned path.
        behind: per direction, the code (FREE_NEW / FREE_SEEN / RISKY / BLOCKED) of the cell
            behind the robot, where BACKWARD goes (the V table of B reads it).
        front_blocked: per direction, the straight line to the target is blocked next to the
            robot, so the planned path goes around an obstacle (pays "avoid an obstacle").
        ntu: Navigate-to-Unvisited feature index in [0, NTU_SIZE).
        root: Root feature index in [0, ROOT_SIZE).
        ss: SearchSubscene feature index in [0, SS_SIZE).
        vi: VictimIdentification feature index in [0, VI_SIZE), -1 without a candidate.
        candidate: (row, col) of the nearest open candidate to identify, or None: in sensor
            range and sight, and next to the robot (across an edge) unless its evidence is of
            high certainty (a weak report from farther away waits for exploration to come
            closer; a re-scan from afar would say little).
        claim: the robot's claimed sub-scene (tile) or None.
        claim_slots: tiles behind CLAIM_0 / CLAIM_1 (None if absent).
        cones: per heading, the nearest reachable frontier distance in the claimed sub-scene
            within that cone (inf if none).
        mission_done: no reachable frontier and no reachable open victim candidate left for
            this robot, and no candidate in range.
        served: the last action was REQUEST_HUMAN and the operator handed the robot straight
            back without driving it (nothing it could help with).
        frontier_cells: reachable targets in the robot's map: frontier cells and open victim
            candidates.
        moved: the last action was a FORWARD/BACKWARD attempt (one Navigate step is over).
        nav_target: per direction, the frontier cell Navigate(d) heads for (None if none).
        candidate_llr: the victim : decoy log-likelihood ratio of the candidate (0 without).
        ahead: the code (FREE_NEW / FREE_SEEN / RISKY / BLOCKED) of the cell in front of the
            robot, where FORWARD goes.
        clock_s: the robot's clock at this decision (in seconds of mission time): what an SMDP
            learner discounts by (``MaxqLearner(clock=...)``, the ``time-aware`` preset).
    """

    robot: int
    step: int
    disabled: bool
    fallen: bool
    nav: tuple[int, int, int, int]
    nav_rotation: tuple[int, int, int, int]
    desired_heading: tuple[int, int, int, int]
    front_blocked: tuple[bool, bool, bool, bool]
    behind: tuple[int, int, int, int]
    ntu: int
    root: int
    ss: int
    vi: int
    candidate: tuple[int, int] | None
    claim: tuple[int, int] | None
    claim_slots: tuple
    cones: tuple[float, float, float, float]
    mission_done: bool
    served: bool
    frontier_cells: int
    moved: bool
    nav_target: tuple = (None, None, None, None)
    candidate_llr: float = 0.0
    ahead: int = BLOCKED
    clock_s: float = 0.0

    __hash__ = object.__hash__
    __eq__ = object.__eq__


@dataclasses.dataclass(frozen=True)
class PlanView:
    """A robot's map and plans at a decision point: its map view ``grid``, its pose, the cells
    of its teammates (``others``, impassable for the plan) and the planning costs ``dm`` from
    its pose (:meth:`UsarTeam.plan_view`)."""

    grid: OccupancyGrid
    row: int
    col: int
    heading: int
    others: frozenset
    dm: DistanceMap


@dataclasses.dataclass(frozen=True)
class Survey:
    """The inputs of a robot's features once its claim is settled
    (:func:`maxq.domains.usar.claims.settle`).

    Attributes:
        view: the map and plans (:class:`PlanView`).
        frontier: the reachable targets the robot may head for (blacklisted ones left out).
        tiles: those targets per sub-scene tile.
        slots: the tiles behind CLAIM_0 / CLAIM_1 (None if absent).
        claim: the robot's claim after settling (None: none, or just explored / given up).
        cones / cone_target: per heading, the cost of and (target, spot) for the nearest target
            in that cone of the claimed tile (of the tile just given up, if it was: its cones
            still describe where the robot stands).
    """

    view: PlanView
    frontier: Targets
    tiles: Tiles
    slots: tuple
    claim: Cell | None
    cones: tuple
    cone_target: tuple


def mission_over(s: RobotState, control_mode: str) -> bool:
    """The robot's mission is over: it fell, or is stuck without an operator, or its map has
    nothing left to explore (no reachable frontier, no open victim candidate). Semi-autonomously,
    "nothing left" ends the mission only once the robot has asked the operator and the operator
    handed it straight back (after a drive, e.g. past a misread door, the robot goes on or asks
    again)."""
    if s.fallen or (s.disabled and control_mode == "autonomous"):
        return True
    return s.mission_done and (control_mode == "autonomous" or s.served)


def evidence_bucket(llr: float) -> int:
    """Bucket of a victim : decoy log-likelihood ratio (``EVIDENCE_EDGES``)."""
    return int(np.searchsorted(EVIDENCE_EDGES, llr, side="right"))


def cones_of(dr: int, dc: int) -> list[int]:
    """Headings whose 90-degree cone holds the offset (diagonals belong to two cones)."""
    out = []
    if dc > 0 and abs(dr) <= dc:
        out.append(0)
    if dr < 0 and abs(dc) <= -dr:
        out.append(1)
    if dc < 0 and abs(dr) <= -dc:
        out.append(2)
    if dr > 0 and abs(dc) <= dr:
        out.append(3)
    return out


def open_candidates(grid: OccupancyGrid) -> list[Cell]:
    """Cells of ``grid`` with victim evidence that are neither tagged nor dismissed."""
    idx = np.argwhere((grid.victim_llr != 0.0) & (grid.victim_state == VICTIM_NONE))
    return [(int(i) + grid.row0, int(j) + grid.col0) for i, j in idx]


def in_sight(grid: OccupancyGrid, r: int, c: int, tr: int, tc: int) -> bool:
    """Line of sight in the map: some shortest 4-connected (staircase) path from (r, c) to
    (tr, tc) crosses no known wall and passes only known traversable cells before it."""
    hr = 3 if tr > r else 1
    hc = 0 if tc > c else 2
    frontier = {(r, c)}
    for _ in range(abs(tr - r) + abs(tc - c)):
        nxt = set()
        for (a, b) in frontier:
            for h, cond in ((hr, a != tr), (hc, b != tc)):
                if not cond or grid.wall_at(a, b, h):
                    continue
                dr, dc = HEADING_STEPS[h]
                q = (a + dr, b + dc)
                if q == (tr, tc):
                    return True
                if grid.class_at(*q) in TRAVERSABLE:
                    nxt.add(q)
        frontier = nxt
    return False


def cell_code(grid: OccupancyGrid, r: int, c: int, h: int, others) -> int:
    """FREE_NEW / FREE_SEEN / RISKY / BLOCKED of the neighbour of (r, c) in heading h."""
    dr, dc = HEADING_STEPS[h]
    nr, nc = r + dr, c + dc
    k = grid.class_at(nr, nc)
    if grid.wall_at(r, c, h) or (nr, nc) in others or k not in TRAVERSABLE:
        return BLOCKED
    if k != Terrain.OPEN:
        return RISKY
    return FREE_SEEN if grid.is_visited(nr, nc) else FREE_NEW


def nav_features(grid: OccupancyGrid, dm: DistanceMap, r: int, c: int, heading: int,
                 target: Cell, others) -> tuple[int, int, int, bool]:
    """Navigate features towards ``target``: the D_E frame is the heading of the first move
    of the planned path; index = ((heading_rel * 3 + front) * 4 + left) * 4 + right, with
    the front code in FREE_NEW / FREE_SEEN / RISKY (the planned cell is traversable) and
    the side codes in FREE_NEW / FREE_SEEN / RISKY / BLOCKED. Returns (index, frame
    rotation, desired heading, detour) where detour says that the straight line to the
    target is blocked next to the robot (the path goes around an obstacle)."""
    path = dm.path_to(*target)
    if not path:
        return -1, 0, -1, False
    first = path[0]
    rot = HEADING_STEPS.index((first[0] - r, first[1] - c))
    codes = []
    for q in (0, 1, 3):  # front, left, right of the frame
        h = (rot + q) % 4
        dr, dc = HEADING_STEPS[h]
        nr, nc = r + dr, c + dc
        k = grid.class_at(nr, nc)
        if grid.wall_at(r, c, h) or (nr, nc) in others or k not in TRAVERSABLE:
            v = BLOCKED
        elif k != Terrain.OPEN:
            v = RISKY
        elif q != 0 and concave_pocket(grid, r, c, h, depth=3,
                                       half_width=2) == Pocket.DEAD_END:
            v = BLOCKED  # section 4.3: a dead-end pocket counts as an obstacle
        else:
            v = FREE_SEEN if grid.is_visited(nr, nc) else FREE_NEW
        codes.append(v)
    front = min(codes[0], RISKY)
    nav = (((heading - rot) % 4 * 3 + front) * 4 + codes[1]) * 4 + codes[2]
    tr, tc = target
    straight = (0 if tc > c else 2) if abs(tc - c) >= abs(tr - r) else (3 if tr > r else 1)
    sr, sc = r + HEADING_STEPS[straight][0], c + HEADING_STEPS[straight][1]
    detour = straight != rot and (grid.wall_at(r, c, straight) or
                                  grid.class_at(sr, sc) not in TRAVERSABLE)
    return nav, rot, rot, detour


def reachable_targets(grid: OccupancyGrid, dm: DistanceMap) -> Targets:
    """Targets the robot can reach, with the cost of and the spot for their best observation.

    Targets are frontier cells, and open victim candidates (reported, neither tagged nor
    dismissed) until they are resolved: a weak report from afar is identified only from next
    to the cell, so the robot must go there before its mission may end. A candidate seen from
    where the robot stands (cost 0) is Victim Identification's, not a target."""
    fmask = frontier_mask(grid)
    targets = fmask | ((grid.victim_llr != 0.0) & (grid.victim_state == VICTIM_NONE))
    frontier: Targets = {}
    dist = dm.dist
    n, m = dist.shape
    cls = grid.cls
    for i, j in np.argwhere(targets):
        best = (math.inf, None)
        for h, (dr, dc) in enumerate(HEADING_STEPS):
            a, b = i + dr, j + dc
            if 0 <= a < n and 0 <= b < m and dist[a, b] < best[0] and \
                    not grid.wall[a, b, (h + 2) % 4] and cls[a, b] in TRAVERSABLE:
                best = (float(dist[a, b]), (int(a) + grid.row0, int(b) + grid.col0))
        if best[1] is not None and (best[0] > 0 or fmask[i, j]):
            frontier[(int(i) + grid.row0, int(j) + grid.col0)] = best
    return frontier


def tiles_of(frontier: Targets, subscene_size: int) -> Tiles:
    """The targets grouped by sub-scene tile (square tiles of ``subscene_size`` cells)."""
    tiles: Tiles = {}
    for cell, (d, spot) in frontier.items():
        tiles.setdefault((cell[0] // subscene_size, cell[1] // subscene_size), []).append(
            (d, cell, spot))
    return tiles


def tile_cost(tiles: Tiles, tile: Cell) -> float:
    """The planning cost of the nearest target of ``tile``."""
    return min(x[0] for x in tiles[tile])


def ranked_tiles(tiles: Tiles, taken) -> list[tuple[float, Cell]]:
    """(cost, tile) of the tiles not in ``taken`` (teammates' claims), nearest first; all tiles
    when every one is taken (teammates then share the nearest ones)."""
    ranked = sorted((min(x[0] for x in v), t) for t, v in tiles.items() if t not in taken)
    if not ranked:
        ranked = sorted((min(x[0] for x in v), t) for t, v in tiles.items())
    return ranked


def claim_slots(ranked: list[tuple[float, Cell]]) -> tuple:
    """The tiles behind CLAIM_0 / CLAIM_1: the two first of ``ranked`` (None if absent)."""
    return tuple(t for _, t in ranked[:2]) + (None,) * (2 - min(2, len(ranked)))


def claim_cones(tiles: Tiles, claim: Cell | None, r: int, c: int,
                stalled: set[int]) -> tuple[list[float], list]:
    """Per heading not in ``stalled``, the cost of and (target, spot) for the nearest target of
    the ``claim`` tile in that cone seen from (r, c) (inf and None where there is none)."""
    cones = [math.inf] * 4
    cone_target: list = [None] * 4
    if claim is None:
        return cones, cone_target
    for d, (fr, fc), spot in tiles[claim]:
        for h in cones_of(fr - r, fc - c):
            if h in stalled:
                continue
            if d < cones[h] or (d == cones[h] and (fr, fc) < cone_target[h][0]):
                cones[h] = d
                cone_target[h] = ((fr, fc), spot)
    return cones, cone_target


def _slot_feature(tiles: Tiles, tile: Cell | None) -> int:
    """0 for an absent slot, else 1 + distance bucket (3) * 2 + frontier-size bucket (2)."""
    if tile is None:
        return 0
    d = tile_cost(tiles, tile)
    db = 0 if d <= 2 else (1 if d <= 6 else 2)
    sb = 0 if len(tiles[tile]) <= 2 else 1
    return 1 + db * 2 + sb


def victim_candidate(grid: OccupancyGrid, r: int, c: int, sensor_range: float,
                     candidate_scans: dict) -> tuple[Cell | None, int, float]:
    """(candidate, vi feature, its llr) of the victim candidate to identify, or (None, -1, 0).

    Candidates are next to the robot (across an open edge, where a re-scan is informative: a
    miss there is negative evidence), or anywhere in sensor range and sight once the evidence
    is of high certainty. A weak report from farther away waits: exploration brings the robot
    next to the cell (it stays unknown, a frontier, until then) and every SCAN on the way adds
    evidence."""
    candidate, best_d = None, math.inf
    for cr, cc in open_candidates(grid):
        if max(abs(cr - r), abs(cc - c)) > sensor_range or not in_sight(grid, r, c, cr, cc):
            continue
        if abs(cr - r) + abs(cc - c) != 1 and evidence_bucket(
                float(grid.victim_llr[grid.index(cr, cc)])) < HIGH_CERTAINTY_BUCKET:
            continue
        d = math.hypot(cr - r, cc - c)
        if d < best_d:
            best_d, candidate = d, (cr, cc)
    if candidate is None:
        return None, -1, 0.0
    llr = float(grid.victim_llr[grid.index(*candidate)])
    sc = min(candidate_scans.get(candidate, 0), VI_SCAN_BUCKETS - 1)
    return candidate, evidence_bucket(llr) * VI_SCAN_BUCKETS + sc, llr


def _ntu_feature(cones) -> int:
    """Per cone, base 3: absent / holds the nearest target / farther."""
    finite = sorted(x for x in cones if math.isfinite(x))
    nearest = finite[0] if finite else math.inf
    code = 0
    for h in range(4):
        v = 0 if not math.isfinite(cones[h]) else (1 if cones[h] == nearest else 2)
        code = code * 3 + v
    return code


def robot_state(survey: Survey, *, robot: int, step: int, disabled: bool, fallen: bool,
                served: bool, moved: bool, sensor_range: float,
                candidate_scans: dict, clock_s: float = 0.0) -> RobotState:
    """The features of ``robot`` from its settled ``survey`` and its own flags (pure)."""
    v = survey.view
    grid, r, c, heading, others = v.grid, v.row, v.col, v.heading, v.others
    cones, cone_target = survey.cones, survey.cone_target
    nav, rot, desired, front_blocked = [-1] * 4, [0] * 4, [-1] * 4, [False] * 4
    behind = [cell_code(grid, r, c, (heading + 2) % 4, others)] * 4
    for h in range(4):
        if cone_target[h] is not None and math.isfinite(cones[h]):
            nav[h], rot[h], desired[h], front_blocked[h] = nav_features(
                grid, v.dm, r, c, heading, cone_target[h][1], others)
    candidate, vi, cand_llr = victim_candidate(grid, r, c, sensor_range, candidate_scans)
    slot_feats = [_slot_feature(survey.tiles, t) for t in survey.slots]
    claim = survey.claim
    root = ((int(claim is not None) * 2 + int(disabled)) * ROOT_SLOT_VALUES
            + slot_feats[0]) * ROOT_SLOT_VALUES + slot_feats[1]
    return RobotState(
        robot=robot, step=step, disabled=disabled, fallen=fallen,
        nav=tuple(nav), nav_rotation=tuple(rot), desired_heading=tuple(desired),
        front_blocked=tuple(front_blocked), behind=tuple(behind), ntu=_ntu_feature(cones),
        root=root, ss=int(candidate is not None) * 2 + int(disabled), vi=vi,
        candidate=candidate, claim=claim, claim_slots=survey.slots, cones=tuple(cones),
        mission_done=not survey.frontier and candidate is None, served=served,
        frontier_cells=len(survey.frontier), moved=moved,
        nav_target=tuple(ct[0] if ct is not None and nav[h] >= 0 else None
                         for h, ct in enumerate(cone_target)),
        candidate_llr=cand_llr, ahead=cell_code(grid, r, c, heading, others), clock_s=clock_s)
