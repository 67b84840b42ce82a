"""Fixtures of the collision tests (helpers live in collision_testing.py)."""

from __future__ import annotations

import numpy as np
import pytest

from collision_testing import CollisionChecker, Scene, appendix_b_scene, make_checker  # noqa: F401


@pytest.fixture(scope="session")
def scene_b() -> Scene:
    return appendix_b_scene()


@pytest.fixture(scope="session")
def checker(scene_b) -> CollisionChecker:
    return make_checker(scene_b)


@pytest.fixture(scope="session")
def random_states(checker) -> np.ndarray:
    """5000 seeded random configurations of the arm within its limits, rad."""
    rng = np.random.default_rng(20261212)
    return rng.uniform(checker.lower_limits, checker.upper_limits, (5000, checker.dof))
