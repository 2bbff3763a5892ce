"""Pytest plugin for tests that talk to ROS 2: isolation, in-process nodes, node processes.

Loaded for the whole repository by the top-level ``conftest.py``, so tests under ``tests/`` and
``ros_ws/src/*/test`` alike can use its fixtures, and import its helpers::

    from tests.rosfixtures import wait_for, wait_for_publisher, wait_for_subscriber

Fixtures:

- ``ros_isolation`` (session): checks and describes the isolation ``make test`` sets up; skips
  every test that uses ROS when discovery is not limited to localhost (bare ``pytest``).
- ``ros_workspace`` (session): the colcon install space, checked to be sourced; skips the test
  otherwise (bare ``pytest``), fails it under ``make test``.
- ``ros_context``: an rclpy ``Context`` of the test's own, initialised and shut down.
- ``node_factory``: ``node_factory("name", **node_kwargs)`` creates an ``rclpy`` node spun by an
  executor on a background thread; all are destroyed after the test.
- ``ros_process``: ``ros_process(*command)`` starts a node executable or script as a subprocess
  with the test environment (see :class:`RosProcess`); each still running after the test is
  stopped with SIGINT and must exit 0 within a few seconds. On a failure the output of every
  process the test started is attached to the report.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import pytest

from tests import netns

REPO = Path(__file__).resolve().parents[1]
INSTALL = REPO / "ros_ws" / "install"
STOP_TIMEOUT = 5.0  # seconds a process gets to exit after SIGINT
DISCOVERY_TIMEOUT = 10.0  # seconds to wait for DDS discovery on localhost

T = TypeVar("T")


# --- waiting -------------------------------------------------------------------------------


def wait_for(
    predicate: Callable[[], T], timeout: float = 5.0, interval: float = 0.01, what: str = ""
) -> T:
    """Poll ``predicate`` until it returns a truthy value, and return that value.

    Raises ``AssertionError`` naming ``what`` (or the predicate) after ``timeout`` seconds.
    """
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() >= deadline:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what or predicate}")
        time.sleep(interval)


def reliable_qos(depth: int = 1000) -> Any:
    """A reliable keep-last QoS profile of ``depth`` (what the tests publish commands with)."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)


def ros_args(**values: Any) -> list[str]:
    """``--ros-args -p key:=value ...`` for a node's command line (lists as ``[a, b]``,
    booleans as ``true``/``false``)."""
    args = ["--ros-args"]
    for key, value in values.items():
        if isinstance(value, list):
            value = "[" + ", ".join(value) + "]"
        elif isinstance(value, bool):
            value = str(value).lower()
        args += ["-p", f"{key}:={value}"]
    return args


def wait_for_publisher(node: Any, topic: str, timeout: float = DISCOVERY_TIMEOUT, count: int = 1):
    """Wait until ``node`` sees at least ``count`` publishers on ``topic``."""
    return wait_for(
        lambda: node.count_publishers(topic) >= count,
        timeout,
        what=f"{count} publisher(s) on {topic} (seen by {node.get_fully_qualified_name()})",
    )


def wait_for_subscriber(node: Any, topic: str, timeout: float = DISCOVERY_TIMEOUT, count: int = 1):
    """Wait until ``node`` sees at least ``count`` subscribers on ``topic``."""
    return wait_for(
        lambda: node.count_subscribers(topic) >= count,
        timeout,
        what=f"{count} subscriber(s) on {topic} (seen by {node.get_fully_qualified_name()})",
    )


# --- isolation -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Isolation:
    """What keeps this run's DDS traffic to itself."""

    discovery_range: str | None
    domain_id: int
    netns: bool  # in a network namespace of tools/run-tests' own
    interfaces_up: tuple[str, ...]
    run_by_make: bool  # started by tools/run-tests

    @property
    def localhost_only(self) -> bool:
        return self.discovery_range == "LOCALHOST"

    def describe(self) -> str:
        if self.netns:
            where = f"network namespace (up: {', '.join(self.interfaces_up) or 'none'})"
        else:
            where = "no network namespace"
        return (
            f"{where}; ROS_DOMAIN_ID={self.domain_id}; "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={self.discovery_range or '(unset)'}"
        )


