# Parameters of the foxglove_live node, with their defaults (all read-only: set them at start).
#
#     ros2 run gpfrl_bringup foxglove_live --ros-args --params-file <this file>
#
# In Foxglove: Open connection > Foxglove WebSocket > ws://localhost:8765, then the layout
# docs/foxglove/gpfrl_khepera.json (Layouts > Import from file).
/**:
  ros__parameters:
    # Address the WebSocket server listens on. 127.0.0.1: only this machine can connect (an
    # ssh tunnel, `ssh -L 8765:localhost:8765 robot-host`, reaches it from another); 0.0.0.0:
    # every interface, and then anyone who reaches the port can drive the robot through
    # client_topics.
    host: 127.0.0.1
    # TCP port (0: any free one; the log line names it).
    port: 8765
    # Topics to serve; empty: every topic of the graph (hidden ones, /_..., aside).
    topics: []
    # Topics never served.
    exclude: []
    # Topics a client may publish on, in cdr or json encoding (Foxglove's Teleop panel sends
    # geometry_msgs/msg/Twist on cmd_vel, which the driver takes); empty: none.
    client_topics: [cmd_vel]
    # s between looks for new topics on the graph.
    discovery_period: 0.5
