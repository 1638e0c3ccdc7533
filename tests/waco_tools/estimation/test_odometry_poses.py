"""Differential-drive increments and pose-covariance conventions, against references."""

from __future__ import annotations

import gtsam
import numpy as np
import pytest

from waco_tools.errors import LocalizationError
from waco_tools.estimation import (
    covariance_local_to_ros,
    covariance_ros_to_local,
    diff_drive_increment,
    lidar_to_base_pose,
    side_increments,
)
from waco_tools.estimation.poses import check_covariance6
from waco_tools.geometry import inv_T, make_T, so3_exp, xyz_rpy_to_T

R_WHEEL = 0.165
TRACK = 0.6


def test_straight_and_turn_on_the_spot() -> None:
    inc = diff_drive_increment(2.0, 2.0, R_WHEEL, TRACK)
    assert inc.dx_m == pytest.approx(2.0 * R_WHEEL)
    assert inc.dy_m == pytest.approx(0.0, abs=1e-15) and inc.dyaw_rad == 0.0
    spin = diff_drive_increment(-1.0, 1.0, R_WHEEL, TRACK)
    assert spin.dx_m == pytest.approx(0.0, abs=1e-15)
    assert spin.dyaw_rad == pytest.approx(2.0 * R_WHEEL / TRACK)


def test_arc_matches_circle_geometry() -> None:
    dl, dr = 1.0, 1.6
    sl, sr = R_WHEEL * dl, R_WHEEL * dr
    yaw = (sr - sl) / TRACK
    radius = 0.5 * TRACK * (sr + sl) / (sr - sl)  # of the base centre
    inc = diff_drive_increment(dl, dr, R_WHEEL, TRACK)
    assert inc.dyaw_rad == pytest.approx(yaw)
    assert inc.dx_m == pytest.approx(radius * np.sin(yaw), rel=1e-12)
    assert inc.dy_m == pytest.approx(radius * (1.0 - np.cos(yaw)), rel=1e-12)


def test_arc_equals_the_se2_exponential_from_tiny_to_large_turns() -> None:
    import gtsam

    rng = np.random.default_rng(3)
    for scale in (0.0, 1e-9, 1e-6, 1e-4, 3e-4, 0.01, 1.0, 10.0):
        for _ in range(20):
            dl, dr = rng.normal(size=2) * scale
            inc = diff_drive_increment(dl, dr, R_WHEEL, TRACK)
            forward = 0.5 * R_WHEEL * (dl + dr)
            ref = gtsam.Pose2.Expmap(np.array([forward, 0.0, R_WHEEL * (dr - dl) / TRACK]))
            assert abs(inc.dx_m - ref.x()) < 1e-15 + 1e-13 * abs(forward)
            assert abs(inc.dy_m - ref.y()) < 1e-15 + 1e-13 * abs(forward)
            assert inc.dyaw_rad == pytest.approx(ref.theta(), abs=1e-15)


def test_side_increments_average_front_and_rear() -> None:
    assert side_increments([1.0, 2.0, 3.0, 6.0]) == (2.0, 4.0)


def _sample_cov(rng: np.random.Generator) -> np.ndarray:
    A = rng.normal(size=(6, 6)) * np.array([0.02, 0.02, 0.02, 0.05, 0.05, 0.05])
    return A @ A.T + np.diag([1e-6] * 3 + [1e-5] * 3)


def test_lidar_to_base_covariance_matches_monte_carlo() -> None:
    rng = np.random.default_rng(0)
    T_map_lidar = xyz_rpy_to_T((3.0, -2.0, 0.9), (0.05, -0.02, 1.2))
    T_base_lidar = xyz_rpy_to_T((-0.3, 0.0, 0.62), (0.0, 0.0, 0.3))
    C = _sample_cov(rng)
    T_map_base, C_base = lidar_to_base_pose(T_map_lidar, C, T_base_lidar)
    assert np.allclose(T_map_base @ T_base_lidar, T_map_lidar)
    xi = rng.multivariate_normal(np.zeros(6), C, size=8000)
    nominal = gtsam.Pose3(T_map_base)
    samples = np.array(
        [
            nominal.localCoordinates(
                gtsam.Pose3(T_map_lidar)
                .compose(gtsam.Pose3.Expmap(x))
                .compose(gtsam.Pose3(inv_T(T_base_lidar)))
            )
            for x in xi
        ]
    )
    C_mc = np.cov(samples.T)
    assert np.allclose(C_mc, C_base, atol=0.05 * np.abs(C_base).max())


def test_ros_covariance_convention_round_trip_and_monte_carlo() -> None:
    rng = np.random.default_rng(1)
    T = xyz_rpy_to_T((10.0, 5.0, 0.0), (0.0, 0.0, 2.0))
    C_ros = _sample_cov(rng)
    C_local = covariance_ros_to_local(C_ros, T)
    assert np.allclose(covariance_local_to_ros(C_local, T), C_ros)
    # ROS: p = p_hat + dp, R = Exp(w_map) R_hat, with (dp, w_map) ~ N(0, C_ros)
    d = rng.multivariate_normal(np.zeros(6), C_ros * 1e-2, size=8000)  # small: first order
    nominal = gtsam.Pose3(T)
    local = np.array(
        [
            nominal.localCoordinates(
                gtsam.Pose3(make_T(so3_exp(x[3:]) @ T[:3, :3], T[:3, 3] + x[:3]))
            )
            for x in d
        ]
    )
    assert np.allclose(np.cov(local.T), C_local * 1e-2, atol=0.05 * np.abs(C_local).max() * 1e-2)


def test_check_covariance6_rejects_bad_matrices() -> None:
    check_covariance6(np.eye(6), "ok")
    with pytest.raises(LocalizationError, match="6x6"):
        check_covariance6(np.eye(3), "x")
    with pytest.raises(LocalizationError, match="symmetric"):
        check_covariance6(np.eye(6) + np.triu(np.ones((6, 6)), 1), "x")
    with pytest.raises(LocalizationError, match="finite"):
        check_covariance6(np.full((6, 6), np.inf), "x")
