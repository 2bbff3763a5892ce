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
(``gpfrl_node``), the robot's markers (``robot_markers``) and the recorder (``mcap_record``),
all on the simulator's clock, for ``--minutes`` simulated minutes of the ground truth
(``sim/pose``, ``sim/collisions``). ``--live``: the simulator in real time, the driver
free-running at 20 Hz, and the live view (``foxglove_live``, ``ws://--live-host:--live-port``)
until Ctrl-C or ``--minutes``. ``khepera_demo.png``: the arena with the path coloured by time
and the collisions, the collisions per simulated minute, the reward over time
(:func:`gpfrl_bringup.figures.plot_run`); ``khepera_policy.png``: the learned rule table
(:func:`gpfrl_bringup.figures.plot_policy`). ``summary.json``: ``sim_seconds``,
``collisions_first_minute``, ``collisions_last_minute``, ``collisions_per_minute``,
``distance_m``, ``forward_m`` (distance along the heading: rocking back and forth makes none),
``distance_per_minute``: from the recording, in the order the messages were published
(``figures_from``; from the live monitor with ``--no-record``, which on a loaded machine may
lose a pose); ``lockstep_timeouts``, ``watchdog_stops``, ``timeouts`` and ``retries``, the
driver's counters from its last ``diagnostics``: a reading the learner did not answer within
``command_timeout`` (a loaded machine) gets a stop instead, and a retried ``N`` advances the
simulator twice, so a run with any of them non-zero has left its seed's path (the demo warns);
``loop_rate_hz`` and ``round_trip_ms`` (the driver's), ``reading_age_ms`` (mean and max, from a
reading's request to the publication of the command answering it, from the recorded
``wheel_cmd``; only for ``--link bluetooth``, whose graph runs on the wall clock: the lock-step
graph runs on the simulator's, ``sim_time``, and its stamps are simulated time).

``--task cartpole`` / ``--task dc_motor``: the plant graph (``plant.launch.py``): the plant in
lock-step with the learner and the recorder, until a trial lasts ``--balance`` learning steps
(learned), ``--max-trials`` trials have failed or ``--max-steps`` steps have passed.
``<task>_demo.png``: the steps of each trial (and for the motor the angle and the reference over
the last levels). ``summary.json``: the figures of the benchmark's protocol
(:func:`gpfrl_core.trials.outcome`, which ``benchmarks/cartpole.py`` counts its runs with) from
the recorded ``gpfrl/step`` and ``gpfrl/trial`` (``figures_from``; the live monitor's with
``--no-record``): ``outcome`` (balanced, failed or unfinished), ``trials``, ``trials_to_learn``,
``trial_steps`` (each trial's plant steps, the failing one included) and ``steps`` up to the
outcome (the steps the graph ran on while it stopped are not counted; ``steps_run`` has them
all), ``learned``; for the cart-pole, the benchmark's run (``benchmarks.cartpole.run_one``,
variant ``improved``) with the same ``--seed``, ``max_steps = --balance`` and ``--max-trials``
gives the same figures.
The motor runs the DC-motor benchmark's protocol (``gpfrl_core.performance``: levels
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
import shutil
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from gpfrl_bringup import graphs
from gpfrl_bringup.graph_run import GraphRun, Monitor, driver_status
from gpfrl_bringup.graphs import NodeSpec
from gpfrl_core import trials
from gpfrl_ros.frames import quaternion_yaw

TASKS = ("khepera", *graphs.PLANTS)
#: ``--link``: the khepera_sim graph's arguments besides the lock-step default
#: the simulator in real time, the driver free-running at 20 Hz over a fast link, on the
#: simulator's clock: ``--live`` with the lock-step link (what a person watches)
REAL_TIME = {"lockstep": False, "rate_hz": 20.0, "command_timeout": 0.5, "request_timeout": 0.25,
             "max_in_flight": 1}  # fmt: skip
LINKS: dict[str, dict[str, Any]] = {
    "lockstep": {},
    # behind Bluetooth's round trips, pipelined; on the wall clock, as on the robot (reading
    # ages in ms)
    "bluetooth": {**REAL_TIME, "latency": 0.12, "jitter": 0.03, "max_in_flight": 12,
                  "sim_time": False},
}
#: the same link with the driver waiting for each reply (what pipelining is measured against)
LINKS["bluetooth-stop-and-wait"] = {**LINKS["bluetooth"], "max_in_flight": 1}


#: what the Khepera demo watches: topic -> (message type, the Watch method that takes it)
WATCHED = {"/sim/pose": ("geometry_msgs/msg/PoseStamped", "pose"),
           "/sim/collisions": ("std_msgs/msg/UInt32", "collided"),
           "/gpfrl/reward": ("std_msgs/msg/Float64MultiArray", "reward"),
           "/diagnostics": ("diagnostic_msgs/msg/DiagnosticArray", "diagnosed")}  # fmt: skip
WHEEL_COMMAND = "khepera_msgs/msg/WheelCommand"
#: The driver's counters that say the lock-step was broken (a reading the learner did not
#: answer within command_timeout got a stop instead; a request timed out or retried, and a
#: retried N advances the simulator twice): the run then left the seed's path.
LOCKSTEP_COUNTERS = ("lockstep timeouts", "watchdog stops", "timeouts", "retries")


@dataclass
class Watch:
    """What the monitor gathers (thread-safe enough: written by one executor thread)."""

    sim_time: float = 0.0
    collisions: int = 0
    poses: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, x, y, yaw
    collision_times: list[float] = field(default_factory=list)
    rewards: list[tuple[float, float]] = field(default_factory=list)  # t, mean over agents
    driver: dict[str, str] = field(default_factory=dict)  # the driver's last diagnostics
    loop_rates: list[float] = field(default_factory=list)  # Hz, each diagnostics' (connected)
    #: ms from each answered reading's request to its command (the recording's wheel_cmd)
    reading_ages_ms: list[float] = field(default_factory=list)

    def pose(self, msg: Any) -> None:
        """``sim/pose`` (geometry_msgs/PoseStamped): the ground truth and its time."""
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        self.sim_time = t
        self.poses.append((t, msg.pose.position.x, msg.pose.position.y,
                           quaternion_yaw(msg.pose.orientation)))  # fmt: skip

    def collided(self, msg: Any) -> None:
        """``sim/collisions`` (std_msgs/UInt32, a running count), at the last pose's time."""
        for _ in range(int(msg.data) - self.collisions):
            self.collision_times.append(self.sim_time)
        self.collisions = int(msg.data)

    def reward(self, msg: Any) -> None:
        """``gpfrl/reward`` (std_msgs/Float64MultiArray, one per agent)."""
        if msg.data:
            self.rewards.append((self.sim_time, sum(msg.data) / len(msg.data)))

    def diagnosed(self, msg: Any) -> None:
        """``diagnostics`` (diagnostic_msgs/DiagnosticArray): the driver's last counters."""
        status = driver_status(msg)
        if status is not None:
            self.driver = status[2]
            rate = float(self.driver.get("loop rate (Hz)", "nan"))
            if self.driver.get("connected") == "true" and rate > 0.0:
                self.loop_rates.append(rate)

    @classmethod
    def from_recording(cls, folder: Path, ages: bool = True) -> Watch:
        """The same from a recording, in the order the messages were published (their source
        timestamps): what a monitor would have seen had it lost nothing. ``ages``: the
        reading ages, which need the stamps on the wall clock (a graph without sim_time)."""
        from rclpy.serialization import deserialize_message
        from rclpy.time import Time

        from gpfrl_bringup.mcap_io import read_messages, recording_files
        from gpfrl_bringup.recorder import message_class

        w = cls()
        messages = []
        for path in recording_files(folder):
            with path.open("rb") as f:
                for channel, _, m in read_messages(f):
                    if channel.topic in WATCHED:
                        messages.append((m.publish_time, channel.topic, m.data))
                    elif channel.topic == "/wheel_cmd" and ages:
                        msg = deserialize_message(m.data, message_class(WHEEL_COMMAND))
                        sent = Time.from_msg(msg.header.stamp).nanoseconds
                        if sent:  # its reading's request time -> when the command was published
                            w.reading_ages_ms.append((m.publish_time - sent) / 1e6)
        for _, topic, data in sorted(messages, key=lambda x: x[0]):
            kind, method = WATCHED[topic]
            getattr(w, method)(deserialize_message(data, message_class(kind)))
        return w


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
        "minutes_asked": minutes if math.isfinite(minutes) else None,  # None: until stopped
        "collisions_first_minute": per_minute[0],
        "collisions_last_minute": per_minute[-1],
        "collisions_per_minute": per_minute,
        "collisions_total": len(collision_times),
        "distance_m": round(distance, 3),
        "forward_m": round(forward, 3),
        "distance_per_minute": [round(d, 3) for d in dist_minute],
        # from the driver's last diagnostics (None: none seen); non-zero: not the seed's path
        **{key.replace(" ", "_"): (int(w.driver[key]) if key in w.driver else None)
           for key in LOCKSTEP_COUNTERS},
        # the driver's cycles per wall second (mean of its diagnostics) and round trip
        "loop_rate_hz": (round(sum(w.loop_rates) / len(w.loop_rates), 2) if w.loop_rates
                         else None),
        "round_trip_ms": _number(w.driver.get("round trip mean (ms)")),
        # how old a reading was when its command left the learner: its N's send time to the
        # command's publication (recorded runs only)
        "reading_age_ms": ({"mean": round(sum(w.reading_ages_ms) / len(w.reading_ages_ms), 2),
                            "max": round(max(w.reading_ages_ms), 2)}
                           if w.reading_ages_ms else None),
    }  # fmt: skip


def _number(text: str | None) -> float | None:
    try:
        value = float(text) if text is not None else math.nan
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def plot(w: Watch, summary: dict[str, Any], path: Path) -> None:
    """The run (:func:`gpfrl_bringup.figures.plot_run`): the arena with the path and the
    collisions, the collisions per minute, the reward; titled with world, seed, learner and
    minutes."""
    from gpfrl_bringup.figures import plot_run
    from gpfrl_sim.khepera.world import load_world

    p = summary["parameters"]
    learner = "learning" if p["learning"] else "frozen"
    title = (f"Khepera III in the simulator: world {p['world']}, seed {p['seed']}, learner "
             f"{p['learner']} ({learner}; task file {p['task_file']})\n"
             f"{summary['sim_seconds'] / 60.0:.1f} simulated minutes, "
             f"{summary['distance_m']:.1f} m travelled, {summary['forward_m']:.1f} m forward")
    plot_run(path, load_world(p["world"]), w.poses, w.collision_times,
             summary["collisions_per_minute"], w.rewards, title)  # fmt: skip


def plot_learned(policy: Path, params: dict[str, Any], path: Path) -> bool:
    """The learned rule table (:func:`gpfrl_bringup.figures.plot_policy`) from the policy the
    learner saved; False when there is none."""
    from gpfrl_bringup.figures import plot_policy
    from gpfrl_core import GPFRL

    if not policy.is_file():
        return False
    learner = GPFRL.load(policy)
    plot_policy(path, learner, f"learned rule table after {learner.steps} steps: world "
                f"{params['world']}, seed {params['seed']}, learner {params['learner']}")
    return True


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
        steps, begun = list(self.steps), dict(self.trials)  # (the monitor thread adds more)
        stamps = [t for t, _ in steps]
        starts = [0]
        for number in range(1, max(begun, default=0) + 1):
            if number in begun:
                i = bisect.bisect_left(stamps, begun[number])
                starts.append(steps[i - 1][1] if i else 0)
            else:  # its message lost: it starts with the one before (which then lasts 0)
                starts.append(starts[-1])
        last = steps[-1][1] if steps else 0
        ends = [*starts[1:], max(last, starts[-1])]
        return [b - a for a, b in zip(starts, ends, strict=True)]

    def outcome(self, balance: int, max_trials: int) -> trials.Outcome:
        """The protocol's figures of the trials so far: every trial but the last failed."""
        lengths = self.trial_steps
        return trials.outcome(lengths[:-1], lengths[-1], balance, max_trials)

    @classmethod
    def from_recording(cls, folder: Path) -> PlantWatch:
        """The same from a recording's ``gpfrl/step`` and ``gpfrl/trial`` (each message's
        publish time is its source timestamp), none of them lost."""
        from rclpy.serialization import deserialize_message
        from std_msgs.msg import UInt64

        from gpfrl_bringup.mcap_io import read_messages, recording_files

        w = cls()
        for path in recording_files(folder):
            with path.open("rb") as f:
                for channel, _, m in read_messages(f):
                    if channel.topic == "/gpfrl/step":
                        w.steps.append((m.publish_time, deserialize_message(m.data, UInt64).data))
                    elif channel.topic == "/gpfrl/trial":
                        w.trials[deserialize_message(m.data, UInt64).data] = m.publish_time
        w.steps.sort()
        return w


def plant_summary(w: PlantWatch, balance: int, max_trials: int) -> dict[str, Any]:
    """The benchmark's figures of the run in ``w`` (:func:`gpfrl_core.trials.outcome`): a trial
    of ``balance`` steps learns, ``max_trials`` failed trials end the run; the steps after the
    outcome (the graph stopping) are not counted."""
    o = w.outcome(balance, max_trials)
    return {
        "outcome": o.outcome,
        "steps": o.steps,
        "trials": o.trials,
        "trial_steps": o.trial_steps,
        "balance_steps": balance,
        "max_trials": max_trials,
        "learned": o.outcome == trials.BALANCED,
        "trials_to_learn": o.trials_to_learn,
        "steps_run": w.step,
    }


def learner_name(task_file: str) -> str:
    """The name of the learner a task file (empty: the shipped Khepera one) names: a shipped
    configuration's name or a file's stem; "(inline)" for a mapping in the task file."""
    from gpfrl_core.config import read_yaml_mapping
    from gpfrl_core.tasks import task_file_path

    learner = read_yaml_mapping(Path(task_file) if task_file else task_file_path(
        "khepera_avoidance")).get("learner")
    return Path(learner).stem if isinstance(learner, str) else "(inline)"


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
    from gpfrl_bringup.figures import pyplot

    plt = pyplot()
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


def khepera_subscriptions(w: Watch) -> Callable[[Any], None]:
    """The ground truth of the simulator and the learner's reward, into ``w``."""

    def subscribe(node: Any) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float64MultiArray, UInt32

        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
        node.create_subscription(PoseStamped, "sim/pose", w.pose, 1000)
        node.create_subscription(UInt32, "sim/collisions", w.collided, latched)
        node.create_subscription(Float64MultiArray, "gpfrl/reward", w.reward, 1000)
        node.create_subscription(DiagnosticArray, "diagnostics", w.diagnosed, 10)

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
    k.add_argument("--minutes", type=float, default=None,
                   help="simulated minutes (5; with --live: until Ctrl-C)")
    k.add_argument("--world", default="arena", help="world name or file (arena)")
    k.add_argument("--task-file", default="",
                   help="task file of the learner (khepera, dc_motor; the shipped one)")
    k.add_argument(
        "--rate",
        type=float,
        default=100.0,
        help="driver cycles per wall second; each advances 50 simulated ms (100)",
    )
    k.add_argument("--link", choices=sorted(LINKS), default="lockstep",
                   help="lockstep (the default: a run depends on its seed only) or bluetooth: "
                   "the simulator in real time behind a 120 ms round trip with 30 ms of "
                   "jitter, the driver free-running at 20 Hz with 12 requests in flight, as "
                   "on the robot (bluetooth-stop-and-wait: one request at a time)")  # fmt: skip
    k.add_argument("--policy", type=Path, default=None,
                   help="start from this policy (.npz, copied into --out) instead of scratch")
    k.add_argument("--frozen", action="store_true",
                   help="learning off: only exploit --policy (a rehearsal for the robot)")
    k.add_argument("--live", action="store_true",
                   help="the live view: the graph in real time and foxglove_live serving it "
                   "(Foxglove: Open connection > Foxglove WebSocket > ws://localhost:8765)")
    k.add_argument("--live-host", default="127.0.0.1",
                   help="address the live view listens on (127.0.0.1: this machine only)")
    k.add_argument("--live-port", type=int, default=8765, help="port of the live view (8765)")
    plant = p.add_argument_group("cartpole, dc_motor")
    plant.add_argument(
        "--balance",
        type=int,
        default=0,
        help="learned: a trial of this many "
        "steps (cartpole 10000; dc_motor 15000, one reference level)",
    )
    plant.add_argument(
        "--max-trials",
        type=int,
        default=500,
        help="not learned: this many trials failed (500, the cart-pole benchmark's)",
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
    if args.frozen and args.policy is None:
        p.error("--frozen needs --policy (a learned policy to exploit)")
    if args.policy is not None and not args.policy.is_file():
        p.error(f"--policy {args.policy}: no such file")
    if args.minutes is None:
        args.minutes = math.inf if args.live else 5.0
    if args.live and args.task != "khepera":
        p.error("--live is for the Khepera graph (--task khepera)")
    if not 0 <= args.live_port <= 65535:
        p.error("--live-port must be in [0, 65535]")
    if args.minutes <= 0 or args.rate <= 0 or min(args.balance, args.max_steps) < 0:
        p.error("--minutes and --rate must be > 0, --balance and --max-steps >= 0")
    if args.max_trials < 1:
        p.error("--max-trials must be >= 1")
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
    if args.policy is not None:  # on a copy: the policy given stays as it was
        if args.policy.resolve() != policy:
            shutil.copyfile(args.policy, policy)
    elif policy.exists():
        policy.unlink()  # a demo learns from scratch
    record = {"record": not args.no_record, "output": str(out.resolve() / "recording")}
    if args.task == "khepera":
        link_args = LINKS[args.link] if args.link != "lockstep" else {"rate_hz": args.rate}
        if args.live:
            link_args = {**(REAL_TIME if args.link == "lockstep" else link_args), "live": True,
                         "live_host": args.live_host, "live_port": args.live_port}  # fmt: skip
        nodes = graphs.khepera_sim().resolve(
            world=args.world, port_link=str(link), seed=args.seed, policy_file=str(policy),
            task_file=args.task_file, learning=not args.frozen, **link_args,
            **record)  # fmt: skip
        params = {"minutes": args.minutes if math.isfinite(args.minutes) else "until stopped",
                  "live": args.live, "world": args.world,
                  "learner": learner_name(args.task_file), "seed": args.seed,
                  "task_file": args.task_file or "(shipped)",
                  "link": "real time" if args.live and args.link == "lockstep" else args.link,
                  "driver_rate_hz": link_args["rate_hz"], "control_period_s": 0.05,
                  "policy": str(args.policy) if args.policy else "(scratch)",
                  "learning": not args.frozen, "out": str(out)}  # fmt: skip
    else:
        nodes = graphs.plant().resolve(plant=args.task, policy_file=str(policy), seed=args.seed,
                                       **record)  # fmt: skip
        params = {"task": args.task, "seed": args.seed, "balance_steps": args.balance,
                  "max_trials": args.max_trials, "max_steps": args.max_steps,
                  "out": str(out)}  # fmt: skip
        if args.task == "dc_motor":
            nodes = motor_nodes(nodes, args.task_file, args.segment)
            params.update(task_file=args.task_file or "(shipped)", inversions=args.inversions,
                          segment_s=args.segment, settle_s=args.settle)  # fmt: skip
    print("khepera_demo: " + ", ".join(f"{k}={v}" for k, v in params.items()), flush=True)
    run = GraphRun(nodes, out)
    watch, plant_watch = Watch(), PlantWatch()
    stop_event = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop_event.set())
    code = 0
    monitor: Monitor | None = None
    pw = plant_watch

    def before(name: str) -> None:  # the driver once the simulator is up (kernels compiled)
        deadline = time.monotonic() + 60.0
        while name == "khepera_driver" and not link.exists():
            if time.monotonic() > deadline or run.procs["khepera_sim"].poll() is not None:
                log = run.log("khepera_sim")
                raise RuntimeError(f"khepera_sim did not open its port: see {log}")
            time.sleep(0.1)

    try:
        khepera = args.task == "khepera"
        monitor = Monitor(khepera_subscriptions(watch) if khepera else plant_subscriptions(pw))
        skip = tuple(MOTOR_UNRECORDED) if args.task == "dc_motor" else ()
        run.start(monitor, not args.no_record, before, skip)
        procs = run.procs
        if args.live:
            print(f"khepera_demo: live view at ws://{args.live_host}:{args.live_port} (Foxglove: "
                  "Open connection > Foxglove WebSocket; layout docs/foxglove/gpfrl_khepera.json)"
                  + ("" if math.isfinite(args.minutes) else "; Ctrl-C stops the graph"),
                  flush=True)  # fmt: skip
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

            def ended() -> bool:  # the protocol's outcome, or --max-steps
                o = pw.outcome(args.balance, args.max_trials)
                return pw.step >= args.max_steps or o.outcome != trials.UNFINISHED

            monitor.watch(ended,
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
        code = run.stop() or code
    if args.task == "khepera":
        if not args.no_record:  # whole, where a monitor on a loaded machine may lose a pose
            # the graph's own value: stamps in simulated time give no reading ages
            driver = next(n for n in nodes if n.name == "khepera_driver")
            watch = Watch.from_recording(out / "recording",
                                         ages=not driver.parameters["use_sim_time"])
        figures_from = "monitor" if args.no_record else "recording"
        summary = {**summarise(watch, args.minutes), "figures_from": figures_from,
                   "parameters": params}  # fmt: skip
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        plot(watch, summary, out / "khepera_demo.png")
        if plot_learned(policy, params, out / "khepera_policy.png"):
            print(f"khepera_demo: the learned rule table in {out / 'khepera_policy.png'}")
        print(f"khepera_demo: {summary['sim_seconds']:.0f} simulated s; collisions per minute "
              f"{summary['collisions_per_minute']}; {summary['distance_m']} m travelled, "
              f"{summary['forward_m']} m forward; driver loop {summary['loop_rate_hz']} Hz, "
              f"round trip {summary['round_trip_ms']} ms, reading age "
              f"{summary['reading_age_ms']} ms; results in {out}")  # fmt: skip
        broken = {k: summary[k] for k in ("lockstep_timeouts", "watchdog_stops", "timeouts",
                                          "retries") if summary[k]}  # fmt: skip
        if broken and args.link == "lockstep":
            print(f"khepera_demo: warning: the driver stopped the wheels for want of a command "
                  f"({broken}): this run left the lock-step path of seed {args.seed} (a loaded "
                  "machine?); its figures are not that seed's", file=sys.stderr)  # fmt: skip
        return code
    if not args.no_record:  # whole, where a monitor on a loaded machine may lose a message
        plant_watch = PlantWatch.from_recording(out / "recording")
    if args.task == "dc_motor":  # the learner's own account; the figures are the schedule's
        lengths = plant_watch.trial_steps
        account = {"steps": plant_watch.step, "trials": len(lengths), "trial_steps": lengths,
                   "balance_steps": args.balance}
    else:  # the cart-pole benchmark's protocol: up to its outcome
        account = plant_summary(plant_watch, args.balance, args.max_trials)
    summary = {"task": args.task, **account,
               "figures_from": "monitor" if args.no_record else "recording"}  # fmt: skip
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
        summary["learned"] = summary.get("trials_to_learn") is not None
    summary["parameters"] = params
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot_plant(args.task, summary, samples, out / f"{args.task}_demo.png")
    learned = f"learned in trial {summary['trials_to_learn']}" if summary.get("learned") else (
        f"not learned ({summary.get('outcome', 'see summary.json')})")  # fmt: skip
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
