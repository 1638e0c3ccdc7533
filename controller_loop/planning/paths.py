"""Planar base paths [map]: polylines a differential-drive base follows by driving straight
along each segment and turning in place at the vertices, and their timing at nominal speeds.

Poses are (x [m], y [m], yaw [rad]) in ``map``; yaw is the heading of ``base_link`` +x.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controller_loop.errors import PlanningError
from controller_loop.planning.interpolation import rest_to_rest
from waco_tools.geometry import wrap_angle

F64 = NDArray[np.float64]


def angle_diff(a_rad: float, b_rad: float) -> float:
    """Shortest signed rotation [rad] from b to a, in [-pi, pi)."""
    return float(wrap_angle(a_rad - b_rad))


def turn_poses(
    x_m: float, y_m: float, yaw_from_rad: float, yaw_to_rad: float, step_rad: float
) -> F64:
    """(K, 3) poses turning in place the shortest way, both ends included."""
    delta = angle_diff(yaw_to_rad, yaw_from_rad)
    n = max(1, int(np.ceil(abs(delta) / step_rad)))
    yaw = yaw_from_rad + delta * np.linspace(0.0, 1.0, n + 1)
    return np.column_stack([np.full(n + 1, x_m), np.full(n + 1, y_m), yaw])


def segment_poses(p0_m: ArrayLike, p1_m: ArrayLike, step_m: float) -> F64:
    """(K, 3) poses along a straight segment at its heading, both ends included."""
    a = np.asarray(p0_m, dtype=float)
    b = np.asarray(p1_m, dtype=float)
    dx, dy = float(b[0] - a[0]), float(b[1] - a[1])
    n = max(1, int(np.ceil(np.hypot(dx, dy) / step_m)))
    t = np.arange(n + 1) / n
    out = np.empty((n + 1, 3))
    out[:, 0] = a[0] + t * dx
    out[:, 1] = a[1] + t * dy
    out[:, 2] = np.arctan2(dy, dx)
    return out


@dataclass(frozen=True)
class BasePath:
    """A drive-and-turn base path: ``waypoints_xy_m`` (M, 2) [map] from the start, the
    start heading and an optional goal heading [rad] (None: arrive along the last segment)."""

    waypoints_xy_m: F64
    start_yaw_rad: float
    goal_yaw_rad: float | None = None

    def __post_init__(self) -> None:
        w = np.asarray(self.waypoints_xy_m, dtype=float).reshape(-1, 2)
        if len(w) < 1 or not np.isfinite(w).all():
            raise PlanningError("a base path needs at least one finite waypoint")
        # drop repeated waypoints: a segment must have a heading
        keep = np.r_[True, np.hypot(*np.diff(w, axis=0).T) > 1e-9]
        w = w[keep]
        w.setflags(write=False)
        object.__setattr__(self, "waypoints_xy_m", w)

    @property
    def headings_rad(self) -> F64:
        """(M-1,) heading of each segment [rad]."""
        d = np.diff(self.waypoints_xy_m, axis=0)
        return np.arctan2(d[:, 1], d[:, 0])

    @property
    def length_m(self) -> float:
        return float(np.hypot(*np.diff(self.waypoints_xy_m, axis=0).T).sum())

    def vertex_turns(self) -> list[tuple[float, float]]:
        """(heading in, heading out) at every vertex [rad]: start heading into vertex 0, the
        goal heading (or the last segment's) out of the last vertex."""
        h = self.headings_rad
        ins = [self.start_yaw_rad, *h.tolist()]
        last = float(h[-1]) if len(h) else self.start_yaw_rad
        goal = self.goal_yaw_rad if self.goal_yaw_rad is not None else last
        outs = [*h.tolist(), goal]
        return list(zip(ins, outs, strict=True))

    @property
    def total_turn_rad(self) -> float:
        return float(sum(abs(angle_diff(b, a)) for a, b in self.vertex_turns()))

    def poses(self, step_m: float, yaw_step_rad: float) -> F64:
        """(K, 3) poses along the whole path: the turn at each vertex, then its segment."""
        out = []
        w = self.waypoints_xy_m
        for i, (h_in, h_out) in enumerate(self.vertex_turns()):
            out.append(turn_poses(w[i, 0], w[i, 1], h_in, h_out, yaw_step_rad))
            if i + 1 < len(w):
                out.append(segment_poses(w[i], w[i + 1], step_m))
        return np.concatenate(out)


@dataclass(frozen=True)
class BaseTrajectory:
    """A base path timed at nominal speeds: piecewise-linear (t [s], x, y, yaw) breakpoints,
    yaw unwrapped (continuous).

    Without acceleration limits every turn and segment runs at its nominal rate from start to
    end (a reference no base can follow at the corners: a tracker lags it); with them, each is
    a rest-to-rest motion timed by ruckig (jerk-limited), sampled densely."""

    path: BasePath
    stamps_s: F64  # (B,) breakpoint times from the path start
    poses: F64  # (B, 3) breakpoint poses, yaw continuous
    speed_m_s: float
    yaw_rate_rad_s: float

    @classmethod
    def from_path(
        cls,
        path: BasePath,
        speed_m_s: float,
        yaw_rate_rad_s: float,
        accel_m_s2: float | None = None,
        alpha_rad_s2: float | None = None,
        *,
        jerk_per_accel_1_s: float = 5.0,
        step_s: float = 0.05,
    ) -> BaseTrajectory:
        """Drive each segment at ``speed_m_s``, turn at each vertex at ``yaw_rate_rad_s``;
        with ``accel_m_s2`` and ``alpha_rad_s2`` each starts and ends at rest (jerk limits:
        ``jerk_per_accel_1_s`` times the acceleration limits)."""
        if not (speed_m_s > 0.0 and yaw_rate_rad_s > 0.0):
            raise PlanningError("nominal base speed and yaw rate must be > 0")
        limited = accel_m_s2 is not None or alpha_rad_s2 is not None
        if limited and not (
            accel_m_s2 is not None and accel_m_s2 > 0.0
            and alpha_rad_s2 is not None and alpha_rad_s2 > 0.0
            and jerk_per_accel_1_s > 0.0 and step_s > 0.0
        ):  # fmt: skip
            raise PlanningError("base acceleration limits must both be given and > 0")
        w = path.waypoints_xy_m
        t, yaw = 0.0, path.start_yaw_rad
        stamps, poses = [0.0], [(w[0, 0], w[0, 1], yaw)]

        def motion(length: float, v: float, a: float | None) -> tuple[F64, F64]:
            """(times from the motion's start, fraction done) of one turn or segment."""
            if a is None:
                return np.array([length / v]), np.array([1.0])
            traj = rest_to_rest(length, v, a, a * jerk_per_accel_1_s)
            duration = float(traj.duration)
            tt = np.append(np.arange(1, int(duration / step_s) + 1) * step_s, duration)
            tt = tt[np.r_[np.diff(tt) > 1e-9, True]]  # the end once
            s = np.array([traj.at_time(float(ti))[0][0] for ti in tt])
            s[-1] = length
            return tt, s / length

        for i, (h_in, h_out) in enumerate(path.vertex_turns()):
            turn = angle_diff(h_out, h_in)
            if abs(turn) > 1e-12:
                tt, f = motion(abs(turn), yaw_rate_rad_s, alpha_rad_s2)
                stamps.extend((t + tt).tolist())
                poses.extend((w[i, 0], w[i, 1], yaw + turn * fk) for fk in f.tolist())
                t += float(tt[-1])
                yaw += turn
            if i + 1 < len(w):
                d = w[i + 1] - w[i]
                tt, f = motion(float(np.hypot(*d)), speed_m_s, accel_m_s2)
                stamps.extend((t + tt).tolist())
                poses.extend((w[i, 0] + d[0] * fk, w[i, 1] + d[1] * fk, yaw) for fk in f.tolist())
                t += float(tt[-1])
        return cls(path, np.array(stamps), np.array(poses), speed_m_s, yaw_rate_rad_s)

    @property
    def duration_s(self) -> float:
        return float(self.stamps_s[-1])

    def sample(self, t_s: ArrayLike) -> F64:
        """(N, 3) poses at times ``t_s`` (clamped to [0, duration])."""
        t = np.clip(np.asarray(t_s, dtype=float).reshape(-1), 0.0, self.duration_s)
        return np.column_stack([np.interp(t, self.stamps_s, self.poses[:, k]) for k in range(3)])

    def locate(
        self,
        pose: ArrayLike,
        t_hint_s: float = 0.0,
        *,
        window_s: float = 5.0,
        step_s: float = 0.02,
        yaw_weight_m: float = 0.3,
    ) -> float:
        """Time [s] on the trajectory closest to ``pose`` (x, y, yaw), searched forward from
        ``t_hint_s`` over ``window_s`` (progress never goes backwards); distance is position
        plus ``yaw_weight_m`` metres per radian of heading difference."""
        p = np.asarray(pose, dtype=float).reshape(3)
        t0 = float(np.clip(t_hint_s, 0.0, self.duration_s))
        t = np.arange(t0, min(self.duration_s, t0 + window_s) + step_s, step_s)
        s = self.sample(t)
        dyaw = wrap_angle(s[:, 2] - p[2])
        cost = np.hypot(s[:, 0] - p[0], s[:, 1] - p[1]) ** 2 + (yaw_weight_m * dyaw) ** 2
        return float(min(t[int(np.argmin(cost))], self.duration_s))


class PathClock:
    """Reference time [s] along a :class:`BaseTrajectory` for base-path tracking.

    The reference runs with time (a time-parametrised plan, so the base is pulled at the
    nominal speed) but never more than ``max_lead_s`` ahead of the robot's own progress
    (located on the path), so a blocked or slipping base is not left behind.
    """

    def __init__(self, trajectory: BaseTrajectory, max_lead_s: float = 1.0) -> None:
        self.trajectory = trajectory
        self.max_lead_s = float(max_lead_s)
        self.t_ref_s = 0.0
        self.t_robot_s = 0.0

    def update(self, pose: ArrayLike, dt_s: float) -> float:
        """Advance by ``dt_s`` for the robot at ``pose`` (x, y, yaw); the new reference time."""
        self.t_robot_s = self.trajectory.locate(pose, self.t_robot_s)
        self.t_ref_s = min(self.t_ref_s + dt_s, self.t_robot_s + self.max_lead_s)
        self.t_ref_s = min(max(self.t_ref_s, self.t_robot_s), self.trajectory.duration_s)
        return self.t_ref_s

    @property
    def finished(self) -> bool:
        return self.t_robot_s >= self.trajectory.duration_s - 1e-9


def base_pose_for_tool(T_map_tool: ArrayLike, T_base_tool: ArrayLike) -> F64:
    """Planar base pose (x, y, yaw) [map] that puts the tool at ``T_map_tool`` when the arm
    holds it at ``T_base_tool`` (e.g. the ready posture), ignoring the tool's tilt."""
    T_mt = np.asarray(T_map_tool, dtype=float)
    T_bt = np.asarray(T_base_tool, dtype=float)
    # heading: the base x axis is the tool's horizontal direction as seen from the base
    yaw_tool_in_base = float(np.arctan2(T_bt[1, 2], T_bt[0, 2]))
    yaw_tool_in_map = float(np.arctan2(T_mt[1, 2], T_mt[0, 2]))
    yaw = float(wrap_angle(yaw_tool_in_map - yaw_tool_in_base))
    c, s = np.cos(yaw), np.sin(yaw)
    off = np.array([c * T_bt[0, 3] - s * T_bt[1, 3], s * T_bt[0, 3] + c * T_bt[1, 3]])
    xy = T_mt[:2, 3] - off
    return np.array([xy[0], xy[1], yaw])
