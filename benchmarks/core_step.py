"""Benchmark: nanoseconds per GPFRL learning step (observe + act) of the core.

Three ways of running the very same kernels on the cart-pole configuration (16 rules, one
agent, appendix B's options with a guard on 1/rho so the weights stay finite):

* ``compiled loop``: a kernel loop calling the kernels, as the reproduction benchmarks do;
* ``GPFRL.step``: one Python call per step, as the ROS node does;
* ``pure Python``: the compiled loop's own code run uncompiled (``GPFRL_NO_JIT=1``, in a
  subprocess), the reference the issue asks for.

Inputs are a seeded random walk over the membership functions' range; the reward is -1 when
the walk leaves the box (then the episode restarts). Writes ``results.json`` and
``core_step.png`` under ``--out`` (default ``runs/bench/core_step``).

Run: ``python -m benchmarks.core_step [--seed S] [--steps N] [--out DIR]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks import common
from gpfrl_core import GPFRL, load_config
from gpfrl_core.config import LearnerConfig, shipped_learner
from gpfrl_core.jit import JIT_ENABLED, kernel
from gpfrl_core.learner import Params, State, act_kernel, observe_kernel, reset_kernel


def config(seed: int) -> LearnerConfig:
    cfg = load_config(shipped_learner("cartpole_appendix_b"))
    return cfg.replace(actor={"rho_guard": 0.01}, seed=seed)


@kernel
def walk_loop(c: Params, s: State, rng: np.random.Generator, n: int) -> int:
    """``n`` learning steps on a random walk; returns the number of episodes."""
    x = np.zeros(4)
    r = np.zeros(1)
    scale = np.ones(s.P.shape[0])  # exploration as configured
    reset_kernel(c, s, x)
    act_kernel(c, s, rng, scale)
    episodes = 1
    for _ in range(n):
        failed = False
        for i in range(4):
            x[i] += 0.02 * rng.standard_normal() + 0.001 * s.u[0]
            if abs(x[i]) > 0.2:
                failed = True
        r[0] = -1.0 if failed else 0.0
        observe_kernel(c, s, x, r, failed)
        if failed:
            x[:] = 0.0
            reset_kernel(c, s, x)
            episodes += 1
        act_kernel(c, s, rng, scale)
    return episodes


def time_compiled(seed: int, steps: int) -> float:
    learner = GPFRL(config(seed))
    walk_loop(learner.params, learner.state, learner.rng, 10)  # compile (or load the cache)
    t0 = time.perf_counter()
    walk_loop(learner.params, learner.state, learner.rng, steps)
    return (time.perf_counter() - t0) / steps * 1e9


def time_python_calls(seed: int, steps: int) -> float:
    learner = GPFRL(config(seed))
    rng = np.random.default_rng(seed)
    x = np.zeros(4)
    learner.reset(x)
    learner.step(x, 0.0)  # compile (or load the cache) outside the timing
    t0 = time.perf_counter()
    for _ in range(steps):
        x += 0.02 * rng.standard_normal(4)
        failed = bool(np.any(np.abs(x) > 0.2))
        learner.step(x, -1.0 if failed else 0.0, failed)
        if failed:
            x[:] = 0.0
            learner.reset(x)
    return (time.perf_counter() - t0) / steps * 1e9


def time_pure_python(seed: int, steps: int) -> float:
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); from benchmarks import core_step as b; "
        "print(b.time_compiled(int(sys.argv[2]), int(sys.argv[3])))"
    )
    env = {**os.environ, "GPFRL_NO_JIT": "1"}
    here = str(Path(__file__).resolve().parents[1])  # where the benchmarks package is
    out = subprocess.run(
        [sys.executable, "-c", code, here, str(seed), str(steps)],
        env=env, capture_output=True, text=True, check=True,
    )  # fmt: skip
    return float(out.stdout.strip().splitlines()[-1])


def plot(results: dict[str, float], path: Path) -> None:
    plt = common.pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.2))
    names = list(results)
    values = [results[n] for n in names]
    bars = ax.barh(names, values, color=["tab:green", "tab:blue", "tab:gray"])
    ax.set_xscale("log")
    ax.set_xlabel("ns per learning step (log scale)")
    ax.set_title("GPFRL core, cart-pole configuration (16 rules)")
    ax.bar_label(bars, labels=[f"{v:,.0f} ns" for v in values], padding=3)
    ax.set_xlim(right=max(values) * 8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=2_000_000, help="compiled-loop steps")
    parser.add_argument("--out", type=Path, default=Path("runs/bench/core_step"))
    args = parser.parse_args(argv)
    if args.steps < 1000:
        parser.error("--steps must be at least 1000")
    python_steps = max(1000, args.steps // 100)
    print(f"core_step: seed {args.seed}, {args.steps} compiled steps, {python_steps} Python "
          f"steps, numba {'on' if JIT_ENABLED else 'OFF'}, out {args.out}")  # fmt: skip
    if not JIT_ENABLED:
        print("core_step: numba is not in use; the compiled figure is pure Python too")
    results: dict[str, float] = {}
    for name, fn, n in (
        ("compiled loop", time_compiled, args.steps),
        ("GPFRL.step (node path)", time_python_calls, python_steps),
        ("pure Python (no JIT)", time_pure_python, python_steps),
    ):
        print(f"  timing {name} over {n} steps ...", flush=True)
        results[name] = fn(args.seed, n)
        print(f"  {name:<24} {results[name]:>12,.0f} ns/step")
    args.out.mkdir(parents=True, exist_ok=True)
    summary = {
        "benchmark": "core_step",
        "seed": args.seed,
        "steps": {"compiled": args.steps, "python": python_steps},
        "ns_per_step": results,
        "speedup_vs_pure_python": results["pure Python (no JIT)"] / results["compiled loop"],
        "jit": JIT_ENABLED,
        "machine": {"python": platform.python_version(), "cpu": platform.machine(),
                    "cores": os.cpu_count()},
    }  # fmt: skip
    (args.out / "results.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot(results, args.out / "core_step.png")
    print(f"core_step: wrote {args.out / 'results.json'} and {args.out / 'core_step.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
