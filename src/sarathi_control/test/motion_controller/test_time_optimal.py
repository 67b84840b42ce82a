"""The time-optimal motion along a path's straight edges (edge_profile) and the controller that streams it."""

import math

import numpy as np
import pytest

from controller_testing import PERIOD, configured, limits
from sarathi_control.motion_controller.edge_profile import EdgeTiming, jerk_limits
from sarathi_control.motion_controller.interface import ControlLimits, ControlStatus, RobotSample
from sarathi_control.motion_controller.time_optimal import TimeOptimal
from sarathi_core.framework.errors import ErrorCode, SarathiError

VELOCITY, ACCELERATION = np.array([1.0, 2.0, 0.5]), np.array([2.0, 4.0, 1.0])


def random_path(seed: int, n: int = 5) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-2.0, 2.0, (n, 3))


def on_edges(positions: np.ndarray, waypoints: np.ndarray) -> float:
    """Largest distance (rad) of `positions` from the polyline `waypoints`."""
    worst = 0.0
    for q in positions:
        best = math.inf
        for a, b in zip(waypoints[:-1], waypoints[1:]):
            d = b - a
            t = float(np.clip((q - a) @ d / max(float(d @ d), 1e-300), 0.0, 1.0))
            best = min(best, float(np.linalg.norm(q - a - t * d)))
        worst = max(worst, best)
    return worst


def test_one_edge_is_the_trapezoid_of_its_slowest_joint():
    # joint 0 moves 2 rad at 1 rad/s, 2 rad/s^2: 0.5 s up, 1.5 s cruise, 0.5 s down; the others follow
    timing = EdgeTiming(np.array([[0.0, 0.0, 0.0], [2.0, 1.0, 0.5]]), VELOCITY, ACCELERATION)
    assert timing.duration == pytest.approx(2.5)
    # a short edge is a triangle: 0.5 rad at 2 rad/s^2 peaks at 1 rad/s after 0.5 s
    assert EdgeTiming(np.array([[0.0] * 3, [0.5, 0.0, 0.0]]), VELOCITY, ACCELERATION).duration == pytest.approx(1.0)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("jerk", [None, np.array([10.0, 20.0, 5.0])])
def test_keeps_to_the_edges_within_the_limits_and_rests_at_every_corner(seed, jerk):
    waypoints = random_path(seed)
    timing = EdgeTiming(waypoints, VELOCITY, ACCELERATION, jerk)
    t = np.linspace(0.0, timing.duration, 20001)
    q, v, a, j = timing.evaluate(t)
    assert on_edges(q[::20], waypoints) < 1e-9
    assert np.all(np.abs(v) <= VELOCITY * (1 + 1e-9))
    assert np.all(np.abs(a) <= ACCELERATION * (1 + 1e-9))
    if jerk is not None:
        assert np.all(np.abs(j) <= jerk * (1 + 1e-9))
        # the acceleration is continuous: no jump larger than the jerk limit allows in one step
        assert np.all(np.abs(np.diff(a, axis=0)) <= jerk * (t[1] - t[0]) * 1.001 + 1e-9)
    # positions and velocities are the integrals of velocities and accelerations
    assert np.allclose(np.diff(q, axis=0), 0.5 * (v[1:] + v[:-1]) * np.diff(t)[:, None], atol=1e-6)
    corners = timing.evaluate(timing.waypoint_times)
    assert np.allclose(corners[0], waypoints, atol=1e-9)
    assert np.allclose(corners[1], 0.0, atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_the_jerk_limit_costs_duration_and_a_generous_one_costs_nothing(seed):
    waypoints = random_path(seed)
    free = EdgeTiming(waypoints, VELOCITY, ACCELERATION).duration
    assert EdgeTiming(waypoints, VELOCITY, ACCELERATION, ACCELERATION * 5).duration > free
    assert EdgeTiming(waypoints, VELOCITY, ACCELERATION, ACCELERATION * 1e7).duration == pytest.approx(free, rel=1e-4)


def test_a_sampled_profile_holds_every_corner_and_ends_at_the_last_waypoint_at_rest():
    waypoints = random_path(7)
    trajectory = EdgeTiming(waypoints, VELOCITY, ACCELERATION).sampled(0.004)
    assert set(np.round(trajectory.waypoint_times, 12)) <= set(np.round(trajectory.times, 12))
    assert np.array_equal(trajectory.positions[-1], waypoints[-1])
    assert np.all(trajectory.velocities[-1] == 0.0)
    assert np.all(np.diff(trajectory.times) > 0.0)


def test_repeated_waypoints_and_a_single_point_take_no_time():
    point = np.array([[0.1, 0.2, 0.3]])
    assert EdgeTiming(np.vstack((point, point)), VELOCITY, ACCELERATION).duration == 0.0
    assert EdgeTiming(point, VELOCITY, ACCELERATION).sampled(0.004).positions.shape == (2, 3)


@pytest.mark.parametrize("values", [[0.0, 1.0, 1.0], [math.nan, 1.0, 1.0], [1.0, 1.0], [-1.0, 2.0, 3.0]])
def test_jerk_limits_of_zero_nan_or_the_wrong_count_are_refused_with_a_hint(values):
    with pytest.raises(SarathiError) as caught:
        jerk_limits(values, 3)
    assert caught.value.code == ErrorCode.INVALID_REQUEST
    assert "[0.0]" in caught.value.hint


def test_jerk_limits_of_a_single_zero_mean_none():
    assert jerk_limits([0.0], 3) is None
    assert np.array_equal(jerk_limits([1.0, 2.0, 3.0], 3), [1.0, 2.0, 3.0])


class ExactServo:
    """Reaches each streamed set-point one cycle later."""

    def __init__(self, q0) -> None:
        self.q, self.next = np.array(q0, float), np.array(q0, float)

    def command(self, set_point) -> None:
        self.next = set_point.positions

    def step(self) -> None:
        self.q = self.next.copy()


@pytest.mark.parametrize("jerk", [None, np.array([20.0, 20.0])])
def test_the_controller_streams_the_edges_in_about_their_time_optimal_duration(jerk):
    waypoints = np.array([[0.0, 0.0], [1.0, 0.5], [0.2, 1.5]])
    base = limits(2)
    control = ControlLimits(base.lower, base.upper, base.velocity, base.acceleration, jerk)
    controller = configured(TimeOptimal)
    controller.set_path(waypoints, control, 0.002)
    bound = EdgeTiming(waypoints, control.velocity, control.acceleration, jerk).duration
    servo, t, commands = ExactServo(waypoints[0]), 0.0, []
    controller.clock = lambda: t
    while True:
        step = controller.update(RobotSample(servo.q.copy(), np.zeros(0), t))
        if step.status is ControlStatus.FINISHED:
            break
        commands.append(step.command.positions)
        servo.command(step.command)
        servo.step()
        t += PERIOD
        assert t < 3 * bound
    assert t <= bound + 0.1
    assert on_edges(np.array(commands), waypoints) < 1e-9
    assert np.max(np.abs(servo.q - waypoints[-1])) <= 0.002
