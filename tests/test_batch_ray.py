"""Batches on this machine and on Ray (diagrams/mission_batch.py and its backends): a failed,
timed-out or crashed mission is recorded with its error and the batch goes on; --resume reruns
only the failed and missing missions; --shard K/N partitions a batch; a mission's files come back
to the driver; the policy travels as bytes; evaluate.py's shards hold whole maps. Then a local
Ray cluster (2 CPUs, no dashboard, started here) runs four short World 1 missions of
scripts/table7.py whose metrics, time series and tables equal those of --backend local, and a
Ray task whose worker dies is retried, then recorded as failed.

The two Ray tests are marked slow (``-m slow``): the file's CPU time was about 15 s, about 12 s
of it theirs (the cluster's start, its workers' imports, four 4-simulated-second missions run
twice), and they took over a minute of wall time on a shared 2-core machine. The local-backend
tests before them check the same logic (failures, crashes, timeouts, resume, shards, files
returned to the driver, evaluate.py's shards by map and resume) in about 5 s of CPU."""

import csv
import json
import os
import signal
import sys
import time
from pathlib import Path

import pytest

from diagrams import batch_local, cli
from diagrams.batch_state import BatchState, Shard, fingerprint
from diagrams.mission_batch import BatchFailed, BatchOptions, run_jobs
from diagrams.shipped_file import ShippedFile
from scripts import evaluate, table7
from scripts.batch_throughput import untimed_files

UNTIMED = ("wall_time_s", "real_time_factor")


def _job(x, out):
    """A toy mission: x == 3 raises, 4 kills its worker, 5 hangs (its alarm stops it), 6 hangs
    ignoring the alarm (the backend kills it); otherwise it writes a file and returns x * x."""
    if x == 3:
        raise ValueError("three")
    if x == 4:
        os._exit(7)
    if x == 5:
        time.sleep(60)
    if x == 6:
        signal.signal(signal.SIGALRM, signal.SIG_IGN)
        time.sleep(60)
    (Path(out) / "sub").mkdir(parents=True, exist_ok=True)
    (Path(out) / "sub" / f"f{x}.txt").write_text(str(x))
    return {"x": x * x, "pair": (x, x)}


def test_local_processes_record_errors_timeouts_and_crashes_and_go_on(tmp_path, monkeypatch):
    monkeypatch.setattr(batch_local, "HARD_KILL_GRACE_S", 0.5)
    out = tmp_path / "out"
    batch = BatchOptions(timeout=1.0, state=tmp_path / "state.json")
    results = run_jobs(_job, [(x, out) for x in range(8)], jobs=2, progress=False,
                       batch=batch, out_arg=1, keys=[f"x{x}" for x in range(8)])
    # Results pass through JSON (what the state file keeps): the tuple comes back a list.
    assert results == [{"x": 0, "pair": [0, 0]}, {"x": 1, "pair": [1, 1]},
                       {"x": 4, "pair": [2, 2]}, None, None, None, None,
                       {"x": 49, "pair": [7, 7]}]
    assert sorted(p.name for p in (out / "sub").iterdir()) == ["f0.txt", "f1.txt", "f2.txt",
                                                                "f7.txt"]
    state = json.loads((tmp_path / "state.json").read_text())
    done = [j for j in state["jobs"].values() if j["status"] == "done"]
    assert len(done) == 4 and all(0 <= j["cpu_s"] < 5 for j in done)  # the worker's CPU time
    failed = {j["key"]: j for j in state["jobs"].values() if j["status"] == "failed"}
    assert {k: (j["kind"], j["attempts"]) for k, j in failed.items()} == {
        "x3": ("error", 1), "x4": ("crashed", 1), "x5": ("timeout", 1), "x6": ("timeout", 1)}
    assert failed["x3"]["error"] == "ValueError: three" and "_job" in failed["x3"]["traceback"]
    assert "exit code 7" in failed["x4"]["error"] and "2 attempt(s)" in failed["x4"]["error"]
    assert "killed" in failed["x6"]["error"] and "killed" not in failed["x5"]["error"]


