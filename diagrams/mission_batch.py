"""Running a batch of missions (``scripts/table7.py``, ``scripts/experiments.py``,
``scripts/evaluate.py``): on this machine or on a Ray cluster, with one progress bar, a time
limit per mission, failures recorded, ``--resume`` and ``--shard``.

:func:`run_jobs` calls a picklable, module-level function once per argument tuple and returns
the results in the order of the tuples::

    batch = batch_options(args, args.out)          # from the batch flags of diagrams.cli
    rows = run_jobs(run_one, [(world, shipped(args.policy), seed, out) ...], jobs=args.jobs,
                    batch=batch, keys=["world1/s0", ...], out_arg=3, on_result=partial)

* **Where**: ``batch.backend`` ``"local"`` runs ``jobs`` forked processes here (``jobs=1``: in
  this process; :mod:`diagrams.batch_local`), ``"ray"`` one Ray task per mission on the cluster
  at ``batch.ray_address`` or on a local one started on the spot (:mod:`diagrams.batch_ray`).
* **Files**: with ``out_arg`` (the index of the job's output-folder argument) a job writes into
  a scratch folder on its worker and its files come back as bytes; the driver writes them into
  the real folder (atomically) before ``on_result``. So no disk is shared with the workers, and
  a mission is on disk whole or not at all. (Without ``out_arg`` a job writes where its
  arguments say, on its worker: on a cluster, that needs a disk the workers share.) The policy
  travels with the job as a :class:`~diagrams.shipped_file.ShippedFile` (bytes, not a
  source-tree path).
* **Same results everywhere**: each mission depends only on its arguments, so the results (and
  files, wall times aside) are the same on either backend and at any number of workers.
* **Failures**: a mission that raises, runs past ``batch.timeout`` wall seconds or whose worker
  dies (retried once first) is recorded as failed with its error (the state file, and a line on
  stderr), its result is None, and the batch goes on. Without ``batch`` (the old call) a
  failure is raised once the batch is over (``jobs=1``: at once, unchanged).
* **Resume**: every result and failure goes to the state file (:mod:`diagrams.batch_state`,
  ``batch.state``); ``batch.resume`` reuses the results of the jobs done before (passed to
  ``on_result`` first, not run) and runs the failed and missing ones.
* **Shard**: ``batch.shard`` K/N runs only its part of the jobs (by index, or by ``groups``);
  the others' results are None.
* **Progress**: one bar over the batch (missions/s and ETA; resumed missions count as done),
  ``failed=N`` beside it.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path
from typing import Callable, Sequence

from tqdm import tqdm

from diagrams import batch_local, batch_ray
from diagrams.batch_state import STATE_FILE, BatchState, Shard, fingerprint
from fileio import write_bytes

BACKENDS = ("local", "ray")
# Missions done / total, elapsed < ETA, missions per second (never inverted to s/mission).
BAR_FORMAT = "{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}, {rate_noinv_fmt}{postfix}]"


@dataclasses.dataclass(frozen=True)
class BatchOptions:
    """Where and how a batch runs (see the module docstring). ``state``: the state file (None:
    keep none, resume nothing)."""

    backend: str = "local"
    ray_address: str | None = None
    timeout: float | None = None
    shard: Shard = Shard()
    resume: bool = False
    state: Path | None = None

    def __post_init__(self):
        if self.backend not in BACKENDS:
            raise ValueError(f"backend {self.backend!r}: expected one of {', '.join(BACKENDS)}")
        if self.resume and self.state is None:
            raise ValueError("resume needs a state file")


def batch_options(args, folder: Path, name: str = STATE_FILE) -> BatchOptions:
    """The :class:`BatchOptions` of a script's parsed batch flags (``diagrams.cli.common(...,
    batch=True)``), its state file ``name`` in ``folder`` (one per batch)."""
    shard = args.shard or Shard()
    return BatchOptions(backend=args.backend, ray_address=args.ray_address,
                        timeout=args.timeout, shard=shard, resume=args.resume,
                        state=shard.state_file(folder, name))


class BatchFailed(RuntimeError):
    """Missions of a batch run without :class:`BatchOptions` failed (the first one's error)."""


def _outcomes(fn, tasks, *, jobs: int, batch: BatchOptions, strict: bool, **options):
    if batch.backend == "ray":
        return batch_ray.outcomes(fn, tasks, address=batch.ray_address, jobs=jobs,
                                  timeout=batch.timeout, **options)
    if jobs == 1:
        return batch_local.in_process(fn, tasks, catch=not strict, timeout=batch.timeout,
                                      **options)
    return batch_local.forked(fn, tasks, jobs=jobs, timeout=batch.timeout, **options)


def _write_files(folder: Path, files: dict[str, bytes]) -> None:
    for rel, data in files.items():
        path = Path(folder) / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        write_bytes(path, data)


def run_jobs(fn: Callable, args: Sequence[tuple], *, jobs: int = 2, desc: str = "missions",
             progress: bool = True, on_result: Callable | None = None,
             batch: BatchOptions | None = None, keys: Sequence[str] | None = None,
             out_arg: int | None = None, groups: Sequence[int] | None = None) -> list:
    """``[fn(*a) for a in args]`` as a batch (see the module docstring); ``keys``: a label per
    job for the state file and the failure lines (default: the job's fingerprint); ``groups``:
    the number a shard selects each job by (default its index; jobs of one group land in one
    shard, e.g. every method on one map)."""
    if int(jobs) != jobs or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    strict, batch = batch is None, batch or BatchOptions()
    args = [tuple(a) for a in args]
    prints = [fingerprint(a, out_arg) for a in args]
    keys = list(keys) if keys is not None else prints
    state = BatchState(batch.state, resume=batch.resume)
    results = [None] * len(args)
    groups = range(len(args)) if groups is None else groups
    chosen = [i for i, g in zip(range(len(args)), groups) if batch.shard.selects(g)]
    todo = []
    for i in chosen:
        done = state.done(prints[i])
        if done is None:
            todo.append(i)
            continue
        results[i] = done["result"]
        if on_result is not None:
            on_result(i, results[i])
    bar = tqdm(total=len(chosen), initial=len(chosen) - len(todo), unit="mission", desc=desc,
               disable=not progress, dynamic_ncols=True, bar_format=BAR_FORMAT)
    failures = []
    try:
        for i, outcome in _outcomes(fn, [(i, args[i]) for i in todo], jobs=jobs, batch=batch,
                                    strict=strict, out_arg=out_arg,
                                    as_json=batch.state is not None):
            if outcome["ok"]:
                if out_arg is not None:
                    _write_files(args[i][out_arg], outcome["files"])
                results[i] = outcome["result"]
                state.record_done(prints[i], keys[i], results[i], outcome.get("cpu_s"))
                if on_result is not None:
                    on_result(i, results[i])
            else:
                failures.append(state.record_failed(prints[i], keys[i], outcome))
                bar.set_postfix(failed=len(failures))
            bar.update()
    finally:
        state.save(force=True)
        bar.close()
    _report(failures, len(chosen), state, strict)
    return results


def _report(failures: list[dict], total: int, state: BatchState, strict: bool) -> None:
    if not failures:
        return
    where = f" (errors in {state.path})" if state.path is not None else ""
    lines = [f"{len(failures)} of {total} missions failed{where}:"]
    lines += [f"  {f['key']}: {f['kind']}: {f['error'].splitlines()[0] if f['error'] else ''}"
              for f in failures]
    if strict:
        raise BatchFailed("\n".join(lines) + "\n" + failures[0].get("traceback", ""))
    print("\n".join(lines), file=sys.stderr)


__all__ = ["BACKENDS", "BatchFailed", "BatchOptions", "batch_options", "run_jobs"]
