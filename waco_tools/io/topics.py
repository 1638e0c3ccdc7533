"""Topic names and frame ids of the log contract (see README and the design notes)."""

from __future__ import annotations

LIDAR_POINTS = "/lidar/points"
IMU = "/imu/data"
WHEEL_ODOM = "/wheel/odom"
JOINT_STATES = "/joint_states"
LASER_RANGE = ("/laser/range_0", "/laser/range_1", "/laser/range_2")
TF = "/tf"
TF_STATIC = "/tf_static"
TASKS = "/tasks"
CAN_FRAMES = "/can/frames"
GT_BASE_POSE = "/ground_truth/base_pose"
GT_TOTAL_STATION = "/ground_truth/total_station"
# the marker tip where the total station measured it, exactly (simulation only)
GT_PLACEMENT = "/ground_truth/placement"
GT_PREFIX = "/ground_truth/"

# results of `waco replay`
ESTIMATE_POSE = "/estimate/base_pose"
ICP_POSE = "/localization/icp_pose"
HAL_RESULT = "/hal/result"

MAP_FRAME = "map"
ODOM_FRAME = "odom"
HAL_EPISODE = "/hal/episode"
TASK_STATUS = "/tasks/status"
MISSION_STATE = "/mission/state"
