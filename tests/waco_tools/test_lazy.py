"""Lazy package exports: names resolve on use, and the replay's reader process stays light."""

from __future__ import annotations

import subprocess
import sys

import pytest


def test_package_names_resolve_on_first_use_and_unknown_names_fail() -> None:
    import waco_tools.localization as loc
    from waco_tools import replay
    from waco_tools.localization.map import IcpMap
    from waco_tools.replay.config import PipelineConfig

    assert replay.PipelineConfig is PipelineConfig
    assert loc.IcpMap is IcpMap
    with pytest.raises(AttributeError, match="has no attribute 'Nope'"):
        _ = replay.Nope


def test_the_replay_reader_module_does_not_import_the_estimators() -> None:
    """The reader process (python -m waco_tools.replay.prefetch) starts while the map is
    built; gtsam, scipy.stats and the matcher would double its start-up time."""
    code = (
        "import sys, waco_tools.replay.prefetch\n"
        "print(sorted(m for m in ('gtsam', 'scipy.stats', 'waco_tools.replay.pipeline', "
        "'waco_tools.localization.icp') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert out.stdout.strip() == "[]"
