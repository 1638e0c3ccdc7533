"""Bus-load model: frame bit lengths on the wire (worst-case stuffing) and cycle-schedule load.

python-can's virtual bus has no bandwidth, so the project computes how long each frame would
occupy a real bus and checks the per-cycle total against the 70 % budget.

Classic CAN 2.0 (Davis, Burns, Bril, Lukkien, "Controller Area Network (CAN) schedulability
analysis: refuted, revisited and revised", Real-Time Systems 35(3), 2007, eq. 15)::

    C = g + 8 s + 13 + floor((g + 8 s - 1) / 4)     bits, s = data bytes

with ``g = 34`` stuffable control bits for 11-bit ids (SOF, id, RTR, IDE, r0, DLC, CRC-15) or
54 for 29-bit ids, 13 unstuffed bits (CRC delimiter, ACK slot and delimiter, 7 EOF, 3 bits of
interframe space) and at most one stuff bit per 4 bits after the first 5 of the stuffed region.
An 8-byte 11-bit frame is 111 bits without stuffing and 135 in the worst case.

CAN FD (ISO 11898-1:2015 field lengths and stuffing rules):

* arbitration phase at the nominal rate: SOF, 11-bit id, RRS, IDE, FDF, res, BRS = 17 bits
  (36 for a 29-bit id with SRR and the 18-bit extension);
* data phase at the data rate: ESI, DLC (5), data (8 s with s a valid FD length), stuff count
  (3 Gray bits + parity = 4), CRC-17 for s <= 16 or CRC-21 above;
* dynamic stuff bits from SOF to the end of the data field: at most
  ``floor((L - 1) / 4)`` for the ``L`` bits of that region (same bound as classic); those
  falling in the arbitration bits (``floor((17 - 1) / 4) = 4``) are charged at the nominal
  rate, the rest at the data rate;
* fixed stuff bits in the CRC field: one before the stuff count and one after every 4 bits
  of stuff count + CRC: 6 with CRC-17, 7 with CRC-21;
* at the nominal rate again: CRC delimiter, ACK slot, ACK delimiter, 7 EOF, 3 IFS = 13 bits.

The bit-rate switch happens at the sample point of BRS and of the CRC delimiter; charging both
bits (and the stuff bit after BRS) entirely at the slower nominal rate makes the figure an upper
bound. Without BRS every bit runs at the nominal rate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from can.util import dlc2len, len2dlc

from controller_loop.can.nodes import ALL_NODES, HEARTBEAT_PERIOD_NS, heartbeat_phase_ns

if TYPE_CHECKING:
    from controller_loop.can.codec import Codec

LOAD_LIMIT_PCT = 70.0
CHOSEN_LOOP_RATE_HZ = 500
IMU_RATE_HZ = 200
LASER_RATE_HZ = 20
TOOL_RATE_HZ = 100
HEARTBEAT_RATE_HZ = 1_000_000_000 // HEARTBEAT_PERIOD_NS

_TRAILER_BITS = 13  # CRC delimiter, ACK slot, ACK delimiter, EOF (7), IFS (3)


@dataclass(frozen=True)
class BusTiming:
    """Bit rates in bit/s; ``data_bitrate_bps`` is used by CAN FD frames with BRS only."""

    nominal_bitrate_bps: int = 1_000_000
    data_bitrate_bps: int = 5_000_000


CLASSIC_1M = BusTiming(1_000_000, 1_000_000)
FD_1M_5M = BusTiming(1_000_000, 5_000_000)
FD_1M_8M = BusTiming(1_000_000, 8_000_000)


class FrameBits(NamedTuple):
    """Bits on the wire of one frame (incl. interframe space), split by bit rate."""

    nominal_bits: int
    data_bits: int

    def duration_s(self, timing: BusTiming) -> float:
        """Time the frame occupies the bus, in seconds."""
        return (
            self.nominal_bits / timing.nominal_bitrate_bps
            + self.data_bits / timing.data_bitrate_bps
        )


@dataclass(frozen=True)
class FrameShape:
    """What decides a frame's length: payload bytes and format (not its content)."""

    name: str
    data_bytes: int
    fd: bool = True
    brs: bool = True
    extended_id: bool = False


