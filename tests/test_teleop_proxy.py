"""The teleop's page and websocket behind its proxy: the access rules (systems.teleop_auth) case by
case, and the proxy in front of a real Meshcat (systems.teleop_proxy) with raw HTTP and websocket
clients: refused and logged unless they carry the run's token and the proxy's own Origin, and
only the admitted clients' clicks counted."""

import http
import logging
import time
import urllib.error
import urllib.request

import msgpack
import pytest
from pydrake.geometry import Meshcat, MeshcatParams
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from systems.teleop_auth import TeleopAccess, new_token
from systems.teleop_proxy import TeleopProxy

TOKEN = "t" * 32
ACCESS = TeleopAccess(port=4321, token=TOKEN)
OWN = {"Host": "127.0.0.1:4321", "Origin": "http://127.0.0.1:4321"}
F, N = http.HTTPStatus.FORBIDDEN, http.HTTPStatus.NOT_FOUND


@pytest.mark.parametrize("path, headers, websocket, expected", [
    (f"/?token={TOKEN}", OWN, True, None),
    (f"/?token={TOKEN}&reconnect_ms=500", {"Host": "localhost:4321",
                                           "Origin": "http://localhost:4321"}, True, None),
    (f"/?token={TOKEN}", {**OWN, "Origin": "http://evil.example.com"}, True, F),
    (f"/?token={TOKEN}", {**OWN, "Origin": "http://127.0.0.1:9999"}, True, F),
    (f"/?token={TOKEN}", {"Host": OWN["Host"]}, True, F),
    ("/", OWN, True, F),
    ("/?token=" + "u" * 32, OWN, True, F),
    (f"/?token={TOKEN}&token={TOKEN}", OWN, True, F),
    (f"/?token={TOKEN}", {**OWN, "Host": "evil.example.com:4321"}, True, F),
    (f"/?token={TOKEN}", {}, False, F),
    (f"/?token={TOKEN}", {"Host": OWN["Host"]}, False, None),
    (f"/meshcat.html?token={TOKEN}", {"Host": OWN["Host"]}, False, None),
    ("/", {"Host": OWN["Host"]}, False, F),
    ("/download", {"Host": OWN["Host"]}, False, F),
    ("/cas-v1/" + "a" * 64, {"Host": OWN["Host"]}, False, None),
    ("/favicon.ico", {"Host": OWN["Host"]}, False, None),
    ("/cas-v1/../secret", {"Host": OWN["Host"]}, False, N),
    ("/nope", {"Host": OWN["Host"]}, False, N),
], ids=["own-page", "localhost-alias", "foreign-origin", "other-port-origin", "no-origin",
        "no-token", "wrong-token", "two-tokens", "foreign-host", "no-host", "page", "page-alias",
        "page-no-token", "download-no-token", "asset", "icon", "asset-traversal", "unknown"])
def test_access_rules(path, headers, websocket, expected):
    refusal = ACCESS.refusal(path, headers, websocket=websocket)
    assert (refusal.status if refusal else None) == expected
    if refusal is not None:
        assert TOKEN not in refusal.reason


def test_access_arguments_and_url():
    assert ACCESS.url == f"http://127.0.0.1:4321/?token={TOKEN}"
    assert len(new_token()) >= 32 and new_token() != new_token()
    with pytest.raises(ValueError, match="port"):
        TeleopAccess(port=0, token=TOKEN)
    with pytest.raises(ValueError, match="token"):
        TeleopAccess(port=80, token="short")


@pytest.fixture(scope="module")
def proxied():
    meshcat = Meshcat(MeshcatParams(host="localhost"))
    proxy = TeleopProxy(meshcat)
    proxy.controls.AddButton("Go (KeyG)", "KeyG")
    yield meshcat, proxy
    proxy.close()


def _click(ws, name="Go (KeyG)"):
    ws.send(msgpack.packb({"type": "button", "name": name}))


def _wait(condition, what, timeout=10.0):
    end = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < end, f"timed out waiting for {what}"
        time.sleep(0.02)


def test_the_proxy_refuses_and_logs_foreign_and_tokenless_clients(proxied, caplog):
    meshcat, proxy = proxied
    ws_url, origin = proxy.url.replace("http://", "ws://"), proxy.url.split("/?")[0]
    caplog.set_level(logging.WARNING, logger="systems.teleop_proxy")
    for url, sent_origin in ((ws_url, "http://evil.example.com"), (ws_url.split("?")[0], origin),
                             (ws_url, None)):
        with pytest.raises(InvalidStatus) as refused:
            with connect(url, origin=sent_origin, open_timeout=10) as ws:
                _click(ws)
        assert refused.value.response.status_code == 403
    logged = caplog.text
    assert "foreign Origin 'http://evil.example.com'" in logged
    assert "without this run's token" in logged and "without an Origin header" in logged
    assert proxy.access.token not in logged
    with pytest.raises(urllib.error.HTTPError) as page:
        urllib.request.urlopen(proxy.url.split("?")[0], timeout=10)
    assert page.value.code == 403
    assert proxy.controls.GetButtonClicks("Go (KeyG)") == 0


def test_the_own_page_is_served_and_its_clicks_count(proxied):
    meshcat, proxy = proxied
    with urllib.request.urlopen(proxy.url, timeout=10) as r:
        assert r.status == 200 and b"MeshCat" in r.read()
        assert r.headers["X-Frame-Options"] == "DENY"
    before = proxy.controls.GetButtonClicks("Go (KeyG)")
    with connect(proxy.url.replace("http://", "ws://"), origin=proxy.url.split("/?")[0],
                 max_size=None, open_timeout=10) as ws:
        _wait(lambda: proxy.num_sessions == 1, "the session to open")
        _click(ws)
        _click(ws, "no such button")
        ws.send(b"\xc1 not msgpack")  # dropped (it would stop Drake's Meshcat thread)
        ws.send("text")
        _wait(lambda: proxy.controls.GetButtonClicks("Go (KeyG)") == before + 1, "the click")
    _wait(lambda: proxy.num_sessions == 0, "the session to close")
    meshcat.AddButton("still alive")  # raises if Meshcat's thread stopped
    meshcat.DeleteButton("still alive")
    proxy.controls.AddButton("Go (KeyG)", "KeyG")  # re-adding resets the count, as Meshcat's
    assert proxy.controls.GetButtonClicks("Go (KeyG)") == 0


def test_clicks_on_meshcats_own_port_are_ignored_and_logged(proxied, caplog):
    meshcat, proxy = proxied
    caplog.set_level(logging.WARNING, logger="systems.teleop_proxy")
    before = proxy.controls.GetButtonClicks("Go (KeyG)")
    with connect(meshcat.web_url().replace("http://", "ws://") + "/", max_size=None,
                 open_timeout=10) as ws:
        _wait(lambda: meshcat.GetNumActiveConnections() >= 1, "the direct connection")
        _click(ws)
        _wait(lambda: meshcat.GetButtonClicks("Go (KeyG)") >= 1, "Drake to count the click")
        assert proxy.check_direct_connections() == 1
    assert proxy.controls.GetButtonClicks("Go (KeyG)") == before
    assert "connected to Meshcat's own port" in caplog.text


def test_deleted_buttons_have_no_clicks(proxied):
    meshcat, proxy = proxied
    proxy.controls.AddButton("Stop")
    assert proxy.controls.GetButtonClicks("Stop") == 0
    proxy.controls.DeleteButton("Stop")
    with pytest.raises(RuntimeError, match="Stop"):
        proxy.controls.GetButtonClicks("Stop")
