# A set of transforms, as tf2 sends them on /tf and /tf_static.
# The same definition as the standard tf2_msgs/msg/TFMessage (geometry2), so the type hash
# is the same: this package is built only where the ROS underlay has no tf2_msgs
# (docs/building.md, "Standard interfaces the wheels lack").
geometry_msgs/TransformStamped[] transforms
