"""MAXQ-Q and MAXQ-0 learning (Dietterich, JAIR 13, 2000: MAXQ-Q of Table 4, MAXQ-0 of Table 2).

:class:`MaxqLearner` learns, for a :class:`maxq.hierarchy.Hierarchy`:

* ``V[i][x]`` for every primitive node i (x = i's abstract state): the expected one-step reward,
  ``V <- (1 - alpha) V + alpha r``;
* for every composite node i, the completion tables indexed ``[abstract state, child]``:
  C~ (inner, with pseudo-rewards R~_i, used by i's own policy) and C (outer, what i's parents see).
  When child a of i, started in s, ends in s' after visiting the states ``childSeq`` (most recent
  first), and ``a* = argmax_a' [C~(i, s', a') + V(a', s')]`` over the children available in s',
  then for ``N = 1, 2, ...`` along ``childSeq``:

      C~(i, s_N, a) <- (1 - alpha) C~(i, s_N, a) + alpha gamma^N [R~_i(s') + C~(i, s', a*) + V(a*, s')]
      C (i, s_N, a) <- (1 - alpha) C (i, s_N, a) + alpha gamma^N [C(i, s', a*) + V(a*, s')]

  where at a terminal s' of i the bracket is just R~_i(s') (resp. 0). ``V(a*, s')`` of a
  composite child is EvaluateMaxNode: ``C(a*, s', b*) + V(b*, s')`` with b* the inner argmax.

The variant ``"maxq_0"`` is Dietterich's Table 2: one table (C~ = C), no pseudo-rewards, and a
single update at the state where the child was invoked, with gamma^N for its N steps.

Deviations from the thesis's Appendix A.2.2 and why:
* A.2.2 labels both updates ``C_t+1`` and writes ``V_t(a*, s)`` in the first; following Dietterich,
  the first is the inner C~ (with the pseudo-reward) and the second the outer C, and both use
  ``V_t(a*, s')`` at the child's *result* state.
* The episode loop is iterative and follows the execution stack of A.2.1: after each primitive
  step the highest terminated subtask on the stack and everything below it end. A child that
  ends only because an ancestor terminated (it did not reach its own terminal) does not update
  its parent's completion for that child (the sample would not be a completed execution of it).
  The recursive Table 4 never meets this case in its domains (Taxi's subtasks end on their own).
* Truncation (time limits) ends an episode without terminal updates for unfinished subtasks.

Speed: tables are kept as nested Python float lists while learning (a list element read costs
~14 ns, a 2-D ndarray element ~80 ns on this machine) and exported as numpy arrays
(:meth:`tables`). Abstractions given as lookup arrays are bound ``list.__getitem__`` calls.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from maxq.exploration import EpsilonGreedy, Exploration
from maxq.hierarchy import Hierarchy, compile_predicate, self_and_ancestors
from maxq.mdp import MDP, MDPInfo
from maxq.node_tables import NodeTables
from maxq.random_stream import RandomStream
from maxq.schedules import (Constant, PerNode, Schedule, as_per_node, default_learning_rate,
                             is_per_visit)

VARIANTS = ("maxq_q", "maxq_0")


@dataclasses.dataclass(frozen=True)
class EpisodeResult:
    """What one episode did: undiscounted return, primitive steps, and whether it reached an
    absorbing state (False = truncated or hit ``max_steps``)."""

    total_reward: float
    steps: int
    terminated: bool


class HierarchyError(RuntimeError):
    """The hierarchy cannot act: a non-terminated composite node has no available child."""


# How _update writes a node's completions: every state of the child's run (MAXQ-Q), its start
# state only (MAXQ-Q without all-states updating; MAXQ-0, one table), or with per-visit rates.
_ALL_STATES, _START_STATE, _MAXQ_0, _PER_VISIT = range(4)


class MaxqLearner(NodeTables):
    """MAXQ-Q (default) or MAXQ-0 on a task hierarchy.

    Args:
        hierarchy: the MAXQ graph.
        info: the MDP's public description (its gamma is used; actions must match).
        exploration: an :class:`~maxq.exploration.EpsilonGreedy` or ``Boltzmann`` policy whose
            schedules are indexed by each node's cooling count (ends of its invocations).
        learning_rate: alpha: a number, schedule, or :class:`~maxq.schedules.PerNode`
            (primitive nodes cool on each execution, composite nodes on each invocation end;
            a per-visit schedule such as :class:`~maxq.schedules.VisitCount` is indexed by each
            table entry's update count instead). None (default): rate 1 if ``info`` says the
            MDP is deterministic, else the per-visit
            :data:`~maxq.schedules.STOCHASTIC_LEARNING_RATE`.
        variant: ``"maxq_q"`` (Table 4) or ``"maxq_0"`` (Table 2).
        all_states_updating: update C for every state of the child's sequence (default: True
            for MAXQ-Q, False for MAXQ-0 as in Table 2).
        clock: None (default: gamma per primitive step), or ``state -> time`` for SMDP
            discounting (Dietterich 2000: gamma^N with N the child's duration): a child
            that ran from s to s' is discounted by gamma ** (clock(s') - clock(s)), so gamma
            is per unit of that time (the USAR task: per second of the robot's clock).
    """

    def __init__(self, hierarchy: Hierarchy, info: MDPInfo, *, exploration: Exploration,
                 learning_rate: "Schedule | PerNode | float | None" = None, variant: str = "maxq_q",
                 all_states_updating: bool | None = None,
                 clock: Callable[[object], float] | None = None):
        if variant not in VARIANTS:
            raise ValueError(f"MaxqLearner: unknown variant {variant!r}; valid: {list(VARIANTS)}")
        if hierarchy.n_actions != info.n_actions:
            raise ValueError(f"MaxqLearner: hierarchy has {hierarchy.n_actions} actions, the MDP "
                             f"{info.n_actions}")
        self.hierarchy = hierarchy
        self.info = info
        self.variant = variant
        self.all_states = (variant == "maxq_q") if all_states_updating is None else bool(all_states_updating)
        self.gamma = float(info.gamma)
        self._clock = clock
        self.exploration = exploration
        self.learning_rate = as_per_node(default_learning_rate(info.deterministic)
                                         if learning_rate is None else learning_rate)
        names = [n.name for n in hierarchy.nodes]
        self.exploration.schedules.check_names(names, "exploration")
        self.learning_rate.check_names(names, "learning_rate")
        nodes = hierarchy.nodes
        self._n = len(nodes)
        self._prim = [n.is_primitive for n in nodes]
        self._avail = [compile_predicate(n.available, f"node {n.name}.available")
                       if n.available is not None else None for n in nodes]
        self._act = [n.action if n.is_primitive else -1 for n in nodes]
        self._abs: list[Callable] = [n.abstraction.compile() for n in nodes]
        self._term = [compile_predicate(n.terminated, f"node {n.name}.terminated")
                      if not n.is_primitive else (lambda s: True) for n in nodes]
        self._goal = [compile_predicate(n.goal, f"node {n.name}.goal") if n.goal is not None
                      else None for n in nodes]
        pseudo = variant == "maxq_q"
        self._npr = [n.non_goal_pseudo_reward if pseudo else 0.0 for n in nodes]
        self._kids = [hierarchy.children_of(i) for i in range(self._n)]
        self._kids_prim = [all(self._prim[j] for j in self._kids[i]) for i in range(self._n)]
        self._up = self_and_ancestors(self._kids)
        # Size-1 abstractions always give row 0: skip the call (Taxi's moves; ~14 calls a step).
        self._single = [n.abstraction.size == 1 for n in nodes]
        self._kids_single = [self._kids_prim[i] and all(self._single[j] for j in self._kids[i])
                             for i in range(self._n)]
        self._explore_sched = [self.exploration.schedules.for_node(n.name) for n in nodes]
        self._rate_sched = [self.learning_rate.for_node(n.name) for n in nodes]
        # Whether cooling node i changes a rate it reads: its epsilon / temperature (composites
        # only: primitives choose nothing) or its learning rate (unless per-visit, read from
        # the visit counts). A node that varies neither only counts (its cached rates stay).
        self._varies = [not ((self._prim[i] or isinstance(self._explore_sched[i], Constant))
                             and (isinstance(self._rate_sched[i], Constant)
                                  or is_per_visit(self._rate_sched[i])))
                        for i in range(self._n)]
        # Epsilon-greedy draws its uniform before the values are needed: _choose skips them
        # when the draw explores (values are pure reads of the tables).
        self._eps_greedy = type(exploration) is EpsilonGreedy
        self._mode = [_PER_VISIT if is_per_visit(self._rate_sched[i]) else
                      _MAXQ_0 if variant == "maxq_0" else
                      _ALL_STATES if self.all_states else _START_STATE for i in range(self._n)]
        self.reset_tables()

    def _cool(self, i: int) -> None:
        k = self._count[i] + 1
        self._count[i] = k
        if self._varies[i]:
            self._eps[i] = self._explore_sched[i](k)
            self._alpha[i] = self._rate_sched[i](k)

    # ---- values ----------------------------------------------------------------------------
    def _child_value(self, j: int, s) -> float:
        if self._prim[j]:
            return self._V[j][self._abs[j](s)]
        return self.evaluate(j, s)[0]

    def _available(self, i: int, s) -> list[int]:
        """Positions (in i's children) of the children that can be invoked in s."""
        kids = self._kids[i]
        if self._kids_prim[i]:
            return list(range(len(kids)))
        term = self._term
        custom = self._avail
        avail = [c for c, j in enumerate(kids) if self._prim[j] or (
            custom[j](s) if custom[j] is not None else not term[j](s))]
        if not avail:
            raise HierarchyError(f"node {self.hierarchy.nodes[i].name!r} is not terminated in "
                                 f"state {s!r} but none of its children can run there")
        return avail

    def evaluate(self, i: int, s, select: str = "inner") -> tuple[float, int]:
        """EvaluateMaxNode (A.2.3 / Dietterich Table 3): ``(V(i, s), primitive action)``.

        ``select="inner"`` picks each node's child by C~ + V (the node's own policy; its value
        C + V is what parents see); ``"outer"`` picks by C + V (hierarchically greedy, used by
        polling). For MAXQ-0 the two coincide.
        """
        if self._prim[i]:
            return self._V[i][self._abs[i](s)], self._act[i]
        memo = self._memo if s is self._memo_s and select == "inner" else None
        if memo is not None:
            hit = memo.get(i)
            if hit is None:
                hit = memo[i] = self._evaluate(i, s, select)
            return hit
        return self._evaluate(i, s, select)

    def _evaluate(self, i: int, s, select: str) -> tuple[float, int]:
        """:meth:`evaluate` of a composite node, without the memo."""
        x = self._abs[i](s)
        rank = (self._Ci[i] if select == "inner" else self._C[i])[x]
        outer = self._C[i][x]
        kids = self._kids[i]
        best_c = -1
        best_q = -np.inf
        if self._kids_prim[i]:  # fast path: a node of primitives (e.g. Navigate)
            V = self._V
            ab = self._abs
            single = self._kids_single[i]
            best_v = 0.0
            for c, j in enumerate(kids):
                v = V[j][0] if single else V[j][ab[j](s)]
                q = rank[c] + v
                if q > best_q:
                    best_q, best_c, best_v = q, c, v
            return outer[best_c] + best_v, self._act[kids[best_c]]
        best = (0.0, -1)
        for c in self._available(i, s):
            v, a = self.evaluate(kids[c], s, select)
            q = rank[c] + v
            if q > best_q:
                best_q, best_c, best = q, c, (v, a)
        return outer[best_c] + best[0], best[1]

    def q_values(self, i: int, s, inner: bool = True) -> dict[str, float]:
        """Q(i, s, child) = V(child, s) + C(i, s, child) for i's available children, by name."""
        x = self._abs[i](s)
        table = (self._Ci[i] if inner else self._C[i])[x]
        names = self.hierarchy.nodes
        return {names[self._kids[i][c]].name: table[c] + self._child_value(self._kids[i][c], s)
                for c in self._available(i, s)}

    def path_values(self, i: int, s, acc: float, best: dict[int, float]) -> None:
        """For :func:`maxq.execution.flat_q_projection`: best[a] = max over paths from i to a."""
        if self._prim[i]:
            v = acc + self._V[i][self._abs[i](s)]
            a = self._act[i]
            if v > best.get(a, -np.inf):
                best[a] = v
            return
        row = self._C[i][self._abs[i](s)]
        for c in self._available(i, s):
            self.path_values(self._kids[i][c], s, acc + row[c], best)

    def greedy_action(self, s) -> int:
        """The primitive action of a polling (hierarchically greedy) step in s."""
        return self.evaluate(self.hierarchy.root, s, select="outer")[1]

    # ---- learning ------------------------------------------------------------------------
    def _choose(self, i: int, s, explore: bool, stream: RandomStream) -> int:
        """The position (in i's children) of the child composite i invokes in s: by the
        exploration policy if ``explore``, else the ordered greedy choice by C~ + V."""
        kids = self._kids[i]
        if self._kids_prim[i]:
            if explore and self._eps_greedy:
                eps = self._eps[i]
                if eps > 0.0 and stream.uniform() < eps:
                    return stream.integer(len(kids))
                explore = False
            vals = self._memo.get(~i) if s is self._memo_s else None
            if vals is None:
                row = self._Ci[i][self._abs[i](s)]
                V = self._V
                if self._kids_single[i]:
                    vals = [row[c] + V[j][0] for c, j in enumerate(kids)]
                else:
                    ab = self._abs
                    vals = [row[c] + V[j][ab[j](s)] for c, j in enumerate(kids)]
            if explore:
                return self.exploration.select(vals, self._eps[i], stream)
            return vals.index(max(vals))
        avail = self._available(i, s)
        if explore and self._eps_greedy:
            eps = self._eps[i]
            if eps > 0.0 and stream.uniform() < eps:
                return avail[stream.integer(len(avail))]
            explore = False
        row = self._Ci[i][self._abs[i](s)]
        vals = [row[c] + self._child_value(kids[c], s) for c in avail]
        if explore:
            return avail[self.exploration.select(vals, self._eps[i], stream)]
        return avail[vals.index(max(vals))]

    def _update(self, i: int, c: int, seq: list, s2, terminal: bool) -> None:
        """Completion update of node i for its child at position c after it ran through
        ``seq`` (oldest first) and ended in s2."""
        vals = None
        if terminal:
            goal = self._goal[i]
            t_in = 0.0 if (goal is None or goal(s2)) else self._npr[i]
            t_out = 0.0
        else:
            x2 = self._abs[i](s2)
            row_in = self._Ci[i][x2]
            kids = self._kids[i]
            if self._kids_single[i]:
                V = self._V
                vals = [row_in[k] + V[j][0] for k, j in enumerate(kids)]
                b = vals.index(max(vals))
                vb = vals[b] - row_in[b]
            elif self._kids_prim[i]:
                V = self._V
                ab = self._abs
                vals = [row_in[k] + V[j][ab[j](s2)] for k, j in enumerate(kids)]
                b = vals.index(max(vals))
                vb = vals[b] - row_in[b]
            else:
                avail = self._available(i, s2)
                cv = [self._child_value(kids[k], s2) for k in avail]
                q = [row_in[k] + v for k, v in zip(avail, cv)]
                pos = q.index(max(q))
                b = avail[pos]
                vb = cv[pos]
            t_in = row_in[b] + vb
            t_out = self._C[i][x2][b] + vb
        memo = self._memo
        if memo:  # i's values change: so do the memoised values of i and its ancestors
            for a in self._up[i]:
                memo.pop(a, None)
        if not self._own[i]:
            self._own_node(i)
        mode = self._mode[i]
        ab = self._abs[i]
        C = self._C[i]
        if mode == _ALL_STATES:
            alpha = self._alpha[i]
            Ci = self._Ci[i]
            for st, g in zip(reversed(seq), self._discounts(seq, s2)):
                x = ab(st)
                r = Ci[x]
                r[c] += alpha * (g * t_in - r[c])
                r = C[x]
                r[c] += alpha * (g * t_out - r[c])
                if vals is not None and x == x2:
                    vals = None
        elif mode == _PER_VISIT:
            self._update_visits(i, c, seq, s2, t_in, t_out)
            return
        else:
            alpha = self._alpha[i]
            g = self._span_discount(seq, s2)
            x = ab(seq[0])
            if mode == _START_STATE:
                r = self._Ci[i][x]
                r[c] += alpha * (g * t_in - r[c])
            r = C[x]
            r[c] += alpha * (g * t_out - r[c])
            if vals is not None and x == x2:
                vals = None
        if vals is not None and s2 is self._memo_s:
            memo[~i] = vals  # i's greedy values in s2, for its next choice there (_choose)

    def finish_step(self, f_node: list, f_child: list, f_seq: list, s, j: int, r: float, s2,
                    term: bool, learn: bool = True) -> None:
        """The end of one primitive step of the execution stack (A.2.1), with its learning.

        Primitive ``j`` ran in ``s``, earned ``r`` and led to ``s2`` (``term``: the MDP
        terminated). Learns V_j (if ``learn``), then unwinds the stack: from the bottom up, each
        composite whose child finished learns its completion update over that child's visited
        states; every level at or below the highest node that terminated in ``s2`` is popped.
        ``f_node`` / ``f_child`` / ``f_seq`` (node, chosen child index, visited states, one per
        level, root first) are edited in place; :meth:`run_episode` and event-driven executors
        (which advance one step per decision, e.g. a team's robots) share this one code path.
        """
        memo = self._memo  # it holds values at the state before s2: start one for s2
        if memo:
            memo.clear()
        self._memo_s = s2
        if learn:
            x = 0 if self._single[j] else self._abs[j](s)
            if not self._own[j]:
                self._own_node(j)
            Vj = self._V[j]
            if self._lookup[j] is None:
                Vj[x] += self._alpha[j] * (r - Vj[x])
            else:
                counts = self._visits[j]
                n = counts[x]
                counts[x] = n + 1
                lookup = self._lookup[j]
                Vj[x] += (lookup[n] if n < len(lookup) else self._rate_sched[j](n)) * (r - Vj[x])
            if self._varies[j]:
                self._cool(j)
            else:
                self._count[j] += 1
        term_fns = self._term
        depth = len(f_node)
        pop_to = 0 if term else depth  # highest_terminated, inlined
        if not term:
            for pos in range(depth):
                if term_fns[f_node[pos]](s2):
                    pop_to = pos
                    break
        seq = [s]
        completed = True
        lvl = depth - 1
        while lvl >= 0:
            i = f_node[lvl]
            i_term = lvl >= pop_to and (term or lvl == pop_to or term_fns[i](s2))
            if learn and completed:
                self._update(i, f_child[lvl], seq, s2, term or i_term)
            f_seq[lvl].extend(seq)
            if lvl < pop_to:
                break
            completed = i_term
            seq = f_seq[lvl]
            f_node.pop()
            f_child.pop()
            f_seq.pop()
            if learn:
                self._cool(i)
            lvl -= 1

    def descend(self, f_node: list, f_child: list, f_seq: list, s, explore: bool,
                stream: RandomStream | None) -> int:
        """The decision of one primitive step of the execution stack (A.2.1): from the node on
        top, every composite chooses a child (pushed onto ``f_node``/``f_child``/``f_seq``)
        until a primitive is chosen, whose node index is returned. ``stream`` is only read
        when ``explore``."""
        kids = self._kids
        prim = self._prim
        i = f_node[-1]
        while True:
            c = self._choose(i, s, explore, stream)
            f_child[-1] = c
            j = kids[i][c]
            if prim[j]:
                return j
            f_node.append(j)
            f_child.append(-1)
            f_seq.append([])
            i = j

    def run_episode(self, mdp: MDP, stream: RandomStream, *, learn: bool = True,
                    explore: bool | None = None, state=None, max_steps: int | None = None,
                    trace: list | None = None) -> EpisodeResult:
        """One episode through the execution stack (A.2.1), learning unless ``learn=False``.

        Args:
            mdp: the MDP to act in.
            stream: all randomness (exploration, and the MDP's start state and transitions).
            learn: update tables and cooling counts.
            explore: use the exploration policy (default: same as ``learn``); False = greedy
                by each node's inner values (the hierarchical, non-polling greedy policy).
            state: start state (if the MDP supports choosing it).
            max_steps: stop after this many primitive steps (counts as not terminated).
            trace: if a list, one ``(stack node names, action, next state)`` tuple is appended
                per primitive step (the stack as it was when the action ran).
        """
        explore = learn if explore is None else explore
        s = mdp.reset(stream, state)
        root = self.hierarchy.root
        limit = max_steps if max_steps is not None else -1
        f_node = [root]
        f_child = [-1]
        f_seq: list[list] = [[]]
        total = 0.0
        steps = 0
        terminated = False
        while True:
            j = self.descend(f_node, f_child, f_seq, s, explore, stream)
            s2, r, term, trunc = mdp.step(self._act[j])
            total += r
            steps += 1
            if trace is not None:
                names = self.hierarchy.nodes
                trace.append((tuple(names[k].name for k in f_node) + (names[j].name,),
                              self._act[j], s2))
            self.finish_step(f_node, f_child, f_seq, s, j, r, s2, term, learn)
            s = s2
            if not f_node:
                terminated = True
                break
            if trunc or steps == limit:
                break
        if learn:
            self.total_steps += steps
            self.episodes += 1
        return EpisodeResult(total, steps, terminated)