def _current_isolation() -> Isolation:
    outer = os.environ.get("GPFRL_TEST_NETNS_OUTER")
    in_netns = outer is not None and os.readlink("/proc/self/ns/net") != outer
    return Isolation(
        discovery_range=os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE"),
        domain_id=int(os.environ.get("ROS_DOMAIN_ID") or 0),
        netns=in_netns,
        interfaces_up=tuple(netns.interfaces_up()),
        run_by_make=os.environ.get("GPFRL_TEST_RUN") == "1",
    )


def _stale_install() -> str | None:
    """A warning when a source file is newer than the last ``make build``, else None."""
    stamp = INSTALL / ".built"
    if not stamp.exists():
        return "ros_ws/install is not built: run `make build` (make test does)"
    built = stamp.stat().st_mtime
    for path in (REPO / "ros_ws" / "src").rglob("*"):
        if (
            path.is_file()
            and "test" not in path.parts
            and "__pycache__" not in path.parts
            and path.stat().st_mtime > built
        ):
            rel = path.relative_to(REPO)
            return f"{rel} is newer than ros_ws/install: run `make build` (make test does)"
    return None


def _workspace_sourced() -> bool:
    return str(INSTALL) in os.environ.get("AMENT_PREFIX_PATH", "")


def pytest_report_header(config: pytest.Config) -> list[str]:
    iso = _current_isolation()
    lines = [f"ros isolation: {iso.describe()}"]
    if not iso.localhost_only:
        lines.append("ros isolation: ROS tests will be SKIPPED: run them with `make test`")
    if not _workspace_sourced():
        lines.append("ros_ws/install is not sourced: its tests will be SKIPPED (use `make test`)")
    stale = _stale_install()
    if stale:
        lines.append(f"WARNING: {stale}")
    return lines


@pytest.fixture(scope="session")
def ros_isolation() -> Isolation:
    """The run's isolation, checked; skips the test when DDS could leave this host."""
    iso = _current_isolation()
    if not iso.localhost_only:
        pytest.skip(
            "ROS tests need ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST so that no DDS traffic "
            "leaves this host: run them with `make test` (or tools/run-tests)"
        )
    if os.environ.get("GPFRL_TEST_NETNS_OUTER"):
        # tools/run-tests says it re-executed us in a namespace: hold it to that.
        assert iso.netns, "tools/run-tests claimed a network namespace, but this is the host's"
        assert iso.interfaces_up == ("lo",), f"interfaces up in the namespace: {iso.interfaces_up}"
    if iso.run_by_make:
        assert 1 <= iso.domain_id <= 100, f"ROS_DOMAIN_ID={iso.domain_id} not set per run"
    print(f"ros isolation: {iso.describe()}")
    return iso


@pytest.fixture(scope="session")
def ros_workspace() -> Path:
    """The colcon install space, which the environment must have sourced."""
    if not _workspace_sourced():
        message = (
            "ros_ws/install is not sourced: run the tests with `make test` "
            "(or `make build && source tools/env.sh` before pytest)"
        )
        if os.environ.get("GPFRL_TEST_RUN") == "1":
            pytest.fail(message)
        pytest.skip(message)
    return INSTALL


# --- in-process nodes ----------------------------------------------------------------------


