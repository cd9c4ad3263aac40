"""The ``ray`` backend of :func:`diagrams.mission_batch.run_jobs`: each batch job is one Ray task
(one CPU) on a Ray cluster, its outcome returned to the driver.

:func:`connect` joins the cluster at ``address`` (``ray start --head`` prints it; ``"auto"``
finds the one on this machine) and ships the project's source tree with the job
(``runtime_env`` ``working_dir``: the workers need no checkout), or, with no address, starts a
local cluster of ``num_cpus`` CPUs on the spot (no dashboard; the workers import the project
from this machine's path). :func:`outcomes` yields ``(index, outcome)``
(:func:`diagrams.batch_task.run_task`'s dict) as each task ends:

* each distinct :class:`~diagrams.shipped_file.ShippedFile` argument (the policy) is put in the
  object store once and every task refers to it;
* at most as many tasks are in flight as the cluster has CPUs, so a task's wall time counts
  from about when it starts; one still running :data:`HARD_KILL_GRACE_S` past the ``timeout``
  (its own alarm did not stop it) is cancelled with its worker killed, ``kind="timeout"``;
* a task whose worker died (killed, ``os._exit``, a lost node) is retried by Ray
  :data:`CRASH_RETRIES` times, then reported as ``kind="crashed"`` with Ray's error.

Ray is an optional dependency (the ``ray`` extra): it is imported when this backend runs.
A cluster this module started is shut down when :func:`outcomes` ends. Reads and writes nothing
itself (Ray keeps its session files under ``/tmp/ray``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable, Iterator, Sequence

from diagrams.batch_local import CRASH_RETRIES, HARD_KILL_GRACE_S
from diagrams.batch_task import failure, run_task
from diagrams.shipped_file import ShippedFile

REPO = Path(__file__).resolve().parents[1]
# What the source tree shipped to a cluster leaves out (outputs, caches, history).
EXCLUDES = [".git", "out", "**/__pycache__", "*.egg-info", ".pytest_cache"]
_POLL_S = 0.5


def _ray():
    """The ``ray`` module, or an error saying how to install it."""
    try:
        import ray
    except ImportError as e:
        raise RuntimeError("--backend ray needs Ray: pip install -e '.[ray]'") from e
    return ray


def connect(address: str | None, *, num_cpus: int) -> bool:
    """Connects this process to Ray (see the module docstring); True when it started the
    cluster (or connected) now, False when it was connected already."""
    ray = _ray()
    if ray.is_initialized():
        return False
    common = dict(log_to_driver=False, logging_level="WARNING")
    if address is None:
        # "local": a new cluster even when `ray start` runs one on this machine (which a bare
        # ray.init() would join).
        ray.init(address="local", num_cpus=num_cpus, include_dashboard=False, **common)
    else:
        ray.init(address=address, runtime_env={"working_dir": str(REPO), "excludes": EXCLUDES},
                 **common)
    return True


def ray_task(fn: Callable, options: dict, *args) -> dict:
    """The body of one Ray task: :func:`run_task` (``args`` are top-level, so Ray resolves the
    shipped files' object references)."""
    return run_task(fn, args, **options)


def _share_files(ray, tasks: Sequence[tuple[int, tuple]]) -> list[tuple[int, list]]:
    """The tasks with each distinct ShippedFile argument replaced by one object reference."""
    refs = {}
    out = []
    for i, args in tasks:
        args = list(args)
        for j, a in enumerate(args):
            if isinstance(a, ShippedFile):
                key = (a.name, a.sha256)
                if key not in refs:
                    refs[key] = ray.put(a)
                args[j] = refs[key]
        out.append((i, args))
    return out


def outcomes(fn: Callable, tasks: Sequence[tuple[int, tuple]], *, address: str | None = None,
             jobs: int = 2, timeout: float | None = None,
             **options) -> Iterator[tuple[int, dict]]:
    """Each task ``(index, args)`` as a Ray task (see the module docstring); ``jobs``: the CPUs
    of a cluster started here; ``options``: of ``run_task`` besides ``timeout``."""
    ray = _ray()
    started = connect(address, num_cpus=jobs)
    try:
        remote = ray.remote(num_cpus=1, max_retries=CRASH_RETRIES)(ray_task)
        window = max(1, int(ray.cluster_resources().get("CPU", jobs)))
        options = dict(options, timeout=timeout)
        queue = _share_files(ray, tasks)[::-1]
        pending = {}  # object reference -> (index, submit time)
        while queue or pending:
            while queue and len(pending) < window:
                i, args = queue.pop()
                pending[remote.remote(fn, options, *args)] = (i, time.monotonic())
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=_POLL_S)
            for ref in ready:
                i, _ = pending.pop(ref)
                try:
                    yield i, ray.get(ref)
                except ray.exceptions.RayError as e:  # the worker or its node died
                    yield i, failure("crashed", f"{type(e).__name__}: {e}"[:2000])
            if timeout is not None:
                yield from _cancel_late(ray, pending, timeout)
    finally:
        if started:
            ray.shutdown()


def _cancel_late(ray, pending: dict, timeout: float) -> Iterator[tuple[int, dict]]:
    now = time.monotonic()
    for ref, (i, submitted) in list(pending.items()):
        if now - submitted > timeout + HARD_KILL_GRACE_S:
            ray.cancel(ref, force=True)
            del pending[ref]
            yield i, failure("timeout", f"the mission ran past its time limit of {timeout:g} s "
                                        f"and its worker was killed {HARD_KILL_GRACE_S:g} s later")


__all__ = ["EXCLUDES", "connect", "outcomes", "ray_task"]
