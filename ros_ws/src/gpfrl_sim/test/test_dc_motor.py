"""The DC-motor plant (eq. 6.13-6.18) against hand computation and its invariants (the
benchmark's learning loop on it: tests/test_dc_motor_learning.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gpfrl_sim.plants import dc_motor
from gpfrl_sim.plants.dc_motor import DCMotor, DCMotorParams


def test_one_euler_step_by_hand() -> None:
    p = DCMotorParams()
    theta, omega, i, volt = 0.3, 2.0, 1.5, 12.0
    n = p.gear_ratio
    di = (volt - 0.611 * i - 0.02587885 * n * omega) / 0.00012  # eq. 6.13
    load = 0.5 * 9.8 * 0.5 * math.sin(theta)
    acc = (0.0259 * i - 0.00000432 * n * omega - load / n) / 0.00000333 / n  # eq. 6.14
    state = np.array([theta, omega, i])
    dc_motor.step(state, volt, p)
    np.testing.assert_allclose(
        state, [theta + 1e-5 * omega, omega + 1e-5 * acc, i + 1e-5 * di], rtol=1e-12
    )  # eq. 6.16-6.18: every derivative from the old state


def test_voltage_is_limited_to_24_volts() -> None:
    p = DCMotorParams()
    a, b = np.zeros(3), np.zeros(3)
    dc_motor.step(a, 100.0, p)
    dc_motor.step(b, 24.0, p)
    np.testing.assert_array_equal(a, b)


def test_at_rest_without_voltage_or_load_stays_at_rest() -> None:
    p = DCMotorParams(mass=0.0)
    state = np.zeros(3)
    dc_motor.run(state, 0.0, 20_000, p)
    np.testing.assert_array_equal(state, 0.0)
    hanging = np.zeros(3)  # with the load, hanging straight down is an equilibrium too
    dc_motor.run(hanging, 0.0, 20_000, DCMotorParams())
    np.testing.assert_array_equal(hanging, 0.0)


@pytest.mark.parametrize("volt", [24.0, -10.0])
def test_steady_speed_without_load_is_the_analytic_one(volt: float) -> None:
    p = DCMotorParams(mass=0.0)
    state = np.zeros(3)
    dc_motor.run(state, volt, 20_000, p)  # 0.2 s, about 70 mechanical time constants
    expected = volt * 0.0259 / (0.611 * 0.00000432 + 0.02587885 * 0.0259)
    assert expected == pytest.approx(dc_motor.no_load_speed(volt, p))
    assert p.gear_ratio * state[1] == pytest.approx(expected, rel=1e-6)  # motor shaft


def test_the_held_load_needs_the_computed_torque() -> None:
    p = DCMotorParams()
    load = 0.5 * 9.8 * 0.5  # N m at 90 deg
    stall = 0.0259 * 24.0 / 0.611
    assert stall < load < p.gear_ratio * stall  # the bare motor cannot hold it, the geared one can
    i_hold = dc_motor.holding_current(math.pi / 2, p)
    assert i_hold == pytest.approx(load / (p.gear_ratio * 0.0259))
    volt = 0.611 * i_hold  # at rest: no back emf
    state = np.array([math.pi / 2, 0.0, i_hold])
    dc_motor.run(state, volt, 10_000, p)
    np.testing.assert_allclose(state, [math.pi / 2, 0.0, i_hold], atol=1e-9)
    weaker = np.array([math.pi / 2, 0.0, 0.9 * i_hold])
    dc_motor.run(weaker, 0.9 * volt, 10_000, p)
    assert weaker[0] < math.pi / 2 - 1e-3  # less current: the load falls back


def test_reflected_inertia_slows_the_start() -> None:
    free, geared = np.zeros(3), np.zeros(3)
    dc_motor.run(free, 24.0, 2_000, DCMotorParams())
    dc_motor.run(geared, 24.0, 2_000, DCMotorParams(reflect_inertia=True))
    assert 0.0 < geared[1] < free[1]


def test_class_steps_at_the_controller_rate() -> None:
    plant = DCMotor()
    assert plant.period == pytest.approx(1e-4)
    plant.reset()
    by_class = plant.step(24.0)
    by_kernel = np.zeros(3)
    dc_motor.run(by_kernel, 24.0, 10, plant.params)
    np.testing.assert_array_equal(by_class, by_kernel)
    with pytest.raises(ValueError):
        plant.step(float("nan"))
    with pytest.raises(ValueError):
        plant.reset([0.0, 0.0])
    with pytest.raises(ValueError):
        DCMotor(control_every=0)
