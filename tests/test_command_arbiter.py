"""CommandArbiter: routing by source, the seq encoding, the Human Control helpers."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from systems.command_arbiter import (AUTONOMY, OPERATOR, REQUEST_FIELDS, STATUS_FIELDS,
                                     CommandArbiter, HelpReason, decode_seq, encode_seq,
                                     help_request, operator_status, request_pending,
                                     request_served)
from systems.primitives import Primitive, command


def _outputs(autonomy, operator, status):
    arbiter = CommandArbiter()
    context = arbiter.CreateDefaultContext()
    arbiter.GetInputPort("autonomy_command").FixValue(context, autonomy)
    arbiter.GetInputPort("operator_command").FixValue(context, operator)
    arbiter.GetInputPort("operator_status").FixValue(context, status)
    return (arbiter.GetOutputPort("command").Eval(context),
            arbiter.GetOutputPort("source").Eval(context))


def test_autonomy_holds_the_robot_unless_the_operator_is_active():
    cmd, source = _outputs(command(Primitive.FORWARD, 5), command(Primitive.SCAN, 3),
                           operator_status(0, False))
    np.testing.assert_array_equal(cmd, [Primitive.FORWARD, 10])
    np.testing.assert_array_equal(source, [AUTONOMY])


def test_active_operator_holds_the_robot():
    cmd, source = _outputs(command(Primitive.FORWARD, 5), command(Primitive.SCAN, 3),
                           operator_status(2, True))
    np.testing.assert_array_equal(cmd, [Primitive.SCAN, 7])
    np.testing.assert_array_equal(source, [OPERATOR])


def test_same_seq_from_both_sources_is_two_commands_for_the_controller():
    a, _ = _outputs(command(Primitive.FORWARD, 4), command(Primitive.FORWARD, 4),
                    operator_status(0, False))
    o, _ = _outputs(command(Primitive.FORWARD, 4), command(Primitive.FORWARD, 4),
                    operator_status(0, True))
    assert a[1] != o[1]
    assert decode_seq(a[1]) == (4, AUTONOMY) and decode_seq(o[1]) == (4, OPERATOR)


@pytest.mark.parametrize("seq", [0, 1, 2, 17, 1000])
@pytest.mark.parametrize("source", [AUTONOMY, OPERATOR], ids=["autonomy", "operator"])
def test_encode_decode_round_trip(seq, source):
    assert decode_seq(encode_seq(seq, source)) == (seq, source)
    assert decode_seq(float(encode_seq(seq, source))) == (seq, source)


def test_encoding_is_injective_over_both_sources():
    codes = {encode_seq(s, src) for s in range(50) for src in (AUTONOMY, OPERATOR)}
    assert len(codes) == 100


def test_bad_encodings_are_rejected():
    with pytest.raises(ValueError, match="source"):
        encode_seq(1, 2)
    with pytest.raises(ValueError, match="seq"):
        encode_seq(-1, AUTONOMY)
    with pytest.raises(ValueError, match="seq"):
        encode_seq(1.5, AUTONOMY)
    with pytest.raises(ValueError, match="encoded"):
        decode_seq(-3)


def test_command_is_direct_feedthrough_and_source_depends_only_on_status():
    arbiter = CommandArbiter()
    a, o, s = (arbiter.GetInputPort(n).get_index()
               for n in ("autonomy_command", "operator_command", "operator_status"))
    cmd, src = (arbiter.GetOutputPort(n).get_index() for n in ("command", "source"))
    assert all(arbiter.HasDirectFeedthrough(i, cmd) for i in (a, o, s))
    assert arbiter.HasDirectFeedthrough(s, src)
    assert not arbiter.HasDirectFeedthrough(a, src)
    assert not arbiter.HasDirectFeedthrough(o, src)


def test_arbiter_in_a_diagram():
    builder = DiagramBuilder()
    arbiter = builder.AddSystem(CommandArbiter())
    for name, value in (("autonomy_command", command(Primitive.BACKWARD, 2)),
                        ("operator_command", command(Primitive.ROTATE_LEFT, 9)),
                        ("operator_status", operator_status(1, True))):
        src = builder.AddSystem(ConstantVectorSource(value))
        builder.Connect(src.get_output_port(), arbiter.GetInputPort(name))
    builder.ExportOutput(arbiter.GetOutputPort("command"), "command")
    diagram = builder.Build()
    np.testing.assert_array_equal(
        diagram.GetOutputPort("command").Eval(diagram.CreateDefaultContext()),
        [Primitive.ROTATE_LEFT, 19])


def test_help_request_protocol_helpers():
    assert REQUEST_FIELDS == ("serial", "reason")
    assert STATUS_FIELDS == ("served_serial", "active")
    assert [int(r) for r in HelpReason] == [0, 1, 2, 3]
    none = help_request(0, HelpReason.NONE)
    req = help_request(3, HelpReason.STUCK)
    np.testing.assert_array_equal(req, [3, 1])
    # No request is never pending nor served.
    assert not request_pending(none, operator_status(0, False))
    assert not request_served(none, operator_status(0, False))
    # Asked, not yet taken (an older request was served).
    assert request_pending(req, operator_status(2, False))
    assert not request_served(req, operator_status(2, False))
    # Taken: the operator drives it.
    assert not request_pending(req, operator_status(3, True))
    assert not request_served(req, operator_status(3, True))
    # Handed back.
    assert request_served(req, operator_status(3, False))
    with pytest.raises(ValueError, match="unknown help reason"):
        help_request(1, 9)
    with pytest.raises(ValueError, match="serial"):
        help_request(-1, HelpReason.OTHER)
