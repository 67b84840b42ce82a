"""The kalman estimator's filter on synthetic signals (no ROS): accuracy, confidence, robust input."""

from __future__ import annotations

import logging
import pathlib
import time

import numpy as np
import pytest

from sarathi_core.estimator.interface import JointSample, RejectedSample
from sarathi_core.estimator.kalman import JointKalmanFilter, KalmanEstimator, KalmanOptions, SampleOutcome
from sarathi_core.framework.errors import ParameterError
from sarathi_core.framework.plugins import PluginContext

PERIOD_S = 0.004  # the arm server's 250 Hz
NAMES = tuple(f"j{i}" for i in range(13))
NOISE_RAD = 1e-3


class Sinusoids:
    """13 joints, q_i(t) = a_i sin(w_i t + p_i) + c_i, with seeded parameters; rad, rad/s."""

    def __init__(self, seed: int = 3) -> None:
        rng = np.random.default_rng(seed)
        self.amplitude = rng.uniform(0.2, 1.0, len(NAMES))
        self.omega = 2 * np.pi * rng.uniform(0.2, 1.0, len(NAMES))
        self.phase = rng.uniform(0, 2 * np.pi, len(NAMES))
        self.offset = rng.uniform(-1, 1, len(NAMES))
        self.rng = rng

    def position(self, t: float) -> np.ndarray:
        return self.amplitude * np.sin(self.omega * t + self.phase) + self.offset

    def velocity(self, t: float) -> np.ndarray:
        return self.amplitude * self.omega * np.cos(self.omega * t + self.phase)

    def sample(self, t: float, noise: float = NOISE_RAD) -> JointSample:
        return JointSample(t, NAMES, self.position(t) + self.rng.normal(0.0, noise, len(NAMES)))


def run(kalman: JointKalmanFilter, signal: Sinusoids, start_s: float, count: int):
    """Feed `count` samples every PERIOD_S from `start_s`; the steps."""
    return [kalman.update(signal.sample(start_s + k * PERIOD_S)) for k in range(count)]


def noisy_filter(**options) -> JointKalmanFilter:
    return JointKalmanFilter(KalmanOptions(measurement_noise_rad=NOISE_RAD, **options))


def test_velocity_of_a_noisy_sinusoid_is_far_better_than_finite_differences():
    signal, kalman = Sinusoids(), noisy_filter()
    times = 1.0 + PERIOD_S * np.arange(1000)  # 4 s
    samples = [signal.sample(t) for t in times]
    steps = [kalman.update(s) for s in samples]
    assert [s.outcome for s in steps[:2]] == [SampleOutcome.RESTARTED, SampleOutcome.FILTERED]
    settled = slice(125, None)  # after 0.5 s
    truth_v = np.array([signal.velocity(t) for t in times])[settled]
    truth_q = np.array([signal.position(t) for t in times])[settled]
    velocity = np.array([s.estimate.velocity for s in steps])[settled]
    position = np.array([s.estimate.position for s in steps])[settled]
    raw = np.array([s.positions for s in samples])
    differences = np.diff(raw, axis=0)[settled.start - 1 :] / PERIOD_S  # backward differences at each sample
    rms = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    kalman_v, finite_v = rms(velocity - truth_v), rms(differences - truth_v)
    assert finite_v > 0.3  # sqrt(2) * 1 mrad / 4 ms = 0.35 rad/s
    assert kalman_v < 0.2 * finite_v, (kalman_v, finite_v)
    assert rms(position - truth_q) < 0.8 * rms(raw[settled] - truth_q)  # positions are better too


def test_the_position_variance_settles_below_the_measurement_variance():
    kalman = noisy_filter()
    steps = run(kalman, Sinusoids(), 0.0, 750)
    variance = np.array([s.estimate.position_variance for s in steps])
    assert np.all(variance > 0) and np.all(np.isfinite(variance))
    assert np.allclose(variance, variance[:, :1])  # one model for every joint
    settled = variance[-250:, 0]  # the last second
    assert np.ptp(settled) < 1e-3 * settled[-1]  # settled
    assert settled[-1] < 0.8 * NOISE_RAD**2
    velocity_variance = steps[-1].estimate.velocity_variance
    differences_variance = 2 * NOISE_RAD**2 / PERIOD_S**2
    assert np.all(velocity_variance > 0) and np.all(velocity_variance < 0.1 * differences_variance)
    assert steps[0].estimate.velocity_variance[0] > 10 * velocity_variance[0]  # restart: little known


