"""The one user-error type: a mistake in what a user gave (a file, a flag), not a bug.

Every check of user input raises :class:`UserError` (or a subclass: the world-spec, scenario and
policy-file errors) naming *where* the mistake is and *what was expected*::

    raise UserError(where(path, line, column), "cell_size must be in 0.05..3 m, got 1000")
    raise UserError("--trials", "expected an integer >= 1, got 0")

``str(error)`` is ``"<where>: <message>"``; the scripts' entry points
(:func:`diagrams.cli.user_errors`) print it as ``error: <where>: <message>`` and exit with
status 2, without a traceback. It lives here, in the package every other one may import, so the
loaders of every layer (``worlds``, ``maxq``, ``diagrams``) raise the same type. Reads and
writes nothing.
"""

from __future__ import annotations

EXIT_USER_ERROR = 2  # the exit status of a user error (argparse's too)


def where(source: str, line: int | None = None, column: int | None = None) -> str:
    """``source[:line[:column]]``, the compiler-style position of a mistake (1-based line and
    column; a column without a line is left out)."""
    text = str(source)
    if line is not None:
        text += f":{line}"
        if column is not None:
            text += f":{column}"
    return text


class UserError(ValueError):
    """A user's mistake. ``location``: the file (with line and column when known) or the flag;
    ``message``: what is wrong and what was expected. A ``ValueError``, so callers that caught
    ``ValueError`` for bad values still do."""

    def __init__(self, location: str, message: str):
        super().__init__(f"{location}: {message}")
        self.location = location
        self.message = message


__all__ = ["EXIT_USER_ERROR", "UserError", "where"]
