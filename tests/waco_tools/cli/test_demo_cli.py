"""`waco demo --quick`: the paper's experiment end to end, reduced (one dot per location):
calibration routine + solver, three paired experiments through the whole stack (CAN loop,
plant, live localization, manager, HAL with the paper's routine for the uncalibrated head and
the planned one for the calibrated head), replay, evaluation, Table I twice."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from waco_tools.cli.main import cli


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("demo")
    res = CliRunner().invoke(
        cli, ["demo", "--quick", "--out", str(out / "d"), "--json", str(out / "s.json")]
    )
    return {"exit": res.exit_code, "output": res.output, "out": out, "exc": res.exception}


@pytest.mark.slow
def test_quick_demo_runs_and_prints_table_i_twice(demo_run: dict[str, Any]) -> None:
    assert demo_run["exit"] == 0, (demo_run["exc"], demo_run["output"][-2000:])
    text = demo_run["output"]
    assert "Uncalibrated sensor head (the injected extrinsic error), the paper's HAL" in text
    assert "After the calibration workflow, waco's planned HAL routine" in text
    assert text.count("| B |") == 2
    summary = json.loads((demo_run["out"] / "s.json").read_text())
    assert summary == json.loads((demo_run["out"] / "d" / "demo.json").read_text())
    assert set(summary["locations"]) == {"A", "B", "C"}
    assert all(v["n"] == 1 for v in summary["locations"].values())
    assert summary["ape_rmse_m"] is not None and summary["ape_rmse_m"] < 0.01
    assert summary["head_routines"] == {"uncalibrated": "paper", "calibrated": "planned"}
    assert summary["locations"] == summary["calibrated"]["locations"]
    times = summary["timeline_s"]  # quick: no loop; the longest experiment is replayed
    assert set(times) == {"calibration", "experiments", "replay", "evaluation"}
    assert 0.0 < times["calibration"] < times["experiments"] <= times["replay"]
    assert times["replay"] <= times["evaluation"] <= summary["wall_s"]
    for head, routine in summary["head_routines"].items():
        report = (Path(summary[head]["report"]) / "report.md").read_text()
        assert f"{head} sensor head, {routine} HAL routine" in report.splitlines()[0]
    # the same dots against the simulator's exact tips: one dot each, and (the total station's
    # noise is 0.75 mm per axis) never identical to the measured errors
    exact = summary["locations_true"]
    assert set(exact) == {"A", "B", "C"} and all(v["n"] == 1 for v in exact.values())
    for loc, v in exact.items():
        measured = summary["locations"][loc]["mean_abs_mm"]
        assert 0.0 < abs(v["mean_abs_mm"] - measured) < 5.0, (loc, v, measured)
    assert "true abs [mm]" in text


@pytest.mark.slow
def test_the_uncalibrated_error_grows_with_the_reference_distance_and_waco_removes_it(
    demo_run: dict[str, Any],
) -> None:
    """Through the paper's routine, B's lateral reference is 11.5 m away and A's 1.7 m: the
    injected beam rotation errors cost far more at B, and C's vertical reference, the floor,
    is inclined in reality. After the calibration workflow, with waco's planned routine (B
    looks at the north wall, C at the ceiling), every location is within 3 mm; the
    calibration brings the beam directions closer than half the smallest injected error."""
    summary = json.loads((demo_run["out"] / "s.json").read_text())
    unc = summary["uncalibrated"]["locations"]
    cal = summary["calibrated"]["locations"]
    assert unc["B"]["mean_abs_mm"] > 10.0 > 3.0 * unc["A"]["mean_abs_mm"]
    assert unc["C"]["mean_abs_mm"] > 8.0
    assert all(cal[loc]["mean_abs_mm"] < 3.0 for loc in "ABC"), cal
    errs = summary["calibration"]["direction_error_deg"]
    assert max(errs["calibrated"].values()) < 0.5 * min(errs["nominal"].values())
