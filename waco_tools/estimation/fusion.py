"""Multi-sensor fusion: a gtsam fixed-lag smoother over IMU, wheel odometry and ICP poses.

The paper's moving-horizon estimator (Sec. III-A). Keyframes every ``keyframe_period_s`` carry
``X_k = T_map_base`` (Pose3), ``V_k`` (base velocity in ``map``, m/s) and ``B_k`` (IMU bias in
``imu_link``: accelerometer m/s^2, gyroscope rad/s). Between keyframes:

- IMU preintegration (``ImuFactor``; the IMU's mount ``T_base_imu`` is gtsam's body_P_sensor)
  and a bias random walk (``BetweenFactorConstantBias``);
- wheel odometry as a ``BetweenFactorPose3``: loose while the wheels turn (skid-steer slips),
  a tight zero-motion constraint plus a zero-velocity prior while all wheels stand still;
- ICP poses as robust priors (``PriorFactorPose3``, Cauchy/Huber kernel) on the keyframe
  nearest their stamp, moved to the keyframe's time with the IMU (latency compensation);
  gated by a chi-square test against the smoothed estimate.

Map z is up, gravity ``g`` points down; the IMU measures specific force (+g on its z axis when
level and at rest). An IMU sample stamped ``t_i`` holds the mean angular rate and specific
force over ``(t_{i-1}, t_i]``. :meth:`Fusion.estimate` forward-propagates the newest smoothed
keyframe through the IMU samples received since (``PreintegratedImuMeasurements.predict``).

Input contract: each stream (IMU, wheels, poses) has strictly increasing stamps; a sample not
newer than its stream's previous one raises :class:`~waco_tools.errors.LocalizationError`
(replay turns that into a clear message). A pose older than the smoothing window is dropped and
counted (``poses_too_old``), a pose newer than the IMU waits until the IMU covers its stamp.
A solver failure resets the smoother from the last good estimate; an IMU gap longer than
``imu_gap_limit_s`` resets it too and the fusion runs ``DEGRADED`` until a pose is accepted.
Both are counted with their reason in :meth:`Fusion.diagnostics`.
"""

from __future__ import annotations

import bisect
import enum
import logging
import math
import time
from collections import Counter, deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import gtsam
import numpy as np
from gtsam.symbol_shorthand import B, V, X
from numpy.typing import ArrayLike, NDArray
from pydantic import BaseModel, ConfigDict, Field
from scipy.special import chdtri  # chi-square inverse survival (no scipy.stats import)

from waco_tools.errors import LocalizationError
from waco_tools.estimation.odometry import diff_drive_increment, increment_to_pose3, side_increments
from waco_tools.estimation.poses import check_covariance6
from waco_tools.scenario.schema import ImuSpec

log = logging.getLogger(__name__)

F64 = NDArray[np.float64]

STANDARD_GRAVITY_M_S2 = 9.80665  # definition of 1 g in datasheet units (ug)
_NS = 1_000_000_000
_MIN_BIAS_WALK = 1.0e-7  # floor for bias random walks given as 0 (keeps the factor finite)
_TIMING_WINDOW = 100_000  # update timings kept for the statistics (the most recent ones)


