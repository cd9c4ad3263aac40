"""The policy interface: the greedy frontier baseline and flat Q drive the 3D team through the
same executive as the MAXQ learner (a short World 3 mission each), and a policy of one's own
plugs in the same way."""

import json
from pathlib import Path

import pytest

from diagrams.mission_runner import MissionOptions, mission_scenario, run_mission
from maxq.domains.usar import actions as A
from maxq.domains.usar.team import UsarTeam
from maxq.domains.usar.experiments import load_policy, make_learner
from scripts import run_mission as run_mission_script
from systems.executive import (
    FlatQPolicy,
    FrontierPolicy,
    MaxqExecutive,
    MaxqPolicy,
    TeamPolicy,
    as_team_policy,
)
from worlds.spec import parse_world_spec

FLAT_POLICY = Path(__file__).resolve().parents[1] / "policies" / "usar_flat_q.npz"
ROOM = parse_world_spec("""name: policy_room
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #1 . .#
  #     #
  #. . .#
  #######
""")


def _mission(policy, seconds=90.0):
    options = MissionOptions(scenario=mission_scenario(world="world3", max_sim_time=seconds),
                             out=None, progress=False, policy=None)
    return run_mission(options, learner=policy).metrics


@pytest.fixture(scope="module")
def start_coverage():
    """World 3's explored fraction after the first scan only (a policy that never moves)."""

    class Scanner(TeamPolicy):
        def act(self, team, robot):
            return A.SCAN

    return _mission(Scanner(), seconds=20.0)["explored_fraction"]


def test_a_learner_is_wrapped_in_the_maxq_policy_and_a_policy_passes_through():
    learner = make_learner("maxq")
    wrapped = as_team_policy(learner, num_robots=2, seed=3, learn=False)
    assert isinstance(wrapped, MaxqPolicy) and wrapped.learner is learner
    assert len(wrapped.executors) == 2 and not wrapped.executors[0].learn
    frontier = FrontierPolicy(num_robots=2)
    assert as_team_policy(frontier, num_robots=2) is frontier
    assert frontier.robots[0] is not frontier.robots[1]


def test_the_executive_holds_its_own_copy_of_the_policy():
    policy = FrontierPolicy(num_robots=1)
    exe = MaxqExecutive(ROOM, ["robot1"], policy, cell_size=0.6, num_rows=ROOM.height)
    state = exe.get_state(exe.CreateDefaultContext())
    assert isinstance(state.policy, FrontierPolicy) and state.policy is not policy
    assert state.learner is None


def test_the_flat_q_policy_claims_first_then_takes_its_greedy_action():
    learner = load_policy(FLAT_POLICY, "flat-q")[0]
    team = UsarTeam(ROOM, num_robots=1)
    policy = FlatQPolicy(learner)
    first = policy.act(team, 0)
    s = team.states[0]
    may_claim = not (s.mission_done or s.disabled or s.candidate is not None or
                     s.claim is not None or s.claim_slots[0] is None)
    assert (first == A.CLAIM_0) == may_claim
    if may_claim:
        team.step(0, first)
    action = policy.act(team, 0)
    assert action != A.CLAIM_0 and 0 <= action < len(A.ACTION_NAMES)


# The shipped flat-Q policy explores a little, then repeats dismiss (a no-op without a candidate)
# until the task's step limit ends the mission, as in the cell-level evaluation. In 40 s frontier
# makes 5 moves and explores 0.136, flat Q 2 moves and 0.074 (0.037 after the first scan).
@pytest.mark.parametrize("method, recorded, moves, gain", [("frontier", "frontier", 3, 0.05),
                                                           ("flat-q", "flat-q (", 2, 0.02)])
def test_run_mission_method_drives_the_3d_robot_and_explores(method, recorded, moves, gain,
                                                              start_coverage, tmp_path):
    """``run_mission.py --method`` puts the baseline in the same diagram, and it explores."""
    out = tmp_path / method
    assert run_mission_script.main(["--quiet", "--method", method, "--max-sim-time", "40",
                                    "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["policy"].startswith(recorded)
    ex = m["executive"]["robot1"]
    moved = ex["outcomes"].get("FORWARD:MOVED", 0) + ex["outcomes"].get("BACKWARD:MOVED", 0)
    assert moved >= moves, ex["outcomes"]
    assert ex["decisions"] >= 5 and ex["primitives"] >= 5
    assert m["explored_fraction"] > start_coverage + gain
    assert m["incapacitations"] == 0


def test_run_mission_rejects_untrained_for_a_baseline(capsys):
    assert run_mission_script.main(["--method", "frontier", "--untrained"]) == 2
    assert "--untrained" in capsys.readouterr().err
