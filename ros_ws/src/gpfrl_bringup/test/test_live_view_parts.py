"""The live view's parts without a graph: a client's JSON message made into a ROS message (and
refused when it does not fit its type), the world as markers, and the learned rule table laid
out as the heat map draws it."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytestmark = pytest.mark.usefixtures("ros_workspace")


def test_json_teleop_becomes_a_twist_and_bad_fields_are_named() -> None:
    from geometry_msgs.msg import Twist

    from gpfrl_bringup.foxglove_live import MessageFromJson, fill_message

    msg = fill_message(Twist(), {"linear": {"x": 0.1, "y": 0}, "angular": {"z": -1}})
    assert (msg.linear.x, msg.linear.y, msg.angular.z) == (0.1, 0.0, -1.0)
    for data, where in [({"linear": {"w": 1.0}}, "linear.w"),
                        ({"linear": {"x": "fast"}}, "linear.x"),
                        ({"linear": {"x": True}}, "linear.x"),
                        ({"angular": {"z": math.inf}}, "angular.z"),
                        ({"linear": [1, 2, 3]}, "linear"),
                        ([1, 2], "message")]:  # fmt: skip
        with pytest.raises(MessageFromJson, match=where.replace(".", r"\.")):
            fill_message(Twist(), data)


def test_json_arrays_strings_and_integers() -> None:
    from sensor_msgs.msg import JointState
    from std_msgs.msg import UInt32

    from gpfrl_bringup.foxglove_live import MessageFromJson, fill_message

    msg = fill_message(JointState(), {"name": ["a", "b"], "velocity": [1, 2.5],
                                      "header": {"frame_id": "x", "stamp": {"sec": 3}}})
    assert list(msg.name) == ["a", "b"] and list(msg.velocity) == [1.0, 2.5]
    assert (msg.header.frame_id, msg.header.stamp.sec) == ("x", 3)
    with pytest.raises(MessageFromJson, match=r"name\[1\]"):
        fill_message(JointState(), {"name": ["a", 2]})
    with pytest.raises(MessageFromJson, match="data"):
        fill_message(UInt32(), {"data": 1.5})


def test_the_world_as_markers() -> None:
    from visualization_msgs.msg import Marker

    from gpfrl_sim.khepera.world import load_world, world_from_dict
    from gpfrl_sim.scene import OBSTACLE_HEIGHT, world_markers

    world = world_from_dict({"bounds": [-1, -1, 1, 1], "cylinders": [
        {"center": [0.3, 0.2], "radius": 0.05}], "ground_patches": [
        {"center": [0, 0.5], "size": [0.2, 0.1], "reading": 500}]})  # fmt: skip
    markers = world_markers(world, "map").markers
    assert markers[0].action == Marker.DELETEALL
    walls = [m for m in markers if m.type == Marker.CUBE and m.scale.z == OBSTACLE_HEIGHT]
    assert len(walls) == 4 and {round(m.scale.x, 3) for m in walls} == {2.006}
    cylinder = next(m for m in markers if m.type == Marker.CYLINDER)
    assert (cylinder.pose.position.x, cylinder.scale.x) == pytest.approx((0.3, 0.1))
    assert len({m.id for m in markers[1:]}) == len(markers) - 1 == 6  # unique ids
    assert {m.header.frame_id for m in markers} == {"map"}
    arena = load_world("arena")
    drawn = len(arena.segments) + len(arena.circles) + len(arena.patch_boxes) \
        + len(arena.patch_circles)
    assert len(world_markers(arena).markers) == 1 + drawn


def test_the_rule_table_grid_puts_each_rule_in_its_cell() -> None:
    """The heat map's rows are front x back, its columns front_left x front_right, in the
    rules' order (the first input varying slowest)."""
    from gpfrl_bringup.figures import rule_table_grid
    from gpfrl_core import GPFRL
    from gpfrl_core.tasks import load_task_file, shipped_task_file

    learner = GPFRL(load_task_file(shipped_task_file("khepera_avoidance")).learner)
    rho = learner.rule_probabilities()
    table, rows, cols = rule_table_grid(learner)
    assert table.shape == (4, 4, 4)
    assert rows == ["front far, back far", "front far, back near", "front near, back far",
                    "front near, back near"]  # fmt: skip
    assert cols[1] == "front_left far, front_right near"
    # rule 9 = front near (1), back far (0), front_left far (0), front_right near (1)
    np.testing.assert_array_equal(table[:, 2, 1], rho[9])
    turn_right = learner.config.agents.index("turn_right")
    assert table[turn_right, 2:, :].min() > table[turn_right, :2, :].max()  # the reflex's prior