def test_missed_samples_are_bridged_by_prediction_grow_the_variance_and_are_counted():
    signal, kalman = Sinusoids(), noisy_filter()
    steady = run(kalman, signal, 0.0, 300)[-1].estimate
    assert steady.samples_dropped == 0 and kalman.period_s == pytest.approx(PERIOD_S)
    gap = kalman.update(signal.sample(299 * PERIOD_S + 6 * PERIOD_S))  # 5 samples lost
    assert gap.outcome is SampleOutcome.BRIDGED and gap.estimate.samples_dropped == 5
    assert np.all(gap.estimate.position_variance > 1.2 * steady.position_variance)
    assert np.all(gap.estimate.velocity_variance > 1.1 * steady.velocity_variance)
    truth = signal.position(305 * PERIOD_S)
    assert np.max(np.abs(gap.estimate.position - truth)) < 5 * NOISE_RAD  # followed the motion across it
    after = kalman.update(signal.sample(306 * PERIOD_S))
    assert after.outcome is SampleOutcome.FILTERED and after.estimate.samples_dropped == 0
    assert np.all(after.estimate.position_variance < gap.estimate.position_variance)


def test_reordered_duplicate_nan_and_malformed_samples_are_counted_and_change_nothing():
    signal = Sinusoids()
    kalman, reference = noisy_filter(), noisy_filter()
    stream = [signal.sample(k * PERIOD_S) for k in range(100)]
    for sample in stream:
        kalman.update(sample)
        reference.update(sample)
    last = stream[-1]
    bad = [
        (JointSample(last.stamp_s - PERIOD_S, NAMES, last.positions + 0.1), SampleOutcome.STALE),  # reordered
        (JointSample(last.stamp_s, NAMES, last.positions), SampleOutcome.STALE),  # duplicate
        (JointSample(last.stamp_s + PERIOD_S, NAMES, np.full(13, np.nan)), SampleOutcome.INVALID),
        (JointSample(last.stamp_s + PERIOD_S, NAMES, np.r_[last.positions[:12], np.inf]), SampleOutcome.INVALID),
        (JointSample(last.stamp_s + PERIOD_S, NAMES, last.positions[:12]), SampleOutcome.INVALID),  # wrong length
        (JointSample(last.stamp_s + PERIOD_S, (), np.zeros(0)), SampleOutcome.INVALID),
        (JointSample(float("nan"), NAMES, last.positions), SampleOutcome.INVALID),
    ]
    for sample, outcome in bad:
        step = kalman.update(sample)
        assert step.outcome is outcome and step.estimate is None and step.reason, sample
    assert kalman.samples_dropped == len(bad)
    good = signal.sample(100 * PERIOD_S)
    got, expected = kalman.update(good), reference.update(good)
    assert got.outcome is SampleOutcome.FILTERED and got.estimate.samples_dropped == len(bad)
    assert expected.estimate.samples_dropped == 0
    for field in ("position", "velocity", "acceleration", "position_variance", "velocity_variance"):
        assert np.array_equal(getattr(got.estimate, field), getattr(expected.estimate, field)), field


def test_a_gap_beyond_the_limit_restarts_from_the_measurement():
    signal, kalman = Sinusoids(), noisy_filter(max_gap_s=0.1)
    run(kalman, signal, 0.0, 100)
    resumed = signal.sample(99 * PERIOD_S + 0.5)  # silent for 0.5 s
    step = kalman.update(resumed)
    assert step.outcome is SampleOutcome.RESTARTED and "0.500 s" in step.reason
    assert step.estimate.samples_dropped == round(0.5 / PERIOD_S) - 1
    assert np.array_equal(step.estimate.position, resumed.positions)
    assert np.all(step.estimate.velocity == 0.0)
    assert np.allclose(step.estimate.position_variance, NOISE_RAD**2)
    steps = run(kalman, signal, resumed.stamp_s + PERIOD_S, 250)  # converges again
    velocity_error = steps[-1].estimate.velocity - signal.velocity(steps[-1].estimate.stamp_s)
    assert np.max(np.abs(velocity_error)) < 0.2
    assert all(s.outcome is SampleOutcome.FILTERED for s in steps)


