"""The critic: prediction of eventual reinforcement (eq. 5.11), internal reinforcement (eq. 5.10)
and the critic weight update (eq. 5.19).

Critic weights ``v`` have shape ``(J, K)``, one column per agent, like the actor's.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gpfrl_core.actor import clamp
from gpfrl_core.jit import kernel

#: Forms of the internal reinforcement.
TD_TEXT = 0  # eq. 5.10: r + gamma * p(t) - p(t-1)
TD_APPENDIX_C = 1  # appendix C (DC motor): r + gamma * (p(t) - p(t-1))

TD_FORMS = {"text": TD_TEXT, "appendix_c": TD_APPENDIX_C}

#: Direction of the critic step.
PRINTED = -1.0  # eq. 5.19: v -= beta * rbar * M   (climbs under a -1 failure reward)
TD = 1.0  # temporal-difference descent: v += beta * rbar * M


@kernel
def predictions(M: NDArray[np.float64], v: NDArray[np.float64], p: NDArray[np.float64]) -> None:
    """Eq. 5.11: ``p_k = sum_j M_j v_jk``."""
    J, K = v.shape
    for k in range(K):
        acc = 0.0
        for j in range(J):
            acc += M[j] * v[j, k]
        p[k] = acc


@kernel
def internal_reinforcement(r: NDArray[np.float64], p: NDArray[np.float64],
                           p_old: NDArray[np.float64], gamma: float, form: int,
                           rbar: NDArray[np.float64]) -> None:  # fmt: skip
    """Eq. 5.10 (``TD_TEXT``) or appendix C's form (``TD_APPENDIX_C``), per agent ``k``."""
    for k in range(rbar.shape[0]):
        if form == TD_APPENDIX_C:
            rbar[k] = r[k] + gamma * (p[k] - p_old[k])
        else:
            rbar[k] = r[k] + gamma * p[k] - p_old[k]


@kernel
def critic_step(beta: float, sign: float, rbar: NDArray[np.float64],
                credit: NDArray[np.float64], j: int, k: int) -> float:  # fmt: skip
    """Eq. 5.19's step of weight (j, k) in the direction ``sign``: ``sign * beta * rbar_k *
    M_j`` (``credit``: the rules' credit, M or its trace)."""
    return sign * beta * rbar[k] * credit[j]


@kernel
def critic_update(
    v: NDArray[np.float64],
    beta: float,
    sign: float,
    rbar: NDArray[np.float64],
    credit: NDArray[np.float64],
    lo: float,
    hi: float,
    mirror: NDArray[np.int64],
) -> None:
    """Eq. 5.19 with ``sign`` = -1: ``v_jk -= beta' * rbar_k * M_j``; with ``sign`` = +1 the
    temporal-difference direction. ``v`` is clamped to ``[lo, hi]`` (appendix D: +-10).
    ``mirror`` ties weights as :func:`gpfrl_core.actor.actor_update`'s does."""
    J, K = v.shape
    if mirror.shape[0] == 0:  # (the loop without ties kept apart: it compiles tighter)
        for j in range(J):
            for k in range(K):
                v[j, k] = clamp(v[j, k] + critic_step(beta, sign, rbar, credit, j, k), lo, hi)
        return
    for j in range(J):
        for k in range(K):
            d = critic_step(beta, sign, rbar, credit, j, k)
            m = mirror[j * K + k]
            if m >= 0:
                d += critic_step(beta, sign, rbar, credit, m // K, m % K)
            v[j, k] = clamp(v[j, k] + d, lo, hi)
