"""Bus-load model: hand-calculated frame lengths, a bit-level stuffing reference, the schedule."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest

from controller_loop.can.busload import (
    CHOSEN_LOOP_RATE_HZ,
    FD_1M_5M,
    LOAD_LIMIT_PCT,
    BusTiming,
    FrameBits,
    FrameShape,
    Schedule,
    Stream,
    classic_frame_bits,
    comparison_markdown,
    cycle_busy_s,
    design_options,
    evaluate,
    fd_frame_bits,
    fd_length,
    frame_time_s,
    max_loop_rate_hz,
    schedule_from_codec,
)
from controller_loop.can.codec import Codec
from controller_loop.can.nodes import ARM_NODES, WHEEL_NODES

README = Path(__file__).resolve().parents[3] / "controller_loop" / "can" / "README.md"


# --- hand calculations -------------------------------------------------------------------
# classic 11-bit: 34 stuffable control bits + 8 s data + 13 trailer (CRC del, ACK 2, EOF 7,
# IFS 3); worst-case stuff floor((34 + 8 s - 1) / 4)
@pytest.mark.parametrize(
    ("data_bytes", "extended", "no_stuff", "worst"),
    [
        (8, False, 34 + 64 + 13, 34 + 64 + 13 + 97 // 4),  # 111 .. 135
        (0, False, 34 + 13, 34 + 13 + 33 // 4),  # 47 .. 55
        (1, False, 34 + 8 + 13, 34 + 8 + 13 + 41 // 4),  # 55 .. 65
        (8, True, 54 + 64 + 13, 54 + 64 + 13 + 117 // 4),  # 131 .. 160
    ],
)
def test_classic_frame_bits_match_hand_calculation(
    data_bytes: int, extended: bool, no_stuff: int, worst: int
) -> None:
    assert classic_frame_bits(data_bytes, extended_id=extended, stuffing=False) == no_stuff
    assert classic_frame_bits(data_bytes, extended_id=extended) == worst


def test_eight_byte_classic_frame_is_111_to_135_bits() -> None:
    assert classic_frame_bits(8, stuffing=False) == 111
    assert classic_frame_bits(8) == 135
    assert frame_time_s(FrameShape("x", 8, fd=False, brs=False), BusTiming()) == 135e-6


# CAN FD 11-bit with BRS: nominal = 17 arbitration + 4 stuff + 13 trailer = 34 bits;
# data = 5 (ESI, DLC) + 8 s + dynamic stuff (floor((22 + 8 s - 1) / 4) - 4) + 4 stuff count
#        + CRC (17 | 21) + fixed stuff (6 | 7)
@pytest.mark.parametrize(
    ("data_bytes", "expected"),
    [
        (0, FrameBits(34, 5 + 0 + (21 // 4 - 4) + 4 + 17 + 6)),  # 33
        (8, FrameBits(34, 5 + 64 + (85 // 4 - 4) + 4 + 17 + 6)),  # 113
        (12, FrameBits(34, 5 + 96 + (117 // 4 - 4) + 4 + 17 + 6)),  # 153
        (16, FrameBits(34, 5 + 128 + (149 // 4 - 4) + 4 + 17 + 6)),  # 193
        (20, FrameBits(34, 5 + 160 + (181 // 4 - 4) + 4 + 21 + 7)),  # 238
        (64, FrameBits(34, 5 + 512 + (533 // 4 - 4) + 4 + 21 + 7)),  # 678
    ],
)
def test_fd_frame_bits_match_hand_calculation(data_bytes: int, expected: FrameBits) -> None:
    assert fd_frame_bits(data_bytes) == expected
    no_brs = fd_frame_bits(data_bytes, brs=False)
    assert no_brs == FrameBits(expected.nominal_bits + expected.data_bits, 0)


def test_fd_frame_times_at_1_and_5_mbit() -> None:
    assert fd_frame_bits(12).duration_s(FD_1M_5M) == pytest.approx(34e-6 + 153 / 5e6)  # 64.6 µs
    assert fd_frame_bits(64).duration_s(FD_1M_5M) == pytest.approx(34e-6 + 678 / 5e6)  # 169.6 µs
    # without stuffing the 12-byte frame loses the 4 + 25 dynamic stuff bits
    assert fd_frame_bits(12, stuffing=False) == FrameBits(30, 128)


def test_fd_lengths() -> None:
    assert [fd_length(n) for n in (0, 8, 9, 12, 13, 17, 25, 33, 49, 64)] == [
        0, 8, 12, 12, 16, 20, 32, 48, 64, 64,
    ]  # fmt: skip
    with pytest.raises(ValueError, match="not a valid CAN FD data length"):
        fd_frame_bits(10)
    with pytest.raises(ValueError, match=r"0\.\.8"):
        classic_frame_bits(9)


# --- a bit-level reference: build real frames, stuff them, count ----------------------------
def _bits(value: int, n: int) -> list[int]:
    return [(value >> (n - 1 - i)) & 1 for i in range(n)]


def _crc15(bits: list[int]) -> int:
    crc = 0
    for b in bits:
        nxt = b ^ ((crc >> 14) & 1)
        crc = (crc << 1) & 0x7FFF
        if nxt:
            crc ^= 0x4599
    return crc


def _stuff_count(bits: list[int]) -> int:
    """Stuff bits a transmitter inserts: a complement after 5 equal bits (it starts a new run)."""
    count, run, last = 0, 0, None
    for b in bits:
        run = run + 1 if b == last else 1
        last = b
        if run == 5:
            count += 1
            last, run = 1 - b, 1
    return count


def test_reference_stuffer_on_known_sequences() -> None:
    assert _stuff_count([0] * 4) == 0
    assert _stuff_count([0] * 5) == 1
    assert _stuff_count([0] * 10) == 2  # 00000 s 0000 0 -> the stuff bit '1' restarts the run
    assert _stuff_count([0, 0, 0, 0, 0, 1, 1, 1]) == 1
    assert _stuff_count([0, 0, 0, 0, 0, 1, 1, 1, 1]) == 2  # stuff '1' + 1111 = five ones


def _classic_frame(can_id: int, data: bytes) -> list[int]:
    head = [0, *_bits(can_id, 11), 0, 0, 0, *_bits(len(data), 4)]
    body = head + [b for byte in data for b in _bits(byte, 8)]
    return body + _bits(_crc15(body), 15)


def _fd_dynamic_region(can_id: int, data: bytes) -> list[int]:
    dlc = {12: 9, 16: 10, 20: 11, 24: 12, 32: 13, 48: 14, 64: 15}.get(len(data), len(data))
    head = [0, *_bits(can_id, 11), 0, 0, 1, 0, 1, 0, *_bits(dlc, 4)]
    return head + [b for byte in data for b in _bits(byte, 8)]


def test_real_frames_never_exceed_the_worst_case_formula() -> None:
    rng = random.Random(3)
    patterns = [0x00, 0xFF, 0x0F, 0xF0, 0x87, 0x78, 0xC3, 0x3C, 0xE1, 0x1E]
    worst_seen = {n: 0 for n in range(9)}
    for _ in range(4000):
        n = rng.randint(0, 8)
        can_id = rng.choice([0, 0x7FF, rng.getrandbits(11)])
        if rng.random() < 0.5:
            data = bytes(rng.choice(patterns) for _ in range(n))
        else:
            data = rng.randbytes(n)
        frame = _classic_frame(can_id, data)
        assert len(frame) + 13 == classic_frame_bits(n, stuffing=False)
        total = len(frame) + _stuff_count(frame) + 13
        assert total <= classic_frame_bits(n)
        worst_seen[n] = max(worst_seen[n], total)
    # adversarial payloads add well over 10 stuff bits (the bound is not vacuous)
    assert worst_seen[8] >= classic_frame_bits(8, stuffing=False) + 12


def test_real_fd_frames_never_exceed_the_dynamic_stuff_bound() -> None:
    rng = random.Random(4)
    for n in (0, 1, 8, 12, 20, 32, 64):
        region = 22 + 8 * n
        bound = (region - 1) // 4
        for _ in range(300):
            data = bytes(rng.choice([0x00, 0xFF, 0x0F, 0xF0, rng.getrandbits(8)]) for _ in range(n))
            bits = _fd_dynamic_region(rng.getrandbits(11), data)
            assert len(bits) == region
            assert _stuff_count(bits) <= bound
            assert _stuff_count(bits[:17]) <= 4  # charged to the nominal phase


# --- schedules ----------------------------------------------------------------------------
def test_chosen_schedule_stays_within_70_percent_at_500_hz(codec: Codec) -> None:
    sched = schedule_from_codec(codec)
    report = evaluate(sched, CHOSEN_LOOP_RATE_HZ)
    assert report.peak_pct <= LOAD_LIMIT_PCT
    # SYNC, 2 setpoint frames, 10 drive feedback frames in the cycle the wheels answer too
    assert report.cycle_frames == 13
    every = {s.frame.name: s.every_n_cycles for s in sched.streams if "feedback" in s.frame.name}
    assert every == {f"feedback_{n.dbc_name}": 1 for n in ARM_NODES} | {
        f"feedback_{n.dbc_name}": 5 for n in WHEEL_NODES
    }
    # 1 kHz does not fit: the SYNC frames of the cycle with wheel feedback alone take more
    # than 70 % of 1 ms
    assert evaluate(sched, 1000).peak_pct > LOAD_LIMIT_PCT
    assert report.cyclic_busy_us > 0.7 * 1000
    # the mean counts the wheel feedback at a fifth of the loop rate
    assert (
        report.frames_per_s - sum(s.rate_hz for s in sched.streams if s.rate_hz is not None)
        == 9 * CHOSEN_LOOP_RATE_HZ + 4 * CHOSEN_LOOP_RATE_HZ // 5
    )
    assert max_loop_rate_hz(sched) >= CHOSEN_LOOP_RATE_HZ


def test_mean_load_equals_rate_times_frame_time(codec: Codec) -> None:
    sched = schedule_from_codec(codec)
    f = CHOSEN_LOOP_RATE_HZ
    expected = 0.0
    for s in sched.streams:
        if not s.sporadic:
            per_s = f / s.every_n_cycles if s.rate_hz is None else s.rate_hz
            expected += per_s * frame_time_s(s.frame, sched.timing)
    assert evaluate(sched, f).mean_pct == pytest.approx(100 * expected, rel=1e-12)


def test_peak_is_the_worst_cycle_plus_sporadic_budget() -> None:
    t8 = frame_time_s(FrameShape("a", 8, fd=False, brs=False), BusTiming())  # 135 µs
    sched = Schedule(
        "toy",
        BusTiming(),
        (
            Stream(FrameShape("a", 8, fd=False, brs=False)),  # every cycle
            Stream(FrameShape("b", 8, fd=False, brs=False), every_n_cycles=4, offset_cycles=1),
            Stream(FrameShape("c", 8, fd=False, brs=False), rate_hz=200),  # every 5 ms
            Stream(FrameShape("e", 8, fd=False, brs=False), sporadic=True),
        ),
    )
    r = evaluate(sched, 1000)  # 1 ms cycles: a+b+c coincide in cycle 5 (b: 1, 5, 9...; c: 0, 5)
    assert r.peak_busy_us == pytest.approx(4 * t8 * 1e6)
    assert r.peak_pct == pytest.approx(4 * 135 / 1000 * 100)
    assert r.mean_pct == pytest.approx(100 * t8 * (1000 + 250 + 200))
    assert r.frames_per_s == 1000 + 250 + 200


def test_device_clock_streams_land_in_the_right_cycles() -> None:
    imu = Schedule("imu", FD_1M_5M, (Stream(FrameShape("imu", 20), rate_hz=200),))
    busy, _, frames = cycle_busy_s(imu, 500)
    occupied = np.flatnonzero(busy)
    assert frames == 200 and len(occupied) == 200
    # 5 ms samples in 2 ms cycles: cycles 0, 2, 5, 7, 10, ... (2 of every 5)
    assert list(occupied[:6]) == [0, 2, 5, 7, 10, 12]


def test_heartbeats_are_staggered_one_per_cycle_at_most(codec: Codec) -> None:
    sched = schedule_from_codec(codec)
    beats = tuple(s for s in sched.streams if s.frame.name.startswith("heartbeat_"))
    assert len(beats) == 14 and len({s.phase_ns for s in beats}) == 14
    busy, _, frames = cycle_busy_s(Schedule("hb", FD_1M_5M, beats), CHOSEN_LOOP_RATE_HZ)
    assert frames == 140
    assert busy.max() == pytest.approx(frame_time_s(beats[0].frame, FD_1M_5M))


def test_classic_options_cannot_reach_500_hz(codec: Codec) -> None:
    options = design_options(codec)
    classic = [o for o in options if o.timing.data_bitrate_bps == o.timing.nominal_bitrate_bps]
    assert len(classic) == 2
    for option in classic:
        assert evaluate(option, 500).peak_pct > 100
        assert max_loop_rate_hz(option) < 250


def test_readme_table_is_the_computed_one(codec: Codec) -> None:
    assert comparison_markdown(codec) in README.read_text(encoding="utf-8"), (
        "controller_loop/can/README.md table is stale: paste busload.comparison_markdown()"
    )
