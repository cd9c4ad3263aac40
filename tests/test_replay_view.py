"""What a person sees first in a World 3 replay: the ``--html`` replay opened in headless Chromium
frames the whole world from above at an angle (the camera the MapVisualizer sets), the team map's
tiles take their colours as the replay plays, and the scene tree names every tile colour.
Writes the screenshot ``world3_replay.png`` into the test's temporary directory."""

import math
from pathlib import Path

import numpy as np
import pytest
from playwright.sync_api import sync_playwright

from diagrams.mission_runner import MissionOptions, run_mission
from diagrams.rescue import resolve_world
from systems.map_visualizer import (TILE_RGBA, MapVisualizerConfig, Tile, legend_names,
                                    world_camera)
from worlds.spec import load_world_spec

CHROMIUM = "/usr/bin/chromium"
# Reads the camera (Meshcat's three.js frame is y up: Drake's (x, y, z) is three's (x, z, -y)),
# plays the replay to its end and reads a tile's colour.
PAGE_STATE = """(tile) => {
    const p = new viewer.camera.position.constructor();
    viewer.camera.getWorldPosition(p);
    const a = viewer.animator;
    a.seek(a.duration);
    const node = viewer.scene_tree.find(["team_map", "tiles", tile, "<object>"]);
    return {camera: p.toArray(), target: viewer.controls.target.toArray(),
            colour: node.object.material.color.toArray(), duration: a.duration};
}"""


def _drake_from_three(v):
    return np.array([v[0], -v[2], v[1]])


@pytest.fixture(scope="module")
def world3_replay(tmp_path_factory):
    out = tmp_path_factory.mktemp("world3_replay")
    run_mission(MissionOptions(world="world3", max_sim_time=4.0, progress=False,
                               html=out / "replay.html"))
    return out


def test_the_world3_replay_opens_framing_the_world_with_its_map_and_legend(world3_replay):
    spec = load_world_spec(resolve_world("world3"))
    row, col = spec.starts[1]
    errors = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True,
                                     args=["--no-sandbox", "--disable-gpu",
                                           "--disable-dev-shm-usage"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("console", lambda m: errors.append(m.text) if "found" in m.text else None)
            page.goto((world3_replay / "replay.html").as_uri(), wait_until="load")
            page.wait_for_function("() => typeof viewer !== 'undefined' && viewer.animator",
                                   timeout=30_000)
            page.wait_for_timeout(1500)
            state = page.evaluate(PAGE_STATE, f"r{row}_c{col}")
            page.wait_for_timeout(500)
            shot = world3_replay / "world3_replay.png"
            page.screenshot(path=str(shot))
            page.click("text=Open Controls")
            tree = page.evaluate("() => document.body.innerText")
        finally:
            browser.close()
    print(f"screenshot: {shot}")
    assert not errors, errors[:3]
    config = MapVisualizerConfig()
    camera, target = world_camera(spec, elevation=math.radians(config.camera_elevation_deg),
                                  field_of_view=math.radians(config.camera_field_of_view_deg),
                                  margin=2 * spec.cell_size)
    np.testing.assert_allclose(_drake_from_three(state["camera"]), camera, atol=1e-6)
    np.testing.assert_allclose(_drake_from_three(state["target"]), target, atol=1e-6)
    # The replay recolours the tiles: the start cell ends visited.
    assert state["duration"] == pytest.approx(4.0, abs=0.2)
    np.testing.assert_allclose(state["colour"], TILE_RGBA[Tile.VISITED][:3], atol=1e-6)
    for name in legend_names():
        assert name in tree
    assert shot.stat().st_size > 50_000
