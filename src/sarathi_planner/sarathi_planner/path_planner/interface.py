"""Planner plugin interface (group ``sarathi.planners``)."""

from __future__ import annotations

import abc
import dataclasses
from typing import Protocol

import numpy as np

from sarathi_core.framework.plugins import Plugin, pending_plugin


class Validity(Protocol):
    """What a planner may ask of the scene (implemented by the collision checker).

    Configurations are active joints only, shape (dof,), rad.
    """

    def is_valid(self, q: np.ndarray) -> bool: ...

    def motion_valid(self, q_a: np.ndarray, q_b: np.ndarray) -> bool:
        """True only if the whole straight joint-space segment is collision-free (certified)."""
        ...


@dataclasses.dataclass(frozen=True)
class PlanningProblem:
    """Plan from `start` through every configuration of `key_points`, in order.

    start: shape (dof,), rad; key_points: shape (k, dof), rad; lower/upper: joint
    limits, shape (dof,), rad; validity: the scene's checks; time_limit_s: for the
    whole request, s; scene_revision: changes whenever the scene does (a
    multi-query planner may keep its roadmap while it stays the same).
    """

    start: np.ndarray
    key_points: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    validity: Validity
    time_limit_s: float
    simplify: bool = True
    scene_revision: int = 0


@dataclasses.dataclass(frozen=True)
class PlannedPath:
    """waypoints: shape (n, dof), rad, from the start; key_point_indices: index of each key point."""

    waypoints: np.ndarray
    key_point_indices: tuple[int, ...]
    planning_time_s: float
    planner: str = ""


class PlannerPlugin(Plugin):
    """Finds collision-free paths in the active joints (thesis 5.4)."""

    GROUP = "sarathi.planners"
    INTERFACE_VERSION = 2

    @abc.abstractmethod
    def plan(self, problem: PlanningProblem) -> PlannedPath:
        """Solve `problem`; raise a SarathiError (PLANNING_FAILED, TIMEOUT, ...) if it cannot."""


PendingPlanner = pending_plugin(PlannerPlugin, "path planning", "the path planning issue (OMPL planners)")
