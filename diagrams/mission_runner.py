"""Running one 3D mission end to end: the code behind ``scripts/run_mission.py`` and
``scripts/table7.py``.

:func:`run_mission` builds the mission diagram of a :class:`MissionOptions` (a
:class:`~diagrams.scenario.Scenario`, which holds the world, the team, the control mode, the
time limit ``simulation_duration`` and every system's settings, plus a policy file or an
untrained learner), advances it until every robot's mission is over or the time limit passes,
and writes the results into ``options.out``:

* ``metrics.json`` and ``timeseries.csv`` of the :class:`~systems.mission_monitor.MissionMonitor`
  (ground truth: coverage, victims, collisions, incapacitations), plus the executive's own
  numbers (decisions, primitives, return per robot) under ``"executive"``;
* with ``Scenario.faults``, ``"faults"`` in ``metrics.json``: per fault when it began and what
  it cost the robot (:func:`systems.fault_report.fault_records`);
* ``explored.png``: explored percentage against simulated time, as the thesis's Figure 18;
* with ``html``, a self-contained Meshcat replay (``StartRecording`` / ``PublishRecording`` /
  ``StaticHtml``) that opens in a browser without a server.

These files are one output set (:mod:`fileio.output_set`, ``docs/decisions/output-sets.md``):
a run killed at any moment leaves ``out`` holding the previous run's files or this run's, never
some of each, and a file that cannot be written (a figure, an html path) is reported in
``MissionResult.failures`` while the others are written. A run that hits the time limit still
writes everything (``"finished": false``). A scenario
comes from ``diagrams/scenarios.yaml`` (:func:`diagrams.scenario.load_scenario`) or from the
command-line shorthand of :func:`mission_scenario`::

    options = MissionOptions(scenario=mission_scenario(world="world4", robots=3), out=Path("o"))
    result = run_mission(options)
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from tqdm import tqdm

from diagrams.mission import MakeMissionDiagram
from diagrams.preflight import check_scenario_world
from diagrams.rescue import MakeSimulator, resolve_world
from diagrams.scenario import RobotConfig, Scenario, load_scenario, with_control_mode
from maxq.domains.usar.experiments import load_policy, make_learner
from systems.executive import SUMMARY_FIELDS
from systems.executive.policy import FlatQPolicy, FrontierPolicy
from systems.fault_report import fault_records
from fileio import UserError, atomic_path, output_set, write_text
from worlds.spec import load_world_spec

DEFAULT_POLICY = Path(__file__).resolve().parent.parent / "policies" / "usar_maxq.npz"
# The named scenario of a mission run with no other choice (World 3, one robot, autonomous,
# 1500 simulated s): diagrams/scenarios.yaml.
DEFAULT_SCENARIO = "Mission"
# The files of a mission's output set in ``out`` (the html replay joins them when asked for).
MISSION_FILES = ("metrics.json", "timeseries.csv", "explored.png")


def default_mission_scenario() -> Scenario:
    """The :data:`DEFAULT_SCENARIO` of ``diagrams/scenarios.yaml``."""
    return load_scenario(scenario_name=DEFAULT_SCENARIO)


@dataclasses.dataclass
class MissionOptions:
    """What :func:`run_mission` runs (loadable with :func:`diagrams.typed_yaml.load_typed`).

    Attributes:
        scenario: the world, the team, the control mode (``scenario.executive.control_mode``),
            the seed, the time limit (``scenario.simulation_duration``, in simulated seconds),
            online learning (``scenario.executive.learn``) and every system's settings.
        policy: a policy file of ``scripts/train_maxq.py``; None starts untrained.
        out: output folder (None: write nothing).
        html: also save a self-contained Meshcat replay to this file (draws in a Meshcat).
        progress: print a progress bar in simulated time.
        method: who decides (:data:`METHODS`, see :func:`mission_policy`); ``policy`` is its
            file (a MAXQ policy for ``"maxq"``, a flat-Q one for ``"flat-q"``, unused for
            ``"frontier"``).
    """

    scenario: Scenario = dataclasses.field(default_factory=default_mission_scenario)
    policy: Path | None = DEFAULT_POLICY
    out: Path | None = None
    html: Path | None = None
    progress: bool = True
    method: str = "maxq"

    def validate(self) -> None:
        self.scenario.validate()
        if self.method not in METHODS:
            raise ValueError(f"method {self.method!r}: expected one of {', '.join(METHODS)}")
        if self.policy is not None and not Path(self.policy).is_file():
            raise UserError(str(self.policy), "no such policy file (train one with "
                                              "scripts/train_maxq.py, or run untrained)")


METHODS = ("maxq", "frontier", "flat-q")  # who decides in a mission (see mission_policy)
DEFAULT_FLAT_POLICY = DEFAULT_POLICY.with_name("usar_flat_q.npz")


def mission_policy(method: str, policy: Path | None, *, num_robots: int, mode: str):
    """The decider of a mission run by ``method`` (one of :data:`METHODS`): ``"maxq"`` the
    MAXQ learner of the ``policy`` file (untrained when None; the executive runs it and it keeps
    learning), ``"frontier"`` the greedy nearest-frontier baseline (the same evidence threshold
    for tags as in the cell-level comparison; ``policy`` unused), ``"flat-q"`` the greedy policy
    of a flat-Q ``policy`` file of ``scripts/train_maxq.py --method flat-q``."""
    if method == "maxq":
        return load_mission_learner(policy, mode)
    if method == "frontier":
        return FrontierPolicy(num_robots=num_robots)
    if method == "flat-q":
        if policy is None:
            raise UserError("--policy", "--method flat-q needs a flat-Q policy file")
        learner, _ = load_policy(Path(policy), "flat-q", control_mode=mode)
        return FlatQPolicy(learner)
    raise ValueError(f"unknown method {method!r}; valid: {', '.join(METHODS)}")


def load_mission_learner(policy: Path | None, mode: str):
    """The MAXQ learner of a policy file (or a fresh, untrained one) for control ``mode``."""
    if policy is None:
        return make_learner("maxq", control_mode=mode)
    learner, _ = load_policy(Path(policy), "maxq", control_mode=mode)
    return learner


def mission_scenario(base: Scenario | None = None, *, world: str | None = None,
                     robots: int | None = None, heading: str | None = None,
                     mode: str | None = None, seed: int | None = None,
                     max_sim_time: float | None = None, learn: bool | None = None,
                     meshcat: bool | None = None) -> Scenario:
    """``base`` (default: :func:`default_mission_scenario`; not modified) with the shorthand
    fields of the command line set (None: keep the base's): ``world``; ``robots`` K (robots
    1..K, all with ``heading``, default the base's first robot's); ``mode`` (the executive's
    and the task's, with the scripted operator when semi-autonomous:
    :func:`diagrams.scenario.with_control_mode`); ``seed`` (``random_seed``); ``max_sim_time``
    (``simulation_duration``); ``learn`` (``executive.learn``); ``meshcat``."""
    s = default_mission_scenario() if base is None else base
    fields = {k: v for k, v in (("world", world), ("random_seed", seed),
                                ("simulation_duration", max_sim_time), ("meshcat", meshcat))
              if v is not None}
    if robots is not None or heading is not None:
        heading = heading or s.robots[0].heading
        numbers = range(1, robots + 1) if robots is not None else [r.number for r in s.robots]
        fields["robots"] = [RobotConfig(number=k, heading=heading) for k in numbers]
    if learn is not None:
        fields["executive"] = dataclasses.replace(s.executive, learn=learn)
    s = dataclasses.replace(s, **fields)
    if mode is not None:
        s = with_control_mode(s, mode, operator=True)
    if robots is not None:
        spec = load_world_spec(resolve_world(s.world))
        missing = [k for k in range(1, robots + 1) if k not in spec.starts]
        if missing:
            raise UserError("--robots", f"world {spec.name!r} has starts for robots "
                             f"{sorted(spec.starts)}, not for {missing} (--robots {robots})")
    s.validate()
    return s


@dataclasses.dataclass
class MissionResult:
    """What :func:`run_mission` measured and wrote (``paths``: label -> file; ``failures``: the
    output files that could not be written, with why), the monitor's series, and the diagram
    and simulator it ran (to inspect the final Context: ``simulator.get_context()``)."""

    metrics: dict
    finished: bool
    paths: dict
    mission: object = None
    simulator: object = None
    series: dict | None = None
    failures: dict = dataclasses.field(default_factory=dict)  # output file -> why unwritten


def run_mission(options: MissionOptions, *, learner=None) -> MissionResult:
    """Runs the mission of ``options`` (see the module docstring). ``learner`` overrides the
    policy file (its tables are copied; the caller's learner is not changed). Every input is
    checked before the diagram is built (a UserError naming the file). The output files are one
    set (:func:`fileio.output_set`, entered before the simulation: an ``out`` that cannot be
    written fails first); a file that cannot be written is in ``result.failures`` and the others
    are still written."""
    options.validate()
    _, unreachable = check_scenario_world(options.scenario)
    return _with_outputs(options, lambda: _simulate(options, learner, unreachable))


def finish_mission(mission, simulator, options: MissionOptions, *, wall: float,
                   finished: bool) -> MissionResult:
    """The end of a mission run: one more monitor poll, then the metrics, and the files of
    ``options.out`` (and ``options.html``) written as :func:`run_mission` writes them (one set).
    For a caller that advanced ``mission``'s ``simulator`` itself (the Gamebots client,
    :mod:`diagrams.socket_client`); ``wall``: the wall time it took (s), ``finished``: whether
    ``mission_done`` came before the time limit."""
    _, unreachable = check_scenario_world(options.scenario)
    return _with_outputs(options, lambda: _finish(mission, simulator, options, wall=wall,
                                                  finished=finished, unreachable=unreachable))


def mission_simulator(mission, scenario: Scenario):
    """The Simulator of a mission diagram (:func:`diagrams.rescue.MakeSimulator`), with every
    robot's operator inputs fixed to "no operator" when the scenario has no scripted one."""
    simulator = MakeSimulator(rescue=mission, scenario=scenario)
    context = simulator.get_mutable_context()
    if scenario.operator is None:
        for name in mission.robots:
            for signal in ("operator_command", "operator_status"):
                mission.diagram.GetInputPort(f"{name}.{signal}").FixValue(context, [0.0, 0.0])
    return simulator


