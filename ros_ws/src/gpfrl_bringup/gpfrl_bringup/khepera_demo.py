"""The main job: a whole graph of :mod:`gpfrl_bringup.graphs` in one command, learning.

``python -m gpfrl_bringup.khepera_demo`` (what ``make demo`` runs, inside ``tools/isolated``)
starts the nodes of a graph, each with its parameter file and the graph's parameters (the
commands ``ros2 run`` would run; the last one, which starts the run, once every topic of the
others is watched and recorded), watches the run with a progress line, stops everything
(SIGINT, so the policy and the recording are finished) and leaves under ``--out`` (default
``runs/<task>-<time>``) ``recording/*.mcap`` (the topics of the run), ``policy.npz`` (the
learned policy), ``params/`` and ``logs/`` (each node's parameters and output), a PNG and
``summary.json`` (the figures below and the parameters).

``--task khepera`` (the default): the simulated Khepera graph (``khepera_sim.launch.py``): the
simulated Khepera III (``khepera_sim``, serial over a pseudo-terminal, advancing one control
period per sensor request), the real driver (``khepera_driver`` on the simulator's port, in
lock-step with the learner, so that a run depends on its seed only), the learning node
(``gpfrl_node``) and the recorder (``mcap_record``), for ``--minutes`` simulated minutes of the
ground truth (``sim/pose``, ``sim/collisions``). ``khepera_demo.png``: collisions per simulated
minute and the reward over time. ``summary.json``: ``sim_seconds``,
``collisions_first_minute``, ``collisions_last_minute``, ``collisions_per_minute``,
``distance_m``, ``forward_m`` (distance along the heading: rocking back and forth makes none),
``distance_per_minute``: from the recording, in the order the messages were published
(``figures_from``; from the live monitor with ``--no-record``, which on a loaded machine may
lose a pose).

``--task cartpole`` / ``--task dc_motor``: the plant graph (``plant.launch.py``): the plant in
lock-step with the learner and the recorder, until a trial lasts ``--balance`` learning steps
(learned) or ``--max-steps`` steps have passed. ``<task>_demo.png``: the
steps of each trial (and for the motor the angle and the reference over the last levels).
``summary.json``: ``steps``, ``trials``, ``trial_steps``, ``learned``, ``trials_to_learn`` (the
first trial that lasted ``balance_steps``, counted; a few more may follow while the graph
stops). The motor runs the DC-motor benchmark's protocol (``gpfrl_core.performance``: levels
of ``--segment`` s, a failure resets the plant and retries the level) with the task file
``--task-file`` until the first level and ``--inversions`` inversions are held (or
``--max-steps``), and ``summary.json`` adds the benchmark's figures of the run
(``performance.step_figures``: ``trials_to_learn``, ``trials_used``, ``inversion_failures``,
``completed``, ``steady_state_error_deg`` (mean |e| from ``--settle`` s into each inversion),
``overshoot_deg``, ...), replayed from the recorded ``dc_motor/state`` and
``dc_motor/reference`` through the task's equations: what ``benchmarks/dc_motor.py`` computes
for the same task file, schedule and seed.
"""

from __future__ import annotations

import argparse
import bisect
import itertools
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import get_package_prefix, get_package_share_directory

from gpfrl_bringup import graphs
from gpfrl_bringup.graphs import NodeSpec

TASKS = ("khepera", *graphs.PLANTS)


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


#: what the Khepera demo watches: topic -> (message type, the Watch method that takes it)
WATCHED = {"/sim/pose": ("geometry_msgs/msg/PoseStamped", "pose"),
           "/sim/collisions": ("std_msgs/msg/UInt32", "collided"),
           "/gpfrl/reward": ("std_msgs/msg/Float64MultiArray", "reward")}  # fmt: skip


@dataclass
class Watch:
    """What the monitor gathers (thread-safe enough: written by one executor thread)."""

    sim_time: float = 0.0
    collisions: int = 0
    poses: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, x, y, yaw
    collision_times: list[float] = field(default_factory=list)
    rewards: list[tuple[float, float]] = field(default_factory=list)  # t, mean over agents

    def pose(self, msg: Any) -> None:
        """``sim/pose`` (geometry_msgs/PoseStamped): the ground truth and its time."""
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        q = msg.pose.orientation
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        self.sim_time = t
        self.poses.append((t, msg.pose.position.x, msg.pose.position.y, yaw))

    def collided(self, msg: Any) -> None:
        """``sim/collisions`` (std_msgs/UInt32, a running count), at the last pose's time."""
        for _ in range(int(msg.data) - self.collisions):
            self.collision_times.append(self.sim_time)
        self.collisions = int(msg.data)

    def reward(self, msg: Any) -> None:
        """``gpfrl/reward`` (std_msgs/Float64MultiArray, one per agent)."""
        if msg.data:
            self.rewards.append((self.sim_time, sum(msg.data) / len(msg.data)))

    @classmethod
    def from_recording(cls, folder: Path) -> Watch:
        """The same from a recording, in the order the messages were published (their source
        timestamps): what a monitor would have seen had it lost nothing."""
        from rclpy.serialization import deserialize_message

        from gpfrl_bringup.mcap_io import read_messages, recording_files
        from gpfrl_bringup.recorder import message_class

        w = cls()
        messages = []
        for path in recording_files(folder):
            with path.open("rb") as f:
                for channel, _, m in read_messages(f):
                    if channel.topic in WATCHED:
                        messages.append((m.publish_time, channel.topic, m.data))
        for _, topic, data in sorted(messages, key=lambda x: x[0]):
            kind, method = WATCHED[topic]
            getattr(w, method)(deserialize_message(data, message_class(kind)))
        return w


def start(command: list[str], log: Path, env: dict[str, str]) -> subprocess.Popen[bytes]:
    with log.open("wb") as f:
        return subprocess.Popen(command, stdout=f, stderr=subprocess.STDOUT, env=env,
                                stdin=subprocess.DEVNULL, start_new_session=True)  # fmt: skip


