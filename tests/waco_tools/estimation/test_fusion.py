"""Fixed-lag smoother fusion on synthetic driving (see fusion_synth.py for the generator).

Figures asserted here (2 cores, deterministic seeds):
- IMU alone, standing still, biased MTi-100 class IMU: drift = 1/2 R b_a t^2 + R (b_g x f) t^3/6
  within 2 % + 1 mm without noise, within 3 sigma of the noise-driven spread with it;
- IMU alone while driving: identical (< 1 mm over 20 s) to an independent strapdown
  integration with scipy rotations, while the error to the truth grows past 1 m;
- ICP 10 Hz (5 cm, 0.5 deg) + IMU + wheels: RMS position error < 2 cm after 3 s
  (measured 1.3-1.7 cm over seeds), max < 4 cm;
- late poses (150 ms): all used; noise-free late poses give < 1 mm RMS;
- forward-propagated output at IMU rate: |p_i+1 - p_i - v_i dt| < 1 cm.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import gtsam
import numpy as np
import pytest
from fusion_synth import (
    ACCEL_DENSITY,
    ACCEL_WALK,
    GYRO_DENSITY,
    GYRO_WALK,
    NS,
    T_BASE_IMU,
    TRACK_WIDTH_M,
    WHEEL_RADIUS_M,
    Drive,
    G,
    Run,
    Streams,
    make_streams,
    position_errors,
    run,
)
from scipy.spatial.transform import Rotation

from waco_tools.errors import LocalizationError
from waco_tools.estimation import (
    Fusion,
    FusionConfig,
    FusionMode,
    PoseUpdate,
)
from waco_tools.estimation.fusion import hold_constant_velocity
from waco_tools.geometry import make_T, planar_T

DRIVE = Drive(((1.0, False), (8.0, True), (2.0, False), (8.0, True), (1.0, False)))
SETTLE_S = 3.0


def make_fusion(**overrides: object) -> Fusion:
    return Fusion(
        FusionConfig(**overrides),  # type: ignore[arg-type]
        T_base_imu=T_BASE_IMU,
        wheel_radius_m=WHEEL_RADIUS_M,
        track_width_m=TRACK_WIDTH_M,
    )


def T0(drive: Drive = DRIVE) -> np.ndarray:
    return drive.T_map_base(0.0)[0]


def rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(e**2)))


def settled(r: Run, e: np.ndarray) -> np.ndarray:
    return e[r.stamp_ns / NS > SETTLE_S]


@pytest.fixture(scope="module")
def streams() -> Streams:
    return make_streams(DRIVE, seed=1)


@pytest.fixture(scope="module")
def full_run(streams: Streams) -> tuple[Fusion, Run]:
    f = make_fusion()
    return f, run(f, streams, init_T=T0())


# ---------------------------------------------------------------------------- config


def test_config_from_imu_spec_converts_datasheet_units() -> None:
    from waco_tools.scenario.schema import ImuSpec

    spec = ImuSpec()  # MTi-100 class defaults
    cfg = FusionConfig.from_imu_spec(spec, lag_s=3.0)
    assert cfg.gyro_noise_density_rad_s_sqrt_hz == pytest.approx(0.01 * math.pi / 180.0)
    assert cfg.accel_noise_density_m_s2_sqrt_hz == pytest.approx(60e-6 * 9.80665)
    assert cfg.gyro_bias_random_walk_rad_s2_sqrt_hz == pytest.approx(0.0004 * math.pi / 180)
    assert cfg.accel_bias_random_walk_m_s3_sqrt_hz == pytest.approx(2e-4)
    assert cfg.imu_gap_limit_s == pytest.approx(10.0 / 200.0)
    assert cfg.lag_s == 3.0
    zero_walk = ImuSpec(accel_bias_random_walk_m_s3_sqrt_hz=0.0)
    assert FusionConfig.from_imu_spec(zero_walk).accel_bias_random_walk_m_s3_sqrt_hz > 0.0
    with pytest.raises(LocalizationError, match="zero noise density"):
        FusionConfig.from_imu_spec(ImuSpec(gyro_noise_density_deg_s_sqrt_hz=0.0))


def test_config_is_strict() -> None:
    from pydantic import ValidationError

    with pytest.raises(ValidationError):
        FusionConfig(lag_seconds=2.0)  # type: ignore[call-arg]
    with pytest.raises(ValidationError):
        FusionConfig(lag_s="2")  # type: ignore[arg-type]
    with pytest.raises(ValidationError):
        FusionConfig(pose_robust_kernel="tukey")  # type: ignore[arg-type]
    with pytest.raises(LocalizationError, match="two keyframe periods"):
        make_fusion(lag_s=0.15)


# ---------------------------------------------------------------------------- IMU alone


def _stationary_drift(st: Streams, drive: Drive) -> tuple[np.ndarray, np.ndarray]:
    f = make_fusion()
    r = run(f, st, init_T=T0(drive), use_wheel=False, use_pose=False)
    err = r.T_map_base[:, :3, 3] - drive.truth(r.stamp_ns / NS)["pos"]
    return r.stamp_ns / NS, err


def test_imu_alone_drifts_as_the_bias_predicts() -> None:
    """Level IMU at rest, zero bias assumed: first-order drift from the true biases."""
    drive = Drive(((10.0, False),))
    bg = np.array((2e-4, -1.5e-4, 3e-4))
    ba = np.array((0.01, -0.008, 0.005))
    R_map_imu = T0(drive)[:3, :3] @ T_BASE_IMU[:3, :3]
    f_imu = R_map_imu.T @ np.array([0.0, 0.0, G])  # specific force at rest

    def predicted(t: float) -> np.ndarray:
        return R_map_imu @ (0.5 * ba * t**2 + np.cross(bg, f_imu) * t**3 / 6.0)

    clean = make_streams(drive, seed=3, imu_noise=False, bias_walk=False)
    t, err = _stationary_drift(clean, drive)
    for T in (2.0, 4.0, 6.0, 8.0, 10.0):
        i = int(np.searchsorted(t, T))
        p = predicted(T)
        assert np.linalg.norm(err[i] - p) < 0.02 * np.linalg.norm(p) + 1e-3, T
    e4 = np.linalg.norm(err[np.searchsorted(t, 4.0)])
    e8 = np.linalg.norm(err[np.searchsorted(t, 8.0)])
    assert e8 / e4 > 4.0  # at least quadratic growth

    noisy = make_streams(drive, seed=3)
    t, err = _stationary_drift(noisy, drive)
    for T in (2.0, 5.0, 10.0):
        i = int(np.searchsorted(t, T))
        # per-axis 1-sigma of the noise-driven part: accel white noise, gyro white noise
        # through gravity, and the two bias random walks
        sigma = math.sqrt(
            (ACCEL_DENSITY**2) * T**3 / 3.0
            + (G * GYRO_DENSITY) ** 2 * T**5 / 20.0
            + (ACCEL_WALK**2) * T**5 / 20.0
            + (G * GYRO_WALK) ** 2 * T**7 / 252.0
        )
        assert np.linalg.norm(err[i] - predicted(T)) < 3.0 * math.sqrt(3.0) * sigma, T


def test_imu_alone_matches_an_independent_strapdown_integration(streams: Streams) -> None:
    f = make_fusion()
    r = run(f, streams, init_T=T0(), use_wheel=False, use_pose=False)
    # reference: strapdown of the IMU frame with scipy rotations, same sample convention
    T_map_imu = T0() @ T_BASE_IMU
    R = Rotation.from_matrix(T_map_imu[:3, :3])
    p = T_map_imu[:3, 3].copy()
    v = np.zeros(3)
    gravity = np.array([0.0, 0.0, -G])
    prev_ns = 0
    ref = np.empty((len(streams.imu_ns), 3))
    r_imu_base = T_BASE_IMU[:3, :3].T @ T_BASE_IMU[:3, 3]  # base origin seen from the IMU
    for k, s in enumerate(streams.imu_ns):
        dt = (int(s) - prev_ns) / NS
        prev_ns = int(s)
        a = R.apply(streams.accel[k]) + gravity
        p = p + v * dt + 0.5 * a * dt * dt
        v = v + a * dt
        R = R * Rotation.from_rotvec(streams.gyro[k] * dt)
        ref[k] = p - R.apply(r_imu_base)
    diff = np.linalg.norm(r.T_map_base[:, :3, 3] - ref, axis=1)
    assert diff.max() < 1e-3
    assert position_errors(DRIVE, r)[-1] > 1.0  # and it really drifts
    assert f.diagnostics().resets == 0


# ---------------------------------------------------------------------------- with ICP


def test_icp_at_10hz_keeps_the_error_bounded(full_run: tuple[Fusion, Run]) -> None:
    f, r = full_run
    e = settled(r, position_errors(DRIVE, r))
    assert rms(e) < 0.02
    assert e.max() < 0.04
    d = f.diagnostics()
    assert d.poses_used == d.poses_received == len(r.updates)
    assert d.poses_rejected == 0 and d.resets == 0
    assert d.standstill_factors > 0 and d.wheel_factors > d.standstill_factors
    assert d.mode is FusionMode.NOMINAL
    json.dumps(d.as_dict())  # summaries are JSON-ready


def test_icp_accuracy_holds_over_seeds() -> None:
    for seed in (2, 3):
        drive = replace(DRIVE, origin_m=(-20.0, 40.0))
        st = make_streams(drive, seed=seed)
        r = run(make_fusion(), st, init_T=T0(drive))
        assert rms(settled(r, position_errors(drive, r))) < 0.02, seed


def test_batch_smoother_agrees_with_incremental(streams: Streams, full_run) -> None:
    _, r_inc = full_run
    r_batch = run(make_fusion(smoother="batch"), streams, init_T=T0())
    d = np.linalg.norm(r_inc.T_map_base[:, :3, 3] - r_batch.T_map_base[:, :3, 3], axis=1)
    assert np.percentile(d, 95) < 3e-3


def test_late_poses_are_used_with_latency_compensation() -> None:
    exact = make_streams(DRIVE, seed=1, pose_sigma_pos_m=1e-9, pose_sigma_rot_rad=1e-9)
    f = make_fusion()
    r = run(f, exact, init_T=T0(), pose_latency_ns=150_000_000)
    d = f.diagnostics()
    assert d.poses_used == len(exact.pose_ns) and d.poses_too_old == 0
    # at 0.5 m/s, fusing a 150 ms old pose as if current would be ~7 cm off
    assert rms(position_errors(DRIVE, r)) < 1e-3


def test_late_noisy_poses_keep_the_accuracy(streams: Streams) -> None:
    f = make_fusion()
    r = run(f, streams, init_T=T0(), pose_latency_ns=150_000_000)
    assert rms(settled(r, position_errors(DRIVE, r))) < 0.02
    assert f.diagnostics().poses_used == len(streams.pose_ns)


def test_outlier_pose_is_rejected_by_the_gate(streams: Streams) -> None:
    i = 60  # 6.0 s, while driving
    bad = {i: streams.pose_T[i] @ make_T(np.eye(3), (1.0, 0.0, 0.0))}
    f = make_fusion()
    r = run(f, streams, init_T=T0(), pose_override=bad)
    d = f.diagnostics()
    assert d.poses_rejected == 1 and d.poses_used == len(streams.pose_ns) - 1
    t = r.stamp_ns / NS
    after = (t > streams.pose_ns[i] / NS) & (t < streams.pose_ns[i] / NS + 2.0)
    assert position_errors(DRIVE, r)[after].max() < 0.03


def test_outlier_pose_is_downweighted_by_the_robust_kernel(streams: Streams) -> None:
    i = 60
    bad = {i: streams.pose_T[i] @ make_T(np.eye(3), (1.0, 0.0, 0.0))}

    def worst(kernel: str) -> float:
        f = make_fusion(pose_gate_probability=None, pose_robust_kernel=kernel)
        r = run(f, streams, init_T=T0(), pose_override=bad)
        assert f.diagnostics().poses_rejected == 0
        t = r.stamp_ns / NS
        after = (t > streams.pose_ns[i] / NS) & (t < streams.pose_ns[i] / NS + 2.0)
        return float(position_errors(DRIVE, r)[after].max())

    cauchy, plain = worst("cauchy"), worst("none")
    assert cauchy < 0.04
    assert plain > 2.0 * cauchy  # without the kernel the 1 m outlier pulls the estimate


# ---------------------------------------------------------------------------- standstill


def test_standstill_with_wheels_keeps_the_estimate_still() -> None:
    drive = Drive(((12.0, False),))
    st = make_streams(drive, seed=2)
    f = make_fusion()
    r = run(f, st, init_T=T0(drive), use_pose=False)
    e = position_errors(drive, r)
    assert e.max() < 2e-3
    assert np.linalg.norm(r.velocity_m_s[-1]) < 0.01
    # the same biased IMU without the zero-motion constraint drifts away
    r_imu = run(make_fusion(), st, init_T=T0(drive), use_pose=False, use_wheel=False)
    assert position_errors(drive, r_imu)[-1] > 0.3


def test_standstill_with_noisy_icp_stays_still() -> None:
    """During a 4 s stop the zero-motion constraint holds the estimate: it only moves as the
    average of the noisy (5 cm) ICP poses improves, half as much as without standstill
    detection (the loose moving-wheel constraint at zero speed) and far less than without
    wheels."""
    drive = Drive(((1.0, False), (8.0, True), (4.0, False), (6.0, True), (1.0, False)))
    st = make_streams(drive, seed=1)

    def stop_motion(**kw: object) -> tuple[float, float]:
        use_wheel = bool(kw.pop("use_wheel", True))
        r = run(make_fusion(**kw), st, init_T=T0(drive), use_wheel=use_wheel)
        t = r.stamp_ns / NS
        p = r.T_map_base[(t > 9.2) & (t < 12.8), :3, 3]
        path = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
        return float(np.linalg.norm(p - p.mean(axis=0), axis=1).max()), path

    spread, path = stop_motion()
    _, path_moving_model = stop_motion(standstill_wheel_speed_rad_s=0.0)
    _, path_no_wheel = stop_motion(use_wheel=False)
    assert spread < 0.01
    assert path < 0.6 * path_moving_model
    assert path < 0.3 * path_no_wheel


# ---------------------------------------------------------------------------- output


def test_forward_propagated_output_is_continuous(full_run: tuple[Fusion, Run]) -> None:
    _, r = full_run
    p = r.T_map_base[:, :3, 3]
    dt = np.diff(r.stamp_ns) / NS
    jump = np.linalg.norm(p[1:] - p[:-1] - r.velocity_m_s[:-1] * dt[:, None], axis=1)
    assert jump[r.stamp_ns[1:] / NS > SETTLE_S].max() < 0.01
    R = r.T_map_base[:, :3, :3]
    dang = np.linalg.norm(
        Rotation.from_matrix(R[:-1].transpose(0, 2, 1) @ R[1:]).as_rotvec(), axis=1
    )
    assert dang.max() < 0.01  # rad between samples (yaw rate <= 0.6 rad/s, dt 5 ms)


def test_poses_at_several_stamps_equal_one_estimate_each(full_run: tuple[Fusion, Run]) -> None:
    """One integration across the stamps (deskewing's three poses a sweep) gives the poses
    of separate estimates: older stamps from their keyframes, newer ones held past the IMU."""
    f, r = full_run
    last_ns = int(r.stamp_ns[-1])  # the last IMU sample
    stamps = [last_ns - 260_000_000 + k * 30_000_000 for k in range(9)] + [last_ns + 4_000_000]
    T = f.poses_at(stamps)
    for t, T_t in zip(stamps, T, strict=True):
        assert np.allclose(T_t, f.estimate(t).T_map_base, atol=1e-9, rtol=0.0)
    with pytest.raises(LocalizationError, match="stamps must increase"):
        f.poses_at([stamps[1], stamps[0]])
    with pytest.raises(LocalizationError, match="older than the smoothing window"):
        f.poses_at([0, stamps[0]])


def test_same_input_same_output(streams: Streams, full_run) -> None:
    f1, r1 = full_run
    f2 = make_fusion()
    r2 = run(f2, streams, init_T=T0())
    assert np.array_equal(r1.T_map_base, r2.T_map_base)
    assert np.array_equal(r1.velocity_m_s, r2.velocity_m_s)
    d1, d2 = f1.diagnostics().as_dict(), f2.diagnostics().as_dict()
    for k in ("update_ms_median", "update_ms_p95", "update_ms_max"):
        d1.pop(k), d2.pop(k)
    assert d1 == d2


def test_covariance_is_consistent(streams: Streams) -> None:
    """Mean NEES of the position over the drive is near its dimension (3)."""
    f = make_fusion()
    f.initialize(0, T0())
    events = sorted(
        [(int(s), 0, i) for i, s in enumerate(streams.wheel_ns)]
        + [(int(s), 1, i) for i, s in enumerate(streams.imu_ns)]
        + [(int(s), 2, i) for i, s in enumerate(streams.pose_ns)]
    )
    nees = []
    for _, kind, i in events:
        if kind == 0:
            f.add_wheel_odometry(int(streams.wheel_ns[i]), streams.wheel_rad[i])
        elif kind == 2:
            f.add_pose(int(streams.pose_ns[i]), streams.pose_T[i], streams.pose_cov)
        else:
            s = int(streams.imu_ns[i])
            f.add_imu(s, streams.gyro[i], streams.accel[i])
            if i % 40 == 7 and s > SETTLE_S * NS:
                est = f.estimate(s, with_covariance=True)
                P = est.covariance6
                assert P is not None
                np.linalg.cholesky(P)
                xi = gtsam.Pose3(est.T_map_base).localCoordinates(
                    gtsam.Pose3(DRIVE.T_map_base(s / NS)[0])
                )
                nees.append(xi[3:] @ np.linalg.solve(P[3:, 3:], xi[3:]))
    assert 0.5 < float(np.mean(nees)) < 6.0


# ---------------------------------------------------------------------------- failures


def test_induced_solver_failure_resets_and_is_reported(streams: Streams) -> None:
    # no priors on V0/B0, no wheels (whose standstill would pin them) and a Cholesky
    # solver: the first IMU keyframe leaves V0 and B0 indeterminate
    f = make_fusion(start_priors=False, factorization="cholesky")
    r = run(f, streams, init_T=T0(), use_wheel=False)
    d = f.diagnostics()
    assert d.resets >= 1
    assert d.reset_reasons.get("indeterminate_system", 0) == d.resets
    assert d.last_reset is not None and "indeterminate_system" in d.last_reset
    assert d.mode is FusionMode.NOMINAL  # poses accepted since
    assert rms(settled(r, position_errors(DRIVE, r))) < 0.04  # ICP + IMU only


def test_imu_gap_resets_degrades_and_recovers(streams: Streams) -> None:
    t_imu = streams.imu_ns / NS
    keep = ~((t_imu > 6.0) & (t_imu < 6.5))
    f = make_fusion()
    modes: list[FusionMode] = []
    orig = f.add_imu

    def add_imu(stamp_ns: int, gyro: np.ndarray, accel: np.ndarray) -> None:
        orig(stamp_ns, gyro, accel)
        modes.append(f.estimate(stamp_ns).mode)

    f.add_imu = add_imu  # type: ignore[method-assign]
    r = run(f, streams, init_T=T0(), imu_keep=keep)
    d = f.diagnostics()
    assert d.imu_gaps == 1 and d.reset_reasons == {"imu_gap": 1}
    assert FusionMode.DEGRADED in modes and modes[-1] is FusionMode.NOMINAL
    t = r.stamp_ns / NS
    assert position_errors(DRIVE, r)[t > 6.5].max() < 0.04


@pytest.mark.parametrize("yaw_rate", [0.0, 0.8, -1.5])
def test_the_gap_hold_drives_an_arc_at_constant_body_velocity(yaw_rate: float) -> None:
    v, dt, yaw0 = 0.6, 0.4, 0.3  # m/s forward, s, rad
    R0 = gtsam.Rot3.Yaw(yaw0)
    nav = gtsam.NavState(R0, np.array([1.0, 2.0, 0.2]), R0.rotate(np.array([v, 0.0, 0.0])))
    out = hold_constant_velocity(nav, np.array([0.0, 0.0, yaw_rate]), dt)
    yaw1 = yaw0 + yaw_rate * dt
    assert out.attitude().yaw() == pytest.approx(yaw1, abs=1e-12)
    np.testing.assert_allclose(out.velocity(), [v * math.cos(yaw1), v * math.sin(yaw1), 0.0])
    if yaw_rate == 0.0:
        chord = np.array([v * dt * math.cos(yaw0), v * dt * math.sin(yaw0), 0.0])
    else:  # the exact arc
        r = v / yaw_rate
        chord = r * np.array([math.sin(yaw1) - math.sin(yaw0), math.cos(yaw0) - math.cos(yaw1), 0])
    moved = out.position() - np.array([1.0, 2.0, 0.2])
    np.testing.assert_allclose(moved, chord, atol=1e-12)


def test_wrong_start_relocalizes_on_consistent_poses(streams: Streams) -> None:
    wrong = T0() @ planar_T(1.0, 0.0, 0.0)
    f = make_fusion(initial_pose_sigma_pos_m=0.01)
    r = run(f, streams, init_T=wrong)
    d = f.diagnostics()
    assert d.reset_reasons.get("relocalize") == 1
    assert d.poses_rejected == f.config.pose_max_consecutive_rejections
    t = r.stamp_ns / NS
    assert position_errors(DRIVE, r)[t > 5.0].max() < 0.04


def test_first_pose_initializes_and_buffered_imu_is_replayed(streams: Streams) -> None:
    f = make_fusion()
    r = run(f, streams, pose_latency_ns=150_000_000)  # no initialize(): the first pose does
    assert r.updates[0] is PoseUpdate.INITIALIZED
    assert f.diagnostics().poses_used == len(streams.pose_ns)
    assert rms(settled(r, position_errors(DRIVE, r))) < 0.02


def test_time_order_and_input_errors(streams: Streams) -> None:
    f = make_fusion()
    with pytest.raises(LocalizationError, match="not initialised"):
        f.estimate(0)
    f.initialize(0, T0())
    f.add_imu(5_000_000, streams.gyro[0], streams.accel[0])
    with pytest.raises(LocalizationError, match="IMU sample at 5000000 ns is not after"):
        f.add_imu(5_000_000, streams.gyro[1], streams.accel[1])
    with pytest.raises(LocalizationError, match="gyro"):
        f.add_imu(6_000_000, [np.nan, 0.0, 0.0], streams.accel[1])
    f.add_wheel_odometry(10_000_000, np.zeros(4))
    with pytest.raises(LocalizationError, match="wheel sample"):
        f.add_wheel_odometry(9_000_000, np.zeros(4))
    with pytest.raises(LocalizationError, match="4 finite"):
        f.add_wheel_odometry(20_000_000, np.zeros(3))
    with pytest.raises(LocalizationError, match="positive definite"):
        f.add_pose(3_000_000, T0(), -np.eye(6))
    with pytest.raises(LocalizationError, match="rotation"):
        f.add_pose(3_000_000, np.diag([1.0, 2.0, 1.0, 1.0]), np.eye(6))
    # a pose newer than the IMU waits, then is used
    assert f.add_pose(8_000_000, T0(), streams.pose_cov) is PoseUpdate.PENDING
    assert f.diagnostics().poses_pending == 1
    f.add_imu(10_000_000, streams.gyro[1], streams.accel[1])
    d = f.diagnostics()
    assert d.poses_pending == 0 and d.poses_used == 1
    with pytest.raises(LocalizationError, match="pose at 7000000 ns is not after"):
        f.add_pose(7_000_000, T0(), streams.pose_cov)
    with pytest.raises(LocalizationError, match="past the last IMU sample"):
        f.estimate(10_000_000 + 200_000_000)
    f.estimate(10_000_000 + 50_000_000)  # short extrapolation is fine


def test_pose_older_than_the_window_is_dropped_and_counted(streams: Streams) -> None:
    f = make_fusion()
    f.initialize(0, T0())
    for k in range(600):  # 3 s of IMU
        f.add_imu(int(streams.imu_ns[k]), streams.gyro[k], streams.accel[k])
    assert f.add_pose(100_000_000, T0(), streams.pose_cov) is PoseUpdate.TOO_OLD
    assert f.diagnostics().poses_too_old == 1
    with pytest.raises(LocalizationError, match="older than the smoothing window"):
        f.estimate(100_000_000)
    est = f.estimate(int(streams.imu_ns[599]) - 500_000_000)  # inside the window
    assert np.all(np.isfinite(est.T_map_base))
