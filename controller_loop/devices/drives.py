"""Emulated wheel and arm joint drives (CiA 402 style) on the plant's device-level API.

Each drive is its own CAN node (NMT, heartbeat, EMCY, feedback TPDO on SYNC) and maps its
signals of the group setpoint frame (``wheel_setpoints`` / ``arm_setpoints``) as its RPDO.
The feedback TPDO is synchronous, its transmission type from the DBC (``Codec.sync_multiple``:
its cycle time over the SYNC's): the arm drives answer every SYNC, the wheel drives every 5th
(the SYNC frame's counter a multiple of 5; the counter's overflow, 240, keeps the spacing
regular across its wrap). A lost SYNC is a lost answer, as on a real bus.

Setpoint watchdog: once a drive has received a valid setpoint, more than
``setpoint_timeout_ns`` (50 ms by default) without one brings its joint to a controlled stop
and sends EMCY 0x8250 (RPDO timeout): a wheel ramps its speed to zero at
``wheel_stop_decel_rad_s2``, an arm joint holds its position. The next valid setpoint resumes
operation and sends the EMCY error reset. An engaged e-stop frame, leaving operational and a
reset stop the joint the same way.

The plant drives the six arm joints as one unit in one mode (as the Kinova API does): when any
arm drive stops, the whole arm holds its position until every drive again has a valid setpoint
in one mode.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import can
import numpy as np
from numpy.typing import NDArray

from controller_loop.can.codec import Codec, FrameKind
from controller_loop.can.nodes import (
    ARM_NODES,
    HEARTBEAT_PERIOD_NS,
    WHEEL_NODES,
    ArmMode,
    DriveStatus,
    EmcyCode,
    Node,
)
from controller_loop.devices.node import ERROR_REGISTER_COMMUNICATION, DeviceNode
from controller_loop.plant import ArmMode as PlantArmMode
from controller_loop.plant import Plant

log = logging.getLogger(__name__)

F64 = NDArray[np.float64]

STATUS_ENABLED = (
    DriveStatus.READY_TO_SWITCH_ON
    | DriveStatus.SWITCHED_ON
    | DriveStatus.OPERATION_ENABLED
    | DriveStatus.VOLTAGE_ENABLED
    | DriveStatus.QUICK_STOP  # CiA 402: bit 5 set = quick stop NOT active
    | DriveStatus.REMOTE
)
STATUS_DISABLED = DriveStatus.SWITCH_ON_DISABLED | DriveStatus.VOLTAGE_ENABLED
STATUS_QUICK_STOP = (
    DriveStatus.READY_TO_SWITCH_ON
    | DriveStatus.SWITCHED_ON
    | DriveStatus.OPERATION_ENABLED
    | DriveStatus.VOLTAGE_ENABLED
    | DriveStatus.REMOTE
)

_PLANT_MODE = {
    ArmMode.POSITION: PlantArmMode.POSITION,
    ArmMode.VELOCITY: PlantArmMode.VELOCITY,
    ArmMode.TORQUE: PlantArmMode.TORQUE,
}
_SUFFIX = {ArmMode.POSITION: "position_rad", ArmMode.VELOCITY: "velocity_rad_s",
           ArmMode.TORQUE: "torque_Nm"}  # fmt: skip

INT32 = 1 << 32
WHEEL_VELOCITY_RANGE_RAD_S = 80.0  # feedback envelopes of the DBC
ARM_VELOCITY_RANGE_RAD_S = 5.0
ARM_TORQUE_RANGE_NM = 50.0
ARM_POSITION_RANGE_RAD = 200.0


@dataclass(frozen=True)
class DriveConfig:
    """Drive firmware parameters."""

    setpoint_timeout_ns: int = 50_000_000
    wheel_stop_decel_rad_s2: float = 20.0
    heartbeat_period_ns: int = HEARTBEAT_PERIOD_NS


def _clip(x: float, lim: float) -> float:
    return -lim if x < -lim else (lim if x > lim else x)


def wrap_int32(ticks: int) -> int:
    """An accumulated encoder count as the drive's 32-bit wrapping counter."""
    return ((ticks + (1 << 31)) % INT32) - (1 << 31)


