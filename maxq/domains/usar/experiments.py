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

Measured (2-core machine, 2026-12-13; durations calibrated on the 3D P3AT, see
``maxq.domains.usar.domain.Durations``; SCAN only when informative, turn-aware planning, the
Turn and Tag/Dismiss wrappers of :mod:`maxq.domains.usar.hierarchy`). Training:
``python scripts/train_maxq.py --maps 100 --trials 500 --robots 1 --seed 0 --out
policies/usar_maxq.npz``: 105,986 primitive steps in 57 s (1,850 steps/s); flat-q
(``--method flat-q``): 151,277 steps in 75 s (2,007 steps/s).

Held-out maps (``python scripts/evaluate.py --policy policies/usar_maxq.npz --flat-policy
policies/usar_flat_q.npz --maps 100 --seed 0 --out out/usar_eval``; times with the 7.97 s SCAN
of the faster 3D sweep, 2026-12-13), semi-autonomous / autonomous: maxq explored 0.960 /
0.893, victims identified 0.975 / 0.925, collisions 0.25 / 0.22, time to 90 % 926 / 897 s
(88 / 74 missions reach 90 %), mission 1171 / 1012 s; frontier 0.978 / 0.906, 0.965 / 0.895,
0.14 / 0.13, 817 / 789 s (89 / 72), 1046 / 894 s; flat-q 0.874 / 0.848, 0.625 / 0.600,
9.56 / 9.55 collisions, time to 90 % 1220 / 1208 s; maxq-frozen 0.963 / 0.885, 0.965 / 0.920,
collisions 0.82 / 0.77. (With the 13.35 s SCAN before: maxq 1245 / 1212 s to 90 %, frontier
1120 / 1085 s; coverage, victims and collisions do not depend on durations.)
Where MAXQ loses: victims stay short of 0.99 (the misses are cells never explored: a mission ends when the robot's map has no reachable frontier, and a misread
or a sub-scene given up hides some), it is about 13 % slower to 90 % than greedy frontier
(it drives more cells, 104 moves against 90 on World 3, sub-scene by sub-scene), and greedy
frontier explores a little more. It beats frontier on victims and false tags, and flat Q on
everything. Training seeds 1 and 2 (same commands, ``--seed 1`` / ``--seed 2``; 82 s and 60 s
on the loaded machine) give maxq semi-autonomous explored 0.958 / 0.953, victims 0.965 /
0.960, collisions 0.24 / 0.32, time to 90 % 1256 / 1331 s.

Worlds, with the 13.35 s SCAN (``python scripts/evaluate.py --policy policies/usar_maxq.npz
--world world1 world2 world3 world4 --methods maxq frontier --robots 1 3 --repeats 3 --out
/tmp/ev34``; with the 7.97 s SCAN World 3 one robot reaches 90 % in 578-661 s and World 4 in
1093-1201 s, three robots 281-300 s and 585-1054 s), autonomous,
maxq one robot / three robots (mean mission time; time to 90 % per mission): World 3 explored
0.971 / 1.000, mission 1370 / 555 s, t90 878, 1175, 1155 / 436, 404, 444 s, victims 3, 3, 2 of
3 with one robot and 3, 3, 3 with three, no false tags; World 4 explored 1.000 / 1.000, mission
2078 / 1074 s, t90 1822, 1785, 1731 / 844, 848, 788 s, all victims, no false tags (frontier,
one robot: World 3 1211 s, explored 0.951; World 4 1678 s, explored 0.951, 3 false tags in 3
missions). Before this calibration and the scan/turn rules (issue 5's code, 4 s moves and a
10 s SCAN after every move): World 3 about 2480 s, World 4 about 3100 s. Where the time goes
(World 3, one robot, 3 missions): 66 SCANs per mission (877 s), 46 rotations (212 s), 105
moves (251 s); on World 4 83 SCANs (1113 s), 63 rotations (293 s), 132 moves (318 s).
SCANs skipped after a move (nothing the sweep reads is new): 49 per mission on World 3, 62 on
World 4 (about 650 and 830 s). The teleoperated times of Table 7 (World 3 920 s at 93.8 %, World 4 1226 s at
92.5 %) are not reached by one robot: World 3 reaches 93.8 % after 1150-1250 s (seeds 0-2);
three robots are well under both.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from maxq.domains.usar import task as T
from maxq.domains.usar.baselines import FlatUsarMDP, GreedyFrontier, run_policy_mission
from maxq.domains.usar.domain import DomainConfig
from maxq.domains.usar.executor import StackExecutor
from maxq.domains.usar.hierarchy import build_hierarchy
from maxq.exploration import EpsilonGreedy
from maxq.flat_q import FlatQLearner
from maxq.maxq_q import MaxqLearner
from maxq.persistence import load_learner, save_learner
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


