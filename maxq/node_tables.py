"""The per-node tables of a :class:`maxq.maxq_q.MaxqLearner`: allocation, export, import, and
cheap copy-on-write copies.

:class:`NodeTables` is the learner's base class. It holds, per node i of the hierarchy,

* ``_V[i]``: the primitive's expected reward per abstract state (None for composites);
* ``_C[i]`` (outer completion, what parents see) and ``_Ci[i]`` (inner C~, with pseudo-rewards;
  the same list object as ``_C[i]`` for MAXQ-0), ``[abstract state][child]`` (None for
  primitives);
* ``_visits[i]``: when node i's learning rate is a per-visit schedule
  (:func:`maxq.schedules.is_per_visit`), the update count of every entry, shaped like
  ``_V[i]`` or ``_C[i]`` (C~ and C are updated by the same samples and share one count);
  otherwise None;
* ``_count[i]``: the node's cooling count, and the exploration and learning rates cached from
  its schedules (``_eps``, ``_alpha``).

Tables are nested Python lists while learning (fast element access) and numpy arrays outside
(:meth:`NodeTables.tables`); :meth:`NodeTables._update_visits` writes completions with per-visit
rates, and ``_memo`` holds node values at the current state (:meth:`NodeTables._forget_values`). The subclass sets ``hierarchy``, ``variant``, ``_n``,
``_explore_sched`` and ``_rate_sched`` before calling :meth:`NodeTables.reset_tables`.
"""

from __future__ import annotations

import copy

import numpy as np

from maxq.schedules import visit_rate_lookup

_NO_STATE = object()  # the memo's state before any step: no state is this object


