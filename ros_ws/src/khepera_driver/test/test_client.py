"""The pyserial client against a scripted robot on a real pseudo-terminal (and a TCP socket):
replies, resynchronisation after junk, timeouts, a port that vanishes and comes back."""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from khepera3.protocol import Firmware, IrReply, ReplyError, WheelSpeeds, WrongFieldCount
from khepera_driver.client import KheperaClient, LinkDown, LinkTimeout
from tests.khepera_peer import SAMPLE_IR as IR
from tests.khepera_peer import KheperaPeer


@pytest.fixture
def client(peer: KheperaPeer) -> Iterator[KheperaClient]:
    with KheperaClient(peer.port, timeout=0.1, retries=1) as link:
        yield link


def test_requests_get_the_peers_values(peer: KheperaPeer, client: KheperaClient) -> None:
    assert client.firmware() == Firmware(3, 0)
    assert client.read_ir() == IrReply(tuple(IR), 1)
    client.set_speeds(21872, -10936)
    assert client.read_speeds() == WheelSpeeds(21872, -10936)
    client.braitenberg(2)
    assert peer.received == [b"B", b"N", b"D,21872,-10936", b"E", b"A,2"]
    assert client.stats.replies == 5 and client.stats.timeouts == 0
    assert 0 < client.stats.mean_rtt <= client.stats.max_rtt < 0.1


def test_junk_is_flushed_and_a_bad_reply_retried(peer: KheperaPeer, client: KheperaClient) -> None:
    answers = iter([b"\xff\x00garbage\r\nn,1,2\r\n", None])  # junk, then a short reply
    peer.script = lambda line: next(answers, None)
    # The first N gets the junk line: it is rejected, the input flushed, the N sent again.
    assert client.read_ir() == IrReply(tuple(IR), 1)
    assert client.stats.protocol_errors == 1 and client.stats.retries == 1
    assert peer.commands("N") == [b"N", b"N"]


def test_stale_lines_are_discarded_before_a_request(
    peer: KheperaPeer, client: KheperaClient
) -> None:
    peer.script = lambda line: b"e,1,1\r\ne,2,2\r\n" if line == b"E" else None
    client.read_speeds()  # its second line stays in the input buffer
    time.sleep(0.05)
    assert client.read_ir().values == tuple(IR)  # the stale 'e' line is not taken as a reply
    assert client.stats.protocol_errors == 0 and client.stats.junk_bytes > 0


def test_a_late_reply_is_drained_never_taken_for_the_next_request(peer: KheperaPeer) -> None:
    """0.3 s of latency against a 0.25 s timeout: the first N times out and its reply comes
    late. The next request first drains the line until it is quiet for a timeout, so it gets
    its own reply (the peer's counter 2), not the late one (1), and it is stamped with the
    time it was sent."""
    with KheperaClient(peer.port, timeout=0.25, retries=0) as client:
        peer.latency = 0.3
        with pytest.raises(LinkTimeout):
            client.read_ir()
        peer.latency = 0.0
        before = time.monotonic()
        reply = client.read_ir()
        assert reply.timestamp == 2  # its own reply, not the late one
        assert client.stats.late_lines == 1
        # sent once the line was quiet for 0.25 s after the late reply (0.05 s into the call)
        assert client.sent_at - before >= 0.25 + 0.04
        assert client.sent_at == pytest.approx(peer.received_at[-1], abs=0.05)  # its N


def test_a_line_that_never_goes_quiet_fails_the_request(peer: KheperaPeer) -> None:
    with KheperaClient(peer.port, timeout=0.05, retries=0) as client:
        stream = threading.Event()

        def chatter() -> None:  # junk every 10 ms, unasked
            import os

            while not stream.is_set():
                with contextlib.suppress(OSError):
                    os.write(peer._master, b"xx\r\n")
                time.sleep(0.01)

        peer.script = lambda line: b""  # the first N times out: the next one must drain
        with pytest.raises(LinkTimeout):
            client.read_ir()
        thread = threading.Thread(target=chatter, daemon=True)
        thread.start()
        try:
            start = time.monotonic()
            with pytest.raises(LinkTimeout, match="not quiet"):
                client.read_ir()
            assert time.monotonic() - start < 1.0
            assert peer.commands("N") == [b"N"]  # nothing written into a busy line
        finally:
            stream.set()
            thread.join()


def test_errors_once_retries_are_used_up(peer: KheperaPeer, client: KheperaClient) -> None:
    peer.script = lambda line: b"n,1,2,3\r\n"
    with pytest.raises(WrongFieldCount):
        client.read_ir()
    peer.script = lambda line: b"n,1,2,3"  # a partial line, never ended
    start = time.monotonic()
    with pytest.raises(LinkTimeout, match="partial line"):
        client.read_ir()
    assert 0.18 <= time.monotonic() - start < 0.5  # two attempts of 0.1 s each
    peer.script = lambda line: b""  # silence
    with pytest.raises(LinkTimeout):
        client.read_ir()
    assert client.stats.timeouts == 4
    peer.script = None
    assert client.read_ir().values == tuple(IR)  # and the link still works


def test_a_vanished_port_is_link_down_until_it_returns(
    peer: KheperaPeer, client: KheperaClient
) -> None:
    peer.vanish()
    with pytest.raises(LinkDown):
        client.read_ir()
    assert not client.is_open
    with pytest.raises(LinkDown, match="is not open"):
        client.read_ir()
    with pytest.raises(LinkDown, match="cannot open"):
        client.open()
    peer.reappear()
    client.open()
    assert client.read_ir().values == tuple(IR)
    assert client.stop() and peer.wheels == (0, 0)


