"""Per-node schedules for learning rates, exploration rates and temperatures.

A schedule maps a node's cooling count k (how many times that node's invocations have ended;
for flat Q, episodes) to a value. The learner caches the value per node and refreshes it when
the node cools, so the hot loop reads one float. Schedules are separate objects from the
exploration policy that uses them (mushroom-rl's ``Parameter`` habit).

GLIE (greedy in the limit with infinite exploration, Singh et al. 2000) needs the exploration
rate to go to 0 while its sum diverges: :class:`InverseDecay` has that property,
:class:`ExponentialDecay` (Dietterich's temperature cooling) only reaches 0 geometrically.

Visit-count learning rates (:class:`VisitCount`, :class:`PolynomialVisitDecay`) are indexed
not by the node's cooling count but by n(s, a), how many earlier updates the table entry being
updated has had (the learner keeps one count per entry: per (abstract state, child) of each
composite node's C~ and C, which share their samples, per abstract state of each primitive's
V, per (state, action) of flat Q). They satisfy the Robbins-Monro conditions for every entry,
sum_n alpha_n = inf and sum_n alpha_n^2 < inf, which is what Q-learning's convergence
(Watkins & Dayan 1992; Jaakkola, Jordan & Singh 1994) and MAXQ-Q's (Dietterich 2000,
section 4.5, Theorem 3: with also an ordered GLIE exploration policy, bounded rewards and
proper policies) ask of the learning rate of each entry on a stochastic domain. A constant
rate fails the second condition: on stochastic Taxi the learned values keep following the last
samples. On a deterministic domain every sample is exact and rate 1 is both correct and fastest,
so :func:`default_learning_rate` picks rate 1 there and a visit-count schedule otherwise.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np


@dataclasses.dataclass(frozen=True)
class Constant:
    """The same value at every count."""

    value: float

    def __call__(self, k: int) -> float:
        return self.value


@dataclasses.dataclass(frozen=True)
class ExponentialDecay:
    """``max(minimum, initial * rate**k)``; ``rate`` in (0, 1]."""

    initial: float
    rate: float
    minimum: float = 0.0

    def __post_init__(self):
        if not 0.0 < self.rate <= 1.0:
            raise ValueError(f"ExponentialDecay.rate must be in (0, 1], got {self.rate}")

    def __call__(self, k: int) -> float:
        return max(self.minimum, self.initial * self.rate ** k)


@dataclasses.dataclass(frozen=True)
class InverseDecay:
    """``max(minimum, initial / (1 + k / half_life))``: halves after ``half_life`` counts."""

    initial: float
    half_life: float
    minimum: float = 0.0

    def __post_init__(self):
        if self.half_life <= 0:
            raise ValueError(f"InverseDecay.half_life must be positive, got {self.half_life}")

    def __call__(self, k: int) -> float:
        return max(self.minimum, self.initial / (1.0 + k / self.half_life))


@dataclasses.dataclass(frozen=True)
class VisitCount:
    """``scale / (scale + n)`` of an entry's earlier updates n: 1 at the first update, the
    running mean of the samples for ``scale = 1``; a larger scale forgets the early
    (bootstrapped, still wrong) targets faster. Robbins-Monro for every scale > 0."""

    scale: float = 1.0
    per_visit = True  # indexed by the entry's update count, not the node's cooling count

    def __post_init__(self):
        if self.scale <= 0:
            raise ValueError(f"VisitCount.scale must be positive, got {self.scale}")

    def __call__(self, n: int) -> float:
        return self.scale / (self.scale + n)

    def rates(self, counts: np.ndarray) -> np.ndarray:
        """The rate of every count in ``counts`` (vectorised)."""
        return self.scale / (self.scale + np.asarray(counts, dtype=float))


@dataclasses.dataclass(frozen=True)
class PolynomialVisitDecay:
    """``1 / (1 + n)**omega`` of an entry's earlier updates n, ``omega`` in (0.5, 1]: the
    Robbins-Monro range (sum diverges for omega <= 1, sum of squares converges for
    omega > 0.5); Even-Dar & Mansour (2003) find omega near 0.8 converges faster than 1/n."""

    omega: float
    per_visit = True

    def __post_init__(self):
        if not 0.5 < self.omega <= 1.0:
            raise ValueError(f"PolynomialVisitDecay.omega must be in (0.5, 1], got {self.omega}")

    def __call__(self, n: int) -> float:
        return 1.0 / (1.0 + n) ** self.omega

    def rates(self, counts: np.ndarray) -> np.ndarray:
        """The rate of every count in ``counts`` (vectorised)."""
        return 1.0 / (1.0 + np.asarray(counts, dtype=float)) ** self.omega


Schedule = Constant | ExponentialDecay | InverseDecay | VisitCount | PolynomialVisitDecay
VISIT_LOOKUP = 4096  # learners read the first rates of a per-visit schedule from a list


def is_per_visit(schedule) -> bool:
    """True for schedules indexed by an entry's update count (VisitCount-style)."""
    return bool(getattr(schedule, "per_visit", False))


def visit_rate_lookup(schedule) -> list[float] | None:
    """The first :data:`VISIT_LOOKUP` rates of a per-visit schedule as a list (None for the
    others), so a learner's hot loop reads ``lookup[n]`` and calls the schedule only past it."""
    if not is_per_visit(schedule):
        return None
    return schedule.rates(np.arange(VISIT_LOOKUP)).tolist()


# The default per-visit rate on stochastic domains: measured on stochastic Taxi with
# scripts/taxi_benchmark.py --stochastic (maxq/README.md).
STOCHASTIC_LEARNING_RATE = VisitCount(10.0)


def default_learning_rate(deterministic: bool | None) -> "Schedule":
    """Rate 1 on a deterministic domain (the last sample is exact), else the per-visit
    :data:`STOCHASTIC_LEARNING_RATE`. ``None`` (the MDP does not say) counts as stochastic."""
    return Constant(1.0) if deterministic else STOCHASTIC_LEARNING_RATE


@dataclasses.dataclass(frozen=True)
class PerNode:
    """A default schedule with per-node overrides (by node name), for per-node cooling.

    Args:
        default: the schedule of nodes not listed.
        overrides: node name -> schedule.
    """

    default: Schedule
    overrides: Mapping[str, Schedule] = dataclasses.field(default_factory=dict)

    def for_node(self, name: str) -> Schedule:
        return self.overrides.get(name, self.default)

    def check_names(self, valid: list[str], what: str) -> None:
        unknown = sorted(set(self.overrides) - set(valid))
        if unknown:
            raise ValueError(f"{what}: per-node schedule for unknown node(s) {unknown}; "
                             f"valid: {valid}")


def as_per_node(schedule: "Schedule | PerNode | float") -> PerNode:
    """Accept a bare number, a schedule, or a :class:`PerNode`."""
    if isinstance(schedule, PerNode):
        return schedule
    if isinstance(schedule, (int, float)):
        return PerNode(Constant(float(schedule)))
    if callable(schedule):
        return PerNode(schedule)
    raise ValueError(f"expected a number, a schedule or PerNode, got {type(schedule).__name__}")
