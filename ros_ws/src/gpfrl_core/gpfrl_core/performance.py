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