def test_open_fails_cleanly_for_a_missing_port(tmp_path: Path) -> None:
    link = KheperaClient(str(tmp_path / "nothing"))
    with pytest.raises(LinkDown, match="cannot open"):
        link.open()
    assert not link.stop()  # never raises


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(answer=st.binary(max_size=120))
def test_any_answer_gives_a_reply_or_a_link_or_protocol_error(
    peer: KheperaPeer, client: KheperaClient, answer: bytes
) -> None:
    client.timeout = 0.02  # most answers are no complete line: keep the timeouts short
    peer.script = lambda line: answer
    with contextlib.suppress(LinkTimeout, ReplyError):
        client.read_ir()
    peer.script = None
    client.timeout = 0.5
    assert client.read_ir().values == tuple(IR)  # resynchronised


def test_socket_urls_work(tmp_path: Path) -> None:
    """``socket://host:port`` (a serial-to-TCP bridge) through the same client."""
    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]

    def serve() -> None:
        conn, _ = server.accept()
        with conn:
            data = b""
            while b"\n" not in data:
                data += conn.recv(64)
            conn.sendall(b"b,2,7\r\n")

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    with KheperaClient(f"socket://127.0.0.1:{port}", timeout=1.0) as link:
        assert link.firmware() == Firmware(2, 7)
    thread.join(2)
    server.close()


# --- pipelined requests ------------------------------------------------------------------


def collect_all(client: KheperaClient, n: int, within: float = 2.0) -> list:
    """``n`` collected (request, reply) pairs, polling as the cycle does."""
    got: list = []
    deadline = time.monotonic() + within
    while len(got) < n and time.monotonic() < deadline:
        item = client.collect(wait=0.01)
        if item is not None:
            got.append(item)
    return got


def test_pipelined_requests_overlap_and_replies_match_in_order(peer: KheperaPeer) -> None:
    """Over a 120 ms delay line, six requests written without waiting are answered within
    about one round trip in all (stop-and-wait: six), each reply paired with its own request."""
    peer.latency = 0.12
    with KheperaClient(peer.port, timeout=0.25, retries=0) as client:
        start = time.monotonic()
        sent = [client.submit(b"N\n", "n") if i % 2 == 0 else client.submit(b"E\n", "e")
                for i in range(6)]  # fmt: skip
        assert client.in_flight == 6
        got = collect_all(client, 6)
        elapsed = time.monotonic() - start
    assert [request for request, _ in got] == sent  # in order, each its own
    assert [reply.timestamp for _, reply in got[::2]] == [1, 2, 3]  # the robot's N counter
    assert all(isinstance(reply, WheelSpeeds) for _, reply in got[1::2])
    assert 0.12 <= elapsed < 0.12 + 0.1, elapsed
    assert client.stats.replies == 6 and client.in_flight == 0
    assert client.sent_at == sent[-1].sent_at


def test_a_pipelined_reply_that_does_not_match_gives_up_every_request(
    peer: KheperaPeer,
) -> None:
    """A line that is not the oldest request's reply (here an 'e' where an 'n' is due): every
    request in flight is given up, the line drained before the next write, and the next
    requests are answered as their own again."""
    peer.latency = 0.05
    wrong = iter([b"e,1,1\r\n"])  # the first N's reply, then the normal ones
    peer.script = lambda line: next(wrong, None) if line == b"N" else None
    with KheperaClient(peer.port, timeout=0.25, retries=0) as client:
        client.submit(b"N\n", "n")  # answered with the wrong letter
        for _ in range(3):
            client.submit(b"E\n", "e")
        with pytest.raises(ReplyError):
            collect_all(client, 1)
        assert client.in_flight == 0 and client.stats.given_up == 3
        client.submit(b"N\n", "n")  # drains the three late 'e' replies first
        ((_, reply),) = collect_all(client, 1)
    assert reply == IrReply(tuple(IR), 1)
    dropped = client.stats.junk_bytes + 7 * client.stats.late_lines  # read early or drained
    assert dropped >= 3 * len(b"e,0,0\r\n")  # the three 'e' replies of the given-up requests


def test_a_pipelined_request_without_reply_times_out(peer: KheperaPeer) -> None:
    peer.script = lambda line: b""  # silence
    with KheperaClient(peer.port, timeout=0.1, retries=0) as client:
        client.submit(b"N\n", "n")
        client.submit(b"N\n", "n")
        start = time.monotonic()
        assert client.collect() is None  # not yet
        with pytest.raises(LinkTimeout, match=r"no reply to 'N' within 0\.1 s"):
            while True:
                client.collect(wait=0.01)
        assert time.monotonic() - start < 0.15 and client.in_flight == 0


def test_a_request_behind_pipelined_ones_gets_its_own_reply(peer: KheperaPeer) -> None:
    """The stop at shutdown queues behind the requests in flight: their replies are read and
    dropped, the stop's own acknowledgement returned."""
    peer.latency = 0.05
    with KheperaClient(peer.port, timeout=0.25, retries=0) as client:
        for _ in range(4):
            client.submit(b"N\n", "n")
        assert client.stop()
        assert client.in_flight == 0 and client.stats.dropped_replies == 4
    assert peer.received[-1] == b"D,0,0" and peer.wheels == (0, 0)
