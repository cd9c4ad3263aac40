"""Fault injection (systems.fault_config, systems.fault_schedule, diagrams.faults): faults are
parsed and validated, scheduled by time and by event, act on the robot's systems, are counted
in metrics.json with their cost, and the team map takes no data from a failed sensor.

The missions (World 3, three robots, tens of simulated seconds) are shared across assertions:
one in the default suite (a blind scanner; lost messages and a dead motor), two marked slow (a flip,
a kill and a blind victim sensor; noisy sensors, INS drift, a weak motor and event triggers).
"""

import dataclasses
import json
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from diagrams.mission_runner import MissionOptions, mission_scenario, run_mission
from diagrams.scenario import load_scenario
from scripts import fault_costs
from scripts import run_mission as run_mission_script
from systems.fault_config import FaultConfig, parse_fault
from systems.fault_schedule import SENSOR_BLIND, SENSOR_NOISY, SENSOR_OK, FaultSchedule
from systems.primitives import Status
from systems.victim_sensor import decode_detections
from worlds.grid import Grid


# ---- configuration ----------------------------------------------------------------------------
def test_the_text_form_parses_and_describes_itself():
    fault = parse_fault("robot=2 kind=motor_weak side=left value=0.4 on=scan n=2 for=15")
    assert fault == FaultConfig(robot=2, kind="motor_weak", trigger="scan", n=2, duration=15.0,
                                side="left", value=0.4)
    assert parse_fault(fault.describe()) == fault
    assert parse_fault("robot=1 kind=scanner_blind at=30 for=20") == FaultConfig(
        robot=1, kind="scanner_blind", at=30.0, duration=20.0)


@pytest.mark.parametrize("text, message", [
    ("robot=1", "kind=... is missing"),
    ("robot=1 kind=sneeze", "kind 'sneeze' is unknown"),
    ("robot=1 kind=flip for=3", "a flip is permanent"),
    ("robot=one kind=flip", "robot='one' is not an integer"),
    ("robot=1 kind=flip colour=red", "unknown key 'colour'"),
    ("robot=1 kind=flip at", "'at' is not key=value"),
    ("robot=1 kind=motor_weak value=2", "must be in [0, 1]"),
    ("robot=1 kind=scanner_blind side=left", "side is for the motor kinds"),
    ("robot=1 kind=comms_drop on=scan at=3", "with scan leave it out"),
    ("robot=1 kind=comms_drop on=primitive n=0", "n must be an integer >= 1"),
    ("robot=1 kind=kill at=-1", "at must be a time >= 0"),
    ("robot=1 kind=kill on=radio", "trigger (on) 'radio' is unknown"),
    ("robot=1 kind=ins_drift value=0.1 value=0.2", "value is given twice"),
    ("robot=4 kind=kill", "robot 4 is not a robot of the scenario"),
])
def test_bad_faults_are_clear_errors_naming_the_flag(text, message):
    with pytest.raises(ValueError, match="--fault") as info:
        parse_fault(text, robots=[1, 2, 3])
    assert message in str(info.value)


def test_a_scenarios_faults_load_and_are_validated_against_its_team():
    scenario = load_scenario(scenario_text="{robots: [{number: 1}, {number: 2}], faults: ["
                             "{robot: 2, kind: motor_dead, side: right, at: 4.5, duration: 2},"
                             "{robot: 1, kind: flip, trigger: rubble}]}")
    assert scenario.faults == [
        FaultConfig(robot=2, kind="motor_dead", side="right", at=4.5, duration=2.0),
        FaultConfig(robot=1, kind="flip", trigger="rubble")]
    with pytest.raises(ValueError, match=r"Scenario.faults\[0\]: robot 3 is not a robot"):
        load_scenario(scenario_text="{faults: [{robot: 3, kind: kill}]}")


def test_run_mission_refuses_a_bad_fault_before_running(capsys):
    assert run_mission_script.main(["--quiet", "--fault", "robot=1 kind=flip for=2"]) == 2
    err = capsys.readouterr().err
    assert "--fault 'robot=1 kind=flip for=2': a flip is permanent" in err
    assert "Traceback" not in err


