"""fileio.output_set: a run's files are committed as one set; a crash at any step of the commit
leaves the old set, the new set, or a journal that recovery completes; a file that cannot be
written does not lose the others; a folder that cannot hold the set fails before any work."""

import os

import pytest

from fileio import OutputFolderError, output_set, read_manifest, recover
from fileio.output_set import set_paths, sha256

FILES = ("a.json", "b.csv", "c.png")


def _write(folder, tag: str, names=FILES, **kwargs):
    """One run writing ``names`` (content ``tag:name``); returns the staged set."""
    with output_set(folder, "run", members=FILES, **kwargs) as stage:
        for name in names:
            with stage.member(name):
                stage.path(name).write_text(f"{tag}:{name}")
    return stage


def _visible(folder) -> dict:
    return {p.name: p.read_text() for p in sorted(folder.iterdir()) if not p.name.startswith(".")}


def _whole(tag: str, names=FILES) -> dict:
    return {n: f"{tag}:{n}" for n in names}


def test_a_set_is_written_with_its_manifest_and_nothing_else_left(tmp_path):
    stage = _write(tmp_path, "A")
    assert _visible(tmp_path) == _whole("A") and stage.failures == {}
    manifest = read_manifest(tmp_path, "run")
    assert manifest["run"] == stage.run
    assert {n: m["sha256"] for n, m in manifest["members"].items()} == \
        {n: sha256(tmp_path / n) for n in FILES}
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == \
        [".run.lock", ".run.set.json"]  # no staging or commit folder left
    assert stage.paths == {n: tmp_path / n for n in FILES}


def test_a_member_that_fails_is_recorded_and_the_old_one_is_not_kept_beside_the_new(tmp_path):
    _write(tmp_path, "A")
    with output_set(tmp_path, "run", members=FILES) as stage:
        for name in FILES:
            with stage.member(name):
                if name == "c.png":
                    raise RuntimeError("cannot draw")
                stage.path(name).write_text(f"B:{name}")
    assert _visible(tmp_path) == _whole("B", FILES[:2])  # A's c.png is gone, not mixed in
    assert stage.failures == {"c.png": "RuntimeError: cannot draw"}
    assert read_manifest(tmp_path, "run")["failures"] == stage.failures


def test_a_member_the_block_forgot_to_write_fails(tmp_path):
    with output_set(tmp_path, "run") as stage:
        with stage.member("a.json"):
            pass
    assert stage.failures == {"a.json": "not written"}


def test_a_run_that_fails_before_writing_anything_keeps_the_previous_set(tmp_path):
    _write(tmp_path, "A")
    with pytest.raises(KeyboardInterrupt):
        with output_set(tmp_path, "run", members=FILES):
            raise KeyboardInterrupt  # killed during the work
    assert _visible(tmp_path) == _whole("A")
    assert not set_paths(tmp_path, "run")["staging"].exists()


def test_a_run_that_fails_late_commits_what_it_wrote(tmp_path):
    _write(tmp_path, "A")
    with pytest.raises(RuntimeError, match="late"):
        with output_set(tmp_path, "run", members=FILES) as stage:
            with stage.member("a.json"):
                stage.path("a.json").write_text("B:a.json")
            raise RuntimeError("late")
    assert _visible(tmp_path) == _whole("B", ["a.json"])


def test_a_staging_folder_left_by_a_kill_is_discarded_by_the_next_run(tmp_path):
    _write(tmp_path, "A")
    staging = set_paths(tmp_path, "run")["staging"]
    staging.mkdir()
    (staging / "a.json").write_text("killed:a.json")  # a run killed before its commit
    assert _visible(tmp_path) == _whole("A")
    assert recover(tmp_path, "run") == "discarded staging"
    assert not staging.exists() and _visible(tmp_path) == _whole("A")


@pytest.mark.parametrize("crash_at", range(5))
def test_a_crash_at_any_step_of_the_commit_is_old_new_or_completed_by_recovery(
        tmp_path, monkeypatch, crash_at):
    """``crash_at``: the number of renames that succeed before the process dies
    (KeyboardInterrupt stands for SIGKILL): the journal's, the commit point's (the second), the
    two members', the manifest's."""
    _write(tmp_path, "A", names=FILES)
    calls = {"n": 0}
    real_replace, real_rename = os.replace, os.rename

    def dying(real):
        def call(src, dst):
            if calls["n"] == crash_at:
                raise KeyboardInterrupt
            calls["n"] += 1
            return real(src, dst)
        return call
    monkeypatch.setattr(os, "replace", dying(real_replace))
    monkeypatch.setattr(os, "rename", dying(real_rename))
    with pytest.raises(KeyboardInterrupt):
        _write(tmp_path, "B", names=FILES[:2])  # B has no c.png: A's must go
    monkeypatch.undo()
    visible = _visible(tmp_path)
    committed = set_paths(tmp_path, "run")["commit"].is_dir()
    assert visible in (_whole("A"), _whole("B", FILES[:2])) or committed
    assert recover(tmp_path, "run") in ("rolled forward", "discarded staging", "nothing")
    after = _visible(tmp_path)
    assert after == (_whole("B", FILES[:2]) if crash_at >= 2 else _whole("A"))
    assert _write(tmp_path, "C").failures == {} and _visible(tmp_path) == _whole("C")


def test_a_member_outside_the_folder_joins_the_set_and_a_bad_one_fails_alone(tmp_path):
    elsewhere = tmp_path / "html" / "replay.html"
    blocked = tmp_path / "a-file"
    blocked.write_text("x")
    with output_set(tmp_path / "out", "run", members=FILES) as stage:
        for target in ("a.json", elsewhere, blocked / "replay.html"):
            with stage.member(target):
                stage.path(target).write_text("B")
    assert elsewhere.read_text() == "B" and (tmp_path / "out" / "a.json").read_text() == "B"
    assert list(stage.failures) == [str(blocked / "replay.html")]
    assert stage.paths == {"a.json": tmp_path / "out" / "a.json", str(elsewhere): elsewhere}
    assert [p.name for p in elsewhere.parent.iterdir()] == ["replay.html"]  # no .pending left


def test_a_folder_that_cannot_hold_the_set_fails_before_the_work(tmp_path):
    file = tmp_path / "out"
    file.write_text("a file, not a folder")
    with pytest.raises(OutputFolderError, match="cannot write into it"):
        with output_set(file, "run"):
            raise AssertionError("the work must not start")


def test_a_second_run_into_the_same_set_is_refused_while_the_first_writes(tmp_path):
    with output_set(tmp_path, "run"):
        with pytest.raises(OutputFolderError, match="another run is writing"):
            with output_set(tmp_path, "run"):
                pass
    _write(tmp_path, "A")  # the lock is released with the run
