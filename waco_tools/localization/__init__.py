"""LiDAR localization against the building model: map, deskew, scan matching, quality checks.

Typical use (one matcher per model, reused for every scan)::

    icp_map = IcpMap.from_model(models.as_planned)          # once: ~1.4 s for the paper site
    matcher = ScanMatcher(icp_map, IcpConfig())
    points = deskew(points_lidar_m, time_s, PoseInterpolator(t_s, T_odom_lidar))
    result = matcher.register(points, T_map_lidar_prior)
    if result.accepted:
        fuse(result.T_map_lidar, result.covariance_pose3())
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from waco_tools.lazy import lazy_getattr

# lazy (PEP 562): ``import waco_tools.localization.config`` does not pull in the matcher's
# extension modules (the replay's reader process imports only what it uses)
_EXPORTS = {
    "ICP_BACKENDS": "backends",
    "IcpBackend": "backends",
    "IcpConfig": "config",
    "IcpMapConfig": "config",
    "QualityConfig": "config",
    "ScanPreprocessConfig": "config",
    "PoseInterpolator": "deskew",
    "deskew": "deskew",
    "IcpResult": "icp",
    "RejectReason": "icp",
    "ScanMatcher": "icp",
    "IcpMap": "map",
    "PreparedScan": "preprocess",
    "prepare_scan": "preprocess",
}

if TYPE_CHECKING:
    from waco_tools.localization.backends import ICP_BACKENDS, IcpBackend
    from waco_tools.localization.config import (
        IcpConfig,
        IcpMapConfig,
        QualityConfig,
        ScanPreprocessConfig,
    )
    from waco_tools.localization.deskew import PoseInterpolator, deskew
    from waco_tools.localization.icp import IcpResult, RejectReason, ScanMatcher
    from waco_tools.localization.map import IcpMap
    from waco_tools.localization.preprocess import PreparedScan, prepare_scan


__getattr__ = lazy_getattr(__name__, _EXPORTS)

__all__ = [
    "ICP_BACKENDS",
    "IcpBackend",
    "IcpConfig",
    "IcpMap",
    "IcpMapConfig",
    "IcpResult",
    "PoseInterpolator",
    "PreparedScan",
    "QualityConfig",
    "RejectReason",
    "ScanMatcher",
    "ScanPreprocessConfig",
    "deskew",
    "prepare_scan",
]
