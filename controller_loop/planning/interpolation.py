"""Stationary-base arm motions (paper Sec. III-D.3): pose interpolation, iterative IK, time
scaling under joint velocity and acceleration limits.

Between two tool poses [base_link] the geometric path is linear in position and slerp in
orientation, sampled densely in the path parameter s in [0, 1]; every sample is solved by
:meth:`ArmKinematics.ik` (joint-limited damped least squares) seeded from the previous one,
and the joint path q(s) is a cubic spline through the solutions. The time profile s(t) has
zero velocity at both ends; three time scalings (all inside the joint velocity and
acceleration limits):

- ``QUINTIC``: s = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / T (the paper's profile: zero
  velocity and acceleration at both ends), T the shortest duration inside the limits,
  found on a dense grid of the profile;
- ``RUCKIG``: a jerk-limited time-optimal s(t) from ruckig with the path-parameter bounds
  that keep every joint inside its limits (zero velocity and acceleration at both ends);
- ``TOPPRA``: toppra's time-optimal parametrisation (zero velocity at the ends, bang-bang
  acceleration: acceleration jumps at the start and the end).

The default is ruckig (benchmarks/planning.py): like the quintic it starts and stops with
zero acceleration, and is jerk-limited; toppra's motions are ~25 % shorter but jump to full
acceleration at both ends and take 3-4x longer to compute.

The output is a :class:`JointTrajectory` sampled at the control rate: joint position
references for the arm drives in position mode.
"""

from __future__ import annotations

import enum
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from controller_loop.errors import PlanningError
from controller_loop.mission import ArmRefMode, References
from waco_tools.robot.description import TOOL_TIP_FRAME, load_description
from waco_tools.robot.kinematics import ArmKinematics

log = logging.getLogger(__name__)

F64 = NDArray[np.float64]


class TimeScaling(enum.Enum):
    QUINTIC = "quintic"
    RUCKIG = "ruckig"
    TOPPRA = "toppra"


@dataclass(frozen=True)
class JointLimits:
    """Arm joint limits for time scaling: velocity [rad/s], acceleration [rad/s²], jerk
    [rad/s³] (jerk only shapes the ruckig profile)."""

    velocity_rad_s: F64
    acceleration_rad_s2: F64
    jerk_rad_s3: F64

    @classmethod
    def from_description(
        cls,
        velocity_scale: float = 0.5,
        acceleration_rad_s2: float = 1.0,
        jerk_rad_s3: float = 5.0,
    ) -> JointLimits:
        """URDF velocity limits scaled by ``velocity_scale``; the URDF has no acceleration
        limit, so one value for all joints (a conservative figure for the Jaco2)."""
        v = np.asarray(load_description().arm_velocity_limit_rad_s, dtype=float) * velocity_scale
        return cls(v, np.full(6, float(acceleration_rad_s2)), np.full(6, float(jerk_rad_s3)))


def quintic_profile(tau: ArrayLike) -> tuple[F64, F64, F64]:
    """s, ds/dtau, d²s/dtau² of 10 tau³ - 15 tau⁴ + 6 tau⁵ (tau clamped to [0, 1])."""
    t = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    s = t**3 * (10.0 + t * (-15.0 + 6.0 * t))
    ds = 30.0 * t**2 * (1.0 - t) ** 2
    dds = 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t)
    return s, ds, dds


def interpolate_poses(T_a: ArrayLike, T_b: ArrayLike, s: ArrayLike) -> F64:
    """(M, 4, 4) poses at path parameters s in [0, 1]: linear position, slerp orientation."""
    A = np.asarray(T_a, dtype=float)
    B = np.asarray(T_b, dtype=float)
    ss = np.clip(np.asarray(s, dtype=float).reshape(-1), 0.0, 1.0)
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([A[:3, :3], B[:3, :3]])))
    out = np.tile(np.eye(4), (len(ss), 1, 1))
    out[:, :3, :3] = slerp(ss).as_matrix()
    out[:, :3, 3] = A[:3, 3] + ss[:, None] * (B[:3, 3] - A[:3, 3])
    return out


