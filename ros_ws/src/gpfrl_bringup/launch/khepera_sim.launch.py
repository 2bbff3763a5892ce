"""The Khepera graph in the simulator, as ``make demo`` starts it on the pip path.

    ros2 launch gpfrl_bringup khepera_sim.launch.py [world:=corridor] [record:=false] ...

``khepera_sim`` (a simulated Khepera III behind a pseudo-terminal, advancing one 0.05 s control
period per sensor request), ``khepera_driver`` on that pseudo-terminal (``port_link``, in
lock-step with the learner), ``gpfrl_node`` learning the obstacle avoidance and, with
``record:=true`` (the default), ``mcap_record`` recording every topic to ``output``. The
driver retries until the simulator's link appears, so the nodes start together. The graph,
its arguments and settings: ``gpfrl_bringup.graphs.khepera_sim``.
"""

from launch import LaunchDescription

from gpfrl_bringup.graphs import khepera_sim
from gpfrl_bringup.launch_util import launch_description


def generate_launch_description() -> LaunchDescription:
    return launch_description(khepera_sim())
