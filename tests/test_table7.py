"""scripts/table7.py's tables: the per-seed team ratio (three robots' time to the thesis's
coverage over one robot's) and the folders and files of a run over several seeds (missions
replaced by recorded rows: a real Table 7 mission takes minutes)."""

import csv
import json
import importlib.util
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "table7.py"


@pytest.fixture(scope="module")
def t7():
    spec = importlib.util.spec_from_file_location("table7", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop(spec.name, None)


def _row(world, config, seed, reach):
    robots, mode = {"1-auto": (1, "autonomous"), "1-semi": (1, "semi-autonomous"),
                    "3-auto": (3, "autonomous")}[config]
    teleop_t, teleop_f = {"world3": (920.0, 0.938), "world4": (1226.0, 0.925)}[world]
    return {"world": world, "config": config, "seed": seed, "robots": robots, "mode": mode,
            "explored_pct": 100.0, "sim_time_s": 700.0, "finished": True,
            "time_to_thesis_coverage_s": reach, "thesis_teleop_time_s": teleop_t,
            "thesis_coverage_pct": round(100 * teleop_f, 1),
            "beats_teleop": reach is not None and reach < teleop_t, "victims_found": 3,
            "victims_total": 3, "false_tags": 0, "collisions": 0, "incapacitations": 0,
            "human_requests": 0, "real_time_factor": 5.0}


ROWS = [_row("world3", "1-auto", 0, 362.0), _row("world3", "3-auto", 0, 181.0),
        _row("world3", "1-auto", 1, 375.0), _row("world3", "3-auto", 1, 153.0),
        _row("world4", "1-auto", 0, 486.0), _row("world4", "3-auto", 0, 280.0),
        _row("world4", "1-auto", 1, 685.0), _row("world4", "3-auto", 1, None)]


def test_team_ratio_per_world_and_seed(t7):
    ratios = t7.team_ratios(ROWS)
    assert [(r["world"], r["seed"]) for r in ratios] == [
        ("world3", 0), ("world3", 1), ("world4", 0), ("world4", 1)]
    assert [r["ratio"] for r in ratios] == [0.5, round(153 / 375, 3), round(280 / 486, 3), None]
    assert ratios[2]["1-auto_s"] == 486.0 and ratios[2]["3-auto_s"] == 280.0
    # No team row for a seed: no ratio for it.
    assert t7.team_ratios([r for r in ROWS if r["config"] == "1-auto"]) == []


def test_seed_summary_files(t7, tmp_path):
    t7.write_seed_summary(ROWS, tmp_path)
    with open(tmp_path / "table7_seeds.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert [(r["world"], r["seed"], r["ratio"]) for r in table] == [
        ("world3", "0", "0.5"), ("world3", "1", "0.408"), ("world4", "0", "0.576"),
        ("world4", "1", "")]
    md = (tmp_path / "table7_seeds.md").read_text()
    assert "| world4 | 0 | 486.0 | 280.0 | 0.576 |" in md
    assert "- world3: ratio mean 0.454, largest 0.500; at most 0.5 at 2 of 2 seeds" in md
    assert "- world4: ratio mean 0.576, largest 0.576; at most 0.5 at 0 of 2 seeds " \
           "(1 without a time)" in md


def test_several_seeds_write_each_seed_and_the_summary(t7, tmp_path, monkeypatch):
    reach = {(r["world"], r["config"], r["seed"]): r["time_to_thesis_coverage_s"]
             for r in ROWS}

    def recorded(world, config, policy, seed, max_sim_time, out):
        folder = out / f"{world}_{config}"
        folder.mkdir(parents=True)
        (folder / "timeseries.csv").write_text("time_s,explored_fraction\n0,0\n10,0.5\n")
        return _row(world, config, seed, reach[(world, config, seed)])

    monkeypatch.setattr(t7, "run_one", recorded)
    out = tmp_path / "t7"
    assert t7.main(["--world", "world3", "world4", "--configs", "1-auto", "3-auto",
                    "--seeds", "0", "1", "--jobs", "1", "--out", str(out)]) == 0
    for seed in (0, 1):
        with open(out / f"s{seed}" / "table7.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        assert {r["seed"] for r in rows} == {str(seed)} and len(rows) == 4
        assert (out / f"s{seed}" / "table7_explored.png").stat().st_size > 0
        assert (out / f"s{seed}" / "world4_3-auto" / "timeseries.csv").exists()
    assert "at most 0.5 at 2 of 2 seeds" in (out / "table7_seeds.md").read_text()
    # One seed keeps the one-folder layout and writes no summary.
    one = tmp_path / "one"
    assert t7.main(["--world", "world3", "--configs", "1-auto", "3-auto", "--seeds", "0",
                    "--jobs", "1", "--out", str(one)]) == 0
    assert (one / "table7.csv").exists() and not (one / "table7_seeds.md").exists()
    with pytest.raises(SystemExit):
        t7.main(["--seeds", "1", "1", "--out", str(tmp_path / "twice")])


def _metrics(reach, rtf):
    return {"explored_fraction": 1.0, "sim_time_s": 700.0, "finished": True,
            "time_to_coverage_s": {"0.925": reach, "0.938": reach, "1": reach},
            "victims_found": 3, "victims_total": 3, "false_tags": 0, "collisions": 2,
            "incapacitations": 0, "human_requests": 0, "real_time_factor": rtf}


def test_summarize_only_rebuilds_the_tables_and_the_report_repeats_exactly(t7, tmp_path,
                                                                          monkeypatch):
    def no_run(*args):
        raise AssertionError(f"--summarize-only ran {args}")

    monkeypatch.setattr(t7, "run_one", no_run)
    out = tmp_path / "t7"
    argv = ["--world", "world3", "world4", "--configs", "1-auto", "3-auto", "--seeds", "0",
            "--summarize-only", "--out", str(out), "--report", str(tmp_path / "t7.md")]
    reports = []
    for rtf in (5.0, 9.0):  # a wall-time figure: it must not reach the report
        for world, config, reach in (("world3", "1-auto", 362.0), ("world3", "3-auto", 181.0),
                                     ("world4", "1-auto", 486.0)):
            folder = out / f"{world}_{config}"
            folder.mkdir(parents=True, exist_ok=True)
            (folder / "metrics.json").write_text(json.dumps(_metrics(reach, rtf)))
            (folder / "timeseries.csv").write_text("time_s,explored_fraction\n0,0\n9,1\n")
        assert t7.main(argv) == 0
        reports.append((tmp_path / "t7.md").read_text())
    assert reports[0] == reports[1]
    with open(out / "table7.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["world"], r["config"], r["time_to_thesis_coverage_s"], r["real_time_factor"])
            for r in rows] == [("world3", "1-auto", "362.0", "9.0"),
                               ("world3", "3-auto", "181.0", "9.0"),
                               ("world4", "1-auto", "486.0", "9.0")]
    assert "| world3 | 3-auto | 100.0 | 700.0 | 181.0 | 920.0, 93.8 | True | 3/3 | 0 | 2 | 0 |" \
        in reports[0]
    assert "RTF" not in reports[0] and "RTF" in (out / "table7.md").read_text()
    assert "--summarize-only" in reports[0].splitlines()[3]
    with pytest.raises(SystemExit):
        t7.main(["--summarize-only", "--out", str(tmp_path / "empty")])
