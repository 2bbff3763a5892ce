"""Benchmark: latency from an ``ir/proximity`` message to the learning node's ``wheel_cmd``.

Starts ``gpfrl_node`` (task ``khepera_avoidance``, learning on) as a process, publishes seeded
random readings from a probe node at ``--rate`` Hz and times each answer (one ``wheel_cmd`` per
reading, in order) over DDS on loopback. Run it isolated, as ``make bench`` does:
``tools/isolated python -m benchmarks.node_latency [--messages 2000] [--seed S]``. Target:
median under 5 ms. Writes ``results.json`` and ``node_latency.png``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from benchmarks import common


def main(argv: list[str] | None = None) -> int:
    parser = common.parser("node_latency", __doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=2000)
    parser.add_argument("--rate", type=float, default=100.0, help="readings per second (100)")
    args = parser.parse_args(argv)
    if args.messages < 10 or args.rate <= 0:
        parser.error("--messages must be at least 10 and --rate > 0")
    if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") != "LOCALHOST":
        parser.error("run it isolated: tools/isolated python -m benchmarks.node_latency")
    import rclpy
    from ament_index_python.packages import get_package_prefix
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data

    from khepera_msgs.msg import IrReadings, WheelCommand

    params = {"messages": args.messages, "rate_hz": args.rate, "seed": args.seed,
              "ros_domain_id": os.environ.get("ROS_DOMAIN_ID"), "out": args.out}  # fmt: skip
    common.announce("node_latency", params)
    exe = Path(get_package_prefix("gpfrl_core")) / "lib" / "gpfrl_core" / "gpfrl_node"
    tmp = Path(tempfile.mkdtemp(prefix="node_latency."))
    ns = f"/latency{os.getpid()}"
    node_proc = subprocess.Popen(
        [str(exe), "--ros-args", "-r", f"__ns:={ns}", "-p", f"policy_file:={tmp / 'p.npz'}",
         "-p", "save_period:=0.0", "-p", "table_period:=0.0"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    rclpy.init()
    probe = rclpy.create_node("latency_probe", namespace=ns)
    arrivals: list[float] = []
    probe.create_subscription(WheelCommand, "wheel_cmd",
                              lambda _m: arrivals.append(time.perf_counter()), 100)  # fmt: skip
    pub = probe.create_publisher(IrReadings, "ir/proximity", qos_profile_sensor_data)
    executor = SingleThreadedExecutor()
    executor.add_node(probe)
    threading.Thread(target=executor.spin, daemon=True).start()
    rng = np.random.default_rng(args.seed)
    try:
        deadline = time.monotonic() + 60.0
        while not arrivals:  # discovery and the node's start-up (kernels compiled or cached)
            if time.monotonic() > deadline or node_proc.poll() is not None:
                raise SystemExit("node_latency: gpfrl_node did not answer within 60 s")
            pub.publish(IrReadings(proximity=[0.0] * 11))
            time.sleep(0.05)
        time.sleep(0.5)
        progress = common.Progress("readings", args.messages)
        sent: list[float] = []
        base = len(arrivals)
        for i in range(args.messages):
            reading = (rng.uniform(0, 0.6, 11) * (rng.random(11) < 0.3)).astype(np.float32)
            sent.append(time.perf_counter())
            pub.publish(IrReadings(proximity=reading.tolist()))
            time.sleep(1.0 / args.rate)
            progress.update(i + 1)
        time.sleep(1.0)
        got = arrivals[base:]
        n = min(len(got), len(sent))
        lat = (np.array(got[:n]) - np.array(sent[:n])) * 1e3
    finally:
        executor.shutdown()
        probe.destroy_node()
        rclpy.try_shutdown()
        os.killpg(node_proc.pid, signal.SIGINT)
        node_proc.wait(10)
    results = {
        "benchmark": "node_latency", "parameters": params, "answered": int(n),
        "lost": args.messages - int(n), "median_ms": float(np.median(lat)),
        "p95_ms": float(np.percentile(lat, 95)), "max_ms": float(lat.max()),
        "target_median_ms": 5.0,
    }  # fmt: skip
    path = common.write_results(args.out, results)
    plt = common.pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.hist(lat, bins=50, color="tab:blue")
    median = results["median_ms"]
    ax.axvline(median, color="k", ls="--", label=f"median {median:.2f} ms")
    ax.set_xlabel("ir/proximity -> wheel_cmd (ms)")
    ax.set_ylabel("messages")
    ax.legend()
    common.save_figure(fig, args.out / "node_latency.png")
    print(f"node_latency: {n}/{args.messages} answered; median {median:.2f} ms, p95 "
          f"{results['p95_ms']:.2f} ms, max {results['max_ms']:.2f} ms; wrote {path}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
