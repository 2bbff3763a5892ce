"""A simulated world as markers (visualization_msgs/MarkerArray) for a 3D view.

Foxglove's 3D panel (and RViz) draw ``sim/scene`` in the world's frame: each wall segment (the
bounds, the walls, the sides of the boxes) as a thin upright box, each cylinder as a cylinder,
the floor's ground patches as flat tiles shaded by their reading. The obstacles are as tall as
the robot's body, so its IR rays (``robot/markers``) are seen to meet them.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from gpfrl_ros.frames import yaw_quaternion
from gpfrl_sim.khepera.world import World
from khepera3.robot import IR_FULL_SCALE

OBSTACLE_HEIGHT = 0.06  # m: about the Khepera III's body
WALL_THICKNESS = 0.006  # m, as drawn (the simulator's walls are lines)
OBSTACLE = ColorRGBA(r=0.55, g=0.57, b=0.62, a=1.0)
NAMESPACE = "world"


def _marker(kind: int, frame_id: str, stamp: Time, index: int) -> Marker:
    m = Marker(type=kind, action=Marker.ADD, ns=NAMESPACE, id=index)
    m.header.frame_id, m.header.stamp = frame_id, stamp
    m.pose.orientation.w = 1.0
    m.frame_locked = True
    return m


def world_markers(world: World, frame_id: str = "map", stamp: Time | None = None) -> MarkerArray:
    """The obstacles and floor patches of ``world`` in ``frame_id``; the first marker deletes
    whatever an earlier scene of the same namespace drew."""
    stamp = stamp or Time()
    markers = [Marker(action=Marker.DELETEALL, ns=NAMESPACE)]
    markers[0].header.frame_id = frame_id
    for x1, y1, x2, y2 in world.segments:
        m = _marker(Marker.CUBE, frame_id, stamp, len(markers))
        m.pose.position.x, m.pose.position.y = (x1 + x2) / 2.0, (y1 + y2) / 2.0
        m.pose.position.z = OBSTACLE_HEIGHT / 2.0
        m.pose.orientation = yaw_quaternion(math.atan2(y2 - y1, x2 - x1))
        m.scale.x = math.hypot(x2 - x1, y2 - y1) + WALL_THICKNESS
        m.scale.y, m.scale.z = WALL_THICKNESS, OBSTACLE_HEIGHT
        m.color = OBSTACLE
        markers.append(m)
    for cx, cy, radius in world.circles:
        m = _marker(Marker.CYLINDER, frame_id, stamp, len(markers))
        m.pose.position.x, m.pose.position.y = float(cx), float(cy)
        m.pose.position.z = OBSTACLE_HEIGHT / 2.0
        m.scale.x = m.scale.y = 2.0 * radius
        m.scale.z = OBSTACLE_HEIGHT
        m.color = OBSTACLE
        markers.append(m)
    for kind, rows in ((Marker.CUBE, world.patch_boxes), (Marker.CYLINDER, world.patch_circles)):
        for row in rows:
            m = _marker(kind, frame_id, stamp, len(markers))
            m.pose.position.x, m.pose.position.y = float(row[0]), float(row[1])
            m.pose.position.z = 0.0005
            if kind == Marker.CUBE:
                m.scale.x, m.scale.y = 2.0 * row[2], 2.0 * row[3]
                m.pose.orientation = yaw_quaternion(float(row[4]))
            else:
                m.scale.x = m.scale.y = 2.0 * row[2]
            m.scale.z = 0.001
            shade = min(1.0, max(0.0, float(row[-1]) / IR_FULL_SCALE))  # darker reads less
            m.color = ColorRGBA(r=shade, g=shade, b=shade, a=0.8)
            markers.append(m)
    return MarkerArray(markers=markers)


__all__ = ["OBSTACLE_HEIGHT", "world_markers"]
