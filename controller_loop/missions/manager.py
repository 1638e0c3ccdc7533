"""The high-level manager (paper Sec. III, Fig. 2): a state machine over goals — dots to place
and base poses to reach — that switches modes by the distance to the target.

Per dot (:class:`DotGoal`)::

    navigate ──► approach ──► hal ──► adjust ──► place ──► retract ──► (next goal)
    RRT* path,   whole-body    6 head     to the       along the    back off
    MPC base     MPC to the    poses,     corrected    tool axis    the wall
    tracking     pre-HAL pose  solve      pose         to contact

- **navigate**: RRT* (:class:`NavigationPlanner`) from the believed base pose to a staging
  pose ``staging_m`` behind the HAL stance, over the occupancy grid of the as-planned model,
  updated from every LiDAR sweep (:attr:`RobotState.scan`); the footprint (base + the carried
  arm) is checked along the remaining path at each update and the path replanned on a
  predicted collision. A base whose bare footprint overlaps an obstacle where it stands (no
  path can start there) backs up straight first, the shortest of ``escape_backup_m`` that
  frees it. The MPC tracks the timed path (alpha = 0) with the arm carried in the
  approach posture. Switch to **approach** when the believed tool is within ``approach_m`` of
  its target and the base heading within ``approach_heading_deg`` (or the path is done).
- **approach**: the whole-body MPC (alpha = 1) brings the tool to the pre-HAL pose (the dot's
  tool pose ``standoff_m`` back along the tool axis); the posture term x_d is the IK posture
  of that pose at the stance. Switch to **hal** within ``hal_switch_m`` / ``hal_switch_deg``
  (or when the MPC stalls close enough, see :class:`ManagerConfig`).
- **hal**: the base stops; once still, the routine is planned on the as-planned model with
  the believed calibration from the LiDAR estimate (the paper's 6 poses: 2-5 deg rotations of
  the head, :func:`waco_tools.hal.planning.plan_hal` with the task's head roll, or the
  searched roll with ``hal_routine='planned'``); the arm (position mode, pose interpolation +
  IK + ruckig) visits each pose, waits until still and dwells for ``dwell_readings`` laser
  readings; one ``'hal_episode'`` event lists the windows; HAL is solved live
  (:func:`~waco_tools.hal.solver.solve_hal`, translation only, Cauchy). A paired experiment
  (``heads``, ``head_routines``) may measure both routines from the same stance, each once
  (see :class:`Manager`), placing its heads' dots in between.
- **adjust**: pose interpolation to the pre-contact pose ``pre_contact_m`` in front of the
  dot, computed with the HAL-corrected base pose, at the head roll the routine measured at
  (the marker lies on the roll axis: the dot does not depend on the roll, and turning the
  wrist back to the task's roll would cost about 2 s; the task's roll when the rolled pose is
  out of reach).
- **place**: along the tool axis at ``place_speed_m_s`` until the spring marker reports
  contact (at most ``press_m`` past the dot); hold ``contact_hold_s``; emit ``'dot_placed'``
  with the tool pose the robot believes (the simulation measures the tip with the total
  station).
- **retract**: back to the standoff pose (at the placing roll); before the next goal the base
  backs off ``backoff_m``.

A :class:`PoseGoal` is only navigate (the robot "leaves" to a new start). Every transition is
a ``'state'`` event ``{from, to, reason}``; ``pause()`` / ``resume()`` / ``abort()`` (or
scripted :class:`Command` s) stop the robot, resume the interrupted phase from where the robot
is (navigation replans, the HAL routine restarts, arm motions are replanned) or end the
mission. A dot that cannot be done (no path, HAL degenerate, no contact, a phase timeout) is
reported ``'failed'`` with a reason and the manager goes on with the next goal.
"""

from __future__ import annotations

import enum
import logging
import math
import time
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from controller_loop.errors import LoopError, PlanningError
from controller_loop.mission import ArmRefMode, MissionEvent, References, RobotState
from controller_loop.missions.site import Site
from controller_loop.planning.interpolation import (
    JointLimits,
    JointTrajectory,
    TimeScaling,
    ik_along,
    interpolate_poses,
    plan_pose_motion,
    quintic_profile,
)
from controller_loop.planning.mpc import (
    MpcConfig,
    MpcLimits,
    MpcWeights,
    WholeBodyMpc,
    state_vector,
)
from controller_loop.planning.occupancy import (
    Footprint,
    OccupancyConfig,
    OccupancyGrid,
    footprint_collides_any,
)
from controller_loop.planning.paths import BaseTrajectory, PathClock, angle_diff
from controller_loop.planning.rrt_star import FootprintChecker, NavigationPlanner, RrtStarConfig
from waco_tools.errors import HalError, RobotError
from waco_tools.geometry import inv_T, planar_T, yaw_of
from waco_tools.hal.planning import HalPlanConfig, hal_stance, plan_hal
from waco_tools.hal.replay import hal_result_dict
from waco_tools.hal.solver import HalConfig, HalPose, HalResult, solve_hal
from waco_tools.robot.description import (
    EE_FRAME,
    READY_POSTURE_RAD,
    TOOL_TIP_FRAME,
    load_description,
)
from waco_tools.robot.kinematics import ArmKinematics
from waco_tools.scenario.schema import SensorHeadCalibration
from waco_tools.tasks import TaskPose

log = logging.getLogger(__name__)

#: the HAL routines: the paper's (the task's head roll) and waco's planned one (the searched
#: roll with the smallest predicted error, :func:`waco_tools.hal.planning.plan_hal`)
HalRoutineName = Literal["paper", "planned"]
HAL_ROUTINES: tuple[HalRoutineName, ...] = ("paper", "planned")

F64 = NDArray[np.float64]
_NS = 1_000_000_000


class Phase(enum.Enum):
    IDLE = "idle"
    STARTUP = "startup"  # waiting for the first localization fix
    BACKOFF = "backoff"  # reversing away from the wall before the next goal
    NAVIGATE = "navigate"
    APPROACH = "approach"
    HAL = "hal"
    ADJUST = "adjust"
    PLACE = "place"
    RETRACT = "retract"
    PAUSED = "paused"
    DONE = "done"
    ABORTED = "aborted"


class CommandKind(enum.Enum):
    PAUSE = "pause"
    RESUME = "resume"
    ABORT = "abort"


@dataclass(frozen=True)
class Command:
    """An operator command at ``at_s`` seconds of robot time."""

    at_s: float
    kind: CommandKind


