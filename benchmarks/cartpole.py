"""Cart-pole: the dissertation's Table 6.9 protocol for GPFRL, faithful and improved.

100 runs; each run learns from zero weights until a trial balances 500,000 steps (success)
or 500 trials have failed (a failed run); every trial starts at the state 0. Reported per
variant: mean, min and max trials of the successful runs, failed runs, runs whose state became
NaN, the trials distribution (Fig. 6.24), the pole-angle deviation in the successful trial,
and the learned table of probabilities of a positive force (Table 6.8).

Variants (``--variant``, or ``--all`` for every variant, the readings and the sweeps):

* ``printed``: appendix B as printed: theta and theta_dot in radians, the code's theta_dot
  centres +-0.05 (sd 0.031), MIN T-norm floored at 1e-6, signed S, the previous step's factor
  (1/rho) e^-w as a trace, alpha 45, beta 2e-6, gamma 0.98, noise N(0, 1/(1+e^(2p)))/10, the
  failure credited to the reset state, 1/rho unguarded.
* ``printed_degrees``: the same in degrees with Table 6.6's theta_dot centres +-0.5 (the
  shipped ``learners/cartpole_appendix_b.yaml``).
* ``guarded``: ``printed_degrees`` with 1/rho kept finite (|rho| >= 1e-3).
* ``improved`` (``learners/cartpole_improved.yaml``): GPFRL made to learn from scratch with
  named changes: the failure credited to the state that failed (``credit.state: previous``,
  ``critic.terminal: td``), the critic stepping in the TD direction (``critic.direction:
  td``), a plain bounded actor step instead of (1/rho) e^-w (``actor.gradient: one``),
  eligibility traces over recent rules (``credit.rule_trace: 0.8``), the exploration the
  actor took as its credit (``actor.action_credit: noise``) and exploration that fades where
  the critic predicts no failure (``exploration.width: predicted_failure``, sigma0 0.3);
  alpha 100, beta 0.5. Tuned on seeds 1000-1015; evaluated on seeds from ``--seed`` (0) on.
* ``prior``: ``improved`` started from a declared prior rule table instead of zeros (Table
  6.9 marks GPFRL as using a-priori knowledge): rho_j = tanh(0.1 s_x + 0.2 s_xdot + 1.0
  s_theta + 0.5 s_thetadot), s = -1 for a rule's N function and +1 for its P function.
* ``refined`` (the default, :data:`DEFAULT`; ``learners/cartpole_refined.yaml``, which the
  learning node's cart-pole task uses too): ``improved``, still from zero weights, with the
  fuzzy basis functions of eq. 5.6 (``firing.normalise``), three theta_dot functions (N, Z,
  P at -10, 0, +10 deg/s, sd 8: 24 rules) instead of two at +-0.5 deg/s, x's centres at
  +-1 m (sd 0.8), gamma 0.995, beta 1.5 and sigma0 0.4. Tuned on seeds 1000-1159.
* ``refined_unnormalised``, ``refined_two_thetadot``, ``refined_x_centres``,
  ``refined_gamma_098``, ``refined_critic_exploration``: ``refined`` with one of its changes
  undone (what each is worth).
* ``refined_separate_traces``: ``refined`` with a trace decay for the critic (0.9) apart from
  the actor's (0.8, ``credit.actor_trace``): measured, not adopted.

Run: ``python -m benchmarks.cartpole [--variant NAME] [--runs 100] [--all] [--seed S]
[--threads 2]``.
"""

from __future__ import annotations

import copy
import functools
import json
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import common
from benchmarks.cartpole_loop import BALANCED, DIVERGED, FAILED_RUN, run
from gpfrl_core import GPFRL, LearnerConfig, load_config
from gpfrl_core.config import shipped_learner
from gpfrl_core.jit import JIT_ENABLED
from gpfrl_core.trials import outcome as trials_outcome
from gpfrl_sim.plants.cartpole import CartPoleParams

DISSERTATION = {"mean_trials": 3.33, "min_trials": 2, "max_trials": 10, "failed_runs": 4,
                "runs": 100, "theta_deviation_deg": 0.4}  # fmt: skip
