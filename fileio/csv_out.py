"""CSV tables written atomically: :func:`write_csv` (``rows`` of dicts under ``fields``, lines
ending in ``\\n``), through :func:`fileio.atomic.write_text`."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Iterable, Sequence

from fileio.atomic import write_text


def write_csv(path: str | os.PathLike, rows: Iterable[dict], fields: Sequence[str]) -> Path:
    """Writes ``rows`` (dicts keyed by ``fields``) as CSV with a header line to ``path``
    (atomically; ``\\n`` line ends); returns the path."""
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(fields), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return write_text(path, text.getvalue())


__all__ = ["write_csv"]
