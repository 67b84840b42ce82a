"""check_path, the path planner's /sarathi/check_path: a free path passes; a blocked point or edge is named,
with its index and what touches what; joint limits are checked first."""

from __future__ import annotations

import numpy as np
import pytest

from sarathi_core.framework.errors import ErrorCode
from sarathi_planner.path_planner.interface import PathBlocked, check_path

NAMES = ("a1", "a2", "a3", "a4", "a5", "a6")


def free_states(checker, count: int, seed: int = 4) -> list[np.ndarray]:
    rng, found = np.random.default_rng(seed), []
    while len(found) < count:
        q = rng.uniform(checker.lower_limits, checker.upper_limits)
        if checker.is_valid(q):
            found.append(q)
    return found


def blocked(checker, points) -> PathBlocked:
    with pytest.raises(PathBlocked) as caught:
        check_path(np.array(points), checker, checker.lower_limits, checker.upper_limits, NAMES)
    return caught.value


def test_a_free_path_passes_and_each_kind_of_block_is_named(checker):
    states = free_states(checker, 400)
    start = states[0]
    near = next(
        start + d
        for d in np.random.default_rng(2).normal(0.0, 0.03, (100, 6))
        if checker.is_valid(start + d) and checker.motion_valid(start, start + d)
    )
    check_path(np.array([start, near, start]), checker, checker.lower_limits, checker.upper_limits, NAMES)

    # an edge between two free states that is not free: named, with its index and a contact
    pair = next((a, b) for a, b in zip(states[::2], states[1::2]) if not checker.motion_valid(a, b))
    refused = blocked(checker, [start, near, pair[0], pair[1]])
    assert refused.code == ErrorCode.PATH_IN_COLLISION and refused.index == 2
    assert "the edge from point 3 to 4 of 4 is not free" in refused.message, refused.message
    assert "plan again" in refused.hint

    # a point in collision
    inside = next(
        q
        for q in np.random.default_rng(9).uniform(checker.lower_limits, checker.upper_limits, (500, 6))
        if not checker.is_valid(q)
    )
    refused = blocked(checker, [start, inside])
    assert refused.code == ErrorCode.PATH_IN_COLLISION and refused.index == 1 and "touches" in refused.message
    refused = blocked(checker, [inside, start])
    assert refused.code == ErrorCode.START_STATE_IN_COLLISION and refused.index == 0

    # out of the limits: the joint, its value, its limits
    outside = start.copy()
    outside[0] = checker.upper_limits[0] + 0.1
    refused = blocked(checker, [start, outside])
    assert refused.code == ErrorCode.JOINT_LIMITS_VIOLATED and refused.index == 1 and "a1 = " in refused.message
