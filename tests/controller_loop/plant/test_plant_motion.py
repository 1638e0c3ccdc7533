"""The simulated robot moves like the real one: rests on the floor, rolls at r*omega, skids
when turning, and its arm drives (position, velocity, torque) agree with pinocchio."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from plant_fixtures import ROOM_M, box_room, scenario_at

from controller_loop.errors import PlantError
from controller_loop.plant import ArmMode, Plant
from controller_loop.plant.plant import contact_urdf
from waco_tools.geometry import R_to_rpy, wrap_angle, yaw_of
from waco_tools.model.mesh import BuildingModel
from waco_tools.robot.description import URDF_PATH, WHEEL_LINKS, load_description
from waco_tools.robot.kinematics import ArmKinematics
from waco_tools.scenario.loader import LoadedScenario
from waco_tools.scenario.schema import AsBuiltSpec, DynamicObstacle

DESC = load_description()
R_WHEEL = DESC.wheel_radius_m


@pytest.fixture(scope="module")
def kin() -> ArmKinematics:
    return ArmKinematics()


@pytest.mark.parametrize(
    ("x", "y", "yaw_deg", "floor_z"), [(0.5, 1.0, 30.0, 0.0), (-1.0, 2.0, -90.0, 0.4)]
)
def test_robot_rests_on_the_floor_at_the_start_pose(
    quick_loaded: LoadedScenario, x: float, y: float, yaw_deg: float, floor_z: float
) -> None:
    with Plant(scenario_at(quick_loaded, x, y, yaw_deg), box_room(floor_z_m=floor_z)) as p:
        assert p.time_ns == 0
        stamp, T = p.ground_truth_base_pose()
        assert stamp == 0
        assert T[2, 3] == pytest.approx(floor_z + R_WHEEL, abs=0.003)
        np.testing.assert_allclose(T[:2, 3], [x, y], atol=0.003)
        assert np.rad2deg(wrap_angle(yaw_of(T) - np.deg2rad(yaw_deg))) == pytest.approx(0, abs=0.2)
        roll, pitch, _ = R_to_rpy(T[:3, :3])
        assert abs(roll) < np.deg2rad(0.3) and abs(pitch) < np.deg2rad(0.3)
        p.run(0.3)  # at rest it stays put
        np.testing.assert_allclose(p.ground_truth_base_pose()[1][:3, 3], T[:3, 3], atol=5e-4)


def test_robot_stands_on_an_inclined_floor(quick_loaded: LoadedScenario) -> None:
    slope = 4.0
    room = box_room(floor_slope_deg=slope)
    with Plant(scenario_at(quick_loaded, 1.0, 1.0, 90.0), room) as p:
        _, T = p.ground_truth_base_pose()
        floor_z = np.tan(np.deg2rad(slope)) * (1.0 - ROOM_M[0])
        # on the slope: z along the floor normal, the base rolled sideways by the slope
        n = np.array([-np.sin(np.deg2rad(slope)), 0.0, np.cos(np.deg2rad(slope))])
        assert np.rad2deg(np.arccos(T[:3, 2] @ n)) < 0.3
        np.testing.assert_allclose(T[:3, 3], [1.0, 1.0, floor_z] + R_WHEEL * n, atol=0.004)
        p.run(0.3)  # wheels braked: it stays put instead of rolling down
        np.testing.assert_allclose(p.ground_truth_base_pose()[1][:3, 3], T[:3, 3], atol=1e-3)


def test_wheel_speed_drives_forward_at_r_omega(
    quick_loaded: LoadedScenario, room: BuildingModel
) -> None:
    w = 2.0
    yaw = np.deg2rad(30.0)
    with Plant(scenario_at(quick_loaded, -1.0, 0.0, 30.0), room) as p:
        enc0 = p.read_wheel_encoders()
        p.set_wheel_velocities([w] * 4)
        p.run(1.0)
        _, T0 = p.ground_truth_base_pose()
        p.run(0.5)
        _, T1 = p.ground_truth_base_pose()
        d = T1[:3, 3] - T0[:3, 3]
        heading = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        assert d @ heading / 0.5 == pytest.approx(R_WHEEL * w, rel=0.03)
        assert abs(np.cross(heading, d)[2]) < 0.005  # no sideways drift
        assert abs(wrap_angle(yaw_of(T1) - yaw)) < np.deg2rad(1.0)
        v, _ = p.ground_truth_base_velocity()
        assert np.linalg.norm(v) == pytest.approx(R_WHEEL * w, rel=0.03)
        enc = p.read_wheel_encoders()
        turned = enc.position_rad - enc0.position_rad
        np.testing.assert_allclose(turned, w * 1.5, rtol=0.03)
        np.testing.assert_allclose(enc.velocity_rad_s, w, rtol=0.01)
        ticks_per_rad = quick_loaded.spec.sensors.encoders.wheel_ticks_per_rev / (2 * np.pi)
        assert np.all(np.abs((enc.ticks - enc0.ticks) - turned * ticks_per_rad) <= 1)


def test_turning_in_place_skids(quick_loaded: LoadedScenario, room: BuildingModel) -> None:
    w = 2.0
    a, b = 0.5 * DESC.wheelbase_m, 0.5 * DESC.track_width_m
    v = R_WHEEL * w
    no_slip = v / b
    coulomb = v * b / (a * a + b * b)  # rigid body on four Coulomb-friction contacts
    with Plant(scenario_at(quick_loaded, 0.0, 1.0), room) as p:
        p.set_wheel_velocities([-w, w, -w, w])  # left back, right forward: counter-clockwise
        p.run(0.5)
        y0 = yaw_of(p.ground_truth_base_pose()[1])
        p.run(1.0)
        _, T = p.ground_truth_base_pose()
        rate = float(wrap_angle(yaw_of(T) - y0))
        assert 0.7 * coulomb < rate < 1.2 * coulomb
        assert rate < 0.8 * no_slip  # the wheels slip sideways
        assert np.linalg.norm(T[:2, 3] - [0.0, 1.0]) < 0.3  # it turns about a point near the base


def with_wheel_contact(loaded: LoadedScenario, wheel_contact: str) -> LoadedScenario:
    physics = loaded.spec.physics.model_copy(update={"wheel_contact": wheel_contact})
    return dataclasses.replace(loaded, spec=loaded.spec.model_copy(update={"physics": physics}))


def test_the_sphere_wheel_urdf_changes_only_the_wheel_collisions() -> None:
    assert contact_urdf(URDF_PATH, "cylinder") == str(URDF_PATH)
    path = contact_urdf(URDF_PATH, "sphere")
    assert contact_urdf(URDF_PATH, "sphere") == path  # one copy per process
    orig, new = ET.parse(URDF_PATH).getroot(), ET.parse(path).getroot()
    for link in orig.iter("link"):
        name = link.get("name")
        before = link.find("collision/geometry")
        after = new.find(f"./link[@name='{name}']/collision/geometry")
        if name in WHEEL_LINKS:
            assert before is not None and after is not None
            assert [g.tag for g in after] == ["sphere"]
            assert float(after[0].get("radius", "nan")) == pytest.approx(R_WHEEL)
        elif before is not None:
            assert after is not None
            assert ET.tostring(before) == ET.tostring(after)
    assert len(list(new.iter("joint"))) == len(list(orig.iter("joint")))


def test_sphere_and_cylinder_wheels_stand_roll_and_skid_alike(
    quick_loaded: LoadedScenario, room: BuildingModel
) -> None:
    """The two contact models: the same height, forward speed and skid-steer turn rate."""
    out = {}
    for contact in ("sphere", "cylinder"):
        with Plant(with_wheel_contact(scenario_at(quick_loaded, 0.0, 1.0), contact), room) as p:
            z = p.ground_truth_base_pose()[1][2, 3]
            p.set_wheel_velocities([2.0] * 4)
            p.run(1.0)
            x0 = p.ground_truth_base_pose()[1][0, 3]
            p.run(0.5)
            v = (p.ground_truth_base_pose()[1][0, 3] - x0) / 0.5
            p.set_wheel_velocities([-2.0, 2.0, -2.0, 2.0])
            p.run(0.5)
            y0 = yaw_of(p.ground_truth_base_pose()[1])
            p.run(1.0)
            rate = float(wrap_angle(yaw_of(p.ground_truth_base_pose()[1]) - y0))
        out[contact] = (z, v, rate)
    (z_s, v_s, w_s), (z_c, v_c, w_c) = out["sphere"], out["cylinder"]
    assert z_s == pytest.approx(z_c, abs=0.003)
    assert v_s == pytest.approx(v_c, rel=0.02)
    assert w_s == pytest.approx(w_c, rel=0.2)  # 0.62 and 0.71 rad/s


def test_arm_position_mode_reaches_its_target_at_limited_speed(
    quick_loaded: LoadedScenario, room: BuildingModel
) -> None:
    offsets = (0.01, -0.02, 0.005, 0.0, 0.03, -0.01)
    loaded = scenario_at(quick_loaded, robot={"arm_joint_offsets_rad": offsets})
    with Plant(loaded, room) as p:
        home = np.array(loaded.spec.robot.arm_home_rad)
        r0 = p.read_arm_joints()
        np.testing.assert_allclose(r0.position_rad, home, atol=2e-5)  # encoder frame
        q_true, _ = p.ground_truth_arm_joints()
        np.testing.assert_allclose(r0.position_rad - q_true, offsets, atol=2e-5)
        target = home + np.array([0.2, 0.3, -0.2, 0.4, -0.3, 0.5])
        p.set_arm_command(ArmMode.POSITION, target)
        v_max = np.zeros(6)
        for _ in range(60):
            p.run(0.02)
            v_max = np.maximum(v_max, np.abs(p.read_arm_joints().velocity_rad_s))
        np.testing.assert_allclose(p.read_arm_joints().position_rad, target, atol=1e-3)
        assert np.all(v_max <= DESC.arm_velocity_limit_rad_s * 1.02)
        assert np.all(v_max >= DESC.arm_velocity_limit_rad_s * 0.9)  # the 0.5 rad moves saturate
        with pytest.raises(PlantError, match="arm_joint_2"):
            p.set_arm_command(ArmMode.POSITION, [0.0, 0.1, 3.0, 0.0, 0.0, 0.0])


def test_arm_velocity_mode(quick_loaded: LoadedScenario, room: BuildingModel) -> None:
    with Plant(scenario_at(quick_loaded), room) as p:
        q0, _ = p.ground_truth_arm_joints()
        rate = np.array([0.4, 0.0, 0.0, -0.5, 0.0, 0.6])
        p.set_arm_command(ArmMode.VELOCITY, rate)
        p.run(0.5)
        q1, v1 = p.ground_truth_arm_joints()
        np.testing.assert_allclose(q1 - q0, 0.5 * rate, atol=0.01)
        np.testing.assert_allclose(v1, rate, atol=1e-3)
        assert p.arm_mode is ArmMode.VELOCITY


def test_holding_torques_agree_with_pinocchio_gravity(
    quick_loaded: LoadedScenario, room: BuildingModel, kin: ArmKinematics
) -> None:
    """PyBullet's position motors hold the arm with pinocchio's gravity torques (same URDF
    dynamics), and pinocchio's torques applied in torque mode keep it still."""
    with Plant(scenario_at(quick_loaded), room) as p:
        q, _ = p.ground_truth_arm_joints()
        tau = kin.gravity_torques(q, p.ground_truth_gravity_base())
        np.testing.assert_allclose(p.read_arm_joints().torque_nm, tau, rtol=1e-3, atol=2e-3)
        assert np.abs(tau[1]) > 2.0  # a real load, not a trivial pose
        p.set_arm_command(ArmMode.TORQUE, tau)
        assert p.arm_mode is ArmMode.TORQUE
        np.testing.assert_allclose(p.read_arm_joints().torque_nm, tau)
        for _ in range(5):
            p.run(0.1)
            tau = kin.gravity_torques(p.ground_truth_arm_joints()[0], p.ground_truth_gravity_base())
            p.set_arm_command(ArmMode.TORQUE, tau)
        q_hold, _ = p.ground_truth_arm_joints()
        assert np.abs(q_hold - q).max() < 2e-3
        p.set_arm_command(ArmMode.TORQUE, np.zeros(6))  # without compensation it falls
        p.run(0.2)
        assert np.abs(p.ground_truth_arm_joints()[0] - q).max() > 0.05


