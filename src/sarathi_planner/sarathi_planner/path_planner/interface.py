"""Planner plugin interface (group ``sarathi.planners``)."""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from sarathi_core.framework.plugins import Plugin, pending_plugin


@dataclasses.dataclass(frozen=True)
class PlanningProblem:
    """Plan from `start` through every configuration of `key_points`, in order.

    start: shape (dof,), rad; key_points: shape (k, dof), rad; time_limit_s: s.
    """

    start: np.ndarray
    key_points: np.ndarray
    time_limit_s: float
    simplify: bool = True


@dataclasses.dataclass(frozen=True)
class PlannedPath:
    """waypoints: shape (n, dof), rad, starting at the start; key_point_indices: index of each key point."""

    waypoints: np.ndarray
    key_point_indices: tuple[int, ...]
    planning_time_s: float


class PlannerPlugin(Plugin):
    """Finds collision-free paths in the active joints (thesis 5.4)."""

    GROUP = "sarathi.planners"
    INTERFACE_VERSION = 1

    @abc.abstractmethod
    def plan(self, problem: PlanningProblem) -> PlannedPath:
        """Solve `problem`; raise a SarathiError (e.g. PLANNING_FAILED) if it cannot."""


PendingPlanner = pending_plugin(PlannerPlugin, "path planning", "the path planning issue (OMPL planners)")