@dataclass(frozen=True)
class JointTrajectory:
    """Arm joint trajectory sampled at the control rate (stamps from its start)."""

    stamps_s: F64  # (K,)
    q_rad: F64  # (K, 6)
    qd_rad_s: F64  # (K, 6)
    qdd_rad_s2: F64  # (K, 6)
    method: TimeScaling

    @property
    def duration_s(self) -> float:
        return float(self.stamps_s[-1])

    def at(self, t_s: float) -> F64:
        """Joint positions [rad] at ``t_s`` (linear between samples, held after the end)."""
        t = float(np.clip(t_s, 0.0, self.duration_s))
        return np.array([np.interp(t, self.stamps_s, self.q_rad[:, j]) for j in range(6)])

    def references(self, t_s: float) -> References:
        """POSITION-mode references at ``t_s`` (the base stands still)."""
        return References(arm_mode=ArmRefMode.POSITION, arm_position_rad=self.at(t_s))


@dataclass(frozen=True)
class StationaryPlan:
    """A planned stationary-base motion between two tool poses [base_link]."""

    trajectory: JointTrajectory
    path_s: F64  # (M,) path parameters of the IK waypoints
    waypoints_q_rad: F64  # (M, 6)
    T_base_waypoints: F64  # (M, 4, 4) the interpolated poses the IK solved
    max_ik_position_error_m: float
    max_ik_rotation_error_rad: float
    ik_time_s: float
    scaling_time_s: float


def ik_along(
    kin: ArmKinematics,
    T_base_frames: F64,
    q_seed_rad: ArrayLike,
    frame: str = TOOL_TIP_FRAME,
    *,
    tol_m: float = 1e-6,
    tol_rad: float = 1e-6,
    max_joint_step_rad: float = 0.25,
) -> tuple[F64, float, float]:
    """Joint angles (M, 6) for a dense pose path, each IK seeded from the previous solution.

    Raises :class:`PlanningError` naming the waypoint when an IK does not converge or jumps
    by more than ``max_joint_step_rad`` (a branch switch). Returns the angles and the
    largest position [m] and rotation [rad] errors.
    """
    q = np.asarray(q_seed_rad, dtype=float).reshape(6)
    out = np.empty((len(T_base_frames), 6))
    e_p = e_r = 0.0
    for i, T in enumerate(T_base_frames):
        res = kin.ik(T, q, frame, tol_m=tol_m, tol_rad=tol_rad)
        if not res.converged:
            raise PlanningError(
                f"IK: waypoint {i}/{len(T_base_frames) - 1} of frame {frame!r} at "
                f"{np.round(T[:3, 3], 4).tolist()} m did not converge (error "
                f"{res.position_error_m * 1e3:.2f} mm, "
                f"{np.rad2deg(res.rotation_error_rad):.3f} deg)"
            )
        step = float(np.max(np.abs(res.q_rad - q)))
        if i > 0 and step > max_joint_step_rad:
            raise PlanningError(
                f"IK: waypoint {i} of frame {frame!r} jumps {step:.3f} rad from the previous "
                "one (branch switch or singularity)"
            )
        q = res.q_rad
        out[i] = q
        e_p = max(e_p, res.position_error_m)
        e_r = max(e_r, res.rotation_error_rad)
    return out, e_p, e_r


def _sample_times(duration_s: float, rate_hz: float) -> F64:
    n = int(np.floor(duration_s * rate_hz + 1e-9))
    t = np.arange(n + 1) / rate_hz
    return t if abs(t[-1] - duration_s) < 1e-12 else np.r_[t, duration_s]