def test_new_joint_names_or_a_clock_that_went_back_restart():
    signal, kalman = Sinusoids(), noisy_filter()
    run(kalman, signal, 10.0, 50)
    other = tuple(reversed(NAMES))
    step = kalman.update(JointSample(10.0 + 50 * PERIOD_S, other, np.zeros(13)))
    assert step.outcome is SampleOutcome.RESTARTED and "names changed" in step.reason
    assert step.estimate.names == other and kalman.names == other
    back = kalman.update(JointSample(1.0, other, np.ones(13)))  # 9 s back: a restarted simulation
    assert back.outcome is SampleOutcome.RESTARTED and "went back" in back.reason
    assert np.array_equal(back.estimate.position, np.ones(13))
    assert kalman.update(JointSample(1.0 + PERIOD_S, other, np.ones(13))).outcome is SampleOutcome.FILTERED


def test_option_changes_take_effect_on_the_next_sample():
    signal = Sinusoids()
    a, b = noisy_filter(), noisy_filter()
    for k in range(200):
        sample = signal.sample(k * PERIOD_S)
        a.update(sample), b.update(sample)
    jump = JointSample(200 * PERIOD_S, NAMES, signal.position(200 * PERIOD_S) + 0.05)  # an outlier
    b.options = KalmanOptions(measurement_noise_rad=0.05)
    trusting, doubting = a.update(jump).estimate, b.update(jump).estimate
    assert np.all(np.abs(doubting.position - jump.positions) > np.abs(trusting.position - jump.positions) + 0.01)

    b.options = KalmanOptions(measurement_noise_rad=NOISE_RAD, max_gap_s=0.006)
    step = b.update(signal.sample(202 * PERIOD_S))  # 8 ms: now beyond the limit
    assert step.outcome is SampleOutcome.RESTARTED

    smooth, agile = noisy_filter(jerk_spectral_density=1.0), noisy_filter(jerk_spectral_density=1e6)
    for kalman in (smooth, agile):
        run(kalman, Sinusoids(), 0.0, 500)
    assert (
        smooth.update(signal.sample(2.0)).estimate.velocity_variance[0]
        < agile.update(signal.sample(2.0)).estimate.velocity_variance[0]
    )


def test_options_must_be_positive_and_finite():
    for bad in ({"measurement_noise_rad": 0.0}, {"jerk_spectral_density": -1.0}, {"max_gap_s": float("inf")}):
        with pytest.raises(ParameterError):
            KalmanOptions(**bad)


def plugin(**parameters) -> KalmanEstimator:
    instance = KalmanEstimator()
    values = {spec.name: spec.default for spec in KalmanEstimator.parameters} | parameters
    instance.configure(PluginContext("estimator", values, pathlib.Path("."), logging.getLogger("test")))
    instance.activate()
    return instance


def test_the_plugin_rejects_with_a_reason_tunes_live_and_resets():
    assert {s.name for s in KalmanEstimator.parameters} == {
        "measurement_noise_rad",
        "jerk_spectral_density",
        "max_gap_s",
    }
    estimator, signal = plugin(measurement_noise_rad=NOISE_RAD), Sinusoids()
    for k in range(100):
        estimate = estimator.update(signal.sample(k * PERIOD_S))
    with pytest.raises(RejectedSample, match="not finite"):
        estimator.update(JointSample(100 * PERIOD_S, NAMES, np.full(13, np.nan)))
    with pytest.raises(RejectedSample, match="before the last"):
        estimator.update(JointSample(estimate.stamp_s, NAMES, estimate.position))
    assert estimator.update(signal.sample(100 * PERIOD_S)).samples_dropped == 2

    estimator.on_parameter_changed("measurement_noise_rad", 0.02)
    estimator.on_parameter_changed("max_gap_s", 1)  # integers arrive from YAML too
    assert estimator.filter.options == KalmanOptions(0.02, KalmanOptions().jerk_spectral_density, 1.0)
    estimator.update(signal.sample(101 * PERIOD_S))
    assert estimator.filter.update(signal.sample(101 * PERIOD_S + 0.5)).outcome is SampleOutcome.BRIDGED

    estimator.reset()
    fresh = signal.sample(102 * PERIOD_S + 0.5)
    assert np.array_equal(estimator.update(fresh).position, fresh.positions)  # started afresh


