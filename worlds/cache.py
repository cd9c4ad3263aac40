"""FileCache: a per-user folder of generated files that a planted or stale file cannot poison.

Drake parses worlds and meshes from files, so the generated SDF of a world
(:func:`worlds.sdf.world_sdf_path`) and the merged perception meshes
(:mod:`diagrams.static_geometry`) are written to a cache folder and handed to Drake by path.

Where: :func:`cache_root` = ``$USAR_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/usar-maxq`` (an
absolute ``XDG_CACHE_HOME`` only, as the XDG spec says), else ``~/.cache/usar-maxq``; each cache
has a subfolder of its own (``worlds``, ``meshes``). Folders are made with mode 0700 and files
are written to a private temporary file then renamed over their name (atomic), so a reader never
sees a half-written file. The root is read at every call, so a changed environment takes effect.

Trust: a file is named by the SHA-256 of its *content* (``<stem>-<hash>.<suffix>``) and used only
if its bytes are the ones this process generated: :meth:`FileCache.path_for` compares the file
with the text it is given and rewrites it if they differ; :meth:`FileCache.path_made` remembers
per process which content hash a generator's inputs (``key``: a hash of everything that
generated the text) gave, generates the text only the first time, and on every later call
checks the file's hash against the remembered one. So a file planted under the right name with
other content, or left by an older generator, is replaced, never parsed.

Bound: after each write the oldest files (by modification time; a file used is touched, so this
is least recently used) are deleted until at most ``max_files`` files and ``max_bytes`` bytes are
left (:data:`DEFAULT_MAX_FILES`, :data:`DEFAULT_MAX_BYTES`); the file just written or used is
never deleted. Another process's deletion is harmless: a missing file is generated again.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from fileio import write_bytes

APP_NAME = "usar-maxq"
DEFAULT_MAX_FILES = 256  # files per cache folder
DEFAULT_MAX_BYTES = 256 * 1024 * 1024  # bytes per cache folder
_HASH_CHARS = 32  # hex digits of the content hash in a file name


def cache_root() -> Path:
    """The cache root: ``$USAR_CACHE_DIR``, else ``$XDG_CACHE_HOME/usar-maxq``, else
    ``~/.cache/usar-maxq`` (not created here)."""
    override = os.environ.get("USAR_CACHE_DIR")
    if override:
        return Path(override)
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg and os.path.isabs(xdg):
        return Path(xdg) / APP_NAME
    return Path.home() / ".cache" / APP_NAME


def content_hash(data: bytes) -> str:
    """The SHA-256 hex digest of ``data``."""
    return hashlib.sha256(data).hexdigest()


class FileCache:
    """One cache folder (``cache_root() / kind``) of files named by their content hash.

    Args:
        kind: the subfolder's name (``"worlds"``, ``"meshes"``).
        suffix: the files' extension, with its dot (``".sdf"``).
        max_files, max_bytes: the bound kept after every write (see the module docstring).
    """

    def __init__(self, kind: str, *, suffix: str, max_files: int = DEFAULT_MAX_FILES,
                 max_bytes: int = DEFAULT_MAX_BYTES):
        if not kind or os.sep in kind or kind.startswith("."):
            raise ValueError(f"FileCache: kind must be a plain folder name, got {kind!r}")
        if not suffix.startswith("."):
            raise ValueError(f"FileCache: suffix must start with '.', got {suffix!r}")
        if max_files < 1 or max_bytes < 1:
            raise ValueError(f"FileCache: max_files and max_bytes must be >= 1, got "
                             f"{max_files!r}, {max_bytes!r}")
        self.kind, self.suffix = kind, suffix
        self.max_files, self.max_bytes = int(max_files), int(max_bytes)
        self._made: dict[str, str] = {}  # generator key -> content hash made by this process

    @property
    def folder(self) -> Path:
        """The cache folder, made (mode 0700) if missing."""
        path = cache_root() / self.kind
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
        return path

    def _name(self, stem: str, digest: str) -> str:
        return f"{stem}-{digest[:_HASH_CHARS]}{self.suffix}"

    def path_for(self, stem: str, text: str) -> Path:
        """The cached file holding exactly ``text`` (written unless a file with these bytes is
        there already)."""
        data = text.encode()
        digest = content_hash(data)
        return self._ensure(self.folder / self._name(stem, digest), data, digest)

    def path_made(self, stem: str, key: str, make) -> Path:
        """The cached file of the text ``make()`` returns, for a generator whose inputs hash to
        ``key``: ``make`` runs once per key and process; afterwards the file is trusted only if
        its content hash is the one ``make``'s text had."""
        digest = self._made.get(key)
        if digest is not None:
            path = self.folder / self._name(stem, digest)
            if _file_hash(path) == digest:
                _touch(path)
                return path
        data = make().encode()
        digest = content_hash(data)
        path = self._ensure(self.folder / self._name(stem, digest), data, digest)
        self._made[key] = digest
        return path

    def _ensure(self, path: Path, data: bytes, digest: str) -> Path:
        if _file_hash(path) == digest:
            _touch(path)
            return path
        write_bytes(path, data)
        self.evict(keep=path)
        return path

    def files(self) -> list[Path]:
        """The cached files (temporary files aside), oldest first."""
        entries = []
        for p in self.folder.iterdir():
            if p.name.startswith(".") or p.suffix != self.suffix:
                continue
            try:
                st = p.stat()
            except FileNotFoundError:
                continue  # deleted by another process meanwhile
            entries.append((st.st_mtime_ns, p.name, p, st.st_size))
        return [p for *_, p, _ in sorted(entries)]

    def evict(self, keep: Path | None = None) -> list[Path]:
        """Deletes the oldest files beyond the bound (never ``keep``); returns those deleted."""
        files = [(p, _size(p)) for p in self.files()]
        count, total = len(files), sum(size for _, size in files)
        deleted = []
        for p, size in files:
            if count <= self.max_files and total <= self.max_bytes:
                break
            if keep is not None and p == keep:
                continue
            p.unlink(missing_ok=True)
            deleted.append(p)
            count, total = count - 1, total - size
        return deleted


def _file_hash(path: Path) -> str | None:
    try:
        return content_hash(path.read_bytes())
    except (FileNotFoundError, IsADirectoryError, PermissionError):
        return None


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except FileNotFoundError:
        return 0


def _touch(path: Path) -> None:
    try:
        os.utime(path)
    except OSError:
        pass  # a read-only or vanished file: still correct, only the eviction order suffers


__all__ = ["APP_NAME", "DEFAULT_MAX_BYTES", "DEFAULT_MAX_FILES", "FileCache", "cache_root",
           "content_hash"]
