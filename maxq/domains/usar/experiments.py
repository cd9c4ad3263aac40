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

Measured (2-core machine, 2026-12-14; durations calibrated on the 3D P3AT,
``maxq.domains.usar.domain.Durations``: SCAN 3.18 s, quarter turn 3.25 s, move 2.45 s). Training:
``python scripts/train_maxq.py --maps 100 --trials 500 --robots 1 --seed 0 --control-mode
semi-autonomous --out policies/usar_maxq.npz``: 87,785 primitive steps in 50 s (1,767 steps/s);
flat-q (``--method flat-q``): about 80 s.

Held-out maps (``python scripts/evaluate.py --policy policies/usar_maxq.npz --flat-policy
policies/usar_flat_q.npz --maps 100 --seed 0 --out out/usar_eval``, 2026-12-16, since the
categorizer reports far walls (``Observation.far_walls``) and the policies were retrained with
them, same commands), semi-autonomous / autonomous: maxq explored 1.000 / 0.918, victims
identified 1.000 / 0.920, false tags per mission 0.04 / 0.04, collisions 0.13 / 0.11, time to
90 % 472 / 452 s (100 / 83 missions reach 90 %), mission 624 / 504 s; frontier 0.999 / 0.918,
1.000 / 0.930, 0.11 / 0.09, 0.16 / 0.14, 465 / 439 s (100 / 82), 628 / 498 s; maxq-frozen
1.000 / 0.922, collisions 2.19 / 1.86 against the learning policy's 0.13 / 0.11 (not traced),
473 / 451 s. Paired (``paired`` in ``summary.json``),
maxq minus frontier to 90 %: +6.7 +- 9.9 s semi-autonomously (100 maps), +9.0 +- 5.1 s
autonomously (72 maps): MAXQ is no longer ahead. flat-q collapsed: 0.198 / 0.195 explored,
0.095 victims, no mission reaching 90 %; its greedy policy repeats ``dismiss`` (a no-op without
a candidate, all flat actions are always available) in states its exploring training trials
did not teach it, until the mission's step limit. Before the far walls (the 2026-12-16 policies
of session 5): maxq 0.999 / 0.910 explored, 522 / 498 s to 90 %, frontier 526 / 488 s (paired
-4.9 +- 9.8 and +2.3 +- 7.9 s), flat-q 0.921 / 0.897 explored, collisions 0.51 / 0.50.
Training seeds 1 and 2 (same command, ``--seed``, before the ramp cost): semi-autonomous time
to 90 % 546 and 525 s.

The frontier baseline tags from the hierarchy's evidence standard (``GreedyFrontier.tag_llr``
= 3, since 2026-12-16). With the 2 it had before, which tags on a single decoy false alarm
(``--frontier-tag-llr 2``), frontier reached 90 % in 513 s (99 maps; a paired 8 +- 10 s ahead
of MAXQ) with 0.14 false tags per mission, 0.16 collisions, 0.932 explored autonomously: it
bought its 9 s with seven times MAXQ's false tags.

Where MAXQ loses: nowhere on the must-show metrics at an equal evidence standard, but its
lead is within the noise. Per mission up to 90 % (``python scripts/usar_misses.py --policy
policies/usar_maxq.npz --maps 100 --mode semi-autonomous --out DIR``, 2026-12-16, frontier at
tag_llr 2): MAXQ drives as far as frontier (84 moves, 206 s, 34 revisits against 34), turns
as much (115 s) and sweeps as often (55 map SCANs) and waits as long for the operator (18
against 17 s); it re-scans candidates 2.6 times against 0.5 (8 against 1 s). Its learned
victim identification scans once more even at llr >= 5 with no scan of its own yet (83 of its
rescans): two map-sweep false alarms of a decoy at high certainty also reach 5.5, so the tag
there is worth 10.6 to it against 11.9 for one more look. That gives it
fewer false tags (0.02 against 0.14). The reclaim rule closed most of the gap: with a claim
kept until it is more than 8 moves farther than a free sub-scene, MAXQ was 8 % slower (549
against 510 s), the extra driving being the order the claimed 3 x 3 sub-scenes impose; with 0
(the claim always moves to the nearest free sub-scene, as explore_lite re-picks its goal) its
driving is frontier's. Tried before and not kept: claim slots ranked by explore_lite's cost
(3 x distance - frontier cells) instead of distance, each cone's target chosen by that cost,
and bigger sub-scenes (6 cells; one sub-scene for the whole 9 x 9 map). Autonomously there is
no operator to reopen a map closed by a misread cell or to free a robot from rubble. MAXQ beats
frontier on false tags and flat Q on victims, false tags, collisions and time.

