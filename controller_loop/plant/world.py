"""The simulated world: a private PyBullet client with the as-built building and obstacles.

The building is one static concave triangle mesh in the ``map`` frame (PyBullet's world frame
is ``map``). Dynamic obstacles are static bodies that are added and removed during the run,
either directly or on a schedule. Ray casting for the sensors uses Embree on the same geometry
(building plus the obstacles present at the moment), see :meth:`World.ray_caster`.

Each :class:`World` owns its own ``BulletClient`` in DIRECT mode, so several worlds (and
plants) in one process never share state.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controller_loop.errors import PlantError
from waco_tools.model.mesh import BuildingModel
from waco_tools.model.raycast import RayCaster
from waco_tools.scenario.schema import BoxSpec, DynamicObstacle, PhysicsSpec

log = logging.getLogger(__name__)

F64 = NDArray[np.float64]

# Bullet's PGS solver settings (its defaults). Stopping at a residual of 1e-5 instead cuts
# the physics time by ~40 % but leaves ~1e-4 rad errors in the arm's joint motors; in the
# full demo (2026-12-14) it made the calibrated head's worst beam 0.243 deg off instead of
# 0.087, and the mean absolute error at B 4.4 mm instead of 1.6.
SOLVER_ITERATIONS = 50
SOLVER_RESIDUAL_THRESHOLD = 1e-7

# unit-cube corners and its 12 outward-facing triangles
_CUBE_V = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
_CUBE_F = np.array(
    [
        [0, 1, 3], [0, 3, 2],  # x-
        [4, 6, 7], [4, 7, 5],  # x+
        [0, 4, 5], [0, 5, 1],  # y-
        [2, 3, 7], [2, 7, 6],  # y+
        [0, 2, 6], [0, 6, 4],  # z-
        [1, 5, 7], [1, 7, 3],  # z+
    ]
)  # fmt: skip


@dataclass(frozen=True)
class BoxObstacle:
    """An axis-aligned box rotated by ``yaw_rad`` about z, centred at ``center_m`` [map]."""

    center_m: tuple[float, float, float]
    size_m: tuple[float, float, float]
    yaw_rad: float = 0.0

    @classmethod
    def from_spec(cls, spec: BoxSpec | DynamicObstacle) -> BoxObstacle:
        return cls(tuple(spec.center), tuple(spec.size_m), float(np.deg2rad(spec.yaw_deg)))  # type: ignore[arg-type]

    def to_model(self, label: str) -> BuildingModel:
        """The box's 12 triangles (outward normals) as a labelled model [map]."""
        c, s = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        v = (_CUBE_V * np.asarray(self.size_m)) @ R.T + np.asarray(self.center_m)
        return BuildingModel.from_parts([(label, v, _CUBE_F)])


Obstacle = BoxObstacle | BuildingModel


@dataclass
class _Scheduled:
    obstacle_id: str
    obstacle: Obstacle
    appear_ns: int
    disappear_ns: int | None
    added: bool = False
    removed: bool = False


def _concat(models: list[BuildingModel]) -> BuildingModel:
    """Concatenate models without merging labels (cheap; ray casting ignores labels)."""
    if len(models) == 1:
        return models[0]
    verts, faces, ids = [], [], []
    labels: list[str] = []
    v_off = 0
    for m in models:
        verts.append(m.vertices_m)
        faces.append(m.faces + v_off)
        ids.append(m.face_label_ids + len(labels))
        labels.extend(m.labels)
        v_off += len(m.vertices_m)
    return BuildingModel(np.vstack(verts), np.vstack(faces), np.concatenate(ids), tuple(labels))


