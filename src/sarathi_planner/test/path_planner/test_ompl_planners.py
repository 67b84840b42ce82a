"""OMPL planner plugins on a 2-D toy scene with an exact, analytic validity check."""

import dataclasses
import logging
import pathlib
import time

import numpy as np
import pytest

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.plugins import PluginContext
from sarathi_planner.path_planner import ompl_planners
from sarathi_planner.path_planner.interface import PlanningProblem

LOWER, UPPER = np.array([-1.0, -1.0]), np.array([1.0, 1.0])


class Wall:
    """A wall at |x| < 0.05 with a gap at y in (-0.9, -0.7); edges checked exactly."""

    def __init__(self) -> None:
        self.states = self.motions = 0

    def is_valid(self, q):
        self.states += 1
        return not (abs(q[0]) < 0.05 and not -0.9 < q[1] < -0.7) and not (0.6 < q[0] < 0.8 and 0.6 < q[1] < 0.8)

    def motion_valid(self, a, b):
        self.motions += 1
        n = int(np.ceil(np.linalg.norm(b - a) / 0.001)) + 1
        return all(self.is_valid(a + (b - a) * t) for t in np.linspace(0.0, 1.0, n))


def make(cls, **parameters):
    planner = cls()
    values = {"range_rad": 0.0, "simplify_time_s": 0.2} | parameters
    planner.configure(PluginContext("path_planner", values, pathlib.Path("."), logging.getLogger("test")))
    return planner


def problem(start, *key_points, time_limit_s=2.0, validity=None, revision=0):
    return PlanningProblem(
        np.array(start, float),
        np.array(key_points, float),
        LOWER,
        UPPER,
        validity or Wall(),
        time_limit_s,
        True,
        revision,
    )


def path_is_free(waypoints, wall):
    return all(wall.motion_valid(a, b) for a, b in zip(waypoints[:-1], waypoints[1:]))


@pytest.mark.parametrize(
    "name",
    [
        "RRTConnect",
        "RRT",
        "PRM",
        "BITstar",
        "KPIECE1",
        "BKPIECE1",
        "LBKPIECE1",
        "RRTstar",
        "InformedRRTstar",
        "PRMstar",
        "FMT",
        "BFMT",
        "AORRTC",
        "SORRTstar",
    ],
)
def test_every_planner_finds_a_certified_path_through_the_gap(name):
    planner = make(getattr(ompl_planners, name))
    wall = Wall()
    result = planner.plan(problem([-0.5, 0.5], [0.5, 0.5], time_limit_s=1.0, validity=wall))
    assert np.array_equal(result.waypoints[0], [-0.5, 0.5]) and np.array_equal(result.waypoints[-1], [0.5, 0.5])
    assert path_is_free(result.waypoints, Wall())
    assert min(result.waypoints[:, 1]) < -0.6  # it went through the gap


def test_key_points_are_passed_in_order():
    planner = make(ompl_planners.RRTConnect)
    result = planner.plan(problem([-0.5, 0.5], [0.5, 0.5], [0.5, -0.5], [-0.5, -0.5]))
    assert len(result.key_point_indices) == 3
    for index, key in zip(result.key_point_indices, [[0.5, 0.5], [0.5, -0.5], [-0.5, -0.5]]):
        assert np.array_equal(result.waypoints[index], key)
    assert list(result.key_point_indices) == sorted(result.key_point_indices)
    assert path_is_free(result.waypoints, Wall())


def test_a_free_straight_segment_is_taken_without_search():
    wall = Wall()
    result = make(ompl_planners.RRTConnect).plan(problem([-0.5, 0.5], [-0.5, -0.5], validity=wall))
    assert len(result.waypoints) == 2 and wall.motions == 1  # one edge check, no search
    quick = make(ompl_planners.BITstar).plan(problem([-0.5, 0.5], [-0.5, -0.5], time_limit_s=1e-9))
    assert len(quick.waypoints) == 2  # answered, whatever the time limit


@pytest.mark.parametrize(
    "start, goal, code",
    [
        ([0.0, 0.5], [0.5, 0.5], ErrorCode.START_STATE_IN_COLLISION),
        ([-0.5, 0.5], [0.7, 0.7], ErrorCode.GOAL_IN_COLLISION),
        ([-0.5, 0.5], [1.5, 0.5], ErrorCode.JOINT_LIMITS_VIOLATED),
        ([-0.5, 0.5], [float("nan"), 0.5], ErrorCode.INVALID_JOINT_VALUES),
    ],
)
def test_bad_endpoints_are_named(start, goal, code):
    with pytest.raises(SarathiError) as caught:
        make(ompl_planners.RRTConnect).plan(problem(start, goal))
    assert caught.value.code == code and caught.value.hint


