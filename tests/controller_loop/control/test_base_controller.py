"""Base controller: diff-drive model, limits, slip integral against a slipping reference model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller_loop.control.base import (
    BaseControlConfig,
    BaseController,
    diff_drive_wheel_speeds,
)
from waco_tools.robot.description import RobotDescription, load_description

DT = 0.002


@pytest.fixture
def desc() -> RobotDescription:
    return load_description()


def test_diff_drive_model_is_the_analytic_one(desc: RobotDescription) -> None:
    r, b = desc.wheel_radius_m, desc.track_width_m
    assert diff_drive_wheel_speeds(0.33, 0.0, r, b) == pytest.approx((2.0, 2.0))
    left, right = diff_drive_wheel_speeds(0.0, 0.5, r, b)
    assert left == pytest.approx(-0.5 * b * 0.5 / r) and right == pytest.approx(-left)
    # forward kinematics of the result gives the twist back
    left, right = diff_drive_wheel_speeds(0.2, -0.3, r, b)
    assert r * (left + right) / 2 == pytest.approx(0.2)
    assert r * (right - left) / b == pytest.approx(-0.3)


def test_rate_limit_then_steady_speed(desc: RobotDescription) -> None:
    cfg = BaseControlConfig(slip_compensation=False)
    ctl = BaseController(desc, cfg)
    for k in range(1, 301):
        cmd = ctl.update(DT, 0.3, 0.0, 0, math.nan, math.nan)
        assert cmd.v_cmd_m_s == pytest.approx(min(0.3, cfg.accel_max_m_s2 * DT * k))
    r = desc.wheel_radius_m
    assert cmd.wheel_rad_s == pytest.approx((0.3 / r,) * 4)


def test_speed_limits_keep_the_curvature(desc: RobotDescription) -> None:
    cfg = BaseControlConfig(v_max_m_s=3.0, accel_max_m_s2=1e6, alpha_max_rad_s2=1e6)
    ctl = BaseController(desc, cfg)
    cmd = ctl.update(DT, 50.0, 30.0, 0, math.nan, math.nan)  # far beyond every limit
    assert cmd.v_cmd_m_s == 3.0 and cmd.omega_cmd_rad_s == 1.5  # config v_max, omega_max
    r, b = desc.wheel_radius_m, desc.track_width_m
    left, right = diff_drive_wheel_speeds(3.0, 1.5, r, b)
    assert max(abs(left), abs(right)) > desc.wheel_velocity_limit_rad_s
    assert cmd.saturated
    assert max(map(abs, cmd.wheel_rad_s)) == pytest.approx(desc.wheel_velocity_limit_rad_s)
    assert cmd.wheel_rad_s[0] / cmd.wheel_rad_s[1] == pytest.approx(left / right)


def test_command_timeout_and_safe_stop_ramp_to_zero(desc: RobotDescription) -> None:
    cfg = BaseControlConfig(slip_compensation=False, accel_max_m_s2=1e6)
    ctl = BaseController(desc, cfg)
    ctl.update(DT, 0.5, 0.0, 0, math.nan, math.nan)
    assert ctl.v_cmd_m_s == 0.5
    cmd = ctl.update(DT, 0.5, 0.0, cfg.command_timeout_ns + 1, math.nan, math.nan)
    assert cmd.v_cmd_m_s == 0.0  # stale reference: target zero (accel limit huge here)
    ctl.update(DT, 0.5, 0.0, 0, math.nan, math.nan)
    cmd = ctl.update(DT, 0.5, 0.0, 0, math.nan, math.nan, stopping=True)
    assert cmd.v_cmd_m_s == pytest.approx(0.5 - cfg.stop_decel_m_s2 * DT)


def _closed_loop(
    desc: RobotDescription, compensate: bool, slip: float = 0.4, seconds: float = 3.0
) -> tuple[float, BaseController]:
    """A skid-steer reference model: the base turns at (1 - slip) of the diff-drive yaw rate
    of its wheels, with a 50 ms lag; the gyro measures that rate."""
    ctl = BaseController(desc, BaseControlConfig(slip_compensation=compensate))
    r, b = desc.wheel_radius_m, desc.track_width_m
    omega = 0.0
    for _ in range(round(seconds / DT)):
        cmd = ctl.update(DT, 0.0, 0.5, 0, 0.0, omega)
        fl, fr, _, _ = cmd.wheel_rad_s
        target = (1.0 - slip) * r * (fr - fl) / b
        omega += (target - omega) * DT / 0.05
    return omega, ctl


def test_slip_integral_removes_the_steady_yaw_rate_error(desc: RobotDescription) -> None:
    omega_off, ctl_off = _closed_loop(desc, compensate=False)
    omega_on, ctl_on = _closed_loop(desc, compensate=True)
    assert omega_off == pytest.approx(0.6 * 0.5, rel=1e-3)  # the slip model's 40 % loss
    assert omega_on == pytest.approx(0.5, abs=0.005)
    # the integral supplies exactly the missing wheel differential: 0.5 / 0.6 - 0.5
    assert ctl_on.omega_integral_rad_s == pytest.approx(0.5 / 0.6 - 0.5, rel=0.02)
    assert ctl_off.omega_integral_rad_s == 0.0


def test_integrators_reset_when_stopped_and_clamped(desc: RobotDescription) -> None:
    cfg = BaseControlConfig(integral_omega_max_rad_s=0.2)
    ctl = BaseController(desc, cfg)
    for _ in range(2000):  # the base never turns: the integral winds up to its limit
        ctl.update(DT, 0.0, 0.5, 0, 0.0, 0.0)
    assert ctl.omega_integral_rad_s == pytest.approx(0.2)
    for _ in range(1000):
        cmd = ctl.update(DT, 0.0, 0.0, 0, 0.0, 0.0)
    assert ctl.omega_integral_rad_s == 0.0 and cmd.wheel_rad_s == (0.0, 0.0, 0.0, 0.0)


def test_outputs_finite_and_within_limits_for_any_input(desc: RobotDescription) -> None:
    rng = np.random.default_rng(0)
    ctl = BaseController(desc, BaseControlConfig(ki_omega_per_s=200.0))
    specials = [math.nan, math.inf, -math.inf, 1e300, -1e300]
    lim = desc.wheel_velocity_limit_rad_s
    for _ in range(3000):
        vals = [rng.choice(specials) if rng.random() < 0.2 else rng.normal(0, 3) for _ in range(4)]
        dt = DT if rng.random() > 0.05 else rng.choice([math.nan, -1.0, 0.0])
        cmd = ctl.update(dt, vals[0], vals[1], int(rng.integers(0, 10**9)), vals[2], vals[3])
        w = np.array(cmd.wheel_rad_s)
        assert np.all(np.isfinite(w)) and np.all(np.abs(w) <= lim)


def test_delayed_measurements_are_compared_with_the_desired_twist_of_their_time(
    desc: RobotDescription,
) -> None:
    """A base that tracks perfectly, seen through wheel feedback sampled every 5th cycle (the
    desired twist of the cycle before the sample): with the sample's age the integrals stay
    at zero through the ramps; compared with the current desired twist they wind up."""

    def run(with_age: bool) -> tuple[float, float]:
        ctl = BaseController(desc, BaseControlConfig())
        desired: list[tuple[float, float]] = [(0.0, 0.0)]  # what the base realised per cycle
        sample, sample_cycle = (0.0, 0.0), 0
        worst_v = worst_w = 0.0
        for k in range(1, 1501):  # ramps up to 0.4 m/s and 0.5 rad/s, then steady
            if k % 5 == 0:
                sample, sample_cycle = desired[k - 1], k  # sampled on this cycle's SYNC
            age = k - sample_cycle
            cmd = ctl.update(
                DT, 0.4, 0.5, 0, sample[0], sample[1],
                v_meas_age_cycles=age if with_age else None,
                omega_meas_age_cycles=age if with_age else None,
            )  # fmt: skip
            desired.append((cmd.v_cmd_m_s, cmd.omega_cmd_rad_s))
            worst_v = max(worst_v, abs(cmd.v_integral_m_s))
            worst_w = max(worst_w, abs(cmd.omega_integral_rad_s))
        return worst_v, worst_w

    assert run(with_age=True) == (0.0, 0.0)
    v_lag, w_lag = run(with_age=False)
    assert v_lag > 1e-3 and w_lag > 1e-2
