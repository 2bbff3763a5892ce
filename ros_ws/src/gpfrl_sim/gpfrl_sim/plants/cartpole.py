"""Cart-pole with friction: Barto, Sutton and Anderson (1983), the dissertation's eq. 6.8-6.11.

State ``[x, x_dot, theta, theta_dot]`` in m, m/s, rad, rad/s; theta = 0 is upright and
positive theta leans towards +x. Force in N, limited to +-``force_max``. Euler integration with
step ``tau`` as eq. 6.10/6.11 (and appendix B) do: positions advance with the old velocities.

Gravity enters eq. 6.8 as +g: appendix B's ``GRAVITY -9.8`` makes the upright pole stable
(docs/gpfrl.md#cart-pole-gravity-sign-and-angle-units), so the plant uses g = 9.8 in the
sense of Barto et al.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gpfrl_core import cartpole_limits
from gpfrl_core.jit import kernel


class CartPoleParams(NamedTuple):
    """Table 6.5 and section 6.3's constants (SI units)."""

    gravity: float = 9.8
    mass_cart: float = 1.0
    mass_pole: float = 0.1
    half_length: float = 0.5
    friction_cart: float = 0.0005
    friction_pole: float = 0.000002
    tau: float = 0.02
    force_max: float = cartpole_limits.FORCE_MAX
    x_limit: float = cartpole_limits.X_LIMIT
    theta_limit: float = cartpole_limits.THETA_LIMIT  # rad


@kernel
def sgn(v: float) -> float:
    """Appendix B's sign: +1 at zero."""
    return -1.0 if v < 0.0 else 1.0


@kernel
def accelerations(state: NDArray[np.float64], force: float, p: CartPoleParams) -> tuple:
    """Eq. 6.8 (theta_ddot) and eq. 6.9 (x_ddot) for ``state`` under ``force``."""
    x_dot, theta, theta_dot = state[1], state[2], state[3]
    total = p.mass_cart + p.mass_pole
    ml = p.mass_pole * p.half_length
    sin_t, cos_t = math.sin(theta), math.cos(theta)
    friction = p.friction_cart * sgn(x_dot)
    bracket = (-force - ml * theta_dot * theta_dot * sin_t + friction) / total
    numerator = p.gravity * sin_t + cos_t * bracket - p.friction_pole * theta_dot / ml
    denominator = p.half_length * (4.0 / 3.0 - p.mass_pole * cos_t * cos_t / total)
    theta_ddot = numerator / denominator
    x_ddot = (force + ml * (theta_dot * theta_dot * sin_t - theta_ddot * cos_t) - friction) / total
    return x_ddot, theta_ddot


@kernel
def step(state: NDArray[np.float64], force: float, p: CartPoleParams) -> None:
    """One Euler step of eq. 6.10/6.11 in place, the force first limited to +-force_max."""
    f = min(max(force, -p.force_max), p.force_max)
    x_ddot, theta_ddot = accelerations(state, f, p)
    state[0] += p.tau * state[1]
    state[1] += p.tau * x_ddot
    state[2] += p.tau * state[3]
    state[3] += p.tau * theta_ddot


@kernel
def failed(state: NDArray[np.float64], p: CartPoleParams) -> bool:
    """Failure: |x| >= x_limit or |theta| >= theta_limit (``gpfrl_core.cartpole_limits``)."""
    return cartpole_limits.failed(state[0], state[2], p.x_limit, p.theta_limit)


@kernel
def energy(state: NDArray[np.float64], p: CartPoleParams) -> float:
    """Total mechanical energy (J) of the cart and a uniform pole, zero upright at rest."""
    x_dot, theta, theta_dot = state[1], state[2], state[3]
    m, mc, half = p.mass_pole, p.mass_cart, p.half_length
    vx_pole = x_dot + half * theta_dot * math.cos(theta)
    vy_pole = -half * theta_dot * math.sin(theta)
    kinetic = 0.5 * mc * x_dot**2 + 0.5 * m * (vx_pole**2 + vy_pole**2)
    kinetic += 0.5 * (m * (2.0 * half) ** 2 / 12.0) * theta_dot**2
    return kinetic + m * p.gravity * half * (math.cos(theta) - 1.0)


class CartPole:
    """The cart-pole as a small class: ``reset`` and ``step``, no I/O.

    >>> plant = CartPole()
    >>> state = plant.reset()               # [x, x_dot, theta, theta_dot], all 0
    >>> state, failed = plant.step(3.0)     # push 3 N towards +x for tau seconds
    """

    def __init__(self, params: CartPoleParams | None = None, seed: int | None = None) -> None:
        self.params = params or CartPoleParams()
        if self.params.tau <= 0.0 or self.params.force_max <= 0.0:
            raise ValueError("tau and force_max must be > 0")
        self.rng = np.random.default_rng(seed)
        self.state = np.zeros(4)

    def reset(self, state: ArrayLike | None = None, spread: float = 0.0) -> NDArray[np.float64]:
        """Start at ``state`` (default 0, the dissertation's start), plus a uniform random
        offset of +-``spread`` in every component drawn from the plant's own generator."""
        start = np.zeros(4) if state is None else np.asarray(state, dtype=np.float64)
        if start.shape != (4,) or not np.all(np.isfinite(start)):
            raise ValueError(f"a cart-pole state is 4 finite numbers, got {start!r}")
        self.state = start + (self.rng.uniform(-spread, spread, 4) if spread else 0.0)
        return self.state.copy()

    def step(self, force: float) -> tuple[NDArray[np.float64], bool]:
        """Apply ``force`` (N, limited to +-force_max) for one step; returns (state, failed)."""
        if not math.isfinite(force):
            raise ValueError(f"force must be finite, got {force}")
        step(self.state, float(force), self.params)
        return self.state.copy(), bool(failed(self.state, self.params))
