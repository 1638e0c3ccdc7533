"""Per-scan preprocessing: drop invalid points, crop by range, voxel-downsample, normals.

All in the lidar frame. Voxelization keeps the centroid of the points in each voxel; it is
done in numpy (sort by voxel key + bincount) because that measured 2.0 ms for a 28.8k-point
VLP-16 sweep against 3.2 ms for ``small_gicp.voxelgrid_sampling`` on one thread (its
multi-threaded variant returns a run-dependent number of points, and replay must be
deterministic) and 1.4 ms for open3d's, which would pull the heavy open3d import into every
replay. Normals are small_gicp's k-NN plane fits (sign arbitrary: the matcher compares them
with the map normals up to sign), one thread by default: on this shared 2-core machine two
threads were slower whenever the other core was busy.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from waco_tools.errors import LocalizationError
from waco_tools.localization.config import ScanPreprocessConfig

F64 = NDArray[np.float64]


class PreparedScan(NamedTuple):
    """A scan ready for matching: points [lidar, m] and unit normals [lidar] (rows with a
    failed normal estimate are removed), plus the input size and the invalid points dropped."""

    points_lidar_m: F64
    normals_lidar: F64
    n_input: int
    n_invalid: int  # non-finite input points

    def __len__(self) -> int:
        return len(self.points_lidar_m)


def voxel_centroids(points_m: F64, voxel_m: float) -> F64:
    """Centroid of the points in each occupied voxel of edge ``voxel_m``, ordered by voxel."""
    ijk = np.floor(points_m * (1.0 / voxel_m)).astype(np.int64) + (1 << 20)
    if ijk.size and (ijk.min() < 0 or ijk.max() >= (1 << 21)):
        raise LocalizationError(
            f"scan coordinates exceed the voxel grid range ({voxel_m} m voxels, +-2^20 cells)"
        )
    key = (ijk[:, 0] << 42) | (ijk[:, 1] << 21) | ijk[:, 2]
    _, inverse, count = np.unique(key, return_inverse=True, return_counts=True)
    out = np.empty((len(count), 3))
    for axis in range(3):
        out[:, axis] = np.bincount(inverse, points_m[:, axis], len(count))
    return out / count[:, None]


_DENSE_KEYS_MAX = 1 << 18  # below this many voxel-and-time keys: a dense count table, no sort


def voxel_centroids_timed(
    points_m: F64, times_s: F64, voxel_m: float, *, time_bins: int = 1
) -> tuple[F64, F64]:
    """As :func:`voxel_centroids` (same grid), with the mean time [s] of each voxel's points;
    with ``time_bins`` > 1 each voxel is also split by time into that many equal parts of
    the time span, so that no centroid mixes the start and the end of a sweep.

    Lets a sweep be deskewed after downsampling: with the sensor motion linear over a voxel's
    time span, the deskewed centroid at the mean time equals the centroid of the deskewed
    points up to the rotation rate times the time-position covariance of the voxel (checked
    in tests/waco_tools/replay). Ordered by time bin, then voxel.
    """
    p = np.asarray(points_m, dtype=np.float64)
    t = np.asarray(times_s, dtype=np.float64).reshape(-1)
    if len(p) == 0:
        return np.empty((0, 3)), np.empty(0)
    ijk = np.floor(p * (1.0 / voxel_m)).astype(np.int64)
    # column by column: numpy's axis-0 reduction of an (N, 3) int array is ~10x slower
    for axis in range(3):
        ijk[:, axis] -= ijk[:, axis].min()
    dims = np.array([ijk[:, axis].max() + 1 for axis in range(3)], dtype=np.int64)
    if float(np.prod(dims.astype(np.float64))) * time_bins >= 2.0**62:
        raise LocalizationError(f"scan extent too large for {voxel_m} m voxels")
    t0, span = float(t.min()), float(t.max() - t.min())
    b = (
        np.minimum(((t - t0) * (time_bins / span)).astype(np.int64), time_bins - 1)
        if time_bins > 1 and span > 0.0
        else np.zeros(len(t), dtype=np.int64)
    )
    key = ((b * dims[0] + ijk[:, 0]) * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]
    n_keys = int(np.prod(dims)) * time_bins
    if n_keys <= _DENSE_KEYS_MAX:  # a room-sized scan: count in a dense table, no sort
        per_key = np.bincount(key, minlength=n_keys)
        occupied = per_key > 0
        rank = np.cumsum(occupied) - 1
        inverse, count = rank[key], per_key[occupied]
    else:
        _, inverse, count = np.unique(key, return_inverse=True, return_counts=True)
        inverse = inverse.reshape(-1)
    out = np.empty((len(count), 3))
    for axis in range(3):
        out[:, axis] = np.bincount(inverse, p[:, axis], len(count))
    return out / count[:, None], np.bincount(inverse, t, len(count)) / count


def prepare_scan(points_lidar_m: ArrayLike, config: ScanPreprocessConfig) -> PreparedScan:
    """Crop to ``[min_range_m, max_range_m]``, voxelize at ``voxel_m`` and estimate normals."""
    pts = np.asarray(points_lidar_m, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] < 3:
        raise LocalizationError(f"scan must be an (N, 3) array of points, got shape {pts.shape}")
    n_input = len(pts)
    pts = pts[:, :3]
    r2 = np.einsum("ij,ij->i", pts, pts)  # NaN / inf for non-finite points: cropped below
    n_invalid = int(np.count_nonzero(~np.isfinite(r2)))
    pts = pts[(r2 >= config.min_range_m**2) & (r2 <= config.max_range_m**2)]
    if len(pts) < config.normal_neighbours:
        empty = np.empty((0, 3))
        return PreparedScan(empty, empty, n_input, n_invalid)
    centroids = voxel_centroids(pts, config.voxel_m)
    normals, ok = estimate_normals(centroids, config)
    return PreparedScan(
        np.ascontiguousarray(centroids[ok]), np.ascontiguousarray(normals[ok]), n_input, n_invalid
    )


def estimate_normals(points_m: F64, config: ScanPreprocessConfig) -> tuple[F64, NDArray[np.bool_]]:
    """k-NN unit normals of ``points_m`` (``normal_neighbours``, small_gicp) and which of them
    are valid (a point without enough neighbours gets none; with fewer points than k, none is)."""
    import small_gicp

    if len(points_m) < config.normal_neighbours:
        return np.zeros((len(points_m), 3)), np.zeros(len(points_m), dtype=bool)
    cloud = small_gicp.PointCloud(points_m)
    tree = small_gicp.KdTree(cloud, num_threads=1)
    small_gicp.estimate_normals(
        cloud, tree, num_neighbors=config.normal_neighbours, num_threads=config.num_threads
    )
    n = np.asarray(cloud.normals())[:, :3]
    return n, np.linalg.norm(n, axis=1) > 0.5  # small_gicp writes zeros without neighbours
