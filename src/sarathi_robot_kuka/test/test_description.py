"""The KR5 sixx R850 + SDH URDF against the public robot facts (shared/reference/robot-facts.md)."""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_robot_kuka.description import (
    ACTIVE_JOINTS,
    HOME_RAD,
    JOINT_NAMES,
    PASSIVE_JOINTS,
    ROBOT_NAME,
    urdf_path,
)

ORDER = ("a1", "a2", "a3", "a4", "a5", "a6", "sdh_knuckle", "sdh_finger1_proximal", "sdh_finger1_distal",
         "sdh_finger2_proximal", "sdh_finger2_distal", "sdh_thumb_proximal", "sdh_thumb_distal")  # fmt: skip

# KUKA's limits (deg) and the conservative speeds (deg/s); the hand's from the SDH model
LIMITS_DEG = [(-170, 170), (-190, 45), (-119, 165), (-190, 190), (-120, 120), (-358, 358),
              (0, 90)] + [(-90, 90)] * 6  # fmt: skip
SPEEDS_DEG_S = [250, 250, 250, 410, 410, 660, 80] + [100] * 6

# Standard DH of the facts file: link i is Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), with
# theta_i = q_dh_i + offset_i and offset = (0, -pi/2, 0, 0, 0, 0).
DH_D = [0.335, 0.0, 0.0, -0.405, 0.0, -0.080]
DH_A = [0.075, 0.365, 0.090, 0.0, 0.0, 0.0]
DH_ALPHA = [-math.pi / 2, 0.0, math.pi / 2, -math.pi / 2, math.pi / 2, math.pi]
DH_OFFSET = np.array([0.0, -math.pi / 2, 0.0, 0.0, 0.0, 0.0])
# The mapping from URDF (= KUKA) joint values q to the DH joint values, found by searching
# signs and multiples of pi/2 against the URDF's FK: DH frame 0 is base_link and
#   q_dh = (-q1, q2 + pi/2, q3 - pi/2, q4, q5, q6)
# (so theta = (-q1, q2, q3 - pi/2, q4, q5, q6)): A1 turns the other way round z (KUKA's
# clockwise A1), the DH zero has the upper arm vertical and the forearm horizontal (KUKA
# A2 = -90, A3 = +90). The DH flange frame 6 and the URDF's flange differ by a constant
# rotation, flange = frame 6 * FLANGE_IN_DH6: z6 is the URDF flange's x (the tool axis).
# (The wrist-flipped mapping q_dh4 = q4 + pi, q_dh5 = -q5 fits as well; this is the direct one.)
DH_SIGN = np.array([-1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
DH_SHIFT = np.array([0.0, math.pi / 2, -math.pi / 2, 0.0, 0.0, 0.0])
FLANGE_IN_DH6 = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])


def dh_fk(q_dh: np.ndarray) -> np.ndarray:
    transform = np.eye(4)
    for theta, d, a, alpha in zip(q_dh + DH_OFFSET, DH_D, DH_A, DH_ALPHA):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        transform = transform @ np.array(
            [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]]
        )
    return transform


@pytest.fixture(scope="module")
def model():
    return pin.buildModelFromUrdf(str(urdf_path()), mimic=True)


@pytest.fixture(scope="module")
def urdf_xml():
    return ET.parse(urdf_path()).getroot()


def test_the_urdf_is_found_next_to_the_package():
    path = urdf_path()
    assert path.is_file() and path.name == "kr5_sixx_r850_sdh.urdf"
    with pytest.raises(SarathiError) as caught:
        urdf_path("kr99")
    assert caught.value.code == ErrorCode.INVALID_REQUEST and ROBOT_NAME in caught.value.hint


def test_robot_name_links_and_frames(urdf_xml, model):
    assert urdf_xml.get("name") == "kr5_sixx_r850_sdh"
    links = {link.get("name") for link in urdf_xml.iter("link")}
    expected = {"base_link", "flange", "tool0", "sdh_palm", "tcp"} | {f"link_{i}" for i in range(1, 7)}
    assert expected <= links
    roots = links - {j.find("child").get("link") for j in urdf_xml.iter("joint")}
    assert roots == {"base_link"}
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    flange, link_6 = data.oMf[model.getFrameId("flange")], data.oMf[model.getFrameId("link_6")]
    assert np.allclose(flange.homogeneous, link_6.homogeneous, atol=1e-12)


def test_thirteen_dof_in_the_declared_order(model):
    names = [model.names[j] for j in range(1, model.njoints) if model.joints[j].nq == 1]
    assert tuple(names) == ORDER == JOINT_NAMES == ACTIVE_JOINTS + PASSIVE_JOINTS
    assert model.nq == model.nv == 13
    # the mimic joint is in the model, without a coordinate of its own
    mimic = model.getJointId("sdh_knuckle_mirror")
    assert mimic < model.njoints and model.joints[mimic].nq == 0


