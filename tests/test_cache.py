"""worlds.cache: the per-user cache folder, content-hash names checked on every use, the bound."""

import os
from pathlib import Path

import pytest

from worlds.cache import APP_NAME, FileCache, cache_root, content_hash


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv("USAR_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_cache_root_is_per_user_with_the_env_override(tmp_path, monkeypatch):
    monkeypatch.delenv("USAR_CACHE_DIR", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_root() == tmp_path / "home" / ".cache" / APP_NAME
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/ignored")  # the XDG spec: absolute only
    assert cache_root() == tmp_path / "home" / ".cache" / APP_NAME
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_root() == tmp_path / "xdg" / APP_NAME
    monkeypatch.setenv("USAR_CACHE_DIR", str(tmp_path / "mine"))
    assert cache_root() == tmp_path / "mine"
    folder = FileCache("worlds", suffix=".sdf").folder
    assert folder == tmp_path / "mine" / "worlds" and folder.is_dir()
    assert oct(folder.stat().st_mode & 0o777) == oct(0o700)


def test_path_for_names_by_content_and_replaces_a_planted_file(root):
    cache = FileCache("meshes", suffix=".obj")
    path = cache.path_for("mesh", "v 0 0 0\n")
    assert path.parent == root / "meshes" and path.read_text() == "v 0 0 0\n"
    digest = content_hash("v 0 0 0\n".encode())
    assert path.name == f"mesh-{digest[:32]}.obj"
    inode = path.stat().st_ino
    assert cache.path_for("mesh", "v 0 0 0\n") == path and path.stat().st_ino == inode
    path.write_text("v 9 9 9\n")  # planted under the right name
    assert cache.path_for("mesh", "v 0 0 0\n") == path and path.read_text() == "v 0 0 0\n"
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary file left


def test_path_made_generates_once_and_checks_the_file_every_time(root):
    cache, calls = FileCache("worlds", suffix=".sdf"), []

    def make():
        calls.append(1)
        return "<sdf/>"

    path = cache.path_made("w", "key1", make)
    assert cache.path_made("w", "key1", make) == path and len(calls) == 1
    path.write_text("<sdf><planted/></sdf>")
    assert cache.path_made("w", "key1", make) == path and path.read_text() == "<sdf/>"
    assert len(calls) == 2
    path.unlink()  # evicted by another process
    assert cache.path_made("w", "key1", make).read_text() == "<sdf/>" and len(calls) == 3


def test_the_bound_evicts_the_oldest_files(root):
    cache = FileCache("meshes", suffix=".obj", max_files=3, max_bytes=10_000)
    paths = []
    for i in range(5):
        paths.append(cache.path_for("m", f"v {i}\n"))
        os.utime(paths[-1], ns=(i * 10**9, i * 10**9))  # distinct ages, oldest first
    assert cache.files() == paths[2:]
    # Using a file makes it the newest, so it survives the next eviction.
    assert cache.path_for("m", "v 2\n") == paths[2]
    paths.append(cache.path_for("m", "v 5\n"))
    assert set(cache.files()) == {paths[2], paths[4], paths[5]}
    # The byte bound: 3 files of 600 bytes under a 1,000-byte bound leave the newest alone.
    small = FileCache("big", suffix=".obj", max_files=100, max_bytes=1000)
    made = [small.path_for("b", f"{i}" * 600) for i in range(3)]
    assert small.files() == [made[-1]]
    (root / "big" / "notes.txt").write_text("x" * 5000)  # other files are not the cache's
    small.evict()
    assert (root / "big" / "notes.txt").exists()


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="kind"):
        FileCache("../up", suffix=".sdf")
    with pytest.raises(ValueError, match="suffix"):
        FileCache("worlds", suffix="sdf")
    with pytest.raises(ValueError, match="max_files"):
        FileCache("worlds", suffix=".sdf", max_files=0)
    assert isinstance(cache_root(), Path)
