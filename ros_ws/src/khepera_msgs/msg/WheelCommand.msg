# Wheel speeds for a differential-drive robot, m/s (positive: forward).
#
# header.stamp: the stamp of the reading this command answers (the IrReadings it was computed
# from); a driver in lock-step sends it only as the answer to that reading. Zero: not an
# answer to any reading (a free-running command).

std_msgs/Header header

float64 left
float64 right
