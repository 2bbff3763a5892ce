"""Planar poses as transforms: a yaw's quaternion and back, composing and inverting poses (what
map -> odom is computed with), a sensor turned to look at the floor."""

from __future__ import annotations

import math

import pytest

pytestmark = pytest.mark.usefixtures("ros_workspace")


@pytest.mark.parametrize("yaw", [0.0, 0.3, -2.0, math.pi - 1e-9, 3.0])
def test_yaw_round_trip(yaw: float) -> None:
    from gpfrl_ros.frames import quaternion_yaw, yaw_quaternion

    q = yaw_quaternion(yaw)
    assert q.x == q.y == 0.0 and q.w**2 + q.z**2 == pytest.approx(1.0)
    assert quaternion_yaw(q) == pytest.approx(math.atan2(math.sin(yaw), math.cos(yaw)))


def test_composing_and_inverting_poses() -> None:
    from gpfrl_ros.frames import compose, inverse

    a, b = (1.0, 2.0, math.pi / 2), (0.5, 0.0, 0.1)
    x, y, yaw = compose(a, b)  # half a metre ahead of a, which faces +y
    assert (x, y, yaw) == pytest.approx((1.0, 2.5, math.pi / 2 + 0.1))
    assert compose(a, inverse(a)) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert compose(inverse(a), a) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    # map -> odom from a true pose and an estimate carries the estimate onto the truth
    truth, estimate = (0.3, -0.2, 1.0), (0.25, 0.1, 0.4)
    correction = compose(truth, inverse(estimate))
    assert compose(correction, estimate) == pytest.approx(truth)


def test_a_pitch_of_ninety_degrees_points_x_at_the_floor() -> None:
    from builtin_interfaces.msg import Time

    from gpfrl_ros.frames import planar_transform

    t = planar_transform("base_link", "ir_ground_left", 0.06, 0.0099, 0.0, Time(),
                         pitch=math.pi / 2)
    q = t.transform.rotation
    # the rotated x axis: the first column of the rotation matrix
    x_axis = (1 - 2 * (q.y**2 + q.z**2), 2 * (q.x * q.y + q.w * q.z), 2 * (q.x * q.z - q.w * q.y))
    assert x_axis == pytest.approx((0.0, 0.0, -1.0), abs=1e-12)
    assert (t.header.frame_id, t.child_frame_id) == ("base_link", "ir_ground_left")
