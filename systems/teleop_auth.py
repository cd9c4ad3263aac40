"""TeleopAccess: who may load the teleop's page and open its websocket (the rules of
:class:`systems.teleop_proxy.TeleopProxy`, without any networking, so they are tested alone).

A teleop run makes one random token (:func:`new_token`, 192 bits) and prints one URL,
``http://127.0.0.1:<port>/?token=<token>`` (:attr:`TeleopAccess.url`). Meshcat's page opens its
websocket on its own URL (``ws://127.0.0.1:<port>/?token=<token>``), so the page carries the
token both when it is loaded and when it connects. The rules, checked on every request:

* ``Host`` must be the proxy's own (``127.0.0.1:<port>`` or ``localhost:<port>``): a page of
  another site whose name resolves to 127.0.0.1 (DNS rebinding) is refused;
* a websocket must send an ``Origin`` that is the proxy's own (``http://127.0.0.1:<port>`` or
  ``http://localhost:<port>``): a page of any other site open in the same browser is refused,
  and so is a client that sends no ``Origin``; and it must carry the token;
* a page (``/``, ``/index.html``, ``/meshcat.html``, Meshcat's ``/download``) needs the token;
* Meshcat's content-addressed assets (``/cas-v1/<sha256>``: its script, meshes) and the icon
  are served to anyone on loopback: they are public code and geometry, and do nothing;
* anything else is not found.

The token is compared in constant time; refusals name the rule that failed and never echo the
token.
"""

from __future__ import annotations

import dataclasses
import hmac
import http
import re
import secrets
from urllib.parse import parse_qs, urlsplit

PAGES = ("/", "/index.html", "/meshcat.html", "/download")
PUBLIC_ASSET = re.compile(r"^/(favicon\.ico|cas-v1/[0-9a-f]{64})$")
TOKEN_PARAMETER = "token"


def new_token() -> str:
    """A random token (URL-safe, 32 characters)."""
    return secrets.token_urlsafe(24)


@dataclasses.dataclass(frozen=True)
class Refusal:
    """Why a request was refused, and the HTTP status it gets."""

    status: http.HTTPStatus
    reason: str


@dataclasses.dataclass(frozen=True)
class TeleopAccess:
    """The access rules of one teleop run (see the module docstring).

    Args:
        port: the proxy's loopback port.
        token: the run's token (:func:`new_token`).
    """

    port: int
    token: str

    def __post_init__(self):
        if not 0 < self.port < 65536:
            raise ValueError(f"TeleopAccess: port must be 1..65535, got {self.port!r}")
        if len(self.token) < 16:
            raise ValueError("TeleopAccess: the token must have at least 16 characters")

    @property
    def url(self) -> str:
        """The URL to open (the only one that gets the page)."""
        return f"http://127.0.0.1:{self.port}/?{TOKEN_PARAMETER}={self.token}"

    @property
    def hosts(self) -> tuple[str, ...]:
        return (f"127.0.0.1:{self.port}", f"localhost:{self.port}")

    @property
    def origins(self) -> tuple[str, ...]:
        return tuple(f"http://{host}" for host in self.hosts)

    def _has_token(self, query: str) -> bool:
        values = parse_qs(query).get(TOKEN_PARAMETER, [])
        return len(values) == 1 and hmac.compare_digest(values[0].encode(), self.token.encode())

    def refusal(self, path: str, headers, *, websocket: bool) -> Refusal | None:
        """None if the request (its ``path`` with query, and ``headers``: a mapping with
        ``get``) is allowed, else why not. ``websocket``: the request asks for an upgrade."""
        forbidden = http.HTTPStatus.FORBIDDEN
        host = headers.get("Host")
        if host not in self.hosts:
            return Refusal(forbidden, f"Host {host!r} is not this teleop's ({self.hosts[0]})")
        split = urlsplit(path)
        if websocket:
            origin = headers.get("Origin")
            if origin is None:
                return Refusal(forbidden, "websocket without an Origin header")
            if origin not in self.origins:
                return Refusal(forbidden, f"websocket from a foreign Origin {origin!r}")
            if not self._has_token(split.query):
                return Refusal(forbidden, "websocket without this run's token")
            return None
        if PUBLIC_ASSET.match(split.path):
            return None
        if split.path not in PAGES:
            return Refusal(http.HTTPStatus.NOT_FOUND, f"no page {split.path!r}")
        if not self._has_token(split.query):
            return Refusal(forbidden, "page requested without this run's token (open the URL "
                                      "the teleop printed)")
        return None


__all__ = ["PAGES", "PUBLIC_ASSET", "Refusal", "TeleopAccess", "new_token"]
