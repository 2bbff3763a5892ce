# docker compose -f docker/compose.yaml up khepera-sim                    (simulated bring-up)
# docker compose -f docker/compose.yaml --profile robot up khepera-real   (the real robot)
#
# Host networking and IPC so that `ros2 topic echo` on the host sees the nodes, with DDS
# discovery limited to this machine unless ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise
# (SUBNET to reach other machines). Everything written (recordings, the learned policy in
# $ROS_HOME/gpfrl) goes to the gpfrl-data volume, mounted at /data in both services: the real
# robot service drives with the policy the simulated one learned.
name: gpfrl

x-ros: &ros
  image: gpfrl:jazzy
  build:
    context: ..
    dockerfile: docker/Dockerfile
  network_mode: host
  ipc: host
  environment:
    ROS_AUTOMATIC_DISCOVERY_RANGE: ${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-0}
  volumes:
    - gpfrl-data:/data
  init: true
  stop_signal: SIGINT
  stop_grace_period: 20s

services:
  khepera-sim:
    <<: *ros
    command: ["ros2", "launch", "gpfrl_bringup", "khepera_sim.launch.py",
              "output:=/data/runs/khepera-sim"]

  khepera-real:
    <<: *ros
    profiles: ["robot"]
    devices:
      - /dev/rfcomm0:/dev/rfcomm0
    command: ["ros2", "launch", "gpfrl_bringup", "khepera_real.launch.py",
              "port:=/dev/rfcomm0", "max_wheel_speed:=0.05", "learning:=false",
              "output:=/data/runs/khepera-real"]

volumes:
  gpfrl-data:
