"""Stationary base: quintic profile, pose interpolation against scipy's slerp, IK along the
path, time scaling (quintic, ruckig, toppra) inside the joint limits, paths and timing."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from controller_loop.errors import PlanningError
from controller_loop.mission import ArmRefMode
from controller_loop.planning.interpolation import (
    JointLimits,
    TimeScaling,
    interpolate_poses,
    plan_pose_motion,
    plan_pose_sequence,
    quintic_profile,
)
from controller_loop.planning.paths import BasePath, BaseTrajectory, base_pose_for_tool
from waco_tools.geometry import make_T, planar_T, rot_x, rot_y, rot_z
from waco_tools.robot.description import READY_POSTURE_RAD, READY_TOOL_TIP_BASE_M
from waco_tools.robot.kinematics import ArmKinematics

LIMITS = JointLimits.from_description(velocity_scale=0.5, acceleration_rad_s2=1.0)


def test_quintic_profile_boundaries_and_derivatives() -> None:
    s, ds, dds = quintic_profile([0.0, 1.0])
    np.testing.assert_allclose(s, [0.0, 1.0])
    np.testing.assert_allclose(ds, 0.0)
    np.testing.assert_allclose(dds, 0.0)
    tau = np.linspace(0.01, 0.99, 50)
    h = 1e-6
    s, ds, dds = quintic_profile(tau)
    np.testing.assert_allclose(
        ds, (quintic_profile(tau + h)[0] - quintic_profile(tau - h)[0]) / (2 * h), atol=1e-6
    )
    np.testing.assert_allclose(
        dds, (quintic_profile(tau + h)[1] - quintic_profile(tau - h)[1]) / (2 * h), atol=1e-5
    )
    assert np.all(np.diff(s) > 0)


def test_pose_interpolation_is_linear_and_slerp() -> None:
    A = make_T(rot_z(0.3), (0.1, 0.2, 0.3))
    B = make_T(rot_x(0.8) @ rot_y(-0.5), (0.7, -0.1, 0.5))
    s = np.linspace(0.0, 1.0, 11)
    T = interpolate_poses(A, B, s)
    np.testing.assert_allclose(T[0], A, atol=1e-12)
    np.testing.assert_allclose(T[-1], B, atol=1e-12)
    np.testing.assert_allclose(T[:, :3, 3], A[:3, 3] + s[:, None] * (B[:3, 3] - A[:3, 3]))
    ref = Slerp([0, 1], Rotation.from_matrix([A[:3, :3], B[:3, :3]]))(s).as_matrix()
    np.testing.assert_allclose(T[:, :3, :3], ref, atol=1e-12)
    # constant angular rate: equal rotation angles between consecutive samples
    ang = [Rotation.from_matrix(T[i, :3, :3].T @ T[i + 1, :3, :3]).magnitude() for i in range(10)]
    np.testing.assert_allclose(ang, ang[0], rtol=1e-9)


def _goals(kin: ArmKinematics) -> dict[str, np.ndarray]:
    T0 = kin.fk(READY_POSTURE_RAD)
    return {
        "hal_5deg": make_T(T0[:3, :3] @ rot_x(np.deg2rad(5.0)), T0[:3, 3]),
        "move_20cm": make_T(T0[:3, :3] @ rot_y(np.deg2rad(3.0)), T0[:3, 3] + (0.1, 0.15, -0.08)),
    }


@pytest.mark.parametrize("method", list(TimeScaling))
@pytest.mark.parametrize("goal_name", ["hal_5deg", "move_20cm"])
def test_stationary_motion_inside_limits_and_on_the_line(
    kin: ArmKinematics, method: TimeScaling, goal_name: str
) -> None:
    q0 = np.array(READY_POSTURE_RAD)
    T0 = kin.fk(q0)
    goal = _goals(kin)[goal_name]
    plan = plan_pose_motion(kin, q0, goal, limits=LIMITS, method=method, rate_hz=100.0)
    tr = plan.trajectory
    assert tr.method is method
    np.testing.assert_allclose(np.diff(tr.stamps_s)[:-1], 0.01, atol=1e-12)  # control rate
    assert np.all(np.abs(tr.qd_rad_s) <= LIMITS.velocity_rad_s * (1 + 1e-3) + 1e-9)
    assert np.all(np.abs(tr.qdd_rad_s2) <= LIMITS.acceleration_rad_s2 * (1 + 1e-2) + 1e-9)
    np.testing.assert_allclose(tr.qd_rad_s[[0, -1]], 0.0, atol=1e-9)  # at rest at both ends
    if method is not TimeScaling.TOPPRA:  # zero acceleration at the ends too
        np.testing.assert_allclose(tr.qdd_rad_s2[[0, -1]], 0.0, atol=1e-6)
    np.testing.assert_allclose(tr.q_rad[0], q0, atol=1e-12)
    T_end = kin.fk(tr.q_rad[-1])
    assert np.linalg.norm(T_end[:3, 3] - goal[:3, 3]) < 1e-5
    assert Rotation.from_matrix(goal[:3, :3].T @ T_end[:3, :3]).magnitude() < 1e-5
    # the tool follows the straight line and the slerp in between (IK waypoints + spline)
    for q, t in zip(tr.q_rad[::7], tr.stamps_s[::7], strict=True):
        T = kin.fk(q)
        a, b = T0[:3, 3], goal[:3, 3]
        ab = b - a
        if ab @ ab > 0:
            u = np.clip((T[:3, 3] - a) @ ab / (ab @ ab), 0, 1)
            assert np.linalg.norm(T[:3, 3] - (a + u * ab)) < 5e-4, t
        else:
            assert np.linalg.norm(T[:3, 3] - a) < 5e-4, t
    assert plan.max_ik_position_error_m < 1e-6
    ref = tr.references(0.5 * tr.duration_s)
    assert ref.arm_mode is ArmRefMode.POSITION and ref.base_v_m_s == 0.0
    np.testing.assert_allclose(tr.at(1e9), tr.q_rad[-1])


def test_toppra_is_the_fastest_and_ruckig_near_the_quintic(kin: ArmKinematics) -> None:
    q0 = np.array(READY_POSTURE_RAD)
    goal = _goals(kin)["move_20cm"]
    T = {
        m: plan_pose_motion(kin, q0, goal, limits=LIMITS, method=m).trajectory.duration_s
        for m in TimeScaling
    }
    assert T[TimeScaling.TOPPRA] < T[TimeScaling.RUCKIG]
    assert T[TimeScaling.TOPPRA] < T[TimeScaling.QUINTIC]
    assert T[TimeScaling.RUCKIG] < 1.3 * T[TimeScaling.QUINTIC]


def test_pose_sequence_stops_at_each_pose(kin: ArmKinematics) -> None:
    q0 = np.array(READY_POSTURE_RAD)
    T0 = kin.fk(q0)
    goals = [make_T(T0[:3, :3] @ rot_x(np.deg2rad(a)), T0[:3, 3]) for a in (3.0, -3.0, 0.0)]
    plans = plan_pose_sequence(kin, q0, goals, limits=LIMITS)
    assert len(plans) == 3
    for p, g in zip(plans, goals, strict=True):
        np.testing.assert_allclose(kin.fk(p.trajectory.q_rad[-1]), g, atol=1e-5)
    np.testing.assert_allclose(plans[-1].trajectory.q_rad[-1], q0, atol=1e-4)


def test_unreachable_goal_names_the_waypoint(kin: ArmKinematics) -> None:
    q0 = np.array(READY_POSTURE_RAD)
    T0 = kin.fk(q0)
    far = make_T(T0[:3, :3], T0[:3, 3] + (1.5, 0.0, 0.0))  # beyond the arm's reach
    with pytest.raises(PlanningError, match=r"IK: waypoint \d+/\d+ of frame 'tool_tip'"):
        plan_pose_motion(kin, q0, far, limits=LIMITS)


def test_zero_motion_gives_a_single_sample(kin: ArmKinematics) -> None:
    q0 = np.array(READY_POSTURE_RAD)
    for m in TimeScaling:
        tr = plan_pose_motion(kin, q0, kin.fk(q0), limits=LIMITS, method=m).trajectory
        assert tr.duration_s == 0.0
        np.testing.assert_allclose(tr.q_rad[-1], q0, atol=1e-9)


# ---------------------------------------------------------------------- base paths


def test_base_trajectory_timing_and_locate() -> None:
    path = BasePath(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 1.0]]), np.pi, 0.0)
    assert len(path.waypoints_xy_m) == 3  # the repeated waypoint is dropped
    traj = BaseTrajectory.from_path(path, 0.5, 1.0)
    turns = np.pi + np.pi / 2 + np.pi / 2  # start pi -> 0, 0 -> pi/2, pi/2 -> goal 0
    assert traj.duration_s == pytest.approx(3.0 / 0.5 + turns / 1.0)
    assert path.total_turn_rad == pytest.approx(turns)
    np.testing.assert_allclose(traj.sample(traj.duration_s)[0, :2], [2.0, 1.0])
    t_mid = np.pi + 2.0  # half-way along the first segment
    np.testing.assert_allclose(traj.sample(t_mid)[0, :2], [1.0, 0.0])
    t = traj.locate((1.0, 0.02, 0.0), 0.0, window_s=10.0)
    assert t == pytest.approx(t_mid, abs=0.05)
    assert traj.locate((0.0, 0.0, np.pi), t) >= t  # never backwards


def test_base_pose_for_tool_puts_the_ready_tool_on_target(kin: ArmKinematics) -> None:
    T_base_tool = kin.fk(READY_POSTURE_RAD)
    np.testing.assert_allclose(T_base_tool[:3, 3], READY_TOOL_TIP_BASE_M, atol=1e-9)
    # a dot on a wall facing -y (tool axis along -y), 1 m above the floor
    T_map_tool = make_T(rot_z(-np.pi / 2) @ T_base_tool[:3, :3], (3.0, 5.0, T_base_tool[2, 3]))
    x, y, yaw = base_pose_for_tool(T_map_tool, T_base_tool)
    assert yaw == pytest.approx(-np.pi / 2)
    np.testing.assert_allclose(planar_T(x, y, yaw) @ T_base_tool, T_map_tool, atol=1e-12)


def test_base_trajectory_with_acceleration_limits_starts_and_stops_each_motion() -> None:
    """Each turn and segment is a jerk-limited rest-to-rest motion (ruckig): where it reaches
    both its rate and acceleration limits it lasts L / v + v / a + a / j (here j = 5 a)."""
    path = BasePath(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]]), np.pi, 0.0)
    v, w, a, alpha = 0.5, 1.0, 0.5, 1.0
    traj = BaseTrajectory.from_path(path, v, w, a, alpha)
    turns = (np.pi, np.pi / 2, np.pi / 2)
    expected = sum(t / w + w / alpha + 0.2 for t in turns)
    expected += sum(d / v + v / a + 0.2 for d in (2.0, 1.0))
    assert traj.duration_s == pytest.approx(expected, abs=1e-6)
    assert traj.duration_s > BaseTrajectory.from_path(path, v, w).duration_s
    dt = 0.01
    s = traj.sample(np.arange(0.0, traj.duration_s + dt / 2, dt))
    speed = np.hypot(*np.diff(s[:, :2], axis=0).T) / dt
    rate = np.abs(np.diff(s[:, 2])) / dt
    assert speed.max() == pytest.approx(v, abs=0.01) and rate.max() == pytest.approx(w, abs=0.01)
    # accelerations within the limits, over the breakpoints' 50 ms (a linear interpolant)
    s50 = traj.sample(traj.stamps_s)
    dt50 = np.diff(traj.stamps_s)
    keep = dt50 > 0.049  # not the shorter last step of each motion
    v50 = (np.hypot(*np.diff(s50[:, :2], axis=0).T) / dt50)[keep]
    w50 = (np.abs(np.diff(s50[:, 2])) / dt50)[keep]
    assert np.abs(np.diff(v50)).max() / 0.05 <= a * 1.05
    assert np.abs(np.diff(w50)).max() / 0.05 <= alpha * 1.05
    # the motions do not overlap: turning while standing, driving straight (both near zero
    # in the sample intervals that straddle the end of one and the start of the next)
    assert np.minimum(speed / v, rate / w).max() < 0.02
    np.testing.assert_allclose(traj.sample(traj.duration_s)[0], [2.0, 1.0, 0.0], atol=1e-9)
    # at rest between the motions: the first segment ends at (2, 0) before the next turn
    i_corner = int(np.argmin(np.hypot(s[:, 0] - 2.0, s[:, 1])))
    assert speed[max(0, i_corner - 1)] < 0.02


def test_base_trajectory_limits_must_be_given_together() -> None:
    path = BasePath(np.array([[0.0, 0.0], [1.0, 0.0]]), 0.0)
    for accel, alpha in ((0.5, None), (None, 1.0), (0.0, 1.0), (0.5, -1.0)):
        with pytest.raises(PlanningError, match="acceleration limits"):
            BaseTrajectory.from_path(path, 0.5, 1.0, accel, alpha)