class FusionConfig(BaseModel):
    """Settings of :class:`Fusion`. IMU densities are continuous-time (per sqrt(Hz))."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)

    smoother: Literal["incremental", "batch"] = "incremental"
    lag_s: float = Field(default=2.0, gt=0.0)
    keyframe_period_s: float = Field(default=0.1, gt=0.0)
    gravity_m_s2: float = Field(default=9.81, gt=0.0)
    # IMU noise (MTi-100 class defaults, see from_imu_spec)
    gyro_noise_density_rad_s_sqrt_hz: float = Field(default=1.745e-4, gt=0.0)
    accel_noise_density_m_s2_sqrt_hz: float = Field(default=5.884e-4, gt=0.0)
    gyro_bias_random_walk_rad_s2_sqrt_hz: float = Field(default=6.98e-6, gt=0.0)
    accel_bias_random_walk_m_s3_sqrt_hz: float = Field(default=2.0e-4, gt=0.0)
    integration_sigma_m: float = Field(default=1.0e-4, gt=0.0)  # preintegration position noise
    imu_gap_limit_s: float = Field(default=0.05, gt=0.0)  # longer gap: reset, DEGRADED
    max_extrapolation_s: float = Field(default=0.1, ge=0.0)  # estimate() beyond the last IMU
    # priors at initialisation; start_priors=False leaves V0 and B0 unconstrained (only to
    # exercise the reset path: resets always use priors)
    initial_pose_sigma_rot_rad: float = Field(default=0.01, gt=0.0)
    initial_pose_sigma_pos_m: float = Field(default=0.05, gt=0.0)
    velocity_prior_sigma_m_s: float = Field(default=0.5, gt=0.0)
    gyro_bias_prior_sigma_rad_s: float = Field(default=5.0e-3, gt=0.0)
    accel_bias_prior_sigma_m_s2: float = Field(default=0.1, gt=0.0)
    start_priors: bool = True
    # wheel odometry: standing still when every wheel turns slower than this
    standstill_wheel_speed_rad_s: float = Field(default=0.05, ge=0.0)
    standstill_sigma_rot_rad: float = Field(default=1.0e-4, gt=0.0)
    standstill_sigma_pos_m: float = Field(default=1.0e-4, gt=0.0)
    standstill_velocity_sigma_m_s: float = Field(default=1.0e-3, gt=0.0)
    # moving, per keyframe interval: in-plane (x, y, yaw) sigma = floor + proportional part;
    # out of the floor plane (z, roll, pitch) the base keeps its height and tilt
    wheel_sigma_pos_m: float = Field(default=0.002, gt=0.0)
    wheel_sigma_pos_per_m: float = Field(default=0.02, ge=0.0)
    wheel_sigma_yaw_rad: float = Field(default=0.002, gt=0.0)
    wheel_sigma_yaw_per_rad: float = Field(default=0.3, ge=0.0)
    wheel_sigma_out_of_plane_m: float = Field(default=0.001, gt=0.0)
    wheel_sigma_tilt_rad: float = Field(default=0.001, gt=0.0)
    # ICP poses
    pose_robust_kernel: Literal["cauchy", "huber", "none"] = "cauchy"
    pose_kernel_scale: float = Field(default=3.0, gt=0.0)  # on the whitened residual norm
    pose_gate_probability: float | None = Field(default=1.0e-4, gt=0.0, lt=1.0)  # None: no gate
    pose_max_consecutive_rejections: int = Field(default=10, ge=1)  # then relocalize on it
    # resets (solver failure, IMU gap, relocalization)
    reset_pose_sigma_rot_rad: float = Field(default=0.02, gt=0.0)
    reset_pose_sigma_pos_m: float = Field(default=0.1, gt=0.0)
    reset_velocity_sigma_m_s: float = Field(default=0.5, gt=0.0)
    reset_angular_rate_sigma_rad_s: float = Field(default=0.5, gt=0.0)  # across an IMU gap
    # linear solver: QR survives the ill-conditioning of long inertial-only stretches that
    # makes Cholesky report an indeterminate system (20 s IMU-only: 19 resets with Cholesky,
    # none with QR; QR costs about 2x: 0.7 vs 0.35 ms median per incremental update)
    factorization: Literal["qr", "cholesky"] = "qr"
    relinearize_threshold: float = Field(default=0.05, gt=0.0)  # iSAM2

    @classmethod
    def from_imu_spec(cls, spec: ImuSpec, **overrides: Any) -> FusionConfig:
        """IMU noise figures from a scenario's :class:`ImuSpec` (datasheet units -> SI).

        The gap limit becomes ten sample periods. The datasheet bias instability is a
        flicker floor, not a random walk: the spec's random walks are used, a zero one is
        floored at 1e-7 so the bias factor stays finite.
        """
        values: dict[str, Any] = {
            "gyro_noise_density_rad_s_sqrt_hz": math.radians(spec.gyro_noise_density_deg_s_sqrt_hz),
            "accel_noise_density_m_s2_sqrt_hz": spec.accel_noise_density_ug_sqrt_hz
            * 1.0e-6
            * STANDARD_GRAVITY_M_S2,
            "gyro_bias_random_walk_rad_s2_sqrt_hz": max(
                math.radians(spec.gyro_bias_random_walk_deg_s2_sqrt_hz), _MIN_BIAS_WALK
            ),
            "accel_bias_random_walk_m_s3_sqrt_hz": max(
                spec.accel_bias_random_walk_m_s3_sqrt_hz, _MIN_BIAS_WALK
            ),
            "imu_gap_limit_s": 10.0 / spec.rate_hz,
        }
        for key in ("gyro_noise_density_rad_s_sqrt_hz", "accel_noise_density_m_s2_sqrt_hz"):
            if values[key] <= 0.0:
                raise LocalizationError(f"ImuSpec gives a zero noise density for {key}")
        values.update(overrides)
        return cls(**values)


class FusionMode(enum.Enum):
    UNINITIALIZED = "uninitialized"
    NOMINAL = "nominal"
    DEGRADED = "degraded"  # after an IMU gap or a solver reset, until a pose is accepted


class PoseUpdate(enum.Enum):
    """What :meth:`Fusion.add_pose` did with a pose."""

    INITIALIZED = "initialized"  # the first pose initialised the fusion
    USED = "used"
    PENDING = "pending"  # newer than the IMU: used once the IMU covers its stamp
    REJECTED = "rejected"  # failed the chi-square gate
    RELOCALIZED = "relocalized"  # too many rejections in a row: the smoother restarted on it
    TOO_OLD = "too_old"  # older than the smoothing window: dropped


@dataclass(frozen=True)
class StateEstimate:
    """Fused state at ``stamp_ns``. Covariance (gtsam order rot, pos; base_link local) is the
    block of (pose, velocity, bias) marginals propagated through the IMU, when requested."""

    stamp_ns: int
    T_map_base: F64
    velocity_map_m_s: F64
    angular_velocity_base_rad_s: F64
    gyro_bias_rad_s: F64  # imu_link axes
    accel_bias_m_s2: F64  # imu_link axes
    covariance6: F64 | None
    mode: FusionMode


@dataclass(frozen=True)
class FusionDiagnostics:
    """Counters and timing of a :class:`Fusion` run (timings vary, the rest is deterministic)."""

    mode: FusionMode
    keyframes: int
    imu_samples: int
    wheel_samples: int
    wheel_factors: int
    standstill_factors: int
    poses_received: int
    poses_used: int
    poses_rejected: int
    poses_too_old: int
    poses_pending: int
    resets: int
    reset_reasons: dict[str, int]
    last_reset: str | None
    imu_gaps: int
    updates: int
    update_ms_median: float | None
    update_ms_p95: float | None
    update_ms_max: float | None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (for ``--json`` summaries)."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["mode"] = self.mode.value
        out["reset_reasons"] = dict(self.reset_reasons)
        return out


@dataclass
class _Keyframe:
    index: int
    stamp_ns: int
    wheel_angles_rad: F64 | None = None
    odometry_added: bool = False  # factor from the previous keyframe to this one


@dataclass
class _State:
    """Estimate of one keyframe."""

    index: int
    stamp_ns: int
    nav: gtsam.NavState
    bias: gtsam.imuBias.ConstantBias
    # the bias as arrays, converted once (every output estimate at IMU rate reads them)
    accel_bias_m_s2: F64 = field(init=False, repr=False)
    gyro_bias_rad_s: F64 = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.accel_bias_m_s2 = np.asarray(self.bias.accelerometer(), dtype=float)
        self.gyro_bias_rad_s = np.asarray(self.bias.gyroscope(), dtype=float)


@dataclass
class _PendingPose:
    stamp_ns: int
    T_map_base: F64
    covariance6: F64


@dataclass
class _Counters:
    imu: int = 0
    wheel: int = 0
    wheel_factors: int = 0
    standstill: int = 0
    poses: int = 0
    poses_used: int = 0
    poses_rejected: int = 0
    poses_too_old: int = 0
    consecutive_rejections: int = 0
    resets: int = 0
    imu_gaps: int = 0
    reset_reasons: Counter[str] = field(default_factory=Counter)
    last_reset: str | None = None
    updates: int = 0
    update_ms: deque[float] = field(default_factory=lambda: deque(maxlen=_TIMING_WINDOW))


def _vec(v: ArrayLike, n: int, what: str, stamp_ns: int | None = None) -> F64:
    """``v`` as n finite floats, else an error naming ``what`` (prefixed by the sample's
    stamp when given: the message is only formatted on error)."""
    a = np.asarray(v, dtype=float).reshape(-1)
    # one reduction: NaN or inf propagate into the sum (~5x cheaper than all(isfinite))
    if a.shape != (n,) or not math.isfinite(float(np.add.reduce(a))):
        where = what if stamp_ns is None else f"{what.format(stamp=stamp_ns)}"
        raise LocalizationError(f"{where}: expected {n} finite values, got {np.asarray(v)!r}")
    return a


def hold_constant_velocity(
    nav: gtsam.NavState, omega_base_rad_s: F64, dt_s: float
) -> gtsam.NavState:
    """``nav`` (base pose, ``map`` velocity) ``dt_s`` later at a constant angular rate
    ``omega_base_rad_s`` [base_link] and a constant velocity in ``base_link``: a base turning
    at a steady rate drives an arc, its velocity turning with it. The chord of the arc points
    along the velocity at the half-way rotation, shortened by sin(a/2) / (a/2) for a turn of
    a radians (exact for a velocity square to the rotation axis)."""
    w = np.asarray(omega_base_rad_s, dtype=float)
    R0 = nav.attitude()
    half = 0.5 * float(np.linalg.norm(w)) * dt_s
    v_base = R0.unrotate(nav.velocity())
    R1 = R0.compose(gtsam.Rot3.Expmap(w * dt_s))
    chord = R0.compose(gtsam.Rot3.Expmap(w * 0.5 * dt_s)).rotate(v_base) * dt_s
    p1 = nav.position() + chord * float(np.sinc(half / np.pi))
    return gtsam.NavState(R1, p1, R1.rotate(v_base))


def _rigid(T: ArrayLike, what: str) -> F64:
    M = np.asarray(T, dtype=float)
    if M.shape != (4, 4) or not np.all(np.isfinite(M)):
        raise LocalizationError(f"{what}: expected a finite 4x4 transform")
    R = M[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) <= 0.0:
        raise LocalizationError(f"{what}: rotation part is not a rotation matrix")
    return M


class Fusion:
    """Streaming fixed-lag smoother of ``T_map_base``; feed samples in time order per stream.

    ``T_base_imu`` is the IMU mount (``base_link`` <- ``imu_link``). Wheel odometry treats the
    skid-steer base as a differential drive of ``wheel_radius_m`` and ``track_width_m``.
    """

    def __init__(
        self,
        config: FusionConfig,
        *,
        T_base_imu: ArrayLike,
        wheel_radius_m: float,
        track_width_m: float,
    ) -> None:
        if not (wheel_radius_m > 0.0 and track_width_m > 0.0):
            raise LocalizationError(
                f"wheel radius ({wheel_radius_m} m) and track width ({track_width_m} m) "
                "must be positive"
            )
        self.config = config
        self._T_base_imu = _rigid(T_base_imu, "T_base_imu")
        self._R_base_imu = self._T_base_imu[:3, :3].copy()
        self._wheel_radius_m = float(wheel_radius_m)
        self._track_width_m = float(track_width_m)
        self._params = self._imu_params()
        self._gate_chi2: float | None = (
            None
            if config.pose_gate_probability is None
            else float(chdtri(6, config.pose_gate_probability))
        )
        self._period_ns = round(config.keyframe_period_s * _NS)
        self._lag_ns = round(config.lag_s * _NS)
        self._gap_ns = round(config.imu_gap_limit_s * _NS)
        self._max_extrap_ns = round(config.max_extrapolation_s * _NS)
        # attach only to keyframes safely inside the window (not about to be marginalised)
        self._attach_window_ns = self._lag_ns - 2 * self._period_ns
        if self._attach_window_ns <= 0:
            raise LocalizationError(
                f"lag_s ({config.lag_s}) must exceed two keyframe periods "
                f"({config.keyframe_period_s} s)"
            )
        # buffers (stamps in ns, strictly increasing)
        self._imu_stamps: list[int] = []
        self._imu_gyro: list[F64] = []
        self._imu_accel: list[F64] = []
        self._wheel_stamps: list[int] = []
        self._wheel_angles: list[F64] = []
        self._last_pose_ns: int | None = None
        self._pending_poses: list[_PendingPose] = []
        # smoother state
        self._epoch_ns: int | None = None
        self._smoother: Any = None
        self._next_index = 0
        self._keyframes: list[_Keyframe] = []
        self._kf_stamps: list[int] = []
        self._latest: _State | None = None
        self._pim = gtsam.PreintegratedImuMeasurements(self._params)
        self._new_factors = gtsam.NonlinearFactorGraph()
        self._new_values = gtsam.Values()
        self._new_stamps: dict[int, float] = {}
        self._mode = FusionMode.UNINITIALIZED
        self._marginal_cache: dict[int, F64] = {}
        self._failure = ""  # message of the last solver failure
        self._n = _Counters()

    # ------------------------------------------------------------------ public API

    @property
    def initialized(self) -> bool:
        return self._latest is not None

    def initialize(
        self,
        stamp_ns: int,
        T_map_base: ArrayLike,
        *,
        velocity_map_m_s: ArrayLike = (0.0, 0.0, 0.0),
        covariance6: ArrayLike | None = None,
    ) -> None:
        """Start the smoother at ``stamp_ns`` with ``T_map_base`` (covariance: gtsam local
        order; default from the config) and replay the IMU samples already buffered after it."""
        stamp = int(stamp_ns)
        T = _rigid(T_map_base, "initialize: T_map_base")
        v = _vec(velocity_map_m_s, 3, "initialize: velocity_map_m_s")
        cov = None if covariance6 is None else check_covariance6(covariance6, "initialize")
        cfg = self.config
        nav = gtsam.NavState(gtsam.Pose3(T), v)
        if self._latest is not None:
            self._reset(
                "reinitialize",
                stamp,
                nav,
                self._latest.bias,
                covariance6=cov,
                mode=FusionMode.NOMINAL,
            )
            self._process_pending_poses()
            return
        self._epoch_ns = stamp
        pose_noise = (
            gtsam.noiseModel.Gaussian.Covariance(cov)
            if cov is not None
            else self._sigmas6(cfg.initial_pose_sigma_rot_rad, cfg.initial_pose_sigma_pos_m)
        )
        bias = gtsam.imuBias.ConstantBias()
        self._start_chain(stamp, nav, bias, pose_noise, priors=cfg.start_priors)
        self._mode = FusionMode.NOMINAL
        if self._update():
            self._replay_imu_after(stamp)
        else:
            self._reset_after_failure(stamp, nav, bias)
        log.info("fusion initialised at %d ns", stamp)
        self._process_pending_poses()

    def add_imu(self, stamp_ns: int, gyro_rad_s: ArrayLike, accel_m_s2: ArrayLike) -> None:
        """One IMU sample in ``imu_link``: angular rate [rad/s], specific force [m/s^2]."""
        stamp = int(stamp_ns)
        g = _vec(gyro_rad_s, 3, "IMU sample at {stamp} ns: gyro", stamp)
        a = _vec(accel_m_s2, 3, "IMU sample at {stamp} ns: accel", stamp)
        prev = self._imu_stamps[-1] if self._imu_stamps else None
        if prev is not None and stamp <= prev:
            raise LocalizationError(
                f"IMU sample at {stamp} ns is not after the previous one ({prev} ns)"
            )
        self._n.imu += 1
        self._imu_stamps.append(stamp)
        self._imu_gyro.append(g)
        self._imu_accel.append(a)
        if self._latest is None:
            self._trim_before_init()
            return
        self._step_imu(prev, stamp, g, a)
        self._process_pending_poses()

    def add_wheel_odometry(self, stamp_ns: int, wheel_angles_rad: ArrayLike) -> None:
        """Wheel joint angles [rad] in URDF order (fl, fr, rl, rr); positive rolls forward."""
        stamp = int(stamp_ns)
        q = _vec(wheel_angles_rad, 4, "wheel sample at {stamp} ns", stamp)
        if self._wheel_stamps and stamp <= self._wheel_stamps[-1]:
            raise LocalizationError(
                f"wheel sample at {stamp} ns is not after the previous one "
                f"({self._wheel_stamps[-1]} ns)"
            )
        self._n.wheel += 1
        self._wheel_stamps.append(stamp)
        self._wheel_angles.append(q)
        if self._latest is None:
            self._trim_before_init()
            return
        self._resolve_wheel_odometry()

    def add_pose(self, stamp_ns: int, T_map_base: ArrayLike, covariance6: ArrayLike) -> PoseUpdate:
        """An absolute pose (ICP) with its covariance (gtsam order rot, pos; base_link local).

        Poses may arrive late: they are attached to the keyframe nearest their stamp.
        """
        stamp = int(stamp_ns)
        T = _rigid(T_map_base, f"pose at {stamp} ns")
        cov = check_covariance6(covariance6, f"pose at {stamp} ns")
        if self._last_pose_ns is not None and stamp <= self._last_pose_ns:
            raise LocalizationError(
                f"pose at {stamp} ns is not after the previous one ({self._last_pose_ns} ns)"
            )
        self._last_pose_ns = stamp
        self._n.poses += 1
        if self._latest is None:
            self.initialize(stamp, T, covariance6=cov)
            self._n.poses_used += 1
            return PoseUpdate.INITIALIZED
        if not self._imu_stamps or stamp > self._imu_stamps[-1]:
            self._pending_poses.append(_PendingPose(stamp, T, cov))
            return PoseUpdate.PENDING
        return self._attach_pose(stamp, T, cov)

    def estimate(self, stamp_ns: int, *, with_covariance: bool = False) -> StateEstimate:
        """State at ``stamp_ns``: the smoothed keyframe at or before it, propagated with the IMU.

        Beyond the last IMU sample the last sample is held, for at most
        ``max_extrapolation_s``; older than the window or too far ahead is an error.
        """
        t = int(stamp_ns)
        base = self._base_state(t)
        latest = self._latest
        cov6: F64 | None = None
        if with_covariance:
            pim = gtsam.PreintegratedImuMeasurements(self._params, base.bias)
            self._integrate(pim, base.stamp_ns, t)
            H1 = np.zeros((9, 9), order="F")
            H2 = np.zeros((9, 6), order="F")
            nav = pim.predict(base.nav, base.bias, H1, H2)
            cov6 = self._propagated_covariance(base, pim, H1, H2)
        elif base is latest and self._imu_stamps and t >= self._imu_stamps[-1]:
            nav = self._pim.predict(base.nav, base.bias)  # up to the last IMU sample
            hold_ns = t - max(self._imu_stamps[-1], base.stamp_ns)
            if hold_ns > 0:
                hold = gtsam.PreintegratedImuMeasurements(self._params, base.bias)
                hold.integrateMeasurement(self._imu_accel[-1], self._imu_gyro[-1], hold_ns / _NS)
                nav = hold.predict(nav, base.bias)
        else:
            pim = gtsam.PreintegratedImuMeasurements(self._params, base.bias)
            self._integrate(pim, base.stamp_ns, t)
            nav = pim.predict(base.nav, base.bias)
        gyro = self._gyro_at(t)
        bias_gyro = base.gyro_bias_rad_s
        omega_base = self._R_base_imu @ (gyro - bias_gyro) if gyro is not None else np.zeros(3)
        return StateEstimate(
            stamp_ns=t,
            T_map_base=nav.pose().matrix(),
            velocity_map_m_s=nav.velocity().reshape(3),
            angular_velocity_base_rad_s=omega_base,
            gyro_bias_rad_s=bias_gyro.copy(),
            accel_bias_m_s2=base.accel_bias_m_s2.copy(),
            covariance6=cov6,
            mode=self._mode,
        )

    def poses_at(self, stamps_ns: Sequence[int]) -> F64:
        """``T_map_base`` (N, 4, 4) at increasing stamps: ``estimate(t).T_map_base`` for each,
        integrating the IMU once across the stamps that start from the same keyframe
        (deskewing asks for several poses over one sweep)."""
        out = np.empty((len(stamps_ns), 4, 4))
        run: tuple[_State, gtsam.PreintegratedImuMeasurements] | None = None
        t_prev: int | None = None
        for j, stamp in enumerate(stamps_ns):
            t = int(stamp)
            if t_prev is not None and t <= t_prev:
                raise LocalizationError(f"poses at {t} ns after {t_prev} ns: stamps must increase")
            base = self._base_state(t)
            if base is self._latest and self._imu_stamps and t >= self._imu_stamps[-1]:
                out[j] = self.estimate(t).T_map_base  # past the buffered IMU: held sample
                run = None
            else:
                if run is None or run[0].index != base.index:
                    run = base, gtsam.PreintegratedImuMeasurements(self._params, base.bias)
                    t_prev = base.stamp_ns
                assert t_prev is not None
                self._integrate(run[1], t_prev, t)  # continues the run's integration
                out[j] = run[1].predict(base.nav, base.bias).pose().matrix()
            t_prev = t
        return out

    def _base_state(self, t: int) -> _State:
        """The keyframe state an estimate at ``t`` [ns] starts from (the checks of
        :meth:`estimate`)."""
        if self._latest is None:
            raise LocalizationError("fusion is not initialised (no pose and no initialize())")
        latest = self._latest
        covered_ns = max(self._imu_stamps[-1] if self._imu_stamps else 0, latest.stamp_ns)
        if t - covered_ns > self._max_extrap_ns:
            raise LocalizationError(
                f"estimate at {t} ns is {(t - covered_ns) / 1e6:.1f} ms past the last IMU "
                f"sample (limit {self.config.max_extrapolation_s * 1e3:.0f} ms)"
            )
        if t >= latest.stamp_ns:
            return latest
        i = bisect.bisect_right(self._kf_stamps, t) - 1
        if i < 0:
            raise LocalizationError(
                f"estimate at {t} ns is older than the smoothing window "
                f"(oldest keyframe {self._kf_stamps[0]} ns)"
            )
        return self._keyframe_state(self._keyframes[i])

    def diagnostics(self) -> FusionDiagnostics:
        n = self._n
        ms = np.asarray(n.update_ms) if n.update_ms else None
        return FusionDiagnostics(
            mode=self._mode,
            keyframes=self._next_index,
            imu_samples=n.imu,
            wheel_samples=n.wheel,
            wheel_factors=n.wheel_factors,
            standstill_factors=n.standstill,
            poses_received=n.poses,
            poses_used=n.poses_used,
            poses_rejected=n.poses_rejected,
            poses_too_old=n.poses_too_old,
            poses_pending=len(self._pending_poses),
            resets=n.resets,
            reset_reasons=dict(n.reset_reasons),
            last_reset=n.last_reset,
            imu_gaps=n.imu_gaps,
            updates=n.updates,
            update_ms_median=None if ms is None else float(np.median(ms)),
            update_ms_p95=None if ms is None else float(np.percentile(ms, 95)),
            update_ms_max=None if ms is None else float(ms.max()),
        )

    # ------------------------------------------------------------------ IMU

    def _imu_params(self) -> gtsam.PreintegrationParams:
        cfg = self.config
        p = gtsam.PreintegrationParams.MakeSharedU(cfg.gravity_m_s2)
        p.setAccelerometerCovariance(np.eye(3) * cfg.accel_noise_density_m_s2_sqrt_hz**2)
        p.setGyroscopeCovariance(np.eye(3) * cfg.gyro_noise_density_rad_s_sqrt_hz**2)
        p.setIntegrationCovariance(np.eye(3) * cfg.integration_sigma_m**2)
        p.setBodyPSensor(gtsam.Pose3(self._T_base_imu))
        return p

    def _step_imu(self, prev_ns: int | None, stamp: int, gyro: F64, accel: F64) -> None:
        """Integrate one sample into the running preintegration; close a keyframe when due."""
        latest = self._latest
        assert latest is not None
        if stamp <= latest.stamp_ns:
            return  # before the current start (initialised from a newer pose)
        start = latest.stamp_ns if prev_ns is None else max(prev_ns, latest.stamp_ns)
        if stamp - start > self._gap_ns:
            self._handle_imu_gap(start, stamp)
            return
        dt_ns = stamp - start
        self._pim.integrateMeasurement(accel, gyro, dt_ns / _NS)
        if stamp - latest.stamp_ns >= self._period_ns - dt_ns // 2:
            self._add_keyframe(stamp)

    def _integrate(self, pim: gtsam.PreintegratedImuMeasurements, t_a: int, t_b: int) -> None:
        """Integrate the buffered IMU signal over (t_a, t_b]: sample i holds on (t_{i-1}, t_i],
        the first sample before it and the last one after it (zero-order hold)."""
        if t_b <= t_a or not self._imu_stamps:
            return
        stamps = self._imu_stamps
        i = bisect.bisect_right(stamps, t_a)
        start = t_a
        n = len(stamps)
        while start < t_b:
            if i < n:
                end = min(stamps[i], t_b)
                k = i
            else:
                end = t_b
                k = n - 1
            if end > start:
                pim.integrateMeasurement(self._imu_accel[k], self._imu_gyro[k], (end - start) / _NS)
            start = end
            i += 1

    def _gyro_at(self, t: int) -> F64 | None:
        if not self._imu_stamps:
            return None
        i = min(bisect.bisect_left(self._imu_stamps, t), len(self._imu_stamps) - 1)
        return self._imu_gyro[i]

    def _handle_imu_gap(self, start_ns: int, stamp: int) -> None:
        """Restart after an IMU gap: carry the state across it at constant velocity and
        angular rate (the last sample's, bias-corrected) and inflate the priors. Holding the
        last specific force instead would extrapolate an acceleration the base only keeps
        for the ends of a ramp."""
        latest = self._latest
        assert latest is not None
        gap_s = (stamp - start_ns) / _NS
        self._n.imu_gaps += 1
        nav = self._pim.predict(latest.nav, latest.bias)  # at start_ns
        i = bisect.bisect_right(self._imu_stamps, start_ns) - 1  # last sample before the gap
        omega_base = self._R_base_imu @ latest.bias.correctGyroscope(self._imu_gyro[i])
        nav = hold_constant_velocity(nav, omega_base, gap_s)
        cfg = self.config
        rot = math.hypot(cfg.reset_pose_sigma_rot_rad, cfg.reset_angular_rate_sigma_rad_s * gap_s)
        pos = math.hypot(cfg.reset_pose_sigma_pos_m, cfg.reset_velocity_sigma_m_s * gap_s)
        self._reset(
            "imu_gap",
            stamp,
            nav,
            latest.bias,
            covariance6=np.diag([rot**2] * 3 + [pos**2] * 3),
            mode=FusionMode.DEGRADED,
            detail=f"IMU gap of {gap_s * 1e3:.1f} ms before {stamp} ns",
        )

    # ------------------------------------------------------------------ keyframes, smoother

    def _make_smoother(self) -> Any:
        cfg = self.config
        if cfg.smoother == "batch":
            lm = gtsam.LevenbergMarquardtParams()
            lm.setLinearSolverType(
                "MULTIFRONTAL_QR" if cfg.factorization == "qr" else "MULTIFRONTAL_CHOLESKY"
            )
            return gtsam.BatchFixedLagSmoother(cfg.lag_s, lm)
        params = gtsam.ISAM2Params()
        params.setFactorization("QR" if cfg.factorization == "qr" else "CHOLESKY")
        params.setRelinearizeThreshold(cfg.relinearize_threshold)
        params.relinearizeSkip = 1
        params.findUnusedFactorSlots = True
        return gtsam.IncrementalFixedLagSmoother(cfg.lag_s, params)

    def _t_s(self, stamp_ns: int) -> float:
        assert self._epoch_ns is not None
        return (stamp_ns - self._epoch_ns) / _NS

    @staticmethod
    def _sigmas6(rot: float, pos: float) -> Any:
        return gtsam.noiseModel.Diagonal.Sigmas(np.array([rot] * 3 + [pos] * 3))

    def _insert(self, k: int, stamp: int, nav: gtsam.NavState, bias: Any) -> None:
        self._new_values.insert(X(k), nav.pose())
        self._new_values.insert(V(k), np.asarray(nav.velocity(), dtype=float).reshape(3))
        self._new_values.insert(B(k), bias)
        t = self._t_s(stamp)
        for key in (X(k), V(k), B(k)):
            self._new_stamps[key] = t

    def _start_chain(
        self,
        stamp: int,
        nav: gtsam.NavState,
        bias: gtsam.imuBias.ConstantBias,
        pose_noise: Any,
        *,
        priors: bool = True,
        velocity_sigma_m_s: float | None = None,
    ) -> None:
        """A fresh smoother with one keyframe at ``stamp`` and priors on it."""
        cfg = self.config
        self._smoother = self._make_smoother()
        self._clear_new()
        self._marginal_cache.clear()
        k = self._next_index
        self._next_index += 1
        self._insert(k, stamp, nav, bias)
        self._new_factors.add(gtsam.PriorFactorPose3(X(k), nav.pose(), pose_noise))
        if priors:
            v_sigma = velocity_sigma_m_s or cfg.velocity_prior_sigma_m_s
            self._new_factors.add(
                gtsam.PriorFactorVector(
                    V(k), np.asarray(nav.velocity()), gtsam.noiseModel.Isotropic.Sigma(3, v_sigma)
                )
            )
            self._new_factors.add(
                gtsam.PriorFactorConstantBias(
                    B(k),
                    bias,
                    gtsam.noiseModel.Diagonal.Sigmas(
                        np.array(
                            [cfg.accel_bias_prior_sigma_m_s2] * 3
                            + [cfg.gyro_bias_prior_sigma_rad_s] * 3
                        )
                    ),
                )
            )
        self._keyframes = [_Keyframe(k, stamp)]
        self._kf_stamps = [stamp]
        self._latest = _State(k, stamp, nav, bias)
        self._pim = gtsam.PreintegratedImuMeasurements(self._params, bias)
        self._resolve_wheel_odometry()

    def _add_keyframe(self, stamp: int) -> None:
        j = self._latest
        assert j is not None
        cfg = self.config
        k = self._next_index
        self._next_index += 1
        pim = self._pim
        guess = pim.predict(j.nav, j.bias)
        dt_s = pim.deltaTij()
        self._new_factors.add(gtsam.ImuFactor(X(j.index), V(j.index), X(k), V(k), B(j.index), pim))
        walk = math.sqrt(dt_s) * np.array(
            [cfg.accel_bias_random_walk_m_s3_sqrt_hz] * 3
            + [cfg.gyro_bias_random_walk_rad_s2_sqrt_hz] * 3
        )
        self._new_factors.add(
            gtsam.BetweenFactorConstantBias(
                B(j.index),
                B(k),
                gtsam.imuBias.ConstantBias(),
                gtsam.noiseModel.Diagonal.Sigmas(walk),
            )
        )
        self._insert(k, stamp, guess, j.bias)
        self._keyframes.append(_Keyframe(k, stamp))
        self._kf_stamps.append(stamp)
        self._latest = _State(k, stamp, guess, j.bias)
        self._resolve_wheel_odometry()
        if not self._update():
            self._reset_after_failure(stamp, guess, j.bias)
            return
        self._pim = gtsam.PreintegratedImuMeasurements(self._params, self._latest.bias)
        self._trim_window()

    def _clear_new(self) -> None:
        self._new_factors = gtsam.NonlinearFactorGraph()
        self._new_values = gtsam.Values()
        self._new_stamps = {}

    def _update(self) -> bool:
        """Push the pending factors/values to the smoother; read back the newest keyframe."""
        latest = self._latest
        assert latest is not None
        t0 = time.perf_counter()
        try:
            self._smoother.update(self._new_factors, self._new_values, self._new_stamps)
            k = latest.index
            pose = self._smoother.calculateEstimatePose3(X(k))
            vel = self._smoother.calculateEstimateVector(V(k))
            bias = self._smoother.calculateEstimateConstantBias(B(k))
        except RuntimeError as exc:
            self._failure = str(exc)
            log.warning("fusion: smoother update failed: %s", str(exc).strip().splitlines()[0])
            return False
        finally:
            self._clear_new()
            self._n.updates += 1
            self._n.update_ms.append((time.perf_counter() - t0) * 1e3)
        self._marginal_cache.clear()
        self._latest = _State(latest.index, latest.stamp_ns, gtsam.NavState(pose, vel), bias)
        return True

    def _reset_after_failure(
        self, stamp: int, nav: gtsam.NavState, bias: gtsam.imuBias.ConstantBias
    ) -> None:
        msg = self._failure
        reason = (
            "indeterminate_system"
            if "ndetermina" in msg  # gtsam spells it both ways
            else "solver_error"
        )
        cfg = self.config
        cov = np.diag([cfg.reset_pose_sigma_rot_rad**2] * 3 + [cfg.reset_pose_sigma_pos_m**2] * 3)
        first = msg.strip().splitlines()[0] if msg.strip() else "unknown"
        self._reset(
            reason, stamp, nav, bias, covariance6=cov, mode=FusionMode.DEGRADED, detail=first
        )

    def _reset(
        self,
        reason: str,
        stamp: int,
        nav: gtsam.NavState,
        bias: gtsam.imuBias.ConstantBias,
        *,
        covariance6: F64 | None,
        mode: FusionMode,
        detail: str = "",
    ) -> None:
        """Restart the smoother at ``stamp`` from ``nav``/``bias`` with priors; count why."""
        cfg = self.config
        self._n.resets += 1
        self._n.reset_reasons[reason] += 1
        self._n.last_reset = f"{reason} at {stamp} ns" + (f": {detail}" if detail else "")
        log.warning("fusion reset: %s", self._n.last_reset)
        pose_noise = (
            gtsam.noiseModel.Gaussian.Covariance(covariance6)
            if covariance6 is not None
            else self._sigmas6(cfg.reset_pose_sigma_rot_rad, cfg.reset_pose_sigma_pos_m)
        )
        self._start_chain(
            stamp,
            nav,
            bias,
            pose_noise,
            priors=True,
            velocity_sigma_m_s=cfg.reset_velocity_sigma_m_s,
        )
        if not self._update():
            raise LocalizationError(
                f"fusion: smoother restart at {stamp} ns failed ({self._n.last_reset})"
            )
        self._mode = mode
        assert self._latest is not None
        self._pim = gtsam.PreintegratedImuMeasurements(self._params, self._latest.bias)
        self._replay_imu_after(stamp)

    def _replay_imu_after(self, stamp: int) -> None:
        """Run the buffered IMU samples newer than ``stamp`` through the keyframe logic."""
        first = bisect.bisect_right(self._imu_stamps, stamp)
        replay = [
            (self._imu_stamps[i], self._imu_gyro[i], self._imu_accel[i])
            for i in range(first, len(self._imu_stamps))
        ]
        prev = self._imu_stamps[first - 1] if first > 0 else None
        for s, g, a in replay:
            self._step_imu(prev, s, g, a)
            prev = s

    def _trim_window(self) -> None:
        latest = self._latest
        assert latest is not None
        oldest_ok = latest.stamp_ns - self._attach_window_ns
        drop = bisect.bisect_left(self._kf_stamps, oldest_ok)
        if drop > 0:
            del self._keyframes[:drop]
            del self._kf_stamps[:drop]
        oldest = self._kf_stamps[0]
        n_imu = bisect.bisect_right(self._imu_stamps, oldest) - 1
        if n_imu > 64:
            del self._imu_stamps[:n_imu]
            del self._imu_gyro[:n_imu]
            del self._imu_accel[:n_imu]
        n_wheel = bisect.bisect_left(self._wheel_stamps, oldest) - 1
        if n_wheel > 32:
            del self._wheel_stamps[:n_wheel]
            del self._wheel_angles[:n_wheel]

    def _trim_before_init(self) -> None:
        """Before initialisation keep one window of IMU and wheel samples (late first pose)."""
        for stamps, *data in (
            (self._imu_stamps, self._imu_gyro, self._imu_accel),
            (self._wheel_stamps, self._wheel_angles),
        ):
            if not stamps:
                continue
            n = bisect.bisect_left(stamps, stamps[-1] - self._lag_ns) - 1
            if n > 64:
                del stamps[:n]
                for d in data:
                    del d[:n]

    def _keyframe_state(self, kf: _Keyframe) -> _State:
        latest = self._latest
        assert latest is not None
        if kf.index == latest.index:
            return latest
        pose = self._smoother.calculateEstimatePose3(X(kf.index))
        vel = self._smoother.calculateEstimateVector(V(kf.index))
        bias = self._smoother.calculateEstimateConstantBias(B(kf.index))
        return _State(kf.index, kf.stamp_ns, gtsam.NavState(pose, vel), bias)

    def _marginal(self, key: int) -> F64:
        if key not in self._marginal_cache:
            if self.config.smoother == "incremental":
                C = self._smoother.marginalCovariance(key)
            else:
                marg = gtsam.Marginals(
                    self._smoother.getFactors(), self._smoother.calculateEstimate()
                )
                C = marg.marginalCovariance(key)
            self._marginal_cache[key] = np.asarray(C, dtype=float)
        return self._marginal_cache[key]

    def _propagated_covariance(
        self, base: _State, pim: gtsam.PreintegratedImuMeasurements, H1: F64, H2: F64
    ) -> F64:
        """Pose covariance at the end of ``pim``: (pose, velocity, bias) marginals of the base
        keyframe (cross-correlations neglected) and the preintegration noise."""
        R = np.asarray(base.nav.attitude().matrix())
        nav_cov = np.zeros((9, 9))
        nav_cov[:6, :6] = self._marginal(X(base.index))
        nav_cov[6:, 6:] = R.T @ self._marginal(V(base.index)) @ R
        dR = np.asarray(pim.deltaRij().matrix())
        M = np.eye(9)
        M[3:6, 3:6] = dR.T
        M[6:9, 6:9] = dR.T
        C = (
            H1 @ nav_cov @ H1.T
            + H2 @ self._marginal(B(base.index)) @ H2.T
            + M @ np.asarray(pim.preintMeasCov()) @ M.T
        )
        C6 = C[:6, :6]
        return np.asarray(0.5 * (C6 + C6.T), dtype=float)

    # ------------------------------------------------------------------ wheel odometry

    def _wheel_angles_at(self, t: int) -> F64 | None:
        ws = self._wheel_stamps
        i = bisect.bisect_left(ws, t)
        if i < len(ws) and ws[i] == t:
            return self._wheel_angles[i]
        if i == 0 or i >= len(ws):
            return None
        w = (t - ws[i - 1]) / (ws[i] - ws[i - 1])
        return (1.0 - w) * self._wheel_angles[i - 1] + w * self._wheel_angles[i]

    def _resolve_wheel_odometry(self) -> None:
        """Wheel angles at keyframe stamps once the wheel stream covers them; add factors."""
        if not self._wheel_stamps:
            return
        prev: _Keyframe | None = None
        for kf in self._keyframes:
            if kf.wheel_angles_rad is None:
                kf.wheel_angles_rad = self._wheel_angles_at(kf.stamp_ns)
            if (
                prev is not None
                and not kf.odometry_added
                and kf.wheel_angles_rad is not None
                and prev.wheel_angles_rad is not None
            ):
                self._add_odometry_factor(prev, kf)
            prev = kf

    def _add_odometry_factor(self, a: _Keyframe, b: _Keyframe) -> None:
        cfg = self.config
        assert a.wheel_angles_rad is not None and b.wheel_angles_rad is not None
        b.odometry_added = True
        dt_s = (b.stamp_ns - a.stamp_ns) / _NS
        dq = b.wheel_angles_rad - a.wheel_angles_rad
        self._n.wheel_factors += 1
        if float(np.max(np.abs(dq))) / dt_s < cfg.standstill_wheel_speed_rad_s:
            self._n.standstill += 1
            self._new_factors.add(
                gtsam.BetweenFactorPose3(
                    X(a.index),
                    X(b.index),
                    gtsam.Pose3(),
                    self._sigmas6(cfg.standstill_sigma_rot_rad, cfg.standstill_sigma_pos_m),
                )
            )
            self._new_factors.add(
                gtsam.PriorFactorVector(
                    V(b.index),
                    np.zeros(3),
                    gtsam.noiseModel.Isotropic.Sigma(3, cfg.standstill_velocity_sigma_m_s),
                )
            )
            return
        left, right = side_increments(dq)
        inc = diff_drive_increment(left, right, self._wheel_radius_m, self._track_width_m)
        dist = math.hypot(inc.dx_m, inc.dy_m)
        pos = cfg.wheel_sigma_pos_m + cfg.wheel_sigma_pos_per_m * dist
        yaw = cfg.wheel_sigma_yaw_rad + cfg.wheel_sigma_yaw_per_rad * abs(inc.dyaw_rad)
        tilt = cfg.wheel_sigma_tilt_rad
        z = cfg.wheel_sigma_out_of_plane_m
        self._new_factors.add(
            gtsam.BetweenFactorPose3(
                X(a.index),
                X(b.index),
                increment_to_pose3(inc),
                gtsam.noiseModel.Diagonal.Sigmas(np.array([tilt, tilt, yaw, pos, pos, z])),
            )
        )

    # ------------------------------------------------------------------ poses

    def _process_pending_poses(self) -> None:
        while (
            self._pending_poses
            and self._imu_stamps
            and self._pending_poses[0].stamp_ns <= self._imu_stamps[-1]
        ):
            p = self._pending_poses.pop(0)
            self._attach_pose(p.stamp_ns, p.T_map_base, p.covariance6)

    def _pose_noise(self, cov: F64) -> Any:
        base = gtsam.noiseModel.Gaussian.Covariance(cov)
        cfg = self.config
        est: Any
        if cfg.pose_robust_kernel == "cauchy":
            est = gtsam.noiseModel.mEstimator.Cauchy.Create(cfg.pose_kernel_scale)
        elif cfg.pose_robust_kernel == "huber":
            est = gtsam.noiseModel.mEstimator.Huber.Create(cfg.pose_kernel_scale)
        else:
            return base
        return gtsam.noiseModel.Robust.Create(est, base)

    def _attach_pose(self, stamp: int, T_meas: F64, cov: F64) -> PoseUpdate:
        latest = self._latest
        assert latest is not None
        if stamp < latest.stamp_ns - self._attach_window_ns or stamp < self._kf_stamps[0]:
            self._n.poses_too_old += 1
            log.debug("fusion: pose at %d ns is older than the window, dropped", stamp)
            return PoseUpdate.TOO_OLD
        i = bisect.bisect_right(self._kf_stamps, stamp) - 1
        kf_j = self._keyframes[i]
        kf_k = kf_j
        if i + 1 < len(self._keyframes):
            nxt = self._keyframes[i + 1]
            if nxt.stamp_ns - stamp < stamp - kf_j.stamp_ns:
                kf_k = nxt
        state_j = self._keyframe_state(kf_j)
        # relative motion pose(stamp) -> pose(t_k), both predicted from keyframe j
        nav_t = self._propagate(state_j, stamp)
        nav_k = state_j.nav if kf_k is kf_j else self._propagate(state_j, kf_k.stamp_ns)
        delta = nav_t.pose().between(nav_k.pose())
        meas_k = gtsam.Pose3(T_meas).compose(delta)
        Ad = delta.inverse().AdjointMap()
        cov_k = Ad @ cov @ Ad.T
        pred_k = (
            latest.nav.pose()
            if kf_k.index == latest.index
            else self._smoother.calculateEstimatePose3(X(kf_k.index))
        )
        if self._gate_chi2 is not None:
            r = np.asarray(pred_k.localCoordinates(meas_k), dtype=float)
            S = cov_k + self._marginal(X(kf_k.index))
            d2 = float(r @ np.linalg.solve(S, r))
            if d2 > self._gate_chi2:
                self._n.poses_rejected += 1
                self._n.consecutive_rejections += 1
                log.debug("fusion: pose at %d ns rejected (chi2 %.1f)", stamp, d2)
                if self._n.consecutive_rejections >= self.config.pose_max_consecutive_rejections:
                    self._relocalize(meas_k, pred_k, cov_k)
                    return PoseUpdate.RELOCALIZED
                return PoseUpdate.REJECTED
        self._n.consecutive_rejections = 0
        self._new_factors.add(
            gtsam.PriorFactorPose3(X(kf_k.index), meas_k, self._pose_noise(cov_k))
        )
        if not self._update():
            self._reset_after_failure(latest.stamp_ns, latest.nav, latest.bias)
            return PoseUpdate.REJECTED
        self._n.poses_used += 1
        self._mode = FusionMode.NOMINAL
        return PoseUpdate.USED

    def _propagate(self, state: _State, t: int) -> gtsam.NavState:
        if t == state.stamp_ns:
            return state.nav
        pim = gtsam.PreintegratedImuMeasurements(self._params, state.bias)
        self._integrate(pim, state.stamp_ns, t)
        return pim.predict(state.nav, state.bias)

    def _relocalize(self, meas_k: gtsam.Pose3, pred_k: gtsam.Pose3, cov_k: F64) -> None:
        """Restart on a pose the gate kept rejecting (the estimate, not the poses, is off)."""
        latest = self._latest
        assert latest is not None
        self._n.consecutive_rejections = 0
        self._n.poses_used += 1
        # move the measured pose to the newest keyframe with the estimated relative motion
        pose = meas_k.compose(pred_k.between(latest.nav.pose()))
        self._reset(
            "relocalize",
            latest.stamp_ns,
            gtsam.NavState(pose, np.asarray(latest.nav.velocity())),
            latest.bias,
            covariance6=cov_k,
            mode=FusionMode.NOMINAL,
            detail=f"{self.config.pose_max_consecutive_rejections} poses rejected in a row",
        )
