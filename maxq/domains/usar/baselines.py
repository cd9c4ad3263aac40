"""Baselines the learned hierarchy is compared with.

* :class:`GreedyFrontier`: nearest-frontier exploration as ROS ``explore_lite`` does it: every
  frontier cluster of the team map gets the cost ``potential_scale * distance - gain_scale *
  size`` (distance = planned path cost to the nearest cell that observes the cluster); the robot
  drives the planned path to the cheapest one, and blacklists a cluster whose goal it cannot
  reach (no path, or no new cell within ``progress_timeout`` primitives); with no frontier
  left it drives next to the nearest open victim candidate. Victim candidates in
  range are scanned until the evidence decides (tag if the log-likelihood ratio passes
  ``tag_llr``, dismiss below ``dismiss_llr``, at most ``max_scans``). ``tag_llr`` is the
  hierarchy's evidence standard for a tag (``HIGH_CERTAINTY_LLR``, 3: the TagCandidate
  subtask is available from there): one decoy false alarm at high certainty gives 2.75, so a
  lower threshold tags on a single false alarm (docs/decisions/frontier-tag-evidence.md).
* Flat Q-learning on the same state features: :class:`FlatUsarMDP` exposes the task with one
  integer state (Navigate features x victim-identification features) and the primitive actions
  only; claims and aims are made by the nearest-frontier rule, as a flat learner has no subtasks
  to make them. Learn it with :class:`maxq.flat_q.FlatQLearner`.
"""

from __future__ import annotations

import dataclasses
import math
import time

from maxq.domains.usar.actions import (
    CLAIM_0,
    DISMISS,
    NAV_BACKWARD,
    NAV_FORWARD,
    NAV_PRIMITIVES,
    REQUEST_HUMAN,
    SCAN,
    TAG,
    nav_action,
)
from maxq.domains.usar.features import (
    HIGH_CERTAINTY_LLR,
    NAV_SIZE,
    VI_SIZE,
    RobotState,
    mission_over,
    open_candidates,
)
from maxq.domains.usar.interface import HEADING_STEPS
from maxq.domains.usar.robot_mdp import UsarRobotMDP
from maxq.domains.usar.task_config import TaskConfig
from maxq.domains.usar.team import UsarTeam
from maxq.domains.usar.team_map import Frontier, frontier_clusters, observation_spots
from maxq.mdp import MDPInfo
from maxq.random_stream import RandomStream


