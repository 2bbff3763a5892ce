#!/bin/bash
# The image's entrypoint: ROS 2 Jazzy and the workspace sourced, then the command.
#     docker run --rm -it gpfrl:jazzy ros2 launch gpfrl_bringup khepera_sim.launch.py
set -e
# shellcheck source=/dev/null
source /opt/ros/jazzy/setup.bash
# shellcheck source=/dev/null
source /ws/install/setup.bash
exec "$@"
