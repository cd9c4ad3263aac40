"""The code carries no lab notebook: no line of a ``.py`` file (outside ``.venv``) holds a date
(YYYY-MM-DD) or a dated measurement phrase ("that day", "the same night", "session 5", "the
machine of ..."). Measurements belong in ``docs/results/`` (written by the scripts), what was
tried and dropped in ``docs/decisions/``.
"""

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SKIP_DIRS = {".venv", "venv", "build", "out", "__pycache__", ".git", ".pytest_cache"}
DATED = re.compile(
    r"\b(?:19|20)\d\d-[01]\d-[0-3]\d\b"  # a date
    r"|\bsession [0-9]+"  # "session 5"
    r"|\b(?:that|same|this|next|previous) (?:day|night|morning|evening|afternoon)\b"
    r"|\b(?:yesterday|tonight|last (?:week|night))\b"
    r"|\bthe machine of\b",
    re.IGNORECASE)



def python_files(root: Path = REPO) -> list[Path]:
    """Every ``.py`` file under ``root`` outside virtual environments and build output."""
    return sorted(p for p in root.rglob("*.py")
                  if not SKIP_DIRS.intersection(p.relative_to(root).parts[:-1]))


def dated_lines(path: Path) -> list[str]:
    """``file:line: text`` of each line of ``path`` that :data:`DATED` matches."""
    rel = path.relative_to(REPO).as_posix()
    return [f"{rel}:{n}: {line.strip()}"
            for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
            if DATED.search(line)]


def test_no_python_line_carries_a_date_or_a_dated_measurement():
    # (This file is left out: it spells the phrases it looks for.)
    found = [hit for p in python_files() if p != Path(__file__).resolve()
             for hit in dated_lines(p)]
    assert not found, "dated lines (move them to docs/):\n" + "\n".join(found)


@pytest.mark.parametrize("line", [
    "Measured (2026-12-21, seeds 0-7)", "(Seeds 4-7 the same night, same code.)",
    "the 2026-12-16 policies of session 5", "the target was not reached that day",
    "on the machine of 2026-12-16"], ids=["date", "night", "session", "day", "machine"])
def test_the_pattern_catches_the_notebook_phrases(line):
    assert DATED.search(line)


@pytest.mark.parametrize("line", [
    "seed 0: 362 s", "session of the mission diagram", "a 20-step rotation",
    "time_step = 0.01  # s"], ids=["seed", "teleop-session", "steps", "unit"])
def test_the_pattern_spares_ordinary_lines(line):
    assert not DATED.search(line)
