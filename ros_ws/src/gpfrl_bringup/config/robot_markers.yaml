# Parameters of the robot_markers node, with their defaults (all read-only: set them at start).
#
#     ros2 run gpfrl_bringup robot_markers --ros-args --params-file <this file>
/**:
  ros__parameters:
    # Frame of the body (the driver's base_frame).
    base_frame: base_link
    # Frame of IR sensor <name> is <prefix><name> (the driver's ir_frame_prefix).
    ir_frame_prefix: ir_
    # Markers at most this often (a reading arriving sooner after the last one drawn is
    # skipped): 20 keeps a 3D view smooth without drawing every reading of a fast graph.
    max_rate_hz: 20.0
