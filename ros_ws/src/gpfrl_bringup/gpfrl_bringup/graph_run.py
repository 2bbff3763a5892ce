"""A graph of :mod:`gpfrl_bringup.graphs` as processes: what ``make demo`` and ``make robot``
share.

Each node is started as ``ros2 run`` would start it (:func:`command`: its installed parameter
file, then a file of the graph's parameters), its output in ``logs/<node>.log``; the last node
of the graph (the one that starts the run: the driver's first reading, the plant's first state)
only once every topic of the others is watched by the caller's :class:`Monitor` and recorded.
:meth:`GraphRun.stop` stops them in the reverse order, the recorder last (it records the
others' last words), each with SIGINT, so that policies and recordings are finished.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import get_package_prefix, get_package_share_directory

from gpfrl_bringup.graphs import NodeSpec

RECORDER = "mcap_recorder"
READY_TIMEOUT = 60.0  # s for the others' topics to be watched and recorded


def executable(package: str, name: str) -> str:
    """The installed executable ``name`` of ``package`` (where ``ros2 run`` looks)."""
    path = Path(get_package_prefix(package)) / "lib" / package / name
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: build the workspace (make build)")
    return str(path)


def command(spec: NodeSpec, params_dir: Path) -> list[str]:
    """What ``ros2 run`` / ``ros2 launch`` start for ``spec``: the executable with its installed
    parameter file, then a file of the graph's parameters (``params_dir/<node>.yaml``: YAML keeps
    each value's type, "" and "true" included), then the remappings."""
    shipped = Path(get_package_share_directory(spec.package)) / "config" / f"{spec.param_file}.yaml"
    own = params_dir / f"{spec.name}.yaml"
    own.write_text(yaml.safe_dump({"/**": {"ros__parameters": dict(spec.parameters)}}))
    remaps = [w for a, b in spec.remappings for w in ("-r", f"{a}:={b}")]
    return [executable(spec.package, spec.executable), "--ros-args", "--params-file",
            str(shipped), "--params-file", str(own), *remaps]  # fmt: skip


def start(command: list[str], log: Path, env: dict[str, str]) -> subprocess.Popen[bytes]:
    with log.open("wb") as f:
        return subprocess.Popen(command, stdout=f, stderr=subprocess.STDOUT, env=env,
                                stdin=subprocess.DEVNULL, start_new_session=True)  # fmt: skip


def stop(proc: subprocess.Popen[bytes], name: str, timeout: float = 10.0,
         who: str = "khepera_demo") -> int:  # fmt: skip
    """SIGINT, then SIGKILL after ``timeout``; returns the exit code."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            print(f"{who}: {name} did not stop in {timeout:g} s: killed", file=sys.stderr)
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode


#: diagnostic_msgs/DiagnosticStatus levels by name
LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


def driver_status(msg: Any) -> tuple[str, str, dict[str, str]] | None:
    """The khepera_driver's status in a diagnostic_msgs/DiagnosticArray: (level, message,
    values), or None when the array holds none."""
    for status in msg.status:
        if status.name.startswith("khepera_driver"):
            level = status.level[0] if isinstance(status.level, bytes) else status.level
            values = {kv.key: kv.value for kv in status.values}
            return LEVELS.get(level, str(level)), status.message, values
    return None


class Monitor:
    """The runner's own node: ``subscribe`` gives it its subscriptions, served on a thread as
    fast as they come; :meth:`watch` only looks at what they gathered."""

    def __init__(self, subscribe: Callable[[Any], None], name: str = "khepera_demo_monitor"
                 ) -> None:  # fmt: skip
        import rclpy

        from gpfrl_ros import spin_until

        rclpy.init(args=[])
        self.node = rclpy.create_node(name)
        subscribe(self.node)
        self._closing = threading.Event()
        self._spinner = threading.Thread(target=spin_until, args=(self.node, self._closing),
                                         daemon=True)  # fmt: skip
        self._spinner.start()

    def watched(self, publisher: str, recorded: bool, unrecorded: tuple[str, ...] = ()) -> bool:
        """Whether every topic the node ``publisher`` publishes has its subscribers: the
        recorder (if ``recorded``, and the topic not ``unrecorded``) and this node (for the
        topics it watches, whose publisher it has seen too)."""
        from rclpy.node import NodeNameNonExistentError

        try:
            topics = self.node.get_publisher_names_and_types_by_node(publisher, "/")
        except NodeNameNonExistentError:
            return False
        mine = {s.topic_name for s in self.node.subscriptions}
        names = [t for t, _ in topics if t not in ("/rosout", "/parameter_events")]
        return bool(names) and all(
            self.node.count_subscribers(t) >= int(recorded and t not in unrecorded) + (t in mine)
            and (t not in mine or self.node.count_publishers(t) >= 1)
            for t in names
        )

    def watch(
        self,
        done: Callable[[], bool],
        progress: Callable[[], str],
        stop_event: threading.Event,
        procs: dict[str, subprocess.Popen[bytes]],
        who: str = "khepera_demo",
    ) -> None:
        """Until ``done()``, a stop or a node's exit, with a progress line."""
        t0 = time.monotonic()
        while not stop_event.is_set() and not done():
            time.sleep(0.5)
            dead = [n for n, p in procs.items() if p.poll() is not None]
            if dead:
                print(f"\n{who}: {', '.join(dead)} exited early", file=sys.stderr)
                break
            sys.stdout.write(f"\r  {progress()} ({time.monotonic() - t0:.0f} s)".ljust(72))
            sys.stdout.flush()
        print()

    def close(self) -> None:
        import rclpy

        self._closing.set()
        self._spinner.join()  # (the callback it serves ends first, then its executor)
        self.node.destroy_node()
        rclpy.try_shutdown()


