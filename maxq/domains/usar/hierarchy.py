"""The MAXQ task hierarchy of the USAR team (thesis sections 2.2.3.1 and 4), on :mod:`maxq`.

The graph (Max nodes; primitive actions of :mod:`maxq.domains.usar.actions` in brackets)::

    Root                      S(V, S_s, M): claim? disabled? + two candidate sub-scene slots
    |-- SearchSubscene        S(V_i, L_R, M_i): victim candidate in range? disabled?
    |   |-- NavigateToUnvisitedRegions   S(L_R, M_i): per direction cone of the claimed
    |   |   |                              sub-scene: no frontier / the nearest / a farther one
    |   |   `-- Navigate(D_E), D_E in East, North, West, South (grounded)
    |   |         S(C_j, D_E, D_xy, L_V/R): heading in the D_E frame, front / left / right
    |   |         cells (free-new / free-seen / climbable-or-ramp / blocked)
    |   |         |-- Turn(D_E)  (offered only across D_E's axis; ends on the axis)
    |   |         |   `-- [rotate by theta = LEFT / RIGHT]
    |   |         |-- Forward(D_E) `-- [F]   (offered along the planned path, or into open
    |   |         `-- Backward(D_E) `-- [B]   floor not visited yet; B's tables also read the
    |   |                                      cell behind the robot)
    |   |-- VictimIdentification  S(L_V/R, M_i): evidence bucket x scans of the candidate
    |   |   |-- TagCandidate      (offered only when the evidence supports a victim)
    |   |   |   `-- [tag]
    |   |   |-- [scan]
    |   |   `-- DismissCandidate  (offered only when the evidence supports "not a victim")
    |   |       `-- [dismiss]
    |   `-- HumanControl      (no state)
    |       `-- [request_human]
    |-- ClaimSubscene(k), k = 0, 1 (offered only without a claim: a claim is kept until
    |   |                        its sub-scene is explored or given up, or moves to a
    |   |                        nearer free one, TaskConfig.reclaim_margin)
    |   `-- [claim sub-scene slot k]
    `-- HumanControl

Navigate(D_E) is "direction-based frontier exploration": D_E is the global exploration
direction chosen by NavigateToUnvisitedRegions; inside Navigate, the local desired direction is
the first leg of the planned path to the nearest frontier of the claimed sub-scene in D_E's
cone, and the features are expressed in that frame, so one table serves every heading. Of the
8 cells C_j the features keep the three the robot can drive into next (front, left, right);
D_xy enters through the map classes (climbable rubble and ramps are "risky").

Turning: the P3AT drives backward as fast as forward (``Durations``), and the planned path
counts quarter turns, not reversals (``TaskConfig.turn_aware``), so a half turn never helps:
BACKWARD does it without the 7.6 s of rotation. Turn(D_E) holds the two quarter turns and is
offered only when the robot stands across D_E's axis, where no move follows D_E without a
turn; it ends as soon as the robot is on the axis (docs/decisions/navigate-subtasks.md).
Forward(D_E) / Backward(D_E) hold F and B and run one primitive each; they are offered when the
move follows the planned path or enters open floor not visited yet (:func:`forward_offered`): a
revisit off the path shortens the way to no target of D_E, and the one-step Navigate cannot see
where a turn leads.

Victim Identification never acts against its evidence: TagCandidate is offered when the
candidate's log-likelihood ratio (victim : decoy, from the calibrated sensor model) is at least
3 (high certainty), DismissCandidate when it is below -1, and after three scans of the candidate
either one by the sign of the ratio; what is learned is when to stop scanning and decide
(docs/decisions/evidence-gated-identification.md).

Termination (a subtask whose predicate holds is not offered to its parent):
    Root: mission complete (no reachable frontier, no open victim candidate; semi-autonomously
    after asking the operator and being handed straight back: an operator who finds the map
    wrong drives the robot on) or the robot is out (fell, or stuck
    with no operator). SearchSubscene: no claimed sub-scene (it was explored: goal) and
    no candidate, nothing left to navigate to, or the robot disabled without an operator
    (non-goal, pseudo-reward -10, Table 2 "exit a sub-scene when there are still accessible
    unknown cells"). NavigateToUnvisitedRegions: the sub-scene explored (goal), a candidate in
    range, disabled, or no direction left (non-goal, -10, "exit into standby when there are
    still accessible unvisited regions"). Navigate(D_E) is one local step: it ends after a
    FORWARD/BACKWARD attempt, or when no frontier is left in D_E's cone (or the direction
    stalled: ``TaskConfig.navigate_budget`` primitives without progress), a candidate is in
    range or the robot is disabled; it is offered whenever D_E's cone has a frontier (the
    library's ``available`` predicate), so it can follow itself. Turn(D_E): the robot is on
    D_E's axis. VictimIdentification: no candidate in range, or disabled; TagCandidate /
    DismissCandidate: the evidence no longer supports their action (after it ran, the next
    candidate's evidence decides). HumanControl:
    autonomous mode, or just served; it is offered only when a request could be necessary (the
    robot is disabled, or its map has no reachable frontier left).

The positive exits of Table 2 (+50 sub-scene explored, +10 unvisited regions explored, +100
mission complete) are transition rewards of the task (paid on the transition that observes the
last reachable frontier cell); the negative exits are the pseudo-rewards above.

State abstractions (sizes): Root 196, SearchSubscene 4, NavigateToUnvisitedRegions 81,
Navigate(D_E), Turn(D_E) and Forward(D_E) 193 each, Backward(D_E) 772 (with the cell behind),
VictimIdentification (and its Tag/Dismiss wrappers) 25:
small enough to learn in 500 trials.
:func:`draw_hierarchy` renders the graph with pydot (``scripts/draw_hierarchy.py``).
"""

