"""Step 1 of the pipeline on its own: a LiDAR sweep checked, cropped, voxel-downsampled and
given normals.

A pure function of the sweep and the configuration (no fused state), so ``waco replay`` can
run it in its reader process ahead of the pipeline (:mod:`waco_tools.replay.prefetch`) and
the pipeline gets the same arrays as when it runs it itself. Light imports only (numpy; the
normals import small_gicp): the reader process starts while the main process builds the map.

The normals are estimated on the centroids as recorded, before deskewing (which needs the
fused state): deskewing moves a centroid by the sensor's motion since the sweep start (a few
cm) and turns it by at most the yaw rate times the sweep time (about 2 deg at 0.3 rad/s), small
against the matcher's unsigned normal-angle gate (``max_normal_angle_rad``), the normals' only
use.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from waco_tools.localization.config import ScanPreprocessConfig
from waco_tools.localization.preprocess import estimate_normals, voxel_centroids_timed

F64 = NDArray[np.float64]
_NS = 1_000_000_000


@dataclass(frozen=True, eq=False)
class DownsampledSweep:
    """A sweep starting at ``stamp_ns``: voxel centroids [lidar frame at their mean firing
    time, m] and their mean time offsets [s]; ``end_ns`` is the stamp of its last valid
    point. ``error`` is set (and the arrays empty) when the sweep cannot be used at all; it
    is raised by the pipeline in the sweep's place in the input order."""

    stamp_ns: int
    points_lidar_m: F64
    time_offset_s: F64
    normals_lidar: F64  # unit normals of the centroids (k-NN, before deskewing)
    end_ns: int
    n_invalid: int
    prepare_ms: float  # wall time of this step (part of the pipeline's per-scan ICP time)
    error: str | None = None


def downsample_sweep(
    stamp_ns: int,
    points_lidar_m: ArrayLike,
    time_offset_s: ArrayLike,
    preprocess: ScanPreprocessConfig,
    time_bins: int,
) -> DownsampledSweep:
    """Drop non-finite points, keep the matcher's range window, voxel centroids with mean
    times split by ``time_bins`` sweep sectors (see :func:`voxel_centroids_timed`)."""
    t_start = time.perf_counter()
    stamp = int(stamp_ns)
    p = np.asarray(points_lidar_m, dtype=np.float64).reshape(-1, 3)
    t = np.asarray(time_offset_s, dtype=np.float64).reshape(-1)
    if len(t) != len(p):
        empty = np.empty((0, 3))
        return DownsampledSweep(
            stamp, empty, np.empty(0), empty, stamp, 0, 0.0,
            error=f"scan at {stamp} ns: {len(p)} points but {len(t)} times",
        )  # fmt: skip
    finite_t = np.isfinite(t)
    t_max = float(t[finite_t].max()) if np.any(finite_t) else 0.0
    # |p|^2 is NaN or inf exactly when a coordinate is (or |p| overflows): one pass checks
    # the points, the range window then keeps only finite ones
    r2 = np.einsum("ij,ij->i", p, p)
    valid = np.isfinite(r2) & finite_t
    n_bad = len(p) - int(np.count_nonzero(valid))
    end_ns = stamp + round(max(t_max, 0.0) * _NS)
    keep = valid & (r2 >= preprocess.min_range_m**2) & (r2 <= preprocess.max_range_m**2)
    if not np.all(keep):
        idx = np.flatnonzero(keep)  # take() is ~3x faster than a boolean mask on (N, 3)
        p, t = p.take(idx, axis=0), t.take(idx)
    normals = np.empty((0, 3))
    if len(p):
        p, t = voxel_centroids_timed(p, t, preprocess.voxel_m, time_bins=time_bins)
        normals, ok = estimate_normals(p, preprocess)
        if not np.all(ok):  # a centroid without enough neighbours has no normal: dropped
            idx = np.flatnonzero(ok)
            p, t, normals = p.take(idx, axis=0), t.take(idx), normals.take(idx, axis=0)
        normals = np.ascontiguousarray(normals)
    prepare_ms = (time.perf_counter() - t_start) * 1e3
    return DownsampledSweep(stamp, p, t, normals, end_ns, n_bad, prepare_ms)
