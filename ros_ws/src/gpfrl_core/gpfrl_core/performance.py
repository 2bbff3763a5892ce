"""The DC-motor task's per-sample equations (section 6.3.2): the error inputs, the IAE/ITAE
performance index (eq. 6.19-6.25) and the voltage, as kernels shared by the learning node's
task (:class:`gpfrl_core.tasks.DCMotorTracking`) and the compiled benchmark loop, so that both
take the same learning steps (docs/gpfrl.md, "DC motor", gives the reading).

A controller *sample* is one plant state per control period (``period``, 1e-4 s: what
``dc_motor_sim`` publishes once per command in lock-step). Per sample, with the angle theta and
the reference in radians from the plant and the inputs in the units of
``learners/dc_motor_appendix_c.yaml``:

* error e = reference - theta, in degrees;
* error rate = -omega / rate_unit, omega the output shaft's speed the plant reports: the rate
  of the error from the motion (a jump of the reference is not a rate), in units of
  ``rate_unit`` deg/s (10: Table 6.12's +-35/+-70 are 350/700 deg/s), limited to
  +-``rate_limit``;
* IAE += |e| h and ITAE += t |e| h (eq. 6.19, 6.20; rectangles of one sample, e at the end of
  it), t the time since the indices were last restarted (to 0, with the limits of eq. 6.23/6.24
  for that change): at the first sample seen with a new reference, with the limits for the
  change of the reference, and at a trial's first sample, with the limits for a step of the
  error the trial starts with; that sample is the new segment's time 0 and adds nothing;
* failure (eq. 6.25) when ITAE or IAE reaches its limit (``fail_on_both``: both).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gpfrl_core.jit import kernel

DEG = 180.0 / math.pi

#: Slots of a tracking memory (:func:`new_memory`): the reference (deg) of the current
#: segment (NaN: the next sample starts a trial), the time since the indices restarted (s),
#: IAE, ITAE and their limits.
REF, TIME, IAE, ITAE, IAE_MAX, ITAE_MAX = range(6)
N_SLOTS = 6


class TrackingParams(NamedTuple):
    """The task's constants in the form the kernels take (``DCMotorTaskConfig.params()``,
    where their defaults are)."""

    period: float  # s, one controller sample
    rate_unit: float  # deg/s per unit of the error-rate input
    rate_limit: float  # |error rate| limit, input units
    iae_base: float  # eq. 6.23 (deg s)
    iae_jump_div: float  # eq. 6.23
    itae_div: float  # eq. 6.24
    fail_on_both: bool  # eq. 6.25 as printed (and) instead of the code's or
    voltage_max: float  # V


def new_memory() -> NDArray[np.float64]:
    """A tracking memory whose next sample starts a trial."""
    m = np.zeros(N_SLOTS)
    m[REF] = np.nan
    return m


@kernel
def iae_limits(delta: float, base: float, jump_div: float, itae_div: float) -> tuple:
    """Eq. 6.23 and 6.24: (IAE_max, ITAE_max) after a reference change of ``delta`` degrees,
    IAE_max = base + delta^2 / jump_div and ITAE_max = IAE_max / itae_div."""
    iae_max = base + delta * delta / jump_div
    return iae_max, iae_max / itae_div


@kernel
def index_failed(iae: float, itae: float, iae_max: float, itae_max: float, both: bool) -> bool:
    """Eq. 6.25's failure: ITAE or IAE at or over its limit (appendix C), or both (the text)."""
    if both:
        return itae >= itae_max and iae >= iae_max
    return itae >= itae_max or iae >= iae_max


@kernel
def restart(m: NDArray[np.float64], delta: float, p: TrackingParams) -> None:
    """The indices back to 0 with the limits of eq. 6.23/6.24 for a change of ``delta`` deg."""
    m[TIME] = 0.0
    m[IAE] = 0.0
    m[ITAE] = 0.0
    m[IAE_MAX], m[ITAE_MAX] = iae_limits(delta, p.iae_base, p.iae_jump_div, p.itae_div)


@kernel
def begin_trial(m: NDArray[np.float64]) -> None:
    """Make the next sample a trial's first (the indices restarted for its first error)."""
    m[REF] = np.nan


