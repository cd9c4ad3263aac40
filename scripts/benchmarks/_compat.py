"""The few project calls the benchmark sections make whose spelling changed since the code of
issue 22's start (f5d0d36), so that one section's measuring code runs against either tree.

``scripts/benchmark.py --baseline DIR`` runs this tree's sections with ``DIR``'s packages on the
path (:mod:`benchmarks._child`): the same measurement of two versions of the code. Each helper
tries the current spelling first. Reads and writes nothing.
"""

from __future__ import annotations

from pydrake.common.yaml import yaml_load_typed

from diagrams.mission_runner import DEFAULT_POLICY, MissionOptions

if "scenario" in MissionOptions.__dataclass_fields__:
    from diagrams.mission_runner import mission_scenario
else:  # the code of f5d0d36: MissionOptions held the world and the team
    mission_scenario = None
from diagrams.scenario import load_scenario

try:
    from diagrams.typed_yaml import load_typed
except ImportError:
    load_typed = None
try:
    from systems.kinematic_scan import KinematicScanRig
except ImportError:
    from systems.scan_assembler import KinematicScanRig


def mission_options(*, world: str, robots: int, seed: int, max_sim_time: float) -> MissionOptions:
    """The options of a mission of the shipped MAXQ policy, learning online, writing nothing."""
    if mission_scenario is None:
        return MissionOptions(world=world, robots=robots, policy=DEFAULT_POLICY, seed=seed,
                              max_sim_time=max_sim_time, out=None, progress=False)
    scenario = mission_scenario(world=world, robots=robots, seed=seed, max_sim_time=max_sim_time)
    return MissionOptions(scenario=scenario, policy=DEFAULT_POLICY, out=None, progress=False)


def scenario_of(base_text: str, override_text: str = "{}"):
    """The named-scenario defaults with ``base_text`` and then ``override_text`` (YAML) on top."""
    scenario = load_scenario(scenario_text=base_text)
    if load_typed is None:
        return yaml_load_typed(data=override_text, defaults=scenario)
    return load_typed(scenario, data=override_text)


__all__ = ["KinematicScanRig", "mission_options", "scenario_of"]
