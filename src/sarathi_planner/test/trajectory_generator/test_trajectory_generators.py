"""The three timing laws on the KR5's arm: rest to rest, exact end points, through every waypoint,
within every limit at 1 kHz, and their durations against an independent time-optimal bound."""

from __future__ import annotations

import numpy as np
import pytest

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_planner.trajectory_generator.bound import minimum_duration
from sarathi_planner.trajectory_generator.interface import TimingLimits
from sarathi_planner.trajectory_generator.jerk_limited import Ruckig
from sarathi_planner.trajectory_generator.path import SplinePath
from sarathi_planner.trajectory_generator.spline_scaling import SplineScaling
from sarathi_planner.trajectory_generator.time_optimal import Toppra
from sarathi_planner.trajectory_generator.timing import prepare
from trajectory_testing import arm_limits, make, scaled, smooth_path

GENERATORS = {"toppra": Toppra, "spline_scaling": SplineScaling, "ruckig": Ruckig}
SLACK = 1e-6  # relative numerical slack on every limit
LIMITS = arm_limits()
JERK_RATIO = Ruckig.jerk_ratio


def paths() -> dict[str, np.ndarray]:
    long = smooth_path(20261212, 50)
    return {"50 points": long, "2 points": long[[0, -1]], "3 points": smooth_path(7, 3)}


PATHS = paths()
CASES = [(g, p) for g in GENERATORS for p in PATHS]


@pytest.fixture(scope="module")
def results():
    """Every generator on every path at 1 kHz: (plugin, trajectory), computed once."""
    cache = {}

    def get(generator: str, path: str, limits: TimingLimits = LIMITS, period: float = 0.001):
        key = (generator, path, id(limits), period)
        if key not in cache:
            plugin = make(GENERATORS[generator])
            cache[key] = plugin, plugin.generate(PATHS[path], limits, period)
        return cache[key]

    return get


@pytest.mark.parametrize("generator, path", CASES)
def test_starts_and_ends_exactly_at_the_end_points_at_rest(results, generator, path):
    _, trajectory = results(generator, path)
    waypoints = PATHS[path]
    assert np.array_equal(trajectory.positions[0], waypoints[0])
    assert np.array_equal(trajectory.positions[-1], waypoints[-1])
    assert not trajectory.velocities[0].any() and not trajectory.velocities[-1].any()
    if generator != "toppra":  # a time-optimal motion starts at full acceleration; the others at zero
        assert np.allclose(trajectory.accelerations[[0, -1]], 0.0, atol=1e-9)
    # sampled at rest: the neighbours of the ends move by at most a / 2 dt^2
    dt = trajectory.times[1]
    assert np.all(np.abs(trajectory.positions[1] - waypoints[0]) <= LIMITS.acceleration * dt * dt)


@pytest.mark.parametrize("generator, path", CASES)
def test_time_is_uniform_and_increasing_from_zero(results, generator, path):
    _, trajectory = results(generator, path)
    assert trajectory.times[0] == 0.0 and len(trajectory.times) > 2
    assert np.allclose(np.diff(trajectory.times), 0.001, rtol=0.0, atol=1e-12)
    assert trajectory.duration == pytest.approx(0.001 * (len(trajectory.times) - 1))
    assert np.all(np.diff(trajectory.waypoint_times) >= 0.0)
    assert trajectory.waypoint_times[0] == 0.0 and trajectory.waypoint_times[-1] == pytest.approx(trajectory.duration)


@pytest.mark.parametrize("generator, path", CASES)
def test_no_sample_exceeds_a_limit_at_1_khz(results, generator, path):
    _, trajectory = results(generator, path)
    assert np.max(np.abs(trajectory.velocities) / LIMITS.velocity) <= 1.0 + SLACK
    assert np.max(np.abs(trajectory.accelerations) / LIMITS.acceleration) <= 1.0 + SLACK
    assert np.all(trajectory.positions >= LIMITS.position_lower)
    assert np.all(trajectory.positions <= LIMITS.position_upper)
    # the samples are consistent: positions integrate the velocities
    mean_velocity = np.diff(trajectory.positions, axis=0) / 0.001
    assert np.max(np.abs(mean_velocity) / LIMITS.velocity) <= 1.0 + SLACK


@pytest.mark.parametrize("generator, path", CASES)
def test_the_continuous_motion_keeps_the_limits_between_samples(results, generator, path):
    plugin, _ = results(generator, path)
    timed = plugin.time_path(prepare(PATHS[path], LIMITS))
    times = np.random.default_rng(1).uniform(0.0, timed.duration, 20_000)
    _, velocities, accelerations = timed.evaluate(times)
    assert np.max(np.abs(velocities) / LIMITS.velocity) <= 1.0 + SLACK
    assert np.max(np.abs(accelerations) / LIMITS.acceleration) <= 1.0 + SLACK


