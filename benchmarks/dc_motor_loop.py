"""The DC-motor benchmark's compiled loop (section 6.3.2, appendix C's protocol) around the
learning node's own task: the per-sample equations of ``gpfrl_core.performance`` (inputs,
IAE/ITAE, failure, voltage) with the settings of ``tasks/dc_motor.yaml``, and the trial
choreography of ``gpfrl_core.runner.Runner`` for a plant that is reset after a failure.

Each controller sample is one plant state per control period (1e-4 s = 10 Euler steps of
1e-5 s), observed with the reference at the state's time, as ``dc_motor_sim`` publishes them
in lock-step: the state that ends a segment is the first one seen with the next reference.
The schedule of reference segments, the retries (a failed segment is tried again from rest at
0, in a new trial) and the figures are ``gpfrl_core.performance``'s (``schedule_sample``), the
protocol ``dc_motor_sim`` runs with the learning node (a failure: ``dc_motor/reset``). What the
benchmark adds (:class:`BenchParams`): appendix C's uniform term on P, which is not a core
option (the faithful ``appendix_c_noise``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gpfrl_core import performance
from gpfrl_core.jit import kernel
from gpfrl_core.learner import Params, State, act_kernel, observe_kernel, reset_kernel
from gpfrl_sim.plants import dc_motor

#: Columns of a segment record (``gpfrl_core.performance``: the schedule's figures).
SEG_COLUMNS = performance.SEG_COLUMNS
SEG_SSE, SEG_OVERSHOOT = performance.SEG_SSE, performance.SEG_OVERSHOOT


class BenchParams(NamedTuple):
    """The benchmark's protocol (``performance.Schedule``'s) and its action variant (the
    task's settings are the task file's, the learner's options its learner file's)."""

    segment: float = performance.Schedule().segment  # s per level, and t_lim of eq. 6.25
    settle: float = performance.Schedule().settle  # s into a level where steady state begins
    noise_range: float = 0.0  # appendix C random(range): U(-range/200, range/200) on P


@kernel
def choose(c: Params, s: State, rng: np.random.Generator, b: BenchParams) -> float:
    """Appendix C ``get_prob``/``get_action``: +high if P (+ the uniform term) > 0.5, else low.

    The core's bang-bang (P + eta > threshold) with no noise; the uniform term of appendix C's
    ``random(range)`` is not a core option, so it is added here when ``noise_range`` > 0 (the
    faithful variant ``appendix_c_noise`` only: it is not combined with a sign credit).
    """
    act_kernel(c, s, rng, np.ones(s.P.shape[0]))  # exploration as configured
    if b.noise_range > 0.0:
        z = b.noise_range * (rng.random() - 0.5) / 100.0
        s.u[0] = c.high if s.P[0] + z > c.threshold else c.low
    return s.u[0]


@kernel
def sample(c: Params, s: State, rng: np.random.Generator, t: performance.TrackingParams,
           b: BenchParams, m: NDArray[np.float64], x: NDArray[np.float64],
           r: NDArray[np.float64], reference: float, theta: float, omega: float,
           new_trial: bool) -> bool:  # fmt: skip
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
    """Follow the reference levels ``refs`` (rad), one per ``b.segment`` seconds, learning,
    under the schedule of ``gpfrl_core.performance`` (``schedule_sample``: what
    ``dc_motor_sim`` runs with ``gpfrl_node`` in lock-step).

    ``every`` plant steps make one control period. Every trial starts at rest at 0; on a
    failure the plant is reset and the same segment is tried again, in a new trial, until it
    passes or ``max_trials`` trials have been used in all. ``records`` and ``trials_at`` are
    ``schedule_sample``'s. Every ``log_every`` samples a row [time, ref, theta, volt] (deg, V)
    goes into ``log`` while it has room. Returns the trials used.
    """
    for i in range(refs.shape[0]):
        trials_at[i] = -1
    state = np.zeros(3)
    m = np.zeros(performance.N_SLOTS)
    performance.begin_trial(m)
    g = performance.new_schedule()
    x = np.zeros(2)
    r = np.zeros(1)
    n_samples = int(b.segment / t.period + 0.5)
    new_trial = True
    clock = 0.0
    row = 0
    k = 0
    while True:
        if not new_trial:
            clock += t.period
        i = int(g[performance.SEGMENT])
        fail = sample(c, s, rng, t, b, m, x, r, refs[i], state[0], state[1], new_trial)
        new_trial = False
        if log_every > 0 and k % log_every == 0 and row < log.shape[0]:
            log[row, 0] = clock
            log[row, 1] = refs[i] * performance.DEG
            log[row, 2] = state[0] * performance.DEG
            log[row, 3] = performance.voltage(s.u[0], t)
            row += 1
        k += 1
        status = performance.schedule_sample(g, m, x[0], fail, refs[i] * performance.DEG,
                                             n_samples, b.settle, max_trials, records,
                                             trials_at)  # fmt: skip
        if status == performance.DONE:
            return int(g[performance.TRIALS])
        if status == performance.FAILED:
            state[:] = 0.0
            new_trial = True
            continue
        dc_motor.run(state, performance.voltage(s.u[0], t), every, p)
