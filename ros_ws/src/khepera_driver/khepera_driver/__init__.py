"""ROS 2 driver for the Khepera III robot."""
