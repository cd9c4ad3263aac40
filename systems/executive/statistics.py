"""RunStatistics: what a robot's run did, for the mission's metrics (``metrics.json``'s
``executive`` entry) and the executive's ``summary`` output.

The executive counts into a robot's :class:`~systems.executive.run.RobotRun` (which is a
RunStatistics) as it goes: decisions, primitives told to the task, the return, the simulated
time spent per primitive (and per wait), the actions chosen and the outcomes seen.
"""

from __future__ import annotations

import dataclasses

SUMMARY_FIELDS = ("done", "decisions", "primitives", "return")


@dataclasses.dataclass
class RunStatistics:
    """Counts of one robot's run."""

    decisions: int = 0  # actions chosen
    primitives: int = 0  # primitive outcomes told to the task
    total_reward: float = 0.0  # the return of the task's steps
    # Per primitive name (and "wait", "yield", "standby", "clearance", "hand_over"):
    # [count, simulated seconds].
    time_by_primitive: dict = dataclasses.field(default_factory=dict)
    # Per action name: times chosen.
    actions: dict = dataclasses.field(default_factory=dict)
    # Per "<primitive>:<outcome>": how often.
    outcomes: dict = dataclasses.field(default_factory=dict)

    def count_outcome(self, primitive_name: str, outcome: str) -> None:
        """Counts ``outcomes["<primitive_name>:<outcome>"]``."""
        key = f"{primitive_name}:{outcome}"
        self.outcomes[key] = self.outcomes.get(key, 0) + 1

    def spent(self, what: str, seconds: float) -> None:
        """Books ``seconds`` (simulated) of ``what`` (a primitive name or a wait's name)."""
        entry = self.time_by_primitive.setdefault(what, [0, 0.0])
        entry[0] += 1
        entry[1] += float(seconds)

    def count_action(self, name: str) -> None:
        """One more decision, for the action ``name``."""
        self.decisions += 1
        self.actions[name] = self.actions.get(name, 0) + 1


def summary_row(run, done: bool) -> list[float]:
    """The ``summary`` output's entries of one robot (:data:`SUMMARY_FIELDS`)."""
    return [float(done), float(run.decisions), float(run.primitives), run.total_reward]


__all__ = ["RunStatistics", "SUMMARY_FIELDS", "summary_row"]
