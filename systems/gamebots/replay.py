"""Recording a Gamebots session and replaying it, for deterministic reruns.

The server consumes client input only at its periodic pump (simulated times ``k * period``), so
a session is fully described by what each pump received: :class:`RecordingLink` wraps a live
link (normally :class:`systems.gamebots.server.GamebotsListener`) and writes every event it
returns with the simulated time of the pump, as JSON lines ``{"t": ..., "kind": ..., "client":
..., "text": ...}``. :class:`ReplayLink` feeds such a log back, each event at the pump of its
time, and keeps what the server sent in :attr:`ReplayLink.sent`; the same log gives the same
trajectories, bit for bit, whatever the wall clock did during the recording.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable

from systems.gamebots.server import LinkEvent

# Events are matched to a pump within this much simulated time (in s).
TIME_TOLERANCE = 1e-6


def event_record(time: float, event: LinkEvent) -> dict:
    """One log entry."""
    return {"t": float(time), "kind": event.kind, "client": int(event.client),
            "text": event.text}


def load_log(path: str | os.PathLike) -> list[dict]:
    """The entries of a JSON-lines session log."""
    with open(path, encoding="utf-8") as f:
        return [json.loads(line) for line in f if line.strip()]


class RecordingLink:
    """A link that passes everything through to ``link`` and logs the events it returns.

    Args:
        link: the live link.
        path: a JSON-lines file to write (appended line by line, flushed), or None to keep the
            log in :attr:`entries` only.
    """

    def __init__(self, link, path: str | os.PathLike | None = None):
        self._link = link
        self.entries: list[dict] = []
        self._file = open(path, "w", encoding="utf-8") if path is not None else None

    def poll(self, time: float) -> list[LinkEvent]:
        events = self._link.poll(time)
        for event in events:
            entry = event_record(time, event)
            self.entries.append(entry)
            if self._file is not None:
                self._file.write(json.dumps(entry) + "\n")
        if events and self._file is not None:
            self._file.flush()
        return events

    def send(self, client: int, text: str) -> None:
        self._link.send(client, text)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
        self._link.close()

    @property
    def address(self):
        return self._link.address


class ReplayLink:
    """A link that plays back a session log; what the server sends goes to :attr:`sent` as
    ``(client, text)``."""

    def __init__(self, entries: Iterable[dict]):
        self._entries = sorted(entries, key=lambda e: e["t"])
        self._next = 0
        self.sent: list[tuple[int, str]] = []

    def poll(self, time: float) -> list[LinkEvent]:
        out = []
        while self._next < len(self._entries) and \
                self._entries[self._next]["t"] <= time + TIME_TOLERANCE:
            e = self._entries[self._next]
            out.append(LinkEvent(e["kind"], int(e["client"]), e.get("text", "")))
            self._next += 1
        return out

    def send(self, client: int, text: str) -> None:
        self.sent.append((client, text))

    @property
    def done(self) -> bool:
        """Whether every logged event has been delivered."""
        return self._next >= len(self._entries)

    def close(self) -> None:
        pass


__all__ = ["RecordingLink", "ReplayLink", "event_record", "load_log"]
