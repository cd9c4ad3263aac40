"""The Gamebots listener's socket: loopback only, line splitting, the line-length and output
bounds, clients that vanish mid-line. No Drake; a few loopback sockets; fast."""

import socket
import time

import pytest

from systems.gamebots.server import CLOSE, CONNECT, LINE, OVERLONG, GamebotsListener


def _poll_until(listener, predicate, *, timeout=2.0):
    """Polls (bounded by ``timeout``) until ``predicate(all events so far)``; returns them."""
    events, end = [], time.monotonic() + timeout
    while time.monotonic() < end:
        events += listener.poll()
        if predicate(events):
            break
        time.sleep(0.005)
    return events


def _two_clients(listener):
    """Two connected client sockets, both accepted by ``listener``."""
    a = socket.create_connection(listener.address)
    b = socket.create_connection(listener.address)
    _poll_until(listener, lambda ev: sum(e.kind == CONNECT for e in ev) == 2)
    return a, b


def _non_loopback_address():
    """An address of this machine on a non-loopback interface, or None."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        probe.connect(("10.255.255.255", 9))  # UDP connect sends nothing
        address = probe.getsockname()[0]
    except OSError:
        return None
    finally:
        probe.close()
    return None if address.startswith("127.") or address == "0.0.0.0" else address


def test_listens_on_loopback_only():
    with pytest.raises(ValueError, match="loopback"):
        GamebotsListener(0, host="0.0.0.0")
    with GamebotsListener(0) as listener:
        host, port = listener.address
        assert host == "127.0.0.1"
        other = _non_loopback_address()
        if other is None:
            pytest.skip("this machine has no non-loopback interface to try")
        with pytest.raises(OSError):
            socket.create_connection((other, port), timeout=1.0).close()


def test_lines_crlf_or_lf_partial_lines_and_two_clients():
    with GamebotsListener(0) as listener:
        a, b = _two_clients(listener)
        a.sendall(b"GETSTARTPOSES\r\nINIT {ClassName P3AT}")
        b.sendall(b"DRIVE {Left 1} {Right 1}\n")
        events = _poll_until(listener, lambda ev: len(ev) == 2)
        assert sorted((e.client, e.text) for e in events) == [
            (1, "GETSTARTPOSES"), (2, "DRIVE {Left 1} {Right 1}")]
        a.sendall(b" {Start Start1}\r\n")
        (event,) = _poll_until(listener, lambda ev: len(ev) == 1)
        assert (event.kind, event.text) == (LINE, "INIT {ClassName P3AT} {Start Start1}")
        listener.send(2, "NFO {StartPoses 0}\r\n")
        b.settimeout(2.0)
        assert b.recv(100) == b"NFO {StartPoses 0}\r\n"
        a.close()
        b.close()


def test_a_1mb_line_is_dropped_reported_once_and_the_client_keeps_going():
    with GamebotsListener(0, max_line=4096) as listener:
        a, b = _two_clients(listener)
        a.sendall(b"X" * (1 << 20) + b"\r\nGETSTARTPOSES\r\n")
        b.sendall(b"GETSTARTPOSES\r\n")
        events = _poll_until(listener, lambda ev: sum(e.kind == LINE for e in ev) == 2,
                             timeout=5.0)
        kinds = [(e.client, e.kind) for e in events]
        assert kinds.count((1, OVERLONG)) == 1
        assert [(e.client, e.text) for e in events if e.kind == LINE] in (
            [(1, "GETSTARTPOSES"), (2, "GETSTARTPOSES")],
            [(2, "GETSTARTPOSES"), (1, "GETSTARTPOSES")])
        a.close()
        b.close()


def test_a_client_leaving_mid_line_closes_quietly_and_others_go_on():
    with GamebotsListener(0) as listener:
        a, b = _two_clients(listener)
        a.sendall(b"DRIVE {Left 1} {Ri")
        a.close()
        events = _poll_until(listener, lambda ev: any(e.kind == CLOSE for e in ev))
        assert [(e.client, e.kind) for e in events] == [(1, CLOSE)]
        listener.send(1, "SEN {Time 1}\r\n")  # to a gone client: ignored
        b.sendall(b"GETSTARTPOSES\r\n")
        (event,) = _poll_until(listener, lambda ev: len(ev) == 1)
        assert (event.client, event.text) == (2, "GETSTARTPOSES")
        assert listener.clients == [2]
        b.close()


def test_a_client_that_stops_reading_is_dropped_at_the_output_bound():
    with GamebotsListener(0, max_pending_output=1 << 16) as listener:
        a = socket.create_connection(listener.address)
        a.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        _poll_until(listener, lambda ev: ev)
        for _ in range(2000):  # bounded: ~20 MB offered to a client that never reads
            listener.send(1, "SEN " + "x" * 10000 + "\r\n")
            if listener.clients == []:
                break
        assert listener.clients == []
        events = listener.poll()
        assert [(e.kind, e.client) for e in events] == [(CLOSE, 1)]
        assert "output bound" in events[0].text
        a.close()


def test_connections_over_the_client_bound_are_closed_on_accept():
    with GamebotsListener(0, max_clients=1) as listener:
        a = socket.create_connection(listener.address)
        _poll_until(listener, lambda ev: ev)
        b = socket.create_connection(listener.address)
        b.settimeout(2.0)
        listener.poll()
        assert b.recv(10) == b""  # closed by the server
        assert listener.clients == [1]
        a.close()
        b.close()
