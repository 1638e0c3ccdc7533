"""Wheel odometry as the robot computes it from its encoders (planar, odom frame)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from waco_tools.estimation.odometry import diff_drive_increment, side_increments

F64 = NDArray[np.float64]


class WheelOdometry:
    """Integrates (fl, fr, rl, rr) wheel angles into ``T_odom_base`` (differential drive)."""

    def __init__(self, wheel_radius_m: float, track_width_m: float) -> None:
        self.wheel_radius_m = wheel_radius_m
        self.track_width_m = track_width_m
        self.x_m = 0.0
        self.y_m = 0.0
        self.yaw_rad = 0.0
        self.v_m_s = 0.0
        self.omega_rad_s = 0.0
        self._prev: F64 | None = None
        self._prev_ns = 0

    def update(self, stamp_ns: int, wheel_angles_rad: ArrayLike) -> F64:
        """Advance with new encoder angles; returns ``T_odom_base``.

        Runs in the control tick with every new set of wheel samples (100 Hz): four angles as
        plain floats (numpy scalars cost about 1 µs per operation at this size)."""
        q = np.asarray(wheel_angles_rad, dtype=float).reshape(4)
        prev = self._prev
        if prev is not None and stamp_ns > self._prev_ns:
            d = (q - prev).tolist()
            dl, dr = side_increments(d)
            inc = diff_drive_increment(dl, dr, self.wheel_radius_m, self.track_width_m)
            c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
            self.x_m += c * inc.dx_m - s * inc.dy_m
            self.y_m += s * inc.dx_m + c * inc.dy_m
            yaw = self.yaw_rad + inc.dyaw_rad
            self.yaw_rad = math.atan2(math.sin(yaw), math.cos(yaw))
            dt = (stamp_ns - self._prev_ns) * 1e-9
            self.v_m_s = self.wheel_radius_m * 0.5 * (dl + dr) / dt
            self.omega_rad_s = inc.dyaw_rad / dt
        self._prev = q
        self._prev_ns = stamp_ns
        return self.T_odom_base

    @property
    def T_odom_base(self) -> F64:
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return np.array(
            [
                [c, -s, 0.0, self.x_m],
                [s, c, 0.0, self.y_m],
                [0.0, 0.0, 1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
