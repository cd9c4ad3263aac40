"""TCP settings and send-queue sizes of a Gamebots connection (the server's and a client's end).

Gamebots is a line protocol of small messages answered at once, so both ends turn Nagle's
algorithm off with :func:`no_delay`: otherwise a line written while an earlier one is still
unacknowledged is held until the peer's delayed ACK (tens of milliseconds of wall clock), and
whether it has arrived by the next simulator step depends on how fast the machine runs.

:func:`unacknowledged` and :func:`in_flight` read a socket's send queue (the Linux ioctls
``SIOCOUTQ`` and ``SIOCOUTQNSD``) so that a caller can wait until what it wrote is in the peer's
socket, where the peer's next read finds it. Where the ioctls are not available they give 0
(the caller does not wait).
"""

from __future__ import annotations

import fcntl
import socket
import struct
import termios

SIOCOUTQ = termios.TIOCOUTQ  # bytes written and not yet acknowledged by the peer
SIOCOUTQNSD = 0x894B  # linux/sockios.h: of those, the bytes not yet sent


def no_delay(sock: socket.socket) -> None:
    """Sends every write at once (TCP_NODELAY) instead of coalescing small ones."""
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)


def _queue_size(sock: socket.socket, request: int) -> int:
    try:
        return struct.unpack("i", fcntl.ioctl(sock.fileno(), request, b"\0" * 4))[0]
    except (OSError, ValueError):
        return 0


def unacknowledged(sock: socket.socket) -> int:
    """The bytes written to ``sock`` that the peer's TCP has not acknowledged (sent or not):
    0 once everything written is in the peer's receive buffer."""
    return max(0, _queue_size(sock, SIOCOUTQ))


def in_flight(sock: socket.socket) -> int:
    """The bytes sent on ``sock`` and not yet acknowledged. 0 once everything the kernel could
    send is in the peer's receive buffer; what stays unsent then waits for the peer to read
    (its receive window is full)."""
    return max(0, unacknowledged(sock) - _queue_size(sock, SIOCOUTQNSD))


__all__ = ["in_flight", "no_delay", "unacknowledged"]
