"""``waco demo --hal-routine paper`` (issue 7): the default demo with both heads on the paper's
hand-designed HAL routine, as the paper ran it. Against :mod:`benchmarks.demo` it isolates what
the calibration workflow changes (the injected beam rotations, magnified over B's 11.5 m
reference) from what the routine choice changes (C's inclined floor, B's brick reference).
Same calibration, loop, 27 paired experiments and evaluation.
"""

from __future__ import annotations

from typing import Any

from benchmarks import demo


def run() -> dict[str, Any]:
    return demo.run("default", hal_routine="paper")
