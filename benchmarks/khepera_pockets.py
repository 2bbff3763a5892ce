"""Which random starts lie in a pocket: how much of the room a start reaches through gaps.

For run ``k`` of each character (world ``generate(character, k)``, its random start pose drawn
as :func:`benchmarks.khepera_learning.start_pose` draws it with ``--passage 0``, the sampler
before the room at large) it gives the share of the body's free space
(:func:`gpfrl_sim.khepera.worldgen.free_space`) that the start reaches through passages of
each ``--margins`` clearance beyond the body, and whether the sampler of today draws that
start again (it lies outside :func:`gpfrl_sim.khepera.worldgen.room_at_large`). A start whose
share is a few per cent at 2 cm is in a pocket that a learner keeping clear of obstacles
cannot leave.

    python -m benchmarks.khepera_pockets --characters cluttered --seeds 20

It writes ``runs/bench/khepera_pockets/results.json`` and ``pockets.png``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from benchmarks import common
from benchmarks.khepera_learning import EVAL_SEEDS, TUNE_SEEDS, resolve_world, start_pose
from gpfrl_sim.khepera import worldgen
from gpfrl_sim.khepera.robot_sim import COLLISION_RADIUS


def shares(character: str, seed: int, margins: list[float]) -> dict[str, Any]:
    """Run ``seed``'s earlier start in its world, the share of the free space it reaches at
    each margin, and whether today's sampler moves it."""
    world = resolve_world(f"{character}:{seed}")
    start = start_pose(world, seed, passage=0.0)
    at_start = dataclasses.replace(world, start=start)
    whole = worldgen.free_space(world).area
    reached = [worldgen.free_space(at_start, COLLISION_RADIUS + m).area / whole for m in margins]
    return {"character": character, "seed": seed, "start": [round(v, 4) for v in start],
            "share": [round(s, 4) for s in reached],
            "moved": start_pose(world, seed) != start}  # fmt: skip


def plot(path: Any, rows: list[dict[str, Any]], margins: list[float]) -> None:
    plt = common.pyplot()
    share = np.array([r["share"] for r in rows])
    fig, ax = plt.subplots(figsize=(2.0 + 0.9 * len(margins), 0.22 * len(rows) + 1.5))
    image = ax.imshow(share, vmin=0.0, vmax=1.0, cmap="RdYlGn", aspect="auto")
    ax.set_xticks(range(len(margins)), [f"{100 * m:g} cm" for m in margins])
    ax.set_yticks(range(len(rows)), [f"{r['character']} {r['seed']}"
                                     + (" (moved)" if r["moved"] else "") for r in rows],
                  fontsize=7)  # fmt: skip
    for (i, j), value in np.ndenumerate(share):
        ax.text(j, i, f"{value:.2f}", ha="center", va="center", fontsize=6)
    ax.set_xlabel("clearance beyond the body on each side of a passage")
    ax.set_title("share of the free space the start reaches", fontsize=9)
    fig.colorbar(image, ax=ax, shrink=0.6)
    common.save_figure(fig, path, dpi=100)


def main(argv: list[str] | None = None) -> int:
    parser = common.parser("khepera_pockets", __doc__.splitlines()[0])
    parser.add_argument("--characters", nargs="+", default=["cluttered"],
                        choices=list(worldgen.CHARACTERS), help="world characters (cluttered)")
    parser.add_argument("--seeds", type=int, default=20, help="runs per character (20)")
    parser.add_argument("--margins", nargs="+", type=float, default=[0.02, 0.03, 0.04],
                        help="passage clearances (m) beyond the body (0.02 0.03 0.04)")
    args = parser.parse_args(argv)
    seeds = range(args.seed, args.seed + args.seeds)
    if args.seeds < 1 or not all(s in TUNE_SEEDS or s in EVAL_SEEDS for s in seeds):
        parser.error(f"--seed/--seeds: seeds of the tuning ({TUNE_SEEDS.start}-"
                     f"{TUNE_SEEDS[-1]}) or evaluation split ({EVAL_SEEDS.start}-"
                     f"{EVAL_SEEDS[-1]})")  # fmt: skip
    if not all(0.0 <= m <= 0.1 for m in args.margins):
        parser.error(f"--margins: clearances in [0, 0.1] m, got {args.margins}")
    params = {"characters": args.characters, "seeds": list(seeds), "margins_m": args.margins,
              "out": args.out}  # fmt: skip
    common.announce("khepera_pockets", params)
    progress = common.Progress("starts", len(args.characters) * len(seeds))
    rows = []
    for character in args.characters:
        for seed in seeds:
            rows.append(shares(character, seed, args.margins))
            progress.update(len(rows))
    for r in rows:
        print(f"  {r['character']:9s} {r['seed']:5d}  "
              + "  ".join(f"{s:.2f}" for s in r["share"])
              + ("  moved" if r["moved"] else ""))  # fmt: skip
    path = common.write_results(args.out, {"benchmark": "khepera_pockets", "parameters": params,
                                           "starts": rows})  # fmt: skip
    plot(args.out / "pockets.png", rows, args.margins)
    print(f"khepera_pockets: wrote {path} and {args.out / 'pockets.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
