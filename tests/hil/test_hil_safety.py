"""Lock-step HIL: drive watchdogs, the controller's safe state (IMU stops, e-stop frame, lost
heartbeat), malformed frames counted and ignored, and the rig's clean shutdown."""

from __future__ import annotations

import numpy as np
import pytest
from hil_missions import ProfileMission
from hil_probe import Probe

from controller_loop.can.codec import MalformedReason, load_codec
from controller_loop.can.nodes import ARM_NODES, WHEEL_NODES, EmcyCode, Node
from controller_loop.hil import HilRig

MS = 1_000_000
SETPOINT_IDS = (0x181, 0x281)
IMU_ID = 0x1B0
DRIVING = ((0.0, 0.3, 0.0),)  # drive straight at 0.3 m/s from the start


def test_drive_watchdog_fires_when_setpoints_stop(make_plant) -> None:  # type: ignore[no-untyped-def]
    with make_plant() as plant:
        probe = Probe(plant, every=1)
        with HilRig(plant, mission=ProfileMission(DRIVING), on_tick=probe) as rig:
            rig.run_cycles(500)  # 1 s driving
            t_block = plant.time_ns
            rig.block(*SETPOINT_IDS)
            rig.run_cycles(300)
            c, net = rig.controller, rig.network
            trips = [d.watchdog_trips for d in (*net.wheels.drives, *net.arm.drives)]
            emcy = [e for e in c.safe_events if e.kind == "emcy"]
            held = net.arm.holding
            last_setpoint = net.arm.drives[0].last_setpoint_ns
    assert trips == [1] * 10
    assert emcy and f"0x{int(EmcyCode.RPDO_TIMEOUT):04X}" in emcy[0].reason
    # setpoints go out on change and at least every 10 ms: the drive's last one came at most
    # 10 ms before the block; the trip at > 50 ms after it, EMCY read at the next tick
    assert last_setpoint is not None and t_block - 10 * MS <= last_setpoint < t_block
    assert 50 * MS < emcy[0].stamp_ns - last_setpoint <= 54 * MS
    assert c.safe_state == emcy[0].reason
    t, v, _, q = probe.arrays()
    assert v[t < t_block * 1e-9].max() > 0.25
    assert abs(v[-1]) < 0.01  # the wheel drives ramped to a stop on their own
    assert held
    after = t > (t_block + 60 * MS) * 1e-9
    assert np.abs(q[after] - q[after][0]).max() < 2e-3  # the arm holds its position


def test_safe_state_when_imu_frames_stop(make_plant) -> None:  # type: ignore[no-untyped-def]
    with make_plant() as plant:
        probe = Probe(plant, every=1)
        with HilRig(plant, mission=ProfileMission(DRIVING), on_tick=probe) as rig:
            rig.run_cycles(600)
            t_block = plant.time_ns
            rig.block(IMU_ID)
            rig.run_cycles(400)
            c = rig.controller
            emcy = rig.network.emcy_sent
    assert c.safe_state == "no IMU data"
    t_safe = c.safe_events[0].stamp_ns
    # the last IMU frame (200 Hz) arrived at most 5 ms before the block; 50 ms limit
    assert 45 * MS < t_safe - t_block <= 56 * MS
    t, v, _, _ = probe.arrays()
    assert v[(t > 0.8) & (t < t_block * 1e-9)].min() > 0.28
    assert abs(v[-1]) < 0.01  # zero velocity commanded (base controller stop ramp)
    assert emcy == 0  # the controller kept commanding: no drive timed out


@pytest.mark.parametrize(
    ("kind", "node", "after_ms"),
    [
        # arm drives answer every SYNC: the last answer came with the SYNC of the cycle before
        # the block, the 20 ms limit passes 18-24 ms after it
        ("arm_feedback", Node.ARM_J4, (18, 24)),
        # wheel drives answer every 5th SYNC (10 ms): the last answer came at most 10 ms before
        # the block, the 50 ms limit passes 40-54 ms after it
        ("wheel_feedback", Node.WHEEL_RL, (40, 54)),
    ],
)
def test_safe_state_when_one_drive_stops_reporting(
    make_plant, kind: str, node: Node, after_ms: tuple[int, int]
) -> None:  # type: ignore[no-untyped-def]
    """One drive's feedback TPDO blocked: the stale-feedback check names it."""
    feedback = load_codec().info(kind, node).frame_id
    with make_plant() as plant, HilRig(plant, mission=ProfileMission(DRIVING)) as rig:
        rig.run_cycles(500)
        assert rig.controller.safe_state is None
        t_block = plant.time_ns
        rig.block(feedback)
        rig.run_cycles(100)
        c = rig.controller
    assert c.safe_state == f"no feedback from {node.dbc_name}"
    lo, hi = after_ms
    assert lo * MS < c.safe_events[0].stamp_ns - t_block <= hi * MS


