"""Pictures of a Khepera run and of what was learned (matplotlib, no ROS).

:func:`plot_run` draws the arena (walls and obstacles) with the robot's path coloured by time,
its start and the collisions, beside the collisions per minute and the reward;
:func:`plot_policy` draws a learned rule table: for each agent its probability of success
``rho`` (eq. 5.2) over the rules, laid out as a grid of the inputs' membership functions (for
the Khepera's four regions: front and back down the rows, front-left and front-right across).
The demo (``gpfrl_bringup.khepera_demo``) and the benchmarks draw worlds with the same code.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from khepera3 import robot

#: What a membership function's shape stands for on a proximity input (0 far, 1 touching).
SHAPE_WORDS = {"left": "far", "centre": "mid", "right": "near"}


def pyplot() -> Any:
    """matplotlib's pyplot on the Agg backend (files only, no screen needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_world(ax: Any, world: Any) -> None:
    """A :class:`gpfrl_sim.khepera.world.World`'s walls and obstacles on ``ax`` (metres,
    equal aspect, no ticks)."""
    plt = pyplot()
    for x1, y1, x2, y2 in world.segments:
        ax.plot([x1, x2], [y1, y2], color="k", lw=1.0)
    for cx, cy, r in world.circles:
        ax.add_patch(plt.Circle((cx, cy), r, color="k"))
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def draw_path(ax: Any, xy: NDArray[np.float64], minutes: NDArray[np.float64],
              start: tuple[float, float, float],
              collisions: NDArray[np.float64] | None = None) -> Any:  # fmt: skip
    """A path (n, 2) coloured by ``minutes`` (n), its start (a circle of the body's size and a
    tick for the heading) and the ``collisions`` (m, 2, red crosses); returns the line
    collection (for a colour bar)."""
    from matplotlib.collections import LineCollection

    plt = pyplot()
    segments = np.stack([xy[:-1], xy[1:]], axis=1) if len(xy) > 1 else np.zeros((0, 2, 2))
    lines = LineCollection(segments, cmap="viridis", linewidths=1.0)
    lines.set_array(minutes[1:] if len(minutes) > 1 else np.zeros(0))
    lines.set_clim(0.0, max(float(minutes[-1]) if len(minutes) else 0.0, 1e-9))
    ax.add_collection(lines)
    x, y, yaw = start
    ax.add_patch(plt.Circle((x, y), robot.BODY_DIAMETER / 2.0, fill=False, color="tab:blue",
                            lw=1.0))  # fmt: skip
    ax.plot([x, x + 0.1 * math.cos(yaw)], [y, y + 0.1 * math.sin(yaw)], color="tab:blue")
    if collisions is not None and len(collisions):
        pts = np.asarray(collisions).reshape(-1, 2)
        ax.plot(pts[:, 0], pts[:, 1], "x", color="tab:red", ms=6, mew=1.5, label="collision")
    return lines


