"""The three interpolators on the KR5's arm: set-points every period, exact ends at rest, within
the limits, continuous; cubic exact at the knots, trapezoidal near them, ruckig jerk-limited (and
how far it passes from the knots); clear errors for bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from interpolator_testing import arm_limits, check_set_points, path, plugin, timed
from sarathi_control.interpolator.cubic import Cubic, cubic_extents, cubic_peaks, cubic_through
from sarathi_control.interpolator.interface import JointLimits, TimedTrajectory
from sarathi_control.interpolator.jerk_limited import Ruckig
from sarathi_control.interpolator.sampling import check_request
from sarathi_control.interpolator.trapezoidal import LspbMotion, Trapezoidal, lspb_durations
from sarathi_core.framework.errors import ErrorCode, SarathiError

PLUGINS = {"cubic": Cubic, "trapezoidal": Trapezoidal, "ruckig": Ruckig}
LIMITS = arm_limits()
PERIOD = 0.004


def coarse() -> TimedTrajectory:
    """Five knots a second apart, positions only (what a user might write by hand)."""
    return TimedTrajectory(np.arange(5.0), path(11, 5))


CASES = {
    "toppra at 50 ms": lambda: timed("toppra"),
    "toppra at 4 ms": lambda: timed("toppra", period_s=0.004),
    "spline_scaling at 50 ms": lambda: timed("spline_scaling"),
    "ruckig timing at 50 ms": lambda: timed("ruckig"),
    "5 knots without velocities": coarse,
}


@pytest.fixture(scope="module")
def results():
    """Each plugin's set-points of each case, computed once."""
    cache = {}

    def get(method: str, case: str, period_s: float = PERIOD):
        key = (method, case, period_s)
        if key not in cache:
            trajectory = CASES[case]()
            cache[key] = trajectory, plugin(PLUGINS[method]).interpolate(trajectory, LIMITS, period_s)
        return cache[key]

    return get


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("method", PLUGINS)
def test_set_points_every_period_exact_ends_at_rest_within_the_limits_continuous(results, method, case):
    trajectory, set_points = results(method, case)
    check_set_points(set_points, trajectory, LIMITS, PERIOD)
    assert set_points.duration >= trajectory.duration * (1.0 - 1e-9) - PERIOD


@pytest.mark.parametrize("method", PLUGINS)
def test_the_period_is_the_requested_one(results, method):
    trajectory, set_points = results(method, "spline_scaling at 50 ms", 0.012)
    check_set_points(set_points, trajectory, LIMITS, 0.012)


@pytest.mark.parametrize("method", PLUGINS)
def test_a_trajectory_of_one_knot_is_one_set_point_at_rest(method):
    one = TimedTrajectory(np.zeros(1), path(1, 1))
    set_points = plugin(PLUGINS[method]).interpolate(one, LIMITS, PERIOD)
    assert set_points.times.tolist() == [0.0] and np.array_equal(set_points.positions, one.positions)
    assert not set_points.velocities.any() and not set_points.accelerations.any()


# ------------------------------------------------------------------------------------------------ cubic
def test_cubic_reaches_every_knot_at_its_time_with_its_velocity():
    trajectory = timed("toppra", scaling=0.5)  # timed at half the limits: the cubic needs no slowing
    set_points = plugin(Cubic).interpolate(trajectory, LIMITS, 0.005)  # 10 set-points per knot
    knots = np.searchsorted(set_points.times, trajectory.times - 1e-9)
    assert np.allclose(set_points.times[knots], trajectory.times, rtol=0.0, atol=1e-9)
    assert np.max(np.abs(set_points.positions[knots] - trajectory.positions)) <= 1e-12
    assert np.max(np.abs(set_points.velocities[knots] - trajectory.velocities)) <= 1e-9
    assert set_points.duration == trajectory.duration


def test_cubic_without_velocities_is_the_c2_spline_at_rest_at_both_ends():
    trajectory = coarse()
    set_points = plugin(Cubic).interpolate(trajectory, LIMITS, 0.01)  # within the limits: at the knots' times
    knots = np.rint(trajectory.times / 0.01).astype(int)
    assert np.max(np.abs(set_points.positions[knots] - trajectory.positions)) <= 1e-12
    assert not set_points.velocities[0].any() and not set_points.velocities[-1].any()
    motion = plugin(Cubic).motion(*check_request(trajectory, LIMITS, 0.01), 0.01)
    inner = trajectory.times[1:-1]
    _, _, before = motion.evaluate(inner - 1e-9)
    _, _, after = motion.evaluate(inner + 1e-9)
    assert np.max(np.abs(after - before)) <= 1e-6  # C2: no acceleration jumps at the knots


