"""TeleopProxy: the teleop's page and websocket behind a loopback proxy that admits only the page
the run printed, and AuthorisedControls, the Meshcat whose button clicks are only that page's.

Why: Drake's Meshcat accepts every websocket client, whatever its ``Origin``, and counts every
button click it is sent; so any local process, or any web page open in the operator's browser,
could press the teleop's buttons and drive the robots. Meshcat cannot check a client itself.

How it works:

* :class:`TeleopProxy` listens on ``127.0.0.1`` (a free port) in a thread of its own (an asyncio
  loop; Drake is never called from it). It serves Meshcat's page, fetched from Drake's own
  loopback server, and relays websockets to Drake's, admitting a request only under the rules of
  :class:`systems.teleop_auth.TeleopAccess` (the proxy's ``Host``, the proxy's ``Origin`` for a
  websocket, the run's random token in the URL). Every other request is refused (HTTP 403 or
  404), logged as a warning on the ``systems.teleop_proxy`` logger and kept in
  :attr:`TeleopProxy.refused` (the latest :data:`MAX_REFUSED`). At most :data:`MAX_SESSIONS`
  websockets are open at once; every loop ends when its connection closes.
* The proxy counts the button clicks (Meshcat's ``{"type": "button", "name": ...}`` messages)
  arriving on the websockets it admitted (and drops what is not a msgpack map: undecodable bytes
  would stop Drake's Meshcat thread); :class:`AuthorisedControls` (what the
  :class:`systems.teleop.MeshcatTeleop` and the teleop script read keys from) answers
  ``GetButtonClicks`` from these counts only, and passes everything else to the Meshcat. A
  client that connects to Drake's port directly still sees the scene, but its clicks reach
  Drake's own counts, which nothing reads; :meth:`TeleopProxy.check_direct_connections` logs such
  clients.

Usage (from the thread that made the Meshcat)::

    proxy = TeleopProxy(meshcat)
    print(proxy.url)                      # http://127.0.0.1:<port>/?token=<token>
    teleop = MeshcatTeleop(proxy.controls, ...)
    ...
    proxy.close()
"""

from __future__ import annotations

import asyncio
import collections
import http
import logging
import threading
import urllib.error
import urllib.request
from urllib.parse import urlsplit

import msgpack
from websockets.asyncio.client import connect
from websockets.asyncio.server import serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed, WebSocketException
from websockets.http11 import Response

from systems.teleop_auth import Refusal, TeleopAccess, new_token

LOG = logging.getLogger(__name__)
MAX_SESSIONS = 4  # websockets open at once through the proxy
MAX_REFUSED = 64  # refusals kept in TeleopProxy.refused
START_TIMEOUT_S = 10.0  # for the proxy to listen, and to connect to Drake's websocket
FETCH_TIMEOUT_S = 30.0  # for a page or asset from Drake's HTTP server
_PAGE_HEADERS = [("Cache-Control", "no-store"), ("Referrer-Policy", "no-referrer"),
                 ("X-Frame-Options", "DENY")]  # (no nosniff: Drake sends its script untyped)

# A client that does not answer the closing handshake is dropped after this (s): stopping the
# proxy waits for its connections at most this long.
CLOSE_TIMEOUT_S = 1.0


