"""GamebotsListener: the Gamebots server's TCP socket, on the loopback interface only.

A non-blocking listener that the diagram's :class:`systems.gamebots.system.GamebotsServer` pumps
from its periodic event: :meth:`GamebotsListener.poll` accepts waiting connections, reads what
every client sent and returns :class:`LinkEvent` s (``connect``, ``line``, ``overlong``,
``close``); :meth:`GamebotsListener.send` queues text for a client and writes what the socket
takes now (a poll writes what is left). Nothing blocks and every loop is bounded (clients,
bytes per poll). Replies go out at once (no Nagle delay, see :mod:`systems.gamebots.tcp`);
:meth:`GamebotsListener.undelivered` says how much output has not reached the clients yet, for a
caller (a test) that waits until every reply is in its client's socket.

Bounds, per client:

* a line longer than ``max_line`` bytes is dropped as it arrives (the buffer never holds more);
  one ``overlong`` event reports it, and reading resumes after its line end;
* at most ``max_read_per_poll`` bytes are read per poll (the rest waits in the kernel);
* output not yet taken by the socket is capped at ``max_pending_output`` bytes: a client that
  stops reading is disconnected (a ``close`` event), the others are not affected.

The same interface (``poll(time)``, ``send(client, text)``, ``close()``) is offered by
:class:`systems.gamebots.replay.ReplayLink`, which replays a recorded session instead.
"""

from __future__ import annotations

import dataclasses
import errno
import ipaddress
import select
import socket

from systems.gamebots.tcp import no_delay, unacknowledged

LOOPBACK_HOSTS = ("127.0.0.1", "localhost")
CONNECT, LINE, OVERLONG, CLOSE = "connect", "line", "overlong", "close"


@dataclasses.dataclass(frozen=True)
class LinkEvent:
    """Something a client did: ``kind`` is connect, line (``text`` without its line end),
    overlong (a line over the length bound was dropped) or close (``text`` says why)."""

    kind: str
    client: int
    text: str = ""


@dataclasses.dataclass
class _Client:
    sock: socket.socket
    inbox: bytearray = dataclasses.field(default_factory=bytearray)
    outbox: bytearray = dataclasses.field(default_factory=bytearray)
    discarding: bool = False  # inside a line that went over the bound


