"""Named configurations of the USAR learner: the thesis's reference and the time-aware ones.

A preset is the transition rewards the learner is trained and evaluated with (a
:class:`~maxq.domains.usar.task_config.Rewards`) and its :class:`LearningSettings`; the task's
rules, the hierarchy and the features are the same in every preset, so a policy of any preset
runs wherever the reference one does.

* ``reference`` (the default): Table 2 / Table 6 rewards, gamma 0.95 per primitive (a 3.2 s
  SCAN is discounted as much as a 2.45 s move). Bit-identical to the code before presets.
* ``smdp``: the reference rewards, discounted per second of the robot's clock (SMDP:
  ``MaxqLearner(clock=robot_clock)``, gamma ** seconds of each primitive's ``Durations``, a
  claim's radio message, the operator's drive). gamma 0.98 per second is about the reference's
  0.95 per primitive of 2.6 s.
* ``time-priced``: ``smdp`` plus a cost of every action by its seconds (``Rewards.per_second``),
  so a move followed by an automatic SCAN costs what its 5.6 s cost, a move past known cells
  its 2.45 s.
* ``time-aware``: ``time-priced`` plus a reward per cell an action makes known in the team map
  (``Rewards.per_new_cell``): the value of a sweep is what it reveals.
* ``time-only``: ``time-aware`` without Table 6's move shaping (+15 / +5 / +1 / -1 per move,
  avoid, climb) and the -1 per action: only seconds, new cells and the task's outcomes
  (collisions, tags, exits, the operator) are paid.

Use: ``preset("time-aware")`` (a :class:`Preset`; ``ValueError`` naming the presets for an
unknown name), ``scripts/train_maxq.py --config time-aware``, ``scripts/evaluate.py`` (reads the
preset a policy file records). What each gave: ``docs/results/usar_time_aware.md``; what was
tried: ``docs/decisions/time-aware-maxq.md``.
"""

from __future__ import annotations

import dataclasses

from maxq.domains.usar.task_config import Rewards, TaskConfig

REFERENCE = "reference"


@dataclasses.dataclass(frozen=True)
class LearningSettings:
    """Learning settings of both learners (epsilon-greedy, constant learning rate).

    Attributes:
        epsilon / epsilon_rate / epsilon_min: epsilon = max(min, epsilon * rate**k), k the
            node's cooling count (MAXQ) or the episode count (flat Q).
        learning_rate: alpha.
        gamma: discount per primitive, or per second with ``smdp``.
        smdp: discount by the seconds of the robot's clock between decisions (MAXQ only:
            :func:`robot_clock`), not by primitives.
    """

    epsilon: float = 0.3
    epsilon_rate: float = 0.999
    epsilon_min: float = 0.05
    flat_epsilon_rate: float = 0.995
    learning_rate: float = 0.3
    gamma: float = 0.95
    smdp: bool = False


def robot_clock(s) -> float:
    """The SMDP clock of a :class:`~maxq.domains.usar.features.RobotState`: the robot's clock
    at that decision (in seconds)."""
    return s.clock_s


@dataclasses.dataclass(frozen=True)
class Preset:
    """A named configuration: ``rewards`` and ``settings`` (see the module docstring)."""

    name: str
    summary: str
    rewards: Rewards = Rewards()
    settings: LearningSettings = LearningSettings()

    def task_config(self, control_mode: str = "autonomous") -> TaskConfig:
        """The task settings of this preset in ``control_mode`` (the reference rules, this
        preset's rewards)."""
        return TaskConfig(control_mode=control_mode, rewards=self.rewards)


_SMDP = LearningSettings(gamma=0.98, smdp=True)
PRESETS = {p.name: p for p in (
    Preset(REFERENCE, "Table 2 / Table 6 rewards, gamma 0.95 per primitive"),
    Preset("smdp", "reference rewards, gamma 0.98 per second (SMDP)", settings=_SMDP),
    Preset("time-priced", "smdp, every action costs 0.5 per second",
           rewards=Rewards(per_second=-0.5), settings=_SMDP),
    Preset("time-aware", "time-priced, +2 per newly known cell",
           rewards=Rewards(per_second=-0.5, per_new_cell=2.0), settings=_SMDP),
    Preset("time-only", "time-aware without Table 6's move shaping and -1 per action",
           rewards=Rewards(per_second=-0.5, per_new_cell=2.0, move_unvisited_desired=0.0,
                           move_unvisited_other=0.0, move_open_desired=0.0, revisit=0.0,
                           avoid_obstacle=0.0, climb=0.0, step=0.0), settings=_SMDP),
)}


def preset(name: str | None) -> Preset:
    """The preset called ``name`` (None: the reference); ValueError naming the valid ones."""
    name = REFERENCE if name is None else name
    if name not in PRESETS:
        raise ValueError(f"unknown configuration {name!r}; expected one of {sorted(PRESETS)}")
    return PRESETS[name]
