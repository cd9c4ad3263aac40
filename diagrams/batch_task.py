"""One batch job as it runs on a worker (a process here, or a Ray worker on any machine): the
job's call, its time limit, and the files it wrote, returned as bytes.

:func:`run_task` calls ``fn(*args)`` and returns an *outcome*, a plain dict (picklable, the
same on every backend):

* ``{"ok": True, "result": ..., "files": {relative path: bytes}, "cpu_s": ...}`` when the call
  returned (``cpu_s``: the worker's CPU seconds for the call, every thread);
* ``{"ok": False, "kind": "error" | "timeout", "error": "Type: message", "traceback": ...}``
  when it raised or ran past ``timeout`` wall seconds (a ``SIGALRM`` in the worker's main
  thread raises :class:`MissionTimeout` inside the mission; the backends kill a worker that does
  not return even then, see :mod:`diagrams.mission_batch`).

With ``out_arg`` (the index of the argument that is the job's output folder) the job writes into
a fresh scratch folder on the worker instead; every file it wrote comes back under ``"files"``
(paths relative to that folder) and the scratch folder is removed, so the driver writes the
files into the real folder and nothing needs a disk shared with the workers. A job's result must
then not hold paths into its folder. With ``as_json`` the result is passed through JSON (what
the batch's state file stores), so a fresh and a resumed batch return equal objects.

Reads and writes only the scratch folder (and what ``fn`` does).
"""

from __future__ import annotations

import contextlib
import json
import shutil
import signal
import tempfile
import threading
import time
import traceback
from pathlib import Path
from typing import Callable, Sequence


class MissionTimeout(BaseException):
    """A job ran past its time limit (raised inside the job by :func:`run_task`; a
    ``BaseException``, so a job's own ``except Exception`` does not swallow it)."""


@contextlib.contextmanager
def deadline(seconds: float | None):
    """Raises :class:`MissionTimeout` in the block after ``seconds`` of wall time (None, or not
    on the main thread: no limit)."""
    if seconds is None or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum, frame):
        raise MissionTimeout(f"the mission ran past its time limit of {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def collect_files(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder``: its path relative to ``folder`` (POSIX) -> its bytes."""
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def failure(kind: str, error: str, trace: str = "") -> dict:
    """A failed outcome (see the module docstring); ``kind`` also ``"crashed"`` (the worker
    died) when a backend makes it."""
    return {"ok": False, "kind": kind, "error": error, "traceback": trace}


def run_task(fn: Callable, args: Sequence, *, out_arg: int | None = None,
             timeout: float | None = None, as_json: bool = False) -> dict:
    """``fn(*args)`` as an outcome (see the module docstring)."""
    args = list(args)
    scratch = None
    if out_arg is not None:
        scratch = Path(tempfile.mkdtemp(prefix="usar-batch-"))
        args[out_arg] = scratch
    start = time.process_time()
    try:
        with deadline(timeout):
            result = fn(*args)
        if as_json:
            result = json.loads(json.dumps(result))
        return {"ok": True, "result": result,
                "files": collect_files(scratch) if scratch is not None else {},
                "cpu_s": round(time.process_time() - start, 3)}
    except MissionTimeout as e:
        return failure("timeout", str(e), traceback.format_exc())
    except Exception as e:  # the job's own error: recorded, the batch goes on
        return failure("error", f"{type(e).__name__}: {e}", traceback.format_exc())
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)


__all__ = ["MissionTimeout", "collect_files", "deadline", "failure", "run_task"]