def test_cubic_slows_uniformly_where_it_would_exceed_a_limit_or_refuses():
    trajectory = timed("toppra")  # at the limits: a cubic between its knots asks more
    motion = plugin(Cubic).motion(*check_request(trajectory, LIMITS, PERIOD), PERIOD)
    assert 1.0 < motion.stretch < 1.5
    q, v, _ = motion.evaluate(trajectory.times * motion.stretch)  # the knots, at k x their times
    assert np.max(np.abs(q - trajectory.positions)) <= 1e-12
    assert np.max(np.abs(v - trajectory.velocities / motion.stretch)) <= 1e-9
    set_points = plugin(Cubic).interpolate(trajectory, LIMITS, PERIOD)
    check_set_points(set_points, trajectory, LIMITS, PERIOD)
    assert set_points.duration == pytest.approx(trajectory.duration * motion.stretch)
    with pytest.raises(SarathiError) as refused:
        plugin(Cubic, slow_down=False).interpolate(trajectory, LIMITS, PERIOD)
    assert refused.value.code == ErrorCode.JOINT_LIMITS_VIOLATED and "slow_down" in refused.value.hint


def test_the_cubics_peaks_and_extents_are_exact():
    rng = np.random.default_rng(5)
    knots = TimedTrajectory(
        np.cumsum(np.r_[0.0, rng.uniform(0.05, 0.5, 9)]), rng.normal(0.0, 1.0, (10, 3)), rng.normal(0.0, 3.0, (10, 3))
    )
    spline = cubic_through(knots)
    t = np.linspace(0.0, knots.duration, 200_001)
    velocity, acceleration = cubic_peaks(spline)
    for peak, sampled in (
        (velocity, np.max(np.abs(spline(t, 1)), axis=0)),
        (acceleration, np.max(np.abs(spline(t, 2)), axis=0)),
    ):  # sampled: a hair below
        assert np.all(peak >= sampled * (1.0 - 1e-12)) and np.allclose(peak, sampled, rtol=1e-3)
    lowest, highest = cubic_extents(spline)
    interval = np.clip(np.searchsorted(knots.times, t, side="right") - 1, 0, 8)
    q = spline(t)
    for k in range(9):
        inside = np.vstack([q[interval == k], knots.positions[k : k + 2]])  # with both ends
        assert np.all(lowest[k] <= inside.min(axis=0) + 1e-12) and np.allclose(lowest[k], inside.min(axis=0), atol=1e-6)
        assert np.all(highest[k] >= inside.max(axis=0) - 1e-12) and np.allclose(
            highest[k], inside.max(axis=0), atol=1e-6
        )


