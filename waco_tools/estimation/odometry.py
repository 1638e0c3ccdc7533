"""Wheel odometry of the skid-steer base, modelled as a differential drive.

Wheel order is the URDF's: (front-left, front-right, rear-left, rear-right). Every wheel joint
turns about its +y axis, so a positive angle increment rolls the base forward (+x of
``base_link``). The left/right side increments are the mean of the front and rear wheel.
Skid-steering slips: the *effective* track width of a skid-steer base is larger than the
geometric one, and the yaw increment from the wheels is the least trustworthy part (the fusion
weights it accordingly).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import gtsam
import numpy as np
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]

WHEEL_ORDER = ("fl", "fr", "rl", "rr")


class PlanarIncrement(NamedTuple):
    """Motion of ``base_link`` over an interval, expressed in ``base_link`` at its start."""

    dx_m: float
    dy_m: float
    dyaw_rad: float


def side_increments(delta_wheel_angles_rad: ArrayLike) -> tuple[float, float]:
    """(left, right) wheel angle increments [rad] from the four wheels (fl, fr, rl, rr)."""
    if isinstance(delta_wheel_angles_rad, list) and len(delta_wheel_angles_rad) == 4:
        d = delta_wheel_angles_rad  # plain floats: the control tick's cheap path
    else:
        d = np.asarray(delta_wheel_angles_rad, dtype=float).reshape(4).tolist()
    return 0.5 * float(d[0] + d[2]), 0.5 * float(d[1] + d[3])


def diff_drive_increment(
    delta_left_rad: float, delta_right_rad: float, wheel_radius_m: float, track_width_m: float
) -> PlanarIncrement:
    """Planar base motion for constant wheel speeds over the interval (an exact circular arc).

    The arc is the SE(2) exponential of the twist (forward distance d, 0, yaw change a):
    ``(d sin(a) / a, d (1 - cos(a)) / a, a)``, series below 1e-4 rad (gtsam's ``Pose2.Expmap``
    to 1e-15 m in the tests; plain floats: the control tick runs it at 100 Hz).
    """
    s_left_m = wheel_radius_m * delta_left_rad
    s_right_m = wheel_radius_m * delta_right_rad
    forward_m = 0.5 * (s_left_m + s_right_m)
    dyaw_rad = (s_right_m - s_left_m) / track_width_m
    a = dyaw_rad
    if abs(a) < 1e-4:  # sin(a)/a and (1 - cos(a))/a to < 1e-17 relative
        a2 = a * a
        sinc, cosc = 1.0 - a2 / 6.0, a * (0.5 - a2 / 24.0)
    else:
        sinc, cosc = math.sin(a) / a, (1.0 - math.cos(a)) / a
    # the yaw wrapped to [-pi, pi] as Pose2's theta
    return PlanarIncrement(forward_m * sinc, forward_m * cosc, math.remainder(a, math.tau))


def increment_to_pose3(inc: PlanarIncrement) -> gtsam.Pose3:
    """The planar increment as a 3D relative pose (no change of height, roll or pitch)."""
    return gtsam.Pose3(gtsam.Rot3.Yaw(inc.dyaw_rad), np.array([inc.dx_m, inc.dy_m, 0.0]))
