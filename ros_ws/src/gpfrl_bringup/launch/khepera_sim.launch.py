"""The Khepera graph in the simulator, as ``make demo`` starts it on the pip path.

    ros2 launch gpfrl_bringup khepera_sim.launch.py [world:=corridor] [record:=false] ...

``khepera_sim`` (a simulated Khepera III behind a pseudo-terminal, advancing one 0.05 s control
period per sensor request), ``khepera_driver`` on that pseudo-terminal (``port_link``, in
lock-step with the learner), ``gpfrl_node`` learning the obstacle avoidance and, with
``record:=true`` (the default), ``mcap_record`` recording every topic to ``output``. Each
node loads its parameter file (``share/<package>/config/<node>.yaml``); the arguments override
it. The driver retries until the simulator's link appears, so the nodes start together.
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
        DeclareLaunchArgument("world", default_value="arena",
                              description="world: arena, empty, corridor or a YAML file"),
        DeclareLaunchArgument("port_link", default_value="/tmp/khepera3_sim",
                              description="symlink to the simulator's pseudo-terminal"),
        DeclareLaunchArgument("seed", default_value="0",
                              description="seed of the simulator and of the learner"),
        DeclareLaunchArgument("rate_hz", default_value="100.0",
                              description="driver cycles per wall second; each advances 0.05 "
                              "simulated s (100: 5x real time at most)"),
        DeclareLaunchArgument("learning", default_value="true",
                              description="true: learn; false: only exploit the policy"),
        DeclareLaunchArgument("policy_file", default_value="",
                              description="policy (.npz) loaded if it exists and saved; empty: "
                              "$ROS_HOME/gpfrl/khepera_avoidance_policy.npz"),
        DeclareLaunchArgument("config", default_value="",
                              description="task file of the learner; empty: the shipped one"),
        DeclareLaunchArgument("record", default_value="true",
                              description="record every topic to MCAP (true/false)"),
        DeclareLaunchArgument("output", default_value="runs/recording",
                              description="folder of the MCAP recording"),
    ]  # fmt: skip
    sim = Node(
        package="gpfrl_sim",
        executable="khepera_sim",
        name="khepera_sim",
        output="screen",
        parameters=[
            config("gpfrl_sim", "khepera_sim"),
            {
                "world": arg("world", str),
                "port_link": arg("port_link", str),
                "seed": arg("seed", int),
                "step_on_request": True,
                "control_period": 0.05,
            },
        ],
    )
    driver = Node(
        package="khepera_driver",
        executable="khepera_driver",
        name="khepera_driver",
        output="screen",
        parameters=[
            config("khepera_driver", "khepera_driver"),
            {
                "port": arg("port_link", str),
                "rate_hz": arg("rate_hz", float),
                # each reading waits for the learner's answer (the simulator waits too): a run
                # depends on the seed only
                "lockstep": True,
                "command_timeout": 5.0,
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
                "config": arg("config", str),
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
    return LaunchDescription([*arguments, recorder, learner, sim, driver])
