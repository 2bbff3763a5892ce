"""The main job: the whole Khepera graph in one command, learning in the simulator.

``python -m gpfrl_bringup.khepera_demo`` (what ``make demo`` runs, inside ``tools/isolated``)
starts the simulated Khepera III (``khepera_sim``, serial over a pseudo-terminal, advancing one
control period per sensor request), the real driver (``khepera_driver`` on the simulator's
port, in lock-step with the learner, so that a run depends on its seed only), the learning
node (``gpfrl_node``) and the recorder (``mcap_record``); watches the
ground truth (``sim/pose``, ``sim/collisions``) and the learner's reward for ``--minutes``
simulated minutes with a progress line; stops everything (SIGINT, so the policy and the
recording are finished) and leaves under ``--out`` (default ``runs/khepera-<time>``):

* ``recording/*.mcap``, the topics of the run;
* ``policy.npz``, the learned policy;
* ``khepera_demo.png``, collisions per simulated minute and the reward over time;
* ``summary.json``: ``sim_seconds``, ``collisions_first_minute``, ``collisions_last_minute``,
  ``collisions_per_minute``, ``distance_m``, ``forward_m`` (distance along the heading: rocking
  back and forth makes none), ``distance_per_minute`` and the parameters.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ament_index_python.packages import get_package_prefix


def executable(package: str, name: str) -> str:
    """The installed executable ``name`` of ``package`` (where ``ros2 run`` looks)."""
    path = Path(get_package_prefix(package)) / "lib" / package / name
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: build the workspace (make build)")
    return str(path)


@dataclass
class Watch:
    """What the monitor gathers (thread-safe enough: written by one executor thread)."""

    sim_time: float = 0.0
    collisions: int = 0
    poses: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, x, y, yaw
    collision_times: list[float] = field(default_factory=list)
    rewards: list[tuple[float, float]] = field(default_factory=list)  # t, mean over agents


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


def monitor(w: Watch, minutes: float, stop_event: threading.Event,
            procs: dict[str, subprocess.Popen[bytes]]) -> None:  # fmt: skip
    """Spin a monitor node until ``minutes`` simulated minutes have passed."""
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray, UInt32

    rclpy.init(args=[])
    node = rclpy.create_node("khepera_demo_monitor")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip

    def on_pose(msg: PoseStamped) -> None:
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        q = msg.pose.orientation
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        w.sim_time = t
        w.poses.append((t, msg.pose.position.x, msg.pose.position.y, yaw))

    def on_collisions(msg: UInt32) -> None:
        for _ in range(int(msg.data) - w.collisions):
            w.collision_times.append(w.sim_time)
        w.collisions = int(msg.data)

    def on_reward(msg: Float64MultiArray) -> None:
        if msg.data:
            w.rewards.append((w.sim_time, sum(msg.data) / len(msg.data)))

    node.create_subscription(PoseStamped, "sim/pose", on_pose, 1000)
    node.create_subscription(UInt32, "sim/collisions", on_collisions, latched)
    node.create_subscription(Float64MultiArray, "gpfrl/reward", on_reward, 1000)
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()  # every callback, as fast as they come; the loop below only watches
    goal = minutes * 60.0
    t0 = time.monotonic()
    try:
        while not stop_event.is_set() and w.sim_time < goal:
            time.sleep(0.5)
            dead = [n for n, p in procs.items() if p.poll() is not None]
            if dead:
                print(f"\nkhepera_demo: {', '.join(dead)} exited early", file=sys.stderr)
                break
            wall = time.monotonic() - t0
            speed = w.sim_time / wall if wall > 0 else 0.0
            line = (f"\r  simulated {w.sim_time:6.1f}/{goal:.0f} s ({speed:4.1f}x real time), "
                    f"{w.collisions} collisions")  # fmt: skip
            sys.stdout.write(line.ljust(72))
            sys.stdout.flush()
        print()
    finally:
        executor.shutdown(timeout_sec=2.0)
        node.destroy_node()
        rclpy.try_shutdown()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="khepera_demo", description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=float, default=5.0, help="simulated minutes (5)")
    p.add_argument("--world", default="arena", help="world name or file (arena)")
    p.add_argument("--seed", type=int, default=0, help="simulator and learner seed (0)")
    p.add_argument("--config", default="", help="task file of the learner (the shipped one)")
    p.add_argument("--rate", type=float, default=100.0,
                   help="driver cycles per wall second; each advances 50 simulated ms (100)")
    p.add_argument("--out", type=Path, default=None, help="results folder (runs/khepera-<time>)")
    p.add_argument("--no-record", action="store_true", help="do not record to MCAP")
    args = p.parse_args(argv)
    if args.minutes <= 0 or args.rate <= 0:
        p.error("--minutes and --rate must be > 0")
    out = args.out or Path("runs") / time.strftime("khepera-%Y%m%d-%H%M%S")
    out.mkdir(parents=True, exist_ok=True)
    link = out.resolve() / "khepera3.pty"
    policy = out.resolve() / "policy.npz"
    if policy.exists():
        policy.unlink()  # a demo learns from scratch
    params = {"minutes": args.minutes, "world": args.world, "seed": args.seed,
              "config": args.config or "(shipped)", "driver_rate_hz": args.rate,
              "control_period_s": 0.05, "out": str(out)}  # fmt: skip
    print("khepera_demo: " + ", ".join(f"{k}={v}" for k, v in params.items()), flush=True)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    ros = ["--ros-args", "-p"]
    commands = {
        "khepera_sim": [executable("gpfrl_sim", "khepera_sim"), *ros, f"world:={args.world}",
                        "-p", f"port_link:={link}", "-p", "step_on_request:=true",
                        "-p", "control_period:=0.05", "-p", f"seed:={args.seed}"],
        "gpfrl_node": [executable("gpfrl_core", "gpfrl_node"), *ros, "task:=khepera_avoidance",
                       "-p", f"policy_file:={policy}", "-p", f"seed:={args.seed}",
                       "-p", "save_period:=30.0"]
                      + (["-p", f"config:={args.config}"] if args.config else []),
        "khepera_driver": [executable("khepera_driver", "khepera_driver"), *ros,
                           f"port:={link}", "-p", f"rate_hz:={args.rate}",
                           "-p", "lockstep:=true", "-p", "command_timeout:=5.0"],
    }  # fmt: skip
    if not args.no_record:
        commands["mcap_record"] = [executable("gpfrl_bringup", "mcap_record"), *ros,
                                   f"output:={out.resolve() / 'recording'}"]  # fmt: skip
    procs: dict[str, subprocess.Popen[bytes]] = {}
    watch = Watch()
    stop_event = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop_event.set())
    code = 0
    try:
        for name in ("mcap_record", "gpfrl_node", "khepera_sim"):
            if name in commands:
                procs[name] = start(commands[name], logs / f"{name}.log", env)
        deadline = time.monotonic() + 60.0
        while not link.exists():  # the simulator is up (its kernels compiled or cached)
            if time.monotonic() > deadline or procs["khepera_sim"].poll() is not None:
                log = logs / "khepera_sim.log"
                raise RuntimeError(f"khepera_sim did not open its port: see {log}")
            time.sleep(0.1)
        driver_log = logs / "khepera_driver.log"
        procs["khepera_driver"] = start(commands["khepera_driver"], driver_log, env)
        monitor(watch, args.minutes, stop_event, procs)
    except KeyboardInterrupt:
        print("\nkhepera_demo: interrupted; stopping the graph", file=sys.stderr)
    except (RuntimeError, FileNotFoundError) as exc:
        print(f"khepera_demo: {exc}", file=sys.stderr)
        code = 1
    finally:
        for name in ("khepera_driver", "gpfrl_node", "khepera_sim", "mcap_record"):
            if name in procs:
                rc = stop(procs[name], name)
                if rc not in (0, -signal.SIGINT):
                    print(f"khepera_demo: {name} exited with {rc} (see {logs / (name + '.log')})",
                          file=sys.stderr)  # fmt: skip
                    code = code or 1
    summary = {**summarise(watch, args.minutes), "parameters": params}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot(watch, summary, out / "khepera_demo.png")
    print(f"khepera_demo: {summary['sim_seconds']:.0f} simulated s; collisions per minute "
          f"{summary['collisions_per_minute']}; {summary['distance_m']} m travelled, "
          f"{summary['forward_m']} m forward; results in {out}")  # fmt: skip
    return code


if __name__ == "__main__":
    raise SystemExit(main())