@dataclass(frozen=True)
class ManagerConfig:
    """Manager settings. Lengths [m], speeds [m/s], angles [deg] unless named ``_rad``."""

    rate_hz: float = 100.0
    # ---- navigation
    # the timed base path: each turn and segment a rest-to-rest motion at these nominal rates
    # and the base controller's acceleration limits (a reference the base can follow, so the
    # MPC tracks it closely: see mpc below)
    nav_speed_m_s: float = 0.8
    nav_yaw_rate_rad_s: float = 1.2
    nav_accel_m_s2: float = 1.0
    nav_alpha_rad_s2: float = 2.0
    staging_m: float = 0.35  # navigation goal: this far behind the HAL stance
    approach_m: float = 0.5  # tool this close to its target (and heading aligned): approach
    approach_heading_deg: float = 15.0
    arrive_m: float = 0.15  # a pose goal is reached within this ...
    arrive_heading_deg: float = 10.0  # ... and this
    # navigating, a base that made no progress for nav_stall_s (along its path by
    # nav_progress_s, or toward the goal by nav_progress_m or nav_progress_deg) replans from
    # where it is, at most end_replans times per goal
    nav_stall_s: float = 1.0
    nav_progress_s: float = 0.1
    nav_progress_m: float = 0.02
    nav_progress_deg: float = 2.0
    end_replans: int = 3
    # the footprint (base + carried arm) is grown by this for planning, and by the smaller
    # check margin when the remaining path is checked at map updates: the hysteresis keeps a
    # path that hugs obstacles from being replanned at every flipped cell
    footprint_margin_m: float = 0.15
    check_margin_m: float = 0.08
    # a collision predicted within replan_now_m of the robot replans at most every
    # replan_near_interval_s (a base standing close to an obstacle would otherwise replan at
    # every sweep while it turns away), farther ones at most every replan_interval_s (the map
    # is still discovering the obstacle: a path planned around what is seen of it would be
    # replanned again at the next sweep)
    replan_now_m: float = 1.5
    replan_interval_s: float = 1.0
    replan_near_interval_s: float = 0.5
    # RRT* budget for planning in the loop: with the carried arm's long footprint an
    # iteration costs 2-8 ms (footprint checks near walls), rewiring iterations more. Measured
    # in the quick room (3.5 m around a box): refining 300 iterations after the first path
    # (the planner's default) took 1.7-2.6 s for paths 0.5 % shorter than refining 25
    # (0.25-0.7 s) once shortcut; a search that cannot succeed stops after 1500 iterations
    rrt: RrtStarConfig = field(
        default_factory=lambda: RrtStarConfig(
            max_iterations=1500, refine_iterations=25, optimality_gap=0.1
        )
    )
    occupancy: OccupancyConfig = field(
        default_factory=lambda: OccupancyConfig(max_clear_range_m=4.0)
    )
    scan_stride: int = 1  # every n-th point of a sweep (as the robot computer gives it)
    # ---- whole-body approach (MPC)
    # Q_j (base-path tracking, alpha = 0): with unit weights on pose error and input the 1 s
    # horizon tracks like a first-order lag of ~1.3 s (0.8 m behind at 0.6 m/s, then creeping
    # 0.02 m/s toward the path's end for seconds); 16 on x, y and yaw makes it ~0.25 s. With
    # the rest-to-rest timing above, six paper-site experiments navigated 56 s instead of 68
    mpc: MpcConfig = field(
        default_factory=lambda: MpcConfig(
            nominal_ee_speed_m_s=0.35,
            limits=MpcLimits(v_max_m_s=0.85, omega_max_rad_s=1.3),
            weights=MpcWeights(Q_j=(16.0, 16.0, 16.0) + (1.0,) * 6),
        )
    )
    hal_switch_m: float = 0.05  # approach -> hal within this ...
    hal_switch_deg: float = 5.0  # ... and this
    stall_s: float = 1.0  # or when the error improved by less than stall_m over stall_s ...
    stall_m: float = 0.003
    stall_max_error_m: float = 0.12  # ... while closer than this
    # ---- standing still
    still_v_m_s: float = 0.005
    still_omega_rad_s: float = 0.01
    still_arm_rad_s: float = 0.003
    still_s: float = 0.1
    # ---- HAL routine
    hal_routine: HalRoutineName = "paper"
    standoff_m: float = 0.05  # tool tip in front of the dot during HAL
    dwell_readings: int = 5  # laser readings averaged per pose (20 Hz: 0.25 s)
    settle_min_s: float = 0.05
    settle_max_s: float = 1.0
    hal: HalConfig = field(default_factory=HalConfig)
    max_hal_correction_m: float = 0.05
    # ---- placing
    pre_contact_m: float = 0.015  # fine adjustment ends this far in front of the dot
    press_m: float = 0.01  # the place move ends this far past the dot (no contact: failed)
    place_speed_m_s: float = 0.025  # mean speed of the place move
    contact_hold_s: float = 0.1
    # ---- arm motions (stationary base): URDF velocity limits x scale, accel, jerk. Measured
    # on the paper site's B.4 and C.4 experiments (2026-12-14): 6 rad/s^2 and 100 rad/s^3
    # instead of 4 and 40 moved the head between HAL poses in ~0.35 s instead of ~0.5 s (the
    # two routines' HAL phases 9.8 and 11.6 s instead of 11.2 and 13.0), dots as accurate
    arm_velocity_scale: float = 0.9
    arm_acceleration_rad_s2: float = 6.0
    arm_jerk_rad_s3: float = 100.0
    # ---- leaving
    backoff_m: float = 0.5
    # navigating, a base whose bare footprint overlaps an obstacle backs up straight by the
    # shortest of these that frees it (then plans again), at most escapes times per goal
    escape_backup_m: tuple[float, ...] = (0.15, 0.3, 0.45, 0.6)
    escapes: int = 3
    backoff_speed_m_s: float = 0.3
    # ---- time-outs [s]
    localize_timeout_s: float = 3.0
    nav_timeout_extra_s: float = 20.0  # on top of twice the path's nominal duration
    approach_timeout_s: float = 10.0
    still_timeout_s: float = 3.0
    hal_timeout_s: float = 30.0
    arm_motion_timeout_s: float = 10.0


@dataclass(frozen=True)
class DotGoal:
    """Place one dot. ``allow_obstacles``: the planned paths of this goal are offered to the
    simulation for dropping scenario obstacles (the experiment's loops)."""

    task: TaskPose
    allow_obstacles: bool = False
    label: str = ""


@dataclass(frozen=True)
class PoseGoal:
    """Drive the base to a planar pose (x [m], y [m], yaw [rad]) [map]."""

    pose: tuple[float, float, float]
    allow_obstacles: bool = False
    label: str = ""


Goal = DotGoal | PoseGoal


@dataclass(frozen=True)
class DotPlan:
    """The geometry of one dot, from its task pose [map] and the arm's kinematics."""

    task: TaskPose
    stance: F64  # (x, y, yaw): base pose holding the tool at the standoff pose
    staging: F64  # (x, y, yaw): navigation goal, staging_m behind the stance
    T_map_standoff: F64  # tool pose of the HAL routine's centre (the approach target)
    T_map_pre: F64  # pre-contact tool pose
    T_map_press: F64  # end of the place move (press_m past the dot)
    q_approach_rad: F64  # IK posture of the standoff pose at the stance (MPC x_d, carry)


@dataclass
class DotResult:
    """What happened to one dot."""

    dot_id: str
    location: str
    status: str  # 'placed' or 'failed'
    reason: str
    stamp_ns: int
    T_map_tool: F64  # the tool pose the robot believes (placed) / commanded (failed)
    hal: dict[str, Any] | None = None
    phase_s: dict[str, float] = field(default_factory=dict)
    label: str = ""
    head: str = ""  # the head calibration the placement used (paired experiments)


def _Tz(d_m: float) -> F64:
    T = np.eye(4)
    T[2, 3] = d_m
    return T


def carry_footprint(kin: ArmKinematics, q_carry_rad: ArrayLike, margin_m: float = 0.1) -> Footprint:
    """The base rectangle grown by ``margin_m``, reaching forward to the tool tip of the carry
    posture (+ margin): what must stay free while the base drives with the arm out."""
    desc = load_description()
    base = Footprint.from_description(desc, margin_m)
    frames = kin.fk_frames(np.asarray(q_carry_rad, dtype=float), (EE_FRAME, TOOL_TIP_FRAME))
    x = max(T[0, 3] for T in frames.values()) + margin_m
    y = max(abs(T[1, 3]) for T in frames.values()) + margin_m
    return Footprint(base.xmin_m, min(base.ymin_m, -y), max(base.xmax_m, x), max(base.ymax_m, y))


def plan_dot(
    task: TaskPose, kin: ArmKinematics, cfg: ManagerConfig, floor_z_m: float = 0.0
) -> DotPlan:
    """Stance, staging pose and tool poses of ``task``; raises :class:`RobotError` naming the
    task when the arm cannot hold the standoff pose or reach the dot from the stance."""
    T_stance = hal_stance(task, standoff_m=cfg.standoff_m, kinematics=kin, floor_z_m=floor_z_m)
    yaw = yaw_of(T_stance)
    stance = np.array([T_stance[0, 3], T_stance[1, 3], yaw])
    staging = stance - cfg.staging_m * np.array([np.cos(yaw), np.sin(yaw), 0.0])
    T_dot = np.asarray(task.T_map_tool, dtype=float)
    T_standoff = T_dot @ _Tz(-cfg.standoff_m)
    T_pre = T_dot @ _Tz(-cfg.pre_contact_m)
    T_press = T_dot @ _Tz(cfg.press_m)
    T_base_map = inv_T(T_stance)
    q_seed = np.asarray(READY_POSTURE_RAD, dtype=float)
    ik = kin.ik(T_base_map @ T_standoff, q_seed, TOOL_TIP_FRAME, tol_m=1e-6, tol_rad=1e-6)
    if not ik.converged:
        raise RobotError(
            f"task {task.task_id!r} dot {task.dot_id}: out of reach (the arm cannot hold the "
            f"tool {cfg.standoff_m * 1e3:.0f} mm in front of the dot from any stance: IK error "
            f"{ik.position_error_m * 1e3:.1f} mm)"
        )
    ik2 = kin.ik(T_base_map @ T_press, ik.q_rad, TOOL_TIP_FRAME, tol_m=1e-6, tol_rad=1e-6)
    if not ik2.converged:
        raise RobotError(
            f"task {task.task_id!r} dot {task.dot_id}: out of reach (cannot press the tool on "
            "the dot from the stance)"
        )
    return DotPlan(task, stance, staging, T_standoff, T_pre, T_press, ik.q_rad)


