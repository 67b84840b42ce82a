"""Estimator plugin interface (group ``sarathi.estimators``)."""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from sarathi_core.framework.plugins import Plugin, pending_plugin


@dataclasses.dataclass(frozen=True)
class JointSample:
    """One raw joint measurement. positions shape (n,), rad or m; stamp_s in seconds."""

    stamp_s: float
    names: tuple[str, ...]
    positions: np.ndarray


@dataclasses.dataclass(frozen=True)
class JointStateEstimate:
    """Filtered state; every array has shape (n,), SI units, variances squared units."""

    stamp_s: float
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    position_variance: np.ndarray
    velocity_variance: np.ndarray
    acceleration_variance: np.ndarray


class EstimatorPlugin(Plugin):
    """Turns raw joint samples into a state estimate with confidence (thesis 3.4)."""

    GROUP = "sarathi.estimators"
    INTERFACE_VERSION = 1

    @abc.abstractmethod
    def update(self, sample: JointSample) -> JointStateEstimate:
        """Fold in one sample and return the estimate at its time."""


PendingEstimator = pending_plugin(EstimatorPlugin, "joint state estimation",
                                  "the 'Sarathi as a service' issue (Kalman filter)")
