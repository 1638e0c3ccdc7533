"""Rigid-body helpers on 4x4 homogeneous matrices (float64).

Convention: ``T_a_b`` maps coordinates expressed in frame ``b`` into frame ``a``:
``p_a = T_a_b @ p_b``. Quaternions are (x, y, z, w), as in ROS messages.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

F64 = NDArray[np.float64]


def make_T(R: ArrayLike, t: ArrayLike) -> F64:
    """Homogeneous transform from a 3x3 rotation and a translation [m]."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=float)
    T[:3, 3] = np.asarray(t, dtype=float)
    return T


def inv_T(T: ArrayLike) -> F64:
    """Inverse of a rigid transform (no general matrix inversion)."""
    T = np.asarray(T, dtype=float)
    R = T[:3, :3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ T[:3, 3]
    return out


def rot_x(angle_rad: float) -> F64:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle_rad: float) -> F64:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle_rad: float) -> F64:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_R(rpy_rad: ArrayLike) -> F64:
    """URDF convention: R = Rz(yaw) @ Ry(pitch) @ Rx(roll)."""
    r, p, y = np.asarray(rpy_rad, dtype=float)
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def R_to_rpy(R: ArrayLike) -> F64:
    """Inverse of :func:`rpy_to_R` (roll, pitch, yaw) [rad]."""
    return np.asarray(Rotation.from_matrix(np.asarray(R)).as_euler("ZYX")[::-1], dtype=float)


def xyz_rpy_to_T(xyz_m: ArrayLike, rpy_rad: ArrayLike) -> F64:
    return make_T(rpy_to_R(rpy_rad), xyz_m)


def planar_T(x_m: float, y_m: float, yaw_rad: float, z_m: float = 0.0) -> F64:
    """Transform of a planar pose (x, y, yaw) lifted to 3D at height z."""
    return make_T(rot_z(yaw_rad), (x_m, y_m, z_m))


def yaw_of(T: ArrayLike) -> float:
    """Heading [rad] of the x axis of T projected on the horizontal plane."""
    T = np.asarray(T)
    return float(np.arctan2(T[1, 0], T[0, 0]))


def quat_xyzw_to_R(q_xyzw: ArrayLike) -> F64:
    return np.asarray(Rotation.from_quat(np.asarray(q_xyzw, dtype=float)).as_matrix())


def R_to_quat_xyzw(R: ArrayLike) -> F64:
    """Unit quaternion (x, y, z, w) with w >= 0 (canonical sign, deterministic output).

    Shepperd's method on the largest of (trace, diagonal) — a closed form, ~50x cheaper than
    scipy's ``Rotation.from_matrix`` for a single matrix (it is on the recorder's hot path).
    The input is assumed to be a rotation (orthonormalise it first otherwise).
    """
    m = np.asarray(R, dtype=float)
    m00, m01, m02 = float(m[0, 0]), float(m[0, 1]), float(m[0, 2])
    m10, m11, m12 = float(m[1, 0]), float(m[1, 1]), float(m[1, 2])
    m20, m21, m22 = float(m[2, 0]), float(m[2, 1]), float(m[2, 2])
    tr = m00 + m11 + m22
    if tr >= max(m00, m11, m22):
        s = 2.0 * (1.0 + tr) ** 0.5
        q = (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s
    elif m00 >= m11 and m00 >= m22:
        s = 2.0 * (1.0 + m00 - m11 - m22) ** 0.5
        q = 0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s
    elif m11 >= m22:
        s = 2.0 * (1.0 + m11 - m00 - m22) ** 0.5
        q = (m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s
    else:
        s = 2.0 * (1.0 + m22 - m00 - m11) ** 0.5
        q = (m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s
    out = np.array(q)
    out /= np.linalg.norm(out)
    return out if out[3] >= 0.0 else -out


def T_to_pos_quat(T: ArrayLike) -> tuple[F64, F64]:
    T = np.asarray(T, dtype=float)
    return T[:3, 3].copy(), R_to_quat_xyzw(T[:3, :3])


def pos_quat_to_T(p_m: ArrayLike, q_xyzw: ArrayLike) -> F64:
    return make_T(quat_xyzw_to_R(q_xyzw), p_m)


def transform_points(T: ArrayLike, points: ArrayLike) -> F64:
    """Apply T to an (N, 3) array of points."""
    T = np.asarray(T, dtype=float)
    P = np.asarray(points, dtype=float)
    return P @ T[:3, :3].T + T[:3, 3]


def so3_exp(omega_rad: ArrayLike) -> F64:
    """Rotation matrix of a rotation vector [rad] (Rodrigues; ~4 us against scipy's ~25 us on
    one vector, which the ICP iterations call)."""
    w = np.asarray(omega_rad, dtype=float).reshape(3)
    x, y, z = w.tolist()
    theta2 = x * x + y * y + z * z
    if theta2 < 1e-12:  # series: |error| < theta^3 / 6 < 1e-18
        a, b = 1.0 - theta2 / 6.0, 0.5 - theta2 / 24.0
    else:
        theta = math.sqrt(theta2)
        a, b = math.sin(theta) / theta, (1.0 - math.cos(theta)) / theta2
    # I + a K + b K^2 with K = [w]x, written out
    bxy, bxz, byz = b * x * y, b * x * z, b * y * z
    return np.array(
        [
            [1.0 - b * (y * y + z * z), bxy - a * z, bxz + a * y],
            [bxy + a * z, 1.0 - b * (x * x + z * z), byz - a * x],
            [bxz - a * y, byz + a * x, 1.0 - b * (x * x + y * y)],
        ]
    )


def so3_log(R: ArrayLike) -> F64:
    """Rotation vector [rad] of a rotation matrix: angle from atan2(|sin|, cos) (exact near
    zero), scipy's for angles near pi where the skew part vanishes."""
    M = np.asarray(R, dtype=float).reshape(3, 3)
    v = 0.5 * np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    c = 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0)
    s = math.sqrt(float(v @ v))
    theta = math.atan2(s, c)
    if theta > 3.0:
        return np.asarray(Rotation.from_matrix(M).as_rotvec(), dtype=float)
    k = theta / s if s > 1e-12 else 1.0 + s * s / 6.0  # theta / sin(theta)
    return np.asarray(v * k)


def rotation_angle(R: ArrayLike) -> float:
    """Angle [rad] of a rotation matrix."""
    return float(np.linalg.norm(so3_log(R)))


def unit(v: ArrayLike) -> F64:
    """v / |v|; raises ValueError on a zero vector."""
    v = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n == 0.0:
        raise ValueError(f"cannot normalise vector {v!r}")
    return v / n


def wrap_angle(angle_rad: float | F64) -> float | F64:
    """Wrap to [-pi, pi)."""
    return (np.asarray(angle_rad) + np.pi) % (2.0 * np.pi) - np.pi
