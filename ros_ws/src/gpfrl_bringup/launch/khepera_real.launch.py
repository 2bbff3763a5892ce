"""The real Khepera III: the driver on its serial link, the learner and (optionally) the recorder.

    ros2 launch gpfrl_bringup khepera_real.launch.py [port:=/dev/rfcomm0]
        [policy_file:=runs/khepera-.../policy.npz] [max_wheel_speed:=0.05] [learning:=false]

Safe by default for a first run: the wheels are clamped to ``max_wheel_speed`` (0.05 m/s) and
the learner does not learn (``learning:=false``): it drives with a policy learned in the
simulator (``make demo`` leaves ``runs/khepera-<time>/policy.npz``; ``khepera_sim.launch.py``
saves to ``$ROS_HOME/gpfrl/khepera_avoidance_policy.npz``, this file's default too). The graph,
its arguments and settings: ``gpfrl_bringup.graphs.khepera_real``.
"""

from launch import LaunchDescription

from gpfrl_bringup.graphs import khepera_real
from gpfrl_bringup.launch_util import launch_description


def generate_launch_description() -> LaunchDescription:
    return launch_description(khepera_real())
