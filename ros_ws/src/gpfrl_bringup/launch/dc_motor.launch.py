"""The DC motor position control: ``dc_motor_sim`` in lockstep (one plant step per command)
and ``gpfrl_node`` learning task ``dc_motor`` (dc_motor/state and dc_motor/reference in,
dc_motor/voltage out).

    ros2 launch gpfrl_bringup dc_motor.launch.py [learning:=false] [policy_file:=...] [record:=true]

Lockstep: the plant publishes its initial state (transient-local, so the learner receives it
whenever it subscribes), then steps once per command, so learning runs as fast as the two
processes exchange messages. Each node loads its parameter file
(``share/<package>/config/<node>.yaml``); the arguments override it.
"""

from __future__ import annotations

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from gpfrl_bringup.launch_util import arg, config

TASK = "dc_motor"


def generate_launch_description() -> LaunchDescription:
    arguments = [
        DeclareLaunchArgument("learning", default_value="true",
                              description="true: learn; false: only exploit the policy"),
        DeclareLaunchArgument("policy_file", default_value="",
                              description="policy (.npz) loaded if it exists and saved; empty: "
                              f"$ROS_HOME/gpfrl/{TASK}_policy.npz"),
        DeclareLaunchArgument("seed", default_value="-1",
                              description="learner seed; -1: the configuration's"),
        DeclareLaunchArgument("record", default_value="false",
                              description="record every topic to MCAP (true/false)"),
        DeclareLaunchArgument("output", default_value=f"runs/{TASK}",
                              description="folder of the MCAP recording"),
    ]  # fmt: skip
    plant = Node(
        package="gpfrl_sim",
        executable=f"{TASK}_sim",
        name=f"{TASK}_sim",
        output="screen",
        parameters=[config("gpfrl_sim", f"{TASK}_sim"), {"lockstep": True}],
    )
    learner = Node(
        package="gpfrl_core",
        executable="gpfrl_node",
        name="gpfrl_node",
        output="screen",
        parameters=[
            config("gpfrl_core", "gpfrl_node"),
            {
                "task": TASK,
                "learning": arg("learning", bool),
                "policy_file": arg("policy_file", str),
                "seed": arg("seed", int),
            },
        ],
    )
    recorder = Node(
        package="gpfrl_bringup",
        executable="mcap_record",
        name="mcap_recorder",
        output="screen",
        condition=IfCondition(LaunchConfiguration("record")),
        parameters=[config("gpfrl_bringup", "mcap_record"), {"output": arg("output", str)}],
    )
    return LaunchDescription([*arguments, recorder, learner, plant])
