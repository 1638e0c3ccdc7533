"""``waco demo --hal-routine planned`` (issue 7, beyond the paper): the default demo with
waco's HAL planner choosing each task's routine (the head roll whose references keep the
predicted error smallest, :mod:`waco_tools.hal.planning`) instead of the paper's
hand-designed one. Same calibration, loop, 27 paired experiments and evaluation as
:mod:`benchmarks.demo`.
"""

from __future__ import annotations

from typing import Any

from benchmarks import demo


def run() -> dict[str, Any]:
    return demo.run("default", hal_routine="planned")
