"""The DC-motor experiment's performance index (eq. 6.23-6.25), shared by the learning node's
task and the compiled benchmark loops."""

from __future__ import annotations

from gpfrl_core._jit import kernel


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
