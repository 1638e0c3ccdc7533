"""Pure sensor models against analytic answers (no PyBullet)."""

from __future__ import annotations

import numpy as np
import pytest
from plant_fixtures import box_room, plane_residual_m
from scipy.spatial.transform import Rotation, Slerp

from controller_loop.errors import PlantError
from controller_loop.plant.plant import quat_matrix, quat_multiply, quat_rotate
from controller_loop.plant.sensors import (
    ArmEncoderModel,
    ImuModel,
    LaserHeadModel,
    LidarModel,
    TotalStationModel,
    WheelEncoderModel,
    imu_truth,
    spawn_sensor_rngs,
)
from waco_tools.model.mesh import BuildingModel
from waco_tools.model.raycast import RayCaster
from waco_tools.scenario.schema import (
    EncoderSpec,
    ImuSpec,
    LaserExtrinsic,
    LaserRangeSpec,
    LidarSpec,
    SensorHeadCalibration,
    TotalStationSpec,
)


@pytest.fixture(scope="module")
def room_caster() -> RayCaster:
    return RayCaster(box_room())


def test_quaternion_helpers_match_scipy() -> None:
    rng = np.random.default_rng(0)
    q = Rotation.random(20, random_state=1).as_quat()
    b = Rotation.random(random_state=2).as_quat()
    v = rng.normal(size=3)
    np.testing.assert_allclose(quat_rotate(q, v), Rotation.from_quat(q).apply(v), atol=1e-12)
    prod = (Rotation.from_quat(q) * Rotation.from_quat(b)).as_matrix()
    np.testing.assert_allclose(
        Rotation.from_quat(quat_multiply(q, b)).as_matrix(), prod, atol=1e-12
    )
    np.testing.assert_allclose(quat_matrix(q[3]), Rotation.from_quat(q[3]).as_matrix(), atol=1e-12)
    np.testing.assert_allclose(quat_matrix(q), Rotation.from_quat(q).as_matrix(), atol=1e-12)


def test_lidar_column_orientations_are_the_slerp_of_the_step_poses() -> None:
    """A sweep's 1 kHz poses turning at 2 rad/s, the quaternions' signs mixed: nlerp of the
    column orientations agrees with scipy's Slerp to 1e-9 rad."""
    lidar = LidarModel(LidarSpec(), np.random.default_rng(0))
    t = np.arange(0, lidar.period_ns + 1, 1_000_000)
    yaw = 2.0 * t * 1e-9
    rot = Rotation.from_euler("zyx", np.column_stack([yaw, 0.1 * np.sin(yaw), 0.05 + 0 * yaw]))
    q = rot.as_quat() * np.where(np.arange(len(t)) % 3 == 1, -1.0, 1.0)[:, None]
    p = np.column_stack([t * 1e-9, 0 * t, 0 * t + 0.5])
    pos, R = lidar.column_poses(0, t, p, q)
    t_fire = lidar.column_offset_ns.astype(float)
    expected = Slerp(t.astype(float), rot)(t_fire)
    angle = (expected.inv() * Rotation.from_matrix(R)).magnitude()
    assert R.shape == (lidar.n_columns, 3, 3) and angle.max() < 1e-9
    np.testing.assert_allclose(pos[:, 0], t_fire * 1e-9, atol=1e-12)


def test_sensor_rngs_are_deterministic_and_independent() -> None:
    a, b, c = spawn_sensor_rngs(5), spawn_sensor_rngs(5), spawn_sensor_rngs(6)
    xa = [g.standard_normal(4) for g in a]
    xb = [g.standard_normal(4) for g in b]
    xc = [g.standard_normal(4) for g in c]
    for u, v, w in zip(xa, xb, xc, strict=True):
        np.testing.assert_array_equal(u, v)
        assert not np.allclose(u, w)
    assert not np.allclose(xa[0], xa[1])  # streams differ between sensors


# ---------------------------------------------------------------------- LiDAR


