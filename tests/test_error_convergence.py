"""Figure 13: errors rise on the rubble and converge back; the robot ends on its cells; the CSV
is bit-identical for the same seed. The default run uses a short corridor (rubble at movement 5,
turn at 10, 15 movements; its world-seed-0 pile is climbed by the wheels, see
diagrams/scenarios.yaml on piles); the full 100-movement experiment is marked slow."""

import importlib.util
import math
from pathlib import Path

import pytest

from diagrams.scenario import load_scenario
from worlds.spec import load_world_spec, parse_world_spec

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("error_convergence",
                                               REPO / "scripts" / "error_convergence.py")
ec = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ec)

SHORT = dict(moves_east=9, moves_south=5, rubble_col=5)
SHORT_PLAN = dict(rubble_at=5, turn_at=10, total=15)


def _short_world(tmp_path: Path) -> Path:
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / "short_corridor.yaml"
    path.write_text(ec.l_corridor_yaml(name="short_corridor", **SHORT))
    return path


def _run_short(tmp_path: Path, seed: int) -> dict:
    scenario = load_scenario(scenario_text=f"{{world: {_short_world(tmp_path)}, "
                                           f"random_seed: {seed}}}")
    return ec.experiment(scenario, tmp_path / f"out{seed}", progress=False, **SHORT_PLAN)


def _check_convergence(s: dict, *, rubble_at: int, turn_at: int, total: int) -> None:
    rows = s["rows"]
    pos = [r["position_error_m"] for r in rows]
    bound = s["bound_m"]
    assert len(rows) == total and [r["movement"] for r in rows] == list(range(1, total + 1))
    assert s["stuck_movements"] == 0 and s["unfinished_movements"] == 0
    # Every movement ends in its target cell: no error ever accumulates to a wrong cell.
    assert s["off_cell_movements"] == 0
    # Flat floor: below the bound.
    assert max(pos[:rubble_at - 1]) < bound
    # The rubble pushes the error above the flat-floor bound ...
    assert max(pos[rubble_at - 1:rubble_at + 1]) > bound
    # ... and within a few movements it is back below it (3 movements in a row).
    recovery = s["rubble_recovery_movements"]
    assert recovery is not None and recovery <= 3
    # The turn: heading on target, position below the bound at the turn and just after.
    assert abs(rows[turn_at - 1]["target_yaw"] + math.pi / 2) < 1e-12
    assert abs(rows[turn_at - 1]["heading_error_rad"]) < math.radians(1.5)
    assert max(pos[turn_at - 1:turn_at + 3]) < bound
    assert max(abs(r["heading_error_rad"]) for r in rows[turn_at:]) < math.radians(1.5)
    # Outside the rubble transient the robot meets its targets in the INS frame (targets are
    # re-derived from the INS every movement, so nothing accumulates); what remains of the
    # ground-truth error is the INS's own drift.
    for r in rows[:rubble_at - 1] + rows[rubble_at - 1 + recovery:]:
        assert math.hypot(r["ins_x"] - r["target_x"], r["ins_y"] - r["target_y"]) < bound


@pytest.fixture(scope="module")
def short_runs(tmp_path_factory):
    """Short runs by noise seed, each run once per module (``short_runs(seed)``); ``again=True``
    runs it a second time in a fresh folder (the determinism check)."""
    runs = {}

    def run(seed: int, again: bool = False):
        key = (seed, again)
        if key not in runs:
            folder = tmp_path_factory.mktemp(f"short{seed}{'b' if again else ''}")
            runs[key] = (_run_short(folder, seed), folder)
        return runs[key]
    return run


@pytest.mark.parametrize("seed", [0, 5])
def test_short_figure13_errors_rise_on_rubble_and_converge(short_runs, seed):
    s, tmp_path = short_runs(seed)
    _check_convergence(s, **SHORT_PLAN)
    spec = parse_world_spec(ec.l_corridor_yaml(name="short_corridor", **SHORT))
    assert s["end_cell"] == (SHORT["moves_south"] + 1, SHORT["moves_east"])
    assert spec.kind(1, SHORT["rubble_col"]) == "small_rubble"
    assert (tmp_path / f"out{seed}" / "error_convergence.png").stat().st_size > 10000


def test_csv_has_the_exact_columns_and_is_bit_identical_for_a_seed(short_runs):
    (a, folder_a), (b, folder_b), (c, folder_c) = (short_runs(0), short_runs(0, again=True),
                                                   short_runs(5))
    text_a = (folder_a / "out0" / "error_convergence.csv").read_text()
    text_b = (folder_b / "out0" / "error_convergence.csv").read_text()
    text_c = (folder_c / "out5" / "error_convergence.csv").read_text()
    assert text_a.splitlines()[0] == ("movement,target_x,target_y,target_yaw,true_x,true_y,"
                                      "true_yaw,ins_x,ins_y,ins_yaw,position_error_m,"
                                      "heading_error_rad")
    assert len(text_a.splitlines()) == 1 + SHORT_PLAN["total"]
    assert text_a == text_b
    assert text_a != text_c
    assert a["sim_time_s"] == b["sim_time_s"]
    assert c["rows"][0]["target_x"] == a["rows"][0]["target_x"]  # same targets, other noise
    # The --report body repeats exactly (no wall time in it) and differs with the noise seed.
    assert ec.report_markdown([a]) == ec.report_markdown([b]) != ec.report_markdown([c])
    assert "wall" not in ec.report_markdown([a])
    assert f"| 3 / 1.5 | {a['world_seed']} | {SHORT_PLAN['total']} |" in ec.report_markdown([a])


def test_fig13_world_file_is_the_generated_corridor():
    path = REPO / "worlds" / "fig13_corridor.yaml"
    assert path.read_text() == ec.l_corridor_yaml()
    spec = load_world_spec(path)
    assert spec.starts == {1: (1, 0)}
    assert spec.cells_of_kind("small_rubble") == [(1, ec.RUBBLE_MOVEMENT)]
    plan = ec.figure13_plan()
    assert len(plan) == 100 and plan.count(ec.Primitive.ROTATE_RIGHT) == 1
    assert plan.index(ec.Primitive.ROTATE_RIGHT) + 1 == ec.TURN_MOVEMENT
    with pytest.raises(ValueError):
        ec.figure13_plan(rubble_at=60, turn_at=58)


@pytest.mark.slow
def test_full_figure13_experiment(tmp_path):
    scenario = load_scenario(scenario_name="Fig13")
    s = ec.experiment(scenario, tmp_path, progress=False)
    _check_convergence(s, rubble_at=ec.RUBBLE_MOVEMENT, turn_at=ec.TURN_MOVEMENT,
                       total=ec.NUM_MOVEMENTS)
    assert s["end_cell"] == (43, 57)