class Drive(DeviceNode):
    """Setpoint bookkeeping and watchdog of one drive."""

    def __init__(self, node: Node, codec: Codec, config: DriveConfig) -> None:
        super().__init__(node, codec, config.heartbeat_period_ns)
        self.config = config
        self.last_setpoint_ns: int | None = None
        self.watchdog_tripped = False
        self.watchdog_trips = 0
        self.estop = False
        self.seq = 0
        self.feedback_frame = codec.info(
            FrameKind.WHEEL_FEEDBACK if node in WHEEL_NODES else FrameKind.ARM_FEEDBACK, node
        ).name

    @property
    def active(self) -> bool:
        """Acting on setpoints: operational, a setpoint received, no watchdog stop or e-stop."""
        return (
            self.operational
            and self.last_setpoint_ns is not None
            and not self.watchdog_tripped
            and not self.estop
        )

    @property
    def status_word(self) -> int:
        if not self.operational:
            return int(STATUS_DISABLED)
        if self.watchdog_tripped:
            return int(STATUS_QUICK_STOP | DriveStatus.WATCHDOG_STOP | DriveStatus.WARNING)
        if self.estop:
            return int(STATUS_QUICK_STOP)
        return int(STATUS_ENABLED)

    def accept_setpoint(self, now_ns: int, tx: list[can.Message]) -> bool:
        """A valid setpoint arrived: feed the watchdog; False if the drive ignores PDOs now."""
        if not self.operational:
            return False
        self.last_setpoint_ns = now_ns
        if self.watchdog_tripped:
            self.watchdog_tripped = False
            self.emcy(EmcyCode.NO_ERROR, now_ns, tx, register=0)
            log.info("%s: setpoints back, watchdog stop cleared", self.node.dbc_name)
        return True

    def check_watchdog(self, now_ns: int, tx: list[can.Message]) -> bool:
        """Trip the watchdog if the setpoints stopped; True when it tripped now."""
        last = self.last_setpoint_ns
        if (
            last is None
            or now_ns - last <= self.config.setpoint_timeout_ns
            or self.watchdog_tripped
            or not self.operational
        ):
            return False
        self.watchdog_tripped = True
        self.watchdog_trips += 1
        self.emcy(EmcyCode.RPDO_TIMEOUT, now_ns, tx, register=ERROR_REGISTER_COMMUNICATION | 0x01)
        log.warning(
            "%s: no setpoint for %.1f ms: controlled stop, EMCY 0x%04X",
            self.node.dbc_name,
            (now_ns - last) / 1e6,
            int(EmcyCode.RPDO_TIMEOUT),
        )
        return True

    def on_reset(self) -> None:
        self.last_setpoint_ns = None
        self.watchdog_tripped = False
        self.estop = False

    def on_leave_operational(self, now_ns: int) -> None:
        self.last_setpoint_ns = None  # the watchdog re-arms with the next setpoint

    def _next_seq(self) -> int:
        s = self.seq
        self.seq = (s + 1) & 0xFF
        return s


class WheelDrive(Drive):
    """Velocity-mode wheel drive; ``command_rad_s`` is what it applies to its wheel."""

    def __init__(self, node: Node, codec: Codec, config: DriveConfig) -> None:
        super().__init__(node, codec, config)
        self.signal = f"{node.dbc_name}_velocity_rad_s"
        self.setpoint_rad_s = 0.0
        self.command_rad_s = 0.0

    def update(self, dt_s: float) -> float:
        """The speed applied this plant period: the setpoint, or a ramp to zero when stopped."""
        if self.active:
            self.command_rad_s = self.setpoint_rad_s
        else:
            step = self.config.wheel_stop_decel_rad_s2 * dt_s
            c = self.command_rad_s
            self.command_rad_s = 0.0 if abs(c) <= step else c - step * (1.0 if c > 0 else -1.0)
        return self.command_rad_s

    def feedback(self, ticks: int, velocity_rad_s: float, now_ns: int) -> can.Message:
        # the plant's device API reports no wheel motor current: sent as 0 A
        return self.codec.encode_signals(
            self.feedback_frame,
            None,
            {
                "position_ticks": wrap_int32(ticks),
                "velocity_rad_s": _clip(velocity_rad_s, WHEEL_VELOCITY_RANGE_RAD_S),
                "current_A": 0.0,
                "status_word": self.status_word,
                "seq": self._next_seq(),
            },
            stamp_ns=now_ns,
        )


class ArmDrive(Drive):
    """One arm joint drive: setpoint in the arm's current mode."""

    def __init__(self, node: Node, codec: Codec, config: DriveConfig, joint: int) -> None:
        super().__init__(node, codec, config)
        self.joint = joint  # 0..5
        self.signals = {m: f"j{joint + 1}_{_SUFFIX[m]}" for m in ArmMode}
        self.mode: ArmMode | None = None
        self.setpoint = 0.0

    def feedback(
        self, position_rad: float, velocity_rad_s: float, torque_nm: float, now_ns: int
    ) -> can.Message:
        return self.codec.encode_signals(
            self.feedback_frame,
            None,
            {
                "position_rad": _clip(position_rad, ARM_POSITION_RANGE_RAD),
                "velocity_rad_s": _clip(velocity_rad_s, ARM_VELOCITY_RANGE_RAD_S),
                "torque_Nm": _clip(torque_nm, ARM_TORQUE_RANGE_NM),
                "status_word": self.status_word,
                "seq": self._next_seq(),
            },
            stamp_ns=now_ns,
        )