class GraphRun:
    """The processes of one graph's nodes, started under ``out`` (``logs/``, ``params/``)."""

    def __init__(self, nodes: tuple[NodeSpec, ...], out: Path, who: str = "khepera_demo"
                 ) -> None:  # fmt: skip
        self.nodes = nodes
        self.who = who
        self.logs, params_dir = out / "logs", out / "params"
        self.logs.mkdir(parents=True, exist_ok=True)
        params_dir.mkdir(exist_ok=True)
        self.commands = {n.name: command(n, params_dir) for n in nodes}
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        self.procs: dict[str, subprocess.Popen[bytes]] = {}

    def log(self, name: str) -> Path:
        return self.logs / f"{name}.log"

    def start(self, monitor: Monitor, recorded: bool,
              before: Callable[[str], None] | None = None,
              unrecorded: tuple[str, ...] = ()) -> None:  # fmt: skip
        """Start the nodes in the graph's order (``before(name)`` first, if given), the last
        once every topic of the others is watched and recorded (but ``unrecorded``;
        RuntimeError after :data:`READY_TIMEOUT` s, or when one of them exited)."""
        for spec in self.nodes:
            name = spec.name
            if before is not None:
                before(name)
            if spec is self.nodes[-1]:
                deadline = time.monotonic() + READY_TIMEOUT
                others = [n for n in self.procs if n != RECORDER]
                while not all(monitor.watched(n, recorded, unrecorded) for n in others):
                    dead = [n for n in self.procs if self.procs[n].poll() is not None]
                    if time.monotonic() > deadline or dead:
                        why = f"{', '.join(dead)} exited (see {self.logs})" if dead else (
                            f"not all watched and recorded in {READY_TIMEOUT:g} s")  # fmt: skip
                        raise RuntimeError(f"the topics of {', '.join(others)}: {why}")
                    time.sleep(0.1)
            self.procs[name] = start(self.commands[name], self.log(name), self.env)

    def stop(self) -> int:
        """Stop every node, the reverse of the start, the recorder last; 1 if one of them
        exited with an error (said, with its log), else 0."""
        code = 0
        order = [n for n in reversed(self.procs) if n != RECORDER] + [RECORDER]
        for name in order:
            if name in self.procs:
                rc = stop(self.procs[name], name, who=self.who)
                if rc not in (0, -signal.SIGINT):
                    print(f"{self.who}: {name} exited with {rc} (see {self.log(name)})",
                          file=sys.stderr)  # fmt: skip
                    code = 1
        return code
