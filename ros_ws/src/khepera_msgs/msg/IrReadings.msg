# One reading of a Khepera III's 11 IR proximity sensors (the reply to one N request).
#
# header.stamp: when the driver sent the N request this reply answers (never a later one's).
# header.frame_id: the robot's base frame; each sensor's own frame is on its sensor_msgs/Range.

std_msgs/Header header

# The sensor names, in the order of the arrays below (khepera3.robot.IR_NAMES).
string[] names

# Each reading normalised to 0..1: raw / ir_full_scale, clipped (1 = touching an obstacle).
float32[] proximity

# The readings as the robot sent them (0..4095, higher = nearer).
uint16[] raw

# The reply's own time stamp field: the robot's free-running counter (not a time of day).
uint32 robot_stamp
