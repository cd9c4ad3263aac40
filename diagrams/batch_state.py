"""What a batch has done, kept in a state file beside its outputs: the memory behind
``--resume``, and the record of every failed mission with its error. Also ``--shard K/N``.

The state file (``DIR/batch_state.json``; ``DIR/batch_state.shardKofN.json`` for a shard) is
JSON::

    {"format_version": 1,
     "jobs": {"<fingerprint>": {"key": "world1/1-auto/s0", "status": "done", "result": {...},
                                "cpu_s": 51.2},
              "<fingerprint>": {"key": "...", "status": "failed", "kind": "timeout",
                                "error": "...", "traceback": "...", "attempts": 2}}}

A job's *fingerprint* (:func:`fingerprint`) is a hash of its arguments (its output folder left
out, so a moved folder still resumes; a shipped file counts by its bytes), so a resumed batch
reuses a result only for the very same job: a changed time limit or policy runs it again.
``key`` is the label the script gave it (for people); ``cpu_s`` the CPU seconds the mission
took on its worker (the same measure on every backend; ``scripts/batch_throughput.py`` sums it). A batch that does not resume starts a new
state file; one state file holds one batch (a script running two gives each its own name). :meth:`BatchState.save` writes it atomically, at most every
:data:`SAVE_EVERY_S` seconds unless forced (the end of a batch forces it).

:class:`Shard` ``K/N`` (``1 <= K <= N``) selects the jobs whose index ``i`` has
``i % N == K - 1``: the N shards partition any batch, each a spread of its worlds and seeds.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import time
from pathlib import Path
from typing import Sequence

from diagrams.shipped_file import ShippedFile
from fileio import write_text

STATE_VERSION = 1
STATE_FILE = "batch_state.json"
SAVE_EVERY_S = 2.0


@dataclasses.dataclass(frozen=True)
class Shard:
    """Shard ``index`` of ``count`` (1-based; ``Shard(1, 1)`` is the whole batch)."""

    index: int = 1
    count: int = 1

    @classmethod
    def parse(cls, text: str) -> "Shard":
        """``"K/N"`` -> Shard(K, N); an argparse type error unless ``1 <= K <= N``."""
        k, sep, n = text.partition("/")
        try:
            shard = cls(int(k), int(n)) if sep else None
        except ValueError:
            shard = None
        if shard is None or not 1 <= shard.index <= shard.count:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a shard K/N with 1 <= K <= N (e.g. 2/4)")
        return shard

    def selects(self, index: int) -> bool:
        return index % self.count == self.index - 1

    def state_file(self, folder: Path, name: str = STATE_FILE) -> Path:
        """This shard's state file ``name`` in ``folder``."""
        if self.count == 1:
            return Path(folder) / name
        stem, dot, ext = name.rpartition(".")
        return Path(folder) / f"{stem}.shard{self.index}of{self.count}{dot}{ext}"


def _plain(value):
    """``value`` with every shipped file replaced by its name and hash (for :func:`fingerprint`)."""
    if isinstance(value, ShippedFile):
        return f"ShippedFile({value.name!r}, sha256={value.sha256})"
    if isinstance(value, (list, tuple)):
        return type(value)(_plain(v) for v in value)
    return value


def fingerprint(args: Sequence, out_arg: int | None = None) -> str:
    """The hash naming a job (see the module docstring)."""
    kept = [_plain(a) for j, a in enumerate(args) if j != out_arg]
    return hashlib.sha256(repr(kept).encode()).hexdigest()[:24]


class BatchState:
    """The jobs of a state file (see the module docstring). ``path`` None keeps nothing (and
    resumes nothing); ``resume`` reads the file at ``path`` when there is one."""

    def __init__(self, path: Path | None, *, resume: bool = False):
        self.path = None if path is None else Path(path)
        self.jobs: dict[str, dict] = {}
        self._saved = 0.0
        if resume and self.path is not None and self.path.is_file():
            doc = json.loads(self.path.read_text())
            if doc.get("format_version") != STATE_VERSION:
                raise ValueError(f"{self.path}: a batch state file of format "
                                 f"{doc.get('format_version')!r}, expected {STATE_VERSION}")
            self.jobs = doc["jobs"]

    def done(self, print_: str) -> dict | None:
        """The record of a job done earlier (its ``"result"``), or None."""
        job = self.jobs.get(print_)
        return job if job is not None and job["status"] == "done" else None

    def record_done(self, print_: str, key: str, result, cpu_s: float | None = None) -> None:
        self.jobs[print_] = {"key": key, "status": "done", "result": result, "cpu_s": cpu_s}
        self.save()

    def record_failed(self, print_: str, key: str, outcome: dict) -> dict:
        """Records a failed outcome; returns the record (``attempts`` counts every run)."""
        attempts = self.jobs.get(print_, {}).get("attempts", 0) + 1
        self.jobs[print_] = {"key": key, "status": "failed", "kind": outcome["kind"],
                             "error": outcome["error"],
                             "traceback": outcome.get("traceback", ""), "attempts": attempts}
        self.save()
        return self.jobs[print_]

    def failed(self) -> list[dict]:
        return [j for j in self.jobs.values() if j["status"] == "failed"]

    def save(self, *, force: bool = False) -> None:
        if self.path is None or (not force and time.monotonic() - self._saved < SAVE_EVERY_S):
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        write_text(self.path, json.dumps({"format_version": STATE_VERSION, "jobs": self.jobs},
                                         indent=1) + "\n")
        self._saved = time.monotonic()


__all__ = ["STATE_FILE", "STATE_VERSION", "BatchState", "Shard", "fingerprint"]
