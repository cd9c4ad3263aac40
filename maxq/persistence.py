"""Saving and loading learned tables: ``.npz`` files with a format version and a signature.

A policy file is a dict of named numpy arrays plus JSON metadata. The metadata always carries
``format_version`` and ``kind`` and, for hierarchies, the hierarchy's
:meth:`~maxq.hierarchy.Hierarchy.signature`; loading checks them, so tables learned for one
graph (or abstraction) cannot be loaded into another and silently give a wrong policy.
Writes are atomic: the file is written to a temporary name in the same directory and moved into
place (:mod:`fileio`), so a crash never leaves a half-written policy behind.

The same two functions serve any learner (:func:`save_learner` / :func:`load_learner` wrap them
for :class:`~maxq.maxq_q.MaxqLearner` and :class:`~maxq.flat_q.FlatQLearner`, including
checkpoints with the random stream's state for a bit-identical resume).

A file that cannot be used (missing, truncated, not an ``.npz``, metadata missing a key, a table
holding ``nan`` or ``inf``) is a :class:`PolicyFileError`, a :class:`fileio.UserError` naming the
file; nothing is loaded from it.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np

from fileio import UserError, open_atomic
from maxq.flat_q import FlatQLearner

FORMAT_VERSION = 1
_META_KEY = "__metadata__"


class PolicyFileError(UserError):
    """A policy file that cannot be used here: ``PolicyFileError(path, what is wrong)``."""

    def __init__(self, path: str | os.PathLike, message: str):
        super().__init__(str(path), message)


def save_arrays(path: str | os.PathLike, arrays: dict[str, np.ndarray], metadata: dict) -> Path:
    """Atomically write ``arrays`` and JSON ``metadata`` (format version added) to ``path``.

    ``path`` should end in ``.npz`` (numpy appends it otherwise, so it is enforced here).
    """
    path = Path(path)
    if path.suffix != ".npz":
        raise PolicyFileError(path, "policy files must end in .npz")
    if _META_KEY in arrays:
        raise PolicyFileError(path, f"array name {_META_KEY!r} is reserved")
    meta = dict(metadata)
    meta["format_version"] = FORMAT_VERSION
    blob = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open_atomic(path, "wb") as f:
        np.savez(f, **{_META_KEY: blob}, **arrays)
    return path


def load_arrays(path: str | os.PathLike, *, kind: str | None = None,
                signature: str | None = None) -> tuple[dict[str, np.ndarray], dict]:
    """Read a file from :func:`save_arrays`, checking format version, kind and signature.

    Raises:
        PolicyFileError: missing or unreadable file, other format version, other kind, or a
            signature that differs from ``signature`` (a different hierarchy).
    """
    path = Path(path)
    if not path.is_file():
        raise PolicyFileError(path, "no such policy file")
    if not zipfile.is_zipfile(path):
        raise PolicyFileError(path, "not an .npz policy file (not a zip archive: truncated, or "
                                    "another format); expected a file written by "
                                    "scripts/train_maxq.py")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        raise PolicyFileError(path, f"not a readable .npz policy file ({err}); expected a file "
                                    "written by scripts/train_maxq.py") from None
    if _META_KEY not in arrays:
        raise PolicyFileError(path, "no metadata; not written by maxq.persistence")
    try:
        meta = json.loads(arrays.pop(_META_KEY).tobytes().decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise PolicyFileError(path, f"unreadable metadata ({err})") from None
    if not isinstance(meta, dict):
        raise PolicyFileError(path, "unreadable metadata (not a JSON object)")
    bad = sorted(k for k, a in arrays.items() if a.dtype.kind in "fc" and not np.isfinite(a).all())
    if bad:
        raise PolicyFileError(path, f"table {bad[0]!r} holds non-finite values (nan or inf)"
                                    + (f", and {len(bad) - 1} more tables" if len(bad) > 1 else "")
                                    + "; the file is corrupt or the learning diverged")
    version = meta.get("format_version")
    if version != FORMAT_VERSION:
        raise PolicyFileError(path, f"format version {version}, this library reads "
                              f"version {FORMAT_VERSION}")
    if kind is not None and meta.get("kind") != kind:
        raise PolicyFileError(path, f"holds a {meta.get('kind')!r} policy, expected {kind!r}")
    if signature is not None and meta.get("signature") != signature:
        raise PolicyFileError(
            path, f"the tables were learned for a different hierarchy (signature "
            f"{str(meta.get('signature'))[:12]}..., this hierarchy {signature[:12]}...); "
            "node names, children, actions or abstractions differ")
    return arrays, meta


def save_learner(path: str | os.PathLike, learner, *, stream=None, extra: dict | None = None) -> Path:
    """Save a learner's tables (and optionally a :class:`RandomStream`'s state, making the
    file a checkpoint to resume from). ``extra`` is stored in the metadata as is."""
    if isinstance(learner, FlatQLearner):
        meta = {"kind": "flat_q", "signature": f"flat:{learner.info.n_states}x{learner.info.n_actions}"}
    else:
        meta = {"kind": learner.variant, "signature": learner.hierarchy.signature(),
                "nodes": [n.name for n in learner.hierarchy.nodes]}
    meta.update(episodes=learner.episodes, total_steps=learner.total_steps, gamma=learner.gamma)
    if stream is not None:
        meta["stream"] = stream.get_state()
    if extra:
        meta["extra"] = extra
    return save_arrays(path, learner.tables(), meta)


def load_learner(path: str | os.PathLike, learner, *, stream=None) -> dict:
    """Load tables saved by :func:`save_learner` into a learner built for the same hierarchy
    (and variant); restore ``stream`` too if given and saved. Returns the metadata."""
    if isinstance(learner, FlatQLearner):
        kind, sig = "flat_q", f"flat:{learner.info.n_states}x{learner.info.n_actions}"
    else:
        kind, sig = learner.variant, learner.hierarchy.signature()
    arrays, meta = load_arrays(path, kind=kind, signature=sig)
    for key in ("episodes", "total_steps"):
        if not isinstance(meta.get(key), int) or isinstance(meta.get(key), bool):
            raise PolicyFileError(path, f"the metadata has no integer {key!r}; not a complete "
                                        "policy file")
    try:
        learner.set_tables(arrays)
    except (KeyError, ValueError) as err:
        raise PolicyFileError(path, f"the tables do not fit this learner ({err})") from None
    learner.episodes = meta["episodes"]
    learner.total_steps = meta["total_steps"]
    if stream is not None:
        if "stream" not in meta:
            raise PolicyFileError(path, "no random-stream state saved (not a checkpoint)")
        stream.set_state(meta["stream"])
    return meta
