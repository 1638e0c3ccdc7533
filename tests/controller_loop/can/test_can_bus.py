"""Virtual buses (transfer, registry, shutdown) and CAN log round trips."""

from __future__ import annotations

from pathlib import Path

import can
import pytest

from controller_loop.can.bus import (
    CanLogWriter,
    drain,
    open_bus_count,
    open_virtual_bus,
    read_can_log,
    virtual_buses,
)
from controller_loop.can.codec import Codec, Decoded, FrameKind
from controller_loop.can.nodes import ArmMode, Node
from controller_loop.errors import CanProtocolError


def _feedback(codec: Codec, k: int) -> can.Message:
    return codec.encode(
        FrameKind.ARM_FEEDBACK,
        Node.ARM_J5,
        position_rad=0.1 * k,
        velocity_rad_s=-0.01 * k,
        torque_Nm=0.5,
        status_word=0x0437,
        seq=k % 256,
        stamp_ns=2_000_000 * k,
    )


def test_frame_sent_on_one_bus_arrives_on_the_other(codec: Codec) -> None:
    with virtual_buses("transfer", 2) as (a, b), open_virtual_bus("elsewhere") as other:
        sent = _feedback(codec, 3)
        a.send(sent)
        got = b.recv(timeout=1.0)
        assert got is not None
        assert (got.arbitration_id, bytes(got.data), got.is_fd, got.bitrate_switch) == (
            sent.arbitration_id,
            bytes(sent.data),
            True,
            True,
        )
        assert got.timestamp == sent.timestamp  # simulated time preserved
        assert a.recv(timeout=0.0) is None  # own frames are not received
        assert other.recv(timeout=0.0) is None  # other channel: nothing
        out = codec.decode(got)
        assert isinstance(out, Decoded) and out.node is Node.ARM_J5
        assert out.signals["position_rad"] == pytest.approx(0.3, abs=1e-7)


def test_drain_returns_all_waiting_frames_in_order(codec: Codec) -> None:
    with virtual_buses("drain", 2) as (a, b):
        for k in range(5):
            a.send(_feedback(codec, k))
        frames = drain(b)
        assert [f.data[-1] for f in frames] == [0, 1, 2, 3, 4]  # seq is the last byte
        assert drain(b) == []
        for k in range(5):
            a.send(_feedback(codec, k))
        assert len(drain(b, max_frames=2)) == 2 and len(drain(b)) == 3


def test_registry_counts_open_buses_and_context_managers_close_them() -> None:
    assert open_bus_count() == 0
    bus = open_virtual_bus("registry")
    assert open_bus_count() == 1
    bus.shutdown()
    bus.shutdown()  # idempotent
    assert open_bus_count() == 0
    with pytest.raises(RuntimeError), virtual_buses("registry", 3):
        assert open_bus_count() == 3
        raise RuntimeError("boom")
    assert open_bus_count() == 0
    with open_virtual_bus("registry", fd=False) as classic:
        assert classic.protocol is can.CanProtocol.CAN_20
    assert open_bus_count() == 0


@pytest.mark.parametrize("suffix", [".blf", ".asc", ".log"])
def test_can_log_round_trip(codec: Codec, tmp_path: Path, suffix: str) -> None:
    path = tmp_path / f"run{suffix}"
    sent = [_feedback(codec, k) for k in range(50)]
    sent.append(codec.encode("sync", counter=17, stamp_ns=100_000_000))
    pos = {f"j{i}_position_rad": 1.0 + 0.25 * i for i in range(1, 7)}
    sent.append(codec.encode("arm_setpoints", mode=ArmMode.POSITION, stamp_ns=100_500_000, **pos))
    with CanLogWriter(path) as log:
        for msg in sent:
            log.write(msg)
    assert log.frames_written == len(sent)
    back = list(read_can_log(path))
    assert len(back) == len(sent)
    for a, b in zip(sent, back, strict=True):
        assert (b.arbitration_id, bytes(b.data), b.is_fd, b.bitrate_switch) == (
            a.arbitration_id,
            bytes(a.data),
            a.is_fd,
            a.bitrate_switch,
        )
        assert b.timestamp == pytest.approx(a.timestamp, abs=1e-6)
        da, db = codec.decode_or_raise(a), codec.decode_or_raise(b)
        assert (da.name, da.signals) == (db.name, db.signals)


def test_blf_logs_are_byte_identical_for_identical_traffic(codec: Codec, tmp_path: Path) -> None:
    blobs = []
    for run in range(2):
        path = tmp_path / f"run{run}.blf"
        with CanLogWriter(path) as log:
            for k in range(20):
                log.write(_feedback(codec, k))
        blobs.append(path.read_bytes())
    assert blobs[0] == blobs[1]


def test_log_errors_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(CanProtocolError, match=r"run\.txt"):
        CanLogWriter(tmp_path / "run.txt")
    with pytest.raises(CanProtocolError, match="not found"):
        list(read_can_log(tmp_path / "missing.blf"))


def test_an_interrupted_log_leaves_no_file(codec: Codec, tmp_path: Path) -> None:
    path = tmp_path / "run.blf"
    with pytest.raises(KeyboardInterrupt), CanLogWriter(path) as log:
        log.write(_feedback(codec, 0))
        assert not path.exists()  # written under a temporary name until complete
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []
