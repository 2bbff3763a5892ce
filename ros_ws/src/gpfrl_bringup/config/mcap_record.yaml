# Parameters of the mcap_record node (gpfrl_bringup; node name mcap_recorder), with their
# defaults (read at start): records ROS 2 topics to MCAP files that rosbag2 (`ros2 bag info`,
# `ros2 bag play`), Foxglove and rosbags open.
#
#     ros2 run gpfrl_bringup mcap_record --ros-args --params-file <this file> -p output:=runs/rec
#
# `/**` applies the file to the node whatever its name and namespace. Like every node it also has the
# rclpy parameters use_sim_time (false) and start_type_description_service (true).
/**:
  ros__parameters:
    # Folder the .mcap files go to (created): <output>/<prefix>_<start time>_<index>.mcap.
    output: runs/rec
    # File name prefix (a file name: no /).
    prefix: rec
    # Topics to record; empty: every topic (new ones too, as their publishers appear).
    topics: []
    # Topics never to record.
    exclude: []
    # Also record hidden topics (/_...).
    include_hidden: false
    # Start a new file past this size, bytes; 0: no limit.
    max_file_bytes: 0
    # Start a new file after this long, s; 0: no limit.
    max_file_seconds: 0.0
    # Chunk size, bytes: at most this much is lost on a crash. >= 1.
    chunk_size: 65536
    # Close the open chunk this often, s (0: only when full).
    flush_period: 1.0
    # Chunk compression: none, zstd or lz4.
    compression: none
    # Subscription queue depth per topic. >= 1.
    queue_depth: 1000
    # How often to look for new topics, s. >= 0.01.
    discovery_period: 0.2
