"""A USAR team on one scene: the interface, the team map, one record per robot, and its steps.

Description:
    :class:`UsarTeam` couples a :class:`RescueInterface` (the cell-level domain, later the 3D
    adapter) with a :class:`TeamMap`, keeps every robot's map up to date from its scans (a move
    is followed by a SCAN when the sweep can add to the map: an unknown neighbour behind no
    known wall, or a victim candidate in range; :meth:`UsarTeam.scan_informative`), and
    recomputes, after each primitive, the features the hierarchy and the flat learner need
    (:meth:`UsarTeam.refresh_state`: :func:`maxq.domains.usar.claims.settle`, then
    :func:`maxq.domains.usar.features.robot_state`). Paths are planned turn-aware (quarter
    turns cost time, reversing is a BACKWARD; :mod:`maxq.domains.usar.planning`).
    :meth:`UsarTeam.step` runs one action of :mod:`maxq.domains.usar.actions` for one robot
    and returns the transition reward of :mod:`maxq.domains.usar.task_config`.

Starting state:
    Robots on their start cells; each robot scans once before its first decision.

Episode end:
    terminated (:func:`~maxq.domains.usar.features.mission_over`) when the robot's map has no
    reachable frontier and no open victim candidate (semi-autonomously: and the robot has then
    asked the operator, who handed it straight back), or the robot is incapacitated for good
    (fell, or stuck without an operator); truncated after ``UsarTeam.max_primitives``
    primitives of the robot.

Reads the world's ground truth only for the domain, the operator, rewards and metrics
(:meth:`UsarTeam.metrics`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from maxq.domains.usar.actions import (
    ACTION_NAMES,
    CLAIM_0,
    CLAIM_ACTIONS,
    DISMISS,
    N_ACTIONS,
    NAV_FORWARD,
    NAV_PRIMITIVES,
    REQUEST_HUMAN,
    SCAN,
    TAG,
)
from maxq.domains.usar.claims import settle
from maxq.domains.usar.domain import DomainConfig, UsarDomain
from maxq.domains.usar.features import (
    HIGH_CERTAINTY_BUCKET,
    VI_SCAN_BUCKETS,
    PlanView,
    RobotState,
    mission_over,
    robot_state,
)
from maxq.domains.usar.interface import HEADING_STEPS, Outcome, Primitive, rotate_to
from maxq.domains.usar.operator import ScriptedOperator
from maxq.domains.usar.planning import DistanceMap, distance_map
from maxq.domains.usar.sensing import (
    apply_detections,
    evidence_model,
    scan_informative,
    sweeps_seen_by,
)
from maxq.domains.usar.task_config import TaskConfig
from maxq.domains.usar.team_map import (
    TRAVERSABLE,
    UNKNOWN,
    VICTIM_DISMISSED,
    VICTIM_TAGGED,
    TeamMap,
)
from maxq.domains.usar.team_records import BumpMemory, MissionLog, RobotRecord
from worlds.spec import Terrain, WorldSpec


class UsarTeam:
    """A team on one scene: the interface, the team map, decisions of every robot, features.

    Args:
        spec: the world (its ground truth feeds only the domain, the operator and the metrics).
        num_robots: team size.
        config / domain_config: task and domain settings.
        seed: seeds the domain (sensing, stuck draws).
        interface: an existing :class:`RescueInterface` to use instead of a new
            :class:`UsarDomain` (the 3D adapter).

    Attributes (besides the arguments):
        map: the team map. robots: one :class:`RobotRecord` per robot. states: each robot's
        :class:`RobotState` at its last decision point (what policies read). bumps: edges
        closed by blocked moves. hard_turns: cells where a robot's rotation failed
        (``TaskConfig.hard_turn_cost``). candidate_scans: re-scans per victim candidate.
        operator: the Human Control operator. log: the mission's :class:`MissionLog`.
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
        self.robots = [RobotRecord() for _ in range(num_robots)]
        self.candidate_scans: dict[tuple[int, int], int] = {}
        self.bumps = BumpMemory()
        self.hard_turns: set[tuple[int, int]] = set()
        self.log = MissionLog()
        self.total_cells = spec.num_cells
        self._real = np.zeros((spec.height, spec.width), dtype=bool)
        for r, c in spec.cells():
            self._real[r, c] = True
        max_p = self.config.max_primitives
        self.max_primitives = int(max_p) if max_p else 6 * spec.num_cells + 50
        self._llr = evidence_model(self.domain_config)
        self._sensor_range = self.domain_config.detection_range
        d = self.domain_config.durations
        # Planning cost of a quarter turn in flat-move units (0: turn-blind planning).
        self.turn_cost = d.rotate_90_s / d.move_s if self.config.turn_aware and d.move_s > 0 \
            else 0.0
        self.operator = ScriptedOperator(delay_s=self.config.operator_delay_s,
                                         max_steps=self.config.operator_steps)
        self.states: list[RobotState | None] = [None] * num_robots
        for k in range(num_robots):
            self.sense(k)
        for k in range(num_robots):
            self.refresh_state(k)
        self._record_coverage()

    # ---- sensing -> map ------------------------------------------------------------------------
    def sense(self, robot: int, terrain: bool = True) -> int:
        """SCAN and write the readings into the robot's map; returns the number of cells that
        became known in the team map. ``terrain=False`` (a victim-identification re-scan at the
        same pose) keeps only the victim-sensor reports: the terrain readings of a repeated
        sweep from the same pose are not independent, so the map keeps the first ones."""
        iface = self.iface
        if iface.execute(robot, Primitive.SCAN) != Outcome.SCANNED:
            return 0  # a disabled robot's sweep does not run
        r, c, _ = iface.pose(robot)
        if not terrain:
            apply_detections(self.map, robot, r, c, iface.detect_victims(robot), self._llr)
            return 0
        # Keyed by the sweep's end time, so a step replayed over recorded primitives (the 3D
        # adapter re-runs step() from the top) counts each sweep once.
        self.robots[robot].swept.setdefault((r, c), set()).add(float(iface.clock(robot)))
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
        apply_detections(self.map, robot, r, c, iface.detect_victims(robot), self._llr)
        return self.map.known_cells() - before

    def scan_informative(self, robot: int) -> bool:
        """Whether a SCAN at the robot's cell can add anything to its map (always True with
        ``TaskConfig.scan_after_move = "always"``; :func:`sensing.scan_informative`)."""
        if self.config.scan_after_move == "always":
            return True
        grid = self.map.view(robot)
        r, c, _ = self.iface.pose(robot)
        swept = sweeps_seen_by(self.robots, robot, self.config.share_map)
        return scan_informative(grid, r, c, swept, self._sensor_range)

    # ---- analysis ------------------------------------------------------------------------------
    def tile_of(self, row: int, col: int) -> tuple[int, int]:
        """The sub-scene tile holding the cell (row, col)."""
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

    def plan_view(self, robot: int) -> PlanView:
        """The robot's map view, pose, teammates' cells and planning costs (no writes)."""
        iface = self.iface
        grid = self.map.view(robot)
        r, c, heading = iface.pose(robot)
        others = frozenset(iface.pose(k)[:2] for k in range(self.num_robots) if k != robot)
        return PlanView(grid=grid, row=r, col=c, heading=heading, others=others,
                        dm=self.distance_map(robot, grid, others))

    def refresh_state(self, robot: int) -> RobotState:
        """Settles ``robot``'s claim against its map (:func:`maxq.domains.usar.claims.settle`:
        may end, move or give up its claim, retry its blacklist and reopen bump edges), then
        computes its features (:func:`maxq.domains.usar.features.robot_state`); stores them in
        ``states[robot]`` and returns them."""
        survey = settle(self, robot)
        rec = self.robots[robot]
        iface = self.iface
        state = robot_state(
            survey, robot=robot, step=rec.steps, disabled=iface.is_disabled(robot),
            fallen=bool(getattr(iface, "fallen", [False] * self.num_robots)[robot]),
            served=rec.served, moved=rec.moved, sensor_range=self._sensor_range,
            candidate_scans=self.candidate_scans, clock_s=float(iface.clock(robot)))
        self.states[robot] = state
        return state

    # ---- acting --------------------------------------------------------------------------------
    def step(self, robot: int, action: int) -> tuple[float, bool, bool]:
        """Runs ``action`` for ``robot``; returns (reward, terminated, truncated) and refreshes
        ``states[robot]`` (and, for a shared map, nothing else: teammates refresh theirs when
        they next decide)."""
        rw = self.config.rewards
        rec = self.robots[robot]
        s = self.states[robot]
        if s is None or s.step != rec.steps:
            s = self.refresh_state(robot)
        rec.served = False
        rec.standing_by = False
        reward = 0.0
        claim_before = s.claim
        known_before = self.map.known_cells()
        pose_before = self.iface.pose(robot)[:2]
        rec.moved = False
        clock_before = float(self.iface.clock(robot))
        gained, nav_dir = self._act(robot, s, action, pose_before)
        reward += gained + rw.priced(float(self.iface.clock(robot)) - clock_before,
                                     self.map.known_cells() - known_before)
        rec.steps += 1
        self._track_progress(robot, s, nav_dir, known_before, pose_before)
        new = self.refresh_state(robot)
        if claim_before is not None and new.claim is None and action not in CLAIM_ACTIONS:
            if rec.claim_end == "explored":
                reward += rw.subscene_explored + rw.unvisited_regions_explored
            elif rec.claim_end == "given_up":  # with accessible unknown cells left
                reward += rw.subscene_left_unexplored
        terminated = mission_over(new, self.config.control_mode)
        if new.mission_done and not s.mission_done:
            reward += rw.mission_complete
        truncated = (not terminated) and rec.steps >= self.max_primitives
        self.log.rewards += reward
        self._record_coverage()
        return reward, terminated, truncated

    def _act(self, robot: int, s: RobotState, action: int,
             pose_before: tuple[int, int]) -> tuple[float, int]:
        """Runs the action; returns (its reward, the Navigate direction or -1)."""
        if 0 <= action < 4 * NAV_PRIMITIVES:
            nav_dir, q = divmod(action, NAV_PRIMITIVES)
            self.robots[robot].moved = q >= NAV_FORWARD
            if q >= NAV_FORWARD:
                return self._move(robot, s, nav_dir, q == NAV_FORWARD), nav_dir
            self.iface.execute(robot, rotate_to(self.iface.pose(robot)[2] + q + 1))
            if self.iface.turn_failed(robot):
                self.hard_turns.add(pose_before)
            return self.config.rewards.step, nav_dir
        if action == TAG:
            return self._tag(robot, s), -1
        if action == SCAN:
            self.sense(robot, terrain=False)
            if s.candidate is not None:
                self.candidate_scans[s.candidate] = self.candidate_scans.get(s.candidate, 0) + 1
            return self.config.rewards.step, -1
        if action == DISMISS:
            return self._dismiss(robot, s), -1
        if action == REQUEST_HUMAN:
            return self._request_human(robot), -1
        if action in CLAIM_ACTIONS:
            return self._claim(robot, s, action), -1
        raise ValueError(f"unknown action {action!r}; expected 0..{N_ACTIONS - 1} "
                         f"({', '.join(ACTION_NAMES)})")

    def _tag(self, robot: int, s: RobotState) -> float:
        rw = self.config.rewards
        if s.candidate is None:
            return rw.step
        correct = self.iface.tag(robot, *s.candidate)
        reward = rw.tag_correct if correct else rw.tag_false
        high = s.vi // VI_SCAN_BUCKETS >= HIGH_CERTAINTY_BUCKET
        reward += rw.tag_high_certainty if high else rw.tag_low_certainty
        self._resolve(robot, s.candidate, VICTIM_TAGGED)
        return reward

    def _dismiss(self, robot: int, s: RobotState) -> float:
        if s.candidate is None:
            return self.config.rewards.step
        reward = 0.0
        if self._ground_truth_victim_near(*s.candidate):
            reward += self.config.rewards.dismiss_victim
        self._resolve(robot, s.candidate, VICTIM_DISMISSED)
        return reward

    def _request_human(self, robot: int) -> float:
        rw = self.config.rewards
        if self.config.control_mode != "semi-autonomous":
            return rw.human_unnecessary
        necessary = self.operator.is_necessary(self, robot)
        driven = self.operator.take_control(self, robot)
        if necessary:
            self.log.human_necessary += 1
            reward = rw.human_necessary
        else:
            self.log.human_unnecessary += 1
            reward = rw.human_unnecessary
        # Served: the operator handed the robot straight back (drove it nowhere). After a drive
        # that has not yet shown the robot anything to explore it asks again (the operator
        # drives at most TaskConfig.operator_steps cells per request).
        self.robots[robot].served = not driven
        return reward

    def _claim(self, robot: int, s: RobotState, action: int) -> float:
        rw = self.config.rewards
        t = s.claim_slots[action - CLAIM_0]
        if t is None:
            t = s.claim_slots[0]  # an absent second slot falls back to the nearest
        reward = rw.step
        if self.num_robots > 1:  # the claim is a radio message to the teammates
            self.spend(robot, self.config.claim_s)
        if t is not None and t != s.claim:
            if s.claim is not None:
                reward += rw.subscene_left_unexplored
            rec = self.robots[robot]
            rec.claim = t
            rec.claim_time = float(self.iface.clock(robot))
            rec.stalled.clear()
        return reward

    def _track_progress(self, robot: int, s: RobotState, nav_dir: int, known_before: int,
                        pose_before: tuple[int, int]) -> None:
        """Navigate progress after a step: a grown map resets it; a step along the planned
        path from a point nearer its target than any since the map last grew is progress (a
        cycle of moves cannot keep resetting the budget); any other Navigate step counts
        against ``TaskConfig.navigate_budget``, after which the direction is stalled."""
        rec = self.robots[robot]
        known_after = self.map.known_cells()
        pose_after = self.iface.pose(robot)[:2]
        # (A 3D robot pushed by a teammate may end a step in a cell that is no neighbour.)
        step = (pose_after[0] - pose_before[0], pose_after[1] - pose_before[1])
        on_path = (nav_dir >= 0 and step in HEADING_STEPS and
                   HEADING_STEPS.index(step) == s.desired_heading[nav_dir])
        if known_after > known_before:
            rec.since_progress = 0
            rec.closest.clear()
            rec.stalled.clear()
        elif on_path and s.cones[nav_dir] < rec.closest.get(s.nav_target[nav_dir], math.inf):
            rec.closest[s.nav_target[nav_dir]] = s.cones[nav_dir]
            rec.since_progress = 0
        elif nav_dir >= 0:
            rec.since_progress += 1
            if rec.since_progress > self.config.navigate_budget:
                rec.stalled.add(nav_dir)  # NavigateToUnvisited must pick another one
                rec.since_progress = 0

    def stand_by(self, robot: int, done: Sequence[bool]) -> bool:
        """For a robot whose mission is over in its map (:func:`mission_over`): when it can
        still move and a teammate still explores (``done[j]`` false and not standing by), it
        stands by, spending ``TaskConfig.standby_s`` on its clock, and this returns True (look
        again then); otherwise False: its mission is over. Alone it never stands by."""
        s = self.states[robot]
        if s is None or s.fallen or s.disabled:
            return False
        if not any(not done[j] and not self.robots[j].standing_by
                   for j in range(self.num_robots) if j != robot):
            return False
        self.robots[robot].standing_by = True
        self.spend(robot, self.config.standby_s)
        return True

    def spend(self, robot: int, duration_s: float) -> None:
        """Advances the robot's clock by ``duration_s`` (in seconds) without acting (a radio
        message, waiting for the operator); an interface without clocks to spend ignores it."""
        spend = getattr(self.iface, "spend", None)
        if spend is not None:
            spend(robot, duration_s)

    def _move(self, robot: int, s: RobotState, d: int, forward: bool) -> float:
        """FORWARD / BACKWARD for Navigate(d); returns the Table 6 reward of the move."""
        rw = self.config.rewards
        iface = self.iface
        r, c, h = iface.pose(robot)
        move_h = h if forward else (h + 2) % 4
        dr, dc = HEADING_STEPS[move_h]
        grid = self.map.view(robot)
        was_visited = grid.is_visited(r + dr, c + dc)
        out = iface.execute(robot, Primitive.FORWARD if forward else Primitive.BACKWARD)
        if out == Outcome.BLOCKED:
            self._learn_bump(robot, r, c, move_h)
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
            # Only onto rubble not visited before (docs/decisions/climb-reward.md).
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
            self.sense(robot)
        return reward

    def _learn_bump(self, robot: int, r: int, c: int, move_h: int) -> None:
        """A move from (r, c) in heading ``move_h`` was blocked, by no known wall nor teammate:
        the cell beyond (``bump_marks = "cell"``) or the edge (``"edge"``) is not traversable,
        and the map learns it."""
        iface = self.iface
        dr, dc = HEADING_STEPS[move_h]
        grid = self.map.view(robot)
        if not grid.wall_at(r, c, move_h) and not iface.blocked_by_robot(robot) and \
                (r + dr, c + dc) not in {iface.pose(k)[:2]
                                         for k in range(self.num_robots) if k != robot}:
            if self.config.bump_marks == "edge":
                self.map.record_wall(robot, r, c, move_h)
                self.bumps.walls.add((r, c, move_h))
            else:
                self.map.record_class(robot, r + dr, c + dc, int(Terrain.NON_CLIMBABLE))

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
        n, w = m.cls.shape
        # The part of the map's window inside the world, in map (i) and world (r) indices.
        r0, r1 = max(0, m.row0), min(self._real.shape[0], m.row0 + n)
        c0, c1 = max(0, m.col0), min(self._real.shape[1], m.col0 + w)
        if r0 >= r1 or c0 >= c1:
            return 0 / self.total_cells
        known = m.cls[r0 - m.row0:r1 - m.row0, c0 - m.col0:c1 - m.col0] != UNKNOWN
        return int(np.count_nonzero(known & self._real[r0:r1, c0:c1])) / self.total_cells

    def _record_coverage(self) -> None:
        clock = max(self.iface.clock(k) for k in range(self.num_robots))
        self.log.coverage.append((sum(rec.steps for rec in self.robots), clock,
                                  self.explored_fraction()))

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
            "primitives": sum(rec.steps for rec in self.robots),
            "time_to_90_s": self.time_to_coverage(0.9),
        }

    def time_to_coverage(self, fraction: float) -> float:
        """Mission time (s) when the explored fraction first reached ``fraction`` (inf if never)."""
        for _, t, f in self.log.coverage:
            if f >= fraction - 1e-12:
                return t
        return math.inf
