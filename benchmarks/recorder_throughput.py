"""Benchmark: mcap_record throughput, messages recorded against messages sent, and drops.

A publisher (in this process) sends at increasing rates, for ``--seconds`` each, either a
``std_msgs/Float32MultiArray`` of 11 floats (the IR regions' size of message) or a 64 KiB
``std_msgs/UInt8MultiArray``, reliably, to the installed ``mcap_record`` running as its own
process. Per point: messages sent (and the rate the publisher reached), recorded (read back
from the file), dropped (as the recorder counts them), missing (sent - recorded), MB/s written
and the recorder's CPU share.

DDS stays on loopback: the script re-runs itself in a new network namespace (``unshare -n``,
or ``unshare -rn``) with only ``lo`` up, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a
``ROS_DOMAIN_ID`` of its own; it refuses to run where no namespace can be made.

Run (after ``make build``): ``source tools/env.sh && python -m benchmarks.recorder_throughput``
(``--rates 100,500,...``, ``--seconds S``, ``--out DIR``; default runs/bench/recorder_throughput).
"""

from __future__ import annotations

import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.common import Progress, announce, parser, pyplot, save_figure, write_results

REPO = Path(__file__).resolve().parents[1]
RECORD = REPO / "ros_ws" / "install" / "gpfrl_bringup" / "lib" / "gpfrl_bringup" / "mcap_record"
TOPIC = "/bench/recorder"
PAYLOADS = ("floats11", "bytes64k")
_INSIDE = "GPFRL_BENCH_NETNS"


def enter_namespace() -> None:
    """Re-execute this script in a network namespace with only loopback up (or exit)."""
    if os.environ.get(_INSIDE) == "1":
        subprocess.run([sys.executable, "-I", "-S", str(REPO / "tests" / "netns.py")], check=True)
        return
    env = {
        **os.environ,
        _INSIDE: "1",
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "ROS_DOMAIN_ID": os.environ.get("GPFRL_BENCH_DOMAIN_ID", str(random.randint(101, 200))),
    }
    for unshare in (["unshare", "-n"], ["unshare", "-rn"]):
        if shutil.which(unshare[0]) and subprocess.run([*unshare, "true"]).returncode == 0:
            os.execvpe(unshare[0], [*unshare, "--", sys.executable, *sys.argv], env)
    sys.exit("recorder_throughput: cannot create a network namespace (unshare -n): not running")


def make_message(payload: str) -> Any:
    from std_msgs.msg import Float32MultiArray, UInt8MultiArray

    if payload == "floats11":
        return Float32MultiArray(data=[float(i) / 10 for i in range(11)])
    return UInt8MultiArray(data=bytes(range(256)) * 256)  # 65536 bytes


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def count_recorded(folder: Path) -> tuple[int, int]:
    """Messages and message bytes in the recording."""
    from mcap.reader import make_reader

    count = size = 0
    for path in sorted(folder.glob("*.mcap")):
        with path.open("rb") as stream:
            for _, _, message in make_reader(stream).iter_messages(log_time_order=False):
                count += 1
                size += len(message.data)
    return count, size