def test_safe_state_on_an_estop_frame(make_plant) -> None:  # type: ignore[no-untyped-def]
    codec = load_codec()
    with make_plant() as plant:
        probe = Probe(plant, every=1)
        with HilRig(plant, mission=ProfileMission(DRIVING), on_tick=probe) as rig:
            operator = rig.open_extra_bus()
            rig.run_cycles(500)
            t_estop = plant.time_ns
            operator.send(codec.encode("estop", engaged=1, source_node=0, reason=1,
                                       stamp_ns=t_estop))  # fmt: skip
            rig.run_cycles(300)
            c = rig.controller
            arm_cmd = c.last_arm_command
    assert c.safe_state == "e-stop engaged by node 0 (operator)"
    assert c.safe_events[0].stamp_ns - t_estop <= 2 * MS
    _, v, _, _ = probe.arrays()
    assert abs(v[-1]) < 0.01
    assert arm_cmd is not None and int(arm_cmd.mode) == 1  # arm held in position mode


def test_lost_heartbeat_means_safe_state(make_plant) -> None:  # type: ignore[no-untyped-def]
    with make_plant() as plant, HilRig(plant, mission=ProfileMission()) as rig:
        rig.run_cycles(100)
        rig.block(0x700 + int(Node.TOOL))
        rig.run_cycles(400)  # 800 ms > 500 ms heartbeat timeout
        c = rig.controller
    assert c.safe_state == "heartbeat of tool lost"


def test_malformed_frames_are_counted_and_ignored(make_plant) -> None:  # type: ignore[no-untyped-def]
    import can

    codec = load_codec()
    fb = codec.encode("feedback_wheel_fl", position_ticks=0, velocity_rad_s=0.0, current_A=0.0,
                      status_word=0, seq=0)  # fmt: skip
    imu_message = codec.database.get_message_by_name("imu_data")
    imu_values = {s.name: 0.0 for s in imu_message.signals}
    imu_values["angular_rate_z_rad_s"] = 8.3  # the raw field holds it, the DBC range is +-8
    bad_imu = imu_message.encode(imu_values, strict=False)
    arm_sp = codec.encode_signals(
        "arm_setpoints", None, {"mode": 3, **{f"j{i}_torque_Nm": 0.0 for i in range(1, 7)}}
    )

    def frame(arbitration_id: int, data: bytes, fd: bool = True) -> can.Message:
        return can.Message(arbitration_id=arbitration_id, data=data, is_fd=fd,
                           is_extended_id=False, check=False)  # fmt: skip

    to_controller = [
        frame(fb.arbitration_id, bytes(fb.data)[:8]),  # wrong DLC
        frame(0x5A5, b"\x00\x01"),  # unknown id
        frame(IMU_ID, bad_imu),  # out of range
    ]
    to_devices = [frame(0x281, bytes(arm_sp.data)[:24])]  # wrong DLC for the drives
    with make_plant() as plant:
        probe = Probe(plant, every=1)
        with HilRig(plant, mission=ProfileMission(DRIVING), on_tick=probe) as rig:
            intruder = rig.open_extra_bus()
            for _ in range(10):
                rig.run_cycles(50)
                for f in to_controller + to_devices:
                    intruder.send(f)
            rig.run_cycles(100)
            c, net = rig.controller, rig.network
            stats = rig.can_stats()
    # every frame reaches both sides: each side counts all 40 (its own kind and the others)
    assert c.malformed == {
        MalformedReason.WRONG_DLC: 20,
        MalformedReason.UNKNOWN_ID: 10,
        MalformedReason.OUT_OF_RANGE: 10,
    }
    assert net.malformed == c.malformed
    assert stats.malformed == 80
    assert c.safe_state is None  # ignored: the loop kept going
    assert abs(c.yaw_rate_rad_s) < 0.05  # the out-of-range gyro value was not used
    t, v, _, _ = probe.arrays()
    assert v[t > 1.0].min() > 0.28


def test_nodes_all_started_and_every_drive_reports(make_plant) -> None:  # type: ignore[no-untyped-def]
    with make_plant() as plant, HilRig(plant, mission=ProfileMission()) as rig:
        rig.run(0.2)
        c = rig.controller
        started = c.started_ns
        states = {n: c.node_state(n) for n in (*WHEEL_NODES, *ARM_NODES)}
        ready = c.ready
    assert started == 2 * MS  # boot-ups heard at the second tick, NMT start sent then
    assert ready
    assert all(s is not None and int(s) == 5 for s in states.values())  # operational