def line_trajectory(
    kin: ArmKinematics,
    q_start_rad: F64,
    T_base_a: F64,
    T_base_b: F64,
    duration_s: float,
    *,
    frame: str = TOOL_TIP_FRAME,
    rate_hz: float = 100.0,
    step_m: float = 0.002,
) -> JointTrajectory:
    """Joint trajectory moving ``frame`` on the straight line a -> b [base_link] in
    ``duration_s`` with the quintic profile (zero velocity and acceleration at both ends)."""
    d = float(np.linalg.norm(T_base_b[:3, 3] - T_base_a[:3, 3]))
    m = max(4, int(np.ceil(d / step_m)))
    s = np.linspace(0.0, 1.0, m + 1)
    Q, _, _ = ik_along(kin, interpolate_poses(T_base_a, T_base_b, s)[1:], q_start_rad, frame)
    spline = CubicSpline(s, np.vstack([q_start_rad, Q]))
    n = max(2, int(np.ceil(duration_s * rate_hz)) + 1)
    t = np.linspace(0.0, duration_s, n)
    ss, ds, dds = quintic_profile(t / duration_s)
    sd, sdd = ds / duration_s, dds / duration_s**2
    c1, c2 = spline(ss, 1), spline(ss, 2)
    return JointTrajectory(
        t, spline(ss), c1 * sd[:, None], c2 * (sd**2)[:, None] + c1 * sdd[:, None],
        TimeScaling.QUINTIC,
    )  # fmt: skip


class _StartBlockedError(Exception):
    """Navigation cannot plan: even the bare carried footprint overlaps an obstacle where the
    base stands (it drifted into a planning margin near an obstacle it turned past); backing
    up ``distance_m`` straight frees it."""

    def __init__(self, distance_m: float) -> None:
        super().__init__(f"start pose in collision: backing up {distance_m:.2f} m frees it")
        self.distance_m = distance_m


class _GoalFailedError(Exception):
    """A dot (or pose goal) cannot be done: the reason goes into its 'failed' report.

    Raised while placing (adjust, place) it fails the current head's placement only (a paired
    experiment goes on with the next head) unless ``whole_dot``."""

    def __init__(self, reason: str, *, whole_dot: bool = False) -> None:
        super().__init__(reason)
        self.whole_dot = whole_dot


@dataclass
class _ArmMove:
    trajectory: JointTrajectory
    t0_ns: int

    def refs(self, t_ns: int) -> References:
        tr = self.trajectory
        t = (t_ns - self.t0_ns) / _NS
        tt = float(np.clip(t, 0.0, tr.duration_s))
        q = tr.at(tt)
        v = np.array([np.interp(tt, tr.stamps_s, tr.qd_rad_s[:, j]) for j in range(6)])
        if t >= tr.duration_s:
            v[:] = 0.0
        return References(arm_mode=ArmRefMode.POSITION, arm_position_rad=q, arm_velocity_rad_s=v)

    def done(self, t_ns: int) -> bool:
        return (t_ns - self.t0_ns) / _NS >= self.trajectory.duration_s


