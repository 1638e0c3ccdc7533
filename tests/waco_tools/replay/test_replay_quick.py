"""End to end on the simulated quick scenario: accuracy, reproducibility, outputs, guard."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from waco_tools.estimation.poses import covariance_ros_to_local
from waco_tools.io import messages as m
from waco_tools.io import topics
from waco_tools.io.log import LogReader, SensorLog
from waco_tools.localization.map import IcpMap
from waco_tools.model.io import load_model
from waco_tools.replay.config import PipelineConfig
from waco_tools.replay.driver import DriveOptions, drive
from waco_tools.replay.messages import icp_result_to_tuple
from waco_tools.replay.pipeline import LocalizationPipeline
from waco_tools.replay.run import ReplayOutputs, run_replay, sha256_of
from waco_tools.replay.scoring import read_ground_truth
from waco_tools.robot.description import load_description

Replay = tuple[dict[str, Any], ReplayOutputs]

# Stated accuracy on the quick room (6 x 5 m, a wall built 5 mm off its plan, a pipe and a box
# not in the model). Measured: APE RMSE 1.7-2.1 mm, max 3-5 mm (seeds 7 and 3).
APE_RMSE_BOUND_M = 0.005
APE_MAX_BOUND_M = 0.015


def test_quick_replay_meets_the_accuracy_bounds(quick_replay: Replay) -> None:
    summary, _ = quick_replay
    assert summary["ape_rmse_m"] < APE_RMSE_BOUND_M
    assert summary["ape_max_m"] < APE_MAX_BOUND_M
    assert summary["ape_rot_rmse_deg"] < 0.2
    assert summary["degraded"] == []
    assert summary["scans"] == 60
    assert summary["accepted_scans"] >= 50
    assert summary["rejected_scans"] == summary["scans"] - summary["accepted_scans"]
    # every IMU sample once the first scan (t = 0) is matched (its sweep ends at 0.1 s)
    assert summary["estimates"] >= 1175
    assert summary["ape_poses"] >= 590
    for key in ("icp_ms_median", "icp_ms_p95", "realtime_factor", "output_sha256", "hal"):
        assert key in summary
    json.dumps(summary, allow_nan=False)  # the --json summary is strict JSON


def test_two_replays_give_byte_identical_output(
    quick_replay: Replay, quick_mcap: Path, quick_model: Path, tmp_path: Path
) -> None:
    summary, outputs = quick_replay
    again_path = tmp_path / outputs.log_path.name  # the file name is inside the MCAP metadata
    again = run_replay(quick_mcap, quick_model, ReplayOutputs(again_path))
    assert again["output_sha256"] == summary["output_sha256"] == sha256_of(outputs.log_path)
    assert again_path.read_bytes() == outputs.log_path.read_bytes()


def test_reading_in_the_reader_process_or_in_process_gives_the_same_bytes(
    quick_replay: Replay, quick_mcap: Path, quick_model: Path, tmp_path: Path
) -> None:
    """The default replay reads, decodes and downsamples in a second process; feeding the
    pipeline in-process must give the same result log, byte for byte."""
    summary, outputs = quick_replay
    assert summary["reader_process"] is True
    assert summary["time_split_s"]["reader_downsample"] > 0.0
    inline_path = tmp_path / outputs.log_path.name
    inline = run_replay(
        quick_mcap, quick_model, ReplayOutputs(inline_path), options=DriveOptions(prefetch=False)
    )
    assert inline["reader_process"] is False
    assert "read_decode_other" in inline["time_split_s"]
    assert inline_path.read_bytes() == outputs.log_path.read_bytes()
    assert inline["pipeline"]["scans_accepted"] == summary["pipeline"]["scans_accepted"]


def test_result_log_holds_estimates_icp_results_and_the_resolved_config(
    quick_replay: Replay,
) -> None:
    summary, outputs = quick_replay
    with LogReader(outputs.log_path) as reader:
        info = reader.topics()
        assert info[topics.ESTIMATE_POSE].msgtype == "geometry_msgs/msg/PoseWithCovarianceStamped"
        assert info[topics.ICP_POSE].msgtype == "waco_msgs/msg/IcpResult"
        assert info[topics.ESTIMATE_POSE].count == summary["estimates"]
        assert info[topics.ICP_POSE].count == summary["scans"]
        meta = reader.metadata()
        config = PipelineConfig.model_validate(json.loads(meta["waco.replay.config"]))
        assert config == PipelineConfig()
        inputs = json.loads(meta["waco.replay.inputs"])
        assert inputs["log"] == "quick.mcap" and len(inputs["log_sha256"]) == 64
        icp = [icp_result_to_tuple(msg) for _, _, msg in reader.messages([topics.ICP_POSE])]
        with_cov = []
        for _, _, msg in reader.messages([topics.ESTIMATE_POSE]):
            est = m.pose_with_covariance_stamped_to_arrays(msg)
            if np.any(est.covariance):
                with_cov.append(est)
    accepted = [r for r in icp if r.accepted]
    assert len(accepted) == summary["accepted_scans"]
    assert all(r.time_ms == -1.0 for r in icp)  # no wall time in a reproducible output
    assert all(r.deskewed for r in icp[1:])  # every scan after the first fix is deskewed
    for r in accepted:
        assert r.reject_reason == "none" and r.fusion_update in ("initialized", "used")
        C = r.covariance
        assert np.allclose(C, C.T) and np.all(np.linalg.eigvalsh(C) > 0.0)
    # fused covariance at ~10 Hz (covariance_rate_hz), positive definite in both conventions
    assert 50 <= len(with_cov) <= 62
    for est in with_cov[::10]:
        local = covariance_ros_to_local(est.covariance, est.T_frame_body)
        assert np.all(np.linalg.eigvalsh(0.5 * (local + local.T)) > 0.0)


def test_tum_trajectory_loads_in_evo(quick_replay: Replay) -> None:
    from evo.tools import file_interface

    summary, outputs = quick_replay
    assert outputs.tum_path is not None
    traj = file_interface.read_tum_trajectory_file(str(outputs.tum_path))
    assert traj.num_poses == summary["estimates"]
    with LogReader(outputs.log_path) as reader:
        first = next(iter(reader.messages([topics.ESTIMATE_POSE])))[2]
    est = m.pose_with_covariance_stamped_to_arrays(first)
    assert traj.timestamps[0] == pytest.approx(est.stamp_ns * 1e-9, abs=1e-9)
    assert np.allclose(traj.poses_se3[0], est.T_frame_body, atol=1e-8)


def test_replay_of_a_time_window_starts_from_the_wheel_odometry(
    quick_mcap: Path, quick_model: Path, tmp_path: Path
) -> None:
    """--start 2.0 s: the robot has driven 0.26 m; the initial guess follows /wheel/odom.
    (A window starting closer to the turn at 3 s localizes worse: some of its first scans
    see no floor, ICP rejects them as degenerate, and the fusion's bias is still unknown.)"""
    from waco_tools.replay.driver import DriveOptions

    summary = run_replay(
        quick_mcap,
        quick_model,
        ReplayOutputs(tmp_path / "window.mcap"),
        options=DriveOptions(start_s=2.0, end_s=4.0),
    )
    assert summary["replayed_s"] == pytest.approx(2.0, abs=0.02)
    assert summary["pipeline"]["first_fix_ns"] == 2_000_000_000
    assert summary["ape_rmse_m"] < APE_RMSE_BOUND_M
    assert 375 <= summary["estimates"] <= 381  # 200 Hz from the first fix (sweep end 2.1 s)


def test_estimators_only_ever_get_a_sensor_log(quick_mcap: Path, quick_model: Path) -> None:
    icp_map = IcpMap.from_model(load_model(quick_model))
    pipe = LocalizationPipeline.from_description(
        icp_map, PipelineConfig(), load_description(), np.eye(4)
    )
    with LogReader(quick_mcap) as reader:
        with pytest.raises(TypeError, match="SensorLog"):
            drive(reader, pipe, None)  # type: ignore[arg-type]
        assert topics.GT_BASE_POSE not in SensorLog(reader).topics()
    gt = read_ground_truth(quick_mcap, 0, 10**10)  # the scorer reads it separately
    # 100 Hz with the wheel samples (every 5th SYNC; the first at 8 ms) over the 6 s run
    assert gt is not None and gt.n == 599