# ---- the schedule alone ------------------------------------------------------------------------
def _schedule(faults, *, status=(0.0, 0.0, 0.0), scanning=0.0, pose=(0.3, -0.3, 0.11, 0, 0, 0)):
    """A simulator of a lone FaultSchedule over robots 1 and 2 with fixed inputs (a 0.6 m grid
    of 3 rows; cell (2, 0) is rubble)."""
    builder = DiagramBuilder()
    schedule = builder.AddSystem(FaultSchedule(
        ["robot1", "robot2"], [(f"robot{f.robot}", f) for f in faults],
        grid=Grid(0.6, 3), rubble_cells=[(2, 0)], chassis_bodies={"robot1": 0, "robot2": 0}))
    for name in ("robot1", "robot2"):
        for signal in ("ground_truth_pose", "status", "scanning"):
            builder.ExportInput(schedule.GetInputPort(f"{name}.{signal}"), f"{name}.{signal}")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    for name in ("robot1", "robot2"):
        diagram.GetInputPort(f"{name}.ground_truth_pose").FixValue(context, list(pose))
        diagram.GetInputPort(f"{name}.status").FixValue(context, list(status))
        diagram.GetInputPort(f"{name}.scanning").FixValue(context, [scanning])
    simulator.Initialize()
    sub = schedule.GetMyContextFromRoot(context)

    def at(t, port):
        simulator.AdvanceTo(t)
        return list(schedule.GetOutputPort(port).Eval(sub))

    return schedule, sub, at


def test_time_faults_act_for_their_interval_and_combine():
    _, _, at = _schedule([FaultConfig(robot=1, kind="motor_weak", side="left", value=0.5, at=1.0,
                                      duration=2.0),
                          FaultConfig(robot=1, kind="motor_dead", side="right", at=2.0),
                          FaultConfig(robot=2, kind="scanner_noisy", value=0.1, at=1.0),
                          FaultConfig(robot=2, kind="ins_drift", value=0.02, at=0.0)])
    assert at(0.5, "robot1.motor_gains") == [1.0, 1.0]
    assert at(1.5, "robot1.motor_gains") == [0.5, 1.0]
    assert at(2.5, "robot1.motor_gains") == [0.5, 0.0]
    assert at(3.5, "robot1.motor_gains") == [1.0, 0.0]
    assert at(3.5, "robot2.scanner_fault") == [SENSOR_NOISY, 0.1]
    assert at(3.5, "robot2.ins_drift") == [0.02]
    assert at(3.5, "robot2.motor_gains") == [1.0, 1.0]
    assert at(3.5, "robot1.scanner_fault") == [SENSOR_OK, 0.0]


def test_a_killed_robot_is_dead_blind_and_silent():
    _, _, at = _schedule([FaultConfig(robot=2, kind="kill", at=1.0)])
    assert at(0.5, "robot2.comms") == [1.0]
    assert at(1.0, "robot2.motor_gains") == [0.0, 0.0]
    for port in ("robot2.scanner_fault", "robot2.victim_fault"):
        assert at(1.0, port) == [SENSOR_BLIND, 0.0]
    assert at(1.0, "robot2.comms") == [0.0]
    assert at(1.0, "robot1.comms") == [1.0]


@pytest.mark.parametrize("fault, inputs", [
    (FaultConfig(robot=1, kind="comms_drop", trigger="scan"), {"scanning": 1.0}),
    (FaultConfig(robot=1, kind="comms_drop", trigger="primitive"), {"status": (Status.DONE, 3, 0)}),
    (FaultConfig(robot=1, kind="comms_drop", trigger="rubble"),
     {"pose": (0.3, 0.3, 0.11, 0, 0, 0)}),
])
def test_event_triggers_start_a_fault_when_the_event_happens(fault, inputs):
    schedule, sub, at = _schedule([fault], **inputs)
    assert at(0.2, "robot1.comms") == [0.0]
    start = schedule.starts(sub)[0]
    assert start is not None and start <= 0.05 + 1e-9
    quiet, quiet_sub, quiet_at = _schedule([fault])  # no scan, no primitive, no rubble
    assert quiet_at(0.2, "robot1.comms") == [1.0] and quiet.starts(quiet_sub) == [None]


def test_the_nth_event_is_counted():
    schedule, sub, at = _schedule([FaultConfig(robot=1, kind="kill", trigger="scan", n=2)],
                                  scanning=1.0)
    assert at(1.0, "robot1.comms") == [1.0]  # one sweep (held): not the second
    assert schedule.starts(sub) == [None]