from __future__ import annotations

import pydot

from maxq.domains.usar.actions import (
    CLAIM_0,
    CLAIM_1,
    DIRECTIONS,
    DISMISS,
    NAV_BACKWARD,
    NAV_FORWARD,
    NAV_TURN_LEFT,
    NAV_TURN_RIGHT,
    N_ACTIONS,
    REQUEST_HUMAN,
    SCAN,
    TAG,
    nav_action,
)
from maxq.domains.usar.features import (
    BLOCKED,
    FREE_NEW,
    HIGH_CERTAINTY_BUCKET,
    NAV_SIZE,
    NTU_SIZE,
    ROOT_SIZE,
    SS_SIZE,
    VI_SCAN_BUCKETS,
    VI_SIZE,
    mission_over,
)
from maxq.domains.usar.task_config import CONTROL_MODES, Rewards
from maxq.hierarchy import Abstraction, Hierarchy, MaxNode

NAV_PRIMITIVE_NAMES = ("RotateLeft", "RotateBack", "RotateRight", "F", "B")
_NAV_HEADING_STRIDE = NAV_SIZE // 4  # nav index = heading in the D_E frame * stride + codes


def off_axis(s, d: int) -> bool:
    """Navigate(d) has a target and the robot is across D_E's axis (facing its LEFT or RIGHT):
    it must turn to move along D_E; on the axis (FRONT or BACK) F or B moves along it."""
    x = s.nav[d]
    return x >= 0 and (x // _NAV_HEADING_STRIDE) % 2 == 1


def heading_in_frame(s, d: int) -> int:
    """The robot's heading in Navigate(d)'s D_E frame (0 FRONT: the first move of the planned
    path, 1 LEFT, 2 BACK, 3 RIGHT); -1 without a target."""
    x = s.nav[d]
    return x // _NAV_HEADING_STRIDE if x >= 0 else -1


_OFF_PATH_OFFERED = (FREE_NEW, BLOCKED)


def forward_offered(s, d: int) -> bool:
    """Navigate(d) may drive FORWARD: along the planned path (facing the D_E frame's FRONT), or
    off it into open floor not visited yet (or into what the map holds as blocked: not bumping
    is the learner's to learn). A revisit off the planned path never shortens the way to any
    target of d (docs/decisions/navigate-subtasks.md). Rubble and ramps off the path are left
    out too: the planner weighs their risk (``climb_cost``; stuck ends an autonomous mission),
    an off-path climb (+5, +2) does not."""
    rel = heading_in_frame(s, d)
    return rel == 0 or (rel > 0 and s.ahead in _OFF_PATH_OFFERED)


def backward_offered(s, d: int) -> bool:
    """Navigate(d) may drive BACKWARD: along the planned path (facing the frame's BACK), or off
    it as :func:`forward_offered` allows."""
    rel = heading_in_frame(s, d)
    return rel == 2 or (rel >= 0 and s.behind[d] in _OFF_PATH_OFFERED)


def _backward_abstraction(d: int) -> Abstraction:
    """B's V table also reads the cell behind the robot (where B drives)."""
    def index(s) -> int:
        x = s.nav[d]
        return (x if x >= 0 else NAV_SIZE) * 4 + s.behind[d]
    return Abstraction.function(index, (NAV_SIZE + 1) * 4, "D_E kind,heading,C_j,behind")


def _nav_abstraction(d: int) -> Abstraction:
    def index(s) -> int:
        x = s.nav[d]
        return x if x >= 0 else NAV_SIZE
    return Abstraction.function(index, NAV_SIZE + 1, "D_E kind,heading,C_j")


def _vi_index(s) -> int:
    return s.vi if s.vi >= 0 else VI_SIZE


def _human_index(s) -> int:
    return int(s.disabled) * 2 + int(s.frontier_cells == 0)


DECIDE_AFTER_SCANS = VI_SCAN_BUCKETS - 1  # scans of a candidate after which either sign decides


def tag_supported(s) -> bool:
    """The evidence supports tagging the candidate: its log-likelihood ratio (victim : decoy)
    is of high certainty (llr >= 3: one high-certainty report, llr 2.75, is what a decoy's
    false alarm also gives), or it has been scanned ``DECIDE_AFTER_SCANS`` times and the ratio
    is positive."""
    if s.vi < 0:
        return False
    bucket, scans = divmod(s.vi, VI_SCAN_BUCKETS)
    return bucket >= HIGH_CERTAINTY_BUCKET or (scans >= DECIDE_AFTER_SCANS
                                               and s.candidate_llr > 0)


def dismiss_supported(s) -> bool:
    """The evidence supports dismissing the candidate (llr < -1, or scanned enough and <= 0)."""
    if s.vi < 0:
        return False
    bucket, scans = divmod(s.vi, VI_SCAN_BUCKETS)
    return bucket <= 1 or (scans >= DECIDE_AFTER_SCANS and s.candidate_llr <= 0)


def _navigate_nodes(d: int) -> list[MaxNode]:
    """Navigate(d) for direction ``d`` with its Turn / Forward / Backward children and their
    primitives."""
    dname = DIRECTIONS[d]
    nodes: list[MaxNode] = []
    nav_abs = _nav_abstraction(d)
    names = {q: f"{p}({dname})" for q, p in enumerate(NAV_PRIMITIVE_NAMES)}
    turn = f"Turn({dname})"
    fwd, back = f"Forward({dname})", f"Backward({dname})"
    nodes.append(MaxNode.composite(
        fwd, children=(names[NAV_FORWARD],), parameter=dname, abstraction=nav_abs,
        terminated=lambda s: True, available=lambda s, d=d: forward_offered(s, d)))
    nodes.append(MaxNode.composite(
        back, children=(names[NAV_BACKWARD],), parameter=dname,
        abstraction=_backward_abstraction(d), terminated=lambda s: True,
        available=lambda s, d=d: backward_offered(s, d)))
    nodes.append(MaxNode.composite(
        f"Navigate({dname})", children=(turn, fwd, back),
        parameter=dname, abstraction=nav_abs,
        terminated=lambda s, d=d: (s.moved or s.nav[d] < 0 or s.candidate is not None
                                   or s.disabled),
        available=lambda s, d=d: s.nav[d] >= 0 and s.candidate is None and not s.disabled))
    nodes.append(MaxNode.composite(
        turn, children=(names[NAV_TURN_LEFT], names[NAV_TURN_RIGHT]), parameter=dname,
        abstraction=nav_abs,
        terminated=lambda s, d=d: (not off_axis(s, d) or s.candidate is not None
                                   or s.disabled),
        available=lambda s, d=d: off_axis(s, d)))
    nodes += [MaxNode.primitive(names[q], action=nav_action(d, q),
                                abstraction=(_backward_abstraction(d)
                                             if q == NAV_BACKWARD else nav_abs))
              for q in (NAV_TURN_LEFT, NAV_TURN_RIGHT, NAV_FORWARD, NAV_BACKWARD)]
    return nodes


def build_hierarchy(control_mode: str = "autonomous") -> Hierarchy:
    """The USAR MAXQ graph for a control mode (``"autonomous"``: Human Control never runs)."""
    if control_mode not in CONTROL_MODES:
        raise ValueError(f"control_mode must be one of {CONTROL_MODES}, got {control_mode!r}")
    auto = control_mode == "autonomous"
    vi_abs = Abstraction.function(_vi_index, VI_SIZE + 1, "evidence,scans")
    root_abs = Abstraction.function(lambda s: s.root, ROOT_SIZE, "claim,disabled,slots")
    ntu_abs = Abstraction.function(lambda s: s.ntu, NTU_SIZE, "cones")
    ss_abs = Abstraction.function(lambda s: s.ss, SS_SIZE, "candidate,disabled")
    human_abs = Abstraction.function(_human_index, 4, "disabled,no_frontier")

    def out(s) -> bool:
        return s.fallen or (s.disabled and auto)

    def nothing_to_navigate(s) -> bool:
        return s.nav[0] < 0 and s.nav[1] < 0 and s.nav[2] < 0 and s.nav[3] < 0

    def claim_pointless(k: int):
        return lambda s: s.claim is not None or s.claim_slots[k] is None or s.disabled

    nodes = [
        MaxNode.composite("ClaimSubscene(0)", children=("Claim(0)",), parameter=0,
                          terminated=claim_pointless(0), abstraction=Abstraction.constant()),
        MaxNode.composite("ClaimSubscene(1)", children=("Claim(1)",), parameter=1,
                          terminated=claim_pointless(1), abstraction=Abstraction.constant()),
        MaxNode.composite(
            "Root", children=("SearchSubscene", "ClaimSubscene(0)", "ClaimSubscene(1)",
                              "HumanControl"),
            terminated=lambda s: mission_over(s, control_mode), abstraction=root_abs),
        MaxNode.composite(
            "SearchSubscene",
            children=("NavigateToUnvisitedRegions", "VictimIdentification", "HumanControl"),
            terminated=lambda s: s.candidate is None and (
                s.claim is None or out(s) or (nothing_to_navigate(s) and not s.disabled)),
            goal=lambda s: s.claim is None, abstraction=ss_abs,
            non_goal_pseudo_reward=Rewards().subscene_left_unexplored),
        MaxNode.composite(
            "NavigateToUnvisitedRegions", children=tuple(f"Navigate({d})" for d in DIRECTIONS),
            terminated=lambda s: (s.claim is None or s.candidate is not None or s.disabled
                                  or nothing_to_navigate(s)),
            goal=lambda s: s.claim is None, abstraction=ntu_abs,
            non_goal_pseudo_reward=Rewards().unvisited_regions_left),
        MaxNode.composite(
            "VictimIdentification", children=("TagCandidate", "Scan", "DismissCandidate"),
            terminated=lambda s: s.candidate is None or s.disabled, abstraction=vi_abs),
        MaxNode.composite(
            "TagCandidate", children=("Tag",), abstraction=vi_abs, available=tag_supported,
            terminated=lambda s: s.candidate is None or s.disabled or not tag_supported(s)),
        MaxNode.composite(
            "DismissCandidate", children=("Dismiss",), abstraction=vi_abs,
            available=dismiss_supported,
            terminated=lambda s: s.candidate is None or s.disabled or not dismiss_supported(s)),
        MaxNode.composite(
            "HumanControl", children=("RequestHuman",),
            terminated=(lambda s: True) if auto else (
                lambda s: s.fallen or (s.served and not s.disabled)
                or (not s.disabled and s.frontier_cells > 0)),
            abstraction=Abstraction.constant()),
        MaxNode.primitive("RequestHuman", action=REQUEST_HUMAN, abstraction=human_abs),
        MaxNode.primitive("Tag", action=TAG, abstraction=vi_abs),
        MaxNode.primitive("Scan", action=SCAN, abstraction=vi_abs),
        MaxNode.primitive("Dismiss", action=DISMISS, abstraction=vi_abs),
        MaxNode.primitive("Claim(0)", action=CLAIM_0, abstraction=root_abs),
        MaxNode.primitive("Claim(1)", action=CLAIM_1, abstraction=root_abs),
    ]
    for d in range(len(DIRECTIONS)):
        nodes += _navigate_nodes(d)
    return Hierarchy(nodes, root="Root", n_actions=N_ACTIONS)


def draw_hierarchy(hierarchy: Hierarchy, path) -> None:
    """Writes the MAXQ graph (Max nodes as triangles, Q nodes as ovals, as in Figure 4) to
    ``path`` (``.png``, ``.svg`` or ``.dot`` by suffix)."""
    g = pydot.Dot("usar_maxq", graph_type="digraph", rankdir="TB")
    for n in hierarchy.nodes:
        label = f"{n.name}\\n|S|={n.abstraction.size}"
        g.add_node(pydot.Node(n.name, label=label,
                              shape="invtriangle" if not n.is_primitive else "box"))
    for n in hierarchy.nodes:
        for c in n.children:
            q = f"Q_{n.name}_{c}"
            g.add_node(pydot.Node(q, label=f"Q({c})", shape="ellipse", fontsize="9"))
            g.add_edge(pydot.Edge(n.name, q))
            g.add_edge(pydot.Edge(q, c))
    suffix = str(path).rsplit(".", 1)[-1]
    if suffix == "dot":
        g.write_raw(str(path))
    elif suffix in ("png", "svg"):
        g.write(str(path), format=suffix)
    else:
        raise ValueError(f"draw_hierarchy: unknown suffix {suffix!r}; expected png, svg or dot")
