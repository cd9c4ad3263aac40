"""A table of bad inputs: each one ends the script with a clear error before any work begins.

Every case runs a script's ``main(argv)`` in this process (importing Drake once) with one bad
input (a world spec, a scenario, a policy file or an argument) and asserts: a non-zero exit
status, a message on stderr naming the file or the flag, no Python traceback, and that no
simulation, training or evaluation started (the functions that start them are replaced by ones
that fail the test). Two subprocess cases show the top-level wrapper
(:func:`diagrams.cli.user_errors`): no traceback by default, the traceback with ``--debug``.
"""

import importlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from diagrams.cli import user_errors
from fileio import UserError, finite_json, write_json
from maxq.persistence import load_arrays, save_arrays

REPO = Path(__file__).resolve().parent.parent
POLICY = REPO / "policies" / "usar_maxq.npz"
FLAT_POLICY = REPO / "policies" / "usar_flat_q.npz"
SMALL = "#######\n#1 . .#\n#######\n"  # a 3 x 1 world
# Names of the functions that start work, replaced in every loaded project module.
WORK = ("MakeMissionDiagram", "MakeRescueDiagram", "MakeSimulator", "MakeTeleopDiagram",
        "MakeTeleopSimulator", "MakeGamebotsDiagram", "AddRescuePlant", "run_jobs")
EXPERIMENT_WORK = ("train", "run_mission", "mission_team")  # of maxq.domains.usar.experiments


class WorkStarted(BaseException):
    """Raised by a replaced work function (a BaseException: nothing on the way catches it)."""


def spec(plan: str = SMALL, header: str = "name: t\n") -> str:
    return header + "floor: |\n" + "".join(f"  {line}\n" for line in plan.splitlines())


def _big_plan(side: int) -> str:
    cells = "#" + " ".join("1" + "." * (side - 1)) + "#"
    gap = "#" + " " * (2 * side - 1) + "#"
    rows = [cells if r % 2 else gap for r in range(1, 2 * side)]
    return "\n".join(["#" * (2 * side + 1)] + rows + ["#" * (2 * side + 1)])


BOMB = "".join(f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]\n" for i in range(1, 9))