def test_arm_joint_origins_and_axes(urdf_xml):
    expected = {
        "a1": ((0, 0, 0.335), (0, 0, -1)), "a2": ((0.075, 0, 0), (0, 1, 0)), "a3": ((0.365, 0, 0), (0, 1, 0)),
        "a4": ((0, 0, 0.090), (-1, 0, 0)), "a5": ((0.405, 0, 0), (0, 1, 0)), "a6": ((0.080, 0, 0), (-1, 0, 0)),
    }  # fmt: skip
    joints = {j.get("name"): j for j in urdf_xml.iter("joint")}
    for name, (xyz, axis) in expected.items():
        joint = joints[name]
        assert joint.get("type") == "revolute"
        origin = joint.find("origin")
        assert np.allclose([float(v) for v in origin.get("xyz").split()], xyz, atol=1e-12), name
        assert np.allclose([float(v) for v in origin.get("rpy", "0 0 0").split()], 0.0), name
        assert np.allclose([float(v) for v in joint.find("axis").get("xyz").split()], axis), name


def test_limits_are_the_facts(model):
    lower, upper = np.radians(np.array(LIMITS_DEG, dtype=float)).T
    assert np.allclose(model.lowerPositionLimit, lower, rtol=0, atol=1e-12)
    assert np.allclose(model.upperPositionLimit, upper, rtol=0, atol=1e-12)
    assert np.allclose(model.velocityLimit, np.radians(SPEEDS_DEG_S), rtol=0, atol=1e-12)
    assert np.all(model.effortLimit > 0)


def test_home_is_kukas_and_within_the_limits(model):
    assert len(HOME_RAD) == 13
    assert np.allclose(np.degrees(HOME_RAD[:6]), [0, -90, 90, 0, 90, 0])
    assert np.all(np.array(HOME_RAD[6:]) == 0.0)
    assert np.all(model.lowerPositionLimit <= HOME_RAD) and np.all(HOME_RAD <= model.upperPositionLimit)


def test_masses_and_collision_geometry(urdf_xml):
    masses = {link.get("name"): float(link.find("inertial/mass").get("value"))
              for link in urdf_xml.iter("link") if link.find("inertial") is not None}  # fmt: skip
    arm = sum(m for name, m in masses.items() if not name.startswith("sdh_"))
    hand = sum(m for name, m in masses.items() if name.startswith("sdh_"))
    assert arm == pytest.approx(29.0, abs=0.5)
    assert hand == pytest.approx(1.95, abs=0.05)
    for link in urdf_xml.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:  # a frame (flange, tool0, tcp, tips)
            assert link.find("collision") is None
            continue
        inertia = inertial.find("inertia")
        ixx, iyy, izz = (float(inertia.get(k)) for k in ("ixx", "iyy", "izz"))
        assert min(ixx, iyy, izz) > 0 and ixx + iyy >= izz and iyy + izz >= ixx and ixx + izz >= iyy
        collisions = link.findall("collision")
        assert collisions, link.get("name")
        assert len(link.findall("visual")) == len(collisions)
        if not link.get("name").startswith("sdh_"):
            for cylinder in link.iter("cylinder"):
                assert 0.05 <= float(cylinder.get("radius")) <= 0.10, link.get("name")


def test_hand_mount_and_mimic(model):
    data = model.createData()
    q = np.zeros(13)
    q[6] = 0.4  # knuckle
    pin.framesForwardKinematics(model, data, q)
    palm = data.oMf[model.getFrameId("sdh_palm")]
    flange = data.oMf[model.getFrameId("flange")]
    assert np.allclose(palm.rotation[:, 2], flange.rotation[:, 0], atol=1e-12)  # hand z = tool direction
    base_1 = palm.actInv(data.oMf[model.getFrameId("sdh_finger1_base_link")])
    base_2 = palm.actInv(data.oMf[model.getFrameId("sdh_finger2_base_link")])
    assert np.allclose(base_1.rotation, pin.rpy.rpyToMatrix(0, 0, math.pi + 0.4), atol=1e-12)
    assert np.allclose(base_2.rotation, pin.rpy.rpyToMatrix(0, 0, math.pi - 0.4), atol=1e-12)
    assert np.allclose(base_1.translation, [0.0190525, 0.033, 0.0745])
    assert np.allclose(base_2.translation, [0.0190525, -0.033, 0.0745])
    thumb = palm.actInv(data.oMf[model.getFrameId("sdh_thumb_proximal_link")])
    assert np.allclose(thumb.translation, [-0.038105, 0.0, 0.0745])
    tcp = palm.actInv(data.oMf[model.getFrameId("tcp")])
    assert np.allclose(tcp.translation, [0, 0, 0.15]) and np.allclose(tcp.rotation, np.eye(3))
    # straight fingers: tip 0.0865 + 0.0685 above the knuckle
    tip = palm.actInv(data.oMf[model.getFrameId("sdh_thumb_tip")])
    assert tip.translation[2] == pytest.approx(0.0745 + 0.0865 + 0.0685)


def test_fk_agrees_with_the_standard_dh_model(model):
    data = model.createData()
    flange_id = model.getFrameId("flange")
    rng = np.random.default_rng(850)
    for _ in range(200):
        q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
        pin.framesForwardKinematics(model, data, q)
        urdf = data.oMf[flange_id]
        dh = dh_fk(DH_SIGN * q[:6] + DH_SHIFT)
        assert np.abs(urdf.translation - dh[:3, 3]).max() < 1e-9
        assert np.abs(urdf.rotation - dh[:3, :3] @ FLANGE_IN_DH6).max() < 1e-9
