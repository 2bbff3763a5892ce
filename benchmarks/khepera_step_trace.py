"""What a Khepera run does step by step in a window of time: regions, P, wheels, rules.

One run of :mod:`benchmarks.khepera_learning` (a variant learning from its start in the
generated world ``CHARACTER:SEED``, its random start pose, learner and simulator seed
``SEED``) is traced from ``--start`` to ``--end`` simulated seconds: every ``--every`` steps
the pose, the ring readings, the task's inputs (the regions), the agents' action
probabilities P, the commanded wheel speeds, the circling term's averaged turn and the rule
that fires most. It is how the loops of the cluttered rooms were read
(benchmarks/khepera_learning.md). Tuning seeds only (0-99).

    python -m benchmarks.khepera_step_trace --variant front3 --world cluttered --seed 1 \\
        --start 240 --end 252

It writes ``runs/bench/khepera_step_trace/results.json`` and ``step_trace.png`` (the window's
path in the world, and P and the regions against time).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from benchmarks import common
from benchmarks.khepera_learning import (
    PERIOD,
    TRIED,
    VARIANTS,
    require_tuning_seed,
    resolve_world,
    start_pose,
    variant_task_file,
)
from benchmarks.khepera_rule_trace import rule_labels
from gpfrl_bringup import figures
from gpfrl_bringup.in_process import KheperaInProcess
from gpfrl_sim.khepera import worldgen


def trace(variant: str, world: str, seed: int, start_s: float, end_s: float,
          every: int) -> list[dict[str, Any]]:  # fmt: skip
    """The rows of the window ``[start_s, end_s)`` (simulated seconds), one every ``every``
    steps, of a learning run of ``variant`` in ``world`` with ``seed``."""
    w = resolve_world(world)
    loop = KheperaInProcess(w, seed, variant_task_file(variant), start=start_pose(w, seed))
    learner, task = loop.learner, loop.runner.task
    labels = rule_labels(learner)
    rows: list[dict[str, Any]] = []
    for i in range(round(end_s / PERIOD)):
        cycle = loop.cycle()
        if cycle.time < start_s or i % every:
            continue
        M = np.asarray(learner.M)
        j = int(np.argmax(M))
        rows.append({
            "t": round(cycle.time, 3),
            "pose": [round(cycle.pose[0], 4), round(cycle.pose[1], 4),
                     round(math.degrees(cycle.pose[2]), 1)],
            "collisions": cycle.collisions,
            "ring": np.round(np.asarray(loop.published.proximity[: task.n_sensors]), 3).tolist(),
            "regions": np.round(np.asarray(learner.state.x), 4).tolist(),
            "P": np.round(np.asarray(learner.P), 3).tolist(),
            "wheels": np.round(task.last_command, 4).tolist(),
            "turn_average": round(task.averaged_turn, 4),
            "rule": labels[j], "rule_share": round(float(M[j] / M.sum()), 3),
        })  # fmt: skip
    return rows


def plot(path: Any, world: str, rows: list[dict[str, Any]], agents: list[str],
         regions: list[str], title: str) -> None:  # fmt: skip
    plt = common.pyplot()
    fig = plt.figure(figsize=(12, 5.5))
    ax = fig.add_subplot(1, 2, 1)
    figures.draw_world(ax, resolve_world(world))
    xy = np.array([r["pose"][:2] for r in rows])
    t = np.array([r["t"] for r in rows])
    line = ax.scatter(xy[:, 0], xy[:, 1], c=t, s=6, cmap="viridis")
    ax.plot(xy[:, 0], xy[:, 1], lw=0.5, color="0.5")
    pad = 0.3
    ax.set_xlim(xy[:, 0].min() - pad, xy[:, 0].max() + pad)
    ax.set_ylim(xy[:, 1].min() - pad, xy[:, 1].max() + pad)
    ax.set_aspect("equal")
    fig.colorbar(line, ax=ax, label="simulated s", shrink=0.7)
    ax.set_title(title, fontsize=9)
    top = fig.add_subplot(2, 2, 2)
    for k, name in enumerate(agents):
        top.plot(t, [r["P"][k] for r in rows], label=name)
    top.set_ylabel("P (eq. 5.4)")
    top.set_ylim(-0.02, 1.02)
    top.legend(fontsize=7, ncol=4)
    low = fig.add_subplot(2, 2, 4, sharex=top)
    for k, name in enumerate(regions):
        low.plot(t, [r["regions"][k] for r in rows], label=name)
    low.set_ylabel("region reading")
    low.set_xlabel("simulated s")
    low.legend(fontsize=7, ncol=4)
    common.save_figure(fig, path, dpi=100)


def main(argv: list[str] | None = None) -> int:
    parser = common.parser("khepera_step_trace", __doc__.splitlines()[0], default_seed=1)
    parser.add_argument("--variant", default="default", choices=[*VARIANTS, *TRIED])
    parser.add_argument("--world", default="cluttered", choices=list(worldgen.CHARACTERS),
                        help="the generated world's character (cluttered)")
    parser.add_argument("--start", type=float, default=240.0, help="window start, s (240)")
    parser.add_argument("--end", type=float, default=252.0, help="window end, s (252)")
    parser.add_argument("--every", type=int, default=4, help="a row every N steps (4: 0.2 s)")
    args = parser.parse_args(argv)
    require_tuning_seed(parser, args.seed)
    if not 0.0 <= args.start < args.end <= 3600.0:
        parser.error(f"--start and --end: 0 <= start < end <= 3600 s, got {args.start} and "
                     f"{args.end}")  # fmt: skip
    if args.every < 1:
        parser.error(f"--every must be at least 1, got {args.every}")
    world = f"{args.world}:{args.seed}"
    params = {"variant": args.variant, "world": world, "seed": args.seed, "start_s": args.start,
              "end_s": args.end, "every": args.every, "control_period_s": PERIOD,
              "out": args.out}  # fmt: skip
    common.announce("khepera_step_trace", params)
    rows = trace(args.variant, world, args.seed, args.start, args.end, args.every)
    cfg = variant_task_file(args.variant).learner
    agents, regions = list(cfg.agents), [i.name for i in cfg.inputs]
    print(f"  {'t':>7} {'x':>6} {'y':>6} {'head':>5}  regions ({', '.join(regions)}) | P "
          f"({', '.join(agents)}) | wheels (m/s) | T | rule (share)")  # fmt: skip
    for r in rows:
        print(f"  {r['t']:7.2f} {r['pose'][0]:6.3f} {r['pose'][1]:6.3f} {r['pose'][2]:5.0f}  "
              f"{r['regions']} | {r['P']} | {r['wheels']} | {r['turn_average']:+.2f} | "
              f"{r['rule']} ({r['rule_share']:.2f})")  # fmt: skip
    results = {"benchmark": "khepera_step_trace", "parameters": params, "agents": agents,
               "regions": regions, "rows": rows}  # fmt: skip
    path = common.write_results(args.out, results)
    plot(args.out / "step_trace.png", world, rows, agents, regions,
         f"{args.variant} learning in {world}, {args.start:g}-{args.end:g} s")  # fmt: skip
    print(f"khepera_step_trace: wrote {path} and step_trace.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
