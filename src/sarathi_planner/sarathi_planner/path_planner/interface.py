"""Planner plugin interface (group ``sarathi.planners``)."""

from __future__ import annotations

import abc
import dataclasses
from collections.abc import Callable
from typing import Protocol

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.plugins import Plugin


class Validity(Protocol):
    """What a planner may ask of the scene (implemented by the collision checker).

    Configurations are active joints only, shape (dof,), rad.
    """

    def is_valid(self, q: np.ndarray) -> bool: ...

    def motion_valid(self, q_a: np.ndarray, q_b: np.ndarray) -> bool:
        """True only if the whole straight joint-space segment is collision-free (certified)."""
        ...

    # optional: motion_screen(q_a, q_b) -> bool, a cheap test that is False only for a
    # surely blocked segment (lazy planners grow trees with it, then certify the path)


@dataclasses.dataclass(frozen=True)
class PlanningProblem:
    """Plan from `start` through every configuration of `key_points`, in order.

    start: shape (dof,), rad; key_points: shape (k, dof), rad; lower/upper: joint
    limits, shape (dof,), rad; validity: the scene's checks; time_limit_s: for the
    whole request, s; scene_revision: changes whenever the scene does (a
    multi-query planner may keep its roadmap while it stays the same);
    cancelled: True once the request is cancelled — a planner should stop soon after
    and raise CANCELLED (`check_cancelled`); None: it cannot be cancelled.
    """

    start: np.ndarray
    key_points: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    validity: Validity
    time_limit_s: float
    simplify: bool = True
    scene_revision: int = 0
    joint_names: tuple[str, ...] = ()  # of the active joints, for messages
    cancelled: Callable[[], bool] | None = None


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


#: The way out of a start in collision (the robot stands inside an obstacle, e.g. after a scene was loaded).
START_IN_COLLISION_HINT = (
    "the robot stands in collision: move it out straight, unchecked, with './sarathi free --joint Q1,Q2,... "
    "--no-collision-check' (a nearby free position, rad), or remove the obstacle ('./sarathi scene show' lists "
    "them, './sarathi scene remove NAME')"
)
GOAL_IN_COLLISION_HINT = (
    "move it away from the obstacles ('./sarathi scene show', service /sarathi/get_scene, lists them) or from "
    "the robot's own links"
)


def check_cancelled(problem: PlanningProblem) -> None:
    """Raise CANCELLED if `problem`'s request has been cancelled."""
    if problem.cancelled is not None and problem.cancelled():
        raise SarathiError(
            "planning was cancelled", code=ErrorCode.CANCELLED, hint="nothing was moved; send a new request when ready"
        )


def check_endpoints(points: list[np.ndarray], problem: PlanningProblem) -> None:
    """Raise a specific SarathiError unless the start and every key point are finite, within
    the limits and collision-free (naming the joints out of limits and the links in contact)."""
    names = problem.joint_names or tuple(f"joint {i + 1}" for i in range(len(problem.start)))
    for index, q in enumerate(points):
        which = "the start" if index == 0 else f"key point {index}"
        if q.shape != problem.start.shape or not np.all(np.isfinite(q)):
            raise SarathiError(
                f"{which} is not {len(problem.start)} finite joint values",
                code=ErrorCode.INVALID_JOINT_VALUES,
                hint="give one value per active joint",
            )
        outside = [
            f"{names[i]} = {q[i]:.4f} rad not in [{problem.lower[i]:.4f}, {problem.upper[i]:.4f}]"
            for i in np.flatnonzero((q < problem.lower - 1e-9) | (q > problem.upper + 1e-9))
        ]
        if outside:
            raise SarathiError(
                f"{which} is outside the joint limits: {'; '.join(outside)}",
                code=ErrorCode.JOINT_LIMITS_VIOLATED,
                hint="choose values within the joint limits (the message gives them; the robot "
                "description's <limit> elements on /robot_description)",
            )
        if not problem.validity.is_valid(q):
            contacts = getattr(problem.validity, "collisions", None)
            touching = ", ".join(f"{a} touches {b}" for a, b in contacts(q)) if contacts else ""
            hint = START_IN_COLLISION_HINT if index == 0 else GOAL_IN_COLLISION_HINT
            code = ErrorCode.START_STATE_IN_COLLISION if index == 0 else ErrorCode.GOAL_IN_COLLISION
            raise SarathiError(f"{which} is in collision" + (f": {touching}" if touching else ""), code=code, hint=hint)


class PathBlocked(SarathiError):
    """A path that `check_path` refused; `index` is its first point (or edge start) that is not free."""

    def __init__(self, message: str, index: int, code: ErrorCode, hint: str) -> None:
        super().__init__(message, code=code, hint=hint)
        self.index = index


def check_path(
    points: np.ndarray,
    validity,
    lower: np.ndarray,
    upper: np.ndarray,
    joint_names: tuple[str, ...] = (),
    probe_step_rad: float = 0.005,
) -> None:
    """Raise a PathBlocked unless every point of `points` (n, dof), rad, is finite, within the limits and
    free, and every straight edge between consecutive points is certified free by `validity`.
    For a blocked edge the message names what touches what where the edge is probed every
    `probe_step_rad` (an edge refused for passing within the checker's margin names the nearest)."""
    names = joint_names or tuple(f"joint {i + 1}" for i in range(points.shape[1]))
    for index, q in enumerate(points):
        which = "the start" if index == 0 else f"point {index + 1} of {len(points)}"
        outside = [
            f"{names[i]} = {q[i]:.4f} rad not in [{lower[i]:.4f}, {upper[i]:.4f}]"
            for i in np.flatnonzero((q < lower - 1e-9) | (q > upper + 1e-9))
        ]
        if outside:
            raise PathBlocked(
                f"{which} is outside the joint limits: {'; '.join(outside)}",
                index,
                ErrorCode.JOINT_LIMITS_VIOLATED,
                "plan within the robot's limits",
            )
        if not validity.is_valid(q):
            touching = ", ".join(f"{a} touches {b}" for a, b in validity.collisions(q))
            raise PathBlocked(
                f"{which} is in collision: {touching or 'touches'}",
                index,
                ErrorCode.START_STATE_IN_COLLISION if index == 0 else ErrorCode.PATH_IN_COLLISION,
                "the scene changed since the path was planned: plan again",
            )
    for index in range(len(points) - 1):
        a, b = points[index], points[index + 1]
        if validity.motion_valid(a, b):
            continue
        steps = max(2, int(np.ceil(np.max(np.abs(b - a)) / probe_step_rad)))
        where = ""
        for t in np.linspace(0.0, 1.0, steps + 1)[1:-1]:
            touching = validity.collisions(a + t * (b - a))
            if touching:
                where = f": {', '.join(f'{x} touches {y}' for x, y in touching)} at {t:.0%} of it"
                break
        raise PathBlocked(
            f"the edge from point {index + 1} to {index + 2} of {len(points)} is not free{where}"
            + ("" if where else " (it passes within the checker's margin of something)"),
            index,
            ErrorCode.PATH_IN_COLLISION,
            "the scene changed since the path was planned: plan again",
        )
