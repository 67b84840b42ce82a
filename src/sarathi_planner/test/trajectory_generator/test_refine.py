"""Refining a planned path on its straight edges before it is splined."""

import numpy as np

from sarathi_planner.trajectory_generator.path import refine


def test_points_are_added_on_the_edges_and_the_waypoints_kept_exactly():
    path = np.array([[0.0, 0.0], [0.3, 0.0], [0.3, 0.12]])
    refined = refine(path, 0.05)
    assert len(refined) == 1 + 6 + 3
    assert np.max(np.abs(np.diff(refined, axis=0))) <= 0.05 + 1e-12
    for waypoint in path:
        assert any((point == waypoint).all() for point in refined)  # exactly, not approximately
    # every added point lies on its edge (x or y stays fixed on an axis-aligned edge)
    assert np.all((refined[:, 1] == 0.0) | (refined[:, 0] == 0.3))


def test_nothing_is_refined_when_there_is_nothing_to_refine():
    path = np.array([[0.0, 0.0], [1.0, 1.0]])
    assert refine(path, 0.0) is not None and len(refine(path, 0.0)) == 2
    assert len(refine(path[:1], 0.05)) == 1
    assert len(refine(np.array([[0.0, np.nan], [1.0, 1.0]]), 0.05)) == 2  # left to the timing law's refusal