RAD = 1.0
DEG = 180.0 / math.pi


@dataclass(frozen=True)
class Variant:
    description: str
    overrides: dict[str, Any]
    credit_failed_state: bool = False
    prior: bool = False
    inputs: dict[str, Any] = field(default_factory=dict)  # theta_unit, thetadot_centre
    config: str = "cartpole_appendix_b"  # the shipped learner configuration it starts from


VARIANTS = {
    "printed": Variant("appendix B as printed (radians, code centres, 1/rho unguarded)", {},
                       inputs={"theta_unit": RAD, "thetadot_centre": 0.05}),
    "printed_degrees": Variant("appendix B in degrees, Table 6.6 centres, unguarded", {}),
    "guarded": Variant("appendix B in degrees with |rho| >= 1e-3", {"actor": {"rho_guard": 1e-3}}),
    "improved": Variant("GPFRL with the named changes, from scratch", {}, True,
                        config="cartpole_improved"),
    "prior": Variant("improved, from a declared prior rule table", {}, True, prior=True,
                     config="cartpole_improved"),
    "refined": Variant("improved with basis functions, three theta_dot functions, gamma 0.995",
                       {}, True, config="cartpole_refined"),
    # what each of refined's changes is worth: refined with one of them undone
    "refined_unnormalised": Variant("refined with the raw strengths (firing.normalise false)",
                                    {"firing": {"normalise": False}}, True,
                                    config="cartpole_refined"),
    "refined_two_thetadot": Variant("refined with improved's two theta_dot functions (+-0.5)",
                                    {"inputs": {"theta_dot": "cartpole_improved"}}, True,
                                    config="cartpole_refined"),
    "refined_x_centres": Variant("refined with improved's x functions (+-1.5 m, sd 0.93)",
                                 {"inputs": {"x": "cartpole_improved"}}, True,
                                 config="cartpole_refined"),
    "refined_gamma_098": Variant("refined with improved's gamma 0.98",
                                 {"critic": {"gamma": 0.98}}, True, config="cartpole_refined"),
    "refined_critic_exploration": Variant("refined with improved's beta 0.5 and sigma0 0.3",
                                          {"critic": {"beta": 0.5},
                                           "exploration": {"sigma0": 0.3}}, True,
                                          config="cartpole_refined"),
    # a lever measured and not adopted
    "refined_separate_traces": Variant("refined with the critic's trace decaying by 0.9, the "
                                       "actor's by 0.8 (credit.actor_trace)",
                                       {"credit": {"rule_trace": 0.9, "actor_trace": 0.8}}, True,
                                       config="cartpole_refined"),
}  # fmt: skip

#: The variant whose learner the learning node's cart-pole task uses (tasks/cartpole.yaml).
DEFAULT = "refined"


@functools.cache
def _base_config(name: str) -> dict[str, Any]:
    """A shipped learner configuration, read once."""
    return load_config(shipped_learner(name)).to_dict()


def _shipped_input(learner: str, name: str) -> dict[str, Any]:
    """Input ``name`` (scale and membership functions) of the shipped learner ``learner``."""
    return copy.deepcopy(next(i for i in _base_config(learner)["inputs"] if i["name"] == name))


def make_config(variant: Variant, seed: int, **reading: Any) -> LearnerConfig:
    """The variant's configuration, with a reading's inputs, T-norm or noise if given."""
    cfg = copy.deepcopy(_base_config(variant.config))
    opts = {**variant.inputs, **reading}
    if "theta_unit" in opts or "thetadot_centre" in opts:  # a reading of appendix B's inputs
        unit = opts.get("theta_unit", DEG)
        centre = opts.get("thetadot_centre", 0.5)
        for inp in cfg["inputs"][2:]:
            inp["scale"] = unit
        cfg["inputs"][3]["mfs"] = [
            {"shape": "left", "centre": -centre, "sigma": 0.62 * centre},
            {"shape": "right", "centre": centre, "sigma": 0.62 * centre},
        ]
    for key, value in variant.overrides.items():
        if key == "inputs":  # {input name: the shipped learner whose functions it takes}
            cfg[key] = [_shipped_input(value[inp["name"]], inp["name"]) if inp["name"] in value
                        else inp for inp in cfg[key]]  # fmt: skip
        else:
            cfg[key] = {**cfg.get(key, {}), **value}
    if "tnorm" in opts:
        cfg["firing"]["tnorm"] = opts["tnorm"]
    if "noise" in opts:
        cfg["exploration"]["width"] = opts["noise"]
    for key in ("alpha", "beta"):
        if key in opts:
            cfg["actor" if key == "alpha" else "critic"][key] = opts[key]
    cfg["seed"] = seed
    return LearnerConfig.from_dict(cfg)


