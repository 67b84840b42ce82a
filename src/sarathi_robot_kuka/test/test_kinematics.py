"""FK and IK of the KR5 sixx R850 + SDH (sarathi_core.robot.kinematics), without ROS."""

import math

import numpy as np
import pinocchio as pin
import pytest

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.robot.kinematics import IkResult, Kinematics
from sarathi_robot_kuka.description import ACTIVE_JOINTS, HOME_RAD, JOINT_NAMES, PASSIVE_JOINTS, urdf_path

PTOL, OTOL = 1e-4, 1e-3  # m, rad


@pytest.fixture(scope="module")
def kin():
    return Kinematics(urdf_path(), active_joints=ACTIVE_JOINTS)


def pose_errors(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Position (m) and rotation angle (rad) between two 4x4 poses."""
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3])), float(np.linalg.norm(pin.log3(a[:3, :3].T @ b[:3, :3])))


def test_model_joints_limits_and_defaults(kin):
    assert kin.joint_names == JOINT_NAMES and kin.dof == 13
    assert kin.active_joints == ACTIVE_JOINTS and kin.passive_joints == PASSIVE_JOINTS
    assert kin.tip_link == "tcp"
    assert np.degrees(kin.upper_limits_rad[1]) == pytest.approx(45.0)
    assert np.degrees(kin.velocity_limits_rad_s[5]) == pytest.approx(660.0)
    every = Kinematics(urdf_path().read_text())  # from the URDF text, every joint active
    assert every.active_joints == JOINT_NAMES and every.passive_joints == ()


def test_fk_at_zero(kin):
    flange = kin.fk(np.zeros(13), "flange")
    assert np.allclose(flange[:3, 3], [0.925, 0.0, 0.425], atol=1e-12)  # 0.075+0.365+0.405+0.080, 0.335+0.090
    assert np.allclose(flange[:3, :3], np.eye(3), atol=1e-12)
    tcp = kin.fk(np.zeros(13))
    assert np.allclose(tcp[:3, 3], [1.075, 0.0, 0.425], atol=1e-12)
    assert np.allclose(tcp[:3, 2], [1.0, 0.0, 0.0], atol=1e-12)  # the hand's z along the tool direction
    tool0 = kin.fk(np.zeros(13), "tool0")
    assert np.allclose(tool0[:3, :3], tcp[:3, :3], atol=1e-12)


def test_fk_at_home_points_the_flange_down(kin):
    flange = kin.fk(HOME_RAD, "flange")
    # upper arm up (A2 at 0.335 + 0.365), forearm forward at 0.790, wrist down 0.080
    assert np.allclose(flange[:3, 3], [0.480, 0.0, 0.710], atol=1e-12)
    assert np.allclose(flange[:3, 0], [0.0, 0.0, -1.0], atol=1e-12)
    assert np.allclose(kin.fk(HOME_RAD)[:3, 3], [0.480, 0.0, 0.560], atol=1e-12)


def test_fk_follows_kukas_senses(kin):
    q = np.zeros(13)
    q[0] = math.radians(30)  # A1 positive turns clockwise seen from above
    assert kin.fk(q, "flange")[1, 3] < 0
    q = np.zeros(13)
    q[1] = math.radians(-30)  # A2 negative raises the upper arm
    assert kin.fk(q, "link_3")[2, 3] > 0.335


def test_fk_of_the_fingers_and_mimic(kin):
    q = np.zeros(13)
    tip_1 = kin.fk(q, "sdh_finger1_tip")
    tip_2 = kin.fk(q, "sdh_finger2_tip")
    assert np.allclose(tip_1[:3, 3] * [1, -1, 1], tip_2[:3, 3])  # mirror images
    q[6] = math.radians(90)  # knuckle: fingers 1 and 2 face each other
    q[7] = q[9] = math.radians(30)  # both proximal joints close
    tip_1, tip_2 = kin.fk(q, "sdh_finger1_tip"), kin.fk(q, "sdh_finger2_tip")
    assert np.allclose(tip_1[:3, 3] * [1, -1, 1], tip_2[:3, 3], atol=1e-12)
    assert tip_1[1, 3] < 0.0 < tip_2[1, 3]  # closed towards each other, past the middle


def test_unknown_link_is_refused_with_the_links(kin):
    with pytest.raises(SarathiError) as caught:
        kin.fk(np.zeros(13), "link_7")
    assert caught.value.code == ErrorCode.INVALID_LINK_NAME
    assert "link_6" in caught.value.hint and "tcp" in caught.value.hint
    with pytest.raises(SarathiError) as caught:
        kin.ik(np.eye(4), "gripper")
    assert caught.value.code == ErrorCode.INVALID_LINK_NAME


@pytest.mark.parametrize("call", ["fk", "within_limits", "normalized", "ik_seed"])
def test_nan_and_wrong_shapes_are_refused(kin, call):
    bad = np.zeros(13)
    bad[3] = math.nan
    for values in (bad, np.zeros(12)):
        with pytest.raises(SarathiError) as caught:
            if call == "ik_seed":
                kin.ik(kin.fk(np.zeros(13)), seed=values)
            else:
                getattr(kin, call)(values)
        assert caught.value.code == ErrorCode.INVALID_JOINT_VALUES
        assert "a1" in caught.value.hint or "finite" in caught.value.hint


def test_a_bad_target_is_refused(kin):
    for target in (np.full((4, 4), math.nan), np.eye(3), np.diag([1.0, 1.0, -1.0, 1.0])):
        with pytest.raises(SarathiError) as caught:
            kin.ik(target)
        assert caught.value.code == ErrorCode.INVALID_REQUEST


def test_limits_check_and_normalized(kin):
    assert kin.within_limits(HOME_RAD)
    assert np.allclose(kin.normalized(kin.lower_limits_rad), 0.0)
    assert np.allclose(kin.normalized(kin.upper_limits_rad), 1.0)
    q = np.array(HOME_RAD)
    q[1] = math.radians(50)  # A2 above +45
    assert not kin.within_limits(q)
    assert kin.normalized(q)[1] > 1.0
    assert kin.within_limits(q, tolerance=math.radians(6))


def test_ik_round_trips_on_random_reachable_poses(kin):
    rng = np.random.default_rng(2024)
    for _ in range(200):
        target = kin.fk(kin.random_configuration(rng))
        seed = kin.random_configuration(rng)
        result = kin.ik(target, seed=seed, timeout_s=2.0)  # no time limit on a loaded machine
        assert isinstance(result, IkResult)
        e_pos, e_rot = pose_errors(kin.fk(result.q), target)
        assert e_pos <= PTOL and e_rot <= OTOL
        assert result.position_error_m == pytest.approx(e_pos, abs=1e-9)
        assert kin.within_limits(result.q)
        assert np.array_equal(result.q[6:], seed[6:])  # the hand stays where the seed has it
        assert result.seeds_tried >= 1 and result.iterations >= 1


def test_ik_from_a_near_seed_stays_near(kin):
    rng = np.random.default_rng(7)
    for _ in range(50):
        q = kin.random_configuration(rng)
        seed = q.copy()
        seed[:6] = np.clip(q[:6] + rng.normal(0.0, 0.05, 6), kin.lower_limits_rad[:6], kin.upper_limits_rad[:6])
        result = kin.ik(kin.fk(q), seed=seed)
        assert result.seeds_tried == 1
        assert np.abs(result.q - q).max() < 0.05  # the same branch (within the 0.1 mm tolerance)


def test_ik_of_another_link_and_tighter_tolerances(kin):
    rng = np.random.default_rng(11)
    q = kin.random_configuration(rng)
    target = kin.fk(q, "flange")
    result = kin.ik(target, "flange", seed=HOME_RAD, position_tolerance=1e-7, orientation_tolerance=1e-7)
    e_pos, e_rot = pose_errors(kin.fk(result.q, "flange"), target)
    assert e_pos <= 1e-7 and e_rot <= 1e-7


def test_unreachable_pose_has_no_solution(kin):
    target = kin.fk(HOME_RAD)
    target[:3, 3] += [2.0, 0.0, 0.0]  # 2 m beyond the reach
    with pytest.raises(SarathiError) as caught:
        kin.ik(target, seed=HOME_RAD)
    assert caught.value.code == ErrorCode.NO_IK_SOLUTION
    assert "out of reach" in caught.value.hint and "best reached" in caught.value.hint


def test_several_distinct_solutions_closest_to_the_seed_first(kin):
    target = kin.fk(np.radians([20, -80, 70, 30, 50, 10] + [0] * 7))
    found = kin.solutions(target, seed=HOME_RAD, max_solutions=6)
    assert len(found) >= 4
    distances = [np.linalg.norm(r.q - np.array(HOME_RAD)) for r in found]
    assert distances == sorted(distances)
    for i, result in enumerate(found):
        assert kin.within_limits(result.q)
        e_pos, e_rot = pose_errors(kin.fk(result.q), target)
        assert e_pos <= PTOL and e_rot <= OTOL
        for other in found[:i]:
            assert np.abs(result.q - other.q).max() > 1e-3
        assert abs(result.q[5] - HOME_RAD[5]) <= math.pi + 1e-9  # A6 turned towards the seed


def test_full_turn_joints_come_back_towards_the_seed(kin):
    q = np.radians([10, -70, 80, 150, 40, 300] + [0] * 7)
    seed = q.copy()
    seed[5] -= 2 * math.pi  # one turn of A6 away, the rest a little off
    seed[:5] += 0.05
    result = kin.ik(kin.fk(q), seed=seed)
    assert abs(result.q[5] - seed[5]) < 0.1
