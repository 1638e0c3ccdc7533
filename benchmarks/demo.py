"""The paper's experiment end to end (issue 7): ``waco demo`` in its default mode.

Calibration routine (16 poses) beside one A -> B -> C loop with the trolley dropped on the path,
then 27 paired experiments (each dot from a random start 2.5-4 m away; the paper's HAL routine
solved with the uncalibrated head, waco's planned routine with the calibrated head, one dot
each), replay of the loop, evaluation. Reports Table I per head beside the paper, the wall
time against the 10-minute goal, the CPU and simulated seconds behind it, the per-unit
simulated and wall times, and the calibration's beam direction errors.
"""

from __future__ import annotations

import resource
import tempfile
from pathlib import Path
from typing import Any

import numpy as np


def run(mode: str = "default", hal_routine: str = "both") -> dict[str, Any]:
    from waco_tools.demo import demo_heads, run_demo

    cpu0 = _cpu_s()
    with tempfile.TemporaryDirectory(prefix="waco_bench_demo_") as tmp:
        res = run_demo(
            Path(tmp) / "demo",
            mode,  # type: ignore[arg-type]
            workers=2,
            hal_routine=hal_routine,  # type: ignore[arg-type]
        )
    cpu_s = _cpu_s() - cpu0
    sims = [s for s in res["simulations"] if s["unit"] != "loop"]
    loop = next((s for s in res["simulations"] if s["unit"] == "loop"), None)
    out: dict[str, Any] = {
        "mode": mode,
        "hal_routine": hal_routine,
        "wall_s": res["wall_s"],
        # wall seconds from the start at which each part ended (the experiments run from the
        # calibration's end; the loop's replay runs in this process beside them)
        "timeline_s": res["timeline_s"],
        # CPU seconds of this process and the pool's workers (reaped when the demo ends): the
        # host's steal time is not in it, so cpu_s / 2 is what two idle cores would take
        "cpu_s": round(cpu_s, 1),
        "units": len(sims),
        "unit_simulated_s_median": float(np.median([s["simulated_s"] for s in sims])),
        # the work, independent of the host's speed: every simulation's simulated seconds
        "simulated_s_total": round(
            sum(s["simulated_s"] for s in res["simulations"]) + res["calibration"]["simulated_s"],
            1,
        ),
        "unit_wall_s_median": float(np.median([s["wall_s"] for s in sims])),
        "unit_realtime_factor_median": float(
            np.median([s["simulated_s"] / s["wall_s"] for s in sims])
        ),
        "calibration": {
            "poses": res["calibration"]["poses"],
            "simulated_s": res["calibration"]["simulated_s"],
            "wall_s": res["calibration"]["wall_s"],
            "direction_error_deg": res["calibration"]["direction_error_deg"],
        },
        "ape_rmse_mm": None if res["ape_rmse_m"] is None else 1e3 * res["ape_rmse_m"],
    }
    if loop is not None:
        out["loop"] = {
            "simulated_s": loop["simulated_s"],
            "wall_s": loop["wall_s"],
            "replans": loop.get("replans"),
            "placed": res["loop"]["placed"],
            "failed": len(res["loop"]["failed"]),
        }
    for head in demo_heads(hal_routine):  # type: ignore[arg-type]
        out[head] = _table_i(res[head]["locations"])
        out[head]["failed_dots"] = len(res[head]["failed_dots"])
        # the same dots against the simulator's exact marker tip (no total-station noise)
        out[f"{head}_true"] = _table_i(res[head].get("locations_true", {}))
    return out


def _cpu_s() -> float:
    """User + system CPU seconds of this process and its reaped children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _table_i(locations: dict[str, Any]) -> dict[str, Any]:
    """Table I's figures per location, sorted by location."""
    keys = ("mean_abs_mm", "mean_rel_mm", "max_abs_mm", "n")
    return {loc: {k: v[k] for k in keys} for loc, v in sorted(locations.items())}
