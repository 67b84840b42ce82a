"""Payload estimation on the KR5 sixx R850 + SDH (sarathi_core.parameter_estimator.payload), without ROS.

The torques come from Pinocchio itself, through a model with the payload appended as a body
(not through the estimator's regressor), with seeded noise where a test says so.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from sarathi_core.framework.errors import ErrorCode, InvalidRequestError, NotReadyError
from sarathi_core.parameter_estimator.payload import (
    NotObservableError,
    PayloadModel,
    PayloadWindow,
    RejectedSample,
    estimate_payload,
    pose_groups,
    rest_mask,
)
from sarathi_robot_kuka.description import HOME_RAD, JOINT_NAMES, urdf_path

MASS_KG = 2.0
COM_M = np.array([0.05, -0.03, 0.10])  # flange frame
PERIOD_S = 0.004  # the arm server's 250 Hz


@pytest.fixture(scope="module")
def model() -> PayloadModel:
    return PayloadModel(urdf_path().read_text())


class Robot:
    """Torques at rest of the robot carrying a point mass (Pinocchio, independent of the regressor)."""

    def __init__(self, mass_kg: float = MASS_KG, com_m=COM_M, link: str = "flange") -> None:
        self.model = pin.buildModelFromXML(urdf_path().read_text(), mimic=True)
        frame = self.model.frames[self.model.getFrameId(link)]
        if mass_kg > 0.0:
            inertia = pin.Inertia(mass_kg, frame.placement.act(np.asarray(com_m, dtype=float)), np.zeros((3, 3)))
            self.model.appendBodyToJoint(frame.parentJoint, inertia, pin.SE3.Identity())
        self.data = self.model.createData()

    def torques(self, q: np.ndarray) -> np.ndarray:
        """Torques of a1..a6 at rest at q (13 joint values), N m."""
        return pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, dtype=float))[:6].copy()


def poses(count: int, seed: int = 4) -> np.ndarray:
    """`count` seeded configurations (13 joints, the hand too) within the limits, rad."""
    rng = np.random.default_rng(seed)
    lower = np.array([-2.9, -2.5, -1.8, -3.0, -2.0, -3.0] + [-0.5] * 7)
    upper = np.array([2.9, 0.5, 2.5, 3.0, 2.0, 3.0] + [0.5] * 7)
    return rng.uniform(lower, upper, (count, 13))


def test_the_model_finds_the_flange_and_the_joints_that_carry_it(model):
    assert model.payload_link == "flange"
    assert model.joint_names == JOINT_NAMES
    assert model.torque_joints == ("a1", "a2", "a3", "a4", "a5", "a6")  # the hand's joints do not carry it
    assert PayloadModel(urdf_path().read_text(), "sdh_palm").torque_joints == model.torque_joints
    with pytest.raises(InvalidRequestError) as raised:
        PayloadModel(urdf_path().read_text(), "gripper")
    assert raised.value.code == ErrorCode.INVALID_LINK_NAME and "flange" in raised.value.hint


def test_the_regressor_gives_the_torques_of_the_payload(model):
    loaded, bare = Robot(), Robot(0.0)
    for q in poses(5):
        expected = loaded.torques(q) - bare.torques(q)
        assert np.allclose(model.payload_torques(q, MASS_KG, COM_M), expected, atol=1e-9)
        gravity, _ = model.rows(q)
        assert np.allclose(gravity, bare.torques(q), atol=1e-9)


def test_several_poses_give_the_mass_within_1_percent_and_the_centre_of_mass_within_mm(model):
    robot = Robot()
    q = poses(6)
    estimate = estimate_payload(model, q, np.array([robot.torques(p) for p in q]))
    assert estimate.mass_kg == pytest.approx(MASS_KG, rel=0.01)
    assert estimate.com_observable.all() and estimate.note == ""
    assert np.max(np.abs(estimate.com_m - COM_M)) < 0.003
    assert estimate.poses == estimate.samples == 6 and estimate.residual_rms_nm < 1e-6
    assert "2.0000 ± 0.0000 kg" in estimate.describe()


def test_one_pose_leaves_the_component_along_gravity_unobservable(model):
    robot = Robot()
    home = np.array(HOME_RAD)  # the flange points down: its x axis along gravity
    estimate = estimate_payload(model, home[None], robot.torques(home)[None])
    assert estimate.mass_kg == pytest.approx(MASS_KG, rel=0.01)
    assert estimate.com_observable.tolist() == [False, True, True]
    assert math.isnan(estimate.com_m[0]) and math.isinf(estimate.com_std_m[0])
    assert np.allclose(estimate.com_m[1:], COM_M[1:], atol=0.003)
    assert "x not observable" in estimate.describe() and "other orientations" in estimate.note
    near = home + np.array([0.0, 0.0, 0.0, 0.002, -0.002, 0.0] + [0.0] * 7)  # home within a goal's tolerance
    estimate = estimate_payload(model, near[None], robot.torques(near)[None])
    assert estimate.com_observable.tolist() == [False, True, True]
    assert np.allclose(estimate.com_m[1:], COM_M[1:], atol=0.003)

    tilted = poses(1, seed=9)  # a general pose: gravity mixes every axis of c
    estimate = estimate_payload(model, tilted, robot.torques(tilted[0])[None])
    assert estimate.mass_kg == pytest.approx(MASS_KG, rel=0.01)
    assert not estimate.com_observable.any()  # not invented: none is determined alone


def test_noise_makes_the_standard_deviation_grow_and_covers_the_error(model):
    robot = Robot()
    q = poses(12, seed=5)
    clean = np.array([robot.torques(p) for p in q])
    rng = np.random.default_rng(11)
    stds = []
    for noise_nm in (0.01, 0.1):
        estimate = estimate_payload(model, q, clean + rng.normal(0.0, noise_nm, clean.shape))
        assert abs(estimate.mass_kg - MASS_KG) < 4 * estimate.mass_std_kg
        assert np.all(np.abs(estimate.com_m - COM_M) < 4 * estimate.com_std_m)
        assert estimate.residual_rms_nm == pytest.approx(noise_nm, rel=0.5)
        stds.append((estimate.mass_std_kg, estimate.com_std_m))
    assert 5 < stds[1][0] / stds[0][0] < 20  # about 10 x the noise, 10 x the std
    assert np.all(stds[1][1] > 5 * stds[0][1])


def test_no_payload_gives_about_zero_and_no_centre_of_mass(model):
    bare = Robot(0.0)
    q = poses(4)
    rng = np.random.default_rng(2)
    tau = np.array([bare.torques(p) for p in q]) + rng.normal(0.0, 0.01, (4, 6))
    estimate = estimate_payload(model, q, tau)
    assert abs(estimate.mass_kg) < 0.01
    assert not estimate.com_observable.any() and "no centre of mass" in estimate.note


def test_no_pose_or_none_that_the_weight_turns_is_not_observable(model):
    with pytest.raises(NotObservableError):
        estimate_payload(model, np.empty((0, 13)), np.empty((0, 6)))
    with pytest.raises(InvalidRequestError):
        estimate_payload(model, np.zeros((1, 12)), np.zeros((1, 6)))


def test_rest_mask_keeps_out_the_edges_of_a_motion():
    t = np.arange(0.0, 3.0, PERIOD_S)
    q = np.zeros((len(t), 2))
    moving = (t >= 1.0) & (t < 2.0)
    q[moving, 0] = 0.5 * (t[moving] - 1.0) ** 2  # accelerates from rest at 1 rad/s^2
    q[t >= 2.0, 0] = 0.5
    at_rest = rest_mask(t, q, 0.01, 0.1)
    assert not at_rest[moving].any()
    assert not at_rest[t < 0.1].any() and not at_rest[t > 2.9].any()  # not covered both ways
    assert at_rest[(t > 0.15) & (t < 0.85)].all() and at_rest[(t > 2.15) & (t < 2.85)].all()
    # the look-ahead: just before the start the pose still holds, but the motion is seen coming
    assert not at_rest[(t > 0.95) & (t < 1.0)].all()
    groups = pose_groups(q, at_rest, 0.005)
    assert len(groups) == 2 and np.all(q[groups[1], 0] == 0.5)


def stream(
    window: PayloadWindow,
    robot: Robot,
    rest_poses: np.ndarray,
    rest_s: float = 1.0,
    move_s: float = 0.8,
    t0: float = 100.0,
    rng=None,
) -> float:
    """Feed `window` rest at each pose and straight moves between them (torques of the moves are off by
    up to 5 N m, as inertia would make them), at 250 Hz; returns the last stamp."""
    t = t0
    for index, pose in enumerate(rest_poses):
        if index:
            for k in range(1, int(move_s / PERIOD_S)):
                q = rest_poses[index - 1] + (pose - rest_poses[index - 1]) * k * PERIOD_S / move_s
                t += PERIOD_S
                window.add(t, JOINT_NAMES, q, list(robot.torques(q) + 5.0) + [0.0] * 7)
        for _ in range(int(rest_s / PERIOD_S)):
            t += PERIOD_S
            noise = rng.normal(0.0, 2e-5, 13) if rng is not None else 0.0
            window.add(t, JOINT_NAMES, pose + noise, list(robot.torques(pose)) + [0.0] * 7)
    return t


def test_the_window_estimates_from_its_rest_poses_and_forgets_old_samples(model):
    robot = Robot()
    window = PayloadWindow(model, window_s=20.0, min_samples=100)
    with pytest.raises(NotReadyError, match="no joint states"):
        window.estimate()
    stream(window, robot, poses(4, seed=6), rng=np.random.default_rng(3))
    estimate = window.estimate()
    assert estimate.poses == 4 and 4 * 200 < estimate.samples < 4 * 250
    assert estimate.mass_kg == pytest.approx(MASS_KG, rel=0.01)
    assert estimate.com_observable.all() and np.max(np.abs(estimate.com_m - COM_M)) < 0.003

    short = PayloadWindow(model, window_s=1.5, min_samples=100)
    stream(short, robot, poses(4, seed=6))
    assert short.estimate().poses == 1  # only the last rest is still in the window
    assert short.newest_s - 1.5 <= 100.0 + 4 * 1.0 + 3 * 0.8


def test_a_moving_robot_gets_a_reason_not_an_estimate(model):
    robot = Robot()
    window = PayloadWindow(model, window_s=2.0, min_samples=100)
    start, end = poses(2, seed=8)
    for k in range(400):  # 1.6 s of motion
        q = start + (end - start) * k / 400
        window.add(100.0 + k * PERIOD_S, JOINT_NAMES, q, list(robot.torques(q)) + [0.0] * 7)
    with pytest.raises(NotReadyError) as raised:
        window.estimate()
    assert "the robot moves: 0 of 400 samples" in raised.value.message and "hold the robot still" in raised.value.hint


def test_bad_samples_are_dropped_and_counted(model):
    window = PayloadWindow(model)
    good = list(HOME_RAD)
    efforts = [0.0] * 13
    window.add(1.0, JOINT_NAMES, good, efforts)
    bad = [
        (2.0, JOINT_NAMES, [math.nan] + good[1:], efforts, "not finite"),
        (2.0, JOINT_NAMES, good, [math.inf] + efforts[1:], "not finite"),
        (2.0, JOINT_NAMES, good, [], "missing efforts"),
        (2.0, JOINT_NAMES, good[:5], efforts, "malformed"),
        (2.0, ("elbow",) + JOINT_NAMES[1:], good, efforts, "wrong joint names"),
        (0.5, JOINT_NAMES, good, efforts, "out of order"),
    ]
    for t, names, q, tau, reason in bad:
        with pytest.raises(RejectedSample) as raised:
            window.add(t, names, q, tau)
        assert raised.value.reason == reason
    assert len(window) == 1 and sum(window.dropped.values()) == len(bad)
    assert window.dropped["not finite"] == 2
    # the hand's efforts may be anything: only the joints that carry the flange are read
    window.add(3.0, JOINT_NAMES, good, efforts[:6] + [math.nan] * 7)
    assert len(window) == 2