def test_one_update_of_13_joints_costs_well_below_a_millisecond():
    signal, kalman = Sinusoids(), noisy_filter()
    samples = [signal.sample(k * PERIOD_S) for k in range(3000)]
    costs = []
    for sample in samples:
        began = time.perf_counter()
        kalman.update(sample)
        costs.append(time.perf_counter() - began)
    median = float(np.median(costs[500:]))
    print(f"kalman update, 13 joints: median {median * 1e6:.0f} us, p99 {np.percentile(costs[500:], 99) * 1e6:.0f} us")
    assert median < 0.3e-3


def test_the_batched_filter_computes_what_filterpy_computes_for_each_joint():
    """Jittered intervals, a gap that is bridged: state and variances as one filterpy KalmanFilter per joint."""
    from filterpy.common import Q_continuous_white_noise
    from filterpy.kalman import KalmanFilter

    from sarathi_core.estimator.kalman import INITIAL_ACCELERATION_STD_RAD_S2, INITIAL_VELOCITY_STD_RAD_S

    options = KalmanOptions(measurement_noise_rad=NOISE_RAD, jerk_spectral_density=250.0)
    ours, signal, rng = JointKalmanFilter(options), Sinusoids(seed=11), np.random.default_rng(5)
    reference = []
    for _ in NAMES:
        kf = KalmanFilter(dim_x=3, dim_z=1)
        kf.H = np.array([[1.0, 0.0, 0.0]])
        kf.R *= NOISE_RAD**2
        kf.P = np.diag([NOISE_RAD**2, INITIAL_VELOCITY_STD_RAD_S**2, INITIAL_ACCELERATION_STD_RAD_S2**2])
        reference.append(kf)
    t, previous = 0.5, None
    for k in range(400):
        sample = signal.sample(t)
        step = ours.update(sample)
        for j, kf in enumerate(reference):
            if previous is None:
                kf.x = np.array([sample.positions[j], 0.0, 0.0])
            else:
                dt = t - previous
                kf.predict(
                    F=np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]]),
                    Q=Q_continuous_white_noise(3, dt, options.jerk_spectral_density),
                )
                kf.update(sample.positions[j])
        estimate = step.estimate
        for name, got, want in (
            ("position", estimate.position, [kf.x[0] for kf in reference]),
            ("velocity", estimate.velocity, [kf.x[1] for kf in reference]),
            ("acceleration", estimate.acceleration, [kf.x[2] for kf in reference]),
            ("position variance", estimate.position_variance, [kf.P[0, 0] for kf in reference]),
            ("velocity variance", estimate.velocity_variance, [kf.P[1, 1] for kf in reference]),
            ("acceleration variance", estimate.acceleration_variance, [kf.P[2, 2] for kf in reference]),
        ):
            # rounding differs (the covariance starts over 10 decades): states to 1e-8 of a unit, variances to 1e-6
            tolerance = dict(rtol=1e-6, atol=0.0) if "variance" in name else dict(rtol=1e-6, atol=1e-8)
            np.testing.assert_allclose(got, np.ravel(want), **tolerance, err_msg=f"{name} at sample {k}")
        previous = t
        t += PERIOD_S * (3.0 if k == 200 else rng.uniform(0.8, 1.2))  # jitter, and two samples missed
    assert step.outcome is SampleOutcome.FILTERED