@contextlib.contextmanager
def quiet_stdout(fds: tuple[int, ...] = (1,)) -> Iterator[None]:
    """Silence what the PyBullet C library prints on file descriptors ``fds`` meanwhile.

    PyBullet writes banners and URDF merge traces straight to fd 1 (and its build banner to
    fd 2), which would end up in the CLI's output; Python-level streams are flushed first.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        saved = [os.dup(fd) for fd in fds]
    except OSError:  # no usable descriptors: nothing to protect
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            for fd in fds:
                os.dup2(null.fileno(), fd)
            yield
    finally:
        for fd, keep in zip(fds, saved, strict=True):
            os.dup2(keep, fd)
            os.close(keep)


class World:
    """PyBullet world of the as-built building; owns the physics clock (``time_ns``)."""

    def __init__(self, as_built: BuildingModel, physics: PhysicsSpec | None = None) -> None:
        with quiet_stdout((1, 2)):
            import pybullet
            from pybullet_utils import bullet_client

        physics = physics or PhysicsSpec()
        self.physics = physics
        self.as_built = as_built
        self.step_ns = round(1e9 / physics.rate_hz)
        if self.step_ns <= 0:
            raise PlantError(f"physics.rate_hz {physics.rate_hz} is too high")
        self.dt_s = self.step_ns * 1e-9
        self._pb = pybullet
        with quiet_stdout():
            self.client: Any = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
        c = self.client
        c.resetSimulation()
        c.setPhysicsEngineParameter(
            fixedTimeStep=self.dt_s,
            numSubSteps=0,
            numSolverIterations=SOLVER_ITERATIONS,
            solverResidualThreshold=SOLVER_RESIDUAL_THRESHOLD,
        )
        c.setGravity(0.0, 0.0, -physics.gravity_m_s2)
        self.building_body = self._static_mesh_body(as_built)
        # friction combines as a product in Bullet: the wheels carry 1.0, the floor the value
        c.changeDynamics(
            self.building_body,
            -1,
            lateralFriction=physics.floor_friction,
            rollingFriction=0.0,
            spinningFriction=0.0,
            restitution=0.0,
        )
        self.time_ns = 0
        self._obstacles: dict[str, tuple[int, BuildingModel]] = {}
        self._schedule: list[_Scheduled] = []
        self._caster: RayCaster | None = None
        self._floor_caster: RayCaster | None = None
        self._closed = False

    # ------------------------------------------------------------------ bodies
    def _static_mesh_body(self, model: BuildingModel) -> int:
        c = self.client
        shape = c.createCollisionShape(
            self._pb.GEOM_MESH,
            vertices=model.vertices_m.tolist(),
            indices=model.faces.ravel().astype(int).tolist(),
            flags=self._pb.GEOM_FORCE_CONCAVE_TRIMESH,
        )
        if shape < 0:
            raise PlantError("PyBullet cannot build a collision mesh from the building model")
        return int(c.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape))

    def add_obstacle(self, obstacle: Obstacle, obstacle_id: str | None = None) -> str:
        """Add a static obstacle (box or mesh, [map]) now; returns its id."""
        self._check_open()
        oid = obstacle_id or f"obstacle_{len(self._obstacles)}"
        if oid in self._obstacles:
            raise PlantError(f"obstacle {oid!r} already present")
        c = self.client
        if isinstance(obstacle, BoxObstacle):
            as_vector(obstacle.center_m, 3, f"obstacle {oid!r} centre [m]")
            size = as_vector(obstacle.size_m, 3, f"obstacle {oid!r} size [m]")
            if np.any(size <= 0.0) or not np.isfinite(obstacle.yaw_rad):
                raise PlantError(f"obstacle {oid!r}: size must be > 0 and yaw finite")
            model = obstacle.to_model(f"obstacle:{oid}")
            shape = c.createCollisionShape(
                self._pb.GEOM_BOX, halfExtents=[0.5 * s for s in obstacle.size_m]
            )
            quat = c.getQuaternionFromEuler([0.0, 0.0, obstacle.yaw_rad])
            body = int(
                c.createMultiBody(
                    baseMass=0.0,
                    baseCollisionShapeIndex=shape,
                    basePosition=list(obstacle.center_m),
                    baseOrientation=quat,
                )
            )
        elif isinstance(obstacle, BuildingModel):
            model = obstacle
            body = self._static_mesh_body(obstacle)
        else:
            raise PlantError(f"obstacle must be a BoxObstacle or a BuildingModel, got {obstacle!r}")
        c.changeDynamics(body, -1, lateralFriction=self.physics.floor_friction)
        self._obstacles[oid] = (body, model)
        self._caster = None
        log.debug("obstacle %s added at t=%d ns", oid, self.time_ns)
        return oid

    def remove_obstacle(self, obstacle_id: str) -> None:
        """Remove an obstacle added by :meth:`add_obstacle` (or by the schedule)."""
        self._check_open()
        entry = self._obstacles.pop(obstacle_id, None)
        if entry is None:
            raise PlantError(f"no obstacle {obstacle_id!r} to remove")
        self.client.removeBody(entry[0])
        self._caster = None
        log.debug("obstacle %s removed at t=%d ns", obstacle_id, self.time_ns)

    def schedule_obstacle(
        self,
        obstacle: Obstacle,
        obstacle_id: str,
        appear_ns: int,
        disappear_ns: int | None = None,
    ) -> None:
        """Make an obstacle appear at ``appear_ns`` (and vanish at ``disappear_ns``)."""
        if disappear_ns is not None and disappear_ns <= appear_ns:
            raise PlantError(f"obstacle {obstacle_id!r}: disappears before it appears")
        self._schedule.append(_Scheduled(obstacle_id, obstacle, int(appear_ns), disappear_ns))
        self._run_schedule()

    def schedule_dynamic_obstacles(self, specs: list[DynamicObstacle]) -> None:
        """Schedule the scenario's dynamic obstacles that have a fixed place.

        Obstacles with ``on_path_ahead_m`` depend on the planned path: the mission layer
        places those with :meth:`add_obstacle`; they are skipped here.
        """
        for spec in specs:
            if spec.on_path_ahead_m is not None:
                log.info("dynamic obstacle %s is placed on the path by the mission", spec.id)
                continue
            gone = None if spec.disappear_s is None else round(spec.disappear_s * 1e9)
            self.schedule_obstacle(
                BoxObstacle.from_spec(spec), spec.id, round(spec.appear_s * 1e9), gone
            )

    def _run_schedule(self) -> None:
        for s in self._schedule:
            if not s.added and self.time_ns >= s.appear_ns:
                self.add_obstacle(s.obstacle, s.obstacle_id)
                s.added = True
            if (
                s.added
                and not s.removed
                and s.disappear_ns is not None
                and self.time_ns >= s.disappear_ns
            ):
                if s.obstacle_id in self._obstacles:
                    self.remove_obstacle(s.obstacle_id)
                s.removed = True

    @property
    def obstacle_ids(self) -> tuple[str, ...]:
        return tuple(self._obstacles)

    # ------------------------------------------------------------------ geometry queries
    def ray_caster(self) -> RayCaster:
        """Embree caster over the as-built building plus the obstacles present now."""
        if self._caster is None:
            models = [self.as_built, *(m for _, m in self._obstacles.values())]
            self._caster = RayCaster(_concat(models))
        return self._caster

    def floor_heights_m(self, xy_m: ArrayLike) -> F64:
        """Height of the floor under each (x, y) [map] (N, 2) -> (N,), by vertical ray casts.

        Uses the faces labelled ``floor*`` when the model has them (cast down from above the
        model); otherwise the lowest surface: rays cast upward from below the model.
        """
        xy = np.asarray(xy_m, dtype=float).reshape(-1, 2)
        b = self.as_built.bounds_m
        if self._floor_caster is None:
            has_floor = any(lab.startswith("floor") for lab in self.as_built.labels)
            self._floor_caster = RayCaster(
                self.as_built.select("floor") if has_floor else self.as_built
            )
            self._floor_from_above = has_floor
        z0, dz = (b[1, 2] + 1.0, -1.0) if self._floor_from_above else (b[0, 2] - 1.0, 1.0)
        origins = np.column_stack([xy, np.full(len(xy), z0)])
        hits = self._floor_caster.cast(origins, np.tile([0.0, 0.0, dz], (len(xy), 1)))
        if not np.all(hits.hit):
            x, y = xy[int(np.flatnonzero(~hits.hit)[0])]
            raise PlantError(f"no floor under ({x:.3f}, {y:.3f}) in the building model")
        return np.asarray(hits.point_m[:, 2], dtype=float)

    def floor_height_m(self, x_m: float, y_m: float) -> float:
        """Height of the floor under one point (x, y) [map]."""
        return float(self.floor_heights_m([[x_m, y_m]])[0])

    # ------------------------------------------------------------------ time
    def step(self) -> None:
        """Advance the physics by one period and apply the obstacle schedule."""
        self.client.stepSimulation()
        self.time_ns += self.step_ns
        if self._schedule:
            self._run_schedule()

    def reset_clock(self) -> None:
        """Set the clock to zero (after settling the robot, before the run starts)."""
        self.time_ns = 0
        self._run_schedule()

    # ------------------------------------------------------------------ life cycle
    def _check_open(self) -> None:
        if self._closed:
            raise PlantError("world is closed")

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.client.disconnect()

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def as_vector(values: ArrayLike, n: int, what: str) -> F64:
    """Commands/inputs as a finite float vector of length ``n``; PlantError otherwise."""
    try:
        v = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError) as err:
        raise PlantError(f"{what}: not numeric: {values!r}") from err
    if v.shape != (n,):
        raise PlantError(f"{what}: expected {n} values, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise PlantError(f"{what}: non-finite value in {v.tolist()}")
    return v