def _with_outputs(options: MissionOptions, produce) -> MissionResult:
    """``produce()`` (the simulation) inside the mission's output set, then its files written
    into the set; the result's ``paths`` and ``failures`` say what was written."""
    with _output_stage(options) as stage:
        result = produce()
        if stage is not None:
            labels = _write_outputs(stage, result, options)
    if stage is not None:
        result.paths = {label: stage.paths[key] for label, key in labels.items()
                        if key in stage.paths}
        result.failures = dict(stage.failures)
    return result


def _output_stage(options: MissionOptions):
    """The output set of a mission: ``mission`` in ``out`` (with the html file, wherever it is),
    or the html file alone; a null context when nothing is written."""
    if options.out is not None:
        return output_set(options.out, "mission", members=MISSION_FILES)
    if options.html is not None:
        return output_set(Path(options.html).parent, Path(options.html).name)
    return contextlib.nullcontext()


def _simulate(options: MissionOptions, learner, unreachable: int) -> MissionResult:
    """Builds and runs the mission; the result holds the metrics and the final context."""
    scenario = options.scenario
    if options.html is not None:
        scenario = dataclasses.replace(scenario, meshcat=True)
    mode, limit = scenario.control_mode, scenario.simulation_duration
    if learner is None:
        learner = mission_policy(options.method, options.policy,
                                 num_robots=len(scenario.robots), mode=mode)
    mission = MakeMissionDiagram(scenario=scenario, learner=learner)
    simulator = mission_simulator(mission, scenario)
    if options.html is not None:
        mission.meshcat.StartRecording(set_visualizations_while_recording=False)
    wall, finished = _advance(mission, simulator, limit, options.progress)
    return _finish(mission, simulator, options, wall=wall, finished=finished,
                   unreachable=unreachable)


