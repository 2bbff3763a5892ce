"""Wheel odometry: the pose from encoder counts (straight runs, turns on the spot, arcs, a
counter's wrap-around) and the growth of its covariance."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from khepera3.odometry import METRES_PER_PULSE, WheelOdometry, body_twist, counter_delta
from khepera3.robot import WHEEL_BASE


def drive(odom: WheelOdometry, left_per_step: int, right_per_step: int, steps: int,
          start: tuple[int, int] = (0, 0)) -> tuple[int, int]:  # fmt: skip
    left, right = start
    odom.update(left, right)
    for _ in range(steps):
        left, right = left + left_per_step, right + right_per_step
        odom.update(left, right)
    return left, right


def test_one_metre_straight_ahead() -> None:
    odom = WheelOdometry()
    per_step = round(0.01 / METRES_PER_PULSE)  # 215 pulses a centimetre, 0.047 mm a pulse
    drive(odom, per_step, per_step, 100)
    x, y, theta = odom.pose
    assert x == pytest.approx(100 * per_step * METRES_PER_PULSE) and y == 0.0 and theta == 0.0
    assert x == pytest.approx(1.0, abs=3e-3)
    assert odom.distance == pytest.approx(x)


def test_turning_on_the_spot_a_quarter_turn_each_way() -> None:
    # a quarter turn: each wheel travels pi/2 x half the wheel base
    quarter = math.pi / 2 * WHEEL_BASE / 2 / METRES_PER_PULSE
    for sign in (1, -1):
        odom = WheelOdometry()
        step = sign * quarter / 50
        odom.update(0, 0)
        for i in range(1, 51):
            odom.update(round(-step * i), round(step * i))
        x, y, theta = odom.pose
        assert theta == pytest.approx(sign * math.pi / 2, abs=1e-3)
        assert math.hypot(x, y) < 1e-6


def test_an_arc_of_a_full_circle_comes_back_to_the_start() -> None:
    odom = WheelOdometry()
    radius = 0.2  # m, the body's centre
    circle = 2 * math.pi
    steps = 400
    left_per_step = (radius - WHEEL_BASE / 2) * circle / steps / METRES_PER_PULSE
    right_per_step = (radius + WHEEL_BASE / 2) * circle / steps / METRES_PER_PULSE
    odom.update(0, 0)
    quarter = None
    for i in range(1, steps + 1):
        odom.update(round(left_per_step * i), round(right_per_step * i))
        if i == steps // 4:
            quarter = odom.pose
    assert quarter is not None  # counter-clockwise: a quarter round ends at (r, r), facing +y
    assert quarter.x == pytest.approx(radius, abs=2e-3)
    assert quarter.y == pytest.approx(radius, abs=2e-3)
    assert quarter.theta == pytest.approx(math.pi / 2, abs=2e-3)
    x, y, theta = odom.pose
    assert math.hypot(x, y) < 2e-3 and abs(theta) < 2e-3


def test_counters_that_wrap_around_give_the_travel_across_the_wrap() -> None:
    top = 2**31 - 1
    assert counter_delta(-(2**31) + 9, top - 10) == 20
    assert counter_delta(top - 10, -(2**31) + 9) == -20
    odom = WheelOdometry()
    drive(odom, 1000, 1000, 10, start=(top - 4000, top - 4000))
    assert odom.pose.x == pytest.approx(10_000 * METRES_PER_PULSE)


def test_the_first_counts_and_those_after_a_rebase_are_only_a_baseline() -> None:
    odom = WheelOdometry()
    assert odom.update(5000, 5000) is False  # a robot whose counters are not at zero
    assert odom.pose == (0.0, 0.0, 0.0)
    assert odom.update(6000, 6000) is True
    moved = odom.pose.x
    odom.rebase()  # the robot came back with its counters at zero: no jump back
    assert odom.update(0, 0) is False
    assert odom.pose.x == moved
    odom.update(1000, 1000)
    assert odom.pose.x == pytest.approx(2 * moved)


def test_the_covariance_grows_with_travel_and_stays_a_covariance() -> None:
    odom = WheelOdometry()
    odom.update(0, 0)
    odom.update(0, 0)
    assert not odom.covariance.any()  # standing still: no uncertainty gained
    spreads = []
    left = right = 0
    for _ in range(5):
        left, right = drive(odom, 2000, 2100, 20, start=(left, right))
        cov = odom.covariance
        np.testing.assert_allclose(cov, cov.T, atol=1e-15)
        assert np.linalg.eigvalsh(cov).min() > -1e-15
        spreads.append(np.trace(cov))
    assert all(b > a for a, b in itertools.pairwise(spreads))
    # driving straight on: the heading's variance is the two travels' over the base squared
    odom = WheelOdometry(travel_variance=1e-4)
    drive(odom, 1000, 1000, 10)
    travel = 10_000 * METRES_PER_PULSE
    assert odom.covariance[2, 2] == pytest.approx(2 * 1e-4 * travel / WHEEL_BASE**2)
    assert odom.covariance[1, 1] > odom.covariance[0, 0]  # the heading's error swings it sideways


@pytest.mark.parametrize("kwargs", [{"wheel_base": 0.0}, {"metres_per_pulse": -1.0},
                                    {"travel_variance": math.nan}])  # fmt: skip
def test_bad_geometry_is_refused_by_name(kwargs: dict) -> None:
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        WheelOdometry(**kwargs)


def test_body_twist_of_wheel_speeds() -> None:
    assert body_twist(0.1, 0.1) == (0.1, 0.0)
    v, w = body_twist(-0.05, 0.05)
    assert v == 0.0 and w == pytest.approx(0.1 / WHEEL_BASE)
