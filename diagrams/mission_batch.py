"""Helpers shared by the scripts that run batches of 3D missions (``scripts/table7.py``,
``scripts/experiments.py``): atomic text writes and a process pool over mission jobs.

:func:`run_jobs` calls a picklable, module-level function once per argument tuple, ``jobs`` at
a time in separate processes (each mission builds its own Drake diagram; 2 processes on this
2-core machine), with a progress bar, and returns the results in the order of the tuples.
With ``jobs=1`` it runs in this process (no pool; tests and debugging). ``on_result(i, result)``
is called as each job finishes (to write partial tables: a long batch cut short keeps what it
measured).
"""

from __future__ import annotations

import concurrent.futures
from typing import Callable, Sequence

from tqdm import tqdm


def run_jobs(fn: Callable, args: Sequence[tuple], *, jobs: int = 2, desc: str = "missions",
             progress: bool = True, on_result: Callable | None = None) -> list:
    """``[fn(*a) for a in args]``, ``jobs`` processes at a time (see the module docstring).
    An exception in a job is raised here, after the pool shuts down."""
    if int(jobs) != jobs or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    args = [tuple(a) for a in args]
    results = {}
    if jobs == 1:
        for i, a in enumerate(tqdm(args, unit="mission", desc=desc, disable=not progress)):
            results[i] = fn(*a)
            if on_result is not None:
                on_result(i, results[i])
        return [results[i] for i in range(len(args))]
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(fn, *a): i for i, a in enumerate(args)}
        for f in tqdm(concurrent.futures.as_completed(futures), total=len(futures),
                      unit="mission", desc=desc, disable=not progress):
            i = futures[f]
            results[i] = f.result()
            if on_result is not None:
                on_result(i, results[i])
    return [results[i] for i in range(len(args))]


__all__ = ["run_jobs"]