def _scale_quintic(spline: CubicSpline, limits: JointLimits, rate_hz: float) -> JointTrajectory:
    tau = np.linspace(0.0, 1.0, 2001)
    s, ds, dds = quintic_profile(tau)
    d1, d2 = spline(s, 1), spline(s, 2)
    # q' = c' ds / T, q'' = (c'' ds² + c' dds) / T²
    T_v = float(np.max(np.abs(d1 * ds[:, None]) / limits.velocity_rad_s))
    acc = np.abs(d2 * (ds**2)[:, None] + d1 * dds[:, None])
    T_a = float(np.sqrt(np.max(acc / limits.acceleration_rad_s2)))
    T = max(T_v, T_a) * (1.0 + 1e-3)
    if T <= 0.0:
        return _still(spline, TimeScaling.QUINTIC)
    t = _sample_times(T, rate_hz)
    s, ds, dds = quintic_profile(t / T)
    sd, sdd = ds / T, dds / T**2
    c1, c2 = spline(s, 1), spline(s, 2)
    return JointTrajectory(
        t,
        spline(s),
        c1 * sd[:, None],
        c2 * (sd**2)[:, None] + c1 * sdd[:, None],
        TimeScaling.QUINTIC,
    )


def rest_to_rest(distance: float, v_max: float, a_max: float, jerk_max: float) -> Any:
    """ruckig's time-optimal jerk-limited 1-D motion over ``distance`` from rest to rest (a
    ``ruckig.Trajectory``: ``duration``, ``at_time(t)`` -> position, velocity, acceleration)."""
    import ruckig

    otg = ruckig.Ruckig(1)
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [distance], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v_max], [a_max], [jerk_max]
    traj = ruckig.Trajectory(1)
    result = otg.calculate(inp, traj)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise PlanningError(f"ruckig time scaling failed: {result}")
    return traj


def _scale_ruckig(spline: CubicSpline, limits: JointLimits, rate_hz: float) -> JointTrajectory:
    s = np.linspace(0.0, 1.0, 2001)
    m1 = np.max(np.abs(spline(s, 1)), axis=0)
    m2 = np.max(np.abs(spline(s, 2)), axis=0)
    if np.all(m1 < 1e-12):
        return _still(spline, TimeScaling.RUCKIG)
    with np.errstate(divide="ignore"):
        sv = float(np.min(limits.velocity_rad_s / m1))
        # leave at least half of each joint's acceleration to the path's tangential term
        sv = min(sv, float(np.min(np.sqrt(0.5 * limits.acceleration_rad_s2 / m2))))
        sa = float(np.min((limits.acceleration_rad_s2 - m2 * sv**2) / m1))
        sj = float(np.min(limits.jerk_rad_s3 / m1))
    traj = rest_to_rest(1.0, sv, sa, sj)
    t = _sample_times(float(traj.duration), rate_hz)
    pva = np.array([[v[0] for v in traj.at_time(float(ti))] for ti in t])
    ss = np.clip(pva[:, 0], 0.0, 1.0)
    c1, c2 = spline(ss, 1), spline(ss, 2)
    return JointTrajectory(
        t,
        spline(ss),
        c1 * pva[:, 1:2],
        c2 * pva[:, 1:2] ** 2 + c1 * pva[:, 2:3],
        TimeScaling.RUCKIG,
    )


def _scale_toppra(path_s: F64, q_path: F64, limits: JointLimits, rate_hz: float) -> JointTrajectory:
    import toppra

    path = toppra.SplineInterpolator(path_s, q_path)
    v, a = limits.velocity_rad_s, limits.acceleration_rad_s2
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.column_stack([-v, v])),
        toppra.constraint.JointAccelerationConstraint(np.column_stack([-a, a])),
    ]
    algo = toppra.algorithm.TOPPRA(
        constraints,
        path,
        gridpoints=np.linspace(0.0, 1.0, 201),
        parametrizer="ParametrizeConstAccel",
    )
    traj = algo.compute_trajectory(0.0, 0.0)
    if traj is None:
        raise PlanningError("toppra time scaling failed (infeasible limits)")
    t = _sample_times(float(traj.duration), rate_hz)
    return JointTrajectory(
        t, np.asarray(traj(t)), np.asarray(traj(t, 1)), np.asarray(traj(t, 2)), TimeScaling.TOPPRA
    )


def _still(spline: CubicSpline, method: TimeScaling) -> JointTrajectory:
    q = spline(np.array([0.0]))
    z = np.zeros_like(q)
    return JointTrajectory(np.zeros(1), q, z, z, method)


