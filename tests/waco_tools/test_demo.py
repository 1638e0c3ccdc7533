"""The demo's measurement floor: what a perfect robot would score given the total station."""

from __future__ import annotations

import numpy as np
import pytest

from waco_tools.demo import total_station_floor_mm
from waco_tools.evaluation.placement import Placement, evaluate_placements


def test_the_floor_is_what_a_perfect_robot_scores_through_the_total_station() -> None:
    floor = total_station_floor_mm()
    rng = np.random.default_rng(0)
    sigma_m = floor["sigma_mm"] * 1e-3
    placements = []
    for k in range(300):  # 300 patterns of 9 perfectly placed dots on the wall y = 0
        for i in range(9):
            g = np.array([0.05 * (i % 3), 0.0, 1.0 + 0.05 * (i // 3)])
            p = Placement(
                task_id=f"P{k}.{i}", location="A", pattern_id=f"P{k}",
                commanded_xyz_m=g, placed_xyz_m=g + rng.normal(0.0, sigma_m, 3),
                u_axis=np.array([1.0, 0.0, 0.0]), normal=np.array([0.0, -1.0, 0.0]),
            )  # fmt: skip
            placements.append(p)
    (loc,) = evaluate_placements(placements).locations
    assert loc.abs_inplane.mean * 1e3 == pytest.approx(floor["abs"], rel=0.03)
    assert loc.rel_inplane.mean * 1e3 == pytest.approx(floor["rel"], rel=0.03)
