"""USAR MAXQ hierarchy: subtask termination, learning beats an untrained policy, save/load,
resume, determinism, team runs, operator, Gymnasium wrapper."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from maxq.domains.usar import experiments as E
from maxq.domains.usar.actions import CLAIM_0, NAV_FORWARD, REQUEST_HUMAN, nav_action
from maxq.domains.usar.baselines import GreedyFrontier, run_policy_mission
from maxq.domains.usar.domain import PERFECT_CONFUSION, DomainConfig
from maxq.domains.usar.executor import StackExecutor
from maxq.domains.usar.features import RobotState
from maxq.domains.usar.gym_env import UsarGymEnv
from maxq.domains.usar.hierarchy import build_hierarchy
from maxq.domains.usar.robot_mdp import UsarRobotMDP
from maxq.domains.usar.task_config import Rewards, TaskConfig
from maxq.domains.usar.team import UsarTeam
from maxq.persistence import PolicyFileError
from maxq.random_stream import RandomStream
from worlds.random_scene import random_world_spec
from worlds.spec import load_world_spec, parse_world_spec


def state(**kw) -> RobotState:
    base = dict(robot=0, step=0, disabled=False, fallen=False, nav=(-1, 5, -1, -1),
                nav_rotation=(0, 1, 0, 0), desired_heading=(-1, 1, -1, -1),
                front_blocked=(False,) * 4, behind=(3,) * 4, ntu=0, root=0, ss=0, vi=-1, candidate=None,
                claim=(0, 0), claim_slots=((0, 0), None), cones=(np.inf, 2.0, np.inf, np.inf),
                mission_done=False, served=False, frontier_cells=3, moved=False)
    base.update(kw)
    return RobotState(**base)


@pytest.fixture(scope="module")
def hierarchy():
    return build_hierarchy("semi-autonomous")


def term(h, name, s) -> bool:
    return bool(h.node(name).terminated(s))


def test_navigate_is_one_step_and_offered_only_towards_a_frontier(hierarchy):
    h = hierarchy
    s = state()
    assert not term(h, "Navigate(North)", s)
    assert term(h, "Navigate(North)", state(moved=True))  # one cell step done
    assert h.node("Navigate(North)").available(state(moved=True))  # but may follow itself
    assert not h.node("Navigate(East)").available(s)  # no frontier in the east cone
    assert term(h, "Navigate(North)", state(candidate=(1, 1)))
    assert term(h, "Navigate(North)", state(disabled=True))


def test_subtask_terminations(hierarchy):
    h = hierarchy
    # Semi-autonomously, "nothing left in my map" ends the mission after asking the operator.
    assert not term(h, "Root", state(mission_done=True, frontier_cells=0))
    assert not term(h, "HumanControl", state(mission_done=True, frontier_cells=0))
    assert term(h, "Root", state(mission_done=True, frontier_cells=0, served=True))
    assert term(h, "Root", state(fallen=True, disabled=True))
    assert not term(h, "Root", state(disabled=True))  # semi-autonomous: the operator can help
    assert term(h, "SearchSubscene", state(claim=None))
    assert h.node("SearchSubscene").goal(state(claim=None))
    assert not term(h, "SearchSubscene", state(claim=None, candidate=(0, 1)))
    assert term(h, "NavigateToUnvisitedRegions", state(candidate=(0, 1)))
    assert term(h, "NavigateToUnvisitedRegions", state(nav=(-1,) * 4))
    assert term(h, "VictimIdentification", state())
    assert not term(h, "VictimIdentification", state(candidate=(0, 1), vi=3))
    assert term(h, "HumanControl", state(served=True))
    assert not term(h, "HumanControl", state(served=True, disabled=True))
    assert term(h, "ClaimSubscene(0)", state())  # a claim is kept until explored
    assert not term(h, "ClaimSubscene(0)", state(claim=None))
    assert term(h, "ClaimSubscene(1)", state(claim=None))  # slot 1 absent
    auto = build_hierarchy("autonomous")
    assert term(auto, "HumanControl", state(disabled=True))
    assert term(auto, "Root", state(disabled=True))
    assert term(auto, "Root", state(mission_done=True, frontier_cells=0))
    # Same graph and tables in both modes: a policy trained semi-autonomously runs autonomously.
    assert auto.signature() == h.signature()
    with pytest.raises(ValueError, match="control_mode"):
        build_hierarchy("manual")


def test_pseudo_rewards_are_table_2_exits(hierarchy):
    rw = Rewards()
    assert hierarchy.node("SearchSubscene").non_goal_pseudo_reward == rw.subscene_left_unexplored
    assert hierarchy.node("NavigateToUnvisitedRegions").non_goal_pseudo_reward == \
        rw.unvisited_regions_left
    assert (rw.mission_complete, rw.subscene_explored, rw.unvisited_regions_explored,
            rw.tag_correct, rw.tag_false, rw.move_unvisited_desired, rw.avoid_obstacle,
            rw.collision, rw.revisit, rw.human_necessary, rw.human_unnecessary) == \
        (100, 50, 10, 10, -10, 15, 10, -20, -1, 10, -10)


def mean_explored(method, learner, scenes, tables=None):
    return float(np.mean([E.run_mission(method, spec, seed=k, learner=learner,
                                        trained_tables=tables, control_mode="semi-autonomous")[0]
                          ["explored_fraction"] for k, spec in enumerate(scenes)]))


@pytest.mark.slow  # training 80 trials and 12 missions
def test_small_training_clearly_beats_the_untrained_policy():
    scenes = E.held_out_scenes(6, seed=3)
    untrained = E.make_learner("maxq", control_mode="semi-autonomous")
    before = mean_explored("maxq-frozen", untrained, scenes)
    result = E.train("maxq", maps=10, trials=80, seed=1, control_mode="semi-autonomous",
                     progress=False)
    after = mean_explored("maxq-frozen", result.learner, scenes)
    # Untrained (all values 0: first child wins ties) the robot still explores some: Turn is
    # offered only across the planned axis, so it turns onto it and then drives (0.37 measured).
    assert before < 0.45
    assert after > before + 0.4, (before, after)


def test_policy_save_load_round_trip_and_wrong_file(tmp_path):
    result = E.train("maxq", maps=3, trials=4, seed=2, progress=False)
    path = E.save_policy(tmp_path / "p.npz", result, method="maxq", maps=3, trials=4, seed=2)
    learner, meta = E.load_policy(path, "maxq")
    assert meta["extra"]["how"]["trials"] == 4
    for key, value in result.learner.tables().items():
        np.testing.assert_array_equal(learner.tables()[key], value)
    spec = random_world_spec(77)
    a = E.run_mission("maxq-frozen", spec, seed=5, learner=result.learner)[0]
    b = E.run_mission("maxq-frozen", spec, seed=5, learner=learner)[0]
    assert {k: v for k, v in a.items() if k != "wall_time_s"} == \
        {k: v for k, v in b.items() if k != "wall_time_s"}
    with pytest.raises(PolicyFileError):
        E.load_policy(path, "flat-q")  # a MAXQ file is not a flat-Q policy


def _interrupted_after(monkeypatch, episodes: int):
    """Makes the MAXQ learner raise KeyboardInterrupt (a kill, in-process) at its episode
    ``episodes + 1``."""
    run = E.MaxqLearner.run_episode
    count = {"n": 0}

    def run_episode(self, mdp, stream):
        count["n"] += 1
        if count["n"] > episodes:
            raise KeyboardInterrupt
        return run(self, mdp, stream)
    monkeypatch.setattr(E.MaxqLearner, "run_episode", run_episode)


def test_training_is_deterministic_and_resumes_bit_identically(tmp_path, monkeypatch):
    full = E.train("maxq", maps=4, trials=6, seed=9, progress=False)
    again = E.train("maxq", maps=4, trials=6, seed=9, progress=False)
    assert full.curve == again.curve
    ckpt = tmp_path / "c.npz"
    with monkeypatch.context() as m:
        _interrupted_after(m, 4)  # killed in trial 5: the checkpoint holds trials 1-3
        with pytest.raises(KeyboardInterrupt):
            E.train("maxq", maps=4, trials=6, seed=9, progress=False, checkpoint=ckpt,
                    checkpoint_every=3)
    resumed = E.train("maxq", maps=4, trials=6, seed=9, progress=False, checkpoint=ckpt,
                      resume=True)
    assert resumed.curve == full.curve
    assert [list(row) for row in resumed.curve] == [list(E.CURVE_COLUMNS)] * 6  # column order
    assert resumed.steps == full.steps > resumed.steps_this_run > 0  # the whole run's steps
    for key, value in full.learner.tables().items():
        np.testing.assert_array_equal(resumed.learner.tables()[key], value)


def test_resume_refuses_a_checkpoint_of_other_arguments_and_names_them(tmp_path):
    ckpt = tmp_path / "c.npz"
    E.train("maxq", maps=2, trials=2, seed=9, progress=False, checkpoint=ckpt)
    for kwargs, named in (({"seed": 8}, "seed"), ({"maps": 3}, "maps"),
                          ({"trials": 3}, "trials"), ({"control_mode": "semi-autonomous"},
                                                      "control_mode"),
                          ({"domain_config": DomainConfig(stuck_probability=0.5)},
                           "domain.stuck_probability")):
        args = {"maps": 2, "trials": 2, "seed": 9, **kwargs}
        with pytest.raises(E.CheckpointMismatch, match=named) as err:
            E.train("maxq", progress=False, checkpoint=ckpt, resume=True, **args)
        assert list(err.value.differences) == [named]
    done = E.train("maxq", maps=2, trials=2, seed=9, progress=False, checkpoint=ckpt,
                   resume=True)  # the same arguments: a finished run, nothing left to train
    assert len(done.curve) == 2 and done.steps_this_run == 0 and done.steps > 0


def test_team_shares_the_map_claims_different_subscenes_and_explores_faster():
    spec = load_world_spec("world3")
    times = {}
    for robots in (1, 3):
        team = UsarTeam(spec, num_robots=robots, domain_config=DomainConfig(
            confusion=PERFECT_CONFUSION, stuck_probability=0.0), seed=0)
        m = run_policy_mission(team, [GreedyFrontier().act for _ in range(robots)])
        times[robots] = m["time_to_90_s"]
        assert m["explored_fraction"] > 0.9
    assert times[3] < 0.7 * times[1]
    # Claims: two robots never hold the same sub-scene.
    team = UsarTeam(spec, num_robots=2, seed=0)
    team.step(0, CLAIM_0)
    team.refresh_state(1)
    team.step(1, CLAIM_0)
    assert team.robots[0].claim is not None and team.robots[1].claim is not None
    assert team.robots[0].claim != team.robots[1].claim


def test_maxq_team_mission_runs_with_shared_tables():
    result = E.train("maxq", maps=3, trials=3, seed=4, progress=False)
    m, cov = E.run_mission("maxq", load_world_spec("world3"), robots=2, seed=0,
                           learner=result.learner, trained_tables=result.learner.tables())
    assert m["explored_fraction"] > 0.0 and len(cov) > 2


def test_operator_requests_necessary_only_when_stuck_or_out_of_frontiers():
    world = parse_world_spec("name: t\nfloor: |\n  #######\n  #1 r .#\n  #######\n")
    team = UsarTeam(world, config=TaskConfig(control_mode="semi-autonomous"),
                    domain_config=DomainConfig(confusion=PERFECT_CONFUSION,
                                               stuck_probability=1.0), seed=0)
    assert not team.operator.is_necessary(team, 0)
    rw = team.config.rewards
    reward, _, _ = team.step(0, REQUEST_HUMAN)
    assert reward == rw.human_unnecessary and team.log.human_unnecessary == 1
    team.step(0, nav_action(0, NAV_FORWARD))  # onto the rubble: stuck
    assert team.iface.is_disabled(0) and team.operator.is_necessary(team, 0)
    reward, _, _ = team.step(0, REQUEST_HUMAN)
    assert reward == rw.human_necessary and not team.iface.is_disabled(0)


def test_gym_env_passes_the_checker_and_is_seeded():
    env = UsarGymEnv([random_world_spec(k) for k in range(3)])
    check_env(env, skip_render_check=True)

    def rollout(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for a in [3, 0, 3, 2, 3, 3, 1, 3]:
            obs, r, term, trunc, _ = env.step(a)
            out.append((obs, r))
            if term or trunc:
                break
        return out
    assert rollout(3) == rollout(3)
    with pytest.raises(ValueError, match="action"):
        env.step(99)


def test_team_training_shares_tables_and_map():
    result = E.train("maxq", maps=2, trials=2, robots=2, seed=6, progress=False)
    assert len(result.curve) == 2 and result.steps > 0
    # Robot 0 learned into the tables the teammates read (StackExecutor): some entry moved.
    assert any(np.any(v != 0) for k, v in result.learner.tables().items() if k != "cooling_counts")
    with pytest.raises(ValueError, match="teammates"):
        UsarRobotMDP(E.training_scenes(1, robots=2), num_robots=2)


def test_stack_executor_learns_exactly_as_run_episode():
    # The step-by-step learner (every teammate's) makes the same choices and the same table
    # updates as the library's recursive episode, for one robot with the same stream.
    spec = random_world_spec(3)
    ref = E.make_learner("maxq", control_mode="semi-autonomous")
    mdp = UsarRobotMDP([spec], config=TaskConfig(control_mode="semi-autonomous"),
                       gamma=ref.gamma)
    res = ref.run_episode(mdp, RandomStream(5))
    learner = E.make_learner("maxq", control_mode="semi-autonomous")
    stream = RandomStream(5)
    stream.integer(1)  # the MDP's scene draw
    team = UsarTeam(spec, config=TaskConfig(control_mode="semi-autonomous"),
                    seed=stream.seed_for_child())
    robot = StackExecutor(learner, learn=True, stream=stream)
    while True:
        r, term_, trunc = team.step(0, robot(team, 0))
        robot.observe(team, 0, r, term_, trunc)
        if term_ or trunc:
            break
    assert robot.steps == res.steps > 30
    assert learner.tables()["cooling_counts"].sum() > 0
    changed = [k for k, v in learner.tables().items() if k.startswith("C") and np.any(v != 0)]
    assert changed
    for k, v in ref.tables().items():
        np.testing.assert_array_equal(learner.tables()[k], v, err_msg=k)
    # A non-learning executor leaves the tables alone.
    frozen = {k: v.copy() for k, v in learner.tables().items()}
    greedy = StackExecutor(learner, seed=3, learn=False)
    team2 = UsarTeam(spec, seed=1)
    for _ in range(20):
        r, term_, trunc = team2.step(0, greedy(team2, 0))
        greedy.observe(team2, 0, r, term_, trunc)
        if term_ or trunc:
            break
    for k, v in learner.tables().items():
        np.testing.assert_array_equal(v, frozen[k])


def test_team_training_learns_from_every_robot_and_is_deterministic():
    def run():
        return E.train("maxq", maps=2, trials=2, robots=2, seed=6, progress=False)
    a, b = run(), run()
    assert a.curve == b.curve
    for k, v in a.learner.tables().items():
        np.testing.assert_array_equal(b.learner.tables()[k], v)
    # One primitive V update per primitive of any robot: more than robot 0's own steps.
    h = a.learner.hierarchy
    prim_updates = sum(int(a.learner.tables()["cooling_counts"][i])
                       for i, n in enumerate(h.nodes) if n.is_primitive)
    assert prim_updates == a.steps > sum(c["primitives"] for c in a.curve)
