"""Every mission setting in the Scenario: the named scenarios of diagrams/scenarios.yaml run as
missions, the typed loader, the builders leave the caller's scenario alone, and
``run_mission.py --scenario FILE --name NAME`` with its shorthand flags."""

import copy
import dataclasses
import importlib.util
import sys
from pathlib import Path

import pytest

from diagrams.mission import MakeMissionDiagram
from diagrams.mission_runner import (MissionOptions, load_mission_learner, mission_scenario,
                                     run_mission)
from diagrams.scenario import (SCENARIOS_FILE, Scenario, load_scenario, scenario_names,
                               with_control_mode)
from diagrams.typed_yaml import load_typed
from maxq.domains.usar.task_config import Rewards, TaskConfig
from systems.executive import MaxqExecutiveConfig

REPO = Path(__file__).resolve().parents[1]
MISSION_FIELDS = ("categorizer", "victim_sensor", "frontier_map", "monitor", "map_visualizer",
                  "executive", "task", "operator")


@pytest.mark.parametrize("name", scenario_names())
def test_each_named_scenario_runs_as_a_mission_briefly(name):
    scenario = load_scenario(scenario_name=name, scenario_text="{simulation_duration: 0.3}")
    result = run_mission(MissionOptions(scenario=scenario, policy=None, progress=False))
    assert result.simulator.get_context().get_time() == pytest.approx(
        0.3 + scenario.monitor.period)
    assert result.metrics["control_mode"] == scenario.control_mode
    assert len(result.mission.robots) == len(scenario.robots)
    assert (result.mission.diagram.HasInputPort("robot1.operator_command")
            == (scenario.operator is None))


def test_the_table7_and_section_61_configurations_are_named():
    names = scenario_names()
    assert {"Defaults", "OneOfEverything", "Mission", "Table7_1auto", "Table7_1semi",
            "Table7_3auto", "Sec61_1auto_struct", "Sec61_1semi_unstruct", "Sec61_3auto_struct",
            "Sec61_3semi_unstruct"} <= set(names)
    semi = load_scenario(scenario_name="Table7_1semi")
    assert semi.control_mode == semi.task.control_mode == "semi-autonomous"
    assert semi.operator.delay_s == TaskConfig().operator_delay_s
    assert len(load_scenario(scenario_name="Table7_3auto").robots) == 3


def test_one_of_everything_sets_every_mission_field():
    default, scenario = Scenario(), load_scenario(scenario_name="OneOfEverything")
    for field in MISSION_FIELDS + ("senses",):
        assert getattr(scenario, field) != getattr(default, field), field
    assert scenario.executive.centre_offset is None and scenario.task.reclaim_margin is None
    assert scenario.task.rewards == dataclasses.replace(Rewards(), step=-2.0)


def test_typed_loading_of_frozen_and_postponed_annotation_configs():
    task = TaskConfig()
    loaded = load_typed(task, data="{max_primitives: 7, rewards: {collision: -5.0}}")
    assert type(loaded) is TaskConfig and loaded.max_primitives == 7
    assert loaded.rewards.collision == -5.0 and task == TaskConfig()  # defaults untouched
    assert load_typed(MaxqExecutiveConfig(), data="{}") == MaxqExecutiveConfig()
    with pytest.raises(RuntimeError, match="nonsense"):
        load_typed(task, data="{nonsense: 1}")
    options = load_typed(MissionOptions(), data="{policy: null, scenario: {world: world4}}")
    assert options.policy is None and options.scenario.world == "world4"


def test_a_mode_mismatch_is_an_error_naming_both_fields():
    with pytest.raises(ValueError, match="task.control_mode"):
        load_scenario(scenario_text="{executive: {control_mode: semi-autonomous}}")


def test_builders_never_write_into_the_callers_scenario():
    scenario = with_control_mode(load_scenario(scenario_text="{world: world3}"),
                                 "semi-autonomous", operator=True)
    before = copy.deepcopy(scenario)
    MakeMissionDiagram(scenario=scenario, learner=load_mission_learner(None, "semi-autonomous"))
    assert repr(scenario) == repr(before)


def test_shorthand_overrides_only_what_is_given():
    base = load_scenario(scenario_name="Table7_3auto")
    s = mission_scenario(base, world="world4", mode="semi-autonomous", learn=False)
    assert (s.world, len(s.robots), s.control_mode, s.executive.learn) == (
        "world4", 3, "semi-autonomous", False)
    assert s.operator is not None and base.operator is None and base.world == "world3"
    with pytest.raises(ValueError, match="--robots 5"):
        mission_scenario(world="world1", robots=5)


def _run_mission_script():
    spec = importlib.util.spec_from_file_location("run_mission_script",
                                                  REPO / "scripts" / "run_mission.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_run_mission_flags_override_the_scenario_file(tmp_path):
    script = _run_mission_script()
    file = tmp_path / "mine.yaml"
    file.write_text("Mine:\n  world: world2\n  random_seed: 4\n  simulation_duration: 77.0\n"
                    "  executive: {learn: false}\n")
    args = script.parser().parse_args(["--scenario", str(file), "--name", "Mine"])
    options = script.options_of(args)
    s = options.scenario
    assert (s.world, s.random_seed, s.simulation_duration, s.executive.learn) == (
        "world2", 4, 77.0, False)
    args = script.parser().parse_args(["--scenario", str(file), "--name", "Mine", "--seed", "9",
                                       "--max-sim-time", "5", "--robots", "2"])
    s = script.options_of(args).scenario
    assert (s.world, s.random_seed, s.simulation_duration, len(s.robots)) == (
        "world2", 9, 5.0, 2)
    # No flags: the Mission scenario, as the run_mission.py defaults always were.
    s = script.options_of(script.parser().parse_args([])).scenario
    assert (s.world, len(s.robots), s.control_mode, s.simulation_duration) == (
        "world3", 1, "autonomous", 1500.0)
    assert script.main(["--scenario", str(file), "--name", "Nope"]) == 2
    assert SCENARIOS_FILE.exists()
