"""Planning benchmark: RRT* on the paper site, whole-body MPC solve times, stationary-base
interpolation + IK + time scaling.

- RRT*: the occupancy grid of ``datasets/scenarios/paper_site.yaml``'s as-planned model
  (5 cm cells); the goals are base poses in front of the three task walls A, B, C (the base
  pose that holds the centre dot in the ready posture, backed off ``STANDOFF_M`` for the
  MPC's final approach); legs start -> A, A -> B, B -> C, C -> A, each planned with several
  seeds (default :class:`RrtStarConfig`, iteration budget only). Also timed: building the
  grid, integrating one VLP-16 sweep cast in the as-built world, checking a path.
- MPC: closed loop at 100 Hz on the kinematic model (the MPC's first input applied), end
  effector tracking (alpha = 1) to a pose 1.5 m away until within 5 mm / 0.5 deg, and
  base-path tracking (alpha = 0) along an L-shaped path; per-solve wall time
  (``time.perf_counter``) and CPU time (``time.process_time``).
- Stationary base: the HAL-like routine (6 poses, 2-5 deg rotations of the head) and a
  20 cm move, per time scaling (quintic, ruckig, toppra): planning time and motion duration.

Numbers are from this 2-core shared machine: trust the ratios and the CPU times when other
jobs load it.

    .venv/bin/python benchmarks/planning.py [--seeds N] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from controller_loop.planning.interpolation import (
    JointLimits,
    TimeScaling,
    plan_pose_motion,
    plan_pose_sequence,
)
from controller_loop.planning.mpc import WholeBodyMpc, step_dynamics
from controller_loop.planning.occupancy import Footprint, OccupancyGrid
from controller_loop.planning.paths import BasePath, BaseTrajectory, PathClock, base_pose_for_tool
from controller_loop.planning.rrt_star import FootprintChecker, RrtStar, RrtStarConfig
from waco_tools.geometry import make_T, planar_T, rot_x, rot_y, rot_z
from waco_tools.localization.synthetic import simulate_sweep
from waco_tools.model.build import build_models
from waco_tools.model.raycast import RayCaster
from waco_tools.robot.description import (
    DRIVE_POSTURE_RAD,
    READY_POSTURE_RAD,
    load_description,
)
from waco_tools.robot.kinematics import ArmKinematics
from waco_tools.scenario.loader import load_scenario
from waco_tools.tasks import task_poses

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "datasets" / "scenarios" / "paper_site.yaml"
STANDOFF_M = 0.5
RATE_HZ = 100.0


def _ms(seconds: list[float]) -> dict[str, float]:
    a = np.asarray(seconds) * 1e3
    return {
        "p50": float(np.percentile(a, 50)),
        "p99": float(np.percentile(a, 99)),
        "max": float(a.max()),
        "n": len(a),
    }


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def _timed(f: Any, *args: Any, **kwargs: Any) -> tuple[Any, float]:
    t = time.perf_counter()
    out = f(*args, **kwargs)
    return out, time.perf_counter() - t


def bench_rrt(seeds: int) -> dict[str, Any]:
    loaded = load_scenario(SCENARIO)
    models = build_models(loaded)
    grid, t_grid = _timed(OccupancyGrid.from_model, models.as_planned)
    desc = load_description()
    fp = Footprint.from_description(desc)
    kin = ArmKinematics()
    T_base_tool = kin.fk(READY_POSTURE_RAD)
    goals: dict[str, np.ndarray] = {}
    for tp in task_poses(loaded):
        if tp.index == 4:  # the centre dot of each 3x3 pattern
            x, y, yaw = base_pose_for_tool(tp.T_map_tool, T_base_tool)
            goals[tp.location] = np.array(
                [x - STANDOFF_M * np.cos(yaw), y - STANDOFF_M * np.sin(yaw), yaw]
            )
    start = loaded.spec.robot.start
    legs = [
        ("start->A", np.array([start.x_m, start.y_m, np.deg2rad(start.yaw_deg)]), goals["A"]),
        ("A->B", goals["A"], goals["B"]),
        ("B->C", goals["B"], goals["C"]),
        ("C->A", goals["C"], goals["A"]),
        ("behind_M->A", np.array([7.5, 6.8, 0.0]), goals["A"]),  # wall M in the way
    ]
    rrt = RrtStar(grid, fp, RrtStarConfig())
    rows: dict[str, Any] = {}
    all_t: list[float] = []
    all_cpu: list[float] = []
    for name, a, b in legs:
        times, cpus, lengths, its = [], [], [], []
        for seed in range(seeds):
            c0 = time.process_time()
            res = rrt.plan(a, b[:2], float(b[2]), seed=seed)
            cpus.append(time.process_time() - c0)
            times.append(res.planning_time_s)
            lengths.append(res.path.length_m)
            its.append(res.iterations)
        all_t += times
        all_cpu += cpus
        rows[name] = {
            "time_ms": _ms(times),
            "cpu_ms": _ms(cpus),
            "length_m": {"min": float(min(lengths)), "max": float(max(lengths))},
            "straight_m": float(np.hypot(*(b[:2] - a[:2]))),
            "iterations_median": float(np.median(its)),
        }
    # the paper's approaches: random free starts 3-6 m from each location, one plan each
    rng = np.random.default_rng(0)
    chk = FootprintChecker(grid, fp)
    t_rand, cpu_rand, it_rand, direct = [], [], [], 0
    for b in goals.values():
        n = 0
        while n < 5:
            dist, bearing = rng.uniform(3.0, 6.0), rng.uniform(-np.pi, np.pi)
            s0 = np.array([b[0] + dist * np.cos(bearing), b[1] + dist * np.sin(bearing),
                           rng.uniform(-np.pi, np.pi)])  # fmt: skip
            inside = 0.5 < s0[0] < 19.5 and 0.5 < s0[1] < 15.5  # in the hall
            if not (inside and chk.pose_free(s0)):
                continue
            c0 = time.process_time()
            res = rrt.plan(s0, b[:2], float(b[2]), seed=n)
            cpu_rand.append(time.process_time() - c0)
            t_rand.append(res.planning_time_s)
            it_rand.append(res.iterations)
            direct += int(res.iterations == 0)
            n += 1
    rows["random_starts_3_6m"] = {
        "time_ms": _ms(t_rand),
        "cpu_ms": _ms(cpu_rand),
        "straight_line_solutions": direct,
        "iterations_median": float(np.median(it_rand)),
    }
    all_t += t_rand
    all_cpu += cpu_rand
    # map update from one sweep in the as-built world, and a path check
    z = desc.base_height_m + desc.T_base_lidar[2, 3]
    pose = legs[0][1]
    sweep = simulate_sweep(RayCaster(models.as_built), planar_T(pose[0], pose[1], pose[2], z))
    upd, t_upd = [], []
    for _ in range(5):
        u, t = _timed(grid.update_from_scan, sweep.hit_map_m, (pose[0], pose[1], z))
        upd.append(u)
        t_upd.append(t)
    path = rrt.plan(legs[1][1], legs[1][2][:2], float(legs[1][2][2])).path
    t_chk = [_timed(chk.first_collision, path)[1] for _ in range(20)]
    return {
        "grid": {"shape": list(grid.shape), "build_ms": t_grid * 1e3},
        "goals": {k: v.round(3).tolist() for k, v in goals.items()},
        "legs": rows,
        "planning_time_ms_all_legs": _ms(all_t),
        "planning_cpu_ms_all_legs": _ms(all_cpu),
        "scan_update": {"points": len(sweep.hit_map_m), "time_ms": _ms(t_upd)},
        "path_check": {"length_m": path.length_m, "time_ms": _ms(t_chk)},
    }


def bench_mpc() -> dict[str, Any]:
    mpc = WholeBodyMpc()
    out: dict[str, Any] = {}
    # end-effector tracking to a pose 1.5 m away
    x = np.r_[0.0, 0.0, 0.0, READY_POSTURE_RAD]
    T0 = mpc.ee_pose(x)
    goal = make_T(rot_z(np.deg2rad(30.0)) @ T0[:3, :3], T0[:3, 3] + (1.2, 0.9, 0.0))
    wall, cpu, ref_t = [], [], []
    reached = None
    for i in range(int(20 * RATE_HZ)):
        ref, t = _timed(mpc.ee_reference, x, goal)
        ref_t.append(t)
        c0 = time.process_time()
        sol = mpc.solve(x, ref, int(i * 1e9 / RATE_HZ))
        cpu.append(time.process_time() - c0)
        wall.append(sol.solve_time_s)
        if sol.ee_position_error_m <= 0.005 and sol.ee_rotation_error_rad <= np.deg2rad(0.5):
            reached = i / RATE_HZ
            break
        x = step_dynamics(x, sol.u0, 1.0 / RATE_HZ)
    out["ee_1p5m"] = {
        "reached_s": reached,
        "base_travel_m": float(np.hypot(x[0], x[1])),
        "solve_wall_ms": _ms(wall),
        "solve_cpu_ms": _ms(cpu),
        "reference_ms": _ms(ref_t),
    }
    # base-path tracking
    mpc.reset()
    W = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 2.0]])
    traj = BaseTrajectory.from_path(BasePath(W, 0.0, np.pi / 2), 0.3, 0.5)
    clock = PathClock(traj)
    x = np.r_[0.0, 0.0, 0.0, DRIVE_POSTURE_RAD]
    wall, cpu, lateral = [], [], []
    for i in range(int((traj.duration_s + 5.0) * RATE_HZ)):
        ref = mpc.base_reference(traj, clock.update(x[:3], 1.0 / RATE_HZ))
        c0 = time.process_time()
        sol = mpc.solve(x, ref, int(i * 1e9 / RATE_HZ))
        cpu.append(time.process_time() - c0)
        wall.append(sol.solve_time_s)
        x = step_dynamics(x, sol.u0, 1.0 / RATE_HZ)
        lateral.append(min(_segment_distance(x[:2], W[k], W[k + 1]) for k in range(2)))
    out["base_path"] = {
        "nominal_duration_s": traj.duration_s,
        "max_lateral_error_m": float(max(lateral)),
        "final_error_m_5s_after": float(np.hypot(*(x[:2] - W[-1]))),
        "solve_wall_ms": _ms(wall),
        "solve_cpu_ms": _ms(cpu),
    }
    out["config"] = {
        "n_knots": mpc.config.n_knots,
        "horizon_s": mpc.config.horizon_s,
        "max_iterations": mpc.config.max_iterations,
    }
    return out


def bench_stationary() -> dict[str, Any]:
    kin = ArmKinematics()
    limits = JointLimits.from_description()
    q0 = np.array(READY_POSTURE_RAD)
    T0 = kin.fk(q0)
    R0 = T0[:3, :3]
    hal = [
        make_T(R0 @ rot_x(np.deg2rad(a)) @ rot_y(np.deg2rad(b)), T0[:3, 3])
        for a, b in ((3, 0), (-3, 0), (0, 4), (0, -4), (5, 2), (0, 0))
    ]
    move = make_T(R0 @ rot_y(np.deg2rad(3.0)), T0[:3, 3] + (0.1, 0.15, -0.08))
    plan_pose_motion(kin, q0, move, method=TimeScaling.TOPPRA)  # imports and first-call costs
    out: dict[str, Any] = {}
    for m in TimeScaling:
        t_hal, d_hal, t_move, ik_ms, sc_ms = [], [], [], [], []
        for _ in range(5):
            plans, t = _timed(plan_pose_sequence, kin, q0, hal, limits=limits, method=m)
            t_hal.append(t)
            d_hal.append(sum(p.trajectory.duration_s for p in plans))
            p, t = _timed(plan_pose_motion, kin, q0, move, limits=limits, method=m)
            t_move.append(t)
            ik_ms.append(p.ik_time_s)
            sc_ms.append(p.scaling_time_s)
        out[m.value] = {
            "hal_6_poses": {"plan_ms": _ms(t_hal), "motion_s": float(np.median(d_hal))},
            "move_20cm": {
                "plan_ms": _ms(t_move),
                "ik_ms": _ms(ik_ms),
                "scaling_ms": _ms(sc_ms),
                "motion_s": p.trajectory.duration_s,
            },
        }
    return out


def run(seeds: int = 5) -> dict[str, Any]:
    """All planning figures as one dict."""
    return {
        "rrt_star": bench_rrt(seeds),
        "mpc": bench_mpc(),
        "stationary": bench_stationary(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    out = run(args.seeds)
    text = json.dumps(out, indent=2)
    if args.json is not None:
        args.json.write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
