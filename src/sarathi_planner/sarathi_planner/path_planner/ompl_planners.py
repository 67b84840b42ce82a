"""OMPL planners as Sarathi planner plugins (pure Python over OMPL's bindings; no ROS).

Every planner OMPL's Python bindings offer is a plugin of the same class, set up
the same way: a real-vector space over the active joints with their limits, the
scene's state check, and the scene's *certified* motion check as OMPL's motion
validator (OMPL's own validator samples edges at a fixed resolution and can miss
thin obstacles: see reference/planning-baselines.md). Paths through key points
are planned segment by segment within one time budget, then simplified with
OMPL's shortcutting under the same certified edge check.

Multi-query planners (PRM, PRM*) keep their roadmap between queries while the
scene revision and joint limits stay the same (thesis 3.1.3).
"""

from __future__ import annotations

import time

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_planner.path_planner.interface import PlannedPath, PlannerPlugin, PlanningProblem, Validity


def _ompl():
    import ompl.base as ob
    import ompl.geometric as og

    return ob, og


class OmplPlanner(PlannerPlugin):
    """Base of the OMPL planner plugins; subclasses name the OMPL class."""

    interface_version = 2
    OMPL_CLASS = ""
    MULTI_QUERY = False
    OPTIMIZING = False     # asymptotically optimal: uses the time it is given
    parameters = (
        ParameterSpec("range_rad", 0.0, "Longest tree edge, rad; 0: OMPL's default.", min_value=0.0,
                      max_value=10.0),
        ParameterSpec("simplify_time_s", 0.5, "Longest simplification per segment, s.",
                      min_value=0.0, max_value=60.0),
    )

    def configure(self, context) -> None:
        super().configure(context)
        self._roadmap_key: tuple | None = None
        self._setup = None

    # ------------------------------------------------------------------ setup
    def _make_setup(self, problem: PlanningProblem):
        ob, og = _ompl()
        dof = len(problem.start)
        space = ob.RealVectorStateSpace(dof)
        bounds = ob.RealVectorBounds(dof)
        for i in range(dof):
            bounds.setLow(i, float(problem.lower[i]))
            bounds.setHigh(i, float(problem.upper[i]))
        space.setBounds(bounds)
        setup = og.SimpleSetup(space)
        info = setup.getSpaceInformation()
        validity = problem.validity

        def state_valid(state) -> bool:
            return bool(validity.is_valid(np.fromiter((state[i] for i in range(dof)), float, dof)))

        setup.setStateValidityChecker(state_valid)
        info.setMotionValidator(_CertifiedMotions(info, validity, dof))
        planner = getattr(og, self.OMPL_CLASS)(info)
        if self.context.parameters.get("range_rad") and hasattr(planner, "setRange"):
            planner.setRange(self.context.parameters["range_rad"])
        setup.setPlanner(planner)
        setup.setup()
        # keep Python objects the bindings only borrow
        setup._sarathi_keep = (space, bounds, state_valid, info.getMotionValidator())
        return setup

    def _setup_for(self, problem: PlanningProblem):
        key = (problem.scene_revision, tuple(problem.lower), tuple(problem.upper), id(problem.validity))
        if self.MULTI_QUERY and self._setup is not None and key == self._roadmap_key:
            return self._setup           # the roadmap stays valid: same scene, same limits
        self._setup, self._roadmap_key = self._make_setup(problem), key
        return self._setup

    # ------------------------------------------------------------------- plan
    def plan(self, problem: PlanningProblem) -> PlannedPath:
        began = time.perf_counter()
        deadline = began + problem.time_limit_s
        points = [np.asarray(problem.start, float)] + [np.asarray(k, float) for k in problem.key_points]
        _check_endpoints(points, problem)
        waypoints = [points[0]]
        indices = []
        for index, (a, b) in enumerate(zip(points[:-1], points[1:])):
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                raise SarathiError(f"planning ran out of time ({problem.time_limit_s:.2f} s) before key point "
                                   f"{index + 1} of {len(points) - 1}", code=ErrorCode.TIMEOUT,
                                   hint="allow more planning time, or use fewer key points")
            segments_left = len(points) - 1 - index       # share what is left fairly
            segment = self._segment(problem, a, b, remaining / segments_left if self.OPTIMIZING else remaining,
                                    index)
            waypoints.extend(segment[1:])
            indices.append(len(waypoints) - 1)
        return PlannedPath(np.array(waypoints), tuple(indices), time.perf_counter() - began, self.OMPL_CLASS)

    def _segment(self, problem: PlanningProblem, a: np.ndarray, b: np.ndarray, budget_s: float,
                 index: int) -> list[np.ndarray]:
        if problem.validity.motion_valid(a, b):
            return [a, b]                 # the straight segment is free: nothing to search
        ob, og = _ompl()
        setup = self._setup_for(problem)
        if not self.MULTI_QUERY:
            setup.clear()
        else:
            setup.getProblemDefinition().clearSolutionPaths()
            setup.getPlanner().clearQuery()
        space = setup.getStateSpace()
        start, goal = space.allocState(), space.allocState()
        for i, (va, vb) in enumerate(zip(a, b)):
            start[i], goal[i] = float(va), float(vb)
        setup.setStartAndGoalStates(start, goal)
        status = setup.solve(float(budget_s))
        if not setup.haveExactSolutionPath():
            raise SarathiError(
                f"{self.OMPL_CLASS} found no path to key point {index + 1} within {budget_s:.2f} s ({status})",
                code=ErrorCode.PLANNING_FAILED,
                hint="allow more planning time, try another planner (e.g. rrt_connect), or move the key "
                     "point away from obstacles")
        if problem.simplify and self.context.parameters.get("simplify_time_s", 0.5) > 0:
            setup.simplifySolution(float(min(self.context.parameters.get("simplify_time_s", 0.5),
                                             max(0.0, budget_s))))
        path = setup.getSolutionPath()
        dof = len(a)
        states = [np.array([path.getState(k)[i] for i in range(dof)]) for k in range(path.getStateCount())]
        states[0], states[-1] = a.copy(), b.copy()   # exactly the key points, not float copies
        return states


