"""Replay of recorded logs: the streaming localization pipeline and `waco replay`.

Typical use (live or offline: the same pipeline)::

    icp_map = IcpMap.from_model(model, config.icp_map)        # once per model
    pipe = LocalizationPipeline.from_description(icp_map, config, load_description(), T0)
    for each message in time order:
        pipe.on_imu(...) / pipe.on_joint_state(...) / pipe.on_scan(...)
        state = pipe.estimate(now_ns)

:func:`~waco_tools.replay.run.run_replay` does a whole log (``waco replay``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from waco_tools.lazy import lazy_getattr

# lazy (PEP 562): the reader process of waco_tools.replay.prefetch imports only what it uses
_EXPORTS = {
    "FirstScanConfig": "config",
    "IcpNoiseConfig": "config",
    "PipelineConfig": "config",
    "load_pipeline_config": "config",
    "LocalizationPipeline": "pipeline",
    "PipelineDiagnostics": "pipeline",
    "ScanOutcome": "pipeline",
}

if TYPE_CHECKING:
    from waco_tools.replay.config import (
        FirstScanConfig,
        IcpNoiseConfig,
        PipelineConfig,
        load_pipeline_config,
    )
    from waco_tools.replay.pipeline import LocalizationPipeline, PipelineDiagnostics, ScanOutcome


__getattr__ = lazy_getattr(__name__, _EXPORTS)

__all__ = [
    "FirstScanConfig",
    "IcpNoiseConfig",
    "LocalizationPipeline",
    "PipelineConfig",
    "PipelineDiagnostics",
    "ScanOutcome",
    "load_pipeline_config",
]
