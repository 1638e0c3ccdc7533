"""The experiment mission through the whole stack: the manager in the control loop, over
virtual CAN, on the PyBullet plant, with live localization (the robot computer) — one unit
of the quick scenario: start ~2 m from T1 facing away, navigate, approach, HAL, place."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from controller_loop.missions.experiment import unit_scenario
from controller_loop.simulation import simulate
from waco_tools.evaluation.logs import read_run
from waco_tools.io import topics
from waco_tools.io.log import LogReader
from waco_tools.scenario.loader import load_scenario
from waco_tools.tasks import task_poses

QUICK_START = (2.9, 2.3, 150.0)
PHASES = ["startup", "navigate", "approach", "hal", "adjust", "place", "retract", "done"]


@pytest.fixture(scope="module")
def unit_run(quick_scenario_path: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    loaded = load_scenario(quick_scenario_path)
    unit = unit_scenario(loaded, dot_ids=["T1.0"], start_pose=QUICK_START)
    out = tmp_path_factory.mktemp("unit") / "T1.0.mcap"
    summary = simulate(unit, out)
    return {"loaded": loaded, "summary": summary.as_dict(), "log": out}


@pytest.mark.slow
def test_the_dot_is_placed_within_2_mm_by_the_total_station(unit_run: dict[str, Any]) -> None:
    (task,) = unit_run["summary"]["tasks"]
    assert task["id"] == "T1.0" and task["location"] == "A" and task["status"] == "placed"
    commanded = next(t for t in task_poses(unit_run["loaded"]) if t.dot_id == "T1.0")
    assert task["commanded_xyz"] == pytest.approx(list(commanded.position_m))
    err = np.asarray(task["placed_xyz"]) - commanded.position_m
    assert np.linalg.norm(err) < 0.002, err
    # the evaluation reads the same placement back from the log
    (placement,) = read_run(unit_run["log"]).placements
    assert placement.placed_xyz_m == pytest.approx(task["placed_xyz"])
    # and the simulator's exact dot: the measured one is within the total station's noise of it
    (exact,) = read_run(unit_run["log"], truth="simulator").placements
    sigma_m = unit_run["loaded"].spec.sensors.total_station.sigma_m
    noise_m = np.asarray(placement.placed_xyz_m) - exact.placed_xyz_m
    assert 0.0 < np.linalg.norm(noise_m) < 5.0 * sigma_m, noise_m
    assert exact.commanded_xyz_m == pytest.approx(placement.commanded_xyz_m)
    assert 5.0 < unit_run["summary"]["mission_s"] < 40.0


@pytest.mark.slow
def test_the_state_sequence_is_logged(unit_run: dict[str, Any]) -> None:
    with LogReader(unit_run["log"]) as reader:
        texts = [str(msg.data) for _, _, msg in reader.messages([topics.MISSION_STATE])]
    states = [m.group(1) for t in texts if (m := re.match(r"\w+ -> (\w+)", t))]
    dedup = [s for i, s in enumerate(states) if i == 0 or s != states[i - 1]]
    assert dedup == PHASES, texts


@pytest.mark.slow
def test_live_localization_ran_without_ground_truth(unit_run: dict[str, Any]) -> None:
    loc = unit_run["summary"]["localization"]
    assert loc["scans"] > 0 and loc["scans_accepted"] >= 0.8 * loc["scans"]
    report = unit_run["summary"]["mission_report"]
    (dot,) = report["dots"]
    assert dot["hal"]["status"] == "ok" and dot["hal"]["residual_rms_m"] < 0.002
    assert report["timing"]["mpc"]["count"] > 0
