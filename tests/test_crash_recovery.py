"""Crash tests: a mission process and a training process SIGKILLed at random (seeded) moments.

After every kill the output folder holds the previous complete set of files or the new complete
set, never a mixture (``fileio.output_set``; a kill inside the commit's renames leaves a journal
that the next run, here :func:`fileio.recover`, completes - counted separately), and
``train_maxq.py --resume`` after the kills reproduces the uninterrupted run bit for bit (the
policy's tables and metadata but its wall time, the curve CSV and its plot).

Half the kills fall anywhere in the process's life, half after its output set was opened (the
simulation or training, then the writes: the part where files change). The default set kills
each process 3 times; ``-m slow`` runs 20 kills each. A run that fails late (a figure that
cannot be drawn, an html path that cannot be written) keeps the files it measured.
"""

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from diagrams import mission_runner
from diagrams.mission_runner import MISSION_FILES
from fileio import read_manifest, recover
from fileio.output_set import set_paths, sha256
from maxq.persistence import load_arrays
from scripts import run_mission as run_mission_script
from scripts import train_maxq

REPO = Path(__file__).resolve().parents[1]
POLICY = REPO / "policies" / "usar_maxq.npz"
ENV = {**os.environ, "PYTHONPATH": str(REPO)}
TIMING = ("wall_time_s", "steps_per_s", "real_time_factor")
TRAIN_FILES = ("usar_maxq.npz", "usar_maxq.curve.csv", "usar_maxq.curve.png")


def mission_cmd(out: Path, seconds: float) -> list[str]:
    return [sys.executable, str(REPO / "scripts" / "run_mission.py"), "--world", "world1",
            "--quiet", "--policy", str(POLICY), "--max-sim-time", str(seconds), "--out", str(out)]


def train_cmd(out: Path, seed: int, resume: bool = False) -> list[str]:
    return [sys.executable, str(REPO / "scripts" / "train_maxq.py"), "--maps", "2", "--trials",
            "8", "--checkpoint-every", "2", "--quiet", "--seed", str(seed), "--out", str(out)] \
        + (["--resume"] if resume else [])


def _start(cmd) -> subprocess.Popen:
    return subprocess.Popen(cmd, env=ENV, cwd=REPO, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)


def _wait_for(proc: subprocess.Popen, path: Path) -> bool:
    """Polls until ``path`` exists (True) or ``proc`` ends (False)."""
    while not path.exists():
        if proc.poll() is not None:
            return False
        time.sleep(0.005)
    return True


def timed_run(cmd, staging: Path) -> tuple[float, float]:
    """Runs ``cmd`` to completion; returns its wall time and when its ``staging`` folder
    appeared (the output set opened), in seconds from its start."""
    t0 = time.perf_counter()
    proc = _start(cmd)
    t_stage = time.perf_counter() - t0 if _wait_for(proc, staging) else 0.0
    _, err = proc.communicate()
    assert proc.returncode == 0, err
    return time.perf_counter() - t0, t_stage


def kill_at(cmd, rng: random.Random, i: int, total: float, t_stage: float,
            staging: Path) -> bool:
    """Starts ``cmd`` and SIGKILLs it: kill ``i`` even at a uniform moment of its life
    (``total`` s), odd at a uniform moment after its ``staging`` folder appeared. Returns whether
    the kill found the process alive."""
    proc = _start(cmd)
    if i % 2:
        delay = rng.uniform(0.0, max(0.05, total - t_stage))
        if not _wait_for(proc, staging):
            delay = 0.0
    else:
        delay = rng.uniform(0.0, total)
    time.sleep(delay)
    alive = proc.poll() is None
    if alive:
        os.kill(proc.pid, signal.SIGKILL)
    proc.communicate()
    return alive


def visible(folder: Path, names) -> dict:
    """The bytes of the set's files present in ``folder``."""
    return {n: (folder / n).read_bytes() for n in names if (folder / n).exists()}


def settle(folder: Path, name: str, state, counts: dict) -> str:
    """The folder's set after a kill ("previous" or "new", by ``state``): checked before and
    after recovery; a journal left mid-commit is counted and completed first."""
    if set_paths(folder, name)["commit"].is_dir():
        counts["mid-commit"] += 1
        recover(folder, name)
    before = state(folder)
    recover(folder, name)
    assert state(folder) == before
    counts[before] += 1
    return before


