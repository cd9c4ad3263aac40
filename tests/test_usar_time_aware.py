"""The time-aware configurations of the USAR learner (maxq.domains.usar.presets): SMDP
discounting by each step's seconds, the per-second and per-cell rewards, the presets loading
by name (train_maxq.py --config, recorded in the policy file), and the reference unchanged."""

import collections
import json
import math

import pytest

from maxq.domains.usar import experiments as E
from maxq.domains.usar.actions import nav_action
from maxq.domains.usar.presets import PRESETS, LearningSettings, preset, robot_clock
from maxq.domains.usar.task_config import Rewards, TaskConfig
from maxq.domains.usar.team import UsarTeam
from maxq.exploration import EpsilonGreedy
from maxq.hierarchy import Abstraction, Hierarchy, MaxNode
from maxq.maxq_q import MaxqLearner
from maxq.mdp import MDPInfo
from maxq.persistence import load_arrays
from maxq.random_stream import RandomStream
from scripts import compare_presets, train_maxq
from worlds.random_scene import random_world_spec

Timed = collections.namedtuple("Timed", "pos t")
SECONDS = (2.0, 3.0, 0.5)  # what each of the chain's three steps takes
GAMMA = 0.9


class TimedChain:
    """Three steps of reward -1 along a chain, step k taking SECONDS[k] seconds."""

    info = MDPInfo(n_actions=1, gamma=GAMMA, deterministic=True)

    def reset(self, stream, state=None):
        self.s = Timed(0, 0.0)
        return self.s

    def step(self, action):
        pos, t = self.s
        self.s = Timed(pos + 1, t + SECONDS[pos])
        return self.s, -1.0, self.s.pos == 3, False


def _chain_learner(clock):
    pos = Abstraction.function(lambda s: s.pos, 4, "pos")
    h = Hierarchy([MaxNode.composite("Root", children=("step",), abstraction=pos,
                                     terminated=lambda s: s.pos == 3),
                   MaxNode.primitive("step", action=0, abstraction=pos)], root="Root",
                  n_actions=1)
    learner = MaxqLearner(h, TimedChain.info, exploration=EpsilonGreedy(0.0), learning_rate=1.0,
                          clock=clock)
    for _ in range(4):
        learner.run_episode(TimedChain(), RandomStream(0))
    return learner


def test_smdp_discounting_prices_each_step_by_its_seconds():
    values = [_chain_learner(lambda s: s.t).evaluate(0, Timed(k, sum(SECONDS[:k])))[0]
              for k in range(3)]
    # V(s2) = -1; V(s1) = -1 + 0.9^3 V(s2); V(s0) = -1 + 0.9^2 V(s1): gamma ** seconds
    v2 = -1.0
    v1 = -1.0 + GAMMA ** SECONDS[1] * v2
    v0 = -1.0 + GAMMA ** SECONDS[0] * v1
    assert values == pytest.approx([v0, v1, v2], abs=1e-12)


def test_without_a_clock_the_discount_counts_primitives():
    values = [_chain_learner(None).evaluate(0, Timed(k, 0.0))[0] for k in range(3)]
    assert values == pytest.approx([-1 - GAMMA - GAMMA ** 2, -1 - GAMMA, -1.0], abs=1e-12)


def test_the_discount_of_a_run_is_gamma_to_the_seconds_from_each_state():
    learner = _chain_learner(lambda s: s.t)
    seq = [Timed(0, 0.0), Timed(1, 2.0), Timed(2, 5.0)]
    assert learner._discounts(seq, Timed(3, 6.0)) == pytest.approx([GAMMA ** 1, GAMMA ** 4,
                                                                    GAMMA ** 6])
    assert learner._span_discount(seq, Timed(3, 6.0)) == pytest.approx(GAMMA ** 6)
    plain = _chain_learner(None)
    assert plain._discounts(seq, None) == pytest.approx([GAMMA, GAMMA ** 2, GAMMA ** 3])
    assert plain._span_discount(seq, None) == GAMMA ** 3


def test_the_reference_preset_is_the_thesis_configuration():
    ref = preset(None)
    assert ref is preset("reference")
    assert ref.rewards == Rewards() and ref.settings == LearningSettings()
    assert ref.settings.gamma == 0.95 and not ref.settings.smdp
    assert ref.task_config("autonomous") == TaskConfig(control_mode="autonomous")
    assert Rewards().priced(3.18, 5) == 0.0
    assert E.make_learner("maxq")._clock is None
    assert E.make_learner("maxq", config="reference").gamma == 0.95


