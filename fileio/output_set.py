"""A run's output files written as one set: a reader finds the previous run's files or the new
run's, never some of each, and a file that cannot be written does not lose the others.

Use::

    with output_set(out, "mission", members=("metrics.json", "timeseries.csv",
                                             "explored.png")) as stage:
        ...the long work (a kill here leaves the previous set untouched)...
        with stage.member("metrics.json", "timeseries.csv"):
            monitor.write(context, stage.folder)          # writes both into the staging folder
        with stage.member("explored.png"):
            plot(stage.path("explored.png"))               # a failure here is recorded, not raised
        with stage.member(html_file):                      # a file outside ``out`` joins too
            stage.path(html_file).write_text(html)
    stage.failures   # {target: error} of the members that could not be written
    stage.paths      # {target name: final Path} of the members written

How (the choice and what was dropped: ``docs/decisions/output-sets.md``):

1. Entering takes an exclusive lock (``DIR/.NAME.lock``, ``fcntl.flock``: a second run into the
   same set fails at once instead of trampling the first), *recovers* what a killed run left
   (below), and creates the staging folder ``DIR/.NAME.staging`` - so an ``out`` that is a file,
   or a folder that cannot be written, fails here, before any work.
2. Members are written into the staging folder; ``member`` catches an ``Exception`` of its block
   (recorded in ``failures``; the set goes on without it).
3. Leaving (also after an exception, once a member was written: what was measured is kept)
   *commits*: a member outside ``DIR`` is first moved beside its target (a hidden ``.pending``
   file), then ``commit.json`` (every member's source and target, and the *stale* files: members
   of the previous set or of ``members`` that this run did not write) is written into the
   staging folder, and the folder is renamed to ``DIR/.NAME.commit`` - the commit point. Rolling
   forward renames each member over its target, deletes the stale files, writes the set's
   manifest ``DIR/.NAME.set.json`` (run id, members with their SHA-256, failures) and removes the
   commit folder. With no member written, the staging folder is removed and the previous set stays.

Recovery (at every entry, and :func:`recover`): a ``.NAME.commit`` folder is a commit that a kill
interrupted: it is rolled forward (every step is idempotent). A ``.NAME.staging`` folder is a run
killed before its commit: it is removed. So after a kill the set is the previous one or the new
one; only a kill inside the renames of step 3 (a few milliseconds) leaves the folder mid-commit,
and then the ``.NAME.commit`` folder says so until the next entry (or :func:`recover`) completes
it.

Reads and writes only ``DIR/.NAME.*``, the members' targets and their ``.pending`` files; uses
only the standard library (POSIX: ``fcntl``).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import secrets
import shutil
from collections.abc import Iterator, Sequence
from pathlib import Path

from fileio.atomic import write_text

COMMIT_FILE = "commit.json"


class OutputFolderError(ValueError):
    """The set's folder cannot be used (a file, not writable, or another run holds it)."""


def set_paths(folder: str | os.PathLike, name: str) -> dict[str, Path]:
    """The set's own files in ``folder``: ``lock``, ``staging``, ``commit`` and ``manifest``."""
    folder = Path(folder)
    return {"lock": folder / f".{name}.lock", "staging": folder / f".{name}.staging",
            "commit": folder / f".{name}.commit", "manifest": folder / f".{name}.set.json"}


def read_manifest(folder: str | os.PathLike, name: str) -> dict | None:
    """The manifest of the set ``name`` in ``folder`` (None if it has none or it is unreadable):
    ``run`` (a random id), ``members`` (target name -> ``{"sha256": ...}``; a target outside
    ``folder`` by its absolute path) and ``failures`` (target -> error message)."""
    try:
        return json.loads(set_paths(folder, name)["manifest"].read_text())
    except (OSError, ValueError):
        return None


def sha256(path: str | os.PathLike) -> str:
    """The SHA-256 of a file's bytes, in hex."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def recover(folder: str | os.PathLike, name: str) -> str:
    """Completes or discards what a killed run left of the set ``name`` in ``folder`` (see the
    module docstring); returns what it did: ``"rolled forward"``, ``"discarded staging"``,
    both joined by ``", "``, or ``"nothing"``. Call it with the set's lock held (entering does)."""
    paths = set_paths(folder, name)
    done = []
    if paths["commit"].is_dir():
        if (paths["commit"] / COMMIT_FILE).is_file():
            _roll_forward(Path(folder), name)
            done.append("rolled forward")
        else:  # renamed without its journal: cannot happen (journal first); nothing to redo
            shutil.rmtree(paths["commit"])
    if paths["staging"].exists():
        shutil.rmtree(paths["staging"])
        done.append("discarded staging")
    return ", ".join(done) or "nothing"


