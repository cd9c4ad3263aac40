"""The Gamebots listener's socket: loopback only, line splitting, the line-length and output
bounds, clients that vanish mid-line, no Nagle delay, and the send-queue sizes a caller waits
on (what was written has reached the other socket). No Drake; a few loopback sockets; fast."""

import socket
import time

import pytest

from systems.gamebots.client import GamebotsClient
from systems.gamebots.server import CLOSE, CONNECT, LINE, OVERLONG, GamebotsListener
from systems.gamebots.tcp import in_flight, unacknowledged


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


def _wait(predicate, *, timeout=5.0):
    """Whether ``predicate()`` came true within ``timeout`` s of wall clock."""
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() >= end:
            return False
        time.sleep(0.001)
    return True


def test_both_ends_send_small_lines_at_once():
    with GamebotsListener(0) as listener:
        client = GamebotsClient(listener.address)
        _poll_until(listener, lambda ev: ev)
        (server_side,) = listener._clients.values()
        for sock in (client._sock, server_side.sock):
            assert sock.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY) == 1
        client.close()


def test_send_queue_sizes_count_until_the_peer_has_the_bytes():
    with GamebotsListener(0) as listener:
        peer = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        peer.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # before the handshake
        peer.connect(listener.address)
        _poll_until(listener, lambda ev: ev)
        (server_side,) = listener._clients.values()
        sock = server_side.sock
        sock.setblocking(True)
        sock.sendall(b"x" * (1 << 16))  # more than the peer's receive buffer takes
        sock.setblocking(False)
        # Held back by the peer's full window: unacknowledged, yet nothing left in flight.
        assert _wait(lambda: in_flight(sock) == 0)
        assert unacknowledged(sock) > 0
        got = 0
        peer.settimeout(5.0)
        while got < 1 << 16:
            got += len(peer.recv(1 << 16))
        assert _wait(lambda: unacknowledged(sock) == 0)
        peer.close()


def test_undelivered_counts_output_until_the_client_has_it_and_polls_write_the_rest():
    with GamebotsListener(0, max_pending_output=16 << 20) as listener:
        a = socket.create_connection(listener.address)
        _poll_until(listener, lambda ev: ev)
        assert listener.undelivered() == 0
        data = "SEN " + "x" * (8 << 20) + "\r\n"
        listener.send(1, data)  # more than the sockets take: the rest waits in the outbox
        assert listener.undelivered() > 0
        got = b""
        a.setblocking(False)
        end = time.monotonic() + 5.0
        while len(got) < len(data) and time.monotonic() < end:
            listener.poll()  # writes what the outbox still holds
            try:
                got += a.recv(1 << 20)
            except BlockingIOError:
                time.sleep(0.001)
        assert got == data.encode()
        assert _wait(lambda: listener.undelivered() == 0)
        a.close()