def test_in_this_process_the_alarm_stops_a_mission_and_the_batch_goes_on(tmp_path):
    state = tmp_path / "state.json"
    assert run_jobs(_job, [(5, tmp_path), (2, tmp_path)], jobs=1, progress=False, out_arg=1,
                    batch=BatchOptions(timeout=0.5, state=state)) == [None,
                                                                      {"x": 4, "pair": [2, 2]}]
    (record,) = BatchState(state, resume=True).failed()
    assert record["kind"] == "timeout" and "time.sleep" in record["traceback"]


def test_one_progress_bar_shows_missions_per_second_the_eta_and_the_failures(tmp_path, capsys):
    run_jobs(_job, [(x, tmp_path) for x in (1, 3, 2)], jobs=1, out_arg=1, desc="batch",
             batch=BatchOptions(state=tmp_path / "state.json"))
    err = capsys.readouterr().err
    last = err.replace("\r", "\n").strip().splitlines()
    bar = [line for line in last if line.startswith("batch:")][-1]
    assert "3/3 [" in bar and "<00:00" in bar and "mission/s" in bar and "failed=1" in bar
    assert "1 of 3 missions failed" in err and "ValueError: three" in err


def test_without_batch_options_a_failure_is_raised_after_the_batch(tmp_path):
    with pytest.raises(BatchFailed, match="x3|ValueError: three"):
        run_jobs(_job, [(x, tmp_path) for x in (1, 3, 2)], jobs=2, progress=False)
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["f1.txt", "f2.txt"]
    with pytest.raises(ValueError, match="three"):  # in this process: the error itself
        run_jobs(_job, [(3, tmp_path)], jobs=1, progress=False)


def test_resume_reruns_only_the_failed_and_missing_missions(tmp_path):
    calls = []

    def flaky(x, fail):
        calls.append(x)
        if x in fail:
            raise RuntimeError(f"mission {x} failed")
        return x + 100

    state = tmp_path / "state.json"
    first = run_jobs(flaky, [(x, {1}) for x in range(3)], jobs=1, progress=False,
                     batch=BatchOptions(state=state))
    assert first == [100, None, 102] and calls == [0, 1, 2]
    calls.clear()
    seen = []
    # Mission 3 is new (missing), mission 1 failed: they run. 0 and 2 are done: not run again,
    # but their results reach on_result and the returned list.
    again = run_jobs(flaky, [(x, {1}) for x in range(4)], jobs=1, progress=False,
                     batch=BatchOptions(state=state, resume=True), on_result=lambda i, r:
                     seen.append(i))
    assert calls == [1, 3] and again == [100, None, 102, 103]
    assert sorted(seen) == [0, 2, 3]
    records = BatchState(state, resume=True).failed()
    assert [(r["error"], r["attempts"]) for r in records] == [("RuntimeError: mission 1 failed",
                                                              2)]
    # A changed argument is another job: it runs again.
    calls.clear()
    run_jobs(flaky, [(x, set()) for x in range(4)], jobs=1, progress=False,
             batch=BatchOptions(state=state, resume=True))
    assert calls == [0, 1, 2, 3]
    calls.clear()
    run_jobs(flaky, [(x, set()) for x in range(4)], jobs=1, progress=False,
             batch=BatchOptions(state=state, resume=True))
    assert calls == []