def time_scale(
    path_s: ArrayLike,
    q_path_rad: ArrayLike,
    limits: JointLimits,
    *,
    rate_hz: float = 100.0,
    method: TimeScaling = TimeScaling.RUCKIG,
) -> JointTrajectory:
    """Time-parametrise a joint path (M, 6) given at path parameters (M,) in [0, 1]."""
    s = np.asarray(path_s, dtype=float).reshape(-1)
    Q = np.asarray(q_path_rad, dtype=float).reshape(len(s), 6)
    if len(s) < 2 or s[0] != 0.0 or s[-1] != 1.0 or np.any(np.diff(s) <= 0.0):
        raise PlanningError("time scaling needs increasing path parameters from 0 to 1")
    if not (np.all(limits.velocity_rad_s > 0) and np.all(limits.acceleration_rad_s2 > 0)):
        raise PlanningError("joint velocity and acceleration limits must be > 0")
    if method is TimeScaling.TOPPRA:
        if np.max(np.abs(Q - Q[0])) < 1e-12:
            return _still(CubicSpline(s, Q), method)
        return _scale_toppra(s, Q, limits, rate_hz)
    spline = CubicSpline(s, Q, bc_type="not-a-knot")
    if method is TimeScaling.QUINTIC:
        return _scale_quintic(spline, limits, rate_hz)
    return _scale_ruckig(spline, limits, rate_hz)


def plan_pose_motion(
    kin: ArmKinematics,
    q_start_rad: ArrayLike,
    T_base_goal: ArrayLike,
    *,
    frame: str = TOOL_TIP_FRAME,
    limits: JointLimits | None = None,
    method: TimeScaling = TimeScaling.RUCKIG,
    rate_hz: float = 100.0,
    linear_step_m: float = 0.01,
    angular_step_rad: float = 0.02,
) -> StationaryPlan:
    """Joint trajectory moving ``frame`` from its pose at ``q_start_rad`` to ``T_base_goal``
    [base_link] along the interpolated pose path (the base stands still)."""
    lim = limits or JointLimits.from_description()
    q0 = np.asarray(q_start_rad, dtype=float).reshape(6)
    T_a = kin.fk(q0, frame)
    T_b = np.asarray(T_base_goal, dtype=float)
    d = float(np.linalg.norm(T_b[:3, 3] - T_a[:3, 3]))
    phi = float(Rotation.from_matrix(T_a[:3, :3].T @ T_b[:3, :3]).magnitude())
    m = max(4, int(np.ceil(max(d / linear_step_m, phi / angular_step_rad))))
    s = np.linspace(0.0, 1.0, m + 1)
    T_path = interpolate_poses(T_a, T_b, s)
    t0 = time.perf_counter()
    Q, e_p, e_r = ik_along(kin, T_path[1:], q0, frame)
    Q = np.vstack([q0, Q])
    t1 = time.perf_counter()
    traj = time_scale(s, Q, lim, rate_hz=rate_hz, method=method)
    t2 = time.perf_counter()
    log.debug(
        "pose motion %.3f m / %.2f deg: %d IK waypoints, %s %.2f s",
        d,
        np.rad2deg(phi),
        len(s),
        method.value,
        traj.duration_s,
    )
    return StationaryPlan(traj, s, Q, T_path, e_p, e_r, t1 - t0, t2 - t1)


def plan_pose_sequence(
    kin: ArmKinematics,
    q_start_rad: ArrayLike,
    T_base_goals: Sequence[ArrayLike],
    *,
    frame: str = TOOL_TIP_FRAME,
    limits: JointLimits | None = None,
    method: TimeScaling = TimeScaling.RUCKIG,
    rate_hz: float = 100.0,
) -> list[StationaryPlan]:
    """Motions through several poses [base_link], stopping at each (e.g. the HAL routine)."""
    plans: list[StationaryPlan] = []
    q = np.asarray(q_start_rad, dtype=float).reshape(6)
    for T in T_base_goals:
        plan = plan_pose_motion(
            kin, q, T, frame=frame, limits=limits, method=method, rate_hz=rate_hz
        )
        plans.append(plan)
        q = plan.trajectory.q_rad[-1]
    return plans