def prior_weights(learner: GPFRL) -> np.ndarray:
    """The declared prior table as weights of the signed S (w = 2 atanh rho)."""
    signs = np.array([[-1.0, 1.0][m % 2] for m in range(8)])  # each input's N, P functions
    gains = np.array([0.1, 0.2, 1.0, 0.5])
    rules = learner.params.rules
    rho = np.tanh((signs[rules] * gains).sum(axis=1))
    return 2.0 * np.arctanh(rho)[:, None]


def positive_force_table(learner: GPFRL) -> list[list[float]]:
    """Table 6.8: probability of a positive force per rule, rows (x, x_dot), columns
    (theta, theta_dot), each input's functions in order (N then P, or N, Z, P); for the signed
    S that is (1 + rho) / 2."""
    rho = learner.rule_probabilities()[:, 0]
    p = (1.0 + rho) / 2.0 if learner.params.s_kind == 1 else rho
    n = [len(inp.mfs) for inp in learner.config.inputs]
    return p.reshape(n[0] * n[1], n[2] * n[3]).round(3).tolist()


def table_labels(config: LearnerConfig) -> tuple[list[str], list[str]]:
    """The row (x, x_dot) and column (theta, theta_dot) labels of :func:`positive_force_table`:
    N, Z or P for each input's left, centre or right function."""
    letter = {"left": "N", "centre": "Z", "right": "P"}
    names = [[letter[mf.shape] for mf in inp.mfs] for inp in config.inputs]
    return ([f"{a} {b}" for a, b in product(names[0], names[1])],
            [f"{a} {b}" for a, b in product(names[2], names[3])])  # fmt: skip


def run_one(variant: Variant, seed: int, max_trials: int, max_steps: int,
            **reading: Any) -> dict[str, Any]:  # fmt: skip
    """One run of the protocol; returns its outcome, trials and figures (the trials counted by
    :func:`gpfrl_core.trials.outcome`, as ``make demo ARGS='--task cartpole'`` counts the
    graph's)."""
    learner = GPFRL(make_config(variant, seed, **reading))
    if variant.prior:
        learner.state.w[:] = prior_weights(learner)
    trial_steps = np.zeros(max_trials + 1, dtype=np.int64)
    theta = np.zeros(3)
    end_state = np.zeros(4)
    t0 = time.perf_counter()
    outcome, trials, total = run(
        learner.params, learner.state, learner.rng, CartPoleParams(), max_trials, max_steps,
        variant.credit_failed_state, trial_steps, theta, end_state,
    )  # fmt: skip
    kernel_s = time.perf_counter() - t0
    failed = trials if outcome == FAILED_RUN else trials - 1  # the last: balanced or NaN
    counted = trials_outcome(trial_steps[:failed].tolist(),
                             0 if outcome == FAILED_RUN else int(trial_steps[failed]),
                             max_steps, max_trials)  # fmt: skip
    return {
        "seed": seed, "outcome": "diverged (NaN)" if outcome == DIVERGED else counted.outcome,
        "trials": int(trials), "steps": int(total), "kernel_s": kernel_s,
        "trials_to_learn": counted.trials_to_learn, "trial_steps": counted.trial_steps,
        "theta_mean_abs_deg": float(theta[0]), "theta_rms_deg": float(theta[1]),
        "theta_peak_to_peak_deg": float(theta[2]),
        "first_trials_steps": counted.trial_steps[:10],
        "end_state": end_state.tolist(),
        "table": positive_force_table(learner) if outcome == BALANCED else None,
        "diverged": outcome == DIVERGED,
    }  # fmt: skip


