"""The simulated Khepera III: world, robot model and serial protocol (no ROS)."""
