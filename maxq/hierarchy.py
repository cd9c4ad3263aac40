"""MAXQ task hierarchies as data: Max nodes, their children, termination, pseudo-rewards, and a
state abstraction per node (Dietterich 2000, sections 3 and 5).

A domain declares its hierarchy in one readable place as a list of :class:`MaxNode`::

    MaxNode.primitive("north", action=1, abstraction=Abstraction.constant())
    MaxNode.composite("Navigate(R)", children=("north", "south", "east", "west"),
                      terminated=taxi_at_R, abstraction=Abstraction.lookup(taxi_cell, 25, "taxi"))

Parameterised subtasks such as Navigate(t) are *grounded*: one node per binding of t, built
with a loop (:func:`ground`). This is equivalent to Dietterich's parameterised node whose
abstract state includes t, and keeps every table a plain 2-D array.

Each composite node i stores two completion tables indexed ``[abstract_state, child]``:
C~ (``C_inner``, learned with pseudo-rewards, used by i's own policy) and C (``C_outer``, the
value reported to i's parents); each primitive node stores ``V[abstract_state]``.

Abstractions and predicates come in two forms:
* finite domains give arrays over every state index (``Abstraction.lookup``, a boolean array for
  ``terminated``); the learner turns them into bound ``list.__getitem__`` calls (~25 ns);
* domains too large to enumerate give Python callables ``state -> int`` / ``state -> bool``
  (``Abstraction.function``), where a state may be any hashable object.

A subtask whose termination predicate already holds is not available to its parent (Dietterich's
convention); every node terminates when the MDP reaches an absorbing state.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Callable, Iterable, Sequence

import numpy as np

Predicate = Callable[[object], bool] | np.ndarray


@dataclasses.dataclass(frozen=True, eq=False)
class Abstraction:
    """Maps a full state to an abstract-state index in ``[0, size)``.

    Build with :meth:`identity`, :meth:`constant`, :meth:`lookup` or :meth:`function`.

    Attributes:
        size: number of abstract states (rows of the node's tables).
        name: a short description, part of the hierarchy signature (e.g. ``"taxi,passenger"``).
        table: int array over all full states (finite domains), or None.
        fn: callable ``state -> int`` (general path), or None.
    """

    size: int
    name: str
    table: np.ndarray | None = None
    fn: Callable[[object], int] | None = None

    def __post_init__(self):
        if not isinstance(self.size, (int, np.integer)) or self.size <= 0:
            raise ValueError(f"Abstraction {self.name!r}: size must be a positive int, got {self.size!r}")
        if (self.table is None) == (self.fn is None):
            raise ValueError(f"Abstraction {self.name!r}: give exactly one of table or fn")
        if self.table is not None:
            t = self.table
            if t.ndim != 1 or not np.issubdtype(t.dtype, np.integer):
                raise ValueError(f"Abstraction {self.name!r}: table must be a 1-D int array")
            if t.size and (t.min() < 0 or t.max() >= self.size):
                raise ValueError(f"Abstraction {self.name!r}: table values must be in [0, {self.size}),"
                                 f" got [{t.min()}, {t.max()}]")

    @staticmethod
    def identity(n_states: int) -> "Abstraction":
        """No abstraction: the full state index."""
        return Abstraction(int(n_states), "identity", table=np.arange(n_states, dtype=np.int64))

    @staticmethod
    def constant() -> "Abstraction":
        """Every state maps to index 0 (e.g. a move whose reward never depends on the state)."""
        return Abstraction(1, "constant", fn=_zero)

    @staticmethod
    def lookup(table: np.ndarray, size: int | None = None, name: str = "lookup") -> "Abstraction":
        """A precomputed array ``table[state] -> abstract index`` (finite domains)."""
        table = np.asarray(table, dtype=np.int64)
        return Abstraction(int(size if size is not None else table.max() + 1), name, table=table)

    @staticmethod
    def function(fn: Callable[[object], int], size: int, name: str) -> "Abstraction":
        """A callable ``state -> abstract index in [0, size)`` (large or object-valued states)."""
        return Abstraction(int(size), name, fn=fn)

    def compile(self) -> Callable[[object], int]:
        """The fastest callable form: a bound ``list.__getitem__`` for tables."""
        if self.table is not None:
            return self.table.tolist().__getitem__
        return self.fn

    def describe(self) -> dict:
        d = {"size": int(self.size), "name": self.name}
        if self.table is not None:
            d["table_sha1"] = hashlib.sha1(np.ascontiguousarray(self.table).tobytes()).hexdigest()
        return d


def _zero(_state) -> int:
    return 0


def _never(_state) -> bool:
    return False


def compile_predicate(pred: Predicate | None, what: str) -> Callable[[object], bool]:
    """A callable form of a predicate given as a callable, a bool array over states, or None."""
    if pred is None:
        return _never
    if isinstance(pred, np.ndarray):
        if pred.ndim != 1 or pred.dtype != bool:
            raise ValueError(f"{what}: a predicate array must be a 1-D bool array, got "
                             f"{pred.dtype} of shape {pred.shape}")
        return pred.tolist().__getitem__
    if callable(pred):
        return pred
    raise ValueError(f"{what}: expected a callable, a bool array or None, got {type(pred).__name__}")


@dataclasses.dataclass(frozen=True, eq=False)
class MaxNode:
    """One Max node of a MAXQ graph. Build with :meth:`primitive` or :meth:`composite`.

    Attributes:
        name: unique name (grounded parameterised nodes read like ``"Navigate(R)"``).
        abstraction: the node's state abstraction (rows of its tables).
        action: the MDP action id of a primitive node, None for composites.
        children: child node names of a composite node, in the fixed order used to break ties
            (the "ordered" in ordered GLIE); empty for primitives.
        terminated: T_i, a composite node's termination predicate (callable or bool array).
        goal: which terminal states are goal terminals (None = all of them); the MDP's
            absorbing states count as terminal for every node, and as goal only if ``goal``
            says so (or ``goal`` is None).
        non_goal_pseudo_reward: R~_i at non-goal terminal states (0 at goal terminals).
        parameter: the binding of a grounded parameterised node (display and signature only).
        available: optional predicate deciding when the parent may invoke the subtask, instead
            of Dietterich's convention ``not terminated`` (the default, None). For subtasks that
            end on an event of the last transition ("moved one cell"): their termination
            predicate holds right after they end, yet they may be invoked again there; the
            termination predicate is then first checked after their first primitive.
    """

    name: str
    abstraction: Abstraction
    action: int | None = None
    children: tuple[str, ...] = ()
    terminated: Predicate | None = None
    goal: Predicate | None = None
    non_goal_pseudo_reward: float = 0.0
    parameter: object = None
    available: Predicate | None = None

    @property
    def is_primitive(self) -> bool:
        return self.action is not None

    @staticmethod
    def primitive(name: str, *, action: int, abstraction: Abstraction) -> "MaxNode":
        """A primitive action node with its V-table abstraction."""
        return MaxNode(name=name, abstraction=abstraction, action=int(action))

    @staticmethod
    def composite(name: str, *, children: Sequence[str], terminated: Predicate,
                  abstraction: Abstraction, goal: Predicate | None = None,
                  non_goal_pseudo_reward: float = 0.0, parameter: object = None,
                  available: Predicate | None = None) -> "MaxNode":
        """A subtask node with its children, termination predicate and abstraction."""
        return MaxNode(name=name, abstraction=abstraction, children=tuple(children),
                       terminated=terminated, goal=goal,
                       non_goal_pseudo_reward=float(non_goal_pseudo_reward), parameter=parameter,
                       available=available)


def ground(template: str, bindings: Iterable, make: Callable[[str, object], MaxNode]) -> list[MaxNode]:
    """Ground a parameterised subtask: ``make(f"{template}({b})", b)`` for every binding b."""
    return [make(f"{template}({b})", b) for b in bindings]


def self_and_ancestors(kids: Sequence[Sequence[int]]) -> list[tuple[int, ...]]:
    """Per node i, i and every node above it (from ``kids[i]``, the children's indices): the
    nodes whose values depend on i's tables (the learner's value memo drops them when i's
    tables change)."""
    parents: list[list[int]] = [[] for _ in kids]
    for i, children in enumerate(kids):
        for j in children:
            parents[j].append(i)
    out = []
    for i in range(len(kids)):
        seen = {i}
        todo = [i]
        while todo:
            for p in parents[todo.pop()]:
                if p not in seen:
                    seen.add(p)
                    todo.append(p)
        out.append(tuple(sorted(seen)))
    return out


class Hierarchy:
    """A validated MAXQ graph: nodes indexed ``0..n-1``, root first.

    Args:
        nodes: all Max nodes (primitive and composite), any order.
        root: the root node's name.
        n_actions: the MDP's number of actions (primitive action ids must be in range).

    Raises:
        ValueError: on duplicate names, unknown children (listing valid names), cycles,
            primitives with children, composites without children, or bad action ids.
    """

    def __init__(self, nodes: Sequence[MaxNode], *, root: str, n_actions: int):
        by_name: dict[str, MaxNode] = {}
        for node in nodes:
            if not isinstance(node, MaxNode):
                raise ValueError(f"Hierarchy: expected MaxNode, got {type(node).__name__}")
            if node.name in by_name:
                raise ValueError(f"Hierarchy: duplicate node name {node.name!r}")
            by_name[node.name] = node
        if root not in by_name:
            raise ValueError(f"Hierarchy: root {root!r} is not a node; valid: {sorted(by_name)}")
        for node in nodes:
            if node.is_primitive:
                if node.children:
                    raise ValueError(f"Hierarchy: primitive {node.name!r} cannot have children")
                if not 0 <= node.action < n_actions:
                    raise ValueError(f"Hierarchy: primitive {node.name!r} has action {node.action},"
                                     f" expected 0..{n_actions - 1}")
            else:
                if not node.children:
                    raise ValueError(f"Hierarchy: composite {node.name!r} has no children")
                if len(set(node.children)) != len(node.children):
                    raise ValueError(f"Hierarchy: {node.name!r} lists a child twice")
                for child in node.children:
                    if child not in by_name:
                        raise ValueError(f"Hierarchy: {node.name!r} has unknown child {child!r};"
                                         f" valid: {sorted(by_name)}")
        # Order: root first, then breadth-first from the root; unreachable nodes are an error.
        order = [root]
        seen = {root}
        for name in order:
            for child in by_name[name].children:
                if child not in seen:
                    seen.add(child)
                    order.append(child)
        unreachable = sorted(set(by_name) - seen)
        if unreachable:
            raise ValueError(f"Hierarchy: nodes not reachable from {root!r}: {unreachable}")
        self._check_acyclic(by_name, root)
        if by_name[root].is_primitive:
            raise ValueError(f"Hierarchy: root {root!r} must be a composite node")
        self.nodes: tuple[MaxNode, ...] = tuple(by_name[n] for n in order)
        self.index: dict[str, int] = {n.name: i for i, n in enumerate(self.nodes)}
        self.n_actions = int(n_actions)
        self.root = 0

    @staticmethod
    def _check_acyclic(by_name: dict[str, MaxNode], root: str) -> None:
        state: dict[str, int] = {}

        def visit(name: str, path: list[str]) -> None:
            mark = state.get(name, 0)
            if mark == 1:
                raise ValueError(f"Hierarchy: cycle {' -> '.join(path + [name])}")
            if mark == 2:
                return
            state[name] = 1
            for child in by_name[name].children:
                visit(child, path + [name])
            state[name] = 2

        visit(root, [])

    def node(self, name: str) -> MaxNode:
        """The node called ``name`` (ValueError listing valid names otherwise)."""
        try:
            return self.nodes[self.index[name]]
        except KeyError:
            raise ValueError(f"unknown node {name!r}; valid: {list(self.index)}") from None

    def children_of(self, i: int) -> tuple[int, ...]:
        return tuple(self.index[c] for c in self.nodes[i].children)

    def signature(self) -> str:
        """A stable digest of the graph: names, children, actions, abstractions (with table
        contents), pseudo-rewards. Saved tables carry it, so loading them into a different
        hierarchy is an error instead of a silently wrong policy."""
        desc = [{"name": n.name, "action": n.action, "children": list(n.children),
                 "abstraction": n.abstraction.describe(),
                 "non_goal_pseudo_reward": n.non_goal_pseudo_reward,
                 **({"custom_availability": True} if n.available is not None else {})}
                for n in self.nodes]
        blob = json.dumps({"n_actions": self.n_actions, "nodes": desc}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()

    def describe(self) -> str:
        """A readable outline of the graph (one line per node, children indented)."""
        lines: list[str] = []

        def walk(i: int, depth: int, seen: set[int]) -> None:
            n = self.nodes[i]
            kind = f"action {n.action}" if n.is_primitive else f"{len(n.children)} children"
            lines.append(f"{'  ' * depth}{n.name}  [{kind}; abstraction {n.abstraction.name} "
                         f"({n.abstraction.size})]")
            if i in seen:
                return
            for c in self.children_of(i):
                walk(c, depth + 1, seen | {i})

        walk(self.root, 0, set())
        return "\n".join(lines)
