"""The DC-motor benchmark's compiled loop (section 6.3.2, appendix C's protocol) around the
learning node's own task: the per-sample equations of ``gpfrl_core.performance`` (inputs,
IAE/ITAE, failure, voltage) with the settings of ``tasks/dc_motor.yaml``, and the trial
choreography of ``gpfrl_core.runner.Runner`` for a plant that is reset after a failure.

Each controller sample is one plant state per control period (1e-4 s = 10 Euler steps of
1e-5 s), observed with the reference at the state's time, as ``dc_motor_sim`` publishes them
in lock-step: the state that ends a segment is the first one seen with the next reference.
What the benchmark adds (:class:`BenchParams`): the schedule of reference segments, the
retries (a failed segment is tried again from rest at 0, in a new trial) and two variants of
the action (appendix C's uniform term on P, the sign credit) that are not core options.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gpfrl_core import performance
from gpfrl_core.jit import kernel
from gpfrl_core.learner import Params, State, act_kernel, observe_kernel, reset_kernel
from gpfrl_sim.plants import dc_motor

#: Columns of a segment record (one row per reference segment; angles in degrees).
SEG_REF, SEG_DELTA, SEG_FAILED, SEG_TIME, SEG_SSE, SEG_OVERSHOOT, SEG_IAE, SEG_ITAE = range(8)
SEG_COLUMNS = ("ref", "delta", "failed", "time", "sse", "overshoot", "iae", "itae")


class BenchParams(NamedTuple):
    """The benchmark's protocol and action variants (the task's settings are the task file's)."""

    segment: float = 1.5  # s between reference changes, and t_lim of eq. 6.25
    settle: float = 1.0  # s after a change after which the error counts as steady state
    noise_range: float = 0.0  # appendix C random(range): U(-range/200, range/200) on P
    credit_sign: bool = False  # variant: eta := sign of the voltage applied (action credit)


@kernel
def choose(c: Params, s: State, rng: np.random.Generator, b: BenchParams) -> float:
    """Appendix C ``get_prob``/``get_action``: +high if P (+ the uniform term) > 0.5, else low.

    The core's bang-bang (P + eta > threshold) with no noise; the uniform term of appendix C's
    ``random(range)`` is not a core option, so it is added here when ``noise_range`` > 0.
    """
    act_kernel(c, s, rng)
    if b.noise_range > 0.0:
        z = b.noise_range * (rng.random() - 0.5) / 100.0
        s.u[0] = c.high if s.P[0] + z > c.threshold else c.low
    if b.credit_sign:
        s.eta[0] = 1.0 if s.u[0] > 0.0 else -1.0
    return s.u[0]


@kernel
def sample(
    c: Params,
    s: State,
    rng: np.random.Generator,
    t: performance.TrackingParams,
    b: BenchParams,
    m: NDArray[np.float64],
    x: NDArray[np.float64],
    r: NDArray[np.float64],
    reference: float,
    theta: float,
    omega: float,
    new_trial: bool,
) -> bool:
    """``Runner.step`` for one state (rad, rad/s) one control period after the last, compiled:
    a trial's first sample resets the learner, any other is a learning step (r = -1 and a
    terminal step on a failure). Returns True on a failure (no action chosen: the caller
    resets the plant, and the next sample starts a trial)."""
    fail = performance.track(m, reference, theta, omega, 0 if new_trial else 1, t, x)
    if new_trial:
        reset_kernel(c, s, x)
        choose(c, s, rng, b)
        return False
    r[0] = -1.0 if fail else 0.0
    observe_kernel(c, s, x, r, fail)
    if fail:
        performance.begin_trial(m)
        return True
    choose(c, s, rng, b)
    return False


@kernel
def run_schedule(
    c: Params,
    s: State,
    rng: np.random.Generator,
    p: dc_motor.DCMotorParams,
    t: performance.TrackingParams,
    b: BenchParams,
    every: int,
    refs: NDArray[np.float64],
    max_trials: int,
    records: NDArray[np.float64],
    trials_at: NDArray[np.int64],
    log: NDArray[np.float64],
    log_every: int,
) -> int:
    """Follow the reference levels ``refs`` (rad), one per ``b.segment`` seconds, learning.

    ``every`` plant steps make one control period. Every trial starts at rest at 0. A segment
    is *passed* when it ends without failure; on a failure the trial ends, the plant is reset
    and the same segment is tried again from 0, in a new trial, until it passes or
    ``max_trials`` trials have been used in all. ``records[i]`` is the last attempt at
    segment i; ``trials_at[i]`` the number of trials used when segment i passed (-1 if never).
    Every ``log_every`` samples a row [time, ref, theta, volt] (deg, V) goes into ``log``
    while it has room. Returns the trials used.
    """
    n_refs = refs.shape[0]
    for i in range(n_refs):
        trials_at[i] = -1
    state = np.zeros(3)
    m = np.zeros(performance.N_SLOTS)
    performance.begin_trial(m)
    x = np.zeros(2)
    r = np.zeros(1)
    n_samples = int(b.segment / t.period + 0.5)
    trials = 1
    new_trial = True
    clock = 0.0
    row = 0
    i = 0
    k = 0
    level = 0.0
    delta = refs[0] * performance.DEG
    sse_sum = 0.0
    sse_n = 0
    overshoot = 0.0
    while True:
        if not new_trial:
            clock += t.period
        fail = sample(c, s, rng, t, b, m, x, r, refs[i], state[0], state[1], new_trial)
        new_trial = False
        e = x[0]
        sign = 1.0 if delta >= 0.0 else -1.0
        overshoot = max(overshoot, -sign * e)
        if m[performance.TIME] >= b.settle:
            sse_sum += abs(e)
            sse_n += 1
        if log_every > 0 and k % log_every == 0 and row < log.shape[0]:
            log[row, 0] = clock
            log[row, 1] = refs[i] * performance.DEG
            log[row, 2] = state[0] * performance.DEG
            log[row, 3] = performance.voltage(s.u[0], t)
            row += 1
        k += 1
        if fail or k == n_samples:
            rec = records[i]
            rec[SEG_REF] = refs[i] * performance.DEG
            rec[SEG_DELTA] = delta
            rec[SEG_FAILED] = 1.0 if fail else 0.0
            rec[SEG_TIME] = m[performance.TIME]
            rec[SEG_SSE] = sse_sum / sse_n if sse_n > 0 else np.nan
            rec[SEG_OVERSHOOT] = overshoot
            rec[SEG_IAE] = m[performance.IAE]
            rec[SEG_ITAE] = m[performance.ITAE]
            k = 0
            sse_sum = 0.0
            sse_n = 0
            overshoot = 0.0
            if fail:
                if trials >= max_trials:
                    return trials
                trials += 1
                state[:] = 0.0
                new_trial = True
                delta = refs[i] * performance.DEG
                continue
            trials_at[i] = trials
            level = refs[i] * performance.DEG
            i += 1
            if i == n_refs:
                return trials
            delta = refs[i] * performance.DEG - level
        dc_motor.run(state, performance.voltage(s.u[0], t), every, p)
