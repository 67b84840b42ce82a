"""The time-invariant controller (thesis algorithm 1) against a point-to-point servo model."""

import numpy as np
import pytest

from controller_testing import PERIOD, configured, limits
from sarathi_control.motion_controller.interface import ControlStatus, RobotSample
from sarathi_control.motion_controller.time_invariant import TimeInvariant, sample_segments, segment_distance
from sarathi_core.framework.errors import ErrorCode, SarathiError

DOF = 3
LIMITS = limits(DOF)


def make(**parameters) -> TimeInvariant:
    return configured(TimeInvariant, **parameters)


class Servo:
    """Each joint runs to its set-point at its commanded speed, accelerating at most `a` (like a ptp servo)."""

    def __init__(self, q0) -> None:
        self.q = np.array(q0, float)
        self.v = np.zeros(DOF)
        self.target, self.vmax, self.amax = self.q.copy(), np.full(DOF, 1e-3), LIMITS.acceleration

    def command(self, set_point) -> None:
        assert np.all(set_point.velocities > 0) and np.all(set_point.velocities <= LIMITS.velocity + 1e-12)
        assert np.all(set_point.accelerations > 0) and np.all(set_point.accelerations <= LIMITS.acceleration + 1e-12)
        self.target, self.vmax, self.amax = set_point.positions, set_point.velocities, set_point.accelerations

    def step(self, dt: float) -> None:
        a = self.amax
        to_go = self.target - self.q
        braking = np.sqrt(2.0 * a * np.abs(to_go))  # the speed that still stops at the target
        wanted = np.sign(to_go) * np.minimum(self.vmax, braking)
        self.v = self.v + np.clip(wanted - self.v, -a * dt, a * dt)
        self.q = self.q + self.v * dt


def exact(servo, t):
    return RobotSample(servo.q.copy(), np.zeros(2), t)


def run(controller, servo, seconds=30.0, passive=lambda t: np.zeros(2), measure=exact):
    t, steps, errors = 0.0, [], []
    while t < seconds:
        sample = measure(servo, t)
        step = controller.update(RobotSample(sample.position, passive(t), t, sample.velocity))
        if step.command is not None:
            servo.command(step.command)
        steps.append(step)
        errors.append(step.tracking_error)
        if step.status is ControlStatus.FINISHED:
            return steps, errors
        servo.step(PERIOD)
        t += PERIOD
    raise AssertionError("did not finish")


PATH = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 0.0], [1.0, 1.5, -0.5], [0.2, 1.5, 0.5]])


def test_it_follows_the_path_and_finishes_at_its_end_within_the_tolerance():
    controller = make()
    count = controller.set_path(PATH, LIMITS, 0.002)
    assert count > len(PATH)
    servo = Servo(PATH[0])
    steps, errors = run(controller, servo)
    assert np.max(np.abs(servo.q - PATH[-1])) <= 0.002
    assert steps[-1].progress == 1.0 and steps[-1].index == count - 1
    assert max(errors) < 0.005  # proportional profiles keep the blended motion on the edges


def test_corners_are_not_cut_by_more_than_the_corner_approach():
    controller = make(corner_approach_rad=0.005, smoothness=1.0)
    controller.set_path(PATH, LIMITS, 0.002)
    servo = Servo(PATH[0])
    closest = np.full(len(PATH), np.inf)
    t = 0.0
    while True:
        step = controller.update(RobotSample(servo.q.copy(), np.zeros(2), t))
        if step.command is not None:
            servo.command(step.command)
        closest = np.minimum(closest, np.max(np.abs(PATH - servo.q), axis=1))
        if step.status is ControlStatus.FINISHED:
            break
        servo.step(PERIOD)
        t += PERIOD
    assert np.all(closest[1:-1] <= 0.005 + 1e-9)


def test_smoothness_zero_stops_at_every_set_point_and_is_slower():
    times = {}
    for smoothness in (0.0, 1.0):
        controller = make(smoothness=smoothness, approach_rad=0.001)
        controller.set_path(PATH, LIMITS, 0.002)
        steps, _ = run(controller, Servo(PATH[0]), seconds=120.0)
        times[smoothness] = len(steps) * PERIOD
    assert times[0.0] > 1.3 * times[1.0]


def test_a_moved_gripper_and_a_stuck_robot_abort_with_their_codes():
    controller = make()
    controller.set_path(PATH, LIMITS, 0.002)
    with pytest.raises(SarathiError) as caught:
        run(controller, Servo(PATH[0]), passive=lambda t: np.array([0.0, 0.1 if t > 0.5 else 0.0]))
    assert caught.value.code == ErrorCode.GRIPPER_MOVED and "passive joint 2" in caught.value.message

    controller = make(stuck_time_s=0.5)
    controller.set_path(PATH, LIMITS, 0.002)
    frozen = Servo(PATH[0])
    frozen.step = lambda dt: None  # the robot never moves
    with pytest.raises(SarathiError) as caught:
        run(controller, frozen)
    assert caught.value.code == ErrorCode.ROBOT_STUCK and caught.value.hint


def noisy(seed: int, noise_rad: float = 1e-3, velocity_noise: float | None = 0.1):
    """Encoder noise on the positions; an estimator's velocity as noisy as a Kalman filter's at rest
    with 1 mrad encoders (~0.1 rad/s), or none."""
    rng = np.random.default_rng(seed)

    def measure(servo, t):
        velocity = None if velocity_noise is None else servo.v + rng.normal(0.0, velocity_noise, DOF)
        return RobotSample(servo.q + rng.normal(0.0, noise_rad, DOF), np.zeros(2), t, velocity)

    return measure


@pytest.mark.parametrize("velocity_noise", [None, 0.1])
def test_with_1_mrad_encoder_noise_it_still_sees_rest_finishes_and_tells_a_stuck_robot(velocity_noise):
    controller = make()
    controller.set_path(PATH, LIMITS, 0.005)
    servo = Servo(PATH[0])
    steps, _errors = run(controller, servo, measure=noisy(1, velocity_noise=velocity_noise))
    assert steps[-1].status is ControlStatus.FINISHED and np.max(np.abs(servo.q - PATH[-1])) <= 0.005
    exact_controller = make()
    exact_controller.set_path(PATH, LIMITS, 0.005)
    assert len(steps) < 1.5 * len(run(exact_controller, Servo(PATH[0]))[0])  # corners not held long

    controller = make(stuck_time_s=0.5)
    controller.set_path(PATH, LIMITS, 0.005)
    frozen = Servo(PATH[0])
    frozen.step = lambda dt: None
    with pytest.raises(SarathiError) as caught:
        run(controller, frozen, measure=noisy(2, velocity_noise=velocity_noise))
    assert caught.value.code == ErrorCode.ROBOT_STUCK


def test_tuning_is_live_and_a_path_is_needed():
    controller = make()
    with pytest.raises(SarathiError) as caught:
        controller.update(RobotSample(np.zeros(DOF), np.zeros(2), 0.0))
    assert caught.value.code == ErrorCode.INVALID_REQUEST
    controller.on_parameter_changed("approach_rad", 0.3)
    assert controller.settings["approach_rad"] == 0.3


def test_sampling_keeps_the_waypoints_as_corners_on_the_straight_edges():
    points, corner = sample_segments(PATH, 0.1)
    assert np.all(np.max(np.abs(np.diff(points, axis=0)), axis=1) <= 0.1 + 1e-12)
    assert np.allclose(points[corner], PATH)
    assert all(min(segment_distance(p, a, b) for a, b in zip(PATH[:-1], PATH[1:])) < 1e-12 for p in points)
