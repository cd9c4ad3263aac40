"""Running one 3D mission end to end: the code behind ``scripts/run_mission.py`` and
``scripts/table7.py``.

:func:`run_mission` builds the mission diagram of :class:`MissionOptions` (a world, a team, a
control mode, a policy file or an untrained learner), advances it until every robot's mission
is over or the time limit passes, and writes the results into ``options.out``:

* ``metrics.json`` and ``timeseries.csv`` of the :class:`~systems.mission_monitor.MissionMonitor`
  (ground truth: coverage, victims, collisions, incapacitations), plus the executive's own
  numbers (decisions, primitives, return per robot) under ``"executive"``;
* ``explored.png``: explored percentage against simulated time, as the thesis's Figure 18;
* with ``html``, a self-contained Meshcat replay (``StartRecording`` / ``PublishRecording`` /
  ``StaticHtml``) that opens in a browser without a server.

A run that hits the time limit still writes everything (``"finished": false``).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from diagrams.mission import MakeMissionDiagram
from diagrams.mission_batch import write_atomic
from diagrams.rescue import MakeSimulator, resolve_world
from diagrams.scenario import RobotConfig, Scenario
from maxq.domains.usar.task import CONTROL_MODES, TaskConfig
from systems.human_operator import HumanOperatorConfig
from worlds.spec import load_world_spec
from systems.maxq_executive import MaxqExecutiveConfig, SUMMARY_FIELDS

DEFAULT_POLICY = Path(__file__).resolve().parent.parent / "policies" / "usar_maxq.npz"


@dataclasses.dataclass
class MissionOptions:
    """What :func:`run_mission` runs.

    Attributes:
        world: a world name (world1..world4) or a world-spec file.
        robots: team size (robots 1..K start on the spec's cells 1..K).
        mode: "autonomous" or "semi-autonomous".
        policy: a policy file of ``scripts/train_maxq.py``; None starts untrained.
        seed: the scenario's random seed (sensor noise, exploration streams).
        max_sim_time: time limit (in simulated seconds).
        learn: keep learning online during the mission.
        out: output folder (None: write nothing).
        meshcat: draw in a localhost Meshcat; html: also save a replay to this file.
        progress: print a progress bar in simulated time.
        heading: the robots' start heading.
    """

    world: str = "world3"
    robots: int = 1
    mode: str = "autonomous"
    policy: Path | None = DEFAULT_POLICY
    seed: int = 0
    max_sim_time: float = 1500.0
    learn: bool = True
    out: Path | None = None
    meshcat: bool = False
    html: Path | None = None
    progress: bool = True
    heading: str = "east"

    def validate(self) -> None:
        if self.mode not in CONTROL_MODES:
            raise ValueError(f"mode must be one of {', '.join(CONTROL_MODES)}, got {self.mode!r}")
        if int(self.robots) != self.robots or not 1 <= self.robots <= 9:
            raise ValueError(f"robots must be an integer in 1..9, got {self.robots!r}")
        if not self.max_sim_time > 0:
            raise ValueError(f"max_sim_time must be > 0 (in seconds), got {self.max_sim_time!r}")
        if self.policy is not None and not Path(self.policy).is_file():
            raise FileNotFoundError(f"policy file {self.policy} does not exist (train one with "
                                    "scripts/train_maxq.py, or run untrained)")


def load_mission_learner(policy: Path | None, mode: str):
    """The MAXQ learner of a policy file (or a fresh, untrained one) for control ``mode``."""
    from maxq.domains.usar.experiments import load_policy, make_learner

    if policy is None:
        return make_learner("maxq", control_mode=mode)
    learner, _ = load_policy(Path(policy), "maxq", control_mode=mode)
    return learner


def mission_scenario(options: MissionOptions) -> Scenario:
    spec = load_world_spec(resolve_world(options.world))
    missing = [k for k in range(1, options.robots + 1) if k not in spec.starts]
    if missing:
        raise ValueError(f"world {spec.name!r} has starts for robots "
                         f"{sorted(spec.starts)}, not for {missing} (--robots {options.robots})")
    return Scenario(world=options.world, robots=[RobotConfig(number=k, heading=options.heading)
                                                 for k in range(1, options.robots + 1)],
                    random_seed=options.seed, meshcat=options.meshcat or options.html is not None)


@dataclasses.dataclass
class MissionResult:
    """What :func:`run_mission` measured and wrote, and the diagram and simulator it ran (to
    inspect the final Context: ``simulator.get_context()``)."""

    metrics: dict
    finished: bool
    paths: dict
    mission: object = None
    simulator: object = None


def run_mission(options: MissionOptions, *, learner=None) -> MissionResult:
    """Runs the mission of ``options`` (see the module docstring). ``learner`` overrides the
    policy file (its tables are copied; the caller's learner is not changed)."""
    options.validate()
    scenario = mission_scenario(options)
    if learner is None:
        learner = load_mission_learner(options.policy, options.mode)
    semi = options.mode == "semi-autonomous"
    task = TaskConfig(control_mode=options.mode)
    mission = MakeMissionDiagram(
        scenario=scenario, learner=learner, task=task,
        executive=MaxqExecutiveConfig(control_mode=options.mode, learn=options.learn),
        operator=HumanOperatorConfig(delay_s=task.operator_delay_s,
                                     max_steps=task.operator_steps) if semi else None)
    simulator = MakeSimulator(rescue=mission, scenario=scenario)
    context = simulator.get_mutable_context()
    if not semi:
        for name in mission.robots:
            for signal in ("operator_command", "operator_status"):
                mission.diagram.GetInputPort(f"{name}.{signal}").FixValue(context, [0.0, 0.0])
    meshcat = mission.meshcat
    if options.html is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    done_port = mission.diagram.GetOutputPort("mission_done")
    simulator.Initialize()
    bar = None
    if options.progress:
        from tqdm import tqdm

        bar = tqdm(total=round(options.max_sim_time), unit="sim s", desc=mission.spec.name)
    wall0 = time.perf_counter()
    finished = False
    chunk = 2.0
    while context.get_time() < options.max_sim_time - 1e-9:
        simulator.AdvanceTo(min(options.max_sim_time, context.get_time() + chunk))
        if bar is not None:
            bar.n = round(context.get_time())
            bar.refresh()
        if done_port.Eval(context)[0] > 0.5:
            finished = True
            break
    wall = time.perf_counter() - wall0
    if bar is not None:
        bar.close()
    # One more monitor poll so the metrics see the final map.
    simulator.AdvanceTo(context.get_time() + mission.monitor.config.period)
    state = mission.executive.get_state(mission.executive.GetMyContextFromRoot(context))
    log = state.team.log
    summary = np.asarray(mission.diagram.GetOutputPort("executive_summary").Eval(context))
    per_robot = {name: dict(zip(SUMMARY_FIELDS, summary[i * len(SUMMARY_FIELDS):
                                                       (i + 1) * len(SUMMARY_FIELDS)].tolist()))
                 for i, name in enumerate(mission.robots)}
    metrics = mission.monitor.metrics(
        mission.monitor_context(context), wall_time_s=wall, control_mode=options.mode,
        human_requests=(log.human_necessary, log.human_unnecessary))
    metrics["real_time_factor"] = context.get_time() / wall if wall > 0 else math.nan
    metrics["finished"] = finished
    for name, run in zip(mission.robots, state.runs):
        per_robot[name]["time_by_primitive"] = {
            k: [v[0], round(v[1], 2)] for k, v in sorted(run.time_by_primitive.items())}
        per_robot[name]["actions"] = dict(sorted(run.actions.items()))
        per_robot[name]["outcomes"] = dict(sorted(run.outcomes.items()))
    metrics["executive"] = per_robot
    metrics["policy"] = str(options.policy) if options.policy is not None else None
    metrics["seed"] = options.seed
    series = mission.monitor.series(mission.monitor_context(context))
    metrics["time_to_coverage_s"] = time_to_coverage(series)
    paths = {}
    if options.out is not None:
        out = Path(options.out)
        extra = {k: metrics[k] for k in ("real_time_factor", "finished", "executive", "policy",
                                         "seed", "time_to_coverage_s")}
        m_path, s_path = mission.write_metrics(
            context, out, wall_time_s=wall, control_mode=options.mode,
            human_requests=(log.human_necessary, log.human_unnecessary), extra=extra)
        paths = {"metrics": m_path, "timeseries": s_path,
                 "figure": plot_explored(series, out / "explored.png",
                                         title=f"{mission.spec.name}, {options.robots} robot(s), "
                                               f"{options.mode}")}
    if options.html is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
        html = Path(options.html)
        html.parent.mkdir(parents=True, exist_ok=True)
        paths["html"] = write_atomic(html, meshcat.StaticHtml())
    return MissionResult(metrics=metrics, finished=finished, paths=paths, mission=mission,
                         simulator=simulator)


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
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=120)
    os.replace(tmp, path)
    return path


__all__ = ["COVERAGE_MARKS", "DEFAULT_POLICY", "MissionOptions", "MissionResult", "load_mission_learner",
           "mission_scenario", "plot_explored", "run_mission", "time_to_coverage"]
