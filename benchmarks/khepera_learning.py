"""Khepera III obstacle avoidance: the dissertation's figure (learned in about 350 steps,
collisions ending after about 16 s; section 6.2.2.4, Fig. 6.22) over seeds and worlds.

Each run is the ROS graph of ``make demo`` in one process
(``gpfrl_bringup.in_process``): the simulator's protocol server advancing one 50 ms control
period per ``N`` in its 20 ms steps, the driver's own lock-step cycle (wheel speeds in whole
firmware units, readings as the float32 ``ir/proximity`` carries them) and the learning node's
task (``gpfrl_core.tasks.KheperaAvoidance``: eq. 6.3 regions, rewards, eq. 6.7 wheel speeds)
and runner, with the demo's seeds (simulator and learner): for one seed a run takes the same
path as ``make demo`` (``tests/test_khepera_in_process.py``). Variants compared
(:data:`VARIANTS`):

* ``printed``: ``tasks/khepera_printed.yaml``, appendix D as printed;
* ``default``: ``tasks/khepera_avoidance.yaml``, the node's default
  (``learners/khepera_improved.yaml`` and a progress reward);
* ``stall``: the default with a stall penalty (``stall: 1``: -1 for the forward agent when the
  wheels report under a quarter of the commanded speed);
* ``explore``: the default with stochastic exploration where the critic's prediction falls
  below a baseline (``exploration: predicted_failure``, ``sigma0`` 0.2, ``baseline`` 0.05).

Reported per run: collisions per minute, the step and time of the last collision (learned when
no collision follows), distance travelled, forward progress (rocking makes none), the distance
per minute (a minute under 0.5 m is a stall: standing still, pushing a wall, spinning in place).

Run: ``python -m benchmarks.khepera_learning [--seeds 10] [--minutes 5] [--seed S]
[--variants default stall]``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from benchmarks import common
from gpfrl_bringup.in_process import GraphSettings, KheperaInProcess
from gpfrl_core.tasks import TaskFile, load_task_file, shipped_task_file

PERIOD = GraphSettings().control_period  # s per cycle (one reading, learning step, command)
DISSERTATION = {"steps_to_learn": 350, "seconds_to_learn": 7.0, "collisions_end_s": 16.0}
STALL_METRES_PER_MINUTE = 0.5  # a minute with less travel than this is a stall
#: name -> (shipped task file, overrides of its settings, overrides of its learner sections)
VARIANTS: dict[str, tuple[str, dict[str, Any], dict[str, dict[str, Any]]]] = {
    "printed": ("khepera_printed", {}, {}),
    "default": ("khepera_avoidance", {}, {}),
    "stall": ("khepera_avoidance", {"stall": 1.0}, {}),
    "explore": ("khepera_avoidance", {}, {
        "exploration": {"width": "predicted_failure", "sigma0": 0.2, "baseline": 0.05}}),
}  # fmt: skip


def variant_task_file(name: str) -> TaskFile:
    """The task file of variant ``name`` with its overrides applied."""
    file, settings, learner = VARIANTS[name]
    tf = load_task_file(shipped_task_file(file))
    return dataclasses.replace(tf, learner=tf.learner.replace(**learner),
                               settings=dataclasses.replace(tf.settings, **settings))  # fmt: skip


def run(variant: str, world: str, seed: int, minutes: float) -> dict[str, Any]:
    """One run; the metrics of the module docstring. Cycle ``i``'s ``N`` moves the robot for
    one period (with the answer to reading ``i - 1``; at rest in the first), then reads."""
    loop = KheperaInProcess(world, seed, variant_task_file(variant))
    steps = round(minutes * 60.0 / PERIOD)
    per_min = round(60.0 / PERIOD)
    collisions: list[int] = []
    dist_min: list[float] = []
    last_collision_step = -1
    seen = 0
    distance = forward = minute_dist = 0.0
    prev = loop.start_pose
    for i in range(steps):
        cycle = loop.cycle()
        if cycle.collisions != seen:
            seen = cycle.collisions
            last_collision_step = i
        dx, dy = cycle.pose[0] - prev[0], cycle.pose[1] - prev[1]
        step = math.hypot(dx, dy)
        distance += step
        minute_dist += step
        forward += dx * math.cos(prev[2]) + dy * math.sin(prev[2])
        prev = cycle.pose
        if (i + 1) % per_min == 0:
            collisions.append(seen - sum(collisions))
            dist_min.append(round(minute_dist, 3))
            minute_dist = 0.0
    return {
        "variant": variant, "world": world, "seed": seed, "collisions_per_minute": collisions,
        "last_collision_step": last_collision_step,
        "last_collision_s": (last_collision_step + 1) * PERIOD if last_collision_step >= 0 else 0.0,
        "distance_m": round(distance, 3), "forward_m": round(forward, 3),
        "distance_per_minute": dist_min,
    }  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = common.parser("khepera_learning", __doc__.splitlines()[0], default_seed=400)
    parser.add_argument("--seeds", type=int, default=10, help="runs per variant and world (10)")
    parser.add_argument("--minutes", type=float, default=5.0, help="simulated minutes (5)")
    parser.add_argument("--worlds", nargs="+", default=["arena", "corridor"])
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.minutes < 1:
        parser.error("--seeds and --minutes must be at least 1")
    params = {"variants": args.variants, "worlds": args.worlds, "seeds": args.seeds,
              "first_seed": args.seed, "minutes": args.minutes, "control_period_s": PERIOD,
              "out": args.out}  # fmt: skip
    common.announce("khepera_learning", params)
    jobs = [(v, w, args.seed + k, args.minutes) for v in args.variants for w in args.worlds
            for k in range(args.seeds)]  # fmt: skip
    progress = common.Progress("runs", len(jobs))
    t0 = time.perf_counter()
    runs: list[dict[str, Any]] = []
    with ProcessPoolExecutor(max_workers=min(4, os.cpu_count() or 1)) as pool:
        for r in pool.map(run, *zip(*jobs, strict=True)):
            runs.append(r)
            progress.update(len(runs))
    summary: dict[str, Any] = {}
    for t in args.variants:
        for w in args.worlds:
            rs = [r for r in runs if r["variant"] == t and r["world"] == w]
            def mean(get: Any, rs: list[dict[str, Any]] = rs) -> float:
                return float(np.mean([get(r) for r in rs]))

            s = summary[f"{t}/{w}"] = {
                "collisions_first_minute": mean(lambda r: r["collisions_per_minute"][0]),
                "collisions_last_minute": mean(lambda r: r["collisions_per_minute"][-1]),
                "last_collision_s_mean": mean(lambda r: r["last_collision_s"]),
                "last_collision_step_mean": mean(lambda r: r["last_collision_step"]),
                "distance_m_mean": mean(lambda r: r["distance_m"]),
                "forward_m_mean": mean(lambda r: r["forward_m"]),
                "last_minute_distance_m_mean": mean(lambda r: r["distance_per_minute"][-1]),
                "collisions_after_first_minute_mean": mean(
                    lambda r: sum(r["collisions_per_minute"][1:])),
                "runs_falling_3x": sum(
                    r["collisions_per_minute"][0] >= max(1, 3 * r["collisions_per_minute"][-1])
                    for r in rs),
                "runs_with_a_stalled_minute": sum(
                    min(r["distance_per_minute"]) < STALL_METRES_PER_MINUTE for r in rs),
                "stalled_minutes": sum(
                    sum(d < STALL_METRES_PER_MINUTE for d in r["distance_per_minute"]) for r in rs),
            }
            print(f"  {t:9s} {w:9s} collisions first/last minute "
                  f"{s['collisions_first_minute']:.1f}/{s['collisions_last_minute']:.1f} "
                  f"(after the first {s['collisions_after_first_minute_mean']:.1f}), fell 3x "
                  f"{s['runs_falling_3x']}/{len(rs)}, last at {s['last_collision_s_mean']:.0f} s, "
                  f"{s['distance_m_mean']:.1f} m ({s['forward_m_mean']:.1f} forward), stalled "
                  f"minutes {s['stalled_minutes']} in {s['runs_with_a_stalled_minute']}/{len(rs)} "
                  "runs")  # fmt: skip
    results = {"benchmark": "khepera_learning", "parameters": params, "dissertation": DISSERTATION,
               "summary": summary, "runs": runs, "wall_s": time.perf_counter() - t0}  # fmt: skip
    path = common.write_results(args.out, results)
    plt = common.pyplot()
    fig, axes = plt.subplots(
        1, len(args.worlds), figsize=(5 * len(args.worlds), 3.6), squeeze=False
    )
    for ax, w in zip(axes[0], args.worlds, strict=True):
        colours = ("tab:gray", "tab:blue", "tab:orange", "tab:green")
        for t, colour in zip(args.variants, colours, strict=False):
            rs = [r for r in runs if r["variant"] == t and r["world"] == w]
            mean = np.mean([r["collisions_per_minute"] for r in rs], axis=0)
            dist = np.mean([r["distance_per_minute"] for r in rs], axis=0)
            minutes = np.arange(1, len(mean) + 1)
            ax.plot(minutes, mean, "o-", color=colour, label=f"{t}: collisions")
            ax.plot(minutes, dist, "s--", color=colour, label=f"{t}: metres")
        ax.set_title(f"{w}: mean of {args.seeds} runs")
        ax.set_xlabel("simulated minute")
        ax.legend(fontsize=7)
    common.save_figure(fig, args.out / "khepera_learning.png", dpi=110)
    print(f"khepera_learning: wrote {path} and khepera_learning.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