@kernel
def track(
    m: NDArray[np.float64],
    reference: float,
    theta: float,
    omega: float,
    periods: int,
    p: TrackingParams,
    x: NDArray[np.float64],
) -> bool:
    """One controller sample ``periods`` control periods after the last (the module's
    equations): writes the inputs [error, error rate] into ``x`` and returns the failure of
    eq. 6.25. ``reference`` and ``theta`` are in radians, ``omega`` in rad/s."""
    ref = reference * DEG
    angle = theta * DEG
    e = ref - angle
    rate = min(max(-omega * DEG / p.rate_unit, -p.rate_limit), p.rate_limit)
    if math.isnan(m[REF]):
        restart(m, abs(e), p)
    else:
        h = periods * p.period
        if ref != m[REF]:
            restart(m, ref - m[REF], p)  # this sample is the segment's time 0
        else:
            m[TIME] += h
            m[IAE] += abs(e) * h
            m[ITAE] += m[TIME] * abs(e) * h
    m[REF] = ref
    x[0] = e
    x[1] = rate
    return index_failed(m[IAE], m[ITAE], m[IAE_MAX], m[ITAE_MAX], p.fail_on_both)


@kernel
def voltage(u: float, p: TrackingParams) -> float:
    """The learner's output as a voltage, limited to +-voltage_max."""
    return min(max(u, -p.voltage_max), p.voltage_max)


# --- the schedule and its figures (section 6.3.2.5) ------------------------------------------
#
# The protocol the benchmark and the graph share: the reference holds one level per segment of
# ``segment`` seconds (one sample more is the next segment's first); a failure ends the trial,
# the plant is reset to rest at 0 and the same segment is tried again from its start, in a new
# trial. The step is *learned* in the first trial that holds the first level for a whole
# segment; then each later segment is an inversion, whose steady-state error is the mean |e|
# over its samples at or after ``settle`` s and whose overshoot is the largest excursion past
# its level.

#: Columns of a segment record (one row per reference segment, its last attempt; degrees).
SEG_REF, SEG_DELTA, SEG_FAILED, SEG_TIME, SEG_SSE, SEG_OVERSHOOT, SEG_IAE, SEG_ITAE = range(8)
SEG_COLUMNS = ("ref", "delta", "failed", "time", "sse", "overshoot", "iae", "itae")
#: Slots of a schedule memory (:func:`new_schedule`): the segment, the trials begun, the
#: samples seen in the segment, the reference change it began with and the level it began from
#: (deg), the steady-state sum and count, the overshoot.
SEGMENT, TRIALS, SAMPLE, DELTA, LEVEL, SSE_SUM, SSE_N, OVERSHOOT = range(8)
N_SCHEDULE_SLOTS = 8
#: What a sample did to the schedule (:func:`schedule_sample`).
GOING, FAILED, PASSED, DONE = range(4)


class Schedule(NamedTuple):
    """The reference schedule of the benchmark and of ``dc_motor_sim`` (its
    ``reference_period``) and the figures' window."""

    segment: float = 1.5  # s per reference level (and t_lim of eq. 6.25)
    settle: float = 1.0  # s into a segment after which the error is steady state

    def samples(self, period: float) -> int:
        """Controller samples per segment."""
        return int(self.segment / period + 0.5)


@kernel
def new_schedule() -> NDArray[np.float64]:
    """A schedule memory at its first segment, in its first trial, from rest at 0."""
    g = np.zeros(N_SCHEDULE_SLOTS)
    g[TRIALS] = 1.0
    return g


