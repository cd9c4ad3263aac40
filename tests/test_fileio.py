"""fileio: atomic writes replace a file whole, and a failure mid-write leaves the old one."""

import csv
import os

import pytest

from fileio import atomic_path, open_atomic, write_bytes, write_text


def test_write_text_and_bytes_replace_the_file(tmp_path):
    path = tmp_path / "a.json"
    assert write_text(path, "old\n") == path
    write_text(path, "new\n")
    assert path.read_text() == "new\n"
    write_bytes(tmp_path / "b.bin", b"\x00\x01")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.bin"]  # no temp left


def test_a_failure_mid_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "table.csv"
    write_text(path, "a,b\n1,2\n")
    with pytest.raises(RuntimeError, match="disk full"):
        with open_atomic(path, newline="") as f:
            csv.writer(f).writerow(["x", "y"])
            f.flush()  # half the new file is on disk
            raise RuntimeError("disk full")
    assert path.read_text() == "a,b\n1,2\n"
    assert [p.name for p in tmp_path.iterdir()] == ["table.csv"]


def test_a_failed_first_write_creates_nothing(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(tmp_path / "plot.png") as tmp:
            tmp.write_bytes(b"partial")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_the_temporary_file_is_beside_the_target_and_keeps_its_suffix(tmp_path):
    with atomic_path(tmp_path / "plot.png") as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".png" and tmp.name.startswith(".")
        assert not (tmp_path / "plot.png").exists()  # nothing is visible while writing
        tmp.write_bytes(b"png")
    assert (tmp_path / "plot.png").read_bytes() == b"png"


def test_the_new_file_gets_the_usual_permissions(tmp_path):
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    write_text(tmp_path / "atomic.txt", "x")
    assert os.stat(tmp_path / "atomic.txt").st_mode == os.stat(plain).st_mode


def test_open_atomic_takes_write_modes_only(tmp_path):
    with pytest.raises(ValueError, match="mode"):
        with open_atomic(tmp_path / "x", "a"):
            pass
