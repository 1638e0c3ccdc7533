"""ROS 2 messages of the replay results: the fused estimate and ``waco_msgs/IcpResult``.

Covariances in messages use the ROS convention (x, y, z, rot_x, rot_y, rot_z about the parent
``map`` axes); the pipeline works in gtsam's local (rot, pos about ``base_link``) convention,
converted with :func:`waco_tools.estimation.covariance_local_to_ros`.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import gtsam
import numpy as np
from numpy.typing import NDArray
from rosbags.typesys.stores.ros2_humble import geometry_msgs__msg__Point as Point
from rosbags.typesys.stores.ros2_humble import geometry_msgs__msg__Pose as Pose
from rosbags.typesys.stores.ros2_humble import (
    geometry_msgs__msg__PoseWithCovariance as PoseWithCovariance,
)
from rosbags.typesys.stores.ros2_humble import (
    geometry_msgs__msg__PoseWithCovarianceStamped as PoseWithCovarianceStamped,
)
from rosbags.typesys.stores.ros2_humble import geometry_msgs__msg__Quaternion as Quaternion

from waco_tools.estimation.fusion import StateEstimate
from waco_tools.estimation.poses import covariance_local_to_ros
from waco_tools.io.messages import header_stamp_ns, make_header, pose_to_T
from waco_tools.io.topics import MAP_FRAME
from waco_tools.io.typestore import get_typestore
from waco_tools.replay.pipeline import ScanOutcome
from waco_tools.robot.description import BASE_FRAME

F64 = NDArray[np.float64]

ICP_RESULT_TYPE = "waco_msgs/msg/IcpResult"
TIME_NOT_RECORDED_MS = -1.0


def _ros_covariance(covariance6_local: F64 | None, T_map_base: F64) -> F64 | None:
    if covariance6_local is None:
        return None
    if not np.all(np.isfinite(covariance6_local)):
        return np.full((6, 6), np.nan)
    return covariance_local_to_ros(covariance6_local, T_map_base)


def pose_of(T: F64) -> Pose:
    """geometry_msgs/Pose of a 4x4 transform, unit quaternion with w >= 0 (gtsam's conversion:
    ~3 us against ~0.3 ms for scipy's on single matrices, which mattered at 200 Hz)."""
    q: Any = gtsam.Rot3(np.asarray(T[:3, :3], dtype=np.float64)).toQuaternion()
    qx, qy, qz, qw = q.coeffs().tolist()  # Eigen order (x, y, z, w)
    k = (1.0 if qw >= 0.0 else -1.0) / math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    x, y, z = T[:3, 3].tolist()
    return Pose(
        position=Point(x=x, y=y, z=z),
        orientation=Quaternion(x=qx * k, y=qy * k, z=qz * k, w=qw * k),
    )


def estimate_msg(est: StateEstimate) -> Any:
    """geometry_msgs/PoseWithCovarianceStamped of a fused state (all-zero covariance when it
    was not computed: the message convention for "unknown")."""
    cov = _ros_covariance(est.covariance6, est.T_map_base)
    return PoseWithCovarianceStamped(
        header=make_header(est.stamp_ns, MAP_FRAME),
        pose=PoseWithCovariance(
            pose=pose_of(est.T_map_base),
            covariance=np.zeros(36) if cov is None else cov.reshape(-1).copy(),
        ),
    )


def icp_result_msg(outcome: ScanOutcome, *, record_timing: bool = False) -> Any:
    """waco_msgs/IcpResult of one scan. ``record_timing=False`` writes ``time_ms = -1`` so
    the result log depends on the input only (byte-identical replays)."""
    r = outcome.icp
    cls = get_typestore().types[ICP_RESULT_TYPE]
    cov = _ros_covariance(outcome.covariance6, outcome.T_map_base)
    assert cov is not None
    min_info = float(r.hessian_eigenvalues[0]) if len(r.hessian_eigenvalues) else float("nan")
    return cls(
        header=make_header(outcome.stamp_ns, MAP_FRAME),
        child_frame_id=BASE_FRAME,
        pose=PoseWithCovariance(pose=pose_of(outcome.T_map_base), covariance=cov.reshape(-1)),
        initial_guess=pose_of(outcome.T_map_base_init),
        fitness=float(r.fitness),
        overlap=float(r.overlap),
        rmse_m=float(r.rmse_m),
        min_information=min_info,
        jump_m=float(r.jump_m),
        jump_deg=float(r.jump_deg),
        converged=bool(r.converged),
        degenerate=bool(r.degenerate),
        accepted=bool(r.accepted),
        reject_reason=str(r.reject_reason),
        detail=str(r.detail),
        fusion_update="" if outcome.fusion_update is None else outcome.fusion_update.value,
        deskewed=bool(outcome.deskewed),
        iterations=int(r.iterations),
        n_points=int(r.n_points),
        n_inliers=int(r.n_inliers),
        n_invalid=int(outcome.n_invalid),
        time_ms=float(outcome.time_ms) if record_timing else TIME_NOT_RECORDED_MS,
    )


class IcpResultTuple(NamedTuple):
    """Parsed waco_msgs/IcpResult (covariance in the ROS order, see the module doc)."""

    stamp_ns: int
    T_map_base: F64
    covariance: F64  # (6, 6)
    T_map_base_init: F64
    fitness: float
    overlap: float
    rmse_m: float
    accepted: bool
    reject_reason: str
    fusion_update: str
    deskewed: bool
    iterations: int
    n_points: int
    n_invalid: int
    time_ms: float


def icp_result_to_tuple(msg: Any) -> IcpResultTuple:
    return IcpResultTuple(
        header_stamp_ns(msg),
        pose_to_T(msg.pose.pose),
        np.asarray(msg.pose.covariance, dtype=float).reshape(6, 6),
        pose_to_T(msg.initial_guess),
        float(msg.fitness),
        float(msg.overlap),
        float(msg.rmse_m),
        bool(msg.accepted),
        str(msg.reject_reason),
        str(msg.fusion_update),
        bool(msg.deskewed),
        int(msg.iterations),
        int(msg.n_points),
        int(msg.n_invalid),
        float(msg.time_ms),
    )
