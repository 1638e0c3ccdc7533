# Outcome of one dot of a task, published by the robot when it is done with it. When a dot was
# placed, the simulator's total-station measurement of it is on /ground_truth/total_station
# with the same header stamp.
std_msgs/Header header
string dot_id
# 'placed', 'failed' or 'skipped'
string status
string reason
# where the robot believes the tool tip was when the dot was placed [map]
geometry_msgs/Pose tool_pose
# the sensor-head calibration whose HAL correction placed this dot, when a paired experiment
# places the same dot once per calibration (e.g. 'uncalibrated', 'calibrated'); else empty
string head
