"""Benchmark: the Khepera III driver's loop against a robot stand-in on a real pseudo-terminal.

The stand-in (``tests/khepera_peer.py``) answers each command after the time its bytes take on
a 115200-baud 8N1 line (10 bits a byte, command and reply), plus an added link latency per
request (0 for a USB cable; Bluetooth SPP adds tens of ms). Its IR readings are seeded random
values. Measured, for each added latency:

* ``N + D``: the driver's client doing the full IR-read and wheel-command exchange back to back
  (the issue's figure): cycles per second and round-trip times;
* ``N + E + D``: the cycle the node runs (the wheel speeds read too).

Then the node itself (``KheperaDriver``, in-process, spun by a single-threaded executor) at
``rate_hz`` 20 and at 1000 (i.e. as fast as it can), with no added latency: its loop rate as
``/diagnostics`` reports it. The limit the baud rate sets is the bits of one cycle's bytes
divided into the baud rate.

Over Bluetooth: the node at ``rate_hz`` 20 against the stand-in as a delay line (each reply due
a round trip after its command, later commands already on their way) of 50, 120 and 150 ms
(``--jitter`` adds a uniform random delay), stop-and-wait (``max_in_flight`` 1) and pipelined
(``--max-in-flight``, 12): readings per second and each reading's age when it is published
(from its ``N``'s writing).

Run: ``source tools/env.sh && python -m benchmarks.driver_loop [--seed S] [--seconds 2]``.
Writes ``results.json`` and ``driver_loop.png`` under ``--out`` (``runs/bench/driver_loop``).
"""

from __future__ import annotations

import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.common import Progress, announce, parser, pyplot, save_figure, write_results
from khepera3.protocol import format_reply, parse_command
from khepera_driver.client import KheperaClient
from tests.khepera_peer import KheperaPeer

NAME = "driver_loop"
BAUD = 115200
LATENCIES_MS = (0.0, 5.0, 20.0, 50.0)
BLUETOOTH_MS = (50.0, 120.0, 150.0)  # round trips of the node's Bluetooth rows
COMMAND = (12000, -12000)  # firmware units, the dissertation's top speed: 5-digit fields


def make_peer(
    link: Path, rng: np.random.Generator, latency: float, jitter: float = 0.0
) -> tuple[KheperaPeer, dict]:
    """The stand-in at 115200 baud; N answered with seeded random readings. ``bytes`` counts
    the bytes of every command and reply."""
    seed = int(rng.integers(2**31))
    peer = KheperaPeer(link=link, baud=BAUD, latency=latency, jitter=jitter, seed=seed)
    counts = {"N": [0, 0], "E": [0, 0], "D": [0, 0]}  # letter -> [commands, bytes both ways]

    def script(line: bytes) -> bytes | None:
        letter = line[:1].decode("latin-1")
        if letter == "N":
            peer.timestamp += 1
            reply = format_reply("n", *rng.integers(0, 4096, 11).tolist(), peer.timestamp)
        else:
            reply = peer.answer(parse_command(line))
        if letter in counts:
            counts[letter][0] += 1
            counts[letter][1] += len(line) + 1 + len(reply)
        return reply

    peer.script = script
    return peer, counts


def client_loop(port: str, letters: str, seconds: float, progress: Progress, done: int) -> dict:
    """Run the exchange ``letters`` (``"ND"`` or ``"NED"``) for ``seconds``."""
    rtts: dict[str, list[float]] = {c: [] for c in letters}
    cycle_times: list[float] = []
    with KheperaClient(port, BAUD, timeout=0.5, retries=0) as client:
        client.firmware()
        start = time.perf_counter()
        while time.perf_counter() - start < seconds:
            t0 = time.perf_counter()
            for c in letters:
                if c == "N":
                    client.read_ir()
                elif c == "E":
                    client.read_speeds()
                else:
                    client.set_speeds(*COMMAND)
                rtts[c].append(client.stats.last_rtt)
            cycle_times.append(time.perf_counter() - t0)
            progress.update(done, f"{letters} {len(cycle_times)} cycles")
        client.stop()
        errors = client.stats.timeouts + client.stats.protocol_errors
    cycles = np.array(cycle_times)
    return {
        "cycles": len(cycles),
        "cycles_per_s": len(cycles) / cycles.sum(),
        "cycle_ms": {"mean": cycles.mean() * 1e3, "p50": np.median(cycles) * 1e3,
                     "p99": np.percentile(cycles, 99) * 1e3, "max": cycles.max() * 1e3},
        "rtt_ms": {c: {"mean": np.mean(v) * 1e3, "p50": np.median(v) * 1e3,
                       "p99": np.percentile(v, 99) * 1e3} for c, v in rtts.items()},
        "errors": errors,
    }  # fmt: skip


