"""LockstepLink: the server's simulated time advances only as fast as its lockstep clients.

Our extension of the Gamebots protocol (USARSim has no such thing; see
``docs/usarsim_protocol.md``, "Lockstep"). A USARSim server runs in wall-clock time, so what a
client sees depends on how fast both ends run; for a reproducible mission (the same commands at
the same simulated times, the same trajectories) a client can instead hold the server's clock.

A client opts in by sending ``SYNC`` (any ``{Time}``, usually with its INIT). From then on, at
every pump of simulated time ``t`` the server, having sent every message stamped up to ``t``,
sends that client ``SYNC {Time t}`` and waits until the client answers ``SYNC {Time t}``; the
commands the client sent before its answer are applied at that pump. Before its first pump a
lockstep server waits for its first ``first_clients`` clients to opt in (as many as the team
has robots), so a session starts at the same simulated time whenever the clients connect, and
every robot spawns at the same pump whichever opt-in the server reads first. Clients that never
send ``SYNC`` are served as usual (they do not hold the clock).

:class:`LockstepLink` wraps a live link (a :class:`systems.gamebots.server.GamebotsListener`,
whose ``wait_readable`` it blocks on) and offers the same interface (``poll(time)``, ``send``,
``close``, ``address``); the ``SYNC`` lines it consumes never reach the session, so a recording
of the wrapped link (:class:`systems.gamebots.replay.RecordingLink` around this one) replays
without it. A client that does not answer within ``timeout`` seconds of wall clock leaves
lockstep (the server goes on without it; a message on stderr says so).
"""

from __future__ import annotations

import sys
import time as wallclock

from systems.gamebots.protocol import TIME_DECIMALS, fmt, message
from systems.gamebots.server import CLOSE, LINE, LinkEvent

SYNC = "SYNC"


def is_sync(text: str) -> bool:
    """Whether a client line is a ``SYNC`` command (any case, any arguments)."""
    head = text.strip().split(" ", 1)[0].split("{", 1)[0]
    return head.upper() == SYNC


def sync_message(time: float) -> str:
    """The server's ``SYNC {Time t}`` line (CRLF-terminated)."""
    return message(SYNC, [("Time", fmt(time, TIME_DECIMALS))])


class LockstepLink:
    """A link whose ``poll`` waits for every lockstep client's ``SYNC`` answer.

    Args:
        link: the live link (``poll``, ``send``, ``close``, ``address``, ``wait_readable``).
        first_clients: before the first pump returns, wait until this many clients opted in
            (0: do not wait).
        timeout: the longest wait for one client's answer (in s of wall clock).
    """

    def __init__(self, link, *, first_clients: int = 1, timeout: float = 120.0):
        self._link, self._first, self._timeout = link, int(first_clients), float(timeout)
        self._synced: set[int] = set()  # clients in lockstep
        self._owed: set[int] = set()  # clients whose answer to the last SYNC is due

    @property
    def address(self):
        return self._link.address

    @property
    def synced(self) -> list[int]:
        """The clients in lockstep now."""
        return sorted(self._synced)

    def send(self, client: int, text: str) -> None:
        self._link.send(client, text)

    def close(self) -> None:
        self._link.close()

    def poll(self, time: float) -> list[LinkEvent]:
        """Sends ``SYNC {Time time}`` to the lockstep clients, then returns every event up to
        each one's answer (waiting for them; the first pump also waits for the first
        ``first_clients`` opt-ins)."""
        for client in sorted(self._synced):
            self._link.send(client, sync_message(time))
        self._owed = set(self._synced)
        events = self._take(self._link.poll(time))
        deadline = wallclock.monotonic() + self._timeout
        while self._owed or len(self._synced) < self._first:
            left = deadline - wallclock.monotonic()
            if left <= 0:
                for client in sorted(self._owed):
                    print(f"lockstep: client {client} did not answer SYNC {time:.3f} within "
                          f"{self._timeout:g} s; it no longer holds the clock", file=sys.stderr)
                self._synced -= self._owed
                self._owed = set()
                if len(self._synced) < self._first:
                    deadline = wallclock.monotonic() + self._timeout  # still waiting for them
                continue
            self._link.wait_readable(min(left, 1.0))
            events += self._take(self._link.poll(time))
        self._first = 0
        return events

    def _take(self, events) -> list[LinkEvent]:
        """``events`` without the SYNC lines, which it books (opt-ins and answers)."""
        out = []
        for event in events:
            if event.kind == LINE and is_sync(event.text):
                if event.client in self._synced:
                    self._owed.discard(event.client)
                else:
                    self._synced.add(event.client)  # opted in: held from the next pump
                continue
            if event.kind == CLOSE:
                self._synced.discard(event.client)
                self._owed.discard(event.client)
            out.append(event)
        return out


__all__ = ["LockstepLink", "SYNC", "is_sync", "sync_message"]