# ------------------------------------------------------------------------------------------ trapezoidal
def knot_distances(trajectory: TimedTrajectory, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """The LSPB's knot times (s) and how far it passes from each knot at its time (rad, per knot)."""
    durations, blends = lspb_durations(trajectory.times, trajectory.positions, LIMITS, tolerance)
    times = np.concatenate(([0.0], np.cumsum(durations)))
    q, _, _ = LspbMotion(times, trajectory.positions, blends).evaluate(times)
    return times, np.max(np.abs(q - trajectory.positions), axis=1)


@pytest.mark.parametrize("tolerance", [0.001, 0.01, 0.05])
def test_trapezoidal_passes_every_knot_within_its_tolerance(tolerance):
    trajectory = coarse()
    times, distance = knot_distances(trajectory, tolerance)
    assert distance[0] == 0.0 and distance[-1] <= 1e-12 and np.all(distance <= tolerance * (1.0 + 1e-6))
    assert np.all(np.diff(times) >= np.diff(trajectory.times) * (1.0 - 1e-12))  # never earlier
    set_points = plugin(Trapezoidal, via_tolerance_rad=tolerance).interpolate(trajectory, LIMITS, PERIOD)
    check_set_points(set_points, trajectory, LIMITS, PERIOD)
    assert set_points.duration == pytest.approx(times[-1], abs=1e-9)


def test_trapezoidal_keeps_the_times_of_dense_knots_and_passes_them_closely():
    trajectory = timed("spline_scaling", period_s=0.004)
    times, distance = knot_distances(trajectory, Trapezoidal.parameters[0].default)
    # a blend between knots d apart passes within a d^2 / 8 of each
    assert np.max(distance) <= np.max(LIMITS.acceleration) * 0.004**2 / 8.0 * (1.0 + 1e-6)
    assert times[-1] <= trajectory.duration + 0.004  # only the start and stop lengthened


def test_trapezoidal_accelerates_at_the_limit_or_not_at_all_and_stays_within_the_knots(results):
    trajectory, set_points = results("trapezoidal", "toppra at 50 ms")
    a = np.abs(set_points.accelerations) / LIMITS.acceleration
    assert np.all((a < 1e-12) | (np.abs(a - 1.0) < 1e-9))
    assert np.all(set_points.positions >= trajectory.positions.min(axis=0) - 1e-12)
    assert np.all(set_points.positions <= trajectory.positions.max(axis=0) + 1e-12)


# ----------------------------------------------------------------------------------------------- ruckig
def test_ruckig_stays_within_the_jerk_limit(results):
    jerk_limit = LIMITS.acceleration * Ruckig.parameters[0].default
    for case in CASES:
        _, set_points = results("ruckig", case)
        jerk = np.diff(set_points.accelerations, axis=0) / np.diff(set_points.times)[:, None]
        assert np.max(np.abs(jerk[:-1]) / jerk_limit) <= 1.0 + 1e-6, case  # the last step stops at rest


def passing_distance(chain, trajectory: TimedTrajectory, step_s: float = 1e-4) -> float:
    """An independent measure of how far the motion passes from the knots, rad: for each knot the
    largest joint distance of the nearest state of the motion sampled every `step_s`, largest over
    knots (exact to what a joint moves in half a step)."""
    q, _, _ = chain.evaluate(np.arange(0.0, chain.duration + step_s, step_s))
    return max(float(np.min(np.max(np.abs(q - knot), axis=1))) for knot in trajectory.positions)


def test_ruckig_follows_a_jerk_limited_trajectory_exactly_and_reports_how_far_it_passes_the_knots():
    follower = plugin(Ruckig)
    report = []
    for case in ("ruckig timing at 50 ms", "spline_scaling at 50 ms", "toppra at 50 ms", "toppra at 4 ms"):
        trajectory = CASES[case]()
        chain = follower.motion(*check_request(trajectory, LIMITS, PERIOD), PERIOD)
        deviation = chain.deviation  # the follower's own measure, rad
        set_points = follower.interpolate(trajectory, LIMITS, PERIOD)
        report.append(
            f"{case}: {trajectory.duration:.2f} s -> {chain.duration:.2f} s "
            f"({chain.duration / trajectory.duration:.2f} x), {len(chain.segments)} targets of "
            f"{len(trajectory.times) - 1} knots, at most {deviation * 1000:.2f} mrad from a knot "
            f"(nearest state of the motion sampled every 0.1 ms: "
            f"{passing_distance(chain, trajectory) * 1000:.2f} mrad)"
        )
        assert deviation <= Ruckig.parameters[3].default, report[-1]
        assert passing_distance(chain, trajectory) <= deviation + float(np.max(LIMITS.velocity)) * 5e-5, report[-1]
        check_set_points(set_points, trajectory, LIMITS, PERIOD)
        if case.startswith("ruckig"):  # jerk-limited within the same limits: every knot, on time
            assert chain.targets.tolist() == list(range(1, len(trajectory.times)))
            assert chain.duration == pytest.approx(trajectory.duration, abs=1e-9) and deviation == 0.0
            assert np.allclose(chain.arrivals, trajectory.times[1:], rtol=0.0, atol=1e-9)
    print("\nruckig interpolator on the KR5:\n  " + "\n  ".join(report))


def test_ruckig_jerk_limit_is_its_parameter_or_the_requests():
    trajectory = timed("spline_scaling")
    gentle = plugin(Ruckig, jerk_ratio=2.0).interpolate(trajectory, LIMITS, PERIOD)
    jerk = np.abs(np.diff(gentle.accelerations, axis=0)[:-1]) / PERIOD
    assert np.max(jerk / (LIMITS.acceleration * 2.0)) <= 1.0 + 1e-6
    given = JointLimits(LIMITS.velocity, LIMITS.acceleration, LIMITS.acceleration * 3.0)
    explicit = plugin(Ruckig).interpolate(trajectory, given, PERIOD)
    jerk = np.abs(np.diff(explicit.accelerations, axis=0)[:-1]) / PERIOD
    assert np.max(jerk / given.jerk) <= 1.0 + 1e-6 and np.max(jerk / given.jerk) > 0.5


def test_a_changed_parameter_takes_effect_at_once():
    trapezoidal = plugin(Trapezoidal)
    before = trapezoidal.interpolate(coarse(), LIMITS, PERIOD).duration
    trapezoidal.on_parameter_changed("via_tolerance_rad", 0.0005)
    assert trapezoidal.interpolate(coarse(), LIMITS, PERIOD).duration > before


# ----------------------------------------------------------------------------------------------- errors
def bad_requests():
    good = timed("spline_scaling")
    q, v = good.positions, good.velocities
    nan = q.copy()
    nan[3, 2] = math.nan
    backwards = good.times.copy()
    backwards[5] = backwards[4]
    return {
        "no knots": (
            TimedTrajectory(np.zeros(0), np.zeros((0, 6))),
            LIMITS,
            PERIOD,
            ErrorCode.INVALID_REQUEST,
            "no knots",
        ),
        "times not increasing": (TimedTrajectory(backwards, q, v), LIMITS, PERIOD, ErrorCode.INVALID_REQUEST, "knot 6"),
        "not starting at 0": (
            TimedTrajectory(good.times + 0.1, q, v),
            LIMITS,
            PERIOD,
            ErrorCode.INVALID_REQUEST,
            "starts at",
        ),
        "NaN position": (
            TimedTrajectory(good.times, nan, v),
            LIMITS,
            PERIOD,
            ErrorCode.INVALID_JOINT_VALUES,
            "knot 4, joint 3",
        ),
        "NaN time": (
            TimedTrajectory(np.array([0.0, math.nan]), q[:2]),
            LIMITS,
            PERIOD,
            ErrorCode.INVALID_JOINT_VALUES,
            "finite",
        ),
        "positions for other times": (
            TimedTrajectory(good.times, q[:-1]),
            LIMITS,
            PERIOD,
            ErrorCode.INVALID_REQUEST,
            "shape",
        ),
        "velocities of another shape": (
            TimedTrajectory(good.times, q, v[:, :5]),
            LIMITS,
            PERIOD,
            ErrorCode.INVALID_REQUEST,
            "velocities",
        ),
        "limits of another robot": (
            good,
            JointLimits(LIMITS.velocity[:5], LIMITS.acceleration[:5]),
            PERIOD,
            ErrorCode.INVALID_REQUEST,
            "velocity limits",
        ),
        "a zero limit": (
            good,
            JointLimits(LIMITS.velocity, LIMITS.acceleration * 0.0),
            PERIOD,
            ErrorCode.INVALID_REQUEST,
            "acceleration limits",
        ),
        "period 0": (good, LIMITS, 0.0, ErrorCode.INVALID_REQUEST, "period"),
        "negative period": (good, LIMITS, -0.004, ErrorCode.INVALID_REQUEST, "period"),
        "NaN period": (good, LIMITS, math.nan, ErrorCode.INVALID_REQUEST, "period"),
        "too many set-points": (good, LIMITS, 1e-9, ErrorCode.INVALID_REQUEST, "set-points"),
    }


BAD = bad_requests()


@pytest.mark.parametrize("what", BAD)
@pytest.mark.parametrize("method", PLUGINS)
def test_bad_input_is_refused_with_its_reason_and_a_hint(method, what):
    trajectory, limits, period, code, words = BAD[what]
    with pytest.raises(SarathiError) as refused:
        plugin(PLUGINS[method]).interpolate(trajectory, limits, period)
    assert refused.value.code == code and words in refused.value.message and refused.value.hint, (
        f"{refused.value.code!r}: {refused.value}"
    )
