# Parameters of the mcap_play node (gpfrl_bringup; node name mcap_player), with their defaults
# (read at start): republishes a recording's topics with their recorded timing and QoS.
#
#     ros2 run gpfrl_bringup mcap_play --ros-args --params-file <this file> -p input:=runs/rec
#
# `input` has no usable default: set it (-p input:=...). `/**` applies the file to the node
# whatever its name and namespace. Like every node it also has the
# rclpy parameters use_sim_time (false) and start_type_description_service (true).
/**:
  ros__parameters:
    # A .mcap file, or a folder of them (played in name order, as the recorder names them).
    # Required.
    input: ""
    # Speed factor (2: twice as fast). > 0.
    rate: 1.0
    # Topics to play, by their recorded names; empty: every recorded topic. Remaps
    # (-r /ir:=/ir_replay) rename the published topics only.
    topics: []
    # Play again from the start at the end.
    loop: false
    # Publisher queue depth. >= 1.
    queue_depth: 1000
    # Start once every played topic has this many subscribers (0: at once).
    wait_for_subscribers: 0
    # Longest wait for those subscribers, s, then play anyway (with a warning). >= 0.
    wait_timeout: 10.0
    # Longest pause played, s of recording: a longer log-time gap is cut to it (warned). > 0.
    max_gap: 5.0
