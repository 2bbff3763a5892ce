"""Planar poses as ROS transforms (REP-103 axes: x forward, y left, z up; REP-105 frames).

Shared by the driver (``odom -> base_link``, ``base_link -> ir_<sensor>``) and the simulator
(``map -> odom``), so that one set of formulas turns a yaw into a quaternion.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, TransformStamped


def yaw_quaternion(yaw: float, pitch: float = 0.0) -> Quaternion:
    """The rotation by ``yaw`` about z after ``pitch`` about y (rad): z-y-x Euler angles with
    no roll. A pitch of +pi/2 turns the x axis down (a sensor looking at the floor)."""
    cy, sy = math.cos(yaw / 2.0), math.sin(yaw / 2.0)
    cp, sp = math.cos(pitch / 2.0), math.sin(pitch / 2.0)
    return Quaternion(x=-sy * sp, y=cy * sp, z=sy * cp, w=cy * cp)


def quaternion_yaw(q: Quaternion) -> float:
    """The yaw (rad, about z) of a rotation."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def planar_transform(
    parent: str, child: str, x: float, y: float, yaw: float, stamp: Time,
    z: float = 0.0, pitch: float = 0.0,
) -> TransformStamped:  # fmt: skip
    """The transform from ``parent`` to ``child``: ``child``'s origin at (x, y, z) in
    ``parent``, turned by ``yaw`` (and ``pitch``)."""
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x = float(x)
    t.transform.translation.y = float(y)
    t.transform.translation.z = float(z)
    t.transform.rotation = yaw_quaternion(yaw, pitch)
    return t


def compose(a: tuple[float, float, float], b: tuple[float, float, float]) -> tuple[float, ...]:
    """Pose ``b`` (x, y, yaw) given in the frame of pose ``a``, expressed in ``a``'s parent."""
    c, s = math.cos(a[2]), math.sin(a[2])
    yaw = a[2] + b[2]
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1],
            math.atan2(math.sin(yaw), math.cos(yaw)))  # fmt: skip


def inverse(a: tuple[float, float, float]) -> tuple[float, float, float]:
    """The pose of the parent in the frame of pose ``a`` (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], -a[2])


__all__ = ["compose", "inverse", "planar_transform", "quaternion_yaw", "yaw_quaternion"]