def stop(proc: subprocess.Popen[bytes], name: str, timeout: float = 10.0) -> int:
    """SIGINT, then SIGKILL after ``timeout``; returns the exit code."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            print(f"khepera_demo: {name} did not stop in {timeout:g} s: killed", file=sys.stderr)
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode


def summarise(w: Watch, minutes: float) -> dict[str, Any]:
    """Collisions per simulated minute, distance and forward progress from the ground truth,
    over the first ``minutes`` (the simulation runs on for a moment while the graph stops)."""
    horizon = min(w.sim_time, minutes * 60.0)
    n_min = max(1, int(horizon / 60.0 + 1e-9))  # whole minutes; a last fraction joins the last
    per_minute = [0] * n_min
    collision_times = [t for t in w.collision_times if t <= horizon]
    for t in collision_times:
        per_minute[min(int(t // 60.0), n_min - 1)] += 1
    distance = forward = 0.0
    dist_minute = [0.0] * n_min
    poses = [p for p in w.poses if p[0] <= horizon]
    for (t0, x0, y0, yaw0), (_, x1, y1, _) in itertools.pairwise(poses):
        dx, dy = x1 - x0, y1 - y0
        step = math.hypot(dx, dy)
        distance += step
        forward += dx * math.cos(yaw0) + dy * math.sin(yaw0)
        dist_minute[min(int(t0 // 60.0), n_min - 1)] += step
    return {
        "sim_seconds": round(horizon, 3),
        "minutes_asked": minutes,
        "collisions_first_minute": per_minute[0],
        "collisions_last_minute": per_minute[-1],
        "collisions_per_minute": per_minute,
        "collisions_total": len(collision_times),
        "distance_m": round(distance, 3),
        "forward_m": round(forward, 3),
        "distance_per_minute": [round(d, 3) for d in dist_minute],
    }


def plot(w: Watch, summary: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 5.5))
    per = summary["collisions_per_minute"]
    a.bar(range(1, len(per) + 1), per, color="tab:red")
    a.set_xlabel("simulated minute")
    a.set_ylabel("collisions")
    a.set_title(f"Khepera III in the simulator: {summary['distance_m']:.1f} m travelled, "
                f"{summary['forward_m']:.1f} m forward")  # fmt: skip
    if w.rewards:
        t = [r[0] for r in w.rewards]
        r = [r[1] for r in w.rewards]
        k = max(1, len(r) // 200)
        smooth = [sum(r[i : i + k]) / len(r[i : i + k]) for i in range(0, len(r), k)]
        b.plot(t, r, color="tab:gray", lw=0.5, alpha=0.5, label="reward (mean over agents)")
        b.plot(t[::k][: len(smooth)], smooth, color="tab:blue", label=f"mean of {k} steps")
        b.legend(fontsize=8)
    b.set_xlabel("simulated time (s)")
    b.set_ylabel("reward")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@dataclass
class PlantWatch:
    """Learning steps and trials of a plant run, from ``gpfrl/step`` and ``gpfrl/trial``.

    Each message keeps its source timestamp: the learner publishes both, so those order them
    as it published them (the monitor's callbacks for two topics may run in another order)."""

    steps: list[tuple[int, int]] = field(default_factory=list)  # (source time, step)
    trials: dict[int, int] = field(default_factory=dict)  # trial number -> its source time

    @property
    def step(self) -> int:
        return self.steps[-1][1] if self.steps else 0

    @property
    def trial_steps(self) -> list[int]:
        """The steps of each trial (the last one still running); trial k begins after the last
        step published before its number."""
        steps, trials = list(self.steps), dict(self.trials)  # (the monitor thread adds more)
        stamps = [t for t, _ in steps]
        starts = [0]
        for number in range(1, max(trials, default=0) + 1):
            if number in trials:
                i = bisect.bisect_left(stamps, trials[number])
                starts.append(steps[i - 1][1] if i else 0)
            else:  # its message lost: it starts with the one before (which then lasts 0)
                starts.append(starts[-1])
        last = steps[-1][1] if steps else 0
        ends = [*starts[1:], max(last, starts[-1])]
        return [b - a for a, b in zip(starts, ends, strict=True)]


def plant_summary(w: PlantWatch, balance: int) -> dict[str, Any]:
    lengths = w.trial_steps
    learned = [i for i, n in enumerate(lengths, 1) if n >= balance]
    return {
        "steps": w.step,
        "trials": len(lengths),
        "trial_steps": lengths,
        "balance_steps": balance,
        "learned": bool(learned),
        "trials_to_learn": learned[0] if learned else None,
    }


def load_settings(task_file: str) -> Any:
    """The DC-motor task's settings of ``task_file`` (empty: the shipped one)."""
    from gpfrl_core.tasks import load_task_file, task_file_path

    return load_task_file(task_file or task_file_path("dc_motor")).settings


def motor_figures(recording: Path, task_file: str, schedule: Any,
                  inversions: int) -> dict[str, Any]:  # fmt: skip
    """The DC-motor benchmark's figures of the recorded run (``performance.step_figures``, as
    ``benchmarks/dc_motor.py`` computes them for one test): the recorded states
    (``dc_motor/state``), each with its reference (``dc_motor/reference``, published just
    before it), replayed through the task's equations (``task_file``'s settings; empty: the
    shipped one) and ``schedule`` (``performance.Schedule``) over 1 + ``inversions`` levels.
    A trial that does not start at rest (the plant not reset after a failure) is an error."""
    import numpy as np
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    from gpfrl_bringup.mcap_io import read_messages, recording_files
    from gpfrl_core import performance

    messages = []  # (publish time, 0 reference / 1 state, message): the plant's order
    for path in recording_files(recording):
        with path.open("rb") as f:
            for channel, _, message in read_messages(f):
                if channel.topic == "/dc_motor/reference":
                    ref = deserialize_message(message.data, Float64)
                    messages.append((message.publish_time, 0, ref.data))
                elif channel.topic == "/dc_motor/state":
                    s = deserialize_message(message.data, JointState)
                    stamp = s.header.stamp.sec + s.header.stamp.nanosec * 1e-9
                    state = (stamp, s.position[0], s.velocity[0])
                    messages.append((message.publish_time, 1, state))
    messages.sort(key=lambda m: (m[0], m[1]))
    rows = []  # time, reference (rad), angle (rad), speed (rad/s)
    ref: float | None = None
    for _, kind, value in messages:
        if kind == 0:
            ref = value
        elif ref is not None:
            rows.append((value[0], ref, value[1], value[2]))
    data = np.array(rows, dtype=np.float64).reshape(-1, 4)
    if not rows:
        raise RuntimeError("dc_motor: the recording holds no state")
    gaps = np.diff(data[:, 0]) > 1.5 * load_settings(task_file).period  # one period, or 0 (reset)
    if np.any(gaps):
        raise RuntimeError(f"dc_motor: the recording lost states at {np.count_nonzero(gaps)} "
                           "places (the recorder fell behind): no figures")  # fmt: skip
    settings = load_settings(task_file)
    records = np.zeros((inversions + 1, len(performance.SEG_COLUMNS)))
    trials_at = np.zeros(inversions + 1, dtype=np.int64)
    starts = np.zeros(data.shape[0], dtype=np.bool_)
    trials = performance.replay_schedule(
        data[:, 1].copy(), data[:, 2].copy(), data[:, 3].copy(), settings.params(),
        schedule.samples(settings.period), schedule.settle, records, trials_at, starts)  # fmt: skip
    starts[0] = False  # (the first trial starts where the plant started)
    if np.any(data[starts, 2:] != 0.0):
        raise RuntimeError("dc_motor: a trial of the recording does not start at rest: the plant "
                           "was not reset after a failure")  # fmt: skip
    samples = [(t, math.degrees(a), math.degrees(r)) for t, r, a, _ in rows]
    return {**performance.step_figures(records, trials_at, trials),
            "segment_s": schedule.segment, "settle_s": schedule.settle,
            "_samples": samples}  # fmt: skip


#: Not recorded in the DC-motor demo: three messages per learning step that the figures do not
#: need, so that the recorder keeps up with the lock-step (a state it misses has no figures).
MOTOR_UNRECORDED = ["/gpfrl/probabilities", "/gpfrl/internal_reinforcement", "/gpfrl/reward"]
#: The recorder's queue per topic in the DC-motor demo: deep enough that the lock-step, which
#: does not wait for the recorder, never overflows it (an overflowing reader drops states).
MOTOR_QUEUE = 200_000


def motor_nodes(nodes: tuple[NodeSpec, ...], task_file: str,
                segment: float) -> tuple[NodeSpec, ...]:  # fmt: skip
    """The DC-motor plant graph with the learner's task file, the plant's segment length (its
    run starting once the learner and the recorder, if any, subscribe) and the recorder without
    the learning state's per-step topics, with a deep queue."""
    recorder = any(n.name == "mcap_recorder" for n in nodes)
    extra: dict[str, dict[str, Any]] = {
        "gpfrl_node": {"task_file": task_file},
        "dc_motor_sim": {"reference_period": segment, "start_subscribers": 1 + recorder},
        "mcap_recorder": {"exclude": MOTOR_UNRECORDED, "queue_depth": MOTOR_QUEUE}}  # fmt: skip
    return tuple(replace(n, parameters={**n.parameters, **extra.get(n.name, {})}) for n in nodes)


def plot_plant(task: str, summary: dict[str, Any], samples: list[Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = 2 if samples else 1
    fig, axes = plt.subplots(rows, 1, figsize=(7, 2.8 * rows + 0.5), squeeze=False)
    a = axes[0][0]
    lengths = summary["trial_steps"]
    a.bar(range(1, len(lengths) + 1), lengths, color="tab:blue")
    a.axhline(summary["balance_steps"], color="tab:green", ls="--", lw=1, label="learned")
    a.set_xlabel("trial")
    a.set_ylabel("learning steps")
    a.set_yscale("log")
    a.legend(fontsize=8, loc="upper left")
    a.set_title(f"{task} over topics: {summary['trials']} trials, {summary['steps']} steps")
    if samples:
        b = axes[1][0]
        t0 = samples[-1][0] - 6.0  # the last few levels
        tail = [s for s in samples if s[0] >= t0]
        b.plot([s[0] for s in tail], [s[2] for s in tail], color="tab:gray", label="reference")
        b.plot([s[0] for s in tail], [s[1] for s in tail], color="tab:red", label="angle")
        b.set_xlabel("plant time (s)")
        b.set_ylabel("deg")
        b.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


class Monitor:
    """The demo's own node: ``subscribe`` gives it its subscriptions, served on a thread as
    fast as they come; :meth:`watch` only looks at what they gathered."""

    def __init__(self, subscribe: Callable[[Any], None]) -> None:
        import rclpy

        from gpfrl_ros import spin_until

        rclpy.init(args=[])
        self.node = rclpy.create_node("khepera_demo_monitor")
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
    ) -> None:
        """Until ``done()``, a stop or a node's exit, with a progress line."""
        t0 = time.monotonic()
        while not stop_event.is_set() and not done():
            time.sleep(0.5)
            dead = [n for n, p in procs.items() if p.poll() is not None]
            if dead:
                print(f"\nkhepera_demo: {', '.join(dead)} exited early", file=sys.stderr)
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


def khepera_subscriptions(w: Watch) -> Callable[[Any], None]:
    """The ground truth of the simulator and the learner's reward, into ``w``."""

    def subscribe(node: Any) -> None:
        from geometry_msgs.msg import PoseStamped
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float64MultiArray, UInt32

        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
        node.create_subscription(PoseStamped, "sim/pose", w.pose, 1000)
        node.create_subscription(UInt32, "sim/collisions", w.collided, latched)
        node.create_subscription(Float64MultiArray, "gpfrl/reward", w.reward, 1000)

    return subscribe


def plant_subscriptions(w: PlantWatch) -> Callable[[Any], None]:
    """The learner's step and trial counters, into ``w``."""

    def subscribe(node: Any) -> None:
        from std_msgs.msg import UInt64

        def on_step(msg: UInt64, info: dict[str, Any]) -> None:
            w.steps.append((info["source_timestamp"], int(msg.data)))

        def on_trial(msg: UInt64, info: dict[str, Any]) -> None:
            w.trials[int(msg.data)] = info["source_timestamp"]

        node.create_subscription(UInt64, "gpfrl/step", on_step, 1000)
        node.create_subscription(UInt64, "gpfrl/trial", on_trial, 1000)

    return subscribe


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="khepera_demo", description=__doc__.splitlines()[0])
    p.add_argument(
        "--task",
        choices=TASKS,
        default="khepera",
        help="khepera (the simulated robot), cartpole or dc_motor (khepera)",
    )
    p.add_argument("--seed", type=int, default=0, help="simulator and learner seed (0)")
    p.add_argument("--out", type=Path, default=None, help="results folder (runs/<task>-<time>)")
    p.add_argument("--no-record", action="store_true", help="do not record to MCAP")
    k = p.add_argument_group("khepera")
    k.add_argument("--minutes", type=float, default=5.0, help="simulated minutes (5)")
    k.add_argument("--world", default="arena", help="world name or file (arena)")
    k.add_argument("--task-file", default="",
                   help="task file of the learner (khepera, dc_motor; the shipped one)")
    k.add_argument(
        "--rate",
        type=float,
        default=100.0,
        help="driver cycles per wall second; each advances 50 simulated ms (100)",
    )
    plant = p.add_argument_group("cartpole, dc_motor")
    plant.add_argument(
        "--balance",
        type=int,
        default=0,
        help="learned: a trial of this many "
        "steps (cartpole 10000; dc_motor 15000, one reference level)",
    )
    plant.add_argument(
        "--max-steps",
        type=int,
        default=0,
        help="stop after this many learning steps (cartpole 100000; dc_motor 60000)",
    )
    motor = p.add_argument_group("dc_motor (the schedule of benchmarks/dc_motor.py)")
    motor.add_argument("--inversions", type=int, default=10,
                       help="stop when the first level and this many inversions are held (10)")
    motor.add_argument("--segment", type=float, default=1.5, help="seconds per level (1.5)")
    motor.add_argument("--settle", type=float, default=1.0,
                       help="seconds into a level where the steady state begins (1.0)")
    args = p.parse_args(argv)  # fmt: skip
    if args.minutes <= 0 or args.rate <= 0 or min(args.balance, args.max_steps) < 0:
        p.error("--minutes and --rate must be > 0, --balance and --max-steps >= 0")
    if args.inversions < 0 or not 0.0 <= args.settle < args.segment:
        p.error("--inversions must be >= 0 and --settle in [0, --segment)")
    if args.task == "dc_motor" and not args.balance:  # one level's samples
        from gpfrl_core.performance import Schedule

        period = load_settings(args.task_file).period
        args.balance = Schedule(args.segment, args.settle).samples(period)
    if args.task != "khepera":
        args.balance = args.balance or {"cartpole": 10_000}[args.task]
        args.max_steps = args.max_steps or {"cartpole": 100_000, "dc_motor": 1_000_000}[args.task]
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    out = args.out or Path("runs") / time.strftime(f"{args.task}-%Y%m%d-%H%M%S")
    out.mkdir(parents=True, exist_ok=True)
    link = out.resolve() / "khepera3.pty"
    policy = out.resolve() / "policy.npz"
    if policy.exists():
        policy.unlink()  # a demo learns from scratch
    record = {"record": not args.no_record, "output": str(out.resolve() / "recording")}
    if args.task == "khepera":
        nodes = graphs.khepera_sim().resolve(
            world=args.world, port_link=str(link), seed=args.seed, rate_hz=args.rate,
            policy_file=str(policy), task_file=args.task_file, **record)  # fmt: skip
        params = {"minutes": args.minutes, "world": args.world, "seed": args.seed,
                  "task_file": args.task_file or "(shipped)", "driver_rate_hz": args.rate,
                  "control_period_s": 0.05, "out": str(out)}  # fmt: skip
    else:
        nodes = graphs.plant().resolve(plant=args.task, policy_file=str(policy), seed=args.seed,
                                       **record)  # fmt: skip
        params = {"task": args.task, "seed": args.seed, "balance_steps": args.balance,
                  "max_steps": args.max_steps, "out": str(out)}  # fmt: skip
        if args.task == "dc_motor":
            nodes = motor_nodes(nodes, args.task_file, args.segment)
            params.update(task_file=args.task_file or "(shipped)", inversions=args.inversions,
                          segment_s=args.segment, settle_s=args.settle)  # fmt: skip
    print("khepera_demo: " + ", ".join(f"{k}={v}" for k, v in params.items()), flush=True)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    logs, params_dir = out / "logs", out / "params"
    logs.mkdir(exist_ok=True)
    params_dir.mkdir(exist_ok=True)
    commands = {n.name: command(n, params_dir) for n in nodes}
    procs: dict[str, subprocess.Popen[bytes]] = {}
    watch, plant_watch = Watch(), PlantWatch()
    stop_event = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop_event.set())
    code = 0
    monitor: Monitor | None = None
    pw = plant_watch
    try:
        khepera = args.task == "khepera"
        monitor = Monitor(khepera_subscriptions(watch) if khepera else plant_subscriptions(pw))
        for spec in nodes:  # in the graph's order
            name = spec.name
            if name == "khepera_driver":  # once the simulator is up (its kernels compiled)
                deadline = time.monotonic() + 60.0
                while not link.exists():
                    if time.monotonic() > deadline or procs["khepera_sim"].poll() is not None:
                        log = logs / "khepera_sim.log"
                        raise RuntimeError(f"khepera_sim did not open its port: see {log}")
                    time.sleep(0.1)
            if spec is nodes[-1]:
                # the last node starts the run (the driver's first reading, the plant's first
                # state): first every topic of the others watched and recorded
                deadline = time.monotonic() + 60.0
                others = [n for n in procs if n != "mcap_recorder"]
                skip = tuple(MOTOR_UNRECORDED) if args.task == "dc_motor" else ()
                while not all(monitor.watched(n, not args.no_record, skip) for n in others):
                    dead = [n for n in procs if procs[n].poll() is not None]
                    if time.monotonic() > deadline or dead:
                        raise RuntimeError(f"the topics of {', '.join(others)} were not all "
                                           "watched and recorded in 60 s")  # fmt: skip
                    time.sleep(0.1)
            procs[name] = start(commands[name], logs / f"{name}.log", env)
        if khepera:
            goal = args.minutes * 60.0
            monitor.watch(lambda: watch.sim_time >= goal,
                          lambda: f"simulated {watch.sim_time:6.1f}/{goal:.0f} s, "
                          f"{watch.collisions} collisions", stop_event, procs)  # fmt: skip
        elif args.task == "dc_motor":  # every level held: whole levels per trial, summed
            monitor.watch(lambda: pw.step >= args.max_steps or sum(
                n // args.balance for n in pw.trial_steps) > args.inversions,
                          lambda: f"step {pw.step}/{args.max_steps}, trial {len(pw.trials) + 1}",
                          stop_event, procs)  # fmt: skip
        else:
            monitor.watch(lambda: pw.step >= args.max_steps or max(pw.trial_steps) >= args.balance,
                          lambda: f"step {pw.step}/{args.max_steps}, trial {len(pw.trials) + 1}",
                          stop_event, procs)  # fmt: skip
    except KeyboardInterrupt:
        print("\nkhepera_demo: interrupted; stopping the graph", file=sys.stderr)
    except (RuntimeError, FileNotFoundError) as exc:
        print(f"khepera_demo: {exc}", file=sys.stderr)
        code = 1
    finally:  # the reverse of the start, the recorder last (it records the others' last words)
        if monitor is not None:
            monitor.close()
        order = [n for n in reversed(procs) if n != "mcap_recorder"] + ["mcap_recorder"]
        for name in order:
            if name in procs:
                rc = stop(procs[name], name)
                if rc not in (0, -signal.SIGINT):
                    print(f"khepera_demo: {name} exited with {rc} (see {logs / (name + '.log')})",
                          file=sys.stderr)  # fmt: skip
                    code = code or 1
    if args.task == "khepera":
        if not args.no_record:  # whole, where a monitor on a loaded machine may lose a pose
            watch = Watch.from_recording(out / "recording")
        figures_from = "monitor" if args.no_record else "recording"
        summary = {**summarise(watch, args.minutes), "figures_from": figures_from,
                   "parameters": params}  # fmt: skip
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        plot(watch, summary, out / "khepera_demo.png")
        print(f"khepera_demo: {summary['sim_seconds']:.0f} simulated s; collisions per minute "
              f"{summary['collisions_per_minute']}; {summary['distance_m']} m travelled, "
              f"{summary['forward_m']} m forward; results in {out}")  # fmt: skip
        return code
    summary = {"task": args.task, **plant_summary(plant_watch, args.balance)}
    samples: list[Any] = []
    if args.task == "dc_motor" and not args.no_record:
        from gpfrl_core.performance import Schedule

        try:
            figures = motor_figures(out / "recording", args.task_file,
                                    Schedule(args.segment, args.settle),
                                    args.inversions)  # fmt: skip
        except RuntimeError as exc:
            print(f"khepera_demo: {exc}", file=sys.stderr)
            figures, code = {"figures_error": str(exc), "_samples": []}, 1
        samples = figures.pop("_samples")
        summary.update(figures)
    summary["parameters"] = params
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot_plant(args.task, summary, samples, out / f"{args.task}_demo.png")
    learned = f"learned in trial {summary['trials_to_learn']}" if summary["learned"] else (
        "not learned")  # fmt: skip
    extra = ""
    if summary.get("steady_state_error_deg") is not None:
        extra = (
            f"; steady-state error {summary['steady_state_error_deg']:.4f} deg, "
            f"overshoot {summary['overshoot_deg']:.3f} deg"
        )
    print(f"khepera_demo: {args.task}: {summary['steps']} steps, {summary['trials']} trials, "
          f"{learned}{extra}; results in {out}")  # fmt: skip
    return code


if __name__ == "__main__":
    raise SystemExit(main())
