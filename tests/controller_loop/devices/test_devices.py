"""Emulated CAN devices on a real plant: NMT boot-up and heartbeats, feedback on SYNC, setpoints
reaching the plant, the 50 ms setpoint watchdog, e-stop, laser requests, malformed frames."""

from __future__ import annotations

import numpy as np
import pytest
from devices_bench import Master

from controller_loop.can.codec import Decoded, MalformedReason
from controller_loop.can.nodes import (
    ARM_NODES,
    DEVICE_NODES,
    HEARTBEAT_PERIOD_NS,
    WHEEL_NODES,
    ArmMode,
    DriveStatus,
    EmcyCode,
    HeartbeatState,
    NmtCommandSpecifier,
    heartbeat_phase_ns,
)
from controller_loop.devices import DeviceNetwork
from controller_loop.plant import ArmMode as PlantArmMode
from waco_tools.robot.kinematics import ArmKinematics

MS = 1_000_000
WHEEL_SP = {f"{n.dbc_name}_velocity_rad_s": 0.0 for n in WHEEL_NODES}


def start(net: DeviceNetwork, m: Master) -> None:
    net.step_plant()  # power-on: boot-up messages
    m.send("nmt", command=int(NmtCommandSpecifier.START), node_id=0)
    net.step_plant()
    m.collect()


def wheel_sp(v: float) -> dict[str, float]:
    return dict.fromkeys(WHEEL_SP, v)


def of_kind(frames: list[Decoded], kind: str) -> list[Decoded]:
    return [d for d in frames if d.kind == kind]


def test_boot_up_pre_operational_then_start(bench: tuple[DeviceNetwork, Master]) -> None:
    net, m = bench
    net.step_plant()
    boot = of_kind(m.collect(), "heartbeat")
    assert sorted(d.node for d in boot) == sorted(DEVICE_NODES)
    assert all(d.signals["state"] == HeartbeatState.BOOT_UP for d in boot)
    m.send("sync", counter=1)
    net.step_plant()
    assert not of_kind(m.collect(), "wheel_feedback")  # pre-operational: no PDOs
    m.send("nmt", command=int(NmtCommandSpecifier.START), node_id=0)
    m.send("sync", counter=5)
    net.step_plant()
    fb = [d for d in m.collect() if d.kind in ("wheel_feedback", "arm_feedback")]
    assert sorted(d.node for d in fb) == sorted(WHEEL_NODES + ARM_NODES)
    assert {d.signals["seq"] for d in fb} == {0}
    assert all(d.signals["status_word"] & DriveStatus.OPERATION_ENABLED for d in fb)
    m.send("sync", counter=6)
    net.step_plant()
    assert {d.signals["seq"] for d in of_kind(m.collect(), "arm_feedback")} == {1}


def test_drives_answer_the_syncs_of_their_transmission_type(
    bench: tuple[DeviceNetwork, Master],
) -> None:
    """Arm drives answer every SYNC, wheel drives the SYNCs whose counter is a multiple of 5
    (the DBC's 10 ms against the SYNC's 2 ms), also across the counter's wrap at 240."""
    net, m = bench
    start(net, m)
    counters = [*range(1, 241), *range(1, 21)]
    answered: dict[str, list[int]] = {"wheel_feedback": [], "arm_feedback": []}
    for counter in counters:
        m.send("sync", counter=counter)
        net.step_plant()
        frames = m.collect()
        for kind, seen in answered.items():
            got = of_kind(frames, kind)
            if got:
                assert len(got) == (4 if kind == "wheel_feedback" else 6)
                seen.append(counter)
    assert answered["arm_feedback"] == counters
    assert answered["wheel_feedback"] == [c for c in counters if c % 5 == 0]
    assert net.codec.sync_multiple("feedback_wheel_fl") == 5
    assert net.codec.sync_multiple("feedback_arm_j1") == 1


def test_heartbeats_on_the_staggered_grid(bench: tuple[DeviceNetwork, Master]) -> None:
    net, m = bench
    start(net, m)
    for _ in range(300):
        net.step_plant()
    beats = [d for d in of_kind(m.collect(), "heartbeat") if d.signals["state"] != 0]
    assert {d.node for d in beats} == set(DEVICE_NODES)
    for d in beats:
        assert d.signals["state"] == HeartbeatState.OPERATIONAL
        assert d.node is not None
        # sent at the first plant step at or after phase + k * period (1 ms steps)
        assert (d.stamp_ns - heartbeat_phase_ns(d.node)) % HEARTBEAT_PERIOD_NS < MS
    assert len(beats) == 3 * len(DEVICE_NODES)  # 300 ms