@dataclasses.dataclass(frozen=True)
class LearningSettings:
    """Learning settings of both learners (epsilon-greedy, constant learning rate).

    Attributes:
        epsilon / epsilon_rate / epsilon_min: epsilon = max(min, epsilon * rate**k), k the
            node's cooling count (MAXQ) or the episode count (flat Q).
        learning_rate: alpha.
        gamma: discount per primitive.
    """

    epsilon: float = 0.3
    epsilon_rate: float = 0.999
    epsilon_min: float = 0.05
    flat_epsilon_rate: float = 0.995
    learning_rate: float = 0.3
    gamma: float = 0.95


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
                 settings: LearningSettings = LearningSettings(), info=None):
    """A fresh learner for ``method`` (``maxq`` or ``flat-q``)."""
    if method == "maxq":
        hierarchy = build_hierarchy(control_mode)
        mdp_info = info or T.UsarRobotMDP([random_world_spec(0)], gamma=settings.gamma).info
        return MaxqLearner(hierarchy, mdp_info, exploration=EpsilonGreedy(
            ExponentialDecay(settings.epsilon, settings.epsilon_rate, settings.epsilon_min)),
            learning_rate=settings.learning_rate)
    if method == "flat-q":
        cfg = T.TaskConfig(control_mode=control_mode)
        mdp_info = info or FlatUsarMDP([random_world_spec(0)], config=cfg,
                                       gamma=settings.gamma).info
        return FlatQLearner(mdp_info, exploration=EpsilonGreedy(
            ExponentialDecay(settings.epsilon, settings.flat_epsilon_rate, settings.epsilon_min)),
            learning_rate=settings.learning_rate)
    raise ValueError(f"unknown trainable method {method!r}; expected one of {TRAINABLE}")


def make_mdp(method: str, scenes, *, robots: int = 1, control_mode: str = "autonomous",
             domain_config: DomainConfig | None = None, learner=None,
             settings: LearningSettings = LearningSettings()):
    cfg = T.TaskConfig(control_mode=control_mode)
    if method == "maxq":
        teammates = ((lambda seed: StackExecutor(learner, seed=seed, learn=True))
                     if robots > 1 else None)
        return T.UsarRobotMDP(scenes, num_robots=robots, config=cfg, domain_config=domain_config,
                              gamma=settings.gamma, teammates=teammates)
    if method == "flat-q":
        if robots > 1:
            raise ValueError("flat-q trains a single robot; use --robots 1")
        return FlatUsarMDP(scenes, config=cfg, domain_config=domain_config, gamma=settings.gamma)
    raise ValueError(f"unknown trainable method {method!r}; expected one of {TRAINABLE}")


@dataclasses.dataclass
class TrainingResult:
    learner: object
    curve: list[dict]
    steps: int
    wall_time_s: float

    @property
    def steps_per_s(self) -> float:
        return self.steps / self.wall_time_s if self.wall_time_s > 0 else float("nan")


