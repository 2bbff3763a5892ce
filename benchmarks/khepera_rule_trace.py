"""Where a frozen Khepera policy fails: the rules that fire while it learns and while frozen.

One run of :mod:`benchmarks.khepera_learning` learns for ``--minutes`` in the generated world
``SOURCE:SEED`` (its random start pose, learner and simulator seed ``SEED``), then the learned
table runs frozen for as long in ``TARGET:SEED``. Per rule it sums the normalised firing
strengths (eq. 5.5 over their total) of every step while learning, of every step while frozen,
and of the steps where a collision begins after the first frozen minute, and gives the learned
table's success probabilities (``GPFRL.rule_probabilities``). A rule that fires little while
learning and much while frozen was not taught; one that fires at the late collisions with a
high forward P was taught to drive on. Tuning seeds only (0-99).

    python -m benchmarks.khepera_rule_trace --source open --target cluttered --seed 1

It writes ``runs/bench/khepera_rule_trace/results.json`` and ``rule_trace.png``.
"""

from __future__ import annotations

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
from gpfrl_bringup.in_process import KheperaInProcess
from gpfrl_core.fuzzy import rule_grid
from gpfrl_core.learner import GPFRL
from gpfrl_sim.khepera import worldgen


def trace(variant: str, world: str, seed: int, steps: int,
          learner: GPFRL | None = None) -> dict[str, Any]:  # fmt: skip
    """``steps`` cycles in ``world`` (learning, or ``learner`` frozen): the learner, the summed
    normalised firing strengths of every step and of the steps where a collision begins after
    the first minute, and how many such collisions."""
    w = resolve_world(world)
    loop = KheperaInProcess(w, seed, variant_task_file(variant), start=start_pose(w, seed),
                            learner=learner, learning=learner is None)  # fmt: skip
    n_rules = loop.learner.n_rules
    firing, at_late = np.zeros(n_rules), np.zeros(n_rules)
    seen = late = 0
    first_minute = round(60.0 / PERIOD)
    for i in range(steps):
        cycle = loop.cycle()
        M = np.asarray(loop.learner.M)
        share = M / M.sum()
        firing += share
        if cycle.collisions != seen:
            seen = cycle.collisions
            if i >= first_minute:
                at_late += share
                late += 1
    return {"learner": loop.learner, "firing": firing / steps, "at_late": at_late,
            "late": late}  # fmt: skip


def rule_labels(learner: GPFRL) -> list[str]:
    """Each rule as its inputs' function indices, ``front1 back0 ...`` (0: the first, far)."""
    names = [i.name for i in learner.config.inputs]
    grid = rule_grid([len(i.mfs) for i in learner.config.inputs])
    offsets = np.concatenate(([0], np.cumsum([len(i.mfs) for i in learner.config.inputs])[:-1]))
    return [" ".join(f"{n}{m - o}" for n, m, o in zip(names, row, offsets, strict=True))
            for row in grid]  # fmt: skip


def plot(path: Any, labels: list[str], learn: dict[str, Any], frozen: dict[str, Any],
         agents: list[str], title: str) -> None:  # fmt: skip
    plt = common.pyplot()
    rho = learn["learner"].rule_probabilities()
    at_late = frozen["at_late"] / max(1, frozen["late"])
    fig, (ax, hm) = plt.subplots(1, 2, figsize=(13, 0.32 * len(labels) + 2),
                                 gridspec_kw={"width_ratios": [2, 1]})  # fmt: skip
    y = np.arange(len(labels))
    for k, (share, name) in enumerate(((learn["firing"], "learning"),
                                       (frozen["firing"], "frozen"),
                                       (at_late, "at the late collisions"))):  # fmt: skip
        ax.barh(y + (k - 1) * 0.27, share, height=0.27, label=name)
    ax.set_yticks(y, labels, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("share of the firing strength")
    ax.legend(loc="lower right")
    ax.set_title(title, fontsize=9)
    image = hm.imshow(rho, vmin=0.0, vmax=1.0, cmap="RdYlGn", aspect="auto")
    hm.set_xticks(range(len(agents)), agents, rotation=30, fontsize=7)
    hm.set_yticks(y, [""] * len(labels))
    for (j, k), value in np.ndenumerate(rho):
        hm.text(k, j, f"{value:.2f}", ha="center", va="center", fontsize=6)
    hm.set_title("learned P (rho) per rule and agent", fontsize=9)
    fig.colorbar(image, ax=hm, shrink=0.6)
    common.save_figure(fig, path, dpi=100)


def main(argv: list[str] | None = None) -> int:
    parser = common.parser("khepera_rule_trace", __doc__.splitlines()[0], default_seed=1)
    parser.add_argument("--variant", default="default", choices=[*VARIANTS, *TRIED])
    parser.add_argument("--source", default="open", choices=list(worldgen.CHARACTERS),
                        help="the character learned in (open)")
    parser.add_argument("--target", default="cluttered", choices=list(worldgen.CHARACTERS),
                        help="the character run frozen in (cluttered)")
    parser.add_argument("--minutes", type=float, default=5.0, help="simulated minutes (5)")
    args = parser.parse_args(argv)
    require_tuning_seed(parser, args.seed)
    if args.minutes < 1:
        parser.error("--minutes must be at least 1")
    params = {"variant": args.variant, "source": args.source, "target": args.target,
              "seed": args.seed, "minutes": args.minutes, "out": args.out}  # fmt: skip
    common.announce("khepera_rule_trace", params)
    steps = round(args.minutes * 60.0 / PERIOD)
    progress = common.Progress("runs", 2)
    learn = trace(args.variant, f"{args.source}:{args.seed}", args.seed, steps)
    progress.update(1)
    frozen = trace(args.variant, f"{args.target}:{args.seed}", args.seed, steps,
                   learner=learn["learner"])  # fmt: skip
    progress.update(2)
    learner = learn["learner"]
    labels, agents = rule_labels(learner), list(learner.config.agents)
    rho = learner.rule_probabilities()
    print(f"{args.source} -> {args.target}, seed {args.seed}: {frozen['late']} collisions after "
          f"the first frozen minute; per rule the share of the firing learning / frozen, the "
          f"summed firing at those collisions, and P ({', '.join(agents)})")  # fmt: skip
    for j, label in enumerate(labels):
        print(f"  {label:44s} {learn['firing'][j]:.4f} / {frozen['firing'][j]:.4f}  "
              f"{frozen['at_late'][j]:6.2f}  {np.round(rho[j], 2).tolist()}")  # fmt: skip
    rules = [{"rule": label, "firing_learning": learn["firing"][j],
              "firing_frozen": frozen["firing"][j], "firing_at_late_collisions":
              frozen["at_late"][j], "rho": rho[j]} for j, label in enumerate(labels)]  # fmt: skip
    results = {"benchmark": "khepera_rule_trace", "parameters": params, "agents": agents,
               "late_collisions": frozen["late"], "rules": rules}  # fmt: skip
    path = common.write_results(args.out, results)
    plot(args.out / "rule_trace.png", labels, learn, frozen, agents,
         f"{args.variant}: learned in {args.source}:{args.seed}, frozen in "
         f"{args.target}:{args.seed} ({frozen['late']} late collisions)")  # fmt: skip
    print(f"khepera_rule_trace: wrote {path} and rule_trace.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