def test_imu_stream_at_200_hz_in_imu_link(bench: tuple[DeviceNetwork, Master]) -> None:
    net, m = bench
    start(net, m)
    for _ in range(100):
        net.step_plant()
    imu = of_kind(m.collect(), "imu")
    assert len(imu) == 20
    assert [d.signals["sample_counter"] for d in imu] == list(range(20))
    assert all(9.0 < d.signals["specific_force_z_m_s2"] < 10.6 for d in imu)  # at rest


def test_wheel_setpoints_reach_the_plant_and_the_watchdog_stops_them(
    bench: tuple[DeviceNetwork, Master],
) -> None:
    net, m = bench
    start(net, m)
    for k in range(400):
        if k % 2 == 0:
            m.send("wheel_setpoints", **wheel_sp(3.0))
        net.step_plant()
    assert np.allclose(net.plant.read_wheel_encoders().velocity_rad_s, 3.0, atol=0.05)
    t_last = max(d.last_setpoint_ns or 0 for d in net.wheels.drives)
    m.collect()
    emcy_at = None
    for _ in range(200):
        net.step_plant()
        emcy = of_kind(m.collect(), "emcy")
        if emcy and emcy_at is None:
            emcy_at = emcy[0].stamp_ns
            assert sorted(d.node for d in emcy) == sorted(WHEEL_NODES)
            assert {d.signals["error_code"] for d in emcy} == {EmcyCode.RPDO_TIMEOUT}
    assert emcy_at is not None
    assert 50 * MS < emcy_at - t_last <= 51 * MS
    # controlled stop: 3 rad/s at 20 rad/s^2 takes 150 ms; after 200 ms the wheels stand
    assert [d.command_rad_s for d in net.wheels.drives] == [0.0] * 4
    assert np.all(np.abs(net.plant.read_wheel_encoders().velocity_rad_s) < 0.05)
    m.send("sync", counter=5)
    net.step_plant()
    fb = of_kind(m.collect(), "wheel_feedback")
    assert len(fb) == 4 and all(d.signals["status_word"] & DriveStatus.WATCHDOG_STOP for d in fb)
    m.send("wheel_setpoints", **wheel_sp(1.0))  # setpoints back: error reset, resume
    net.step_plant()
    reset = of_kind(m.collect(), "emcy")
    assert len(reset) == 4 and {d.signals["error_code"] for d in reset} == {0}
    assert [d.command_rad_s for d in net.wheels.drives] == pytest.approx([1.0] * 4)


def test_wheel_stop_ramp_is_the_configured_deceleration(
    bench: tuple[DeviceNetwork, Master],
) -> None:
    net, m = bench
    start(net, m)
    m.send("wheel_setpoints", **wheel_sp(3.0))
    net.step_plant()
    for _ in range(52):
        net.step_plant()
    ramp = []
    for _ in range(20):
        net.step_plant()
        ramp.append(net.wheels.drives[0].command_rad_s)
    steps = -np.diff(ramp)
    assert np.allclose(steps, net.config.drives.wheel_stop_decel_rad_s2 * 1e-3)


def test_arm_watchdog_holds_position(bench: tuple[DeviceNetwork, Master]) -> None:
    net, m = bench
    start(net, m)
    kin = ArmKinematics()
    q0 = net.plant.read_arm_joints().position_rad
    tau = kin.gravity_torques(q0, net.plant.ground_truth_gravity_base())
    signals = {f"j{i + 1}_torque_Nm": float(t) for i, t in enumerate(tau)}
    for k in range(100):
        if k % 2 == 0:
            m.send("arm_setpoints", mode=int(ArmMode.TORQUE), **signals)
        net.step_plant()
    assert net.plant.arm_mode is PlantArmMode.TORQUE
    q_trip = None
    for _ in range(600):
        net.step_plant()
        if q_trip is None and of_kind(m.collect(), "emcy"):
            q_trip = net.plant.ground_truth_arm_joints()[0]
    assert q_trip is not None and net.arm.holding
    assert net.plant.arm_mode is PlantArmMode.POSITION
    q_end = net.plant.ground_truth_arm_joints()[0]
    assert np.max(np.abs(q_end - q_trip)) < 2e-3  # held, not dropped under gravity