class WheelDrives:
    """The four wheel drives and how their commands reach ``plant.set_wheel_velocities``."""

    def __init__(self, plant: Plant, codec: Codec, config: DriveConfig) -> None:
        self.plant = plant
        self.drives = [WheelDrive(n, codec, config) for n in WHEEL_NODES]
        self.sync_multiple = codec.sync_multiple(self.drives[0].feedback_frame)
        self._applied: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
        self._dt_s = plant.step_ns * 1e-9

    def on_setpoints(self, signals: dict[str, float], now_ns: int, tx: list[can.Message]) -> None:
        for d in self.drives:
            if d.accept_setpoint(now_ns, tx):
                d.setpoint_rad_s = float(signals[d.signal])

    def on_sync(self, counter: int, now_ns: int, tx: list[can.Message]) -> None:
        if counter % self.sync_multiple:
            return
        drives = [d for d in self.drives if d.operational]
        if not drives:
            return
        enc = self.plant.read_wheel_encoders()
        ticks = enc.ticks.tolist()
        vel = enc.velocity_rad_s.tolist()
        for d in drives:
            i = WHEEL_NODES.index(d.node)
            tx.append(d.feedback(ticks[i], vel[i], now_ns))

    def apply(self, now_ns: int, tx: list[can.Message]) -> None:
        """Watchdogs, then the wheel speeds of this plant period (sent to the plant on change)."""
        dt = self._dt_s
        for d in self.drives:
            d.check_watchdog(now_ns, tx)
        cmd = tuple([d.update(dt) for d in self.drives])
        if cmd != self._applied:
            self.plant.set_wheel_velocities(cmd)
            self._applied = cmd

    def set_estop(self, engaged: bool) -> None:
        for d in self.drives:
            d.estop = engaged
        self.changed = True


class ArmDrives:
    """The six arm drives and how their commands reach ``plant.set_arm_command``."""

    def __init__(self, plant: Plant, codec: Codec, config: DriveConfig) -> None:
        self.plant = plant
        self.drives = [ArmDrive(n, codec, config, k) for k, n in enumerate(ARM_NODES)]
        self.sync_multiple = codec.sync_multiple(self.drives[0].feedback_frame)
        desc = plant.description
        offsets = plant.arm_encoder_model.offsets_rad
        # the drives' software position limits in their own (encoder) frame
        self.lower_enc_rad = np.where(np.isfinite(desc.arm_lower_rad), desc.arm_lower_rad + offsets,
                                      -ARM_POSITION_RANGE_RAD)  # fmt: skip
        self.upper_enc_rad = np.where(np.isfinite(desc.arm_upper_rad), desc.arm_upper_rad + offsets,
                                      ARM_POSITION_RANGE_RAD)  # fmt: skip
        self.holding = False
        self.hold_rad: F64 | None = None
        self._dirty = False  # new setpoints to apply
        self.changed = True  # something else that can change the outcome (NMT, e-stop, trip)
        self.commands_applied = 0

    def on_setpoints(self, signals: dict[str, float], now_ns: int, tx: list[can.Message]) -> None:
        mode = ArmMode(int(signals["mode"]))
        for d in self.drives:
            if d.accept_setpoint(now_ns, tx):
                d.mode = mode
                d.setpoint = float(signals[d.signals[mode]])
                self._dirty = True

    def on_sync(self, counter: int, now_ns: int, tx: list[can.Message]) -> None:
        if counter % self.sync_multiple:
            return
        drives = [d for d in self.drives if d.operational]
        if not drives:
            return
        r = self.plant.read_arm_joints()
        q, v, tau = r.position_rad.tolist(), r.velocity_rad_s.tolist(), r.torque_nm.tolist()
        for d in drives:
            k = d.joint
            tx.append(d.feedback(q[k], v[k], tau[k], now_ns))

    def apply(self, now_ns: int, tx: list[can.Message]) -> None:
        """Watchdogs, then the arm command (hold, or the six setpoints in their one mode)."""
        drives = self.drives
        for d in drives:
            if d.check_watchdog(now_ns, tx):
                self.changed = True
        if not (self._dirty or self.changed):
            return
        self.changed = False
        modes = {d.mode for d in drives}
        if all(d.active for d in drives) and len(modes) == 1:
            self.holding = False
            if self._dirty:
                mode = drives[0].mode
                assert mode is not None
                values = np.array([d.setpoint for d in drives])
                if mode is ArmMode.POSITION:
                    values = np.clip(values, self.lower_enc_rad, self.upper_enc_rad)
                self.plant.set_arm_command(_PLANT_MODE[mode], values)
                self.commands_applied += 1
                self._dirty = False
        elif self.commands_applied and not self.holding:
            self._hold()

    def _hold(self) -> None:
        q = self.plant.read_arm_joints().position_rad
        self.hold_rad = np.clip(q, self.lower_enc_rad, self.upper_enc_rad)
        self.plant.set_arm_command(PlantArmMode.POSITION, self.hold_rad)
        self.holding = True
        self._dirty = True  # the next valid setpoint is applied even if unchanged
        log.info("arm drives: holding position")

    def set_estop(self, engaged: bool) -> None:
        for d in self.drives:
            d.estop = engaged
        self.changed = True
