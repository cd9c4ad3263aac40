"""The executive: a team policy driving the 3D robots through the cell-level USAR task.

Modules: :mod:`~systems.executive.system` (the LeafSystem :class:`MaxqExecutive`),
:mod:`~systems.executive.config` (:class:`MaxqExecutiveConfig`),
:mod:`~systems.executive.policy` (the policy interface and its MAXQ, frontier and flat-Q
adapters), :mod:`~systems.executive.phases` (the per-robot phase machine),
:mod:`~systems.executive.commands` (commanding and polling primitives),
:mod:`~systems.executive.traffic`, :mod:`~systems.executive.recovery`,
:mod:`~systems.executive.outcomes`, :mod:`~systems.executive.votes`,
:mod:`~systems.executive.statistics`, :mod:`~systems.executive.run` (a robot's record and
phases) and :mod:`~systems.executive.state` (the abstract state).
"""

from systems.executive.config import MaxqExecutiveConfig
from systems.executive.policy import (
    FlatQPolicy,
    FrontierPolicy,
    MaxqPolicy,
    TeamPolicy,
    as_team_policy,
)
from systems.executive.run import Detour, Lead, Phase, RobotRun
from systems.executive.state import Decision, ExecutiveState
from systems.executive.statistics import SUMMARY_FIELDS
from systems.executive.system import MaxqExecutive

__all__ = ["Decision", "Detour", "ExecutiveState", "FlatQPolicy", "FrontierPolicy", "Lead",
           "MaxqExecutive", "MaxqExecutiveConfig", "MaxqPolicy", "Phase", "RobotRun",
           "SUMMARY_FIELDS", "TeamPolicy", "as_team_policy"]
