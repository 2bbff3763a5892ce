"""The real Khepera III: the driver on its serial link, the learner and (optionally) the recorder.

    ros2 launch gpfrl_bringup khepera_real.launch.py [port:=/dev/rfcomm0]
        [policy_file:=runs/khepera-.../policy.npz] [max_wheel_speed:=0.05] [learning:=false]

Safe by default for a first run: the wheels are clamped to ``max_wheel_speed`` (0.05 m/s) and
the learner does not learn (``learning:=false``): it drives with a policy learned in the
simulator (``make demo`` leaves ``runs/khepera-<time>/policy.npz``; ``khepera_sim.launch.py``
saves to ``$ROS_HOME/gpfrl/khepera_avoidance_policy.npz``, this file's default too). The driver
runs at ``rate_hz`` 20, one cycle per 0.05 s: the simulator's control period. Each node loads
its parameter file (``share/<package>/config/<node>.yaml``); the arguments override it.
"""

from __future__ import annotations

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from gpfrl_bringup.launch_util import arg, config


def generate_launch_description() -> LaunchDescription:
    arguments = [
        DeclareLaunchArgument("port", default_value="/dev/rfcomm0",
                              description="the robot's serial port (rfcomm bind, USB serial)"),
        DeclareLaunchArgument("max_wheel_speed", default_value="0.05",
                              description="m/s: every wheel command is clamped to +-this"),
        DeclareLaunchArgument("speed_factor", default_value="0.0",
                              description="firmware speed units per mm/s; 0: from the "
                              "firmware version (before 3.0: 144.01, from 3.0: 218.72)"),
        DeclareLaunchArgument("rate_hz", default_value="20.0",
                              description="driver cycles per second (20: the simulator's "
                              "0.05 s control period)"),
        DeclareLaunchArgument("learning", default_value="false",
                              description="false: only exploit the policy; true: learn on "
                              "the robot"),
        DeclareLaunchArgument("policy_file", default_value="",
                              description="policy learned in the simulator (.npz); empty: "
                              "$ROS_HOME/gpfrl/khepera_avoidance_policy.npz"),
        DeclareLaunchArgument("record", default_value="true",
                              description="record every topic to MCAP (true/false)"),
        DeclareLaunchArgument("output", default_value="runs/real",
                              description="folder of the MCAP recording"),
    ]  # fmt: skip
    driver = Node(
        package="khepera_driver",
        executable="khepera_driver",
        name="khepera_driver",
        output="screen",
        parameters=[
            config("khepera_driver", "khepera_driver"),
            {
                "port": arg("port", str),
                "max_wheel_speed": arg("max_wheel_speed", float),
                "speed_factor": arg("speed_factor", float),
                "rate_hz": arg("rate_hz", float),
            },
        ],
    )
    learner = Node(
        package="gpfrl_core",
        executable="gpfrl_node",
        name="gpfrl_node",
        output="screen",
        parameters=[
            config("gpfrl_core", "gpfrl_node"),
            {
                "task": "khepera_avoidance",
                "learning": arg("learning", bool),
                "policy_file": arg("policy_file", str),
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
    return LaunchDescription([*arguments, recorder, learner, driver])
