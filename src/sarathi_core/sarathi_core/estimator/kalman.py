"""Joint state estimation with a Kalman filter (thesis 3.4), pure Python: filterpy's equations, batched.

Every joint is a constant-acceleration model — state position, velocity and
acceleration — driven by white jerk of spectral density `jerk_spectral_density`
(filterpy's ``Q_continuous_white_noise``, in closed form) and measured in position with noise of
standard deviation `measurement_noise_rad`. The joints are independent, so the n
filters are n 3x3 filters run side by side in numpy (state x (n, 3), covariance
P (n, 3, 3)), with filterpy's equations: predict x = F x, P = F P F' + Q; update
with H = [1 0 0] (filterpy's Joseph form, which reduces to P - h h' / S). A test checks
them against filterpy's ``KalmanFilter`` and ``Q_continuous_white_noise``. For 13 joints one update costs
about 0.06 ms; one 39-state filterpy ``KalmanFilter`` took 0.4 ms (10 % of a core at 250 Hz).

Transition and process noise are built for the actual interval between sample
stamps, so jitter is accounted for, and a gap (lost samples) is bridged by
predicting over it: the variances grow with the gap. Per sample, `update` decides:

- not one finite position per joint name, no joints, a stamp that is not finite:
  INVALID, rejected and counted;
- a stamp not after the last accepted one (reordered, duplicate, late): STALE,
  rejected and counted. A stamp more than `max_gap_s` before the last one means the
  source's clock went back (a restarted simulation or replay), and restarts instead;
- the first sample, other joint names, a gap longer than `max_gap_s`, or the first
  sample after `reset()`: RESTARTED, the state starts at the measured positions,
  with velocity and acceleration zero and wide (`INITIAL_*_STD`);
- otherwise FILTERED, or BRIDGED when samples were missed before it.

Missed samples are counted against the stream's own period (the median of recent
intervals): an interval of k periods (rounded) counts k - 1. So a sample that
arrives more than half a period late is counted as missed, although it is not.
The counts of rejected and missed samples since the previous estimate go into the
estimate's `samples_dropped`.

`KalmanEstimator` is the ``kalman`` plugin of group ``sarathi.estimators``: the filter
with its options as live parameters.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import time

import numpy as np

from sarathi_core.estimator.interface import (
    SAMPLES_DROPPED_MAX,
    EstimatorPlugin,
    JointSample,
    JointStateEstimate,
    RejectedSample,
)
from sarathi_core.framework.errors import ParameterError
from sarathi_core.framework.parameters import ParameterSpec

#: Standard deviation of a joint's velocity when the filter (re)starts, rad/s (above any KR5 joint's limit).
INITIAL_VELOCITY_STD_RAD_S = 10.0
#: Standard deviation of a joint's acceleration when the filter (re)starts, rad/s^2.
INITIAL_ACCELERATION_STD_RAD_S2 = 100.0
#: Intervals kept to learn the stream's period; it is learnt once this many are in.
_PERIOD_WINDOW = 32
_PERIOD_MIN_INTERVALS = 8


@dataclasses.dataclass(frozen=True)
class KalmanOptions:
    """Tunables of `JointKalmanFilter`.

    Attributes:
        measurement_noise_rad: standard deviation of a position measurement, rad
            (m for a prismatic joint).
        jerk_spectral_density: spectral density of the white jerk that drives each
            joint, rad^2/s^5: larger follows changes of acceleration faster, smaller
            smooths more.
        max_gap_s: a longer gap between sample stamps restarts the filter from the
            sample instead of predicting over it, s.
    """

    measurement_noise_rad: float = 1e-4
    jerk_spectral_density: float = 1e3
    max_gap_s: float = 0.1

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ParameterError(
                    f"KalmanOptions.{field.name} must be a positive finite number, got {value!r}",
                    hint="see the option's unit in the KalmanOptions docstring",
                )


class SampleOutcome(enum.Enum):
    """What `JointKalmanFilter.update` did with a sample."""

    FILTERED = "filtered"
    BRIDGED = "bridged"  # samples were missed before it: predicted over the gap, then filtered
    RESTARTED = "restarted"  # the state starts again at this sample
    INVALID = "invalid"  # rejected: not one finite position per joint
    STALE = "stale"  # rejected: not newer than the last accepted sample

    @property
    def accepted(self) -> bool:
        return self not in (SampleOutcome.INVALID, SampleOutcome.STALE)


@dataclasses.dataclass(frozen=True)
class FilterStep:
    """The result of one `JointKalmanFilter.update`.

    Attributes:
        outcome: what was done with the sample.
        estimate: the estimate at the sample's stamp; None if the sample was rejected.
        reason: why the sample was rejected or the filter restarted ('' otherwise).
    """

    outcome: SampleOutcome
    estimate: JointStateEstimate | None
    reason: str = ""


def _white_jerk(dt: float, spectral_density: float) -> np.ndarray:
    """Process noise of one joint over dt seconds, (3, 3): filterpy's ``Q_continuous_white_noise(3, dt,
    spectral_density)`` in closed form (filterpy's builds it through scipy's block_diag: 0.2 ms a call)."""
    d2 = dt * dt
    d3 = d2 * dt
    return spectral_density * np.array(
        [[d3 * d2 / 20.0, d2 * d2 / 8.0, d3 / 6.0], [d2 * d2 / 8.0, d3 / 3.0, d2 / 2.0], [d3 / 6.0, d2 / 2.0, dt]]
    )


def _transition(dt: float) -> np.ndarray:
    """Constant-acceleration transition over dt seconds, one joint, (3, 3)."""
    return np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])


class JointKalmanFilter:
    """A constant-acceleration Kalman filter for every joint of a stream of samples.

    A step API: `update(sample)` folds in one sample and returns a `FilterStep`.
    `options` may be replaced at any time; the next sample uses the new values.
    """

    def __init__(self, options: KalmanOptions | None = None) -> None:
        self.options = options or KalmanOptions()
        self._names: tuple[str, ...] = ()
        self._x: np.ndarray | None = None  # per joint [q, dq, ddq], (n, 3)
        self._P: np.ndarray | None = None  # per joint covariance, (n, 3, 3)
        self._last_stamp_s: float | None = None
        self._restart_reason = "first sample"
        self._dropped = 0
        self._intervals = np.zeros(_PERIOD_WINDOW)
        self._interval_count = 0
        self._period_s: float | None = None

    # ----------------------------------------------------------------- state
    @property
    def names(self) -> tuple[str, ...]:
        """Joints of the current estimate (empty before the first sample)."""
        return self._names

    @property
    def period_s(self) -> float | None:
        """The stream's period as learnt from recent intervals, s; None until known."""
        return self._period_s

    @property
    def samples_dropped(self) -> int:
        """Samples missed or rejected since the last estimate."""
        return self._dropped

    def reset(self, reason: str = "reset") -> None:
        """Forget the state; the next accepted sample restarts the filter."""
        self._x = self._P = None
        self._restart_reason = reason

    # ------------------------------------------------------------------ step
    def update(self, sample: JointSample) -> FilterStep:
        """Fold in one sample (stamp_s in s, positions shape (n,) in rad or m)."""
        options = self.options  # one set of values for the whole step
        names = tuple(sample.names)
        z = np.asarray(sample.positions, dtype=float)
        reason = self._invalid(sample.stamp_s, names, z)
        if reason:
            return self._reject(SampleOutcome.INVALID, reason)
        stamp = float(sample.stamp_s)
        outcome = SampleOutcome.FILTERED
        if names != self._names:
            self._names = names
            self._forget_period()
            if self._x is not None:
                self.reset(f"the joint names changed to {', '.join(names)}")
        elif self._last_stamp_s is not None:
            dt = stamp - self._last_stamp_s
            if dt <= 0.0 and -dt <= options.max_gap_s:
                return self._reject(
                    SampleOutcome.STALE,
                    f"a sample stamped {-dt * 1e3:.3f} ms before the last one (reordered, duplicate or late)",
                )
            if dt < 0.0:
                self._forget_period()
                self.reset(f"the stamps went back by {-dt:.3f} s (a restarted source?)")
            elif self._x is not None:
                missed = self._count_missed(dt)
                if dt > options.max_gap_s:
                    self._dropped = min(SAMPLES_DROPPED_MAX, self._dropped + missed)
                    self.reset(f"no sample for {dt:.3f} s (max_gap_s {options.max_gap_s:g})")
                else:
                    self._learn_interval(dt)
                    self._dropped = min(SAMPLES_DROPPED_MAX, self._dropped + missed)
                    outcome = SampleOutcome.BRIDGED if missed else SampleOutcome.FILTERED
                    self._predict(_transition(dt), _white_jerk(dt, options.jerk_spectral_density))
        self._last_stamp_s = stamp
        reason = ""
        if self._x is None:
            self._start(z, options)
            outcome, reason = SampleOutcome.RESTARTED, self._restart_reason
        else:
            self._update(z, options.measurement_noise_rad**2)
        return FilterStep(outcome, self._estimate(stamp), reason)

    def _state(self) -> tuple[np.ndarray, np.ndarray]:
        """(x (n, 3), P (n, 3, 3)) of the running filter; RuntimeError before `_start`."""
        if self._x is None or self._P is None:
            raise RuntimeError("the filter's state is read before its first sample started it")
        return self._x, self._P

    def _predict(self, F: np.ndarray, Q: np.ndarray) -> None:
        """Every joint over one interval: F, Q (3, 3) shared by all joints."""
        x, P = self._state()
        self._x = x @ F.T
        self._P = F @ P @ F.T + Q

    def _update(self, z: np.ndarray, r: float) -> None:
        """Fold in measured positions z (n,) of variance r. With H = [1 0 0] filterpy's Joseph form
        (I - K H) P (I - K H)' + K R K' equals P - h h' / S, h = P H' (P's first column), S = h_0 + r:
        symmetric by construction."""
        x, P = self._state()
        h = P[:, :, 0]  # (n, 3)
        S = h[:, 0] + r  # innovation variance, (n,)
        K = h / S[:, None]  # gain, (n, 3)
        self._x = x + K * (z - x[:, 0])[:, None]
        self._P = P - K[:, :, None] * h[:, None, :]

    # -------------------------------------------------------------- helpers
    @staticmethod
    def _invalid(stamp_s: float, names: tuple[str, ...], z: np.ndarray) -> str:
        if not names:
            return "a sample without joint names"
        if z.shape != (len(names),):
            return f"{z.size} positions for {len(names)} joint names"
        if not np.all(np.isfinite(z)):
            bad = [n for n, v in zip(names, z, strict=True) if not math.isfinite(v)]
            return f"positions that are not finite ({', '.join(bad)})"
        if not math.isfinite(stamp_s):
            return f"a stamp that is not finite ({stamp_s})"
        if len(set(names)) != len(names):
            return "a joint name given twice"
        return ""

    def _reject(self, outcome: SampleOutcome, reason: str) -> FilterStep:
        self._dropped = min(SAMPLES_DROPPED_MAX, self._dropped + 1)
        return FilterStep(outcome, None, reason)

    def _start(self, z: np.ndarray, options: KalmanOptions) -> None:
        n = len(z)
        self._x = np.zeros((n, 3))
        self._x[:, 0] = z
        self._P = np.broadcast_to(
            np.diag(
                [options.measurement_noise_rad**2, INITIAL_VELOCITY_STD_RAD_S**2, INITIAL_ACCELERATION_STD_RAD_S2**2]
            ),
            (n, 3, 3),
        ).copy()

    def _estimate(self, stamp: float) -> JointStateEstimate:
        x, P = self._state()
        variance = np.diagonal(P, axis1=1, axis2=2)  # (n, 3) each
        dropped, self._dropped = self._dropped, 0
        return JointStateEstimate(
            stamp_s=stamp,
            names=self._names,
            position=x[:, 0].copy(),
            velocity=x[:, 1].copy(),
            acceleration=x[:, 2].copy(),
            position_variance=variance[:, 0].copy(),
            velocity_variance=variance[:, 1].copy(),
            acceleration_variance=variance[:, 2].copy(),
            samples_dropped=dropped,
        )

    def _count_missed(self, dt: float) -> int:
        if self._period_s is None:
            return 0
        return max(0, min(SAMPLES_DROPPED_MAX, round(dt / self._period_s) - 1))

    def _learn_interval(self, dt: float) -> None:
        self._intervals[self._interval_count % _PERIOD_WINDOW] = dt
        self._interval_count += 1
        count = self._interval_count
        if count >= _PERIOD_MIN_INTERVALS and (self._period_s is None or count % (_PERIOD_WINDOW // 2) == 0):
            self._period_s = float(np.median(self._intervals[: min(count, _PERIOD_WINDOW)]))

    def _forget_period(self) -> None:
        self._interval_count = 0
        self._period_s = None


_DEFAULTS = KalmanOptions()


class KalmanEstimator(EstimatorPlugin):
    """The ``kalman`` plugin: `JointKalmanFilter` with live-tunable options (take effect on the next sample)."""

    interface_version = 1
    summary = "Kalman filter per joint: constant acceleration, white jerk (filterpy's equations, batched in numpy)"
    parameters = (
        ParameterSpec(
            "measurement_noise_rad",
            _DEFAULTS.measurement_noise_rad,
            "Standard deviation of the position measurement noise, rad (m for prismatic joints).",
            min_value=1e-9,
            max_value=1.0,
        ),
        ParameterSpec(
            "jerk_spectral_density",
            _DEFAULTS.jerk_spectral_density,
            "Spectral density of the white jerk driving each joint's constant-acceleration model, "
            "rad^2/s^5: larger follows changes of acceleration faster, smaller smooths more.",
            min_value=1e-6,
            max_value=1e12,
        ),
        ParameterSpec(
            "max_gap_s",
            _DEFAULTS.max_gap_s,
            "Longest gap between samples that is bridged by prediction; a longer one restarts the "
            "filter from the next sample, s.",
            min_value=0.001,
            max_value=60.0,
        ),
    )
    #: restarts are logged at most this often, s
    LOG_PERIOD_S = 5.0

    def configure(self, context) -> None:
        super().configure(context)
        values = {spec.name: float(context.parameters.get(spec.name, spec.default)) for spec in self.parameters}
        self.filter = JointKalmanFilter(KalmanOptions(**values))
        self._logged_s = -math.inf

    def activate(self) -> None:
        self.filter.reset("activated")  # a gap while inactive is no gap in the stream

    def on_parameter_changed(self, name: str, value) -> None:
        if any(spec.name == name for spec in self.parameters):
            self.filter.options = dataclasses.replace(self.filter.options, **{name: float(value)})

    def reset(self) -> None:
        self.filter.reset("reset requested")

    def update(self, sample: JointSample) -> JointStateEstimate:
        step = self.filter.update(sample)
        if step.estimate is None:
            raise RejectedSample(
                f"sample rejected: {step.reason}",
                hint="the estimate is unchanged; the sample counts in samples_dropped",
            )
        if step.outcome is SampleOutcome.RESTARTED and time.monotonic() - self._logged_s > self.LOG_PERIOD_S:
            self._logged_s = time.monotonic()
            self.context.logger.info(f"kalman filter (re)started for {len(step.estimate.names)} joints: {step.reason}")
        return step.estimate
