"""Dead reckoning of the Khepera III from its wheel encoders (no ROS).

The pose comes from the wheel positions of the ``R`` reply (encoder pulses, 32-bit counters):
each new pair of counts is a travel of each wheel, integrated with the midpoint rule (the body
moves ``ds`` along the heading halfway through its turn ``dtheta``). Positions, unlike
integrated speeds, lose no motion over a gap in the readings (a slow Bluetooth cycle, a
dropped reply) and need no clock. The uncertainty grows as the wheels travel: each wheel's
travel error is taken as zero-mean with a variance proportional to its travel
(``travel_variance`` m^2 per m), propagated through the update's Jacobians (the classic error
model of differential-drive odometry). What the numbers are: ``docs/khepera3.md``, section
"Odometry".
"""

from __future__ import annotations

import math
from typing import Final, NamedTuple

import numpy as np
from numpy.typing import NDArray

from khepera3.robot import ENCODER_COUNTS_PER_TURN, WHEEL_BASE, WHEEL_DIAMETER

#: Metres a wheel travels per encoder pulse (wheel circumference / counts per turn).
METRES_PER_PULSE: Final = math.pi * WHEEL_DIAMETER / ENCODER_COUNTS_PER_TURN
#: Variance of a wheel's travel error per metre travelled (m^2 / m): a 1 cm sd over 1 m.
TRAVEL_VARIANCE: Final = 1.0e-4
_COUNTER = 2**32  # the counters are 32-bit: a delta is taken modulo this, as a signed number


class Pose2D(NamedTuple):
    """A planar pose: x, y (m) and heading (rad, counter-clockwise from x, in (-pi, pi])."""

    x: float
    y: float
    theta: float


def counter_delta(new: int, old: int) -> int:
    """Counts from ``old`` to ``new`` on a 32-bit counter (encoder pulses, the ``N`` reply's
    milliseconds), across a wrap-around."""
    return (new - old + _COUNTER // 2) % _COUNTER - _COUNTER // 2


class WheelOdometry:
    """The pose of a differential drive from its wheel encoder counts.

    The first :meth:`update` (and the first after :meth:`rebase`) only takes the counts as the
    baseline; the pose starts at the origin and is kept across re-baselines (a robot that was
    switched off and on restarts its counters at zero, not its pose).
    """

    def __init__(
        self,
        wheel_base: float = WHEEL_BASE,
        metres_per_pulse: float = METRES_PER_PULSE,
        travel_variance: float = TRAVEL_VARIANCE,
    ) -> None:
        for name, value in (("wheel_base", wheel_base), ("metres_per_pulse", metres_per_pulse)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be > 0, got {value}")
        if not (math.isfinite(travel_variance) and travel_variance >= 0.0):
            raise ValueError(f"travel_variance must be >= 0, got {travel_variance}")
        self.wheel_base = wheel_base
        self.metres_per_pulse = metres_per_pulse
        self.travel_variance = travel_variance
        self._x = self._y = self._theta = 0.0
        self._cov = np.zeros((3, 3))
        self._counts: tuple[int, int] | None = None
        self.distance = 0.0  # m travelled by the body's centre (sum of |ds|)

    @property
    def pose(self) -> Pose2D:
        return Pose2D(self._x, self._y, self._theta)

    @property
    def covariance(self) -> NDArray[np.float64]:
        """Covariance of (x, y, theta), a copy."""
        return self._cov.copy()

    def rebase(self) -> None:
        """Take the next counts as a new baseline (after a reconnection)."""
        self._counts = None

    def update(self, left: int, right: int) -> bool:
        """New wheel positions (pulses): the pose moves by the travel since the last ones.
        Returns False for a baseline (nothing moved)."""
        previous, self._counts = self._counts, (left, right)
        if previous is None:
            return False
        k = self.metres_per_pulse
        self.move(counter_delta(left, previous[0]) * k, counter_delta(right, previous[1]) * k)
        return True

    def move(self, d_left: float, d_right: float) -> None:
        """The wheels travelled ``d_left``, ``d_right`` m: the midpoint update of the pose and
        the propagation of its covariance (Jacobians of the update in the pose, F_p, and in
        the two travels, F_s)."""
        b = self.wheel_base
        ds = 0.5 * (d_right + d_left)
        dtheta = (d_right - d_left) / b
        a = self._theta + 0.5 * dtheta
        c, s = math.cos(a), math.sin(a)
        f_p = np.array([[1.0, 0.0, -ds * s], [0.0, 1.0, ds * c], [0.0, 0.0, 1.0]])
        h = ds / (2.0 * b)
        f_s = np.array(  # columns: d_right, d_left
            [[0.5 * c - h * s, 0.5 * c + h * s],
             [0.5 * s + h * c, 0.5 * s - h * c],
             [1.0 / b, -1.0 / b]]
        )  # fmt: skip
        q = np.diag([self.travel_variance * abs(d_right), self.travel_variance * abs(d_left)])
        self._cov = f_p @ self._cov @ f_p.T + f_s @ q @ f_s.T
        self._x += ds * c
        self._y += ds * s
        self._theta = math.atan2(math.sin(self._theta + dtheta), math.cos(self._theta + dtheta))
        self.distance += abs(ds)


def body_twist(left: float, right: float, wheel_base: float = WHEEL_BASE) -> tuple[float, float]:
    """Forward speed (m/s) and turn rate (rad/s, counter-clockwise) of wheel speeds (m/s)."""
    return 0.5 * (left + right), (right - left) / wheel_base


__all__ = ["METRES_PER_PULSE", "TRAVEL_VARIANCE", "Pose2D", "WheelOdometry", "body_twist",
           "counter_delta"]  # fmt: skip