class Manager:
    """The high-level manager over ``goals`` (a :class:`~controller_loop.mission.Mission`).

    ``site``: the as-planned model (HAL ray casts, occupancy); ``calibration``: the believed
    laser extrinsics; ``T_map_base_start``: the operator's start, used as the base belief
    (with wheel odometry) until localization has a fix or if it never gets one.

    ``heads`` (optional, a paired experiment): named sensor-head calibrations. The HAL
    readings of each dot are then solved once per head, and one dot is placed per head from
    the same approach (adjust -> place -> retract, repeated; the order alternates with the
    dot's index so that neither head always goes first). Each placement is reported with its
    head's name. ``calibration`` still plans the HAL poses and decides whether HAL succeeded.

    ``head_routines`` (optional, name -> ``'paper'`` | ``'planned'``): the HAL routine each
    head's readings come from (default ``config.hal_routine``). The dot's routines are planned
    together; each distinct head roll is measured once from the same approach and solved for
    the heads of the routines that chose it (on the paper site the planned routine keeps the
    paper's roll at A). The measurements alternate their order with the dot's index, like the
    heads.
    """

    def __init__(
        self,
        goals: Sequence[Goal],
        site: Site,
        calibration: SensorHeadCalibration,
        T_map_base_start: F64,
        config: ManagerConfig | None = None,
        *,
        commands: Sequence[Command] = (),
        kinematics: ArmKinematics | None = None,
        plans: dict[str, DotPlan] | None = None,
        heads: Sequence[tuple[str, SensorHeadCalibration]] = (),
        head_routines: Mapping[str, str] | None = None,
    ) -> None:
        self.cfg = cfg = config or ManagerConfig()
        names = [n for n, _ in heads]
        if len(set(names)) != len(names) or any(not n for n in names):
            raise LoopError(
                f"manager: head calibration names must be unique and non-empty: {names}"
            )
        routines = dict(head_routines or {})
        unknown = sorted(set(routines) - set(names))
        if unknown:
            raise LoopError(f"manager: head_routines name heads that do not exist: {unknown}")
        bad = sorted({r for r in routines.values() if r not in HAL_ROUTINES})
        if bad:
            raise LoopError(f"manager: HAL routines must be one of {HAL_ROUTINES}, got {bad}")
        self.heads: list[tuple[str, SensorHeadCalibration]] = list(heads) or [("", calibration)]
        # the HAL routine of each head (index into self.heads), in the order of first use
        self.head_routine = [routines.get(n, cfg.hal_routine) for n, _ in self.heads]
        self.routines = list(dict.fromkeys(self.head_routine))
        self._head = 0  # index into the current dot's head order
        # this dot's HAL measurements, (routine names, head roll [deg], flange poses [base]) in
        # measuring order, and the one being measured; whether the dot has failed as a whole
        self._groups: list[tuple[list[str], float, tuple[F64, ...]]] | None = None
        self._group = 0
        self._dot_over = False
        self._first_result = 0  # self.results[i:] are the current goal's
        self._escapes = 0  # backups out of an obstacle's footprint for the current goal
        self.rate_hz = cfg.rate_hz
        self.site = site
        self.calibration = calibration
        self.kin = kinematics or ArmKinematics()
        self.T_start = np.asarray(T_map_base_start, dtype=float)
        self.goals = list(goals)
        self.plans: dict[str, DotPlan] = dict(plans or {})
        for g in self.goals:
            if isinstance(g, DotGoal) and g.task.dot_id not in self.plans:
                self.plans[g.task.dot_id] = plan_dot(g.task, self.kin, cfg, site.floor_z_m)
        self.commands = deque(sorted(commands, key=lambda c: c.at_s))
        self.grid: OccupancyGrid = site.occupancy(cfg.occupancy)
        self.mpc = WholeBodyMpc(cfg.mpc, self.kin)
        self.limits = JointLimits.from_description(
            cfg.arm_velocity_scale, cfg.arm_acceleration_rad_s2, cfg.arm_jerk_rad_s3
        )
        self._footprints: dict[str, Footprint] = {}
        self.results: list[DotResult] = []
        self.phase = Phase.IDLE
        self._events: list[MissionEvent] = []
        self._k = -1  # current goal
        self._paused_phase: Phase | None = None
        self._pending_commands: list[CommandKind] = []
        self._t_ns = 0
        self._phase_t0_ns = 0
        self._goal_t0_ns = 0
        self._phase_s: dict[str, float] = {}
        self._at_wall = False
        self._odom_fallback = False
        self._reported = False
        self._hal_done: _HalRoutine | None = None
        self._last_scan_ns = -1
        self._last_replan_ns = -(1 << 62)
        self.finished_ns: int | None = None
        # timing inside the loop (wall clock)
        self.timings: dict[str, list[float]] = {
            "rrt_s": [], "map_update_s": [], "path_check_s": [], "hal_plan_s": [],
            "hal_solve_s": [], "arm_plan_s": [],
        }  # fmt: skip
        self.replans = 0
        self._reset_phase_data()

    # ================================================================== Mission protocol
    @property
    def finished(self) -> bool:
        return self.phase in (Phase.DONE, Phase.ABORTED)

    @property
    def duration_hint_s(self) -> float | None:
        """An upper bound on the mission's duration (the runner stops when it finishes)."""
        total = self.cfg.localize_timeout_s + 5.0
        for g in self.goals:
            total += 150.0 if isinstance(g, DotGoal) else 90.0
        return total

    def poll_events(self) -> list[MissionEvent]:
        out, self._events = self._events, []
        return out

    # ------------------------------------------------------------------ operator
    def pause(self) -> None:
        """Stop where the robot is (base stopped, arm held) until :meth:`resume`."""
        self._pending_commands.append(CommandKind.PAUSE)

    def resume(self) -> None:
        """Continue the interrupted phase from where the robot is now."""
        self._pending_commands.append(CommandKind.RESUME)

    def abort(self) -> None:
        """End the mission: the current and the remaining dots are reported failed."""
        self._pending_commands.append(CommandKind.ABORT)

    # ------------------------------------------------------------------ update
    def update(self, state: RobotState) -> References:
        t = int(state.stamp_ns)
        self._t_ns = t
        while self.commands and self.commands[0].at_s * _NS <= t:
            self._pending_commands.append(self.commands.popleft().kind)
        for cmd in self._pending_commands:
            self._apply_command(cmd, state)
        self._pending_commands.clear()
        if self.phase is Phase.IDLE:
            self._goto(Phase.STARTUP, "mission start")
        if self.finished or self.phase is Phase.PAUSED:
            return References(arm_mode=ArmRefMode.HOLD)
        if state.safe_state is not None:
            self._abort_all(f"controller in safe state: {state.safe_state}")
            return References(arm_mode=ArmRefMode.HOLD)
        try:
            return self._step(state)
        except _GoalFailedError as err:
            return self._fail_goal(str(err), state, whole_dot=err.whole_dot)
        except PlanningError as err:
            return self._fail_goal(f"{self.phase.value}: {err}", state)

    # ================================================================== phases
    def _step(self, state: RobotState) -> References:
        t = self._t_ns
        phase = self.phase
        if phase is Phase.STARTUP:
            return self._startup(state)
        goal = self.goals[self._k]
        if isinstance(goal, DotGoal) and (t - self._goal_t0_ns) > self._dot_timeout_ns():
            raise _GoalFailedError(f"timeout in {phase.value}", whole_dot=True)
        if phase is Phase.BACKOFF:
            return self._backoff(state)
        if phase is Phase.NAVIGATE:
            try:
                return self._navigate(state)
            except _StartBlockedError as err:
                return self._escape(err.distance_m)
        if phase is Phase.APPROACH:
            return self._approach(state)
        if phase is Phase.HAL:
            return self._hal(state)
        if phase is Phase.ADJUST:
            return self._adjust(state)
        if phase is Phase.PLACE:
            return self._place(state)
        if phase is Phase.RETRACT:
            return self._retract(state)
        return References(arm_mode=ArmRefMode.HOLD)

    # ------------------------------------------------------------------ startup
    def _startup(self, state: RobotState) -> References:
        elapsed_s = (self._t_ns - self._phase_t0_ns) / _NS
        if state.T_map_base is None and elapsed_s < self.cfg.localize_timeout_s:
            return References(arm_mode=ArmRefMode.HOLD)
        if state.T_map_base is None:
            self._odom_fallback = True
            log.warning(
                "no localization fix after %.1f s: the base belief is the start pose and wheel "
                "odometry",
                elapsed_s,
            )
        self._next_goal(state, "localized" if not self._odom_fallback else "odometry only")
        return References(arm_mode=ArmRefMode.HOLD)

    def _belief(self, state: RobotState) -> F64:
        """T_map_base the robot believes: localization, else the start and wheel odometry."""
        if state.T_map_base is not None and not self._odom_fallback:
            return np.asarray(state.T_map_base, dtype=float)
        return np.asarray(self.T_start @ state.T_odom_base, dtype=float)

    def _planar(self, state: RobotState) -> F64:
        T = self._belief(state)
        return np.array([T[0, 3], T[1, 3], yaw_of(T)])

    # ------------------------------------------------------------------ goals
    def _next_goal(self, state: RobotState, reason: str) -> None:
        self._k += 1
        if self._k >= len(self.goals):
            self._goto(Phase.DONE, "all goals done")
            self.finished_ns = self._t_ns
            return
        self._goal_t0_ns = self._t_ns
        self._phase_s = {}
        self._reported = False
        self._hal_done = None
        self._groups, self._group, self._dot_over = None, 0, False
        self._escapes = 0
        self._first_result = len(self.results)
        self.mpc.reset()
        goal = self.goals[self._k]
        what = goal.task.dot_id if isinstance(goal, DotGoal) else goal.label or "pose"
        if self._at_wall:
            self._goto(Phase.BACKOFF, f"{what}: {reason}, backing off the wall")
        else:
            self._goto(Phase.NAVIGATE, f"{what}: {reason}")

    def _goal_name(self) -> str:
        goal = self.goals[self._k]
        return goal.task.dot_id if isinstance(goal, DotGoal) else goal.label or "pose"

    def _dot_timeout_ns(self) -> int:
        c = self.cfg
        budget = 120.0 + c.approach_timeout_s + c.hal_timeout_s + 3 * c.arm_motion_timeout_s
        # a paired experiment: each further routine and head's placement
        budget += (len(self.routines) - 1) * c.hal_timeout_s
        budget += (len(self.heads) - 1) * 2 * c.arm_motion_timeout_s
        return round(budget * _NS)

    def _plan(self) -> DotPlan:
        goal = self.goals[self._k]
        assert isinstance(goal, DotGoal)
        return self.plans[goal.task.dot_id]

    def _carry_posture(self) -> F64:
        goal = self.goals[self._k]
        if isinstance(goal, DotGoal):
            return self.plans[goal.task.dot_id].q_approach_rad
        return np.asarray(READY_POSTURE_RAD, dtype=float)

    def _footprint(self, margin_m: float | None = None) -> Footprint:
        q = self._carry_posture()
        m = self.cfg.footprint_margin_m if margin_m is None else margin_m
        key = f"{np.round(q, 3).tobytes().hex()}:{m}"
        fp = self._footprints.get(key)
        if fp is None:
            fp = carry_footprint(self.kin, q, m)
            self._footprints[key] = fp
        return fp

    # ------------------------------------------------------------------ transitions
    def _goto(self, phase: Phase, reason: str = "") -> None:
        old = self.phase
        now = self._t_ns
        if old not in (Phase.IDLE, Phase.PAUSED):
            key = old.value
            self._phase_s[key] = self._phase_s.get(key, 0.0) + (now - self._phase_t0_ns) / _NS
        self.phase = phase
        self._phase_t0_ns = now
        self._reset_phase_data()
        self._state_event(old, phase, reason)

    def _state_event(self, old: Phase, new: Phase, reason: str) -> None:
        data = {"from": old.value, "to": new.value, "reason": reason}
        self._events.append(MissionEvent(self._t_ns, "state", data))
        log.info("manager %.2f s: %s -> %s (%s)", self._t_ns / _NS, old.value, new.value, reason)

    def _reset_phase_data(self) -> None:
        self._nav: NavigationPlanner | None = None
        self._checker: FootprintChecker | None = None
        self._traj: BaseTrajectory | None = None
        self._clock: PathClock | None = None
        self._nav_deadline_ns = 0
        self._last_update_ns: int | None = None
        self._move: _ArmMove | None = None
        self._still_since: int | None = None
        self._errors: deque[tuple[int, float]] = deque()
        self._backoff_from: F64 | None = None  # (x, y, backward unit x, y) [odom]
        self._backup_m: float | None = None  # this backoff's distance (None: backoff_m)
        self._end_replans = 0
        # navigation progress: (since [ns], furthest along the path [s], closest to the goal
        # [m], smallest heading error [rad])
        self._nav_best: tuple[int, float, float, float] | None = None
        self._routine: _HalRoutine | None = None
        self._contact_ns: int | None = None
        self._hold_q: F64 | None = None

    def _apply_command(self, cmd: CommandKind, state: RobotState) -> None:
        if cmd is CommandKind.ABORT:
            if not self.finished:
                self._abort_all("aborted by the operator")
            return
        if cmd is CommandKind.PAUSE:
            if self.finished or self.phase in (Phase.PAUSED, Phase.IDLE):
                return
            self._paused_phase = self.phase
            self._goto(Phase.PAUSED, f"operator pause in {self.phase.value}")
            return
        if self.phase is not Phase.PAUSED or self._paused_phase is None:
            return
        back = self._paused_phase
        self._paused_phase = None
        self.mpc.reset()
        # the interrupted phase restarts from where the robot is (its plans are redone)
        self._goto(back, "operator resume")

    def _abort_all(self, reason: str) -> None:
        if self._k >= 0 and self._k < len(self.goals) and self.phase is not Phase.STARTUP:
            self._report_failure(reason)
        for g in self.goals[self._k + 1 :]:
            if isinstance(g, DotGoal):
                for head, _ in self.heads:
                    self._report(
                        g, "failed", reason, np.asarray(g.task.T_map_tool), None, head=head
                    )
        self._k = len(self.goals)
        self._goto(Phase.ABORTED, reason)
        self.finished_ns = self._t_ns

    def _report(
        self,
        goal: DotGoal,
        status: str,
        reason: str,
        T_map_tool: F64,
        hal: dict[str, Any] | None,
        *,
        head: str = "",
    ) -> None:
        dot = goal.task
        res = DotResult(
            dot.dot_id, dot.location, status, reason, self._t_ns, np.asarray(T_map_tool),
            hal, dict(self._phase_s), goal.label, head,
        )  # fmt: skip
        self.results.append(res)
        self._reported = True
        data = {
            "dot_id": dot.dot_id,
            "status": status,
            "reason": reason,
            "T_map_tool": np.asarray(T_map_tool).tolist(),
            "head": head,
        }
        self._events.append(MissionEvent(self._t_ns, "dot_placed", data))

    def _report_failure(self, reason: str, *, whole_dot: bool = True) -> None:
        """Report the current goal failed: with ``whole_dot``, every head (of a paired
        experiment) that has no report for this dot yet, else only the current head."""
        goal = self.goals[self._k]
        if not isinstance(goal, DotGoal):
            log.warning("pose goal %s failed: %s", goal.label, reason)
            return
        if whole_dot:
            done = {r.head for r in self.results[self._first_result :]}
            heads = [n for n, _ in self.heads if n not in done]
            self._dot_over = True
            if not heads:
                return
        elif self._reported:
            return
        else:
            heads = [self._head_result()[0]]
        log.warning("dot %s failed: %s", goal.task.dot_id, reason)
        for head in heads:
            self._report(goal, "failed", reason, np.asarray(goal.task.T_map_tool), None, head=head)

    def _fail_goal(self, reason: str, state: RobotState, *, whole_dot: bool = False) -> References:
        """Report the current goal failed and go on (retracting first if at the wall); a
        placing failure (adjust, place) fails only the current head's placement."""
        phase = self.phase
        self._report_failure(
            reason, whole_dot=whole_dot or phase not in (Phase.ADJUST, Phase.PLACE)
        )
        if phase in (Phase.HAL, Phase.ADJUST, Phase.PLACE):
            self._goto(Phase.RETRACT, f"{self._goal_name()} failed: {reason}")
            return References(arm_mode=ArmRefMode.HOLD)
        if phase is Phase.APPROACH:
            self._at_wall = True  # the arm may be out near the wall: back off first
        self._next_goal(state, f"previous goal failed ({reason})")
        return References(arm_mode=ArmRefMode.HOLD)

    # ------------------------------------------------------------------ backoff
    def _backoff(self, state: RobotState) -> References:
        T = np.asarray(state.T_odom_base, dtype=float)
        xy = T[:2, 3].copy()
        if self._backoff_from is None:
            # where it started and its backward direction (a base still rolling forward
            # when the backoff begins must not count that as backing off)
            self._backoff_from = np.r_[xy, -T[:2, 0] / max(float(np.hypot(*T[:2, 0])), 1e-9)]
        distance_m = self._backup_m if self._backup_m is not None else self.cfg.backoff_m
        start, back = self._backoff_from[:2], self._backoff_from[2:]
        if float((xy - start) @ back) >= distance_m:
            self._at_wall = False
            clear = "clear of the wall" if self._backup_m is None else "backed up"
            self._goto(Phase.NAVIGATE, f"{self._goal_name()}: {clear}")
            return References(arm_mode=ArmRefMode.HOLD)
        if (self._t_ns - self._phase_t0_ns) / _NS > 3.0 * distance_m / max(
            self.cfg.backoff_speed_m_s, 1e-3
        ) + 2.0:
            raise _GoalFailedError("backoff: the base does not move back")
        return References(base_v_m_s=-self.cfg.backoff_speed_m_s, arm_mode=ArmRefMode.HOLD)

    # ------------------------------------------------------------------ navigate
    def _nav_goal(self) -> tuple[F64, float]:
        goal = self.goals[self._k]
        if isinstance(goal, DotGoal):
            p = self.plans[goal.task.dot_id].staging
        else:
            p = np.asarray(goal.pose, dtype=float)
        return p[:2].copy(), float(p[2])

    def _start_navigation(self, pose: F64) -> None:
        self.mpc.reset()
        goal_xy, goal_yaw = self._nav_goal()
        self._nav = None
        self._checker = FootprintChecker(self.grid, self._footprint(self.cfg.check_margin_m))
        res = self._plan_from(pose, goal_xy, goal_yaw)
        self.timings["rrt_s"].append(res.planning_time_s)
        self._follow(res.path, "planned")

    def _plan_from(self, pose: F64, goal_xy: F64, goal_yaw: float) -> Any:
        """RRT* from the robot's pose. The robot may stand inside the planning margin of an
        obstacle (it drives on paths checked with the smaller check margin, and obstacles
        appear): then the start would count as a collision, or no turn out of it would be
        free, so it plans with the check margin, or with the bare carried footprint, instead
        (escaping close quarters). When even the bare footprint is stuck there, the base
        backs up first (:class:`_StartBlockedError`) if that frees it."""
        margins = (self.cfg.footprint_margin_m, self.cfg.check_margin_m, 0.0)
        for i, margin in enumerate(margins):
            nav = (
                self._nav
                if i == 0 and self._nav is not None
                else NavigationPlanner(self.grid, self._footprint(margin), self.cfg.rrt)
            )
            free = nav.checker.pose_free(pose) and _can_leave(nav.checker, pose)
            if i == len(margins) - 1 and not free:
                backup = self._escape_backup(pose, nav.checker)
                if backup is not None:
                    raise _StartBlockedError(backup)
            if free or i == len(margins) - 1:
                if i > 0:
                    log.info(
                        "%s: the base stands within %.2f m of an obstacle: planning with a "
                        "%.2f m margin", self._goal_name(), margins[0], margin,
                    )  # fmt: skip
                    # and checking with no more than that, or the start itself would count
                    # as a predicted collision at every map update
                    check = min(margin, self.cfg.check_margin_m)
                    self._checker = FootprintChecker(self.grid, self._footprint(check))
                self._nav = nav
                return nav.plan(pose, goal_xy, goal_yaw)
        raise AssertionError("unreachable")

    def _escape_backup(self, pose: F64, checker: FootprintChecker) -> float | None:
        """The shortest of ``escape_backup_m`` that, backing straight up from ``pose``, frees
        ``checker``'s footprint so that it can turn out (its rear half free all the way),
        or None (none does, or the escapes of this goal are used up)."""
        if self._escapes >= self.cfg.escapes:
            return None
        fp = checker.footprint
        back = -np.array([math.cos(pose[2]), math.sin(pose[2]), 0.0])
        rear = Footprint(fp.xmin_m, fp.ymin_m, 0.0, fp.ymax_m)
        step_m = self.grid.resolution_m
        for d in self.cfg.escape_backup_m:
            end = pose + d * back
            if not (checker.pose_free(end) and _can_leave(checker, end)):
                continue
            along = pose + np.linspace(0.0, d, max(2, math.ceil(d / step_m) + 1))[:, None] * back
            if not footprint_collides_any(self.grid, rear, along):
                return float(d)
        return None

    def _escape(self, distance_m: float) -> References:
        """Back up ``distance_m`` (a backoff), then plan again (see :class:`_StartBlockedError`)."""
        self._escapes += 1
        self._goto(
            Phase.BACKOFF,
            f"{self._goal_name()}: the base stands in an obstacle's footprint, backing up "
            f"{distance_m:.2f} m",
        )
        self._backup_m = distance_m
        return References(arm_mode=ArmRefMode.HOLD)

    def _follow(self, path: Any, how: str) -> None:
        c = self.cfg
        self._traj = BaseTrajectory.from_path(
            path, c.nav_speed_m_s, c.nav_yaw_rate_rad_s, c.nav_accel_m_s2, c.nav_alpha_rad_s2
        )
        self._clock = PathClock(self._traj)
        self._nav_best = None  # progress is measured along each new path
        self._nav_deadline_ns = self._t_ns + round(
            (2.0 * self._traj.duration_s + c.nav_timeout_extra_s) * _NS
        )
        goal = self.goals[self._k]
        data = {
            "path_xy": np.asarray(path.waypoints_xy_m).tolist(),
            "allow_obstacles": bool(goal.allow_obstacles),
            "goal": self._goal_name(),
        }
        self._events.append(MissionEvent(self._t_ns, "path_planned", data))
        log.info(
            "%s: path %s, %.2f m, %d waypoints, %.1f s nominal",
            self._goal_name(), how, path.length_m, len(path.waypoints_xy_m),
            self._traj.duration_s,
        )  # fmt: skip

    def _map_update(self, state: RobotState, pose: F64) -> None:
        scan = state.scan
        if scan is None or scan.stamp_ns == self._last_scan_ns:
            return
        self._last_scan_ns = scan.stamp_ns
        t0 = time.perf_counter()
        stride = max(1, self.cfg.scan_stride)
        upd = self.grid.update_from_scan(scan.points_map_m[::stride], scan.origin_map_m)
        t1 = time.perf_counter()
        self.timings["map_update_s"].append(t1 - t0)
        if self._nav is None or self._checker is None or upd.flipped_cells == 0:
            return
        # the remaining path checked with the check footprint, replanned with the planner's
        rest = self._nav.remaining(pose)
        hit = self._checker.first_collision(rest) if len(rest.waypoints_xy_m) > 1 else None
        self.timings["path_check_s"].append(time.perf_counter() - t1)
        if hit is None:
            return
        near = float(np.hypot(*(hit[:2] - pose[:2]))) < self.cfg.replan_now_m
        since_s = (self._t_ns - self._last_replan_ns) / _NS
        if since_s < (self.cfg.replan_near_interval_s if near else self.cfg.replan_interval_s):
            return
        self._last_replan_ns = self._t_ns
        goal_xy, goal_yaw = self._nav_goal()
        self._replan(
            pose, goal_xy, goal_yaw, f"collision predicted at ({hit[0]:.2f}, {hit[1]:.2f})"
        )

    def _replan(self, pose: F64, goal_xy: F64, goal_yaw: float, why: str) -> None:
        """Plan from ``pose`` to the goal again and follow the new path (event: ``why``)."""
        plan = self._plan_from(pose, goal_xy, goal_yaw)
        self.replans += 1
        self.timings["rrt_s"].append(plan.planning_time_s)
        self._state_event(Phase.NAVIGATE, Phase.NAVIGATE, f"{self._goal_name()}: replanned: {why}")
        self._follow(plan.path, "replanned")

    def _navigate(self, state: RobotState) -> References:
        pose = self._planar(state)
        q = np.asarray(state.arm_position_rad, dtype=float)
        if self._nav is None:
            self._start_navigation(pose)
        self._map_update(state, pose)
        assert self._traj is not None and self._clock is not None
        if self._t_ns > self._nav_deadline_ns:
            raise _GoalFailedError("navigation timeout")
        goal = self.goals[self._k]
        goal_xy, goal_yaw = self._nav_goal()
        dist = float(np.hypot(*(pose[:2] - goal_xy)))
        dyaw = abs(angle_diff(pose[2], goal_yaw))
        c = self.cfg
        if isinstance(goal, DotGoal):
            plan = self._plan()
            T_tool = self._belief(state) @ self.kin.fk(q, TOOL_TIP_FRAME)
            d_tool = float(np.linalg.norm(T_tool[:3, 3] - plan.T_map_standoff[:3, 3]))
            aligned = abs(angle_diff(pose[2], plan.stance[2])) < np.deg2rad(c.approach_heading_deg)
            arrived = self._clock.finished and dist < c.arrive_m
            if (d_tool < c.approach_m and aligned) or arrived:
                self.mpc.reset()
                self._goto(Phase.APPROACH, f"{goal.task.dot_id}: tool {d_tool:.2f} m from target")
                return self._approach(state)
        elif self._clock.finished and dist < c.arrive_m and dyaw < np.deg2rad(c.arrive_heading_deg):
            self._next_goal(state, f"{self._goal_name()} reached")
            return References(arm_mode=ArmRefMode.HOLD)
        if self._nav_stalled(dist, dyaw):
            # the base stopped short of the goal with the path's reference ahead of it (e.g.
            # beside the path's end: a skid-steer base cannot move sideways, and the MPC's 1 s
            # horizon sees no way there), or dithers there without getting closer: plan again
            # from here (turn, drive, turn), a few times
            if self._end_replans >= c.end_replans:
                raise _GoalFailedError(f"navigation: stopped {dist:.2f} m from the goal")
            self._end_replans += 1
            why = f"stopped {dist:.2f} m / {np.rad2deg(dyaw):.0f} deg from the goal"
            self._replan(pose, goal_xy, goal_yaw, why)
        dt = 0.0 if self._last_update_ns is None else (self._t_ns - self._last_update_ns) / _NS
        self._last_update_ns = self._t_ns
        t_ref = self._clock.update(pose, dt)
        ref = self.mpc.base_reference(self._traj, t_ref, self._carry_posture())
        sol = self.mpc.solve(state_vector(self._belief(state), q), ref, self._t_ns)
        return sol.references()

    def _nav_stalled(self, dist_m: float, dyaw_rad: float) -> bool:
        """No progress for ``nav_stall_s``: neither along the path (the clock's located
        time, by ``nav_progress_s``) nor toward the goal pose (by ``nav_progress_m`` or
        ``nav_progress_deg``). A base standing still makes none; so does one dithering in
        place above the standing-still thresholds (seen at a path's end beside the goal)."""
        c = self.cfg
        assert self._clock is not None
        t_path = self._clock.t_robot_s
        best = self._nav_best
        if (
            best is None
            or t_path > best[1] + c.nav_progress_s
            or dist_m < best[2] - c.nav_progress_m
            or dyaw_rad < best[3] - np.deg2rad(c.nav_progress_deg)
        ):
            self._nav_best = (
                (self._t_ns, t_path, dist_m, dyaw_rad)
                if best is None
                else (
                    self._t_ns,
                    max(t_path, best[1]),
                    min(dist_m, best[2]),
                    min(dyaw_rad, best[3]),
                )
            )
            return False
        return self._t_ns - best[0] >= c.nav_stall_s * _NS

    # ------------------------------------------------------------------ approach
    def _approach(self, state: RobotState) -> References:
        plan = self._plan()
        c = self.cfg
        T_base = self._belief(state)
        q = np.asarray(state.arm_position_rad, dtype=float)
        x0 = state_vector(T_base, q)
        T_tool = T_base @ self.kin.fk(q, TOOL_TIP_FRAME)
        err_m = float(np.linalg.norm(T_tool[:3, 3] - plan.T_map_standoff[:3, 3]))
        err_rad = float(
            Rotation.from_matrix(plan.T_map_standoff[:3, :3].T @ T_tool[:3, :3]).magnitude()
        )
        t = self._t_ns
        self._errors.append((t, err_m))
        while self._errors and t - self._errors[0][0] > c.stall_s * _NS:
            self._errors.popleft()
        elapsed_s = (t - self._phase_t0_ns) / _NS
        stalled = (
            elapsed_s > c.stall_s
            and self._errors[0][1] - err_m < c.stall_m
            and err_m < c.stall_max_error_m
        )
        # the base must not pass its stance toward the wall (the MPC knows no walls)
        ahead_m = float(
            (x0[:2] - plan.stance[:2]) @ np.array([np.cos(plan.stance[2]), np.sin(plan.stance[2])])
        )
        close = err_m < c.hal_switch_m and err_rad < np.deg2rad(c.hal_switch_deg)
        if close or stalled or ahead_m > 0.1:
            if err_m > c.stall_max_error_m:
                raise _GoalFailedError(
                    f"approach: base past its stance, tool {err_m * 1e3:.0f} mm off"
                )
            why = "within reach" if close else ("stalled" if stalled else "base at its stance")
            self._goto(
                Phase.HAL,
                f"{plan.task.dot_id}: {why}, tool {err_m * 1e3:.0f} mm / "
                f"{np.rad2deg(err_rad):.1f} deg from the pre-HAL pose",
            )
            return self._hal(state)
        if elapsed_s > c.approach_timeout_s:
            raise _GoalFailedError(f"approach timeout, tool {err_m * 1e3:.0f} mm off")
        ref = self.mpc.ee_reference(x0, plan.T_map_standoff, plan.q_approach_rad)
        return self.mpc.solve(x0, ref, t).references()

    # ------------------------------------------------------------------ standing still
    def _still(self, state: RobotState) -> bool:
        c = self.cfg
        still = (
            abs(state.base_velocity_m_s) < c.still_v_m_s
            and abs(state.base_omega_rad_s) < c.still_omega_rad_s
            and float(np.max(np.abs(state.arm_velocity_rad_s))) < c.still_arm_rad_s
        )
        if not still:
            self._still_since = None
            return False
        if self._still_since is None:
            self._still_since = self._t_ns
        return (self._t_ns - self._still_since) / _NS >= c.still_s

    def _hold(self, state: RobotState) -> References:
        if self._hold_q is None:
            self._hold_q = np.asarray(state.arm_position_rad, dtype=float).copy()
        return References(arm_mode=ArmRefMode.POSITION, arm_position_rad=self._hold_q.copy())

    def _arm_motion(
        self, state: RobotState, T_base_goal: F64, frame: str = TOOL_TIP_FRAME
    ) -> _ArmMove:
        t0 = time.perf_counter()
        q = np.asarray(state.arm_position_rad, dtype=float)
        try:
            plan = plan_pose_motion(
                self.kin, q, T_base_goal, frame=frame, limits=self.limits,
                rate_hz=self.cfg.rate_hz,
            )  # fmt: skip
        except PlanningError as err:
            raise _GoalFailedError(f"unreachable: {err}") from err
        finally:
            self.timings["arm_plan_s"].append(time.perf_counter() - t0)
        return _ArmMove(plan.trajectory, self._t_ns)

    # ------------------------------------------------------------------ HAL
    def _hal(self, state: RobotState) -> References:
        c = self.cfg
        plan = self._plan()
        if self._routine is None:
            if not self._still(state):
                if (self._t_ns - self._phase_t0_ns) / _NS > c.still_timeout_s:
                    raise _GoalFailedError("hal: the robot does not stand still")
                return self._hold(state)
            T_init = self._belief(state)
            if self._groups is None:  # the dot's first routine: plan them all
                t0 = time.perf_counter()
                try:
                    self._groups = self._plan_hal(plan, T_init)
                except HalError as err:
                    raise _GoalFailedError(f"hal: {err}") from err
                finally:
                    self.timings["hal_plan_s"].append(time.perf_counter() - t0)
            names, roll_deg, T_base_ee = self._groups[self._group]
            self._routine = _HalRoutine(
                T_init, [T_init @ T for T in T_base_ee], self._t_ns, routines=names,
                roll_offset_rad=math.radians(roll_deg - _head_roll_deg(plan.task)),
            )  # fmt: skip
            log.debug("HAL %s: standing still after %.2f s", plan.task.dot_id,
                      (self._t_ns - self._phase_t0_ns) / _NS)  # fmt: skip
        hal = self._routine
        if (self._t_ns - hal.t0_ns) / _NS > c.hal_timeout_s:
            raise _GoalFailedError("hal: routine timeout")
        k = hal.pose
        if hal.step == "move":
            if self._move is None:
                self._move = self._arm_motion(state, inv_T(hal.T_init) @ hal.T_map_ee[k], EE_FRAME)
            refs = self._move.refs(self._t_ns)
            if self._move.done(self._t_ns):
                hal.step = "settle"
                log.debug("HAL pose %d: moved in %.2f s", k, self._move.trajectory.duration_s)
                hal.step_t0_ns = self._t_ns
                self._hold_q = np.asarray(refs.arm_position_rad, dtype=float)
                self._still_since = None
            return refs
        if hal.step == "settle":
            waited = (self._t_ns - hal.step_t0_ns) / _NS
            arm_still = float(np.max(np.abs(state.arm_velocity_rad_s))) < c.still_arm_rad_s
            if (waited >= c.settle_min_s and arm_still) or waited >= c.settle_max_s:
                hal.step = "dwell"
                log.debug("HAL pose %d: settled in %.2f s", k, waited)
                hal.step_t0_ns = self._t_ns
                hal.ranges, hal.qs = [], []
                hal.last_laser_ns = state.laser_stamp_ns
            return self._hold(state)
        # dwell: average the readings measured inside the window and the arm angles
        hal.qs.append(np.asarray(state.arm_position_rad, dtype=float).copy())
        if state.laser_stamp_ns > hal.last_laser_ns and state.laser_stamp_ns >= hal.step_t0_ns:
            hal.ranges.append(np.asarray(state.laser_range_m, dtype=float).copy())
            hal.last_laser_ns = state.laser_stamp_ns
        if len(hal.ranges) >= c.dwell_readings:
            hal.windows.append((hal.step_t0_ns, self._t_ns))
            R = np.asarray(hal.ranges)
            with np.errstate(invalid="ignore"):
                valid = np.isfinite(R)
                n = valid.sum(axis=0)
                mean = np.where(n >= 3, np.nansum(R, axis=0) / np.maximum(n, 1), np.nan)
            q_mean = np.mean(np.asarray(hal.qs), axis=0)
            hal.poses.append(HalPose(self.kin.fk(q_mean, EE_FRAME), mean))
            self._move = None
            self._hold_q = None
            if len(hal.poses) == len(hal.T_map_ee):
                return self._solve_hal(state, plan)
            hal.pose += 1
            hal.step = "move"
        return self._hold(state)

    def _plan_hal(
        self, plan: DotPlan, T_init: F64
    ) -> list[tuple[list[str], float, tuple[F64, ...]]]:
        """The dot's HAL measurements for the base believed at ``T_init``: (the routines it
        serves, its head roll [deg], its flange poses [base]) each, in measuring order.
        Routines that plan the same head roll share one measurement (the planned routine may
        choose the paper's roll)."""
        roll = _head_roll_deg(plan.task)
        hcfg = HalPlanConfig(standoff_m=self.cfg.standoff_m)
        if "planned" not in self.routines:  # the paper's roll only
            hcfg = hcfg.model_copy(update={"rolls_deg": (roll,)})
        hp = plan_hal(
            plan.task, self.calibration, self.site.caster, hcfg, T_map_base=T_init,
            head_roll_deg=roll, kinematics=self.kin,
        )  # fmt: skip
        groups: list[tuple[list[str], float, tuple[F64, ...]]] = []
        for name in self.routines:
            option = hp.chosen if name == "planned" else hp.hand_designed
            if not option.feasible:  # the paper's roll, when the search chose another one
                raise HalError(f"task {plan.task.dot_id}: the paper's routine: {option.reason}")
            same = [g for g in groups if g[1] == option.roll_deg]
            if same:
                same[0][0].append(name)
            else:
                groups.append(([name], option.roll_deg, option.T_base_ee))
        return groups if plan.task.index % 2 == 0 else groups[::-1]

    def _solve_hal(self, state: RobotState, plan: DotPlan) -> References:
        hal = self._routine
        assert hal is not None
        self._events.append(
            MissionEvent(
                self._t_ns,
                "hal_episode",
                {
                    "task_id": plan.task.dot_id,
                    "windows_ns": [[a, b] for a, b in hal.windows],
                    "T_map_base_init": hal.T_init.tolist(),
                },
            )
        )
        t0 = time.perf_counter()
        try:
            result = solve_hal(hal.T_init, hal.poses, self.calibration, self.site.caster,
                               self.cfg.hal)  # fmt: skip
        except HalError as err:
            raise _GoalFailedError(f"hal: {err}") from err
        finally:
            self.timings["hal_solve_s"].append(time.perf_counter() - t0)
        summary = hal_result_dict(plan.task.dot_id, self._t_ns, hal.T_init, result, len(hal.poses))
        self._events.append(MissionEvent(self._t_ns, "hal", summary))
        hal.result = summary
        corr = float(np.linalg.norm(result.correction_m))
        log.info(
            "HAL %s: %s, correction (%.1f, %.1f, %.1f) mm, rms %.2f mm",
            plan.task.dot_id, result.status.value, *(1e3 * result.correction_m),
            1e3 * result.residual_rms_m,
        )  # fmt: skip
        if not result.ok:
            raise _GoalFailedError(f"hal {result.status.value}: {result.message}")
        if corr > self.cfg.max_hal_correction_m:
            raise _GoalFailedError(f"hal: correction {corr * 1e3:.0f} mm is implausibly large")
        hal.T_corrected = np.asarray(result.T_map_base, dtype=float)
        hal.heads = self._solve_heads(plan, result)
        self._head = 0
        self._goto(
            Phase.ADJUST,
            f"{plan.task.dot_id}: HAL correction {corr * 1e3:.1f} mm "
            f"({', '.join(f'{v * 1e3:.1f}' for v in result.correction_m)})",
        )
        self._hal_done = hal
        return self._adjust(state)

    def _solve_heads(
        self, plan: DotPlan, primary: HalResult
    ) -> list[tuple[str, F64, dict[str, Any]]]:
        """(name, corrected T_map_base, summary) per head, in this dot's placing order."""
        hal = self._routine
        assert hal is not None and hal.result is not None
        if len(self.heads) == 1:
            return [(self.heads[0][0], np.asarray(primary.T_map_base, dtype=float), hal.result)]
        out = []
        for i, (name, cal) in enumerate(self.heads):
            if self.head_routine[i] not in hal.routines:
                continue  # solved from another routine's readings
            if cal == self.calibration:  # the robot's own calibration: solved already
                summary = dict(hal.result, head=name)
                self._events.append(MissionEvent(self._t_ns, "hal", summary))
                out.append((name, np.asarray(primary.T_map_base, dtype=float), summary))
                continue
            t0 = time.perf_counter()
            try:
                res = solve_hal(hal.T_init, hal.poses, cal, self.site.caster, self.cfg.hal)
            except HalError as err:
                raise _GoalFailedError(f"hal ({name}): {err}") from err
            finally:
                self.timings["hal_solve_s"].append(time.perf_counter() - t0)
            if not res.ok:
                raise _GoalFailedError(f"hal ({name}) {res.status.value}: {res.message}")
            summary = hal_result_dict(plan.task.dot_id, self._t_ns, hal.T_init, res, len(hal.poses))
            summary["head"] = name
            self._events.append(MissionEvent(self._t_ns, "hal", summary))
            out.append((name, np.asarray(res.T_map_base, dtype=float), summary))
        return out if plan.task.index % 2 == 0 else out[::-1]

    # ------------------------------------------------------------------ adjust, place
    def _T_base_corrected(self) -> F64:
        hal = self._hal_done
        assert hal is not None and hal.T_corrected is not None
        if hal.heads:
            return hal.heads[self._head][1]
        return hal.T_corrected

    def _head_result(self) -> tuple[str, dict[str, Any] | None]:
        hal = self._hal_done
        if hal is None:
            return "", None
        if hal.heads:
            name, _, summary = hal.heads[self._head]
            return name, summary
        return "", hal.result

    def _rolled(self, T_map_tool: F64) -> F64:
        """A tool pose of the dot turned about the tool axis to the placing roll."""
        hal = self._hal_done
        if hal is None or hal.roll_offset_rad == 0.0:
            return T_map_tool
        return T_map_tool @ planar_T(0.0, 0.0, hal.roll_offset_rad)  # about the tool's z

    def _adjust(self, state: RobotState) -> References:
        plan = self._plan()
        if self._move is None:
            T_base_map = inv_T(self._T_base_corrected())
            hal = self._hal_done
            try:
                self._move = self._arm_motion(state, T_base_map @ self._rolled(plan.T_map_pre))
            except _GoalFailedError:
                if hal is None or hal.roll_offset_rad == 0.0:
                    raise
                log.info("%s: pre-contact pose out of reach at the HAL roll: the task's roll",
                         plan.task.dot_id)  # fmt: skip
                hal.roll_offset_rad = 0.0
                self._move = self._arm_motion(state, T_base_map @ plan.T_map_pre)
        refs = self._move.refs(self._t_ns)
        if self._move.done(self._t_ns):
            self._goto(Phase.PLACE, f"{plan.task.dot_id}: at the pre-contact pose")
            return refs
        if (self._t_ns - self._phase_t0_ns) / _NS > self.cfg.arm_motion_timeout_s:
            raise _GoalFailedError("adjust: timeout")
        return refs

    def _place(self, state: RobotState) -> References:
        c = self.cfg
        plan = self._plan()
        T_base = self._T_base_corrected()
        if self._contact_ns is None and state.tool_contact:
            self._contact_ns = self._t_ns
            q_hold = self._move.refs(self._t_ns).arm_position_rad if self._move else None
            self._hold_q = (
                np.asarray(q_hold, dtype=float)
                if q_hold is not None
                else np.asarray(state.arm_position_rad, dtype=float).copy()
            )
        if self._contact_ns is not None:
            if (self._t_ns - self._contact_ns) / _NS < c.contact_hold_s:
                return self._hold(state)
            q = np.asarray(state.arm_position_rad, dtype=float)
            T_tip = T_base @ self.kin.fk(q, TOOL_TIP_FRAME) @ _Tz(-state.tool_compression_m)
            head, summary = self._head_result()
            self._report(
                self.goals[self._k],  # type: ignore[arg-type]
                "placed", "", T_tip, summary, head=head,
            )  # fmt: skip
            self._at_wall = True
            self._goto(Phase.RETRACT, f"{plan.task.dot_id}: dot placed")
            return self._hold(state)
        if self._move is None:
            q = np.asarray(state.arm_position_rad, dtype=float)
            T_a = self.kin.fk(q, TOOL_TIP_FRAME)
            T_b = inv_T(T_base) @ self._rolled(plan.T_map_press)
            d = float(np.linalg.norm(T_b[:3, 3] - T_a[:3, 3]))
            t0 = time.perf_counter()
            try:
                traj = line_trajectory(
                    self.kin, q, T_a, T_b, max(d / c.place_speed_m_s, 0.2), rate_hz=c.rate_hz
                )
            except PlanningError as err:
                raise _GoalFailedError(f"place: unreachable: {err}") from err
            finally:
                self.timings["arm_plan_s"].append(time.perf_counter() - t0)
            self._move = _ArmMove(traj, self._t_ns)
        refs = self._move.refs(self._t_ns)
        if self._move.done(self._t_ns) and (self._t_ns - self._move.t0_ns) / _NS > (
            self._move.trajectory.duration_s + 0.3
        ):
            raise _GoalFailedError(
                f"place: no contact {c.press_m * 1e3:.0f} mm past the expected wall"
            )
        return refs

    # ------------------------------------------------------------------ retract
    def _retract(self, state: RobotState) -> References:
        plan = self._plan()
        hal = self._hal_done
        if self._move is None:
            T_base = (
                hal.T_corrected
                if hal is not None and hal.T_corrected is not None
                else self._belief(state)
            )
            try:
                T_standoff = self._rolled(plan.T_map_standoff)
                self._move = self._arm_motion(state, inv_T(T_base) @ T_standoff)
            except _GoalFailedError as err:
                log.warning("%s: retract not planned (%s); holding", plan.task.dot_id, err)
                self._at_wall = True
                self._next_goal(state, "retract failed")
                return References(arm_mode=ArmRefMode.HOLD)
        refs = self._move.refs(self._t_ns)
        if self._move.done(self._t_ns):
            self._at_wall = True
            if hal is not None and self._reported and not self._dot_over:
                if self._head + 1 < len(hal.heads):
                    self._head += 1  # the same dot again with the next head's correction
                    self._reported = False
                    head = hal.heads[self._head][0]
                    self._goto(Phase.ADJUST, f"{plan.task.dot_id}: head {head}")
                    return refs
                if self._groups is not None and self._group + 1 < len(self._groups):
                    self._group += 1  # the next HAL routine, from the same stance
                    self._reported = False
                    names = "+".join(self._groups[self._group][0])
                    self._goto(Phase.HAL, f"{plan.task.dot_id}: HAL routine {names}")
                    return refs
            self._next_goal(state, f"{plan.task.dot_id} retracted")
        return refs


