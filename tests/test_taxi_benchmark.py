"""scripts/taxi_benchmark.py --stochastic: a short run writes curves, summary and the stamped
report, scores "within 0.1 of the optimum for good", and keeps rate 1 beside the defaults."""

import importlib.util
import json
from pathlib import Path
from types import SimpleNamespace

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("taxi_benchmark",
                                               REPO / "scripts" / "taxi_benchmark.py")
tb = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(tb)


def test_steps_to_stay_within_needs_every_later_evaluation():
    curve = SimpleNamespace(eval_steps=[0, 10, 20, 30, 40],
                            eval_mean_returns=[0.0, 3.9, 3.0, 3.92, 3.95])
    assert tb.steps_to_stay_within(curve, 3.95) == 30
    curve.eval_mean_returns[-1] = 3.7
    assert tb.steps_to_stay_within(curve, 3.95) is None


def test_short_stochastic_run_writes_report(tmp_path):
    report = tmp_path / "taxi_stochastic.md"
    argv = ["--stochastic", "--out", str(tmp_path), "--seeds", "1", "--steps", "60000",
            "--eval-every", "10000", "--methods", f"maxq_q,{tb.RATE_1}", "--report", str(report)]
    assert tb.main(argv) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["domain"] == "stochastic_taxi"
    assert abs(summary["optimal_mean_return"] - 3.9546) < 1e-4
    assert summary["methods"]["maxq_q"]["seeds_staying_within_tolerance"] == 1
    assert summary["methods"][tb.RATE_1]["seeds_staying_within_tolerance"] == 0
    text = report.read_text()
    assert "- command: `python scripts/taxi_benchmark.py --stochastic" in text
    assert "| MAXQ-Q, state abstraction | 1/1 |" in text
    assert "| MAXQ-Q, state abstraction, learning rate 1 | 0/1 | never |" in text