def test_commands_are_checked(plant: Plant) -> None:
    for bad in ([np.nan, 0, 0, 0], [0, np.inf, 0, 0], [1.0, 2.0, 3.0]):
        with pytest.raises(PlantError):
            plant.set_wheel_velocities(bad)
    with pytest.raises(PlantError, match="non-finite"):
        plant.set_arm_command(ArmMode.TORQUE, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(PlantError, match="expected 6"):
        plant.set_arm_command(ArmMode.VELOCITY, [0.0] * 5)
    with pytest.raises(PlantError, match="ArmMode"):
        plant.set_arm_command("torque", [0.0] * 6)  # type: ignore[arg-type]
    # drives saturate at the URDF limits
    plant.set_wheel_velocities([100.0] * 4)
    plant.run(1.0)  # past the wheelie of the step to full speed
    assert plant.read_wheel_encoders().velocity_rad_s == pytest.approx(
        [DESC.wheel_velocity_limit_rad_s] * 4, rel=0.02
    )


def test_scenario_obstacles_appear_on_schedule(
    quick_loaded: LoadedScenario, room: BuildingModel
) -> None:
    cart = DynamicObstacle(
        id="cart", appear_s=0.05, disappear_s=0.15, center=(2.0, 0.0, 0.4), size_m=(0.5, 0.5, 0.8)
    )
    loaded = scenario_at(quick_loaded, as_built=AsBuiltSpec(dynamic_obstacles=[cart]))
    with Plant(loaded, room) as p:
        assert p.world.obstacle_ids == ()
        p.run(0.05)
        assert p.world.obstacle_ids == ("cart",)
        p.run(0.1)
        assert p.world.obstacle_ids == ()
