"""Step-by-step execution (and learning) of a USAR hierarchy for one robot of a team.

:meth:`maxq.maxq_q.MaxqLearner.run_episode` owns a whole episode; a team needs each robot's
execution stack (thesis A.2.1) advanced one primitive at a time, in clock order.
:class:`StackExecutor` does exactly that with the learner's tables and the library's
:func:`maxq.execution.highest_terminated` rule.

With ``learn=True`` the executor is MAXQ-Q for that robot, step by step, into the learner's
(shared) tables: after each primitive, the primitive's V update, then the completion updates
of every composite on the stack whose child ended, popping terminated subtasks, exactly as
``run_episode`` does (same ``_update``, same cooling). So every team member learns from its
own experience into the one set of tables (the thesis: robots learn from other members'
experience). The state a robot's step ends in is the state it next decides in (teammates may
have changed the shared map meanwhile; that is part of the environment, as it is for robot 0
in :class:`~maxq.domains.usar.robot_mdp.UsarRobotMDP`). With ``explore=True`` children are chosen
by the learner's exploration policy from the executor's own seeded stream; otherwise greedily
by the inner values (as ``run_episode(explore=False)``).

Protocol (what :class:`~maxq.domains.usar.robot_mdp.UsarRobotMDP` calls): ``act(team, robot)`` ->
action; after the team ran it, ``observe(team, robot, reward, terminated, truncated)``; when the
robot's mission ends without another decision, ``end(team, robot)``.
"""

from __future__ import annotations

import copy

from maxq.execution import highest_terminated
from maxq.random_stream import RandomStream


class StackExecutor:
    """The hierarchical policy of ``learner`` for one robot, as ``act(team, robot)``.

    Args:
        learner: a :class:`maxq.maxq_q.MaxqLearner` (its tables are read and, with ``learn``,
            updated in place).
        seed: seeds the exploration stream.
        stream: an existing stream to draw exploration from instead (``seed`` is then unused).
        learn: update the learner's tables with this robot's transitions.
        explore: choose children by the exploration policy (default: same as ``learn``).
    """

    def __init__(self, learner, *, seed: int = 0, learn: bool = False,
                 explore: bool | None = None, stream: RandomStream | None = None):
        self.learner = learner
        self.learn = bool(learn)
        self.explore = self.learn if explore is None else bool(explore)
        self._stream = stream if stream is not None else RandomStream(seed)
        self._node: list[int] = []   # the stack, root first
        self._child: list[int] = []  # per level, the position of the running child
        self._seq: list[list] = []   # per level, the states its running child visited
        self._pending = None  # (state before, primitive node, reward, absorbing) of the last step
        self.steps = 0
        h = learner.hierarchy
        self._term = [(lambda s: True) if n.is_primitive else learner._term[i]
                      for i, n in enumerate(h.nodes)]

    def __deepcopy__(self, memo):
        """A copy with its own stack, stream and (through ``memo``) learner. The states on the
        stack are shared: a state (a :class:`~maxq.domains.usar.features.RobotState`) is made fresh
        after every step and never changed, and the level lists holding them are copied. (A
        Drake Context holding the executor is cloned whenever the executive's decisions change,
        and the root level's list grows with every step of the mission.)"""
        new = copy.copy(self)
        memo[id(self)] = new
        for key, value in self.__dict__.items():
            if key == "_seq":
                new._seq = [seq[:] for seq in value]
            elif key not in self._SHARED:
                setattr(new, key, copy.deepcopy(value, memo))
        return new

    # Shared by copies: the compiled termination predicates (never changed) and the pending
    # step (a tuple of a state and numbers).
    _SHARED = frozenset({"_term", "_pending"})

    # ---- protocol ---------------------------------------------------------------------------
    def __call__(self, team, robot: int) -> int:
        return self.act(team, robot)

    def act(self, team, robot: int) -> int:
        """The next primitive action of ``robot`` in ``team.states[robot]``."""
        s = team.states[robot]
        L = self.learner
        if self._pending is not None:
            self._settle(s, absorbing=False)
        elif self._node:  # greedy replay without a pending step: pop what ended meanwhile
            hi = highest_terminated(self._node, self._term, s, False)
            if hi is not None:
                del self._node[hi:], self._child[hi:], self._seq[hi:]
        if not self._node:
            self._push(L.hierarchy.root)
        i = self._node[-1]
        while True:
            c = L._choose(i, s, self.explore, self._stream)
            self._child[-1] = c
            j = L._kids[i][c]
            if L._prim[j]:
                self._pending = (s, j, 0.0, False)
                return L._act[j]
            self._push(j)
            i = j

    def observe(self, team, robot: int, reward: float, terminated: bool,
                truncated: bool) -> None:
        """The reward of the last action; a final step is learned from at once."""
        if self._pending is None:
            return
        s, j, _, _ = self._pending
        self._pending = (s, j, float(reward), bool(terminated))
        self.steps += 1
        if terminated or truncated:
            self._settle(team.states[robot], absorbing=terminated)

    def end(self, team, robot: int) -> None:
        """The robot's mission ended without another decision (e.g. the map it shares was
        finished by teammates): its last step ends in the absorbing state."""
        if self._pending is not None:
            self._settle(team.states[robot], absorbing=True)

    # ---- internals --------------------------------------------------------------------------
    def _push(self, node: int) -> None:
        self._node.append(node)
        self._child.append(-1)
        self._seq.append([])

    def _settle(self, s2, *, absorbing: bool) -> None:
        """The learning and popping of ``run_episode`` for the pending step ending in s2."""
        s, j, r, term = self._pending
        term = term or absorbing
        self._pending = None
        if self.learn:
            self.learner.total_steps += 1
        self.learner.finish_step(self._node, self._child, self._seq, s, j, r, s2, term,
                                 self.learn)
