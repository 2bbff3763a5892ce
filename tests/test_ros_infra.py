"""Tests of the test infrastructure itself (tests/rosfixtures.py, tools/run-tests)."""

import errno
import os
import socket
import sys
import uuid
from pathlib import Path

import pytest

from tests import netns
from tests.rosfixtures import wait_for, wait_for_publisher, wait_for_subscriber

TALKER = Path(__file__).parent / "nodes" / "talker.py"


def _topic() -> str:
    return f"/gpfrl_test_{uuid.uuid4().hex[:8]}"


def test_isolation_is_localhost_and_per_run(ros_isolation):
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    if not ros_isolation.run_by_make:
        pytest.skip("not started by tools/run-tests: no per-run domain to check")
    assert 1 <= int(os.environ["ROS_DOMAIN_ID"]) <= 100


def test_namespace_has_only_loopback_up(ros_isolation):
    if not ros_isolation.netns:
        pytest.skip("not in a network namespace of tools/run-tests' own")
    assert os.readlink("/proc/self/ns/net") != os.environ["GPFRL_TEST_NETNS_OUTER"]
    assert netns.interfaces_up() == ["lo"]
    # No route leaves the namespace: connecting a UDP socket (which sends nothing) to a
    # documentation address (TEST-NET-1) fails at the route lookup.
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock, pytest.raises(OSError) as raised:
        sock.connect(("192.0.2.1", 9))
    assert raised.value.errno == errno.ENETUNREACH


def test_subscriber_receives_exact_payloads_from_a_node_process(node_factory, ros_process):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    topic = _topic()
    payloads = [f"payload {i} {uuid.uuid4().hex}" for i in range(5)]
    talker = ros_process(TALKER, topic, *payloads)

    listener = node_factory("listener")
    received = []
    qos = QoSProfile(
        depth=len(payloads),
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    listener.create_subscription(String, topic, lambda msg: received.append(msg.data), qos)
    wait_for_publisher(listener, topic)
    wait_for(lambda: len(received) >= len(payloads), timeout=10, what="all payloads")
    assert received == payloads
    assert f"talker: published {len(payloads)} messages on {topic}" in talker.output()

    assert talker.stop() == 0
    assert "talker: stopped cleanly" in talker.output()


def test_nodes_in_process_spin_in_the_background(node_factory):
    from std_msgs.msg import String

    topic = _topic()
    received = []
    node_factory("sink").create_subscription(String, topic, received.append, 10)
    source = node_factory("source")
    publisher = source.create_publisher(String, topic, 10)
    wait_for_subscriber(source, topic)
    # Volatile delivery starts once the endpoints match: publish until the first one arrives.
    wait_for(lambda: publisher.publish(String(data="ping")) or received, what="a message")
    assert received[0].data == "ping"


def test_wait_for_returns_the_value_or_times_out():
    assert wait_for(lambda: 42, timeout=0.1) == 42
    with pytest.raises(AssertionError, match=r"timed out after 0\.05 s waiting for nothing"):
        wait_for(lambda: None, timeout=0.05, what="nothing")


def test_stop_fails_a_process_that_ignores_sigint(ros_process):
    stubborn = ros_process(
        sys.executable,
        "-c",
        "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); print('ready');"
        " time.sleep(60)",
        name="stubborn",
    )
    stubborn.wait_for_output("ready")
    with pytest.raises(AssertionError, match=r"did not exit within 0\.5 s of SIGINT(.|\n)*ready"):
        stubborn.stop(timeout=0.5)
    assert not stubborn.running()


INNER_TESTS = '''
import sys

SCRIPT = """
import signal, sys, time
signal.signal(signal.SIGINT, lambda *_: sys.exit({code}))
print("marker-{code}", flush=True)
time.sleep(60)
"""


def test_fails_while_node_runs(ros_process):
    node = ros_process(sys.executable, "-c", SCRIPT.format(code=0), name="clean")
    node.wait_for_output("marker-0")
    assert False, "the test body failed"


def test_node_exits_badly_on_sigint(ros_process):
    node = ros_process(sys.executable, "-c", SCRIPT.format(code=3), name="bad")
    node.wait_for_output("marker-3")
'''


def test_process_output_is_reported(pytester, ros_isolation):
    pytester.makeconftest('pytest_plugins = ["tests.rosfixtures"]')
    pytester.makepyfile(test_inner=INNER_TESTS)
    result = pytester.runpytest("-p", "no:cacheprovider")
    result.assert_outcomes(passed=1, failed=1, errors=1)
    # The failing test's report carries the output of the process it ran ...
    result.stdout.fnmatch_lines(
        ["*- output of ros_process 'clean' (pid *) (*process-0.log) -*", "marker-0"]
    )
    # ... and a process that does not exit 0 on SIGINT fails the teardown, with its output.
    result.stdout.fnmatch_lines(
        [
            "*ros_process 'bad' (pid *) exited with code 3 after SIGINT",
            "*--- output of *",
            "marker-3",
        ]
    )