def _can_leave(checker: FootprintChecker, pose: F64, step_m: float = 0.3) -> bool:
    """Whether a drive-and-turn path can start at ``pose``: some in-place turn (16 headings)
    and a ``step_m`` drive after it are free (RRT* grows its tree only that way)."""
    xy = np.asarray(pose[:2], dtype=float)
    for h in float(pose[2]) + np.linspace(-np.pi, np.pi, 16, endpoint=False):
        end = xy + step_m * np.array([math.cos(h), math.sin(h)])
        if checker.turn_free(xy, float(pose[2]), float(h)) and checker.edge_free(xy, end):
            return True
    return False


def _head_roll_deg(task: TaskPose) -> float:
    """The head roll of a task's tool pose [deg]: the angle of its x axis from straight down,
    about the tool axis (see :func:`waco_tools.tasks.tool_rotation`)."""
    from waco_tools.tasks import tool_rotation

    R0 = tool_rotation(task.face, 0.0)
    R = np.asarray(task.T_map_tool[:3, :3], dtype=float)
    Rz = R0.T @ R
    return float(np.rad2deg(math.atan2(Rz[1, 0], Rz[0, 0])))


@dataclass
class _HalRoutine:
    """Progress of one HAL routine: the planned flange poses [map, at the belief T_init]."""

    T_init: F64
    T_map_ee: list[F64]
    t0_ns: int
    routines: list[str] = field(default_factory=list)  # the HAL routines it serves
    roll_offset_rad: float = 0.0  # its head roll from the task's: the dots are placed at it
    pose: int = 0
    step: str = "move"  # move -> settle -> dwell per pose
    step_t0_ns: int = 0
    last_laser_ns: int = -1
    ranges: list[F64] = field(default_factory=list)
    qs: list[F64] = field(default_factory=list)
    poses: list[HalPose] = field(default_factory=list)
    windows: list[tuple[int, int]] = field(default_factory=list)
    result: dict[str, Any] | None = None
    T_corrected: F64 | None = None
    # per head: (name, corrected T_map_base, HAL summary), in the placing order
    heads: list[tuple[str, F64, dict[str, Any]]] = field(default_factory=list)


__all__ = [
    "Command",
    "CommandKind",
    "DotGoal",
    "DotPlan",
    "DotResult",
    "Goal",
    "Manager",
    "ManagerConfig",
    "Phase",
    "PoseGoal",
    "carry_footprint",
    "line_trajectory",
    "plan_dot",
]
