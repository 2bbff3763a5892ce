"""The cart-pole plant (eq. 6.8-6.11) against steps worked out by hand, and its invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gpfrl_core.jit import kernel
from gpfrl_sim.plants import cartpole
from gpfrl_sim.plants.cartpole import CartPole, CartPoleParams

FRICTIONLESS = CartPoleParams(friction_cart=0.0, friction_pole=0.0)


@kernel
def _coast(state: np.ndarray, p: CartPoleParams, n: int) -> None:
    for _ in range(n):
        cartpole.step(state, 0.0, p)


def test_one_step_from_rest_by_hand() -> None:
    plant = CartPole()
    plant.reset()
    state, failed = plant.step(10.0)
    # theta = theta_dot = x_dot = 0: sgn(0) = +1, so the cart friction is +0.0005 N
    theta_ddot = ((-10.0 + 0.0005) / 1.1) / (0.5 * (4.0 / 3.0 - 0.1 / 1.1))
    x_ddot = (10.0 - 0.05 * theta_ddot - 0.0005) / 1.1
    # Euler (eq. 6.10/6.11): positions move with the old velocities, here 0
    np.testing.assert_allclose(state, [0.0, 0.02 * x_ddot, 0.0, 0.02 * theta_ddot], rtol=1e-12)
    assert theta_ddot < 0.0 < x_ddot  # pushing towards +x tips the pole towards -x
    assert not failed


def test_force_is_limited_to_ten_newtons() -> None:
    a, b = CartPole(), CartPole()
    a.reset()
    b.reset()
    np.testing.assert_array_equal(a.step(100.0)[0], b.step(10.0)[0])
    np.testing.assert_array_equal(a.step(-1e9)[0], b.step(-10.0)[0])


def test_upright_equilibrium_stays_and_is_unstable() -> None:
    state = np.zeros(4)
    _coast(state, FRICTIONLESS, 500)
    np.testing.assert_array_equal(state, np.zeros(4))  # exactly at rest without friction
    state = np.zeros(4)
    _coast(state, CartPoleParams(), 50)
    assert np.abs(state).max() < 1e-4  # the sgn(0) friction only nudges it
    state = np.array([0.0, 0.0, 0.01, 0.0])
    _coast(state, CartPoleParams(), 50)
    assert state[2] > 0.05  # g = +9.8 in eq. 6.8: a leaning pole falls (appendix B's -9.8 not)


def test_energy_drift_without_friction_or_force_is_first_order_in_tau() -> None:
    drifts = []
    for tau in (2e-4, 1e-4):
        p = FRICTIONLESS._replace(tau=tau)
        state = np.array([0.0, 0.0, 0.3, 0.0])
        e0 = cartpole.energy(state, p)
        _coast(state, p, round(1.0 / tau))
        drifts.append(abs(cartpole.energy(state, p) - e0))
    assert drifts[1] < 1e-3  # J, over a second of swinging through large angles
    assert 1.6 < drifts[0] / drifts[1] < 2.4  # halving tau halves the drift: Euler's order


def test_horizontal_momentum_is_conserved_without_friction_or_force() -> None:
    p = FRICTIONLESS._replace(tau=1e-4)
    state = np.array([0.0, 0.0, 0.3, 0.0])
    _coast(state, p, 5000)

    def momentum(s: np.ndarray) -> float:
        return 1.1 * s[1] + 0.1 * 0.5 * s[3] * math.cos(s[2])

    assert abs(momentum(state)) < 1e-3
    assert abs(state[3]) > 0.5  # while the pole itself moved a lot


def test_failure_at_twelve_degrees_or_the_track_end() -> None:
    p = CartPoleParams()
    assert not cartpole.failed(np.array([2.39, 0.0, math.radians(11.9), 0.0]), p)
    assert cartpole.failed(np.array([0.0, 0.0, math.radians(12.0), 0.0]), p)
    assert cartpole.failed(np.array([0.0, 0.0, -math.radians(12.5), 0.0]), p)
    assert cartpole.failed(np.array([-2.4, 0.0, 0.0, 0.0]), p)


def test_the_class_refuses_bad_input() -> None:
    plant = CartPole(seed=1)
    with pytest.raises(ValueError, match="4 finite"):
        plant.reset([0.0, 0.0])
    with pytest.raises(ValueError, match="finite"):
        plant.step(math.nan)
    with pytest.raises(ValueError, match="tau"):
        CartPole(CartPoleParams(tau=0.0))
    start = plant.reset(spread=0.05)
    assert np.all(np.abs(start) <= 0.05) and np.any(start != 0.0)
