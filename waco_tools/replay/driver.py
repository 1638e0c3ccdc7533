"""Drive a :class:`LocalizationPipeline` with the messages of a :class:`SensorLog`.

Only a ``SensorLog`` comes in, so the estimators cannot read ground truth. Messages are
decoded into arrays at this edge (header stamps, not log times, are the measurement times),
fed in log-time order, and the results are written as ROS 2 messages: the fused estimate on
``/estimate/base_pose`` at IMU rate (or ``output_rate_hz``), every matched scan on
``/localization/icp_pose`` (``waco_msgs/IcpResult``, log time = when the result was ready).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from waco_tools.errors import LogError
from waco_tools.estimation.fusion import FusionDiagnostics
from waco_tools.io import topics
from waco_tools.io.log import LogWriter, SensorLog
from waco_tools.replay.messages import estimate_msg, icp_result_msg
from waco_tools.replay.pipeline import LocalizationPipeline, PipelineDiagnostics, ScanOutcome
from waco_tools.replay.prefetch import ImuInput, Input, JointInput, decode_inputs

log = logging.getLogger(__name__)

F64 = NDArray[np.float64]
_NS = 1_000_000_000

#: Sensor topics the pipeline reads, and the ones it cannot do without.
INPUT_TOPICS = (topics.LIDAR_POINTS, topics.IMU, topics.JOINT_STATES)
REQUIRED_TOPICS = (topics.LIDAR_POINTS, topics.IMU)
_TYPES = {
    topics.LIDAR_POINTS: "sensor_msgs/msg/PointCloud2",
    topics.IMU: "sensor_msgs/msg/Imu",
    topics.JOINT_STATES: "sensor_msgs/msg/JointState",
}


@dataclass(frozen=True)
class DriveOptions:
    """Which part of the log to feed and how fast. Times in seconds from the log start."""

    start_s: float | None = None
    end_s: float | None = None
    topics: tuple[str, ...] | None = None  # default: every INPUT_TOPICS topic in the log
    rate: float | None = None  # times real time (sleeping); None: as fast as possible
    record_timing: bool = False  # ICP wall times into the messages (output not reproducible)
    # run_replay: read, decode and downsample in a reader process (same output, faster)
    prefetch: bool = True


@dataclass(frozen=True, eq=False)
class DriveResult:
    """The fused trajectory as output, the scan outcomes and the run's counters."""

    stamps_ns: NDArray[np.int64]
    T_map_base: F64  # (N, 4, 4)
    scans: list[ScanOutcome] = field(repr=False)
    pipeline: PipelineDiagnostics
    fusion: FusionDiagnostics
    topics: tuple[str, ...]  # input topics fed
    start_ns: int
    end_ns: int
    wall_s: float  # wall time of the message loop
    output_s: float = 0.0  # of which producing and writing the fused estimates

    @property
    def replayed_s(self) -> float:
        return (self.end_ns - self.start_ns) / _NS

    @property
    def realtime_factor(self) -> float:
        return self.replayed_s / self.wall_s if self.wall_s > 0 else float("inf")


def select_topics(sensor_log: SensorLog, wanted: Sequence[str] | None) -> tuple[str, ...]:
    """The input topics to feed: checked for presence and message type."""
    have = sensor_log.topics()
    if wanted is None:
        chosen = tuple(t for t in INPUT_TOPICS if t in have)
    else:
        unknown = [t for t in wanted if t not in INPUT_TOPICS]
        if unknown:
            raise LogError(
                f"replay reads {', '.join(INPUT_TOPICS)}; cannot use {', '.join(unknown)}"
            )
        absent = [t for t in wanted if t not in have]
        if absent:
            raise LogError(f"{sensor_log.path}: no topic {', '.join(absent)} in this log")
        chosen = tuple(dict.fromkeys(wanted))
    missing = [t for t in REQUIRED_TOPICS if t not in chosen]
    if missing:
        where = "in this log" if wanted is None else "among --topics"
        raise LogError(
            f"{sensor_log.path}: no {', '.join(missing)} {where}; replay needs "
            f"{' and '.join(REQUIRED_TOPICS)}"
        )
    for t in chosen:
        if have[t].msgtype != _TYPES[t]:
            raise LogError(
                f"{sensor_log.path}: {t} has type {have[t].msgtype}, expected {_TYPES[t]}"
            )
        if have[t].count == 0:
            raise LogError(f"{sensor_log.path}: {t} has no messages")
    return chosen


def time_range_ns(
    sensor_log: SensorLog, start_s: float | None, end_s: float | None
) -> tuple[int, int]:
    """Absolute [start, end) log times [ns] of ``start_s`` / ``end_s`` seconds from the log
    start; an empty or inverted range is an error."""
    t0, t1 = sensor_log.start_ns, sensor_log.end_ns
    if t0 is None or t1 is None:
        raise LogError(f"{sensor_log.path}: log has no messages")
    start = t0 if start_s is None else t0 + round(start_s * _NS)
    end = t1 + 1 if end_s is None else t0 + round(end_s * _NS)
    if start_s is not None and not start_s >= 0.0:
        raise LogError(f"--start must be >= 0 s, got {start_s}")
    if end <= start or start > t1:
        raise LogError(
            f"{sensor_log.path}: empty time range [{(start - t0) / _NS:.3f}, "
            f"{(end - t0) / _NS:.3f}) s of a {(t1 - t0) / _NS:.3f} s log"
        )
    return start, end


