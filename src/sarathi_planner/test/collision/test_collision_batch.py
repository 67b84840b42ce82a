"""The vectorised broad phase: batched kinematics, bounds that never exceed the truth, and
check_batch equal to the exact check everywhere (also right at the contact boundary)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from collision_testing import make_checker
from sarathi_planner.collision import batch
from sarathi_planner.collision.broadphase import APART_MARGIN_M
from sarathi_planner.scene.model import Scene


def test_batched_kinematics_matches_pinocchio(checker, random_states):
    robot = checker.robot
    states = random_states[:200]
    feats = checker._batch.features(robot.frames(states))
    data, geometry_data = robot.model.createData(), pin.GeometryData(robot.geometry_model)
    slot = checker._batch.slot
    for n, q in enumerate(states):
        pin.updateGeometryPlacements(
            robot.model, data, robot.geometry_model, geometry_data, checker.full_configuration(q)
        )
        for i, solid in enumerate(robot.solids[: robot.robot_count]):
            placement = geometry_data.oMg[solid.geometry_index]
            f = feats[n, slot[i]]
            # float32 trigonometry: well under the broad phase's 2e-5 m margins
            assert np.allclose(f[:3], placement.translation, atol=2e-6)  # primitives: centre = origin
            assert np.allclose(f[3:].reshape(3, 3).T, placement.rotation, atol=2e-6)


def test_bounds_never_exceed_the_exact_distance(checker, random_states):
    bounds = checker._batch
    states = random_states[:1500]
    frames = checker.robot.frames(states)
    pairs = np.repeat(np.arange(len(bounds.pairs)), len(states))
    configs = np.tile(np.arange(len(states)), len(bounds.pairs))
    lower, hit = bounds.pair_stage(frames, pairs, configs)
    names = checker.tested_solid_pairs
    slot_pair = {p: k for k, p in enumerate(names)}
    checked = 0
    worst = -np.inf
    for n, q in enumerate(states):
        exact = checker.distances(q)
        for pair_name, distance in exact.items():
            k = slot_pair[pair_name] * len(states) + n
            # never above the truth by more than rounding (the margins are 2e-5 m)
            assert lower[k] <= distance + 1e-6, (pair_name, lower[k], distance)
            worst = max(worst, lower[k] - distance)
            if hit[k]:
                assert distance < 0.0, (pair_name, distance)
            checked += 1
    assert checked == len(states) * len(names)
    assert worst < 1e-6


def _boundary_states(checker, states, count, rng):
    """States within about a millimetre of contact: bisect between a free and a colliding
    state, then jitter."""
    valid = np.array([checker.is_valid(q) for q in states])
    free, hit = states[valid], states[~valid]
    out = []
    for k in range(count):
        a, b = free[k % len(free)], hit[(7 * k) % len(hit)]
        for _ in range(30):
            m = (a + b) / 2.0
            a, b = (m, b) if checker.is_valid(m) else (a, m)
        out.append(a + rng.normal(0.0, 2e-4, checker.dof))
        out.append(b + rng.normal(0.0, 2e-4, checker.dof))
    return np.array(out)


def test_batch_equals_exact_and_codes_are_conservative(checker, random_states):
    rng = np.random.default_rng(5)
    states = np.concatenate([random_states, _boundary_states(checker, random_states[:600], 1000, rng)])
    exact = np.array([checker.is_valid(q) for q in states])
    codes = checker._batch.classify(states)
    assert not ((codes == batch.FREE) & ~exact).any(), "the broad phase proved a colliding state free"
    assert not ((codes == batch.COLLIDING) & exact).any(), "the broad phase proved a free state colliding"
    assert (checker.check_batch(states) == exact).all()
    # on random states the broad phase decides nearly everything
    decided = (codes[: len(random_states)] != batch.UNKNOWN).mean()
    assert decided > 0.95, decided


def test_batch_independent_of_block_size(scene_b, random_states):
    small = make_checker(scene_b, options=None)
    states = random_states[:3000]
    reference = small.check_batch(states)
    small.options = type(small.options)(batch_block=97)
    assert (small.check_batch(states) == reference).all()
    assert small.check_batch(np.zeros((0, 6))).shape == (0,)


def test_empty_scene_and_margins(random_states):
    checker = make_checker(Scene())
    states = random_states[:2000]
    assert (checker.check_batch(states) == np.array([checker.is_valid(q) for q in states])).all()
    assert APART_MARGIN_M > 0.0


@pytest.mark.parametrize("count", [1, 10, 1000])
def test_batch_sizes(checker, random_states, count):
    states = random_states[:count]
    assert (checker.check_batch(states) == np.array([checker.is_valid(q) for q in states])).all()