@pytest.mark.parametrize("generator, path", CASES)
def test_passes_through_every_waypoint(results, generator, path):
    plugin, trajectory = results(generator, path)
    timed = plugin.time_path(prepare(PATHS[path], LIMITS))
    positions, _, _ = timed.evaluate(timed.waypoint_times)
    # toppra and spline_scaling interpolate: exactly; ruckig ends each segment on its waypoint
    assert np.max(np.abs(positions - PATHS[path])) <= (1e-9 if generator != "ruckig" else 1e-8)
    # the samples on either side of each waypoint's time bracket it within a sample's motion
    index = np.searchsorted(trajectory.times, trajectory.waypoint_times).clip(0, len(trajectory.times) - 1)
    assert np.all(np.abs(trajectory.positions[index] - PATHS[path]) <= LIMITS.velocity * 0.001 + 1e-9)


def test_ruckig_keeps_the_jerk_limit_and_the_segment_boxes(results):
    plugin, trajectory = results("ruckig", "50 points")
    jerk = np.diff(trajectory.accelerations, axis=0) / 0.001  # |da| <= j dt whatever happens between samples
    assert np.max(np.abs(jerk) / (LIMITS.acceleration * JERK_RATIO)) <= 1.0 + SLACK
    waypoints, times = PATHS["50 points"], trajectory.waypoint_times
    tolerance = plugin.overshoot_tolerance_rad
    for k in range(len(waypoints) - 1):
        inside = (trajectory.times >= times[k]) & (trajectory.times <= times[k + 1])
        low = np.minimum(waypoints[k], waypoints[k + 1]) - tolerance - 1e-9
        high = np.maximum(waypoints[k], waypoints[k + 1]) + tolerance + 1e-9
        assert np.all(trajectory.positions[inside] >= low) and np.all(trajectory.positions[inside] <= high)


@pytest.mark.parametrize("generator", GENERATORS)
def test_half_the_velocity_and_a_quarter_of_the_acceleration_take_twice_as_long(results, generator):
    _, full = results(generator, "50 points")
    slow_limits = scaled(LIMITS, 0.5, 0.25)
    _, slow = results(generator, "50 points", slow_limits)
    assert np.max(np.abs(slow.velocities) / slow_limits.velocity) <= 1.0 + SLACK
    assert np.max(np.abs(slow.accelerations) / slow_limits.acceleration) <= 1.0 + SLACK
    if generator == "ruckig":  # the jerk limit follows the acceleration (x 1/4, not the 1/8 of a time scaling)
        assert full.duration < slow.duration <= 2.0 * full.duration * 1.001
    else:  # the same motion, slowed by exactly 2 (up to the sampling's rounding)
        assert slow.duration == pytest.approx(2.0 * full.duration, rel=2e-3)


@pytest.mark.parametrize("generator", GENERATORS)
def test_velocity_scaling_alone_bounds_the_speed(generator):
    limits = scaled(LIMITS, 0.3, 1.0)
    trajectory = make(GENERATORS[generator]).generate(PATHS["3 points"], limits, 0.001)
    assert np.max(np.abs(trajectory.velocities) / LIMITS.velocity) <= 0.3 * (1.0 + SLACK)


@pytest.mark.parametrize("generator", GENERATORS)
def test_duplicate_points_are_dropped(generator):
    waypoints = PATHS["3 points"]
    repeated = waypoints[[0, 0, 1, 1, 1, 2, 2]]
    plugin = make(GENERATORS[generator])
    once, twice = plugin.generate(waypoints, LIMITS, 0.004), plugin.generate(repeated, LIMITS, 0.004)
    assert twice.duration == pytest.approx(once.duration, rel=1e-9)
    assert np.allclose(twice.positions, once.positions, atol=1e-12)
    assert len(twice.waypoint_times) == 7
    assert twice.waypoint_times[0] == twice.waypoint_times[1] and twice.waypoint_times[2] == twice.waypoint_times[4]
    still = plugin.generate(waypoints[[1, 1, 1]], LIMITS, 0.004)  # nothing to do: one sample at rest
    assert len(still.times) == 1 and still.duration == 0.0 and np.array_equal(still.positions[0], waypoints[1])


@pytest.mark.parametrize("generator", GENERATORS)
def test_the_default_period_is_the_4_ms_control_cycle(generator):
    trajectory = make(GENERATORS[generator]).generate(PATHS["2 points"], LIMITS)
    assert np.allclose(np.diff(trajectory.times), 0.004)
    faster = make(GENERATORS[generator], sample_period_s=0.01).generate(PATHS["2 points"], LIMITS)
    assert np.allclose(np.diff(faster.times), 0.01)


def test_toppra_is_within_1_percent_of_the_time_optimal_bound(results):
    waypoints = PATHS["50 points"]
    _, trajectory = results("toppra", "50 points")
    path = SplinePath(waypoints, LIMITS.position_lower, LIMITS.position_upper)
    assert not path.shape_preserving
    bound = minimum_duration(path, LIMITS.velocity, LIMITS.acceleration, points=20_000)
    assert bound * (1.0 - 1e-3) <= trajectory.duration <= bound * 1.01


