"""Certified edge checking: motion_valid never passes an edge that a 0.001 rad exact
re-check finds in collision, including a thin obstacle that fixed 0.05 rad sampling misses."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from collision_testing import make_checker
from sarathi_planner.scene.model import Obstacle, Part, Scene, Shape
from sarathi_robot_kuka.description import urdf_path


def _edges(checker, states, rng, count, lengths):
    """Edges from valid states in random directions, max-norm length drawn from ``lengths`` (rad),
    clipped to the limits."""
    valid = states[[checker.is_valid(q) for q in states]]
    edges = []
    for k in range(count):
        a = valid[k % len(valid)]
        direction = rng.normal(size=checker.dof)
        b = a + rng.uniform(*lengths) * direction / np.abs(direction).max()
        edges.append((a, np.clip(b, checker.lower_limits, checker.upper_limits)))
    return edges


def test_motion_valid_never_passes_a_colliding_edge(checker, random_states):
    rng = np.random.default_rng(17)
    edges = _edges(checker, random_states[:800], rng, 80, (0.05, 0.6))
    edges += _edges(checker, random_states[800:1600], rng, 20, (0.6, 1.5))
    accepted = rejected_colliding = 0
    for a, b in edges:
        ok = checker.motion_valid(a, b)
        certificate = checker.certify([a, b], resolution=1e-3)
        if ok:
            assert certificate.ok, (a, b, certificate)
            accepted += 1
        elif not certificate.ok:
            rejected_colliding += 1
    # both kinds occur, so the test means something
    assert accepted >= 30 and rejected_colliding >= 10, (accepted, rejected_colliding)


def test_edges_between_free_states_near_contact(checker, random_states):
    """Short edges that graze obstacles: the hardest case for the bound."""
    rng = np.random.default_rng(23)
    states = random_states[:600]
    valid = states[[checker.is_valid(q) for q in states]]
    tight = [q for q in valid if checker.distance(q) < 0.01][:25]
    assert len(tight) >= 10
    for a in tight:
        for _ in range(2):
            b = np.clip(a + rng.normal(0.0, 0.03, checker.dof), checker.lower_limits, checker.upper_limits)
            if checker.motion_valid(a, b):
                assert checker.certify([a, b], resolution=2e-4).ok


def _thin_plate_scene() -> Scene:
    """A 2 mm plate in the path of a fingertip of the stretched arm turning about A1: the
    finger crosses it between two samples of a 0.05 rad grid."""
    model = pin.buildModelFromUrdf(str(urdf_path()), mimic=True)
    data = model.createData()
    q = np.zeros(model.nq)
    q[0] = 0.525  # half way between two 0.05 rad samples
    pin.framesForwardKinematics(model, data, q)
    centre = data.oMf[model.getFrameId("sdh_finger1_distal_link")].act(np.array([0.0, 0.0, 0.03425]))
    radial = np.array([centre[0], centre[1], 0.0]) / np.hypot(centre[0], centre[1])
    tangent = np.cross([0.0, 0.0, 1.0], radial)
    plate = np.eye(4)
    plate[:3, :3] = np.stack([radial, tangent, [0.0, 0.0, 1.0]], axis=1)
    plate[:3, 3] = centre
    return Scene(obstacles=(Obstacle("plate", (Part(Shape.box(0.03, 0.002, 0.03), plate),)),))


def test_thin_obstacle_missed_by_fixed_sampling_is_caught():
    checker = make_checker(_thin_plate_scene())
    start, end = np.zeros(6), np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    # fixed 0.05 rad sampling sees nothing
    assert all(checker.is_valid(start + t * (end - start)) for t in np.linspace(0.0, 1.0, 21))
    # a fine re-check finds the finger in the plate
    certificate = checker.certify([start, end], resolution=1e-3)
    assert not certificate.ok and certificate.contacts[0][1] == "plate"
    # the certified check rejects the edge
    assert not checker.motion_valid(start, end)
    assert not checker.path_valid([start, 0.5 * end, end])
    # and passes the same motion once the plate is gone
    clear = make_checker(Scene())
    assert clear.motion_valid(start, end) and clear.certify([start, end]).ok


def test_path_valid_and_certify(checker, random_states):
    states = random_states[:200]
    valid = states[[checker.is_valid(q) for q in states]]
    a = valid[0]
    path = [a, a + 0.01, a + 0.02]
    assert checker.path_valid(path) == all(checker.motion_valid(p, r) for p, r in zip(path, path[1:]))
    assert checker.path_valid([a])
    certificate = checker.certify(path, resolution=5e-3)
    assert certificate.states_checked == 1 + 2 * 2  # 0.01 rad steps at 5 mrad, ends shared
    # an edge into a colliding state is rejected at once
    colliding = next(q for q in states if not checker.is_valid(q))
    assert not checker.motion_valid(a, colliding)
    assert checker.motion_valid(a, a)


def test_an_edge_certified_before_is_answered_without_new_checks_and_a_rejected_one_is_checked_again(
    checker, random_states
):
    rng = np.random.default_rng(5)
    edges = _edges(checker, random_states[:400], rng, 40, (0.2, 1.0))
    first = [checker.motion_valid(a, b) for a, b in edges]
    assert any(first) and not all(first)
    free = [(a, b) for (a, b), ok in zip(edges, first) if ok]
    blocked = [(a, b) for (a, b), ok in zip(edges, first) if not ok]
    before = checker.counters.edge_checks
    assert all(checker.motion_valid(a, b) for a, b in free)
    assert all(checker.motion_valid(b, a) for a, b in free)  # the way back too
    assert checker.counters.edge_checks == before
    assert not any(checker.motion_valid(a, b) for a, b in blocked)
    assert checker.counters.edge_checks > before  # not remembered: checked again
