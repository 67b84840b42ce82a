"""Physics: the URDF in MuJoCo holds its pose, tracks set-points, and takes pushes, freezes and payloads."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sarathi_sim.physics import Physics, read_urdf_joints, strip_meshes
from sarathi_sim.profile import PtpProfile
from sim_testing import HOME_RAD, TEST_URDF, example_robot

HAND_ZERO = (0.0,) * 7


@pytest.fixture(scope="module")
def physics():
    return Physics(TEST_URDF)


@pytest.fixture
def robot(physics):
    physics.clear_faults()
    physics.reset(HOME_RAD + HAND_ZERO)
    return physics


def test_joints_are_in_urdf_order_without_the_mimic_joint(physics):
    assert physics.joint_names == (
        "a1",
        "a2",
        "a3",
        "a4",
        "a5",
        "a6",
        "sdh_knuckle",
        "sdh_finger1_proximal",
        "sdh_finger1_distal",
        "sdh_finger2_proximal",
        "sdh_finger2_distal",
        "sdh_thumb_proximal",
        "sdh_thumb_distal",
    )
    assert [j.name for j in physics.mimic_joints] == ["sdh_knuckle_mirror"]
    assert physics.payload_link == "flange"
    assert physics.model.opt.timestep == 0.001
    assert physics.upper[1] == pytest.approx(np.radians(45.0), abs=1e-6)


@pytest.mark.parametrize(
    "pose", [HOME_RAD + HAND_ZERO, (0.3, -0.4, 0.5, 1.0, -0.8, 0.2, 0.5, 0.3, 0.2, -0.3, 0.4, 0.1, 0.6)]
)
def test_holds_its_pose_under_gravity(robot, pose):
    robot.reset(pose)
    robot.step(1000)
    assert np.abs(robot.q - pose).max() < 1e-3
    assert np.abs(robot.qdot).max() < 1e-3
    assert np.abs(robot.torque[1]) > 1.0  # the shoulder carries the arm


def test_gravity_is_on(robot):
    loose = Physics(TEST_URDF, dataclasses.replace(robot.options, gravity_compensation=False))
    loose.reset(np.zeros(loose.dof))
    loose.step(500)
    assert np.abs(loose.q[1]) > 1e-3  # a bare PD sags


def test_tracks_a_ptp_motion_closely(robot):
    start = robot.q
    profile = PtpProfile(start[:6], robot.lower[:6], robot.upper[:6], vmax=robot.velocity_limit[:6])
    profile.set_target([0.5, -1.2, 1.2, 0.5, 1.0, 1.0], [1.0] * 6, [4.0] * 6)
    command, velocity_before = start.copy(), np.zeros(robot.dof)
    worst = 0.0
    while profile.moving:
        setpoint, velocity = profile.step(0.004)
        new = command.copy()
        new[:6] = setpoint
        v = np.zeros(robot.dof)
        v[:6] = velocity
        for k in range(1, 5):
            robot.set_command(command + (new - command) * k / 4, v, (v - velocity_before) / 0.004)
            robot.step(1)
        command, velocity_before = new, v
        worst = max(worst, float(np.abs(robot.q[:6] - setpoint).max()))
    assert worst < 3e-3
    robot.set_command(command)  # at rest: no velocity or acceleration feed-forward
    robot.step(200)
    np.testing.assert_allclose(robot.q[:6], [0.5, -1.2, 1.2, 0.5, 1.0, 1.0], atol=1e-4)


def test_mimic_joint_mirrors_the_knuckle(robot):
    target = np.array(HOME_RAD + HAND_ZERO)
    target[6] = 0.6
    robot.set_command(target)
    robot.step(1500)
    mirror = robot.data.qpos[robot.model.jnt_qposadr[robot.model.joint("sdh_knuckle_mirror").id]]
    assert robot.q[6] == pytest.approx(0.6, abs=1e-3)
    assert mirror == pytest.approx(-0.6, abs=2e-3)


def test_push_moves_the_arm_and_it_recovers(robot):
    robot.step(100)
    home = robot.q
    robot.push("link_6", [0.0, 0.0, -200.0], 0.2)
    robot.step(150)
    assert np.abs(robot.q - home).max() > 2e-3
    robot.step(1000)
    assert np.abs(robot.q - home).max() < 1e-4
    with pytest.raises(ValueError, match="no link"):
        robot.push("nowhere", [1.0, 0.0, 0.0], 0.1)


def test_frozen_joint_stays_while_the_others_move(robot):
    robot.step(50)
    held = robot.q[0]
    robot.freeze("a1")
    target = np.array(HOME_RAD + HAND_ZERO) + 0.2
    robot.set_command(target)
    robot.step(1000)
    assert robot.q[0] == pytest.approx(held, abs=1e-4)
    assert robot.q[1] == pytest.approx(target[1], abs=1e-3)
    assert robot.frozen == ("a1",)
    robot.freeze("a1", False)
    robot.step(1000)
    assert robot.q[0] == pytest.approx(target[0], abs=1e-3)


def test_payload_adds_its_gravity_torque(robot):
    robot.step(200)
    bare = robot.torque
    robot.attach_payload(2.0, (0.0, 0.0, 0.0))
    robot.step(300)
    loaded = robot.torque
    assert np.abs(robot.q - np.array(HOME_RAD + HAND_ZERO)).max() < 1e-3
    # at home the forearm is level and A5 points the flange down: A3 carries m g 0.405 m
    assert loaded[2] - bare[2] == pytest.approx(-2.0 * 9.81 * 0.405, rel=0.01)
    robot.attach_payload(0.0)
    robot.step(300)
    np.testing.assert_allclose(robot.torque, bare, atol=1e-3)


def test_meshes_are_stripped_and_mimics_read():
    text = """<robot name="r"><link name="a"><visual><geometry><mesh filename="package://x/a.dae"/></geometry>
      </visual><collision><geometry><mesh filename="package://x/a.stl"/></geometry></collision>
      <collision><geometry><box size="1 1 1"/></geometry></collision></link><link name="b"/>
      <joint name="j" type="continuous"><parent link="a"/><child link="b"/><mimic joint="k" multiplier="-1"/>
      </joint></robot>"""
    stripped = strip_meshes(text)
    assert "mesh" not in stripped and "box" in stripped
    (joint,) = read_urdf_joints(text)
    assert joint.mimic == ("k", -1.0, 0.0) and joint.lower == -np.inf and joint.velocity == np.inf


@pytest.mark.parametrize("relative", ["ur_description/urdf/ur5_robot.urdf", "panda_description/urdf/panda.urdf"])
def test_other_robots_load_and_hold(relative):
    robot = Physics(example_robot(relative))
    pose = np.clip(np.full(robot.dof, 0.3), robot.lower, robot.upper)
    robot.reset(pose)
    robot.step(500)
    assert np.abs(robot.q - pose).max() < 1e-3


def test_the_kr5_description_holds_home_when_it_is_there():
    from sarathi_sim.simulator import default_urdf

    urdf = default_urdf()
    if not urdf.is_file():
        pytest.skip(f"{urdf} is not written yet")
    robot = Physics(urdf)
    assert robot.joint_names[:6] == ("a1", "a2", "a3", "a4", "a5", "a6") and robot.dof == 13
    pose = np.clip(np.array(HOME_RAD + HAND_ZERO), robot.lower, robot.upper)
    robot.reset(pose)
    robot.step(1000)
    assert np.abs(robot.q - pose).max() < 1e-3
