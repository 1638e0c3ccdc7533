"""Simulation speed: real-time factor of `waco simulate` per scenario, LiDAR ray rate."""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "datasets" / "scenarios"


def _lidar_rays_per_s(repeats: int = 10) -> dict[str, float]:
    """Embree rays/s for VLP-16 sweeps (28.8k rays) in the paper site's as-built world."""
    from benchmarks.scenarios import load_bench_scenario
    from waco_tools.model.build import build_models
    from waco_tools.model.raycast import RayCaster

    models = build_models(load_bench_scenario("paper_site"))
    caster = RayCaster(models.as_built)
    az = np.linspace(0.0, 2.0 * np.pi, 1800, endpoint=False)
    el = np.deg2rad(np.arange(-15.0, 16.0, 2.0))
    A, E = np.meshgrid(az, el)
    d = np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], -1).reshape(-1, 3)
    o = np.tile([10.0, 8.0, 0.9], (len(d), 1))
    caster.cast(o, d)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        caster.cast(o, d)
        times.append(time.perf_counter() - t)
    med = float(np.median(times))
    return {
        "rays_per_sweep": len(d),
        "sweep_ms_median": med * 1e3,
        "mrays_per_s": len(d) / med / 1e6,
    }


def run(quick_s: float = 6.0, paper_s: float = 20.0) -> dict[str, Any]:
    """Simulate quick and paper_site with all sensors on; real-time factors from the same run."""
    from benchmarks.scenarios import load_bench_scenario
    from controller_loop.simulation import simulate

    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, duration in (("quick", quick_s), ("paper_site", paper_s)):
            loaded = load_bench_scenario(name)
            t = time.perf_counter()
            summary = simulate(loaded, Path(tmp) / f"{name}.mcap", duration_s=duration)
            wall = time.perf_counter() - t
            out[name] = {
                "simulated_s": duration,
                "wall_s": round(wall, 2),
                "realtime_factor": round(duration / wall, 3),
                "messages": sum(summary.topics.values()),
            }
    out["lidar"] = _lidar_rays_per_s()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    result = run()
    text = json.dumps(result, indent=2)
    if args.json:
        args.json.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
