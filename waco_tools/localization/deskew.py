"""Deskew a LiDAR sweep with the sensor motion over the sweep.

A spinning LiDAR measures each point from the pose it has at that point's firing time, so a
moving sensor returns a sweep smeared along its path. Given the sensor's motion (poses from
IMU / odometry integration, or any function of time) each point is re-expressed in the sensor
frame at one reference time: ``p_ref = T_w_lidar(t_ref)^-1 T_w_lidar(t) p_t``. The world frame
``w`` is whatever the motion source uses (``odom``); only relative motion matters.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import gtsam
import numpy as np
from numpy.typing import ArrayLike, NDArray

from waco_tools.errors import LocalizationError
from waco_tools.geometry import inv_T

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]

PoseAt = Callable[[F64], F64]  # times [s] (N,) -> poses T_w_x (N, 4, 4)


class PoseInterpolator:
    """``T_w_b(t)`` from time-stamped samples: slerp rotation, linear translation.

    Times outside the sampled span are an error unless within ``tolerance_s`` of an end (then
    the end pose is held).
    """

    def __init__(self, times_s: ArrayLike, T_w_b: ArrayLike, *, tolerance_s: float = 0.0) -> None:
        t = np.asarray(times_s, dtype=np.float64).reshape(-1)
        T = np.asarray(T_w_b, dtype=np.float64).reshape(-1, 4, 4)
        if len(t) < 2 or len(T) != len(t):
            raise LocalizationError(
                f"pose interpolation needs >= 2 samples with one pose each, got {len(t)} times "
                f"and {len(T)} poses"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(T))):
            raise LocalizationError("pose samples contain NaN or inf")
        if np.any(np.diff(t) <= 0.0):
            raise LocalizationError("pose sample times must be strictly increasing")
        self.times_s = t
        self._translation_m = T[:, :3, 3].copy()
        # knots re-orthonormalised (nearest rotation) and the rotation vector of each segment;
        # gtsam's Rot3 per knot: ~4 us a knot against ~50 us of scipy's set-up on 3 knots
        rots = [gtsam.Rot3.ClosestTo(R) for R in T[:, :3, :3]]
        self._R = np.array([r.matrix() for r in rots])
        # slerp = R_k Exp(s log(R_k^T R_k+1)) with w_k = log(R_k^T R_k+1), K_k = [w_k]x and
        # theta_k = |w_k|: Rodrigues, Exp(s K) = I + a(s) K + b(s) K^2 with
        # a = sin(s theta) / theta and b = (1 - cos(s theta)) / theta^2, so
        # R(s) = R_k + a (R_k K_k) + b (R_k K_k^2): three matrices per segment, once
        w = np.array([gtsam.Rot3.Logmap(a.between(b)) for a, b in itertools.pairwise(rots)])
        K = np.zeros((len(w), 3, 3))
        K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
        K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
        R_k = self._R_start = self._R[:-1]
        self._theta = np.sqrt(np.einsum("ij,ij->i", w, w))
        self._RK = R_k @ K
        self._RKK = self._RK @ K
        self._tolerance_s = float(tolerance_s)

    def _segments(self, times_s: ArrayLike) -> tuple[F64, I64, F64, F64]:
        """(clipped query times, segment of each, Rodrigues a and b of its fraction)."""
        q = np.asarray(times_s, dtype=np.float64).reshape(-1)
        lo, hi = self.times_s[0], self.times_s[-1]
        if len(q) and (q.min() < lo - self._tolerance_s or q.max() > hi + self._tolerance_s):
            raise LocalizationError(
                f"pose requested at [{q.min():.6f}, {q.max():.6f}] s outside the samples "
                f"[{lo:.6f}, {hi:.6f}] s"
            )
        q = np.clip(q, lo, hi)
        # segment of each query and the fraction travelled along it (the slerp of scipy's
        # Slerp, vectorised here with per-segment matrices)
        k = np.clip(np.searchsorted(self.times_s, q, side="right") - 1, 0, len(self.times_s) - 2)
        s = (q - self.times_s[k]) / (self.times_s[k + 1] - self.times_s[k])
        theta = self._theta[k]
        st = s * theta
        small = st < 1e-4  # series of a and b (relative error < 1e-17 there)
        safe = np.where(theta > 0.0, theta, 1.0)
        a = np.where(small, s * (1.0 - st * st / 6.0), np.sin(st) / safe)
        b = np.where(small, s * s * (0.5 - st * st / 24.0), (1.0 - np.cos(st)) / (safe * safe))
        return q, k, a, b

    def __call__(self, times_s: ArrayLike) -> F64:
        """Poses (N, 4, 4) at ``times_s``."""
        q, k, a, b = self._segments(times_s)
        out = np.zeros((len(q), 4, 4))
        out[:, :3, :3] = (
            self._R_start[k] + a[:, None, None] * self._RK[k] + b[:, None, None] * self._RKK[k]
        )
        for axis in range(3):
            out[:, axis, 3] = np.interp(q, self.times_s, self._translation_m[:, axis])
        out[:, 3, 3] = 1.0
        return out

    def transform_points(self, points_m: F64, times_s: F64) -> F64:
        """``T_w_b(t_i) p_i`` for points (N, 3) at their own times (N,), without forming the
        N poses: per segment, R(s) p = R_k p + a (R_k K_k) p + b (R_k K_k^2) p."""
        q, k, a, b = self._segments(times_s)
        out = np.empty((len(q), 3))
        for j in range(len(self.times_s) - 1):
            idx = np.flatnonzero(k == j)
            if len(idx) == 0:
                continue
            pj = points_m.take(idx, axis=0)
            out[idx] = (
                pj @ self._R_start[j].T
                + a[idx, None] * (pj @ self._RK[j].T)
                + b[idx, None] * (pj @ self._RKK[j].T)
            )
        for axis in range(3):
            out[:, axis] += np.interp(q, self.times_s, self._translation_m[:, axis])
        return out


def deskew(
    points_m: ArrayLike,
    times_s: ArrayLike,
    T_w_sensor_at: PoseAt,
    *,
    reference_time_s: float = 0.0,
    T_body_sensor: ArrayLike | None = None,
) -> F64:
    """Express every point [sensor frame at its own time, m] in the sensor frame at
    ``reference_time_s``.

    ``T_w_sensor_at`` gives the pose at any times (e.g. a :class:`PoseInterpolator`). If it
    gives the pose of a body carrying the sensor instead (``base_link`` from odometry), pass
    the mounting ``T_body_sensor``.
    """
    p = np.asarray(points_m, dtype=np.float64)
    t = np.asarray(times_s, dtype=np.float64).reshape(-1)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) != len(t):
        raise LocalizationError(
            f"deskew needs (N, 3) points and N times, got {p.shape} and {t.shape}"
        )
    if len(p) == 0:
        return p.copy()
    if isinstance(T_w_sensor_at, PoseInterpolator) and T_body_sensor is None:
        # p_ref = R_ref^T (R(t) p + t(t) - t_ref), the rows of (...) R_ref
        T_ref = T_w_sensor_at(np.array([reference_time_s]))[0]
        moved = T_w_sensor_at.transform_points(p, t)
        return np.asarray((moved - T_ref[:3, 3]) @ T_ref[:3, :3])
    # one pose per distinct firing time (the 16 rings of a column share it)
    uniq, inv = np.unique(t, return_inverse=True)
    T_w = np.asarray(T_w_sensor_at(np.append(uniq, reference_time_s)), dtype=np.float64)
    if T_body_sensor is not None:
        T_bs = np.asarray(T_body_sensor, dtype=np.float64)
        T_w = T_w @ T_bs
    T_ref_t = inv_T(T_w[-1]) @ T_w[:-1]  # (U, 4, 4)
    A = np.take(np.ascontiguousarray(T_ref_t[:, :3, :]), inv.reshape(-1), axis=0)  # (N, 3, 4)
    return np.asarray(np.einsum("nij,nj->ni", A[:, :, :3], p) + A[:, :, 3])
