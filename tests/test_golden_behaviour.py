"""Behaviour pinned bit for bit: a short World 3 mission and a cell-level evaluation equal the
files recorded from the code before the issue-21 restructuring.

The golden files in ``tests/golden/`` were made with the scripts' own command lines on that code:
``run_mission.py --max-sim-time 60`` (World 3, one robot, autonomous, seed 0, the shipped policy
learning online) and ``evaluate.py --maps 3 --seed 0 --policy policies/usar_maxq.npz``. Wall
times and the policy file's absolute path are left out of the comparison; every other number,
including the whole time series, must be equal. A change meant to keep behaviour keeps these
tests passing; a change meant to alter it re-records them and says so.
"""

import json
from pathlib import Path

from scripts import evaluate, run_mission

REPO = Path(__file__).resolve().parents[1]
GOLDEN = REPO / "tests" / "golden"
POLICY = REPO / "policies" / "usar_maxq.npz"
UNPINNED = {"wall_time_s", "real_time_factor", "policy"}


def _pinned(value):
    """``value`` without the keys that legitimately change between runs or checkouts."""
    if isinstance(value, dict):
        return {k: _pinned(v) for k, v in value.items() if k not in UNPINNED}
    if isinstance(value, list):
        return [_pinned(v) for v in value]
    return value


def test_a_world3_mission_equals_the_recorded_one(tmp_path, capsys):
    out = tmp_path / "mission"
    assert run_mission.main(["--quiet", "--max-sim-time", "60", "--policy", str(POLICY),
                             "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    expected = json.loads((GOLDEN / "world3_60s_metrics.json").read_text())
    assert _pinned(metrics) == expected
    assert (out / "timeseries.csv").read_text() == \
        (GOLDEN / "world3_60s_timeseries.csv").read_text()


def test_a_cell_level_evaluation_equals_the_recorded_one(tmp_path, capsys):
    out = tmp_path / "eval"
    assert evaluate.main(["--maps", "3", "--seed", "0", "--policy", str(POLICY),
                          "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    expected = json.loads((GOLDEN / "evaluate_3maps_summary.json").read_text())
    assert _pinned(summary) == expected
