"""scripts/calibrate_terrain.py: thresholds halfway between the classes; defaults in sync."""

import dataclasses
import importlib.util
from pathlib import Path

import pytest

from systems.terrain_categorizer import TerrainThresholds

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "calibrate_terrain.py"


@pytest.fixture(scope="module")
def calibrate():
    spec = importlib.util.spec_from_file_location("calibrate_terrain", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _row(kind, **kw):
    base = dict(kind=kind, tilt=0.0, mean_residual=0.0002, height_top=0.001, height_median=0.0,
                drop_fraction=0.0)
    base.update(kw)
    return base


def test_thresholds_are_midpoints_between_the_classes(calibrate):
    rows = [_row("open"), _row("open", tilt=0.01, mean_residual=0.0004, height_top=0.002),
            _row("small_rubble", tilt=0.1, mean_residual=0.01, height_top=0.05,
                 height_median=0.01),
            _row("ramp", tilt=0.24, mean_residual=0.0003, height_top=-0.01, height_median=-0.05),
            _row("hole", drop_fraction=0.4, height_top=-0.4, height_median=-0.4)]
    for kind in ("large_rubble", "chair", "desk", "victim", "decoy"):
        rows.append(_row(kind, tilt=0.5, mean_residual=0.05, height_top=0.15,
                         height_median=0.05))
    t = calibrate.calibrate(rows)
    assert t.climb_height == pytest.approx((0.05 + 0.15) / 2)
    assert t.open_residual == pytest.approx((0.0004 + 0.01) / 2)
    assert t.open_height == pytest.approx((0.002 + 0.05) / 2)
    assert t.drop_fraction == pytest.approx(0.2)
    assert t.downhill_depth == pytest.approx((0.0 + 0.05) / 2)
    assert t.downhill_tilt_min == pytest.approx((0.01 + 0.24) / 2)
    rows.append(_row("open", height_top=0.2))  # an open cell as tall as furniture
    with pytest.raises(RuntimeError, match="overlap"):
        calibrate.calibrate(rows)


@pytest.mark.slow
def test_defaults_match_a_fresh_calibration(calibrate):
    rows = calibrate.survey(range(5), progress=False)
    fresh = calibrate.calibrate(rows)
    defaults = TerrainThresholds()
    for name, value in dataclasses.asdict(fresh).items():
        assert getattr(defaults, name) == pytest.approx(value, rel=0.05, abs=1e-3), name
    assert all(r["classified"] == r["terrain"] or (r["terrain"] == 5 and r["classified"] == 2)
               for r in rows)