# ---- missions ----------------------------------------------------------------------------------
def _mission(tmp_path_factory, faults, *, robots=3, time=30.0):
    """A World 3 mission with ``faults`` (text forms); returns (result, metrics.json)."""
    scenario = mission_scenario(world="world3", robots=robots, max_sim_time=time)
    scenario = dataclasses.replace(scenario, faults=[parse_fault(t) for t in faults])
    out = tmp_path_factory.mktemp("faults")
    result = run_mission(MissionOptions(scenario=scenario, out=out, progress=False))
    return result, json.loads((out / "metrics.json").read_text())


def _own_grid(result, robot: int):
    return result.mission.map_state(result.simulator.get_context()).team.robots[robot]


def _only_visits(grid) -> bool:
    """Nothing from a scanner in a robot's own grid: no wall, every known cell one it stood on."""
    return not grid.wall.any() and all(grid.is_visited(*c) for c in grid.known_cells())


def _record(metrics, robot: str, kind: str) -> dict:
    (record,) = [f for f in metrics["faults"] if f["robot"] == robot and f["kind"] == kind]
    return record


@pytest.fixture(scope="module")
def blind_silent_dead(tmp_path_factory):
    return _mission(tmp_path_factory, ["robot=1 kind=scanner_blind at=0",
                                       "robot=2 kind=comms_drop at=0",
                                       "robot=2 kind=motor_dead side=left at=10 for=10"],
                    time=40.0)


def test_faults_are_counted_in_metrics_json_with_their_cost(blind_silent_dead):
    _, metrics = blind_silent_dead
    assert [(f["robot"], f["kind"], f["start_s"]) for f in metrics["faults"]] == [
        ("robot1", "scanner_blind", 0.0), ("robot2", "comms_drop", 0.0),
        ("robot2", "motor_dead", 10.0)]
    dead = _record(metrics, "robot2", "motor_dead")
    assert dead["end_s"] == 20.0 and not dead["active_at_end"]
    assert dead["fault"] == "robot=2 kind=motor_dead at=10 for=10 side=left"
    for record in metrics["faults"]:
        assert 0 <= record["downtime_s"] <= metrics["sim_time_s"] - record["start_s"] + 1e-9
        assert record["incapacitated"] in (None, "flipped", "fell", "stuck")


def test_the_team_goes_on(blind_silent_dead):
    result, metrics = blind_silent_dead
    assert not metrics["finished"] and metrics["sim_time_s"] >= 40.0
    assert metrics["explored_fraction"] > _record(metrics, "robot2", "motor_dead")[
        "explored_at_start"]
    assert _own_grid(result, 2).wall.any()  # robot 3, sound, mapped walls


def test_a_blind_scanner_gives_the_team_map_nothing(blind_silent_dead):
    result, _ = blind_silent_dead
    context = result.simulator.get_context()
    scan = result.mission.diagram.GetOutputPort("robot1.depth_scan").Eval(context)
    assert scan.serial >= 1 and np.isnan(scan.ranges).all()  # it scanned, and read nothing
    assert _only_visits(_own_grid(result, 0))


def test_lost_messages_never_reach_the_team_map(blind_silent_dead):
    result, _ = blind_silent_dead
    context = result.simulator.get_context()
    state = result.mission.map_state(context)
    observed = result.mission.diagram.GetOutputPort("robot2.terrain_observations").Eval(context)
    assert observed[0] >= 1 and state.scan_serials[1] == observed[0]  # its scans: dropped
    assert not _own_grid(result, 1).known_cells()


@pytest.fixture(scope="module")
def flipped_killed_blind(tmp_path_factory):
    return _mission(tmp_path_factory, ["robot=1 kind=flip at=5", "robot=2 kind=kill at=0",
                                       "robot=3 kind=victim_blind at=0"], time=40.0)


@pytest.mark.slow
def test_a_flip_turns_the_robot_over_once_and_is_its_incapacity(flipped_killed_blind):
    result, metrics = flipped_killed_blind
    flip = _record(metrics, "robot1", "flip")
    assert flip["incapacitated"] == "flipped" and 5.0 <= flip["incapacitated_at_s"] < 7.0
    assert [r for _, r, _ in metrics["incapacitation_log"]].count("robot1") == 1
    assert flip["downtime_s"] == pytest.approx(metrics["sim_time_s"] - 5.0)
    roll, pitch = result.mission.diagram.GetOutputPort("robot1.ground_truth_pose").Eval(
        result.simulator.get_context())[3:5]
    assert math.cos(roll) * math.cos(pitch) < -0.5  # on its back


