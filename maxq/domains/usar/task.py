"""The USAR learning task: a team on one scene, seen by each robot as a :class:`maxq.mdp.MDP`.

Description:
    :class:`UsarTeam` couples a :class:`RescueInterface` (the cell-level domain, later the 3D
    adapter) with a :class:`TeamMap`, keeps every robot's map up to date from its scans (a move
    is followed by a SCAN when the sweep can add to the map: an unknown neighbour behind no
    known wall, or a victim candidate in range; :meth:`UsarTeam.scan_informative`), and
    computes, after each primitive, the features the hierarchy and the flat learner need
    (:class:`RobotState`). Paths are planned turn-aware (quarter turns cost time, reversing is
    a BACKWARD; :mod:`maxq.domains.usar.planning`). :class:`UsarRobotMDP` is one robot's view:
    ``step(action)`` runs one of the actions below for that robot and returns the transition
    reward of Table 2 / Table 6.

Action space (``N_ACTIONS`` = 26):
    5 d + q (d = 0..3 the global exploration direction EAST / NORTH / WEST / SOUTH, q = 0..4):
          the Navigate primitives of Navigate(d) (d only selects which desired direction D_E the
          step is rewarded against: the planned path to the nearest reachable frontier of the
          claimed sub-scene inside the 90-degree cone around d): q = 0, 1, 2 rotate by theta =
          LEFT (+pi/2), BACK (pi), RIGHT (-pi/2) (the interface's rotate-to-heading with the
          heading current + theta; theta = FRONT would do nothing and is left out), 3 FORWARD,
          4 BACKWARD;
    20    TAG the nearest victim candidate in sensor range;
    21    SCAN again (victim identification);
    22    DISMISS the nearest candidate (not a victim);
    23    REQUEST_HUMAN (semi-autonomous only);
    24-25 CLAIM sub-scene slot 0 / 1 (the nearest / second-nearest unclaimed sub-scene with a
          reachable frontier; claims are team state, teammates skip claimed sub-scenes). A claim
          takes ``TaskConfig.claim_s`` (a radio message to the teammates; a robot alone
          sends none).

Observation (:class:`RobotState`, built from the team map only, never from ground truth):
    Navigate features ``nav`` (192 values per direction): the robot's heading in the D_E frame
    (FRONT = the heading of the first move of the planned path to the target frontier), the class
    of the front cell (free-unvisited / free-visited / climbable-or-ramp) and of the left and right
    cells (the same or blocked: a wall, an obstacle, a drop, a victim, a teammate, or a dead-end
    pocket of section 4.3); plus the small features of the higher subtasks (:class:`RobotState`).

Starting state:
    Robots on their start cells; each robot scans once before its first decision.

Rewards (``Rewards``; exactly Table 2, with Table 6's finer Navigate and tagging cases):
    mission completed +100; sub-scene explored +50 (SearchSubscene exit) and +10 (Navigate to
    Unvisited Regions exit into standby); tag correct +10 / false -10, with +2 / -2 for a tag at
    high / low certainty; dismissing a real victim -10; Navigate: move into an unvisited cell in
    the desired direction +15, into another unvisited cell +5, into a visited open cell along
    the planned path to the nearest frontier of the sub-scene +1 ("move to open space"), any
    other revisit -1, avoid an obstacle +10 (entering an unvisited cell around a blocked cell
    towards D_E), collide (obstacle, wall, victim, robot) -20, drop -20, stuck -10, climb +2
    (onto rubble not visited before; avoid and climb pay only on unvisited cells, so no cycle
    of moves gains reward); human control
    necessary +10 / unnecessary -10; giving up a sub-scene with accessible unknown cells -10.
    Every other action costs -1 (time). The -10 exits with
    accessible unknown cells are also the non-goal pseudo-rewards of the hierarchy.

Episode end:
    terminated (:func:`mission_over`) when the robot's map has no reachable frontier and no
    open victim candidate (semi-autonomously: and the robot has then asked the operator, who
    handed it straight back), or the robot
    is incapacitated for good (fell, or stuck without an operator); truncated after
    ``TaskConfig.max_primitives`` primitives of the robot.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np

from maxq.domains.usar.domain import DomainConfig, UsarDomain
from maxq.domains.usar.interface import HEADING_STEPS, Outcome, Primitive, rotate_to
from maxq.domains.usar.obstacle_avoidance import Pocket, concave_pocket
from maxq.domains.usar.planning import DistanceMap, distance_map
from maxq.domains.usar.team_map import (
    TRAVERSABLE,
    UNKNOWN,
    VICTIM_DISMISSED,
    VICTIM_NONE,
    VICTIM_TAGGED,
    TeamMap,
    frontier_mask,
)
from maxq.mdp import MDPInfo
from maxq.random_stream import RandomStream
from worlds.spec import Terrain, WorldSpec

# ---- actions ---------------------------------------------------------------------------------
_OBSTACLE_READINGS = (int(Terrain.NON_CLIMBABLE), int(Terrain.DROP))
NAV_TURN_LEFT, NAV_TURN_BACK, NAV_TURN_RIGHT, NAV_FORWARD, NAV_BACKWARD = range(5)
NAV_PRIMITIVES = 5
DIRECTIONS = ("East", "North", "West", "South")
TAG, SCAN, DISMISS, REQUEST_HUMAN = 20, 21, 22, 23
CLAIM_0, CLAIM_1 = 24, 25
N_ACTIONS = 26
NAV_ACTIONS = tuple(range(4 * NAV_PRIMITIVES))
VI_ACTIONS = (TAG, SCAN, DISMISS)
CLAIM_ACTIONS = (CLAIM_0, CLAIM_1)
_NAV_NAMES = ("turn_left", "turn_back", "turn_right", "forward", "backward")
ACTION_NAMES = tuple(f"{n}({d})" for d in DIRECTIONS for n in _NAV_NAMES) + (
    "tag", "scan", "dismiss", "request_human", "claim_0", "claim_1")


def nav_action(direction: int, q: int) -> int:
    """The action id of Navigate primitive ``q`` (0..4) of Navigate(direction)."""
    return direction * NAV_PRIMITIVES + q

CONTROL_MODES = ("autonomous", "semi-autonomous")
SCAN_RULES = ("informative", "always")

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


@dataclasses.dataclass(frozen=True)
class Rewards:
    """Transition rewards (Table 2 values; Table 6 signs with the magnitudes chosen here)."""

    mission_complete: float = 100.0
    subscene_explored: float = 50.0
    subscene_left_unexplored: float = -10.0
    unvisited_regions_explored: float = 10.0
    unvisited_regions_left: float = -10.0
    tag_correct: float = 10.0
    tag_false: float = -10.0
    tag_high_certainty: float = 2.0
    tag_low_certainty: float = -2.0
    dismiss_victim: float = -10.0
    move_unvisited_desired: float = 15.0
    move_unvisited_other: float = 5.0
    move_open_desired: float = 1.0
    avoid_obstacle: float = 10.0
    collision: float = -20.0
    drop: float = -20.0
    stuck: float = -10.0
    climb: float = 2.0
    revisit: float = -1.0
    human_necessary: float = 10.0
    human_unnecessary: float = -10.0
    step: float = -1.0


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    """Settings of the task (not of the world; see :class:`DomainConfig` for that).

    Attributes:
        control_mode: ``"autonomous"`` or ``"semi-autonomous"`` (Human Control available).
        subscene_size: edge of a square sub-scene (in cells; a room is about 3 x 3 robots).
        lookahead: the waypoint of D_E is this many cells along the planned path.
        climb_cost: planning cost of entering climbable rubble (a flat cell costs 1).
        navigate_budget: Navigate primitives without progress (a new known cell, or a step
            along the planned path from nearer the target than ever since the map last grew)
            before that direction is stalled (not offered again until something new is seen).
        claim_s: duration of a CLAIM in a team (in seconds; the radio message telling the
            teammates; a robot alone claims without one).
        max_primitives: truncation per robot and mission (None: 6 per cell of the plan + 50).
        share_map: robots plan on the merged team map (True) or on their own map.
        operator_delay_s / operator_steps: the scripted operator's answer delay (in seconds)
            and how many cells it drives a robot (see :mod:`maxq.domains.usar.operator`).
        scan_after_move: ``"informative"`` (SCAN after a move only when the sweep can add to
            the map: :meth:`UsarTeam.scan_informative`) or ``"always"`` (after every move).
        reclaim_margin: a held claim moves to the nearest free sub-scene (claim slot 0) when
            that one's nearest target is nearer than the claimed one's by more than this (in
            planning cost: flat moves, see ``climb_cost`` and ``turn_aware``); None: a claim
            is kept until its sub-scene is explored or given up. The default 0 keeps every
            robot on its nearest free sub-scene, as explore_lite re-picks its goal: with 8, a
            3D team of three on World 4 took 456 s to 92.5 % (0.62 of one robot's time), with
            0 256-356 s (0.41-0.59), and the cell-level World 4 team of three 299 against 236
            s to 90 % (median of 8 seeds); one robot on the held-out maps, 549 against 522 s.
        standby_s: in a team, a robot whose map has nothing reachable left while a teammate
            still explores stands by this long (in seconds) and looks again (teammates are
            passing obstacles, and the map they grow may open frontier again;
            :meth:`UsarTeam.stand_by`).
        turn_aware: plan paths that count quarter turns (``Durations.rotate_90_s`` over
            ``move_s`` flat moves each; reversing is free, the robot drives backward; see
            :mod:`maxq.domains.usar.planning`) instead of cells only.
        hard_turn_cost: with ``turn_aware``, the extra planning cost (in flat moves) of a
            quarter turn at a cell where a robot of the team could not turn (a 3D P3AT on
            rubble, its rotation stalled and the executive drove it off the cell:
            ``RescueInterface.turn_failed``); plans then reach such a cell along the axis
            they leave it on. (World 3, three robots: a robot that backed onto the rubble at
            (6, 7) failed to turn east there, was driven off south, and was sent back north
            onto it every 14 s for 100 s: the teammates' sweeps kept resetting its Navigate
            budget.) The cell-level domain's rotations never fail.
        rewards: the reward table.
    """

    control_mode: str = "autonomous"
    subscene_size: int = 3
    lookahead: int = 2
    climb_cost: float = 8.0
    navigate_budget: int = 15
    claim_s: float = 1.0
    max_primitives: int | None = None
    share_map: bool = True
    operator_delay_s: float = 30.0
    operator_steps: int = 6
    scan_after_move: str = "informative"
    turn_aware: bool = True
    hard_turn_cost: float = 20.0
    reclaim_margin: float | None = 0.0
    standby_s: float = 5.0
    rewards: Rewards = dataclasses.field(default_factory=Rewards)
    # What a blocked move teaches the map: "cell" (the cell beyond is an obstacle: in the
    # cell-level domain only blocking cells and walls stop a move) or "edge" (the edge cannot be
    # crossed: the 3D robot, 0.47 m wide in 0.57 m doors, can be stopped by a door post or a
    # sideways tilt with the cell beyond open; a later sweep must not reopen it, and the cell may
    # still be reached from another side; when nothing else is reachable and the map has grown,
    # the bump edges are opened again: UsarTeam.analyse).
    bump_marks: str = "cell"

    def validate(self) -> None:
        if self.control_mode not in CONTROL_MODES:
            raise ValueError(f"TaskConfig.control_mode must be one of {CONTROL_MODES}, got "
                             f"{self.control_mode!r}")
        for name in ("subscene_size", "lookahead", "navigate_budget", "operator_steps"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"TaskConfig.{name} must be >= 1, got {getattr(self, name)!r}")
        if self.scan_after_move not in SCAN_RULES:
            raise ValueError(f"TaskConfig.scan_after_move must be one of {SCAN_RULES}, got "
                             f"{self.scan_after_move!r}")
        if self.bump_marks not in ("cell", "edge"):
            raise ValueError(f"TaskConfig.bump_marks must be 'cell' or 'edge', "
                             f"got {self.bump_marks!r}")
        if self.reclaim_margin is not None and self.reclaim_margin < 0:
            raise ValueError(f"TaskConfig.reclaim_margin must be >= 0 or None, got "
                             f"{self.reclaim_margin!r}")
        if not self.standby_s > 0:
            raise ValueError(f"TaskConfig.standby_s must be > 0, got {self.standby_s!r}")
        if self.hard_turn_cost < 0:
            raise ValueError(f"TaskConfig.hard_turn_cost must be >= 0, got "
                             f"{self.hard_turn_cost!r}")
        if self.climb_cost < 1:
            raise ValueError(f"TaskConfig.climb_cost must be >= 1, got {self.climb_cost!r}")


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

    __hash__ = object.__hash__
    __eq__ = object.__eq__


def octant(dr: float, dc: float) -> int:
    """Octant 0..7 (E, NE, N, NW, W, SW, S, SE) of a world-cell offset (row down, col right)."""
    angle = math.atan2(-dr, dc)
    return int(round(angle / (math.pi / 4))) % 8


@dataclasses.dataclass
class MissionLog:
    """Per-mission records the monitor turns into metrics."""

    coverage: list[tuple[int, float, float]] = dataclasses.field(default_factory=list)
    human_necessary: int = 0
    human_unnecessary: int = 0
    rewards: float = 0.0


class UsarTeam:
    """A team on one scene: the interface, the team map, decisions of every robot, features.

    Args:
        spec: the world (its ground truth feeds only the domain, the operator and the metrics).
        num_robots: team size.
        config / domain_config: task and domain settings.
        seed: seeds the domain (sensing, stuck draws).
        interface: an existing :class:`RescueInterface` to use instead of a new
            :class:`UsarDomain` (the 3D adapter).
    """

    def __init__(self, spec: WorldSpec, *, num_robots: int = 1, config: TaskConfig | None = None,
                 domain_config: DomainConfig | None = None, seed: int = 0, interface=None):
        self.config = config or TaskConfig()
        self.config.validate()
        self.spec = spec
        self.domain_config = domain_config or DomainConfig()
        self.iface = interface or UsarDomain(spec, num_robots=num_robots,
                                             config=self.domain_config, seed=seed)
        self.num_robots = num_robots
        starts = [self.iface.pose(k)[:2] for k in range(num_robots)]
        self.map = TeamMap(num_robots, starts, share=self.config.share_map)
        self.claims: list[tuple[int, int] | None] = [None] * num_robots
        self.stalled: list[set[int]] = [set() for _ in range(num_robots)]
        self.blacklist: list[set[tuple[int, int]]] = [set() for _ in range(num_robots)]
        # Known cells of the team map at each robot's last blacklist retry (_unblacklisted).
        self.retry_known = [-1] * num_robots
        self.since_progress = [0] * num_robots
        # Per robot and target frontier cell, the nearest planned distance from which a step
        # along the plan started since the map last grew (the Navigate progress measure).
        self.closest: list[dict] = [{} for _ in range(num_robots)]
        # Terrain sweeps per cell and robot (their end times; scan_informative).
        self.swept: list[dict[tuple[int, int], set[float]]] = [{} for _ in range(num_robots)]
        self.steps = [0] * num_robots
        self.candidate_scans: dict[tuple[int, int], int] = {}
        self.served = [False] * num_robots
        self.moved = [False] * num_robots
        # Why the last claim ended: explored / given_up / yielded (to an earlier claim).
        self.claim_end = [""] * num_robots
        self.claim_time = [0.0] * num_robots  # the robot's clock when its claim was made
        self.standing_by = [False] * num_robots  # (stand_by)
        # Edges marked impassable by a blocked move (bump_marks = "edge"), and the team map's
        # known cells when they were last forgiven (see analyse).
        self.bump_walls: set[tuple[int, int, int]] = set()
        self.forgiven_known = -1
        self.forgiven_bumps: set[tuple[int, int, int]] = set()  # at forgiven_known
        # Cells where a robot's rotation failed (TaskConfig.hard_turn_cost).
        self.hard_turns: set[tuple[int, int]] = set()
        self.log = MissionLog()
        self.total_cells = spec.num_cells
        self._real = np.zeros((spec.height, spec.width), dtype=bool)
        for r, c in spec.cells():
            self._real[r, c] = True
        max_p = self.config.max_primitives
        self.max_primitives = int(max_p) if max_p else 6 * spec.num_cells + 50
        self._llr = _evidence_model(self.domain_config)
        self._sensor_range = self.domain_config.detection_range
        d = self.domain_config.durations
        # Planning cost of a quarter turn in flat-move units (0: turn-blind planning).
        self.turn_cost = d.rotate_90_s / d.move_s if self.config.turn_aware and d.move_s > 0 \
            else 0.0
        from maxq.domains.usar.operator import ScriptedOperator  # local: operator uses UsarTeam
        self.operator = ScriptedOperator(delay_s=self.config.operator_delay_s,
                                         max_steps=self.config.operator_steps)
        self.states: list[RobotState | None] = [None] * num_robots
        for k in range(num_robots):
            self._sense(k)
        for k in range(num_robots):
            self.states[k] = self.analyse(k)
        self._record_coverage()

    # ---- sensing -> map ------------------------------------------------------------------------
    def _sense(self, robot: int, terrain: bool = True) -> int:
        """SCAN and write the readings into the robot's map; returns the number of cells that
        became known in the team map. ``terrain=False`` (a victim-identification re-scan at the
        same pose) keeps only the victim-sensor reports: the terrain readings of a repeated
        sweep from the same pose are not independent, so the map keeps the first ones."""
        iface = self.iface
        if iface.execute(robot, Primitive.SCAN) != Outcome.SCANNED:
            return 0  # a disabled robot's sweep does not run
        r, c, _ = iface.pose(robot)
        if not terrain:
            self._apply_detections(robot, r, c, iface.detect_victims(robot))
            return 0
        # Keyed by the sweep's end time, so a step replayed over recorded primitives (the 3D
        # adapter re-runs step() from the top) counts each sweep once.
        self.swept[robot].setdefault((r, c), set()).add(float(iface.clock(robot)))
        before = self.map.known_cells()
        here = self.map.view(robot).class_at(r, c)
        self.map.record_visit(robot, r, c, here if here in TRAVERSABLE else int(Terrain.OPEN))
        obs = iface.observe_neighbours(robot)
        for h in range(4):
            if obs.walls[h]:
                self.map.record_wall(robot, r, c, h)
            else:
                dr, dc = HEADING_STEPS[h]
                self.map.record_class(robot, r + dr, c + dc, obs.classes[h])
                if obs.far_walls[h]:
                    self.map.record_wall(robot, r + dr, c + dc, h)
        self._apply_detections(robot, r, c, iface.detect_victims(robot))
        return self.map.known_cells() - before

    def _apply_detections(self, robot: int, r: int, c: int, detections) -> None:
        grid = self.map.view(robot)
        reported = set()
        for det in detections:
            d = math.hypot(det.row - r, det.col - c)
            self.map.record_victim_evidence(robot, det.row, det.col,
                                            self._llr(d, True, det.high_certainty))
            reported.add((det.row, det.col))
        # Negative evidence for open candidates next to the robot (across an edge with no wall:
        # certainly in view) that were not reported this time. Farther candidates may be hidden
        # behind something the map does not know, so silence about them is no evidence.
        for (cr, cc) in self._open_candidates(grid):
            if (cr, cc) in reported or abs(cr - r) + abs(cc - c) != 1:
                continue
            if self._in_sight(grid, r, c, cr, cc):
                self.map.record_victim_evidence(robot, cr, cc,
                                                self._llr(math.hypot(cr - r, cc - c), False,
                                                          False))

    @staticmethod
    def _open_candidates(grid) -> list[tuple[int, int]]:
        idx = np.argwhere((grid.victim_llr != 0.0) & (grid.victim_state == VICTIM_NONE))
        return [(int(i) + grid.row0, int(j) + grid.col0) for i, j in idx]

    @staticmethod
    def _in_sight(grid, r: int, c: int, tr: int, tc: int) -> bool:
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

    # ---- analysis ------------------------------------------------------------------------------
    def tile_of(self, row: int, col: int) -> tuple[int, int]:
        s = self.config.subscene_size
        return row // s, col // s

    def distance_map(self, robot: int, grid, blocked) -> DistanceMap:
        """Planning costs from ``robot``'s pose over ``grid`` with the ``blocked`` cells
        impassable: climbs cost ``climb_cost``, and with ``turn_aware`` quarter turns cost
        ``turn_cost`` (``hard_turn_cost`` more at the team's ``hard_turns``)."""
        r, c, heading = self.iface.pose(robot)
        return distance_map(grid, (r, c), climb_cost=self.config.climb_cost, blocked=blocked,
                            turn_cost=self.turn_cost, heading=heading,
                            hard_turns=self.hard_turns,
                            hard_turn_cost=self.config.hard_turn_cost)

    def analyse(self, robot: int) -> RobotState:
        """Features of ``robot`` from the map (and updates of its claim)."""
        cfg = self.config
        iface = self.iface
        grid = self.map.view(robot)
        r, c, heading = iface.pose(robot)
        others = {iface.pose(k)[:2] for k in range(self.num_robots) if k != robot}
        dm = self.distance_map(robot, grid, others)
        # Targets: frontier cells, and open victim candidates (reported, neither tagged nor
        # dismissed) until they are resolved: a weak report from afar is identified only from
        # next to the cell, so the robot must go there before its mission may end.
        fmask = frontier_mask(grid)
        targets = fmask | ((grid.victim_llr != 0.0) & (grid.victim_state == VICTIM_NONE))
        # Reachable targets with their best observation distance.
        frontier: dict[tuple[int, int], tuple[float, tuple[int, int]]] = {}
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
                # (A candidate seen from where the robot stands is Victim Identification's.)
                frontier[(int(i) + grid.row0, int(j) + grid.col0)] = best
        frontier = self._unblacklisted(robot, frontier)
        if not frontier and self.bump_walls:
            # Nothing reachable, but blocked moves closed edges: a 3D robot is stopped by a
            # teammate that pinned it, a door post or a sideways tilt as well as by a wall, so
            # when the map has grown since they were last forgiven, the bump edges are opened
            # again (as blacklisted frontiers are retried) and the robot looks once more. (Three
            # robots jostling in World 4's start office closed it for two of them, who stood by
            # for 500 s.) A real wall stops the next move again, or a sweep maps it. Each edge
            # is forgiven once while the map stays the same size (a bump on another edge since,
            # say a door post, is forgiven too), so the retries end.
            known = self.map.known_cells()
            if known != self.forgiven_known:
                self.forgiven_known = known
                self.forgiven_bumps = set()
            if not self.bump_walls <= self.forgiven_bumps:
                for edge in self.bump_walls:
                    self.map.forget_wall(*edge)
                self.forgiven_bumps |= self.bump_walls
                self.bump_walls.clear()
                return self.analyse(robot)
        # Tiles: claims of teammates, candidate slots.
        tiles: dict[tuple[int, int], list] = {}
        for cell, (d, spot) in frontier.items():
            tiles.setdefault(self.tile_of(*cell), []).append((d, cell, spot))
        claim = self.claims[robot]
        if claim is not None and claim not in tiles:
            claim = None  # explored (as far as reachable): the exit of SearchSubscene
            self.claim_end[robot] = "explored"
        if claim is not None and self._claimed_before(robot, claim) and \
                any(t != claim and t not in self.claims for t in tiles):
            # Two claims of one sub-scene crossed on the radio (each robot looked before the
            # other's message came): the earlier one holds, the later one chooses again among
            # the free ones (when there are any left to choose).
            claim = None
            self.claim_end[robot] = "yielded"
        self.claims[robot] = claim
        taken = {self.claims[k] for k in range(self.num_robots) if k != robot}
        ranked = sorted((min(x[0] for x in v), t) for t, v in tiles.items() if t not in taken)
        if not ranked:  # every tile claimed by teammates: share the nearest ones
            ranked = sorted((min(x[0] for x in v), t) for t, v in tiles.items())
        slots = tuple(t for _, t in ranked[:2]) + (None,) * (2 - min(2, len(ranked)))
        margin = cfg.reclaim_margin
        if claim is not None and margin is not None and slots[0] not in (None, claim) and \
                min(x[0] for x in tiles[claim]) > ranked[0][0] + margin:
            # The robot has drifted away from its sub-scene (its nearest target is farther than
            # the nearest target of another free sub-scene by more than the margin): the claim
            # moves there, as explore_lite re-picks its goal; the rest of the old one stays a
            # target for later (or for a teammate).
            claim = self.claims[robot] = slots[0]
            self.stalled[robot].clear()
        slot_feats = []
        for t in slots:
            if t is None:
                slot_feats.append(0)
                continue
            d = min(x[0] for x in tiles[t])
            db = 0 if d <= 2 else (1 if d <= 6 else 2)
            sb = 0 if len(tiles[t]) <= 2 else 1
            slot_feats.append(1 + db * 2 + sb)
        # Cones of the exploration directions inside the claimed tile.
        cones = [math.inf] * 4
        cone_target: list = [None] * 4
        if claim is not None:
            for d, (fr, fc), spot in tiles[claim]:
                dr, dc = fr - r, fc - c
                for h in _cones_of(dr, dc):
                    if h in self.stalled[robot]:
                        continue
                    if d < cones[h] or (d == cones[h] and (fr, fc) < cone_target[h][0]):
                        cones[h] = d
                        cone_target[h] = ((fr, fc), spot)
            if not any(math.isfinite(x) for x in cones) or all(
                    not dm.path_to(*ct[1]) for ct in cone_target if ct is not None):
                # Every direction stalled: give the sub-scene up (its frontier is blacklisted
                # for this robot, as explore_lite does with goals it cannot reach).
                for _, cell, _ in tiles[claim]:
                    self.blacklist[robot].add(cell)
                claim = self.claims[robot] = None
                self.claim_end[robot] = "given_up"
        # Navigate(d) features towards each cone's nearest frontier.
        nav, rot, desired, front_blocked = [-1] * 4, [0] * 4, [-1] * 4, [False] * 4
        behind = [self._cell_code(grid, r, c, (heading + 2) % 4, others)] * 4
        for h in range(4):
            if cone_target[h] is not None and math.isfinite(cones[h]):
                nav[h], rot[h], desired[h], front_blocked[h] = self._nav_features(
                    grid, dm, r, c, heading, cone_target[h][1], others)
        # Victim candidates to identify: next to the robot (across an open edge, where a re-scan
        # is informative: a miss there is negative evidence), or anywhere in sensor range once
        # the evidence is of high certainty. A weak report from farther away waits: exploration
        # brings the robot next to the cell (it stays unknown, a frontier, until then) and every
        # SCAN on the way adds evidence.
        candidate, vi, cand_llr = None, -1, 0.0
        best_d = math.inf
        for cr, cc in self._open_candidates(grid):
            if max(abs(cr - r), abs(cc - c)) > self._sensor_range or \
                    not self._in_sight(grid, r, c, cr, cc):
                continue
            if abs(cr - r) + abs(cc - c) != 1 and _evidence_bucket(
                    float(grid.victim_llr[grid.index(cr, cc)])) < HIGH_CERTAINTY_BUCKET:
                continue
            d = math.hypot(cr - r, cc - c)
            if d < best_d:
                best_d, candidate = d, (cr, cc)
        if candidate is not None:
            llr = cand_llr = float(grid.victim_llr[grid.index(*candidate)])
            eb = _evidence_bucket(llr)
            sc = min(self.candidate_scans.get(candidate, 0), VI_SCAN_BUCKETS - 1)
            vi = eb * VI_SCAN_BUCKETS + sc
        disabled = iface.is_disabled(robot)
        fallen = bool(getattr(iface, "fallen", [False] * self.num_robots)[robot])
        finite = sorted(x for x in cones if math.isfinite(x))
        nearest = finite[0] if finite else math.inf
        code = 0
        for h in range(4):
            v = 0 if not math.isfinite(cones[h]) else (1 if cones[h] == nearest else 2)
            code = code * 3 + v
        ntu = code
        root = ((int(claim is not None) * 2 + int(disabled)) * ROOT_SLOT_VALUES
                + slot_feats[0]) * ROOT_SLOT_VALUES + slot_feats[1]
        ss = int(candidate is not None) * 2 + int(disabled)
        return RobotState(
            robot=robot, step=self.steps[robot], disabled=disabled, fallen=fallen,
            nav=tuple(nav), nav_rotation=tuple(rot), desired_heading=tuple(desired),
            front_blocked=tuple(front_blocked), behind=tuple(behind), ntu=ntu,
            root=root, ss=ss, vi=vi, candidate=candidate, claim=claim,
            claim_slots=slots, cones=tuple(cones),
            mission_done=not frontier and candidate is None, served=self.served[robot],
            frontier_cells=len(frontier), moved=self.moved[robot],
            nav_target=tuple(ct[0] if ct is not None and nav[h] >= 0 else None
                             for h, ct in enumerate(cone_target)),
            candidate_llr=cand_llr, ahead=self._cell_code(grid, r, c, heading, others))

    def _claimed_before(self, robot: int, tile) -> bool:
        """A teammate claimed ``tile`` before the robot did (by their clocks; the lower number
        first on a tie)."""
        mine = (self.claim_time[robot], robot)
        return any(k != robot and self.claims[k] == tile and (self.claim_time[k], k) < mine
                   for k in range(self.num_robots))

    def _unblacklisted(self, robot: int, frontier: dict) -> dict:
        """The reachable frontier without the robot's blacklisted cells (sub-scenes given up,
        goals the baseline could not reach). When nothing else is left but blacklisted cells
        are still reachable in the map, and the team map has grown since the last such retry,
        the blacklist is cleared and they are tried again: a sub-scene given up early (a stalled
        direction, a detour not known yet) is often reachable once the rest is mapped, and a
        mission must not end while its own map holds a reachable frontier. Each retry needs a
        bigger map than the last one, so the retries end."""
        kept = {cell: v for cell, v in frontier.items() if cell not in self.blacklist[robot]}
        if kept or not frontier:
            return kept
        known = self.map.known_cells()
        if known == self.retry_known[robot]:
            return kept
        self.retry_known[robot] = known
        self.blacklist[robot].clear()
        self.stalled[robot].clear()
        return frontier

    @staticmethod
    def _cell_code(grid, r, c, h, others) -> int:
        """FREE_NEW / FREE_SEEN / RISKY / BLOCKED of the neighbour of (r, c) in heading h."""
        dr, dc = HEADING_STEPS[h]
        nr, nc = r + dr, c + dc
        k = grid.class_at(nr, nc)
        if grid.wall_at(r, c, h) or (nr, nc) in others or k not in TRAVERSABLE:
            return BLOCKED
        if k != Terrain.OPEN:
            return RISKY
        return FREE_SEEN if grid.is_visited(nr, nc) else FREE_NEW

    def _nav_features(self, grid, dm, r, c, heading, target, others):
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

    # ---- acting --------------------------------------------------------------------------------
    def step(self, robot: int, action: int) -> tuple[float, bool, bool]:
        """Runs ``action`` for ``robot``; returns (reward, terminated, truncated) and refreshes
        ``states[robot]`` (and, for a shared map, nothing else: teammates re-analyse lazily)."""
        rw = self.config.rewards
        s = self.states[robot]
        if s is None or s.step != self.steps[robot]:
            s = self.states[robot] = self.analyse(robot)
        iface = self.iface
        self.served[robot] = False
        self.standing_by[robot] = False
        reward = 0.0
        claim_before = s.claim
        known_before = self.map.known_cells()
        pose_before = iface.pose(robot)[:2]
        nav_dir = -1
        self.moved[robot] = False
        if 0 <= action < 4 * NAV_PRIMITIVES:
            nav_dir, q = divmod(action, NAV_PRIMITIVES)
            self.moved[robot] = q >= NAV_FORWARD
            if q < NAV_FORWARD:
                iface.execute(robot, rotate_to(iface.pose(robot)[2] + q + 1))
                if iface.turn_failed(robot):
                    self.hard_turns.add(pose_before)
                reward += rw.step
            else:
                reward += self._move(robot, s, nav_dir, q == NAV_FORWARD)
        elif action == TAG:
            if s.candidate is None:
                reward += rw.step
            else:
                correct = iface.tag(robot, *s.candidate)
                reward += rw.tag_correct if correct else rw.tag_false
                high = s.vi // VI_SCAN_BUCKETS >= HIGH_CERTAINTY_BUCKET
                reward += rw.tag_high_certainty if high else rw.tag_low_certainty
                self._resolve(robot, s.candidate, VICTIM_TAGGED)
        elif action == SCAN:
            reward += rw.step
            self._sense(robot, terrain=False)
            if s.candidate is not None:
                self.candidate_scans[s.candidate] = self.candidate_scans.get(s.candidate, 0) + 1
        elif action == DISMISS:
            if s.candidate is None:
                reward += rw.step
            else:
                if self._ground_truth_victim_near(*s.candidate):
                    reward += rw.dismiss_victim
                self._resolve(robot, s.candidate, VICTIM_DISMISSED)
        elif action == REQUEST_HUMAN:
            if self.config.control_mode != "semi-autonomous":
                reward += rw.human_unnecessary
            else:
                necessary = self.operator.is_necessary(self, robot)
                driven = self.operator.take_control(self, robot)
                if necessary:
                    self.log.human_necessary += 1
                    reward += rw.human_necessary
                else:
                    self.log.human_unnecessary += 1
                    reward += rw.human_unnecessary
                # Served: the operator handed the robot straight back (drove it nowhere). After
                # a drive that has not yet shown the robot anything to explore it asks again
                # (the operator drives at most TaskConfig.operator_steps cells per request).
                self.served[robot] = not driven
        elif action in CLAIM_ACTIONS:
            t = s.claim_slots[action - CLAIM_0]
            if t is None:
                t = s.claim_slots[0]  # an absent second slot falls back to the nearest
            reward += rw.step
            if self.num_robots > 1:  # the claim is a radio message to the teammates
                self._spend(robot, self.config.claim_s)
            if t is not None and t != s.claim:
                if s.claim is not None:
                    reward += rw.subscene_left_unexplored
                self.claims[robot] = t
                self.claim_time[robot] = float(iface.clock(robot))
                self.stalled[robot].clear()
        else:
            raise ValueError(f"unknown action {action!r}; expected 0..{N_ACTIONS - 1} "
                             f"({', '.join(ACTION_NAMES)})")
        self.steps[robot] += 1
        known_after = self.map.known_cells()
        pose_after = iface.pose(robot)[:2]
        # (A 3D robot pushed by a teammate may end a step in a cell that is no neighbour.)
        step = (pose_after[0] - pose_before[0], pose_after[1] - pose_before[1])
        on_path = (nav_dir >= 0 and step in HEADING_STEPS and
                   HEADING_STEPS.index(step) == s.desired_heading[nav_dir])
        if known_after > known_before:
            self.since_progress[robot] = 0
            self.closest[robot].clear()
            self.stalled[robot].clear()
        elif on_path and s.cones[nav_dir] < self.closest[robot].get(s.nav_target[nav_dir],
                                                                    math.inf):
            # A step along the planned path from a point nearer its target than any since the
            # map last grew is progress (a cycle of moves cannot keep resetting the budget).
            self.closest[robot][s.nav_target[nav_dir]] = s.cones[nav_dir]
            self.since_progress[robot] = 0
        elif nav_dir >= 0:
            self.since_progress[robot] += 1
            if self.since_progress[robot] > self.config.navigate_budget:
                self.stalled[robot].add(nav_dir)  # NavigateToUnvisited must pick another one
                self.since_progress[robot] = 0
        new = self.analyse(robot)
        self.states[robot] = new
        if claim_before is not None and new.claim is None and action not in CLAIM_ACTIONS:
            if self.claim_end[robot] == "explored":
                reward += rw.subscene_explored + rw.unvisited_regions_explored
            elif self.claim_end[robot] == "given_up":  # with accessible unknown cells left
                reward += rw.subscene_left_unexplored
        terminated = mission_over(new, self.config.control_mode)
        if new.mission_done and not s.mission_done:
            reward += rw.mission_complete
        truncated = (not terminated) and self.steps[robot] >= self.max_primitives
        self.log.rewards += reward
        self._record_coverage()
        return reward, terminated, truncated

    def stand_by(self, robot: int, done: Sequence[bool]) -> bool:
        """For a robot whose mission is over in its map (:func:`mission_over`): when it can
        still move and a teammate still explores (``done[j]`` false and not standing by), it
        stands by, spending ``TaskConfig.standby_s`` on its clock, and this returns True (look
        again then); otherwise False: its mission is over. Alone it never stands by."""
        s = self.states[robot]
        if s is None or s.fallen or s.disabled:
            return False
        if not any(not done[j] and not self.standing_by[j]
                   for j in range(self.num_robots) if j != robot):
            return False
        self.standing_by[robot] = True
        self._spend(robot, self.config.standby_s)
        return True

    def _spend(self, robot: int, duration_s: float) -> None:
        """Advances the robot's clock without acting (a radio message)."""
        spend = getattr(self.iface, "spend", None)
        if spend is not None:
            spend(robot, duration_s)

    def _move(self, robot: int, s: RobotState, d: int, forward: bool) -> float:
        rw = self.config.rewards
        iface = self.iface
        r, c, h = iface.pose(robot)
        move_h = h if forward else (h + 2) % 4
        dr, dc = HEADING_STEPS[move_h]
        grid = self.map.view(robot)
        was_visited = grid.is_visited(r + dr, c + dc)
        out = iface.execute(robot, Primitive.FORWARD if forward else Primitive.BACKWARD)
        if out == Outcome.BLOCKED:
            # A bump: the cell (or its edge) is not traversable; the map learns it.
            if not grid.wall_at(r, c, move_h) and not iface.blocked_by_robot(robot) and \
                    (r + dr, c + dc) not in {iface.pose(k)[:2]
                                             for k in range(self.num_robots) if k != robot}:
                if self.config.bump_marks == "edge":
                    self.map.record_wall(robot, r, c, move_h)
                    self.bump_walls.add((r, c, move_h))
                else:
                    self.map.record_class(robot, r + dr, c + dc, int(Terrain.NON_CLIMBABLE))
            return rw.collision
        if out == Outcome.DISABLED:
            return rw.step
        reward = 0.0
        if out == Outcome.FELL:
            self.map.record_visit(robot, r + dr, c + dc, int(Terrain.DROP))
            return rw.drop
        if out == Outcome.STUCK:
            reward += rw.stuck
        if out == Outcome.CLIMBED and not was_visited:
            # Table 6's "climb +" pays for getting onto rubble the robot has not been on: paid
            # on every climb, a F/B shuttle between a floor cell and a rubble cell next to it
            # earned +1 (toward the frontier) and -1 + 2 (back onto the rubble) for ever, and
            # the learned Navigate did exactly that until the direction stalled.
            reward += rw.climb
        on_path = move_h == s.desired_heading[d]
        if was_visited:
            # "Move to open space +" only along the path to the nearest frontier of the
            # sub-scene, whatever direction the step was taken for: a shaping that no cycle of
            # moves can exploit (each such step shortens the distance to the nearest frontier).
            finite = [(x, h) for h, x in enumerate(s.cones) if math.isfinite(x)]
            nearest = min(finite)[1] if finite else -1
            toward = nearest >= 0 and move_h == s.desired_heading[nearest]
            reward += rw.move_open_desired if toward else rw.revisit
        else:
            reward += rw.move_unvisited_desired if on_path else rw.move_unvisited_other
            if on_path and s.front_blocked[d]:
                reward += rw.avoid_obstacle
        here = {Outcome.MOVED: grid.class_at(r + dr, c + dc), Outcome.CLIMBED: Terrain.CLIMBABLE,
                Outcome.STUCK: Terrain.CLIMBABLE}[out]
        if here not in TRAVERSABLE:
            here = int(Terrain.OPEN)
        self.map.record_visit(robot, r + dr, c + dc, int(here))
        if out != Outcome.STUCK and self.scan_informative(robot):
            self._sense(robot)
        return reward

    @staticmethod
    def _readings(grid, swept: dict, cell) -> int:
        """Sweeps that read ``cell``: those at its 4-neighbours across edges with no known
        wall (a sweep on a later visit counts again: the robot's pose is a new one)."""
        r, c = cell
        return sum(len(swept.get((r + dr, c + dc), ())) for h, (dr, dc) in
                   enumerate(HEADING_STEPS) if not grid.wall_at(r, c, h))

    def _swept_by(self, robot: int) -> dict[tuple[int, int], set]:
        """Sweeps per cell in the robot's map (every robot's with a shared map)."""
        if not self.config.share_map:
            return self.swept[robot]
        if self.num_robots == 1:
            return self.swept[0]
        out: dict[tuple[int, int], set] = {}
        for k, sw in enumerate(self.swept):
            for cell, times in sw.items():
                out.setdefault(cell, set()).update((k, t) for t in times)
        return out

    def scan_informative(self, robot: int) -> bool:
        """Whether a SCAN at the robot's cell can add anything to its map: a 4-neighbour of
        unknown class behind no known wall (the terrain categorizer would read it), an edge of
        the cell that no sweep has looked at from either side (a wall there is not in the map
        yet), a neighbour mapped as an obstacle (non-climbable or drop) by one sweep only (a
        second, independent view of it; misreads must not close the map), or an open victim
        candidate in sensor range and sight (the victim sensor would add
        evidence). Otherwise everything the sweep reads is already in the map, and it is
        skipped (``TaskConfig.scan_after_move``)."""
        if self.config.scan_after_move == "always":
            return True
        grid = self.map.view(robot)
        r, c, _ = self.iface.pose(robot)
        swept = self._swept_by(robot)
        here_swept = (r, c) in swept
        for h, (dr, dc) in enumerate(HEADING_STEPS):
            if grid.wall_at(r, c, h):
                continue
            n = (r + dr, c + dc)
            k = grid.class_at(*n)
            if k == UNKNOWN:
                return True
            if not here_swept and n not in swept:
                return True  # nobody swept either side of this edge: a wall may stand there
            if k in _OBSTACLE_READINGS and not grid.is_visited(*n) and \
                    self._readings(grid, swept, n) < 2:
                return True  # an obstacle read by one sweep only: the categorizer misreads
                # rubble as non-climbable 6 % of the time, and one misread can close the map
        rng = self._sensor_range
        return any(max(abs(cr - r), abs(cc - c)) <= rng and self._in_sight(grid, r, c, cr, cc)
                   for cr, cc in self._open_candidates(grid))

    def _resolve(self, robot: int, cell: tuple[int, int], state: int) -> None:
        self.map.record_victim_state(robot, cell[0], cell[1], state)
        if state == VICTIM_TAGGED:
            self.map.record_class(robot, cell[0], cell[1], int(Terrain.VICTIM))

    # ---- ground truth, for rewards and metrics only ------------------------------------------
    def _ground_truth_victim_near(self, row: int, col: int) -> bool:
        return any(max(abs(v[0] - row), abs(v[1] - col)) <= 1 for v in self.spec.victims)

    def explored_fraction(self) -> float:
        """Real cells whose class is known in the team map / all real cells."""
        m = self.map.merged
        known = 0
        for i, j in np.argwhere(m.cls != UNKNOWN):
            r, c = int(i) + m.row0, int(j) + m.col0
            if 0 <= r < self.spec.height and 0 <= c < self.spec.width and self._real[r, c]:
                known += 1
        return known / self.total_cells

    def _record_coverage(self) -> None:
        clock = max(self.iface.clock(k) for k in range(self.num_robots))
        self.log.coverage.append((sum(self.steps), clock, self.explored_fraction()))

    def metrics(self, *, wall_time_s: float = 0.0) -> dict:
        """The metrics of ``DESIGN.md`` for this mission."""
        iface = self.iface
        return {
            "explored_fraction": self.explored_fraction(),
            "victims_found": iface.victims_found(),
            "victims_total": len(self.spec.victims),
            "false_tags": iface.false_tags(),
            "collisions": iface.collisions,
            "incapacitations": iface.incapacitations,
            "human_requests": self.log.human_necessary + self.log.human_unnecessary,
            "human_requests_necessary": self.log.human_necessary,
            "human_requests_unnecessary": self.log.human_unnecessary,
            "sim_time_s": max(iface.clock(k) for k in range(self.num_robots)),
            "wall_time_s": wall_time_s,
            "control_mode": self.config.control_mode,
            "primitives": sum(self.steps),
            "time_to_90_s": self.time_to_coverage(0.9),
        }

    def time_to_coverage(self, fraction: float) -> float:
        """Mission time (s) when the explored fraction first reached ``fraction`` (inf if never)."""
        for _, t, f in self.log.coverage:
            if f >= fraction - 1e-12:
                return t
        return math.inf


def mission_over(s: RobotState, control_mode: str) -> bool:
    """The robot's mission is over: it fell, or is stuck without an operator, or its map has
    nothing left to explore (no reachable frontier, no open victim candidate). Semi-autonomously,
    "nothing left" ends the mission only once the robot has asked the operator and the operator
    handed it straight back (after a drive, e.g. past a misread door, the robot goes on or asks
    again)."""
    if s.fallen or (s.disabled and control_mode == "autonomous"):
        return True
    return s.mission_done and (control_mode == "autonomous" or s.served)


def _evidence_bucket(llr: float) -> int:
    """Bucket of a victim : decoy log-likelihood ratio (``EVIDENCE_EDGES``)."""
    return int(np.searchsorted(EVIDENCE_EDGES, llr, side="right"))


def _cones_of(dr: int, dc: int) -> list[int]:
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


def _evidence_model(cfg: DomainConfig) -> Callable[[float, bool, bool], float]:
    """Log-likelihood ratio victim vs decoy of one sensor outcome at distance d (in cells), from
    the sensor model the robot was calibrated with."""

    def llr(d: float, reported: bool, high: bool) -> float:
        decay = math.exp(-(d - 1.0) / cfg.detect_decay)
        pv, pd = cfg.detect_p1 * decay, cfg.false_alarm_p1 * decay
        eps = 1e-6
        if not reported:
            return math.log(max(1 - pv, eps) / max(1 - pd, eps))
        hv = cfg.victim_high_certainty if high else 1 - cfg.victim_high_certainty
        hd = cfg.decoy_high_certainty if high else 1 - cfg.decoy_high_certainty
        return math.log(max(pv * hv, eps) / max(pd * hd, eps))

    return llr


class UsarRobotMDP:
    """Robot 0's view of a :class:`UsarTeam` as a :class:`maxq.mdp.MDP`.

    ``reset`` builds a new team on a scene drawn uniformly from ``scenes``. With a team of
    several robots, each teammate acts through a policy made by ``teammates(seed)`` (called once
    per teammate and mission with a seed drawn from the reset stream; ``policy(team, robot) ->
    action``) between robot 0's steps, in clock order (the robot with the earliest clock acts
    next), so the team shares one map and, when the policies read the learner's tables, the
    value tables robot 0 is learning. A policy with ``observe(team, robot, reward, terminated,
    truncated)`` is told each outcome, and ``end(team, robot)`` when its mission ends without
    another decision (:class:`~maxq.domains.usar.executor.StackExecutor` learns from them).
    """

    def __init__(self, scenes: Sequence[WorldSpec], *, num_robots: int = 1,
                 config: TaskConfig | None = None, domain_config: DomainConfig | None = None,
                 gamma: float = 1.0, valid: Sequence[int] | None = None,
                 teammates: Callable[[], Callable] | None = None):
        if num_robots > 1 and teammates is None:
            raise ValueError("UsarRobotMDP: a team of several robots needs teammates=, a "
                             "factory of teammate policies")
        self.teammates = teammates
        self._policies: list = []
        self._done: list[bool] = []
        if not scenes:
            raise ValueError("UsarRobotMDP needs at least one scene")
        self.scenes = list(scenes)
        self.num_robots = num_robots
        self.config = config or TaskConfig()
        self.domain_config = domain_config
        allowed = tuple(valid) if valid is not None else tuple(range(N_ACTIONS))
        self.info = MDPInfo(n_actions=N_ACTIONS, gamma=gamma, horizon=None,
                            valid_actions=lambda _s, a=allowed: a, action_names=ACTION_NAMES)
        self.team: UsarTeam | None = None
        self.robot = 0
        self.scene_index = -1

    def reset(self, stream: RandomStream, state=None) -> RobotState:
        """A new mission on a scene drawn from ``stream``. A draw whose start is already a
        finished mission (the first scan sees no frontier, e.g. misread walls all around) is
        redrawn: it holds no decision to learn from. (In a team, robot 0 boxed in by teammates
        at the start stands by until they make way.)"""
        for _ in range(100):
            self.scene_index = stream.integer(len(self.scenes))
            self.team = UsarTeam(self.scenes[self.scene_index], num_robots=self.num_robots,
                                 config=self.config, domain_config=self.domain_config,
                                 seed=stream.seed_for_child())
            if not self.team.states[self.robot].mission_done or self.num_robots > 1:
                break  # (in a team, teammates may open it: robot 0 stands by)
        self._policies = [None] + [self.teammates(stream.seed_for_child())
                                   for _ in range(1, self.num_robots)]
        self._done = [False] * self.num_robots
        if self.num_robots > 1 and mission_over(self.team.states[self.robot],
                                                self.config.control_mode):
            self._team_moves_on(True, False)  # boxed in by teammates at the start
        return self.team.states[self.robot]

    def step(self, action: int) -> tuple[RobotState, float, bool, bool]:
        team = self.team
        reward, term, trunc = team.step(self.robot, int(action))
        if self.num_robots == 1:
            self._done[0] = term or trunc
        else:
            term = self._team_moves_on(term, trunc)
        return team.states[self.robot], reward, term, trunc

    def _team_moves_on(self, term: bool, trunc: bool) -> bool:
        """The teammates act until robot 0 decides again; returns whether robot 0's episode is
        over. A robot 0 with nothing left in its map stands by while a teammate explores (this
        returns once it has something to do again)."""
        team = self.team
        while True:
            if trunc or (term and not team.stand_by(self.robot, self._done)):
                self._done[0] = True
                self._teammates_act()  # the teammates go on to the ends of their missions
                return term
            self._teammates_act()
            team.states[self.robot] = team.analyse(self.robot)  # teammates changed the map
            term = mission_over(team.states[self.robot], self.config.control_mode)
            if not term:
                return False

    def _teammates_act(self) -> None:
        """Teammates act until robot 0 has the earliest clock again (all of them to the end of
        their missions once robot 0's is over)."""
        team = self.team
        while True:
            waiting = [(team.iface.clock(k), k) for k in range(1, self.num_robots)
                       if not self._done[k]]
            if not waiting:
                break
            t, k = min(waiting)
            if t > team.iface.clock(self.robot) and not self._done[0]:
                break
            if team.states[k] is None or team.states[k].step != team.steps[k] or \
                    team.standing_by[k]:
                team.states[k] = team.analyse(k)
            policy = self._policies[k]
            if mission_over(team.states[k], self.config.control_mode):
                if team.stand_by(k, self._done):
                    continue  # e.g. boxed in by teammates at the start: it looks again later
                self._done[k] = True
                end = getattr(policy, "end", None)
                if end is not None:
                    end(team, k)
                continue
            r_k, t_k, tr_k = team.step(k, policy(team, k))
            observe = getattr(policy, "observe", None)
            if observe is not None:
                observe(team, k, r_k, t_k, tr_k)
            # (A teammate whose episode ended, the tables learned it so, stands by while
            # another explores; its policy starts again from Root if the map opens up.)
            self._done[k] = tr_k or (t_k and not team.stand_by(k, self._done))