def _roll_forward(folder: Path, name: str) -> None:
    """Step 3 after the commit point: every rename and deletion is idempotent."""
    paths = set_paths(folder, name)
    journal = json.loads((paths["commit"] / COMMIT_FILE).read_text())
    for target, entry in journal["members"].items():
        source = Path(entry["source"])
        if not source.is_absolute():
            source = paths["commit"] / source
        if source.exists():
            os.replace(source, _target(folder, target))
    for stale in journal["stale"]:
        _target(folder, stale).unlink(missing_ok=True)
    manifest = {"run": journal["run"], "failures": journal["failures"],
                "members": {t: {"sha256": e["sha256"]} for t, e in journal["members"].items()}}
    write_text(paths["manifest"], json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    shutil.rmtree(paths["commit"])


def _target(folder: Path, key: str) -> Path:
    return Path(key) if Path(key).is_absolute() else folder / key


class StagedSet:
    """The staging side of :func:`output_set`: where members are written, and what became of
    them. ``folder`` is the staging folder (write a member named ``N`` of the set's folder to
    ``folder / N``, or use :meth:`path`)."""

    def __init__(self, folder: Path, name: str, members: Sequence[str]):
        self.target_folder = folder
        self.name = name
        self.declared = list(members)
        self.folder = set_paths(folder, name)["staging"]
        self.run = secrets.token_hex(8)
        self.written: dict[str, Path] = {}   # target key -> staged path
        self.failures: dict[str, str] = {}
        self.paths: dict[str, Path] = {}     # target key -> final path (after the commit)

    def key(self, target: str | os.PathLike) -> str:
        """The manifest key of ``target``: its name when it lies in the set's folder, else its
        absolute path."""
        target = Path(target)
        if not target.is_absolute() and target.parent == Path("."):
            return target.name
        absolute = Path(os.path.abspath(target))
        if absolute.parent == Path(os.path.abspath(self.target_folder)):
            return absolute.name
        return str(absolute)

    def path(self, target: str | os.PathLike) -> Path:
        """Where to write ``target``'s content (a file name in the set's folder, or a path)."""
        key = self.key(target)
        if Path(key).is_absolute():
            digest = hashlib.sha256(key.encode()).hexdigest()[:12]
            return self.folder / f"external-{digest}-{Path(key).name}"
        return self.folder / key

    @contextlib.contextmanager
    def member(self, *targets: str | os.PathLike) -> Iterator[StagedSet]:
        """A block that writes ``targets`` (at :meth:`path`); an ``Exception`` in it is recorded
        for each of them in ``failures`` and not raised, and a target it did not write fails."""
        keys = [self.key(t) for t in targets]
        try:
            yield self
        except Exception as e:  # noqa: BLE001 - a late failure must not lose the other members
            for k in keys:
                self.failures[k] = f"{type(e).__name__}: {e}"
            return
        for k in keys:
            staged = self.path(k)
            if staged.is_file():
                self.written[k] = staged
            else:
                self.failures[k] = "not written"

    def commit(self) -> None:
        """Steps 3 of the module docstring; with nothing written, drops the staging folder."""
        if not self.written:
            shutil.rmtree(self.folder, ignore_errors=True)
            return
        members = {}
        for key, staged in self.written.items():
            source = self._pend(key, staged)
            if source is not None:
                members[key] = {"source": source, "sha256": sha256(self._source_path(source))}
        old = read_manifest(self.target_folder, self.name) or {}
        candidates = set(self.declared) | {k for k in old.get("members", {})
                                           if not Path(k).is_absolute()}
        journal = {"run": self.run, "members": members, "failures": self.failures,
                   "stale": sorted(candidates - set(members))}
        write_text(self.folder / COMMIT_FILE, json.dumps(journal, indent=2, sort_keys=True))
        os.rename(self.folder, set_paths(self.target_folder, self.name)["commit"])  # commit point
        _roll_forward(self.target_folder, self.name)
        self.paths = {k: _target(self.target_folder, k) for k in members}

    def _source_path(self, source: str) -> Path:
        return Path(source) if Path(source).is_absolute() else self.folder / source

    def _pend(self, key: str, staged: Path) -> str | None:
        """A member's source in the journal: its name in the staging folder, or (outside the
        set's folder) a ``.pending`` file moved beside its target; None (and a failure) when the
        target's folder cannot take it."""
        if not Path(key).is_absolute():
            return staged.name
        target = Path(key)
        pending = target.with_name(f".{target.name}.{self.name}.pending")
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            try:
                os.replace(staged, pending)
            except OSError:  # another file system: copy (the rename over the target stays atomic)
                shutil.copyfile(staged, pending)
                staged.unlink()
        except OSError as e:
            self.failures[key] = f"{type(e).__name__}: {e}"
            return None
        return str(pending)


@contextlib.contextmanager
def output_set(folder: str | os.PathLike, name: str,
               members: Sequence[str] = ()) -> Iterator[StagedSet]:
    """The output set ``name`` in ``folder`` (created), whose possible members in ``folder`` are
    ``members`` (file names; a previous run's file of these names that this run does not write is
    removed at the commit, as is any member of the previous set's manifest). See the module
    docstring. Raises :class:`OutputFolderError` when ``folder`` cannot hold the set."""
    folder = Path(folder)
    paths = set_paths(folder, name)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        lock = open(paths["lock"], "a")
    except OSError as e:
        raise OutputFolderError(f"output folder {folder}: cannot write into it ({e})") from e
    with lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise OutputFolderError(f"output folder {folder}: another run is writing its "
                                    f"{name} files") from None
        recover(folder, name)
        try:
            paths["staging"].mkdir()
        except OSError as e:
            raise OutputFolderError(f"output folder {folder}: cannot write into it ({e})") from e
        stage = StagedSet(folder, name, members)
        try:
            yield stage
        finally:
            stage.commit()


__all__ = ["OutputFolderError", "StagedSet", "output_set", "read_manifest", "recover",
           "set_paths", "sha256"]
