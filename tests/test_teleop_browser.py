"""Teleoperation as a user does it: a teleop session of the mission diagram running in real time,
its Meshcat page open in headless Chromium (Debian's ``chromium``, driven by Playwright;
``scripts/install_system_deps.sh``, the README's test line, installs it), keys pressed on the
page, and the robots' ground-truth poses checked in the simulation;
beside the page, raw websocket clients (a foreign ``Origin``, no token, Meshcat's own port) try to
press the teleop's buttons: the proxy refuses the first two and the teleop ignores the third, while
the page still drives.

Drake's Meshcat must be called from the thread that made it, so the simulator runs in the test's
thread (in 0.05 s steps at a real-time rate of 1) and the browser in a worker thread of its own
(Playwright's sync API stays on the thread that started it).
"""

import concurrent.futures
import time

import msgpack
import numpy as np
import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from diagrams.scenario import RobotConfig, Scenario
from diagrams.teleop import MakeTeleopDiagram, MakeTeleopSimulator
from systems.command_arbiter import (OPERATOR, HelpReason, encode_seq, help_request,
                                     request_pending)
from systems.primitives import Status
from systems.teleop_state import TeleopConfig
from worlds.spec import parse_world_spec

CHROMIUM = "/usr/bin/chromium"
# Two robots facing east in two rows of open floor.
WORLD = """name: teleop_browser
cell_size: 0.6
wall_height: 1.0
floor: |
  #########
  #1 . . .#
  #       #
  #2 . . .#
  #########
"""
STEP = 0.05  # s of simulated time per simulator step


class Browser:
    """Headless Chromium on one page, on a worker thread; every call returns a Future."""

    def __init__(self):
        self._executor = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="browser")
        self._pw = self._browser = self.page = None

    def open(self, url: str, wait_for_text: str, timeout_s: float = 30.0):
        def run():
            from playwright.sync_api import sync_playwright

            self._pw = sync_playwright().start()
            self._browser = self._pw.chromium.launch(
                executable_path=CHROMIUM, headless=True,
                args=["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"])
            # A small viewport: Chromium renders Meshcat's WebGL scene in software here.
            self.page = self._browser.new_page(viewport={"width": 640, "height": 480})
            self.page.set_default_timeout(timeout_s * 1000)
            self.page.goto(url, wait_until="load")
            # The controls panel is built from the websocket messages: wait for a teleop button.
            self.page.get_by_text(wait_for_text, exact=True).wait_for(state="visible")
        return self._executor.submit(run)

    def wait_text(self, text: str, state: str = "visible"):
        """Waits until ``text`` is a visible (or, with state="detached", gone) element."""
        return self._executor.submit(
            lambda: self.page.get_by_text(text, exact=False).first.wait_for(state=state))

    def press(self, key: str):
        """A key press (keydown + keyup) on the focused page, which Meshcat's window listener sees.

        ``page.keyboard`` types as a person does; a locator's ``press`` would first wait for the
        element to be stable over animation frames, and a frame of the software-rendered scene
        can take seconds on a loaded 2-core machine (CI timed out so)."""
        return self._executor.submit(lambda: self.page.keyboard.press(key))

    def close(self):
        def run():
            if self._browser is not None:
                self._browser.close()
            if self._pw is not None:
                self._pw.stop()
        try:
            self._executor.submit(run).result(timeout=30)
        finally:
            self._executor.shutdown(wait=False)


def _run_until(simulator, done, *, what: str, wall_timeout: float = 30.0):
    """Advances the (real-time) simulator in STEP steps until ``done()``; fails after
    ``wall_timeout`` seconds of wall time."""
    context = simulator.get_context()
    end = time.monotonic() + wall_timeout
    while not done():
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {wall_timeout} s (wall) waiting for {what}, "
                                 f"at simulated t = {context.get_time():.2f} s")
        simulator.AdvanceTo(context.get_time() + STEP)


def _future_done(future):
    def done():
        if future.done():
            future.result()  # raises the browser's exception, if any
            return True
        return False
    return done


@pytest.fixture
def session(tmp_path):
    spec = parse_world_spec(WORLD)
    path = tmp_path / f"{spec.name}.yaml"
    path.write_text(WORLD)
    # Poses at 10 Hz: the page (software WebGL, sharing two cores with the simulation) keeps up;
    # the test checks keys, robots and labels, not smooth animation.
    scenario = Scenario(world=str(path), robots=[RobotConfig(number=1, heading="east"),
                                                  RobotConfig(number=2, heading="east")],
                        meshcat_publish_period=0.1)
    teleop = MakeTeleopDiagram(scenario=scenario, teleop=TeleopConfig(initial_human=True))
    simulator = MakeTeleopSimulator(teleop=teleop, scenario=scenario)
    simulator.set_target_realtime_rate(1.0)
    simulator.Initialize()
    browser = Browser()
    try:
        yield spec, teleop, simulator, browser
    finally:
        browser.close()
        teleop.close()


def _click_message(name: str) -> bytes:
    """What Meshcat's page sends when a button is clicked (or its key pressed)."""
    return msgpack.packb({"type": "button", "name": name})


