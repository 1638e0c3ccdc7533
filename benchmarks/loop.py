"""Control loop over virtual CAN: real-time factor, cost of a cycle and where it goes, bus load.

Lock-step runs of the full HIL rig (plant at 1 kHz, 13 emulated devices, the controller at
500 Hz, all CAN traffic through python-can virtual buses, LiDAR on) with the scripted mission
of each scenario; a ``waco simulate``-equivalent run adds the MCAP recorder; a wall-clock run
gives the lateness of the tick (reported, never asserted: this machine has millisecond
preemption tails). Per-part cost is CPU time of the loop thread (``time.thread_time``, robust to the
preemption of a shared machine) from the rig's profiling counters plus timers wrapped around
the physics step and the LiDAR ray casting (benchmark-only instrumentation); the real-time
factor is given for wall time and for CPU time (what an idle core would give).

Usage: ``python -m benchmarks.loop [--json PATH]``; ``benchmarks.run`` calls :func:`run`.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "datasets" / "scenarios"


def _wrap_timer(obj: Any, name: str, acc: dict[str, int], key: str) -> None:
    fn = getattr(obj, name)

    def timed(*args: Any, **kwargs: Any) -> Any:
        t0 = time.thread_time_ns()
        try:
            return fn(*args, **kwargs)
        finally:
            acc[key] += time.thread_time_ns() - t0

    setattr(obj, name, timed)


def lockstep(scenario: str, duration_s: float) -> dict[str, Any]:
    """The HIL rig alone (no recorder): real-time factor and per-part cost per cycle."""
    from benchmarks.scenarios import load_bench_scenario
    from controller_loop.hil import HilRig
    from controller_loop.mission import make_mission
    from controller_loop.plant import Plant
    from waco_tools.model.build import build_models

    loaded = load_bench_scenario(scenario)
    models = build_models(loaded)
    with Plant(loaded, models.as_built) as plant:
        inner: dict[str, int] = {"physics": 0, "lidar": 0}
        _wrap_timer(plant.world, "step", inner, "physics")
        _wrap_timer(plant.lidar_model, "scan", inner, "lidar")
        with HilRig(plant, mission=make_mission(loaded), profile=True) as rig:
            t0, c0 = time.perf_counter(), time.thread_time()
            rig.run(duration_s)
            wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
            timing = rig.timing()
            control = rig.control_exec_us()
            can = rig.can_stats()
            parts = dict(rig.profile_ns)
            safe = rig.controller.safe_state
    cycles = timing.cycles
    per_cycle = {k: v / cycles / 1e3 for k, v in parts.items()}
    per_cycle["plant_other"] = (
        per_cycle.pop("plant") - (inner["physics"] + inner["lidar"]) / cycles / 1e3
    )
    per_cycle["physics"] = inner["physics"] / cycles / 1e3
    per_cycle["lidar"] = inner["lidar"] / cycles / 1e3
    per_cycle["unaccounted"] = cpu * 1e6 / cycles - sum(per_cycle.values())
    return {
        "simulated_s": duration_s,
        "wall_s": round(wall, 2),
        "cpu_s": round(cpu, 2),
        "realtime_factor": round(duration_s / wall, 3),
        # simulated time per CPU second of the (single) loop thread: what an idle core gives
        "realtime_factor_cpu": round(duration_s / cpu, 3),
        "cycles": cycles,
        "control_exec_us_mean": round(control["mean"], 1),
        "control_exec_us_p50": round(control["p50"], 1),
        "control_exec_us_p99": round(control["p99"], 1),
        "cycle_us": {k: round(v, 1) for k, v in sorted(per_cycle.items())},
        "bus_load_pct_mean": round(can.bus_load_pct_mean, 2),
        "bus_load_pct_peak": round(can.bus_load_pct_peak, 2),
        "can_frames_per_s": round(can.frames / duration_s),
        "safe_state": safe or "none",
    }


def simulate_rtf(scenario: str, duration_s: float) -> dict[str, Any]:
    """``waco simulate`` (loop + MCAP recorder + CAN log): real-time factor."""
    from benchmarks.scenarios import load_bench_scenario
    from controller_loop.simulation import simulate

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        summary = simulate(load_bench_scenario(scenario), Path(tmp) / "r.mcap",
                           duration_s=duration_s)  # fmt: skip
        wall = time.perf_counter() - t0
    return {
        "simulated_s": duration_s,
        "wall_s": round(wall, 2),
        "realtime_factor": round(duration_s / wall, 3),
        "tick_exec_us_p50": summary.loop["exec_us_p50"],
        "tick_exec_us_p99": summary.loop["exec_us_p99"],
    }


def wall_clock(scenario: str, duration_s: float) -> dict[str, Any]:
    """The rig on the wall clock (plant in its own 1 kHz thread): lateness of the tick.

    ``duration_s`` is the number of controller ticks to execute (x 2 ms): with overruns the
    run lasts longer (``wall_s``)."""
    from benchmarks.scenarios import load_bench_scenario
    from controller_loop.hil import HilRig
    from controller_loop.mission import make_mission
    from controller_loop.plant import Plant
    from waco_tools.model.build import build_models

    loaded = load_bench_scenario(scenario)
    models = build_models(loaded)
    mission = make_mission(loaded)
    with (
        Plant(loaded, models.as_built) as plant,
        HilRig(plant, mission=mission, clock="realtime") as rig,
    ):
        t0 = time.perf_counter()
        rig.run(duration_s)
        wall = time.perf_counter() - t0
        timing = rig.timing()
        control = rig.control_exec_us()
        plant_steps, plant_lag_ns = rig.plant_steps, rig.plant_lag_ns_max
        plant_overruns = rig.plant_overruns
        safe = rig.controller.safe_state
    out: dict[str, Any] = {
        "duration_s": duration_s,
        "cycles": timing.cycles,
        "lateness_us_p50": round(timing.lateness_us_p50, 1),
        "lateness_us_p99": round(timing.lateness_us_p99, 1),
        "lateness_us_max": round(timing.lateness_us_max, 1),
        "overruns": timing.overruns,
        "skipped_cycles": timing.skipped_cycles,
        "tick_exec_us_p50": round(timing.exec_us_p50, 1),
        "tick_exec_us_p99": round(timing.exec_us_p99, 1),
        "control_exec_us_mean": round(control["mean"], 1),
        "safe_state": safe or "none",
    }
    out["wall_s"] = round(wall, 2)
    # the run lasts until the controller executed its cycles (skipped ones do not count)
    out["plant_steps_per_wall_s"] = round(plant_steps / wall)
    out["plant_lag_ms_max"] = round(plant_lag_ns / 1e6, 2)
    out["plant_overruns"] = plant_overruns
    return out


def run(quick_s: float = 6.0, paper_s: float = 15.0, wall_s: float = 4.0) -> dict[str, Any]:
    """Every figure of the loop benchmark (see the module docstring)."""
    logging.getLogger("controller_loop").setLevel(logging.ERROR)
    out: dict[str, Any] = {
        "lockstep_quick": lockstep("quick", quick_s),
        "lockstep_paper_site": lockstep("paper_site", paper_s),
        "simulate_paper_site": simulate_rtf("paper_site", paper_s),
        "wallclock_quick": wall_clock("quick", wall_s),
    }
    runs = ("lockstep_quick", "lockstep_paper_site")
    out["realtime_factor_min"] = float(np.min([out[k]["realtime_factor"] for k in runs]))
    out["realtime_factor_cpu_min"] = float(np.min([out[k]["realtime_factor_cpu"] for k in runs]))
    out["load_average_1min_end"] = round(os.getloadavg()[0], 2)
    out["control_exec_us_mean_max"] = max(out[k]["control_exec_us_mean"] for k in runs)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    text = json.dumps(run(), indent=2)
    if args.json:
        args.json.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
