"""Estimator plugin interface (group ``sarathi.estimators``)."""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.plugins import Plugin

#: The largest count of dropped samples an estimate can carry (a uint32 in sarathi_msgs/JointEstimate).
SAMPLES_DROPPED_MAX = 2**32 - 1


@dataclasses.dataclass(frozen=True)
class JointSample:
    """One raw joint measurement. positions shape (n,), rad or m; stamp_s in seconds."""

    stamp_s: float
    names: tuple[str, ...]
    positions: np.ndarray


@dataclasses.dataclass(frozen=True)
class JointStateEstimate:
    """Filtered state; every array has shape (n,), SI units, variances squared units.

    samples_dropped: raw samples missed (a gap in the stream) or rejected since the
    previous estimate.
    """

    stamp_s: float
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    position_variance: np.ndarray
    velocity_variance: np.ndarray
    acceleration_variance: np.ndarray
    samples_dropped: int = 0


class RejectedSample(SarathiError):
    """A sample the estimator did not use (not finite, malformed, or not newer than the last).

    The plugin counts it in the next estimate's `samples_dropped`."""

    default_code = ErrorCode.INVALID_JOINT_VALUES


class EstimatorPlugin(Plugin):
    """Turns raw joint samples into a state estimate with confidence (thesis 3.4)."""

    GROUP = "sarathi.estimators"
    INTERFACE_VERSION = 1

    @abc.abstractmethod
    def update(self, sample: JointSample) -> JointStateEstimate:
        """Fold in one sample and return the estimate at its time.

        Raises:
            RejectedSample: the sample is not used; the estimate is unchanged.
        """

    def reset(self) -> None:
        """Forget the state: the next sample starts the estimate afresh (no-op if stateless)."""
