"""The DC-motor task of section 6.3.2: reference, error inputs, IAE/ITAE failure signal and
the compiled learning loops shared by ``benchmarks/dc_motor.py`` and its tests.

Reading of appendix C (``CError::get_error``), kept in :class:`TaskParams`:

* the error e = theta_ref - theta is in degrees (the membership centres of Table 6.11 are);
* its rate is ``rate_gain`` x (e - e_old), the difference limited to +-0.1 deg, and 0 on the
  first sample of a trial (``first_run``). e_old is the error one plant step (tau) back, as
  when ``get_error`` runs at every plant step: the rate is then 10000 x de per 1e-5 s, i.e. in
  units of 10 deg/s, and Table 6.12's +-35/+-70 span 350-700 deg/s, the speeds the geared
  output reaches. (Taking the difference over one 1e-4 s controller sample instead,
  ``rate_per_plant_step=False``, gives deg/s: any motion above about 650 deg/s then makes
  every rule's strength underflow to 0, P = 0 and the action -24 V, and nothing can learn);
* the controller acts every ``control_every`` = 10 plant steps (1e-4 s, reading the factor
  10000 as the inverse of its period; appendix C does not print the main loop), holding its
  voltage in between;
* IAE and ITAE (eq. 6.19, 6.20) are accumulated with ``|e| tau`` and ``t |e| tau`` at every
  plant step (the code multiplies by TAU, the text says "computed at every time step"); t is
  the time since the performance indices were last reset;
* the thresholds of eq. 6.23/6.24 are IAE_max = 1.8 + Delta^2 / 2000 and ITAE_max =
  IAE_max / 10 for a reference change of Delta degrees, and the indices and thresholds are
  reset at every change of the reference (the window t < t_lim of eq. 6.25, t_lim = 1.5 s,
  the inversion period);
* failure (r = -1, a terminal step, the plant reset to rest at 0) when ITAE >= ITAE_max *or*
  IAE >= IAE_max, as the code tests it (eq. 6.25 prints *and*); ``fail_on_both`` selects the
  text's reading.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gpfrl_core import performance
from gpfrl_core._jit import kernel
from gpfrl_core.learner import (
    Params,
    State,
    act_kernel,
    observe_kernel,
    perceive_kernel,
    reset_kernel,
)
from gpfrl_sim.plants import dc_motor

DEG = 180.0 / math.pi

#: Columns of a segment record (one row per reference segment).
SEG_REF, SEG_DELTA, SEG_FAILED, SEG_TIME, SEG_SSE, SEG_OVERSHOOT, SEG_IAE, SEG_ITAE = range(8)
SEG_COLUMNS = ("ref", "delta", "failed", "time", "sse", "overshoot", "iae", "itae")


class TaskParams(NamedTuple):
    """The controller's sampling, inputs and failure test (appendix C, eq. 6.19-6.25)."""

    control_every: int = 10  # plant steps per controller decision
    rate_gain: float = 10000.0  # error rate = rate_gain * clamp(e - e_old, +-rate_clip)
    rate_clip: float = 0.1  # deg per sample (appendix C)
    rate_per_plant_step: bool = True  # e_old is the error one plant step back (else one sample)
    iae_base: float = 1.8  # eq. 6.23 (deg s)
    iae_jump_div: float = 2000.0  # eq. 6.23
    itae_div: float = 10.0  # eq. 6.24
    fail_on_both: bool = False  # eq. 6.25 as printed (and) instead of the code's or
    segment: float = 1.5  # s between reference changes, and t_lim of eq. 6.25
    settle: float = 1.0  # s after a change after which the error counts as steady state
    noise_range: float = 0.0  # appendix C random(range): U(-range/200, range/200) on P
    credit_sign: bool = False  # variant: eta := sign of the voltage applied (action credit)
    high: float = 24.0  # volts for P > 0.5
    low: float = -24.0


@kernel
def thresholds(delta: float, t: TaskParams) -> tuple:
    """Eq. 6.23 and 6.24 with the task's constants (``gpfrl_core.performance``)."""
    return performance.iae_limits(delta, t.iae_base, t.iae_jump_div, t.itae_div)


@kernel
def failed(iae: float, itae: float, iae_max: float, itae_max: float, t: TaskParams) -> bool:
    """Eq. 6.25's failure with the task's reading (``gpfrl_core.performance``)."""
    return performance.index_failed(iae, itae, iae_max, itae_max, t.fail_on_both)


@kernel
def error_rate(e: float, e_old: float, t: TaskParams) -> float:
    """Appendix C ``get_error``: rate_gain x (e - e_old) limited to +-rate_clip degrees."""
    d = min(max(e - e_old, -t.rate_clip), t.rate_clip)
    return t.rate_gain * d


@kernel
def choose(c: Params, s: State, rng: np.random.Generator, t: TaskParams) -> float:
    """Appendix C ``get_prob``/``get_action``: +high if P (+ the uniform term) > 0.5, else low.

    The core's bang-bang (P + eta > threshold) with no noise; the uniform term of appendix C's
    ``random(range)`` is not a core option, so it is added here when ``noise_range`` > 0.
    """
    act_kernel(c, s, rng)
    if t.noise_range > 0.0:
        z = t.noise_range * (rng.random() - 0.5) / 100.0
        s.u[0] = t.high if s.P[0] + z > c.threshold else t.low
    if t.credit_sign:
        s.eta[0] = 1.0 if s.u[0] > 0.0 else -1.0
    return s.u[0]