def _intruders_press(teleop, button: str) -> None:
    """Raw websocket clients try to click ``button``: with a foreign Origin (and the token), with
    the page's Origin but no token (both must be refused by the proxy), and on Meshcat's own port
    (accepted by Drake, but not counted by the teleop)."""
    ws_url = teleop.url.replace("http://", "ws://")
    own_origin = teleop.url.split("/?")[0]
    for origin, url in (("http://evil.example.com", ws_url), (own_origin, ws_url.split("?")[0])):
        with pytest.raises(InvalidStatus) as refused:
            with connect(url, origin=origin, open_timeout=10) as ws:
                ws.send(_click_message(button))
        assert refused.value.response.status_code == 403
    reasons = [r["reason"] for r in teleop.proxy.refused]
    assert "websocket from a foreign Origin 'http://evil.example.com'" in reasons
    assert "websocket without this run's token" in reasons
    with connect(teleop.meshcat.web_url().replace("http://", "ws://") + "/", max_size=None,
                 open_timeout=10) as ws:
        ws.send(_click_message(button))


def test_arrow_keys_in_the_browser_drive_the_selected_robot(session):
    spec, teleop, simulator, browser = session
    diagram, context = teleop.diagram, simulator.get_context()
    truth = {n: diagram.GetOutputPort(f"{n}.ground_truth_pose") for n in ("robot1", "robot2")}
    status = {n: diagram.GetOutputPort(f"{n}.status") for n in ("robot1", "robot2")}
    url = teleop.url
    assert url.startswith("http://127.0.0.1:") and "?token=" in url, url

    _run_until(simulator, _future_done(browser.open(url, teleop.teleop.button("forward"))),
               what=f"the Meshcat page {url} to load")
    assert teleop.proxy.num_sessions >= 1

    def pose(name):
        return np.array(truth[name].Eval(context))

    def cell(name):
        return spec.cell_at(*pose(name)[:2])

    def finished(name):
        """The operator's last primitive on ``name`` reported DONE."""
        k = teleop.teleop.robots.index(name)
        r = teleop.teleop_state(context).robots[k]
        state, seq, _ = status[name].Eval(context)
        return (r.sent >= 1 and int(seq) == encode_seq(r.seq, OPERATOR)
                and int(state) == Status.DONE)

    def press_and_drive(key, name):
        before = {n: pose(n) for n in truth}
        sent = teleop.teleop_state(context).robots[teleop.teleop.robots.index(name)].sent
        _run_until(simulator, _future_done(browser.press(key)), what=f"the browser to press {key}")
        _run_until(simulator, lambda: teleop.teleop_state(context).robots[
            teleop.teleop.robots.index(name)].sent > sent, what=f"{key} to reach the teleop")
        _run_until(simulator, lambda: finished(name), what=f"{name}'s FORWARD to finish")
        return before

    assert (cell("robot1"), cell("robot2")) == ((0, 0), (1, 0))
    # Intruders click "Forward": nothing is sent to robot 1 and it does not move.
    start = pose("robot1")
    _intruders_press(teleop, teleop.teleop.button("forward"))
    later = context.get_time() + 1.0
    _run_until(simulator, lambda: context.get_time() > later, what="a second of simulated time")
    assert teleop.meshcat.GetButtonClicks(teleop.teleop.button("forward")) >= 1  # Drake's count
    assert teleop.teleop_state(context).robots[0].sent == 0
    assert np.linalg.norm(pose("robot1")[:2] - start[:2]) < 0.02
    before = press_and_drive("ArrowUp", "robot1")
    # Robot 1 (selected at the start) moved one cell east; robot 2 did not move.
    assert cell("robot1") == (0, 1)
    moved = pose("robot1")[:2] - before["robot1"][:2]
    assert abs(moved[0] - spec.cell_size) < 0.1 and abs(moved[1]) < 0.1, moved
    assert np.linalg.norm(pose("robot2")[:2] - before["robot2"][:2]) < 0.02

    _run_until(simulator, _future_done(browser.press("Digit2")), what="the browser to press 2")
    _run_until(simulator, lambda: diagram.GetOutputPort("teleop_selected").Eval(context)[0] == 2,
               what="robot 2 to be selected")
    before = press_and_drive("ArrowUp", "robot2")
    assert cell("robot2") == (1, 1)
    moved = pose("robot2")[:2] - before["robot2"][:2]
    assert abs(moved[0] - spec.cell_size) < 0.1 and abs(moved[1]) < 0.1, moved
    assert np.linalg.norm(pose("robot1")[:2] - before["robot1"][:2]) < 0.02
    assert cell("robot1") == (0, 1)


def test_help_request_shows_on_the_page_and_the_person_takes_the_robot(session):
    spec, teleop, simulator, browser = session
    diagram, context = teleop.diagram, simulator.get_context()
    op_status = teleop.teleop.GetOutputPort("robot1.operator_status")

    def status():
        return op_status.Eval(teleop.teleop.GetMyContextFromRoot(context))

    _run_until(simulator, _future_done(browser.open(teleop.url, teleop.teleop.button("forward"))),
               what="the Meshcat page to load")
    # Robot 1 (selected) goes back to autonomous control, then its executive asks for help.
    _run_until(simulator, _future_done(browser.press("KeyT")), what="the browser to press T")
    _run_until(simulator, lambda: status()[1] == 0, what="robot1 to be autonomous")
    request = help_request(1, HelpReason.STUCK)
    diagram.GetInputPort("robot1.help_request").FixValue(simulator.get_mutable_context(),
                                                          request)
    _run_until(simulator, _future_done(browser.wait_text("HELP robot1: STUCK")),
               what="the help request to show on the page")
    assert request_pending(request, status())
    _run_until(simulator, _future_done(browser.press("KeyT")), what="the browser to press T")
    _run_until(simulator, lambda: status()[1] == 1, what="the operator to take robot1")
    assert list(status()) == [1, 1]
    _run_until(simulator, _future_done(browser.wait_text("HELP robot1", state="detached")),
               what="the help label to go")