@pytest.mark.slow
def test_a_killed_robot_stays_put_and_sends_nothing(flipped_killed_blind):
    result, metrics = flipped_killed_blind
    assert _record(metrics, "robot2", "kill")["downtime_s"] == pytest.approx(
        metrics["sim_time_s"])
    assert not _own_grid(result, 1).known_cells()
    assert metrics["explored_fraction"] > 0  # robot 3 explores on


@pytest.mark.slow
def test_a_blind_victim_sensor_reports_nothing(flipped_killed_blind):
    result, metrics = flipped_killed_blind
    detections = result.mission.diagram.GetOutputPort("robot3.victim_detections").Eval(
        result.simulator.get_context())
    assert decode_detections(detections) == (0.0, [])  # never took a reading
    assert not [t for t in metrics["tag_log"] if t[1] == "robot3"]
    assert result.metrics["executive"]["robot3"]["outcomes"]  # it went on working


@pytest.fixture(scope="module")
def degraded(tmp_path_factory):
    return _mission(tmp_path_factory, ["robot=1 kind=scanner_noisy at=0",
                                       "robot=1 kind=motor_weak side=right on=primitive n=3",
                                       "robot=2 kind=victim_noisy at=0",
                                       "robot=3 kind=ins_drift value=0.1 at=5",
                                       "robot=2 kind=comms_drop on=rubble for=5"], time=40.0)


@pytest.mark.slow
def test_a_noisy_scanner_gives_the_team_map_nothing(degraded):
    result, _ = degraded
    assert _own_grid(result, 0).known_cells()  # it stood somewhere ...
    assert _only_visits(_own_grid(result, 0))  # ... and mapped nothing with its scanner


@pytest.mark.slow
def test_event_triggered_faults_are_recorded_when_they_fire(degraded):
    _, metrics = degraded
    weak = _record(metrics, "robot1", "motor_weak")
    assert weak["trigger"] == "primitive" and weak["start_s"] is not None
    rubble = _record(metrics, "robot2", "comms_drop")
    assert rubble["trigger"] == "rubble"  # it fires only if robot 2 reached rubble
    assert rubble["start_s"] is None or rubble["end_s"] == pytest.approx(rubble["start_s"] + 5)


@pytest.mark.slow
def test_ins_drift_pulls_the_estimate_off_and_a_noisy_victim_sensor_tags_no_false_victim(
        degraded):
    result, metrics = degraded
    series = result.mission.monitor.series(result.mission.monitor_context(
        result.simulator.get_context()))
    error = np.abs(np.angle(np.exp(1j * (series["robot3.ins_yaw"] - series["robot3.truth_yaw"]))))
    assert error[-1] > 0.05  # rad, far beyond the sound INS's noise
    assert metrics["false_tags"] == 0
    t, _ = decode_detections(result.mission.diagram.GetOutputPort(
        "robot2.victim_detections").Eval(result.simulator.get_context()))
    assert t > 0  # the noisy sensor kept reading


# ---- the cost table ----------------------------------------------------------------------------
def test_the_cost_table_compares_each_fault_with_the_no_fault_mission():
    def metrics(explored, t50, faults=None):
        m = {"explored_fraction": explored, "time_to_coverage_s": {"0.5": t50, "0.9": None},
             "victims_found": 1, "victims_total": 3, "false_tags": 0, "sim_time_s": 300.0}
        return {**m, "faults": faults} if faults else m

    kill = {"start_s": 30.0, "downtime_s": 270.0, "incapacitated": "stuck"}
    rows = fault_costs.rows_of([
        {"world": "world3", "robots": 1, "fault": "none", "metrics": metrics(0.8, 100.0)},
        {"world": "world3", "robots": 1, "fault": "kill", "metrics": metrics(0.3, None, [kill])}])
    assert rows[1]["explored_change_pp"] == -50.0 and rows[1]["t50_change_s"] is None
    assert rows[1]["downtime_s"] == 270.0 and rows[1]["incapacitated"] == "stuck"
    assert fault_costs.fault_text("motor_weak", 30, 60) == \
        "robot=1 kind=motor_weak side=left at=30 for=60"
    assert "| world3 | 1 | kill | 30.0 | -50.0 | never |" in fault_costs.table_markdown(rows)