class NodeTables:
    """Value, completion and visit-count tables per node (see the module docstring)."""

    # Built once from the hierarchy and never changed: shared by copies.
    _STRUCTURE = frozenset({"hierarchy", "exploration", "learning_rate", "_prim", "_avail", "_act",
                            "_abs", "_term", "_goal", "_npr", "_kids", "_kids_prim", "_single",
                            "_kids_single", "_explore_sched", "_rate_sched", "_varies",
                            "_lookup", "_up", "_eps_greedy", "_mode", "_clock"})
    # The per-node tables, and which of them this learner owns (may write without copying).
    _TABLES = frozenset({"_V", "_C", "_Ci", "_visits", "_own"})
    # Values computed from the tables (rebuilt, never copied).
    _MEMO = frozenset({"_memo", "_memo_s"})

    def __deepcopy__(self, memo):
        """A copy with its own tables and counts that shares the (immutable) compiled hierarchy.
        Fast, because a Drake Context holding a learner is cloned at every update of the system
        that owns it: the per-node tables are shared copy-on-write (:meth:`_own_node` copies a
        node's tables before its first write; afterwards neither the copy nor the original owns
        any), so a copy costs a few list slices and a step copies only the nodes it updates."""
        new = copy.copy(self)
        memo[id(self)] = new
        for key, value in self.__dict__.items():
            if key in self._STRUCTURE or key in self._TABLES or key in self._MEMO:
                continue
            if key in ("_count", "_eps", "_alpha"):  # lists of numbers
                setattr(new, key, value[:])
                continue
            setattr(new, key, copy.deepcopy(value, memo))
        new._V = self._V[:]
        new._C = self._C[:]
        new._Ci = new._C if self._Ci is self._C else self._Ci[:]
        new._visits = self._visits[:]
        new._own = [False] * self._n
        self._own = [False] * self._n
        new._forget_values()
        return new

    def _forget_values(self) -> None:
        """Empties the memo of node values at the current state (``_memo`` node -> evaluate's
        result, valid for the state object ``_memo_s`` while no table below the node changes;
        :meth:`maxq.maxq_q.MaxqLearner.evaluate`). Called whenever tables are replaced."""
        self._memo = {}
        self._memo_s = _NO_STATE

    def _own_node(self, i: int) -> None:
        """Gives this learner its own copy of node i's tables (before writing them)."""
        if self._V[i] is not None:
            self._V[i] = self._V[i][:]
        C = self._C[i]
        if C is not None:
            Ci = self._Ci[i]
            new_C = [row[:] for row in C]
            new_Ci = new_C if Ci is C else [row[:] for row in Ci]
            self._C[i] = new_C
            self._Ci[i] = new_Ci
        n = self._visits[i]
        if n is not None:
            self._visits[i] = [row[:] for row in n] if C is not None else n[:]
        self._own[i] = True

    def reset_tables(self) -> None:
        """Zero every table, visit count and cooling count."""
        nodes = self.hierarchy.nodes
        self._V: list = [None] * self._n
        self._C: list = [None] * self._n
        self._Ci: list = [None] * self._n
        self._visits: list = [None] * self._n
        self._lookup = [visit_rate_lookup(self._rate_sched[i]) for i in range(self._n)]
        for i, n in enumerate(nodes):
            size = n.abstraction.size
            if n.is_primitive:
                self._V[i] = [0.0] * size
                if self._lookup[i] is not None:
                    self._visits[i] = [0] * size
            else:
                k = len(n.children)
                self._C[i] = [[0.0] * k for _ in range(size)]
                self._Ci[i] = ([[0.0] * k for _ in range(size)] if self.variant == "maxq_q"
                               else self._C[i])
                if self._lookup[i] is not None:
                    self._visits[i] = [[0] * k for _ in range(size)]
        self._own = [True] * self._n
        self._count = [0] * self._n
        self._forget_values()
        self._refresh_all()
        self.total_steps = 0
        self.episodes = 0

    def _refresh_all(self) -> None:
        self._eps = [float(self._explore_sched[i](self._count[i])) for i in range(self._n)]
        self._alpha = [float(self._rate_sched[i](self._count[i])) for i in range(self._n)]

    def tables(self) -> dict[str, np.ndarray]:
        """All learned tables as numpy arrays: ``V/<node>`` [size], ``C/<node>`` and (MAXQ-Q)
        ``C_inner/<node>`` [size, n_children], ``visits/<node>`` (nodes with a per-visit
        learning rate; V's or C's shape) and ``cooling_counts`` [n_nodes]."""
        out: dict[str, np.ndarray] = {}
        for i, n in enumerate(self.hierarchy.nodes):
            if n.is_primitive:
                out[f"V/{n.name}"] = np.array(self._V[i], dtype=float)
            else:
                out[f"C/{n.name}"] = np.array(self._C[i], dtype=float)
                if self.variant == "maxq_q":
                    out[f"C_inner/{n.name}"] = np.array(self._Ci[i], dtype=float)
            if self._visits[i] is not None:
                out[f"visits/{n.name}"] = np.array(self._visits[i], dtype=np.int64)
        out["cooling_counts"] = np.array(self._count, dtype=np.int64)
        return out

    def set_tables(self, arrays: dict[str, np.ndarray]) -> None:
        """Load tables from :meth:`tables`'s layout (shapes are checked, names must match)."""
        expected = self.tables()
        missing = sorted(set(expected) - set(arrays))
        extra = sorted(set(arrays) - set(expected))
        if missing or extra:
            raise ValueError(f"set_tables: table names differ from this hierarchy/variant "
                             f"(missing {missing}, unexpected {extra})")
        for key, ref in expected.items():
            if arrays[key].shape != ref.shape:
                raise ValueError(f"set_tables: {key} has shape {arrays[key].shape}, expected {ref.shape}")
        for i, n in enumerate(self.hierarchy.nodes):
            if n.is_primitive:
                self._V[i] = arrays[f"V/{n.name}"].astype(float).tolist()
            else:
                self._C[i] = arrays[f"C/{n.name}"].astype(float).tolist()
                self._Ci[i] = (arrays[f"C_inner/{n.name}"].astype(float).tolist()
                               if self.variant == "maxq_q" else self._C[i])
            if self._visits[i] is not None:
                self._visits[i] = arrays[f"visits/{n.name}"].astype(np.int64).tolist()
        self._own = [True] * self._n
        self._forget_values()
        self._count = [int(c) for c in arrays["cooling_counts"]]
        self._refresh_all()

    def _discounts(self, seq: list, s2) -> list[float]:
        """gamma^N from each state of ``seq`` (most recent first) to ``s2``: N counts the
        primitives in between, or, with a ``clock`` (SMDP discounting), the seconds
        ``clock(s2) - clock(s)``."""
        gamma = self.gamma
        clock = self._clock
        if clock is not None:
            t2 = clock(s2)
            return [gamma ** (t2 - clock(st)) for st in reversed(seq)]
        out = []
        g = gamma
        for _ in seq:
            out.append(g)
            g *= gamma
        return out

    def _span_discount(self, seq: list, s2) -> float:
        """gamma^N from the oldest state of ``seq`` to ``s2`` (N as in :meth:`_discounts`)."""
        if self._clock is None:
            return self.gamma ** len(seq)
        return self.gamma ** (self._clock(s2) - self._clock(seq[0]))

    def _update_visits(self, i: int, c: int, seq: list, s2, t_in: float, t_out: float) -> None:
        """:meth:`maxq.maxq_q.MaxqLearner._update`'s completion updates of node i for its child
        at position c, over the child's visited states ``seq`` (ending in ``s2``), with the
        targets ``t_in`` (C~) and ``t_out`` (C), for a per-visit learning rate: every update of
        entry (x, c) of node i uses the rate of that entry's count of earlier updates (C~ and C
        share one count: they are updated by the same samples)."""
        ab = self._abs[i]
        if self.all_states and self.variant == "maxq_q":
            updates = [(ab(st), g) for st, g in zip(reversed(seq), self._discounts(seq, s2))]
        else:
            updates = [(ab(seq[0]), self._span_discount(seq, s2))]
        lookup = self._lookup[i]
        n_lookup = len(lookup)
        sched = self._rate_sched[i]
        visits = self._visits[i]
        C = self._C[i]
        Ci = self._Ci[i]
        for x, g in updates:
            counts = visits[x]
            n = counts[c]
            counts[c] = n + 1
            alpha = lookup[n] if n < n_lookup else sched(n)
            if Ci is not C:
                r = Ci[x]
                r[c] += alpha * (g * t_in - r[c])
            r = C[x]
            r[c] += alpha * (g * t_out - r[c])
