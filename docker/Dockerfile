# The workspace on a stock ROS 2 Jazzy (Ubuntu 24.04): `ros2 run`, `ros2 launch`, `ros2 bag`.
#
#     docker build -f docker/Dockerfile -t gpfrl:jazzy .        (from the repository root)
#     docker compose -f docker/compose.yaml up khepera-sim
#
# numba is left out on purpose: the learner and the simulator fall back to the same functions
# as plain Python (tests: test_the_uncompiled_fallback_learns_identically), fast enough for
# the 16-rule Khepera learner at 20-100 Hz, and a PyPI numba/llvmlite next to Ubuntu's numpy
# (--break-system-packages) is the kind of mix that breaks on the next apt upgrade.
FROM ros:jazzy-ros-base

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive

# What the package.xml files need at run time (tests/test_docker.py maps each
# exec_depend to one of these or to the base image) and colcon to build them. Not pinned: the
# ROS apt repository keeps only the newest build of each package, so a pin would break the
# build at the next sync.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends \
        python3-colcon-common-extensions \
        python3-matplotlib \
        python3-numpy \
        python3-pip \
        python3-serial \
        python3-yaml \
        ros-jazzy-diagnostic-msgs \
        ros-jazzy-geometry-msgs \
        ros-jazzy-launch-ros \
        ros-jazzy-nav-msgs \
        ros-jazzy-rosbag2-storage-mcap \
        ros-jazzy-sensor-msgs \
        ros-jazzy-tf2-msgs \
        ros-jazzy-visualization-msgs \
    && rm -rf /var/lib/apt/lists/*

# What Ubuntu does not package, pinned as in requirements.txt / constraints.txt: the MCAP
# writer of the recorder and player; Foxglove's SDK for the live view (foxglove_live); gymnasium for the environments of package gpfrl_gym (no
# node imports it), with what it pulls in (Ubuntu's typing-extensions is older than it needs).
RUN pip install --no-cache-dir --break-system-packages \
        mcap==1.6.0 \
        foxglove-sdk==0.30.3 \
        lz4==4.4.5 \
        zstandard==0.26.0 \
        gymnasium==1.4.0 \
        cloudpickle==3.1.3 \
        farama-notifications==0.0.6 \
        typing-extensions==4.16.0

WORKDIR /ws
# (ros_ws/pip_only is not copied: its stand-ins are for machines without ROS; tf2_msgs is the
# image's own.)
COPY ros_ws/src src
# The interface package (khepera_msgs: ament_cmake + rosidl) builds with the base image's
# ament_cmake, rosidl generators, cmake and compiler; the other packages are ament_python.
RUN . /opt/ros/jazzy/setup.sh \
    && colcon build --base-paths src --build-base build --install-base install \
    && rm -rf build log

COPY docker/entrypoint.sh /entrypoint.sh
# Recordings, policies ($ROS_HOME/gpfrl) and relative paths (runs/...) land in /data: a volume.
ENV ROS_HOME=/data/ros
WORKDIR /data
ENTRYPOINT ["/entrypoint.sh"]
CMD ["bash"]
