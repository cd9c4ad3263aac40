"""Every cell class is categorized on a scanned test world (scripts/categorize_accuracy.py)."""

import importlib.util
import math
from pathlib import Path

import pytest

from systems.depth_scan import ScanConfig
from systems.move_controller_config import MoveControllerConfig
from worlds.spec import Terrain

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "categorize_accuracy.py"


@pytest.fixture(scope="module")
def accuracy():
    spec = importlib.util.spec_from_file_location("categorize_accuracy", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.evaluate(seeds=[0], progress=False)


def test_every_class_is_present_and_categorized_at_95_percent(accuracy):
    for t in Terrain:
        r = accuracy["per_class"][t.name.lower()]
        assert r["cells"] >= 4, t
        assert r["accuracy"] >= 0.95, (t, r)
    assert accuracy["overall_accuracy"] >= 0.95


def test_confusion_counts_add_up(accuracy):
    counts = accuracy["confusion"]["counts"]
    assert sum(map(sum, counts)) == accuracy["scanned_cells"]
    assert accuracy["scanned_cells"] == sum(r["cells"] for r in accuracy["per_class"].values())


@pytest.mark.slow
def test_physics_scans_categorize_every_class_at_95_percent():
    spec = importlib.util.spec_from_file_location("categorize_accuracy", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    result = module.evaluate_physics(seeds=[0], progress=False)
    for name, r in result["per_class"].items():
        assert r["cells"] >= 4 and r["accuracy"] >= 0.95, (name, r)
    # The sweep turns through the capture bins 1 deg apart at MoveControllerConfig's
    # scan_sweep_rate (10 deg/s): (num_steps - 1) deg take 1.9 s. (The thesis's stop-and-go scan
    # took about 10 s; this bound was 5-20 s before the continuous sweep.)


    sweep_s = math.radians(ScanConfig().num_steps - 1) / MoveControllerConfig().scan_sweep_rate
    assert result["mean_scan_sweep_s"] == pytest.approx(sweep_s, rel=0.15)
