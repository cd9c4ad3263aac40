"""The USAR diagnosis (maxq.domains.usar.diagnosis, scripts/usar_misses.py): every second of a
mission is attributed to a primitive kind, misses get a cause, and recording changes nothing."""

import pytest

from maxq.domains.usar import diagnosis as Dg
from maxq.domains.usar import experiments as E
from maxq.domains.usar import team as Tm
from maxq.domains.usar.domain import UsarDomain
from maxq.domains.usar.team import UsarTeam
from worlds.spec import parse_world_spec


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    path = tmp_path_factory.mktemp("pol") / "p.npz"
    result = E.train("maxq", maps=3, trials=6, seed=0, control_mode="semi-autonomous",
                     progress=False)
    return E.save_policy(path, result, method="maxq", maps=3, trials=6, robots=1, seed=0,
                         control_mode="semi-autonomous", config=E.REFERENCE)


def test_recording_leaves_missions_unchanged_and_accounts_for_all_time():
    spec = E.held_out_scenes(1)[0]
    plain = E.mission_team("frontier", spec, seed=0, control_mode="semi-autonomous")
    with Dg.recording():
        team = E.mission_team("frontier", spec, seed=0, control_mode="semi-autonomous")
    assert Tm.UsarDomain is UsarDomain  # patched back
    assert team.metrics() == plain.metrics()
    tb = Dg.time_breakdown(team)
    assert sum(tb["all"]["seconds"].values()) == pytest.approx(team.iface.clock(0))
    assert tb["all"]["count"]["move"] >= tb["to90"]["count"]["move"] > 0
    assert tb["all"]["cells"] == len({(r, c) for r, c in spec.cells()
                                      if team.map.merged.is_visited(r, c)})


def test_diagnose_counts_every_missed_victim(trained):
    res = Dg.diagnose(trained, maps=3, seed=0)
    for m, r in res["methods"].items():
        missed = sum(len(p["missed"]) for p in r["missions"])
        assert r["missed_victims"] == missed == sum(r["causes"].values())
        assert set(r["causes"]) <= {"enclosed", "incapacitated", "truncated", "dismissed",
                                    "candidate_open", "seen_not_reported", "frontier_left",
                                    "misread_closed", "other"}


def test_miss_causes_on_hand_made_worlds():
    far = parse_world_spec("name: t\nfloor: |\n  #########\n  #1 . . v#\n  #########\n")
    team = UsarTeam(far, seed=0)  # one scan at the start: (0, 2) is still a frontier
    assert Dg.classify_miss(team, (0, 3)) == "frontier_left"
    team.iface.fallen[0] = True
    assert Dg.classify_miss(team, (0, 3)) == "incapacitated"
    walled = parse_world_spec("name: t\nfloor: |\n  #######\n  #1 .#v#\n  #######\n")
    assert Dg.classify_miss(UsarTeam(walled, seed=0), (0, 2)) == "enclosed"