def test_shards_partition_a_batch_and_keep_groups_whole(tmp_path):
    args = [(x,) for x in range(10)]
    parts = [run_jobs(lambda x: x, args, jobs=1, progress=False,
                      batch=BatchOptions(shard=Shard(k, 3))) for k in (1, 2, 3)]
    ran = [[r for r in part if r is not None] for part in parts]
    assert ran == [[0, 3, 6, 9], [1, 4, 7], [2, 5, 8]]
    groups = [x // 2 for x in range(10)]  # jobs 2g and 2g+1 share group g
    by_group = [[r for r in run_jobs(lambda x: x, args, jobs=1, progress=False,
                                     batch=BatchOptions(shard=Shard(k, 2)), groups=groups)
                 if r is not None] for k in (1, 2)]
    assert by_group == [[0, 1, 4, 5, 8, 9], [2, 3, 6, 7]]
    assert Shard(2, 4).state_file(tmp_path) == tmp_path / "batch_state.shard2of4.json"
    assert Shard.parse("2/4") == Shard(2, 4)
    for bad in ("0/4", "5/4", "2", "a/b"):
        with pytest.raises(Exception, match="not a shard"):
            Shard.parse(bad)


def test_the_batch_flags_of_the_command_line(tmp_path):
    p = cli.make_parser("x", parents=[cli.common(out=None, jobs=2, batch=True)])
    a = p.parse_args(["--backend", "ray", "--ray-address", "auto", "--shard", "2/4",
                      "--timeout", "90", "--resume"])
    assert (a.backend, a.ray_address, a.shard, a.timeout, a.resume) == (
        "ray", "auto", Shard(2, 4), 90.0, True)
    d = p.parse_args([])
    assert (d.backend, d.ray_address, d.shard, d.timeout, d.resume) == (
        "local", None, None, None, False)
    for bad in (["--shard", "5/4"], ["--backend", "slurm"], ["--timeout", "0"]):
        with pytest.raises(SystemExit):
            p.parse_args(bad)


def test_a_shipped_file_travels_as_bytes_and_keeps_its_name(tmp_path):
    src = tmp_path / "policy.npz"
    src.write_bytes(b"tables")
    f = ShippedFile.read(src)
    src.unlink()  # the job no longer needs the driver's disk
    assert str(f) == str(src) and Path(f).read_bytes() == b"tables"
    assert Path(f).name == "policy.npz" and f.sha256 in os.fspath(f)
    other = ShippedFile(name=str(src), data=b"other tables")
    assert fingerprint([f, 1]) != fingerprint([other, 1])
    assert fingerprint([f, 1, tmp_path], out_arg=2) == fingerprint([f, 1, tmp_path / "moved"],
                                                                   out_arg=2)


def _missions(folder: Path) -> list[dict]:
    return sorted(untimed_files(folder)["missions.csv"], key=lambda r: (r["map"], r["method"]))


def test_evaluate_shards_hold_whole_maps_and_resume_runs_nothing_done(tmp_path, monkeypatch):
    argv = ["--maps", "3", "--seed", "0", "--methods", "frontier", "maxq", "--mode",
            "autonomous", "--policy", "policies/usar_maxq.npz", "--quiet"]
    repo = Path(__file__).resolve().parents[1]
    monkeypatch.chdir(repo)
    assert evaluate.main(argv + ["--out", str(tmp_path / "all")]) == 0
    parts = []
    for k in (1, 2):
        assert evaluate.main(argv + ["--out", str(tmp_path / "parts"), "--shard", f"{k}/2"]) == 0
        parts.append(_missions(tmp_path / "parts"))
        summary = json.loads((tmp_path / "parts" / "summary.json").read_text())
        # Every map of the shard has both methods: the pairs are whole.
        assert summary["paired"]["maxq-frontier/autonomous/1"]["time_to_90_s"]["missions"] <= \
            len(parts[-1]) // 2
    assert [r["map"] for r in parts[0]] == ["0", "0", "2", "2"]
    assert [r["map"] for r in parts[1]] == ["1", "1"]
    assert sorted(parts[0] + parts[1], key=lambda r: (r["map"], r["method"])) == \
        _missions(tmp_path / "all")

    def no_run(*args):
        raise AssertionError(f"--resume ran {args[:3]}")

    monkeypatch.setattr(evaluate, "run_cell", no_run)
    before = untimed_files(tmp_path / "all")
    assert evaluate.main(argv + ["--out", str(tmp_path / "all"), "--resume"]) == 0
    assert untimed_files(tmp_path / "all") == before


def _fake_mission(world, config, policy, seed, max_sim_time, out):
    """A table7 mission without physics: its files and row from made-up metrics."""
    folder = out / f"{world}_{config}"
    folder.mkdir(parents=True)
    (folder / "timeseries.csv").write_text("time_s,explored_fraction\n0,0\n9,1\n")
    assert Path(policy).read_bytes() == Path(str(policy)).read_bytes()  # shipped: same bytes
    return table7.table_row(world, config, seed, {
        "explored_fraction": 1.0, "sim_time_s": 100.0 + seed, "finished": True,
        "time_to_coverage_s": {"1": 90.0}, "victims_found": 0, "victims_total": 0,
        "false_tags": 0, "collisions": 0, "incapacitations": 0, "human_requests": 0,
        "real_time_factor": 5.0})


def test_a_table7_shard_writes_only_its_missions(tmp_path, monkeypatch):
    monkeypatch.setattr(table7, "run_one", _fake_mission)
    out = tmp_path / "t7"
    assert table7.main(["--world", "world1", "--configs", "1-auto", "--seeds", "0-3",
                        "--jobs", "1", "--quiet", "--out", str(out), "--shard", "2/2"]) == 0
    assert [p.name for p in sorted(out.iterdir()) if (p / "table7.csv").exists()] == ["s1", "s3"]
    assert (out / "s3" / "world1_1-auto" / "timeseries.csv").exists()
    assert not (out / "s0" / "world1_1-auto").exists()
    assert (out / "batch_state.shard2of2.json").exists()
    with open(out / "table7_seeds.csv", newline="") as f:
        assert [r["seed"] for r in csv.DictReader(f)] == ["1", "3"]


# ---- a local Ray cluster -------------------------------------------------------------------

@pytest.fixture(scope="module")
def ray_cluster():
    ray = pytest.importorskip("ray")
    # Ray's pickler ships this test module's functions by value (workers cannot import it).
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False,
             logging_level="WARNING")
    yield ray
    ray.shutdown()
    ray.cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