@kernel
def schedule_sample(g: NDArray[np.float64], m: NDArray[np.float64], e: float, failed: bool,
                    ref_deg: float, n_samples: int, settle: float, max_trials: int,
                    records: NDArray[np.float64], trials_at: NDArray[np.int64]) -> int:  # fmt: skip
    """The schedule's bookkeeping for one sample (error ``e`` deg, the tracking memory ``m``
    after it, its failure, its reference): GOING, FAILED (the trial ended: reset the plant, the
    next sample starts a trial at the same segment), PASSED (the segment held; the next sample
    is the next segment's first) or DONE (the last segment passed, or a failure with
    ``max_trials`` trials used). ``records[i]`` is the last attempt at segment i,
    ``trials_at[i]`` the trials used when it passed (-1 until then)."""
    if g[SAMPLE] == 0.0:
        g[DELTA] = ref_deg - g[LEVEL]
    sign = 1.0 if g[DELTA] >= 0.0 else -1.0
    g[OVERSHOOT] = max(g[OVERSHOOT], -sign * e)
    if m[TIME] >= settle:
        g[SSE_SUM] += abs(e)
        g[SSE_N] += 1.0
    g[SAMPLE] += 1.0
    if not failed and g[SAMPLE] < n_samples:
        return GOING
    i = int(g[SEGMENT])
    rec = records[i]
    rec[SEG_REF] = ref_deg
    rec[SEG_DELTA] = g[DELTA]
    rec[SEG_FAILED] = 1.0 if failed else 0.0
    rec[SEG_TIME] = m[TIME]
    rec[SEG_SSE] = g[SSE_SUM] / g[SSE_N] if g[SSE_N] > 0.0 else np.nan
    rec[SEG_OVERSHOOT] = g[OVERSHOOT]
    rec[SEG_IAE] = m[IAE]
    rec[SEG_ITAE] = m[ITAE]
    g[SAMPLE] = 0.0
    g[SSE_SUM] = 0.0
    g[SSE_N] = 0.0
    g[OVERSHOOT] = 0.0
    if failed:
        if g[TRIALS] >= max_trials:
            return DONE
        g[TRIALS] += 1.0
        g[LEVEL] = 0.0  # the plant is reset to rest at 0
        return FAILED
    trials_at[i] = int(g[TRIALS])
    g[LEVEL] = ref_deg
    g[SEGMENT] = i + 1
    return DONE if i + 1 == records.shape[0] else PASSED


@kernel
def replay_schedule(reference: NDArray[np.float64], theta: NDArray[np.float64],
                    omega: NDArray[np.float64], p: TrackingParams, n_samples: int, settle: float,
                    records: NDArray[np.float64], trials_at: NDArray[np.int64],
                    starts: NDArray[np.bool_]) -> int:  # fmt: skip
    """The schedule's figures of recorded samples (the reference, angle (rad) and speed
    (rad/s) of each state, one control period apart within a trial), through the task's own
    equations (:func:`track`) and :func:`schedule_sample`, as the learner saw them. Marks in
    ``starts`` the samples that began a trial; returns the trials used (the samples after
    the schedule's end are not looked at)."""
    for i in range(trials_at.shape[0]):
        trials_at[i] = -1
    m = np.zeros(N_SLOTS)
    begin_trial(m)
    g = new_schedule()
    x = np.zeros(2)
    new_trial = True
    for k in range(reference.shape[0]):
        starts[k] = new_trial
        fail = track(m, reference[k], theta[k], omega[k], 0 if new_trial else 1, p, x)
        fail = fail and not new_trial  # a trial's first sample resets the learner: no failure
        new_trial = False
        status = schedule_sample(g, m, x[0], fail, reference[k] * DEG, n_samples, settle,
                                 1 << 62, records, trials_at)  # fmt: skip
        if status == FAILED:
            begin_trial(m)
            new_trial = True
        elif status == DONE:
            break
    return int(g[TRIALS])


def step_figures(records: NDArray[np.float64], trials_at: NDArray[np.int64],
                 trials: int) -> dict[str, object]:  # fmt: skip
    """The figures of one run of the schedule (section 6.3.2.5): the trials to learn the first
    level (None: not learned), the failures during the inversions, and over the inversions
    (all held) the mean steady-state error and the largest overshoot (deg)."""
    learned = int(trials_at[0]) if trials_at[0] > 0 else None
    complete = bool(trials_at[-1] > 0)
    inverted = complete and records.shape[0] > 1
    return {
        "trials_used": int(trials),
        "trials_to_learn": learned,
        "inversions": int(records.shape[0] - 1),
        "inversion_failures": int(trials_at[-1] - trials_at[0]) if complete else None,
        "completed": complete,
        "steady_state_error_deg": float(np.nanmean(records[1:, SEG_SSE])) if inverted else None,
        "overshoot_deg": float(np.max(records[1:, SEG_OVERSHOOT])) if inverted else None,
        "overshoot_first_step_deg": float(records[0, SEG_OVERSHOOT]) if learned else None,
    }
