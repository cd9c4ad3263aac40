"""GamebotsClient: a minimal blocking-free Gamebots client over TCP (tests, scripts).

Connect to a server's address, :meth:`GamebotsClient.send` command lines (CRLF is added), and
:meth:`GamebotsClient.receive` the complete lines that have arrived so far, parsed by
:func:`parse_message` into (kind, {key: value}). Nothing blocks: a test interleaves its sends and
receives with the simulator's steps. Lines go out at once (no Nagle delay); before a step,
:meth:`GamebotsClient.wait_sent` makes sure the server's next read finds what was sent, whatever
the machine's load (and :meth:`systems.gamebots.server.GamebotsListener.undelivered` does the
same for the replies).
"""

from __future__ import annotations

import socket
import time

from systems.gamebots.protocol import EOL, ProtocolError, parse_line
from systems.gamebots.tcp import in_flight, no_delay


def parse_message(line: str) -> tuple[str, dict]:
    """A server line as (kind, {key: value}); for repeated keys the first value is kept (the
    raw line has them all). A line that does not parse gives (kind, {})."""
    try:
        command = parse_line(line)
    except ProtocolError:
        return line.split(" ", 1)[0], {}
    values = {}
    for key, value in command.args:
        values.setdefault(key, value)
    return command.name, values


class GamebotsClient:
    """A client connection (non-blocking reads).

    Args:
        address: (host, port) of the server.
        timeout: the connect timeout (in s).
        keep_lines: keep every received line in :attr:`lines` (a long-running client that
            only reads :meth:`receive`'s return value turns it off).
    """

    def __init__(self, address, *, timeout: float = 5.0, keep_lines: bool = True):
        self._sock = socket.create_connection(address, timeout=timeout)
        self._sock.setblocking(False)
        no_delay(self._sock)
        self._buffer = b""
        self._keep = bool(keep_lines)
        self.lines: list[str] = []  # every complete line received, in order (keep_lines)
        self.closed = False  # the server closed the connection (seen by receive)

    def send(self, line: str) -> None:
        """Sends ``line`` followed by CRLF (or raw bytes as given)."""
        self.send_raw((line + EOL).encode("utf-8"))

    def send_raw(self, data: bytes) -> None:
        self._sock.setblocking(True)
        try:
            self._sock.sendall(data)
        finally:
            self._sock.setblocking(False)

    def wait_sent(self, timeout: float = 5.0) -> bool:
        """Waits (at most ``timeout`` s of wall clock) until everything sent so far is in the
        server's socket, where its next read finds it; only what the server's full receive
        buffer holds back (a bulk send) waits for the server to read. Returns whether it came
        (False after ``timeout``)."""
        end = time.monotonic() + timeout
        while in_flight(self._sock):
            if time.monotonic() >= end:
                return False
            time.sleep(0.0005)
        return True

    def receive(self) -> list[str]:
        """The complete lines that arrived since the last call (without CRLF)."""
        for _ in range(1000):  # bounded: at most 64 MB per call
            try:
                chunk = self._sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                self.closed = True
                break
            if not chunk:
                self.closed = True  # the server closed the connection
                break
            self._buffer += chunk
        *complete, self._buffer = self._buffer.split(b"\r\n")
        lines = [c.decode("utf-8") for c in complete]
        if self._keep:
            self.lines.extend(lines)
        return lines

    def messages(self, kind: str, type_: str | None = None) -> list[dict]:
        """Every received message of ``kind`` (and ``{Type type_}``) as {key: value}."""
        out = []
        for line in self.lines:
            k, values = parse_message(line)
            if k == kind and (type_ is None or values.get("Type") == type_):
                out.append(values)
        return out

    def fileno(self) -> int:
        """The socket's descriptor (so that ``select`` takes a client)."""
        return self._sock.fileno()

    def close(self) -> None:
        self._sock.close()


__all__ = ["GamebotsClient", "parse_message"]