class _CertifiedMotions:
    """OMPL motion validator that asks the scene's certified edge check."""

    def __new__(cls, info, validity: Validity, dof: int):
        ob, _ = _ompl()

        class Validator(ob.MotionValidator):
            def __init__(self, si) -> None:
                super().__init__(si)

            def checkMotion(self, s1, s2, *last_valid):  # noqa: N802 (OMPL's name)
                qa = np.fromiter((s1[i] for i in range(dof)), float, dof)
                qb = np.fromiter((s2[i] for i in range(dof)), float, dof)
                return bool(validity.motion_valid(qa, qb))

        return Validator(info)


def _check_endpoints(points: list[np.ndarray], problem: PlanningProblem) -> None:
    for index, q in enumerate(points):
        name = "the start" if index == 0 else f"key point {index}"
        if q.shape != problem.start.shape or not np.all(np.isfinite(q)):
            raise SarathiError(f"{name} is not {len(problem.start)} finite joint values",
                               code=ErrorCode.INVALID_JOINT_VALUES, hint="give one value per active joint")
        if np.any(q < problem.lower - 1e-9) or np.any(q > problem.upper + 1e-9):
            raise SarathiError(f"{name} is outside the joint limits", code=ErrorCode.JOINT_LIMITS_VIOLATED,
                               hint="choose configurations within the robot's limits")
        if not problem.validity.is_valid(q):
            code = ErrorCode.START_STATE_IN_COLLISION if index == 0 else ErrorCode.GOAL_IN_COLLISION
            raise SarathiError(f"{name} is in collision", code=code,
                               hint="move it away from the obstacles (get_scene shows them)")


def _planner(ompl_class: str, multi_query: bool = False, optimizing: bool = False) -> type[OmplPlanner]:
    return type(ompl_class, (OmplPlanner,), {
        "OMPL_CLASS": ompl_class, "MULTI_QUERY": multi_query, "OPTIMIZING": optimizing,
        "summary": f"OMPL {ompl_class}" + (" (multi-query roadmap)" if multi_query else ""),
        "__doc__": f"OMPL's {ompl_class} with certified edge checks.",
    })


RRTConnect = _planner("RRTConnect")
RRT = _planner("RRT")
RRTstar = _planner("RRTstar", optimizing=True)
InformedRRTstar = _planner("InformedRRTstar", optimizing=True)
SORRTstar = _planner("SORRTstar", optimizing=True)
BITstar = _planner("BITstar", optimizing=True)
AORRTC = _planner("AORRTC", optimizing=True)
PRM = _planner("PRM", multi_query=True)
PRMstar = _planner("PRMstar", multi_query=True, optimizing=True)
FMT = _planner("FMT")
BFMT = _planner("BFMT")
KPIECE1 = _planner("KPIECE1")
BKPIECE1 = _planner("BKPIECE1")
LBKPIECE1 = _planner("LBKPIECE1")