class GamebotsListener:
    """The loopback TCP listener of the Gamebots server.

    Args:
        port: the TCP port (USARSim's 3000 by default; 0 picks a free one, see ``address``).
        host: ``127.0.0.1`` (or ``localhost``); any other interface is refused (ValueError).
        max_line: the longest line accepted (in bytes, line end excluded).
        max_pending_output: the most unsent bytes kept for one client before it is dropped.
        max_clients: connections accepted at once; further ones are closed on accept.
        max_read_per_poll: bytes read from one client per poll.
    """

    def __init__(self, port: int = 3000, *, host: str = "127.0.0.1", max_line: int = 8192,
                 max_pending_output: int = 4 << 20, max_clients: int = 16,
                 max_read_per_poll: int = 1 << 18):
        if host not in LOOPBACK_HOSTS:
            raise ValueError(f"GamebotsListener listens on loopback only; host must be one of "
                             f"{', '.join(LOOPBACK_HOSTS)}, got {host!r}")
        for name, value in (("max_line", max_line), ("max_pending_output", max_pending_output),
                            ("max_clients", max_clients),
                            ("max_read_per_poll", max_read_per_poll)):
            if int(value) != value or value < 1:
                raise ValueError(f"GamebotsListener: {name} must be a positive integer, "
                                 f"got {value!r}")
        self._max_line, self._max_out = int(max_line), int(max_pending_output)
        self._max_clients, self._max_read = int(max_clients), int(max_read_per_poll)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._sock.bind(("127.0.0.1", int(port)))
        self._sock.listen(8)
        self._sock.setblocking(False)
        self._clients: dict[int, _Client] = {}
        self._pending: list[LinkEvent] = []  # closes found while sending, reported next poll
        self._next_id = 1

    @property
    def address(self) -> tuple[str, int]:
        """(host, port) the listener is bound to."""
        host, port = self._sock.getsockname()[:2]
        return host, port

    @property
    def clients(self) -> list[int]:
        return sorted(self._clients)

    def poll(self, time: float | None = None) -> list[LinkEvent]:
        """Accepts waiting connections, writes output still queued and reads every client;
        returns the events in order. ``time`` is ignored (the replay link uses it)."""
        for client, c in list(self._clients.items()):
            if c.outbox:
                self._flush(client, c)
        events, self._pending = self._pending, []
        for _ in range(self._max_clients + 8):  # bounded: a few accepts per poll
            try:
                sock, peer = self._sock.accept()
            except (BlockingIOError, InterruptedError):
                break
            if not ipaddress.ip_address(peer[0]).is_loopback or \
                    len(self._clients) >= self._max_clients:
                sock.close()
                continue
            sock.setblocking(False)
            no_delay(sock)
            client = self._next_id
            self._next_id += 1
            self._clients[client] = _Client(sock)
            events.append(LinkEvent(CONNECT, client))
        for client in sorted(self._clients):
            events.extend(self._read(client))
        return events

    def _read(self, client: int) -> list[LinkEvent]:
        c = self._clients[client]
        events, read = [], 0
        while read < self._max_read:
            try:
                chunk = c.sock.recv(min(65536, self._max_read - read))
            except (BlockingIOError, InterruptedError):
                break
            except OSError as e:
                events.append(self._drop(client, f"read failed: {errno.errorcode.get(e.errno, e)}"))
                return events
            if not chunk:
                events.append(self._drop(client, "closed by the client"))
                return events
            read += len(chunk)
            events.extend(self._split(client, c, chunk))
        return events

    def _split(self, client: int, c: _Client, chunk: bytes) -> list[LinkEvent]:
        events = []
        while chunk:
            end = chunk.find(b"\n")
            part, chunk = (chunk, b"") if end < 0 else (chunk[:end], chunk[end + 1:])
            if not c.discarding:
                c.inbox += part
                if len(c.inbox.rstrip(b"\r")) > self._max_line:
                    c.inbox.clear()
                    c.discarding = True
                    events.append(LinkEvent(OVERLONG, client))
            if end >= 0:
                if not c.discarding:
                    text = bytes(c.inbox).rstrip(b"\r").decode("utf-8", errors="replace")
                    events.append(LinkEvent(LINE, client, text))
                c.inbox.clear()
                c.discarding = False
        return events

    def send(self, client: int, text: str) -> None:
        """Queues ``text`` for ``client`` and writes what the socket takes now; a client over
        its output bound is dropped (reported by the next poll). Unknown clients are ignored."""
        c = self._clients.get(client)
        if c is None:
            return
        c.outbox += text.encode("utf-8")
        self._flush(client, c)

    def _flush(self, client: int, c: _Client) -> None:
        while c.outbox:
            try:
                n = c.sock.send(c.outbox)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as e:
                self._pending.append(self._drop(
                    client, f"write failed: {errno.errorcode.get(e.errno, e)}"))
                return
            del c.outbox[:n]
        if len(c.outbox) > self._max_out:
            self._pending.append(self._drop(client, "not reading: output bound exceeded"))

    def wait_readable(self, timeout: float) -> None:
        """Blocks until a connection or client input is waiting, or ``timeout`` seconds of
        wall clock have passed (for a caller that waits on the clients, such as
        :class:`systems.gamebots.lockstep.LockstepLink`)."""
        socks = [self._sock] + [c.sock for c in self._clients.values()]
        select.select(socks, [], [], max(0.0, timeout))

    def undelivered(self) -> int:
        """The bytes sent to the connected clients that are not in their sockets yet: queued
        here, or written and not acknowledged by the client's TCP. 0 once every client's next
        read finds everything sent to it so far."""
        return sum(len(c.outbox) + unacknowledged(c.sock) for c in self._clients.values())

    def _drop(self, client: int, reason: str) -> LinkEvent:
        c = self._clients.pop(client)
        try:
            c.sock.close()
        except OSError:
            pass
        return LinkEvent(CLOSE, client, reason)

    def close(self) -> None:
        """Closes every client and the listening socket."""
        for client in list(self._clients):
            self._drop(client, "server shut down")
        self._sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


__all__ = ["CLOSE", "CONNECT", "GamebotsListener", "LINE", "LinkEvent", "OVERLONG"]
