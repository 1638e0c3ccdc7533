"""Scenarios as the benchmarks run them.

The shipped ``paper_site.yaml`` runs the paper's experiment (mission ``experiment``); the
simulation and control-loop benchmarks measure the stack under a fixed, repeatable load
instead: the same scripted drive for every run (drive, turn, drive; the arm moving).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from waco_tools.scenario.loader import LoadedScenario, load_scenario
from waco_tools.scenario.schema import ScriptedMission

SCENARIOS = Path(__file__).resolve().parents[1] / "datasets" / "scenarios"

PAPER_SITE_DRIVE = ScriptedMission.model_validate(
    {
        "kind": "scripted",
        "base": [
            {"duration_s": 1.0},
            {"duration_s": 4.0, "v_m_s": 0.4},
            {"duration_s": 3.0, "omega_rad_s": 0.5},
            {"duration_s": 6.0, "v_m_s": 0.5},
            {"duration_s": 3.0, "omega_rad_s": -0.4},
        ],
        "arm": [
            {"duration_s": 4.0, "joints_rad": [4.806, 2.923, 1.003, 4.203, 1.443, 1.321]},
            {"duration_s": 4.0, "joints_rad": [4.3, 2.6, 1.3, 4.0, 1.6, 1.0]},
            {"duration_s": 4.0, "joints_rad": [5.2, 3.1, 0.9, 4.4, 1.3, 1.6]},
        ],
    }
)


def load_bench_scenario(name: str) -> LoadedScenario:
    """``datasets/scenarios/NAME.yaml``; paper_site with the scripted drive as its mission."""
    loaded = load_scenario(SCENARIOS / f"{name}.yaml")
    if name == "paper_site":
        spec = loaded.spec.model_copy(update={"mission": PAPER_SITE_DRIVE})
        loaded = dataclasses.replace(loaded, spec=spec)
    return loaded
