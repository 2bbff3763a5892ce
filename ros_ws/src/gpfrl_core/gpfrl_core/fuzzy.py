"""Fuzzification: Gaussian membership functions (eq. 5.1) and rule firing strengths (eq. 5.5/5.6).

Membership functions of all inputs are stored flat: ``centres[m]``, ``sigmas[m]`` and
``shapes[m]`` describe membership function ``m``, and ``mf_input[m]`` names the input it reads.
A rule is a row of ``rules`` (shape ``(J, l)``) holding, for each of the ``l`` inputs, the flat
index of the membership function that rule uses. :func:`rule_grid` builds the full grid the
dissertation uses (2^4 = 16 rules for four inputs with two functions each).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import NDArray

from gpfrl_core.jit import kernel

#: Shapes of eq. 5.1.
LEFT_SHOULDER = 0  # 1 at and below the centre, Gaussian above
CENTRE = 1  # Gaussian on both sides
RIGHT_SHOULDER = 2  # Gaussian below the centre, 1 at and above

SHAPES = {"left": LEFT_SHOULDER, "centre": CENTRE, "right": RIGHT_SHOULDER}

#: T-norms for eq. 5.5.
PRODUCT = 0  # eq. 5.5 and appendix D
MINIMUM = 1  # appendix B (cart-pole)

TNORMS = {"product": PRODUCT, "min": MINIMUM}


@kernel
def membership(x: float, centre: float, sigma: float, shape: int) -> float:
    """Eq. 5.1: the grade of ``x`` in a left-shoulder, centre or right-shoulder Gaussian."""
    if shape == LEFT_SHOULDER and x <= centre:
        return 1.0
    if shape == RIGHT_SHOULDER and x >= centre:
        return 1.0
    z = (x - centre) / sigma
    return math.exp(-0.5 * z * z)


@kernel
def fuzzify(
    x: NDArray[np.float64],
    mf_input: NDArray[np.int64],
    centres: NDArray[np.float64],
    sigmas: NDArray[np.float64],
    shapes: NDArray[np.int64],
    mu: NDArray[np.float64],
) -> None:
    """Eq. 5.1 for every membership function: ``mu[m]`` = grade of input ``mf_input[m]``."""
    for m in range(mu.shape[0]):
        mu[m] = membership(x[mf_input[m]], centres[m], sigmas[m], shapes[m])


@kernel
def firing_strengths(mu: NDArray[np.float64], rules: NDArray[np.int64], tnorm: int,
                     floor: float, M: NDArray[np.float64]) -> None:  # fmt: skip
    """Eq. 5.5: ``M[j]`` = T-norm over the grades rule ``j`` uses, raised to at least ``floor``.

    ``tnorm`` is :data:`PRODUCT` (eq. 5.5) or :data:`MINIMUM` (appendix B, which also floors
    each strength at 1e-6).
    """
    for j in range(rules.shape[0]):
        if tnorm == PRODUCT:
            s = 1.0
            for i in range(rules.shape[1]):
                s *= mu[rules[j, i]]
        else:
            s = mu[rules[j, 0]]
            for i in range(1, rules.shape[1]):
                s = min(s, mu[rules[j, i]])
        M[j] = max(s, floor)


@kernel
def normalise_basis(M: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """Eq. 5.6: fuzzy basis functions ``M[j] / sum_j M[j]`` (all zero if nothing fires)."""
    total = 0.0
    for j in range(M.shape[0]):
        total += M[j]
    for j in range(M.shape[0]):
        out[j] = M[j] / total if total > 0.0 else 0.0


def rule_grid(mfs_per_input: list[int]) -> NDArray[np.int64]:
    """The full grid of rules: every combination of one membership function per input.

    Rows are ordered with the first input varying slowest, as the appendices' nested loops do
    (rule 0 uses every input's first function, rule 1 changes the last input's, ...). Entries
    are flat membership-function indices.
    """
    if not mfs_per_input or min(mfs_per_input) < 1:
        raise ValueError("every input needs at least one membership function")
    offsets = np.concatenate(([0], np.cumsum(mfs_per_input)[:-1]))
    combos = itertools.product(*(range(n) for n in mfs_per_input))
    return np.array([[offsets[i] + c for i, c in enumerate(row)] for row in combos], dtype=np.int64)
