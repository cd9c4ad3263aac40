"""The cell-level rescue domain: a fast stand-in for the 3D diagram, behind :class:`RescueInterface`.

Description:
    A world spec (``DESIGN.md``; a named world, a file, or a random scene) with N robots on its
    start cells. Each robot has a pose (cell, heading) and its own clock. Outcomes follow the
    ground-truth class of the cell a move enters: open and downhill floor is entered; climbable
    rubble is entered, with ``stuck_probability`` of getting stuck there (the robot cannot go on
    until a human operator rocks it free); a wall, a non-climbable object (large rubble, chair,
    desk, decoy), a victim or another robot blocks the move, which counts as a collision; a drop
    (hole) is entered and incapacitates the robot for good.

Action space:
    :class:`~maxq.domains.usar.interface.Primitive`: ROTATE_FRONT/LEFT/BACK/RIGHT (rotate to the
    absolute heading EAST/NORTH/WEST/SOUTH), FORWARD, BACKWARD (one cell, keeping the heading),
    SCAN (the depth/victim sweep).

Observation (sensing, drawn at each SCAN and read until the next):
    * ``observe_neighbours``: the class of each of the four neighbour cells drawn from row
      ``true class`` of the confusion matrix ``DomainConfig.confusion`` (the terrain
      categorizer's errors); a wall on the edge reads as NON_CLIMBABLE with its ``walls`` bit set.
    * ``detect_victims``: each victim within ``detection_range`` cells (Chebyshev) that is in line
      of sight (no wall on the way) is reported with probability
      ``p1 * exp(-(d - 1) / decay)`` (d the centre distance in cells); a decoy raises a false alarm
      with ``false_alarm_p1 * exp(-(d - 1) / decay)``. Each report carries a certainty bit.

Starting state:
    Robot k (0-based) on the start cell of robot k+1, heading EAST, clock 0, nothing scanned yet.

Rewards:
    None here: the domain is the world, the rewards of Table 2 / Table 6 belong to the task
    hierarchy (:mod:`maxq.domains.usar.hierarchy`).

Episode end:
    None here either; missions end in the executive (:mod:`maxq.domains.usar.mission`).

Arguments:
    ``spec`` (WorldSpec), ``num_robots`` (1..number of starts), ``config`` (:class:`DomainConfig`),
    ``seed`` (int; all randomness comes from one ``numpy.random.Generator``).

References:
    Thesis section 2.2.3.1 and 4 (``../shared/reference/maxq_usar_thesis.txt``); the 2D
    reference work it cites trained the same hierarchy on a cell-level map.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from maxq.domains.usar.interface import (
    HEADING_STEPS,
    Detection,
    Observation,
    Outcome,
    Primitive,
)
from worlds.spec import Terrain, WorldSpec

NUM_CLASSES = len(Terrain)

# Rows: true class (Terrain order), columns: reported class. The depth categorizer cannot tell a
# person from an obstacle, so victims read as NON_CLIMBABLE; the victim sensor finds them.
DEFAULT_CONFUSION = (
    (0.96, 0.03, 0.01, 0.00, 0.00, 0.00),  # OPEN
    (0.04, 0.90, 0.06, 0.00, 0.00, 0.00),  # CLIMBABLE
    (0.00, 0.03, 0.97, 0.00, 0.00, 0.00),  # NON_CLIMBABLE
    (0.00, 0.00, 0.02, 0.98, 0.00, 0.00),  # DROP
    (0.03, 0.02, 0.00, 0.00, 0.95, 0.00),  # DOWNHILL
    (0.00, 0.00, 1.00, 0.00, 0.00, 0.00),  # VICTIM
)
PERFECT_CONFUSION = tuple(tuple(1.0 if i == j else 0.0 for j in range(NUM_CLASSES))
                          for i in range(NUM_CLASSES))


@dataclasses.dataclass(frozen=True)
class Durations:
    """Per-primitive duration model (in seconds of simulated time).

    The defaults are the 3D P3AT's (0.6 m cells, default MoveController speeds, the senses on),
    measured with ``python scripts/calibrate_durations.py --out out/durations``; the measured
    samples and how they were taken are in ``docs/decisions/durations.md``.
    ``idle_s`` is not measured (no motion: one controller settle).
    """

    move_s: float = 2.45  # FORWARD/BACKWARD onto flat floor, one cell
    climb_s: float = 2.4  # FORWARD/BACKWARD onto climbable rubble
    rotate_90_s: float = 3.25  # a quarter turn
    rotate_180_s: float = 6.24  # a half turn
    scan_s: float = 3.18  # the +-10 deg depth sweep of the four scanners
    bump_s: float = 3.4  # time lost by a blocked move (drive, bump, stop)
    idle_s: float = 1.0  # a primitive of a disabled robot, a rotation to the current heading

    def rotation_s(self, quarter_turns: int) -> float:
        """Duration of a rotation by ``quarter_turns`` (0..3; 3 is a quarter turn the other
        way)."""
        turns = int(quarter_turns) % 4
        return self.idle_s if turns == 0 else (self.rotate_180_s if turns == 2
                                               else self.rotate_90_s)


@dataclasses.dataclass(frozen=True)
class DomainConfig:
    """Parameters of the cell-level domain. Probabilities are in [0, 1].

    Attributes:
        stuck_probability: chance that entering climbable rubble leaves the robot stuck.
        confusion: 6 x 6 row-stochastic matrix, rows the true :class:`Terrain`, columns the class
            the terrain categorizer reports.
        detection_range: victim-sensor range (in cells, Chebyshev distance).
        detect_p1: probability of reporting a victim one cell away.
        false_alarm_p1: probability that a decoy one cell away is reported as a victim.
        detect_decay: distance decay of both (in cells): p(d) = p1 * exp(-(d - 1) / decay).
        victim_high_certainty: chance a victim report carries the high-certainty bit.
        decoy_high_certainty: chance a decoy's false alarm carries the high-certainty bit.
        durations: the per-primitive duration model.

    The victim-sensor defaults follow ``systems.victim_sensor`` (a victim in view is reported,
    a decoy raises a false alarm with probability 0.2 per update), shortened to 2 cells
    (1.2 m) because the cell-level robot does not aim its camera.
    """

    stuck_probability: float = 0.02
    confusion: tuple[tuple[float, ...], ...] = DEFAULT_CONFUSION
    detection_range: int = 2
    detect_p1: float = 0.98
    false_alarm_p1: float = 0.2
    detect_decay: float = 1.0
    victim_high_certainty: float = 0.8
    decoy_high_certainty: float = 0.25
    durations: Durations = dataclasses.field(default_factory=Durations)

    def validate(self) -> None:
        """Raises ValueError naming the bad field."""
        for name in ("stuck_probability", "detect_p1", "false_alarm_p1", "victim_high_certainty",
                     "decoy_high_certainty"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"DomainConfig.{name} must be a probability in [0, 1], "
                                 f"got {value!r}")
        m = np.asarray(self.confusion, dtype=float)
        if m.shape != (NUM_CLASSES, NUM_CLASSES):
            raise ValueError(f"DomainConfig.confusion must be {NUM_CLASSES} x {NUM_CLASSES} "
                             f"(rows/columns {', '.join(t.name for t in Terrain)}), got shape "
                             f"{m.shape}")
        if (m < 0).any() or not np.allclose(m.sum(axis=1), 1.0, atol=1e-6):
            raise ValueError("DomainConfig.confusion rows must be probabilities summing to 1, got "
                             f"row sums {np.round(m.sum(axis=1), 6).tolist()}")
        if self.detection_range < 1:
            raise ValueError(f"DomainConfig.detection_range must be >= 1 cell, got "
                             f"{self.detection_range!r}")
        if self.detect_decay <= 0:
            raise ValueError(f"DomainConfig.detect_decay must be > 0 cells, got "
                             f"{self.detect_decay!r}")
        for f in dataclasses.fields(self.durations):
            if getattr(self.durations, f.name) < 0:
                raise ValueError(f"Durations.{f.name} must be >= 0 s")


_BLOCKING = (int(Terrain.NON_CLIMBABLE), int(Terrain.VICTIM))
_FLAT = (int(Terrain.OPEN), int(Terrain.DOWNHILL))


class UsarDomain:
    """The cell-level rescue scene; implements :class:`RescueInterface` (see module docstring).

    All mutable state (poses, clocks, flags, the generator, sensor readings, counters) lives in
    this object; one seeded ``numpy.random.Generator`` makes every run reproducible.
    """

    def __init__(self, spec: WorldSpec, *, num_robots: int = 1, config: DomainConfig | None = None,
                 seed: int = 0):
        config = config or DomainConfig()
        config.validate()
        starts = spec.starts
        if not 1 <= num_robots <= len(starts):
            raise ValueError(f"num_robots must be in 1..{len(starts)} for world {spec.name!r} "
                             f"(it has {len(starts)} robot start(s)), got {num_robots!r}")
        self.spec = spec
        self.config = config
        self.num_robots = num_robots
        self.height, self.width = spec.height, spec.width
        self._terrain = spec.terrain_grid()  # H x W, -1 void
        self._walls = np.zeros((self.height, self.width, 4), dtype=bool)
        for r, c in spec.cells():
            for h in range(4):
                self._walls[r, c, h] = spec.wall_between(r, c, h)
        self._cum_confusion = np.cumsum(np.asarray(config.confusion, dtype=float), axis=1)
        self._cum_confusion[:, -1] = 1.0 + 1e-12
        self.victim_cells = list(spec.victims)
        self.decoy_cells = list(spec.decoys)
        self._sightings = self._visible_targets()
        self.rng = np.random.default_rng(seed)
        self.row = [0] * num_robots
        self.col = [0] * num_robots
        self.heading = [0] * num_robots
        self._clock = [0.0] * num_robots
        self.stuck = [False] * num_robots
        self.fallen = [False] * num_robots
        self._last_blocker = [False] * num_robots  # the last blocked move hit a teammate
        self._occupant = -np.ones((self.height, self.width), dtype=np.int64)
        for k in range(num_robots):
            r, c = starts[k + 1]
            self.row[k], self.col[k] = r, c
            self._occupant[r, c] = k
        self._scan: list[tuple[Observation, list[Detection]] | None] = [None] * num_robots
        self.collisions = 0
        self.incapacitations = 0
        self.primitives = 0
        self.tags: list[tuple[int, int, int]] = []  # (robot, row, col)

    # ---- RescueInterface ---------------------------------------------------------------------
    def pose(self, robot: int) -> tuple[int, int, int]:
        return self.row[robot], self.col[robot], self.heading[robot]

    def clock(self, robot: int) -> float:
        return self._clock[robot]

    def is_disabled(self, robot: int) -> bool:
        return self.stuck[robot] or self.fallen[robot]

    def execute(self, robot: int, primitive: Primitive) -> Outcome:
        d = self.config.durations
        p = int(primitive)
        self.primitives += 1
        if self.stuck[robot] or self.fallen[robot]:
            self._clock[robot] += d.idle_s
            return Outcome.DISABLED
        if p <= 3:  # rotate to heading p
            turns = (p - self.heading[robot]) % 4
            self._clock[robot] += d.rotation_s(turns)
            self.heading[robot] = p
            return Outcome.ROTATED
        if p == Primitive.SCAN:
            self._clock[robot] += d.scan_s
            self._scan[robot] = (self._sense_terrain(robot), self._sense_victims(robot))
            return Outcome.SCANNED
        if p not in (Primitive.FORWARD, Primitive.BACKWARD):
            raise ValueError(f"unknown primitive {primitive!r}; expected one of "
                             f"{', '.join(x.name for x in Primitive)}")
        h = self.heading[robot] if p == Primitive.FORWARD else (self.heading[robot] + 2) % 4
        r, c = self.row[robot], self.col[robot]
        dr, dc = HEADING_STEPS[h]
        nr, nc = r + dr, c + dc
        self._last_blocker[robot] = False
        if self._walls[r, c, h] or self._occupant[nr, nc] >= 0 or self._terrain[nr, nc] in _BLOCKING:
            self._last_blocker[robot] = not self._walls[r, c, h] and self._occupant[nr, nc] >= 0
            self.collisions += 1
            self._clock[robot] += d.bump_s
            return Outcome.BLOCKED
        cls = self._terrain[nr, nc]
        self._occupant[r, c] = -1
        self._occupant[nr, nc] = robot
        self.row[robot], self.col[robot] = nr, nc
        self._scan[robot] = None
        if cls in _FLAT:
            self._clock[robot] += d.move_s
            return Outcome.MOVED
        if cls == Terrain.DROP:
            self._clock[robot] += d.move_s
            self.fallen[robot] = True
            self.incapacitations += 1
            return Outcome.FELL
        self._clock[robot] += d.climb_s  # climbable
        if self.rng.random() < self.config.stuck_probability:
            self.stuck[robot] = True
            self.incapacitations += 1
            return Outcome.STUCK
        return Outcome.CLIMBED

    def blocked_by_robot(self, robot: int) -> bool:
        return bool(self._last_blocker[robot])

    def turn_failed(self, robot: int) -> bool:
        return False  # rotations on the grid always succeed

    def observe_neighbours(self, robot: int) -> Observation:
        scan = self._require_scan(robot)
        return scan[0]

    def detect_victims(self, robot: int) -> list[Detection]:
        scan = self._require_scan(robot)
        return list(scan[1])

    def tag(self, robot: int, row: int, col: int) -> bool:
        self.tags.append((robot, int(row), int(col)))
        return self._near_victim(row, col)

    def teleop_recover(self, robot: int, duration_s: float) -> bool:
        self._clock[robot] += float(duration_s)
        if self.stuck[robot] and not self.fallen[robot]:
            self.stuck[robot] = False
            return True
        return False

    def ground_truth(self) -> WorldSpec:
        return self.spec

    def spend(self, robot: int, duration_s: float) -> None:
        """Advances the robot's clock by ``duration_s`` seconds without acting (messages)."""
        self._clock[robot] += float(duration_s)

    # ---- ground-truth queries (mission monitor, operator, rewards) ---------------------------
    def terrain(self, row: int, col: int) -> int:
        """GROUND TRUTH class of a cell (-1 for void or outside the plan)."""
        if 0 <= row < self.height and 0 <= col < self.width:
            return int(self._terrain[row, col])
        return -1

    def wall(self, row: int, col: int, heading: int) -> bool:
        """GROUND TRUTH: wall on the ``heading`` edge of cell (row, col)."""
        return bool(self._walls[row, col, heading])

    def occupant(self, row: int, col: int) -> int:
        """Robot id on the cell, or -1."""
        return int(self._occupant[row, col])

    def victims_found(self) -> int:
        """Victims with a tag within one cell (Chebyshev)."""
        return sum(1 for v in self.victim_cells
                   if any(max(abs(v[0] - r), abs(v[1] - c)) <= 1 for _, r, c in self.tags))

    def false_tags(self) -> int:
        """Tags not within one cell of any victim."""
        return sum(1 for _, r, c in self.tags if not self._near_victim(r, c))

    @property
    def mission_time_s(self) -> float:
        return max(self._clock)

    # ---- internals ---------------------------------------------------------------------------
    def _require_scan(self, robot: int):
        scan = self._scan[robot]
        if scan is None:
            raise RuntimeError(f"robot {robot} has not scanned at its current pose "
                               f"{self.pose(robot)}; execute Primitive.SCAN first")
        return scan

    def _near_victim(self, row: int, col: int) -> bool:
        return any(max(abs(v[0] - row), abs(v[1] - col)) <= 1 for v in self.victim_cells)

    def _sense_terrain(self, robot: int) -> Observation:
        r, c = self.row[robot], self.col[robot]
        u = self.rng.random(4)
        classes = []
        walls = []
        far = []
        for h in range(4):
            if self._walls[r, c, h]:
                classes.append(int(Terrain.NON_CLIMBABLE))
                walls.append(True)
                far.append(False)
                continue
            dr, dc = HEADING_STEPS[h]
            true = self._terrain[r + dr, c + dc]
            classes.append(int(np.searchsorted(self._cum_confusion[true], u[h], side="right")))
            walls.append(False)
            far.append(bool(self._walls[r + dr, c + dc, h]) and true not in _BLOCKING)
        return Observation(tuple(classes), tuple(walls), tuple(far))

    def _sense_victims(self, robot: int) -> list[Detection]:
        cfg = self.config
        out = []
        for (tr, tc, dist, is_victim) in self._sightings.get((self.row[robot], self.col[robot]), ()):
            p1, hi = ((cfg.detect_p1, cfg.victim_high_certainty) if is_victim
                      else (cfg.false_alarm_p1, cfg.decoy_high_certainty))
            u_detect, u_certain = self.rng.random(2)
            if u_detect < p1 * math.exp(-(dist - 1.0) / cfg.detect_decay):
                out.append(Detection(tr, tc, bool(u_certain < hi)))
        return out

    def _visible_targets(self) -> dict[tuple[int, int], list[tuple[int, int, float, bool]]]:
        """For every cell, the victims/decoys within detection range in line of sight: a
        4-connected wall-free path of Manhattan length (a monotone staircase) exists."""
        targets = [(r, c, True) for r, c in self.victim_cells] + \
                  [(r, c, False) for r, c in self.decoy_cells]
        rng_cells = self.config.detection_range
        out: dict[tuple[int, int], list] = {}
        for r, c in self.spec.cells():
            seen = []
            for tr, tc, is_victim in targets:
                if (tr, tc) == (r, c) or max(abs(tr - r), abs(tc - c)) > rng_cells:
                    continue
                if self._monotone_path_open(r, c, tr, tc):
                    seen.append((tr, tc, math.hypot(tr - r, tc - c), is_victim))
            if seen:
                out[(r, c)] = seen
        return out

    def _monotone_path_open(self, r: int, c: int, tr: int, tc: int) -> bool:
        """True when some shortest 4-connected path from (r, c) to (tr, tc) crosses no wall and
        passes only real, non-blocking cells before the target."""
        hr = 3 if tr > r else 1  # SOUTH or NORTH
        hc = 0 if tc > c else 2  # EAST or WEST
        frontier = {(r, c)}
        for _ in range(abs(tr - r) + abs(tc - c)):
            nxt = set()
            for (a, b) in frontier:
                for h, cond in ((hr, a != tr), (hc, b != tc)):
                    if not cond or self._walls[a, b, h]:
                        continue
                    dr, dc = HEADING_STEPS[h]
                    na, nb = a + dr, b + dc
                    if (na, nb) == (tr, tc):
                        return True
                    if self._terrain[na, nb] in (-1, *_BLOCKING):
                        continue
                    nxt.add((na, nb))
            frontier = nxt
        return False
