"""Benchmark: how much faster than real time the simulated Khepera III runs on one core.

Simulated seconds per wall second with the 11 IR sensors read at every 20 ms step, in the
``arena`` world, with the robot roaming (seeded random wheel speeds held for 1 s each, so it
also meets walls and obstacles and the collision code runs):

* ``simulator``: :class:`gpfrl_sim.khepera.robot_sim.KheperaSim` driven directly (``step`` +
  ``sense`` per step);
* ``protocol``: the same through :class:`~gpfrl_sim.khepera.protocol_server.ProtocolServer`,
  as the node answers the driver in ``step_on_request`` mode: a ``D`` line when the speeds
  change and an ``N`` line per step (encoded as the driver does, framed and parsed by the
  shared robot side of :mod:`khepera3`, formatted; no pseudo-terminal, no ROS).

The process is pinned to one CPU where the OS allows. Target: at least 100x real time. Writes
``results.json`` and ``khepera_sim_speed.png`` under ``--out``
(default ``runs/bench/khepera_sim_speed``).

Run: ``python -m benchmarks.khepera_sim_speed [--seed S] [--seconds T] [--out DIR]``.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import numpy as np

from benchmarks.common import Progress, announce, parser, pyplot, save_figure, write_results
from gpfrl_core.jit import JIT_ENABLED
from gpfrl_sim.khepera.protocol_server import ProtocolServer
from gpfrl_sim.khepera.robot_sim import KheperaSim
from gpfrl_sim.khepera.world import load_world
from khepera3.protocol import encode_read_ir, encode_set_speed

NAME = "khepera_sim_speed"
STEP = 0.02  # s
TARGET = 100.0  # x real time


def speeds(rng: np.random.Generator, n: int) -> np.ndarray:
    """Wheel speeds (firmware units) for ``n`` one-second segments: mostly forward."""
    forward = rng.uniform(5000, 20000, (n, 1))
    turn = rng.uniform(-8000, 8000, (n, 1))
    return np.hstack([forward - turn, forward + turn])


def plan(seed: int, seconds: float) -> tuple[int, int, np.ndarray]:
    """A run's steps, the steps of one one-second segment, and every segment's wheel speeds."""
    steps = round(seconds / STEP)
    per_segment = round(1.0 / STEP)
    return steps, per_segment, speeds(np.random.default_rng(seed), steps // per_segment + 1)


def figures(steps: int, wall: float, collisions: int) -> dict:
    """What a run of ``steps`` steps in ``wall`` seconds reports."""
    return {"steps": steps, "wall_s": wall, "sim_s": steps * STEP, "collisions": collisions,
            "real_time_factor": steps * STEP / wall, "us_per_step": wall / steps * 1e6}  # fmt: skip


def timed(label: str, seed: int, seconds: float, set_speeds: Callable[[float, float], object],
          step: Callable[[], object]) -> tuple[int, float]:  # fmt: skip
    """Run the plan of ``seed``: ``set_speeds`` at each segment's start, ``step`` per step.
    Returns the steps and the wall time they took."""
    steps, per_segment, table = plan(seed, seconds)
    progress = Progress(label, steps)
    t0 = time.perf_counter()
    for k in range(steps):
        if k % per_segment == 0:
            set_speeds(*table[k // per_segment])
            progress.update(k)
        step()
    wall = time.perf_counter() - t0
    progress.update(steps)
    return steps, wall


def run_simulator(world_name: str, seed: int, seconds: float, label: str) -> dict:
    sim = KheperaSim(load_world(world_name), seed=seed)

    def step() -> None:
        sim.step(STEP)
        sim.sense()

    step()  # compile (or load the cache) outside the timing
    sim.reset()
    steps, wall = timed(label, seed, seconds, sim.set_speeds, step)
    return figures(steps, wall, sim.collisions)


def run_protocol(world_name: str, seed: int, seconds: float, label: str) -> dict:
    sim = KheperaSim(load_world(world_name), seed=seed)
    server = ProtocolServer(sim, before_sensing=lambda: sim.step(STEP))
    replies: list[bytes] = []

    def set_speeds(left: float, right: float) -> None:  # whole firmware units, as the driver
        replies.extend(server.feed(encode_set_speed(round(left), round(right))))

    def step() -> None:
        replies.extend(server.feed(encode_read_ir()))

    step()
    sim.reset()
    replies.clear()
    steps, wall = timed(label, seed, seconds, set_speeds, step)
    segments = (steps + round(1.0 / STEP) - 1) // round(1.0 / STEP)
    assert server.errors == 0 and len(replies) == steps + segments
    return figures(steps, wall, sim.collisions)


def plot(results: dict, path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.2))
    names = list(results)
    values = [results[n]["real_time_factor"] for n in names]
    bars = ax.barh(names, values, color=["#4c72b0", "#55a868"])
    ax.axvline(TARGET, color="#c44e52", linestyle="--", label=f"target {TARGET:g}x")
    for bar, v in zip(bars, values, strict=True):
        ax.text(v, bar.get_y() + bar.get_height() / 2, f" {v:,.0f}x", va="center")
    ax.set_xscale("log")
    ax.set_xlabel("simulated s per wall s (11 sensors, 20 ms step, one core)")
    ax.set_title("Simulated Khepera III speed")
    ax.legend(loc="lower right")
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    p = parser(NAME, __doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=600.0, help="simulated seconds per run")
    p.add_argument("--world", default="arena")
    args = p.parse_args(argv)
    if args.seconds < 10:
        p.error("--seconds must be at least 10")
    cpu = None
    if hasattr(os, "sched_setaffinity"):
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
    announce(NAME, {"seed": args.seed, "world": args.world, "seconds": args.seconds,
                    "step": STEP, "sensors": 11, "cpu": cpu, "numba": JIT_ENABLED,
                    "out": args.out})  # fmt: skip
    results = {
        "simulator": run_simulator(args.world, args.seed, args.seconds, "simulator"),
        "protocol": run_protocol(args.world, args.seed, args.seconds, "protocol "),
    }
    for name, r in results.items():
        print(
            f"  {name:<10} {r['real_time_factor']:>10,.0f} x real time "
            f"({r['us_per_step']:.1f} us per 20 ms step, {r['collisions']} collisions)"
        )
    ok = all(r["real_time_factor"] >= TARGET for r in results.values())
    path = write_results(
        args.out,
        {
            "benchmark": NAME,
            "seed": args.seed,
            "world": args.world,
            "step_s": STEP,
            "cpu": cpu,
            "jit": JIT_ENABLED,
            "target": TARGET,
            "meets_target": ok,
            "runs": results,
        },
    )
    plot(results, args.out / f"{NAME}.png")
    print(f"{NAME}: {'meets' if ok else 'MISSES'} the {TARGET:g}x target; wrote {path} and "
          f"{args.out / (NAME + '.png')}")  # fmt: skip
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
