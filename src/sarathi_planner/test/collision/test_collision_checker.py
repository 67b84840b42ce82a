"""The exact single-state checks of CollisionChecker: agreement with python-fcl, pair rule,
self-collision, the held hand, names, distances, input checks."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from collision_testing import Q_HELD, make_checker, pose
from sarathi_core.framework.errors import ErrorCode, InvalidRequestError
from sarathi_planner.collision.pairs import ADJACENT, ALWAYS, CONTACT_CONSTANT, PROVEN, exact_requests
from sarathi_planner.collision.reference import FclReference
from sarathi_planner.scene.model import Obstacle, Part, Scene, Shape

DEG = np.radians


def test_agrees_with_python_fcl_on_1000_random_states(checker, random_states):
    reference = FclReference(checker)
    states = random_states[:1000]
    ours = np.array([checker.is_valid(q) for q in states])
    theirs = np.array([reference.is_valid(q) for q in states])
    assert (ours == theirs).all(), np.flatnonzero(ours != theirs)
    assert 0.2 < ours.mean() < 0.8  # both outcomes well represented
    # the names agree too, where they collide
    for q in states[~ours][:50]:
        assert checker.collisions(q) == reference.collisions(q)


def test_reused_buffers_give_fresh_answers(checker, random_states):
    """Pinocchio's default requests warm-start GJK from the previous query and skip the
    contact pass; both miss collisions. The checker's answers must equal a fresh query's."""
    robot = checker.robot
    model, geometry = robot.model, robot.geometry_model
    data = model.createData()
    for q in random_states[1000:2500]:
        fresh = pin.GeometryData(geometry)
        exact_requests(fresh)
        colliding = pin.computeCollisions(model, data, geometry, fresh, checker.full_configuration(q), True)
        assert checker.is_valid(q) == (not colliding)


def test_default_pinocchio_requests_do_miss_collisions(checker, random_states):
    """The finding behind `exact_requests`: with Pinocchio's default requests, one reused
    GeometryData misses collisions that a fresh one finds."""
    robot = checker.robot
    model, geometry = robot.model, robot.geometry_model
    data, reused = model.createData(), pin.GeometryData(geometry)
    missed = 0
    for q in random_states[:3000]:
        full = checker.full_configuration(q)
        stale = pin.computeCollisions(model, data, geometry, reused, full, False)
        missed += (not stale) and not checker.is_valid(q)
    assert missed > 0


def test_adjacent_and_constant_pairs_are_left_out(checker):
    tested = set(checker.tested_pairs)
    reasons = {(d.first, d.second): d.reason for d in checker.disabled_pairs}
    for a, b in [("link_4", "link_5"), ("link_5", "link_6"), ("base_link", "link_1"), ("link_5", "sdh_palm")]:
        assert (a, b) not in tested and (b, a) not in tested
    assert reasons[("link_4_0", "link_5_1")] == ADJACENT
    assert reasons[("link_5_0", "sdh_palm_0")] == ADJACENT  # across the fixed flange joints
    # held hand: fingers resting on the palm are constant contacts, never tested per state
    assert reasons[("sdh_palm_0", "sdh_finger1_proximal_link_0")] == CONTACT_CONSTANT
    # the base stands on the table: a constant contact, reported
    assert reasons[("base_link_0", "table/0")] == CONTACT_CONSTANT
    # a6 only turns the hand about its own axis: the fingers never reach the wrist link (a proof)
    assert reasons[("link_5_0", "sdh_finger1_distal_link_0")] == PROVEN
    assert ALWAYS not in reasons.values()
    # pairs that can meet stay tested, including rare ones
    for pair in [("link_4", "link_6"), ("link_2", "link_4"), ("base_link", "link_4"), ("link_1", "sdh_palm")]:
        assert pair in tested
    for obstacle in ("table", "box", "cylinder"):
        assert ("sdh_finger1_distal_link", obstacle) in tested and ("link_2", obstacle) in tested


def test_self_collision_forearm_folded_into_the_column():
    checker = make_checker(Scene())
    folded = DEG([0.0, -90.0, 165.0, 0.0, 90.0, 0.0])  # forearm folded down, hand into the column
    assert not checker.is_valid(folded)
    contacts = checker.collisions(folded)
    assert ("link_1", "sdh_palm") in contacts and ("link_2", "link_4") in contacts
    assert checker.distance(folded) < 0.0
    # the wrist bent back onto the forearm
    bent = DEG([0.0, 0.0, 0.0, 0.0, 120.0, 0.0])
    assert checker.collisions(bent) == [("link_4", "link_6"), ("link_4", "sdh_palm")]
    # less folded: free, with its clearance
    open_ = DEG([0.0, -90.0, 150.0, 0.0, 0.0, 0.0])
    assert checker.is_valid(open_) and checker.collisions(open_) == []
    assert 0.0 < checker.distance(open_) < 0.05


def test_collision_names_with_the_scene(checker):
    home = DEG([0.0, -90.0, 90.0, 0.0, 90.0, 0.0])
    assert checker.collisions(home) == [("link_2", "cylinder")]  # the upper arm grazes the cylinder
    down = DEG([0.0, -20.0, 90.0, 0.0, 60.0, 0.0])  # hand pushed into the table
    contacts = checker.collisions(down)
    assert ("sdh_palm", "table") in contacts and ("link_3", "cylinder") in contacts
    assert all(b in {"table", "box", "cylinder"} or b.startswith(("link", "sdh", "base")) for _, b in contacts)


def _hand_scene() -> tuple[Scene, np.ndarray]:
    """A 2 cm cube between the open fingers of the hand at KUKA's home (flange down)."""
    home = DEG([0.0, -90.0, 90.0, 0.0, 90.0, 0.0])
    return Scene(obstacles=(Obstacle("cube", (Part(Shape.box(0.02, 0.02, 0.02), pose([0.48, 0.0, 0.53])),)),)), home


