"""Baseline: the AHC (ASE/ACE with 162 boxes) of Barto, Sutton and Anderson (1983) on the
same cart-pole and the same protocol as the GPFRL reproduction.

The dissertation's Table 6.9 quotes AHC at 75 trials. Boxes: x at +-0.8 m, x_dot at
+-0.5 m/s, theta at 0, +-1 and +-6 degrees, theta_dot at +-50 deg/s (3 x 3 x 6 x 3 = 162).
ASE: push right with probability 1 / (1 + e^-w[box]) (the stochastic unit of the published
simulations), w += alpha rhat e with an eligibility trace e of (y - 1/2) decaying by 0.9;
ACE: p = v[box], rhat = r + gamma p - p_old (p = 0 on failure), v += beta rhat xbar with a
trace decaying by 0.8. alpha 1000, beta 0.5, gamma 0.95; force +-10 N; every trial starts at
the state 0; success is 500,000 steps balanced, a run fails after 500 trials.

Run: ``python -m benchmarks.ahc_cartpole [--runs 100] [--seed S] [--out DIR]``.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numpy.typing import NDArray

from benchmarks import common
from gpfrl_core.jit import kernel
from gpfrl_sim.plants import cartpole

ALPHA, BETA, GAMMA, LAMBDA_W, LAMBDA_V = 1000.0, 0.5, 0.95, 0.9, 0.8
N_BOXES = 162


@kernel
def box(state: NDArray[np.float64]) -> int:
    """The box (0..161) of Barto et al.'s partition holding ``state``."""
    x, x_dot, theta, theta_dot = state[0], state[1], state[2], state[3]
    one, six, fifty = math.radians(1.0), math.radians(6.0), math.radians(50.0)
    b = 0 if x < -0.8 else (1 if x < 0.8 else 2)
    b += 0 if x_dot < -0.5 else (3 if x_dot < 0.5 else 6)
    if theta < -six:
        b += 0
    elif theta < -one:
        b += 9
    elif theta < 0.0:
        b += 18
    elif theta < one:
        b += 27
    elif theta < six:
        b += 36
    else:
        b += 45
    b += 0 if theta_dot < -fifty else (54 if theta_dot < fifty else 108)
    return b


@kernel
def run_ahc(
    rng: np.random.Generator, p: cartpole.CartPoleParams, max_trials: int, max_steps: int,
    trial_steps: NDArray[np.int64],
) -> tuple:  # fmt: skip
    """One AHC run; returns (balanced, trials, total steps)."""
    w = np.zeros(N_BOXES)
    v = np.zeros(N_BOXES)
    e = np.zeros(N_BOXES)
    xbar = np.zeros(N_BOXES)
    # Boxes whose traces are not yet negligible: the update loops over these only (a trace
    # below 1e-12 changes no weight measurably and is set to 0).
    active = np.zeros(N_BOXES, dtype=np.int64)
    is_active = np.zeros(N_BOXES, dtype=np.bool_)
    n_active = 0
    state = np.zeros(4)
    b = box(state)
    trials, steps, total = 0, 0, 0
    while True:
        prob = 1.0 / (1.0 + math.exp(-max(-50.0, min(w[b], 50.0))))
        y = 1.0 if rng.random() < prob else 0.0
        if not is_active[b]:
            is_active[b] = True
            active[n_active] = b
            n_active += 1
        e[b] += (1.0 - LAMBDA_W) * (y - 0.5)
        xbar[b] += 1.0 - LAMBDA_V
        p_old = v[b]
        cartpole.step(state, 10.0 if y > 0.5 else -10.0, p)
        steps += 1
        total += 1
        failed = cartpole.failed(state, p)
        if failed:
            r, pred = -1.0, 0.0
        else:
            r = 0.0
            b = box(state)
            pred = v[b]
        rhat = r + GAMMA * pred - p_old
        kept = 0
        for a in range(n_active):
            i = active[a]
            w[i] += ALPHA * rhat * e[i]
            v[i] += BETA * rhat * xbar[i]
            e[i] *= LAMBDA_W
            xbar[i] *= LAMBDA_V
            if failed or (abs(e[i]) < 1e-12 and xbar[i] < 1e-12):
                e[i] = 0.0
                xbar[i] = 0.0
                is_active[i] = False
            else:
                active[kept] = i
                kept += 1
        n_active = kept
        if failed:
            trial_steps[trials] = steps
            trials += 1
            if trials >= max_trials:
                return False, trials, total
            state[:] = 0.0
            b = box(state)
            steps = 0
        elif steps >= max_steps:
            trial_steps[trials] = steps
            return True, trials + 1, total


def main(argv: list[str] | None = None) -> int:
    parser = common.parser("ahc_cartpole", __doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--max-trials", type=int, default=500)
    parser.add_argument("--max-steps", type=int, default=500_000)
    args = parser.parse_args(argv)
    params = {"runs": args.runs, "max_trials": args.max_trials, "max_steps": args.max_steps,
              "seed": args.seed, "alpha": ALPHA, "beta": BETA, "gamma": GAMMA,
              "lambda_w": LAMBDA_W, "lambda_v": LAMBDA_V, "out": args.out}  # fmt: skip
    common.announce("ahc_cartpole", params)
    plant = cartpole.CartPoleParams()
    run_ahc(np.random.default_rng(0), plant, 2, 10, np.zeros(3, dtype=np.int64))  # compile
    progress = common.Progress("runs", args.runs)
    t0 = time.perf_counter()

    def one(i: int) -> tuple[bool, int, int]:
        rng = np.random.default_rng([args.seed, i])
        steps = np.zeros(args.max_trials + 1, dtype=np.int64)
        return run_ahc(rng, plant, args.max_trials, args.max_steps, steps)

    outcomes: list[tuple[bool, int, int]] = []
    with ThreadPoolExecutor(max_workers=2) as pool:
        for out in pool.map(one, range(args.runs)):
            outcomes.append(out)
            progress.update(len(outcomes))
    wall = time.perf_counter() - t0
    ok = [n for balanced, n, _ in outcomes if balanced]
    results = {
        "benchmark": "ahc_cartpole", "parameters": params, "runs": args.runs,
        "mean_trials": float(np.mean(ok)) if ok else None,
        "min_trials": min(ok) if ok else None, "max_trials": max(ok) if ok else None,
        "median_trials": float(np.median(ok)) if ok else None,
        "failed_runs": args.runs - len(ok), "trials": [n for _, n, _ in outcomes],
        "total_steps": int(sum(t for _, _, t in outcomes)), "wall_s": wall,
    }  # fmt: skip
    path = common.write_results(args.out, results)
    plt = common.pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.hist(ok, bins=20, color="tab:orange")
    ax.set_xlabel("trials to balance 500,000 steps")
    ax.set_ylabel("runs")
    ax.set_title(f"AHC (162 boxes): {len(ok)}/{args.runs} runs learned, "
                 f"mean {results['mean_trials'] or float('nan'):.1f} trials")  # fmt: skip
    common.save_figure(fig, args.out / "trials.png")
    print(f"ahc_cartpole: {len(ok)}/{args.runs} runs learned; trials mean "
          f"{results['mean_trials']}, min {results['min_trials']}, max {results['max_trials']}; "
          f"{wall:.1f} s; wrote {path}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
