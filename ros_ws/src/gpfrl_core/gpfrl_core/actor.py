"""The probabilistic actor: success probabilities (eq. 5.2, 5.3), action probabilities (eq. 5.4)
and the actor weight update as the appendices implement it.

Weights ``w`` have shape ``(J, K)``: rule ``j`` to action (agent) ``k``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gpfrl_core.jit import kernel

#: S-shaped functions.
LOGISTIC = 0  # eq. 5.3, appendices A and D: 1 / (1 + e^-w), in (0, 1)
SIGNED = 1  # appendix B (cart-pole): 2 / (1 + e^-w) - 1, in (-1, 1)

S_FUNCTIONS = {"logistic": LOGISTIC, "signed": SIGNED}

#: Factors g_jk of the actor step  w_jk += alpha * rbar_k * M_j * g_jk.
GRAD_CODE = 0  # appendix D: (1 / rho_jk) * e^-w_jk
GRAD_SUM_S = 1  # appendix A: (1 / rho_jk) * e^-w_jk * sum_j S(w_jk)   (eq. 5.29's sum)
GRAD_S_DERIVATIVE = 2  # bounded: dS/dw (logistic S(1-S); signed (1-S^2)/2)
GRAD_ONE = 3  # plain: 1

GRADIENTS = {
    "code": GRAD_CODE,
    "sum_s": GRAD_SUM_S,
    "s_derivative": GRAD_S_DERIVATIVE,
    "one": GRAD_ONE,
}


@kernel
def clamp(x: float, lo: float, hi: float) -> float:
    """``x`` limited to ``[lo, hi]`` as the appendices do it: a NaN stays NaN."""
    if x > hi:
        return hi
    if x < lo:
        return lo
    return x


@kernel
def s_function(w: float, kind: int) -> float:
    """Eq. 5.3 (``LOGISTIC``) or appendix B's signed variant (``SIGNED``)."""
    s = 1.0 / (1.0 + math.exp(-w))
    if kind == SIGNED:
        return 2.0 * s - 1.0
    return s


@kernel
def success_probabilities(
    w: NDArray[np.float64], kind: int, normalise: bool, rho: NDArray[np.float64]
) -> None:
    """Eq. 5.2: ``rho_jk = S(w_jk) / sum_j S(w_jk)``, or ``S(w_jk)`` alone when not ``normalise``
    (all three appendices use S alone)."""
    J, K = w.shape
    for k in range(K):
        total = 0.0
        for j in range(J):
            rho[j, k] = s_function(w[j, k], kind)
            total += rho[j, k]
        if normalise:
            for j in range(J):
                rho[j, k] = rho[j, k] / total


@kernel
def action_probabilities(
    M: NDArray[np.float64], rho: NDArray[np.float64], P: NDArray[np.float64]
) -> None:
    """Eq. 5.4: ``P_k = sum_j M_j rho_jk / sum_j M_j`` (zero where no rule fires)."""
    J, K = rho.shape
    total = 0.0
    for j in range(J):
        total += M[j]
    for k in range(K):
        acc = 0.0
        for j in range(J):
            if M[j] != 0.0:  # a rule that does not fire contributes nothing, even a NaN rho
                acc += M[j] * rho[j, k]
        P[k] = acc / total if total > 0.0 else 0.0


@kernel
def gradient_factors(
    w: NDArray[np.float64],
    rho: NDArray[np.float64],
    s_kind: int,
    kind: int,
    rho_guard: float,
    g: NDArray[np.float64],
) -> None:
    """The factor ``g_jk`` of the actor step, by ``kind`` (see ``GRADIENTS``).

    ``rho_guard`` > 0 keeps ``|rho|`` at least that far from zero in ``1/rho``; at 0 the
    division is left as the code has it (``inf`` or ``nan`` for the signed S at ``w = 0``).
    """
    J, K = w.shape
    for k in range(K):
        sum_s = 0.0
        if kind == GRAD_SUM_S:
            for j in range(J):
                sum_s += s_function(w[j, k], s_kind)
        for j in range(J):
            if kind == GRAD_S_DERIVATIVE:
                s = 1.0 / (1.0 + math.exp(-w[j, k]))
                g[j, k] = 2.0 * s * (1.0 - s) if s_kind == SIGNED else s * (1.0 - s)
            elif kind == GRAD_ONE:
                g[j, k] = 1.0
            else:
                r = rho[j, k]
                if rho_guard > 0.0 and abs(r) < rho_guard:
                    r = rho_guard if r >= 0.0 else -rho_guard
                g[j, k] = math.exp(-w[j, k]) / r
                if kind == GRAD_SUM_S:
                    g[j, k] *= sum_s


@kernel
def actor_step(alpha: float, rbar: NDArray[np.float64], e: NDArray[np.float64],
               g: NDArray[np.float64], j: int, k: int) -> float:  # fmt: skip
    """Appendix D's actor step of weight (j, k): ``alpha * rbar_k * e_jk * g_jk``."""
    return alpha * rbar[k] * e[j, k] * g[j, k]


@kernel
def actor_update(w: NDArray[np.float64], alpha: float, rbar: NDArray[np.float64],
                 e: NDArray[np.float64], g: NDArray[np.float64], lo: float, hi: float,
                 mirror: NDArray[np.int64]) -> None:  # fmt: skip
    """Appendix D's actor step, ``w_jk += alpha * rbar_k * e_jk * g_jk``, then ``w`` clamped to
    ``[lo, hi]`` (appendix D: +-5; appendix B: +-10; +-inf: none).

    ``e_jk`` is the eligibility of rule j and agent k: the firing strength M_j as printed,
    times the exploration agent k took where configured, or a decaying trace of those.
    ``mirror`` ties weights (flat indices ``j * K + k``; -1: untied, and an empty array ties
    none): a tied weight also takes its partner's step, so that what is learned in a state is
    learned in its mirror image too (the learner's ``mirror``).
    """
    J, K = w.shape
    if mirror.shape[0] == 0:  # (the loop without ties kept apart: it compiles tighter)
        for j in range(J):
            for k in range(K):
                w[j, k] = clamp(w[j, k] + actor_step(alpha, rbar, e, g, j, k), lo, hi)
        return
    for j in range(J):
        for k in range(K):
            d = actor_step(alpha, rbar, e, g, j, k)
            m = mirror[j * K + k]
            if m >= 0:
                d += actor_step(alpha, rbar, e, g, m // K, m % K)
            w[j, k] = clamp(w[j, k] + d, lo, hi)