def protocol(variant: Variant, runs: int, seed: int, max_trials: int, max_steps: int,
             label: str, threads: int = 2, **reading: Any) -> dict[str, Any]:  # fmt: skip
    """``runs`` runs on ``threads`` threads (the kernels release the GIL; each run's figures
    depend on its seed alone); the summary figures."""
    progress = common.Progress(label, runs)
    results: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=threads) as pool:
        jobs = [pool.submit(run_one, variant, seed + i, max_trials, max_steps, **reading)
                for i in range(runs)]  # fmt: skip
        for job in jobs:
            results.append(job.result())
            ok = sum(r["outcome"] == "balanced" for r in results)
            progress.update(len(results), f"{ok} balanced")
    wall = time.perf_counter() - t0
    ok = [r for r in results if r["outcome"] == "balanced"]
    trials = [r["trials"] for r in ok]
    steps = sum(r["steps"] for r in results)
    summary: dict[str, Any] = {
        "description": variant.description, "runs": runs,
        "mean_trials": float(np.mean(trials)) if trials else None,
        "min_trials": min(trials) if trials else None,
        "max_trials": max(trials) if trials else None,
        "median_trials": float(np.median(trials)) if trials else None,
        "failed_runs": sum(r["outcome"] == "failed" for r in results),
        "diverged_runs": sum(r["diverged"] for r in results),
        "theta_mean_abs_deg": float(np.mean([r["theta_mean_abs_deg"] for r in ok])) if ok else None,
        "theta_peak_to_peak_deg": (float(np.mean([r["theta_peak_to_peak_deg"] for r in ok]))
                                   if ok else None),
        "wall_s": wall, "total_steps": steps,
        "ns_per_step": sum(r["kernel_s"] for r in results) / max(1, steps) * 1e9,
        "trials": [r["trials"] for r in results], "outcomes": [r["outcome"] for r in results],
        "table": next((r["table"] for r in ok), None),
        "first_trials_steps_run0": results[0]["first_trials_steps"],
    }  # fmt: skip
    return summary


def pure_python_ns_per_step(seed: int) -> float:
    """ns per step of the very same loop uncompiled (GPFRL_NO_JIT=1), in a subprocess."""
    code = (
        "import sys, json; sys.path.insert(0, sys.argv[1]); from benchmarks import cartpole as b; "
        "r = b.run_one(b.VARIANTS[b.DEFAULT], int(sys.argv[2]), 3, 1000); "
        "print(json.dumps(r['kernel_s'] / r['steps'] * 1e9))"
    )
    repo = str(Path(__file__).resolve().parents[1])  # where the benchmarks package is
    out = subprocess.run([sys.executable, "-c", code, repo, str(seed)],
                         env={**os.environ, "GPFRL_NO_JIT": "1"}, capture_output=True,
                         text=True, check=True)  # fmt: skip
    return float(json.loads(out.stdout.strip().splitlines()[-1]))


def plot_distribution(summary: dict[str, Any], name: str, path: Path) -> None:
    plt = common.pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    ok = [t for t, o in zip(summary["trials"], summary["outcomes"], strict=True)
          if o == "balanced"]  # fmt: skip
    if ok:
        bins = np.arange(1, max(ok) + 2) - 0.5 if max(ok) <= 40 else 25
        ax.hist(ok, bins=bins, color="tab:blue", label=f"{name}: {len(ok)} runs balanced")
    ax.axvline(DISSERTATION["mean_trials"], color="k", ls="--",
               label="dissertation's mean (3.33)")  # fmt: skip
    ax.set_xlabel("trials to balance 500,000 steps")
    ax.set_ylabel("runs")
    ax.set_title(f"Fig. 6.24 protocol, {summary['runs']} runs: {summary['failed_runs']} failed, "
                 f"{summary['diverged_runs']} NaN")  # fmt: skip
    ax.legend(fontsize=8)
    common.save_figure(fig, path)


