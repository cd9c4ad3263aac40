"""The MAXQ-driven mission diagram: the executive explores small worlds with the shipped policy,
deterministically; a team merges its cells; only legal primitives reach the move controllers; a
victim is tagged; a time limit still writes the metrics; the HTML replay renders in Chromium."""

import json
from pathlib import Path
from types import SimpleNamespace

import pytest

from diagrams.mission_runner import MissionOptions, mission_scenario, run_mission
from maxq.domains.usar.interface import Primitive as TaskPrimitive
from maxq.domains.usar.team_map import TeamMap
from systems.executive.config import MaxqExecutiveConfig
from systems.executive.geometry import ExecutiveGrid
from systems.executive.recovery import Recovery
from systems.command_arbiter import AUTONOMY, decode_seq
from systems.primitives import Primitive, Status
from worlds.spec import parse_world_spec

ROOM = """name: exec_room
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #1 . .#
  #     #
  #. . .#
  #######
"""
CORRIDOR = """name: exec_corridor
cell_size: 0.6
wall_height: 1.0
floor: |
  ###########
  #1 . . . 2#
  ###########
"""
VICTIM = """name: exec_victim
cell_size: 0.6
wall_height: 1.0
floor: |
  #########
  #1 . . v#
  #       #
  #. . . .#
  #########
"""
VOLATILE = ("wall_time_s", "real_time_factor")


def _world(tmp_path_factory, text) -> str:
    spec = parse_world_spec(text)
    path = tmp_path_factory.mktemp("worlds") / f"{spec.name}.yaml"
    path.write_text(text)
    return str(path)


def _run(world, out, *, html=None, **kwargs):
    scenario = mission_scenario(world=world, max_sim_time=kwargs.pop("max_sim_time", 400.0),
                                **kwargs)
    return run_mission(MissionOptions(scenario=scenario, out=out, progress=False, html=html))


@pytest.fixture(scope="module")
def room_runs(tmp_path_factory):
    world = _world(tmp_path_factory, ROOM)
    return [_run(world, tmp_path_factory.mktemp(f"room{i}")) for i in range(2)]


def test_one_robot_explores_a_small_room_completely(room_runs):
    m = room_runs[0].metrics
    assert room_runs[0].finished
    assert m["explored_fraction"] == pytest.approx(1.0)
    assert m["incapacitations"] == 0 and m["false_tags"] == 0
    ex = m["executive"]["robot1"]
    assert ex["done"] == 1.0 and ex["primitives"] >= 4
    assert m["sim_time_s"] < 400.0
    for name in ("metrics", "timeseries", "figure"):
        assert room_runs[0].paths[name].exists()
    data = json.loads(room_runs[0].paths["metrics"].read_text())
    assert data["format_version"] >= 1 and data["finished"] is True


def test_the_same_mission_twice_is_identical(room_runs):
    a, b = (json.loads(r.paths["metrics"].read_text()) for r in room_runs)
    for key in VOLATILE:
        a.pop(key), b.pop(key)
    assert a == b
    assert (room_runs[0].paths["timeseries"].read_bytes() ==
            room_runs[1].paths["timeseries"].read_bytes())


def test_two_robots_merge_their_cells_into_the_team_map(tmp_path_factory):
    world = _world(tmp_path_factory, CORRIDOR)
    result = _run(world, tmp_path_factory.mktemp("corridor"), robots=2, max_sim_time=300.0)
    mission, context = result.mission, result.simulator.get_context()
    team = mission.map_state(context).team
    own = [set(team.robots[k].known_cells()) for k in range(2)]
    # Each robot's own grid holds its own start and what it scanned; the merge holds both.
    assert (0, 0) in own[0] and (0, 4) in own[1]
    assert (0, 0) not in own[1] or (0, 4) not in own[0]
    merged = set(team.merged.known_cells())
    assert merged >= own[0] | own[1]
    assert {(0, c) for c in range(5)} <= merged
    assert result.metrics["explored_fraction"] == pytest.approx(1.0)
    assert result.metrics["executive"]["robot2"]["primitives"] >= 1


