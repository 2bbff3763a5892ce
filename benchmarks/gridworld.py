"""Benchmark: the grid-world experiment of section 6.2.1 (Figures 6.2/6.3, 6.6/6.7, 6.11/6.12).

Three settings, each for GPFRL and the SARSA and Q-learning baselines, with the steps per
trial averaged over plays and their standard deviation:

* ``fixed``: start (1, 1), 40 trials x 100 plays (Table 6.1);
* ``random``: a random non-goal start every trial, 100 trials x 500 plays (Table 6.1);
* ``windy``: start (1, 1), 20 % random moves, epsilon 0.2, 40 trials x 100 plays (Table 6.2).

``gpfrl``, ``sarsa`` and ``q_learning`` are the dissertation's setup (appendix A; see
``benchmarks/gridworld.md`` for every reading); the other methods are named variants. The
optimum of a trial is the mean over plays of the optimal steps from each play's start (the
Manhattan distance; on the windy grid the expected steps of the best policy). A method
"reaches the optimum" at the first trial whose mean steps are within 5 % of it; it "stays" from
the first trial after which every trial is within 5 % (``trials_to_within_10pct``: the
first trial within 10 %).

Run: ``python -m benchmarks.gridworld [--seed S] [--plays-scale F] [--out DIR]``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.common import Progress, announce, parser, pyplot, save_figure, write_results
from benchmarks.gridworld_loop import ORDERS, fuzzy_variant
from benchmarks.gridworld_loop import play as gpfrl_play
from benchmarks.gridworld_plays import Play
from benchmarks.tabular import METHODS
from benchmarks.tabular import play as tabular_play
from gpfrl_core import load_config
from gpfrl_core.config import shipped_learner
from gpfrl_core.learner import make_params, make_state
from gpfrl_sim.plants import gridworld

#: A trial longer than this is cut (appendix A has no limit); cut trials are reported.
MAX_STEPS = 10_000
#: Within this fraction of the optimum counts as optimal.
TOLERANCE = 0.05


@dataclass(frozen=True)
class Setting:
    """One experiment of section 6.2.1."""

    name: str
    trials: int
    plays: int
    random_starts: bool
    slip: float
    config: str  # shipped GPFRL configuration
    alpha: float  # SARSA / Q-learning step size
    epsilon: float  # SARSA / Q-learning exploration
    figures: str


SETTINGS = (
    Setting("fixed", 40, 100, False, 0.0, "gridworld_appendix_a", 0.4, 0.01, "6.2/6.3"),
    Setting("random", 100, 500, True, 0.0, "gridworld_appendix_a", 0.4, 0.01, "6.6/6.7"),
    Setting("windy", 40, 100, False, 0.2, "gridworld_windy", 0.1, 0.2, "6.11/6.12"),
)
GAMMA = 0.95


#: GPFRL methods: name -> (configuration transform, step order, p = 0 at start, MATLAB max,
#: settings it runs in).
GPFRL_METHODS: dict[str, tuple[Any, str, bool, bool, tuple[str, ...]]] = {
    "gpfrl": (lambda c: c, "appendix_a", True, True, ("fixed", "random", "windy")),
    # appendix A's update line reads a lowercase `alpha`: 0.4 if the SARSA script ran first
    "gpfrl_alpha_0.4": (
        lambda c: c.replace(actor={"alpha": 0.4}),
        "appendix_a",
        True,
        True,
        ("fixed",),
    ),
    "gpfrl_fuzzy": (fuzzy_variant, "appendix_a", True, True, ("fixed", "random", "windy")),
}
#: Tabular methods: name -> (kind, Q-learning greedy as printed).
TABULAR_METHODS = {
    "sarsa": (METHODS["sarsa"], False),
    "q_learning": (METHODS["q_learning"], False),
    "q_learning_as_printed": (METHODS["q_learning"], True),
    "sarsa_qsa": (METHODS["sarsa_qsa"], False),
    "q_learning_qsa": (METHODS["q_learning_qsa"], False),
}
FAITHFUL = ("gpfrl", "sarsa", "q_learning")


def rngs(seed: int, setting: int, play: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The learner's and the grid's generators of a play (the grid's is shared by methods, so
    random starts are the same for every method)."""
    return (
        np.random.Generator(np.random.PCG64([seed, setting, play, 0])),
        np.random.Generator(np.random.PCG64([seed, setting, play, 1])),
    )


