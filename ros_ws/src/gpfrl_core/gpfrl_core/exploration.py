"""The stochastic noise generator: eta_k = N(0, sigma_k) (eq. 5.7) with the width sigma_k of
eq. 5.8 or of one of the code's variants.

The width is driven either by the critic's prediction ``p_k`` (eq. 5.8's text, appendices A and
B) or by the action probability ``P_k`` (Table 5.1). A negative width (appendix A's form for
``p < 0``) is used as printed: ``sigma * z`` with ``z`` standard normal.
"""

from __future__ import annotations

import math

from gpfrl_core.actor import clamp
from gpfrl_core.jit import kernel

NOISE_NONE = 0  # appendix D: no exploration noise
NOISE_TEXT = 1  # eq. 5.8 as the text explains it: 1 / (1 + e^(-2 p_k))
NOISE_TABLE = 2  # Table 5.1: 2 / (1 + e^(-2 P_k)) - 1
NOISE_GRID = 3  # appendix A: 2 logsig(p_k) - 1
NOISE_CARTPOLE = 4  # appendix B: 1 / (1 + e^(2 p_k))   (the code then divides the noise by 10)
NOISE_CONSTANT = 5  # a fixed width sigma0
NOISE_PREDICTED_FAILURE = 6  # sigma0 clip(baseline - p_k, 0, 1): wide where little is expected

NOISE_WIDTHS = {
    "none": NOISE_NONE,
    "text": NOISE_TEXT,
    "table_5_1": NOISE_TABLE,
    "appendix_a": NOISE_GRID,
    "appendix_b": NOISE_CARTPOLE,
    "constant": NOISE_CONSTANT,
    "predicted_failure": NOISE_PREDICTED_FAILURE,
}


@kernel
def noise_width(kind: int, p: float, P: float, sigma0: float, baseline: float = 0.0) -> float:
    """Eq. 5.8 and its variants: the width sigma_k from ``p_k`` or ``P_k`` (see the kinds);
    ``baseline`` is the prediction below which ``predicted_failure`` starts exploring."""
    if kind == NOISE_TEXT:
        return 1.0 / (1.0 + math.exp(-2.0 * p))
    if kind == NOISE_TABLE:
        return 2.0 / (1.0 + math.exp(-2.0 * P)) - 1.0
    if kind == NOISE_GRID:
        return 2.0 / (1.0 + math.exp(-p)) - 1.0
    if kind == NOISE_CARTPOLE:
        return 1.0 / (1.0 + math.exp(2.0 * p))
    if kind == NOISE_CONSTANT:
        return sigma0
    if kind == NOISE_PREDICTED_FAILURE:
        return sigma0 * min(1.0, max(0.0, baseline - p))
    return 0.0


@kernel
def noise(sigma: float, z: float, scale: float, clip: float) -> float:
    """Eq. 5.7: ``eta = scale * sigma * z`` for a standard normal ``z``, limited to +-``clip``
    (appendix A clips at 1; appendix B's scale is 1/10)."""
    return clamp(scale * sigma * z, -clip, clip)


@kernel
def correlated(previous: float, fresh: float, correlation: float, clip: float) -> float:
    """Noise correlated from step to step (``exploration.correlation``, an AR(1) process):
    ``correlation * previous + sqrt(1 - correlation^2) * fresh``, limited to +-``clip``;
    ``fresh`` itself when the correlation is 0 (eq. 5.7's independent draws)."""
    if correlation == 0.0:
        return fresh
    eta = correlation * previous + math.sqrt(1.0 - correlation * correlation) * fresh
    return clamp(eta, -clip, clip)