def test_the_executive_commands_only_legal_primitives_one_at_a_time(tmp_path_factory):
    """Samples the move controller's command and status every executive period: only the
    primitives of the task, a new sequence number only after the last primitive finished."""
    world = _world(tmp_path_factory, ROOM)
    result = _run(world, None, max_sim_time=1.0)  # builds and initializes the mission
    mission, simulator = result.mission, result.simulator
    context = simulator.get_mutable_context()
    command = mission.rescue.diagram.GetInputPort("robot1.command")
    inner = mission.diagram.GetSubsystemByName("rescue")
    status_port = mission.diagram.GetOutputPort("robot1.status")
    legal = {Primitive.FORWARD, Primitive.BACKWARD, Primitive.ROTATE_FRONT, Primitive.ROTATE_LEFT,
             Primitive.ROTATE_BACK, Primitive.ROTATE_RIGHT, Primitive.SCAN, Primitive.NONE}
    seen, last_seq, finished_seqs = [], None, set()
    # Sample between the controller's updates, so every status it reports is seen once.
    period = mission.robots["robot1"].move_controller.config.period
    k = int(context.get_time() / period) + 1
    while context.get_time() < 250.0:
        simulator.AdvanceTo((k + 0.5) * period)
        k += 1
        code, enc = command.Eval(inner.GetMyContextFromRoot(context))
        seq, source = decode_seq(int(enc))
        state, status_seq, _ = status_port.Eval(context)
        if int(state) in (Status.DONE, Status.STUCK):
            finished_seqs.add(int(status_seq))
        assert source == AUTONOMY
        assert Primitive(int(code)) in legal
        if seq != last_seq and last_seq is not None and last_seq > 0:
            assert seq == last_seq + 1
            assert 2 * last_seq in finished_seqs, "a new command before the last one finished"
        if seq != last_seq:
            seen.append(Primitive(int(code)))
        last_seq = seq
        if mission.diagram.GetOutputPort("mission_done").Eval(context)[0] > 0.5:
            break
    assert Primitive.SCAN in seen and Primitive.FORWARD in seen


def test_a_victim_is_found_and_tagged(tmp_path_factory):
    world = _world(tmp_path_factory, VICTIM)
    m = _run(world, tmp_path_factory.mktemp("victim"), max_sim_time=600.0).metrics
    assert m["victims_total"] == 1
    assert m["victims_found"] == 1
    assert m["false_tags"] == 0
    # The tag log: who tagged which cell when, and whether it is within a cell of the victim.
    assert m["tag_log"] and all(true for *_, true in m["tag_log"])
    assert all(robot == "robot1" and abs(row - 0) + abs(col - 3) <= 2
               for _, robot, row, col, _ in m["tag_log"])


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    world = _world(tmp_path_factory, ROOM)
    out = tmp_path_factory.mktemp("short")
    return _run(world, out, max_sim_time=12.0, html=out / "replay.html")


def test_a_run_stopped_by_the_time_limit_still_writes_its_metrics(short_run):
    assert not short_run.finished
    data = json.loads(short_run.paths["metrics"].read_text())
    assert data["finished"] is False
    assert data["sim_time_s"] == pytest.approx(12.0, abs=0.2)
    series = short_run.paths["timeseries"].read_text().splitlines()
    assert len(series) >= 12


def test_the_html_replay_renders_in_headless_chromium(short_run):
    from playwright.sync_api import sync_playwright

    html = Path(short_run.paths["html"])
    assert html.stat().st_size > 10_000
    errors = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", headless=True,
                                     args=["--no-sandbox", "--disable-gpu",
                                           "--disable-dev-shm-usage"])
        try:
            page = browser.new_page()
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(html.as_uri(), wait_until="load")
            page.wait_for_selector("canvas", timeout=30_000)
            page.wait_for_timeout(1000)
            # The replay holds the scene: Meshcat's scene tree lists the robot.
            tree = page.evaluate("() => document.body.innerText")
        finally:
            browser.close()
    assert not errors, errors
    assert "robot1" in tree or "drake" in tree.lower()


def test_a_robot_that_cannot_turn_rocks_backward_and_forward_into_known_floor():
    def drive(method, poses, known, *args):
        team_map = TeamMap(len(poses), [p[:2] for p in poses])
        for cell in known:
            team_map.record_class(0, *cell, 0)
        team = SimpleNamespace(map=team_map, iface=SimpleNamespace(pose=lambda j: poses[j]))
        recovery = Recovery(MaxqExecutiveConfig(), ExecutiveGrid(0.6, 1), len(poses))
        return getattr(recovery, method)(SimpleNamespace(team=team), 0, poses[0], *args)

    def recovery(poses, known, attempt):
        return drive("recovery_move", poses, known, attempt)

    corridor = [(0, 0), (0, 1), (0, 2)]
    east = (0, 1, 0)  # robot 0 in the middle of the corridor, facing east
    assert [recovery([east], corridor, a) for a in range(3)] == [
        TaskPrimitive.BACKWARD, TaskPrimitive.FORWARD, TaskPrimitive.BACKWARD]
    # A teammate ahead leaves only the backward drive; unknown cells are not driven into.
    assert [recovery([east, (0, 2, 2)], corridor, a) for a in range(2)] == [
        TaskPrimitive.BACKWARD] * 2
    assert recovery([east], [(0, 1), (0, 2)], 0) == TaskPrimitive.FORWARD
    assert recovery([east], [(0, 1)], 0) is None

    # A blocked FORWARD backs off BACKWARD and vice versa, only into known floor, free.
    def back_off(poses, known, blocked):
        return drive("back_off", poses, known, blocked)

    assert back_off([east], corridor, Primitive.FORWARD) == TaskPrimitive.BACKWARD
    assert back_off([east], corridor, Primitive.BACKWARD) == TaskPrimitive.FORWARD
    assert back_off([east, (0, 0, 0)], corridor, Primitive.FORWARD) is None
    assert back_off([east], [(0, 1), (0, 2)], Primitive.FORWARD) is None