def run_method(
    name: str, setting: Setting, index: int, seed: int, plays: int, progress: Progress, done: int
) -> dict[str, Any]:
    """All plays of one method in one setting: steps and starts, shape (plays, trials)."""
    g = gridworld.GridParams(slip=setting.slip)
    steps = np.zeros((plays, setting.trials), dtype=np.int64)
    starts = np.zeros((plays, setting.trials), dtype=np.int64)

    def play(p: int) -> Play:
        return Play(setting.random_starts, MAX_STEPS, *rngs(seed, index, p), steps[p], starts[p])

    cut = 0
    dead = 0
    if name in GPFRL_METHODS:
        transform, order, zero_p, matlab_max, _ = GPFRL_METHODS[name]
        cfg = transform(load_config(shipped_learner(setting.config)))
        params = make_params(cfg)
        for p in range(plays):
            state = make_state(cfg)
            cut += gpfrl_play(params, state, g, ORDERS[order], zero_p, matlab_max, play(p))
            dead += int(np.isnan(state.w).all(axis=0).sum())
            progress.update(done + p + 1, f"{setting.name} {name}")
        extra = {"alpha": cfg.actor.alpha, "beta_prime": cfg.critic.beta,
                 "epsilon": cfg.selection.epsilon, "agents_nan_at_end": dead}  # fmt: skip
    else:
        kind, greedy = TABULAR_METHODS[name]
        for p in range(plays):
            cut += tabular_play(kind, g, setting.alpha, GAMMA, setting.epsilon, greedy, play(p))
            progress.update(done + p + 1, f"{setting.name} {name}")
        extra = {"alpha": setting.alpha, "epsilon": setting.epsilon, "gamma": GAMMA}
    return {"steps": steps, "starts": starts, "cut_trials": cut, **extra}


def summarise(run: dict[str, Any], optimal_table: np.ndarray) -> dict[str, Any]:
    """Mean and std of steps per trial, the optimum, and the trials to reach and stay at it."""
    steps = run.pop("steps").astype(np.float64)
    starts = run.pop("starts")
    optimum = optimal_table.ravel()[starts].mean(axis=0)
    mean, std = steps.mean(axis=0), steps.std(axis=0)
    within = mean <= (1.0 + TOLERANCE) * optimum
    first = int(np.argmax(within)) + 1 if within.any() else None
    stay = None
    for t in range(len(within)):
        if within[t:].all():
            stay = t + 1
            break
    last = slice(-10, None)
    within10 = mean <= 1.10 * optimum
    return {
        **run,
        "trials_to_optimal": first,
        "trials_to_within_10pct": int(np.argmax(within10)) + 1 if within10.any() else None,
        "trials_to_stay_optimal": stay,
        "final_ratio_last10": float((mean[last] / optimum[last]).mean()),
        "final_std_last10": float(std[last].mean()),
        "first_trial_mean": float(mean[0]),
        "mean": mean,
        "std": std,
        "optimum": optimum,
    }


