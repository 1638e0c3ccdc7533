"""Generate ``waco.dbc`` from the node table and the frame layouts below.

The DBC is the runtime description (the codec loads only the DBC); this module is how it is
written, so that 14 heartbeats, 14 EMCYs and 10 feedback frames stay identical and the
setpoint ranges stay equal to the URDF limits. A test checks that the committed file equals
``render_dbc()``. Regenerate with ``python -m controller_loop.can.dbcgen``.

Layouts are little-endian (CANopen), signals packed from bit 0 in the order listed. Every
frame is CAN FD with bit-rate switch (1 Mbit/s arbitration, 5 Mbit/s data; see README.md).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from controller_loop.can.nodes import (
    ALL_NODES,
    ARM_NODES,
    DEVICE_NODES,
    HEARTBEAT_PERIOD_NS,
    SYNC_COUNTER_OVERFLOW,
    URDF_JOINT,
    WHEEL_NODES,
    WHEEL_TICKS_PER_REV,
    ArmMode,
    CobFunction,
    EstopReason,
    HeartbeatState,
    NmtCommandSpecifier,
    Node,
    cob_id,
)

DBC_PATH = Path(__file__).with_name("waco.dbc")
URDF_PATH = Path(__file__).resolve().parents[2] / "waco_tools" / "robot" / "waco.urdf"

NOMINAL_BITRATE = 1_000_000
DATA_BITRATE = 5_000_000
LOOP_CYCLE_MS = 2
# the wheel drives answer every WHEEL_FEEDBACK_SYNC_MULTIPLE-th SYNC (CANopen TPDO
# transmission type 5: 100 Hz, the rate of the wheel odometry and /joint_states; the arm
# drives, whose torque loop closes in the controller, answer every SYNC)
WHEEL_FEEDBACK_SYNC_MULTIPLE = 5
# setpoint frames go out when a setpoint changes and at least this often (the CANopen event
# timer of an event-driven PDO); the drives' setpoint watchdog is 50 ms
SETPOINT_REFRESH_MS = 10
IMU_CYCLE_MS = 5
LASER_CYCLE_MS = 50
TOOL_CYCLE_MS = 10
CONTINUOUS_JOINT_LIMIT_RAD = 200.0
"""Position range carried for continuous joints (multi-turn; int32 at 1e-7 rad holds 214 rad)."""


@dataclass(frozen=True)
class SignalSpec:
    """One DBC signal: raw integer of ``length`` bits, physical = raw * scale + offset."""

    name: str
    length: int
    minimum: float
    maximum: float
    scale: float = 1.0
    signed: bool = False
    unit: str = ""
    comment: str = ""
    choices: dict[int, str] | None = None
    multiplexer: bool = False
    mux_id: int | None = None
    start: int | None = None


@dataclass(frozen=True)
class MessageSpec:
    """One DBC message (frame)."""

    name: str
    frame_id: int
    length: int
    sender: Node | None
    receivers: tuple[Node, ...]
    kind: str
    comment: str
    signals: tuple[SignalSpec, ...]
    cycle_ms: int = 0
    on_change: bool = False  # sent on change, at least every cycle_ms (else: every cycle_ms)


@dataclass(frozen=True)
class JointLimits:
    """URDF limits of one joint (rad, rad/s, N·m); position None for continuous joints."""

    lower: float | None
    upper: float | None
    velocity: float
    effort: float


def read_urdf_limits(path: Path = URDF_PATH) -> dict[str, JointLimits]:
    """Joint limits by joint name from the robot URDF."""
    root = ET.parse(path).getroot()
    limits: dict[str, JointLimits] = {}
    for joint in root.iter("joint"):
        lim = joint.find("limit")
        if lim is None:
            continue
        lower = lim.get("lower")
        upper = lim.get("upper")
        limits[str(joint.get("name"))] = JointLimits(
            lower=None if lower is None or joint.get("type") == "continuous" else float(lower),
            upper=None if upper is None or joint.get("type") == "continuous" else float(upper),
            velocity=float(lim.get("velocity", "nan")),
            effort=float(lim.get("effort", "nan")),
        )
    return limits


def _res(scale: float, unit: str) -> str:
    return f"resolution {scale:g} {unit}".rstrip()


def _emcy(node: Node) -> MessageSpec:
    receivers = DEVICE_NODES if node is Node.CONTROLLER else (Node.CONTROLLER,)
    return MessageSpec(
        name=f"emcy_{node.dbc_name}",
        frame_id=cob_id(CobFunction.EMCY, node),
        length=8,
        sender=node,
        receivers=receivers,
        kind="emcy",
        comment=f"EMCY of {node.dbc_name} (classic CiA 301 layout); error_code 0 = error reset",
        signals=(
            SignalSpec("error_code", 16, 0, 0xFFFF, comment="CiA 301/402 code, see EmcyCode"),
            SignalSpec("error_register", 8, 0, 0xFF, comment="object 0x1001 bits"),
            SignalSpec("vendor_data", 40, 0, 2**40 - 1, comment="manufacturer-specific bytes"),
        ),
    )


def _heartbeat(node: Node) -> MessageSpec:
    receivers = DEVICE_NODES if node is Node.CONTROLLER else (Node.CONTROLLER,)
    return MessageSpec(
        name=f"heartbeat_{node.dbc_name}",
        frame_id=cob_id(CobFunction.HEARTBEAT, node),
        length=1,
        sender=node,
        receivers=receivers,
        kind="heartbeat",
        comment=f"heartbeat of {node.dbc_name}; state 0 is the boot-up message",
        cycle_ms=HEARTBEAT_PERIOD_NS // 1_000_000,
        signals=(
            SignalSpec(
                "state",
                8,
                0,
                127,
                comment="NMT state",
                choices={int(s): s.name.lower() for s in HeartbeatState},
            ),
        ),
    )


def _wheel_feedback(node: Node) -> MessageSpec:
    return MessageSpec(
        name=f"feedback_{node.dbc_name}",
        frame_id=cob_id(CobFunction.TPDO1, node),
        length=12,
        sender=node,
        receivers=(Node.CONTROLLER,),
        kind="wheel_feedback",
        comment=f"TPDO1 of {node.dbc_name} ({URDF_JOINT[node]}), sent on every "
        f"{WHEEL_FEEDBACK_SYNC_MULTIPLE}th SYNC (counter a multiple of "
        f"{WHEEL_FEEDBACK_SYNC_MULTIPLE})",
        cycle_ms=WHEEL_FEEDBACK_SYNC_MULTIPLE * LOOP_CYCLE_MS,
        signals=(
            SignalSpec(
                "position_ticks",
                32,
                -(2**31),
                2**31 - 1,
                signed=True,
                unit="tick",
                comment=f"encoder count, wraps; nominal {WHEEL_TICKS_PER_REV} ticks/rev",
            ),
            SignalSpec(
                "velocity_rad_s",
                24,
                -80.0,
                80.0,
                scale=1e-5,
                signed=True,
                unit="rad/s",
                comment="wheel velocity, " + _res(1e-5, "rad/s"),
            ),
            SignalSpec(
                "current_A",
                16,
                -30.0,
                30.0,
                scale=1e-3,
                signed=True,
                unit="A",
                comment="motor current, " + _res(1e-3, "A"),
            ),
            SignalSpec("status_word", 16, 0, 0xFFFF, comment="CiA 402 bits, see DriveStatus"),
            SignalSpec("seq", 8, 0, 255, comment="feedback counter, +1 per frame, wraps"),
        ),
    )


def _arm_feedback(node: Node) -> MessageSpec:
    return MessageSpec(
        name=f"feedback_{node.dbc_name}",
        frame_id=cob_id(CobFunction.TPDO1, node),
        length=12,
        sender=node,
        receivers=(Node.CONTROLLER,),
        kind="arm_feedback",
        comment=f"TPDO1 of {node.dbc_name} ({URDF_JOINT[node]}), sent on every SYNC",
        cycle_ms=LOOP_CYCLE_MS,
        signals=(
            SignalSpec(
                "position_rad",
                32,
                -CONTINUOUS_JOINT_LIMIT_RAD,
                CONTINUOUS_JOINT_LIMIT_RAD,
                scale=1e-7,
                signed=True,
                unit="rad",
                comment="joint position (multi-turn), " + _res(1e-7, "rad"),
            ),
            SignalSpec(
                "velocity_rad_s",
                20,
                -5.0,
                5.0,
                scale=1e-5,
                signed=True,
                unit="rad/s",
                comment="joint velocity, " + _res(1e-5, "rad/s"),
            ),
            SignalSpec(
                "torque_Nm",
                20,
                -50.0,
                50.0,
                scale=1e-4,
                signed=True,
                unit="N.m",
                comment="joint torque, " + _res(1e-4, "N.m"),
            ),
            SignalSpec("status_word", 16, 0, 0xFFFF, comment="CiA 402 bits, see DriveStatus"),
            SignalSpec("seq", 8, 0, 255, comment="feedback counter, +1 per frame, wraps"),
        ),
    )


def _arm_setpoints(limits: dict[str, JointLimits]) -> MessageSpec:
    signals: list[SignalSpec] = [
        SignalSpec(
            "mode",
            8,
            1,
            3,
            multiplexer=True,
            comment="arm mode for all six joints; selects which setpoints follow",
            choices={int(m): m.name.lower() for m in ArmMode},
        )
    ]
    per_mode = (
        (ArmMode.POSITION, "position_rad", 1e-7, "rad"),
        (ArmMode.VELOCITY, "velocity_rad_s", 1e-7, "rad/s"),
        (ArmMode.TORQUE, "torque_Nm", 1e-5, "N.m"),
    )
    for mode, suffix, scale, unit in per_mode:
        for i, node in enumerate(ARM_NODES, start=1):
            lim = limits[URDF_JOINT[node]]
            if mode is ArmMode.POSITION:
                lo = -CONTINUOUS_JOINT_LIMIT_RAD if lim.lower is None else lim.lower
                hi = CONTINUOUS_JOINT_LIMIT_RAD if lim.upper is None else lim.upper
            elif mode is ArmMode.VELOCITY:
                lo, hi = -lim.velocity, lim.velocity
            else:
                lo, hi = -lim.effort, lim.effort
            signals.append(
                SignalSpec(
                    f"j{i}_{suffix}",
                    32,
                    lo,
                    hi,
                    scale=scale,
                    signed=True,
                    unit=unit,
                    mux_id=int(mode),
                    start=8 + 32 * (i - 1),
                    comment=f"{URDF_JOINT[node]} setpoint, URDF limits, {_res(scale, unit)}",
                )
            )
    return MessageSpec(
        name="arm_setpoints",
        frame_id=cob_id(CobFunction.TPDO2, Node.CONTROLLER),
        length=32,
        sender=Node.CONTROLLER,
        receivers=ARM_NODES,
        kind="arm_setpoints",
        comment=(
            "controller TPDO2, mapped as RPDO by all six arm drives; one mode for the arm; "
            f"sent when it changes, at least every {SETPOINT_REFRESH_MS} ms"
        ),
        cycle_ms=SETPOINT_REFRESH_MS,
        on_change=True,
        signals=tuple(signals),
    )


def _wheel_setpoints(limits: dict[str, JointLimits]) -> MessageSpec:
    signals = []
    for node in WHEEL_NODES:
        vmax = limits[URDF_JOINT[node]].velocity
        signals.append(
            SignalSpec(
                f"{node.dbc_name}_velocity_rad_s",
                24,
                -vmax,
                vmax,
                scale=1e-5,
                signed=True,
                unit="rad/s",
                comment=f"{URDF_JOINT[node]} velocity setpoint, URDF limit, {_res(1e-5, 'rad/s')}",
            )
        )
    return MessageSpec(
        name="wheel_setpoints",
        frame_id=cob_id(CobFunction.TPDO1, Node.CONTROLLER),
        length=12,
        sender=Node.CONTROLLER,
        receivers=WHEEL_NODES,
        kind="wheel_setpoints",
        comment=(
            "controller TPDO1, mapped as RPDO by all four wheel drives; "
            f"sent when it changes, at least every {SETPOINT_REFRESH_MS} ms"
        ),
        cycle_ms=SETPOINT_REFRESH_MS,
        on_change=True,
        signals=tuple(signals),
    )


def _broadcasts() -> list[MessageSpec]:
    everyone = DEVICE_NODES
    return [
        MessageSpec(
            name="nmt",
            frame_id=cob_id(CobFunction.NMT),
            length=2,
            sender=Node.CONTROLLER,
            receivers=everyone,
            kind="nmt",
            comment="NMT command from the controller (NMT master)",
            signals=(
                SignalSpec(
                    "command",
                    8,
                    1,
                    0x82,
                    comment="command specifier",
                    choices={int(c): c.name.lower() for c in NmtCommandSpecifier},
                ),
                SignalSpec("node_id", 8, 0, 127, comment="addressed node, 0 = all nodes"),
            ),
        ),
        MessageSpec(
            name="estop",
            frame_id=cob_id(CobFunction.GFC),
            length=2,
            sender=None,
            receivers=ALL_NODES,
            kind="estop",
            comment="emergency stop (CiA 301 GFC COB-ID); any node or the operator may send it",
            signals=(
                SignalSpec("engaged", 1, 0, 1, comment="1 = stop now, 0 = release"),
                SignalSpec("source_node", 7, 0, 127, comment="node id of the sender, 0 = operator"),
                SignalSpec(
                    "reason",
                    8,
                    1,
                    len(EstopReason),
                    choices={int(r): r.name.lower() for r in EstopReason},
                ),
            ),
        ),
        MessageSpec(
            name="sync",
            frame_id=cob_id(CobFunction.SYNC),
            length=1,
            sender=Node.CONTROLLER,
            receivers=everyone,
            kind="sync",
            comment="SYNC, starts every control cycle; drives answer with their TPDO1",
            cycle_ms=LOOP_CYCLE_MS,
            signals=(
                SignalSpec(
                    "counter", 8, 1, SYNC_COUNTER_OVERFLOW, comment="SYNC counter 1..240, wraps"
                ),
            ),
        ),
    ]


def _sensors() -> list[MessageSpec]:
    return [
        MessageSpec(
            name="laser_request",
            frame_id=cob_id(CobFunction.RPDO1, Node.LASER_HEAD),
            length=2,
            sender=Node.CONTROLLER,
            receivers=(Node.LASER_HEAD,),
            kind="laser_request",
            comment="RPDO1 of the laser head: single measurement or 20 Hz streaming",
            signals=(
                SignalSpec(
                    "mode",
                    2,
                    0,
                    2,
                    choices={0: "idle", 1: "single", 2: "continuous"},
                    comment="single = one measurement per received frame",
                ),
                SignalSpec("request_id", 8, 0, 255, start=8, comment="echoed in laser_ranges"),
            ),
        ),
        MessageSpec(
            name="imu_data",
            frame_id=cob_id(CobFunction.TPDO1, Node.IMU),
            length=20,
            sender=Node.IMU,
            receivers=(Node.CONTROLLER,),
            kind="imu",
            comment="TPDO1 of the IMU, 200 Hz on its own sample clock; vectors in imu_link",
            cycle_ms=IMU_CYCLE_MS,
            signals=tuple(
                [
                    SignalSpec(
                        f"angular_rate_{a}_rad_s",
                        24,
                        -8.0,
                        8.0,
                        scale=1e-6,
                        signed=True,
                        unit="rad/s",
                        comment=f"gyro {a} in imu_link, {_res(1e-6, 'rad/s')}",
                    )
                    for a in "xyz"
                ]
                + [
                    SignalSpec(
                        f"specific_force_{a}_m_s2",
                        24,
                        -200.0,
                        200.0,
                        scale=5e-5,
                        signed=True,
                        unit="m/s^2",
                        comment=f"accelerometer {a} in imu_link, {_res(5e-5, 'm/s^2')}",
                    )
                    for a in "xyz"
                ]
                + [SignalSpec("sample_counter", 16, 0, 0xFFFF, comment="+1 per sample, wraps")]
            ),
        ),
        MessageSpec(
            name="laser_ranges",
            frame_id=cob_id(CobFunction.TPDO1, Node.LASER_HEAD),
            length=12,
            sender=Node.LASER_HEAD,
            receivers=(Node.CONTROLLER,),
            kind="laser",
            comment="TPDO1 of the laser head: three ranges along +x of laser_0/1/2",
            cycle_ms=LASER_CYCLE_MS,
            signals=tuple(
                [
                    SignalSpec(
                        f"range_{i}_m",
                        22,
                        0.0,
                        30.0,
                        scale=1e-5,
                        unit="m",
                        comment=f"laser_{i} range, 0 when no return, {_res(1e-5, 'm')}",
                    )
                    for i in range(3)
                ]
                + [SignalSpec(f"no_return_{i}", 1, 0, 1) for i in range(3)]
                + [
                    SignalSpec("measurement_counter", 16, 0, 0xFFFF, comment="+1 per measurement"),
                    SignalSpec("request_id", 8, 0, 255, comment="request_id of the trigger"),
                ]
            ),
        ),
        MessageSpec(
            name="tool_state",
            frame_id=cob_id(CobFunction.TPDO1, Node.TOOL),
            length=4,
            sender=Node.TOOL,
            receivers=(Node.CONTROLLER,),
            kind="tool",
            comment="TPDO1 of the marker tool, 100 Hz",
            cycle_ms=TOOL_CYCLE_MS,
            signals=(
                SignalSpec("contact", 1, 0, 1, comment="1 = marker touches the wall"),
                SignalSpec(
                    "spring_compression_m",
                    16,
                    0.0,
                    0.02,
                    scale=1e-6,
                    unit="m",
                    comment="marker spring compression, " + _res(1e-6, "m"),
                ),
                SignalSpec("seq", 8, 0, 255, comment="+1 per frame, wraps"),
            ),
        ),
    ]


def message_specs(limits: dict[str, JointLimits] | None = None) -> list[MessageSpec]:
    """Every frame of the network, sorted by frame id (= arbitration priority)."""
    lim = read_urdf_limits() if limits is None else limits
    specs = [*_broadcasts(), _wheel_setpoints(lim), _arm_setpoints(lim), *_sensors()]
    specs += [_wheel_feedback(n) for n in WHEEL_NODES]
    specs += [_arm_feedback(n) for n in ARM_NODES]
    specs += [_emcy(n) for n in ALL_NODES]
    specs += [_heartbeat(n) for n in ALL_NODES]
    return sorted(specs, key=lambda m: m.frame_id)


def _num(x: float) -> str:
    if float(x).is_integer() and abs(x) < 1e15:
        return str(int(x))
    return repr(float(x))


def _layout(msg: MessageSpec) -> list[tuple[SignalSpec, int]]:
    out: list[tuple[SignalSpec, int]] = []
    bit = 0
    for sig in msg.signals:
        start = bit if sig.start is None else sig.start
        out.append((sig, start))
        if sig.mux_id is None:
            bit = start + sig.length
        if start + sig.length > 8 * msg.length:
            raise ValueError(f"{msg.name}.{sig.name} ends beyond {msg.length} bytes")
    return out


def _check_ranges(msg: MessageSpec) -> None:
    for sig in msg.signals:
        raw_lo = -(2 ** (sig.length - 1)) if sig.signed else 0
        raw_hi = 2 ** (sig.length - 1) - 1 if sig.signed else 2**sig.length - 1
        if math.floor(sig.minimum / sig.scale + 1e-9) < raw_lo or (
            math.ceil(sig.maximum / sig.scale - 1e-9) > raw_hi
        ):
            raise ValueError(f"{msg.name}.{sig.name}: [{sig.minimum}, {sig.maximum}] not raw")


def _names(nodes: Sequence[Node]) -> str:
    return ",".join(n.dbc_name for n in nodes) or "Vector__XXX"


def render_dbc(specs: list[MessageSpec] | None = None) -> str:
    """The DBC text for ``specs`` (default: the waco network)."""
    msgs = message_specs() if specs is None else specs
    lines = [
        'VERSION "waco 1"',
        "",
        "NS_ :",
        "    CM_",
        "    BA_DEF_",
        "    BA_",
        "    VAL_",
        "    BA_DEF_DEF_",
        "",
        "BS_:",
        "",
        "BU_: " + " ".join(n.dbc_name for n in ALL_NODES),
        "",
    ]
    comments = [
        'CM_ "waco robot CAN FD network: 1 Mbit/s arbitration, 5 Mbit/s data, 11-bit ids, '
        'CANopen pre-defined connection set. Generated by controller_loop/can/dbcgen.py.";'
    ]
    for node in ALL_NODES:
        joint = f", drives {URDF_JOINT[node]}" if node in URDF_JOINT else ""
        comments.append(f'CM_ BU_ {node.dbc_name} "node id 0x{int(node):02X}{joint}";')
    values: list[str] = []
    attrs: list[str] = []
    for msg in msgs:
        _check_ranges(msg)
        sender = msg.sender.dbc_name if msg.sender is not None else "Vector__XXX"
        lines.append(f"BO_ {msg.frame_id} {msg.name}: {msg.length} {sender}")
        for sig, start in _layout(msg):
            mux = " M" if sig.multiplexer else (f" m{sig.mux_id}" if sig.mux_id is not None else "")
            sign = "-" if sig.signed else "+"
            lines.append(
                f" SG_ {sig.name}{mux} : {start}|{sig.length}@1{sign} "
                f"({_num(sig.scale)},0) [{_num(sig.minimum)}|{_num(sig.maximum)}] "
                f'"{sig.unit}" {_names(msg.receivers)}'
            )
            if sig.comment:
                comments.append(f'CM_ SG_ {msg.frame_id} {sig.name} "{sig.comment}";')
            if sig.choices:
                pairs = " ".join(f'{k} "{v}"' for k, v in sorted(sig.choices.items()))
                values.append(f"VAL_ {msg.frame_id} {sig.name} {pairs} ;")
        lines.append("")
        comments.append(f'CM_ BO_ {msg.frame_id} "{msg.comment}";')
        attrs.append(f'BA_ "WacoKind" BO_ {msg.frame_id} "{msg.kind}";')
        send_type = 2 if msg.on_change else (0 if msg.cycle_ms else 1)
        attrs.append(f'BA_ "GenMsgSendType" BO_ {msg.frame_id} {send_type};')
        if msg.cycle_ms:
            attrs.append(f'BA_ "GenMsgCycleTime" BO_ {msg.frame_id} {msg.cycle_ms};')
    frame_formats = ['"StandardCAN"', '"ExtendedCAN"', *(['"reserved"'] * 12)]
    frame_formats += ['"StandardCAN_FD"', '"ExtendedCAN_FD"']
    lines += comments
    lines += [
        'BA_DEF_ "BusType" STRING ;',
        'BA_DEF_ "Baudrate" INT 0 1000000;',
        'BA_DEF_ "BaudrateCANFD" INT 0 16000000;',
        'BA_DEF_ BU_ "NodeId" INT 1 127;',
        'BA_DEF_ BO_ "VFrameFormat" ENUM ' + ",".join(frame_formats) + ";",
        'BA_DEF_ BO_ "CANFD_BRS" ENUM "0","1";',
        'BA_DEF_ BO_ "GenMsgSendType" ENUM "Cyclic","Event","OnChange";',
        'BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;',
        'BA_DEF_ BO_ "WacoKind" STRING ;',
        'BA_DEF_DEF_ "BusType" "CAN FD";',
        'BA_DEF_DEF_ "Baudrate" 1000000;',
        'BA_DEF_DEF_ "BaudrateCANFD" 5000000;',
        'BA_DEF_DEF_ "NodeId" 1;',
        'BA_DEF_DEF_ "VFrameFormat" "StandardCAN_FD";',
        'BA_DEF_DEF_ "CANFD_BRS" "1";',
        'BA_DEF_DEF_ "GenMsgSendType" "Event";',
        'BA_DEF_DEF_ "GenMsgCycleTime" 0;',
        'BA_DEF_DEF_ "WacoKind" "";',
        'BA_ "BusType" "CAN FD";',
        f'BA_ "Baudrate" {NOMINAL_BITRATE};',
        f'BA_ "BaudrateCANFD" {DATA_BITRATE};',
    ]
    lines += [f'BA_ "NodeId" BU_ {n.dbc_name} {int(n)};' for n in ALL_NODES]
    lines += attrs
    lines += values
    return "\n".join(lines) + "\n"


def main() -> None:
    """Write ``waco.dbc`` next to this module."""
    DBC_PATH.write_text(render_dbc(), encoding="utf-8")


if __name__ == "__main__":
    main()
