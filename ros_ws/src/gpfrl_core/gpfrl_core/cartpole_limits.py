"""The cart-pole task's limits (section 6.3.1), in one place: the plant (``gpfrl_sim``), the
learning node's task and the compiled benchmark loops all read them from here."""

from __future__ import annotations

import math

from gpfrl_core.jit import kernel

#: |x| at or beyond this (m) is a failure: the cart has reached the end of the track.
X_LIMIT = 2.4
#: |theta| at or beyond this (degrees from upright) is a failure: the pole has fallen.
THETA_LIMIT_DEG = 12.0


def to_radians(deg: float) -> float:
    """A theta limit in radians, as the plant's state holds theta (deg x pi / 180, which is
    not always math.radians's last bit)."""
    return deg * math.pi / 180.0


#: THETA_LIMIT_DEG in radians.
THETA_LIMIT = to_radians(THETA_LIMIT_DEG)
#: The force (N) is limited to +-FORCE_MAX (bang-bang +-10 N in the dissertation).
FORCE_MAX = 10.0


@kernel
def failed(x: float, theta: float, x_limit: float, theta_limit: float) -> bool:
    """Section 6.3.1's failure: |x| >= x_limit (m) or |theta| >= theta_limit (rad)."""
    return abs(x) >= x_limit or abs(theta) >= theta_limit
