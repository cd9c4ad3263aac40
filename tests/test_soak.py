"""scripts/soak.py: the accounting of a soak run (memory, descriptors, leftovers, identical
metrics) on three short missions, and each stated bound failing when broken."""

from scripts import soak


def test_three_missions_are_measured_and_pass_the_stated_bounds(tmp_path, capsys):
    report = tmp_path / "soak.md"
    argv = ["--missions", "3", "--max-sim-time", "1", "--quiet", "--out", str(tmp_path / "o"),
            "--report", str(report), "--rss-bound-mb", "1000"]  # the bound: the next tests
    assert soak.main(argv) == 0
    text = report.read_text()
    assert "| 1 |" in text and "| 2 |" in text and "| 3 |" in text  # after each mission
    assert "before the first" in text and "**no**" not in text
    assert "memory growth per mission after the first <= 1000 MB" in text
    files = sorted(p.name for p in (tmp_path / "o" / "mission").iterdir())
    assert files == sorted(soak.SET_FILES)  # the set, its lock and manifest: nothing else


def test_the_measurement_points_are_the_first_the_quarters_and_the_last():
    assert soak.checkpoints(3) == [1, 2, 3]
    assert soak.checkpoints(200) == [1, 50, 100, 150, 200]


def test_leftovers_name_temporary_and_stray_files(tmp_path):
    tmp, out = tmp_path / "tmp", tmp_path / "out"
    (tmp / "sub").mkdir(parents=True)
    out.mkdir()
    (tmp / "sub" / "x.bin").write_bytes(b"")
    (out / "metrics.json").write_text("{}")
    (out / ".mission.staging").mkdir()
    assert soak.leftovers(tmp, out) == ["tmp: sub", "tmp: sub/x.bin", "out: .mission.staging"]


def test_each_bound_fails_when_broken():
    def row(k, rss, fds, left=()):
        return {"mission": k, "rss_mb": rss, "fds": fds, "leftovers": list(left)}
    good = {"rows": [row(1, 100.0, 8), row(11, 150.0, 8)], "differing": [], "failures": {}}
    assert [ok for _, ok, _ in soak.verdicts(good, bound_mb=5.0)] == [True] * 5
    assert not soak.verdicts(good, bound_mb=4.9)[0][1]  # 5 MB a mission over 10 missions
    bad = {"rows": [row(1, 100.0, 8), row(11, 100.0, 9, ["tmp: x"])], "differing": [7],
           "failures": {"mission 3: explored.png": "RuntimeError"}}
    assert [ok for _, ok, _ in soak.verdicts(bad, bound_mb=5.0)] == [True, False, False, False,
                                                                     False]