def _policy_files(d: Path) -> None:
    data = POLICY.read_bytes()
    (d / "truncated.npz").write_bytes(data[:len(data) // 2])
    (d / "junk.npz").write_bytes(b"not a policy at all")
    arrays, meta = load_arrays(POLICY)
    save_arrays(d / "no_episodes.npz", arrays, {k: v for k, v in meta.items()
                                                 if k != "episodes"})
    for name, value in (("nan", np.nan), ("inf", np.inf)):
        bad = dict(arrays)
        key = next(k for k, a in bad.items() if a.dtype.kind == "f")
        bad[key] = np.full_like(bad[key], value)
        save_arrays(d / f"{name}_tables.npz", bad, meta)
    (d / "dir.npz").mkdir()


@pytest.fixture(scope="module")
def bad(tmp_path_factory) -> Path:
    """A folder of bad files (:func:`make_bad_files`)."""
    return make_bad_files(tmp_path_factory.mktemp("bad"))


def make_bad_files(d: Path) -> Path:
    """Writes the bad files into ``d``: world specs, scenarios, policies, a plain file to put
    paths under."""
    texts = {
        "inf.yaml": spec(header="name: t\ncell_size: .inf\n"),
        "nan.yaml": spec(header="name: t\ncell_size: .nan\n"),
        "km.yaml": spec(header="name: t\ncell_size: 1000\n"),
        "tiny.yaml": spec(header="name: t\ncell_size: 0.01\n"),
        "wall.yaml": spec(header="name: t\nwall_height: -1\n"),
        "ragged.yaml": spec("#######\n#1 . .#\n#####\n"),
        "big.yaml": spec(_big_plan(65)),
        "bomb.yaml": BOMB + spec(),
        "nostart.yaml": spec("#######\n#. . .#\n#######\n"),
        "badchar.yaml": spec("#######\n#1 q .#\n#######\n"),
        "unknownkey.yaml": "colour: red\n" + spec(),
        "nofloor.yaml": "name: t\n",
        "list.yaml": "- 1\n- 2\n",
        "syntax.yaml": "name: [t\n",
        "empty.yaml": "",
        "walled.yaml": spec("#######\n#1 .#.#\n#######\n"),
        "s_unknown.yaml": "Mine:\n  world: world3\n  robotz: []\n",
        "s_type.yaml": "Mine:\n  random_seed: abc\n",
        "s_nonumber.yaml": "Mine:\n  robots:\n  - {heading: north}\n",
        "s_bomb.yaml": "Mine:\n  world: world3\n" + "".join(
            "  " + line + "\n" for line in BOMB.splitlines()),
        "s_range.yaml": "Mine:\n  robots: [{number: 12}]\n",
        "curve.csv": "trial,explored_fraction\n",
        "file": "a plain file\n",
    }
    for name, text in texts.items():
        (d / name).write_text(text)
    (d / "bytes.yaml").write_bytes(b"name: t\nfloor: |\n  #\xff####\n")
    (d / "dir.yaml").mkdir()
    (d / "s_dir.yaml").mkdir()
    _policy_files(d)
    (d / "pol_dir" / "usar_maxq.npz").mkdir(parents=True)
    return d


@pytest.fixture
def no_work(monkeypatch):
    """Every function that starts a simulation, training or evaluation fails the test."""
    def started(*args, **kwargs):
        raise WorkStarted("work started before the inputs were checked")
    experiments = importlib.import_module("maxq.domains.usar.experiments")
    for name in EXPERIMENT_WORK:
        monkeypatch.setattr(experiments, name, started)
    for module in list(sys.modules.values()):
        if getattr(module, "__name__", "").startswith(("scripts.", "diagrams.")):
            for name in WORK:
                if hasattr(module, name):
                    monkeypatch.setattr(module, name, started)


# (id, script, argv with {d} for the folder of bad files, text the message must hold)
W, S, P = "run_mission", "train_maxq", "evaluate"
CASES = [
    # ---- world specs (loaded through --world of the scripts) ---------------------------------
    ("spec-inf-cell", W, ["--world", "{d}/inf.yaml"], "inf.yaml:2:12"),
    ("spec-nan-cell", W, ["--world", "{d}/nan.yaml"], "nan.yaml:2:12"),
    ("spec-km-cell", P, ["--world", "{d}/km.yaml"], "km.yaml:2:12"),
    ("spec-tiny-cell", W, ["--world", "{d}/tiny.yaml"], "0.05..3"),
    ("spec-negative-wall", W, ["--world", "{d}/wall.yaml"], "wall.yaml:2:14"),
    ("spec-ragged", P, ["--world", "{d}/ragged.yaml"], "ragged.yaml:5:"),
    ("spec-ragged-run", W, ["--world", "{d}/ragged.yaml"], "ragged plan"),
    ("spec-65x65", W, ["--world", "{d}/big.yaml"], "at most 64 x 64"),
    ("spec-alias-bomb", W, ["--world", "{d}/bomb.yaml"], "bomb.yaml:1:5"),
    ("spec-undecodable", W, ["--world", "{d}/bytes.yaml"], "bytes.yaml:3:4"),
    ("spec-directory", W, ["--world", "{d}/dir.yaml"], "dir.yaml: is a folder"),
    ("spec-missing", P, ["--world", "{d}/nosuch.yaml"], "nosuch.yaml"),
    ("spec-no-start", W, ["--world", "{d}/nostart.yaml"], "no robot start"),
    ("spec-bad-char", W, ["--world", "{d}/badchar.yaml"], "badchar.yaml:4:6"),
    ("spec-unknown-key", W, ["--world", "{d}/unknownkey.yaml"], "unknownkey.yaml:1:1"),
    ("spec-no-floor", W, ["--world", "{d}/nofloor.yaml"], "missing key 'floor'"),
    ("spec-not-mapping", W, ["--world", "{d}/list.yaml"], "list.yaml:1"),
    ("spec-bad-yaml", W, ["--world", "{d}/syntax.yaml"], "syntax.yaml:2:1"),
    ("spec-empty", W, ["--world", "{d}/empty.yaml"], "empty.yaml"),
    ("spec-unreachable-run", W, ["--world", "{d}/walled.yaml"], "--allow-unreachable"),
    ("spec-unreachable-eval", P, ["--out", "{d}/o", "--world", "{d}/walled.yaml"],
     "walled.yaml"),
    ("spec-too-few-starts", W, ["--world", "{d}/walled.yaml", "--robots", "2"], "--robots"),
    ("spec-table7", "table7", ["--world", "{d}/ragged.yaml"], "ragged.yaml:5:"),
    ("spec-experiments", "experiments", ["--worlds-structured", "{d}/km.yaml"], "km.yaml:2"),
    ("spec-teleop", "teleop", ["--world", "{d}/inf.yaml"], "inf.yaml:2:12"),
    ("spec-depth-profile", "depth_profile", ["--world", "{d}/bomb.yaml"], "bomb.yaml:1:5"),
    ("spec-calibrate", "calibrate_durations", ["--world", "{d}/ragged.yaml"], "ragged.yaml"),
    # ---- scenarios ---------------------------------------------------------------------------
    ("scen-unknown-field", W, ["--scenario", "{d}/s_unknown.yaml", "--name", "Mine"],
     "s_unknown.yaml:3:3: unknown field 'robotz'"),
    ("scen-wrong-type", W, ["--scenario", "{d}/s_type.yaml", "--name", "Mine"],
     "s_type.yaml:2:16"),
    ("scen-no-number", W, ["--scenario", "{d}/s_nonumber.yaml", "--name", "Mine"],
     "s_nonumber.yaml:3:5: Scenario.robots[0]: the field 'number' is required"),
    ("scen-alias-bomb", W, ["--scenario", "{d}/s_bomb.yaml", "--name", "Mine"],
     "s_bomb.yaml:3:7"),
    ("scen-number-range", W, ["--scenario", "{d}/s_range.yaml", "--name", "Mine"],
     "s_range.yaml (Mine)"),
    ("scen-missing-file", W, ["--scenario", "{d}/nosuch.yaml"], "nosuch.yaml"),
    ("scen-directory", W, ["--scenario", "{d}/s_dir.yaml"], "s_dir.yaml: is a folder"),
    ("scen-unknown-name", W, ["--scenario", "{d}/s_type.yaml", "--name", "Other"],
     "unknown scenario 'Other'"),
    ("scen-text-unknown", W, ["--scenario-text", "{robotz: []}"], "--scenario-text:1:2"),
    ("scen-text-bool", W, ["--scenario-text", "{executive: {learn: 3}}"],
     "--scenario-text:1:21"),
    ("scen-text-nan", W, ["--scenario-text", "{simulation_duration: .nan}"],
     "--scenario-text:1:23"),
    ("scen-text-not-list", W, ["--scenario-text", "{robots: 3}"], "expected a list"),
    ("scen-text-syntax", W, ["--scenario-text", "{a: [1"], "--scenario-text:1:"),
    ("scen-text-negative", W, ["--scenario-text", "{simulation_duration: -1}"],
     "--scenario-text: Scenario.simulation_duration must be > 0"),
    ("scen-text-world", W, ["--scenario-text", "{world: world9}"], "unknown world 'world9'"),
    ("scen-text-nested", W, ["--scenario-text", "{plant_config: {time_stepp: 1}}"],
     "did you mean time_step"),
    ("scen-text-alias", W, ["--scenario-text", "{a: &x 1, b: *x}"], "aliases"),
    ("scen-draw-typo", "draw_diagram", ["--out", "{d}/o", "--scenario-text", "{robotz: 1}"],
     "--scenario-text:1:2"),
    ("scen-draw-name", "draw_diagram", ["--out", "{d}/o", "--scenario", "Nope"],
     "unknown scenario 'Nope'"),
    ("scen-convergence", "error_convergence", ["--out", "{d}/o", "--scenario-text", "{x: 1}"],
     "--scenario-text:1:2"),
    # ---- policies ----------------------------------------------------------------------------
    ("pol-truncated", W, ["--policy", "{d}/truncated.npz"], "truncated.npz: not an .npz"),
    ("pol-junk", P, ["--out", "{d}/o", "--policy", "{d}/junk.npz"], "junk.npz"),
    ("pol-no-episodes", W, ["--policy", "{d}/no_episodes.npz"], "'episodes'"),
    ("pol-nan", W, ["--policy", "{d}/nan_tables.npz"], "nan_tables.npz: table"),
    ("pol-inf", P, ["--out", "{d}/o", "--policy", "{d}/inf_tables.npz"], "non-finite"),
    ("pol-wrong-kind", W, ["--policy", str(FLAT_POLICY)], "holds a 'flat_q' policy"),
    ("pol-missing", W, ["--policy", "{d}/nosuch.npz"], "--policy"),
    ("pol-directory", W, ["--policy", "{d}/dir.npz"], "dir.npz"),
    ("pol-flat-truncated", P, ["--out", "{d}/o", "--methods", "flat-q", "--flat-policy",
                               "{d}/truncated.npz"], "truncated.npz"),
    ("pol-table7", "table7", ["--out", "{d}/o", "--policy", "{d}/nan_tables.npz"],
     "nan_tables.npz"),
    ("pol-experiments", "experiments", ["--out", "{d}/o", "--policy", "{d}/truncated.npz"],
     "truncated.npz"),
    ("pol-teleop", "teleop", ["--mode", "semi-autonomous", "--policy", "{d}/junk.npz"],
     "--policy"),
    ("pol-misses", "usar_misses", ["--out", "{d}/o", "--policy", "{d}/truncated.npz"],
     "truncated.npz"),
    # ---- arguments ---------------------------------------------------------------------------
    ("train-trials-0", S, ["--out", "{d}/o", "--trials", "0"], "--trials"),
    ("train-trials-negative", S, ["--out", "{d}/o", "--trials", "-3"], "--trials"),
    ("train-maps-0", S, ["--out", "{d}/o", "--maps", "0"], "--maps"),
    ("train-checkpoint-0", S, ["--out", "{d}/o", "--checkpoint-every", "0"],
     "--checkpoint-every"),
    ("train-robots-0", S, ["--out", "{d}/o", "--robots", "0"], "--robots"),
    ("train-robots-10", S, ["--out", "{d}/o", "--robots", "10"], "--robots"),
    ("train-stuck", S, ["--out", "{d}/o", "--stuck-probability", "1.5"], "--stuck-probability"),
    ("train-out-under-file", S, ["--out", "{d}/file/o"], "--out"),
    ("train-out-unwritable", S, ["--out", "/sys/usar_out"], "--out"),
    ("train-out-policy-dir", S, ["--out", "{d}/pol_dir"], "usar_maxq.npz is a folder"),
    ("eval-maps-0", P, ["--out", "{d}/o", "--maps", "0"], "--maps"),
    ("eval-repeats-0", P, ["--out", "{d}/o", "--world", "world3", "--repeats", "0"], "--repeats"),
    ("eval-robots-0", P, ["--out", "{d}/o", "--robots", "0"], "--robots"),
    ("eval-zero-missions", P, ["--out", "{d}/o", "--methods", "flat-q", "--flat-policy",
                               str(FLAT_POLICY), "--robots", "2"], "--robots"),
    ("eval-out-file", P, ["--out", "{d}/file"], "--out"),
    ("eval-report-under-file", P, ["--out", "{d}/o", "--report", "{d}/file/r.md"],
     "--report: cannot write"),
    ("eval-unknown-world", P, ["--out", "{d}/o", "--world", "world9"], "--world"),
    ("eval-world-starts", P, ["--out", "{d}/o", "--world", "world3", "--robots", "4"],
     "--robots"),
    ("eval-curves-missing", P, ["--out", "{d}/o", "--curves", "{d}/nosuch.csv"], "--curves"),
    ("eval-llr-inf", P, ["--out", "{d}/o", "--frontier-tag-llr", "inf"], "--frontier-tag-llr"),
    ("eval-no-policy", P, ["--out", "{d}/o", "--methods", "maxq"], "--policy"),
    ("run-out-under-file", W, ["--out", "{d}/file/o"], "--out"),
    ("run-out-is-file", W, ["--out", "{d}/file"], "--out"),
    ("run-html-unwritable", W, ["--html", "/sys/usar.html"], "--html"),
    ("run-html-directory", W, ["--html", "{d}"], "--html"),
    ("run-robots-4", W, ["--robots", "4"], "--robots"),
    ("run-time-0", W, ["--max-sim-time", "0"], "--max-sim-time"),
    ("run-time-nan", W, ["--max-sim-time", "nan"], "--max-sim-time"),
    ("run-untrained-frontier", W, ["--untrained", "--method", "frontier"], "--untrained"),
    ("run-seed-text", W, ["--seed", "abc"], "--seed"),
    ("table7-jobs-0", "table7", ["--out", "{d}/o", "--jobs", "0"], "--jobs"),
    ("table7-world", "table7", ["--out", "{d}/o", "--world", "world9"], "--world"),
    ("table7-out", "table7", ["--out", "{d}/file/o"], "--out"),
    ("table7-report-dir", "table7", ["--out", "{d}/o", "--report", "{d}"], "--report"),
    ("exp-seeds", "experiments", ["--out", "{d}/o", "--seeds", "5-2"], "--seeds"),
    ("exp-out", "experiments", ["--out", "{d}/file"], "--out"),
    ("faults-out", "fault_costs", ["--out", "{d}/file/o"], "--out"),
    ("faults-policy", "fault_costs", ["--out", "{d}/o", "--policy", "{d}/truncated.npz"],
     "truncated.npz"),
    ("socket-client-out", "usarsim_maxq_client", ["--out", "{d}/file/o"], "--out"),
    ("socket-client-port", "usarsim_maxq_client", ["--port", "70000"], "--port"),
    ("socket-client-html", "usarsim_maxq_client", ["--out", "{d}/o", "--html", "{d}/r.html"],
     "--html"),
    ("socket-mission-out", "usarsim_maxq_mission", ["--out", "{d}/file/o"], "--out"),
    ("socket-mission-policy", "usarsim_maxq_mission",
     ["--out", "{d}/o", "--policy", "{d}/truncated.npz"], "truncated.npz"),
    ("throughput-out", "batch_throughput", ["--out", "{d}/file/o"], "--out"),
    ("throughput-runs", "batch_throughput", ["--out", "{d}/o", "--runs", "dask"], "--runs"),
    ("throughput-batch", "batch_throughput", ["--out", "{d}/o", "--batch", "nope"], "--batch"),
    ("presets-policy", "compare_presets", ["--out", "{d}/o", "--policies", "{d}/truncated.npz"],
     "truncated.npz"),
    ("presets-out", "compare_presets", ["--out", "{d}/file/o", "--policies",
                                        "policies/usar_maxq.npz"], "--out"),
    ("presets-maps", "compare_presets", ["--out", "{d}/o", "--maps", "0", "--policies",
                                         "policies/usar_maxq.npz"], "--maps"),
    ("train-config", S, ["--out", "{d}/o", "--config", "fastest"], "--config"),
    ("eval3d-out", "evaluate_3d", ["--out", "{d}/file/o"], "--out"),
    ("eval3d-policy", "evaluate_3d", ["--out", "{d}/o", "--policy", "{d}/truncated.npz"],
     "truncated.npz"),
    ("eval3d-summarize", "evaluate_3d", ["--out", "{d}/o", "--summarize-only"],
     "--summarize-only"),
    ("eval3d-world", "evaluate_3d", ["--out", "{d}/o", "--world", "{d}/ragged.yaml"],
     "ragged.yaml"),
    ("eval3d-shard", "evaluate_3d", ["--out", "{d}/o", "--shard", "3/2"], "--shard"),
    ("soak-out", "soak", ["--out", "{d}/file/o"], "--out"),
    ("soak-missions", "soak", ["--missions", "0"], "--missions"),
    ("soak-world", "soak", ["--world", "{d}/ragged.yaml"], "ragged.yaml"),
    ("faults-summarize", "fault_costs", ["--out", "{d}/o", "--summarize-only"],
     "--summarize-only"),
    ("faults-kind", "fault_costs", ["--out", "{d}/o", "--faults", "melt"], "--faults"),
    ("teleop-robots", "teleop", ["--robots", "4"], "--robots"),
    ("teleop-out", "teleop", ["--out", "{d}/file/o"], "--out"),
    ("gamebots-pool", "usarsim_server", ["--pool", "0"], "--pool"),
    ("gamebots-replay", "usarsim_server", ["--replay", "{d}/nosuch.log"], "--replay"),
    ("gamebots-world", "usarsim_server", ["--world", "{d}/ragged.yaml"], "ragged.yaml"),
    ("generate-unknown", "generate_worlds", ["--bogus"], "--bogus"),
    ("benchmark-out", "benchmark", ["--out", "{d}/file/o"], "--out"),
    ("calibrate-terrain-seeds", "calibrate_terrain", ["--out", "{d}/o", "--seeds", "x"],
     "--seeds"),
    ("categorize-out", "categorize_accuracy", ["--out", "{d}/file/o"], "--out"),
    ("hierarchy-out", "draw_hierarchy", ["--out", "{d}/file/o"], "--out"),
    ("taxi-methods", "taxi_benchmark", ["--out", "{d}/o", "--methods", "bogus"], "bogus"),
    ("terrain-report", "terrain_table", ["--out", "{d}/o", "--report", "{d}/file/r.md"],
     "--report"),
    ("physics-out", "world_physics", ["--out", "{d}/file"], "--out"),
    ("convergence-report", "error_convergence", ["--out", "{d}/o", "--report", "{d}"],
     "--report"),
]


def run_script(script: str, argv: list[str], capsys) -> tuple[int, str]:
    """``scripts.<script>.main(argv)`` in this process: (exit status, stderr)."""
    module = importlib.import_module(f"scripts.{script}")
    try:
        code = module.main(argv)
    except SystemExit as e:
        code = e.code
    return code, capsys.readouterr().err


@pytest.mark.parametrize("script,argv,expected", [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_a_bad_input_is_a_clear_error_before_any_work(script, argv, expected, bad, capsys,
                                                      monkeypatch, no_work):
    monkeypatch.delenv("USAR_DEBUG", raising=False)
    argv = [a.replace("{d}", str(bad)) for a in argv]
    code, err = run_script(script, argv, capsys)
    assert code not in (0, None), err
    assert "error:" in err and expected.replace("{d}", str(bad)) in err, err
    assert "Traceback" not in err


def test_the_table_covers_every_kind_of_input_and_every_script():
    kinds = {c[0].split("-")[0] for c in CASES}
    assert len(CASES) >= 60 and {"spec", "scen", "pol"} <= kinds
    scripts = {p.stem for p in (REPO / "scripts").glob("*.py")} - {"__init__"}
    assert scripts <= {c[1] for c in CASES}


def test_allow_unreachable_passes_the_checks(bad, capsys, no_work):
    """``--allow-unreachable`` takes the walled world past every check to the mission builder
    (the replaced one: it raises WorkStarted)."""
    with pytest.raises(WorkStarted):
        run_script(W, ["--world", str(bad / "walled.yaml"), "--allow-unreachable",
                       "--out", str(bad / "o"), "--method", "frontier"], capsys)


@pytest.mark.slow
def test_the_metrics_count_the_unreachable_cells(bad, tmp_path, capsys):
    """A real (short) mission on the walled world with --allow-unreachable: metrics.json says
    one cell was unreachable."""
    code, err = run_script(W, ["--world", str(bad / "walled.yaml"), "--allow-unreachable",
                               "--out", str(tmp_path), "--method", "frontier",
                               "--max-sim-time", "2", "--quiet"], capsys)
    assert code == 0, err
    assert json.loads((tmp_path / "metrics.json").read_text())["unreachable_cells"] == 1


def test_summaries_are_valid_json_with_null_for_non_finite(tmp_path):
    path = write_json(tmp_path / "s.json", {"t": float("inf"), "x": [np.float64("nan"), 1.5],
                                            "n": np.int64(3)})
    assert json.loads(path.read_text()) == {"t": None, "x": [None, 1.5], "n": 3}
    assert finite_json((1, float("-inf"))) == [1, None]


def test_debug_env_shows_the_traceback(monkeypatch):
    @user_errors
    def main(argv=None):
        raise UserError("--flag", "expected something")

    assert main([]) == 2
    monkeypatch.setenv("USAR_DEBUG", "1")
    with pytest.raises(UserError, match="--flag: expected something"):
        main([])


@pytest.mark.parametrize("debug", [False, True], ids=["plain", "debug"])
def test_the_top_level_wrapper_prints_no_traceback_unless_debugging(debug, tmp_path):
    (tmp_path / "file").write_text("x")
    argv = [sys.executable, str(REPO / "scripts" / "train_maxq.py"),
            "--out", str(tmp_path / "file" / "o")] + (["--debug"] if debug else [])
    env = {"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"}
    done = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode != 0 and "--out" in done.stderr
    assert ("Traceback" in done.stderr) == debug
    if not debug:
        assert done.stderr.startswith("error: --out: cannot create the folder")
