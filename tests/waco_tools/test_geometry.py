"""Rigid-body helpers against scipy as the reference."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from waco_tools.geometry import (
    R_to_quat_xyzw,
    R_to_rpy,
    inv_T,
    quat_xyzw_to_R,
    rotation_angle,
    rpy_to_R,
    so3_exp,
    so3_log,
    xyz_rpy_to_T,
)


def test_quaternion_matches_scipy_on_random_and_special_rotations() -> None:
    rots = list(Rotation.random(500, random_state=1).as_matrix())
    # near-180-degree rotations about each axis exercise every branch of Shepperd's method
    for axis in np.eye(3):
        rots.append(Rotation.from_rotvec(axis * (np.pi - 1e-9)).as_matrix())
        rots.append(Rotation.from_rotvec(axis * np.pi).as_matrix())
    rots.append(np.eye(3))
    for R in rots:
        q = R_to_quat_xyzw(R)
        ref = Rotation.from_matrix(R).as_quat()
        ref = ref if ref[3] >= 0 else -ref
        assert q[3] >= 0.0
        assert np.allclose(quat_xyzw_to_R(q), R, atol=1e-12)
        if ref[3] > 1e-6:  # the sign is only canonical away from w = 0
            assert np.allclose(q, ref, atol=1e-12)


def test_rpy_round_trip_and_inverse() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        rpy = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi])
        assert np.allclose(R_to_rpy(rpy_to_R(rpy)), rpy, atol=1e-12)
        T = xyz_rpy_to_T(rng.normal(size=3), rpy)
        assert np.allclose(inv_T(T) @ T, np.eye(4), atol=1e-12)


def test_so3_exp_and_log_match_scipy_from_tiny_angles_to_pi() -> None:
    rng = np.random.default_rng(2)
    for angle in (0.0, 1e-12, 1e-8, 1e-6, 1e-3, 0.1, 1.0, 2.5, 2.99, 3.01, 3.1, np.pi - 1e-9):
        for _ in range(20):
            axis = rng.normal(size=3)
            w = axis / np.linalg.norm(axis) * angle
            R = Rotation.from_rotvec(w).as_matrix()
            assert np.allclose(so3_exp(w), R, atol=1e-14, rtol=0.0)
            if angle < np.pi - 1e-6:  # at pi the sign of the axis is not unique
                assert np.allclose(so3_log(R), w, atol=1e-12, rtol=0.0)
            assert abs(rotation_angle(R) - angle) < 1e-12
    # at pi exactly, exp(log(R)) is R
    R = Rotation.from_rotvec([0.0, np.pi, 0.0]).as_matrix()
    assert np.allclose(so3_exp(so3_log(R)), R, atol=1e-12)
