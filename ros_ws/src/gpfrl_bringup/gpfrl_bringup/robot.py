"""``make robot``: the real-robot graph (:func:`gpfrl_bringup.graphs.khepera_real`) on the pip
path, where ``ros2 launch`` does not exist.

    make robot ARGS='--port /dev/rfcomm0 --policy runs/khepera-<time>/policy.npz'

It starts the graph's nodes as ``khepera_real.launch.py`` would (the same definition: the
recorder, the learning node, the driver), with DDS discovery limited to this host, prints a
status line (the link, the loop rate, the round trip, the learning steps) until Ctrl-C,
SIGTERM or ``--minutes``, stops them (the wheels get ``D,0,0``, the recording is finished) and
leaves under ``--out`` (default ``runs/robot-<time>``) the recording, ``params/``, ``logs/`` and
``summary.json`` (the driver's last diagnostics, the steps, the seconds run).

Safe by default: learning off, so ``--policy`` must be a trained policy (a policy the demo
learned), which is never written; ``--learn`` continues learning on a copy of it under
``--out`` (the original stays as it was). Wheel commands are limited to ``--max-wheel-speed``
(0.05 m/s), both wheels by one factor, the learning node told the same limit.
"""

from __future__ import annotations

import argparse
import json
import shutil
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gpfrl_bringup import graphs
from gpfrl_bringup.graph_run import GraphRun, Monitor, driver_status

NAME = "robot"


@dataclass
class RobotWatch:
    """The driver's last diagnostics (level, message, values) and the learner's step."""

    level: str = "?"
    message: str = "waiting for the driver"
    values: dict[str, str] = field(default_factory=dict)
    steps: int = 0

    def diagnosed(self, msg: Any) -> None:
        status = driver_status(msg)
        if status is not None:
            self.level, self.message, self.values = status

    def stepped(self, msg: Any) -> None:
        self.steps = int(msg.data)

    def status(self) -> str:
        v = self.values
        rate, target = v.get("loop rate (Hz)", "?"), v.get("target rate (Hz)", "?")
        rtt = v.get("round trip mean (ms)", "?")
        return (f"{self.level} {self.message}; loop {rate} of {target} Hz, round trip {rtt} ms, "
                f"{self.steps} steps")  # fmt: skip


def subscriptions(w: RobotWatch) -> Any:
    def subscribe(node: Any) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from std_msgs.msg import UInt64

        node.create_subscription(DiagnosticArray, "diagnostics", w.diagnosed, 10)
        node.create_subscription(UInt64, "gpfrl/step", w.stepped, 10)

    return subscribe


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="robot", description=__doc__.splitlines()[0])
    p.add_argument("--port", default="/dev/rfcomm0", help="the robot's serial port")
    p.add_argument("--policy", type=Path, required=True,
                   help="a trained policy (.npz), e.g. runs/khepera-<time>/policy.npz")
    p.add_argument("--learn", action="store_true",
                   help="continue learning (on a copy of the policy under --out)")
    p.add_argument("--max-wheel-speed", type=float, default=0.05, help="m/s (0.05)")
    p.add_argument("--rate", type=float, default=20.0, help="driver cycles per second (20)")
    p.add_argument("--max-in-flight", type=int, default=12,
                   help="driver requests on their way at once (12: pipelined over Bluetooth; "
                   "1: one at a time)")
    p.add_argument("--speed-factor", type=float, default=0.0,
                   help="firmware units per mm/s; 0: from the firmware version")
    p.add_argument("--minutes", type=float, default=0.0, help="stop after this long; 0: Ctrl-C")
    p.add_argument("--no-record", action="store_true", help="do not record the topics")
    p.add_argument("--out", type=Path, default=None, help="results folder (runs/robot-<time>)")
    p.add_argument("--live", action="store_true",
                   help="the live view too (foxglove_live: Foxglove WebSocket on --live-host)")
    p.add_argument("--live-host", default="127.0.0.1", help="address of the live view (this "
                   "machine only; 0.0.0.0: anyone who reaches the port can drive the robot)")
    p.add_argument("--live-port", type=int, default=8765, help="port of the live view (8765)")
    args = p.parse_args(argv)
    if not 0 <= args.live_port <= 65535:
        p.error("--live-port must be in [0, 65535]")
    if not args.policy.is_file():
        p.error(f"--policy {args.policy}: no such file (learn one first: make demo)")
    if not args.max_wheel_speed > 0.0 or not args.rate > 0.0 or args.minutes < 0.0:
        p.error("--max-wheel-speed and --rate must be > 0, --minutes >= 0")
    if not 1 <= args.max_in_flight <= 64:
        p.error(f"--max-in-flight must be in 1..64, got {args.max_in_flight}")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    out = args.out or Path("runs") / time.strftime(f"{NAME}-%Y%m%d-%H%M%S")
    out.mkdir(parents=True, exist_ok=True)
    policy = args.policy.resolve()
    if args.learn:  # learning writes the policy: on a copy, the original kept as it was
        shutil.copyfile(policy, out / "policy.npz")
        policy = (out / "policy.npz").resolve()
    nodes = graphs.khepera_real().resolve(
        port=args.port, max_wheel_speed=args.max_wheel_speed, rate_hz=args.rate,
        max_in_flight=args.max_in_flight, speed_factor=args.speed_factor, learning=args.learn,
        policy_file=str(policy), live=args.live, live_host=args.live_host,
        live_port=args.live_port,
        record=not args.no_record, output=str(out.resolve() / "recording"))  # fmt: skip
    params = {"port": args.port, "policy": str(policy), "learning": args.learn,
              "max_wheel_speed": args.max_wheel_speed, "rate_hz": args.rate,
              "max_in_flight": args.max_in_flight,
              "live": f"ws://{args.live_host}:{args.live_port}" if args.live else False,
              "minutes": args.minutes or "until Ctrl-C", "out": str(out)}  # fmt: skip
    print(f"{NAME}: " + ", ".join(f"{k}={v}" for k, v in params.items()), flush=True)
    run = GraphRun(nodes, out, who=NAME)
    watch = RobotWatch()
    stop_event = threading.Event()
    for signum in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, lambda *_: stop_event.set())
    code = 0
    monitor: Monitor | None = None
    t0 = time.monotonic()
    try:
        monitor = Monitor(subscriptions(watch), name="robot_monitor")
        run.start(monitor, not args.no_record)
        limit = args.minutes * 60.0
        monitor.watch(lambda: bool(limit) and time.monotonic() - t0 >= limit, watch.status,
                      stop_event, run.procs, who=NAME)  # fmt: skip
    except KeyboardInterrupt:
        print(f"\n{NAME}: interrupted; stopping the graph", file=sys.stderr)
    except (RuntimeError, FileNotFoundError) as exc:
        print(f"{NAME}: {exc}", file=sys.stderr)
        code = 1
    finally:
        if monitor is not None:
            monitor.close()
        code = run.stop() or code
    summary = {"seconds": round(time.monotonic() - t0, 1), "steps": watch.steps,
               "driver": {"level": watch.level, "message": watch.message, **watch.values},
               "exit_code": code, "parameters": params}  # fmt: skip
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"{NAME}: {summary['seconds']:.0f} s, {watch.steps} steps, driver {watch.level} "
          f"{watch.message}; results in {out}")  # fmt: skip
    return code


if __name__ == "__main__":
    raise SystemExit(main())