def train(method: str, *, maps: int = 100, trials: int = 500, robots: int = 1, seed: int = 0,
          control_mode: str = "autonomous", domain_config: DomainConfig | None = None,
          settings: LearningSettings = LearningSettings(), checkpoint: Path | None = None,
          checkpoint_every: int = 100, resume: bool = False, progress: bool = True,
          out: Path | None = None) -> TrainingResult:
    """Trains ``method`` for ``trials`` missions drawn from ``maps`` random maps.

    Each trial's explored fraction, victims found, return and primitives are recorded (the
    learning curve). With ``checkpoint``, the learner and the random stream are saved every
    ``checkpoint_every`` trials (atomically); ``resume`` continues from it bit-identically.
    """
    from tqdm import tqdm

    scenes = training_scenes(maps, seed, robots)
    learner = make_learner(method, control_mode=control_mode, settings=settings)
    mdp = make_mdp(method, scenes, robots=robots, control_mode=control_mode,
                   domain_config=domain_config, learner=learner, settings=settings)
    stream = RandomStream(seed)
    curve: list[dict] = []
    start_trial = 0
    if resume and checkpoint is not None and Path(checkpoint).exists():
        meta = load_learner(checkpoint, learner, stream=stream)
        curve = list(meta.get("extra", {}).get("curve", []))
        start_trial = len(curve)
    steps = 0
    t0 = time.perf_counter()
    bar = tqdm(range(start_trial, trials), desc=f"train {method}", unit="trial",
               disable=not progress, initial=start_trial, total=trials)
    for trial in bar:
        res = learner.run_episode(mdp, stream)
        steps += res.steps + sum(mdp.team.steps[1:])  # teammates' primitives are learned too
        m = mdp.team.metrics()
        curve.append({"trial": trial + 1, "explored_fraction": m["explored_fraction"],
                      "victims_found": m["victims_found"], "victims_total": m["victims_total"],
                      "collisions": m["collisions"], "return": res.total_reward,
                      "primitives": res.steps})
        if progress and (trial + 1) % 25 == 0:
            recent = curve[-50:]
            bar.set_postfix(explored=f"{np.mean([c['explored_fraction'] for c in recent]):.3f}",
                            steps_s=f"{steps / (time.perf_counter() - t0):.0f}")
        if checkpoint is not None and ((trial + 1) % checkpoint_every == 0 or trial + 1 == trials):
            save_learner(checkpoint, learner, stream=stream, extra={"curve": curve})
    wall = time.perf_counter() - t0
    result = TrainingResult(learner, curve, steps, wall)
    if out is not None:
        save_policy(out, result, method=method, maps=maps, trials=trials, robots=robots,
                    seed=seed, control_mode=control_mode)
    return result


def save_policy(path: Path, result: TrainingResult, **how) -> Path:
    """The policy file: the learner's tables plus how it was made (reproducible from ``how``)."""
    extra = {"how": how, "steps": result.steps, "wall_time_s": round(result.wall_time_s, 3),
             "steps_per_s": round(result.steps_per_s, 1)}
    return save_learner(path, result.learner, extra=extra)


def load_policy(path: Path, method: str, control_mode: str = "autonomous"):
    """A learner with the tables of a policy file written by :func:`save_policy`."""
    learner = make_learner(method, control_mode=control_mode)
    meta = load_learner(path, learner)
    return learner, meta


def write_curve(path: Path, curve: list[dict]) -> None:
    """The learning curve as CSV (atomic)."""
    _write_csv(path, curve)


def _write_csv(path: Path, rows: list[dict]) -> None:
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        if rows:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    os.replace(tmp, path)


# ---- evaluation ------------------------------------------------------------------------------
def run_mission(method: str, spec: WorldSpec, *, robots: int = 1, seed: int = 0,
                control_mode: str = "autonomous", domain_config: DomainConfig | None = None,
                learner=None, trained_tables=None) -> tuple[dict, list]:
    """One mission of ``method`` on ``spec``; returns (metrics, coverage log)."""
    start = time.perf_counter()
    team = mission_team(method, spec, robots=robots, seed=seed, control_mode=control_mode,
                        domain_config=domain_config, learner=learner,
                        trained_tables=trained_tables)
    m = team.metrics(wall_time_s=time.perf_counter() - start)
    return m, team.log.coverage


def mission_team(method: str, spec: WorldSpec, *, robots: int = 1, seed: int = 0,
                 control_mode: str = "autonomous", domain_config: DomainConfig | None = None,
                 learner=None, trained_tables=None) -> T.UsarTeam:
    """Runs one mission of ``method`` on ``spec`` (as :func:`run_mission`) and returns the team
    at its end (map, interface, log), for diagnosis."""
    cfg = T.TaskConfig(control_mode=control_mode)
    if method in ("maxq", "maxq-frozen"):
        if trained_tables is not None:
            learner.set_tables(trained_tables)
        mdp = T.UsarRobotMDP([spec], num_robots=robots, config=cfg, domain_config=domain_config,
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
        team = T.UsarTeam(spec, num_robots=robots, config=cfg, domain_config=domain_config,
                          seed=stream.seed_for_child())
        policies = [GreedyFrontier().act for _ in range(robots)]
        run_policy_mission(team, policies)
    else:
        raise ValueError(f"unknown method {method!r}; expected one of {METHODS}")
    return team


def summarize(rows: list[dict]) -> dict:
    """Means over missions, victims identified as a pooled fraction."""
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


def write_json(path: Path, data: dict) -> None:
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=float) + "\n")
    os.replace(tmp, path)


def plot_coverage(path: Path, curves: dict[str, list[tuple[float, float]]], *, xlabel: str,
                  title: str) -> None:
    """Explored fraction against mission time or steps, one line per label."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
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
    plt.close(fig)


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
