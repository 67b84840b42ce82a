"""The trajectory-tracking controller against a servo that follows streamed set-points with a lag."""

import numpy as np
import pytest

from controller_testing import PERIOD, configured, limits
from sarathi_control.motion_controller.interface import ControlStatus, RobotSample, Trajectory
from sarathi_control.motion_controller.trajectory_tracking import TrajectoryTracking
from sarathi_core.framework.errors import ErrorCode, SarathiError

DOF = 2
LIMITS = limits(DOF)


def make(**parameters) -> TrajectoryTracking:
    return configured(TrajectoryTracking, **parameters)


def cosine_move(start, goal, duration) -> Trajectory:
    """A rest-to-rest cosine move sampled every PERIOD."""
    t = np.arange(0.0, duration + 1e-12, PERIOD)
    t[-1] = duration
    s = 0.5 - 0.5 * np.cos(np.pi * t / duration)
    ds = 0.5 * np.pi / duration * np.sin(np.pi * t / duration)
    dds = 0.5 * (np.pi / duration) ** 2 * np.cos(np.pi * t / duration)
    d = np.subtract(goal, start)
    return Trajectory(t, start + np.outer(s, d), np.outer(ds, d), np.outer(dds, d))


class LaggingServo:
    """Reaches each streamed set-point after one cycle, through a first-order lag of `tau` s."""

    def __init__(self, q0, tau=0.01) -> None:
        self.q, self.tau, self.setpoint = np.array(q0, float), tau, np.array(q0, float)

    def command(self, set_point) -> None:
        self.setpoint = set_point.positions

    def step(self, dt) -> None:
        self.q = self.q + (self.setpoint - self.q) * min(1.0, dt / self.tau)


def run(controller, servo, seconds=20.0, speed_at=None):
    t, steps = 0.0, []
    controller.clock = lambda: t  # simulated time
    while t < seconds:
        if speed_at is not None:
            factor = speed_at(t)
            if factor is not None:
                controller.set_speed(factor)
        step = controller.update(RobotSample(servo.q.copy(), np.zeros(1), t))
        steps.append(step)
        if step.status is ControlStatus.FINISHED:
            return steps, t
        if step.command is not None:
            servo.command(step.command)
        servo.step(PERIOD)
        t += PERIOD
    raise AssertionError("did not finish")


def test_follows_the_trajectory_and_finishes_at_the_goal_within_tolerance():
    trajectory = cosine_move([0.0, 0.5], [1.0, -0.5], 2.0)
    controller = make()
    assert controller.set_trajectory(trajectory, LIMITS, 0.002) == len(trajectory.times)
    servo = LaggingServo([0.0, 0.5])
    steps, finished_at = run(controller, servo)
    assert np.max(np.abs(servo.q - [1.0, -0.5])) <= 0.002
    assert 2.0 <= finished_at < 2.5
    # a lagging servo stays within a few cycles' motion of the desired state (peak speed ~0.79 rad/s)
    assert max(s.tracking_error for s in steps) < 0.79 * 0.03
    commands = np.array([s.command.positions for s in steps if s.command is not None])
    assert np.max(np.abs(np.diff(commands, axis=0))) <= LIMITS.velocity[0] * PERIOD * 1.01


def recording_lag(servo, controller, lags):
    """`servo`'s step, appending to `lags` the servo's distance from the trajectory at the trajectory time."""
    step_servo = servo.step

    def step(dt):
        lags.append(np.max(np.abs(servo.q - controller.sample(controller._t)[0])))
        step_servo(dt)

    return step


def test_feedback_reduces_the_lag_and_is_bounded():
    trajectory = cosine_move([0.0, 0.0], [1.0, 1.0], 2.0)
    errors = {}
    for gain in (0.0, 0.5):
        controller = make(feedback_gain=gain, feedback_delay_s=0.0)
        controller.set_trajectory(trajectory, LIMITS, 0.002)
        servo, lags = LaggingServo([0.0, 0.0], tau=0.03), []
        servo.step = recording_lag(servo, controller, lags)
        run(controller, servo)
        errors[gain] = np.mean(lags)
    assert errors[0.5] < 0.8 * errors[0.0]
    controller = make(feedback_gain=1.0, max_correction_rad=0.001)
    controller.set_trajectory(trajectory, LIMITS, 0.002)
    step = controller.update(RobotSample(np.array([0.2, 0.2]), np.zeros(1), 0.0))  # far off: clipped
    assert np.max(np.abs(step.command.positions - trajectory.positions[1])) <= 0.001 + 0.002


