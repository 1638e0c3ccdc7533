"""Base controller: (v, omega) -> four wheel speeds, with skid-slip compensation (paper Sec. III-E).

The feed-forward is the two-wheeled differential-drive model of the skid-steer base (left
wheels fl, rl share one speed, right wheels fr, rr the other). A skid-steer base slips: it
turns much slower than that model predicts (the wheels must slide sideways to turn), so the
integral of the measured-vs-desired base velocity error is added to the twist before the
conversion (``v_wheel_ref = v_wheel_ff + v_wheel_i``).

Which measurements the error uses, and why:

- yaw rate: the IMU gyro, rotated into ``base_link``. It measures the turn that really
  happens; wheel odometry cannot see skid slip (its yaw rate is the commanded one whenever the
  drives track their speeds), so an integral on an odometry yaw rate would stay at zero.
- forward speed: the wheel drives' velocity feedback (``r * mean(wheel speeds)``). The only
  on-board sensor that sees longitudinal slip is the accelerometer, and integrating it drifts
  within seconds; longitudinal slip of velocity-controlled wheels on a level floor is small,
  so the forward integral compensates drive tracking error (and the forward speed lost by the
  drives saturating while turning), not slip. Without an IMU the yaw rate also falls back to
  the wheels (then the compensation only corrects drive tracking).

Delayed measurements: a measurement sampled ``age`` cycles ago is compared with the desired
twist that was in effect then (the one computed the cycle before the sample: the drives
sample on the SYNC, before that cycle's setpoints), not with the current one. The wheel
drives answer every 5th SYNC, so their speed is up to 12 ms old; against the current desired
speed, that delay times the acceleration reads as a tracking error during every ramp, and the
integral winds up (measured on the HIL slippery floor: RMS speed error 0.034 m/s against
0.026 without compensation).

Limits: references are clamped to ``v_max``/``omega_max``, then rate limited by
``accel_max``/``alpha_max``; the wheel speeds are scaled down together (keeping the
curvature) to the URDF wheel velocity limit, and the integrators stop growing while the
wheels saturate (anti-windup). References older than ``command_timeout_ns`` count as zero.
While the commanded twist is zero the integrators are reset, so a stopped base has exactly
zero wheel speeds (no creeping on gyro bias). All outputs are finite.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from waco_tools.robot.description import RobotDescription

F64 = NDArray[np.float64]
MEASUREMENT_AGE_MAX_CYCLES = 64  # older measurements are compared with the oldest kept


@dataclass(frozen=True)
class BaseControlConfig:
    """Base controller parameters (SI units; gains of the slip integrators in 1/s)."""

    v_max_m_s: float = 1.0
    omega_max_rad_s: float = 1.5
    accel_max_m_s2: float = 1.0
    alpha_max_rad_s2: float = 2.0
    # deceleration used when the controller brings the base to a stop in safe state
    stop_decel_m_s2: float = 1.5
    stop_alpha_rad_s2: float = 3.0
    slip_compensation: bool = True
    ki_v_per_s: float = 2.0
    ki_omega_per_s: float = 40.0  # tuned on the plant (mu 0.3..0.9): stable up to 80
    integral_v_max_m_s: float = 0.3
    integral_omega_max_rad_s: float = 1.5
    command_timeout_ns: int = 200_000_000


class WheelCommand(NamedTuple):
    """Wheel speed setpoints [rad/s] fl, fr, rl, rr and the base twist they realise."""

    wheel_rad_s: tuple[float, float, float, float]
    v_cmd_m_s: float  # rate-limited reference (feed-forward)
    omega_cmd_rad_s: float
    v_integral_m_s: float  # slip-compensation terms added to the feed-forward
    omega_integral_rad_s: float
    saturated: bool


def diff_drive_wheel_speeds(
    v_m_s: float, omega_rad_s: float, wheel_radius_m: float, track_width_m: float
) -> tuple[float, float]:
    """(left, right) wheel speeds [rad/s] of a differential drive for a base twist."""
    half = 0.5 * track_width_m * omega_rad_s
    return (v_m_s - half) / wheel_radius_m, (v_m_s + half) / wheel_radius_m


def _finite(x: float) -> float:
    return x if math.isfinite(x) else 0.0


def _step_toward(x: float, target: float, max_step: float) -> float:
    d = target - x
    if d > max_step:
        return x + max_step
    if d < -max_step:
        return x - max_step
    return target


def _back(age_cycles: int) -> int:
    """Index into the desired-twist history of the cycle before a sample ``age_cycles`` old."""
    return -1 - min(max(age_cycles, 0), MEASUREMENT_AGE_MAX_CYCLES - 1)


def _clip(x: float, limit: float) -> float:
    return -limit if x < -limit else (limit if x > limit else x)


class BaseController:
    """Differential-drive feed-forward + integral slip compensation, rate and speed limits."""

    def __init__(self, description: RobotDescription, config: BaseControlConfig) -> None:
        self.config = config
        self.wheel_radius_m = description.wheel_radius_m
        self.track_width_m = description.track_width_m
        self.wheel_limit_rad_s = description.wheel_velocity_limit_rad_s
        self.reset()

    def reset(self) -> None:
        """Forget the rate-limiter state and the integrators (base assumed at rest)."""
        self.v_cmd_m_s = 0.0
        self.omega_cmd_rad_s = 0.0
        self.v_integral_m_s = 0.0
        self.omega_integral_rad_s = 0.0
        # desired (v, omega) of the last cycles, newest last (at rest before the first)
        self._desired: deque[tuple[float, float]] = deque(
            [(0.0, 0.0)] * MEASUREMENT_AGE_MAX_CYCLES, maxlen=MEASUREMENT_AGE_MAX_CYCLES
        )

    def update(
        self,
        dt_s: float,
        v_ref_m_s: float,
        omega_ref_rad_s: float,
        ref_age_ns: int,
        v_meas_m_s: float,
        omega_meas_rad_s: float,
        *,
        stopping: bool = False,
        v_meas_age_cycles: int | None = None,
        omega_meas_age_cycles: int | None = None,
    ) -> WheelCommand:
        """Wheel speeds for the references; ``stopping`` (safe state) ramps to zero faster.

        Measurements are base_link forward speed [m/s] and yaw rate [rad/s]; NaN counts as
        "no measurement" (no integration this cycle). ``*_age_cycles``: control cycles since
        the measurement was sampled (compared with the desired twist of the cycle before
        that, see module docstring); None compares with this cycle's desired twist.
        """
        c = self.config
        if stopping or ref_age_ns > c.command_timeout_ns:
            v_ref_m_s = omega_ref_rad_s = 0.0
        v_ref = _clip(_finite(v_ref_m_s), c.v_max_m_s)
        w_ref = _clip(_finite(omega_ref_rad_s), c.omega_max_rad_s)
        dt = dt_s if math.isfinite(dt_s) and dt_s > 0.0 else 0.0
        a = c.stop_decel_m_s2 if stopping else c.accel_max_m_s2
        alpha = c.stop_alpha_rad_s2 if stopping else c.alpha_max_rad_s2
        self.v_cmd_m_s = _step_toward(self.v_cmd_m_s, v_ref, a * dt)
        self.omega_cmd_rad_s = _step_toward(self.omega_cmd_rad_s, w_ref, alpha * dt)
        v, w = self.v_cmd_m_s, self.omega_cmd_rad_s
        history = self._desired
        v_then = v if v_meas_age_cycles is None else history[_back(v_meas_age_cycles)][0]
        w_then = w if omega_meas_age_cycles is None else history[_back(omega_meas_age_cycles)][1]
        history.append((v, w))  # deque(maxlen): the oldest falls out
        moving = v != 0.0 or w != 0.0
        if not (c.slip_compensation and moving):
            self.v_integral_m_s = self.omega_integral_rad_s = 0.0
        left, right = diff_drive_wheel_speeds(
            v + self.v_integral_m_s,
            w + self.omega_integral_rad_s,
            self.wheel_radius_m,
            self.track_width_m,
        )
        peak = max(abs(left), abs(right))
        saturated = peak > self.wheel_limit_rad_s
        if saturated:
            scale = self.wheel_limit_rad_s / peak
            left *= scale
            right *= scale
        if c.slip_compensation and moving and not saturated:
            if math.isfinite(v_meas_m_s):
                self.v_integral_m_s = _clip(
                    self.v_integral_m_s + c.ki_v_per_s * (v_then - v_meas_m_s) * dt,
                    c.integral_v_max_m_s,
                )
            if math.isfinite(omega_meas_rad_s):
                self.omega_integral_rad_s = _clip(
                    self.omega_integral_rad_s + c.ki_omega_per_s * (w_then - omega_meas_rad_s) * dt,
                    c.integral_omega_max_rad_s,
                )
        lim = self.wheel_limit_rad_s
        left, right = _clip(_finite(left), lim), _clip(_finite(right), lim)
        return WheelCommand(
            (left, right, left, right),
            v,
            w,
            self.v_integral_m_s,
            self.omega_integral_rad_s,
            saturated,
        )
