"""Hierarchies as data: validation errors, signatures, abstraction checks."""

import gymnasium.envs.toy_text.taxi as gym_taxi
import numpy as np
import pytest

from maxq.encoding import MixedRadix
from maxq.hierarchy import Abstraction, Hierarchy, MaxNode, ground

C1 = Abstraction.constant()


def _prims():
    return [MaxNode.primitive("left", action=0, abstraction=C1),
            MaxNode.primitive("right", action=1, abstraction=C1)]


def _never(_s):
    return False


def test_unknown_child_lists_valid_names():
    nodes = _prims() + [MaxNode.composite("Root", children=("left", "jump"), terminated=_never,
                                          abstraction=C1)]
    with pytest.raises(ValueError, match=r"unknown child 'jump'.*valid: \['Root', 'left', 'right'\]"):
        Hierarchy(nodes, root="Root", n_actions=2)


def test_unknown_root_lists_valid_names():
    with pytest.raises(ValueError, match="root 'Top' is not a node"):
        Hierarchy(_prims(), root="Top", n_actions=2)


def test_cycle_is_rejected():
    nodes = _prims() + [
        MaxNode.composite("Root", children=("A",), terminated=_never, abstraction=C1),
        MaxNode.composite("A", children=("B", "left"), terminated=_never, abstraction=C1),
        MaxNode.composite("B", children=("A", "right"), terminated=_never, abstraction=C1)]
    with pytest.raises(ValueError, match="cycle Root -> A -> B -> A"):
        Hierarchy(nodes, root="Root", n_actions=2)


@pytest.mark.parametrize("nodes,match", [
    ([MaxNode.primitive("x", action=5, abstraction=C1)], "action 5, expected 0..1"),
    ([MaxNode.primitive("left", action=0, abstraction=C1)] * 2, "duplicate node name 'left'"),
], ids=["action_out_of_range", "duplicate"])
def test_bad_nodes(nodes, match):
    all_nodes = nodes + [MaxNode.composite("Root", children=(nodes[0].name,), terminated=_never,
                                           abstraction=C1)]
    with pytest.raises(ValueError, match=match):
        Hierarchy(all_nodes, root="Root", n_actions=2)


def test_unreachable_node_is_an_error():
    nodes = _prims() + [MaxNode.composite("Root", children=("left",), terminated=_never,
                                          abstraction=C1)]
    with pytest.raises(ValueError, match=r"not reachable from 'Root': \['right'\]"):
        Hierarchy(nodes, root="Root", n_actions=2)


def test_abstraction_table_range_is_checked():
    with pytest.raises(ValueError, match=r"values must be in \[0, 2\)"):
        Abstraction.lookup(np.array([0, 1, 2]), size=2, name="bad")


def test_signature_depends_on_abstraction_contents():
    def make(table):
        ab = Abstraction.lookup(np.array(table), size=2, name="t")
        nodes = _prims() + [MaxNode.composite("Root", children=("left", "right"),
                                              terminated=np.zeros(3, bool), abstraction=ab)]
        return Hierarchy(nodes, root="Root", n_actions=2)

    assert make([0, 1, 1]).signature() == make([0, 1, 1]).signature()
    assert make([0, 1, 1]).signature() != make([0, 0, 1]).signature()


def test_ground_builds_one_node_per_binding_and_order_is_root_first():
    navs = ground("Go", ["a", "b"], lambda name, b: MaxNode.composite(
        name, children=("left", "right"), terminated=_never, abstraction=C1, parameter=b))
    nodes = _prims() + navs + [MaxNode.composite("Root", children=("Go(a)", "Go(b)"),
                                                 terminated=_never, abstraction=C1)]
    h = Hierarchy(nodes, root="Root", n_actions=2)
    assert [n.name for n in h.nodes] == ["Root", "Go(a)", "Go(b)", "left", "right"]
    assert h.node("Go(b)").parameter == "b"
    assert "Go(a)" in h.describe()
    with pytest.raises(ValueError, match="unknown node 'Go\\(c\\)'"):
        h.node("Go(c)")


def test_mixed_radix_matches_gymnasium_taxi_encoding():
    enc = MixedRadix((5, 5, 5, 4))
    env = gym_taxi.TaxiEnv()
    for digits in enc.all_states():
        assert enc.encode(*digits) == env.encode(*digits)
        assert enc.decode(enc.encode(*digits)) == digits
    with pytest.raises(ValueError, match="factor2 must be in \\[0, 5\\)"):
        enc.encode(0, 0, 5, 0)
