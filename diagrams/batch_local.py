"""The ``local`` backend of :func:`diagrams.mission_batch.run_jobs`: batch jobs on this machine,
in this process (``jobs=1``) or one forked process per job, ``jobs`` at a time.

:func:`outcomes` yields ``(index, outcome)`` (:func:`diagrams.batch_task.run_task`'s dict) as
each job ends, in the order they end. A forked process that dies without an outcome (killed,
``os._exit``, a segfault) is started once more (:data:`CRASH_RETRIES`), then reported as
``kind="crashed"`` with its exit code; one still running :data:`HARD_KILL_GRACE_S` seconds past
the ``timeout`` (its own alarm did not stop it: a hang in C++) is killed and reported as
``kind="timeout"``. On the way out (the end, an error, Ctrl-C) every process still running is
killed. In this process (``jobs=1``) only the alarm of :func:`~diagrams.batch_task.run_task`
limits a job, and ``catch=False`` lets a job's exception through unchanged (debugging).

Each process is forked from this one, so ``fn`` and its arguments are not pickled (a closure
works); only the outcome is, back through a pipe. Reads and writes nothing itself.
"""

from __future__ import annotations

import collections
import multiprocessing
import multiprocessing.connection
import time
from typing import Callable, Iterator, Sequence

from diagrams.batch_task import failure, run_task

CRASH_RETRIES = 1  # a job whose worker died is started this many more times
HARD_KILL_GRACE_S = 30.0  # wall seconds past the timeout before a worker is killed
_POLL_S = 0.5


def _child(conn, fn, args, options: dict) -> None:
    """A forked worker: runs the job and sends its outcome."""
    conn.send(run_task(fn, args, **options))
    conn.close()


def in_process(fn: Callable, tasks: Sequence[tuple[int, tuple]], *, catch: bool = True,
               **options) -> Iterator[tuple[int, dict]]:
    """Each task ``(index, args)`` in turn in this process (``options``: of ``run_task``)."""
    for i, args in tasks:
        if catch:
            yield i, run_task(fn, args, **options)
        else:
            yield i, {"ok": True, "result": fn(*args), "files": {}}


def forked(fn: Callable, tasks: Sequence[tuple[int, tuple]], *, jobs: int,
           timeout: float | None = None, **options) -> Iterator[tuple[int, dict]]:
    """Each task ``(index, args)`` in a forked process, ``jobs`` at a time (see the module
    docstring); ``options``: of ``run_task`` besides ``timeout``."""
    ctx = multiprocessing.get_context("fork")
    queue = collections.deque((i, args, 0) for i, args in tasks)
    running = {}  # connection -> (index, args, attempt, process, start time)
    options = dict(options, timeout=timeout)
    try:
        while queue or running:
            while queue and len(running) < jobs:
                i, args, attempt = queue.popleft()
                recv, send = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(send, fn, args, options))
                proc.start()
                send.close()
                running[recv] = (i, args, attempt, proc, time.monotonic())
            for conn in multiprocessing.connection.wait(list(running), timeout=_POLL_S):
                i, args, attempt, proc, _ = running.pop(conn)
                try:
                    outcome = conn.recv()
                except EOFError:  # the worker died before it sent anything
                    outcome = None
                conn.close()
                proc.join()
                if outcome is None and attempt < CRASH_RETRIES:
                    queue.append((i, args, attempt + 1))
                    continue
                yield i, outcome or failure(
                    "crashed", f"the worker process died (exit code {proc.exitcode}) "
                               f"after {attempt + 1} attempt(s)")
            if timeout is not None:
                yield from _kill_late(running, timeout)
    finally:
        for _, _, _, proc, _ in running.values():
            proc.kill()
            proc.join()


def _kill_late(running: dict, timeout: float) -> Iterator[tuple[int, dict]]:
    """Kills (and reports) the workers of ``running`` past ``timeout`` plus the grace."""
    now = time.monotonic()
    for conn, (i, _, _, proc, start) in list(running.items()):
        if now - start > timeout + HARD_KILL_GRACE_S:
            proc.kill()
            proc.join()
            conn.close()
            del running[conn]
            yield i, failure("timeout", f"the mission ran past its time limit of {timeout:g} s "
                                        f"and was killed {HARD_KILL_GRACE_S:g} s later")


__all__ = ["CRASH_RETRIES", "HARD_KILL_GRACE_S", "forked", "in_process"]
