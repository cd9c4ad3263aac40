"""Section 6.1's experiments (scripts/experiments.py): the per-configuration table and issue 7's
claims on synthetic trials, the written files, and two real tiny-world missions (one autonomous,
one semi-autonomous) through the script's main; the shared mission pool
(diagrams/mission_batch.py)."""

import csv
import importlib.util
import json
import sys
from pathlib import Path

import pytest

from diagrams.mission_batch import run_jobs

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "experiments.py"
TINY = """name: exp_tiny
cell_size: 0.6
wall_height: 1.0
floor: |
  #####
  #1 .#
  #   #
  #. .#
  #####
"""


@pytest.fixture(scope="module")
def ex():
    spec = importlib.util.spec_from_file_location("experiments", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop(spec.name, None)


def _trial(ex, config, world="w", seed=0, **kw):
    row = {"config": config, "world": world, "seed": seed, "robots": ex.BY_NAME[config].robots,
           "mode": ex.BY_NAME[config].mode, "finished": True, "trial_time_s": 500.0,
           "explored_fraction": 0.9, "victims_found": 2, "victims_total": 3, "false_tags": 0,
           "collisions": 1, "incapacitations": 1, "stuck_at_end": 0, "human_requests_necessary": 0,
           "human_requests_unnecessary": 0, "time_to_90_s": 400.0, "real_time_factor": 5.0,
           "explored_curve": [[0.0, 0.1], [250.0, 0.5], [400.0, 0.9]]}
    row.update(kw)
    assert set(row) == set(ex.TRIAL_COLUMNS)
    return row


def _all_configs(ex, **overrides):
    """Two trials (worlds a, b) of every configuration; ``overrides[config]`` updates them."""
    return [_trial(ex, c.name, world=w, **overrides.get(c.name, {}))
            for c in ex.CONFIGS for w in ("a", "b")]


def _claim(claims, row, baseline):
    (c,) = [c for c in claims if c["compares"] == [row, baseline]]
    return c


def test_summary_means_and_totals(ex):
    trials = [_trial(ex, "1-semi-unstruct", world="a", trial_time_s=300.0, explored_fraction=0.8,
                     victims_found=3, collisions=2, incapacitations=0,
                     human_requests_necessary=2, human_requests_unnecessary=1),
              _trial(ex, "1-semi-unstruct", world="b", trial_time_s=500.0, finished=False,
                     explored_fraction=1.0, victims_found=0, victims_total=0, collisions=1,
                     time_to_90_s=None, human_requests_necessary=1)]
    (row,) = ex.summarize(trials)
    assert set(row) == set(ex.COLUMNS)
    assert row["experiment"] == "2" and row["control_mode"] == "semi-autonomous"
    assert row["worlds"] == "a b" and row["trials"] == 2 and row["finished"] == 1
    assert row["mean_trial_time_s"] == 400.0
    assert row["mean_explored_fraction"] == pytest.approx(0.9)
    assert row["mean_victims_found"] == 1.5
    assert row["mean_victims_identified_fraction"] == 1.0  # the world without victims is left out
    assert row["mean_time_to_90_s"] is None  # one trial never reached 90 %
    assert (row["collisions"], row["incapacitations"]) == (3, 1)
    assert (row["human_requests_necessary"], row["human_requests_unnecessary"]) == (3, 1)


def test_rows_follow_the_config_order(ex):
    rows = ex.summarize(list(reversed(_all_configs(ex))))
    assert [r["config"] for r in rows] == [c.name for c in ex.CONFIGS]
    assert [r["experiment"] for r in rows] == ["1", "2", "3", "4", "control", "control"]


SEMI = ("1-semi-unstruct + 3-semi-unstruct", "1-auto-unstruct + 3-auto-unstruct")


def _semi(ex, **overrides):
    trials = _all_configs(ex, **overrides)
    return _claim(ex.check_claims(ex.summarize(trials), trials), *SEMI)


def test_semi_claim_needs_coverage_no_more_incapacitations_per_pair_and_fewer_in_all(ex):
    # Autonomous control: 2 incapacitations per configuration (1 per world).
    one = _semi(ex, **{"1-semi-unstruct": {"explored_fraction": 0.95, "incapacitations": 0}})
    assert one["holds"] is True and "95.0 % vs 90.0 %" in one["detail"]
    assert "in all 2 vs 4 (fewer)" in one["detail"]
    # A pair where semi-autonomous control has more fails the claim, fewer in all or not.
    more = _semi(ex, **{"1-semi-unstruct": {"incapacitations": 0},
                        "3-semi-unstruct": {"incapacitations": 2}})
    assert more["holds"] is False and "4 vs 2 (more;" in more["detail"]
    assert _semi(ex)["holds"] is False  # equal everywhere is not fewer
    # Stuck runs open at the end are reported beside the judged ones, and not counted.
    ended = _semi(ex, **{"1-semi-unstruct": {"incapacitations": 0, "stuck_at_end": 1}})
    assert ended["holds"] is True and "not judged: 2 vs 0" in ended["detail"]
    # Fewer incapacitations but less explored fails.
    assert _semi(ex, **{"1-semi-unstruct": {"explored_fraction": 0.5,
                                            "incapacitations": 0}})["holds"] is False
    # A team never incapacitated in either mode: the single robot decides "fewer".
    zero = {"3-semi-unstruct": {"incapacitations": 0}, "3-auto-unstruct": {"incapacitations": 0}}
    assert _semi(ex, **zero)["holds"] is False
    assert _semi(ex, **zero, **{"1-semi-unstruct": {"incapacitations": 0}})["holds"] is True


def test_team_claim_compares_the_time_to_the_single_robots_coverage(ex):
    faster = {"3-auto-struct": {"explored_curve": [[0.0, 0.1], [150.0, 0.9], [300.0, 1.0]],
                                "explored_fraction": 1.0, "trial_time_s": 700.0}}
    claims = ex.check_claims(ex.summarize(_all_configs(ex, **faster)), _all_configs(ex, **faster))
    c = _claim(claims, "3-auto-struct", "1-auto-struct")
    # The team's trial lasted longer (700 s vs 500 s) but it had the robot's 90 % at 150 s.
    assert c["holds"] is True and "mean 150 s vs 400 s" in c["detail"]
    assert [(q["world"], q["team_s"], q["one_s"]) for q in c["pairs"]] == [
        ("a", 150.0, 400.0), ("b", 150.0, 400.0)]
    assert _claim(claims, "3-auto-unstruct", "1-auto-unstruct")["holds"] is False  # equal times
    # A team that stops short of the single robot's coverage in one world does not finish sooner.
    short = {"3-auto-struct": {"explored_curve": [[0.0, 0.1], [100.0, 0.5]],
                               "explored_fraction": 0.5, "trial_time_s": 100.0}}
    trials = _all_configs(ex, **short)
    c = _claim(ex.check_claims(ex.summarize(trials), trials), "3-auto-struct", "1-auto-struct")
    assert c["holds"] is False and "never reached" in c["detail"]


def test_explored_curve_and_time_to(ex):
    series = {"time_s": [0.0, 1.0, 2.0, 3.0], "explored_fraction": [0.1, 0.1, 0.4, 0.4]}
    curve = ex.explored_curve(series)
    assert curve == [[0.0, 0.1], [2.0, 0.4]]
    assert (ex.time_to(curve, 0.1), ex.time_to(curve, 0.3), ex.time_to(curve, 0.5)) == (
        0.0, 2.0, None)


def test_a_claim_without_its_rows_is_not_run(ex):
    claims = ex.check_claims(ex.summarize([_trial(ex, "1-auto-struct")]),
                             [_trial(ex, "1-auto-struct")])
    assert len(claims) == 1 + len(ex.TEAM_CLAIMS)
    assert all(c["holds"] is None and c["detail"] == "not run" for c in claims)


def test_write_results_files(ex, tmp_path):
    trials = _all_configs(ex, **{"3-auto-struct": {"explored_curve": [[0.0, 0.9]]}})
    doc = ex.write_results(trials, tmp_path, settings={"seeds": 1})
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "experiments.csv", "experiments.json", "experiments.md"]
    data = json.loads((tmp_path / "experiments.json").read_text())
    assert data == json.loads(json.dumps(doc))
    assert data["format_version"] == ex.FORMAT_VERSION and data["trials"] == trials
    with open(tmp_path / "experiments.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["config"] for r in rows] == [c.name for c in ex.CONFIGS]
    assert tuple(rows[0]) == ex.COLUMNS
    md = (tmp_path / "experiments.md").read_text()
    assert md.count("\n| 1-") + md.count("\n| 3-") == len(ex.CONFIGS)
    assert "| 3-auto-struct vs 1-auto-struct | yes |" in md


def test_trial_row_from_mission_metrics(ex):
    m = {"world": "world9", "finished": False, "sim_time_s": 1800.04, "explored_fraction": 0.51,
         "victims_found": 1, "victims_total": 2, "false_tags": 1, "collisions": 4,
         "incapacitations": 1, "human_requests_necessary": 2, "human_requests_unnecessary": 3,
         "real_time_factor": 7.123, "time_to_coverage_s": {"0.5": 700.0, "0.9": None}}
    row = ex.trial_row(ex.BY_NAME["3-semi-unstruct"], "worlds/world9.yaml", 2, m)
    assert row["trial_time_s"] == 1800.0 and row["time_to_90_s"] is None
    assert (row["robots"], row["mode"], row["seed"], row["world"]) == (
        3, "semi-autonomous", 2, "world9")
    assert row["explored_curve"] == []


def test_main_runs_real_tiny_missions(ex, tmp_path, capsys, monkeypatch):
    world = tmp_path / "exp_tiny.yaml"
    world.write_text(TINY)
    out = tmp_path / "out"
    code = ex.main(["--out", str(out), "--worlds-structured", str(world),
                    "--worlds-unstructured", str(world), "--max-sim-time", "20", "--jobs", "1",
                    "--seeds", "0", "--configs", "1-auto-struct", "1-semi-unstruct"])
    assert code == 0
    data = json.loads((out / "experiments.json").read_text())
    assert [r["config"] for r in data["table"]] == ["1-auto-struct", "1-semi-unstruct"]
    assert [r["control_mode"] for r in data["table"]] == ["autonomous", "semi-autonomous"]
    for t in data["trials"]:
        assert t["world"] == "exp_tiny" and 0 < t["trial_time_s"] <= 20.5
        assert 0 < t["explored_fraction"] <= 1
        m = json.loads((out / t["config"] / "exp_tiny_s0" / "metrics.json").read_text())
        assert m["control_mode"] == t["mode"]
        assert m["explored_fraction"] == pytest.approx(t["explored_fraction"], abs=1e-4)
        assert t["explored_curve"][-1][1] == pytest.approx(t["explored_fraction"], abs=1e-4)
    assert data["settings"]["missions"] == data["settings"]["missions_done"] == 2
    printed = capsys.readouterr().out
    assert "| 1-semi-unstruct | 2 | 1 | semi-autonomous | exp_tiny |" in printed
    assert printed.count("NOT RUN:") == 1 + len(ex.TEAM_CLAIMS)
    # --resume runs only the missions the batch state file does not record as done (the same
    # missions: the same time limit): here none.
    def no_run(*args):
        raise AssertionError(f"--resume ran {args}")

    monkeypatch.setattr(ex, "run_trial", no_run)
    assert ex.main(["--out", str(out), "--worlds-structured", str(world), "--worlds-unstructured",
                    str(world), "--resume", "--jobs", "1", "--seeds", "0", "--configs",
                    "1-auto-struct", "1-semi-unstruct", "--max-sim-time", "20"]) == 0
    assert json.loads((out / "experiments.json").read_text())["table"] == data["table"]
    # --summarize-only rebuilds the same tables from the missions' metrics.json files.
    (out / "experiments.json").unlink()
    assert ex.main(["--out", str(out), "--worlds-structured", str(world), "--worlds-unstructured",
                    str(world), "--summarize-only", "--seeds", "0", "--configs",
                    "1-auto-struct", "1-semi-unstruct", "3-auto-struct"]) == 0
    rebuilt = json.loads((out / "experiments.json").read_text())
    assert rebuilt["trials"] == data["trials"] and rebuilt["table"] == data["table"]
    assert (rebuilt["settings"]["missions"], rebuilt["settings"]["missions_done"]) == (3, 2)
    with pytest.raises(SystemExit):
        ex.main(["--out", str(tmp_path / "empty"), "--summarize-only"])


def test_main_rejects_bad_arguments(ex, tmp_path):
    with pytest.raises(SystemExit):
        ex.main(["--out", str(tmp_path), "--seeds", "3-1"])
    assert ex.main(["--out", str(tmp_path), "--policy", str(tmp_path / "missing.npz")]) == 2
    with pytest.raises(SystemExit):
        ex.main(["--out", str(tmp_path), "--configs", "2-auto"])


def _square(x, y):
    return x * x + y


def test_run_jobs_keeps_the_order_in_and_out_of_process(tmp_path):
    args = [(3, 0), (1, 1), (2, 2)]
    assert run_jobs(_square, args, jobs=1, progress=False) == [9, 2, 6]
    seen = []
    assert run_jobs(_square, args, jobs=2, progress=False,
                    on_result=lambda i, r: seen.append((i, r))) == [9, 2, 6]
    assert sorted(seen) == [(0, 9), (1, 2), (2, 6)]
    with pytest.raises(ValueError, match="jobs"):
        run_jobs(_square, args, jobs=0)


def test_the_report_holds_the_table_and_claims_and_repeats_exactly(ex, tmp_path):
    out = tmp_path / "out"
    argv = ["--out", str(out), "--worlds-structured", "world1", "--worlds-unstructured",
            "world3", "--summarize-only", "--seeds", "0", "--configs", "1-auto-struct",
            "3-auto-struct", "--report", str(tmp_path / "exp.md")]
    reports = []
    for rtf in (3.0, 8.0):  # a wall-time figure: it must not reach the report
        for config, time in (("1-auto-struct", 583.0), ("3-auto-struct", 261.0)):
            folder = ex.trial_folder(out, config, "world1", 0)
            folder.mkdir(parents=True, exist_ok=True)
            (folder / "metrics.json").write_text(json.dumps({
                "world": "world1", "finished": True, "sim_time_s": time,
                "explored_fraction": 1.0, "victims_found": 0, "victims_total": 0,
                "false_tags": 0, "collisions": 1, "incapacitations": 0,
                "human_requests_necessary": 0, "human_requests_unnecessary": 0,
                "real_time_factor": rtf, "time_to_coverage_s": {"0.9": time - 10}}))
            (folder / "timeseries.csv").write_text(
                f"time_s,explored_fraction\n0,0\n{time - 1},1\n")
        assert ex.main(argv) == 0
        reports.append((tmp_path / "exp.md").read_text())
    assert reports[0] == reports[1]
    text = reports[0]
    assert "2 of 2 missions, seeds 0," in text
    assert "| 3-auto-struct | 3 | 3 | autonomous | world1 | 1 (1) | 261.0 | 251 |" in text
    assert "| 3-auto-struct vs 1-auto-struct | yes |" in text
    assert "real_time" not in text and "8.0" not in text