def _table7_files(out: Path) -> dict:
    """Every mission file and table of a table7 run, wall-time figures removed."""
    files = {}
    for path in sorted(out.rglob("*")):
        rel = path.relative_to(out).as_posix()
        if path.suffix == ".json" and path.name != "batch_state.json":
            files[rel] = {k: v for k, v in json.loads(path.read_text()).items()
                          if k not in UNTIMED}
        elif path.name == "table7.csv":
            with open(path, newline="") as f:
                files[rel] = [{k: v for k, v in r.items() if k not in UNTIMED}
                              for r in csv.DictReader(f)]
        elif path.suffix in (".csv", ".png"):
            files[rel] = path.read_bytes()
    return files


@pytest.mark.slow
def test_ray_runs_four_missions_equal_to_the_local_backend(ray_cluster, tmp_path):
    argv = ["--world", "world1", "--configs", "1-auto", "1-semi", "--seeds", "0-1",
            "--max-sim-time", "4", "--quiet"]
    assert table7.main(argv + ["--out", str(tmp_path / "ray"), "--backend", "ray"]) == 0
    assert table7.main(argv + ["--out", str(tmp_path / "local"), "--jobs", "1"]) == 0
    ray_files, local_files = _table7_files(tmp_path / "ray"), _table7_files(tmp_path / "local")
    assert len([k for k in ray_files if k.endswith("metrics.json")]) == 4
    assert ray_files == local_files
    m = ray_files["s1/world1_1-semi/metrics.json"]
    assert m["seed"] == 1 and m["policy"].endswith("policies/usar_maxq.npz")
    assert m["sim_time_s"] > 3.9


def _dies(x, marker):
    """A task whose worker dies: always (x == 0), or on its first attempt only (x == 1)."""
    if x == 0 or not Path(marker).exists():
        Path(marker).touch()
        os._exit(3)
    return x


@pytest.mark.slow
def test_a_ray_worker_that_dies_is_retried_then_recorded_as_failed(ray_cluster, tmp_path):
    state = tmp_path / "state.json"
    results = run_jobs(_dies, [(0, tmp_path / "m0"), (1, tmp_path / "m1")], jobs=2,
                       progress=False, keys=["always", "once"],
                       batch=BatchOptions(backend="ray", state=state))
    assert results == [None, 1]  # "once" died, was retried and returned
    (record,) = BatchState(state, resume=True).failed()
    assert record["key"] == "always" and record["kind"] == "crashed"
    assert "WorkerCrashedError" in record["error"]