def _static_poses(p: np.ndarray, period_ns: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.array([0, period_ns])
    return t, np.array([p, p]), np.array([[0.0, 0.0, 0.0, 1.0]] * 2)


def test_lidar_beam_pattern() -> None:
    m = LidarModel(LidarSpec(azimuth_step_deg=0.2), np.random.default_rng(0))
    assert m.n_columns == 1800 and m.n_rings == 16 and m.rays_per_sweep == 28800
    np.testing.assert_allclose(np.linalg.norm(m.directions_lidar, axis=1), 1.0)
    elev = np.rad2deg(np.arcsin(m.directions_lidar[: m.n_rings, 2]))
    np.testing.assert_allclose(elev, np.arange(-15.0, 16.0, 2.0), atol=1e-9)
    # clockwise seen from above: the second column is at -0.2 deg yaw
    d1 = m.directions_lidar[m.n_rings]
    assert np.rad2deg(np.arctan2(d1[1], d1[0])) == pytest.approx(-0.2)
    assert m.column_offset_ns[-1] == pytest.approx(1e8 * (1 - 1 / 1800))


def test_static_lidar_points_lie_on_the_room_walls(room_caster: RayCaster) -> None:
    sigma = 0.01
    m = LidarModel(LidarSpec(azimuth_step_deg=1.0, range_sigma_m=sigma), np.random.default_rng(1))
    p = np.array([0.5, 0.3, 0.8])
    scan = m.scan(0, *_static_poses(p, m.period_ns), room_caster)
    assert scan.xyz_m.dtype == np.float32 and scan.ring.dtype == np.uint16
    assert len(scan.xyz_m) == m.rays_per_sweep  # closed room: every beam returns
    r = plane_residual_m(scan.xyz_m.astype(float) + p)
    assert np.percentile(r, 50) < sigma
    assert r.max() < 5 * sigma
    # range noise: the spread of |p| - true range along each beam
    true = room_caster.cast(np.tile(p, (len(scan.xyz_m), 1)), scan.xyz_m.astype(float))
    err = np.linalg.norm(scan.xyz_m, axis=1) - true.distance_m
    assert np.std(err) == pytest.approx(sigma, rel=0.05)
    assert np.all((scan.t_s >= 0) & (scan.t_s < 0.1))


def test_lidar_range_limits(room_caster: RayCaster) -> None:
    spec = LidarSpec(azimuth_step_deg=2.0, range_sigma_m=0.0, min_range_m=1.0, max_range_m=3.0)
    m = LidarModel(spec, np.random.default_rng(0))
    scan = m.scan(0, *_static_poses(np.array([0.0, 0.0, 1.0]), m.period_ns), room_caster)
    rng_m = np.linalg.norm(scan.xyz_m, axis=1)
    assert 0 < len(rng_m) < m.rays_per_sweep
    assert rng_m.min() >= 1.0 and rng_m.max() <= 3.0


def test_lidar_motion_distorts_the_scan(room_caster: RayCaster) -> None:
    """Spinning the sensor at 1 rad/s: each point is taken from its own pose, so using the
    sweep-start pose for all points displaces late points, in proportion to their time."""
    m = LidarModel(LidarSpec(azimuth_step_deg=0.5, range_sigma_m=0.0), np.random.default_rng(0))
    omega = 1.0
    t_ns = np.arange(0, m.period_ns + 1, 1_000_000)
    yaw = omega * t_ns * 1e-9
    quats = Rotation.from_euler("z", yaw[:, None]).as_quat()
    p = np.tile([0.0, 1.0, 1.2], (len(t_ns), 1))
    scan = m.scan(0, t_ns, p, quats, room_caster)
    xyz = scan.xyz_m.astype(float)
    # with each point's own pose: exactly on the walls
    R_t = Rotation.from_euler("z", omega * scan.t_s.astype(float)[:, None])
    assert plane_residual_m(R_t.apply(xyz) + p[0]).max() < 1e-4
    # with the start pose: displaced by ~ omega * t * range sideways
    r0 = plane_residual_m(xyz + p[0])
    late, early = scan.t_s > 0.08, scan.t_s < 0.003
    assert r0[early].mean() < 0.01
    assert r0[late].mean() > 0.05
    # consistently: the displacement is a rotation by -omega t (points lag the spin)
    back = Rotation.from_euler("z", omega * scan.t_s[late].astype(float)[:, None]).apply(xyz[late])
    ang = np.arctan2(back[:, 1], back[:, 0]) - np.arctan2(xyz[late, 1], xyz[late, 0])
    ang = (ang + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(ang, omega * scan.t_s[late], atol=1e-4)


def test_lidar_needs_poses_covering_the_sweep(room_caster: RayCaster) -> None:
    m = LidarModel(LidarSpec(azimuth_step_deg=2.0), np.random.default_rng(0))
    t, p, q = _static_poses(np.zeros(3), m.period_ns // 2)
    with pytest.raises(PlantError, match="cover"):
        m.scan(0, t, p, q, room_caster)


# ---------------------------------------------------------------------- IMU


def _ends(v0: np.ndarray, v1: np.ndarray, g: np.ndarray) -> dict[str, object]:
    return {
        "v_map_imu_start_m_s": v0,
        "v_map_imu_end_m_s": v1,
        "period_s": 0.005,
        "gravity_map_m_s2": g,
    }


def test_imu_truth_at_rest_and_accelerating() -> None:
    g = np.array([0.0, 0.0, -9.81])
    omega, f = imu_truth(np.eye(3), np.zeros(3), **_ends(np.zeros(3), np.zeros(3), g))
    np.testing.assert_allclose(f, [0, 0, 9.81])
    np.testing.assert_allclose(omega, 0.0)
    # yawed by 90 deg, accelerating 1 m/s^2 along map x, turning at 0.5 rad/s about z
    R = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    omega, f = imu_truth(R, [0, 0, 0.5], **_ends(np.zeros(3), np.array([0.005, 0, 0]), g))
    np.testing.assert_allclose(f, [0.0, -1.0, 9.81], atol=1e-12)
    np.testing.assert_allclose(omega, [0, 0, 0.5], atol=1e-12)


def test_imu_white_noise_matches_the_densities() -> None:
    spec = ImuSpec(
        gyro_bias_random_walk_deg_s2_sqrt_hz=0.0, accel_bias_random_walk_m_s3_sqrt_hz=0.0
    )
    m = ImuModel(spec, np.random.default_rng(3))
    s = [m.measure(i, np.zeros(3), np.zeros(3)) for i in range(20000)]
    gyro = np.array([x.angular_velocity_rad_s for x in s])
    acc = np.array([x.linear_acceleration_m_s2 for x in s])
    bw = np.sqrt(spec.rate_hz / 2)
    np.testing.assert_allclose(gyro.std(axis=0), np.deg2rad(0.01) * bw, rtol=0.03)
    np.testing.assert_allclose(acc.std(axis=0), 60e-6 * 9.80665 * bw, rtol=0.03)
    np.testing.assert_allclose(gyro.mean(axis=0), 0.0, atol=5 * np.deg2rad(0.01) * bw / 141)


def test_imu_bias_walks_and_starts_at_its_initial_value() -> None:
    rw = 0.01
    spec = ImuSpec(
        gyro_noise_density_deg_s_sqrt_hz=0.0,
        accel_noise_density_ug_sqrt_hz=0.0,
        gyro_bias_random_walk_deg_s2_sqrt_hz=0.0,
        accel_bias_random_walk_m_s3_sqrt_hz=rw,
        accel_bias_initial_m_s2=(0.1, 0.0, 0.0),
        gyro_bias_initial_deg_s=(0.0, 0.0, 1.0),
    )
    n, runs = 100, 250
    finals = []
    for seed in range(runs):
        m = ImuModel(spec, np.random.default_rng(seed))
        first = m.measure(0, np.zeros(3), np.zeros(3))
        np.testing.assert_allclose(first.linear_acceleration_m_s2, [0.1, 0, 0])
        np.testing.assert_allclose(first.angular_velocity_rad_s, [0, 0, np.deg2rad(1.0)])
        for i in range(n - 1):
            last = m.measure(i, np.zeros(3), np.zeros(3))
        finals.append(last.linear_acceleration_m_s2 - [0.1, 0, 0])
    # after n-1 steps of dt = 5 ms: std = rw * sqrt((n - 1) dt)
    expected = rw * np.sqrt((n - 1) / spec.rate_hz)
    np.testing.assert_allclose(np.std(finals, axis=0), expected, rtol=0.15)


# ---------------------------------------------------------------------- encoders


def test_wheel_encoder_quantises_to_ticks() -> None:
    m = WheelEncoderModel(EncoderSpec(wheel_ticks_per_rev=1000))
    tick = 2 * np.pi / 1000
    angles = np.array([0.0, 2.5 * tick, -0.5 * tick, 123.456])
    r = m.read(7, angles, np.ones(4))
    np.testing.assert_array_equal(r.ticks[:3], [0, 2, -1])
    assert r.ticks.dtype == np.int64
    assert np.all((angles - r.position_rad >= 0) & (angles - r.position_rad < tick))
    assert r.stamp_ns == 7


def test_arm_encoder_adds_the_offset_and_quantises() -> None:
    off = np.array([0.01, -0.02, 0.0, 0.0, 0.0, 0.003])
    m = ArmEncoderModel(EncoderSpec(arm_resolution_rad=1e-3), off)
    q = np.array([1.0, 2.0, 3.0, 4.0004, 5.0, 6.0])
    r = m.read(0, q, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(r.position_rad, [1.01, 1.98, 3.0, 4.0, 5.0, 6.003], atol=1e-12)
    np.testing.assert_allclose(m.to_true(r.position_rad), q, atol=5e-4)


# ---------------------------------------------------------------------- lasers


def _wall_x(x_m: float) -> RayCaster:
    """A single large wall x = x_m facing -x."""
    v = np.array([[x_m, -10, -10], [x_m, 10, -10], [x_m, 10, 10], [x_m, -10, 10]], dtype=float)
    return RayCaster(BuildingModel.from_parts([("wall", v, np.array([[0, 2, 1], [0, 3, 2]]))]))


def _head(direction: tuple[float, float, float], **ext: float) -> SensorHeadCalibration:
    lasers = {
        n: LaserExtrinsic(origin_m=(0.0, 0.0, 0.0), direction=direction, **ext)  # type: ignore[arg-type]
        for n in ("laser_0", "laser_1", "laser_2")
    }
    return SensorHeadCalibration(lasers=lasers)  # type: ignore[arg-type]


def test_laser_reads_a_wall_one_metre_away() -> None:
    sigma = 0.001
    m = LaserHeadModel(
        LaserRangeSpec(sigma_m=sigma), _head((1.0, 0.0, 0.0)), np.random.default_rng(0)
    )
    wall = _wall_x(1.0)
    r = np.array([m.measure(0, np.eye(4), wall).range_m for _ in range(500)])
    assert np.all(np.abs(r - 1.0) < 5 * sigma)
    np.testing.assert_allclose(r.mean(axis=0), 1.0, atol=4 * sigma / np.sqrt(500))
    np.testing.assert_allclose(r.std(axis=0), sigma, rtol=0.1)


def test_laser_range_model_and_no_returns() -> None:
    wall = _wall_x(2.0)
    spec = LaserRangeSpec(sigma_m=0.0, max_incidence_deg=80.0, max_range_m=30.0)
    m = LaserHeadModel(
        spec,
        _head((1.0, 0.0, 0.0), range_scale=1.01, range_offset_m=0.003),
        np.random.default_rng(0),
    )
    assert m.measure(0, np.eye(4), wall).range_m[0] == pytest.approx(1.01 * 2.0 + 0.003)
    for angle_deg, has_return in [(75.0, True), (85.0, False)]:
        a = np.deg2rad(angle_deg)
        d = (float(np.cos(a)), float(np.sin(a)), 0.0)
        mm = LaserHeadModel(spec, _head(d), np.random.default_rng(0))
        r = mm.measure(0, np.eye(4), wall).range_m
        assert np.all(np.isfinite(r)) == has_return
        if has_return:
            np.testing.assert_allclose(r, 2.0 / np.cos(a))
    # beyond the maximum range and pointing away from the wall: no return
    far = LaserHeadModel(
        LaserRangeSpec(max_range_m=1.5), _head((1.0, 0.0, 0.0)), np.random.default_rng(0)
    )
    assert np.all(np.isnan(far.measure(0, np.eye(4), wall).range_m))
    away = LaserHeadModel(spec, _head((-1.0, 0.0, 0.0)), np.random.default_rng(0))
    assert np.all(np.isnan(away.measure(0, np.eye(4), wall).range_m))


def test_laser_beams_follow_the_flange_pose() -> None:
    spec = LaserRangeSpec(sigma_m=0.0)
    m = LaserHeadModel(spec, _head((0.0, 0.0, 1.0)), np.random.default_rng(0))
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("y", 90, degrees=True).as_matrix()  # ee z -> map x
    T[:3, 3] = [0.5, 0.2, 0.0]
    np.testing.assert_allclose(m.measure(0, T, _wall_x(2.0)).range_m, 1.5)


def test_total_station_noise() -> None:
    m = TotalStationModel(TotalStationSpec(sigma_m=0.00075), np.random.default_rng(0))
    p = np.array([10.0, -3.0, 1.0])
    x = np.array([m.measure(0, p).point_m for _ in range(5000)])
    np.testing.assert_allclose(x.mean(axis=0), p, atol=4 * 0.00075 / np.sqrt(5000))
    np.testing.assert_allclose(x.std(axis=0), 0.00075, rtol=0.05)