def test_pausing_stops_on_the_trajectory_and_resuming_finishes_it():
    trajectory = cosine_move([0.0, 0.0], [1.0, -1.0], 2.0)
    controller = make(speed_ramp_s=0.2)
    controller.set_trajectory(trajectory, LIMITS, 0.002)
    servo = LaggingServo([0.0, 0.0])
    held = []

    def speed_at(t):
        if abs(t - 0.8) < PERIOD / 2:
            return 0.0
        if abs(t - 2.0) < PERIOD / 2:
            held.append(servo.q.copy())
            return 1.0
        return None

    steps, finished_at = run(controller, servo, speed_at=speed_at)
    paused = [s for s in steps if s.speed_factor == 0.0]
    assert paused and all(s.status is ControlStatus.WORKING for s in paused)
    times = [s.trajectory_time for s in paused]
    assert max(times) - min(times) < 1e-9  # the trajectory time stood still
    assert np.allclose(held[0], trajectory.positions[np.searchsorted(trajectory.times, times[0])], atol=0.01)
    assert finished_at > 2.0 + 1.0  # paused ~1.2 s minus the ramps
    assert np.max(np.abs(servo.q - [1.0, -1.0])) <= 0.002
    # the speed ramps: commanded velocities change by at most the ramp's share per cycle
    speeds = [s.speed_factor for s in steps]
    assert np.max(np.abs(np.diff(speeds))) <= PERIOD / 0.2 + 1e-9


def stuck_at(controller, position, seconds=5.0):
    """Step `controller` (simulated time) with the robot standing at `position` until it raises;
    (the error, the time it raised at s, the steps before)."""
    t, steps = 0.0, []
    controller.clock = lambda: t
    with pytest.raises(SarathiError) as caught:
        while t < seconds:
            steps.append(controller.update(RobotSample(np.array(position, float), np.zeros(1), t)))
            t += PERIOD
    return caught.value, t, steps


def test_a_robot_that_does_not_arrive_violates_the_goal_tolerance():
    controller = make(settle_time_s=0.2)
    controller.set_trajectory(cosine_move([0.0, 0.0], [0.5, 0.5], 0.5), LIMITS, 0.002)
    error, t, _ = stuck_at(controller, [0.49, 0.49])  # stuck short of the goal
    assert error.code == ErrorCode.GOAL_TOLERANCE_VIOLATED and 0.7 <= t <= 0.8


def test_the_trajectory_waits_for_a_stalled_robot_and_a_stuck_one_is_reported():
    trajectory = cosine_move([0.0, 0.0], [1.0, -1.0], 2.0)
    controller = make()
    controller.set_trajectory(trajectory, LIMITS, 0.002)
    servo = LaggingServo([0.0, 0.0])
    stalled = []

    class StallingServo:  # the servo (or the link to it) stops for 0.4 s mid-motion
        q = property(lambda self: servo.q)

        def command(self, set_point):
            servo.command(set_point)

        def step(self, dt):
            self.t = getattr(self, "t", 0.0) + dt
            if 0.8 <= self.t < 1.2:
                stalled.append(self.t)
            else:
                servo.step(dt)

    steps, finished_at = run(controller, StallingServo())
    assert stalled and np.max(np.abs(servo.q - [1.0, -1.0])) <= 0.002
    assert finished_at > 2.0 + 0.25  # it waited for the robot
    # it never ran more than lag_stop_s ahead: the robot resumes near its set-point, not with a jump
    assert max(s.tracking_error for s in steps) < 0.79 * 0.15
    commands = np.array([s.command.positions for s in steps if s.command is not None])
    assert np.max(np.abs(np.diff(commands, axis=0))) <= LIMITS.velocity[0] * PERIOD * 1.01

    # a stalled loop (0.3 s between two steps) moves the trajectory on by one capped step only
    loop = make()
    loop.set_trajectory(trajectory, LIMITS, 0.002)
    t = 0.0
    loop.clock = lambda: t
    before = loop.update(RobotSample(np.zeros(2), np.zeros(1), t)).trajectory_time
    t += 0.3
    after = loop.update(RobotSample(np.zeros(2), np.zeros(1), t)).trajectory_time
    assert 0.0 < after - before <= 0.012 + 1e-12

    stuck = make(stall_timeout_s=0.5)
    stuck.set_trajectory(cosine_move([0.0, 0.0], [0.5, 0.5], 0.5), LIMITS, 0.002)
    error, t, steps = stuck_at(stuck, [0.1, 0.1])  # stuck on the way
    assert error.code == ErrorCode.ROBOT_STUCK and "blocked joint" in error.hint and 0.6 <= t <= 1.2
    assert max(step.trajectory_time for step in steps) < 0.5


def test_a_moving_gripper_aborts_and_bad_set_points_are_refused():
    controller = make()
    controller.set_trajectory(cosine_move([0.0, 0.0], [0.5, 0.5], 1.0), LIMITS, 0.002)
    controller.update(RobotSample(np.zeros(2), np.zeros(1), 0.0))
    with pytest.raises(SarathiError) as caught:
        controller.update(RobotSample(np.zeros(2), np.array([0.1]), PERIOD))
    assert caught.value.code == ErrorCode.GRIPPER_MOVED
    bad = cosine_move([0.0, 0.0], [0.5, 0.5], 1.0)
    with pytest.raises(SarathiError):
        controller.set_trajectory(
            Trajectory(bad.times[::-1], bad.positions, bad.velocities, bad.accelerations), LIMITS, 0.002
        )
    with pytest.raises(SarathiError):
        controller.set_trajectory(
            Trajectory(bad.times, bad.positions[:, :1], bad.velocities, bad.accelerations), LIMITS, 0.002
        )
    with pytest.raises(SarathiError) as caught:
        make().set_path(np.zeros((2, 2)), LIMITS, 0.002)
    assert caught.value.code == ErrorCode.NOT_AVAILABLE
