"""scripts/benchmark.py's side-by-side comparison and its profile table per system (no timing is
asserted: the figures, speed-ups and categories are computed from given numbers and stacks)."""

import importlib.util
import json
from pathlib import Path

import pytest

from scripts.benchmarks import _profile
from scripts.benchmarks._compat import mission_options
from scripts.benchmarks._child import MARKER

REPO = Path(__file__).resolve().parents[1]


def _benchmark_module():
    spec = importlib.util.spec_from_file_location("benchmark_for_harness",
                                                  REPO / "scripts" / "benchmark.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_sections_are_the_modules_without_a_leading_underscore():
    assert _benchmark_module().available_sections() == [
        "maxq", "mission", "physics", "sensors", "usar"]


def test_speed_up_is_this_over_baseline_for_rates_and_the_inverse_for_wall_times():
    b = _benchmark_module()
    assert b.speed_up("mission_real_time_factor", 22.0, 11.0) == 2.0
    assert b.speed_up("maxq_q_taxi_learning_steps_per_s", 150, 75) == 2.0
    assert b.speed_up("scan_render_wall_s", 0.1, 0.25) == 2.5
    assert b.speed_up("mission_sim_time_s", 600.0, 614.0) is None  # not a speed
    assert b.speed_up("mission_finished", True, True) is None
    assert b.speed_up("target_real_time_factor", 25.0, 25.0) is None
    assert b.speed_up("mission_real_time_factor", 10.0, None) is None


def test_comparison_rows_hold_both_trees_and_figures_only_one_has():
    rows = _benchmark_module().comparison_rows(
        {"team3_real_time_factor": 9.0, "new_figure": 1},
        {"team3_real_time_factor": 4.5, "old_figure": 2})
    assert rows == [("team3_real_time_factor", 9.0, 4.5, 2.0), ("new_figure", 1, None, None),
                    ("old_figure", None, 2, None)]


def test_the_report_puts_the_baseline_beside_and_lists_the_profile():
    text = _benchmark_module().report_markdown({
        "machine": {"cpus": 2, "python": "3.11.7", "python_reference_s": 0.111},
        "baseline": {"dir": "/b", "commit": "f5d0d36", "sections": {
            "mission": {"mission_real_time_factor": 10.0}}},
        "sections": {"mission": {"mission_real_time_factor": 20.0}},
        "profiles": {"mission:one_robot": {"this": {"render (VTK)": 0.25},
                                           "baseline": {"render (VTK)": 0.5}}}})
    assert "Baseline: f5d0d36" in text
    assert "| mission_real_time_factor | 20.0 | 10.0 | 2.0 |" in text
    assert "## profile: mission:one_robot" in text
    assert "| render (VTK) | 25.0 % | 50.0 % |" in text


def test_a_stack_counts_for_its_innermost_recognised_frame():
    sim = "drake::systems::Simulator<double>::AdvanceTo (libdrake.so)"
    render = [sim, "RangeScanner._calc_ranges (systems/range_scanner.py:192)",
              "drake::geometry::GeometryState<double>::RenderDepthImage (libdrake.so)",
              "0x7f00 (libdrake.so)"]
    assert _profile.category(render) == "render (VTK)"
    drive = [sim, "drake::multibody::MultibodyPlant<double>::CalcDiscreteVariableUpdate "
             "(libdrake.so)", "WheelDrive._calc_desired_state (systems/wheel_drive.py:86)",
             "sum (numpy/_core/fromnumeric.py:10)"]
    assert _profile.category(drive) == "systems/wheel_drive"
    sap = [sim, "drake::multibody::contact_solvers::internal::SapSolver<double>::Solve "
           "(libdrake.so)"]
    assert _profile.category(sap) == "plant: SAP contact solve"
    executive = [sim, "MaxqExecutive._update (systems/executive/system.py:239)"]
    assert _profile.category(executive) == "systems/executive"
    build = ["run_mission (diagrams/mission_runner.py:176)",
             "drake::multibody::Parser::AddModels (libdrake.so)"]
    assert _profile.category(build) == _profile.OUTSIDE


def test_shares_add_up_to_one_largest_first():
    sim = "drake::systems::Simulator<double>::AdvanceTo (libdrake.so)"
    raw = (f"{sim};Ins._update (systems/ins.py:143) 3\n"
           f"{sim};drake::multibody::contact_solvers::internal::Sap (libdrake.so) 1\n")
    assert _profile.shares(raw) == {"systems/ins": 0.75, "plant: SAP contact solve": 0.25}


def test_the_numbers_of_a_child_are_on_its_last_marked_line():
    out = "progress...\n" + MARKER + json.dumps({"a": 1}) + "\n"
    assert _profile.child_numbers(out) == {"a": 1}
    with pytest.raises(RuntimeError, match="no benchmark numbers"):
        _profile.child_numbers("Traceback ...\n")


def test_the_mission_figures_run_the_shipped_policy_writing_nothing():
    options = mission_options(world="world4", robots=3, seed=0, max_sim_time=5.0)
    assert [r.number for r in options.scenario.robots] == [1, 2, 3]
    assert options.scenario.world == "world4" and options.scenario.simulation_duration == 5.0
    assert options.out is None and not options.progress and options.policy.name == "usar_maxq.npz"
