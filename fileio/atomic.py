"""Atomic file writes: a temporary file in the target's folder, renamed over it when complete.

``os.replace`` within one folder (one file system) is atomic: a reader sees the old file or the
new one, never a part of it, and a failure while writing (an exception, a full disk) leaves the
old file as it was and removes the temporary one. The temporary file is named
``.<name>.<pid>.<random>.tmp<suffix>`` beside the target: hidden, unique per writer, and ending
in the target's suffix, so tools that choose a format by the file name (``savefig``) still do.

Use::

    write_text(out / "metrics.json", json.dumps(metrics))
    with open_atomic(out / "table.csv", newline="") as f:
        csv.writer(f).writerows(rows)
    with atomic_path(out / "plot.png") as tmp:    # for writers that take a path
        fig.savefig(tmp)

Writes only the target and its temporary file; creates no folder.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path
from typing import IO


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yields a temporary path beside ``path``; when the block ends without an exception, the
    temporary file (which the block must have written) replaces ``path``. On an exception it is
    removed and ``path`` is left untouched."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def open_atomic(path: str | os.PathLike, mode: str = "w", **kwargs) -> Iterator[IO]:
    """Opens a temporary file beside ``path`` with ``open(tmp, mode, **kwargs)`` (``mode`` "w"
    or "wb"; ``kwargs`` such as ``newline=""``) and yields it; it replaces ``path`` once closed
    without an exception."""
    if mode not in ("w", "wb", "wt"):
        raise ValueError(f"open_atomic: mode must be 'w', 'wt' or 'wb', got {mode!r}")
    with atomic_path(path) as tmp, open(tmp, mode, **kwargs) as f:
        yield f


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Writes ``text`` to ``path`` atomically; returns ``path`` as a Path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Writes ``data`` to ``path`` atomically; returns ``path`` as a Path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)