def run_point(node: Any, payload: str, rate: int, seconds: float, work: Path) -> dict[str, Any]:
    """One rate: start a recorder, publish for ``seconds``, stop it, count."""
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    folder = work / f"{payload}-{rate}"
    log = (work / f"{payload}-{rate}.log").open("w+")
    recorder = subprocess.Popen(
        [
            str(RECORD),
            "--ros-args",
            "-p",
            f"output:={folder}",
            "-p",
            f"topics:=[{TOPIC}]",
            "-p",
            "queue_depth:=1000",
        ],
        stdout=log,
        stderr=subprocess.STDOUT,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    msg = make_message(payload)
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    publisher = node.create_publisher(type(msg), TOPIC, qos)
    try:
        deadline = time.monotonic() + 20
        while publisher.get_subscription_count() < 1:
            if time.monotonic() > deadline or recorder.poll() is not None:
                log.seek(0)
                raise RuntimeError(f"the recorder did not subscribe:\n{log.read()}")
            time.sleep(0.01)
        cpu0 = cpu_seconds(recorder.pid)
        period, n = 1.0 / rate, int(rate * seconds)
        t0 = time.perf_counter()
        for i in range(n):
            due = t0 + i * period
            while (now := time.perf_counter()) < due:
                if due - now > 0.002:
                    time.sleep(due - now - 0.001)
            publisher.publish(msg)
        elapsed = time.perf_counter() - t0
        acked = publisher.wait_for_all_acked(Duration(seconds=30))
        cpu = (cpu_seconds(recorder.pid) - cpu0) / (time.perf_counter() - t0)
        recorder.send_signal(signal.SIGINT)
        code = recorder.wait(30)
    finally:
        node.destroy_publisher(publisher)
        if recorder.poll() is None:
            recorder.kill()
            recorder.wait()
    log.seek(0)
    output = log.read()
    log.close()
    dropped = 0
    for line in output.splitlines():
        if f"{TOPIC} [" in line and "dropped" in line:
            dropped = int(line.rsplit(",", 1)[1].split()[0])
    recorded, size = count_recorded(folder)
    shutil.rmtree(folder, ignore_errors=True)
    return {
        "payload": payload,
        "rate": rate,
        "sent": n,
        "send_rate": n / elapsed,
        "recorded": recorded,
        "dropped": dropped,
        "missing": n - recorded,
        "acked": acked,
        "exit_code": code,
        "mb_per_s": size / elapsed / 1e6,
        "recorder_cpu": cpu,
    }


def main(argv: list[str] | None = None) -> int:
    p = parser("recorder_throughput", __doc__.splitlines()[0])
    p.add_argument("--rates", default="100,500,1000,2000,5000", help="messages/s, comma-separated")
    p.add_argument("--seconds", type=float, default=2.0, help="publishing time per point (2)")
    p.add_argument("--payloads", default=",".join(PAYLOADS), help="floats11,bytes64k")
    args = p.parse_args(argv)
    rates = [int(r) for r in args.rates.split(",")]
    payloads = args.payloads.split(",")
    if not RECORD.exists():
        p.error(f"{RECORD} is not built: run `make build`")
    enter_namespace()

    import rclpy
    from rclpy.node import Node

    params = {
        "rates": rates,
        "seconds": args.seconds,
        "payloads": payloads,
        "ROS_DOMAIN_ID": os.environ["ROS_DOMAIN_ID"],
        "netns": "unshare -n, lo only",
    }
    announce("recorder_throughput", params)
    rclpy.init()
    node = Node("recorder_bench_source")
    points: list[dict[str, Any]] = []
    progress = Progress("points", len(rates) * len(payloads))
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="recorder-bench-") as work:
        for payload in payloads:
            for rate in rates:
                point = run_point(node, payload, rate, args.seconds, Path(work))
                points.append(point)
                progress.update(
                    len(points),
                    f"{payload} @ {rate}/s: {point['recorded']}/"
                    f"{point['sent']}, {point['dropped']} dropped",
                )
    node.destroy_node()
    rclpy.try_shutdown()

    print(
        f"{'payload':<9} {'rate':>5} {'sent/s':>8} {'recorded':>9} {'dropped':>7} "
        f"{'missing':>7} {'MB/s':>7} {'CPU':>5}"
    )
    for r in points:
        print(
            f"{r['payload']:<9} {r['rate']:>5} {r['send_rate']:>8.0f} {r['recorded']:>9} "
            f"{r['dropped']:>7} {r['missing']:>7} {r['mb_per_s']:>7.2f} {r['recorder_cpu']:>5.0%}"
        )
    path = write_results(
        args.out,
        {
            "benchmark": "recorder_throughput",
            "seed": args.seed,
            "params": params,
            "points": points,
            "wall_s": time.perf_counter() - t_start,
        },
    )
    plot(points, payloads, args.out / "recorder_throughput.png")
    print(f"wrote {path} and {args.out / 'recorder_throughput.png'}")
    return 0


def plot(points: list[dict[str, Any]], payloads: list[str], path: Path) -> None:
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for payload in payloads:
        rows = [r for r in points if r["payload"] == payload]
        rates = [r["rate"] for r in rows]
        ax1.plot(
            rates,
            [r["recorded"] / r["sent"] * r["send_rate"] for r in rows],
            "o-",
            label=f"{payload} recorded",
        )
        ax1.plot(rates, [r["send_rate"] for r in rows], "x--", label=f"{payload} sent")
        ax2.plot(rates, [r["mb_per_s"] for r in rows], "o-", label=payload)
    ax1.set(
        xscale="log",
        yscale="log",
        xlabel="target rate (msg/s)",
        ylabel="msg/s",
        title="messages sent and recorded",
    )
    ax2.set(
        xscale="log",
        xlabel="target rate (msg/s)",
        ylabel="MB/s recorded",
        title="recorder throughput",
    )
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path)


if __name__ == "__main__":
    sys.exit(main())
