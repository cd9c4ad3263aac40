"""The stamped Markdown reports that the measuring scripts write into ``docs/results/``.

Every script that measures one of the project's tables (``scripts/table7.py``,
``scripts/terrain_table.py``, ``scripts/error_convergence.py``, ``scripts/evaluate.py``,
``scripts/experiments.py``, ``scripts/benchmark.py``) takes ``--report FILE.md`` and calls
:func:`write_report` with the table it measured as Markdown. The file then reads::

    <!-- Written by scripts/terrain_table.py (--report); edit the script, not this file. -->
    # Table 5: ...

    - command: `python scripts/terrain_table.py --seeds 0-4 --out out/table5 --report ...`
    - commit: `f5d0d36`

    ...the body...

``command`` is the exact command line (the script's path relative to the repository, then its
arguments); ``commit`` is ``git rev-parse --short HEAD`` with ``+dirty`` when a tracked file
differs from it (reports under ``docs/results/`` themselves and untracked files aside), or
``unknown`` outside a git checkout. Nothing else in the file depends on when or where it was
written: callers keep wall times and real-time factors out of the body, so the same command on
the same code writes the same file, byte for byte, and a rerun at another commit differs only
in the commit line (:func:`report_body` drops it, for comparisons).

Reads the git state of the repository holding this module; writes only the report file
(atomically, creating its folder).
"""

from __future__ import annotations

import shlex
import subprocess
import sys
from pathlib import Path
from typing import Sequence

from fileio import write_text

REPO = Path(__file__).resolve().parents[1]
RESULTS_DIR = Path("docs") / "results"
COMMIT_PREFIX = "- commit: "
COMMAND_PREFIX = "- command: "


def _git(*args: str, cwd: Path) -> str | None:
    try:
        done = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True,
                              check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return done.stdout.strip()


def commit_stamp(repo: Path = REPO) -> str:
    """``git rev-parse --short HEAD`` of ``repo``, plus ``+dirty`` if a tracked file other than
    a report under ``docs/results/`` differs from it; ``unknown`` if ``repo`` is no checkout."""
    head = _git("rev-parse", "--short", "HEAD", cwd=repo)
    if not head:
        return "unknown"
    changes = _git("status", "--porcelain", "--untracked-files=no", "--", ".",
                   f":(exclude){RESULTS_DIR.as_posix()}", cwd=repo)
    return head + ("+dirty" if changes else "")


def script_path(script: str | Path, repo: Path = REPO) -> str:
    """``script``'s path relative to ``repo`` when it lies inside it, else as given."""
    try:
        return Path(script).resolve().relative_to(repo.resolve()).as_posix()
    except ValueError:
        return str(script)


def command_line(script: str | Path, argv: Sequence[str] | None = None,
                 repo: Path = REPO) -> str:
    """``python <script> <argv...>`` shell-quoted (:func:`script_path`); ``argv`` defaults to
    ``sys.argv[1:]``."""
    args = list(sys.argv[1:] if argv is None else argv)
    return "python " + shlex.join([script_path(script, repo), *[str(a) for a in args]])


def render_report(*, title: str, body: str, command: str, commit: str,
                  script: str) -> str:
    """The report's text: the generated-file note, the title, the stamp and ``body``."""
    return (f"<!-- Written by {script} (--report); edit the script, not this file. -->\n"
            f"# {title}\n\n{COMMAND_PREFIX}`{command}`\n{COMMIT_PREFIX}`{commit}`\n\n"
            f"{body.rstrip()}\n")


def write_report(path: str | Path, *, title: str, body: str, script: str | Path,
                 argv: Sequence[str] | None = None, repo: Path = REPO) -> Path:
    """Writes the report of ``script`` (run with ``argv``, default ``sys.argv[1:]``) to
    ``path``: ``title``, the command and commit stamp, then the Markdown ``body``. Returns the
    path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = render_report(title=title, body=body, command=command_line(script, argv, repo),
                         commit=commit_stamp(repo), script=script_path(script, repo))
    return write_text(path, text)


def report_body(text: str) -> str:
    """``text`` without its commit line: what two runs of one command must share."""
    return "".join(line for line in text.splitlines(keepends=True)
                   if not line.startswith(COMMIT_PREFIX))


def markdown_table(header: Sequence[str], rows: Sequence[Sequence]) -> str:
    """A Markdown table of ``rows`` under ``header`` (cells as given, ``None`` blank)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join("" if c is None else str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)