def plot(out: Path, setting: Setting, results: dict[str, Any], methods: tuple[str, ...],
         suffix: str, log: bool) -> None:  # fmt: skip
    """Steps per trial (mean over plays) and their std, as the dissertation's figures."""
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    trials = np.arange(1, setting.trials + 1)
    for name in methods:
        if name in results:
            ax1.plot(trials, results[name]["mean"], label=name)
            ax2.plot(trials, results[name]["std"], label=name)
    ax1.plot(trials, results[methods[0]]["optimum"], "k--", lw=1, label="optimum")
    if log:
        ax1.set_yscale("log")
    ax1.set(
        xlabel="trial",
        ylabel="steps to the goal (mean over plays)",
        title=f"{setting.name}: steps per trial (cf. Fig. {setting.figures.split('/')[0]})",
    )
    ax2.set(xlabel="trial", ylabel="std of steps over plays",
            title=f"{setting.name}: std (cf. Fig. {setting.figures.split('/')[1]})")  # fmt: skip
    ax1.legend(fontsize=8)
    save_figure(fig, out / f"gridworld_{setting.name}{suffix}.png", dpi=110)


def main() -> None:
    args = parser("gridworld", __doc__.splitlines()[0], default_seed=7)
    args.add_argument("--plays-scale", type=float, default=1.0,
                      help="fraction of the dissertation's plays to run (1)")  # fmt: skip
    a = args.parse_args()
    plan = []
    for index, setting in enumerate(SETTINGS):
        plays = max(2, round(setting.plays * a.plays_scale))
        names = [n for n, m in GPFRL_METHODS.items() if setting.name in m[4]]
        plan += [(index, setting, plays, name) for name in names + list(TABULAR_METHODS)]
    announce("gridworld", {
        "seed": a.seed, "settings": ", ".join(
            f"{s.name} {s.trials}x{max(2, round(s.plays * a.plays_scale))}" for s in SETTINGS),
        "max_steps": MAX_STEPS, "tolerance": TOLERANCE, "methods": len(plan),
    })  # fmt: skip
    t0 = time.perf_counter()
    progress = Progress("plays", sum(p for _, _, p, _ in plan))
    done = 0
    results: dict[str, dict[str, Any]] = {s.name: {} for s in SETTINGS}
    for index, setting, plays, name in plan:
        run = run_method(name, setting, index, a.seed, plays, progress, done)
        done += plays
        table = gridworld.expected_optimal_steps(gridworld.GridParams(slip=setting.slip))
        results[setting.name][name] = summarise(run, table)
    wall = time.perf_counter() - t0
    a.out.mkdir(parents=True, exist_ok=True)
    for setting in SETTINGS:
        plot(a.out, setting, results[setting.name], FAITHFUL, "", False)
        plot(a.out, setting, results[setting.name], tuple(results[setting.name]), "_variants",
             True)  # fmt: skip
    print(f"{'setting':8s} {'method':22s} {'first':>6s} {'reach':>6s} {'stay':>6s} "
          f"{'10%':>5s} {'final':>7s} {'std':>6s} {'cut':>4s}")  # fmt: skip
    for sname, methods in results.items():
        for name, r in methods.items():
            print(f"{sname:8s} {name:22s} {r['first_trial_mean']:6.1f} "
                  f"{r['trials_to_optimal']!s:>6s} {r['trials_to_stay_optimal']!s:>6s} "
                  f"{r['trials_to_within_10pct']!s:>5s} {r['final_ratio_last10']:7.3f} "
                  f"{r['final_std_last10']:6.1f} "
                  f"{r['cut_trials']:4d}")  # fmt: skip
    path = write_results(a.out, {
        "benchmark": "gridworld", "seed": a.seed, "plays_scale": a.plays_scale,
        "max_steps": MAX_STEPS, "tolerance": TOLERANCE, "gamma": GAMMA,
        "settings": {s.name: {"trials": s.trials, "plays": max(2, round(s.plays * a.plays_scale)),
                              "random_starts": s.random_starts, "slip": s.slip,
                              "gpfrl_config": s.config, "figures": s.figures}
                     for s in SETTINGS},
        "results": results, "wall_time_s": wall,
    })  # fmt: skip
    print(f"wrote {path} ({wall:.0f} s)")


if __name__ == "__main__":
    main()