def test_estop_stops_the_drives_without_watchdog_alarm(
    bench: tuple[DeviceNetwork, Master],
) -> None:
    net, m = bench
    start(net, m)
    for k in range(600):
        if k % 2 == 0:
            m.send("wheel_setpoints", **wheel_sp(3.0))
        if k == 300:
            m.send("estop", engaged=1, source_node=0, reason=1)
        net.step_plant()
    assert not of_kind(m.collect(), "emcy")
    assert np.all(np.abs(net.plant.read_wheel_encoders().velocity_rad_s) < 0.05)
    m.send("estop", engaged=0, source_node=0, reason=1)
    m.send("wheel_setpoints", **wheel_sp(3.0))
    net.step_plant()
    assert [d.command_rad_s for d in net.wheels.drives] == pytest.approx([3.0] * 4)


def test_laser_single_request_and_stream(bench: tuple[DeviceNetwork, Master]) -> None:
    net, m = bench
    start(net, m)
    m.send("laser_request", mode=1, request_id=7)
    net.step_plant()
    single = of_kind(m.collect(), "laser")
    assert len(single) == 1 and single[0].signals["request_id"] == 7
    for _ in range(200):
        net.step_plant()
    assert not of_kind(m.collect(), "laser")  # idle: no stream
    m.send("laser_request", mode=2, request_id=8)
    for _ in range(500):
        net.step_plant()
    stream = of_kind(m.collect(), "laser")
    assert len(stream) == 10  # 20 Hz for 0.5 s
    assert all(d.signals["request_id"] == 8 for d in stream)
    counters = [d.signals["measurement_counter"] for d in stream]
    assert counters == list(range(1, 11))


def test_malformed_frames_are_counted_and_ignored(
    bench: tuple[DeviceNetwork, Master],
) -> None:
    import can

    net, m = bench
    start(net, m)
    m.send("wheel_setpoints", **wheel_sp(1.0))
    net.step_plant()
    good = m.codec.encode_signals("wheel_setpoints", None, wheel_sp(2.0))
    message = m.codec.database.get_message_by_name("wheel_setpoints")
    out_of_range = dict(wheel_sp(2.0), wheel_fl_velocity_rad_s=80.0)  # URDF limit 12 rad/s
    bad_value = message.encode(out_of_range, strict=False)
    frames = [
        can.Message(
            arbitration_id=0x181,
            data=bytes(good.data)[:8],
            is_fd=True,
            is_extended_id=False,
            check=False,
        ),
        can.Message(arbitration_id=0x555, data=b"\x01\x02", is_fd=True, is_extended_id=False),
        can.Message(arbitration_id=0x181, data=bad_value, is_fd=True, is_extended_id=False),
        can.Message(
            arbitration_id=0x181,
            data=bytes(good.data),
            is_fd=False,
            is_extended_id=False,
            check=False,
        ),
    ]
    for f in frames:
        m.send_raw(f)
    net.step_plant()
    assert net.malformed == {
        MalformedReason.WRONG_DLC: 1,
        MalformedReason.UNKNOWN_ID: 1,
        MalformedReason.OUT_OF_RANGE: 1,
        MalformedReason.WRONG_FORMAT: 1,
    }
    assert [d.setpoint_rad_s for d in net.wheels.drives] == pytest.approx([1.0] * 4)  # unchanged
    m.send("wheel_setpoints", **wheel_sp(2.0))
    net.step_plant()
    assert [d.setpoint_rad_s for d in net.wheels.drives] == pytest.approx([2.0] * 4)


@pytest.mark.parametrize("command", [NmtCommandSpecifier.STOP, NmtCommandSpecifier.RESET_NODE])
def test_leaving_operational_stops_the_wheel_drive(
    bench: tuple[DeviceNetwork, Master], command: NmtCommandSpecifier
) -> None:
    net, m = bench
    start(net, m)
    node = WHEEL_NODES[1]
    m.send("wheel_setpoints", **wheel_sp(2.0))
    net.step_plant()
    m.send("nmt", command=int(command), node_id=int(node))
    for k in range(200):
        if k % 2 == 0:
            m.send("wheel_setpoints", **wheel_sp(2.0))
        net.step_plant()
    cmds = [d.command_rad_s for d in net.wheels.drives]
    assert cmds == pytest.approx([2.0, 0.0, 2.0, 2.0])
    if command is NmtCommandSpecifier.RESET_NODE:
        boot = [d for d in of_kind(m.collect(), "heartbeat") if d.signals["state"] == 0]
        assert [d.node for d in boot] == [node]