def fd_length(data_bytes: int) -> int:
    """Smallest valid CAN FD data length (0..8, 12, 16, 20, 24, 32, 48, 64) holding the bytes."""
    if not 0 <= data_bytes <= 64:
        raise ValueError(f"CAN FD carries 0..64 data bytes, not {data_bytes}")
    return dlc2len(len2dlc(data_bytes))


def classic_frame_bits(data_bytes: int, *, extended_id: bool = False, stuffing: bool = True) -> int:
    """Bits of a classic CAN 2.0 data frame incl. 3-bit IFS, worst-case stuffing by default."""
    if not 0 <= data_bytes <= 8:
        raise ValueError(f"classic CAN carries 0..8 data bytes, not {data_bytes}")
    g = 54 if extended_id else 34
    stuffed_region = g + 8 * data_bytes
    stuff = (stuffed_region - 1) // 4 if stuffing else 0
    return stuffed_region + _TRAILER_BITS + stuff


def fd_frame_bits(
    data_bytes: int, *, extended_id: bool = False, brs: bool = True, stuffing: bool = True
) -> FrameBits:
    """Bits of a CAN FD data frame incl. 3-bit IFS, split into nominal-rate and data-rate bits.

    ``data_bytes`` must be a valid FD length. With ``brs=False`` everything is nominal-rate.
    """
    if fd_length(data_bytes) != data_bytes:
        raise ValueError(f"{data_bytes} is not a valid CAN FD data length")
    arbitration = 36 if extended_id else 17
    crc = 17 if data_bytes <= 16 else 21
    fixed_stuff = math.ceil((4 + crc) / 4)
    dynamic_region = arbitration + 5 + 8 * data_bytes
    dynamic_total = (dynamic_region - 1) // 4 if stuffing else 0
    dynamic_arbitration = min((arbitration - 1) // 4, dynamic_total) if stuffing else 0
    nominal = arbitration + dynamic_arbitration + _TRAILER_BITS
    data = 5 + 8 * data_bytes + (dynamic_total - dynamic_arbitration) + 4 + crc + fixed_stuff
    if not brs:
        return FrameBits(nominal + data, 0)
    return FrameBits(nominal, data)


def frame_bits(shape: FrameShape, *, stuffing: bool = True) -> FrameBits:
    """Bits on the wire of ``shape`` (classic frames count as nominal-rate bits)."""
    if shape.fd:
        return fd_frame_bits(
            fd_length(shape.data_bytes),
            extended_id=shape.extended_id,
            brs=shape.brs,
            stuffing=stuffing,
        )
    return FrameBits(
        classic_frame_bits(shape.data_bytes, extended_id=shape.extended_id, stuffing=stuffing), 0
    )


def frame_time_s(shape: FrameShape, timing: BusTiming) -> float:
    """Worst-case time ``shape`` occupies the bus, in seconds."""
    return frame_bits(shape).duration_s(timing)


@dataclass(frozen=True)
class Stream:
    """A frame and when it is sent.

    ``rate_hz=None``: once every ``every_n_cycles`` control cycles (SYNC-driven), starting at
    cycle ``offset_cycles``. ``rate_hz=r``: on the sender's own clock at ``phase_ns + k / r``,
    independent of the loop. ``sporadic``: event frames (EMCY, NMT, e-stop) budgeted as one
    occurrence in *every* cycle for the peak and left out of the mean.
    """

    frame: FrameShape
    rate_hz: int | None = None
    every_n_cycles: int = 1
    offset_cycles: int = 0
    phase_ns: int = 0
    sporadic: bool = False


@dataclass(frozen=True)
class Schedule:
    """A set of streams on one bus."""

    name: str
    timing: BusTiming
    streams: tuple[Stream, ...]


@dataclass(frozen=True)
class LoadReport:
    """Bus load of a schedule at one loop rate (percent of the cycle period); ``cycle_frames``
    and ``cyclic_busy_us``: the SYNC-driven frames of the fullest cycle and their bus time."""

    loop_rate_hz: int
    cycle_frames: int
    cyclic_busy_us: float
    mean_pct: float
    peak_pct: float
    peak_busy_us: float
    frames_per_s: int


def cycle_busy_s(schedule: Schedule, loop_rate_hz: int) -> tuple[np.ndarray, float, int]:
    """Bus time (s) of each of the ``loop_rate_hz`` cycles of one second without the sporadic
    budget, the sporadic budget per cycle (s), and the number of frames in that second."""
    if loop_rate_hz <= 0:
        raise ValueError(f"loop rate must be a positive integer, not {loop_rate_hz}")
    busy = np.zeros(loop_rate_hz)
    sporadic_s = 0.0
    frames = 0
    for stream in schedule.streams:
        t = frame_time_s(stream.frame, schedule.timing)
        if stream.sporadic:
            sporadic_s += t
        elif stream.rate_hz is None:
            busy[stream.offset_cycles % stream.every_n_cycles :: stream.every_n_cycles] += t
            frames += len(
                range(
                    stream.offset_cycles % stream.every_n_cycles,
                    loop_rate_hz,
                    stream.every_n_cycles,
                )
            )
        else:
            r = stream.rate_hz
            k = np.arange(r, dtype=np.int64)
            # emission k at phase + k/r seconds falls into cycle floor(t * f): exact integers
            idx = ((stream.phase_ns * r + k * 1_000_000_000) * loop_rate_hz) // (r * 1_000_000_000)
            np.add.at(busy, idx % loop_rate_hz, t)
            frames += r
    return busy, sporadic_s, frames


def evaluate(schedule: Schedule, loop_rate_hz: int) -> LoadReport:
    """Mean and worst-cycle load of ``schedule`` at ``loop_rate_hz`` (integer Hz, 1 s horizon)."""
    busy, sporadic_s, frames = cycle_busy_s(schedule, loop_rate_hz)
    period_s = 1.0 / loop_rate_hz
    # the SYNC-driven frames of the fullest cycle (every stream that is due in it)
    counts = np.zeros(loop_rate_hz, dtype=np.int64)
    cyclic_busy = np.zeros(loop_rate_hz)
    for s in schedule.streams:
        if s.rate_hz is None and not s.sporadic:
            due = slice(s.offset_cycles % s.every_n_cycles, None, s.every_n_cycles)
            counts[due] += 1
            cyclic_busy[due] += frame_time_s(s.frame, schedule.timing)
    peak_s = float(busy.max()) + sporadic_s
    return LoadReport(
        loop_rate_hz=loop_rate_hz,
        cycle_frames=int(counts.max()),
        cyclic_busy_us=float(cyclic_busy.max()) * 1e6,
        mean_pct=100.0 * float(busy.sum()),
        peak_pct=100.0 * peak_s / period_s,
        peak_busy_us=peak_s * 1e6,
        frames_per_s=frames,
    )


def max_loop_rate_hz(
    schedule: Schedule,
    limit_pct: float = LOAD_LIMIT_PCT,
    candidates: Sequence[int] = tuple(range(50, 2001, 10)),
) -> int:
    """Highest candidate loop rate whose worst cycle stays within ``limit_pct`` (0 if none)."""
    ok = [f for f in candidates if evaluate(schedule, f).peak_pct <= limit_pct]
    return max(ok, default=0)


def _classic_split(name: str, data_bytes: int) -> list[FrameShape]:
    """``data_bytes`` of payload packed into as few classic frames (<= 8 bytes) as possible."""
    full, rest = divmod(data_bytes, 8)
    sizes = [8] * full + ([rest] if rest else [])
    return [FrameShape(f"{name}#{i}", n, fd=False, brs=False) for i, n in enumerate(sizes)]


def plan_schedule(
    name: str,
    timing: BusTiming,
    *,
    cyclic: Sequence[FrameShape],
    periodic: Sequence[tuple[FrameShape, int]],
    heartbeat: FrameShape,
    sporadic: Sequence[FrameShape],
    cyclic_every: Sequence[int] = (),
) -> Schedule:
    """A schedule: ``cyclic`` frames every cycle (or every ``cyclic_every[i]``-th, all from
    cycle 0), ``periodic`` (frame, rate) on the senders' clocks at phase 0, one ``heartbeat``
    per node at 10 Hz staggered by node, ``sporadic`` frames budgeted once per cycle."""
    every = cyclic_every or [1] * len(cyclic)
    streams = [Stream(f, every_n_cycles=n) for f, n in zip(cyclic, every, strict=True)]
    streams += [Stream(f, rate_hz=r) for f, r in periodic]
    streams += [
        Stream(
            replace(heartbeat, name=f"heartbeat_{node.dbc_name}"),
            rate_hz=HEARTBEAT_RATE_HZ,
            phase_ns=heartbeat_phase_ns(node),
        )
        for node in ALL_NODES
    ]
    streams += [Stream(f, sporadic=True) for f in sporadic]
    return Schedule(name, timing, tuple(streams))


SYNC_KINDS = frozenset(
    {"sync", "wheel_setpoints", "arm_setpoints", "wheel_feedback", "arm_feedback"}
)
"""Frame kinds sent once per control cycle (the SYNC, its setpoints and the drives' answers)."""
FEEDBACK_KINDS = frozenset({"wheel_feedback", "arm_feedback"})  # synchronous TPDOs
SPORADIC_KINDS = ("emcy", "nmt", "estop")
PERIODIC_RATES_HZ = {
    "imu": IMU_RATE_HZ,
    "laser": LASER_RATE_HZ,
    "laser_request": LASER_RATE_HZ,
    "tool": TOOL_RATE_HZ,
}


def schedule_from_codec(codec: Codec, timing: BusTiming = FD_1M_5M, name: str = "") -> Schedule:
    """The waco bus plan with the frames of the DBC (lengths and FD flags from the file).

    SYNC and both setpoint frames run every cycle (the setpoints' worst case: changing every
    cycle), each drive's feedback at its SYNC multiple (:meth:`Codec.sync_multiple`: arm every
    cycle, wheels every 5th, all in the same cycle); IMU 200 Hz, laser 20 Hz
    (plus its request) and tool 100 Hz on their own clocks, all at phase 0 so that they coincide
    in the worst cycle; heartbeats at 10 Hz staggered by node; one EMCY, one NMT and one e-stop
    frame budgeted in every cycle for the peak.
    """
    cyclic: list[FrameShape] = []
    periodic: list[tuple[FrameShape, int]] = []
    sporadic: dict[str, FrameShape] = {}
    heartbeat: FrameShape | None = None
    every: list[int] = []
    for info in codec.frames():
        shape = FrameShape(info.name, info.length, fd=info.is_fd, brs=info.bitrate_switch)
        if info.kind in SYNC_KINDS:
            cyclic.append(shape)
            every.append(codec.sync_multiple(info.name) if info.kind in FEEDBACK_KINDS else 1)
        elif info.kind in PERIODIC_RATES_HZ:
            periodic.append((shape, PERIODIC_RATES_HZ[info.kind]))
        elif info.kind == "heartbeat":
            heartbeat = shape
        elif info.kind in SPORADIC_KINDS:
            sporadic.setdefault(info.kind, shape)
    if heartbeat is None:
        raise ValueError("the DBC has no heartbeat frame")
    mbit = (timing.nominal_bitrate_bps // 10**6, timing.data_bitrate_bps // 10**6)
    label = name or f"CAN FD {mbit[0]}/{mbit[1]} Mbit/s, DBC frames"
    return plan_schedule(
        label,
        timing,
        cyclic=cyclic,
        periodic=periodic,
        heartbeat=heartbeat,
        sporadic=list(sporadic.values()),
        cyclic_every=every,
    )


def design_options(codec: Codec) -> list[Schedule]:
    """The bus designs compared in README.md; the last two use the frames of the DBC.

    Payload sizes follow the DBC layouts: wheel setpoint 3 B/wheel, arm setpoint 1 B mode +
    4 B/joint, drive feedback 12 B, IMU 20 B, laser 12 B, laser request 2 B, tool 4 B, SYNC 1 B,
    heartbeat 1 B, EMCY 8 B, NMT 2 B, e-stop 2 B.
    """
    heartbeat_c = FrameShape("heartbeat", 1, fd=False, brs=False)
    sporadic_c = [
        FrameShape(n, b, fd=False, brs=False) for n, b in (("emcy", 8), ("nmt", 2), ("estop", 2))
    ]
    sensors_c = (
        [(f, IMU_RATE_HZ) for f in _classic_split("imu", 20)]
        + [(f, LASER_RATE_HZ) for f in _classic_split("laser", 12)]
        + [(FrameShape("laser_request", 2, fd=False, brs=False), LASER_RATE_HZ)]
        + [(FrameShape("tool", 4, fd=False, brs=False), TOOL_RATE_HZ)]
    )
    sync_c = FrameShape("sync", 1, fd=False, brs=False)
    per_device = (
        [sync_c]
        + [FrameShape(f"wheel_sp{i}", 3, fd=False, brs=False) for i in range(4)]
        + [FrameShape(f"arm_sp{i}", 5, fd=False, brs=False) for i in range(6)]
        # one 8-byte frame per drive: the 12-byte feedback cut to 8 (coarser, no counter)
        + [FrameShape(f"fb{i}", 8, fd=False, brs=False) for i in range(10)]
    )
    packed = (
        [sync_c]
        + _classic_split("wheel_setpoints", 12)
        + _classic_split("arm_setpoints", 25)
        + [f for i in range(10) for f in _classic_split(f"fb{i}", 12)]
    )
    fd = {"fd": True, "brs": True}
    per_node_fd = (
        [FrameShape("sync", 1, **fd)]
        + [FrameShape(f"wheel_sp{i}", 3, **fd) for i in range(4)]
        + [FrameShape(f"arm_sp{i}", 5, **fd) for i in range(6)]
        + [FrameShape(f"fb{i}", 12, **fd) for i in range(10)]
    )
    sensors_fd = [
        (FrameShape("imu", 20, **fd), IMU_RATE_HZ),
        (FrameShape("laser", 12, **fd), LASER_RATE_HZ),
        (FrameShape("laser_request", 2, **fd), LASER_RATE_HZ),
        (FrameShape("tool", 4, **fd), TOOL_RATE_HZ),
    ]
    sporadic_fd = [FrameShape(n, b, **fd) for n, b in (("emcy", 8), ("nmt", 2), ("estop", 2))]
    fd_heartbeat = FrameShape("heartbeat", 1, **fd)
    return [
        plan_schedule(
            "classic 1 Mbit/s, one frame per device direction (feedback cut to 8 B)",
            CLASSIC_1M,
            cyclic=per_device,
            periodic=sensors_c,
            heartbeat=heartbeat_c,
            sporadic=sporadic_c,
        ),
        plan_schedule(
            "classic 1 Mbit/s, group setpoint frames, full payload split into 8 B frames",
            CLASSIC_1M,
            cyclic=packed,
            periodic=sensors_c,
            heartbeat=heartbeat_c,
            sporadic=sporadic_c,
        ),
        plan_schedule(
            "CAN FD 1/5 Mbit/s, one frame per device direction",
            FD_1M_5M,
            cyclic=per_node_fd,
            periodic=sensors_fd,
            heartbeat=fd_heartbeat,
            sporadic=sporadic_fd,
        ),
        schedule_from_codec(
            codec,
            FD_1M_5M,
            "CAN FD 1/5 Mbit/s, group setpoints, wheel feedback every 5th cycle (waco.dbc)",
        ),
        schedule_from_codec(
            codec,
            FD_1M_8M,
            "CAN FD 1/8 Mbit/s, group setpoints, wheel feedback every 5th cycle (waco.dbc)",
        ),
    ]


def comparison_markdown(codec: Codec) -> str:
    """The README comparison table (worst-cycle load incl. the sporadic budget)."""
    head = (
        "| design | frames/cycle | cyclic bus time (us) | peak 250 Hz | peak 500 Hz "
        "| mean 500 Hz | peak 1 kHz | max rate at <= 70 % |\n"
        "|---|---|---|---|---|---|---|---|\n"
    )
    rows = []
    for sched in design_options(codec):
        r250, r500, r1k = (evaluate(sched, f) for f in (250, 500, 1000))
        rows.append(
            f"| {sched.name} | {r500.cycle_frames} | {r500.cyclic_busy_us:.1f} "
            f"| {r250.peak_pct:.1f} % | {r500.peak_pct:.1f} % | {r500.mean_pct:.1f} % "
            f"| {r1k.peak_pct:.1f} % | {max_loop_rate_hz(sched)} Hz |"
        )
    return head + "\n".join(rows) + "\n"
