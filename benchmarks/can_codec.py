"""Codec cost benchmark: median encode and decode time per frame and per control cycle.

Part of ``make bench`` (``run()``), or alone: ``python -m benchmarks.can_codec`` prints the
table of ``controller_loop/can/README.md``; never used in assertions.
Besides the codec's own path it times cantools' defaults (``encode(strict=True)``,
``decode(decode_choices=True)``) on the same frames, to show what the prebuilt checks save.
"""

from __future__ import annotations

import random
import statistics
import time
from collections.abc import Callable
from functools import partial
from typing import Any, NamedTuple

from controller_loop.can.codec import Codec, FrameInfo, load_codec
from controller_loop.can.nodes import ArmMode


class FrameTiming(NamedTuple):
    """Median cost of one frame in microseconds."""

    name: str
    encode_us: float
    decode_us: float
    cantools_encode_us: float
    cantools_decode_us: float


def sample_signals(codec: Codec, info: FrameInfo, rng: random.Random) -> dict[str, Any]:
    """Valid physical values for every signal of ``info`` (arm setpoints in torque mode)."""
    message = codec.database.get_message_by_name(info.name)
    mux_values = {s.name for s in message.signals if s.is_multiplexer}
    values: dict[str, Any] = {}
    for sig in message.signals:
        if sig.multiplexer_ids and ArmMode.TORQUE not in sig.multiplexer_ids:
            continue
        if sig.name in mux_values:
            values[sig.name] = int(ArmMode.TORQUE)
        elif sig.choices:
            values[sig.name] = rng.choice(sorted(int(k) for k in sig.choices))
        else:
            lo, hi = float(sig.minimum or 0.0), float(sig.maximum or 0.0)
            if sig.scale == 1 and not sig.is_float:
                values[sig.name] = rng.randint(int(lo), int(hi))
            else:
                values[sig.name] = rng.uniform(lo, hi)
    return values


def _median_us(fn: Callable[[], object], repeats: int, batch: int = 50) -> float:
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        for _ in range(batch):
            fn()
        samples.append((time.perf_counter_ns() - t0) / batch / 1e3)
    return statistics.median(samples)


def measure_codec(codec: Codec | None = None, repeats: int = 200) -> list[FrameTiming]:
    """Median µs per encode/decode for one frame of each kind (first per-node instance)."""
    c = load_codec() if codec is None else codec
    rng = random.Random(0)
    seen: set[str] = set()
    rows = []
    for info in c.frames():
        if info.kind in seen:
            continue
        seen.add(info.kind)
        signals = sample_signals(c, info, rng)
        msg = c.encode_signals(info.name, None, signals)
        message = c.database.get_message_by_name(info.name)
        data = bytes(msg.data)
        rows.append(
            FrameTiming(
                info.name,
                _median_us(partial(c.encode_signals, info.name, None, signals), repeats),
                _median_us(partial(c.decode, msg), repeats),
                _median_us(partial(message.encode, signals, strict=True), repeats),
                _median_us(partial(message.decode, data, decode_choices=True), repeats),
            )
        )
    return rows


def cycle_cost_us(rows: list[FrameTiming]) -> dict[str, float]:
    """Codec time per 500 Hz cycle on each side (SYNC, 2 setpoint frames, the drives' feedback
    at their SYNC multiples of the DBC: 6 arm frames every cycle, 4 wheel frames every 5th,
    plus the average share of IMU 200 Hz, tool 100 Hz, laser 20 Hz and 14 heartbeats at 10 Hz);
    the plant side is assumed to decode each received frame once and dispatch it to devices.
    """
    codec = load_codec()
    by = {r.name: r for r in rows}
    per_cycle = {
        "sync": 1.0,
        "wheel_setpoints": 1.0,
        "arm_setpoints": 1.0,
        "feedback_wheel_fl": 4.0 / codec.sync_multiple("feedback_wheel_fl"),
        "feedback_arm_j1": 6.0 / codec.sync_multiple("feedback_arm_j1"),
        "imu_data": 200 / 500,
        "tool_state": 100 / 500,
        "laser_ranges": 20 / 500,
        "heartbeat_controller": 140 / 500,
    }
    tx_by_controller = {"sync", "wheel_setpoints", "arm_setpoints"}
    controller = device = 0.0
    for name, n in per_cycle.items():
        r = by[name]
        if name in tx_by_controller:
            controller += n * r.encode_us
            device += n * r.decode_us
        else:
            controller += n * r.decode_us
            device += n * r.encode_us
    return {"controller_us": controller, "devices_us": device}


def run() -> dict[str, Any]:
    """Per-frame median costs [us] and the cost per 500 Hz cycle, for BENCHMARKS.md."""
    rows = measure_codec()
    out: dict[str, Any] = {
        r.name: {
            "encode_us": r.encode_us,
            "decode_us": r.decode_us,
            "cantools_strict_encode_us": r.cantools_encode_us,
            "cantools_decode_us": r.cantools_decode_us,
        }
        for r in rows
    }
    out["per_cycle"] = cycle_cost_us(rows)
    return out


def main() -> None:
    rows = measure_codec()
    print("| frame | encode µs | decode µs | cantools strict encode µs | cantools decode µs |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r.name} | {r.encode_us:.1f} | {r.decode_us:.1f} "
            f"| {r.cantools_encode_us:.1f} | {r.cantools_decode_us:.1f} |"
        )
    cost = cycle_cost_us(rows)
    print(
        f"\nper 500 Hz cycle: controller {cost['controller_us']:.0f} µs, "
        f"devices {cost['devices_us']:.0f} µs"
    )


if __name__ == "__main__":
    main()