def test_an_unsolvable_problem_ends_at_its_time_limit_with_timeout():
    # a sampling planner cannot tell "no path" from "not found yet": it is a timeout
    class Closed(Wall):
        def is_valid(self, q):
            return abs(q[0]) >= 0.05 and super().is_valid(q)  # no gap at all

    with pytest.raises(SarathiError) as caught:
        make(ompl_planners.RRTConnect).plan(problem([-0.5, 0.5], [0.5, 0.5], time_limit_s=0.2, validity=Closed()))
    assert caught.value.code == ErrorCode.TIMEOUT and "time" in caught.value.hint


@pytest.mark.parametrize("name", ["RRTstar", "RRTConnect", "PRM", "BITstar"])
def test_a_cancelled_request_stops_searching_soon_with_cancelled(name):
    class Closed(Wall):  # unsolvable: the search would use its whole time
        def is_valid(self, q):
            return abs(q[0]) >= 0.05 and super().is_valid(q)

    asked = time.monotonic()
    cancelled = dataclasses.replace(
        problem([-0.5, 0.5], [0.5, 0.5], time_limit_s=10.0, validity=Closed()),
        cancelled=lambda: time.monotonic() > asked + 0.2,
    )
    with pytest.raises(SarathiError) as caught:
        make(getattr(ompl_planners, name)).plan(cancelled)
    assert caught.value.code == ErrorCode.CANCELLED and caught.value.hint
    assert time.monotonic() - asked < 5.0  # not the 10 s it was given (a loaded machine: seconds)


def test_prm_keeps_its_roadmap_while_the_scene_stays_the_same():
    planner = make(ompl_planners.PRM)
    wall = Wall()
    planner.plan(problem([-0.5, 0.5], [0.5, 0.5], time_limit_s=3.0, validity=wall, revision=3))
    first = planner._setup
    planner.plan(problem([-0.4, 0.6], [0.6, 0.4], time_limit_s=3.0, validity=wall, revision=3))
    assert planner._setup is first  # reused
    planner.plan(problem([-0.4, 0.6], [0.6, 0.4], time_limit_s=3.0, validity=wall, revision=4))
    assert planner._setup is not first  # the scene changed: a new roadmap


def test_the_shortcutter_shortens_and_keeps_every_edge_certified():
    from sarathi_planner.path_planner.simplify import path_length, simplify

    wall = Wall()
    detour = np.array([[-0.5, 0.5], [-0.5, -0.8], [-0.2, -0.8], [0.0, -0.8], [0.2, -0.8], [0.5, -0.8], [0.5, 0.5]])
    assert path_is_free(detour, Wall())
    short = simplify(detour, wall, budget_s=1.0, seed=3)
    assert path_length(short) < path_length(detour) - 0.2
    assert np.array_equal(short[0], detour[0]) and np.array_equal(short[-1], detour[-1])
    assert path_is_free(short, Wall()) and len(short) <= len(detour)
    assert min(short[:, 1]) < -0.6  # still through the gap: no edge cut the wall


class Careless(Wall):
    """A lazy screen that sees only the end states: it lets edges through the wall."""

    def motion_screen(self, a, b):
        return self.is_valid(a) and self.is_valid(b)


@pytest.mark.parametrize("name", ["RRTConnect", "PRM"])
def test_lazy_edges_are_certified_and_a_refused_one_is_planned_again(name):
    planner = make(getattr(ompl_planners, name))
    result = planner.plan(problem([-0.5, 0.5], [0.5, 0.5], time_limit_s=2.0, validity=Careless()))
    assert path_is_free(result.waypoints, Wall())  # through the gap, whatever the screen said
    assert planner._fallbacks >= 1


def test_without_lazy_edges_every_tried_edge_is_certified():
    planner = make(ompl_planners.RRTConnect, lazy_edges=False)
    careless = Careless()
    result = planner.plan(problem([-0.5, 0.5], [0.5, 0.5], time_limit_s=2.0, validity=careless))
    assert path_is_free(result.waypoints, Wall()) and planner._fallbacks == 0
