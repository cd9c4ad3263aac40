"""A file whose bytes travel with a batch job (a policy file), so a job runs on a machine that
does not have the driver's disk.

:class:`ShippedFile` holds the path it was read from (``name``) and the file's bytes. It is an
``os.PathLike``: where a job opens it (``Path(f)``, ``np.load(f)``, ``load_policy(f)``), the
bytes are written once per machine to a content-addressed cache file
(``<tempdir>/usar-maxq-shipped/<sha256>/<file name>``, atomically; rewritten if its bytes are not
``data``) and that path is used; ``str(f)`` is the original ``name``, so what a mission records as its policy (``metrics.json``'s
``"policy"``) is the same on every backend and machine. Use::

    policy = ShippedFile.read(args.policy)          # on the driver
    run_jobs(run_one, [(world, policy, seed) ...])  # each job opens Path(policy) as before

Reads the file once (:meth:`read`); writes only its cache file under the temporary folder.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import tempfile
from pathlib import Path

from fileio import write_bytes

CACHE_FOLDER = "usar-maxq-shipped"


@dataclasses.dataclass(frozen=True)
class ShippedFile(os.PathLike):
    """A file's ``name`` (the path it was read from, as given) and its ``data``."""

    name: str
    data: bytes = dataclasses.field(repr=False)

    @classmethod
    def read(cls, path: str | os.PathLike) -> "ShippedFile":
        """The file at ``path`` (its bytes read now)."""
        return cls(name=str(path), data=Path(path).read_bytes())

    @property
    def sha256(self) -> str:
        return hashlib.sha256(self.data).hexdigest()

    def local_path(self) -> Path:
        """The cache file holding :attr:`data` on this machine (written on first use)."""
        path = Path(tempfile.gettempdir()) / CACHE_FOLDER / self.sha256 / Path(self.name).name
        if not (path.is_file() and path.read_bytes() == self.data):  # missing, or not ours
            path.parent.mkdir(parents=True, exist_ok=True)
            write_bytes(path, self.data)
        return path

    def __fspath__(self) -> str:
        return str(self.local_path())

    def __str__(self) -> str:
        return self.name


def shipped(path: str | os.PathLike | None) -> ShippedFile | None:
    """``ShippedFile.read(path)``, or None for None (an optional policy)."""
    return None if path is None else ShippedFile.read(path)


__all__ = ["CACHE_FOLDER", "ShippedFile", "shipped"]