def test_spline_scaling_and_ruckig_are_not_faster_than_toppra(results):
    toppra = results("toppra", "50 points")[1].duration
    assert results("spline_scaling", "50 points")[1].duration >= toppra
    assert results("ruckig", "50 points")[1].duration >= toppra * 0.99  # another path between waypoints


def test_a_straight_segment_takes_the_trapezoid_time():
    # one joint 2 rad at 1 rad/s, 2 rad/s^2: accelerate 0.5 s, cruise 1.5 s, decelerate 0.5 s
    limits = TimingLimits(np.array([1.0, 10.0]), np.array([2.0, 100.0]))
    waypoints = np.array([[0.0, 0.0], [2.0, 0.0]])
    path = SplinePath(waypoints)
    assert minimum_duration(path, limits.velocity, limits.acceleration) == pytest.approx(2.5, rel=1e-4)
    assert make(Toppra).generate(waypoints, limits, 0.001).duration == pytest.approx(2.5, rel=2e-3)
    assert make(SplineScaling).generate(waypoints, limits, 0.001).duration >= 2.5


@pytest.mark.parametrize("generator", GENERATORS)
def test_positions_stay_within_the_limits_where_the_spline_would_overshoot(generator):
    # joint 2 (a2, upper limit 0.785 rad) rises to its limit and turns back: a C2 spline swings past
    limits = LIMITS
    waypoints = np.tile(np.array([0.0, -1.0, 1.0, 0.0, 0.5, 0.0]), (5, 1))
    waypoints[:, 1] = [-1.0, 0.2, limits.position_upper[1], 0.2, -1.0]
    waypoints[:, 0] = [0.0, 0.3, 0.5, 0.9, 1.0]
    free = SplinePath(waypoints)
    assert free.position_range()[1][1] > limits.position_upper[1] + 1e-3  # it would overshoot
    path = SplinePath(waypoints, limits.position_lower, limits.position_upper)
    assert path.shape_preserving == (1,)
    assert path.position_range()[1][1] <= limits.position_upper[1] + 1e-12
    trajectory = make(GENERATORS[generator]).generate(waypoints, limits, 0.001)
    assert np.all(trajectory.positions <= limits.position_upper + 1e-12)
    assert np.max(np.abs(trajectory.velocities) / limits.velocity) <= 1.0 + SLACK
    assert np.max(np.abs(trajectory.accelerations) / limits.acceleration) <= 1.0 + SLACK


def test_a_rough_path_keeps_the_limits_too():
    waypoints = smooth_path(3, 50, noise_rad=0.02)
    for cls in GENERATORS.values():
        trajectory = make(cls).generate(waypoints, LIMITS, 0.001)
        assert np.max(np.abs(trajectory.velocities) / LIMITS.velocity) <= 1.0 + SLACK
        assert np.max(np.abs(trajectory.accelerations) / LIMITS.acceleration) <= 1.0 + SLACK


@pytest.mark.parametrize(
    "waypoints, code",
    [
        (np.zeros((0, 6)), ErrorCode.INVALID_REQUEST),
        (np.zeros((1, 6)), ErrorCode.INVALID_REQUEST),
        (np.array([[0.0] * 6, [np.nan] + [0.0] * 5]), ErrorCode.INVALID_JOINT_VALUES),
        (np.array([[0.0] * 6, [np.inf] + [0.0] * 5]), ErrorCode.INVALID_JOINT_VALUES),
        (np.array([[0.0] * 6, [4.0] + [0.0] * 5]), ErrorCode.JOINT_LIMITS_VIOLATED),
        (np.zeros((3, 5)), ErrorCode.INVALID_REQUEST),  # 5 joints for 6 limits
        ([[0.0] * 6, [0.0] * 5], ErrorCode.INVALID_REQUEST),  # ragged
    ],
)
@pytest.mark.parametrize("generator", GENERATORS)
def test_bad_paths_are_refused_with_a_specific_code(generator, waypoints, code):
    with pytest.raises(SarathiError) as error:
        make(GENERATORS[generator]).generate(waypoints, LIMITS)
    assert error.value.code == code and error.value.hint


@pytest.mark.parametrize("generator", GENERATORS)
def test_bad_limits_are_refused(generator):
    bad = TimingLimits(LIMITS.velocity * 0.0, LIMITS.acceleration)
    with pytest.raises(SarathiError) as error:
        make(GENERATORS[generator]).generate(PATHS["2 points"], bad)
    assert error.value.code == ErrorCode.INVALID_REQUEST


def test_spline_scaling_can_limit_the_jerk_too():
    waypoints = PATHS["50 points"]
    free = make(SplineScaling).generate(waypoints, LIMITS, 0.001)
    jerk_limit = LIMITS.acceleration * 2.0  # tight enough to bind
    limited = make(SplineScaling, jerk_ratio=2.0).generate(waypoints, LIMITS, 0.001)
    jerk = np.abs(np.diff(limited.accelerations, axis=0)) / 0.001
    assert np.max(jerk / jerk_limit) <= 1.0 + SLACK
    assert np.max(np.abs(np.diff(free.accelerations, axis=0)) / 0.001 / jerk_limit) > 1.0
    assert limited.duration > free.duration