# ---- missions ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def missions(tmp_path_factory):
    """The previous complete set (a 2 s mission, in this process) and the new run's reference
    (4 s, a process: with its timings)."""
    root = tmp_path_factory.mktemp("missions")
    prev, ref = root / "previous", root / "reference"
    assert run_mission_script.main(mission_cmd(prev, 2.0)[2:]) == 0
    total, t_stage = timed_run(mission_cmd(ref, 4.0), set_paths(ref, "mission")["staging"])
    return {"root": root, "previous": prev, "reference": ref, "total": total,
            "t_stage": t_stage}


def _metrics_pinned(data: bytes) -> dict:
    return {k: v for k, v in json.loads(data).items() if k not in TIMING}


def mission_state(missions):
    previous = visible(missions["previous"], MISSION_FILES)
    reference = visible(missions["reference"], MISSION_FILES)
    assert set(previous) == set(reference) == set(MISSION_FILES)

    def state(folder: Path) -> str:
        files = visible(folder, MISSION_FILES)
        if files == previous:
            return "previous"
        assert set(files) == set(MISSION_FILES), f"a mixture or a part: {sorted(files)}"
        manifest = read_manifest(folder, "mission")
        assert {n: m["sha256"] for n, m in manifest["members"].items()} == \
            {n: sha256(folder / n) for n in MISSION_FILES}, "files of two runs"
        assert files["timeseries.csv"] == reference["timeseries.csv"]
        assert files["explored.png"] == reference["explored.png"]
        assert _metrics_pinned(files["metrics.json"]) == \
            _metrics_pinned(reference["metrics.json"])
        return "new"
    return state


def kill_missions(missions, kills: int, seed: int) -> dict:
    rng, state = random.Random(seed), mission_state(missions)
    counts = {"previous": 0, "new": 0, "mid-commit": 0, "finished": 0}
    done = 0
    for i in range(3 * kills):
        if done == kills:
            break
        folder = missions["root"] / f"kill{seed}_{i}"
        shutil.copytree(missions["previous"], folder)
        alive = kill_at(mission_cmd(folder, 4.0), rng, i, missions["total"],
                        missions["t_stage"], set_paths(folder, "mission")["staging"])
        done += alive
        counts["finished"] += not alive
        settle(folder, "mission", state, counts)
        shutil.rmtree(folder)
    assert done == kills, counts
    return counts


def test_a_killed_mission_leaves_the_previous_or_the_new_set(missions):
    counts = kill_missions(missions, kills=1, seed=0)  # 20 kills: the slow test below
    assert counts["previous"] + counts["new"] == 1 + counts["finished"]


@pytest.mark.slow
def test_twenty_killed_missions_leave_the_previous_or_the_new_set(missions):
    counts = kill_missions(missions, kills=20, seed=1)
    print("mission kills:", counts)
    assert counts["previous"] > 0 and counts["previous"] + counts["new"] == 20 + counts["finished"]


# ---- training ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def trainings(tmp_path_factory):
    """The previous complete set (seed 1, in this process) in the working folder and the
    uninterrupted seed-0 reference run (a process: with its timings)."""
    root = tmp_path_factory.mktemp("training")
    work, ref = root / "work", root / "reference"
    assert train_maxq.main(train_cmd(work, 1)[2:]) == 0
    total, t_stage = timed_run(train_cmd(ref, 0), set_paths(ref, "usar_maxq")["staging"])
    return {"root": root, "work": work, "reference": ref, "total": total, "t_stage": t_stage}


def policy_content(data: bytes, folder: Path) -> tuple:
    """A policy file's tables and metadata, timings left out."""
    path = folder / ".compare.npz"
    path.write_bytes(data)
    arrays, meta = load_arrays(path)
    path.unlink()
    extra = {k: v for k, v in meta.get("extra", {}).items() if k not in TIMING}
    if "how" in extra:  # the recorded command names the run's own --out folder
        extra["how"] = {k: v for k, v in extra["how"].items() if k != "command"}
    return ({k: v.tobytes() for k, v in sorted(arrays.items())},
            {**meta, "extra": extra})


def training_state(trainings):
    previous = visible(trainings["work"], TRAIN_FILES)
    reference = visible(trainings["reference"], TRAIN_FILES)
    ref_policy = policy_content(reference["usar_maxq.npz"], trainings["root"])

    def state(folder: Path) -> str:
        files = visible(folder, TRAIN_FILES)
        if files == previous:
            return "previous"
        assert set(files) == set(TRAIN_FILES), f"a mixture or a part: {sorted(files)}"
        assert files["usar_maxq.curve.csv"] == reference["usar_maxq.curve.csv"]
        assert files["usar_maxq.curve.png"] == reference["usar_maxq.curve.png"]
        assert policy_content(files["usar_maxq.npz"], trainings["root"]) == ref_policy
        return "new"
    return state


