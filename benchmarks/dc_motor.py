"""Benchmark: the DC-motor experiment of section 6.3.2 (appendix C), beside its figures.

A geared DC motor lifts a 0.5 kg load on a 0.5 m lever (``gpfrl_sim.plants.dc_motor``, gear
ratio 40 assumed) under bang-bang +-24 V control by one GPFRL agent with 30 rules
(``learners/dc_motor_appendix_c.yaml``). The task is the learning node's (``tasks/dc_motor.yaml``,
its default, and ``tasks/dc_motor_printed.yaml``, as printed), computed per controller sample
by ``gpfrl_core.performance`` (error, error rate, the IAE/ITAE failure signal of eq.
6.19-6.25, the voltage) under the protocol and figures of ``performance.schedule_sample`` and
``step_figures``, which ``make demo ARGS='--task dc_motor'`` runs over topics;
``benchmarks.dc_motor_loop`` runs it in a compiled loop.

Definitions (section 6.3.2.5): a *trial* is the time one policy runs from the start state (the
lever hanging at rest, 90 deg from the reference) until a failure, after which the policy has
been updated and the plant is reset; a *test* is the set of trials until the probabilities are
learnt so that the system does not fail. Here the step is *learned* in the first trial that
holds the 90 deg reference for its whole 1.5 s window (t_lim) without failing; "trials to
learn" counts that trial too. After that the reference is inverted every 1.5 s (learning
continues, as in the dissertation); steady-state error = mean |e| from 1.0 s to 1.5 s after
each inversion, overshoot = the largest excursion past the new reference.

Random-step test (Fig. 6.39): a square wave of random amplitude (20-90 deg, alternating sign,
1.5 s per level) on a fresh learner: trials until the first (positive) level is held, then the
further trials until the first inverted level is held.

Variants, each over ``--tests`` tests with seeds ``--seed`` + i:

* ``appendix_c``: the dissertation's program as printed (no noise: every test is the same);
* ``appendix_c_noise``: the same with appendix C's uniform random term on P (range 20 %,
  i.e. U(-0.1, 0.1)), so that tests differ;
* ``prior_sign``: appendix C from a declared prior table;
* ``prior_strict``: the learning node's default task file (``learners/dc_motor_improved.yaml``),
  whose figures for one seed ``make demo ARGS='--task dc_motor'`` reproduces.

Run: ``python -m benchmarks.dc_motor [--seed S] [--tests 20] [--out DIR]`` (about a minute).
Writes ``results.json``, ``dc_motor_response.png``, ``dc_motor_trials.png`` and
``dc_motor_probabilities.png`` under ``--out`` (default ``runs/bench/dc_motor``).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from benchmarks import dc_motor_loop as task
from benchmarks.common import Progress, announce, parser, pyplot, save_figure, write_results
from gpfrl_core import GPFRL, performance
from gpfrl_core.jit import JIT_ENABLED
from gpfrl_core.tasks import DCMotorTaskConfig, TaskFile, load_task_file, shipped_task_file
from gpfrl_sim.plants import dc_motor

NAME = "dc_motor"
#: The dissertation's figures (section 6.3.2.5).
PAPER = {
    "trials_to_learn": 4,
    "tests": 20,
    "steady_state_error_deg": 0.0965,
    "overshoot_deg": 0.0,
    "random_step_trials_positive": 10,
    "random_step_trials_after_inversion": 2,
}
#: Table 6.14: rho of +24 V per rule; rows error rate LN, SN, C, SP (the LP row is not
#: printed), columns error VLN, LN, SN, SP, LP, VLP.
TABLE_6_14 = np.array(
    [
        [0.49, 0.49, 0.49, 0.49, 0.50, 0.50],
        [0.49, 0.38, 0.00, 0.62, 0.50, 0.50],
        [0.49, 0.18, 0.00, 0.99, 0.77, 0.51],
        [0.47, 0.07, 0.07, 0.93, 0.92, 0.53],
    ]
)
ERROR_LABELS = ("VLN", "LN", "SN", "SP", "LP", "VLP")
RATE_LABELS = ("LN", "SN", "C", "SP", "LP")

#: w = +-0.5 by the sign of each rule's error (push towards the reference): the declared
#: prior table of ``learners/dc_motor_improved.yaml``, as ``actor.prior`` entries.
PRIOR_SIGN = tuple({"input": "error", "mf": m, "agent": "positive_voltage",
                    "weight": 0.5 if m >= 3 else -0.5} for m in range(6))  # fmt: skip

#: name -> (description, task file (``tasks/<name>.yaml``: its learner and settings), learner
#: overrides, overrides of the task's settings (``DCMotorTaskConfig``) and of the benchmark's
#: own (``BenchParams``)).
VARIANTS: dict[str, tuple[str, str, dict[str, Any], dict[str, Any]]] = {
    "appendix_c": ("appendix C as printed, no noise", "dc_motor_printed", {}, {}),
    "appendix_c_noise": (
        "appendix C with its uniform random term on P, range 20 % (U(-0.1, 0.1))",
        "dc_motor_printed",
        {},
        {"noise_range": 20.0},
    ),
    "prior_sign": (
        "appendix C from a declared prior table: w = +-0.5 by the sign of the rule's error "
        "(push towards the reference), no noise",
        "dc_motor_printed",
        {"actor": {"prior": list(PRIOR_SIGN)}},
        {},
    ),
    "prior_strict": (
        "the learning node's default (tasks/dc_motor.yaml, learners/dc_motor_improved.yaml): "
        "the prior table, refined by a sign-credited bounded actor (eta = sign of the voltage, "
        "rule trace 0.99 on the rules the actions were chosen in, fuzzy basis functions, "
        "alpha 0.1, |w| <= 5, no critic) under a 2x stricter ITAE (ITAE_max = IAE_max / 20), "
        "no noise",
        "dc_motor",
        {},
        {},
    ),
}


def task_file(name: str = "dc_motor") -> TaskFile:
    """A shipped DC-motor task file (``tasks/dc_motor.yaml``: the learning node's)."""
    return load_task_file(shipped_task_file(name))


def make_learner(
    variant: str, seed: int, source: TaskFile | None = None
) -> tuple[GPFRL, DCMotorTaskConfig, task.BenchParams]:  # fmt: skip
    """A fresh learner, task settings and benchmark settings for ``variant`` (its task file,
    or ``source`` instead, with its overrides and ``seed``)."""
    _, name, overrides, task_overrides = VARIANTS[variant]
    tf = source or task_file(name)
    learner = GPFRL(tf.learner.replace(**overrides, seed=seed))
    bench_keys = set(task.BenchParams._fields)
    settings = dataclasses.replace(
        tf.settings, **{k: v for k, v in task_overrides.items() if k not in bench_keys}
    )
    settings.check("settings", learner.n_inputs)
    bench = task.BenchParams()._replace(
        **{k: v for k, v in task_overrides.items() if k in bench_keys}
    )
    return learner, settings, bench


def plant_steps(settings: DCMotorTaskConfig, plant: dc_motor.DCMotorParams) -> int:
    """Euler steps of the plant per controller sample (the task's period / tau)."""
    every = round(settings.period / plant.tau)
    if every < 1 or abs(every * plant.tau - settings.period) > 1e-9 * settings.period:
        raise ValueError(f"the task's period {settings.period} is not a multiple of tau")
    return every


def run_test(
    variant: str,
    seed: int,
    refs: NDArray[np.float64],
    max_trials: int,
    plant: dc_motor.DCMotorParams,
    log_rows: int = 0,
    source: TaskFile | None = None,
    schedule: performance.Schedule | None = None,
) -> dict[str, Any]:
    """One test: follow ``refs`` (deg, one level per segment) learning; the outcome, its
    figures (``performance.step_figures``) and the learned table. ``source`` replaces the
    variant's task file and ``schedule`` the benchmark's segment and settle times."""
    learner, settings, bench = make_learner(variant, seed, source)
    if schedule is not None:
        bench = bench._replace(segment=schedule.segment, settle=schedule.settle)
    records = np.zeros((refs.shape[0], len(task.SEG_COLUMNS)))
    trials_at = np.zeros(refs.shape[0], dtype=np.int64)
    log = np.zeros((max(log_rows, 1), 4))
    used = task.run_schedule(
        learner.params,
        learner.state,
        learner.rng,
        plant,
        settings.params(),
        bench,
        plant_steps(settings, plant),
        np.radians(refs),
        max_trials,
        records,
        trials_at,
        log,
        10 if log_rows else 0,
    )
    rows = int(np.count_nonzero(log[:, 0])) + 1 if log_rows else 0
    rho = learner.rule_probabilities()[:, 0].reshape(len(ERROR_LABELS), len(RATE_LABELS)).T
    return {"trials": int(used), "trials_at": trials_at, "records": records, "rho": rho,
            "figures": performance.step_figures(records, trials_at, used),
            "log": log[:rows], "finite": bool(np.all(np.isfinite(learner.state.w)))}  # fmt: skip


def step_refs(inversions: int, level: float = 90.0) -> NDArray[np.float64]:
    """The step test's levels (deg): ``level``, then inverted ``inversions`` times."""
    return level * np.where(np.arange(inversions + 1) % 2 == 0, 1.0, -1.0)


def summarise_step(tests: list[dict[str, Any]]) -> dict[str, Any]:
    """Trials to learn, inversion failures, steady-state error and overshoot over tests (each
    test's figures are ``performance.step_figures``, what ``make demo`` reports for one run)."""
    figures = [t["figures"] for t in tests]
    learned = [f["trials_to_learn"] or -1 for f in figures]
    ok = [f for f in figures if f["completed"] and f["steady_state_error_deg"] is not None]
    sse = [f["steady_state_error_deg"] for f in ok]
    ovs = [f["overshoot_deg"] for f in ok]
    first_ovs = [f["overshoot_first_step_deg"] for f in figures if f["trials_to_learn"]]
    return {
        "trials_to_learn": learned,
        "learned_tests": sum(1 for n in learned if n > 0),
        "trials_to_learn_mean": float(np.mean([n for n in learned if n > 0]))
        if any(n > 0 for n in learned) else None,
        "inversion_failures": [f["inversion_failures"] for f in figures],
        "completed_tests": sum(1 for f in figures if f["completed"]),
        "steady_state_error_deg_mean": float(np.mean(sse)) if sse else None,
        "steady_state_error_deg_max": float(np.max(sse)) if sse else None,
        "overshoot_deg_mean": float(np.mean(ovs)) if ovs else None,
        "overshoot_deg_max": float(np.max(ovs)) if ovs else None,
        "overshoot_first_step_deg_mean": float(np.mean(first_ovs)) if first_ovs else None,
        "weights_finite": sum(t["finite"] for t in tests),
    }  # fmt: skip


def random_refs(rng: np.random.Generator, n: int) -> NDArray[np.float64]:
    """A square wave of random amplitude: 20-90 deg, alternating sign, first level positive."""
    return rng.uniform(20.0, 90.0, n) * np.where(np.arange(n) % 2 == 0, 1.0, -1.0)


def summarise_random(tests: list[dict[str, Any]]) -> dict[str, Any]:
    """Trials to hold the first (positive) level and further trials for the first inverted."""
    pos = [int(t["trials_at"][0]) for t in tests]
    neg = [int(t["trials_at"][1] - t["trials_at"][0]) if t["trials_at"][1] > 0 else None
           for t in tests]  # fmt: skip
    ok_pos = [n for n in pos if n > 0]
    ok_neg = [n for n in neg if n is not None]
    return {
        "trials_positive": pos,
        "trials_after_inversion": neg,
        "trials_positive_mean": float(np.mean(ok_pos)) if ok_pos else None,
        "trials_after_inversion_mean": float(np.mean(ok_neg)) if ok_neg else None,
        "completed_tests": sum(1 for t in tests if t["trials_at"][-1] > 0),
    }


def plot_response(log: NDArray[np.float64], title: str, path: Path) -> None:
    """Angle and reference over time (Fig. 6.37/6.38) for one test, with a steady-state zoom."""
    plt = pyplot()
    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(9, 6))
    ax.plot(log[:, 0], log[:, 1], "k--", lw=1, label="reference")
    ax.plot(log[:, 0], log[:, 2], "tab:blue", lw=1, label="output-shaft angle")
    ax.set_xlabel("time (s; trials back to back)")
    ax.set_ylabel("angle (deg)")
    ax.set_title(title)
    ax.legend(loc="lower left", fontsize=8)
    last = log[-1500:] if log.shape[0] > 1500 else log
    err = last[:, 1] - last[:, 2]
    zoom.plot(last[:, 0], err, "tab:red", lw=1)
    zoom.axhline(0.0, color="k", lw=0.5)
    zoom.set_xlabel("time (s)")
    zoom.set_ylabel("error (deg), last 1.5 s")
    save_figure(fig, path, dpi=110)


