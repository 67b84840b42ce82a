"""OMPL planners as Sarathi planner plugins (pure Python over OMPL's bindings; no ROS).

Every planner OMPL's Python bindings offer is a plugin of the same class, set up
the same way: a real-vector space over the active joints with their limits, the
scene's state check, and the scene's *certified* motion check as OMPL's motion
validator (OMPL's own validator samples edges at a fixed resolution and can miss
thin obstacles: see reference/planning-baselines.md). Paths through key points
are planned segment by segment within one time budget, then shortened by
`simplify` (vertex reduction and random shortcuts) under the same certified edge check.

Multi-query planners (PRM, PRM*) keep their roadmap between queries while the
scene revision and joint limits stay the same (thesis 3.1.3).
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_planner.path_planner.interface import (
    PlannedPath,
    PlannerPlugin,
    PlanningProblem,
    Validity,
    check_cancelled,
    check_endpoints,
)
from sarathi_planner.path_planner.simplify import Remembered, simplify


def _ompl():
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    if ou.getLogLevel() in (ou.LogLevel.LOG_INFO, ou.LogLevel.LOG_DEBUG):
        ou.setLogLevel(ou.LogLevel.LOG_WARN)  # OMPL's per-query Info lines would flood the log
    return ob, og


class OmplPlanner(PlannerPlugin):
    """Base of the OMPL planner plugins; subclasses name the OMPL class."""

    interface_version = 2
    OMPL_CLASS = ""
    MULTI_QUERY = False
    OPTIMIZING = False  # asymptotically optimal: uses the time it is given
    parameters = (
        ParameterSpec("range_rad", 0.0, "Longest tree edge, rad; 0: OMPL's default.", min_value=0.0, max_value=10.0),
        ParameterSpec("simplify_time_s", 0.5, "Longest simplification per segment, s.", min_value=0.0, max_value=60.0),
        ParameterSpec(
            "lazy_edges",
            True,
            "Grow the search with a cheap edge screen and certify only the "
            "edges of the path found (a blocked one is planned again, certified); false: certify "
            "every edge the planner tries.",
        ),
    )

    def configure(self, context) -> None:
        super().configure(context)
        _ompl()  # import now: the first request should not pay for it
        self._roadmap_key: tuple | None = None
        self._setup = None
        self._simplified = 0  # seeds the shortcutter: reproducible, different per segment
        self._fallbacks = 0  # lazy edges the certificate refused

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
        # motion_screen is optional (interface.Validity): only a lazy planner on a validity that has it uses it
        screen = getattr(validity, "motion_screen", None) if self._lazy(problem) else None
        motion = screen or validity.motion_valid
        info.setMotionValidator(_Motions(info, motion, dof))
        planner = getattr(og, self.OMPL_CLASS)(info)
        if self.context.parameters.get("range_rad") and hasattr(planner, "setRange"):
            planner.setRange(self.context.parameters["range_rad"])
        setup.setPlanner(planner)
        setup.setup()
        # keep Python objects the bindings only borrow
        setup._sarathi_keep = (space, bounds, state_valid, info.getMotionValidator())
        return setup

    def _setup_for(self, problem: PlanningProblem):
        key = (
            problem.scene_revision,
            tuple(problem.lower),
            tuple(problem.upper),
            id(problem.validity),
            self._lazy(problem),
        )
        if self.MULTI_QUERY and self._setup is not None and key == self._roadmap_key:
            return self._setup  # the roadmap stays valid: same scene, same limits
        self._setup, self._roadmap_key = self._make_setup(problem), key
        return self._setup

    def _lazy(self, problem: PlanningProblem) -> bool:
        return bool(self.context.parameters.get("lazy_edges", True)) and hasattr(problem.validity, "motion_screen")

    # ------------------------------------------------------------------- plan
    def plan(self, problem: PlanningProblem) -> PlannedPath:
        began = time.perf_counter()
        deadline = began + problem.time_limit_s
        points = [np.asarray(problem.start, float)] + [np.asarray(k, float) for k in problem.key_points]
        check_endpoints(points, problem)
        waypoints = [points[0]]
        indices = []
        for index, (a, b) in enumerate(zip(points[:-1], points[1:])):
            if problem.validity.motion_valid(a, b):  # a free straight segment needs no search, nor time
                waypoints.append(b)
                indices.append(len(waypoints) - 1)
                continue
            check_cancelled(problem)
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                raise SarathiError(
                    f"no path to key point {index + 1} of {len(points) - 1} within the time "
                    f"({problem.time_limit_s:.2f} s): it ran out before the search",
                    code=ErrorCode.TIMEOUT,
                    hint="allow more planning time, or use fewer key points",
                )
            segments_left = len(points) - 1 - index  # share what is left fairly
            segment = self._segment(problem, a, b, remaining / segments_left if self.OPTIMIZING else remaining, index)
            waypoints.extend(segment[1:])
            indices.append(len(waypoints) - 1)
        return PlannedPath(np.array(waypoints), tuple(indices), time.perf_counter() - began, self.OMPL_CLASS)

    def _segment(
        self, problem: PlanningProblem, a: np.ndarray, b: np.ndarray, budget_s: float, index: int
    ) -> list[np.ndarray]:
        """Search a path from `a` to `b`, whose straight segment is known to be blocked."""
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
        termination = ob.timedPlannerTerminationCondition(float(budget_s))
        with _cancelling(problem, termination):
            status = setup.solve(termination)
        check_cancelled(problem)
        if not setup.haveExactSolutionPath():
            timed_out = str(status) in ("Timeout", "Approximate solution")
            raise SarathiError(
                f"{self.OMPL_CLASS} found no path to key point {index + 1} within {budget_s:.2f} s ({status})",
                code=ErrorCode.TIMEOUT if timed_out else ErrorCode.PLANNING_FAILED,
                hint="allow more planning time (allowed_planning_time or the planning_time parameter), try "
                "another planner (e.g. rrt_connect), or move the key point away from obstacles",
            )
        path = setup.getSolutionPath()
        dof = len(a)
        states = np.array([[path.getState(k)[i] for i in range(dof)] for k in range(path.getStateCount())])
        states[0], states[-1] = a, b  # exactly the key points, not float copies
        # shortcuts are certified as they are made; what is left of the search's own edges is
        # certified after (answers shared: no edge is checked twice) — with lazy edges, and also
        # without: OMPL's KPIECE planners keep the valid part of a refused motion (checkMotion with
        # lastValid, which the Python bindings do not let a validator fill in) and once returned a
        # path whose edge crossed the wall
        validity = Remembered(problem.validity)
        simplify_s = self.context.parameters.get("simplify_time_s", 0.5)
        check_cancelled(problem)
        if problem.simplify and simplify_s > 0:
            self._simplified += 1
            states = simplify(states, validity, min(simplify_s, max(0.0, budget_s)), seed=self._simplified)
        states = self._certified(problem, validity, states, budget_s, index)
        return list(states)

    def _certified(
        self, problem: PlanningProblem, validity: Validity, states: np.ndarray, budget_s: float, index: int
    ) -> np.ndarray:
        """`states` with every edge certified: an edge the search let through but the
        certificate refuses is planned again with certified edges (rare)."""
        out = [states[0]]
        for a, b in zip(states[:-1], states[1:]):
            if validity.motion_valid(a, b):
                out.append(b)
                continue
            self._fallbacks += 1
            strict = PlanningProblem(
                a,
                b[None],
                problem.lower,
                problem.upper,
                _Certifying(problem.validity),
                max(0.01, budget_s),
                False,
                problem.scene_revision,
                problem.joint_names,
                problem.cancelled,
            )
            detour = type(self)._segment(self, strict, a, b, budget_s, index)
            out.extend(detour[1:])
        return np.array(out)


@contextlib.contextmanager
def _cancelling(problem: PlanningProblem, termination, period_s: float = 0.02) -> Iterator[None]:
    """While the block runs, end OMPL's search (`termination.terminate()`) once `problem` is cancelled.

    A thread of ours asks: OMPL must not call Python itself from its own threads (PRM's solution thread
    would wait for the GIL that the solving thread holds while it joins it: a deadlock)."""
    cancelled = problem.cancelled
    if cancelled is None:
        yield
        return
    done = threading.Event()

    def watch() -> None:
        while not done.wait(period_s):
            if cancelled():
                termination.terminate()
                return

    watcher = threading.Thread(target=watch, name="planner-cancel", daemon=True)
    watcher.start()
    try:
        yield
    finally:
        done.set()
        watcher.join()


class _Certifying:
    """A validity without `motion_screen`: the planner certifies every edge it tries."""

    def __init__(self, validity: Validity) -> None:
        self.is_valid, self.motion_valid = validity.is_valid, validity.motion_valid


def _Motions(info, motion_ok, dof: int):  # noqa: N802 (a class factory: OMPL's base is imported late)
    """An OMPL motion validator asking `motion_ok(q_a, q_b)` (certified, or the lazy screen)."""
    ob: Any = _ompl()[0]  # the bindings carry no types

    class Validator(ob.MotionValidator):
        def checkMotion(self, s1, s2, *last_valid):  # noqa: N802 (OMPL's name)
            qa = np.fromiter((s1[i] for i in range(dof)), float, dof)
            qb = np.fromiter((s2[i] for i in range(dof)), float, dof)
            return bool(motion_ok(qa, qb))

    return Validator(info)


def _planner(ompl_class: str, multi_query: bool = False, optimizing: bool = False) -> type[OmplPlanner]:
    return type(
        ompl_class,
        (OmplPlanner,),
        {
            "OMPL_CLASS": ompl_class,
            "MULTI_QUERY": multi_query,
            "OPTIMIZING": optimizing,
            "summary": f"OMPL {ompl_class}" + (" (multi-query roadmap)" if multi_query else ""),
            "__doc__": f"OMPL's {ompl_class} with certified edge checks.",
        },
    )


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