@kernel
def segment(
    c: Params,
    s: State,
    rng: np.random.Generator,
    p: dc_motor.DCMotorParams,
    t: TaskParams,
    state: NDArray[np.float64],
    mem: NDArray[np.float64],
    ref: float,
    delta: float,
    learn: bool,
    log: NDArray[np.float64],
    log_every: int,
    record: NDArray[np.float64],
) -> bool:
    """Run one reference segment of ``t.segment`` seconds at ``ref`` (deg), learning or not.

    ``mem`` carries [e of the last sample, e one plant step back, log rows used] across
    segments. The action in ``s.u`` must be chosen already. Returns True on a failure (the
    learner has then seen the terminal step; the caller resets). Writes the segment's row of
    ``record`` (see ``SEG_COLUMNS``) and, every ``log_every`` samples, rows
    [time, ref, theta, volt] into ``log`` while it has room.
    """
    iae_max, itae_max = thresholds(delta, t)
    iae = 0.0
    itae = 0.0
    time = 0.0
    n_samples = int(t.segment / (t.control_every * p.tau) + 0.5)
    raw = np.zeros(2)
    r = np.zeros(1)
    sse_sum = 0.0
    sse_n = 0
    overshoot = 0.0
    sign = 1.0 if delta >= 0.0 else -1.0
    fail = False
    for k in range(n_samples):
        volt = s.u[0]
        e_prev_step = mem[1]
        for _ in range(t.control_every):
            e_prev_step = ref - state[0] * DEG
            dc_motor.step(state, volt, p)
            time += p.tau
            e_abs = abs(ref - state[0] * DEG)
            iae += e_abs * p.tau
            itae += time * e_abs * p.tau
        e = ref - state[0] * DEG
        e_old = e_prev_step if t.rate_per_plant_step else mem[0]
        raw[0] = e
        raw[1] = error_rate(e, e_old, t) if mem[2] >= 0.0 else 0.0
        mem[0] = e
        mem[1] = e
        mem[2] = 1.0
        overshoot = max(overshoot, -sign * e)
        if time >= t.settle:
            sse_sum += abs(e)
            sse_n += 1
        row = int(mem[3])
        if log_every > 0 and k % log_every == 0 and row < log.shape[0]:
            log[row, 0] = mem[4] + time
            log[row, 1] = ref
            log[row, 2] = state[0] * DEG
            log[row, 3] = volt
            mem[3] = row + 1
        fail = failed(iae, itae, iae_max, itae_max, t)
        r[0] = -1.0 if fail else 0.0
        if learn:
            observe_kernel(c, s, raw, r, fail)
        else:
            perceive_kernel(c, s, raw)
        if fail:
            break
        choose(c, s, rng, t)
    mem[4] += time
    record[SEG_REF] = ref
    record[SEG_DELTA] = delta
    record[SEG_FAILED] = 1.0 if fail else 0.0
    record[SEG_TIME] = time
    record[SEG_SSE] = sse_sum / sse_n if sse_n > 0 else np.nan
    record[SEG_OVERSHOOT] = overshoot
    record[SEG_IAE] = iae
    record[SEG_ITAE] = itae
    return fail


@kernel
def start_trial(
    c: Params,
    s: State,
    rng: np.random.Generator,
    t: TaskParams,
    state: NDArray[np.float64],
    mem: NDArray[np.float64],
    ref: float,
) -> None:
    """A new trial: the plant at rest at 0, the learner reset on the first inputs (rate 0)."""
    state[:] = 0.0
    raw = np.zeros(2)
    raw[0] = ref
    reset_kernel(c, s, raw)
    mem[0] = ref
    mem[1] = ref
    mem[2] = -1.0  # first_run: the first rate is 0
    choose(c, s, rng, t)


@kernel
def run_schedule(
    c: Params,
    s: State,
    rng: np.random.Generator,
    p: dc_motor.DCMotorParams,
    t: TaskParams,
    refs: NDArray[np.float64],
    max_trials: int,
    learn_after: bool,
    records: NDArray[np.float64],
    trials_at: NDArray[np.int64],
    log: NDArray[np.float64],
    log_every: int,
) -> int:
    """Follow the reference levels ``refs`` (deg), one per ``t.segment`` seconds, learning.

    Every trial starts at rest at 0. A segment is *passed* when it ends without failure; on a
    failure the trial ends, the plant is reset and the same segment is tried again from 0, in
    a new trial, until it passes or ``max_trials`` trials have been used in all. Learning
    stops after the first segment when ``learn_after`` is False (the learned controller
    frozen). ``records[i]`` is the last attempt at segment i; ``trials_at[i]`` the number of
    trials used when segment i passed (-1 if never). Returns the trials used.
    """
    state = np.zeros(3)
    mem = np.zeros(5)
    trials = 1
    start_trial(c, s, rng, t, state, mem, refs[0])
    level = 0.0
    for i in range(refs.shape[0]):
        trials_at[i] = -1
        learn = learn_after or i == 0
        delta = refs[i] - level
        while True:
            fail = segment(c, s, rng, p, t, state, mem, refs[i], delta, learn, log, log_every,
                           records[i])  # fmt: skip
            if not fail:
                break
            if trials >= max_trials:
                return trials
            trials += 1
            start_trial(c, s, rng, t, state, mem, refs[i])
            delta = refs[i]
        trials_at[i] = trials
        level = refs[i]
    return trials