def plot_trials(summaries: dict[str, dict[str, Any]], max_trials: int, path: Path) -> None:
    """Trials to learn the 90 deg step per test, per variant (failed tests at max_trials)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 3.8))
    width = 0.8 / max(1, len(summaries))
    for v, (name, s) in enumerate(summaries.items()):
        n = np.array([x if x > 0 else max_trials for x in s["step"]["trials_to_learn"]])
        ax.bar(np.arange(n.size) + v * width, n, width, label=name)
    ax.axhline(PAPER["trials_to_learn"], color="k", ls="--", lw=1, label="dissertation: 4")
    ax.set_xlabel("test")
    ax.set_ylabel(f"trials to learn (not learned: {max_trials})")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    save_figure(fig, path, dpi=110)


def plot_probabilities(tables: dict[str, NDArray[np.float64]], path: Path) -> None:
    """The learned rule probabilities beside Table 6.14, as heat maps."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(tables), figsize=(4.2 * len(tables), 3.6))
    for ax, (name, rho) in zip(np.atleast_1d(axes), tables.items(), strict=True):
        shown = np.nan_to_num(rho, nan=-1.0)
        im = ax.imshow(shown, vmin=0.0, vmax=1.0, cmap="coolwarm")
        for (i, j), value in np.ndenumerate(rho):
            ax.text(j, i, "nan" if np.isnan(value) else f"{value:.2f}", ha="center",
                    va="center", fontsize=7)  # fmt: skip
        ax.set_xticks(range(len(ERROR_LABELS)), ERROR_LABELS)
        ax.set_yticks(range(rho.shape[0]), RATE_LABELS[: rho.shape[0]])
        ax.set_xlabel("error")
        ax.set_ylabel("error rate")
        ax.set_title(name, fontsize=9)
    fig.colorbar(im, ax=axes, shrink=0.8, label="rho (+24 V)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = parser(NAME, __doc__.splitlines()[0], default_seed=1000)
    p.add_argument("--tests", type=int, default=20, help="tests per variant (20)")
    p.add_argument("--inversions", type=int, default=10, help="inversions after learning (10)")
    p.add_argument("--random-levels", type=int, default=6, help="random-step levels (6)")
    p.add_argument("--max-trials", type=int, default=100, help="trials before a test fails")
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    args = p.parse_args(argv)
    plant = dc_motor.DCMotorParams()
    settings = task_file().settings
    bench = task.BenchParams()
    params = {"seed": args.seed, "tests": args.tests, "inversions": args.inversions,
              "random_levels": args.random_levels, "max_trials": args.max_trials,
              "gear_ratio": plant.gear_ratio, "tau": plant.tau,
              "control_every": plant_steps(settings, plant), "segment_s": bench.segment,
              "variants": args.variants, "jit": JIT_ENABLED, "out": str(args.out)}  # fmt: skip
    announce(NAME, params)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    levels = step_refs(args.inversions)
    summaries: dict[str, dict[str, Any]] = {}
    tables: dict[str, NDArray[np.float64]] = {"Table 6.14 (dissertation)": TABLE_6_14}
    progress = Progress("tests", len(args.variants) * args.tests)
    done = 0
    for variant in args.variants:
        step_tests, random_tests = [], []
        for i in range(args.tests):
            seed = args.seed + i
            step_tests.append(run_test(variant, seed, levels, args.max_trials, plant,
                                       log_rows=200_000 if i == 0 else 0))  # fmt: skip
            refs = random_refs(np.random.default_rng(seed), args.random_levels)
            random_tests.append(run_test(variant, seed, refs, args.max_trials, plant))
            done += 1
            progress.update(done, variant)
        first = step_tests[0]
        summaries[variant] = {
            "description": VARIANTS[variant][0],
            "step": summarise_step(step_tests),
            "random_step": summarise_random(random_tests),
            "probability_matrix_test0": first["rho"],
        }
        tables[f"{variant} (test 0)"] = first["rho"]
        plot_response(first["log"], f"{variant}, seed {args.seed}: 90 deg step, then inversions",
                      args.out / f"{NAME}_response_{variant}.png")  # fmt: skip
    wall = time.perf_counter() - t0
    for variant, s in summaries.items():
        st, rs = s["step"], s["random_step"]
        print(
            f"  {variant}: learned {st['learned_tests']}/{args.tests} tests, trials "
            f"{st['trials_to_learn']}, completed {st['completed_tests']}, sse "
            f"{st['steady_state_error_deg_mean']}, overshoot {st['overshoot_deg_max']}; random "
            f"steps {rs['trials_positive_mean']} + {rs['trials_after_inversion_mean']}"
        )
    plot_trials(summaries, args.max_trials, args.out / f"{NAME}_trials.png")
    plot_probabilities(tables, args.out / f"{NAME}_probabilities.png")
    path = write_results(args.out, {"benchmark": NAME, "parameters": params,
                                    "plant": plant._asdict(),
                                    "task": dataclasses.asdict(settings),
                                    "bench": bench._asdict(),
                                    "dissertation": PAPER, "table_6_14": TABLE_6_14,
                                    "variants": summaries, "wall_s": wall})  # fmt: skip
    print(f"{NAME}: wrote {path} and PNGs in {wall:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