def test_passive_hand_joints_are_held_and_checked():
    scene, home = _hand_scene()
    open_hand = make_checker(scene)
    assert open_hand.is_valid(home)
    closed = Q_HELD.copy()
    closed[[7, 9, 11]] = 0.3  # the three proximal joints (sdh_*_proximal) flexed
    closed_hand = make_checker(scene, q_held=closed)
    assert not closed_hand.is_valid(home)
    contacts = closed_hand.collisions(home)
    assert contacts and all(a.startswith("sdh_") and b == "cube" for a, b in contacts)
    # the held values stay whatever the arm does
    q = closed_hand.full_configuration(np.ones(6))
    assert np.array_equal(q[6:], closed[6:]) and np.array_equal(q[:6], np.ones(6))
    assert open_hand.distance(home) > 0.0 > closed_hand.distance(home)


def test_distance_matches_is_valid(checker, random_states):
    for q in random_states[2500:2700]:
        d = checker.distance(q)
        assert (d > 0.0) == checker.is_valid(q) or abs(d) < 1e-5
    q = random_states[0]
    per_pair = checker.distances(q)
    assert min(per_pair.values()) == pytest.approx(checker.distance(q))


def test_user_disabled_pairs_replace_the_rule():
    checker = make_checker(Scene(), disabled_pairs=[("link_1", "sdh_palm")], options=None)
    folded = DEG([0.0, -90.0, 165.0, 0.0, 90.0, 0.0])
    contacts = checker.collisions(folded)
    assert ("link_1", "sdh_palm") not in contacts and ("link_1", "sdh_finger1_distal_link") in contacts
    # adjacency is not applied any more: link_4 and link_5 are tested
    assert ("link_4", "link_5") in checker.tested_pairs
    with pytest.raises(InvalidRequestError) as error:
        make_checker(Scene(), disabled_pairs=[("link_1", "no_such_link")])
    assert error.value.code == ErrorCode.INVALID_LINK_NAME


def test_bad_inputs_are_refused(checker):
    for bad in ([0.0] * 5, [np.nan] * 6, np.zeros((2, 6)), 0.5, [0.0] * 5 + ["x"], np.full(6, np.inf)):
        with pytest.raises(InvalidRequestError) as error:
            checker.is_valid(bad)
        assert error.value.code == ErrorCode.INVALID_JOINT_VALUES
    assert checker.is_valid(np.zeros(6)) == checker.is_valid([0.0] * 6)  # a bad call leaves no trace
    with pytest.raises(InvalidRequestError):
        checker.check_batch(np.zeros((3, 5)))
    with pytest.raises(InvalidRequestError):
        checker.motion_valid(np.zeros(6), [np.inf] * 6)
    with pytest.raises(InvalidRequestError) as error:
        make_checker(Scene(), q_held=np.zeros(12))
    assert error.value.code == ErrorCode.INVALID_JOINT_VALUES
    bad_scene = Scene(obstacles=(Obstacle("flat", (Part(Shape.box(1.0, 0.0, 1.0), np.eye(4)),)),))
    with pytest.raises(InvalidRequestError) as error:
        make_checker(bad_scene)
    assert error.value.code == ErrorCode.INVALID_SCENE


def test_counters_count(scene_b, random_states):
    checker = make_checker(scene_b)
    start = next(q for q in random_states if checker.is_valid(q))
    checker.check_batch(np.zeros((10, 6)))
    checker.motion_valid(start, start + 0.01)
    counts = checker.counters.as_dict()
    assert counts["batch_configs"] == 10 and counts["edges"] == 1 and counts["states"] >= 1
    assert counts["edge_checks"] >= 2
    checker.counters.reset()
    assert not any(checker.counters.as_dict().values())


def test_mesh_obstacle_and_urdf_text():
    # a tetrahedron mesh in front of the arm, the URDF given as text
    from sarathi_planner.collision.checker import CollisionChecker
    from sarathi_robot_kuka.description import ACTIVE_JOINTS, urdf_path

    vertices = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 0.0, 0.3]])
    triangles = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    scene = Scene(obstacles=(Obstacle("tetra", (Part(Shape.mesh(vertices, triangles), pose([0.6, -0.15, 0.25])),)),))
    checker = CollisionChecker(urdf_path().read_text(), np.eye(4), scene, Q_HELD, ACTIVE_JOINTS)
    reference = FclReference(checker)
    rng = np.random.default_rng(3)
    states = rng.uniform(checker.lower_limits, checker.upper_limits, (300, 6))
    ours = np.array([checker.is_valid(q) for q in states])
    assert (ours == np.array([reference.is_valid(q) for q in states])).all()
    assert (checker.check_batch(states) == ours).all()
    assert any(("tetra" in pair) for q in states[~ours] for pair in checker.collisions(q))
