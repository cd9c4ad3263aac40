"""Training and evaluation of the USAR methods (the code behind ``scripts/train_maxq.py``,
``scripts/evaluate.py`` and ``scripts/benchmarks/usar.py``).

Methods compared (``METHODS``):

* ``maxq``: the hierarchy of :mod:`maxq.domains.usar.hierarchy` learned with MAXQ-Q. Every
  robot of a team learns into the same (shared) tables: robot 0 through
  ``MaxqLearner.run_episode``, each teammate through a learning
  :class:`~maxq.domains.usar.executor.StackExecutor` (its own execution stack, advanced in
  clock order, seeded from the mission's stream). At evaluation, every robot acts greedily and
  keeps learning online within each mission (the thesis: "the MAXQ task hierarchy updates the
  value functions ... in an online manner during a search and rescue task"), starting every
  mission from the trained tables.
* ``maxq-frozen``: the same tables, greedy, no online updates by any robot.
* ``flat-q``: flat Q-learning on the same state features (:mod:`maxq.domains.usar.baselines`).
* ``frontier``: greedy nearest-frontier exploration (explore_lite's cost).

Scenes: training maps are ``random_world_spec(seed)`` for seeds ``train_seed .. +maps``; held-out
maps use seeds from ``HELD_OUT_SEED`` on, which no training run uses.

Reads policy files (``.npz``, :mod:`maxq.persistence`) and world specs; writes only what the
scripts ask for (policy ``.npz`` files, learning curves and mission rows as CSV, ``summary.json``,
coverage PNGs). Measured results: ``docs/results/usar_evaluation.md`` (written by
``scripts/evaluate.py --report``) and, from earlier runs, ``docs/results/recorded/``; the task
rules they led to: ``docs/decisions/``.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from tqdm import tqdm

from fileio import open_atomic
from fileio import write_json as fileio_write_json
from maxq.domains.usar.baselines import FlatUsarMDP, GreedyFrontier, run_policy_mission
from maxq.domains.usar.domain import DomainConfig
from maxq.domains.usar.executor import StackExecutor
from maxq.domains.usar.hierarchy import build_hierarchy
from maxq.domains.usar.presets import REFERENCE, LearningSettings, preset, robot_clock
from maxq.domains.usar.robot_mdp import UsarRobotMDP
from maxq.domains.usar.task_config import TaskConfig
from maxq.domains.usar.team import UsarTeam
from maxq.exploration import EpsilonGreedy
from maxq.flat_q import FlatQLearner
from maxq.maxq_q import MaxqLearner
from maxq.persistence import load_arrays, load_learner, save_learner
from maxq.random_stream import RandomStream
from maxq.schedules import ExponentialDecay
from worlds.random_scene import random_world_spec
from worlds.spec import WorldSpec

METHODS = ("maxq", "maxq-frozen", "flat-q", "frontier")
HELD_OUT_SEED = 1_000_000
TRAINABLE = ("maxq", "flat-q")
METRIC_KEYS = ("explored_fraction", "victims_found", "victims_total", "false_tags",
               "collisions", "incapacitations", "human_requests", "human_requests_necessary",
               "human_requests_unnecessary", "sim_time_s", "wall_time_s", "time_to_90_s",
               "primitives")


def training_scenes(maps: int, seed: int = 0, robots: int = 1) -> list[WorldSpec]:
    """The random training maps (seeds ``seed .. seed + maps - 1``, ``robots`` starts each)."""
    if maps < 1:
        raise ValueError(f"maps must be >= 1, got {maps}")
    return [random_world_spec(seed + k, n_robots=robots) for k in range(maps)]


def held_out_scenes(maps: int, seed: int = 0, robots: int = 1) -> list[WorldSpec]:
    """Random maps never used for training."""
    return [random_world_spec(HELD_OUT_SEED + seed * 10_000 + k, n_robots=robots)
            for k in range(maps)]


def make_learner(method: str, *, control_mode: str = "autonomous",
                 settings: LearningSettings | None = None, info=None, config: str = REFERENCE):
    """A fresh learner for ``method`` (``maxq`` or ``flat-q``) with ``settings`` (default: those
    of the preset ``config``, :mod:`maxq.domains.usar.presets`; ``smdp`` settings discount by
    the robot's clock, MAXQ only)."""
    settings = settings or preset(config).settings
    if method == "maxq":
        hierarchy = build_hierarchy(control_mode)
        mdp_info = info or UsarRobotMDP([random_world_spec(0)], gamma=settings.gamma).info
        return MaxqLearner(hierarchy, mdp_info, exploration=EpsilonGreedy(
            ExponentialDecay(settings.epsilon, settings.epsilon_rate, settings.epsilon_min)),
            learning_rate=settings.learning_rate,
            clock=robot_clock if settings.smdp else None)
    if method == "flat-q" and (settings.smdp or config != REFERENCE):
        raise ValueError(f"configuration {config!r} is for maxq; flat-q trains the reference")
    if method == "flat-q":
        cfg = TaskConfig(control_mode=control_mode)
        mdp_info = info or FlatUsarMDP([random_world_spec(0)], config=cfg,
                                       gamma=settings.gamma).info
        return FlatQLearner(mdp_info, exploration=EpsilonGreedy(
            ExponentialDecay(settings.epsilon, settings.flat_epsilon_rate, settings.epsilon_min)),
            learning_rate=settings.learning_rate)
    raise ValueError(f"unknown trainable method {method!r}; expected one of {TRAINABLE}")


def make_mdp(method: str, scenes, *, robots: int = 1, control_mode: str = "autonomous",
             domain_config: DomainConfig | None = None, learner=None,
             settings: LearningSettings | None = None, config: str = REFERENCE):
    """The training MDP of ``method`` on ``scenes`` with the rewards of preset ``config``."""
    settings = settings or preset(config).settings
    cfg = preset(config).task_config(control_mode)
    if method == "maxq":
        teammates = ((lambda seed: StackExecutor(learner, seed=seed, learn=True))
                     if robots > 1 else None)
        return UsarRobotMDP(scenes, num_robots=robots, config=cfg, domain_config=domain_config,
                            gamma=settings.gamma, teammates=teammates)
    if method == "flat-q":
        if robots > 1:
            raise ValueError("flat-q trains a single robot; use --robots 1")
        return FlatUsarMDP(scenes, config=cfg, domain_config=domain_config, gamma=settings.gamma)
    raise ValueError(f"unknown trainable method {method!r}; expected one of {TRAINABLE}")


@dataclasses.dataclass
class TrainingResult:
    """A training run: the learner, the learning curve (one row per trial, :data:`CURVE_COLUMNS`,
    the whole run's when resumed), the primitive steps of the whole run (``steps``) and of this
    process (``steps_this_run``, over ``wall_time_s``)."""

    learner: object
    curve: list[dict]
    steps: int
    wall_time_s: float
    steps_this_run: int | None = None

    @property
    def steps_per_s(self) -> float:
        """Primitive steps per wall-clock second of this process."""
        run = self.steps if self.steps_this_run is None else self.steps_this_run
        return run / self.wall_time_s if self.wall_time_s > 0 else float("nan")


# The learning curve's columns, in the order of the curve CSV.
CURVE_COLUMNS = ("trial", "explored_fraction", "victims_found", "victims_total", "collisions",
                 "return", "primitives")


class CheckpointMismatch(ValueError):
    """A checkpoint made with other training arguments than the run resuming from it.
    ``differences``: argument -> (the checkpoint's value, this run's), arguments named as in
    :func:`training_arguments` (``seed``, ``maps``, ``domain.stuck_probability``, ...)."""

    def __init__(self, path: Path, differences: dict):
        self.path, self.differences = Path(path), differences
        listed = "; ".join(f"{k}: checkpoint {a!r}, this run {b!r}"
                           for k, (a, b) in differences.items())
        super().__init__(f"{path}: made with other arguments ({listed})")


def training_arguments(method: str, *, maps: int, trials: int, robots: int, seed: int,
                       control_mode: str, domain_config: DomainConfig | None,
                       settings: LearningSettings, config: str = REFERENCE) -> dict:
    """Everything a training run's result depends on, flat and JSON-ready (what a checkpoint
    records, and a resume must match): the method, maps, trials, robots, seed, control mode,
    the preset ``config``, ``domain.*`` (the cell-level domain) and ``settings.*`` (the
    learners')."""
    how = {"method": method, "maps": maps, "trials": trials, "robots": robots, "seed": seed,
           "control_mode": control_mode, "config": config}
    for prefix, config in (("domain", domain_config or DomainConfig()), ("settings", settings)):
        how.update({f"{prefix}.{k}": v for k, v in dataclasses.asdict(config).items()})
    return json.loads(json.dumps(how))  # tuples as lists: as a checkpoint reads back


def _resume_point(checkpoint: Path, learner, stream, how: dict) -> tuple[list[dict], int]:
    """Loads ``checkpoint`` into ``learner`` and ``stream`` after checking it was made with the
    arguments ``how``; returns the curve so far (its rows in :data:`CURVE_COLUMNS` order) and
    the primitive steps so far. Raises :class:`CheckpointMismatch` otherwise."""
    _, meta = load_arrays(checkpoint)
    extra = meta.get("extra", {})
    saved = extra.get("how")
    if saved is None:
        raise CheckpointMismatch(checkpoint, {"arguments": ("not recorded", "recorded")})
    differences = {k: (saved.get(k), v) for k, v in how.items() if saved.get(k) != v}
    differences.update({k: (v, None) for k, v in saved.items() if k not in how})
    if differences:
        raise CheckpointMismatch(checkpoint, differences)
    load_learner(checkpoint, learner, stream=stream)
    curve = [{k: row[k] for k in CURVE_COLUMNS} for row in extra.get("curve", [])]
    return curve, int(extra.get("steps", 0))


def train(method: str, *, maps: int = 100, trials: int = 500, robots: int = 1, seed: int = 0,
          control_mode: str = "autonomous", domain_config: DomainConfig | None = None,
          settings: LearningSettings | None = None, checkpoint: Path | None = None,
          checkpoint_every: int = 100, resume: bool = False, progress: bool = True,
          config: str = REFERENCE) -> TrainingResult:
    """Trains ``method`` for ``trials`` missions drawn from ``maps`` random maps.

    Each trial's explored fraction, victims found, return and primitives are recorded (the
    learning curve). With ``checkpoint``, the learner, the random stream, the curve, the step
    count and the arguments (:func:`training_arguments`) are saved every ``checkpoint_every``
    trials and after the last (atomically). ``resume`` continues from an existing checkpoint
    bit-identically - curve and step count are the whole run's - and raises
    :class:`CheckpointMismatch` when it was made with other arguments; with no checkpoint it
    starts fresh (the caller saves the policy: :func:`save_policy`). ``config``:
    the preset (:mod:`maxq.domains.usar.presets`) of the rewards and, unless ``settings``
    is given, of the learning settings.
    """
    settings = settings or preset(config).settings
    how = training_arguments(method, maps=maps, trials=trials, robots=robots, seed=seed,
                             control_mode=control_mode, domain_config=domain_config,
                             settings=settings, config=config)
    scenes = training_scenes(maps, seed, robots)
    learner = make_learner(method, control_mode=control_mode, settings=settings, config=config)
    mdp = make_mdp(method, scenes, robots=robots, control_mode=control_mode,
                   domain_config=domain_config, learner=learner, settings=settings,
                   config=config)
    stream = RandomStream(seed)
    curve, steps_before = [], 0
    if resume and checkpoint is not None and Path(checkpoint).exists():
        curve, steps_before = _resume_point(Path(checkpoint), learner, stream, how)
    steps = 0
    t0 = time.perf_counter()
    bar = tqdm(range(len(curve), trials), desc=f"train {method}", unit="trial",
               disable=not progress, initial=len(curve), total=trials)
    for trial in bar:
        res = learner.run_episode(mdp, stream)
        steps += res.steps + sum(rec.steps for rec in mdp.team.robots[1:])  # teammates' primitives are learned too
        m = mdp.team.metrics()
        curve.append(dict(zip(CURVE_COLUMNS, (
            trial + 1, m["explored_fraction"], m["victims_found"], m["victims_total"],
            m["collisions"], res.total_reward, res.steps))))
        if progress and (trial + 1) % 25 == 0:
            recent = curve[-50:]
            bar.set_postfix(explored=f"{np.mean([c['explored_fraction'] for c in recent]):.3f}",
                            steps_s=f"{steps / (time.perf_counter() - t0):.0f}")
        if checkpoint is not None and ((trial + 1) % checkpoint_every == 0 or trial + 1 == trials):
            save_learner(checkpoint, learner, stream=stream,
                         extra={"curve": curve, "steps": steps_before + steps, "how": how})
    wall = time.perf_counter() - t0
    return TrainingResult(learner, curve, steps_before + steps, wall, steps_this_run=steps)


def save_policy(path: Path, result: TrainingResult, **how) -> Path:
    """The policy file: the learner's tables plus how it was made (reproducible from ``how``)."""
    extra = {"how": how, "steps": result.steps, "wall_time_s": round(result.wall_time_s, 3),
             "steps_per_s": round(result.steps_per_s, 1)}
    return save_learner(path, result.learner, extra=extra)


def policy_config(meta: dict) -> str:
    """The preset a policy file's metadata records (files from before presets: reference)."""
    return meta.get("extra", {}).get("how", {}).get("config", REFERENCE)


def load_policy(path: Path, method: str, control_mode: str = "autonomous"):
    """A learner with the tables of a policy file written by :func:`save_policy`, built with the
    learning settings of the preset the file records (:func:`policy_config`)."""
    config = policy_config(load_arrays(path)[1])
    learner = make_learner(method, control_mode=control_mode, config=config)
    meta = load_learner(path, learner)
    return learner, meta


def write_curve(path: Path, curve: list[dict]) -> None:
    """The learning curve as CSV (atomic), columns in :data:`CURVE_COLUMNS` order."""
    _write_csv(path, [{k: row[k] for k in CURVE_COLUMNS} for row in curve])


def _write_csv(path: Path, rows: list[dict]) -> None:
    path = Path(path)
    with open_atomic(path, newline="") as f:
        if rows:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


# ---- evaluation ------------------------------------------------------------------------------
def run_mission(method: str, spec: WorldSpec, *, robots: int = 1, seed: int = 0,
                control_mode: str = "autonomous", domain_config: DomainConfig | None = None,
                learner=None, trained_tables=None,
                frontier: GreedyFrontier | None = None,
                config: str = REFERENCE) -> tuple[dict, list]:
    """One mission of ``method`` on ``spec``; returns (metrics, coverage log)."""
    start = time.perf_counter()
    team = mission_team(method, spec, robots=robots, seed=seed, control_mode=control_mode,
                        domain_config=domain_config, learner=learner,
                        trained_tables=trained_tables, frontier=frontier, config=config)
    m = team.metrics(wall_time_s=time.perf_counter() - start)
    return m, team.log.coverage


def mission_team(method: str, spec: WorldSpec, *, robots: int = 1, seed: int = 0,
                 control_mode: str = "autonomous", domain_config: DomainConfig | None = None,
                 learner=None, trained_tables=None,
                 frontier: GreedyFrontier | None = None, config: str = REFERENCE) -> UsarTeam:
    """Runs one mission of ``method`` on ``spec`` (as :func:`run_mission`) and returns the team
    at its end (map, interface, log), for diagnosis. ``frontier``: the settings of the
    ``frontier`` method's robots (each robot gets a copy; default ``GreedyFrontier()``).
    ``config``: the preset whose rewards the maxq methods' missions pay (online learning;
    the policy's own, :func:`policy_config`)."""
    cfg = TaskConfig(control_mode=control_mode)
    if method in ("maxq", "maxq-frozen"):
        if trained_tables is not None:
            learner.set_tables(trained_tables)
        mdp = UsarRobotMDP([spec], num_robots=robots, config=preset(config).task_config(
                               control_mode), domain_config=domain_config,
                           gamma=learner.gamma,
                           teammates=(lambda seed: StackExecutor(
                               learner, seed=seed, learn=(method == "maxq"), explore=False))
                           if robots > 1 else None)
        learner.run_episode(mdp, RandomStream(seed), learn=(method == "maxq"), explore=False)
        team = mdp.team
    elif method == "flat-q":
        if robots > 1:
            raise ValueError("flat-q runs a single robot")
        mdp = FlatUsarMDP([spec], config=cfg, domain_config=domain_config, gamma=learner.gamma)
        learner.run_episode(mdp, RandomStream(seed), learn=False, explore=False)
        team = mdp.team
    elif method == "frontier":
        stream = RandomStream(seed)
        stream.integer(1)  # same draw as the MDPs' scene choice, so the domain seed matches
        team = UsarTeam(spec, num_robots=robots, config=cfg, domain_config=domain_config,
                        seed=stream.seed_for_child())
        template = frontier if frontier is not None else GreedyFrontier()
        policies = [dataclasses.replace(template).act for _ in range(robots)]
        run_policy_mission(team, policies)
    else:
        raise ValueError(f"unknown method {method!r}; expected one of {METHODS}")
    return team


def summarize(rows: list[dict]) -> dict:
    """Means over missions (``inf`` for a metric with no finite value: ``null`` in
    :func:`write_json`), victims identified as a pooled fraction. No missions: ValueError."""
    if not rows:
        raise ValueError("summarize: no missions to summarize")
    out = {}
    for key in METRIC_KEYS:
        vals = [r[key] for r in rows]
        finite = [v for v in vals if math.isfinite(v)]
        out[key] = float(np.mean(finite)) if finite else float("inf")
    vt = sum(r["victims_total"] for r in rows)
    out["victims_identified"] = sum(r["victims_found"] for r in rows) / vt if vt else 1.0
    out["missions"] = len(rows)
    out["missions_reaching_90"] = sum(1 for r in rows if math.isfinite(r["time_to_90_s"]))
    out["control_mode"] = rows[0]["control_mode"] if rows else ""
    return out


def paired_difference(rows_a: list[dict], rows_b: list[dict], key: str = "time_to_90_s") -> dict:
    """``key`` of method A minus method B over the missions both finished (finite values),
    paired by position (the same scene and seed): mean, standard error and count."""
    if len(rows_a) != len(rows_b):
        raise ValueError(f"paired_difference: {len(rows_a)} missions against {len(rows_b)}")
    d = np.array([a[key] - b[key] for a, b in zip(rows_a, rows_b)
                  if math.isfinite(a[key]) and math.isfinite(b[key])], dtype=float)
    se = float(d.std(ddof=1) / math.sqrt(len(d))) if len(d) > 1 else float("nan")
    return {"key": key, "mean": float(d.mean()) if len(d) else float("nan"),
            "standard_error": se, "missions": int(len(d))}


def write_json(path: Path, data: dict) -> None:
    """``data`` as valid JSON, atomically (non-finite numbers as null: :mod:`fileio.json_out`)."""
    fileio_write_json(path, data)


def plot_coverage(path: Path, curves: dict[str, list[tuple[float, float]]], *, xlabel: str,
                  title: str) -> None:
    """Explored fraction against mission time or steps, one line per label."""
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    for label, pts in curves.items():
        if pts:
            x, y = zip(*pts)
            ax.plot(x, y, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("explored fraction")
    ax.set_ylim(0, 1.02)
    ax.axhline(0.939, color="grey", lw=0.8, ls="--")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def mean_coverage(logs: Sequence[list], grid: np.ndarray, *, by: str = "time") -> np.ndarray:
    """Mean explored fraction over missions at the sample points ``grid`` (time in s or total
    primitives); a finished mission keeps its final coverage."""
    col = 1 if by == "time" else 0
    out = np.zeros_like(grid, dtype=float)
    for log in logs:
        xs = np.array([p[col] for p in log], dtype=float)
        ys = np.array([p[2] for p in log], dtype=float)
        idx = np.searchsorted(xs, grid, side="right") - 1
        out += np.where(idx >= 0, ys[np.clip(idx, 0, None)], 0.0)
    return out / max(1, len(logs))