class TeleopProxy:
    """The loopback proxy in front of ``meshcat`` (see the module docstring).

    Args:
        meshcat: the Drake Meshcat (bound to localhost) whose page and websocket are proxied.
        token: the run's token (default: a new random one).
    """

    def __init__(self, meshcat, *, token: str | None = None):
        upstream = urlsplit(meshcat.web_url())
        self._http_upstream = f"http://{upstream.netloc}"
        self._ws_upstream = f"ws://{upstream.netloc}/"
        self._meshcat = meshcat
        self._token = token or new_token()
        self._lock = threading.Lock()
        self._clicks: dict[str, int] = {}  # button name -> clicks of admitted pages
        self._sessions = 0
        self._direct_seen = 0
        self.refused: collections.deque = collections.deque(maxlen=MAX_REFUSED)
        self.access: TeleopAccess | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="teleop-proxy", daemon=True)
        self._thread.start()
        if not self._ready.wait(START_TIMEOUT_S) or self._error is not None:
            raise RuntimeError(f"TeleopProxy did not start: {self._error!r}")
        self.controls = AuthorisedControls(meshcat, self)

    # ---- what the teleop reads -----------------------------------------------------------------
    @property
    def url(self) -> str:
        """The URL to open: the only one that gets the page (it carries the token)."""
        return self.access.url

    @property
    def num_sessions(self) -> int:
        """Websockets of admitted pages open now."""
        with self._lock:
            return self._sessions

    def clicks(self, name: str) -> int:
        """Clicks of button ``name`` from admitted pages since it was added."""
        with self._lock:
            if name not in self._clicks:
                raise RuntimeError(f"Meshcat does not have any button named {name!r}")
            return self._clicks[name]

    def track_button(self, name: str, present: bool) -> None:
        """Starts counting button ``name`` from zero (``present``), or stops counting it."""
        with self._lock:
            if present:
                self._clicks[name] = 0
            else:
                self._clicks.pop(name, None)

    def check_direct_connections(self) -> int:
        """Clients connected to Drake's Meshcat without the proxy (their clicks are ignored);
        logs a warning when their number grows. Call from the thread that made the Meshcat."""
        direct = max(0, self._meshcat.GetNumActiveConnections() - self.num_sessions)
        if direct > self._direct_seen:
            LOG.warning("teleop: %d client(s) connected to Meshcat's own port (%s), not through "
                        "the teleop's page; their clicks are ignored", direct,
                        self._http_upstream)
        self._direct_seen = direct
        return direct

    def close(self) -> None:
        """Stops the proxy (its open websockets are closed)."""
        if self._loop is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._stop.set)
            self._thread.join(START_TIMEOUT_S)

    # ---- the server (on the proxy's thread) ----------------------------------------------------
    def _run(self) -> None:
        try:
            asyncio.run(self._main())
        except BaseException as e:  # noqa: BLE001 (reported to the constructor)
            self._error = e
            self._ready.set()

    async def _main(self) -> None:
        self._loop, self._stop = asyncio.get_running_loop(), asyncio.Event()
        async with serve(self._session, "127.0.0.1", 0, process_request=self._process_request,
                         compression=None, ping_interval=None, open_timeout=START_TIMEOUT_S,
                         close_timeout=CLOSE_TIMEOUT_S) as server:
            port = server.sockets[0].getsockname()[1]
            self.access = TeleopAccess(port=port, token=self._token)
            self._ready.set()
            await self._stop.wait()

    def _refuse(self, connection, request, refusal):
        peer = "%s:%s" % connection.remote_address[:2]
        what = f"{'websocket' if _is_upgrade(request) else 'GET'} {urlsplit(request.path).path}"
        origin = request.headers.get("Origin")
        LOG.warning("teleop: refused %s from %s (Origin %r): %s", what, peer, origin,
                    refusal.reason)
        self.refused.append({"request": what, "peer": peer, "origin": origin,
                             "reason": refusal.reason})
        return connection.respond(refusal.status, refusal.reason + "\n")

    async def _process_request(self, connection, request):
        websocket = _is_upgrade(request)
        refusal = self.access.refusal(request.path, request.headers, websocket=websocket)
        if refusal is None and websocket and self.num_sessions >= MAX_SESSIONS:
            refusal = _busy()
        if refusal is not None:
            return self._refuse(connection, request, refusal)
        if websocket:
            return None  # the handshake goes on: _session relays it
        path = urlsplit(request.path).path
        status, content_type, body = await asyncio.to_thread(self._fetch, path)
        headers = Headers([("Content-Type", content_type), ("Content-Length", str(len(body))),
                           *_PAGE_HEADERS])
        return Response(status, http.HTTPStatus(status).phrase, headers, body)

    def _fetch(self, path: str) -> tuple[int, str, bytes]:
        """Drake's answer to GET ``path`` (on the loopback)."""
        try:
            with urllib.request.urlopen(self._http_upstream + path,
                                        timeout=FETCH_TIMEOUT_S) as r:
                return r.status, r.headers.get("Content-Type", "application/octet-stream"), \
                    r.read()
        except urllib.error.HTTPError as e:
            return e.code, "text/plain", b""
        except OSError as e:
            return 502, "text/plain", f"Meshcat did not answer: {e}\n".encode()

    async def _session(self, client) -> None:
        with self._lock:
            self._sessions += 1
        try:
            async with connect(self._ws_upstream, max_size=None, compression=None,
                               ping_interval=None, open_timeout=START_TIMEOUT_S) as upstream:
                pumps = {asyncio.create_task(self._pump(upstream, client, from_page=False)),
                         asyncio.create_task(self._pump(client, upstream, from_page=True))}
                _, pending = await asyncio.wait(pumps, return_when=asyncio.FIRST_COMPLETED)
                for task in pending:
                    task.cancel()
        except (OSError, TimeoutError, WebSocketException) as e:
            LOG.warning("teleop: could not relay to Meshcat at %s: %s", self._ws_upstream, e)
        finally:
            with self._lock:
                self._sessions -= 1

    async def _pump(self, source, sink, *, from_page: bool) -> None:
        """Forwards ``source``'s messages to ``sink`` until either closes; ``from_page``: the
        page's messages, checked and their button clicks counted (:meth:`_admit`)."""
        try:
            async for message in source:
                if not from_page or self._admit(message):
                    await sink.send(message)
        except ConnectionClosed:
            pass

    def _admit(self, message) -> bool:
        """Counts a button click; False for what is not a Meshcat message (a msgpack map), which
        is dropped: an undecodable one stops Drake's Meshcat thread."""
        try:
            data = msgpack.unpackb(message, raw=False) if isinstance(message, bytes) else None
        except (ValueError, msgpack.UnpackException):
            data = None
        if not isinstance(data, dict):
            LOG.warning("teleop: dropped a websocket message that is not a Meshcat message")
            return False
        if data.get("type") == "button":
            name = data.get("name")
            with self._lock:
                if isinstance(name, str) and name in self._clicks:
                    self._clicks[name] += 1
        return True


class AuthorisedControls:
    """``meshcat`` as the teleop sees it: buttons are added to (and deleted from) the Meshcat,
    their clicks counted by ``proxy`` from admitted pages only; every other method (drawing,
    camera) is the Meshcat's own."""

    def __init__(self, meshcat, proxy: TeleopProxy):
        self._meshcat, self._proxy = meshcat, proxy

    def AddButton(self, name: str, keycode: str = "") -> None:
        """Adds (or re-adds, with its count reset to zero) a button."""
        self._meshcat.AddButton(name, keycode)
        self._proxy.track_button(name, present=True)

    def DeleteButton(self, name: str) -> None:
        self._meshcat.DeleteButton(name)
        self._proxy.track_button(name, present=False)

    def GetButtonClicks(self, name: str) -> int:
        return self._proxy.clicks(name)

    def __getattr__(self, name):
        return getattr(self._meshcat, name)


def _is_upgrade(request) -> bool:
    return request.headers.get("Upgrade", "").lower() == "websocket"


def _busy() -> Refusal:
    return Refusal(http.HTTPStatus.SERVICE_UNAVAILABLE,
                   f"already {MAX_SESSIONS} teleop pages open")


__all__ = ["AuthorisedControls", "MAX_SESSIONS", "TeleopProxy"]
