"""Action selection: how the experiments turn the probabilities P_k (plus noise eta_k) into an
action.

Each selection writes the action values to ``u`` and returns the index of the chosen agent
(or -1 where the action is continuous).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gpfrl_core.jit import kernel

ARGMAX = 0  # Table 5.1: a = argmax_k (P_k + eta_k)
ARGMAX_THRESHOLD = 1  # appendix A: argmax if unique and >= epsilon, else a uniform random agent
BEHAVIOUR_MIX = 2  # appendix D / eq. 6.5-6.7: u = gain * sum_k A_k (P_k + eta_k)
SIGNED_OUTPUT = 3  # appendix B: u = gain * (P + eta), limited to +-limit
BANG_BANG = 4  # appendix C: u = high if P + eta > threshold else low

SELECTIONS = {
    "argmax": ARGMAX,
    "argmax_threshold": ARGMAX_THRESHOLD,
    "behaviour_mix": BEHAVIOUR_MIX,
    "signed": SIGNED_OUTPUT,
    "bang_bang": BANG_BANG,
}


@kernel
def select_action(
    kind: int,
    P: NDArray[np.float64],
    eta: NDArray[np.float64],
    behaviours: NDArray[np.float64],
    gain: float,
    limit: float,
    epsilon: float,
    threshold: float,
    low: float,
    high: float,
    uniform: float,
    u: NDArray[np.float64],
) -> int:
    """Apply selection ``kind`` to ``P + eta``; ``uniform`` is a U[0, 1) draw for random picks
    (also used when every candidate is NaN).

    ``behaviours`` (shape ``(K, n_out)``) holds the behaviour vectors A_k of ``BEHAVIOUR_MIX``;
    for the discrete selections ``u[0]`` receives the chosen index.
    """
    K = P.shape[0]
    if kind == BEHAVIOUR_MIX:
        for o in range(u.shape[0]):
            acc = 0.0
            for k in range(K):
                acc += behaviours[k, o] * (P[k] + eta[k])
            u[o] = min(max(gain * acc, -limit), limit)
        return -1
    if kind == SIGNED_OUTPUT:
        u[0] = min(max(gain * (P[0] + eta[0]), -limit), limit)
        return -1
    if kind == BANG_BANG:
        u[0] = high if P[0] + eta[0] > threshold else low
        return -1
    best = -1
    n_best = 0
    for k in range(K):
        c = P[k] + eta[k]
        if c != c:  # NaN is never a maximum (as MATLAB's max skips it)
            continue
        if best < 0 or c > P[best] + eta[best]:
            best = k
            n_best = 1
        elif c == P[best] + eta[best]:
            n_best += 1
    if best < 0 or (kind == ARGMAX_THRESHOLD and (n_best > 1 or P[best] + eta[best] < epsilon)):
        best = min(int(uniform * K), K - 1)
    u[0] = best
    return best
