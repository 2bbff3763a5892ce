"""One ``main`` for every node: each stop signal ends a node cleanly, exit codes say why."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest

NODE = Path(__file__).with_name("node_under_test.py")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT])
def test_every_stop_signal_closes_the_node_and_exits_0(
    ros_process, tmp_path: Path, signum: signal.Signals
) -> None:
    marker = tmp_path / "closed"
    node = ros_process(NODE, "--ros-args", "-p", f"marker:={marker}")
    node.wait_for_output("spinning")
    node._signal(signum)
    node.stopped = True
    assert node.popen.wait(10) == 0, node.output()
    assert marker.read_text() == "closed\n"  # close() ran, once


def test_a_bad_parameter_exits_2_with_one_line_naming_it(ros_process) -> None:
    node = ros_process(NODE, "--ros-args", "-p", "rate_hz:=.nan")
    node.stopped = True
    assert node.popen.wait(20) == 2
    lines = [line for line in node.output().splitlines() if line.strip()]
    assert lines[-1] == "node_under_test: parameter 'rate_hz': must be finite, got nan"
    assert "Traceback" not in node.output()


def test_a_failed_close_is_the_exit_code(ros_process, tmp_path: Path) -> None:
    node = ros_process(NODE, "--ros-args", "-p", "close_code:=1", "-p",
                       f"marker:={tmp_path / 'closed'}")  # fmt: skip
    node.wait_for_output("spinning")
    assert node.stop(check=False) == 1
