"""Ordered exploration policies: epsilon-greedy and Boltzmann, with per-node cooling.

Both are *ordered*: the greedy choice breaks ties by the fixed child order (lowest index), the
ordered GLIE policies under which Dietterich (2000, section 4.5 / Theorem 3) proves MAXQ-Q
converges. The exploration parameter (epsilon or temperature) of each node comes from a
:mod:`maxq.schedules` schedule of that node's cooling count; the learner owns the counts.
"""

from __future__ import annotations

import math

from maxq.random_stream import RandomStream
from maxq.schedules import PerNode, Schedule, as_per_node


def greedy_index(values: list[float]) -> int:
    """Index of the largest value, lowest index on ties (the ordered greedy choice).

    ``max`` keeps the first of equal maxima (it replaces its candidate only on a strictly
    greater value, NaNs included, as a scan with ``>`` does) and ``index`` finds that one."""
    return values.index(max(values))


class EpsilonGreedy:
    """With probability epsilon a uniformly random choice, else the ordered greedy one.

    Args:
        epsilon: a number, schedule, or :class:`~maxq.schedules.PerNode` of epsilon in [0, 1].
    """

    name = "epsilon_greedy"

    def __init__(self, epsilon: "Schedule | PerNode | float"):
        self.schedules = as_per_node(epsilon)

    def select(self, values: list[float], param: float, stream: RandomStream) -> int:
        if param > 0.0 and stream.uniform() < param:
            return stream.integer(len(values))
        return greedy_index(values)


class Boltzmann:
    """Softmax over values / temperature; the greedy choice when the temperature is ~0.

    Args:
        temperature: a number, schedule, or PerNode of temperatures (>= 0), in reward units.
    """

    name = "boltzmann"

    def __init__(self, temperature: "Schedule | PerNode | float"):
        self.schedules = as_per_node(temperature)

    def select(self, values: list[float], param: float, stream: RandomStream) -> int:
        n = len(values)
        if n == 1:
            return 0
        if param < 1e-6:
            return greedy_index(values)
        vmax = max(values)
        weights = [math.exp((v - vmax) / param) for v in values]
        u = stream.uniform() * sum(weights)
        acc = 0.0
        for k in range(n):
            acc += weights[k]
            if u < acc:
                return k
        return n - 1


Exploration = EpsilonGreedy | Boltzmann