@dataclasses.dataclass
class GreedyFrontier:
    """explore_lite-style exploration for one robot of a :class:`~maxq.domains.usar.team.UsarTeam`.

    Args:
        potential_scale / gain_scale: explore_lite's cost weights (its defaults 3 and 1).
        progress_timeout: primitives without a new known cell before the goal is blacklisted.
        tag_llr / dismiss_llr: tag a candidate whose victim : decoy log-likelihood ratio is
            at least ``tag_llr``, dismiss it at most ``dismiss_llr``; scan it again in between,
            at most ``max_scans`` times (then the sign decides).
    """

    potential_scale: float = 3.0
    gain_scale: float = 1.0
    progress_timeout: int = 30
    tag_llr: float = HIGH_CERTAINTY_LLR
    dismiss_llr: float = -2.0
    max_scans: int = 3

    def __post_init__(self):
        self._goal: dict[int, tuple] = {}
        self._since: dict[int, int] = {}
        self._known: dict[int, int] = {}

    def act(self, team: UsarTeam, robot: int) -> int:
        """The task action (see :mod:`maxq.domains.usar.actions`) for ``robot`` now."""
        s = team.states[robot]
        if s.disabled:
            return REQUEST_HUMAN if team.config.control_mode == "semi-autonomous" else SCAN
        if s.candidate is not None:
            grid = team.map.view(robot)
            llr = float(grid.victim_llr[grid.index(*s.candidate)])
            if llr >= self.tag_llr:
                return TAG
            scans = team.candidate_scans.get(s.candidate, 0)
            if llr <= self.dismiss_llr or scans >= self.max_scans:
                return DISMISS if llr < 0 else TAG
            return SCAN
        heading = self._next_heading(team, robot)
        if heading < 0:
            if s.frontier_cells == 0 and team.config.control_mode == "semi-autonomous":
                return REQUEST_HUMAN  # nothing left to explore in my map: ask the operator
            return SCAN
        # The task's Navigate actions are in the D_E frame of its own aim; express the absolute
        # heading in that frame.
        r, c, h = team.iface.pose(robot)
        if team.turn_cost > 0 and heading == (h + 2) % 4:
            return nav_action(0, NAV_BACKWARD)  # the plan reverses along the axis
        if h != heading:
            return nav_action(0, (heading - h) % 4 - 1)  # turn by LEFT / BACK / RIGHT
        return nav_action(0, NAV_FORWARD)

    def _next_heading(self, team: UsarTeam, robot: int) -> int:
        grid = team.map.view(robot)
        r, c, _ = team.iface.pose(robot)
        known = int((team.map.merged.cls >= 0).sum())
        if known != self._known.get(robot):
            self._known[robot] = known
            self._since[robot] = 0
        else:
            self._since[robot] = self._since.get(robot, 0) + 1
        goal = self._goal.get(robot)
        if goal is not None and self._since[robot] > self.progress_timeout:
            team.robots[robot].blacklist.update(goal[1])
            self._goal[robot] = goal = None
            self._since[robot] = 0
        others = {team.iface.pose(k)[:2] for k in range(team.num_robots) if k != robot}
        dm = team.distance_map(robot, grid, others)
        best = (math.inf, None, None)
        for fr in frontier_clusters(grid):
            cells = [x for x in fr.cells if x not in team.robots[robot].blacklist]
            if not cells:
                continue
            spots = observation_spots(grid, type(fr)(tuple(cells)))
            d, spot = min(((dm.distance(*p), p) for p in spots), default=(math.inf, None))
            if not math.isfinite(d):
                # Unreachable: explore_lite blacklists it.
                team.robots[robot].blacklist.update(cells)
                continue
            cost = self.potential_scale * d - self.gain_scale * len(cells)
            if cost < best[0]:
                best = (cost, spot, tuple(cells))
        if best[1] is None:
            # Nothing left to explore: drive next to the nearest open victim candidate (the
            # task's mission does not end before they are resolved).
            for cell in open_candidates(grid):
                if cell in team.robots[robot].blacklist:
                    continue
                spots = observation_spots(grid, Frontier((cell,)))
                d, spot = min(((dm.distance(*p), p) for p in spots), default=(math.inf, None))
                if 0 < d < best[0]:
                    best = (d, spot, (cell,))
        if best[1] is None:
            self._goal[robot] = None
            return -1
        if goal is None or goal[1] != best[2]:
            self._goal[robot] = (best[1], best[2])
        path = dm.path_to(*best[1])
        if not path:
            return -1
        return HEADING_STEPS.index((path[0][0] - r, path[0][1] - c))


def run_policy_mission(team: UsarTeam, policies, *, max_primitives: int | None = None) -> dict:
    """Runs a team mission: the robot with the earliest clock acts next (``policies[k](team, k)
    -> action``) until every robot is done (a robot with nothing left in its map stands by while
    a teammate explores: :meth:`UsarTeam.stand_by`); returns the metrics."""
    start = time.perf_counter()
    done = [False] * team.num_robots
    limit = max_primitives or team.max_primitives
    while not all(done):
        k = min((team.iface.clock(j), j) for j in range(team.num_robots) if not done[j])[1]
        if team.robots[k].standing_by:
            team.refresh_state(k)  # teammates changed the map meanwhile
            if mission_over(team.states[k], team.config.control_mode):
                done[k] = not team.stand_by(k, done)
                continue
        _, term, trunc = team.step(k, policies[k](team, k))
        if term and team.stand_by(k, done):
            continue
        if term or trunc or team.robots[k].steps >= limit:
            done[k] = True
    return team.metrics(wall_time_s=time.perf_counter() - start)