def _ours(checkpoint: Path) -> bool:
    """Whether the checkpoint is the seed-0 run's (resume) or the previous run's (start fresh)."""
    if not checkpoint.exists():
        return False
    return load_arrays(checkpoint)[1]["extra"]["how"]["seed"] == 0


def kill_training(trainings, kills: int, seed: int) -> dict:
    """Kills the seed-0 training ``kills`` times (each run resuming from the last checkpoint
    when there is one of its own; a chain whose new set is complete starts again from the
    previous set, so that kills keep landing in training), then lets one run finish."""
    rng, state = random.Random(seed), training_state(trainings)
    folder = trainings["root"] / f"chain{seed}"
    shutil.copytree(trainings["work"], folder)
    ckpt = folder / "usar_maxq.ckpt.npz"
    counts = {"previous": 0, "new": 0, "mid-commit": 0, "finished": 0, "chains": 1}
    done = 0
    for i in range(3 * kills):
        if done == kills:
            break
        alive = kill_at(train_cmd(folder, 0, resume=_ours(ckpt)), rng, i, trainings["total"],
                        trainings["t_stage"], set_paths(folder, "usar_maxq")["staging"])
        done += alive
        counts["finished"] += not alive
        if settle(folder, "usar_maxq", state, counts) == "new" and done < kills:
            shutil.rmtree(folder)
            shutil.copytree(trainings["work"], folder)
            counts["chains"] += 1
    assert done == kills, counts
    finish = subprocess.run(train_cmd(folder, 0, resume=_ours(ckpt)), env=ENV, cwd=REPO,
                            capture_output=True, text=True)
    assert finish.returncode == 0, finish.stderr
    assert state(folder) == "new"  # bit for bit the uninterrupted run's
    return counts


def test_killed_training_resumes_to_the_uninterrupted_result(trainings):
    counts = kill_training(trainings, kills=1, seed=0)  # 20 kills: the slow test below
    assert counts["previous"] + counts["new"] == 1 + counts["finished"]


@pytest.mark.slow
def test_twenty_kills_of_training_resume_to_the_uninterrupted_result(trainings):
    counts = kill_training(trainings, kills=20, seed=1)
    print("training kills:", counts)
    assert counts["previous"] > 0


# ---- late failures ------------------------------------------------------------------------------
def test_a_mission_whose_figure_and_html_fail_keeps_its_metrics(missions, tmp_path,
                                                                monkeypatch, capsys):
    out = tmp_path / "out"
    shutil.copytree(missions["previous"], out)

    def no_figure(*args, **kwargs):
        raise RuntimeError("no figure today")
    monkeypatch.setattr(mission_runner, "plot_explored", no_figure)
    blocked = tmp_path / "replay.html"  # writable when checked, then the disk is full
    real_write_text = mission_runner.write_text

    def full_disk(path, text):
        if Path(path).name.endswith("replay.html"):
            raise OSError("no space left on device")
        return real_write_text(path, text)
    monkeypatch.setattr(mission_runner, "write_text", full_disk)
    argv = mission_cmd(out, 4.0)[2:] + ["--html", str(blocked)]
    assert run_mission_script.main(argv) == 1
    err = capsys.readouterr().err
    assert "could not write explored.png (RuntimeError: no figure today)" in err
    assert f"could not write {blocked}" in err
    files = visible(out, MISSION_FILES)
    assert sorted(files) == ["metrics.json", "timeseries.csv"]  # not the previous figure
    reference = visible(missions["reference"], MISSION_FILES)
    assert files["timeseries.csv"] == reference["timeseries.csv"]
    assert _metrics_pinned(files["metrics.json"]) == _metrics_pinned(reference["metrics.json"])
    assert set(read_manifest(out, "mission")["failures"]) == {"explored.png", str(blocked)}


def test_a_killed_training_with_no_checkpoint_of_its_own_says_so(tmp_path, capsys):
    assert train_maxq.main(train_cmd(tmp_path, 0, resume=True)[2:]) == 0
    assert "no checkpoint at" in capsys.readouterr().err
    assert train_maxq.main(train_cmd(tmp_path, 3, resume=True)[2:]) == 2
    assert ("was made with --seed 0 (this run 3); rerun with its arguments, or without "
            "--resume") in capsys.readouterr().err
