"""Virtual CAN buses with an open-bus registry, and CAN traffic logs python-can reads back.

Every bus opened here is registered until it is shut down, so tests can assert that nothing
is left open (``open_bus_count() == 0``). Buses are python-can ``virtual`` buses on a named
channel: all buses of one channel in the process see each other's frames, never their own.
Timestamps are preserved by default so lock-step runs carry simulated time on every frame.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from types import TracebackType
from typing import Any

import can
from can.interfaces.virtual import VirtualBus

from controller_loop.errors import CanProtocolError

log = logging.getLogger(__name__)

_lock = threading.Lock()
_open: set[TrackedVirtualBus] = set()

LOG_SUFFIXES = (".blf", ".asc", ".log")


class TrackedVirtualBus(VirtualBus):
    """python-can ``VirtualBus`` registered in this module until :meth:`shutdown`."""

    def __init__(self, channel: str, **kwargs: Any) -> None:
        super().__init__(channel=channel, **kwargs)
        with _lock:
            _open.add(self)

    def shutdown(self) -> None:
        try:
            super().shutdown()
        finally:
            with _lock:
                _open.discard(self)


def open_virtual_bus(
    channel: str,
    *,
    fd: bool = True,
    preserve_timestamps: bool = True,
    rx_queue_size: int = 0,
) -> TrackedVirtualBus:
    """A virtual bus on ``channel`` (own frames not received). Use it as a context manager."""
    protocol = can.CanProtocol.CAN_FD if fd else can.CanProtocol.CAN_20
    return TrackedVirtualBus(
        channel,
        receive_own_messages=False,
        preserve_timestamps=preserve_timestamps,
        rx_queue_size=rx_queue_size,
        protocol=protocol,
    )


@contextmanager
def virtual_buses(channel: str, count: int, **kwargs: Any) -> Iterator[list[TrackedVirtualBus]]:
    """``count`` buses on one channel, all shut down on exit (also on error)."""
    with ExitStack() as stack:
        buses = [stack.enter_context(open_virtual_bus(channel, **kwargs)) for _ in range(count)]
        yield buses


def open_bus_count() -> int:
    """Number of buses opened here and not yet shut down."""
    with _lock:
        return len(_open)


def open_bus_channels() -> list[str]:
    """Channels of the buses still open (for error messages)."""
    with _lock:
        return sorted(str(b.channel_id) for b in _open)


def shutdown_all() -> int:
    """Shut down every registered bus; returns how many were open."""
    with _lock:
        buses = list(_open)
    for bus in buses:
        bus.shutdown()
    return len(buses)


def drain(bus: can.BusABC, max_frames: int | None = None) -> list[can.Message]:
    """Every frame already waiting on ``bus`` (non-blocking), oldest first."""
    frames: list[can.Message] = []
    while max_frames is None or len(frames) < max_frames:
        msg = bus.recv(timeout=0.0)
        if msg is None:
            break
        frames.append(msg)
    return frames


class CanLogWriter:
    """Writes frames to a python-can log (``.blf``, ``.asc`` or ``.log``) via ``can.Logger``.

    Frames are written with their own timestamps (simulated time in lock-step runs). ``.blf``
    and ``.log`` files are byte-identical for identical frames; ``.asc`` has a wall-clock
    date line in its header. The file is written under a temporary name beside ``path`` and
    renamed when closed complete; an interrupted run leaves no log that looks complete.
    """

    def __init__(self, path: Path) -> None:
        if path.suffix not in LOG_SUFFIXES:
            raise CanProtocolError(f"{path}: CAN log must end in one of {LOG_SUFFIXES}")
        self._tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
        try:
            self._writer = can.Logger(self._tmp)
        except OSError as err:
            raise CanProtocolError(f"{path}: cannot open CAN log: {err.strerror}") from err
        self.path = path
        self.frames_written = 0
        self._closed = False

    def write(self, msg: can.Message) -> None:
        self._writer.on_message_received(msg)
        self.frames_written += 1

    def close(self, complete: bool = True) -> None:
        """Finish the file: renamed to ``path`` when ``complete``, else removed."""
        if not self._closed:
            self._closed = True
            self._writer.stop()
            if complete:
                self._tmp.replace(self.path)
                log.debug("wrote %d frames to %s", self.frames_written, self.path)
            else:
                self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> CanLogWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close(complete=exc_type is None)


def read_can_log(path: Path) -> Iterator[can.Message]:
    """Frames of a python-can log file, in file order (``can.LogReader``)."""
    if not path.exists():
        raise CanProtocolError(f"{path}: CAN log not found")
    with can.LogReader(path) as reader:
        yield from reader