def _finish(mission, simulator, options: MissionOptions, *, wall: float, finished: bool,
            unreachable: int) -> MissionResult:
    """One more monitor poll (so the metrics see the final map), then the metrics."""
    context = simulator.get_mutable_context()
    simulator.AdvanceTo(context.get_time() + mission.monitor.config.period)
    metrics, series = _metrics(mission, context, options, wall=wall, finished=finished)
    metrics["unreachable_cells"] = unreachable
    return MissionResult(metrics=metrics, finished=finished, paths={}, mission=mission,
                         simulator=simulator, series=series)


def _write_outputs(stage, result: MissionResult, options: MissionOptions) -> dict:
    """Writes the mission's files into ``stage`` (metrics and series first: a figure or replay
    that fails leaves them); returns label -> the set's key of each file."""
    mission, context = result.mission, result.simulator.get_context()
    mode, metrics = options.scenario.control_mode, result.metrics
    labels = {}
    if options.out is not None:
        extra = {k: metrics[k] for k in ("real_time_factor", "finished", "executive", "policy",
                                         "seed", "time_to_coverage_s", "faults",
                                         "unreachable_cells")
                 if k in metrics}
        with stage.member("metrics.json", "timeseries.csv"):
            mission.write_metrics(context, stage.folder, wall_time_s=metrics["wall_time_s"],
                                  control_mode=mode, extra=extra,
                                  human_requests=_human_requests(mission, context))
        with stage.member("explored.png"):
            plot_explored(result.series, stage.path("explored.png"),
                          title=f"{mission.spec.name}, {len(mission.robots)} robot(s), {mode}")
        labels = {"metrics": "metrics.json", "timeseries": "timeseries.csv",
                  "figure": "explored.png"}
    if options.html is not None:
        with stage.member(options.html):
            mission.meshcat.StopRecording()
            mission.meshcat.PublishRecording()
            write_text(stage.path(options.html), mission.meshcat.StaticHtml())
        labels["html"] = stage.key(options.html)
    return labels


def _advance(mission, simulator, limit: float, progress: bool) -> tuple[float, bool]:
    """Advances the mission in 2 s chunks until ``mission_done`` or the time ``limit``;
    returns (wall time in s, finished)."""
    context = simulator.get_mutable_context()
    done_port = mission.diagram.GetOutputPort("mission_done")
    simulator.Initialize()
    bar = None
    if progress:
        bar = tqdm(total=round(limit), unit="sim s", desc=mission.spec.name)
    wall0 = time.perf_counter()
    finished = False
    chunk = 2.0
    while context.get_time() < limit - 1e-9:
        simulator.AdvanceTo(min(limit, context.get_time() + chunk))
        if bar is not None:
            bar.n = round(context.get_time())
            bar.refresh()
        if done_port.Eval(context)[0] > 0.5:
            finished = True
            break
    wall = time.perf_counter() - wall0
    if bar is not None:
        bar.close()
    return wall, finished


def _human_requests(mission, context) -> tuple[int, int]:
    state = mission.executive.get_state(mission.executive.GetMyContextFromRoot(context))
    return state.team.log.human_necessary, state.team.log.human_unnecessary


def _metrics(mission, context, options, *, wall: float, finished: bool):
    """The monitor's metrics plus the executive's per-robot numbers; and the monitor series."""
    state = mission.executive.get_state(mission.executive.GetMyContextFromRoot(context))
    summary = np.asarray(mission.diagram.GetOutputPort("executive_summary").Eval(context))
    n = len(SUMMARY_FIELDS)
    per_robot = {name: dict(zip(SUMMARY_FIELDS, summary[i * n:(i + 1) * n].tolist()))
                 for i, name in enumerate(mission.robots)}
    metrics = mission.monitor.metrics(
        mission.monitor_context(context), wall_time_s=wall,
        control_mode=options.scenario.control_mode,
        human_requests=_human_requests(mission, context))
    metrics["real_time_factor"] = context.get_time() / wall if wall > 0 else math.nan
    metrics["finished"] = finished
    for name, run in zip(mission.robots, state.runs):
        per_robot[name]["time_by_primitive"] = {
            k: [v[0], round(v[1], 2)] for k, v in sorted(run.time_by_primitive.items())}
        per_robot[name]["actions"] = dict(sorted(run.actions.items()))
        per_robot[name]["outcomes"] = dict(sorted(run.outcomes.items()))
    metrics["executive"] = per_robot
    policy = str(options.policy) if options.policy is not None else None
    metrics["policy"] = policy if options.method == "maxq" else \
        f"{options.method}" + (f" ({policy})" if options.method == "flat-q" else "")
    metrics["seed"] = options.scenario.random_seed
    series = mission.monitor.series(mission.monitor_context(context))
    metrics["time_to_coverage_s"] = time_to_coverage(series)
    schedule = mission.rescue.faults
    if schedule is not None:
        metrics["faults"] = fault_records(
            schedule.faults, schedule.starts(schedule.GetMyContextFromRoot(context)), metrics,
            series, cell_size=mission.spec.cell_size, end_time=context.get_time())
    return metrics, series


# Coverage marks of ``time_to_coverage_s`` (0.925, 0.938, 1.0: the thesis's Table 7 coverages).
COVERAGE_MARKS = (0.5, 0.9, 0.925, 0.938, 1.0)


def time_to_coverage(series: dict, fractions=COVERAGE_MARKS) -> dict:
    """Simulated time (s) at which the explored fraction first reached each of ``fractions``
    (None if never)."""
    t, f = series["time_s"], series["explored_fraction"]
    out = {}
    for x in fractions:
        hit = np.flatnonzero(f >= x - 1e-9)
        out[f"{x:g}"] = float(t[hit[0]]) if hit.size else None
    return out


def plot_explored(series: dict, path: Path, *, title: str = "") -> Path:
    """Figure 18 style: explored percentage against simulated time (atomic PNG write)."""
    fig = Figure(figsize=(6, 3.5))  # no pyplot: no backend, no global figure registry
    ax = fig.subplots()
    ax.plot(series["time_s"], 100 * series["explored_fraction"], color="tab:blue")
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel("explored (%)")
    ax.set_ylim(0, 102)
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    return path


__all__ = ["COVERAGE_MARKS", "DEFAULT_FLAT_POLICY", "DEFAULT_POLICY", "DEFAULT_SCENARIO",
           "METHODS", "MissionOptions", "MissionResult", "default_mission_scenario",
           "finish_mission", "load_mission_learner", "mission_policy", "mission_scenario",
           "mission_simulator", "plot_explored", "run_mission", "time_to_coverage"]