def plot_run(path: Path, world: Any, poses: Sequence[tuple[float, float, float, float]],
             collision_times: Sequence[float], per_minute: Sequence[int],
             rewards: Sequence[tuple[float, float]], title: str) -> None:  # fmt: skip
    """The run's picture: the arena with the path (``poses``: t, x, y, yaw) and the collisions
    (at the pose of each ``collision_times``), the collisions per minute on an integer axis,
    and the reward over time (``rewards``: t, value)."""
    from matplotlib.ticker import MaxNLocator

    plt = pyplot()
    fig = plt.figure(figsize=(11, 5.6), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=(1.15, 1.0))
    arena, bars, reward = fig.add_subplot(grid[:, 0]), fig.add_subplot(grid[0, 1]), \
        fig.add_subplot(grid[1, 1])  # fmt: skip
    draw_world(arena, world)
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 4)
    if len(p):
        times = p[:, 0]
        hits = [p[min(np.searchsorted(times, t), len(p) - 1), 1:3] for t in collision_times]
        lines = draw_path(arena, p[:, 1:3], times / 60.0, (p[0, 1], p[0, 2], p[0, 3]),
                          np.asarray(hits))  # fmt: skip
        fig.colorbar(lines, ax=arena, shrink=0.6, label="simulated minute")
        if collision_times:
            arena.legend(loc="upper right", fontsize=8)
    arena.set_title("path (colour: time), start (circle), collisions (x)", fontsize=9)
    bars.bar(range(1, len(per_minute) + 1), per_minute, color="tab:red")
    bars.yaxis.set_major_locator(MaxNLocator(integer=True))
    bars.xaxis.set_major_locator(MaxNLocator(integer=True))
    bars.set_xlabel("simulated minute")
    bars.set_ylabel("collisions")
    if rewards:
        r = np.asarray(rewards, dtype=np.float64)
        k = max(1, len(r) // 200)
        n = len(r) // k * k
        reward.plot(r[:, 0], r[:, 1], color="tab:gray", lw=0.5, alpha=0.5,
                    label="reward (mean over agents)")  # fmt: skip
        if n:
            reward.plot(r[:n, 0].reshape(-1, k).mean(axis=1), r[:n, 1].reshape(-1, k).mean(axis=1),
                        color="tab:blue", label=f"mean of {k} steps")  # fmt: skip
        reward.legend(fontsize=8)
    reward.set_xlabel("simulated time (s)")
    reward.set_ylabel("reward")
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def rule_table_grid(learner: Any) -> tuple[NDArray[np.float64], list[str], list[str]]:
    """The learned ``rho`` as an array (agents, rows, columns): the rules laid out with the
    first half of the inputs down the rows and the rest across (the first input varying
    slowest, as the rules are numbered), and the rows' and columns' labels."""
    rho = learner.rule_probabilities()  # (rules, agents)
    inputs = learner.config.inputs
    sizes = [len(i.mfs) for i in inputs]
    half = max(1, len(inputs) // 2)

    def labels(chosen: Sequence[Any]) -> list[str]:
        words = [[SHAPE_WORDS.get(m.shape, str(j)) for j, m in enumerate(i.mfs)]
                 for i in chosen]  # fmt: skip
        return [", ".join(f"{i.name} {w[k]}" for i, w, k in zip(chosen, words, combo, strict=True))
                for combo in itertools.product(*(range(len(w)) for w in words))]  # fmt: skip

    rows, cols = math.prod(sizes[:half]), math.prod(sizes[half:])
    table = rho.T.reshape(len(learner.config.agents), rows, cols)
    return table, labels(inputs[:half]), labels(inputs[half:]) if cols > 1 else [""]


def plot_policy(path: Path, learner: Any, title: str) -> None:
    """Each agent's rule table as a heat map of ``rho`` (0 to 1, the value in each cell)."""
    plt = pyplot()
    table, row_labels, col_labels = rule_table_grid(learner)
    agents = list(learner.config.agents)
    ncols = 2 if len(agents) == 4 else len(agents)  # four agents: two by two
    nrows = math.ceil(len(agents) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols + 1.4, 3.6 * nrows + 0.4),
                             squeeze=False, layout="constrained")  # fmt: skip
    image = None
    for k, (ax, name) in enumerate(zip(axes.flat, agents, strict=False)):
        first_col, last_row = k % ncols == 0, k // ncols == nrows - 1
        image = ax.imshow(table[k], vmin=0.0, vmax=1.0, cmap="magma", aspect="auto")
        for (r, c), value in np.ndenumerate(table[k]):
            ax.text(c, r, f"{value:.2f}", ha="center", va="center", fontsize=7,
                    color="white" if value < 0.5 else "black")  # fmt: skip
        ax.set_title(f"agent {name}", fontsize=9)
        ax.set_xticks(range(len(col_labels)),
                      col_labels if last_row else [""] * len(col_labels), rotation=30,
                      ha="right", fontsize=7)  # fmt: skip
        ax.set_yticks(range(len(row_labels)),
                      row_labels if first_col else [""] * len(row_labels), fontsize=7)
    for ax in list(axes.flat)[len(agents):]:
        ax.set_axis_off()
    if image is not None:
        fig.colorbar(image, ax=axes.ravel().tolist(), shrink=0.7,
                     label="probability of success rho (eq. 5.2)")  # fmt: skip
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)


__all__ = ["draw_path", "draw_world", "plot_policy", "plot_run", "pyplot", "rule_table_grid"]