def plot_table(table: list[list[float]], name: str, path: Path) -> None:
    plt = common.pyplot()
    rows, cols = table_labels(make_config(VARIANTS[name], 0))
    fig, ax = plt.subplots(figsize=(1.0 + 0.9 * len(cols), 4.0))
    im = ax.imshow(np.array(table), vmin=0.0, vmax=1.0, cmap="coolwarm")
    ax.set_xticks(range(len(cols)), cols)
    ax.set_yticks(range(len(rows)), rows)
    ax.set_xlabel("theta, theta_dot")
    ax.set_ylabel("x, x_dot")
    for i, j in product(range(len(rows)), range(len(cols))):
        ax.text(j, i, f"{table[i][j]:.2f}", ha="center", va="center", fontsize=9)
    ax.set_title(f"Table 6.8: P(positive force), {name}", fontsize=9)
    fig.colorbar(im, ax=ax, fraction=0.046)
    common.save_figure(fig, path)


def plot_sweeps(sweeps: dict[str, Any], path: Path) -> None:
    plt = common.pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(8, 5.5))
    for col, key in enumerate(("alpha", "beta")):
        for name, points in sweeps.items():
            pts = [p for p in points if p["parameter"] == key]
            xs = [p["value"] for p in pts]
            axes[0, col].plot(xs, [p["failed_runs"] for p in pts], "o-", label=name)
            axes[1, col].plot(xs, [p["mean_trials"] or np.nan for p in pts], "o-", label=name)
        for row, what in enumerate(("failed runs", "mean trials (balanced runs)")):
            axes[row, col].set_xscale("log")
            axes[row, col].set_xlabel(key)
            axes[row, col].set_ylabel(what)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Fig. 6.25-6.28: sweeps of alpha and beta", fontsize=10)
    common.save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    parser = common.parser("cartpole", __doc__.splitlines()[0])
    parser.add_argument("--variant", choices=sorted(VARIANTS), action="append")
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--max-trials", type=int, default=500)
    parser.add_argument("--max-steps", type=int, default=500_000)
    parser.add_argument("--all", action="store_true", help="every variant, readings, sweeps")
    parser.add_argument("--reading-runs", type=int, default=20)
    parser.add_argument("--sweep-runs", type=int, default=10)
    parser.add_argument("--threads", type=int, default=2,
                        help="runs at a time (2; the figures do not depend on it)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.runs < 1 or args.max_trials < 1 or args.max_steps < 1 or args.threads < 1:
        parser.error("--runs, --max-trials, --max-steps and --threads must be positive")
    names = list(VARIANTS) if args.all else (args.variant or [DEFAULT])
    params = {"variants": names, "runs": args.runs, "max_trials": args.max_trials,
              "max_steps": args.max_steps, "seed": args.seed, "all": args.all,
              "threads": args.threads, "numba": JIT_ENABLED, "out": args.out}  # fmt: skip
    common.announce("cartpole", params)
    make = GPFRL(make_config(VARIANTS["improved"], 0))
    run_one(VARIANTS["improved"], 0, 2, 10)  # compile or load the kernels before timing
    del make
    t_start = time.perf_counter()
    variants = {}
    for name in names:
        variants[name] = protocol(VARIANTS[name], args.runs, args.seed, args.max_trials,
                                  args.max_steps, name, args.threads)  # fmt: skip
        v = variants[name]
        print(f"  {name}: {args.runs - v['failed_runs'] - v['diverged_runs']} balanced, "
              f"{v['failed_runs']} failed, {v['diverged_runs']} NaN; trials mean "
              f"{v['mean_trials']}, min {v['min_trials']}, max {v['max_trials']}; "
              f"{v['wall_s']:.1f} s")  # fmt: skip
    main_name = DEFAULT if DEFAULT in names else names[0]
    main_v = variants[main_name]
    print("  timing the same loop uncompiled ...", flush=True)
    py_ns = pure_python_ns_per_step(args.seed)
    print(f"  ns per learning step: compiled {main_v['ns_per_step']:.0f}, "
          f"pure Python {py_ns:.0f}")  # fmt: skip
    results: dict[str, Any] = {
        "benchmark": "cartpole", "parameters": params, "variant": main_name,
        **{k: main_v[k] for k in ("runs", "mean_trials", "min_trials", "max_trials",
                                  "failed_runs", "diverged_runs", "wall_s")},
        "ns_per_step": main_v["ns_per_step"], "pure_python_ns_per_step": py_ns,
        "dissertation": DISSERTATION, "variants": variants,
    }  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    for name, v in variants.items():
        plot_distribution(v, name, args.out / f"trials_{name}.png")
        if v["table"] is not None:
            plot_table(v["table"], name, args.out / f"table_{name}.png")
    if args.all:
        results["readings"] = readings(args)
        results["sweeps"] = sweeps(args)
        plot_sweeps(results["sweeps"], args.out / "sweeps.png")
    results["wall_s_total"] = time.perf_counter() - t_start
    path = common.write_results(args.out, results)
    print(f"cartpole: {main_name}: trials mean {results['mean_trials']}, min "
          f"{results['min_trials']}, max {results['max_trials']}, failed {results['failed_runs']}"
          f" of {results['runs']} (dissertation: 3.33, 2, 10, 4 of 100); wrote {path}")  # fmt: skip
    return 0


def readings(args: Any) -> list[dict[str, Any]]:
    """Every reading of the ambiguous points (units of theta, theta_dot centres, T-norm,
    noise form) for the printed algorithm (guarded and not) and the improved one."""
    out = []
    grid = list(product((RAD, DEG), (0.05, 0.5), ("min", "product"),
                        ("appendix_b", "table_5_1", "text")))  # fmt: skip
    jobs = [(n, g) for n in ("printed_degrees", "guarded") for g in grid]
    # the improved variant keeps its own exploration: its readings are units, centres, T-norm
    jobs += [("improved", (*g[:3], None)) for g in grid if g[3] == "appendix_b"]
    for name, (unit, centre, tnorm, noise) in jobs:
        label = f"{name} {'deg' if unit == DEG else 'rad'} thd={centre} {tnorm} {noise or ''}"
        runs = args.reading_runs if name != "improved" else max(1, args.reading_runs // 2)
        reading = {"theta_unit": unit, "thetadot_centre": centre, "tnorm": tnorm}
        if noise is not None:
            reading["noise"] = noise
        s = protocol(VARIANTS[name], runs, args.seed + 5000, args.max_trials, args.max_steps,
                     label, args.threads, **reading)  # fmt: skip
        out.append({"variant": name, "theta_unit": "deg" if unit == DEG else "rad",
                    "thetadot_centre": centre, "tnorm": tnorm,
                    "noise": noise or "predicted_failure",
                    **{k: s[k] for k in ("runs", "mean_trials", "failed_runs",
                                         "diverged_runs")}})  # fmt: skip
    return out


def sweeps(args: Any) -> dict[str, list[dict[str, Any]]]:
    """Fig. 6.25-6.28: alpha and beta swept, ``--sweep-runs`` runs a point."""
    plan = {
        "guarded": {"alpha": [5.0, 15.0, 45.0, 75.0, 100.0],
                    "beta": [2e-6, 8e-6, 3.2e-5, 1.28e-4]},
        "improved": {"alpha": [10.0, 30.0, 100.0, 300.0, 1000.0],
                     "beta": [0.05, 0.1, 0.5, 1.0, 2.0]},
    }  # fmt: skip
    out: dict[str, list[dict[str, Any]]] = {}
    for name, axes in plan.items():
        out[name] = []
        for key, values in axes.items():
            for value in values:
                s = protocol(VARIANTS[name], args.sweep_runs, args.seed + 9000,
                             args.max_trials, args.max_steps, f"{name} {key}={value}",
                             args.threads, **{key: value})  # fmt: skip
                out[name].append({"parameter": key, "value": value,
                                  **{k: s[k] for k in ("mean_trials", "failed_runs",
                                                       "diverged_runs")}})  # fmt: skip
    return out


if __name__ == "__main__":
    raise SystemExit(main())
