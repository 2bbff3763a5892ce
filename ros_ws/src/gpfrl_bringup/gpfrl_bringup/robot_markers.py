"""``robot_markers``: the Khepera III's body and IR rays as markers, for a 3D view.

    ros2 run gpfrl_bringup robot_markers

For each reading on ``ir/proximity`` (khepera_msgs/IrReadings), at most ``max_rate_hz`` times a
second, ``robot/markers`` (visualization_msgs/MarkerArray) carries the body (a cylinder of the
robot's diameter in ``base_frame``) and, for each of the 9 ring sensors, a ray along the
sensor's axis in its frame (``<ir_frame_prefix><name>``, placed by the driver's
``/tf_static``) as long as the distance the reading stands for (:func:`khepera3.robot.
ir_distance`), red when near, green when far, and faint at the useful range when the sensor
sees nothing. The markers carry the reading's stamp, so a 3D view places them with the
transforms of that moment. It runs beside the real robot as well as the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.time import Time
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from gpfrl_ros import declare, param, run
from khepera3 import robot
from khepera_msgs.msg import IrReadings

BODY_HEIGHT = 0.05  # m, as drawn
RAY_WIDTH = 0.004  # m, as drawn
BODY = ColorRGBA(r=0.15, g=0.35, b=0.85, a=0.85)


@dataclass(frozen=True)
class RobotMarkersSettings:
    base_frame: str = param("base_link", "frame of the body", nonempty=True)
    ir_frame_prefix: str = param("ir_", "frame of IR sensor <name> is <prefix><name> (the "
                                 "driver's)")  # fmt: skip
    max_rate_hz: float = param(20.0, "markers published at most this often (one per reading "
                               "below it)", above=0.0)  # fmt: skip


def ray_colour(distance: float) -> ColorRGBA:
    """Red at contact, green at the useful range; faint when nothing is seen (``inf``)."""
    if not math.isfinite(distance):
        return ColorRGBA(r=0.2, g=0.8, b=0.2, a=0.15)
    near = 1.0 - min(1.0, distance / robot.IR_USEFUL_RANGE)
    return ColorRGBA(r=near, g=1.0 - near, b=0.1, a=0.9)


class RobotMarkers(Node):
    """IR readings in, the body and rays out."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("robot_markers", **kwargs)
        self.settings = s = declare(self, RobotMarkersSettings)
        self.pub = self.create_publisher(MarkerArray, "robot/markers", 10)
        self.create_subscription(IrReadings, "ir/proximity", self._on_reading,
                                 qos_profile_sensor_data)  # fmt: skip
        self._period_ns = round(1e9 / s.max_rate_hz)
        self._last_ns: int | None = None  # the stamp of the last reading drawn

    def _marker(self, kind: int, frame: str, stamp: Any, ident: int) -> Marker:
        m = Marker(type=kind, action=Marker.ADD, ns="robot", id=ident, frame_locked=True)
        m.header.frame_id, m.header.stamp = frame, stamp
        m.pose.orientation.w = 1.0
        return m

    def markers(self, msg: IrReadings) -> MarkerArray:
        """The body and the ring sensors' rays for one reading."""
        s = self.settings
        body = self._marker(Marker.CYLINDER, s.base_frame, msg.header.stamp, 0)
        body.scale.x = body.scale.y = robot.BODY_DIAMETER
        body.scale.z = BODY_HEIGHT
        body.pose.position.z = BODY_HEIGHT / 2.0
        body.color = BODY
        heading = self._marker(Marker.ARROW, s.base_frame, msg.header.stamp, 1)
        heading.scale.x, heading.scale.y, heading.scale.z = robot.BODY_DIAMETER / 2, 0.01, 0.01
        heading.pose.position.z = BODY_HEIGHT + 0.002
        heading.color = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
        out = [body, heading]
        for i in robot.RING:
            name = msg.names[i] if i < len(msg.names) else robot.IR_NAMES[i]
            raw = msg.raw[i] if i < len(msg.raw) else 0
            distance = robot.ir_distance(float(raw))
            length = distance if math.isfinite(distance) else robot.IR_USEFUL_RANGE
            ray = self._marker(Marker.CUBE, f"{s.ir_frame_prefix}{name}", msg.header.stamp,
                               2 + i)  # fmt: skip
            ray.scale.x, ray.scale.y, ray.scale.z = max(length, 0.001), RAY_WIDTH, RAY_WIDTH
            ray.pose.position.x = ray.scale.x / 2.0
            ray.pose.position.z = BODY_HEIGHT / 2.0
            ray.color = ray_colour(distance)
            out.append(ray)
        return MarkerArray(markers=out)

    def _on_reading(self, msg: IrReadings) -> None:
        stamp = Time.from_msg(msg.header.stamp).nanoseconds
        if self._last_ns is not None and 0 <= stamp - self._last_ns < self._period_ns:
            return
        self._last_ns = stamp
        self.pub.publish(self.markers(msg))


def main(args: list[str] | None = None) -> int:
    return run("robot_markers", RobotMarkers, args)


if __name__ == "__main__":
    raise SystemExit(main())
