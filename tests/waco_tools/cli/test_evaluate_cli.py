"""`waco evaluate` on hand-made logs with known answers."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from waco_tools.cli.main import cli
from waco_tools.geometry import make_T
from waco_tools.io import messages as m
from waco_tools.io import topics
from waco_tools.io.log import LogWriter
from waco_tools.io.typestore import get_typestore

# tool into the south wall (normal +y): lateral = +x, vertical = z
R_TOOL = np.column_stack([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def _status(stamp_ns: int, dot_id: str, status: str, T: np.ndarray, head: str = "") -> object:
    cls = get_typestore().types["waco_msgs/msg/TaskStatus"]
    reason = "" if status == "placed" else "unreachable"
    header = m.make_header(stamp_ns, "map")
    return cls(
        header=header, dot_id=dot_id, status=status, reason=reason, tool_pose=m.T_to_pose(T),
        head=head,
    )  # fmt: skip


def write_run(path: Path, shift_m: np.ndarray, exact_shift_m: np.ndarray | None = None) -> None:
    """Nine dots (the last failed), measured ``shift_m`` off; with ``exact_shift_m`` the
    simulator's exact dots too."""
    dots = []
    for i in range(9):
        p = np.array([2.0 + 0.05 * (i % 3), 0.15, 1.0 + 0.05 * (i // 3)])
        dots.append((f"A.{i}", make_T(R_TOOL, p)))
    with LogWriter(path, {"waco.scenario_name": "test"}) as w:
        tasks = [m.task_msg(d, "A", T, wall="S", side="left", index_in_pattern=i)
                 for i, (d, T) in enumerate(dots)]  # fmt: skip
        w.write(topics.TASKS, m.task_array_msg(0, "map", tasks), 0)
        for k in range(101):  # ground truth: standing at (2, 1.2) facing -y
            t = k * 10_000_000
            w.write(
                topics.GT_BASE_POSE,
                m.pose_stamped_msg(t, "map", make_T(np.eye(3), [2, 1.2, 0.165])),
                t,
            )
        for i, (dot_id, T) in enumerate(dots):
            t = (i + 1) * 100_000_000
            if i == 8:
                w.write(topics.TASK_STATUS, _status(t, dot_id, "failed", T), t)
                continue
            w.write(topics.TASK_STATUS, _status(t, dot_id, "placed", T), t)
            w.write(topics.GT_TOTAL_STATION, m.point_stamped_msg(t, "map", T[:3, 3] + shift_m), t)
            if exact_shift_m is not None:
                exact = m.point_stamped_msg(t, "map", T[:3, 3] + exact_shift_m)
                w.write(topics.GT_PLACEMENT, exact, t)


def write_result(path: Path, offset_m: np.ndarray) -> None:
    with LogWriter(path, {}) as w:
        for k in range(101):
            t = k * 10_000_000
            T = make_T(np.eye(3), np.array([2, 1.2, 0.165]) + offset_m)
            msg = m.pose_with_covariance_stamped_msg(t, "map", T, np.eye(6) * 1e-4)
            w.write(topics.ESTIMATE_POSE, msg, t)


@pytest.fixture
def logs(tmp_path: Path) -> tuple[Path, Path]:
    run, result = tmp_path / "run.mcap", tmp_path / "result.mcap"
    write_run(run, np.array([0.004, 0.0, -0.003]))  # 5 mm in the wall plane, rigid
    write_result(result, np.array([0.02, 0.0, 0.0]))
    return run, result


def test_known_errors(logs: tuple[Path, Path], tmp_path: Path) -> None:
    run, result = logs
    out, js = tmp_path / "report", tmp_path / "s.json"
    r = CliRunner().invoke(
        cli, ["evaluate", str(run), str(result), "--out", str(out), "--json", str(js)]
    )
    assert r.exit_code == 0, r.output
    summary = json.loads(js.read_text())
    a = summary["locations"]["A"]
    assert a["n"] == 8
    assert a["mean_abs_mm"] == pytest.approx(5.0, abs=1e-6)
    assert a["mean_rel_mm"] == pytest.approx(0.0, abs=1e-6)  # rigid shift: no relative error
    assert summary["ape_rmse_m"] == pytest.approx(0.02, abs=1e-9)
    assert summary["failed_dots"] == [{"dot": "A.8", "reason": "unreachable"}]
    assert (out / "report.md").exists() and (out / "table_i.md").exists()
    assert any(p.suffix == ".png" for p in out.iterdir())


def test_result_without_estimate_is_a_clear_error(logs: tuple[Path, Path], tmp_path: Path) -> None:
    run, _ = logs
    r = CliRunner().invoke(cli, ["evaluate", str(run), str(run), "--out", str(tmp_path / "o")])
    assert r.exit_code != 0
    assert "no /estimate/base_pose topic" in str(r.exception) + r.output


def write_paired_run(path: Path, shifts_m: dict[str, np.ndarray]) -> None:
    """Each of 4 dots placed once per head (a paired experiment), the head's own shift."""
    with LogWriter(path, {"waco.scenario_name": "test"}) as w:
        dots = [(f"A.{i}", make_T(R_TOOL, [2.0 + 0.05 * i, 0.15, 1.0])) for i in range(4)]
        tasks = [m.task_msg(d, "A", T, wall="S", side="left", index_in_pattern=i)
                 for i, (d, T) in enumerate(dots)]  # fmt: skip
        w.write(topics.TASKS, m.task_array_msg(0, "map", tasks), 0)
        t = 0
        for dot_id, T in dots:
            for head, shift in shifts_m.items():
                t += 100_000_000
                w.write(topics.TASK_STATUS, _status(t, dot_id, "placed", T, head), t)
                p = T[:3, 3] + shift
                w.write(topics.GT_TOTAL_STATION, m.point_stamped_msg(t, "map", p), t)


def _summary(run: Path, out: Path, *options: str) -> dict[str, Any]:
    """`waco evaluate RUN --out OUT OPTIONS --no-figures`: its JSON summary (must succeed)."""
    js = out.with_suffix(".json")
    r = CliRunner().invoke(
        cli, ["evaluate", str(run), "--out", str(out), *options, "--json", str(js), "--no-figures"]
    )
    assert r.exit_code == 0, r.output
    summary: dict[str, Any] = json.loads(js.read_text())
    return summary


def test_paired_heads_are_scored_one_at_a_time(tmp_path: Path) -> None:
    run = tmp_path / "paired.mcap"
    write_paired_run(run, {"good": np.array([0.001, 0.0, 0.0]), "bad": np.array([0.0, 0.0, 0.02])})
    r = CliRunner().invoke(cli, ["evaluate", str(run), "--out", str(tmp_path / "o")])
    assert r.exit_code != 0
    assert "several head calibrations ['bad', 'good']" in str(r.exception) + r.output
    for head, mm in (("good", 1.0), ("bad", 20.0)):
        a = _summary(run, tmp_path / head, "--head", head)["locations"]["A"]
        assert a["n"] == 4 and a["mean_abs_mm"] == pytest.approx(mm, abs=1e-6)
    r = CliRunner().invoke(
        cli, ["evaluate", str(run), "--out", str(tmp_path / "x"), "--head", "nope"]
    )
    assert r.exit_code != 0
    assert "no placements with head calibration 'nope'" in str(r.exception) + r.output


def test_truth_simulator_scores_the_exact_dots(tmp_path: Path) -> None:
    run = tmp_path / "run.mcap"
    # measured 5 mm off in the wall plane, exactly 1 mm off laterally plus 7 mm in depth
    write_run(run, np.array([0.004, 0.0, -0.003]), np.array([0.001, -0.007, 0.0]))
    for truth, mm in (("total-station", 5.0), ("simulator", 1.0)):
        summary = _summary(run, tmp_path / truth, "--truth", truth)
        assert summary["truth"] == truth.replace("-", "_")
        assert summary["locations"]["A"]["mean_abs_mm"] == pytest.approx(mm, abs=1e-6)
        assert summary["locations"]["A"]["n"] == 8


def test_truth_simulator_without_exact_dots_is_a_clear_error(tmp_path: Path) -> None:
    run = tmp_path / "run.mcap"
    write_run(run, np.array([0.004, 0.0, -0.003]))  # a real run: total station only
    out = tmp_path / "o"
    r = CliRunner().invoke(cli, ["evaluate", str(run), "--out", str(out), "--truth", "simulator"])
    assert r.exit_code != 0
    assert f"{run}: no /ground_truth/placement topic" in str(r.exception) + r.output
    assert not out.exists()