def node_loop(port: str, rate_hz: float, seconds: float, max_in_flight: int = 1) -> dict:
    """The node in-process at ``rate_hz`` for ``seconds``: its loop rate, cycles and the age of
    each reading when published (from its request's writing)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions

    from khepera_driver.node import KheperaDriver

    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = KheperaDriver(
        context=context,
        parameter_overrides=[
            Parameter("port", value=port),
            Parameter("rate_hz", value=rate_hz),
            Parameter("command_timeout", value=1e6),
            Parameter("max_in_flight", value=max_in_flight),
        ],
    )
    ages: list[float] = []
    publish_ir = node.publish_ir

    def timed_publish_ir(ir: Any, sent_at: float) -> int:  # the age of each reading published
        ages.append(time.monotonic() - sent_at)
        return publish_ir(ir, sent_at)

    node.publish_ir = timed_publish_ir  # type: ignore[method-assign]  # the cycle's events
    # The benchmark's wheel command (5-digit fields, as in the client loops), as if it came
    # from wheel_cmd; the watchdog is out of the way.
    speed = COMMAND[0] / 218720.0  # firmware 3.0 units per m/s
    node.cycle.accept(speed, -speed, "benchmark")
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    deadline = time.monotonic() + 10.0
    while node.cycle.counts["cycles"] == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    first, t0 = node.cycle.counts["cycles"], time.monotonic()
    ages.clear()
    time.sleep(seconds)
    cycles, elapsed = node.cycle.counts["cycles"] - first, time.monotonic() - t0
    age = np.array(ages) * 1e3 if ages else np.array([np.nan])
    rate_window = node.cycle.loop_rate()
    rtt = node.stats.mean_rtt
    stop.set()
    thread.join(2.0)
    node.close()
    executor.shutdown()
    node.destroy_node()
    context.try_shutdown()
    return {"rate_hz": rate_hz, "max_in_flight": max_in_flight, "cycles_per_s": cycles / elapsed,
            "diagnostics_rate_hz": rate_window, "rtt_mean_ms": rtt * 1e3, "cycles": cycles,
            "reading_age_ms": {"p50": float(np.median(age)), "p95": float(np.percentile(age, 95)),
                               "max": float(age.max())}}  # fmt: skip


def plot(results: dict[str, Any], path: Path) -> None:
    plt = pyplot()
    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(16, 4))
    lat = [p["latency_ms"] for p in results["points"]]
    for key, label in (("N+D", "N + D (client)"), ("N+E+D", "N + E + D (node's cycle)")):
        ax.plot(lat, [p[key]["cycles_per_s"] for p in results["points"]], "o-", label=label)
    ax.axhline(20, color="tab:red", ls="--", label="target 20 Hz")
    limit = results["baud_limit_hz"]["N+D"]
    ax.axhline(limit, color="tab:gray", ls=":", label=f"115200-baud limit, N + D ({limit:.0f} Hz)")
    ax.set_yscale("log")
    ax.set_xlabel("added latency per request (ms)")
    ax.set_ylabel("cycles per second")
    ax.set_title("driver loop against the stand-in at 115200 baud")
    ax.legend(fontsize=8)
    first = results["points"][0]["N+D"]["rtt_ms"]
    names = list(first)
    bx.bar(names, [first[n]["p50"] for n in names], color="tab:blue", label="median")
    bx.scatter(names, [first[n]["p99"] for n in names], color="black", zorder=3, label="p99")
    wire = results["wire_ms"]
    bx.scatter(names, [wire[n] for n in names], marker="_", s=400, color="tab:red",
               zorder=3, label="wire time at 115200 baud")  # fmt: skip
    bx.set_ylabel("round trip (ms)")
    bx.set_title("round trips, no added latency")
    bx.legend(fontsize=8)
    rows = results["bluetooth"]
    for flight, style in ((1, "s--"), (results["max_in_flight"], "o-")):
        mine = [r for r in rows if r["max_in_flight"] == flight]
        rtt = [r["round_trip_ms"] for r in mine]
        label = "stop-and-wait" if flight == 1 else f"pipelined ({flight} in flight)"
        line = cx.plot(rtt, [r["cycles_per_s"] for r in mine], style, label=label)[0]
        for r in mine:
            cx.annotate(f"{r['reading_age_ms']['p95']:.0f} ms", (r["round_trip_ms"],
                        r["cycles_per_s"]), textcoords="offset points", xytext=(4, 4),
                        fontsize=7, color=line.get_color())  # fmt: skip
    cx.axhline(20, color="tab:red", ls="--", label="rate_hz 20")
    cx.axhline(15, color="tab:gray", ls=":", label="15 Hz (the target at 120 ms)")
    cx.set_xlabel("round trip of the delay line (ms)")
    cx.set_ylabel("readings published per second")
    cx.set_ylim(0, 22)
    cx.set_xlim(min(BLUETOOTH_MS) - 10, max(BLUETOOTH_MS) + 20)
    cx.set_title("the node over Bluetooth round trips (labels: reading age p95)")
    cx.legend(fontsize=8)
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    p = parser(NAME, __doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=2.0, help="seconds per measured point (2)")
    p.add_argument("--max-in-flight", type=int, default=12,
                   help="the pipelined rows' max_in_flight (12)")  # fmt: skip
    p.add_argument("--jitter", type=float, default=0.0,
                   help="ms of uniform random delay added to the Bluetooth rows' round trips")
    args = p.parse_args(argv)
    if args.seconds <= 0 or not 2 <= args.max_in_flight <= 64 or args.jitter < 0:
        p.error("--seconds must be > 0, --max-in-flight in 2..64, --jitter >= 0")
    announce(NAME, {"seed": args.seed, "baud": BAUD, "latencies_ms": list(LATENCIES_MS),
                    "bluetooth_ms": list(BLUETOOTH_MS), "max_in_flight": args.max_in_flight,
                    "jitter_ms": args.jitter, "seconds": args.seconds, "command": COMMAND,
                    "out": args.out})  # fmt: skip
    rng = np.random.default_rng(args.seed)
    t_start = time.perf_counter()
    points = []
    progress = Progress("points", 2 * len(LATENCIES_MS) + 2 + 2 * len(BLUETOOTH_MS))
    done = 0
    wire_bytes: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        link = Path(tmp) / "rfcomm0"
        for latency_ms in LATENCIES_MS:
            point: dict[str, Any] = {"latency_ms": latency_ms}
            for letters, key in (("ND", "N+D"), ("NED", "N+E+D")):
                peer, counts = make_peer(link, rng, latency_ms / 1000)
                try:
                    point[key] = client_loop(peer.port, letters, args.seconds, progress, done)
                finally:
                    peer.close()
                done += 1
                progress.update(done, f"{key} at +{latency_ms:g} ms")
                if latency_ms == 0:
                    for c, (n, b) in counts.items():
                        if n:
                            wire_bytes[c] = b / n
            points.append(point)
        nodes = []
        for rate in (20.0, 1000.0):
            peer, _ = make_peer(link, rng, 0.0)
            try:
                nodes.append(node_loop(peer.port, rate, args.seconds))
            finally:
                peer.close()
            done += 1
            progress.update(done, f"node at {rate:g} Hz")
        bluetooth = []
        for rtt_ms in BLUETOOTH_MS:
            for flight in (1, args.max_in_flight):
                peer, _ = make_peer(link, rng, rtt_ms / 1000, args.jitter / 1000)
                try:
                    row = node_loop(peer.port, 20.0, args.seconds, flight)
                finally:
                    peer.close()
                bluetooth.append({"round_trip_ms": rtt_ms, "jitter_ms": args.jitter, **row})
                done += 1
                progress.update(done, f"node at {rtt_ms:g} ms, max_in_flight {flight}")
    bits = {c: 10 * b for c, b in wire_bytes.items()}
    wire_ms = {c: b / BAUD * 1e3 for c, b in bits.items()}
    limit = {"N+D": BAUD / (bits["N"] + bits["D"]),
             "N+E+D": BAUD / (bits["N"] + bits["E"] + bits["D"])}  # fmt: skip
    results = {
        "benchmark": NAME, "seed": args.seed, "baud": BAUD, "seconds_per_point": args.seconds,
        "bytes_per_exchange": wire_bytes, "wire_ms": wire_ms, "baud_limit_hz": limit,
        "points": points, "node": nodes, "max_in_flight": args.max_in_flight,
        "bluetooth": bluetooth, "wall_s": time.perf_counter() - t_start,
    }  # fmt: skip
    print("  wire bytes per exchange (command + reply): "
          + ", ".join(f"{c} {b:.1f}" for c, b in wire_bytes.items()))  # fmt: skip
    print(f"  115200-baud limit: N + D {limit['N+D']:.0f} Hz, N + E + D {limit['N+E+D']:.0f} Hz")
    for point in points:
        nd, ned = point["N+D"], point["N+E+D"]
        print(f"  +{point['latency_ms']:>4g} ms: N + D {nd['cycles_per_s']:7.1f} Hz "
              f"(N {nd['rtt_ms']['N']['p50']:.2f} ms, D {nd['rtt_ms']['D']['p50']:.2f} ms median, "
              f"cycle p99 {nd['cycle_ms']['p99']:.2f} ms), "
              f"N + E + D {ned['cycles_per_s']:7.1f} Hz, "
              f"errors {nd['errors'] + ned['errors']}")  # fmt: skip
    for node in nodes:
        print(f"  node at rate_hz {node['rate_hz']:g}: {node['cycles_per_s']:.1f} cycles/s "
              f"(diagnostics {node['diagnostics_rate_hz']:.1f} Hz, "
              f"mean round trip {node['rtt_mean_ms']:.2f} ms)")  # fmt: skip
    for row in bluetooth:
        age = row["reading_age_ms"]
        print(f"  node at rate_hz 20, {row['round_trip_ms']:g} ms round trips, max_in_flight "
              f"{row['max_in_flight']:>2}: {row['cycles_per_s']:5.1f} readings/s, reading age "
              f"median {age['p50']:.0f} ms, p95 {age['p95']:.0f} ms, "
              f"max {age['max']:.0f} ms")  # fmt: skip
    path = write_results(args.out, results)
    plot(results, args.out / f"{NAME}.png")
    print(f"{NAME}: wrote {path} and {args.out / f'{NAME}.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