def test_the_time_aware_presets_load_by_name():
    ta = preset("time-aware")
    assert ta.settings.smdp and ta.settings.gamma == 0.98
    assert ta.rewards.per_second < 0 < ta.rewards.per_new_cell
    assert ta.rewards.priced(2.0, 3) == pytest.approx(2.0 * ta.rewards.per_second
                                                      + 3 * ta.rewards.per_new_cell)
    learner = E.make_learner("maxq", config="time-aware")
    assert learner._clock is robot_clock and learner.gamma == 0.98
    assert {"reference", "smdp", "time-priced", "time-aware"} <= set(PRESETS)
    with pytest.raises(ValueError, match="unknown configuration 'fast'.*reference"):
        preset("fast")
    with pytest.raises(ValueError, match="flat-q"):
        E.make_learner("flat-q", config="time-aware")


def test_a_step_pays_the_reference_reward_plus_its_seconds_and_new_cells():
    spec = random_world_spec(3)
    rewards = preset("time-aware").rewards
    teams = [UsarTeam(spec, config=TaskConfig(rewards=r), seed=5) for r in (Rewards(), rewards)]
    action = nav_action(0, 3)  # FORWARD (or the bump) of Navigate(East)
    for _ in range(6):
        t0, known0 = teams[0].iface.clock(0), teams[0].map.known_cells()
        (r_ref, *_), (r_ta, *_) = (team.step(0, action) for team in teams)
        dt = teams[0].iface.clock(0) - t0
        new = teams[0].map.known_cells() - known0
        assert dt > 0
        assert r_ta == pytest.approx(r_ref + rewards.per_second * dt + rewards.per_new_cell * new)
        assert teams[1].states[0].clock_s == teams[1].iface.clock(0) == teams[0].iface.clock(0)


def test_train_maxq_records_the_configuration_and_evaluate_loads_it(tmp_path, capsys):
    out = tmp_path / "ta"
    argv = ["--config", "time-aware", "--maps", "2", "--trials", "2", "--quiet", "--out",
            str(out)]
    assert train_maxq.main(argv) == 0
    _, meta = load_arrays(out / "usar_maxq.npz")
    how = meta["extra"]["how"]
    assert how["config"] == "time-aware" and meta["gamma"] == 0.98
    assert how["command"] == "python scripts/train_maxq.py " + " ".join(argv)
    learner, meta = E.load_policy(out / "usar_maxq.npz", "maxq", "semi-autonomous")
    assert E.policy_config(meta) == "time-aware" and learner._clock is robot_clock
    assert E.policy_config({"extra": {"how": {}}}) == "reference"  # files from before presets
    metrics, _ = E.run_mission("maxq", random_world_spec(7), seed=1, learner=learner,
                               trained_tables=learner.tables(), config="time-aware")
    assert math.isfinite(metrics["sim_time_s"])


def test_flat_q_refuses_a_time_aware_configuration(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        train_maxq.main(["--method", "flat-q", "--config", "time-aware", "--out",
                         str(tmp_path)])
    assert e.value.code == 2
    assert "maxq configuration" in capsys.readouterr().err


def test_compare_presets_reports_the_paired_difference_per_configuration(tmp_path, capsys):
    policy = tmp_path / "p"
    assert train_maxq.main(["--config", "smdp", "--maps", "2", "--trials", "2", "--quiet",
                            "--out", str(policy)]) == 0
    report = tmp_path / "r.md"
    assert compare_presets.main(["--policies", str(policy / "usar_maxq.npz"), "--maps", "2",
                                 "--mode", "autonomous", "--out", str(tmp_path / "c"),
                                 "--report", str(report)]) == 0
    res = json.loads((tmp_path / "c" / "summary.json").read_text())
    (entry,) = res["policies"].values()
    m = entry["modes"]["autonomous"]
    assert entry["config"] == "smdp" and entry["curve"]["trials"] == 2
    learner, _ = E.load_policy(policy / "usar_maxq.npz", "maxq", "autonomous")
    trained = learner.tables()  # every mission starts from the trained tables
    rows = [E.run_mission("maxq", spec, seed=k, control_mode="autonomous", learner=learner,
                          trained_tables=trained, config="smdp")[0]
            for k, spec in enumerate(E.held_out_scenes(2, 0))]  # evaluate.py's missions
    assert m["summary"]["explored_fraction"] == pytest.approx(
        sum(r["explored_fraction"] for r in rows) / 2)
    assert "| smdp | autonomous |" in report.read_text()
