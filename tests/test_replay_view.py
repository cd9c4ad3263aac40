"""What a person sees first in World 3: the ``--html`` replay and the live Meshcat page, opened in
headless Chromium, frame the whole world from above at an angle (the camera the MapVisualizer
sets), the replay recolours the team map's tiles as it plays, and the scene tree names every tile
colour. Writes the screenshot ``world3_replay.png`` into the test's temporary directory."""

import math

import numpy as np
import pytest
from playwright.sync_api import sync_playwright

from diagrams.mission import MakeMissionDiagram
from diagrams.mission_runner import MissionOptions, mission_scenario, run_mission
from diagrams.rescue import MakeSimulator, resolve_world
from diagrams.scenario import RobotConfig, Scenario
from systems.map_visualizer import (TILE_RGBA, MapVisualizerConfig, Tile, legend_names,
                                    world_camera)
from worlds.spec import load_world_spec

CHROMIUM = "/usr/bin/chromium"
# Reads the camera (Meshcat's three.js frame is y up: Drake's (x, y, z) is three's (x, z, -y)),
# plays a replay to its end and reads a tile's colour.
PAGE_STATE = """(tile) => {
    const p = new viewer.camera.position.constructor();
    viewer.camera.getWorldPosition(p);
    const a = viewer.animator;
    a.seek(a.duration);
    const node = viewer.scene_tree.find(["team_map", "tiles", tile, "<object>"]);
    return {camera: p.toArray(), target: viewer.controls.target.toArray(),
            colour: node.object.material.color.toArray(), duration: a.duration};
}"""


def _view(url: str, tile: str, screenshot=None) -> tuple[dict, str, list]:
    """Opens ``url`` in headless Chromium: (PAGE_STATE of ``tile``, the page's text with the
    controls open, the page errors and "not found" console messages)."""
    errors = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True,
                                     args=["--no-sandbox", "--disable-gpu",
                                           "--disable-dev-shm-usage"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("console", lambda m: errors.append(m.text) if "found" in m.text else None)
            page.goto(url, wait_until="load")
            page.wait_for_function("() => typeof viewer !== 'undefined' && viewer.animator",
                                   timeout=30_000)
            page.wait_for_timeout(1500)
            state = page.evaluate(PAGE_STATE, tile)
            page.wait_for_timeout(500)
            if screenshot is not None:
                page.screenshot(path=str(screenshot))
            page.click("text=Open Controls")
            text = page.evaluate("() => document.body.innerText")
        finally:
            browser.close()
    return state, text, errors


def _assert_framed(state: dict, spec) -> None:
    config = MapVisualizerConfig()
    camera, target = world_camera(spec, elevation=math.radians(config.camera_elevation_deg),
                                  field_of_view=math.radians(config.camera_field_of_view_deg),
                                  margin=2 * spec.cell_size)
    three = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])  # Drake from three.js
    np.testing.assert_allclose(three @ state["camera"], camera, atol=1e-6)
    np.testing.assert_allclose(three @ state["target"], target, atol=1e-6)


@pytest.fixture(scope="module")
def world3():
    spec = load_world_spec(resolve_world("world3"))
    row, col = spec.starts[1]
    return spec, f"r{row}_c{col}"


@pytest.mark.slow  # World 3 and Chromium (test_mission_executive: the room replay, fast)
def test_the_world3_replay_opens_framing_the_world_with_its_map_and_legend(world3, tmp_path):
    spec, start_tile = world3
    run_mission(MissionOptions(scenario=mission_scenario(world="world3", max_sim_time=4.0),
                               progress=False, html=tmp_path / "replay.html"))
    shot = tmp_path / "world3_replay.png"
    state, text, errors = _view((tmp_path / "replay.html").as_uri(), start_tile, shot)
    print(f"screenshot: {shot}")
    assert not errors, errors[:3]
    _assert_framed(state, spec)
    # The replay recolours the tiles: the start cell ends visited.
    assert state["duration"] == pytest.approx(4.0, abs=0.2)
    np.testing.assert_allclose(state["colour"], TILE_RGBA[Tile.VISITED][:3], atol=1e-6)
    for name in legend_names():
        assert name in text
    assert shot.stat().st_size > 50_000


@pytest.mark.slow  # World 3 and Chromium (test_teleop_browser: a live Meshcat page, fast)
def test_the_live_meshcat_page_opens_framing_the_world(world3):
    spec, start_tile = world3
    scenario = Scenario(world="world3", robots=[RobotConfig(number=1)], meshcat=True)
    mission = MakeMissionDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=mission, scenario=scenario)
    simulator.Initialize()
    simulator.AdvanceTo(0.6)
    state, text, errors = _view(mission.meshcat.web_url(), start_tile)
    assert not errors, errors[:3]
    _assert_framed(state, spec)
    assert legend_names()[0] in text