# ---- flat Q ----------------------------------------------------------------------------------
FLAT_VI_VALUES = VI_SIZE + 1
FLAT_N_STATES = (NAV_SIZE + 1) * FLAT_VI_VALUES * 2  # x disabled
# Flat actions: the six Navigate primitives (towards the nearest frontier's direction), then
# tag, scan, dismiss, request_human.
FLAT_ACTION_NAMES = ("turn_left", "turn_back", "turn_right", "forward", "backward",
                     "tag", "scan", "dismiss", "request_human")
FLAT_N_ACTIONS = len(FLAT_ACTION_NAMES)


def nearest_direction(s: RobotState) -> int:
    """The direction whose cone holds the nearest reachable frontier (-1 if none)."""
    finite = [(d, h) for h, d in enumerate(s.cones) if math.isfinite(d) and s.nav[h] >= 0]
    return min(finite)[1] if finite else -1


def flat_index(s: RobotState) -> int:
    """The flat learner's state: Navigate features towards the nearest frontier x victim
    identification features x disabled."""
    d = nearest_direction(s)
    nav = s.nav[d] if d >= 0 else NAV_SIZE
    vi = s.vi if s.vi >= 0 else VI_SIZE
    return (nav * FLAT_VI_VALUES + vi) * 2 + int(s.disabled)


def flat_to_task_action(s: RobotState, a: int) -> int:
    """The task action of flat action ``a`` in state ``s``."""
    if a < NAV_PRIMITIVES:
        return nav_action(max(nearest_direction(s), 0), a)
    return (TAG, SCAN, DISMISS, REQUEST_HUMAN)[a - NAV_PRIMITIVES]


class FlatUsarMDP:
    """The task as a finite MDP for :class:`maxq.flat_q.FlatQLearner` (see module docstring)."""

    def __init__(self, scenes, *, num_robots: int = 1, config: TaskConfig | None = None,
                 domain_config=None, gamma: float = 0.95):
        self.inner = UsarRobotMDP(scenes, num_robots=num_robots, config=config,
                                  domain_config=domain_config, gamma=gamma)
        n = FLAT_N_ACTIONS if self.inner.config.control_mode == "semi-autonomous" \
            else FLAT_N_ACTIONS - 1
        actions = tuple(range(n))
        self.info = MDPInfo(n_actions=FLAT_N_ACTIONS, gamma=gamma, n_states=FLAT_N_STATES,
                            valid_actions=lambda _s, a=actions: a,
                            action_names=FLAT_ACTION_NAMES)

    @property
    def team(self) -> UsarTeam:
        return self.inner.team

    def reset(self, stream: RandomStream, state=None) -> int:
        self.inner.reset(stream)
        return self._auto()

    def _auto(self) -> int:
        """Claims by the nearest-sub-scene rule (a flat learner has no subtask to do it);
        returns the integer state."""
        team = self.inner.team
        for _ in range(3):
            s = team.states[0]
            if s.mission_done or s.disabled or s.candidate is not None or s.claim is not None \
                    or s.claim_slots[0] is None:
                break
            team.step(0, CLAIM_0)
        return flat_index(team.states[0])

    def step(self, action: int):
        team = self.inner.team
        _, r, term, trunc = self.inner.step(flat_to_task_action(team.states[0], int(action)))
        if not (term or trunc):
            s_int = self._auto()
            s = team.states[0]
            term = mission_over(s, self.inner.config.control_mode)
        else:
            s_int = flat_index(team.states[0])
        return s_int, r, term, trunc

    def policy(self, learner):
        """A team policy ``(team, robot) -> task action`` acting greedily on ``learner``'s Q."""
        def act(team, robot):
            s = team.states[robot]
            return flat_to_task_action(s, learner.greedy_action(flat_index(s)))
        return act