@pytest.fixture
def ros_context(ros_isolation: Isolation) -> Iterator[Any]:
    """An initialised rclpy ``Context`` of this test's own (no signal handlers installed)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        yield context
    finally:
        context.try_shutdown()


class NodeFactory:
    """Creates nodes in one context and spins them on a background executor thread."""

    def __init__(self, context: Any) -> None:
        from rclpy.executors import SingleThreadedExecutor

        self.context = context
        self.executor = SingleThreadedExecutor(context=context)
        self.nodes: list[Any] = []
        self._stop = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._spin, name="ros-executor", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            while not self._stop.is_set() and self.context.ok():
                self.executor.spin_once(timeout_sec=0.05)
        except BaseException as error:  # reported by close(), in the test's thread
            self._error = error

    def __call__(self, name: str, **kwargs: Any) -> Any:
        from rclpy.node import Node

        node = Node(name, context=self.context, **kwargs)
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=STOP_TIMEOUT)
        self.executor.shutdown(timeout_sec=STOP_TIMEOUT)
        for node in self.nodes:
            node.destroy_node()
        assert not self._thread.is_alive(), "the executor thread did not stop"
        if self._error is not None:
            raise AssertionError("a callback raised in the executor thread") from self._error


@pytest.fixture
def node_factory(ros_context: Any) -> Iterator[NodeFactory]:
    factory = NodeFactory(ros_context)
    try:
        yield factory
    finally:
        factory.close()


# --- node processes ------------------------------------------------------------------------


class RosProcess:
    """A command run as a subprocess, its stdout and stderr captured to one file.

    It runs in a session of its own (SIGINT from a terminal reaches the test run only), with
    the test's environment plus ``env`` and unbuffered Python output.
    """

    def __init__(
        self, command: list[str], log_path: Path, env: dict[str, str] | None, label: str
    ) -> None:
        self.command = command
        self.log_path = log_path
        self.stopped = False
        with log_path.open("wb") as log:
            self.popen = subprocess.Popen(
                command,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                env={**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})},
                start_new_session=True,
            )
        self.name = f"ros_process {label!r} (pid {self.popen.pid})"

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def running(self) -> bool:
        return self.popen.poll() is None

    def output(self) -> str:
        """Everything the process wrote so far."""
        return self.log_path.read_text(errors="replace")

    def wait_for_output(self, text: str, timeout: float = DISCOVERY_TIMEOUT) -> str:
        """Wait until ``text`` appears in the output; fails early if the process exits."""

        def seen() -> bool:
            if text in self.output():
                return True
            assert self.running(), self._report(f"exited with {self.returncode} before {text!r}")
            return False

        wait_for(seen, timeout, what=f"{text!r} in the output of {self.name}")
        return self.output()

    def stop(self, timeout: float = STOP_TIMEOUT, check: bool = True) -> int:
        """Send SIGINT, wait up to ``timeout`` s and return the exit code.

        A process that does not exit by then is killed and fails the test; with ``check`` an
        exit code other than 0 fails it too. Either failure message holds the output.
        """
        self.stopped = True
        self._signal(signal.SIGINT)
        try:
            code = self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self._signal(signal.SIGKILL)
            self.popen.wait()
            raise AssertionError(
                self._report(f"did not exit within {timeout:g} s of SIGINT: killed")
            ) from None
        if check and code != 0:
            raise AssertionError(self._report(f"exited with code {code} after SIGINT"))
        return code

    def _signal(self, signum: int) -> None:
        """Signal the process's group (its children too), unless it has exited."""
        if self.running():
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.pid, signum)

    def _report(self, what: str) -> str:
        return (
            f"{self.name} {what}\n--- output of {self.name} ({self.log_path}) ---\n{self.output()}"
        )


_PROCESSES = pytest.StashKey[list[RosProcess]]()


@pytest.fixture
def ros_process(
    request: pytest.FixtureRequest, tmp_path: Path, ros_isolation: Isolation
) -> Iterator[Callable[..., RosProcess]]:
    """``ros_process(*command, env=None, name="")`` starts and returns a :class:`RosProcess`.

    ``command`` is an executable with its arguments; a ``.py`` file as the first word runs with
    this interpreter. Processes not stopped by the test are stopped at teardown and must exit 0.
    """
    processes = request.node.stash.setdefault(_PROCESSES, [])

    def start(
        *command: str | Path, env: dict[str, str] | None = None, name: str = ""
    ) -> RosProcess:
        argv = [str(word) for word in command]
        label = name or Path(argv[0]).name
        if argv[0].endswith(".py"):
            argv.insert(0, sys.executable)
        process = RosProcess(argv, tmp_path / f"process-{len(processes)}.log", env, label)
        processes.append(process)
        return process

    yield start

    errors = []
    for process in processes:
        if not process.stopped:
            try:
                process.stop()
            except AssertionError as error:
                errors.append(str(error))
    if errors:
        pytest.fail("\n\n".join(errors), pytrace=False)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]):
    report = yield
    # A failure in teardown that stop() raised carries the output already.
    if report.failed and call.when != "teardown":
        for process in item.stash.get(_PROCESSES, []):
            report.sections.append(
                (f"output of {process.name} ({process.log_path})", process.output())
            )
    return report
