"""Benchmark: the recorder's memory over a long recording, with and without its chunk bound.

The recorder's file writer (``gpfrl_bringup.recorder.RollingWriter``, no ROS) is fed
``--rate`` messages a second of ``--bytes`` bytes (simulated time: as fast as it can) and
flushed once a simulated second, as ``mcap_record`` does with ``flush_period`` 1; its Python
memory (``tracemalloc``) is sampled every simulated minute. The mcap writer keeps an index
entry per chunk until the file is finished, so memory grows with the chunks written; files
roll after ``MAX_CHUNKS_PER_FILE`` chunks, which bounds it. ``--max-chunks`` lowers that bound so
that the plateau shows within minutes; ``--max-chunks 0`` turns it off (the growth without it).

Run: ``source tools/env.sh && python -m benchmarks.recorder_memory [--minutes 30]
[--max-chunks 300]``; writes results.json and recorder_memory.png under
``runs/bench/recorder_memory``.
"""

from __future__ import annotations

import tempfile
import time
import tracemalloc
from pathlib import Path
from typing import Any

from benchmarks.common import Progress, announce, parser, pyplot, save_figure, write_results
from gpfrl_bringup import recorder
from gpfrl_bringup.mcap_schemas import message_definition

NAME = "recorder_memory"
TYPE = "std_msgs/msg/Float32MultiArray"  # the size of an IR reading message


def run(minutes: int, rate: int, size: int, max_chunks: int, out: Path) -> dict[str, Any]:
    """Memory (MB) after each simulated minute, and the files written."""
    saved = recorder.MAX_CHUNKS_PER_FILE
    recorder.MAX_CHUNKS_PER_FILE = max_chunks if max_chunks > 0 else 2**62
    try:
        files = recorder.RollingWriter(recorder.RecorderSettings(output=str(out)), "bench")
        files.add_topic(recorder.TopicStats("/ir", TYPE, message_definition(TYPE), "[]", 1, 1))
        data, t = bytes(size), 0
        tracemalloc.start()
        memory = []
        progress = Progress("minutes", minutes)
        for minute in range(minutes):
            for _ in range(60):
                for _ in range(rate):
                    t += 10**9 // rate
                    files.write("/ir", data, t, t)
                files.flush()
            memory.append(tracemalloc.get_traced_memory()[0] / 1e6)
            progress.update(minute + 1, f"{memory[-1]:.2f} MB, {len(files.paths)} file(s)")
        tracemalloc.stop()
        files.close()
        return {"max_chunks": max_chunks, "memory_mb": memory, "files": len(files.paths)}
    finally:
        recorder.MAX_CHUNKS_PER_FILE = saved


def main(argv: list[str] | None = None) -> int:
    p = parser(NAME, __doc__.splitlines()[0])
    p.add_argument("--minutes", type=int, default=30, help="simulated minutes (30)")
    p.add_argument("--rate", type=int, default=1500, help="messages per second (1500)")
    p.add_argument("--bytes", type=int, default=80, help="bytes per message (80)")
    p.add_argument("--max-chunks", type=int, default=300,
                   help="chunks per file for the bounded run (300; the recorder's own: "
                   f"{recorder.MAX_CHUNKS_PER_FILE})")  # fmt: skip
    args = p.parse_args(argv)
    if args.minutes < 2 or args.rate < 1 or args.bytes < 1 or args.max_chunks < 1:
        p.error("--minutes >= 2, --rate, --bytes and --max-chunks >= 1")
    announce(NAME, {"seed": args.seed, "minutes": args.minutes, "rate": args.rate,
                    "bytes": args.bytes, "max_chunks": args.max_chunks,
                    "out": args.out})  # fmt: skip
    start = time.perf_counter()
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for max_chunks in (0, args.max_chunks):
            folder = Path(tmp) / f"chunks-{max_chunks}"
            runs.append(run(args.minutes, args.rate, args.bytes, max_chunks, folder))
    for r in runs:
        m = r["memory_mb"]
        label = "no bound" if r["max_chunks"] == 0 else f"{r['max_chunks']} chunks a file"
        print(f"  {label}: {m[0]:.2f} MB after 1 min, {m[-1]:.2f} MB after {len(m)} min "
              f"({(m[-1] - m[0]) / (len(m) - 1):.3f} MB/min), peak {max(m):.2f} MB, "
              f"{r['files']} file(s)")  # fmt: skip
    results = {"benchmark": NAME, "seed": args.seed, "rate": args.rate, "bytes": args.bytes,
               "minutes": args.minutes, "runs": runs,
               "wall_s": time.perf_counter() - start}  # fmt: skip
    path = write_results(args.out, results)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for r in runs:
        label = "no bound" if r["max_chunks"] == 0 else f"rolled every {r['max_chunks']} chunks"
        ax.plot(range(1, len(r["memory_mb"]) + 1), r["memory_mb"], "o-", ms=3, label=label)
    ax.set_xlabel("simulated minutes")
    ax.set_ylabel("traced memory (MB)")
    ax.set_title(f"recorder file writer at {args.rate} msg/s of {args.bytes} B, flushed 1/s")
    ax.legend()
    save_figure(fig, args.out / f"{NAME}.png")
    print(f"{NAME}: wrote {path} and {args.out / f'{NAME}.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
