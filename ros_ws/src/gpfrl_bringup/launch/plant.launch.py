"""A plant of gpfrl_sim in lock-step with the learner: ``plant:=cartpole`` (cartpole_sim;
cartpole/state in, cartpole/force out) or ``plant:=dc_motor`` (dc_motor_sim; dc_motor/state
and dc_motor/reference in, dc_motor/voltage out), the learner running the task of that name.

    ros2 launch gpfrl_bringup plant.launch.py plant:=dc_motor [learning:=false] [record:=true]

Lock-step: the plant publishes its initial state (transient-local, so the learner receives it
whenever it subscribes), then steps once per command, so learning runs as fast as the two
processes exchange messages. The graph, its arguments and settings:
``gpfrl_bringup.graphs.plant``.
"""

from launch import LaunchDescription

from gpfrl_bringup.graphs import plant
from gpfrl_bringup.launch_util import launch_description


def generate_launch_description() -> LaunchDescription:
    return launch_description(plant())
