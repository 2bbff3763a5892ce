"""The compiled cart-pole learning loop shared by the cart-pole benchmarks and tests."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gpfrl_core.jit import kernel
from gpfrl_core.learner import Params, State, act_kernel, observe_kernel, reset_kernel
from gpfrl_sim.plants import cartpole

#: Outcomes of a run.
BALANCED = 0  # a trial reached max_steps
FAILED_RUN = 1  # max_trials trials failed
DIVERGED = 2  # the state became NaN: the failure test never trips again (appendix B's fate)


@kernel
def run(
    c: Params,
    s: State,
    rng: np.random.Generator,
    p: cartpole.CartPoleParams,
    max_trials: int,
    max_steps: int,
    credit_failed_state: bool,
    trial_steps: NDArray[np.int64],
    theta_stats: NDArray[np.float64],
    end_state: NDArray[np.float64],
) -> tuple:
    """Learn until a trial balances ``max_steps`` steps or ``max_trials`` trials fail.

    Every trial starts at the state 0. On a failure the learner gets r = -1 on a terminal step:
    as appendix B does it (``credit_failed_state`` false) the step observes the reset state;
    otherwise it observes the state that failed and the next trial starts with a reset.
    ``trial_steps[i]`` receives the length of trial i; ``theta_stats`` the mean |theta|, the
    RMS theta and the peak-to-peak theta (degrees) of the last trial; ``end_state`` the plant's
    state after the last step (the failing state of a failed run). Returns (outcome, trials,
    total steps); :func:`gpfrl_core.trials.outcome` makes the figures of ``trial_steps``.
    """
    state = np.zeros(4)
    r = np.zeros(1)
    scale = np.ones(s.P.shape[0])  # exploration as configured
    reset_kernel(c, s, state)
    act_kernel(c, s, rng, scale)
    trials = 0
    steps = 0
    total = 0
    abs_sum = 0.0
    sq_sum = 0.0
    th_min = 0.0
    th_max = 0.0
    while True:
        cartpole.step(state, s.u[0], p)
        steps += 1
        total += 1
        th = state[2] * 180.0 / math.pi
        if math.isnan(th):
            trial_steps[trials] = steps
            end_state[:] = state
            return DIVERGED, trials + 1, total
        abs_sum += abs(th)
        sq_sum += th * th
        th_min = min(th_min, th)
        th_max = max(th_max, th)
        if cartpole.failed(state, p):
            trial_steps[trials] = steps
            end_state[:] = state
            trials += 1
            r[0] = -1.0
            if credit_failed_state:
                observe_kernel(c, s, state, r, True)
                state[:] = 0.0
                reset_kernel(c, s, state)
            else:
                state[:] = 0.0
                observe_kernel(c, s, state, r, True)
            if trials >= max_trials:
                return FAILED_RUN, trials, total
            steps = 0
            abs_sum = 0.0
            sq_sum = 0.0
            th_min = 0.0
            th_max = 0.0
        else:
            r[0] = 0.0
            observe_kernel(c, s, state, r, False)
            if steps >= max_steps:
                trial_steps[trials] = steps
                end_state[:] = state
                theta_stats[0] = abs_sum / steps
                theta_stats[1] = math.sqrt(sq_sum / steps)
                theta_stats[2] = th_max - th_min
                return BALANCED, trials + 1, total
        act_kernel(c, s, rng, scale)