Before the task rules of 2026-12-14 (issue 5's gaps, with the 7.97 s SCAN: maxq 0.960 / 0.893
explored, victims 0.975 / 0.925, 926 s to 90 % against frontier's 817 s) every one of the 5
victims MAXQ missed semi-autonomously lay behind a frontier the mission ended with, blacklisted
when a sub-scene was given up (traced on one map: the learned Navigate shuttled F/B between a
floor cell and a rubble cell, +1 toward the frontier and -1 + 2 for climbing back onto the
rubble, until the direction stalled; half the moves before 90 % were revisits, 49.5 of
100.5 against frontier's 32 of 83); frontier's 7 were 4 behind a misread cell (the mission
ended after the operator's first drive), 2 behind blacklisted frontiers, 1 dismissed victim. None was enclosed or
undetectable in the ground truth. The rules that closed them: the climb reward is paid only
onto rubble not visited before; Navigate's F and B go through Forward/Backward(D_E), offered
along the planned path or into unvisited open floor (:mod:`maxq.domains.usar.hierarchy`); a
blacklisted frontier is retried once nothing else is left and the map has grown; open victim
candidates are navigation targets until tagged or dismissed; a semi-autonomous mission ends
when the operator hands the robot straight back, not after a drive that has not shown it a
frontier yet; a lone robot's claim sends no radio message; a claim moves to a free sub-scene
whose nearest target is nearer (:mod:`maxq.domains.usar.claims`).

Teams on Worlds 3 and 4 (``python scripts/evaluate.py --policy policies/usar_maxq.npz --world
world3 world4 --methods maxq frontier --robots 1 2 3 --repeats 5 --control-modes autonomous
semi-autonomous --out out/usar_teams``, 2026-12-16, with far walls; coverage over time and over
team steps in the PNGs there), autonomous, mean time to 90 % with 1 / 2 / 3 robots (10 missions
each, all reaching 90 %): maxq 419 / 254 / 190 s (two robots 0.61, three 0.45 of one robot's
time), frontier 466 / 245 / 173 s; semi-autonomously maxq 419 / 263 / 209 s, frontier 466 /
247 / 195 s. Victims identified 0.97-1.00 by both. A robot with nothing left in its map stands
by while a teammate explores (:meth:`maxq.domains.usar.team.UsarTeam.stand_by`): before that
rule robots boxed in by their teammates at the start ended their missions at 10 s. The
teleoperated times of Table 7 (World 3 920 s at 93.8 %, World 4 1226 s at 92.5 %) are well
beaten by one robot with these durations.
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
from matplotlib.figure import Figure
from tqdm import tqdm

from maxq.domains.usar.baselines import FlatUsarMDP, GreedyFrontier, run_policy_mission
from maxq.domains.usar.domain import DomainConfig
from maxq.domains.usar.executor import StackExecutor
from maxq.domains.usar.hierarchy import build_hierarchy
from maxq.domains.usar.robot_mdp import UsarRobotMDP
from maxq.domains.usar.task_config import TaskConfig
from maxq.domains.usar.team import UsarTeam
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
        mdp_info = info or UsarRobotMDP([random_world_spec(0)], gamma=settings.gamma).info
        return MaxqLearner(hierarchy, mdp_info, exploration=EpsilonGreedy(
            ExponentialDecay(settings.epsilon, settings.epsilon_rate, settings.epsilon_min)),
            learning_rate=settings.learning_rate)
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
             settings: LearningSettings = LearningSettings()):
    cfg = TaskConfig(control_mode=control_mode)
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
        steps += res.steps + sum(rec.steps for rec in mdp.team.robots[1:])  # teammates' primitives are learned too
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
                learner=None, trained_tables=None,
                frontier: GreedyFrontier | None = None) -> tuple[dict, list]:
    """One mission of ``method`` on ``spec``; returns (metrics, coverage log)."""
    start = time.perf_counter()
    team = mission_team(method, spec, robots=robots, seed=seed, control_mode=control_mode,
                        domain_config=domain_config, learner=learner,
                        trained_tables=trained_tables, frontier=frontier)
    m = team.metrics(wall_time_s=time.perf_counter() - start)
    return m, team.log.coverage


def mission_team(method: str, spec: WorldSpec, *, robots: int = 1, seed: int = 0,
                 control_mode: str = "autonomous", domain_config: DomainConfig | None = None,
                 learner=None, trained_tables=None,
                 frontier: GreedyFrontier | None = None) -> UsarTeam:
    """Runs one mission of ``method`` on ``spec`` (as :func:`run_mission`) and returns the team
    at its end (map, interface, log), for diagnosis. ``frontier``: the settings of the
    ``frontier`` method's robots (each robot gets a copy; default ``GreedyFrontier()``)."""
    cfg = TaskConfig(control_mode=control_mode)
    if method in ("maxq", "maxq-frozen"):
        if trained_tables is not None:
            learner.set_tables(trained_tables)
        mdp = UsarRobotMDP([spec], num_robots=robots, config=cfg, domain_config=domain_config,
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
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=float) + "\n")
    os.replace(tmp, path)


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