def drive(
    sensor_log: SensorLog,
    pipeline: LocalizationPipeline,
    writer: LogWriter | None,
    options: DriveOptions | None = None,
    *,
    progress: Callable[[float], None] | None = None,
    clock: Callable[[], float] = time.perf_counter,
    sleep: Callable[[float], None] = time.sleep,
    source: Iterable[Input] | None = None,
) -> DriveResult:
    """Feed the log's sensor messages through ``pipeline``; write results to ``writer``.

    Only a :class:`SensorLog` is accepted (the ground-truth guard). ``clock`` [s] and
    ``sleep`` pace ``options.rate`` (injectable for tests). ``source`` gives the decoded
    inputs of the same topics and time range from elsewhere (a :class:`Prefetcher` of this
    log); by default they are decoded here.
    """
    if not isinstance(sensor_log, SensorLog):
        raise TypeError(
            f"drive() reads a SensorLog (no ground truth), not a {type(sensor_log).__name__}"
        )
    options = options if options is not None else DriveOptions()
    chosen = select_topics(sensor_log, options.topics)
    start_ns, end_ns = time_range_ns(sensor_log, options.start_s, options.end_s)
    cfg = pipeline.config
    period_ns = round(_NS / cfg.output_rate_hz) if cfg.output_rate_hz > 0 else 0
    cov_period_ns = round(_NS / cfg.covariance_rate_hz) if cfg.covariance_rate_hz > 0 else None
    last_cov: int | None = None
    stamps: list[int] = []
    poses: list[F64] = []
    scans: list[ScanOutcome] = []
    last_out: int | None = None
    output_s = 0.0  # fused estimates out: estimate(), message, write
    last_stamp_ns = start_ns
    wall0 = clock()
    first_log_ns: int | None = None
    progress_step_ns = _NS // 10
    next_progress = start_ns

    def emit(outcomes: list[ScanOutcome], log_ns: int) -> None:
        for o in outcomes:
            scans.append(o)
            if writer is not None:
                writer.write(
                    topics.ICP_POSE, icp_result_msg(o, record_timing=options.record_timing), log_ns
                )

    if source is None:
        messages = sensor_log.messages(chosen, start_ns, end_ns)
        source = decode_inputs(messages, sensor_log.path, cfg.icp.preprocess, cfg.deskew_time_bins)
    for item in source:
        log_ns = item.log_ns
        if first_log_ns is None:
            first_log_ns = log_ns
        if options.rate is not None:
            ahead_s = (log_ns - first_log_ns) / _NS / options.rate - (clock() - wall0)
            if ahead_s > 0:
                sleep(ahead_s)
        last_stamp_ns = log_ns
        if isinstance(item, ImuInput):
            stamp = item.stamp_ns
            emit(pipeline.on_imu(stamp, item.gyro_rad_s, item.accel_m_s2), log_ns)
            due = last_out is None or stamp - last_out >= period_ns - period_ns // 50
            if pipeline.initialized and due and (last_out is None or stamp > last_out):
                t_out = clock()
                with_cov = cov_period_ns is not None and (
                    last_cov is None or stamp - last_cov >= cov_period_ns - cov_period_ns // 50
                )
                est = pipeline.estimate(stamp, with_covariance=with_cov)
                assert est is not None
                last_out = stamp
                if with_cov:
                    last_cov = stamp
                stamps.append(stamp)
                poses.append(est.T_map_base)
                if writer is not None:
                    writer.write(topics.ESTIMATE_POSE, estimate_msg(est), log_ns)
                output_s += clock() - t_out
        elif isinstance(item, JointInput):
            joints = pipeline.on_joint_state(
                item.stamp_ns, item.names, item.position_rad, item.velocity_rad_s
            )
            emit(joints, log_ns)
        else:
            emit(pipeline.on_downsampled_sweep(item.sweep), log_ns)
        if progress is not None and log_ns >= next_progress:
            progress((log_ns - start_ns) / _NS)
            next_progress = log_ns + progress_step_ns
    emit(pipeline.flush(), last_stamp_ns)
    wall_s = clock() - wall0
    if progress is not None:
        progress((last_stamp_ns - start_ns) / _NS)
    T_all = np.asarray(poses, dtype=float).reshape(-1, 4, 4)
    if len(T_all):  # rotations re-orthonormalised in one go (gtsam drifts by ~1e-6)
        T_all[:, :3, :3] = Rotation.from_matrix(T_all[:, :3, :3]).as_matrix()
    return DriveResult(
        stamps_ns=np.asarray(stamps, dtype=np.int64),
        T_map_base=T_all,
        scans=scans,
        pipeline=pipeline.diagnostics(),
        fusion=pipeline.fusion.diagnostics(),
        topics=chosen,
        start_ns=start_ns,
        end_ns=min(end_ns, last_stamp_ns) if first_log_ns is not None else start_ns,
        wall_s=wall_s,
        output_s=output_s,
    )
